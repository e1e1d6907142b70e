//! The train's motion along the track.

/// Train motion: head position s_head(t) = s₀ + V₀ (t − t₀) + ½ A (t − t₀)².
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrainState {
    /// Time of the state \[s\].
    pub t: f64,
    /// Head position on the track (s from the start of the bridge) \[m\].
    pub s_head: f64,
    /// Speed \[m/s\] (≥ 0).
    pub speed: f64,
    /// Acceleration \[m/s²\] (negative when braking).
    pub acceleration: f64,
}

impl TrainState {
    /// Head position, speed and acceleration at time t; a braking train stops
    /// and stays stopped.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let dt = t - self.t;
        let a = self.acceleration;
        if a < 0.0 && self.speed + a * dt <= 0.0 {
            let stop = -self.speed / a;
            return (self.s_head + 0.5 * self.speed * stop, 0.0, 0.0);
        }
        (
            self.s_head + self.speed * dt + 0.5 * a * dt * dt,
            self.speed + a * dt,
            a,
        )
    }
}

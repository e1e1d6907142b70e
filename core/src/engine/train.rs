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

/// A train's brakes: what an action does to its speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brakes {
    /// Service-brake deceleration \[m/s²\] (> 0), also used for Caution.
    pub service_deceleration: f64,
    /// Emergency-brake deceleration \[m/s²\] (> 0).
    pub emergency_deceleration: f64,
    /// Time from the command to the full deceleration \[s\] (≥ 0): the
    /// detection-to-brake and build-up delay, taken as a dead time.
    pub build_up_delay: f64,
    /// Speed a Caution reduces to \[m/s\] (≥ 0).
    pub caution_speed: f64,
}

/// What a train can be told to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrainAction {
    /// Run on.
    Continue,
    /// Reduce speed to the Caution target with the service brake.
    Caution,
    /// Stop with the service brake.
    ServiceBrake,
    /// Stop with the emergency brake.
    EmergencyBrake,
}

impl TrainAction {
    /// Every action, mildest first (the order of a look-ahead's outlooks
    /// and of a decision table's curves).
    pub const ALL: [TrainAction; 4] = [
        TrainAction::Continue,
        TrainAction::Caution,
        TrainAction::ServiceBrake,
        TrainAction::EmergencyBrake,
    ];
}

/// A brake application: from `t_command + delay` on, the train decelerates
/// at `deceleration` until it runs at `target_speed` (0: it stops), then
/// holds that speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrakeCommand {
    /// Time of the command \[s\].
    pub t_command: f64,
    /// Dead time before the deceleration \[s\].
    pub delay: f64,
    /// Deceleration \[m/s²\] (> 0).
    pub deceleration: f64,
    /// Speed the braking ends at \[m/s\] (≥ 0).
    pub target_speed: f64,
}

impl Brakes {
    /// All values finite, decelerations positive, delay and Caution speed
    /// not negative.
    pub fn is_valid(&self) -> bool {
        let finite = [
            self.service_deceleration,
            self.emergency_deceleration,
            self.build_up_delay,
            self.caution_speed,
        ]
        .iter()
        .all(|v| v.is_finite());
        finite
            && self.service_deceleration > 0.0
            && self.emergency_deceleration > 0.0
            && self.build_up_delay >= 0.0
            && self.caution_speed >= 0.0
    }

    /// The brake application of `action` commanded at `t`; `None` for
    /// Continue.
    pub fn command(&self, action: TrainAction, t: f64) -> Option<BrakeCommand> {
        let (deceleration, target_speed) = match action {
            TrainAction::Continue => return None,
            TrainAction::Caution => (self.service_deceleration, self.caution_speed),
            TrainAction::ServiceBrake => (self.service_deceleration, 0.0),
            TrainAction::EmergencyBrake => (self.emergency_deceleration, 0.0),
        };
        Some(BrakeCommand {
            t_command: t,
            delay: self.build_up_delay,
            deceleration,
            target_speed,
        })
    }
}

impl BrakeCommand {
    /// Finite, delay ≥ 0, deceleration > 0, target ≥ 0.
    pub fn is_valid(&self) -> bool {
        [
            self.t_command,
            self.delay,
            self.deceleration,
            self.target_speed,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.delay >= 0.0
            && self.deceleration > 0.0
            && self.target_speed >= 0.0
    }
}

/// The train's motion: its last measured (or initial) state, and a brake
/// application if one is in force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrainMotion {
    /// The state the motion starts from.
    pub state: TrainState,
    /// The brake application, if any.
    pub brake: Option<BrakeCommand>,
}

impl TrainMotion {
    /// Head position \[m\], speed \[m/s\] and acceleration \[m/s²\] at time t:
    /// the state's own kinematics until the brakes act (t_command + delay),
    /// then deceleration at the command's rate down to its target speed
    /// (never accelerating a train already slower than the target), then
    /// that speed held.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let Some(b) = self.brake else {
            return self.state.at(t);
        };
        let t_b = (b.t_command + b.delay).max(self.state.t);
        if t <= t_b {
            return self.state.at(t);
        }
        let (s_b, v_b, _) = self.state.at(t_b);
        if v_b <= b.target_speed {
            return (s_b + v_b * (t - t_b), v_b, 0.0);
        }
        let t_end = (v_b - b.target_speed) / b.deceleration;
        let dt = t - t_b;
        if dt >= t_end {
            let s_end = s_b + v_b * t_end - 0.5 * b.deceleration * t_end * t_end;
            return (s_end + b.target_speed * (dt - t_end), b.target_speed, 0.0);
        }
        (
            s_b + v_b * dt - 0.5 * b.deceleration * dt * dt,
            v_b - b.deceleration * dt,
            -b.deceleration,
        )
    }

    /// A new brake command at `now` (a stronger action after a milder
    /// one): the motion continues from the present, the deceleration in
    /// force carried on until the new command acts after its delay. A brake
    /// application that has not acted yet by `now` is superseded with its
    /// build-up (the new one's delay starts again): up to one delay of the
    /// first's deceleration is not applied.
    pub fn rebrake(&mut self, now: f64, command: BrakeCommand) {
        if self.brake.is_some() {
            self.state = self.state_at(now);
        }
        self.brake = Some(command);
    }

    /// The motion as a plain state at time t.
    pub fn state_at(&self, t: f64) -> TrainState {
        let (s_head, speed, acceleration) = self.at(t);
        TrainState {
            t,
            s_head,
            speed,
            acceleration,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BRAKES: Brakes = Brakes {
        service_deceleration: 0.6,
        emergency_deceleration: 0.8,
        build_up_delay: 1.3,
        caution_speed: 160.0 / 3.6,
    };

    fn cruising(v: f64) -> TrainMotion {
        TrainMotion {
            state: TrainState {
                t: 0.0,
                s_head: -500.0,
                speed: v,
                acceleration: 0.0,
            },
            brake: None,
        }
    }

    /// An emergency stop from 300 km/h commanded at t = 2 s ends where
    /// uniform deceleration after a dead time says: s = s₀ + V₀(t_c + τ) +
    /// V₀²/(2b), at t_c + τ + V₀/b, and stays there.
    #[test]
    fn an_emergency_stop_ends_where_the_kinematics_say() {
        let v0 = 300.0 / 3.6;
        let mut m = cruising(v0);
        m.brake = BRAKES.command(TrainAction::EmergencyBrake, 2.0);
        let (b, tau) = (0.8, 1.3);
        let t_stop = 2.0 + tau + v0 / b;
        let s_stop = -500.0 + v0 * (2.0 + tau) + v0 * v0 / (2.0 * b);
        for t in [t_stop, t_stop + 10.0, t_stop + 1000.0] {
            let (s, v, a) = m.at(t);
            assert!((s - s_stop).abs() < 1e-9 * s_stop.abs(), "{s} {s_stop}");
            assert!(v == 0.0 && a == 0.0);
        }
        // Before the brakes act, the train cruises; halfway, v = V₀ − b t.
        assert_eq!(m.at(3.0), (-500.0 + v0 * 3.0, v0, 0.0));
        let (_, v, a) = m.at(2.0 + tau + 10.0);
        assert!((v - (v0 - 8.0)).abs() < 1e-12 && a == -0.8);
    }

    /// Regression: a second command (an emergency brake 20 s into a
    /// service brake) restarted the motion from the state before the
    /// first, as if the train had never braked. It continues from where
    /// the service brake left it: at 300 km/h, service at t = 1 s (acting
    /// from 2.3 s at 0.6 m/s²), emergency at 20 s (acting from 21.3 s at
    /// 0.8 m/s²), the stop is where uniform deceleration in those two
    /// phases puts it.
    #[test]
    fn a_stronger_brake_continues_from_the_present_motion() {
        let v0 = 300.0 / 3.6;
        let mut m = cruising(v0);
        m.brake = BRAKES.command(TrainAction::ServiceBrake, 1.0);
        let emergency = BrakeCommand {
            t_command: 20.0,
            delay: BRAKES.build_up_delay,
            deceleration: BRAKES.emergency_deceleration,
            target_speed: 0.0,
        };
        assert_eq!(
            BRAKES.command(TrainAction::EmergencyBrake, 20.0),
            Some(emergency)
        );
        m.rebrake(20.0, emergency);
        let (t1, t2) = (2.3, 21.3);
        let v2 = v0 - 0.6 * (t2 - t1);
        let s2 = -500.0 + v0 * t1 + v0 * (t2 - t1) - 0.3 * (t2 - t1) * (t2 - t1);
        let t_stop = t2 + v2 / 0.8;
        let s_stop = s2 + v2 * v2 / 1.6;
        let (s, v, _) = m.at(t2);
        assert!(
            (s - s2).abs() < 1e-9 && (v - v2).abs() < 1e-12,
            "{s} {s2} {v} {v2}"
        );
        let (s, v, a) = m.at(t_stop + 1.0);
        assert!((s - s_stop).abs() < 1e-9 * s_stop.abs(), "{s} {s_stop}");
        assert!(v == 0.0 && a == 0.0);
        // Without a brake in force the command is simply applied.
        let mut c = cruising(v0);
        c.rebrake(5.0, emergency);
        assert_eq!(c.brake, Some(emergency));
        assert_eq!(c.state, cruising(v0).state);
    }

    /// A Caution brings the train to its target speed with the service
    /// brake and holds it; a train already slower than the target is left
    /// alone.
    #[test]
    fn a_caution_slows_to_its_target_and_holds_it() {
        let v0 = 300.0 / 3.6;
        let mut m = cruising(v0);
        m.brake = BRAKES.command(TrainAction::Caution, 0.0);
        let t_end = 1.3 + (v0 - BRAKES.caution_speed) / 0.6;
        let (_, v, a) = m.at(t_end + 5.0);
        assert!((v - BRAKES.caution_speed).abs() < 1e-12 && a == 0.0);
        let (s1, _, _) = m.at(t_end + 5.0);
        let (s2, _, _) = m.at(t_end + 6.0);
        assert!((s2 - s1 - BRAKES.caution_speed).abs() < 1e-9);
        let mut slow = cruising(20.0);
        slow.brake = BRAKES.command(TrainAction::Caution, 0.0);
        assert_eq!(slow.at(30.0), (-500.0 + 600.0, 20.0, 0.0));
        assert!(BRAKES.command(TrainAction::Continue, 0.0).is_none());
    }
}

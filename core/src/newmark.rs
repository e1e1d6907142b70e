//! Newmark's average-acceleration integrator (β = 1/4, γ = 1/2), the one
//! the reduced engine and the full-order model both step with, so that
//! reduced against full measures the reduction alone.
//!
//! With x₁ the displacement at t_n+1 and (x, ẋ, ẍ) the state at t_n:
//!   ẋ₁ = a1 (x₁ − x) − ẋ,   ẍ₁ = a0 (x₁ − x) − a2 ẋ − ẍ,
//!   a0 = 4/dt², a1 = 2/dt, a2 = 4/dt,
//! so that M ẍ₁ + C ẋ₁ + K x₁ = F₁ becomes S x₁ = F₁ + M b0 + C b1 with the
//! effective matrix S = K + a1 C + a0 M and the predictors
//! b1 = a1 x + ẋ, b0 = a0 x + a2 ẋ + ẍ (then ẋ₁ = a1 x₁ − b1, ẍ₁ = a0 x₁ − b0).
//! Unconditionally stable, second order, no numerical damping.

/// The integrator's constants for one time step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newmark {
    /// Time step \[s\].
    pub dt: f64,
    /// 4/dt² \[1/s²\]: the mass's weight in S.
    pub a0: f64,
    /// 2/dt \[1/s\]: the damping's weight in S.
    pub a1: f64,
    /// 4/dt \[1/s\].
    pub a2: f64,
}

impl Newmark {
    /// The constants of step `dt` \[s\].
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            a0: 4.0 / (dt * dt),
            a1: 2.0 / dt,
            a2: 4.0 / dt,
        }
    }

    /// Velocity predictor b1 = a1 x + ẋ.
    #[inline(always)]
    pub fn b1(&self, x: f64, xd: f64) -> f64 {
        self.a1 * x + xd
    }

    /// Acceleration predictor b0 = a0 x + a2 ẋ + ẍ.
    #[inline(always)]
    pub fn b0(&self, x: f64, xd: f64, xdd: f64) -> f64 {
        self.a0 * x + self.a2 * xd + xdd
    }

    /// Velocity and acceleration at t_n+1 from the displacement increment
    /// Δx = x₁ − x and the velocity and acceleration at t_n.
    #[inline(always)]
    pub fn rates(&self, dx: f64, xd: f64, xdd: f64) -> (f64, f64) {
        (self.a1 * dx - xd, self.a0 * dx - self.a2 * xd - xdd)
    }

    /// Effective stiffness entry k + a1 c + a0 m.
    #[inline(always)]
    pub fn effective(&self, k: f64, c: f64, m: f64) -> f64 {
        k + self.a1 * c + self.a0 * m
    }
}

#[cfg(test)]
mod tests {
    use super::Newmark;

    /// Average acceleration conserves the energy of an undamped oscillator
    /// exactly (the scheme is the trapezoidal rule, a symplectic-like
    /// quadratic invariant): ½ẋ² + ½ω²x² stays at its initial value to
    /// round-off over ten thousand steps.
    #[test]
    fn undamped_oscillator_keeps_its_energy() {
        let (omega, dt) = (7.0f64, 0.01);
        let nm = Newmark::new(dt);
        let s = nm.effective(omega * omega, 0.0, 1.0);
        let (mut x, mut xd, mut xdd) = (1.0f64, 0.0f64, -omega * omega);
        let e0 = 0.5 * xd * xd + 0.5 * omega * omega * x * x;
        for _ in 0..10_000 {
            let x1 = nm.b0(x, xd, xdd) / s;
            let (v, a) = nm.rates(x1 - x, xd, xdd);
            (x, xd, xdd) = (x1, v, a);
        }
        let e = 0.5 * xd * xd + 0.5 * omega * omega * x * x;
        assert!((e - e0).abs() < 1e-12 * e0, "{e} {e0}");
    }
}

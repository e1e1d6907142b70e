//! Online ground-motion triggers of today's warning systems, computed beside
//! the physics for comparison (docs/engine.md):
//! - PGA of the horizontal vector, max_t √(a_x² + a_y²);
//! - railway SI = (1/2.4) ∫ PSV(T, ζ = 0.2) dT over 0.1–2.5 s in cm/s (Housner's
//!   spectrum intensity / 2.4), with PSV = ω · max_t |u(t)| of a bank of
//!   two-component SDOF oscillators (the horizontal vector's displacement)
//!   at T = 0.1, 0.2, …, 2.5 s, integrated by the trapezoidal rule.
//!
//! Each oscillator is advanced exactly for piecewise-linear excitation
//! (Nigam & Jennings 1969), so the result does not depend on the step but on
//! the samples.

use crate::bounded::nth;

/// Periods of the SI bank.
pub const SI_PERIODS: usize = 25;
/// Damping of the SI oscillators.
pub const SI_DAMPING: f64 = 0.2;

/// Exact one-step map of u'' + 2ζωu' + ω²u = −a(t) for a linear over the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SdofStep {
    a: [[f64; 2]; 2],
    b: [[f64; 2]; 2],
}

impl SdofStep {
    /// Coefficients for circular frequency ω > 0, damping 0 ≤ ζ < 1, step dt > 0.
    pub fn new(omega: f64, zeta: f64, dt: f64) -> Self {
        let zp = libm::sqrt(1.0 - zeta * zeta);
        let wd = omega * zp;
        let e = libm::exp(-zeta * omega * dt);
        let (s, c) = (libm::sin(wd * dt), libm::cos(wd * dt));
        let w2 = omega * omega;
        let t1 = (2.0 * zeta * zeta - 1.0) / (w2 * dt);
        let t2 = 2.0 * zeta / (w2 * omega * dt);
        let cs = c - zeta / zp * s;
        let ws = wd * s + zeta * omega * c;
        Self {
            a: [
                [e * (zeta / zp * s + c), e * s / wd],
                [-omega / zp * e * s, e * cs],
            ],
            b: [
                [
                    e * ((t1 + zeta / omega) * s / wd + (t2 + 1.0 / w2) * c) - t2,
                    -e * (t1 * s / wd + t2 * c) - 1.0 / w2 + t2,
                ],
                [
                    e * ((t1 + zeta / omega) * cs - (t2 + 1.0 / w2) * ws) + 1.0 / (w2 * dt),
                    -e * (t1 * cs - t2 * ws) - 1.0 / (w2 * dt),
                ],
            ],
        }
    }

    /// Advances (u, v) over one step with excitation from `a0` to `a1`.
    pub fn advance(&self, state: [f64; 2], a0: f64, a1: f64) -> [f64; 2] {
        let [u, v] = state;
        let [[a11, a12], [a21, a22]] = self.a;
        let [[b11, b12], [b21, b22]] = self.b;
        [
            a11 * u + a12 * v + b11 * a0 + b12 * a1,
            a21 * u + a22 * v + b21 * a0 + b22 * a1,
        ]
    }
}

/// The online PGA and SI of a stream of horizontal samples.
#[derive(Clone, Debug)]
pub struct GroundTriggers {
    pga: f64,
    last: Option<(f64, [f64; 2])>,
    dt: f64,
    steps: [SdofStep; SI_PERIODS],
    state: [[[f64; 2]; 2]; SI_PERIODS],
    peak_sd: [f64; SI_PERIODS],
    si: f64,
}

impl Default for GroundTriggers {
    fn default() -> Self {
        Self {
            pga: 0.0,
            last: None,
            dt: 0.0,
            steps: [SdofStep::default(); SI_PERIODS],
            state: [[[0.0; 2]; 2]; SI_PERIODS],
            peak_sd: [0.0; SI_PERIODS],
            si: 0.0,
        }
    }
}

fn period(i: usize) -> f64 {
    0.1 * (i + 1) as f64
}

impl GroundTriggers {
    /// Adds a horizontal sample (track axes x, y, m/s²) at time `t`; samples
    /// must come in increasing time (the engine checks that).
    pub fn push(&mut self, t: f64, a: [f64; 2]) {
        self.pga = self.pga.max(libm::sqrt(a[0] * a[0] + a[1] * a[1]));
        if let Some((t0, a0)) = self.last {
            let dt = t - t0;
            if dt > 0.0 {
                if (dt - self.dt).abs() > 1e-9 * dt {
                    self.dt = dt;
                    for (i, s) in self.steps.iter_mut().enumerate() {
                        *s = SdofStep::new(2.0 * core::f64::consts::PI / period(i), SI_DAMPING, dt);
                    }
                }
                for ((step, st), peak) in self
                    .steps
                    .iter()
                    .zip(self.state.iter_mut())
                    .zip(self.peak_sd.iter_mut())
                {
                    for (c, comp) in st.iter_mut().enumerate() {
                        let (from, to) = (nth(&a0, c), nth(&a, c));
                        *comp = step.advance(*comp, from, to);
                    }
                    let [[ux, _], [uy, _]] = *st;
                    *peak = peak.max(libm::sqrt(ux * ux + uy * uy));
                }
            }
        }
        self.last = Some((t, a));
        self.si = self.integrate_si();
    }

    /// Resumes after a gap in the stream: the oscillators keep their state and
    /// peaks, and the next step starts from this sample (the gap's motion is
    /// unknown and not integrated).
    pub fn resume(&mut self, t: f64, a: [f64; 2]) {
        self.pga = self.pga.max(libm::sqrt(a[0] * a[0] + a[1] * a[1]));
        self.last = Some((t, a));
    }

    /// PGA so far \[m/s²\].
    pub fn pga(&self) -> f64 {
        self.pga
    }

    /// Railway SI so far \[cm/s\] (updated with every sample).
    pub fn si_cmps(&self) -> f64 {
        self.si
    }

    fn integrate_si(&self) -> f64 {
        let psv = |i: usize| 2.0 * core::f64::consts::PI / period(i) * nth(&self.peak_sd, i);
        let mut integral = 0.0;
        for i in 0..SI_PERIODS - 1 {
            integral += 0.5 * (psv(i) + psv(i + 1)) * 0.1;
        }
        integral / 2.4 * 100.0
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing)]
    use super::*;

    /// RK4 at a step 1000 times finer is an independent reference for the
    /// exact step (agreement to 1e-9 of the response).
    #[test]
    fn exact_step_matches_fine_rk4() {
        let (w, z, dt) = (2.0 * core::f64::consts::PI / 0.7, 0.2, 0.01);
        let step = SdofStep::new(w, z, dt);
        let acc = |t: f64| libm::sin(7.0 * t) + 0.3 * libm::cos(19.0 * t);
        let mut exact = [0.0, 0.0];
        let mut rk = [0.0f64, 0.0];
        let sub = 1000;
        let h = dt / sub as f64;
        for n in 0..300 {
            let (t0, t1) = (n as f64 * dt, (n + 1) as f64 * dt);
            exact = step.advance(exact, acc(t0), acc(t1));
            // RK4 with the same piecewise-linear excitation.
            let lin = |t: f64| acc(t0) + (acc(t1) - acc(t0)) * (t - t0) / dt;
            let f = |t: f64, y: [f64; 2]| [y[1], -lin(t) - 2.0 * z * w * y[1] - w * w * y[0]];
            for k in 0..sub {
                let t = t0 + k as f64 * h;
                let k1 = f(t, rk);
                let k2 = f(
                    t + h / 2.0,
                    [rk[0] + h / 2.0 * k1[0], rk[1] + h / 2.0 * k1[1]],
                );
                let k3 = f(
                    t + h / 2.0,
                    [rk[0] + h / 2.0 * k2[0], rk[1] + h / 2.0 * k2[1]],
                );
                let k4 = f(t + h, [rk[0] + h * k3[0], rk[1] + h * k3[1]]);
                for i in 0..2 {
                    rk[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
        }
        assert!(
            (exact[0] - rk[0]).abs() < 1e-9 * rk[0].abs().max(1e-3),
            "{exact:?} {rk:?}"
        );
        assert!((exact[1] - rk[1]).abs() < 1e-9 * rk[1].abs().max(1e-2));
    }

    #[test]
    fn pga_is_the_horizontal_vector_peak() {
        let mut g = GroundTriggers::default();
        g.push(0.0, [0.3, 0.4]);
        g.push(0.01, [-0.1, 0.1]);
        assert!((g.pga() - 0.5).abs() < 1e-15);
    }
}

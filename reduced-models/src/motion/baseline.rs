//! Baseline correction before integration: a least-squares polynomial
//! detrend and a zero-phase (forward–backward) Butterworth high-pass filter.
//!
//! Filter: the N-th order Butterworth high-pass, |H(jΩ)|² = 1/(1 + (Ω_c/Ω)^{2N}),
//! taken to discrete time by the bilinear transform with the corner
//! prewarped, Ω = (2/h) tan(πfh), so that the digital response is
//!   |H(f)|² = 1 / (1 + (tan(πf_c h)/tan(πf h))^{2N}),
//! realised as second-order sections (pole pairs at θ_k = π(2k−1)/(2N) from
//! the imaginary axis, damping sin θ_k, Q_k = 1/(2 sin θ_k)) and, for odd N,
//! one first-order section. Run forward and backward, the phase cancels and
//! the gain is |H|² (one half at f_c). The record is padded with zeros on
//! both sides for the filter's transients, 1.5 N / f_c seconds each (Converse
//! & Brady, USGS OFR 92-296A), and the padded record is returned: cutting the
//! pads off again would leave a velocity and displacement that no longer
//! integrate from the filtered acceleration (Boore 2005); the time origin
//! moves back by the pad.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};

use super::{Accelerogram, MotionError};

/// The polynomial removed by [`detrend`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detrend {
    /// Nothing.
    None,
    /// The mean.
    Mean,
    /// A least-squares straight line.
    Linear,
    /// A least-squares quadratic.
    Quadratic,
}

impl Detrend {
    /// `none`, `mean`, `linear` or `quadratic`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "none" => Some(Self::None),
            "mean" => Some(Self::Mean),
            "linear" => Some(Self::Linear),
            "quadratic" => Some(Self::Quadratic),
            _ => None,
        }
    }

    fn order(self) -> Option<usize> {
        match self {
            Self::None => None,
            Self::Mean => Some(0),
            Self::Linear => Some(1),
            Self::Quadratic => Some(2),
        }
    }
}

/// The record less its least-squares polynomial of the given kind (fitted in
/// Legendre polynomials of the time mapped to \[−1, 1\], so that the normal
/// equations stay well conditioned).
pub fn detrend(a: &Accelerogram, kind: Detrend) -> Accelerogram {
    let Some(order) = kind.order() else {
        return a.clone();
    };
    let y = a.values();
    let n = y.len();
    let basis = |i: usize| -> [f64; 3] {
        let x = 2.0 * i as f64 / (n - 1) as f64 - 1.0;
        [1.0, x, 1.5 * x * x - 0.5]
    };
    let m = order + 1;
    let mut normal = DMatrix::<f64>::zeros(m, m);
    let mut rhs = DVector::<f64>::zeros(m);
    for (i, yi) in y.iter().enumerate() {
        let p = basis(i);
        for r in 0..m {
            rhs[r] += p[r] * yi;
            for c in 0..m {
                normal[(r, c)] += p[r] * p[c];
            }
        }
    }
    let coef = normal
        .cholesky()
        .map_or_else(|| DVector::zeros(m), |ch| ch.solve(&rhs));
    let values = y
        .iter()
        .enumerate()
        .map(|(i, yi)| {
            let p = basis(i);
            yi - (0..m).map(|r| coef[r] * p[r]).sum::<f64>()
        })
        .collect();
    Accelerogram { dt: a.dt(), values }
}

/// A Butterworth high-pass filter: corner and order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HighPass {
    /// Corner frequency f_c \[Hz\] (gain 1/√2 one way, 1/2 forward–backward).
    pub corner_hz: f64,
    /// Order N (1–8).
    pub order: usize,
}

/// One biquad section: y = b₀x + b₁x₋₁ + b₂x₋₂ − a₁y₋₁ − a₂y₋₂.
#[derive(Clone, Copy, Debug)]
struct Section {
    b: [f64; 3],
    a: [f64; 2],
}

impl Section {
    /// Runs the section over `x` in place from a zero state (transposed
    /// direct form II).
    fn run(&self, x: &mut [f64]) {
        let (mut s1, mut s2) = (0.0, 0.0);
        for v in x.iter_mut() {
            let input = *v;
            let out = self.b[0] * input + s1;
            s1 = self.b[1] * input - self.a[0] * out + s2;
            s2 = self.b[2] * input - self.a[1] * out;
            *v = out;
        }
    }
}

impl HighPass {
    /// Checks the corner (0 < f_c < Nyquist) and order against a step.
    fn sections(&self, dt: f64) -> Result<Vec<Section>, MotionError> {
        let nyquist = 0.5 / dt;
        if !(self.corner_hz.is_finite() && self.corner_hz > 0.0 && self.corner_hz < nyquist) {
            return Err(MotionError::BadParameter(format!(
                "the high-pass corner {} Hz must lie between 0 and the Nyquist frequency {nyquist} Hz (step {dt} s)",
                self.corner_hz
            )));
        }
        if !(1..=8).contains(&self.order) {
            return Err(MotionError::BadParameter(format!(
                "the high-pass order must be 1 to 8 (got {})",
                self.order
            )));
        }
        let k = (PI * self.corner_hz * dt).tan();
        let n = self.order;
        let mut out = Vec::new();
        for j in 1..=n / 2 {
            // The pole pair's angle from the imaginary axis; ζ = sin of it.
            let theta = PI * (2 * j - 1) as f64 / (2 * n) as f64;
            let q = 1.0 / (2.0 * theta.sin());
            let norm = 1.0 / (1.0 + k / q + k * k);
            out.push(Section {
                b: [norm, -2.0 * norm, norm],
                a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
            });
        }
        if n % 2 == 1 {
            let norm = 1.0 / (1.0 + k);
            out.push(Section {
                b: [norm, -norm, 0.0],
                a: [(k - 1.0) * norm, 0.0],
            });
        }
        Ok(out)
    }

    /// The forward–backward gain |H(f)|² of the digital filter at `f_hz`
    /// for step `dt` (the closed form above).
    pub fn zero_phase_gain(&self, f_hz: f64, dt: f64) -> f64 {
        let ratio = (PI * self.corner_hz * dt).tan() / (PI * f_hz * dt).tan();
        1.0 / (1.0 + ratio.powi(2 * self.order as i32))
    }

    /// Samples of zero padding on each side for step `dt`.
    pub fn pad_samples(&self, dt: f64) -> usize {
        (1.5 * self.order as f64 / self.corner_hz / dt).ceil() as usize
    }

    /// The record padded and filtered forward and backward (zero phase): its
    /// length grows by [`Self::pad_samples`] at both ends.
    pub fn apply(&self, a: &Accelerogram) -> Result<Accelerogram, MotionError> {
        let sections = self.sections(a.dt())?;
        let pad = self.pad_samples(a.dt());
        let n = a.values().len();
        if pad > MAX_PAD {
            return Err(MotionError::BadParameter(format!(
                "a high-pass corner of {} Hz would pad the record with {pad} samples (more than {MAX_PAD})",
                self.corner_hz
            )));
        }
        let mut x = vec![0.0; n + 2 * pad];
        x[pad..pad + n].copy_from_slice(a.values());
        for s in &sections {
            s.run(&mut x);
        }
        x.reverse();
        for s in &sections {
            s.run(&mut x);
        }
        x.reverse();
        a.with_values(x)
    }
}

/// Most padding samples a filter may ask for (10⁸: 800 MB of f64).
const MAX_PAD: usize = 100_000_000;

#[cfg(test)]
mod tests {
    use super::*;

    /// The zero-phase gain of sines well inside the record equals the closed
    /// form |H(f)|² at, below and above the corner, for orders 1 to 5 (odd
    /// orders have a first-order section and their own pole angles).
    /// Tolerance: a 200 s sine has ends where the filter rings; measured over
    /// the middle 100 s the amplitude is the steady state to the 1e-3 that
    /// the residual of the least-squares amplitude fit (over whole periods)
    /// allows.
    #[test]
    fn zero_phase_gain_matches_the_closed_form() {
        let dt = 0.01;
        for order in 1..=5 {
            let hp = HighPass {
                corner_hz: 0.1,
                order,
            };
            let pad = hp.pad_samples(dt);
            for f in [0.05, 0.1, 0.2, 1.0] {
                let x: Vec<f64> = (0..20_001)
                    .map(|i| (2.0 * PI * f * i as f64 * dt).sin())
                    .collect();
                let y = hp.apply(&Accelerogram::new(dt, x).unwrap()).unwrap();
                assert_eq!(y.values().len(), 20_001 + 2 * pad);
                // Least-squares amplitude of sin and cos over 50–150 s (whole periods).
                let (mut s, mut c) = (0.0, 0.0);
                let (i0, i1) = (5_000, 15_000);
                for i in i0..i1 {
                    let w = 2.0 * PI * f * i as f64 * dt;
                    s += y.values()[pad + i] * w.sin();
                    c += y.values()[pad + i] * w.cos();
                }
                let m = (i1 - i0) as f64 / 2.0;
                let gain = ((s / m).powi(2) + (c / m).powi(2)).sqrt();
                let phase = (c / m).atan2(s / m);
                let expected = hp.zero_phase_gain(f, dt);
                assert!(
                    (gain - expected).abs() < 1e-3,
                    "order {order}, f {f}: gain {gain} vs {expected}"
                );
                assert!(phase.abs() < 1e-3 || gain < 1e-3, "f {f}: phase {phase}");
            }
        }
    }

    /// Detrending removes a polynomial of its own order exactly and leaves a
    /// record orthogonal to it.
    #[test]
    fn detrend_removes_its_polynomial() {
        let dt = 0.02;
        let x: Vec<f64> = (0..1000)
            .map(|i| {
                let t = i as f64 * dt;
                0.3 - 0.05 * t + 0.002 * t * t
            })
            .collect();
        let a = Accelerogram::new(dt, x).unwrap();
        let q = detrend(&a, Detrend::Quadratic);
        assert!(q.values().iter().all(|v| v.abs() < 1e-12));
        let m = detrend(&a, Detrend::Mean);
        let mean: f64 = m.values().iter().sum::<f64>() / 1000.0;
        assert!(mean.abs() < 1e-14);
    }

    #[test]
    fn bad_corner_is_refused() {
        let a = Accelerogram::new(0.01, vec![0.0; 10]).unwrap();
        for corner_hz in [0.0, 50.0, f64::NAN] {
            let hp = HighPass {
                corner_hz,
                order: 4,
            };
            assert!(hp.apply(&a).is_err());
        }
    }
}

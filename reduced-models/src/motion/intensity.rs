//! Scalar intensity measures of one component.
//! - PGA = max|a|, PGV = max|v|, PGD = max|d| (v, d from [`super::integrate`],
//!   after whatever baseline correction the caller applied);
//! - Arias intensity I_a = π/(2g) ∫ a² dt \[m/s\], with ∫ over each step exact
//!   for linear a: h (a₀² + a₀a₁ + a₁²)/3;
//! - D5–95: the time between 5 % and 95 % of I_a (Trifunac & Brady 1975),
//!   the crossings interpolated linearly within a step;
//! - Housner's spectrum intensity SI_H = ∫ PSV(T, ζ = 0.2) dT over 0.1–2.5 s
//!   \[m\], PSV = (2π/T) SD, by Simpson's rule on a 0.01 s grid (241 periods;
//!   PSV at ζ = 0.2 is smooth in T, and halving the grid changes SI_H by
//!   less than 1e-5 on the bundled records);
//! - railway SI = SI_H / 2.4 s, reported in cm/s (the index of Japanese
//!   railway seismometers; the core computes it online from 25 periods).

use std::f64::consts::PI;

use super::integrate::velocity_displacement;
use super::spectrum::ordinate;
use super::{Accelerogram, MotionError};
use crate::GRAVITY;

/// Damping of Housner's spectrum intensity.
pub const SI_DAMPING: f64 = 0.2;
/// Period range of the spectrum intensity \[s\].
pub const SI_PERIOD_RANGE: (f64, f64) = (0.1, 2.5);
/// Intervals of the SI grid (0.01 s).
const SI_INTERVALS: usize = 240;

/// The intensity measures of one component.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Intensities {
    /// Peak ground acceleration \[m/s²\].
    pub pga_mps2: f64,
    /// Peak ground velocity \[m/s\].
    pub pgv_mps: f64,
    /// Peak ground displacement \[m\].
    pub pgd_m: f64,
    /// Arias intensity \[m/s\].
    pub arias_mps: f64,
    /// Significant duration D5–95 \[s\].
    pub d5_95_s: f64,
    /// Housner's spectrum intensity \[m\].
    pub housner_si_m: f64,
    /// Railway SI = Housner SI / 2.4 \[cm/s\].
    pub railway_si_cmps: f64,
}

/// Every measure of `a`.
pub fn intensities(a: &Accelerogram) -> Result<Intensities, MotionError> {
    let (v, d) = velocity_displacement(a);
    let peak = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let housner = housner_si(a)?;
    Ok(Intensities {
        pga_mps2: peak(a.values()),
        pgv_mps: peak(&v),
        pgd_m: peak(&d),
        arias_mps: arias(a),
        d5_95_s: significant_duration(a, 0.05, 0.95),
        housner_si_m: housner,
        railway_si_cmps: housner / 2.4 * 100.0,
    })
}

/// ∫ a² dt over each step (exact for linear a), cumulative from 0.
fn cumulative_square(a: &Accelerogram) -> Vec<f64> {
    let h = a.dt();
    let mut out = Vec::with_capacity(a.values().len());
    let mut sum = 0.0;
    out.push(sum);
    for w in a.values().windows(2) {
        sum += h * (w[0] * w[0] + w[0] * w[1] + w[1] * w[1]) / 3.0;
        out.push(sum);
    }
    out
}

/// Arias intensity π/(2g) ∫ a² dt \[m/s\].
pub fn arias(a: &Accelerogram) -> f64 {
    PI / (2.0 * GRAVITY) * cumulative_square(a).last().copied().unwrap_or(0.0)
}

/// The time at which the Husid curve (∫₀ᵗ a² / ∫ a²) reaches `fraction`
/// \[s\], interpolated linearly within the step (0 for a record without
/// motion).
pub fn husid_time(a: &Accelerogram, fraction: f64) -> f64 {
    let c = cumulative_square(a);
    let total = c.last().copied().unwrap_or(0.0);
    if total <= 0.0 {
        return 0.0;
    }
    let target = fraction * total;
    let j = c.partition_point(|v| *v < target);
    if j == 0 {
        return 0.0;
    }
    let (c0, c1) = (c[j - 1], c[j.min(c.len() - 1)]);
    let w = if c1 > c0 {
        (target - c0) / (c1 - c0)
    } else {
        0.0
    };
    ((j - 1) as f64 + w) * a.dt()
}

/// Time between the fractions `from` and `to` of the Arias intensity \[s\].
pub fn significant_duration(a: &Accelerogram, from: f64, to: f64) -> f64 {
    husid_time(a, to) - husid_time(a, from)
}

/// Housner's spectrum intensity ∫ PSV(T, 0.2) dT over 0.1–2.5 s \[m\].
pub fn housner_si(a: &Accelerogram) -> Result<f64, MotionError> {
    let (t0, t1) = SI_PERIOD_RANGE;
    let h = (t1 - t0) / SI_INTERVALS as f64;
    let mut sum = 0.0;
    for i in 0..=SI_INTERVALS {
        let t = t0 + i as f64 * h;
        let psv = 2.0 * PI / t * ordinate(a, t, SI_DAMPING)?.sd_m;
        let weight = if i == 0 || i == SI_INTERVALS {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += weight * psv;
    }
    Ok(sum * h / 3.0)
}

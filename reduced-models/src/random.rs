//! Seeded stationary random series by the spectral representation (Shinozuka
//! & Deodatis), shared by the track irregularities and the stochastic ground
//! motions.
//!
//! For a one-sided spectrum G(ω) (variance ∫₀^∞ G dω) the series is
//!   x(τ_j) = Σ_k √(2 G(ω_k) Δω) cos(ω_k τ_j + φ_k),  ω_k = kΔω,
//! over the ω_k inside a band, φ_k uniform on \[0, 2π) from a SplitMix64
//! stream (the same series on every machine), evaluated by one inverse FFT
//! of N = 2^p points with Δω = 2π/(N Δτ). Over a whole period N Δτ its
//! variance is exactly Σ G(ω_k) Δω. τ is time (ground motion) or distance
//! (track), ω the matching angular frequency or wavenumber.

use std::f64::consts::PI;

use crate::linalg::inverse_dft_unscaled;

pub use railquake_core::stochastic::SplitMix64;

/// Where and how a series is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesGrid {
    /// Samples returned.
    pub samples: usize,
    /// Sample spacing Δτ.
    pub spacing: f64,
    /// Shortest period of the underlying series (rounded up to N = 2^p
    /// samples; at least `samples`).
    pub min_period: f64,
    /// Lowest and highest ω kept.
    pub band: (f64, f64),
}

/// The first `grid.samples` values of one series with one-sided spectrum
/// `g`, its phases drawn from `rng`.
pub fn spectral_series(
    g: impl Fn(f64) -> f64,
    grid: &SeriesGrid,
    rng: &mut SplitMix64,
) -> Vec<f64> {
    let period = grid.min_period.max(grid.samples as f64 * grid.spacing);
    let n = ((period / grid.spacing).ceil() as usize)
        .max(2)
        .next_power_of_two();
    let d_omega = 2.0 * PI / (n as f64 * grid.spacing);
    let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
    for k in 1..n / 2 {
        let phase = 2.0 * PI * rng.next_unit();
        let omega = k as f64 * d_omega;
        if omega < grid.band.0 || omega > grid.band.1 {
            continue;
        }
        let amp = (2.0 * g(omega) * d_omega).sqrt();
        re[k] = amp * phase.cos();
        im[k] = amp * phase.sin();
    }
    inverse_dft_unscaled(&mut re, &mut im);
    re.truncate(grid.samples);
    re
}

//! Elastic response spectra and the Fourier amplitude spectrum.
//!
//! SDOF relative displacement u under support acceleration a_g:
//!   ü + 2ζωu̇ + ω²u = −a_g(t),  ω = 2π/T.
//! Each step is the exact map for a_g linear between samples (Nigam &
//! Jennings 1969, the core's [`SdofStep`], shared with its online SI), so the
//! spectra are exact for the piecewise-linear record the samples define,
//! read at the sample instants. After the record the oscillator swings on
//! freely (a_g = 0) for one more natural period, where a long-period peak
//! may still come.
//!   SD = max|u| \[m\], SV = max|u̇| \[m/s\] (relative velocity, not PSV),
//!   PSA = ω² SD \[m/s²\]; PSV = ω SD is what Housner's SI integrates.

use railquake_core::triggers::SdofStep;
use std::f64::consts::PI;

use super::{Accelerogram, MotionError};
use crate::linalg::inverse_dft_unscaled;

/// One spectral ordinate.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SpectralOrdinate {
    /// Natural period T \[s\].
    pub period_s: f64,
    /// Damping ratio ζ.
    pub damping: f64,
    /// Peak relative displacement \[m\].
    pub sd_m: f64,
    /// Peak relative velocity \[m/s\].
    pub sv_mps: f64,
    /// Pseudo-spectral acceleration ω² SD \[m/s²\].
    pub psa_mps2: f64,
}

/// The relative response (u \[m\], u̇ \[m/s\]) at the end of every step: the
/// record's steps, then one natural period of free vibration (a_g falling
/// to zero over the first of those steps).
pub fn response(
    a: &Accelerogram,
    t: f64,
    zeta: f64,
) -> Result<impl Iterator<Item = [f64; 2]> + '_, MotionError> {
    if !(t.is_finite() && t > 0.0) {
        return Err(MotionError::BadParameter(format!(
            "periods must be positive (got {t})"
        )));
    }
    if !(zeta.is_finite() && (0.0..1.0).contains(&zeta)) {
        return Err(MotionError::BadParameter(format!(
            "damping must be in [0, 1) (got {zeta})"
        )));
    }
    let step = SdofStep::new(2.0 * PI / t, zeta, a.dt());
    let free = (t / a.dt()).ceil() as usize;
    let last = a.values().last().copied().unwrap_or(0.0);
    let excitation = a.values().windows(2).map(|w| (w[0], w[1]));
    let after =
        std::iter::once((last, 0.0)).chain(std::iter::repeat_n((0.0, 0.0), free.saturating_sub(1)));
    let mut state = [0.0, 0.0];
    Ok(excitation.chain(after).map(move |(a0, a1)| {
        state = step.advance(state, a0, a1);
        state
    }))
}

/// The ordinate at period `t` \[s\] and damping `zeta` (T > 0, 0 ≤ ζ < 1).
pub fn ordinate(a: &Accelerogram, t: f64, zeta: f64) -> Result<SpectralOrdinate, MotionError> {
    let (sd, sv) = response(a, t, zeta)?.fold((0.0f64, 0.0f64), |(d, v), [u, ud]| {
        (d.max(u.abs()), v.max(ud.abs()))
    });
    let omega = 2.0 * PI / t;
    Ok(SpectralOrdinate {
        period_s: t,
        damping: zeta,
        sd_m: sd,
        sv_mps: sv,
        psa_mps2: omega * omega * sd,
    })
}

/// Ordinates at every period for every damping (damping-major order).
pub fn response_spectrum(
    a: &Accelerogram,
    periods: &[f64],
    dampings: &[f64],
) -> Result<Vec<SpectralOrdinate>, MotionError> {
    dampings
        .iter()
        .flat_map(|&z| periods.iter().map(move |&t| ordinate(a, t, z)))
        .collect()
}

/// Fourier amplitude |A(f_k)| = h |Σ_n a_n e^{−i2πkn/N}| \[m/s\] at
/// f_k = k/(N h), k = 0 … N/2, with the record zero-padded to N = 2^p.
pub fn fourier_amplitude(a: &Accelerogram) -> Vec<(f64, f64)> {
    let n = a.values().len().next_power_of_two();
    let mut re = a.values().to_vec();
    re.resize(n, 0.0);
    let mut im = vec![0.0; n];
    // For real input the inverse transform is the conjugate of the forward
    // one: the same modulus.
    inverse_dft_unscaled(&mut re, &mut im);
    let h = a.dt();
    (0..=n / 2)
        .map(|k| (k as f64 / (n as f64 * h), h * re[k].hypot(im[k])))
        .collect()
}

/// `count` periods spaced evenly in log T from `first` to `last` \[s\].
pub fn log_periods(first: f64, last: f64, count: usize) -> Vec<f64> {
    let (l0, l1) = (first.ln(), last.ln());
    (0..count)
        .map(|i| (l0 + (l1 - l0) * i as f64 / (count.max(2) - 1) as f64).exp())
        .collect()
}

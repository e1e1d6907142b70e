//! Synthesised track profiles against their target spectra (issue 4): a
//! Welch estimate (direct DFT of Hann-windowed, half-overlapping segments —
//! independent of the FFT the synthesis uses) averaged per octave, and the
//! RMS against the integral of the spectrum.

use std::f64::consts::PI;

use railquake_rom::irregularity::{profile, synthesize, Component, Synthesis, TrackSpectrum};

/// One-sided Welch PSD in rad/m at the DFT bins k_lo..=k_hi of segments of
/// m samples: S(Ω_k) = 2 Δs |Σ w_j x_j e^{−iΩ_k s_j}|² / (2π Σ w_j²).
fn welch(x: &[f64], h: f64, m: usize, k_lo: usize, k_hi: usize) -> Vec<(f64, f64)> {
    let w: Vec<f64> = (0..m)
        .map(|j| 0.5 - 0.5 * (2.0 * PI * j as f64 / m as f64).cos())
        .collect();
    let w2: f64 = w.iter().map(|v| v * v).sum();
    let mut acc = vec![0.0; k_hi - k_lo + 1];
    let mut segments = 0;
    let mut start = 0;
    while start + m <= x.len() {
        for (slot, k) in acc.iter_mut().zip(k_lo..=k_hi) {
            let (mut re, mut im) = (0.0, 0.0);
            for j in 0..m {
                let (s, c) = (2.0 * PI * (k * j) as f64 / m as f64).sin_cos();
                let v = w[j] * x[start + j];
                re += v * c;
                im -= v * s;
            }
            *slot += 2.0 * h * (re * re + im * im) / (2.0 * PI * w2);
        }
        segments += 1;
        start += m / 2;
    }
    (k_lo..=k_hi)
        .zip(acc)
        .map(|(k, a)| (2.0 * PI * k as f64 / (m as f64 * h), a / segments as f64))
        .collect()
}

/// ∫ S dΩ over [a, b] by composite Simpson on a log grid.
fn integral(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let n = 20_000;
    let (la, lb) = (a.ln(), b.ln());
    let hh = (lb - la) / n as f64;
    let g = |u: f64| f(u.exp()) * u.exp();
    let mut s = g(la) + g(lb);
    for i in 1..n {
        s += g(la + i as f64 * hh) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * hh / 3.0
}

/// Per octave of wavelength from 2 m to 100 m (the last band 64–100 m), the
/// Welch estimate averaged over the band is within ±25 % of the target
/// averaged over the same bins: the acceptance bound. With random
/// phases and deterministic amplitudes, the estimate's scatter comes only
/// from window leakage and the interference of neighbouring components, a
/// few per cent over 63 segments (the 64–100 m band holds 2 bins); a wrong
/// amplitude factor (√2, 2π, one- against two-sided) is ≥ 41 %.
#[test]
fn welch_estimate_matches_the_target_per_octave() {
    let syn = Synthesis {
        s_start: 0.0,
        length: 16_384.0,
        spacing: 0.25,
        wavelengths: (1.0, 120.0),
        taper: 0.0,
        seed: 20261213,
    };
    let (m, h) = (2048usize, syn.spacing);
    let seg_len = m as f64 * h;
    let bands = [
        (2.0, 4.0),
        (4.0, 8.0),
        (8.0, 16.0),
        (16.0, 32.0),
        (32.0, 64.0),
        (64.0, 100.0),
    ];
    for spectrum in [TrackSpectrum::GermanLow, TrackSpectrum::GermanHigh] {
        for component in [
            Component::Vertical,
            Component::Alignment,
            Component::CrossLevel,
        ] {
            let x = profile(spectrum, component, &syn);
            let k_lo = (seg_len / 100.0).floor() as usize;
            let k_hi = (seg_len / 2.0).ceil() as usize;
            let est = welch(&x, h, m, k_lo, k_hi);
            for (short, long) in bands {
                let in_band: Vec<&(f64, f64)> = est
                    .iter()
                    .filter(|(w, _)| *w >= 2.0 * PI / long && *w < 2.0 * PI / short)
                    .collect();
                assert!(!in_band.is_empty());
                let mean_est = in_band.iter().map(|(_, p)| p).sum::<f64>() / in_band.len() as f64;
                let mean_target = in_band
                    .iter()
                    .map(|(w, _)| spectrum.psd(component, *w))
                    .sum::<f64>()
                    / in_band.len() as f64;
                let ratio = mean_est / mean_target;
                eprintln!("{spectrum:?} {component:?} {short}-{long} m: {} bins, estimate/target {ratio:.3}", in_band.len());
                assert!(
                    (ratio - 1.0).abs() <= 0.25,
                    "{spectrum:?} {component:?} {short}-{long} m: {ratio}"
                );
            }
        }
    }
}

/// RMS of the profile against √∫S dΩ over the synthesised band (1–120 m):
/// within 5 %. The profile covers a whole period, where its variance is
/// Σ S(Ω_k) ΔΩ exactly; that differs from the integral by the midpoint-rule
/// error (ΔΩ = 2π/16384 against a spectrum varying on the scale Ω_r = 0.02),
/// well under 1 %.
#[test]
fn rms_matches_the_integral_of_the_spectrum() {
    let syn = Synthesis {
        s_start: 0.0,
        length: 16_384.0 - 0.25,
        spacing: 0.25,
        wavelengths: (1.0, 120.0),
        taper: 0.0,
        seed: 7,
    };
    for spectrum in [
        TrackSpectrum::GermanLow,
        TrackSpectrum::GermanHigh,
        TrackSpectrum::Iso8608(2),
    ] {
        for component in [
            Component::Vertical,
            Component::Alignment,
            Component::CrossLevel,
        ] {
            let target =
                integral(|w| spectrum.psd(component, w), 2.0 * PI / 120.0, 2.0 * PI).sqrt();
            let x = profile(spectrum, component, &syn);
            let mean = x.iter().sum::<f64>() / x.len() as f64;
            let rms = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt();
            eprintln!("{spectrum:?} {component:?}: rms {rms:.4e}, target {target:.4e}");
            if target == 0.0 {
                assert_eq!(rms, 0.0);
            } else {
                assert!(
                    (rms / target - 1.0).abs() < 0.05,
                    "{spectrum:?} {component:?}: {rms} vs {target}"
                );
            }
        }
    }
}

/// Same seed, same bits; another seed, another profile; the ends fade to 0.
#[test]
fn profiles_are_reproducible_and_tapered() {
    let syn = Synthesis::for_bridge(320.0, 300.0, 42);
    let a = synthesize(TrackSpectrum::GermanLow, &syn);
    let b = synthesize(TrackSpectrum::GermanLow, &syn);
    assert_eq!(a, b);
    let c = synthesize(TrackSpectrum::GermanLow, &Synthesis { seed: 43, ..syn });
    assert_ne!(a.samples, c.samples);
    assert_eq!(a.samples.first(), Some(&[0.0; 3]));
    assert_eq!(a.samples.last(), Some(&[0.0; 3]));
    assert_eq!(a.samples.len(), 3681);
    assert_eq!(a.s_start, -300.0);
}

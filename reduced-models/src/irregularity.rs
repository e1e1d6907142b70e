//! Random track irregularities from power spectral densities (docs/reference-data.md),
//! synthesised by the spectral representation with seeded random phases.
//!
//! Spectra are one-sided in the angular wavenumber Ω \[rad/m\]: the variance
//! of the profile is ∫ S(Ω) dΩ over Ω > 0.
//! - German high-speed spectra (low and high interference):
//!   vertical S_v = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)), alignment S_a the same
//!   with A_a (m²/(rad/m)), cross level S_c = (A_v/b²) Ω_c² Ω² /
//!   ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²)) with b = 0.75 m. The 1/b² turns a
//!   rail's height into an angle: S_c is the spectrum of the roll angle
//!   Θ = (c/2)/b of the rail plane, c the height difference of the two rails
//!   (what the package stores: c = 2bΘ).
//! - ISO 8608 road classes: G_d(n) = G_d(n₀)(n/n₀)⁻², n = Ω/2π cycles/m,
//!   n₀ = 0.1, G_d(n₀) = 16e-6 · 4^k m³ for class A (k = 0) to H (k = 7);
//!   S(Ω) = G_d(Ω/2π)/2π. One profile for both wheel tracks (no alignment, no
//!   cross level).
//!
//! Synthesis: the spectral representation of [`crate::random`] over the
//! wavelength band, one SplitMix64 stream of the seed per component (the
//! same profile on every machine).

use std::f64::consts::PI;

use crate::package::TrackIrregularity;
use crate::random::{spectral_series, SeriesGrid, SplitMix64};

/// Ω_c, Ω_r, Ω_s of the German spectra \[rad/m\].
const GERMAN_OMEGA: [f64; 3] = [0.8246, 0.0206, 0.4380];
/// Half the distance between the rails in the cross-level spectrum \[m\].
const GERMAN_B: f64 = 0.75;

/// A track (or road) irregularity spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrackSpectrum {
    /// German high-speed, low interference: A_v 4.032e-7, A_a 2.119e-7 m·rad.
    GermanLow,
    /// German high-speed, high interference: A_v 1.080e-6, A_a 6.125e-7 m·rad.
    GermanHigh,
    /// ISO 8608 road class A (0) to H (7).
    Iso8608(u8),
}

/// Which profile of a track.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// Vertical profile z \[m\].
    Vertical,
    /// Alignment y \[m\].
    Alignment,
    /// Cross level as the roll angle of the rail plane \[rad\].
    CrossLevel,
}

impl TrackSpectrum {
    /// From `german-low`, `german-high` or `iso-a` … `iso-h`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "german-low" => Some(Self::GermanLow),
            "german-high" => Some(Self::GermanHigh),
            _ => {
                let class = name.strip_prefix("iso-")?;
                let c = class.chars().next()?.to_ascii_lowercase();
                (class.len() == 1 && ('a'..='h').contains(&c))
                    .then(|| Self::Iso8608(c as u8 - b'a'))
            }
        }
    }

    /// One-sided PSD of a component at Ω > 0 \[m²/(rad/m)\], or rad²/(rad/m)
    /// for the cross level.
    pub fn psd(&self, component: Component, omega: f64) -> f64 {
        let [wc, wr, ws] = GERMAN_OMEGA;
        let german = |av: f64, aa: f64| {
            let w2 = omega * omega;
            let base = wc * wc / ((w2 + wr * wr) * (w2 + wc * wc));
            match component {
                Component::Vertical => av * base,
                Component::Alignment => aa * base,
                Component::CrossLevel => av / (GERMAN_B * GERMAN_B) * base * w2 / (w2 + ws * ws),
            }
        };
        match *self {
            Self::GermanLow => german(4.032e-7, 2.119e-7),
            Self::GermanHigh => german(1.080e-6, 6.125e-7),
            Self::Iso8608(k) => match component {
                Component::Vertical => {
                    let gd0 = 16e-6 * 4f64.powi(i32::from(k));
                    let n = omega / (2.0 * PI);
                    gd0 * (n / 0.1).powi(-2) / (2.0 * PI)
                }
                _ => 0.0,
            },
        }
    }
}

/// Where and how finely a profile is synthesised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Synthesis {
    /// s of the first sample \[m\].
    pub s_start: f64,
    /// Length covered \[m\].
    pub length: f64,
    /// Sample spacing \[m\].
    pub spacing: f64,
    /// Shortest and longest wavelength kept \[m\].
    pub wavelengths: (f64, f64),
    /// Cosine fade-in and fade-out length at both ends \[m\] (the profile is
    /// zero outside the sampled range, so it starts and ends smoothly).
    pub taper: f64,
    /// Seed of the random phases.
    pub seed: u64,
}

impl Synthesis {
    /// The track of a bridge of `bridge_length` and `approach` metres on each
    /// side, sampled every 0.25 m over wavelengths 1–120 m (docs/reference-data.md), with a
    /// 20 m taper.
    pub fn for_bridge(bridge_length: f64, approach: f64, seed: u64) -> Self {
        Self {
            s_start: -approach,
            length: bridge_length + 2.0 * approach,
            spacing: 0.25,
            wavelengths: (1.0, 120.0),
            taper: 20.0,
            seed,
        }
    }
}

/// One component's profile at `n_out` samples (untapered), the phases drawn
/// from the seed's stream for that component.
pub fn profile(spectrum: TrackSpectrum, component: Component, syn: &Synthesis) -> Vec<f64> {
    let stream = match component {
        Component::Vertical => 1,
        Component::Alignment => 2,
        Component::CrossLevel => 3,
    };
    let grid = SeriesGrid {
        samples: (syn.length / syn.spacing).floor() as usize + 1,
        spacing: syn.spacing,
        // A period of at least the profile and eight of the longest wavelengths.
        min_period: syn.length.max(8.0 * syn.wavelengths.1),
        band: (2.0 * PI / syn.wavelengths.1, 2.0 * PI / syn.wavelengths.0),
    };
    let mut rng = SplitMix64::stream(syn.seed, stream);
    spectral_series(|omega| spectrum.psd(component, omega), &grid, &mut rng)
}

/// Cosine taper weight of sample j of n at spacing h over `taper` metres.
fn taper_weight(j: usize, n: usize, h: f64, taper: f64) -> f64 {
    let from_end = (j.min(n - 1 - j)) as f64 * h;
    if taper <= 0.0 || from_end >= taper {
        1.0
    } else {
        0.5 - 0.5 * (PI * from_end / taper).cos()
    }
}

/// The package's irregularity section: vertical profile, alignment and cross
/// level (c = 2bΘ, in m), tapered at both ends; no hunting.
pub fn synthesize(spectrum: TrackSpectrum, syn: &Synthesis) -> TrackIrregularity {
    let z = profile(spectrum, Component::Vertical, syn);
    let y = profile(spectrum, Component::Alignment, syn);
    let c = profile(spectrum, Component::CrossLevel, syn);
    let n = z.len();
    let samples = (0..n)
        .map(|j| {
            let w = taper_weight(j, n, syn.spacing, syn.taper);
            [w * z[j], w * y[j], w * 2.0 * GERMAN_B * c[j]]
        })
        .collect();
    TrackIrregularity {
        s_start: syn.s_start,
        spacing: syn.spacing,
        samples,
        hunting: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse() {
        assert_eq!(
            TrackSpectrum::parse("german-low"),
            Some(TrackSpectrum::GermanLow)
        );
        assert_eq!(
            TrackSpectrum::parse("iso-c"),
            Some(TrackSpectrum::Iso8608(2))
        );
        assert_eq!(TrackSpectrum::parse("iso-i"), None);
        assert_eq!(TrackSpectrum::parse("german"), None);
    }

    /// ISO 8608: S(2πn₀)·2π = G_d(n₀) = 16e-6·4^k, and the −2 slope.
    #[test]
    fn iso_8608_reproduces_its_definition() {
        let b = TrackSpectrum::Iso8608(1);
        let w0 = 2.0 * PI * 0.1;
        assert!((b.psd(Component::Vertical, w0) * 2.0 * PI / 64e-6 - 1.0).abs() < 1e-12);
        let ratio = b.psd(Component::Vertical, 2.0 * w0) / b.psd(Component::Vertical, w0);
        assert!((ratio - 0.25).abs() < 1e-12);
        assert_eq!(b.psd(Component::Alignment, w0), 0.0);
    }
}

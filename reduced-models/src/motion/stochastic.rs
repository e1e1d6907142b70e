//! Stochastic ground motion: filtered white noise in a time envelope, seeded.
//!
//! Stationary part, one-sided PSD in ω \[rad/s\] (variance ∫₀^∞ G dω):
//!   G(ω) = G₀ · H_KT(ω) · H_CP(ω),
//!   H_KT = (ω_g⁴ + 4ζ_g²ω_g²ω²) / ((ω_g² − ω²)² + 4ζ_g²ω_g²ω²)   (Kanai–Tajimi),
//!   H_CP = ω⁴ / ((ω_f² − ω²)² + 4ζ_f²ω_f²ω²)                      (Clough–Penzien),
//! the second factor only when a Clough–Penzien filter is given (it removes
//! the KT spectrum's finite displacement variance at ω → 0). For KT alone
//! ∫₀^∞ H_KT dω = π ω_g (1 + 4ζ_g²) / (4ζ_g).
//! Synthesis by [`crate::random::spectral_series`] up to the Nyquist
//! frequency, then multiplied by the envelope of Jennings, Housner & Tsai
//! (1968): (t/t₁)² before t₁, 1 up to t₂, e^{−c(t − t₂)} after; then scaled
//! to a PGA if one is asked for.

use std::f64::consts::PI;

use super::{Accelerogram, MotionError};
use crate::random::{spectral_series, SeriesGrid, SplitMix64};

/// Most samples a record may have (10⁸: 800 MB of f64).
const MAX_SAMPLES: usize = 100_000_000;

pub use railquake_core::stochastic::{Envelope, GroundFilter};

/// Refuses a filter whose frequencies or damping ratios are not positive
/// (the spectral synthesis takes any positive damping; the core's
/// time-domain generator needs it below 1).
fn check(filter: &GroundFilter) -> Result<(), MotionError> {
    let ok = |w: f64, z: f64| w.is_finite() && w > 0.0 && z.is_finite() && z > 0.0;
    if ok(filter.omega_g, filter.zeta_g) && filter.clough_penzien.is_none_or(|(w, z)| ok(w, z)) {
        Ok(())
    } else {
        Err(MotionError::BadParameter(format!(
            "filter frequencies and damping ratios must be positive (ω_g {}, ζ_g {}, Clough–Penzien {:?})",
            filter.omega_g, filter.zeta_g, filter.clough_penzien
        )))
    }
}

/// What to synthesise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StochasticMotion {
    /// Spectrum shape.
    pub filter: GroundFilter,
    /// Time envelope.
    pub envelope: Envelope,
    /// G₀ \[m²/s³\] (ignored when `pga` is given).
    pub g0: f64,
    /// Scale the result to this peak |a| \[m/s²\].
    pub pga: Option<f64>,
    /// Duration \[s\].
    pub duration: f64,
    /// Time step \[s\].
    pub dt: f64,
}

impl StochasticMotion {
    /// Component `component` of the record of `seed` (the same record on
    /// every machine; components of one seed are independent streams).
    pub fn generate(&self, seed: u64, component: u64) -> Result<Accelerogram, MotionError> {
        check(&self.filter)?;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let e = self.envelope;
        if !(positive(self.duration)
            && positive(self.dt)
            && positive(e.rise_end)
            && e.strong_end >= e.rise_end
            && e.decay.is_finite()
            && e.decay >= 0.0)
        {
            return Err(MotionError::BadParameter(format!(
                "duration {} s and step {} s must be positive, the envelope's rise end {} s positive and at most its strong end {} s, its decay {} 1/s at least 0",
                self.duration, self.dt, e.rise_end, e.strong_end, e.decay
            )));
        }
        let samples = self.duration / self.dt;
        if samples > MAX_SAMPLES as f64 {
            return Err(MotionError::BadParameter(format!(
                "{} s at {} s is {samples:.0} samples (at most {MAX_SAMPLES})",
                self.duration, self.dt
            )));
        }
        let samples = samples.round() as usize + 1;
        let grid = SeriesGrid {
            samples,
            spacing: self.dt,
            // Twice the record: a spectral line every π/duration.
            min_period: 2.0 * self.duration,
            band: (0.0, PI / self.dt),
        };
        let g0 = if self.pga.is_some() { 1.0 } else { self.g0 };
        let mut rng = SplitMix64::stream(seed, 0x6d6f_7469_6f6e ^ component);
        let series = spectral_series(|w| g0 * self.filter.shape(w), &grid, &mut rng);
        let values = series
            .iter()
            .enumerate()
            .map(|(i, x)| x * e.at(i as f64 * self.dt))
            .collect();
        let a = Accelerogram::new(self.dt, values)?;
        match self.pga {
            Some(target) => {
                let k = super::scale::factor_to_pga(&a, target)?;
                Ok(super::scale::scaled(&a, k))
            }
            None => Ok(a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over a whole period the synthesised KT series has the variance
    /// G₀ π ω_g (1 + 4ζ_g²)/(4ζ_g) less what lies above the Nyquist
    /// frequency, ∫_{ω_N}^∞ G ≈ G₀ 4ζ_g²ω_g²/ω_N (the tail's ω⁻² asymptote;
    /// its next term is O((ω_g/ω_N)²) of it, here 6e-4). Tolerance 1e-3: the
    /// Riemann sum's error at Δω = 6e-4 rad/s is far below that.
    #[test]
    fn kanai_tajimi_variance_matches_the_closed_form() {
        let filter = GroundFilter {
            omega_g: 5.0 * PI,
            zeta_g: 0.6,
            clough_penzien: None,
        };
        let (dt, n) = (0.005, 1usize << 21);
        let grid = SeriesGrid {
            samples: n,
            spacing: dt,
            min_period: n as f64 * dt,
            band: (0.0, PI / dt),
        };
        let x = spectral_series(|w| filter.shape(w), &grid, &mut SplitMix64(7));
        let var = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let (wg, z) = (filter.omega_g, filter.zeta_g);
        let total = PI * wg * (1.0 + 4.0 * z * z) / (4.0 * z);
        let tail = 4.0 * z * z * wg * wg / (PI / dt);
        let expected = total - tail;
        assert!(
            (var / expected - 1.0).abs() < 1e-3,
            "variance {var} vs {expected}"
        );
    }

    #[test]
    fn same_seed_same_record_and_pga_scaling() {
        let m = StochasticMotion {
            filter: GroundFilter::FIRM_SOIL,
            envelope: Envelope {
                rise_end: 2.0,
                strong_end: 10.0,
                decay: 0.3,
            },
            g0: 1.0,
            pga: Some(2.0),
            duration: 30.0,
            dt: 0.01,
        };
        let (a, b, c, d) = (
            m.generate(1, 0).unwrap(),
            m.generate(1, 0).unwrap(),
            m.generate(2, 0).unwrap(),
            m.generate(1, 1).unwrap(),
        );
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
        let peak = a.values().iter().fold(0.0f64, |p, v| p.max(v.abs()));
        assert!((peak - 2.0).abs() < 1e-12);
        assert_eq!(a.values()[0], 0.0);
    }
}

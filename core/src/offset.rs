//! Online removal of a stream's offset and drift, causal, per component
//! (docs/ground-motion-input.md): the baseline b is the running mean of the
//! samples so far until it spans the time constant τ = 1/(2π f_c) of the
//! corner f_c, and from then on the exponential mean of that time constant:
//!
//!   b_n = b_{n−1} + α_n (x_n − b_{n−1}),  α_n = max(1/n, α),
//!   α = 1 − e^{−Δt/τ},  y_n = x_n − b_n,
//!
//! with Δt the stream's sample interval. A constant offset is removed
//! exactly from the first sample on; after the warm-up (n ≥ 1/α) a step of
//! height h decays as h (1 − α)^k (h e^{−t/τ} in continuous time), and a
//! sine of frequency f passes the first-order high-pass with gain
//! |1 − α / (1 − (1 − α) e^{−iωΔt})| (≈ 1 − (f_c/f)²/2 for f_c ≪ f ≪ 1/Δt).
//! Configuration is validated before the first sample (the hot path never
//! checks it again).

/// Why an offset filter could not be configured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OffsetError {
    /// The corner is not a positive, finite frequency below the stream's
    /// Nyquist frequency \[Hz\].
    Corner(f64),
    /// The sample interval is not positive and finite \[s\].
    Interval(f64),
}

impl core::fmt::Display for OffsetError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            OffsetError::Corner(v) => write!(
                f,
                "offset corner {v} Hz is out of range (0 < f_c < half the sample rate)"
            ),
            OffsetError::Interval(v) => {
                write!(f, "sample interval {v} s is out of range (> 0 s)")
            }
        }
    }
}

/// The filter's configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OffsetConfig {
    /// Corner frequency f_c \[Hz\].
    pub corner_hz: f64,
    /// The stream's sample interval Δt \[s\].
    pub interval_s: f64,
}

impl OffsetConfig {
    /// The default corner \[Hz\]: 0.05 Hz, τ = 3.2 s (measured on the bundled
    /// records in docs/ground-motion-input.md).
    pub const DEFAULT_CORNER_HZ: f64 = 0.05;
}

/// The filter: configuration and the baseline it carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OffsetFilter {
    alpha: f64,
    baseline: [f64; 3],
    count: u64,
}

impl OffsetFilter {
    /// A filter for `cfg`, validated.
    pub fn new(cfg: OffsetConfig) -> Result<Self, OffsetError> {
        let OffsetConfig {
            corner_hz,
            interval_s,
        } = cfg;
        if !(interval_s.is_finite() && interval_s > 0.0) {
            return Err(OffsetError::Interval(interval_s));
        }
        if !(corner_hz.is_finite() && corner_hz > 0.0 && corner_hz < 0.5 / interval_s) {
            return Err(OffsetError::Corner(corner_hz));
        }
        let tau = 1.0 / (2.0 * core::f64::consts::PI * corner_hz);
        Ok(Self {
            alpha: 1.0 - libm::exp(-interval_s / tau),
            baseline: [0.0; 3],
            count: 0,
        })
    }

    /// The next sample with its baseline removed.
    pub fn apply(&mut self, a: [f64; 3]) -> [f64; 3] {
        self.count = self.count.saturating_add(1);
        let running = 1.0 / self.count as f64;
        let alpha = if running > self.alpha {
            running
        } else {
            self.alpha
        };
        let mut out = [0.0; 3];
        for ((o, b), x) in out.iter_mut().zip(self.baseline.iter_mut()).zip(a) {
            // A non-finite sample passes as it is (the intake refuses it)
            // and leaves the baseline as it was, so that one bad sample
            // does not spoil the rest of the stream.
            if x.is_finite() {
                *b += alpha * (x - *b);
                *o = x - *b;
            } else {
                *o = x;
            }
        }
        out
    }

    /// The baseline removed from the last sample.
    pub fn baseline(&self) -> [f64; 3] {
        self.baseline
    }

    /// Samples until the running mean gives way to the exponential one.
    pub fn warmup_samples(&self) -> u64 {
        libm::ceil(1.0 / self.alpha) as u64
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn filter(corner: f64, dt: f64) -> OffsetFilter {
        OffsetFilter::new(OffsetConfig {
            corner_hz: corner,
            interval_s: dt,
        })
        .unwrap()
    }

    /// A constant offset is removed from the first sample on (the running
    /// mean of a constant is the constant), to rounding.
    #[test]
    fn a_constant_offset_is_removed_at_once() {
        let mut f = filter(0.05, 0.01);
        for _ in 0..5000 {
            let y = f.apply([-0.043, 0.02, 9.81]);
            assert!(y.iter().all(|v| v.abs() < 1e-14), "{y:?}");
        }
    }

    /// After the warm-up, a step of height h decays as h (1 − α)^k: the
    /// closed form of the recursion, within rounding.
    #[test]
    fn a_step_decays_with_the_time_constant() {
        let (fc, dt) = (0.05, 0.01);
        let mut f = filter(fc, dt);
        let warm = f.warmup_samples() as usize + 10;
        for _ in 0..warm {
            f.apply([0.0; 3]);
        }
        let alpha = 1.0 - (-dt * 2.0 * core::f64::consts::PI * fc).exp();
        let h = 0.3;
        for k in 0..2000 {
            let y = f.apply([h, 0.0, 0.0])[0];
            let exact = h * (1.0 - alpha).powi(k + 1);
            assert!((y - exact).abs() < 1e-12, "{k}: {y} against {exact}");
        }
    }

    /// A sine of 1 Hz passes the 0.05 Hz corner with the discrete
    /// first-order high-pass gain |1 − α/(1 − (1 − α) e^{−iωΔt})| (the
    /// steady state, measured after 20 τ; the sampled peak of a sine at 200
    /// samples per period is within 1 − cos(π/200) = 1.2e-4 of its
    /// amplitude).
    #[test]
    fn a_sine_passes_with_the_high_pass_gain() {
        let (fc, dt, f_hz) = (0.05, 0.005, 1.0);
        let mut f = filter(fc, dt);
        let alpha = 1.0 - (-dt * 2.0 * core::f64::consts::PI * fc).exp();
        let w = 2.0 * core::f64::consts::PI * f_hz * dt;
        let (re, im) = (1.0 - (1.0 - alpha) * w.cos(), (1.0 - alpha) * w.sin());
        let (qr, qi) = (
            alpha * re / (re * re + im * im),
            -alpha * im / (re * re + im * im),
        );
        let gain = ((1.0 - qr).powi(2) + qi * qi).sqrt();
        let n = (20.0 / (2.0 * core::f64::consts::PI * fc) / dt) as usize;
        let mut peak: f64 = 0.0;
        for k in 0..n + 400 {
            let x = (w * k as f64).sin();
            let y = f.apply([x, 0.0, 0.0])[0];
            if k >= n {
                peak = peak.max(y.abs());
            }
        }
        assert!((peak - gain).abs() < 2e-4, "{peak} against {gain}");
        // 0.99797 here, a little below the continuous first-order
        // high-pass's f/√(f² + f_c²) = 0.99875: sampling at Δt adds about
        // ω²/2 to the pole's distance from the unit circle.
        assert!(gain < 1.0 && gain > 0.997, "{gain}");
    }

    /// A NaN sample passes through and leaves the baseline as it was: the
    /// samples after it are filtered as if it had not come.
    #[test]
    fn a_nan_sample_does_not_spoil_the_stream() {
        let (mut a, mut b) = (filter(0.05, 0.01), filter(0.05, 0.01));
        for k in 0..1000 {
            let x = [0.3 + 1e-3 * k as f64, 0.0, 0.0];
            if k == 500 {
                assert!(a.apply([f64::NAN, 0.0, 0.0])[0].is_nan());
            }
            assert_eq!(a.apply(x), b.apply(x));
        }
    }

    /// Corners and intervals out of range are refused by value.
    #[test]
    fn bad_configuration_is_refused() {
        let bad = |corner_hz, interval_s| {
            OffsetFilter::new(OffsetConfig {
                corner_hz,
                interval_s,
            })
            .err()
        };
        assert_eq!(bad(0.0, 0.01), Some(OffsetError::Corner(0.0)));
        assert_eq!(bad(60.0, 0.01), Some(OffsetError::Corner(60.0)));
        assert_eq!(bad(0.05, 0.0), Some(OffsetError::Interval(0.0)));
        assert!(bad(f64::NAN, 0.01).is_some());
    }
}

//! Stochastic ground motion in the time domain: filtered white noise in a
//! time envelope, seeded, sample by sample — no FFT and no allocation, so
//! that a trackside look-ahead can draw ground-motion continuations.
//!
//! Stationary part, one-sided PSD in ω \[rad/s\] (variance ∫₀^∞ G dω):
//!   G(ω) = G₀ · H_KT(ω) · H_CP(ω),
//!   H_KT = (ω_g⁴ + 4ζ_g²ω_g²ω²) / ((ω_g² − ω²)² + 4ζ_g²ω_g²ω²)   (Kanai–Tajimi),
//!   H_CP = ω⁴ / ((ω_f² − ω²)² + 4ζ_f²ω_f²ω²)                      (Clough–Penzien),
//! the second factor only when a Clough–Penzien filter is given. Realised
//! as white noise w (one-sided intensity G₀: samples of variance π G₀ / dt,
//! linear between samples) driving the ground oscillator
//! ẍ + 2ζ_gω_g ẋ + ω_g² x = −w, whose absolute acceleration
//! a_KT = −2ζ_gω_g ẋ − ω_g² x has the Kanai–Tajimi spectrum; a_KT drives
//! the Clough–Penzien oscillator ÿ + 2ζ_fω_f ẏ + ω_f² y = −a_KT, whose
//! relative acceleration ÿ is the output. Both oscillators step exactly for
//! the piecewise-linear input ([`SdofStep`]). The envelope is that of
//! Jennings, Housner & Tsai (1968): (t/t₁)² before t₁, 1 up to t₂,
//! e^{−c(t − t₂)} after.

use crate::triggers::SdofStep;

/// SplitMix64: a small, fast, seedable generator (the same numbers on every
/// machine).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// A uniform value in \[0, 1) with 53 random bits.
    pub fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The generator of stream `stream` of `seed` (independent streams of
    /// one seed for the components of one synthesis).
    pub fn stream(seed: u64, stream: u64) -> Self {
        Self(seed ^ stream.wrapping_mul(0xA076_1D64_78BD_642F))
    }

    /// A standard normal value (Box–Muller, one of the pair).
    pub fn next_normal(&mut self) -> f64 {
        // 1 − u lies in (0, 1]: its logarithm is finite.
        let u1 = 1.0 - self.next_unit();
        let u2 = self.next_unit();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * core::f64::consts::PI * u2)
    }
}

/// The filtered-white-noise spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundFilter {
    /// Ground frequency ω_g \[rad/s\].
    pub omega_g: f64,
    /// Ground damping ζ_g.
    pub zeta_g: f64,
    /// Clough–Penzien high-pass (ω_f \[rad/s\], ζ_f), or Kanai–Tajimi alone.
    pub clough_penzien: Option<(f64, f64)>,
}

impl GroundFilter {
    /// A firm-soil Clough–Penzien filter often used for strong motion:
    /// ω_g = 15.6 rad/s, ζ_g = 0.6, ω_f = 1.56 rad/s, ζ_f = 0.6.
    pub const FIRM_SOIL: Self = Self {
        omega_g: 15.6,
        zeta_g: 0.6,
        clough_penzien: Some((1.56, 0.6)),
    };

    /// G(ω)/G₀.
    pub fn shape(&self, omega: f64) -> f64 {
        let (wg2, w2) = (self.omega_g * self.omega_g, omega * omega);
        let cross = 4.0 * self.zeta_g * self.zeta_g * wg2 * w2;
        let kt = (wg2 * wg2 + cross) / ((wg2 - w2) * (wg2 - w2) + cross);
        let cp = self.clough_penzien.map_or(1.0, |(wf, zf)| {
            let wf2 = wf * wf;
            w2 * w2 / ((wf2 - w2) * (wf2 - w2) + 4.0 * zf * zf * wf2 * w2)
        });
        kt * cp
    }

    /// Frequencies positive and finite, damping ratios in (0, 1) (the
    /// oscillators are stepped as underdamped).
    pub fn is_valid(&self) -> bool {
        let ok = |w: f64, z: f64| w.is_finite() && w > 0.0 && z.is_finite() && z > 0.0 && z < 1.0;
        ok(self.omega_g, self.zeta_g) && self.clough_penzien.is_none_or(|(w, z)| ok(w, z))
    }
}

/// The time envelope (Jennings, Housner & Tsai 1968).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Envelope {
    /// End of the quadratic rise t₁ \[s\].
    pub rise_end: f64,
    /// End of the strong phase t₂ \[s\].
    pub strong_end: f64,
    /// Decay rate c \[1/s\].
    pub decay: f64,
}

impl Envelope {
    /// Its value at t (t from the start of the motion).
    pub fn at(&self, t: f64) -> f64 {
        if t < self.rise_end {
            let r = t / self.rise_end;
            r * r
        } else if t <= self.strong_end {
            1.0
        } else {
            libm::exp(-self.decay * (t - self.strong_end))
        }
    }
}

/// A filtered-white-noise generator, one sample per call.
#[derive(Clone, Debug)]
pub struct FilteredNoise {
    rng: SplitMix64,
    /// Standard deviation of the white-noise samples, √(π G₀ / dt).
    sigma: f64,
    ground: SdofStep,
    cp: Option<SdofStep>,
    filter: GroundFilter,
    x: [f64; 2],
    y: [f64; 2],
    w_prev: f64,
    a_prev: f64,
}

impl FilteredNoise {
    /// The generator of `filter` with white-noise intensity `g0` \[m²/s³\]
    /// at step `dt` \[s\], seeded with stream `stream` of `seed`; `None` for
    /// a filter that is not valid or a non-positive `g0` or `dt`.
    pub fn new(filter: GroundFilter, g0: f64, dt: f64, seed: u64, stream: u64) -> Option<Self> {
        if !(filter.is_valid() && g0.is_finite() && g0 > 0.0 && dt.is_finite() && dt > 0.0) {
            return None;
        }
        Some(Self {
            rng: SplitMix64::stream(seed, stream),
            sigma: libm::sqrt(core::f64::consts::PI * g0 / dt),
            ground: SdofStep::new(filter.omega_g, filter.zeta_g, dt),
            cp: filter.clough_penzien.map(|(w, z)| SdofStep::new(w, z, dt)),
            filter,
            x: [0.0; 2],
            y: [0.0; 2],
            w_prev: 0.0,
            a_prev: 0.0,
        })
    }

    /// The next stationary sample \[m/s²\] (the filters start at rest: allow
    /// a few times 1/(ζω) of run-in before the samples are stationary).
    pub fn next_stationary(&mut self) -> f64 {
        let w = self.sigma * self.rng.next_normal();
        self.x = self.ground.advance(self.x, self.w_prev, w);
        self.w_prev = w;
        let f = &self.filter;
        let a_kt = -2.0 * f.zeta_g * f.omega_g * self.x[1] - f.omega_g * f.omega_g * self.x[0];
        let out = match (self.cp, f.clough_penzien) {
            (Some(step), Some((wf, zf))) => {
                self.y = step.advance(self.y, self.a_prev, a_kt);
                -a_kt - 2.0 * zf * wf * self.y[1] - wf * wf * self.y[0]
            }
            _ => a_kt,
        };
        self.a_prev = a_kt;
        out
    }

    /// The ground oscillator's displacement x \[m·s²/s²\] after the last
    /// sample (its stationary variance is G₀ π / (4 ζ_g ω_g³)).
    pub fn ground_displacement(&self) -> f64 {
        self.x[0]
    }

    /// The next sample in the envelope: the stationary sample times the
    /// envelope's value at `t` (from the start of the motion).
    pub fn next_enveloped(&mut self, envelope: &Envelope, t: f64) -> f64 {
        envelope.at(t) * self.next_stationary()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use core::f64::consts::PI;

    /// Sample variance of `n` values after `run_in`, of the generator's
    /// output (`acc`) or its ground oscillator's displacement.
    fn variance(f: &mut FilteredNoise, run_in: usize, n: usize, acc: bool) -> f64 {
        for _ in 0..run_in {
            f.next_stationary();
        }
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let a = f.next_stationary();
            let v = if acc { a } else { f.ground_displacement() };
            s += v;
            s2 += v * v;
        }
        let m = s / n as f64;
        s2 / n as f64 - m * m
    }

    /// The white-noise intensity and the exact stepping, checked on the
    /// ground oscillator's displacement, whose one-sided PSD
    /// G₀ / |ω_g² − ω² + 2iζ_gω_gω|² integrates to G₀ π / (4ζ_g ω_g³). Its
    /// spectrum falls as ω⁻⁴, so what the sampling at dt = 5 ms cuts off is
    /// below 1e-4 of it. 4000 s of samples: the displacement's correlation
    /// time 1/(ζ_gω_g) = 0.11 s gives a relative standard error of the
    /// variance of about √(2 · 0.11 / 4000) = 0.7 %; 3 % is four of them.
    #[test]
    fn ground_displacement_has_the_closed_form_variance() {
        let filter = GroundFilter {
            clough_penzien: None,
            ..GroundFilter::FIRM_SOIL
        };
        let (g0, dt) = (0.01, 0.005);
        let mut f = FilteredNoise::new(filter, g0, dt, 7, 0).unwrap();
        let v = variance(&mut f, 2000, 800_000, false);
        let exact = g0 * PI / (4.0 * filter.zeta_g * filter.omega_g.powi(3));
        std::eprintln!("ground displacement variance {v:.6e}, closed form {exact:.6e}");
        assert!((v - exact).abs() < 0.03 * exact, "{v} {exact}");
    }

    /// The Clough–Penzien output's variance against the integral of its
    /// one-sided PSD G₀ H_KT H_CP (composite Simpson on 0–40 rad/s, where
    /// the input's linear interpolation between samples still passes it
    /// within 0.3 %; the tail beyond holds 2 % of the variance, included by
    /// the integral's upper part up to 400 rad/s with the interpolation's
    /// attenuation sinc⁴(ω dt/2) applied). Same statistics as above with a
    /// correlation time below 0.2 s: 4 % is four standard errors.
    #[test]
    fn clough_penzien_output_has_the_variance_of_its_spectrum() {
        let filter = GroundFilter::FIRM_SOIL;
        let (g0, dt) = (0.01, 0.005);
        let mut f = FilteredNoise::new(filter, g0, dt, 11, 3).unwrap();
        let v = variance(&mut f, 4000, 800_000, true);
        let n = 40_000;
        let (lo, hi) = (1e-6, 400.0);
        let h = (hi - lo) / n as f64;
        let g = |w: f64| {
            let x = 0.5 * w * dt;
            let sinc = libm::sin(x) / x;
            g0 * filter.shape(w) * sinc.powi(4)
        };
        let mut integral = g(lo) + g(hi);
        for k in 1..n {
            let w = lo + k as f64 * h;
            integral += if k % 2 == 1 { 4.0 } else { 2.0 } * g(w);
        }
        integral *= h / 3.0;
        std::eprintln!("Clough–Penzien variance {v:.6e}, spectrum's integral {integral:.6e}");
        assert!((v - integral).abs() < 0.04 * integral, "{v} {integral}");
    }

    /// The envelope scales the stationary samples: zero at the start, the
    /// stationary value in the strong phase; same seed, same samples.
    #[test]
    fn enveloped_samples_are_seeded_and_shaped() {
        let env = Envelope {
            rise_end: 2.0,
            strong_end: 10.0,
            decay: 0.3,
        };
        let mut a = FilteredNoise::new(GroundFilter::FIRM_SOIL, 0.01, 0.01, 5, 1).unwrap();
        let mut b = a.clone();
        assert_eq!(a.next_enveloped(&env, 0.0), 0.0);
        b.next_stationary();
        let (x, y) = (a.next_enveloped(&env, 5.0), b.next_stationary());
        assert_eq!(x.to_bits(), y.to_bits());
        assert!(FilteredNoise::new(GroundFilter::FIRM_SOIL, -1.0, 0.01, 5, 1).is_none());
    }
}

//! The ground-motion continuations of a look-ahead: what the ground may do
//! from now to the horizon, one member of the ensemble at a time.
//!
//! A member drawn from a forecast (docs/predictive.md):
//! - its PGA is a draw from the forecast's log-normal PGA,
//!   `median · exp(σ_ln · z)` with z standard normal, never below the PGA
//!   already measured (a continuation cannot undo what was recorded);
//! - its three components are independent filtered white noise (the
//!   generator's spectrum, [`GroundFilter`]) in one Jennings–Housner–Tsai
//!   envelope timed to the forecast: a quadratic rise of `rise` seconds
//!   ending at the S arrival, a plateau of half the strong-motion duration,
//!   then a decay to 10 % over the other half;
//! - the horizontals are scaled so that their vector peak over the whole
//!   envelope is the drawn PGA, the vertical so that its peak is
//!   `vertical_ratio` times it (the envelope drawn at most 60 s past the
//!   horizon), each component saturated at the sensor's full scale;
//! - it is spliced onto the record measured so far: the difference between
//!   the last measured sample and the member's value at that instant is
//!   added back with a cos² taper over `splice` seconds, so that the
//!   ground acceleration the engine sees is continuous at the fork;
//! - when the forecast gives spectral accelerations, the spectrum is
//!   matched to them ([`matched_to`]): the ground frequency ω_g is the one
//!   whose members' mean ln(PSA(T)/PGA) is nearest, in least squares over
//!   the forecast's periods, the forecast's own ln(PSA(T)/PGA). The fixed
//!   firm-soil spectrum gave PSA(1 s)/PGA ≈ 0.97 whatever the forecast,
//!   where the FEMA far-field records span 0.58–1.85.
//!
//! Axes are the track's (x along, y across, z up) \[m/s²\].

use railquake_core::forecast::{Forecast, LogNormal};
use railquake_core::stochastic::{Envelope, FilteredNoise, GroundFilter, SplitMix64};
use railquake_core::triggers::SdofStep;

/// How members are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemberShape {
    /// The filtered-white-noise spectrum.
    pub filter: GroundFilter,
    /// Rise of the envelope before the S arrival \[s\] (> 0).
    pub rise: f64,
    /// Vertical peak over horizontal PGA.
    pub vertical_ratio: f64,
    /// Sample interval of the members \[s\].
    pub dt: f64,
    /// Taper over which a member joins the measured record \[s\] (≥ 0).
    pub splice: f64,
    /// Generator run-in before the envelope starts \[s\]: the filters start
    /// at rest and need a few 1/(ζω) to become stationary.
    pub run_in: f64,
}

impl Default for MemberShape {
    /// Firm-soil Clough–Penzien spectrum, 2 s rise, vertical 2/3 of the
    /// horizontal (a common design ratio), 100 Hz samples (a strong-motion
    /// station's rate), a 0.5 s splice and 2 s of run-in (≥ 4/(ζ_g ω_g) =
    /// 0.43 s for the ground filter; 1/(ζ_f ω_f) = 1.1 s for the high-pass).
    fn default() -> Self {
        Self {
            filter: GroundFilter::FIRM_SOIL,
            rise: 2.0,
            vertical_ratio: 2.0 / 3.0,
            dt: 0.01,
            splice: 0.5,
            run_in: 2.0,
        }
    }
}

impl MemberShape {
    /// Every value finite and in range.
    pub fn is_valid(&self) -> bool {
        self.filter.is_valid()
            && [
                self.rise,
                self.vertical_ratio,
                self.dt,
                self.splice,
                self.run_in,
            ]
            .iter()
            .all(|v| v.is_finite())
            && self.rise > 0.0
            && self.dt > 0.0
            && self.vertical_ratio >= 0.0
            && self.splice >= 0.0
            && self.run_in >= 0.0
    }

    /// The envelope of a forecast, its time origin \[s\] on the stream's
    /// clock, and its end (where it has decayed to 1 %).
    fn envelope(&self, f: &Forecast) -> (Envelope, f64, f64) {
        let half = 0.5 * f.duration;
        let env = Envelope {
            rise_end: self.rise,
            strong_end: self.rise + half,
            decay: core::f64::consts::LN_10 / half,
        };
        let origin = f.s_arrival - self.rise;
        // exp(−c (t − t₂)) = 0.01 at t − t₂ = 2 ln 10 / c = 2 · half.
        (env, origin, origin + self.rise + 3.0 * half)
    }
}

/// How far past the horizon a member is drawn for its scaling \[s\].
const SCALING_BEYOND: f64 = 60.0;

/// Until when every member is the same \[s\]: before its envelope starts
/// (S arrival − rise) a member is the splice alone, so the look-ahead runs
/// that part once per action and forks the members from there. One and a
/// half generator steps are kept clear of the envelope's start, where a
/// member's interpolation begins to read its first non-zero sample.
pub fn shared_until(shape: &MemberShape, f: &Forecast) -> f64 {
    f.s_arrival - shape.rise - 1.5 * shape.dt
}

/// The end of a forecast's strong motion as the members see it: the S
/// arrival plus the forecast duration (plateau and decay to 10 %).
pub fn strong_motion_end(f: &Forecast) -> f64 {
    f.s_arrival + f.duration
}

/// Member `k` of the ensemble of `seed`: samples at `now + j·dt` (j ≥ 1) up
/// to `end`, spliced onto the last measured sample `last` (its value at
/// `now`). `measured_pga` is the horizontal PGA recorded so far \[m/s²\];
/// each component is saturated at `full_scale` \[m/s²\], as the sensor
/// would read a stronger draw (the engine refuses anything beyond it).
pub fn forecast_member(
    shape: &MemberShape,
    f: &Forecast,
    (now, last): (f64, [f64; 3]),
    end: f64,
    (measured_pga, full_scale): (f64, f64),
    (seed, k): (u64, u64),
) -> Vec<(f64, [f64; 3])> {
    let mut draw = SplitMix64::stream(seed, 4 * k + 3);
    let pga = (f.pga.median * f64::exp(f.pga.sigma_ln * draw.next_normal())).max(measured_pga);
    let (env, origin, env_end) = shape.envelope(f);
    let start = origin - shape.run_in;
    // The member is drawn over its whole envelope, but at most
    // SCALING_BEYOND past the horizon (a forecast of very long shaking is
    // scaled on that window).
    let drawn_end = env_end.min(end + SCALING_BEYOND).max(end);
    let n = ((drawn_end - start) / shape.dt).ceil().max(0.0) as usize + 1;
    // One generator per component, white-noise intensity 1 (scaled below).
    let mut raw = vec![[0.0f64; 3]; n];
    for (c, stream) in (0..3).zip(4 * k..) {
        let Some(mut gen) = FilteredNoise::new(shape.filter, 1.0, shape.dt, seed, stream) else {
            return Vec::new();
        };
        for (j, s) in raw.iter_mut().enumerate() {
            let tau = start + j as f64 * shape.dt - origin;
            let a = gen.next_stationary();
            s[c] = if tau < 0.0 { 0.0 } else { env.at(tau) * a };
        }
    }
    let h_peak = raw
        .iter()
        .map(|a| (a[0] * a[0] + a[1] * a[1]).sqrt())
        .fold(0.0, f64::max);
    let v_peak = raw.iter().map(|a| a[2].abs()).fold(0.0, f64::max);
    let h_scale = if h_peak > 0.0 { pga / h_peak } else { 0.0 };
    let v_scale = if v_peak > 0.0 {
        shape.vertical_ratio * pga / v_peak
    } else {
        0.0
    };
    let at = |t: f64| -> [f64; 3] {
        // Linear between the member's own samples.
        let x = ((t - start) / shape.dt).max(0.0);
        let j = (x as usize).min(n - 1);
        let (a0, a1) = (raw[j], raw[(j + 1).min(n - 1)]);
        let w = x - j as f64;
        let s = [h_scale, h_scale, v_scale];
        core::array::from_fn(|c| s[c] * (a0[c] + w * (a1[c] - a0[c])))
    };
    let at_now = at(now);
    let offset: [f64; 3] = core::array::from_fn(|c| last[c] - at_now[c]);
    let count = ((end - now) / shape.dt).floor().max(0.0) as usize;
    (1..=count)
        .map(|j| {
            let t = now + j as f64 * shape.dt;
            let w = splice_weight(t - now, shape.splice);
            let a = at(t);
            (
                t,
                core::array::from_fn(|c| (a[c] + w * offset[c]).clamp(-full_scale, full_scale)),
            )
        })
        .collect()
}

/// Candidate ground frequencies of the spectrum match: log-spaced from
/// [`MATCH_FROM_HZ`] to [`MATCH_TO_HZ`].
const MATCH_CANDIDATES: usize = 25;
/// Lowest candidate ground frequency \[Hz\].
const MATCH_FROM_HZ: f64 = 0.4;
/// Highest candidate ground frequency \[Hz\].
const MATCH_TO_HZ: f64 = 12.0;
/// Unscaled members drawn per candidate to estimate its mean ln ratio
/// (its standard error ≈ 0.3/√16 = 0.08).
const MATCH_DRAWS: u64 = 16;
/// Seed of the match's own members (not the ensemble's).
const MATCH_SEED: u64 = 0x5EC7_0A11;
/// Damping of a forecast's PSA.
const PSA_DAMPING: f64 = 0.05;

/// `shape` with its ground frequency matched to `f`'s spectral
/// accelerations (the high-pass and the damping kept); `shape` itself
/// when the forecast gives none. For each candidate ω_g, [`MATCH_DRAWS`]
/// members with σ = 0 give the mean of ln(PSA_y(T, 5 %)/PGA) at each of
/// the forecast's periods (PGA the horizontal vector peak, as members are
/// scaled); the candidate of least squared distance to the forecast's
/// ln(PSA/PGA) is taken. It draws 400 members of the envelope's length
/// (tens of milliseconds for ten seconds of strong motion, not yet
/// benched), counted in the look-ahead's budget.
pub fn matched_to(shape: &MemberShape, f: &Forecast) -> MemberShape {
    let targets: Vec<(f64, f64)> = f
        .psa
        .iter()
        .flatten()
        .map(|(t, p)| (*t, (p.median / f.pga.median).ln()))
        .collect();
    if targets.is_empty() {
        return *shape;
    }
    let still = Forecast {
        pga: LogNormal {
            median: f.pga.median,
            sigma_ln: 0.0,
        },
        ..*f
    };
    let (_, origin, env_end) = shape.envelope(f);
    let (lo, hi) = (MATCH_FROM_HZ.ln(), MATCH_TO_HZ.ln());
    let mut best: Option<(f64, GroundFilter)> = None;
    for i in 0..MATCH_CANDIDATES {
        let hz = (lo + (hi - lo) * i as f64 / (MATCH_CANDIDATES - 1) as f64).exp();
        let filter = GroundFilter {
            omega_g: 2.0 * core::f64::consts::PI * hz,
            ..shape.filter
        };
        let candidate = MemberShape { filter, ..*shape };
        let mut sums = vec![0.0; targets.len()];
        for k in 0..MATCH_DRAWS {
            let m = forecast_member(
                &candidate,
                &still,
                (origin - 1.0, [0.0; 3]),
                env_end,
                (0.0, f64::INFINITY),
                (MATCH_SEED, k),
            );
            let pga = m.iter().map(|(_, a)| a[0].hypot(a[1])).fold(0.0, f64::max);
            for (sum, (t, _)) in sums.iter_mut().zip(&targets) {
                let y = m.iter().map(|(_, a)| a[1]);
                *sum += (psa(y, shape.dt, *t, PSA_DAMPING) / pga).ln();
            }
        }
        let distance: f64 = sums
            .iter()
            .zip(&targets)
            .map(|(sum, (_, target))| (sum / MATCH_DRAWS as f64 - target).powi(2))
            .sum();
        if distance.is_finite() && best.is_none_or(|(d, _)| distance < d) {
            best = Some((distance, filter));
        }
    }
    best.map_or(*shape, |(_, filter)| MemberShape { filter, ..*shape })
}

/// PSA(T, ζ) of an acceleration series sampled at `dt` \[m/s²\]: ω² max|u|
/// of u'' + 2ζωu' + ω²u = −a from rest, exact for the series linear
/// between its samples (the first reached from 0 over one step).
pub fn psa(series: impl Iterator<Item = f64>, dt: f64, period: f64, zeta: f64) -> f64 {
    let omega = 2.0 * core::f64::consts::PI / period;
    let step = SdofStep::new(omega, zeta, dt);
    let (mut state, mut prev, mut peak) = ([0.0; 2], 0.0, 0.0f64);
    for a in series {
        state = step.advance(state, prev, a);
        prev = a;
        peak = peak.max(state[0].abs());
    }
    omega * omega * peak
}

/// The taper that joins a member to the measured record: cos²(πτ/(2T)) for
/// τ < T, 0 after (1 at the fork, 0 with zero slope at T).
pub fn splice_weight(tau: f64, length: f64) -> f64 {
    if tau >= length {
        0.0
    } else {
        let c = (core::f64::consts::FRAC_PI_2 * tau / length).cos();
        c * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railquake_core::forecast::LogNormal;

    fn forecast(sigma_ln: f64) -> Forecast {
        Forecast {
            issued: 0.0,
            origin_time: -5.0,
            s_arrival: 6.0,
            pga: LogNormal {
                median: 2.0,
                sigma_ln,
            },
            pgv: LogNormal {
                median: 0.2,
                sigma_ln,
            },
            psa: [None; 4],
            duration: 8.0,
        }
    }

    /// With σ = 0 every member's horizontal vector peak is the forecast
    /// median (the scaling is exact when the envelope lies inside the
    /// window), and its vertical peak is the vertical ratio times it; the
    /// first sample continues the measured one (the splice).
    #[test]
    fn members_are_scaled_to_the_forecast_and_spliced() {
        let shape = MemberShape::default();
        let f = forecast(0.0);
        let last = [0.3, -0.2, 0.1];
        for k in 0..4 {
            let m = forecast_member(&shape, &f, (0.0, last), 30.0, (0.0, f64::INFINITY), (7, k));
            let h = m
                .iter()
                .map(|(_, a)| (a[0] * a[0] + a[1] * a[1]).sqrt())
                .fold(0.0, f64::max);
            let v = m.iter().map(|(_, a)| a[2].abs()).fold(0.0, f64::max);
            // The splice adds < 0.4 m/s² in the first 0.5 s, before the
            // envelope starts (S arrival 6 s, rise 2 s): the peaks are the
            // scaled member's.
            assert!((h - 2.0).abs() < 1e-9, "member {k}: PGA {h}");
            assert!((v - 4.0 / 3.0).abs() < 1e-9, "member {k}: vertical {v}");
            // Before the envelope, the first sample is the last measured one
            // times the taper at one sample.
            let w = splice_weight(shape.dt, shape.splice);
            for (first, measured) in m[0].1.iter().zip(last) {
                assert!((first - w * measured).abs() < 1e-12);
            }
        }
    }

    /// The drawn PGA's logarithm has the forecast's median and σ: over 400
    /// members the sample mean of ln PGA is within 4 standard errors
    /// (4 · 0.5 / √400 = 0.1) of ln 2, and its standard deviation within
    /// 4 · σ/√(2n) = 0.07 of 0.5.
    #[test]
    fn drawn_pga_is_log_normal_with_the_forecast_sigma() {
        let shape = MemberShape {
            dt: 0.02,
            ..MemberShape::default()
        };
        let f = forecast(0.5);
        let ln: Vec<f64> = (0..400)
            .map(|k| {
                let m = forecast_member(
                    &shape,
                    &f,
                    (0.0, [0.0; 3]),
                    24.0,
                    (0.0, f64::INFINITY),
                    (11, k),
                );
                let h = m
                    .iter()
                    .map(|(_, a)| (a[0] * a[0] + a[1] * a[1]).sqrt())
                    .fold(0.0, f64::max);
                h.ln()
            })
            .collect();
        let n = ln.len() as f64;
        let mean = ln.iter().sum::<f64>() / n;
        let sd = (ln.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt();
        assert!((mean - 2.0f64.ln()).abs() < 0.1, "mean ln PGA {mean}");
        assert!((sd - 0.5).abs() < 0.07, "sd ln PGA {sd}");
    }

    /// Members agree to the bit before [`shared_until`] and differ after.
    #[test]
    fn members_share_their_part_before_the_envelope() {
        let shape = MemberShape::default();
        let f = forecast(0.3);
        let until = shared_until(&shape, &f);
        let a = forecast_member(
            &shape,
            &f,
            (0.0, [0.2, 0.1, 0.0]),
            20.0,
            (0.0, f64::INFINITY),
            (5, 0),
        );
        let b = forecast_member(
            &shape,
            &f,
            (0.0, [0.2, 0.1, 0.0]),
            20.0,
            (0.0, f64::INFINITY),
            (5, 1),
        );
        let before = a.iter().take_while(|s| s.0 < until).count();
        assert!(before > 300, "{before} shared samples");
        assert_eq!(a[..before], b[..before]);
        assert_ne!(a[before + 300..], b[before + 300..]);
    }

    /// PSA of a constant acceleration a₀ from rest (the classic step
    /// response): the peak displacement (a₀/ω²)(1 + e^{−ζπ/√(1−ζ²)}) at
    /// t = π/ω_d, so PSA = a₀(1 + e^{−ζπ/√(1−ζ²)}). The series reaches a₀
    /// over its first step instead of at once: at ω·dt = 6e-3 that moves
    /// the peak by O((ω dt)²) ≈ 4e-5, hence 1e-4.
    #[test]
    fn psa_of_a_step_is_the_closed_form() {
        let (dt, period, zeta, a0) = (0.001, 1.0, 0.05, 2.0);
        let series = std::iter::repeat_n(a0, 5000);
        let closed =
            a0 * (1.0 + (-zeta * core::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp());
        let got = psa(series, dt, period, zeta);
        assert!((got / closed - 1.0).abs() < 1e-4, "{got} against {closed}");
    }

    /// Members drawn for a forecast give its PSA(1 s)/PGA, not the fixed
    /// spectrum's 0.97: for targets 0.5 and 1.5 (the FEMA records' span)
    /// the median ratio of 64 members is within 0.25 in ln of the target.
    /// Argued: the candidates are 0.14 apart in ln ω_g, moving the ratio
    /// by up to ~0.1 (half a step: 0.05); the match's mean of 16 members
    /// has a standard error ≈ 0.08 and the test's median of 64 ≈ 0.05,
    /// three of each: 0.05 + 0.24 + 0.15 in the worst case, 0.25 at a
    /// quadrature sum. Without the match both targets miss by more (0.66
    /// and 0.44).
    #[test]
    fn members_match_the_forecast_spectrum() {
        let shape = MemberShape::default();
        for target in [0.5, 1.5] {
            let mut f = forecast(0.0);
            f.psa[0] = Some((
                1.0,
                LogNormal {
                    median: target * f.pga.median,
                    sigma_ln: 0.0,
                },
            ));
            let matched = matched_to(&shape, &f);
            let mut ln: Vec<f64> = (0..64)
                .map(|k| {
                    let m = forecast_member(
                        &matched,
                        &f,
                        (0.0, [0.0; 3]),
                        40.0,
                        (0.0, f64::INFINITY),
                        (21, k),
                    );
                    let pga = m.iter().map(|(_, a)| a[0].hypot(a[1])).fold(0.0, f64::max);
                    (psa(m.iter().map(|(_, a)| a[1]), shape.dt, 1.0, 0.05) / pga).ln()
                })
                .collect();
            ln.sort_by(f64::total_cmp);
            let median = 0.5 * (ln[31] + ln[32]);
            assert!(
                (median - target.ln()).abs() < 0.25,
                "target {target}: median ratio {} (ω_g {:.2} rad/s)",
                median.exp(),
                matched.filter.omega_g
            );
        }
        // No spectrum in the forecast: the shape is left alone.
        assert_eq!(matched_to(&shape, &forecast(0.3)), shape);
    }

    /// A member never has a PGA below what was already measured.
    #[test]
    fn measured_pga_floors_the_draw() {
        let shape = MemberShape::default();
        let m = forecast_member(
            &shape,
            &forecast(0.0),
            (0.0, [0.0; 3]),
            30.0,
            (3.0, f64::INFINITY),
            (1, 0),
        );
        let h = m
            .iter()
            .map(|(_, a)| (a[0] * a[0] + a[1] * a[1]).sqrt())
            .fold(0.0, f64::max);
        assert!((h - 3.0).abs() < 1e-9, "{h}");
    }
}

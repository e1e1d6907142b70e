//! Decision tables built from a campaign's truths (docs/decision-tables.md),
//! and their evaluation by record-wise cross-validation.
//!
//! Each case of the campaign is run continuing, then forked at
//! t_d = t₄₀ − L for every lead L, and every action's braking is applied
//! from t_d in the engine with the train's brake delay (the truths of
//! [`crate::predict`]). A bin gathers the cases of one speed, one position
//! class (the head before the bridge at t₄₀, or on it) and one lead; for
//! every action it holds a log-normal curve against the measure, fitted by
//! maximum likelihood:
//! - both θ and β when the bin's outcomes overlap;
//! - θ alone, with the action's β over all bins (or the continuing one's),
//!   when they are separated by the measure;
//! - when every outcome is alike (n cases, none dangerous), the curve whose
//!   P at the largest measure seen is 1 − 0.05^(1/n), the 95 % upper bound
//!   after none in n (and the mirror image when all are).
//!
//! Actions whose peaks are equal in every case of a bin are the same run
//! within the horizon: the table names the stronger one for both.
//!
//! The evaluation holds each record out in turn, builds the table from the
//! others, and scores the held-out cases under forecast errors
//! ln μ = ln IM + σ ε (ε standard normal, seeded by case and σ): the Brier
//! score of P(danger | continue) against the training set's base rate
//! (skill = 1 − BS/BS_ref), the reliability of P in ten bins, and the
//! decision the table takes against the truth of every action.

use railquake_core::decision_table::{
    choose, normal_cdf, Bin, Costs, Curve, Measure, Rule, Span, TableIdentity, ACTIONS,
};
use railquake_core::forecast::LogNormal;
use railquake_core::stochastic::SplitMix64;
use serde_json::{json, Value};

use crate::fragility::{self, Fragility, NoFit};
use crate::predict::{CaseResult, Position};
use crate::record::PERIODS;

/// One case at one lead: what a table is fitted on.
#[derive(Clone, Debug)]
pub struct TableCase {
    /// The record's index (the cross-validation's fold).
    pub record: usize,
    /// The case's index (its forecast errors' seed).
    pub case: usize,
    /// Train speed \[km/h\].
    pub speed_kmh: f64,
    /// Its position class at the first 40 gal.
    pub position: Position,
    /// The head's position relative to the bridge's start at t₄₀ \[m\].
    pub head_m: f64,
    /// The lead \[s\].
    pub lead_s: f64,
    /// PGA, then PSA at each of `record::PERIODS` \[g\].
    pub measures: [f64; 1 + PERIODS.len()],
    /// Each action's danger in truth.
    pub danger: [bool; 4],
    /// Whether the runs of each pair of actions (in the order of [`PAIRS`])
    /// had equal peaks: the same run within the horizon.
    pub equal: [bool; 6],
}

/// The pairs of actions (weaker, stronger) of [`TableCase::equal`].
pub const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// The candidate measures: PGA, then PSA(T) at each of `record::PERIODS`.
pub fn measures() -> [Measure; 1 + PERIODS.len()] {
    core::array::from_fn(|k| {
        if k == 0 {
            Measure::Pga
        } else {
            Measure::Psa(PERIODS[k - 1])
        }
    })
}

/// A measure's name: `pga` or `psa_0.5s`.
pub fn measure_name(m: Measure) -> String {
    match m {
        Measure::Pga => "pga".into(),
        Measure::Psa(t) => format!("psa_{t}s"),
    }
}

/// The table cases of evaluated campaign cases (a case without a 40 gal
/// has no lead and gives none). `record_of` gives a case's record index.
pub fn table_cases(
    results: &[CaseResult],
    record_of: impl Fn(&CaseResult) -> usize,
) -> Vec<TableCase> {
    let mut out = Vec::new();
    for r in results {
        let Some(head_m) = r.head_at_t40_m else {
            continue;
        };
        for l in &r.leads {
            let mut measures = [r.pga_g; 1 + PERIODS.len()];
            measures[1..].copy_from_slice(&r.lateral_psa_g);
            out.push(TableCase {
                record: record_of(r),
                case: r.case,
                speed_kmh: r.speed_kmh,
                position: if head_m < 0.0 {
                    Position::Approach
                } else {
                    Position::On
                },
                head_m,
                lead_s: l.lead_s,
                measures,
                danger: l.truth_danger,
                equal: PAIRS.map(|(a, b)| l.truth_peaks[a] == l.truth_peaks[b]),
            });
        }
    }
    out
}

/// Spans around sorted distinct values: halfway to each neighbour, and
/// as far beyond the ends as half the nearest spacing (10 % of the value,
/// at least 1, when there is one).
fn spans(values: &[f64]) -> Vec<Span> {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup();
    let n = v.len();
    (0..n)
        .map(|i| {
            let left = if i > 0 {
                0.5 * (v[i] - v[i - 1])
            } else if n > 1 {
                0.5 * (v[1] - v[0])
            } else {
                (0.1 * v[0].abs()).max(1.0)
            };
            let right = if i + 1 < n {
                0.5 * (v[i + 1] - v[i])
            } else if n > 1 {
                0.5 * (v[n - 1] - v[n - 2])
            } else {
                (0.1 * v[0].abs()).max(1.0)
            };
            Span {
                lo: v[i] - left,
                hi: v[i] + right,
            }
        })
        .collect()
}

/// The inverse of Φ, by bisection to 1e-12.
fn normal_quantile(p: f64) -> f64 {
    let (mut lo, mut hi) = (-40.0f64, 40.0f64);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if normal_cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Golden-section steps at most: 0.618^1600 shrinks any finite range of
/// doubles below 1e-10.
const GOLDEN_STEPS: usize = 1600;

/// The pooled β a bin's fit may fall back on: a pooled fit's β outside
/// these is not a spread of the data but a flat likelihood.
const POOLED_BETA: (f64, f64) = (0.05, 3.0);

/// θ by maximum likelihood with β fixed (the log-likelihood is concave in
/// ln θ), by golden-section search over the measures' range ± 6β.
fn fit_median(points: &[(f64, f64)], beta: f64) -> f64 {
    let ll = |m: f64| -> f64 {
        points
            .iter()
            .map(|&(x, y)| {
                let p = normal_cdf((x.ln() - m) / beta).clamp(1e-300, 1.0 - 1e-16);
                y * p.ln() + (1.0 - y) * (1.0 - p).ln()
            })
            .sum()
    };
    let (lo_x, hi_x) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0.ln()), b.max(p.0.ln()))
        });
    let (mut a, mut b) = (lo_x - 6.0 * beta, hi_x + 6.0 * beta);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    // To 1e-10 in ln θ, or as close as the doubles allow (a wide range's
    // ends may be farther apart than 1e-10 in their last bit):
    // r^GOLDEN_STEPS of any finite range is below that.
    for _ in 0..GOLDEN_STEPS {
        if b - a <= 1e-10 {
            break;
        }
        if ll(c) > ll(d) {
            b = d;
        } else {
            a = c;
        }
        c = b - r * (b - a);
        d = a + r * (b - a);
    }
    (0.5 * (a + b)).exp()
}

/// How a bin's curve was fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FitKind {
    /// θ and β by maximum likelihood.
    Free,
    /// θ by maximum likelihood with a pooled β (separated outcomes).
    PooledBeta,
    /// Every outcome alike: the 95 % bound at the edge of the data.
    Bound,
}

/// A curve for `points` (measure, danger): free, else with `beta`, else
/// the 95 % bound.
fn curve_for(points: &[(f64, f64)], beta: f64) -> (Curve, FitKind) {
    let weighted: Vec<(f64, f64, f64)> = points.iter().map(|&(x, y)| (x, y, 1.0)).collect();
    match fragility::fit(&weighted) {
        Ok(Fragility { median, beta }) if beta >= 0.05 => (Curve { median, beta }, FitKind::Free),
        Ok(_) | Err(NoFit::Separated) => (
            Curve {
                median: fit_median(points, beta),
                beta,
            },
            FitKind::PooledBeta,
        ),
        Err(NoFit::AllAlike) => {
            let n = points.len().max(1) as f64;
            let bound = 1.0 - 0.05f64.powf(1.0 / n);
            let z = normal_quantile(1.0 - bound);
            let any_danger = points.iter().any(|p| p.1 > 0.5);
            let median = if any_danger {
                let lo = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
                lo * (-beta * z).exp()
            } else {
                let hi = points.iter().map(|p| p.0).fold(0.0, f64::max);
                hi * (beta * z).exp()
            };
            (Curve { median, beta }, FitKind::Bound)
        }
    }
}

/// A table fitted on `cases` against measure `m` (its index in
/// [`measures`]), with each bin's fit kinds.
pub struct Fitted {
    /// The bins.
    pub bins: Vec<Bin>,
    /// Each bin's fit kind per action.
    pub kinds: Vec<[FitKind; 4]>,
    /// Each bin's case count.
    pub counts: Vec<usize>,
}

/// Fits a table on `cases` against measure `m`: one bin per speed,
/// position class and lead present.
pub fn fit_table(cases: &[TableCase], m: usize) -> Fitted {
    let speeds = distinct(cases.iter().map(|c| c.speed_kmh));
    let leads = distinct(cases.iter().map(|c| c.lead_s));
    let speed_spans = spans(&speeds);
    let lead_spans = spans(&leads);
    // The action's β over every case, else the continuing one's, else 0.5.
    let pooled: [Option<f64>; 4] = core::array::from_fn(|a| {
        let pts: Vec<(f64, f64, f64)> = cases
            .iter()
            .map(|c| (c.measures[m], f64::from(u8::from(c.danger[a])), 1.0))
            .collect();
        fragility::fit(&pts)
            .ok()
            .map(|f| f.beta)
            .filter(|b| (POOLED_BETA.0..=POOLED_BETA.1).contains(b))
    });
    let fallback_beta = |a: usize| pooled[a].or(pooled[0]).unwrap_or(0.5);
    let mut out = Fitted {
        bins: Vec::new(),
        kinds: Vec::new(),
        counts: Vec::new(),
    };
    for (si, &speed) in speeds.iter().enumerate() {
        for position in [Position::Approach, Position::On] {
            for (li, &lead) in leads.iter().enumerate() {
                let here: Vec<&TableCase> = cases
                    .iter()
                    .filter(|c| c.speed_kmh == speed && c.position == position && c.lead_s == lead)
                    .collect();
                if here.is_empty() {
                    continue;
                }
                let heads = here.iter().map(|c| c.head_m);
                let (lo, hi) = heads.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), h| {
                    (a.min(h), b.max(h))
                });
                let position_span = match position {
                    Position::Approach => Span { lo, hi: 0.0 },
                    Position::On => Span { lo: 0.0, hi },
                };
                let mut curves = [Curve {
                    median: 1.0,
                    beta: 1.0,
                }; 4];
                let mut kinds = [FitKind::Free; 4];
                for a in 0..4 {
                    let pts: Vec<(f64, f64)> = here
                        .iter()
                        .map(|c| (c.measures[m], f64::from(u8::from(c.danger[a]))))
                        .collect();
                    (curves[a], kinds[a]) = curve_for(&pts, fallback_beta(a));
                }
                out.bins.push(Bin {
                    speed: Span {
                        lo: speed_spans[si].lo / 3.6,
                        hi: speed_spans[si].hi / 3.6,
                    },
                    position: position_span,
                    lead: lead_spans[li],
                    curves,
                    same_as: same_runs(&here),
                });
                out.kinds.push(kinds);
                out.counts.push(here.len());
            }
        }
    }
    out
}

/// Sorted distinct values.
pub fn distinct(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Which action each is the same run as: a weaker action whose peaks equal
/// a stronger one's in every case of the bin is named as the stronger (the
/// strongest of those it equals).
fn same_runs(cases: &[&TableCase]) -> [u8; 4] {
    let mut same = [0u8, 1, 2, 3];
    let equal = |a: usize, b: usize| {
        let k = PAIRS.iter().position(|p| *p == (a, b)).unwrap_or(0);
        cases.iter().all(|c| c.equal[k])
    };
    for a in 0..3 {
        for b in (a + 1..4).rev() {
            if equal(a, b) && same[b] == b as u8 {
                same[a] = b as u8;
                break;
            }
        }
    }
    same
}

/// One scored forecast of a held-out case.
#[derive(Clone, Copy, Debug)]
pub struct Scored {
    /// The table case.
    pub index: usize,
    /// σ_ln of the forecast.
    pub sigma: f64,
    /// Each action's P.
    pub p: [f64; 4],
    /// The decision's action index.
    pub decided: usize,
    /// The training set's base rate of danger when continuing.
    pub base_rate: f64,
}

/// Forecast errors drawn for each held-out case and σ: the Brier score of
/// 22 records under one draw each moves by ±0.05 from seed to seed.
pub const DRAWS: usize = 16;

/// The forecast's median of case `c` under σ, draw `d`: its measure ×
/// exp(σ ε), ε from the case's, σ's and the draw's own stream (the same
/// for every measure).
pub fn forecast_of(
    c: &TableCase,
    m: usize,
    sigma: f64,
    seed: u64,
    (si, d): (usize, usize),
) -> LogNormal {
    let stream = ((c.case * 16 + si) * DRAWS + d) as u64;
    let eps = SplitMix64::stream(seed, stream).next_normal();
    LogNormal {
        median: c.measures[m] * (sigma * eps).exp(),
        sigma_ln: sigma,
    }
}

/// Record-wise cross-validation of the table against measure `m`: each
/// record held out, the table fitted on the others, its cases scored at
/// every σ under `rule`, [`DRAWS`] forecast errors each.
pub fn cross_validate(
    cases: &[TableCase],
    m: usize,
    sigmas: &[f64],
    (rule, seed): (Rule, u64),
) -> Vec<Scored> {
    let records = distinct(cases.iter().map(|c| c.record as f64));
    let mut out = Vec::new();
    for r in records {
        let r = r as usize;
        let train: Vec<TableCase> = cases.iter().filter(|c| c.record != r).cloned().collect();
        if train.is_empty() {
            continue;
        }
        let base_rate = train.iter().filter(|c| c.danger[0]).count() as f64 / train.len() as f64;
        let fitted = fit_table(&train, m);
        for (index, c) in cases.iter().enumerate().filter(|(_, c)| c.record == r) {
            let bin = fitted.bins.iter().find(|b| {
                b.speed.lo <= c.speed_kmh / 3.6
                    && c.speed_kmh / 3.6 <= b.speed.hi
                    && b.lead.lo <= c.lead_s
                    && c.lead_s <= b.lead.hi
                    && matches!(
                        (c.position, b.position.lo < 0.0),
                        (Position::Approach, true) | (Position::On, false)
                    )
            });
            let Some(bin) = bin else { continue };
            for (si, &sigma) in sigmas.iter().enumerate() {
                for draw in 0..DRAWS {
                    let f = forecast_of(c, m, sigma, seed, (si, draw));
                    let p = bin.curves.map(|k| k.probability(f));
                    let d = choose(p, bin.same_as, rule);
                    let decided = ACTIONS.iter().position(|a| *a == d.action).unwrap_or(3);
                    out.push(Scored {
                        index,
                        sigma,
                        p,
                        decided,
                        base_rate,
                    });
                }
            }
        }
    }
    out
}

/// Brier score of P(danger | continue), the base rate's, and the skill.
pub fn brier(cases: &[TableCase], scored: &[&Scored]) -> (f64, f64, f64) {
    let n = scored.len().max(1) as f64;
    let (mut bs, mut reference) = (0.0, 0.0);
    for s in scored {
        let y = f64::from(u8::from(cases[s.index].danger[0]));
        bs += (s.p[0] - y).powi(2);
        reference += (s.base_rate - y).powi(2);
    }
    let (bs, reference) = (bs / n, reference / n);
    (bs, reference, 1.0 - bs / reference)
}

/// Reliability of P(danger | continue) in ten equal bins of P: each bin's
/// mean P, observed frequency, count and the 95 % binomial band of the
/// frequency around the mean P (√(p(1−p)/n) × 1.96, n the bin's count
/// over [`DRAWS`]: a case's draws share its one outcome, so they are not
/// independent trials).
pub fn reliability(cases: &[TableCase], scored: &[&Scored]) -> Vec<Value> {
    (0..10)
        .filter_map(|k| {
            let lo = k as f64 / 10.0;
            let hi = lo + 0.1;
            let inside: Vec<&&Scored> = scored
                .iter()
                .filter(|s| s.p[0] >= lo && (s.p[0] < hi || (k == 9 && s.p[0] <= 1.0)))
                .collect();
            if inside.is_empty() {
                return None;
            }
            let n = inside.len() as f64;
            let mean_p = inside.iter().map(|s| s.p[0]).sum::<f64>() / n;
            let observed = inside.iter().filter(|s| cases[s.index].danger[0]).count() as f64 / n;
            let trials = (n / DRAWS as f64).max(1.0);
            let band = 1.96 * (mean_p * (1.0 - mean_p) / trials).sqrt();
            Some(json!({
                "p_from": lo, "p_to": hi, "mean_p": mean_p, "observed": observed,
                "count": inside.len(), "band": band,
                "within_band": (observed - mean_p).abs() <= band.max(0.5 / trials),
            }))
        })
        .collect()
}

/// The decisions' record against every action's truth: stops, unneeded
/// stops (continuing was safe), dangers after the decision, and among
/// those the ones some action would have averted — each counted in cases
/// (the scored forecasts' count over [`DRAWS`], so a case stopped in half
/// its draws counts one half).
pub fn decision_counts(cases: &[TableCase], scored: &[&Scored]) -> Value {
    let (mut stops, mut unneeded, mut dangers, mut avertable) = (0, 0, 0, 0);
    for s in scored {
        let c = &cases[s.index];
        let stop = s.decided >= 2;
        stops += usize::from(stop);
        unneeded += usize::from(stop && !c.danger[0]);
        if c.danger[s.decided] {
            dangers += 1;
            avertable += usize::from(c.danger.iter().any(|d| !d));
        }
    }
    let per_case = |n: usize| n as f64 / DRAWS as f64;
    json!({
        "cases": per_case(scored.len()),
        "stops": per_case(stops),
        "unnecessary_stops": per_case(unneeded),
        "dangers_after_decision": per_case(dangers),
        "avertable_dangers_missed": per_case(avertable),
    })
}

/// The 40 gal trigger on the same cases: it stops every one of them (each
/// reaches 40 gal); its stops and unneeded stops (continuing was safe).
pub fn legacy_counts(cases: &[TableCase], indices: &[usize]) -> Value {
    let mut once = indices.to_vec();
    once.sort_unstable();
    once.dedup();
    let unneeded = once.iter().filter(|i| !cases[**i].danger[0]).count();
    json!({"stops": once.len(), "unnecessary_stops": unneeded})
}

/// cases.csv: one row per case and lead, with its measures, truths and
/// which actions' runs were equal; [`read_cases_csv`] reads it back.
pub fn cases_csv(tc: &[TableCase]) -> String {
    let mut text = String::from("record,case,speed_kmh,position,head_m,lead_s,");
    text.push_str(
        &measures()
            .iter()
            .map(|m| format!("{}_g", measure_name(*m)))
            .collect::<Vec<_>>()
            .join(","),
    );
    text.push_str(",danger_continue,danger_caution,danger_service_brake,danger_emergency_brake");
    for (a, b) in PAIRS {
        text.push_str(&format!(",same_run_{a}_{b}"));
    }
    text.push('\n');
    for c in tc {
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            c.record,
            c.case,
            c.speed_kmh,
            c.position.name(),
            c.head_m,
            c.lead_s,
            c.measures.map(|v| v.to_string()).join(","),
            c.danger.map(|d| d.to_string()).join(","),
            c.equal.map(|d| d.to_string()).join(",")
        ));
    }
    text
}

/// Reads cases.csv back (a file without the same-run columns, from before
/// they were written, reads as no actions equal).
pub fn read_cases_csv(text: &str) -> anyhow::Result<Vec<TableCase>> {
    let n_m = 1 + PERIODS.len();
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let bad = || anyhow::anyhow!("cases.csv line {}: {line:?}", i + 2);
            anyhow::ensure!(f.len() >= 6 + n_m + 4, bad());
            let num = |k: usize| f[k].trim().parse::<f64>().map_err(|_| bad());
            let flag = |k: usize| match f.get(k).map(|s| s.trim()) {
                Some("true") => Ok(true),
                Some("false") | None => Ok(false),
                _ => Err(bad()),
            };
            let mut measures = [0.0; 1 + PERIODS.len()];
            for (k, m) in measures.iter_mut().enumerate() {
                *m = num(6 + k)?;
            }
            let d = 6 + n_m;
            Ok(TableCase {
                record: num(0)? as usize,
                case: num(1)? as usize,
                speed_kmh: num(2)?,
                position: Position::parse(f[3].trim())?,
                head_m: num(4)?,
                lead_s: num(5)?,
                measures,
                danger: [flag(d)?, flag(d + 1)?, flag(d + 2)?, flag(d + 3)?],
                equal: [
                    flag(d + 4)?,
                    flag(d + 5)?,
                    flag(d + 6)?,
                    flag(d + 7)?,
                    flag(d + 8)?,
                    flag(d + 9)?,
                ],
            })
        })
        .collect()
}

/// The table as JSON: its identity, measure and bins.
pub fn table_json(identity: &TableIdentity, measure: Measure, fitted: &Fitted) -> Value {
    let bins: Vec<Value> = fitted
        .bins
        .iter()
        .zip(&fitted.kinds)
        .zip(&fitted.counts)
        .map(|((b, kinds), n)| {
            json!({
                "speed_mps": [b.speed.lo, b.speed.hi],
                "position_m": [b.position.lo, b.position.hi],
                "lead_s": [b.lead.lo, b.lead.hi],
                "cases": n,
                "curves": b.curves.iter().zip(kinds).map(|(c, k)| json!({
                    "median": c.median, "beta": c.beta, "fit": format!("{k:?}"),
                })).collect::<Vec<_>>(),
                "same_as": b.same_as,
            })
        })
        .collect();
    json!({
        "bridge": identity.bridge.as_str(),
        "train": identity.train.as_str(),
        "package_crc": format!("{:08x}", identity.package_crc),
        "measure": measure_name(measure),
        "measure_unit": "g",
        "actions": ["continue", "caution", "service_brake", "emergency_brake"],
        "bins": bins,
    })
}

/// The least-cost rule at a cost ratio (an exceedance costs `ratio`
/// unneeded stops).
pub fn least_cost(ratio: f64) -> Rule {
    Rule::LeastCost(Costs::ratio(ratio))
}

/// The cross-validated skill of every measure (binned table and one pooled
/// curve), the best measure's reliability and decisions; returns the
/// evaluation and the best measure's index.
pub fn evaluate(
    tc: &[TableCase],
    sigmas: &[f64],
    cost_ratios: &[f64],
    seed: u64,
) -> (Value, usize) {
    let pooled = pooled(tc);
    let rule = least_cost(cost_ratios[0]);
    let skill_of = |cases: &[TableCase], m: usize| -> Vec<Value> {
        let scored = cross_validate(cases, m, sigmas, (rule, seed));
        sigmas
            .iter()
            .map(|&sigma| {
                let at: Vec<&Scored> = scored.iter().filter(|s| s.sigma == sigma).collect();
                let (bs, reference, skill) = brier(cases, &at);
                json!({"sigma_ln": sigma, "brier": bs, "brier_base_rate": reference, "skill": skill, "scored": at.len()})
            })
            .collect()
    };
    let mut per_measure = serde_json::Map::new();
    let mut best = (0, f64::NEG_INFINITY);
    for (k, m) in measures().iter().enumerate() {
        let binned = skill_of(tc, k);
        let mean: f64 = binned
            .iter()
            .filter_map(|v| v["skill"].as_f64())
            .sum::<f64>()
            / binned.len().max(1) as f64;
        if mean > best.1 {
            best = (k, mean);
        }
        per_measure.insert(
            measure_name(*m),
            json!({"binned": binned, "pooled_one_curve": skill_of(&pooled, k)}),
        );
    }
    let m = best.0;
    let mut decisions = Vec::new();
    let mut first_scored = Vec::new();
    for &ratio in cost_ratios {
        let scored = cross_validate(tc, m, sigmas, (least_cost(ratio), seed));
        for &sigma in sigmas {
            for &lead in &distinct(tc.iter().map(|c| c.lead_s)) {
                let at: Vec<&Scored> = scored
                    .iter()
                    .filter(|s| s.sigma == sigma && tc[s.index].lead_s == lead)
                    .collect();
                let indices: Vec<usize> = at.iter().map(|s| s.index).collect();
                let mut once = indices.clone();
                once.dedup();
                let dangers = once.iter().filter(|i| tc[**i].danger[0]).count();
                decisions.push(json!({
                    "cost_ratio": ratio, "sigma_ln": sigma, "lead_s": lead,
                    "table": decision_counts(tc, &at),
                    "legacy_40gal": legacy_counts(tc, &indices),
                    "dangers_continuing": dangers,
                }));
            }
        }
        if first_scored.is_empty() {
            first_scored = scored;
        }
    }
    // P does not depend on the rule: the first ratio's forecasts serve.
    let scored = first_scored;
    let reliability: Vec<Value> = sigmas
        .iter()
        .map(|&sigma| {
            let at: Vec<&Scored> = scored.iter().filter(|s| s.sigma == sigma).collect();
            json!({"sigma_ln": sigma, "bins": reliability(tc, &at)})
        })
        .collect();
    let value = json!({
        "measure": measure_name(measures()[m]),
        "measure_choice": "the measure of the highest cross-validated Brier skill of P(danger | continue), averaged over σ",
        "skill_by_measure": per_measure,
        "reliability": reliability,
        "decisions": decisions,
        "base_rate_continue": tc.iter().filter(|c| c.danger[0]).count() as f64 / tc.len() as f64,
        "definitions": {
            "skill": "1 − Brier / Brier of the training records' base rate, each record held out in turn (record-wise cross-validation)",
            "binned": "one curve per action, speed, position class (head before or on the bridge at the first 40 gal) and lead",
            "pooled_one_curve": "one curve per action over every case (the one-parameter baseline)",
            "unnecessary_stops": "the decision stops (service or emergency brake) although continuing was safe in truth",
            "avertable_dangers_missed": "the decided action exceeded a limit in truth although another action's run was safe",
        },
    });
    (value, m)
}

/// Every case in one bin: the one-curve baseline.
fn pooled(tc: &[TableCase]) -> Vec<TableCase> {
    tc.iter()
        .cloned()
        .map(|mut c| {
            c.speed_kmh = 1.0;
            c.lead_s = 0.0;
            c.position = Position::On;
            c.head_m = 0.0;
            c
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spans meet halfway between neighbours and reach half a spacing
    /// beyond the ends.
    #[test]
    fn spans_meet_halfway() {
        let s = spans(&[300.0, 160.0, 240.0, 160.0]);
        assert_eq!(s.len(), 3);
        assert_eq!((s[0].lo, s[0].hi), (120.0, 200.0));
        assert_eq!((s[1].lo, s[1].hi), (200.0, 270.0));
        assert_eq!((s[2].lo, s[2].hi), (270.0, 330.0));
    }

    /// With β fixed, the ML median of a sample symmetric in ln x is its
    /// centre: outcomes 0, 0, 1, 1 at 1, 2, 4, 8 (separated) give √8, the
    /// likelihood being symmetric about ln √8.
    /// Regression: a flat pooled fit gave a huge β, whose search range's
    /// ends are farther apart than 1e-10 in their last bit, and the
    /// golden-section search never ended. It ends now, and (the sample
    /// being symmetric about ln √8, so is the likelihood) near the centre:
    /// at β = 1e6 the log-likelihood changes by (Δ ln θ/β)² ≈ its own
    /// rounding (1e-15) only at |Δ ln θ| ≈ 0.03, hence 0.1.
    #[test]
    fn a_huge_beta_does_not_hang_the_median_search() {
        let pts = [(1.0, 0.0), (2.0, 0.0), (4.0, 1.0), (8.0, 1.0)];
        let m = fit_median(&pts, 1e6);
        assert!((m / 8f64.sqrt()).ln().abs() < 0.1, "{m}");
    }

    #[test]
    fn the_fixed_beta_median_of_a_symmetric_sample_is_its_centre() {
        let pts = [(1.0, 0.0), (2.0, 0.0), (4.0, 1.0), (8.0, 1.0)];
        let m = fit_median(&pts, 0.5);
        assert!((m / 8f64.sqrt() - 1.0).abs() < 1e-6, "{m}");
    }

    /// No danger in n cases: P at the largest measure is the 95 % upper
    /// bound 1 − 0.05^(1/n).
    #[test]
    fn all_safe_bins_get_the_upper_bound_at_their_edge() {
        let pts: Vec<(f64, f64)> = (1..=10).map(|k| (0.05 * k as f64, 0.0)).collect();
        let (c, kind) = curve_for(&pts, 0.4);
        assert_eq!(kind, FitKind::Bound);
        let p = c.probability(LogNormal {
            median: 0.5,
            sigma_ln: 0.0,
        });
        assert!((p - (1.0 - 0.05f64.powf(0.1))).abs() < 1e-9, "{p}");
    }

    /// The table file the builder writes reads back (runtime's reader)
    /// into the fitted table, its medians in m/s².
    #[test]
    fn a_written_table_reads_back_into_the_fitted_table() {
        let mut cases = Vec::new();
        for k in 0..40 {
            let x = 0.02 * (k + 1) as f64;
            let danger = [
                x > 0.3 + 0.1 * ((k * 7) % 5) as f64 / 5.0,
                x > 0.5,
                x > 0.6,
                x > 0.7,
            ];
            cases.push(TableCase {
                record: k % 4,
                case: k,
                speed_kmh: if k % 2 == 0 { 160.0 } else { 300.0 },
                position: Position::On,
                head_m: 10.0 * k as f64,
                lead_s: 5.0,
                measures: [x; 1 + PERIODS.len()],
                danger,
                equal: [false; 6],
            });
        }
        let fitted = fit_table(&cases, 0);
        let identity = TableIdentity::new("b", "t", 0xdead_beef).unwrap_or_else(|e| panic!("{e}"));
        let text = table_json(&identity, Measure::Pga, &fitted).to_string();
        let read = railquake_runtime::decision_table_file::parse(&text, "table.json")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(read.identity(), &identity);
        assert_eq!(read.bins().len(), fitted.bins.len());
        for (a, b) in read.bins().iter().zip(&fitted.bins) {
            for (ca, cb) in a.curves.iter().zip(b.curves) {
                assert!(
                    (ca.median / (cb.median * railquake_core::G) - 1.0).abs() < 1e-12
                        && (ca.beta / cb.beta - 1.0).abs() < 1e-12,
                    "{ca:?} {cb:?}"
                );
            }
            assert_eq!(
                (a.speed, a.position, a.lead, a.same_as),
                (b.speed, b.position, b.lead, b.same_as)
            );
        }
    }

    #[test]
    fn the_normal_quantile_inverts_phi() {
        for p in [0.01, 0.2, 0.5, 0.9, 0.999] {
            assert!((normal_cdf(normal_quantile(p)) - p).abs() < 1e-10);
        }
    }
}

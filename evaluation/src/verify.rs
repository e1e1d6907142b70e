//! The reduced model against the full-order model over a matrix of records
//! × speeds × PGA (docs/verification.md), with the same package (vehicles,
//! track input, limits) and the same samples for both, so that the
//! differences are the modal truncation's.
//!
//! Pass/fail per case: peak D, O and U within 5 % of the full model's, or
//! within 0.02 absolute where the full value is below 0.4; every observe
//! point's peak vertical and lateral deck displacement within 2 %; the
//! same maximum advisory. H/H_lim and car-body accelerations are reported
//! beside them. NRMSE of a history = RMS(reduced − full) / (max − min of
//! full).

use std::path::PathBuf;

use railquake_core::engine::{Engine, EngineConfig};
use railquake_core::package::{ModelPackage, LIMIT_NAMES};
use railquake_rom::full::modal_deck::ModalDeck;
use railquake_rom::full::FullModel;
use serde_json::{json, Value};

use crate::record::{ground_motion, read_samples, record_files, GroundMotion};
use crate::scenario::{self, Outcome, Scenario};
use crate::tolerance::{indicator_agrees, relative, DECK_REL};

/// One case's inputs.
pub struct Case {
    /// Index of its record.
    pub record: usize,
    /// Train speed \[km/h\].
    pub speed_kmh: f64,
    /// PGA \[g\].
    pub pga_g: f64,
}

/// The records (name, samples) named on the command line.
pub type Records = Vec<(String, Vec<railquake_core::records::Sample>)>;

/// What every case of a verification shares.
pub struct Matrix {
    /// The records.
    pub records: Records,
    /// The package's observe points (name, s).
    pub observe: Vec<(String, f64)>,
    /// Every record × speed × PGA.
    pub cases: Vec<Case>,
    /// The engine configuration both models run at.
    pub cfg: EngineConfig,
}

impl Matrix {
    /// The records of `record_paths` (files or directories), every record
    /// × speed \[km/h\] × PGA \[g\], the observe points and the
    /// configuration of the package `pkg`.
    pub fn new(
        record_paths: &[PathBuf],
        (speeds, pga): (&[f64], &[f64]),
        pkg: &ModelPackage<'_>,
    ) -> anyhow::Result<Self> {
        let files = record_files(record_paths)?;
        let records: Records = files
            .iter()
            .map(|f| Ok((f.display().to_string(), read_samples(f)?)))
            .collect::<anyhow::Result<_>>()?;
        let observe = (0..pkg.observe_count())
            .filter_map(|i| pkg.observe_point(i))
            .map(|(n, s)| (n.to_string(), s))
            .collect();
        let mut cases = Vec::new();
        for record in 0..records.len() {
            for &speed_kmh in speeds {
                for &pga_g in pga {
                    cases.push(Case {
                        record,
                        speed_kmh,
                        pga_g,
                    });
                }
            }
        }
        let cfg = EngineConfig::for_package(pkg);
        Ok(Self {
            records,
            observe,
            cases,
            cfg,
        })
    }
}

impl Case {
    /// The case's scenario: its record (its components mapped by `map`, the
    /// vertical `vertical_ratio` × the first when it has none) scaled to
    /// its PGA, the train at its speed, its middle at mid-bridge at the
    /// record's peak.
    pub fn scenario(
        &self,
        (map, vertical_ratio): ([Option<usize>; 3], f64),
        records: &Records,
        pkg: &ModelPackage<'_>,
        train: &railquake_rom::vehicle::Train,
        observe: &[(String, f64)],
    ) -> anyhow::Result<Scenario> {
        let ground: GroundMotion = ground_motion(
            &records[self.record].1,
            map,
            Some(self.pga_g),
            Some(vertical_ratio),
        )?;
        Scenario::new(
            &ground,
            (pkg.track_length(), train.length()),
            self.speed_kmh / 3.6,
            None,
            None,
            observe.to_vec(),
        )
    }
}

/// One case's results.
pub struct CaseResult {
    /// On the reduced model.
    pub reduced: Outcome,
    /// On the full model.
    pub full: Outcome,
}

/// The two models a verification runs each case on: the full-order model,
/// and the reduced one — the core engine on the package, or with a
/// mode-acceleration deck the modal bridge in the full model's coupled step.
pub struct Sides<'a> {
    /// The full-order bridge.
    pub bridge: &'a railquake_rom::bridge::BridgeModel,
    /// The reduced model's package.
    pub pkg: ModelPackage<'a>,
    /// The train's vehicle types, car by car.
    pub consist: &'a [&'a str],
    /// The engine configuration of both.
    pub cfg: EngineConfig,
    /// The mode-acceleration deck of the reduced side, if it is the rom's.
    pub deck: Option<ModalDeck>,
}

impl Sides<'_> {
    /// Runs the case's scenario on both sides.
    pub fn run(&self, sc: &Scenario) -> anyhow::Result<CaseResult> {
        let (pkg, cfg, consist) = (self.pkg, self.cfg, self.consist);
        let reduced = match &self.deck {
            Some(deck) => {
                let mut m =
                    FullModel::with_deck(self.bridge, pkg, consist, cfg, sc.start(), deck.clone())?;
                scenario::run(&mut m, sc, &cfg, |_| ())?
            }
            None => {
                let mut engine = Engine::new(pkg, consist, cfg, sc.start())
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                scenario::run(&mut engine, sc, &cfg, |_| ())?
            }
        };
        let mut full = FullModel::new(self.bridge, pkg, consist, cfg, sc.start())?;
        let full = scenario::run(&mut full, sc, &cfg, |_| ())?;
        Ok(CaseResult { reduced, full })
    }
}

/// The mode-acceleration deck of a global basis's `modes` at step `dt`.
pub fn mode_acceleration_deck(
    bridge: &railquake_rom::bridge::BridgeModel,
    modes: Option<&railquake_rom::bridge::modal::Modes>,
    dt: f64,
) -> anyhow::Result<ModalDeck> {
    let Some(modes) = modes else {
        anyhow::bail!(
            "--mode-acceleration corrects the truncation of a global basis: give --basis global"
        );
    };
    ModalDeck::new(bridge, modes, dt, true).map_err(|e| {
        anyhow::anyhow!(
            "the stiffness matrix is not positive definite (column {})",
            e.column
        )
    })
}

/// Every case compared: the reports in case order, the cases' results,
/// the index (into `results`) of the case of largest margin, and the
/// reduced and full wall times summed \[s\].
pub struct Compared {
    /// Each case's JSON report.
    pub reports: Vec<Value>,
    /// Each case's index and results.
    pub results: Vec<(usize, CaseResult)>,
    /// The worst case's position in `results`.
    pub worst: Option<usize>,
    /// Reduced and full wall time \[s\].
    pub wall_s: (f64, f64),
}

/// Compares each case's results; the first case that failed to run fails
/// the whole, named.
pub fn compare_all(
    cases: &[Case],
    records: &[(String, Vec<railquake_core::records::Sample>)],
    results: Vec<anyhow::Result<CaseResult>>,
    observe: &[(String, f64)],
) -> anyhow::Result<Compared> {
    let mut out = Compared {
        reports: Vec::new(),
        results: Vec::new(),
        worst: None,
        wall_s: (0.0, 0.0),
    };
    let mut worst_margin = f64::NEG_INFINITY;
    for (i, r) in results.into_iter().enumerate() {
        let case = &cases[i];
        let name = &records[case.record].0;
        let res = r.map_err(|e| {
            anyhow::anyhow!(
                "case {name} at {} km/h, {} g: {e:#}",
                case.speed_kmh,
                case.pga_g
            )
        })?;
        let (report, _, margin) = compare(case, name, &res, observe);
        out.wall_s.0 += res.reduced.wall;
        out.wall_s.1 += res.full.wall;
        if out.worst.is_none() || margin > worst_margin {
            worst_margin = margin;
            out.worst = Some(out.results.len());
        }
        out.reports.push(report);
        out.results.push((i, res));
    }
    Ok(out)
}

/// NRMSE of two histories sampled alike.
fn nrmse(r: impl Iterator<Item = f64>, f: &[f64]) -> f64 {
    let (lo, hi) = f
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let (mut sum, mut n) = (0.0, 0usize);
    for (a, b) in r.zip(f) {
        sum += (a - b) * (a - b);
        n += 1;
    }
    if n == 0 || hi <= lo {
        return 0.0;
    }
    (sum / n as f64).sqrt() / (hi - lo)
}

/// The comparison of one case, as JSON, with its pass flag and its worst
/// margin (largest error over its tolerance).
pub fn compare(
    case: &Case,
    record: &str,
    res: &CaseResult,
    observe: &[(String, f64)],
) -> (Value, bool, f64) {
    let (r, f) = (peak_values(&res.reduced), peak_values(&res.full));
    let mut failures = Vec::new();
    let mut margin: f64 = 0.0;
    let mut errors = serde_json::Map::new();
    for k in 0..6 {
        errors.insert(
            PEAK_NAMES[k].into(),
            json!({"relative": relative(r[k], f[k]), "absolute": r[k] - f[k]}),
        );
        if k < 3 {
            let (ok, m) = indicator_agrees(r[k], f[k]);
            margin = margin.max(m);
            if !ok {
                failures.push(format!(
                    "{}: reduced {:.4} full {:.4}",
                    PEAK_NAMES[k], r[k], f[k]
                ));
            }
        }
    }
    let mut deck = serde_json::Map::new();
    for (i, (name, _)) in observe.iter().enumerate() {
        let (pr, pf) = (res.reduced.observe_peaks[i], res.full.observe_peaks[i]);
        let (ez, ey) = (relative(pr[0], pf[0]), relative(pr[1], pf[1]));
        for (what, e) in [("disp_z", ez), ("disp_y", ey)] {
            margin = margin.max(e.abs() / DECK_REL);
            if e.abs() > DECK_REL {
                failures.push(format!("{name} peak {what}: {:+.2} %", 100.0 * e));
            }
        }
        deck.insert(
            name.clone(),
            json!({"peak_disp_z": ez, "peak_disp_y": ey, "peak_acc_z": relative(pr[2], pf[2])}),
        );
    }
    let (ar, af) = (res.reduced.max_level(), res.full.max_level());
    if ar != af {
        failures.push(format!(
            "max advisory: reduced {} full {}",
            ar.name(),
            af.name()
        ));
        margin = margin.max(f64::INFINITY);
    }
    let mut series = serde_json::Map::new();
    for (k, name) in PEAK_NAMES.iter().enumerate() {
        let full: Vec<f64> = res.full.rows.iter().map(|x| x.worst[k]).collect();
        series.insert(
            (*name).into(),
            json!(nrmse(res.reduced.rows.iter().map(|x| x.worst[k]), &full)),
        );
    }
    for (i, (name, _)) in observe.iter().enumerate() {
        for (c, what) in [(0, "disp_z"), (1, "disp_y")] {
            let full: Vec<f64> = res.full.rows.iter().map(|x| x.observe[i][c]).collect();
            series.insert(
                format!("{name}_{what}"),
                json!(nrmse(
                    res.reduced.rows.iter().map(|x| x.observe[i][c]),
                    &full
                )),
            );
        }
    }
    let side = |o: &Outcome, p: &[f64; 6]| {
        let mut obs = serde_json::Map::new();
        for (i, (name, _)) in observe.iter().enumerate() {
            let q = o.observe_peaks[i];
            obs.insert(
                name.clone(),
                json!({"peak_disp_z": q[0], "peak_disp_y": q[1], "peak_acc_z": q[2]}),
            );
        }
        let mut v = json!({
            "max_advisory": o.max_level().name(),
            "observations": obs,
            "wall_time_s": o.wall,
            "mean_coupling_iterations": o.mean_iterations,
        });
        for k in 0..6 {
            v[format!("peak_{}", PEAK_NAMES[k])] = json!(p[k]);
        }
        v
    };
    let pass = failures.is_empty();
    (
        json!({
            "record": record,
            "speed_kmh": case.speed_kmh,
            "pga_g": case.pga_g,
            "reduced": side(&res.reduced, &r),
            "full": side(&res.full, &f),
            "errors": {"peaks": errors, "deck": deck, "nrmse": series},
            "pass": pass,
            "failures": failures,
        }),
        pass,
        margin,
    )
}

/// The six instantaneous indicators, in the order of [`peak_values`] and
/// `Limits::values`: the first six of the package's limit names.
pub const PEAK_NAMES: [&str; 6] = [
    LIMIT_NAMES[0],
    LIMIT_NAMES[1],
    LIMIT_NAMES[2],
    LIMIT_NAMES[3],
    LIMIT_NAMES[4],
    LIMIT_NAMES[5],
];

/// A case's peak of each indicator.
pub fn peak_values(o: &Outcome) -> [f64; 6] {
    o.peaks.values()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// NRMSE by its definition: 0 for the same history, c/(max − min) for
    /// one offset by c, and 0 (not NaN) for a flat or empty reference.
    #[test]
    fn nrmse_is_the_rms_difference_over_the_reference_range() {
        let f: Vec<f64> = (0..100).map(|i| (i as f64 * 0.1).sin()).collect();
        assert_eq!(nrmse(f.iter().copied(), &f), 0.0);
        let (lo, hi) = f
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let shifted = nrmse(f.iter().map(|v| v + 0.05), &f);
        assert!((shifted - 0.05 / (hi - lo)).abs() < 1e-12, "{shifted}");
        assert_eq!(nrmse([1.0, 2.0].into_iter(), &[3.0, 3.0]), 0.0);
        assert_eq!(nrmse(std::iter::empty(), &[]), 0.0);
    }
}

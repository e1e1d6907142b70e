//! `railquake verify` (README, "CLI"): the reduced model against the full-order
//! model over a matrix of records × speeds × PGA, with the same package
//! (vehicles, track input, limits) and the same samples for both, so that
//! the differences are the modal truncation's.
//!
//! Pass/fail per case: peak D, O and U within 5 % of the full
//! model's, or within 0.02 absolute where the full value is below 0.4; every
//! observe point's peak vertical and lateral deck displacement within 2 %;
//! the same maximum advisory. H/H_lim and car-body accelerations are reported
//! beside them. NRMSE of a history = RMS(reduced − full) / (max − min of full).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use railquake_core::engine::{Engine, EngineConfig};
use railquake_core::package::{Limits, ModelPackage};
use railquake_rom::full::modal_deck::ModalDeck;
use railquake_rom::full::FullModel;
use serde_json::{json, Value};

use super::contact_summary::ContactMode;
use super::matrix::{peak_values, run_parallel, MatrixArgs, ReducedModel, PEAK_NAMES};
use crate::plot::{limit_line, Figure, Mark, Panel, Series, PALETTE};
use railquake_eval::record::record_files;
use railquake_eval::record::{ground_motion, parse_components, read_samples, GroundMotion};
use railquake_eval::scenario::{self, Outcome, Scenario};
use railquake_eval::tolerance::{
    indicator_agrees, relative, DECK_REL, INDICATOR_ABS, INDICATOR_ABS_BELOW, INDICATOR_REL,
};

/// The options of `verify`.
#[derive(Debug, clap::Args)]
pub struct VerifyArgs {
    /// The model, records, speeds and PGA levels.
    #[command(flatten)]
    pub matrix: MatrixArgs,
    /// Component map of the records.
    #[arg(long, default_value = "h1=y,h2=x")]
    pub components: String,
    /// Print the JSON report on stdout.
    #[arg(long)]
    pub json: bool,
    /// Directory for report.json and the plots.
    #[arg(long, default_value = "out/verify")]
    pub out: PathBuf,
    /// Reduced side: the modal bridge with the mode-acceleration (static)
    /// correction of the truncated modes, run in the full model's coupled
    /// step (rom), instead of the core engine.
    #[arg(long)]
    pub mode_acceleration: bool,
    /// The full model's wheel–rail contact: `linked` measures the modal
    /// truncation; `nonlinear` measures where the linear reduced model's
    /// indicators part from free wheelsets on Hertz and creep contact.
    #[arg(long, value_enum, default_value_t = ContactMode::Linked)]
    pub contact: ContactMode,
    /// The contact file for `--contact nonlinear` (default: the bundled one).
    #[arg(long)]
    pub contact_model: Option<PathBuf>,
}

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
    /// The records, observe points, cases and configuration of `args` on
    /// the package `pkg`.
    pub fn new(args: &VerifyArgs, pkg: &ModelPackage<'_>) -> anyhow::Result<Self> {
        let m = &args.matrix;
        let files = record_files(&m.records)?;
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
            for &speed_kmh in &m.speeds {
                for &pga_g in &m.pga {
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
    /// The case's scenario: its record scaled to its PGA, the train at its
    /// speed, its middle at mid-bridge at the record's peak.
    pub fn scenario(
        &self,
        args: &VerifyArgs,
        records: &Records,
        pkg: &ModelPackage<'_>,
        train: &railquake_rom::vehicle::Train,
        observe: &[(String, f64)],
    ) -> anyhow::Result<Scenario> {
        let map = parse_components(&args.components)?;
        let ground: GroundMotion = ground_motion(
            &records[self.record].1,
            map,
            Some(self.pga_g),
            Some(args.matrix.vertical_ratio),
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
struct CaseResult {
    reduced: Outcome,
    full: Outcome,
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
fn compare(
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

/// Runs the command.
pub fn run(args: &VerifyArgs) -> anyhow::Result<()> {
    let m = &args.matrix;
    let (bridge_path, train_path) = m.checked()?;
    let model = m.reduced_model()?;
    let ReducedModel {
        train,
        bridge,
        modes,
        ..
    } = &model;
    let consist = train.consist();
    let modal_deck = if args.mode_acceleration {
        let Some(modes) = modes else {
            anyhow::bail!(
                "--mode-acceleration corrects the truncation of a global basis: give --basis global"
            );
        };
        let deck = ModalDeck::new(bridge, modes, m.dt, true).map_err(|e| {
            anyhow::anyhow!(
                "the stiffness matrix is not positive definite (column {})",
                e.column
            )
        })?;
        Some(deck)
    } else {
        None
    };
    let pkg = model.package()?;
    let Matrix {
        records,
        observe,
        cases,
        cfg,
    } = Matrix::new(args, &pkg)?;
    let run_case = |case: &Case| -> anyhow::Result<CaseResult> {
        let sc = case.scenario(args, &records, &pkg, train, &observe)?;
        let reduced = match &modal_deck {
            Some(deck) => {
                let mut m =
                    FullModel::with_deck(bridge, pkg, &consist, cfg, sc.start(), deck.clone())?;
                scenario::run(&mut m, &sc, &cfg, |_| ())?
            }
            None => {
                let mut engine = Engine::new(pkg, &consist, cfg, sc.start())
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                scenario::run(&mut engine, &sc, &cfg, |_| ())?
            }
        };
        let mut full = FullModel::new(bridge, pkg, &consist, cfg, sc.start())?;
        let full = scenario::run(&mut full, &sc, &cfg, |_| ())?;
        Ok(CaseResult { reduced, full })
    };
    let results = run_parallel(&cases, m.jobs, run_case);
    let mut reports = Vec::new();
    let mut worst: Option<(f64, usize)> = None;
    let (mut wall_r, mut wall_f) = (0.0, 0.0);
    let mut done: Vec<(usize, CaseResult)> = Vec::new();
    for (i, r) in results.into_iter().enumerate() {
        let case = &cases[i];
        let name = &records[case.record].0;
        let res = match r {
            Ok(res) => res,
            Err(e) => bail!(
                "case {name} at {} km/h, {} g: {e:#}",
                case.speed_kmh,
                case.pga_g
            ),
        };
        let (report, _, margin) = compare(case, name, &res, &observe);
        wall_r += res.reduced.wall;
        wall_f += res.full.wall;
        if worst.is_none_or(|(m, _)| margin > m) {
            worst = Some((margin, done.len()));
        }
        reports.push(report);
        done.push((i, res));
    }
    let all_pass = reports.iter().all(|r| r["pass"] == json!(true));
    let mut report = json!({
        "all_pass": all_pass,
        "bridge": bridge_path.display().to_string(),
        "train": train_path.display().to_string(),
        "reduced_model": if args.mode_acceleration { "modal, mode-acceleration correction (rom)" } else { "core engine" },
        "dt": m.dt,
        "track": m.track.label(),
        "tolerances": {
            "indicator_relative": INDICATOR_REL, "indicator_absolute": INDICATOR_ABS,
            "indicator_absolute_below": INDICATOR_ABS_BELOW, "deck_displacement_relative": DECK_REL,
            "max_advisory": "equal",
        },
        "timing": {"reduced_wall_s": wall_r, "full_wall_s": wall_f,
                   "full_over_reduced": if wall_r > 0.0 { wall_f / wall_r } else { f64::NAN }},
        "cases": reports,
    });
    super::basis::add_fields(&mut report, &pkg);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    std::fs::write(
        args.out.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )
    .with_context(|| format!("cannot write {}", args.out.join("report.json").display()))?;
    if let Some((_, k)) = worst {
        let (i, res) = &done[k];
        let case = &cases[*i];
        let title = format!(
            "worst case: {} at {} km/h, {} g",
            Path::new(&records[case.record].0)
                .file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
            case.speed_kmh,
            case.pga_g
        );
        plot_case(
            &title,
            res,
            &observe,
            &pkg.limits(),
            &args.out.join("worst_case.png"),
        )?;
    }
    plot_scatter(
        &done.iter().map(|(_, r)| r).collect::<Vec<_>>(),
        &observe,
        &args.out.join("peaks_scatter.png"),
    )?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    eprintln!(
        "wrote {}/report.json, worst_case.png, peaks_scatter.png",
        args.out.display()
    );
    Ok(())
}

fn print_table(report: &Value) {
    println!(
        "{:<34} {:>5} {:>4}  {:>7} {:>7} {:>7} {:>7} {:>7}  {:<13} pass",
        "record", "km/h", "g", "D full", "D err", "O err", "U err", "deck", "advisory"
    );
    let pct = |v: &Value| {
        v.as_f64()
            .map_or("-".into(), |x| format!("{:+.2}%", 100.0 * x))
    };
    for c in report["cases"].as_array().into_iter().flatten() {
        let name = c["record"].as_str().unwrap_or("");
        let short = Path::new(name)
            .file_name()
            .map_or(name.into(), |f| f.to_string_lossy().into_owned());
        let deck = c["errors"]["deck"]
            .as_object()
            .into_iter()
            .flat_map(|m| m.values())
            .flat_map(|v| [v["peak_disp_z"].as_f64(), v["peak_disp_y"].as_f64()])
            .flatten()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        println!(
            "{:<34} {:>5} {:>4}  {:>7.3} {:>7} {:>7} {:>7} {:>6.2}%  {:<13} {}",
            short,
            c["speed_kmh"],
            c["pga_g"],
            c["full"]["peak_derailment_factor"]
                .as_f64()
                .unwrap_or(f64::NAN),
            pct(&c["errors"]["peaks"]["derailment_factor"]["relative"]),
            pct(&c["errors"]["peaks"]["offload_factor"]["relative"]),
            pct(&c["errors"]["peaks"]["unloading_rate"]["relative"]),
            100.0 * deck,
            c["full"]["max_advisory"].as_str().unwrap_or(""),
            if c["pass"] == json!(true) {
                "yes"
            } else {
                "NO"
            }
        );
    }
    println!(
        "all pass: {}; full/reduced wall time {:.1}",
        report["all_pass"],
        report["timing"]["full_over_reduced"]
            .as_f64()
            .unwrap_or(f64::NAN)
    );
}

/// D and the first observe point's vertical deck displacement against time,
/// reduced and full.
fn plot_case(
    title: &str,
    res: &CaseResult,
    observe: &[(String, f64)],
    limits: &Limits,
    path: &Path,
) -> anyhow::Result<()> {
    let hist = |o: &Outcome, f: &dyn Fn(&scenario::SampleRow) -> f64| -> Vec<(f64, f64)> {
        o.rows.iter().map(|r| (r.t, f(r))).collect()
    };
    let d = |r: &scenario::SampleRow| r.worst[0];
    let full_d = hist(&res.full, &d);
    let limit = limit_line("limit", limits.derailment_factor, &full_d, PALETTE[5]);
    let mut panels = vec![Panel {
        title: title.to_string(),
        x_label: "t [s]".into(),
        y_label: "derailment factor D (worst wheelset)".into(),
        series: vec![
            Series::new("full", full_d, PALETTE[0], Mark::Line),
            Series::new("reduced", hist(&res.reduced, &d), PALETTE[1], Mark::Line),
            limit,
        ],
        ..Panel::default()
    }];
    if let Some((name, _)) = observe.first() {
        let z = |r: &scenario::SampleRow| r.observe.first().map_or(0.0, |o| o[0]);
        panels.push(Panel {
            title: format!("deck vertical displacement at {name}"),
            x_label: "t [s]".into(),
            y_label: "z [m]".into(),
            series: vec![
                Series::new("full", hist(&res.full, &z), PALETTE[0], Mark::Line),
                Series::new("reduced", hist(&res.reduced, &z), PALETTE[1], Mark::Line),
            ],
            ..Panel::default()
        });
    }
    Figure::new(panels).save(path)
}

/// Reduced against full peaks of every case: D, O, U in one panel, deck
/// displacements in another, each with the line y = x.
fn plot_scatter(
    results: &[&CaseResult],
    observe: &[(String, f64)],
    path: &Path,
) -> anyhow::Result<()> {
    let diagonal = |pts: &[(f64, f64)]| {
        let hi = pts.iter().fold(0.0f64, |a, p| a.max(p.0).max(p.1));
        Series::new(
            "reduced = full",
            vec![(0.0, 0.0), (hi, hi)],
            PALETTE[5],
            Mark::Line,
        )
    };
    let mut indicator_series = Vec::new();
    let mut all = Vec::new();
    for (k, name) in ["D", "O", "U"].iter().enumerate() {
        let pts: Vec<(f64, f64)> = results
            .iter()
            .map(|r| (peak_values(&r.full)[k], peak_values(&r.reduced)[k]))
            .collect();
        all.extend_from_slice(&pts);
        indicator_series.push(Series::new(name, pts, PALETTE[k], Mark::Dots));
    }
    indicator_series.insert(0, diagonal(&all));
    let mut deck_pts = Vec::new();
    for r in results {
        for i in 0..observe.len() {
            for c in 0..2 {
                deck_pts.push((r.full.observe_peaks[i][c], r.reduced.observe_peaks[i][c]));
            }
        }
    }
    Figure::new(vec![
        Panel {
            title: "peak indicators, reduced against full".into(),
            x_label: "peak, full-order model [–]".into(),
            y_label: "peak, reduced model [–]".into(),
            series: indicator_series,
            ..Panel::default()
        },
        Panel {
            title: "peak deck displacements (z and y at every observe point)".into(),
            x_label: "peak |displacement|, full-order model [m]".into(),
            y_label: "peak |displacement|, reduced model [m]".into(),
            series: vec![
                diagonal(&deck_pts),
                Series::new("deck", deck_pts, PALETTE[3], Mark::Dots),
            ],
            ..Panel::default()
        },
    ])
    .save(path)
}

//! `railquake verify` (README, "CLI"): the comparison of
//! `railquake_eval::verify` over the matrix of the arguments, its table, its
//! report and its plots.

use std::path::{Path, PathBuf};

use anyhow::Context;
use railquake_core::package::Limits;
use serde_json::{json, Value};

use super::contact_summary::ContactMode;
use super::matrix::{run_parallel, MatrixArgs, ReducedModel};
use crate::plot::{limit_line, Figure, Mark, Panel, Series, PALETTE};
use railquake_eval::record::parse_components;
use railquake_eval::scenario::{self, Outcome};
use railquake_eval::tolerance::{DECK_REL, INDICATOR_ABS, INDICATOR_ABS_BELOW, INDICATOR_REL};
use railquake_eval::verify::{
    compare_all, mode_acceleration_deck, peak_values, Case, CaseResult, Compared, Matrix, Sides,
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
    let deck = args
        .mode_acceleration
        .then(|| mode_acceleration_deck(bridge, modes.as_ref(), m.dt))
        .transpose()?;
    let pkg = model.package()?;
    let Matrix {
        records,
        observe,
        cases,
        cfg,
    } = Matrix::new(&m.records, (&m.speeds, &m.pga), &pkg)?;
    let components = (parse_components(&args.components)?, m.vertical_ratio);
    let sides = Sides {
        bridge,
        pkg,
        consist: &consist,
        cfg,
        deck,
    };
    let run_case = |case: &Case| -> anyhow::Result<CaseResult> {
        sides.run(&case.scenario(components, &records, &pkg, train, &observe)?)
    };
    let compared = compare_all(
        &cases,
        &records,
        run_parallel(&cases, m.jobs, run_case),
        &observe,
    )?;
    let (wall_r, wall_f) = compared.wall_s;
    let mut report = json!({
        "all_pass": compared.reports.iter().all(|r| r["pass"] == json!(true)),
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
        "cases": compared.reports,
    });
    super::basis::add_fields(&mut report, &pkg);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    std::fs::write(
        args.out.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )
    .with_context(|| format!("cannot write {}", args.out.join("report.json").display()))?;
    plot_outcomes(
        &compared,
        (&cases, &records),
        (&observe, &pkg.limits()),
        &args.out,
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

/// worst_case.png (the case of largest margin) and peaks_scatter.png.
fn plot_outcomes(
    compared: &Compared,
    (cases, records): (&[Case], &[(String, Vec<railquake_core::records::Sample>)]),
    (observe, limits): (&[(String, f64)], &Limits),
    out: &Path,
) -> anyhow::Result<()> {
    if let Some(k) = compared.worst {
        let (i, res) = &compared.results[k];
        let case = &cases[*i];
        let title = format!(
            "worst case: {} at {} km/h, {} g",
            Path::new(&records[case.record].0)
                .file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
            case.speed_kmh,
            case.pga_g
        );
        plot_case(&title, res, observe, limits, &out.join("worst_case.png"))?;
    }
    plot_scatter(
        &compared.results.iter().map(|(_, r)| r).collect::<Vec<_>>(),
        observe,
        &out.join("peaks_scatter.png"),
    )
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

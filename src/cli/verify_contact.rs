//! `railquake verify --contact nonlinear`: the comparison of
//! `railquake_eval::verify_contact`, its table, report and plots. The linear reduced model (the
//! core engine, its wheelsets linked to the rails) against the full-order
//! model on free wheelsets and nonlinear contact, over records × speeds ×
//! PGA. Per indicator, instantaneous and standard form (docs/indicators.md):
//! for each record and speed the PGA up to which the two agree within 10 %
//! and, where they part, whether the linear model is then the higher (the
//! conservative side) or the lower; per record and speed: the linear
//! model's U at the lowest PGA where the nonlinear model lifts a wheel, and
//! the margin that leaves under the package's U limit. Plots:
//! `contact_divergence.png` (instantaneous), `contact_divergence_standard.png`.

use std::path::Path;

use anyhow::{bail, Context};
use railquake_core::engine::Engine;
use railquake_rom::full::FullModel;
use serde_json::{json, Value};

use super::contact_summary::{self, contact_spec};
use super::matrix::run_parallel;
use super::verify::VerifyArgs;
use crate::plot::{Figure, Mark, Panel, Series, PALETTE};
use railquake_eval::record::parse_components;
use railquake_eval::scenario;
use railquake_eval::verify::{Case, Matrix, Records};
use railquake_eval::verify_contact::{
    agreement, case_report, compared, lift_onsets, parting, record_speeds, CaseResult,
};

/// Runs the command.
pub fn run(args: &VerifyArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        !args.mode_acceleration,
        "--contact nonlinear compares the core engine with the nonlinear full model: drop --mode-acceleration"
    );
    let m = &args.matrix;
    let (bridge_path, train_path) = m.checked()?;
    let spec = contact_spec(args.contact_model.as_deref())?;
    let model = m.reduced_model()?;
    let (train, bridge) = (&model.train, &model.bridge);
    let consist = train.consist();
    let pkg = model.package()?;
    // The same package with the contact's section: the core on contact.
    let radii: Vec<f64> = train.vehicles.iter().map(|v| v.spec.wheel_radius).collect();
    let on_contact =
        railquake_rom::contact::section::with_contact_section(pkg.as_bytes(), &spec, &radii)?;
    let pkg_contact = railquake_core::package::ModelPackage::parse(&on_contact)
        .map_err(|e| anyhow::anyhow!("the package with its contact section: {e}"))?;
    let m = &args.matrix;
    let matrix = Matrix::new(&m.records, (&m.speeds, &m.pga), &pkg)?;
    let components = (parse_components(&args.components)?, m.vertical_ratio);
    let (records, cases, cfg) = (&matrix.records, &matrix.cases, matrix.cfg);
    let run_case = |case: &Case| -> anyhow::Result<CaseResult> {
        let sc = case.scenario(components, records, &pkg, train, &matrix.observe)?;
        let mut engine =
            Engine::new(pkg, &consist, cfg, sc.start()).map_err(|e| anyhow::anyhow!("{e}"))?;
        let linear = scenario::run(&mut engine, &sc, &cfg, |_| ())?;
        let mut engine = Engine::new(pkg_contact, &consist, cfg, sc.start())
            .map_err(|e| anyhow::anyhow!("the core on contact: {e}"))?;
        let core_contact = scenario::run(&mut engine, &sc, &cfg, |_| ())?;
        let mut full = FullModel::new(bridge, pkg, &consist, cfg, sc.start())?
            .with_nonlinear_contact(&spec)
            .with_context(|| {
                format!(
                    "on the contact of {}",
                    contact_summary::contact_file(args.contact_model.as_deref())
                )
            })?;
        let nonlinear = scenario::run(&mut full, &sc, &cfg, |_| ())?;
        let contact = full
            .contact_report()
            .cloned()
            .context("the nonlinear model keeps a contact report")?;
        Ok(CaseResult {
            linear,
            core_contact,
            nonlinear,
            contact,
        })
    };
    let mut done = Vec::new();
    for (case, r) in cases.iter().zip(run_parallel(cases, m.jobs, run_case)) {
        match r {
            Ok(res) => done.push((case, res)),
            Err(e) => bail!(
                "case {} at {} km/h, {} g: {e:#}",
                records[case.record].0,
                case.speed_kmh,
                case.pga_g
            ),
        }
    }
    let u_limit = pkg.limits().unloading_rate;
    let reports: Vec<Value> = done
        .iter()
        .map(|(case, res)| case_report(case, &records[case.record].0, res))
        .collect();
    let onsets = lift_onsets(&done, records, u_limit);
    let linear_u_at_lift = onsets
        .iter()
        .filter_map(|o| o["linear_u_at_first_lift"].as_f64())
        .fold(f64::INFINITY, f64::min);
    let report = json!({
        "bridge": bridge_path.display().to_string(),
        "train": train_path.display().to_string(),
        "linear_model": "core engine (wheelsets linked to the rails)",
        "core_contact_model": "core engine on the package's nonlinear contact (free wheelsets, sub-stepped)",
        "nonlinear_model": "full-order FE model, free wheelsets on Hertz and creep contact",
        "contact_friction": spec.friction,
        "contact_track": spec.track.is_some(),
        "dt": m.dt,
        "track": m.track.label(),
        "agreement_by_indicator": agreement(&done),
        "parting_by_indicator": parting(&done, records),
        "first_wheel_lift": onsets,
        "advisory_margin": {
            "unloading_limit": u_limit,
            "lowest_linear_u_at_first_lift": linear_u_at_lift.is_finite().then_some(linear_u_at_lift),
            "limit_over_it": (linear_u_at_lift.is_finite()).then(|| u_limit / linear_u_at_lift),
        },
        "cases": reports,
    });
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let path = args.out.join("report.json");
    std::fs::write(&path, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let instantaneous: Vec<(usize, &str)> = INSTANTANEOUS_PLOTTED.to_vec();
    plot_divergence(
        &done,
        records,
        &instantaneous,
        &args.out.join("contact_divergence.png"),
    )?;
    let standard: Vec<(usize, &str)> = (0..5).map(|k| (6 + k, STANDARD_TITLES[k])).collect();
    plot_divergence(
        &done,
        records,
        &standard,
        &args.out.join("contact_divergence_standard.png"),
    )?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    eprintln!(
        "wrote {}/report.json, contact_divergence.png, contact_divergence_standard.png",
        args.out.display()
    );
    Ok(())
}

/// The instantaneous indicators the divergence plot shows: (index in
/// [`compared`], title).
const INSTANTANEOUS_PLOTTED: [(usize, &str); 4] = [
    (0, "derailment factor D"),
    (1, "offload factor O"),
    (2, "wheel unloading U"),
    (3, "lateral axle force H/H_lim"),
];

/// Titles of the standard forms (in the order of `STANDARD_NAMES`).
const STANDARD_TITLES: [&str; 5] = [
    "(Y/Q) 2 m, EN 14363",
    "(SumY) 2 m / limit, EN 14363",
    "JNR duration index",
    "wheel unloading, 20 Hz",
    "offload factor, 20 Hz",
];

fn print_table(report: &Value) {
    println!(
        "{:<30} {:>5} {:>4}  {:>19} {:>19} {:>19} {:>19} {:>9} {:>7}",
        "record",
        "km/h",
        "g",
        "D lin/core/full",
        "U lin/core/full",
        "H lin/core/full",
        "(SumY)2m lin/core/full",
        "lift mm",
        "derail"
    );
    for c in report["cases"].as_array().into_iter().flatten() {
        let name = c["record"].as_str().unwrap_or("");
        let short = Path::new(name)
            .file_name()
            .map_or(name.into(), |f| f.to_string_lossy().into_owned());
        let pair = |k: &str| {
            let p = &c["peaks"][k];
            format!(
                "{:.3}/{:.3}/{:.3}",
                p["linear"].as_f64().unwrap_or(f64::NAN),
                p["core_contact"].as_f64().unwrap_or(f64::NAN),
                p["nonlinear"].as_f64().unwrap_or(f64::NAN)
            )
        };
        println!(
            "{:<30} {:>5} {:>4}  {:>19} {:>19} {:>19} {:>19} {:>9.3} {:>7}",
            short,
            c["speed_kmh"],
            c["pga_g"],
            pair("derailment_factor"),
            pair("unloading_rate"),
            pair("lateral_axle_force_ratio"),
            pair("lateral_force_ratio_2m"),
            1e3 * c["contact"]["peak_wheel_lift_m"]
                .as_f64()
                .unwrap_or(f64::NAN),
            c["contact"]["derailed"]
        );
    }
    println!(
        "{:<28} {:<14} {:>22} {:>14} {:>14}",
        "indicator", "form", "lowest parting PGA g", "linear higher", "linear lower"
    );
    for (name, p) in report["parting_by_indicator"]
        .as_object()
        .into_iter()
        .flatten()
    {
        println!(
            "{:<28} {:<14} {:>22} {:>14} {:>14}",
            name,
            p["form"].as_str().unwrap_or(""),
            p["lowest_parting_pga_g"],
            p["groups_parting_linear_higher"],
            p["groups_parting_linear_lower"]
        );
    }
    println!(
        "lowest linear U at a first wheel lift: {}; U limit {}",
        report["advisory_margin"]["lowest_linear_u_at_first_lift"],
        report["advisory_margin"]["unloading_limit"]
    );
}

/// Nonlinear over linear peak of the `indicators` (index in [`compared`],
/// title) against PGA, one series per record and speed, and the nonlinear
/// model's wheel lift.
fn plot_divergence(
    done: &[(&Case, CaseResult)],
    records: &Records,
    indicators: &[(usize, &str)],
    path: &Path,
) -> anyhow::Result<()> {
    let groups = record_speeds(done);
    let label = |(record, speed): (usize, f64)| {
        let name = Path::new(&records[record].0)
            .file_stem()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
        format!("{name}, {speed} km/h")
    };
    // A colour per record, a line style per speed.
    let distinct = |key: &dyn Fn(&(usize, f64)) -> f64| {
        let mut v: Vec<f64> = groups.iter().map(key).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (record_list, speed_list) = (distinct(&|g| g.0 as f64), distinct(&|g| g.1));
    let style = |(record, speed): (usize, f64)| {
        let r = record_list
            .iter()
            .position(|x| *x == record as f64)
            .unwrap_or(0);
        let s = speed_list.iter().position(|x| *x == speed).unwrap_or(0);
        let mark = [Mark::Line, Mark::Dashed, Mark::Dots][s % 3];
        (PALETTE[r % PALETTE.len()], mark)
    };
    let series_of = |f: &dyn Fn(&CaseResult) -> f64| -> Vec<Series> {
        groups
            .iter()
            .map(|&(record, speed)| {
                let mut pts: Vec<(f64, f64)> = done
                    .iter()
                    .filter(|(c, _)| c.record == record && c.speed_kmh == speed)
                    .map(|(c, r)| (c.pga_g, f(r)))
                    .filter(|p| p.1.is_finite())
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let (colour, mark) = style((record, speed));
                Series::new(&label((record, speed)), pts, colour, mark)
            })
            .collect()
    };
    let mut panels = Vec::new();
    for &(k, name) in indicators {
        let ratio = move |r: &CaseResult| compared(&r.nonlinear)[k] / compared(&r.linear)[k];
        let mut series = series_of(&ratio);
        let (lo, hi) = done
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (c, _)| {
                (a.min(c.pga_g), b.max(c.pga_g))
            });
        series.push(Series::new(
            "equal peaks",
            vec![(lo, 1.0), (hi, 1.0)],
            PALETTE[5],
            Mark::Dashed,
        ));
        panels.push(Panel {
            title: format!("{name}: nonlinear contact over linked (linear) peak"),
            x_label: "PGA [g]".into(),
            y_label: "peak ratio, nonlinear / linear [–]".into(),
            series,
            ..Panel::default()
        });
    }
    panels.push(Panel {
        title: "largest wheel lift of the nonlinear model".into(),
        x_label: "PGA [g]".into(),
        y_label: "wheel lift [mm]".into(),
        series: series_of(&|r: &CaseResult| 1e3 * r.contact.peak_wheel_lift),
        ..Panel::default()
    });
    Figure::new(panels).save(path)
}

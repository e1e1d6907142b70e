//! `railquake decision-table build`: a campaign's truths per action, the
//! decision table fitted on them, its record-wise cross-validation, and
//! the reliability figure (`railquake_eval::decision_table`,
//! docs/decision-tables.md).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use railquake_core::decision_table::{package_crc, TableIdentity};
use railquake_core::engine::EngineConfig;
use railquake_eval::campaign::{load_records, matrix, orientations};
use railquake_eval::decision_table::{
    self as table, brier, cross_validate, decision_counts, distinct, fit_table, least_cost,
    legacy_counts, measure_name, measures, reliability, table_cases, Scored, TableCase,
};
use railquake_eval::predict::{self, Options, Position, Shared};
use serde_json::{json, Value};

use super::matrix::{run_parallel, MatrixArgs};
use crate::plot::{Figure, Mark, Panel, Series, PALETTE};

/// The subcommand of `decision-table`.
#[derive(Debug, clap::Subcommand)]
pub enum DecisionTableCommand {
    /// Run the campaign, fit the table, cross-validate it by record.
    Build(BuildArgs),
}

/// Options of `decision-table build`.
#[derive(Debug, clap::Args)]
pub struct BuildArgs {
    /// The model, records, speeds and PGA levels.
    #[command(flatten)]
    pub matrix: MatrixArgs,
    /// Which components face across the track: `both` or `h1`.
    #[arg(long, default_value = "both")]
    pub across: String,
    /// Warning leads L before the record's first 40 gal \[s\].
    #[arg(long, value_delimiter = ',', default_value = "0,5,10")]
    pub leads: Vec<f64>,
    /// Train positions: `on` and/or `approach` (as `campaign --predict`).
    #[arg(long, value_delimiter = ',', default_value = "on,approach")]
    pub positions: Vec<String>,
    /// σ_ln of the forecast errors the cross-validation scores at.
    #[arg(long, value_delimiter = ',', default_value = "0.3,0.6")]
    pub sigmas: Vec<f64>,
    /// Cost ratios (an exceedance against an unneeded stop) the decisions
    /// are scored at.
    #[arg(long, value_delimiter = ',', default_value = "10,100")]
    pub cost_ratios: Vec<f64>,
    /// Fit and evaluate the truths of an earlier run's cases.csv instead of
    /// running the campaign (the same model options must be given).
    #[arg(long)]
    pub cases: Option<PathBuf>,
    /// Seed of the forecast errors.
    #[arg(long, default_value_t = 1)]
    pub forecast_seed: u64,
    /// Output directory: table.json, evaluation.json, cases.csv,
    /// reliability.png.
    #[arg(long, default_value = "out/decision-table")]
    pub out: PathBuf,
}

/// Runs the command.
pub fn run(command: &DecisionTableCommand) -> anyhow::Result<()> {
    match command {
        DecisionTableCommand::Build(args) => build(args),
    }
}

fn build(args: &BuildArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let m = &args.matrix;
    let (_, train_path) = m.checked()?;
    anyhow::ensure!(
        !args.sigmas.is_empty() && args.sigmas.iter().all(|s| s.is_finite() && *s >= 0.0),
        "--sigmas must be numbers ≥ 0"
    );
    anyhow::ensure!(
        !args.cost_ratios.is_empty() && args.cost_ratios.iter().all(|r| r.is_finite() && *r > 0.0),
        "--cost-ratios must be positive numbers"
    );
    let options = Options {
        leads: args.leads.clone(),
        // The truths alone: no look-ahead ensembles.
        sigmas: Vec::new(),
        members: 1,
        positions: args
            .positions
            .iter()
            .map(|s| Position::parse(s))
            .collect::<anyhow::Result<_>>()?,
        risk: 0.01,
        forecast_seed: args.forecast_seed,
    };
    anyhow::ensure!(
        !options.leads.is_empty() && options.leads.iter().all(|l| l.is_finite() && *l >= 0.0),
        "--leads must be seconds ≥ 0"
    );
    let records = load_records(&m.records)?;
    let model = m.reduced_model()?;
    let brakes = model.train.brakes.with_context(|| {
        format!(
            "the table needs the train's brakes: {} has no [brakes] table",
            train_path.display()
        )
    })?;
    let pkg = model.package()?;
    let tc = match &args.cases {
        Some(path) => table::read_cases_csv(
            &std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?,
        )?,
        None => run_cases(args, &options, (&records, &model, brakes))?,
    };
    anyhow::ensure!(!tc.is_empty(), "no case reached 40 gal: nothing to fit");
    let (evaluation, best) = evaluate(&tc, args);
    let identity = TableIdentity::new(
        pkg.provenance().bridge,
        &model.train.spec.name,
        package_crc(&pkg),
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    let measure = measures()[best];
    let fitted = fit_table(&tc, best);
    table::core_table(identity.clone(), measure, &fitted)
        .map_err(|e| anyhow::anyhow!("the fitted table is refused by the core: {e}"))?;
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let write = |name: &str, text: String| -> anyhow::Result<()> {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write(
        "table.json",
        serde_json::to_string_pretty(&table::table_json(&identity, measure, &fitted))?,
    )?;
    let mut evaluation = evaluation;
    evaluation["wall_time_s"] = json!(started.elapsed().as_secs_f64());
    evaluation["table_cases"] = json!(tc.len());
    write(
        "evaluation.json",
        serde_json::to_string_pretty(&evaluation)?,
    )?;
    write("cases.csv", table::cases_csv(&tc))?;
    plot_reliability(&evaluation, &out.join("reliability.png"))?;
    print_summary(&evaluation);
    println!(
        "{} table cases in {:.1} s; wrote {}/table.json, evaluation.json, cases.csv, reliability.png",
        tc.len(),
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// The campaign's cases run to their truths at every lead and action.
fn run_cases(
    args: &BuildArgs,
    options: &Options,
    (records, model, brakes): (
        &[(String, Vec<railquake_core::records::Sample>)],
        &super::matrix::ReducedModel,
        railquake_core::engine::Brakes,
    ),
) -> anyhow::Result<Vec<TableCase>> {
    let m = &args.matrix;
    let pkg = model.package()?;
    let consist = model.train.consist();
    let cases = predict::cases(
        matrix(records, orientations(&args.across)?, &m.speeds, &m.pga),
        &options.positions,
    );
    eprintln!(
        "{} cases × {} leads × 4 actions",
        cases.len(),
        options.leads.len()
    );
    let ctx = Shared {
        pkg,
        consist: &consist,
        cfg: EngineConfig::for_package(&pkg),
        brakes,
        train_length: model.train.length(),
        vertical_ratio: m.vertical_ratio,
        predict: options,
    };
    let mut done = Vec::with_capacity(cases.len());
    for (c, r) in cases.iter().zip(run_parallel(&cases, m.jobs, |c| {
        ctx.run_case(c, &records[c.base.record])
    })) {
        done.push(r.with_context(|| format!("case {}", c.index))?);
    }
    let record_of = |r: &predict::CaseResult| {
        records
            .iter()
            .position(|(n, _)| *n == r.record)
            .unwrap_or(0)
    };
    let tc = table_cases(&done, record_of);
    Ok(tc)
}

/// The cross-validated skill of every measure (binned table and one pooled
/// curve), the best measure's reliability and decisions; returns the
/// evaluation and the best measure's index.
fn evaluate(tc: &[TableCase], args: &BuildArgs) -> (Value, usize) {
    let pooled = pooled(tc);
    let rule = least_cost(args.cost_ratios[0]);
    let skill_of = |cases: &[TableCase], m: usize| -> Vec<Value> {
        let scored = cross_validate(cases, m, &args.sigmas, (rule, args.forecast_seed));
        args.sigmas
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
    for &ratio in &args.cost_ratios {
        let scored = cross_validate(tc, m, &args.sigmas, (least_cost(ratio), args.forecast_seed));
        for &sigma in &args.sigmas {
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
    }
    let scored = cross_validate(tc, m, &args.sigmas, (rule, args.forecast_seed));
    let reliability: Vec<Value> = args
        .sigmas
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

/// The skill table and the decisions on stdout.
fn print_summary(e: &Value) {
    println!(
        "cross-validated Brier skill of P(danger | continue) (binned table / one pooled curve):"
    );
    for (name, v) in e["skill_by_measure"].as_object().into_iter().flatten() {
        let cells: Vec<String> = v["binned"]
            .as_array()
            .into_iter()
            .flatten()
            .zip(v["pooled_one_curve"].as_array().into_iter().flatten())
            .map(|(b, p)| {
                format!(
                    "σ {}: {:.3} / {:.3}",
                    b["sigma_ln"],
                    b["skill"].as_f64().unwrap_or(f64::NAN),
                    p["skill"].as_f64().unwrap_or(f64::NAN)
                )
            })
            .collect();
        println!("  {name:<10} {}", cells.join("   "));
    }
    println!(
        "table on {} (least cost):",
        e["measure"].as_str().unwrap_or("")
    );
    println!(
        "{:>6} {:>5} {:>5} {:>6} {:>9} {:>8} {:>10} {:>9} {:>12}",
        "ratio", "σ", "L s", "cases", "dangers", "stops", "unneeded", "missed*", "40gal unneed"
    );
    for d in e["decisions"].as_array().into_iter().flatten() {
        let t = &d["table"];
        let cells = [
            &d["cost_ratio"],
            &d["sigma_ln"],
            &d["lead_s"],
            &t["cases"],
            &d["dangers_continuing"],
            &t["stops"],
            &t["unnecessary_stops"],
            &t["avertable_dangers_missed"],
            &d["legacy_40gal"]["unnecessary_stops"],
        ]
        .map(|v| match v.as_f64() {
            Some(x) if x.fract() != 0.0 => format!("{x:.1}"),
            _ => v.to_string(),
        });
        println!(
            "{:>6} {:>5} {:>5} {:>6} {:>9} {:>8} {:>10} {:>9} {:>12}",
            cells[0],
            cells[1],
            cells[2],
            cells[3],
            cells[4],
            cells[5],
            cells[6],
            cells[7],
            cells[8]
        );
    }
    println!("* dangers after the decision that another action would have averted");
}

/// reliability.png: observed frequency of danger against the mean P of
/// each bin, one line per σ, with the diagonal and each bin's 95 % band.
fn plot_reliability(e: &Value, path: &Path) -> anyhow::Result<()> {
    let mut series = vec![Series::new(
        "perfect reliability",
        vec![(0.0, 0.0), (1.0, 1.0)],
        PALETTE[7 % PALETTE.len()],
        Mark::Dashed,
    )];
    for (k, r) in e["reliability"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
    {
        let bins: Vec<&Value> = r["bins"].as_array().into_iter().flatten().collect();
        let point = |b: &&Value| Some((b["mean_p"].as_f64()?, b["observed"].as_f64()?));
        let colour = PALETTE[k % PALETTE.len()];
        series.push(Series::new(
            &format!("σ_ln {}", r["sigma_ln"]),
            bins.iter().filter_map(point).collect(),
            colour,
            Mark::Line,
        ));
        let band = |sign: f64| -> Vec<(f64, f64)> {
            bins.iter()
                .filter_map(|b| {
                    let p = b["mean_p"].as_f64()?;
                    Some((p, (p + sign * b["band"].as_f64()?).clamp(0.0, 1.0)))
                })
                .collect()
        };
        series.push(Series::new(
            &format!("σ_ln {} 95 % band", r["sigma_ln"]),
            band(1.0),
            colour,
            Mark::Dots,
        ));
        series.push(Series::new("", band(-1.0), colour, Mark::Dots));
    }
    Figure::new(vec![Panel {
        title: format!(
            "Reliability of P(danger | continue), table on {}, cross-validated by record",
            e["measure"].as_str().unwrap_or("")
        ),
        x_label: "forecast P(danger | continue)".into(),
        y_label: "observed frequency of danger".into(),
        y_range: Some((0.0, 1.0)),
        series,
        ..Panel::default()
    }])
    .save(path)
}

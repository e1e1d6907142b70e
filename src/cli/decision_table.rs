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
use railquake_eval::decision_table::{self as table, fit_table, measures, table_cases, TableCase};
use railquake_eval::predict::{self, Options, Position, Shared};
use railquake_eval::shard;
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
    /// Fit and evaluate the truths of earlier runs instead of running the
    /// campaign (the same model options must be given): cases.csv files,
    /// shard directories, or a directory of `--shard auto` shards, merged.
    #[arg(long, num_args = 1..)]
    pub cases: Vec<PathBuf>,
    /// Run only shard i of n (1-based) of the truths, or `auto` (a Slurm
    /// job array's or a Kubernetes Indexed Job's index, into
    /// `OUT/shard-NNNN-of-NNNN`): writes its cases.csv alone, for a later
    /// `--cases` to fit on.
    #[arg(long)]
    pub shard: Option<String>,
    /// Seed of the forecast errors.
    #[arg(long, default_value_t = 1)]
    pub forecast_seed: u64,
    /// Also evaluate what the service publishes, in closed loop: each
    /// decider's braking applied in the engine (published, table only,
    /// reactive, 40 gal, SI), the table cross-validated by record and
    /// deciding at the first cost ratio.
    #[arg(long)]
    pub published: bool,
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
    options.check_truths()?;
    let records = load_records(&m.records)?;
    let model = m.reduced_model()?;
    let brakes = model.train.brakes.with_context(|| {
        format!(
            "the table needs the train's brakes: {} has no [brakes] table",
            train_path.display()
        )
    })?;
    let pkg = model.package()?;
    anyhow::ensure!(
        args.shard.is_none() || (args.cases.is_empty() && !args.published),
        "--shard runs a shard of the truths alone: give --cases and --published to the run that fits them"
    );
    if let Some(text) = &args.shard {
        return run_shard(args, text, &options, (&records, &model, brakes));
    }
    let tc = if args.cases.is_empty() {
        run_cases(args, &options, (&records, &model, brakes), None)?
    } else {
        read_cases(&args.cases)?
    };
    anyhow::ensure!(!tc.is_empty(), "no case reached 40 gal: nothing to fit");
    let (evaluation, best) =
        table::evaluate(&tc, &args.sigmas, &args.cost_ratios, args.forecast_seed);
    let identity = TableIdentity::new(
        pkg.provenance().bridge,
        &model.train.spec.name,
        package_crc(&pkg),
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    let measure = measures()[best];
    let fitted = fit_table(&tc, best);
    // The file, read back as the service reads it: the core validates it.
    let text = serde_json::to_string_pretty(&table::table_json(&identity, measure, &fitted))?;
    railquake_runtime::decision_table_file::parse(&text, "the fitted table")
        .map_err(|e| anyhow::anyhow!("the fitted table is refused: {e}"))?;
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let write = |name: &str, text: String| -> anyhow::Result<()> {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write("table.json", text)?;
    let mut evaluation = evaluation;
    if args.published {
        let limits = EngineConfig::for_package(&pkg).limits;
        let closed = run_published(args, &options, (&records, &model, brakes), (&tc, best))?;
        let summary = railquake_eval::published::summarise(&closed, &limits, &args.cost_ratios);
        print_published(&summary);
        let names: Vec<String> = records.iter().map(|(n, _)| n.clone()).collect();
        let out = &args.out;
        std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        std::fs::write(
            out.join("published.csv"),
            railquake_eval::published::csv(&closed, &names),
        )
        .with_context(|| format!("cannot write {}", out.join("published.csv").display()))?;
        evaluation["published"] = summary;
    }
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

/// One shard of the truths (`--shard`): its cases.csv and a meta.json
/// in its directory, which replaces an earlier run's whole.
fn run_shard(
    args: &BuildArgs,
    text: &str,
    options: &Options,
    inputs: Inputs<'_>,
) -> anyhow::Result<()> {
    let s = shard::parse(text, |k| std::env::var(k).ok())?;
    let out = if text.trim() == "auto" {
        s.dir(&args.out)
    } else {
        args.out.clone()
    };
    shard::replaceable(&out)?;
    let tc = run_cases(args, options, inputs, Some(s))?;
    let partial = shard::partial_dir(&out);
    std::fs::create_dir_all(&partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    std::fs::write(partial.join("cases.csv"), table::cases_csv(&tc))?;
    let meta = json!({"command": "decision-table build", "shard": [s.index + 1, s.count], "table_cases": tc.len()});
    std::fs::write(
        partial.join("meta.json"),
        serde_json::to_string_pretty(&meta)?,
    )?;
    shard::replace_dir(&partial, &out)?;
    println!(
        "shard {}/{}: {} table cases; wrote {}/cases.csv (fit them with --cases)",
        s.index + 1,
        s.count,
        tc.len(),
        out.display()
    );
    Ok(())
}

/// The table cases of `paths` (cases.csv files, shard directories, or
/// directories of shards), merged in case order; a case and lead given
/// twice is refused.
fn read_cases(paths: &[PathBuf]) -> anyhow::Result<Vec<TableCase>> {
    let (files, dirs): (Vec<PathBuf>, Vec<PathBuf>) =
        paths.iter().cloned().partition(|p| p.is_file());
    let mut all = files;
    all.extend(
        shard::shard_dirs(&dirs)?
            .into_iter()
            .map(|d| d.join("cases.csv")),
    );
    let mut tc = Vec::new();
    for path in &all {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        tc.extend(table::read_cases_csv(&text).with_context(|| format!("in {}", path.display()))?);
    }
    tc.sort_by(|a: &TableCase, b| a.case.cmp(&b.case).then(a.lead_s.total_cmp(&b.lead_s)));
    if let Some(w) = tc
        .windows(2)
        .find(|w| w[0].case == w[1].case && w[0].lead_s == w[1].lead_s)
    {
        anyhow::bail!(
            "case {} at lead {} s is given twice (the same shard twice?)",
            w[0].case,
            w[0].lead_s
        );
    }
    Ok(tc)
}

/// What every case of the build shares.
fn shared<'p>(
    args: &BuildArgs,
    options: &'p Options,
    (model, pkg, consist): (
        &super::matrix::ReducedModel,
        railquake_core::package::ModelPackage<'p>,
        &'p [&'p str],
    ),
    brakes: railquake_core::engine::Brakes,
) -> Shared<'p> {
    Shared {
        pkg,
        consist,
        cfg: EngineConfig::for_package(&pkg),
        brakes,
        train_length: model.train.length(),
        vertical_ratio: args.matrix.vertical_ratio,
        predict: options,
    }
}

/// The records, the model and the train's brakes.
type Inputs<'a> = (
    &'a [(String, Vec<railquake_core::records::Sample>)],
    &'a super::matrix::ReducedModel,
    railquake_core::engine::Brakes,
);

/// The campaign's cases (those of `shard`, when given) run to their
/// truths at every lead and action.
fn run_cases(
    args: &BuildArgs,
    options: &Options,
    (records, model, brakes): Inputs<'_>,
    shard: Option<shard::Shard>,
) -> anyhow::Result<Vec<TableCase>> {
    let m = &args.matrix;
    let pkg = model.package()?;
    let consist = model.train.consist();
    let mut cases = predict::cases(
        matrix(records, orientations(&args.across)?, &m.speeds, &m.pga),
        &options.positions,
    );
    if let Some(s) = shard {
        cases.retain(|c| s.takes(c.index));
    }
    eprintln!(
        "{} cases × {} leads × 4 actions",
        cases.len(),
        options.leads.len()
    );
    let ctx = shared(args, options, (model, pkg, &consist), brakes);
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

/// Every case in closed loop (`--published`), each on the table fitted
/// without its record.
fn run_published(
    args: &BuildArgs,
    options: &Options,
    (records, model, brakes): Inputs<'_>,
    (tc, m): (&[TableCase], usize),
) -> anyhow::Result<Vec<railquake_eval::published::PublishedCase>> {
    use railquake_runtime::predictive::TableSetup;
    let mx = &args.matrix;
    let pkg = model.package()?;
    let consist = model.train.consist();
    let identity = TableIdentity::new(
        pkg.provenance().bridge,
        &model.train.spec.name,
        package_crc(&pkg),
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    let rule = table::least_cost(args.cost_ratios[0]);
    let mut tables = Vec::new();
    for r in 0..records.len() {
        let others: Vec<TableCase> = tc.iter().filter(|c| c.record != r).cloned().collect();
        tables.push(if others.is_empty() {
            None
        } else {
            let text = table::table_json(&identity, measures()[m], &fit_table(&others, m));
            let table = railquake_runtime::decision_table_file::parse(
                &text.to_string(),
                "a held-out table",
            )
            .map_err(|e| anyhow::anyhow!("{e}"))?;
            Some(TableSetup {
                table,
                rule,
                refine: false,
            })
        });
    }
    let cases = predict::cases(
        matrix(records, orientations(&args.across)?, &mx.speeds, &mx.pga),
        &options.positions,
    );
    eprintln!(
        "closed loop: {} cases, 3 fixed deciders and 2 × {} leads × {} σ each",
        cases.len(),
        options.leads.len(),
        args.sigmas.len()
    );
    let ctx = shared(args, options, (model, pkg, &consist), brakes);
    // The service's own logs (a forecast the table cannot answer, each
    // refusal) would flood a campaign: its counts are in the output.
    let level = log::max_level();
    log::set_max_level(log::LevelFilter::Error);
    let results = run_parallel(&cases, mx.jobs, |c| {
        let mine: Vec<&TableCase> = tc.iter().filter(|t| t.case == c.index).collect();
        match &tables[c.base.record] {
            Some(table) if !mine.is_empty() => ctx.run_published(
                c,
                &records[c.base.record].1,
                (&mine, table, m),
                (&args.sigmas, args.forecast_seed),
            ),
            _ => Ok(None),
        }
    });
    log::set_max_level(level);
    let mut done = Vec::new();
    for (c, r) in cases.iter().zip(results) {
        done.extend(r.with_context(|| format!("closed loop, case {}", c.index))?);
    }
    Ok(done)
}

/// A number of a JSON value, to one decimal.
fn f_of(v: &Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.1}"))
}

/// The closed-loop deciders' table on stdout.
fn print_published(rows: &Value) {
    println!("what is published, in closed loop (each decider's own braking):");
    println!(
        "{:>5} {:>5}  {:<11} {:>6} {:>5} {:>9} {:>8} {:>8} {:>8} {:>8} {:>6} {:>7} {:>11}",
        "L s",
        "σ",
        "decider",
        "stops",
        "caut",
        "unneeded",
        "dangers",
        "averted",
        "missed*",
        "no table",
        "ratio",
        "lead s",
        "cost"
    );
    for row in rows.as_array().into_iter().flatten() {
        for d in row["deciders"].as_array().into_iter().flatten() {
            let f = |k: &str| d[k].as_f64().map_or("-".into(), |v| format!("{v:.2}"));
            let n = |k: &str| d[k].as_u64().map_or("-".into(), |v| v.to_string());
            let costs: Vec<String> = d["expected_cost"]
                .as_array()
                .into_iter()
                .flatten()
                .map(|c| {
                    format!(
                        "{:.2}",
                        c["expected_cost_per_case"].as_f64().unwrap_or(f64::NAN)
                    )
                })
                .collect();
            println!(
                "{:>5} {:>5}  {:<11} {:>6} {:>5} {:>9} {:>8} {:>8} {:>8} {:>8} {:>6} {:>7} {:>11}",
                f_of(&row["lead_s"]),
                f_of(&row["sigma"]),
                d["decider"].as_str().unwrap_or(""),
                n("stops"),
                n("cautions"),
                n("unneeded_stops"),
                n("dangers"),
                n("averted"),
                n("missed_avertable"),
                n("table_could_not_answer"),
                f("median_peak_ratio_to_continuing"),
                f("median_lead_over_40gal_s"),
                costs.join("/")
            );
        }
    }
    println!("* dangers some action at the warning would have averted that the decider's own run still has; cost per case at each cost ratio");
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

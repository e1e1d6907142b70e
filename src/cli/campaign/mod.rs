//! `railquake campaign`: a matrix of records × orientations ×
//! speeds × PGA on the reduced model, in parallel, with one CSV row per case
//! and a summary with plots comparing the physics advisory with the legacy
//! 40 gal and SI triggers. `--shard i/n` runs every n-th case (from the
//! i-th) so that a cluster scheduler can split a large matrix;
//! `railquake campaign merge` joins the shards' directories.
//!
//! Each two-component record gives two cases per speed and PGA: h1 across
//! the track (h1 → y, h2 → x) and h2 across (h2 → y, h1 → x); the record is
//! scaled to the horizontal-vector PGA, the vertical is `--vertical-ratio`
//! × h1, and the train's middle is at mid-bridge at the record's peak
//! (`simulate --entry-time auto`).

mod plan;
mod predict;
mod summary;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use railquake_core::engine::EngineConfig;
use railquake_core::package::ModelPackage;
use serde_json::{json, Value};

use super::contact_summary::{with_contact_section, ContactMode};
use super::matrix::{run_parallel, MatrixArgs};
use railquake_eval::campaign::{load_records, matrix, orientations, Bench, Case, ACROSS};
use railquake_eval::rows::{self, CaseRow};
use railquake_eval::shard::{self, partial_dir, replace_dir, replaceable, shard_dirs};

/// The options of `campaign`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CampaignArgs {
    /// `merge`: join shard directories.
    #[command(subcommand)]
    pub command: Option<CampaignCommand>,
    /// A run's options.
    #[command(flatten)]
    pub run: RunArgs,
}

/// The subcommand of `campaign`.
#[derive(Debug, clap::Subcommand)]
pub enum CampaignCommand {
    /// Join the output directories of `--shard` runs into one campaign.
    Merge {
        /// The shards' output directories (or a directory holding the
        /// `shard-*-of-*` directories of `--shard auto`).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Directory of the merged campaign.
        #[arg(long, default_value = "out/campaign")]
        out: PathBuf,
    },
    /// Write the cluster jobs of a campaign: a Slurm array with a dependent
    /// merge, or a Kubernetes Indexed Job and its merge Job.
    Plan(plan::PlanArgs),
}

/// The options of a campaign run.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The model, records, speeds and PGA levels.
    #[command(flatten)]
    pub matrix: MatrixArgs,
    /// Which components face across the track: `both` (h1, then h2, for
    /// two-component records) or `h1`.
    #[arg(long, default_value = "both")]
    pub across: String,
    /// Run only shard i of n (1-based): the cases whose index is i − 1 mod
    /// n; `auto`: the shard from a Slurm job array's or a Kubernetes
    /// Indexed Job's variables, written to its own directory under --out.
    /// A shard's outputs replace an earlier run's at once, never in part.
    #[arg(long)]
    pub shard: Option<String>,
    /// Output directory: cases.csv, summary.json, meta.json, plots.
    #[arg(long, default_value = "out/campaign")]
    pub out: PathBuf,
    /// `--predict` and its options.
    #[command(flatten)]
    pub predict: predict::PredictArgs,
    /// The wheel–rail contact of every case's core: `nonlinear` runs the
    /// wheelsets free on a contact section built from --contact-model
    /// (docs/engine.md, "Nonlinear contact").
    #[arg(long, value_enum, default_value_t = ContactMode::Linked)]
    pub contact: ContactMode,
    /// The contact file for `--contact nonlinear` (default: the bundled
    /// `reduced-models/models/contact/default.toml`).
    #[arg(long)]
    pub contact_model: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: &CampaignArgs) -> anyhow::Result<()> {
    match &args.command {
        Some(CampaignCommand::Merge { shards, out }) => merge(shards, out),
        Some(CampaignCommand::Plan(p)) => plan::run(p),
        None if args.run.predict.predict => {
            anyhow::ensure!(
                args.run.contact == ContactMode::Linked,
                "--predict runs its truths and look-aheads on linked wheelsets: drop --contact nonlinear"
            );
            predict::run(&args.run)
        }
        None => run_matrix(&args.run),
    }
}

fn run_matrix(args: &RunArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let m = &args.matrix;
    let (bridge, train) = m.checked()?;
    let orientations = orientations(&args.across)?;
    let shard = args
        .shard
        .as_deref()
        .map(|s| shard::parse(s, |k| std::env::var(k).ok()))
        .transpose()?;
    let auto = args.shard.as_deref().map(str::trim) == Some("auto");
    let out = match &shard {
        Some(s) if auto => s.dir(&args.out),
        _ => args.out.clone(),
    };
    if shard.is_some() {
        replaceable(&out)?;
    }
    // Read every record before building anything: a bad file fails at once.
    let records = load_records(&m.records)?;
    let model = m.reduced_model()?;
    let bytes = match args.contact {
        ContactMode::Linked => model.bytes.clone(),
        ContactMode::Nonlinear => {
            let radii: Vec<f64> = model
                .train
                .vehicles
                .iter()
                .map(|v| v.spec.wheel_radius)
                .collect();
            with_contact_section(&model.bytes, &radii, args.contact_model.as_deref())?
        }
    };
    let pkg =
        ModelPackage::parse(&bytes).map_err(|e| anyhow::anyhow!("model package rejected: {e}"))?;
    let consist = model.train.consist();
    let cfg = EngineConfig::for_package(&pkg);
    let mut cases = matrix(&records, orientations, &m.speeds, &m.pga);
    let total = cases.len();
    if let Some(s) = shard {
        cases.retain(|c| s.takes(c.index));
    }
    eprintln!(
        "{} cases{} ({} records, {} speeds, {} PGA levels)",
        cases.len(),
        shard.map_or(String::new(), |s| format!(
            " of {total} (shard {}/{}, into {})",
            s.index + 1,
            s.count,
            out.display()
        )),
        records.len(),
        m.speeds.len(),
        m.pga.len()
    );
    let bench = Bench {
        records: &records,
        pkg,
        consist: &consist,
        cfg,
        train_length: model.train.length(),
        vertical_ratio: m.vertical_ratio,
    };
    let run_case = |case: &Case| bench.run(case);
    let results = run_parallel(&cases, m.jobs, run_case);
    let mut done = Vec::with_capacity(results.len());
    for (case, r) in cases.iter().zip(results) {
        done.push(r.with_context(|| {
            format!(
                "case {} ({} {} across, {} km/h, {} g)",
                case.index,
                records[case.record].0,
                ACROSS[case.across].0,
                case.speed_kmh,
                case.pga_g
            )
        })?);
    }
    let mut meta = json!({
        "bridge": bridge.display().to_string(),
        "train": train.display().to_string(),
        "dt": m.dt,
        "track": m.track.label(),
        "vertical_ratio": m.vertical_ratio,
        "records": records.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>(),
        "across": args.across,
        "speeds_kmh": m.speeds,
        "pga_g": m.pga,
        "total_cases": total,
        "limits": super::limits::to_json(&pkg.limits()),
        "shard": shard.map(|s| json!([s.index + 1, s.count])),
        "contact": if pkg.contact().is_some() { "nonlinear" } else { "linked" },
    });
    super::basis::add_fields(&mut meta, &pkg);
    let wall = Wall::Run(started.elapsed().as_secs_f64());
    match shard {
        // A shard is written aside and put in place whole, so that a run
        // stopped half-way (pre-emption) leaves the last complete one.
        Some(_) => {
            let partial = partial_dir(&out);
            let _ = std::fs::remove_dir_all(&partial);
            finish(&partial, meta, &done, wall)?;
            replace_dir(&partial, &out)?;
            eprintln!("shard in place: {}", out.display());
            Ok(())
        }
        None => finish(&out, meta, &done, wall),
    }
}

/// Writes cases.csv, meta.json, summary.json and the plots; prints the table.
/// `wall`: the run's wall time, or for a merge the sum of the shards' (named
/// so in summary.json).
fn finish(out: &Path, meta: Value, rows: &[CaseRow], wall: Wall) -> anyhow::Result<()> {
    let limits = super::limits::from_json(&meta["limits"]).context("meta.json's limits")?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    rows::write(&out.join("cases.csv"), rows)?;
    rows::write_timings(&out.join("timings.csv"), rows)?;
    let write_json = |name: &str, v: &Value| -> anyhow::Result<()> {
        let path = out.join(name);
        std::fs::write(&path, serde_json::to_string_pretty(v)?)
            .with_context(|| format!("cannot write {}", path.display()))
    };
    write_json("meta.json", &meta)?;
    let mut s = summary::summarise(rows, &limits);
    let case_wall: f64 = rows.iter().map(|r| r.wall_s).sum();
    let (key, wall_s) = match wall {
        Wall::Run(t) => ("wall_time_s", t),
        Wall::ShardSum(t) => ("shards_wall_time_sum_s", t),
    };
    s[key] = json!(wall_s);
    s["case_wall_time_s"] = json!(case_wall);
    write_json("summary.json", &s)?;
    summary::plot_fragility(rows, &limits, &out.join("fragility.png"))?;
    summary::plot_lead_times(rows, &out.join("lead_times.png"))?;
    summary::print_table(&s);
    println!(
        "{} cases in {wall_s:.1} s {} ({case_wall:.1} s of stepping); wrote {}/cases.csv, summary.json, fragility.png, lead_times.png",
        rows.len(),
        match wall {
            Wall::Run(_) => "wall",
            Wall::ShardSum(_) => "of shard wall time in all",
        },
        out.display()
    );
    Ok(())
}

/// What a campaign's wall time is.
#[derive(Clone, Copy, Debug)]
enum Wall {
    /// One run's.
    Run(f64),
    /// The sum of the merged shards' runs.
    ShardSum(f64),
}

/// `campaign merge`: the shards' rows joined, then written as one campaign.
fn merge(given: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    let started = Instant::now();
    let shards = shard_dirs(given)?;
    let merged = shard::merge(&shards)?;
    eprintln!(
        "merged {} shards: {} cases ({:.1} s of shard wall time, {:.1} s to merge)",
        shards.len(),
        merged.rows.len(),
        merged.wall_s,
        started.elapsed().as_secs_f64()
    );
    finish(
        out,
        merged.meta,
        &merged.rows,
        Wall::ShardSum(merged.wall_s),
    )
}

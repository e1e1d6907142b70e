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

use anyhow::{bail, Context};
use railquake_core::engine::{Engine, EngineConfig};
use railquake_core::package::ModelPackage;
use railquake_core::records::Sample;
use serde_json::{json, Value};

use super::matrix::{run_parallel, MatrixArgs};
use railquake_eval::record::record_files;
use railquake_eval::record::{ground_motion, parse_components, read_samples, GroundMotion};
use railquake_eval::rows::{self, CaseRow};
use railquake_eval::scenario::{self, Scenario};
use railquake_eval::shard;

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
}

/// One case of the matrix.
#[derive(Clone, Copy, Debug)]
struct Case {
    index: usize,
    record: usize,
    across: usize,
    speed_kmh: f64,
    pga_g: f64,
}

/// The component maps of "h1 across" and "h2 across".
const ACROSS: [(&str, &str); 2] = [("h1", "h1=y,h2=x"), ("h2", "h2=y,h1=x")];

/// The records named on the command line, read (name, samples); a record
/// that does not read, or whose name holds a comma (the CSV's separator),
/// is an error.
fn load_records(inputs: &[PathBuf]) -> anyhow::Result<Vec<(String, Vec<Sample>)>> {
    record_files(inputs)?
        .iter()
        .map(|f| {
            let name = f.file_name().map_or_else(
                || f.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            anyhow::ensure!(!name.contains(','), "record name {name:?} contains a comma");
            Ok((name, read_samples(f)?))
        })
        .collect()
}

/// A case's ground motion in track axes: orientation `across` (an index of
/// [`ACROSS`]) scaled to `pga_g`; a record's own vertical drives z,
/// otherwise `vertical_ratio` × h1.
fn case_ground(
    samples: &[Sample],
    across: usize,
    pga_g: f64,
    vertical_ratio: f64,
) -> anyhow::Result<GroundMotion> {
    let components = samples.first().map_or(1, |s| s.components);
    let map = parse_components(&match components {
        0 | 1 => "h1=y".to_string(),
        2 => ACROSS[across].1.to_string(),
        _ => format!("{},v=z", ACROSS[across].1),
    })?;
    ground_motion(samples, map, Some(pga_g), Some(vertical_ratio))
}

/// The matrix's cases in order: records × orientations (those a record
/// has) × speeds × PGA.
fn matrix(
    records: &[(String, Vec<Sample>)],
    orientations: usize,
    speeds: &[f64],
    pga: &[f64],
) -> Vec<Case> {
    let mut cases = Vec::new();
    for (record, (_, samples)) in records.iter().enumerate() {
        let components = samples.first().map_or(1, |s| usize::from(s.components));
        for across in 0..orientations.min(components.max(1)) {
            for &speed_kmh in speeds {
                for &pga_g in pga {
                    cases.push(Case {
                        index: cases.len(),
                        record,
                        across,
                        speed_kmh,
                        pga_g,
                    });
                }
            }
        }
    }
    cases
}

/// What every case of a matrix run shares.
struct Bench<'a> {
    records: &'a [(String, Vec<Sample>)],
    pkg: ModelPackage<'a>,
    consist: &'a [&'a str],
    cfg: EngineConfig,
    train_length: f64,
    vertical_ratio: f64,
}

impl Bench<'_> {
    /// Runs one case on the reduced model.
    fn run(&self, case: &Case) -> anyhow::Result<CaseRow> {
        let (name, samples) = &self.records[case.record];
        let ground = case_ground(samples, case.across, case.pga_g, self.vertical_ratio)?;
        let sc = Scenario::new(
            &ground,
            (self.pkg.track_length(), self.train_length),
            case.speed_kmh / 3.6,
            None,
            None,
            Vec::new(),
        )?;
        let mut engine = Engine::new(self.pkg, self.consist, self.cfg, sc.start())
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let o = scenario::run(&mut engine, &sc, &self.cfg, |_| ())?;
        Ok(CaseRow {
            case: case.index,
            record: name.clone(),
            across: ACROSS[case.across].0.to_string(),
            speed_kmh: case.speed_kmh,
            pga_g: case.pga_g,
            peaks: o.peaks.all_values(),
            contact_loss_events: o.peaks.contact_loss_events,
            max_advisory: o.max_level(),
            first_level_s: [o.first_level[1], o.first_level[2], o.first_level[3]],
            legacy_trigger_s: o.first_legacy,
            legacy_values: o.legacy_values,
            entry_time_s: sc.entry,
            wall_s: o.wall,
        })
    }
}

/// How many orientations `--across` asks for.
fn orientations(across: &str) -> anyhow::Result<usize> {
    match across {
        "both" => Ok(2),
        "h1" => Ok(1),
        other => bail!("--across {other:?}: use both or h1"),
    }
}

/// Runs the command.
pub fn run(args: &CampaignArgs) -> anyhow::Result<()> {
    match &args.command {
        Some(CampaignCommand::Merge { shards, out }) => merge(shards, out),
        Some(CampaignCommand::Plan(p)) => plan::run(p),
        None if args.run.predict.predict => predict::run(&args.run),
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
    let pkg = ModelPackage::parse(&model.bytes)
        .map_err(|e| anyhow::anyhow!("model package rejected: {e}"))?;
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

/// A suffix no other run shares: this process, this instant.
fn unique() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{}-{nanos}", std::process::id())
}

/// Where a shard's outputs are written before they replace `out`: beside
/// it, named for this run alone (two pods of one index never share it).
fn partial_dir(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map_or_else(|| "campaign".into(), |n| n.to_string_lossy().into_owned());
    out.with_file_name(format!("{name}{PARTIAL}{}", unique()))
}

/// The infix of a shard's outputs being written.
const PARTIAL: &str = ".partial-";

/// A shard may replace `out` only if it is absent or a campaign's output
/// (a meta.json in it): never a directory of something else.
fn replaceable(out: &Path) -> anyhow::Result<()> {
    let empty = std::fs::read_dir(out).map_or(true, |mut d| d.next().is_none());
    if empty || out.join("meta.json").exists() {
        Ok(())
    } else {
        bail!(
            "--out {} holds something other than a campaign's output: a shard would replace it whole; give another directory",
            out.display()
        )
    }
}

/// Puts `new` in the place of `out`: an earlier run's directory is moved
/// aside under a name of this run's and then removed, so `out` is never
/// half of one run and half of another (it is absent for the instant
/// between the two renames; merge runs after the shards, `afterok`). A
/// leftover that cannot be removed is a warning, not a lost run.
fn replace_dir(new: &Path, out: &Path) -> anyhow::Result<()> {
    let old = out.with_file_name(format!(
        "{}.replaced-{}",
        out.file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        unique()
    ));
    if out.exists() {
        std::fs::rename(out, &old)
            .with_context(|| format!("cannot move {} aside", out.display()))?;
    }
    std::fs::rename(new, out).with_context(|| format!("cannot put {} in place", out.display()))?;
    if old.exists() {
        if let Err(e) = std::fs::remove_dir_all(&old) {
            eprintln!("warning: cannot remove {}: {e}", old.display());
        }
    }
    Ok(())
}

/// Whether `name` is a shard directory's own name, `shard-NNNN-of-NNNN`.
fn is_shard_name(name: &str) -> bool {
    let b = name.as_bytes();
    b.len() == 18
        && name.starts_with("shard-")
        && &name[10..14] == "-of-"
        && b[6..10].iter().chain(&b[14..18]).all(u8::is_ascii_digit)
}

/// The shard directories named: each given directory, or if it holds no
/// meta.json, its `shard-NNNN-of-NNNN` directories. A shard that is only
/// being written (or was killed while it was) is refused by name; one
/// whose finished directory is there beside it is a stale leftover.
fn shard_dirs(given: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut dirs = Vec::new();
    for dir in given {
        if dir.join("meta.json").exists() {
            dirs.push(dir.clone());
            continue;
        }
        let entries =
            std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
        let mut found: Vec<PathBuf> = Vec::new();
        let mut partial: Vec<(String, PathBuf)> = Vec::new();
        for e in entries {
            let path = e?.path();
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if let Some((base, _)) = name.split_once(PARTIAL) {
                partial.push((base.to_string(), path));
            } else if is_shard_name(&name) {
                anyhow::ensure!(
                    path.join("meta.json").exists(),
                    "{} is not a finished shard (no meta.json)",
                    path.display()
                );
                found.push(path);
            }
        }
        for (base, path) in partial {
            if !dir.join(&base).join("meta.json").exists() {
                bail!(
                    "{base} is missing: {} is that shard still being written, or killed while it was; wait for it, or re-run that shard",
                    path.display()
                );
            }
        }
        if found.is_empty() {
            bail!(
                "{} holds neither a campaign (meta.json) nor shard-NNNN-of-NNNN directories",
                dir.display()
            );
        }
        found.sort();
        dirs.extend(found);
    }
    Ok(dirs)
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

/// `campaign merge`: the shards must come from the same matrix, and
/// together hold each of its cases once.
fn merge(given: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    let started = Instant::now();
    let shards = shard_dirs(given)?;
    let shards = shards.as_slice();
    let mut meta: Option<Value> = None;
    let mut all: Vec<CaseRow> = Vec::new();
    let mut wall = 0.0;
    for dir in shards {
        let path = dir.join("meta.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let mut m: Value =
            serde_json::from_str(&text).with_context(|| format!("in {}", path.display()))?;
        let own = m["shard"].take();
        let total = m["total_cases"].as_u64();
        match &meta {
            None => meta = Some(m),
            Some(first) if *first != m => {
                let differs: Vec<&String> = m
                    .as_object()
                    .into_iter()
                    .flatten()
                    .filter(|(k, v)| first.get(k.as_str()) != Some(v))
                    .map(|(k, _)| k)
                    .collect();
                bail!(
                    "{} belongs to a different campaign: its meta.json differs from {}'s in {differs:?}",
                    dir.display(),
                    shards[0].display()
                )
            }
            Some(_) => {}
        }
        let summary = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok());
        wall += summary
            .and_then(|s| s["wall_time_s"].as_f64())
            .unwrap_or(0.0);
        let mut rows = rows::read(&dir.join("cases.csv"))?;
        rows::read_timings(&dir.join("timings.csv"), &mut rows)?;
        if let (Some(i), Some(n), Some(total)) = (own[0].as_u64(), own[1].as_u64(), total) {
            let s = shard::Shard {
                index: i.saturating_sub(1) as usize,
                count: n.max(1) as usize,
            };
            let expected = (0..total as usize).filter(|c| s.takes(*c)).count();
            if rows.len() != expected || rows.iter().any(|r| !s.takes(r.case)) {
                bail!(
                    "{} is a partial or foreign shard: shard {i}/{n} takes {expected} cases, it holds {} ({} not its own)",
                    dir.display(),
                    rows.len(),
                    rows.iter().filter(|r| !s.takes(r.case)).count()
                );
            }
        }
        all.extend(rows);
    }
    let meta = meta.context("no shards given")?;
    let total = meta["total_cases"]
        .as_u64()
        .context("meta.json has no total_cases")? as usize;
    all.sort_by_key(|r| r.case);
    let mut seen = vec![false; total];
    for r in &all {
        match seen.get_mut(r.case) {
            Some(s) if !*s => *s = true,
            Some(_) => bail!("case {} appears in two shards", r.case),
            None => bail!("case {} is outside the matrix of {total}", r.case),
        }
    }
    let missing: Vec<usize> = (0..total).filter(|i| !seen[*i]).collect();
    if !missing.is_empty() {
        bail!(
            "{} of {total} cases are missing (first: {:?}); merge every shard",
            missing.len(),
            &missing[..missing.len().min(5)]
        );
    }
    eprintln!(
        "merged {} shards: {total} cases ({:.1} s of shard wall time, {:.1} s to merge)",
        shards.len(),
        wall,
        started.elapsed().as_secs_f64()
    );
    finish(out, meta, &all, Wall::ShardSum(wall))
}

//! `railquake campaign plan`: the cluster jobs of a campaign, with the same
//! case matrix as `campaign` on the same options:
//! - Slurm: `campaign.sbatch` (a job array, one `--shard auto` task per
//!   array index), `merge.sbatch`, and `submit.sh`, which submits the array
//!   and the merge with `--dependency=afterok` on it;
//! - Kubernetes: `campaign-job.yaml` (an Indexed Job; `JOB_COMPLETIONS`
//!   set to its completions for `--shard auto`), `merge-job.yaml`, and
//!   `apply.sh`, which applies the first, waits for it to complete and
//!   applies the second (Jobs have no dependencies of their own).
//!
//! Resources per task come from a measured cost: the plan runs the
//! matrix's first case here and times it (`railquake_eval::plan` sizes
//! the tasks and writes the files).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Parser;
use railquake_core::package::ModelPackage;

use super::RunArgs;
use railquake_eval::campaign::{load_records, matrix, orientations, Bench};
use railquake_eval::plan::{self, clock, Jobs, Sizing};

/// Which scheduler.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Scheduler {
    /// A Slurm job array and a dependent merge job.
    Slurm,
    /// A Kubernetes Indexed Job and a merge Job.
    Kubernetes,
}

/// Options of `campaign plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// The scheduler to write for.
    #[arg(long, value_enum)]
    pub scheduler: Scheduler,
    /// Tasks (array indices, completions).
    #[arg(long)]
    pub tasks: usize,
    /// Directory for the job files; the shards go to DIR/shards, the
    /// merged campaign to DIR/merged, the logs to DIR/logs.
    #[arg(long)]
    pub out: PathBuf,
    /// The railquake the jobs run (default: this one's absolute path; for
    /// Kubernetes, `railquake` on the image's PATH).
    #[arg(long)]
    pub railquake: Option<String>,
    /// Container image (Kubernetes).
    #[arg(long, default_value = "railquake:latest")]
    pub image: String,
    /// Slurm partition (default: the cluster's default).
    #[arg(long)]
    pub partition: Option<String>,
    /// Seconds per case instead of measuring one here.
    #[arg(long)]
    pub seconds_per_case: Option<f64>,
    /// The campaign's own options (after `--`), as `campaign` takes them,
    /// without `--shard` and `--out`.
    #[arg(last = true, required = true)]
    pub campaign: Vec<String>,
}

/// The campaign's options parsed as `campaign` parses them.
#[derive(Debug, Parser)]
struct CampaignLine {
    #[command(flatten)]
    run: RunArgs,
}

/// Runs the command.
pub fn run(args: &PlanArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.tasks >= 1, "--tasks must be at least 1");
    let line = CampaignLine::try_parse_from(
        std::iter::once("campaign".to_string()).chain(args.campaign.iter().cloned()),
    )
    .map_err(|e| anyhow::anyhow!("the campaign's options (after --): {e}"))?;
    let run = &line.run;
    if run.shard.is_some()
        || args
            .campaign
            .iter()
            .any(|a| a == "--out" || a.starts_with("--out="))
    {
        bail!("give the campaign's options without --shard and --out: the plan sets them");
    }
    if run.predict.predict {
        bail!("--predict campaigns are not split into shards yet");
    }
    let sizing = size(args, run)?;
    let shards = args.out.join("shards");
    if std::fs::read_dir(&shards).is_ok_and(|mut d| d.next().is_some()) {
        bail!(
            "{} holds an earlier campaign's shards: remove it, or plan into another directory",
            shards.display()
        );
    }
    // #SBATCH lines take no quoting: a value with a space, a newline or a
    // `%` (a Slurm file-name pattern) would break the script.
    let plain = |v: &str| !v.chars().any(|c| c.is_whitespace() || c == '%');
    let out_text = std::path::absolute(&args.out)?.display().to_string();
    anyhow::ensure!(
        plain(&out_text) && args.partition.as_deref().is_none_or(plain),
        "--out and --partition must hold no spaces and no %: they go into #SBATCH lines"
    );
    std::fs::create_dir_all(args.out.join("logs"))
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let out = std::path::absolute(&args.out)?;
    let files = match args.scheduler {
        Scheduler::Slurm => plan::slurm(
            &args.jobs(std::env::current_exe()?.display().to_string()),
            (&out, &std::env::current_dir()?),
            &sizing,
        ),
        Scheduler::Kubernetes => plan::kubernetes(&args.jobs("railquake".into()), &sizing),
    };
    for (name, text, executable) in &files {
        let path = args.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        if *executable {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))?;
        }
    }
    println!(
        "{} cases in {} tasks of at most {} ({:.2} s per case {}; a task: {} CPU(s), {} MiB, {}); wrote {}",
        sizing.cases,
        args.tasks,
        sizing.per_task,
        sizing.seconds_per_case,
        if sizing.measured { "measured here" } else { "as given" },
        sizing.cpus,
        sizing.memory_mib,
        clock(sizing.time_s),
        files
            .iter()
            .map(|(n, _, _)| args.out.join(n).display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// Counts the matrix and measures (or takes) its cost per case.
fn size(args: &PlanArgs, run: &RunArgs) -> anyhow::Result<Sizing> {
    let m = &run.matrix;
    m.checked()?;
    let records = load_records(&m.records)?;
    let cases = matrix(&records, orientations(&run.across)?, &m.speeds, &m.pga);
    anyhow::ensure!(!cases.is_empty(), "the matrix has no cases");
    anyhow::ensure!(
        args.tasks <= cases.len(),
        "--tasks {} is more than the matrix's {} cases",
        args.tasks,
        cases.len()
    );
    let (seconds_per_case, measured) = match args.seconds_per_case {
        Some(s) if s.is_finite() && s > 0.0 => (s, false),
        Some(s) => bail!("--seconds-per-case {s} is not a positive number"),
        None => {
            eprintln!("timing the matrix's first case here …");
            let model = m.reduced_model()?;
            let pkg = ModelPackage::parse(&model.bytes)
                .map_err(|e| anyhow::anyhow!("model package rejected: {e}"))?;
            let consist = model.train.consist();
            let bench = Bench {
                records: &records,
                pkg,
                consist: &consist,
                cfg: railquake_core::engine::EngineConfig::for_package(&pkg),
                train_length: model.train.length(),
                vertical_ratio: m.vertical_ratio,
            };
            let started = Instant::now();
            bench.run(&cases[0])?;
            (started.elapsed().as_secs_f64(), true)
        }
    };
    Ok(Sizing::new(
        cases.len(),
        args.tasks,
        (seconds_per_case, measured),
        m.jobs,
    ))
}

impl PlanArgs {
    /// What the jobs run; `exe` is the railquake when none is given.
    fn jobs(&self, exe: String) -> Jobs {
        Jobs {
            tasks: self.tasks,
            railquake: self.railquake.clone().unwrap_or(exe),
            image: self.image.clone(),
            partition: self.partition.clone(),
            campaign: self.campaign.clone(),
        }
    }
}

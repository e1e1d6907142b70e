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
//! matrix's first case here and times it; a task's time limit is three
//! times its share of cases at that cost plus five minutes (per pod in
//! Kubernetes), its memory twice this process's peak (at least 512 MiB)
//! and 64 MiB for each further thread.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Parser;
use railquake_core::package::ModelPackage;

use super::RunArgs;
use railquake_eval::campaign::{load_records, matrix, orientations, Bench};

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

/// A word quoted for sh.
fn quoted(word: &str) -> String {
    if !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+@%".contains(c))
    {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// This process's peak resident memory \[MiB\] (Linux; `None` elsewhere).
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// `H:MM:SS`.
fn clock(seconds: f64) -> String {
    let s = seconds.ceil().max(60.0) as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// What the plan measured and derived.
struct Sizing {
    cases: usize,
    per_task: usize,
    seconds_per_case: f64,
    measured: bool,
    cpus: usize,
    time_s: f64,
    memory_mib: u64,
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
        Scheduler::Slurm => slurm(args, &out, &sizing)?,
        Scheduler::Kubernetes => kubernetes(args, &sizing)?,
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
    let per_task = cases.len().div_ceil(args.tasks);
    let cpus = m.jobs.unwrap_or(1).max(1);
    // The model is shared by a task's threads; each further one adds an
    // engine's state and a record's copy, well under 64 MiB.
    let memory_mib = (2.0 * peak_memory_mib().unwrap_or(256.0)).max(512.0).ceil() as u64
        + 64 * (m.jobs.unwrap_or(1).max(1) as u64 - 1);
    Ok(Sizing {
        cases: cases.len(),
        per_task,
        seconds_per_case,
        measured,
        cpus,
        time_s: 3.0 * per_task.div_ceil(cpus) as f64 * seconds_per_case + 300.0,
        memory_mib,
    })
}

/// The campaign's own words, quoted, with `--jobs` set to the task's CPUs.
fn campaign_words(args: &PlanArgs, cpus: usize) -> Vec<String> {
    let mut words: Vec<String> = args.campaign.iter().map(|w| quoted(w)).collect();
    if !args
        .campaign
        .iter()
        .any(|a| a == "--jobs" || a.starts_with("--jobs="))
    {
        words.push(format!("--jobs {cpus}"));
    }
    words
}

fn railquake_path(args: &PlanArgs) -> anyhow::Result<String> {
    match &args.railquake {
        Some(p) => Ok(p.clone()),
        None => Ok(std::env::current_exe()?.display().to_string()),
    }
}

type Files = Vec<(&'static str, String, bool)>;

fn slurm(args: &PlanArgs, out: &Path, z: &Sizing) -> anyhow::Result<Files> {
    let exe = quoted(&railquake_path(args)?);
    let dir = out.display().to_string();
    let cwd = std::env::current_dir()?.display().to_string();
    let partition = args
        .partition
        .as_ref()
        .map_or(String::new(), |p| format!("#SBATCH --partition={p}\n"));
    let mut array = format!(
        "#!/bin/bash\n#SBATCH --job-name=railquake-campaign\n#SBATCH --array=0-{}\n#SBATCH --cpus-per-task={}\n#SBATCH --mem={}M\n#SBATCH --time={}\n#SBATCH --output={}/logs/campaign-%A_%a.out\n{partition}",
        args.tasks - 1,
        z.cpus,
        z.memory_mib,
        clock(z.time_s),
        dir
    );
    let _ = write!(
        array,
        "# railquake campaign plan: {} cases in {} tasks of at most {}, {:.2} s per case ({}).\n# Each task is one shard (--shard auto reads SLURM_ARRAY_TASK_ID/_MIN/_MAX)\n# and replaces its own directory under {dir}/shards whole when it ends.\nset -euo pipefail\n# The shard count, so that a task resubmitted alone (sbatch --array=K) keeps its shard;\n# after that, submit merge.sbatch again.\nexport RAILQUAKE_SHARDS={}\ncd {}\nexec {exe} campaign --shard auto {} --out {}/shards\n",
        z.cases,
        args.tasks,
        z.per_task,
        z.seconds_per_case,
        if z.measured { "measured" } else { "given" },
        args.tasks,
        quoted(&cwd),
        campaign_words(args, z.cpus).join(" "),
        quoted(&dir)
    );
    let merge = format!(
        "#!/bin/bash\n#SBATCH --job-name=railquake-merge\n#SBATCH --cpus-per-task=1\n#SBATCH --mem=512M\n#SBATCH --time=0:30:00\n#SBATCH --output={dir}/logs/merge-%j.out\n{partition}set -euo pipefail\ncd {}\nexec {exe} campaign merge {}/shards --out {}/merged\n",
        quoted(&cwd),
        quoted(&dir),
        quoted(&dir)
    );
    let submit = "#!/bin/sh\n# Submits the array, then the merge once every task has succeeded.\nset -eu\ncd \"$(dirname \"$0\")\"\narray=$(sbatch --parsable campaign.sbatch)\narray=${array%%;*}\nmerge=$(sbatch --parsable --dependency=afterok:\"$array\" merge.sbatch)\necho \"array $array, merge ${merge%%;*}\"\n".to_string();
    Ok(vec![
        ("campaign.sbatch", array, false),
        ("merge.sbatch", merge, false),
        ("submit.sh", submit, true),
    ])
}

fn kubernetes(args: &PlanArgs, z: &Sizing) -> anyhow::Result<Files> {
    let exe = args.railquake.clone().unwrap_or_else(|| "railquake".into());
    let yaml_list = |words: &[String]| -> String {
        words
            .iter()
            .map(|w| format!("\"{}\"", w.replace('\\', "\\\\").replace('"', "\\\"")))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut campaign: Vec<String> = vec![
        exe.clone(),
        "campaign".into(),
        "--shard".into(),
        "auto".into(),
    ];
    campaign.extend(args.campaign.iter().cloned());
    if !args
        .campaign
        .iter()
        .any(|a| a == "--jobs" || a.starts_with("--jobs="))
    {
        campaign.extend(["--jobs".into(), z.cpus.to_string()]);
    }
    campaign.extend(["--out".into(), "/data/shards".into()]);
    let merge: Vec<String> = [
        &exe,
        "campaign",
        "merge",
        "/data/shards",
        "--out",
        "/data/merged",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let job = |name: &str,
               indexed: bool,
               command: &[String],
               cpus: usize,
               mem: u64,
               deadline: f64| {
        let mut y = format!(
            "# railquake campaign plan: {} cases in {} tasks of at most {}, {:.2} s per case.\n# The records, models and /data (a volume shared by every pod) must be\n# where the command names them.\napiVersion: batch/v1\nkind: Job\nmetadata:\n  name: {name}\nspec:\n",
            z.cases, args.tasks, z.per_task, z.seconds_per_case
        );
        if indexed {
            let _ = write!(
                y,
                "  completionMode: Indexed\n  completions: {n}\n  parallelism: {n}\n  backoffLimit: {}\n",
                2 * args.tasks,
                n = args.tasks
            );
        }
        let _ = write!(
            y,
            "  template:\n    spec:\n      restartPolicy: Never\n      activeDeadlineSeconds: {}\n      containers:\n        - name: railquake\n          image: {}\n          command: [{}]\n",
            deadline.ceil() as u64,
            args.image,
            yaml_list(command)
        );
        if indexed {
            let _ = write!(
                y,
                "          env:\n            - name: JOB_COMPLETIONS\n              value: \"{}\"\n",
                args.tasks
            );
        }
        let _ = write!(
            y,
            "          resources:\n            requests: {{cpu: \"{cpus}\", memory: \"{mem}Mi\"}}\n            limits: {{cpu: \"{cpus}\", memory: \"{mem}Mi\"}}\n          volumeMounts:\n            - {{name: data, mountPath: /data}}\n      volumes:\n        - name: data\n          persistentVolumeClaim: {{claimName: railquake-data}}\n"
        );
        y
    };
    let apply = [
        "#!/bin/sh",
        "# Runs the Indexed Job (an earlier one of the same name is deleted first),",
        "# waits until it is Complete or Failed, and on Complete runs the merge.",
        "set -eu",
        "cd \"$(dirname \"$0\")\"",
        "kubectl delete job railquake-campaign railquake-merge --ignore-not-found",
        "kubectl apply -f campaign-job.yaml",
        "while :; do",
        "    state=$(kubectl get job railquake-campaign -o jsonpath='{.status.conditions[?(@.status==\"True\")].type}')",
        "    case \"$state\" in",
        "        *Complete*) break ;;",
        "        *Failed*) echo \"railquake-campaign failed: kubectl describe job railquake-campaign\" >&2; exit 1 ;;",
        "    esac",
        "    sleep 10",
        "done",
        "kubectl apply -f merge-job.yaml",
        "",
    ]
    .join("\n");
    Ok(vec![
        (
            "campaign-job.yaml",
            job(
                "railquake-campaign",
                true,
                &campaign,
                z.cpus,
                z.memory_mib,
                z.time_s,
            ),
            false,
        ),
        (
            "merge-job.yaml",
            job("railquake-merge", false, &merge, 1, 512, 1800.0),
            false,
        ),
        ("apply.sh", apply, true),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_quoted_for_sh_only_when_they_need_it() {
        assert_eq!(quoted("--pga"), "--pga");
        assert_eq!(quoted("0.1,0.3"), "0.1,0.3");
        assert_eq!(quoted("a b"), "'a b'");
        assert_eq!(quoted("it's"), r"'it'\''s'");
        assert_eq!(clock(3725.2), "1:02:06");
    }
}

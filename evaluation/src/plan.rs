//! A campaign's cluster jobs (docs/campaigns.md): a Slurm job array with a
//! dependent merge, or a Kubernetes Indexed Job and its merge Job, sized
//! from a measured cost per case.
//!
//! A task's time limit is three times its share of cases at that cost
//! plus five minutes (per pod in Kubernetes), its memory twice the
//! planning process's peak (at least 512 MiB) and 64 MiB for each further
//! thread.

use std::fmt::Write as _;
use std::path::Path;

/// What a plan runs: the campaign and where.
#[derive(Clone, Debug)]
pub struct Jobs {
    /// Tasks (array indices, completions).
    pub tasks: usize,
    /// The railquake the jobs run.
    pub railquake: String,
    /// Container image (Kubernetes).
    pub image: String,
    /// Slurm partition (`None`: the cluster's default).
    pub partition: Option<String>,
    /// The campaign's own options, as `campaign` takes them, without
    /// `--shard` and `--out`.
    pub campaign: Vec<String>,
}

/// What the plan measured and derived.
#[derive(Clone, Copy, Debug)]
pub struct Sizing {
    /// Cases of the matrix.
    pub cases: usize,
    /// Cases of the largest task.
    pub per_task: usize,
    /// Cost of one case \[s\].
    pub seconds_per_case: f64,
    /// Whether that cost was measured here (or given).
    pub measured: bool,
    /// CPUs of a task.
    pub cpus: usize,
    /// A task's time limit \[s\].
    pub time_s: f64,
    /// A task's memory \[MiB\].
    pub memory_mib: u64,
}

impl Sizing {
    /// Sizes `tasks` tasks of `cases` cases at `seconds_per_case`, each
    /// task running `jobs` threads.
    pub fn new(
        cases: usize,
        tasks: usize,
        (seconds_per_case, measured): (f64, bool),
        jobs: Option<usize>,
    ) -> Self {
        let per_task = cases.div_ceil(tasks.max(1));
        let cpus = jobs.unwrap_or(1).max(1);
        // The model is shared by a task's threads; each further one adds an
        // engine's state and a record's copy, well under 64 MiB.
        let memory_mib = (2.0 * peak_memory_mib().unwrap_or(256.0)).max(512.0).ceil() as u64
            + 64 * (cpus as u64 - 1);
        Self {
            cases,
            per_task,
            seconds_per_case,
            measured,
            cpus,
            time_s: 3.0 * per_task.div_ceil(cpus) as f64 * seconds_per_case + 300.0,
            memory_mib,
        }
    }
}

/// The files of a plan: name, text, whether it is executable.
pub type Files = Vec<(&'static str, String, bool)>;

/// A word quoted for sh.
pub fn quoted(word: &str) -> String {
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
pub fn clock(seconds: f64) -> String {
    let s = seconds.ceil().max(60.0) as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// The campaign's own words, quoted, with `--jobs` set to the task's CPUs.
fn campaign_words(jobs: &Jobs, cpus: usize) -> Vec<String> {
    let mut words: Vec<String> = jobs.campaign.iter().map(|w| quoted(w)).collect();
    if !names_jobs(&jobs.campaign) {
        words.push(format!("--jobs {cpus}"));
    }
    words
}

/// Whether the campaign's words set `--jobs`.
fn names_jobs(words: &[String]) -> bool {
    words
        .iter()
        .any(|a| a == "--jobs" || a.starts_with("--jobs="))
}

/// The Slurm files: `campaign.sbatch` (a job array, one `--shard auto`
/// task per index), `merge.sbatch`, and `submit.sh`, which submits the
/// array and the merge with `--dependency=afterok` on it. `out` is the
/// plan's absolute directory, `cwd` the directory the jobs run in.
pub fn slurm(args: &Jobs, (out, cwd): (&Path, &Path), z: &Sizing) -> Files {
    let exe = quoted(&args.railquake);
    let dir = out.display().to_string();
    let cwd = cwd.display().to_string();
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
    vec![
        ("campaign.sbatch", array, false),
        ("merge.sbatch", merge, false),
        ("submit.sh", submit, true),
    ]
}

/// The Kubernetes files: `campaign-job.yaml` (an Indexed Job;
/// `JOB_COMPLETIONS` set to its completions for `--shard auto`),
/// `merge-job.yaml`, and `apply.sh`, which applies the first, waits for it
/// to complete and applies the second (Jobs have no dependencies of their
/// own). The shards and the merged campaign go to the volume at /data.
pub fn kubernetes(args: &Jobs, z: &Sizing) -> Files {
    let exe = &args.railquake;
    let mut campaign: Vec<String> = [exe.as_str(), "campaign", "--shard", "auto"]
        .map(String::from)
        .to_vec();
    campaign.extend(args.campaign.iter().cloned());
    if !names_jobs(&args.campaign) {
        campaign.extend(["--jobs".into(), z.cpus.to_string()]);
    }
    campaign.extend(["--out".into(), "/data/shards".into()]);
    let merge = [
        exe.as_str(),
        "campaign",
        "merge",
        "/data/shards",
        "--out",
        "/data/merged",
    ]
    .map(String::from);
    let array = Pod {
        command: &campaign,
        cpus: z.cpus,
        memory_mib: z.memory_mib,
        deadline_s: z.time_s,
    };
    let single = Pod {
        command: &merge,
        cpus: 1,
        memory_mib: 512,
        deadline_s: 1800.0,
    };
    vec![
        (
            "campaign-job.yaml",
            job_yaml("railquake-campaign", Some(args.tasks), &array, args, z),
            false,
        ),
        (
            "merge-job.yaml",
            job_yaml("railquake-merge", None, &single, args, z),
            false,
        ),
        ("apply.sh", APPLY_SH.to_string(), true),
    ]
}

/// What one Job's pods run, and with what.
struct Pod<'a> {
    command: &'a [String],
    cpus: usize,
    memory_mib: u64,
    deadline_s: f64,
}

/// A Job's YAML: indexed with `completions` when given.
fn job_yaml(name: &str, completions: Option<usize>, pod: &Pod, args: &Jobs, z: &Sizing) -> String {
    let command = pod
        .command
        .iter()
        .map(|w| format!("\"{}\"", w.replace('\\', "\\\\").replace('"', "\\\"")))
        .collect::<Vec<_>>()
        .join(", ");
    let mut y = format!(
        "# railquake campaign plan: {} cases in {} tasks of at most {}, {:.2} s per case.\n# The records, models and /data (a volume shared by every pod) must be\n# where the command names them.\napiVersion: batch/v1\nkind: Job\nmetadata:\n  name: {name}\nspec:\n",
        z.cases, args.tasks, z.per_task, z.seconds_per_case
    );
    if let Some(n) = completions {
        let _ = write!(
            y,
            "  completionMode: Indexed\n  completions: {n}\n  parallelism: {n}\n  backoffLimit: {}\n",
            2 * n
        );
    }
    let _ = write!(
        y,
        "  template:\n    spec:\n      restartPolicy: Never\n      activeDeadlineSeconds: {}\n      containers:\n        - name: railquake\n          image: {}\n          command: [{command}]\n",
        pod.deadline_s.ceil() as u64,
        args.image,
    );
    if let Some(n) = completions {
        let _ = write!(
            y,
            "          env:\n            - name: JOB_COMPLETIONS\n              value: \"{n}\"\n"
        );
    }
    let (cpus, mem) = (pod.cpus, pod.memory_mib);
    let _ = write!(
        y,
        "          resources:\n            requests: {{cpu: \"{cpus}\", memory: \"{mem}Mi\"}}\n            limits: {{cpu: \"{cpus}\", memory: \"{mem}Mi\"}}\n          volumeMounts:\n            - {{name: data, mountPath: /data}}\n      volumes:\n        - name: data\n          persistentVolumeClaim: {{claimName: railquake-data}}\n"
    );
    y
}

/// Runs the Indexed Job (an earlier one of the same name is deleted first),
/// waits until it is Complete or Failed, and on Complete runs the merge.
const APPLY_SH: &str = r#"#!/bin/sh
# Runs the Indexed Job (an earlier one of the same name is deleted first),
# waits until it is Complete or Failed, and on Complete runs the merge.
set -eu
cd "$(dirname "$0")"
kubectl delete job railquake-campaign railquake-merge --ignore-not-found
kubectl apply -f campaign-job.yaml
while :; do
    state=$(kubectl get job railquake-campaign -o jsonpath='{.status.conditions[?(@.status=="True")].type}')
    case "$state" in
        *Complete*) break ;;
        *Failed*) echo "railquake-campaign failed: kubectl describe job railquake-campaign" >&2; exit 1 ;;
    esac
    sleep 10
done
kubectl apply -f merge-job.yaml
"#;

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

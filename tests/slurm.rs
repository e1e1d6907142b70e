//! A campaign on a real Slurm cluster (docs/campaigns.md, "Campaigns on a cluster"):
//! `scripts/slurm-local.sh` installs Debian's slurm-wlm and munge when
//! missing and starts a one-node cluster on this machine; `campaign plan
//! --scheduler slurm` writes the array and its merge; `submit.sh` submits
//! them through `sbatch` (the merge `afterok` on the array); and the merged
//! cases.csv must be byte for byte that of a single-process `campaign` of
//! the same matrix.
//!
//! It installs Debian packages and runs their daemons, which needs root, so
//! `cargo test` reports it ignored with that reason; `.ci/run` (as root)
//! runs it with `cargo test --release --test slurm -- --ignored`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn ok(out: Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The matrix: FEMA far-field records 01 and 06 × both orientations
/// × one speed × two PGA levels on ss32 (12 modes), eight cases.
const MATRIX: [&str; 15] = [
    "--bridge",
    "reduced-models/models/bridges/ss32.toml",
    "--train",
    "reduced-models/models/trains/manchester-8.toml",
    "--records",
    "data/ground-motions/fema-p695/farfield-01-RSN953.csv",
    "data/ground-motions/fema-p695/farfield-06-RSN174.csv",
    "--speeds",
    "200",
    "--pga",
    "0.1,0.3",
    "--modes",
    "12",
    "--vertical-ratio",
    "0.6667",
];

/// The cluster, stopped when the test ends however it ends.
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn start(dir: &Path) -> (Self, String) {
        // Built first, so that a start that fails half-way is stopped too.
        let cluster = Self {
            dir: dir.to_path_buf(),
        };
        let out = Command::new(root().join("scripts/slurm-local.sh"))
            .arg("start")
            .env("RAILQUAKE_SLURM", dir)
            .output()
            .unwrap();
        let printed = ok(out, "scripts/slurm-local.sh start");
        let conf = printed
            .lines()
            .find_map(|l| l.strip_prefix("SLURM_CONF="))
            .unwrap_or_else(|| panic!("no SLURM_CONF in {printed}"))
            .to_string();
        (cluster, conf)
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(root().join("scripts/slurm-local.sh"))
            .arg("stop")
            .env("RAILQUAKE_SLURM", &self.dir)
            .output();
    }
}

#[test]
#[ignore = "needs root: installs slurm-wlm and munge (apt-get) and runs their daemons; .ci/run runs it"]
fn a_slurm_array_campaign_merges_into_the_single_process_one() {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("slurm");
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let (_cluster, conf) = Cluster::start(&tmp.join("cluster"));
    let plan = tmp.join("plan");
    let railquake = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_railquake"))
            .args(args)
            .current_dir(root())
            .output()
            .unwrap()
    };
    let mut args = vec![
        "campaign",
        "plan",
        "--scheduler",
        "slurm",
        "--tasks",
        "4",
        "--out",
        plan.to_str().unwrap(),
        "--",
    ];
    args.extend_from_slice(&MATRIX);
    let planned = ok(railquake(&args), "campaign plan");
    assert!(
        planned.contains("8 cases in 4 tasks of at most 2"),
        "{planned}"
    );
    let submitted = ok(
        Command::new("sh")
            .arg(plan.join("submit.sh"))
            .env("SLURM_CONF", &conf)
            .output()
            .unwrap(),
        "submit.sh",
    );
    let merge_job = submitted
        .split_whitespace()
        .last()
        .unwrap_or_else(|| panic!("{submitted}"))
        .to_string();
    // The merge ends after the array (afterok): wait for it to leave the
    // queue.
    let started = Instant::now();
    loop {
        let queue = Command::new("squeue")
            .args(["-h", "-o", "%i %T"])
            .env("SLURM_CONF", &conf)
            .output()
            .unwrap();
        let queue = ok(queue, "squeue");
        if queue.trim().is_empty() {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "still queued after 10 min: {queue}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    let logs = std::fs::read_dir(plan.join("logs")).unwrap().count();
    assert_eq!(logs, 5, "four array tasks and the merge log");
    let merged = plan.join("merged/cases.csv");
    assert!(
        merged.exists(),
        "merge job {merge_job} wrote nothing: {}",
        std::fs::read_to_string(plan.join(format!("logs/merge-{merge_job}.out")))
            .unwrap_or_default()
    );
    let single = tmp.join("single");
    let mut args = vec!["campaign", "--out", single.to_str().unwrap()];
    args.extend_from_slice(&MATRIX);
    ok(railquake(&args), "single-process campaign");
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(single.join("cases.csv")).unwrap(),
        "the merged cases.csv differs from the single run's"
    );
}

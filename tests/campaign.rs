//! `railquake campaign`: the case rows, the shard split and the merge, and
//! a campaign on nonlinear contact.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn railquake(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_railquake"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    out
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn campaign(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "campaign",
        "--bridge",
        "reduced-models/models/bridges/viaduct-10x32.toml",
        "--train",
        "reduced-models/models/trains/crh380a-8.toml",
        "--records",
        "data/ground-motions/fema-p695/farfield-06-RSN174.csv",
        "--speeds",
        "300",
        "--pga",
        "0.1,0.3",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    railquake(&args)
}

/// The lines of a cases.csv.
fn rows(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

/// Two shards merged give the same cases.csv as the whole matrix at once,
/// byte for byte (the engine is deterministic), and the summary and
/// plots are written. Every case at ≥ 0.1 g fires the 40 gal trigger
/// (0.98 m/s² > 0.4 m/s² of the horizontal vector the record is scaled to).
#[test]
fn shards_merge_into_the_whole_matrix() {
    let whole = dir("campaign-whole");
    ok(campaign(&whole, &[]));
    let rows = rows(&whole.join("cases.csv"));
    // One record, two orientations, one speed, two PGA levels.
    assert_eq!(rows.len(), 1 + 4);
    let header: Vec<&str> = rows[0].split(',').collect();
    let pga_trigger = header
        .iter()
        .position(|h| *h == "legacy_pga_trigger_s")
        .unwrap();
    for r in &rows[1..] {
        let f: Vec<&str> = r.split(',').collect();
        assert!(!f[pga_trigger].is_empty(), "{r}");
    }
    for f in [
        "summary.json",
        "meta.json",
        "fragility.png",
        "lead_times.png",
    ] {
        assert!(whole.join(f).exists(), "{f}");
    }
    let (s1, s2) = (dir("campaign-s1"), dir("campaign-s2"));
    ok(campaign(&s1, &["--shard", "1/2"]));
    ok(campaign(&s2, &["--shard", "2/2"]));
    let merged = dir("campaign-merged");
    ok(railquake(&[
        "campaign",
        "merge",
        s1.to_str().unwrap(),
        s2.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]));
    // Byte for byte: the rows hold results only (wall times are in
    // timings.csv).
    assert_eq!(
        std::fs::read(merged.join("cases.csv")).unwrap(),
        std::fs::read(whole.join("cases.csv")).unwrap()
    );
    // A shard alone is not the whole campaign.
    let err = railquake(&[
        "campaign",
        "merge",
        s1.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(!err.status.success());
    assert!(String::from_utf8_lossy(&err.stderr).contains("missing"));
}

#[test]
fn a_bad_shard_is_refused() {
    let out = campaign(&dir("campaign-bad"), &["--shard", "3/2"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--shard"));
}

/// `campaign --predict` on one record: summary.json carries, per lead and
/// σ, the four deciders with their counts and median lead, and the
/// fragility fits; the legacy PGA decider stops in every case at lead 0 by
/// definition, a predictive stop at lead L leads the first 40 gal by L
/// (the record is preceded by still ground), and every count is within the
/// cases; a train TOML without brakes is refused by name.
#[test]
fn predict_summarises_the_four_deciders() {
    let out = dir("campaign-predict");
    ok(campaign(
        &out,
        &[
            "--predict",
            "--modes",
            "20",
            "--leads",
            "0,5",
            "--sigmas",
            "0.3",
            "--members",
            "2",
            "--positions",
            "on",
            "--across",
            "h1",
        ],
    ));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let groups = s["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 2);
    for g in groups {
        let cases = g["cases"].as_u64().unwrap();
        assert_eq!(cases, 2, "{g}");
        for d in ["predictive", "reactive", "legacy_pga", "legacy_si"] {
            let v = &g["deciders"][d];
            for k in ["stops", "unnecessary_stops", "missed_dangers"] {
                assert!(v[k].as_u64().unwrap() <= cases, "{d}.{k}: {v}");
            }
            assert!(v.get("median_lead_s").is_some(), "{d}: {v}");
        }
        assert_eq!(g["deciders"]["legacy_pga"]["stops"], cases);
        assert_eq!(g["deciders"]["legacy_pga"]["median_lead_s"], 0.0);
        let lead = g["lead_s"].as_f64().unwrap();
        if let Some(m) = g["deciders"]["predictive"]["median_lead_s"].as_f64() {
            assert!((m - lead).abs() < 1e-9, "predictive lead {m} at L = {lead}");
        }
    }
    for im in ["pga_g", "psa_1s_g"] {
        for name in ["derailment_factor", "offload_factor", "unloading_rate"] {
            let f = &s["fragility"][im][name];
            assert!(
                f["median"].is_f64() || f["reason"].is_string(),
                "{im} {name}: {f}"
            );
        }
    }
    assert!(out.join("predict.csv").is_file() && out.join("deciders.png").is_file());
    let nobrakes = dir("campaign-predict-nobrakes");
    let refused = railquake(&[
        "campaign",
        "--predict",
        "--bridge",
        "reduced-models/models/bridges/ss32.toml",
        "--train",
        "reduced-models/models/trains/moving-force.toml",
        "--records",
        "data/ground-motions/fema-p695/farfield-06-RSN174.csv",
        "--speeds",
        "300",
        "--pga",
        "0.3",
        "--modes",
        "4",
        "--out",
        nobrakes.to_str().unwrap(),
    ]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("[brakes]"), "{err}");
}

/// `--shard auto` as two Slurm array tasks: each writes its own directory
/// under --out; a task run again (a retry) replaces its directory whole;
/// `merge` of the parent joins them into the whole matrix, and refuses a
/// shard still being written, a shard missing a case and a shard of
/// another matrix, each by name.
#[test]
fn auto_shards_replace_themselves_and_merge_refuses_partial_or_foreign_ones() {
    let out = dir("campaign-auto");
    let task = |id: &str, extra: &[&str]| {
        let mut args = vec![
            "campaign",
            "--bridge",
            "reduced-models/models/bridges/viaduct-10x32.toml",
            "--train",
            "reduced-models/models/trains/crh380a-8.toml",
            "--records",
            "data/ground-motions/fema-p695/farfield-06-RSN174.csv",
            "--speeds",
            "300",
            "--shard",
            "auto",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = Command::new(env!("CARGO_BIN_EXE_railquake"))
            .args(&args)
            .current_dir(root())
            .env("SLURM_ARRAY_TASK_ID", id)
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_ARRAY_TASK_MAX", "1")
            .output()
            .unwrap();
        ok(o)
    };
    task("0", &["--pga", "0.1,0.3"]);
    task("1", &["--pga", "0.1,0.3"]);
    task("1", &["--pga", "0.1,0.3"]);
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(sorted, ["shard-0001-of-0002", "shard-0002-of-0002"]);
    let merged = dir("campaign-auto-merged");
    let merge = |from: &Path| {
        railquake(&[
            "campaign",
            "merge",
            from.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ])
    };
    ok(merge(&out));
    assert_eq!(rows(&merged.join("cases.csv")).len(), 1 + 4);
    let refused = |o: Output, says: &str| {
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(!o.status.success() && err.contains(says), "{says}: {err}");
    };
    // A shard being written (or killed while it was), its finished
    // directory not there: refused by name. Beside a finished one it is a
    // leftover of a killed run, and ignored.
    let partial = out.join("shard-0002-of-0002.partial-12345-1");
    std::fs::create_dir_all(&partial).unwrap();
    ok(merge(&out));
    let finished = out.join("shard-0002-of-0002");
    let aside = dir("campaign-auto-aside");
    std::fs::rename(&finished, &aside).unwrap();
    refused(merge(&out), "shard-0002-of-0002 is missing");
    std::fs::rename(&aside, &finished).unwrap();
    std::fs::remove_dir_all(&partial).unwrap();
    // A shard that lost a case.
    let second = out.join("shard-0002-of-0002/cases.csv");
    let whole = std::fs::read_to_string(&second).unwrap();
    let cut: Vec<&str> = whole.lines().take(2).collect();
    std::fs::write(&second, cut.join("\n") + "\n").unwrap();
    refused(
        merge(&out),
        "a partial or foreign shard: shard 2/2 takes 2 cases, it holds 1",
    );
    std::fs::write(&second, whole).unwrap();
    // A shard of another matrix (another PGA list).
    task("1", &["--pga", "0.1,0.2"]);
    refused(merge(&out), "belongs to a different campaign");
}

/// `campaign plan --scheduler kubernetes` writes an Indexed Job of the
/// asked completions, with JOB_COMPLETIONS for `--shard auto` and the
/// campaign's own options, and its merge Job; the Slurm plan writes an
/// array over the same tasks whose merge waits on it (afterok).
#[test]
fn plans_name_the_same_matrix_for_both_schedulers() {
    let matrix = [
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
    ];
    let plan = |scheduler: &str, out: &Path| {
        let mut args = vec![
            "campaign",
            "plan",
            "--scheduler",
            scheduler,
            "--tasks",
            "4",
            "--seconds-per-case",
            "2",
            "--out",
            out.to_str().unwrap(),
            "--",
        ];
        args.extend_from_slice(&matrix);
        ok(railquake(&args))
    };
    let k8s = dir("plan-kubernetes");
    let printed = plan("kubernetes", &k8s);
    assert!(String::from_utf8_lossy(&printed.stdout).contains("8 cases in 4 tasks of at most 2"));
    let job = std::fs::read_to_string(k8s.join("campaign-job.yaml")).unwrap();
    for line in [
        "completionMode: Indexed",
        "completions: 4",
        "parallelism: 4",
        "- name: JOB_COMPLETIONS\n              value: \"4\"",
        "\"campaign\", \"--shard\", \"auto\", \"--bridge\"",
        "\"--pga\", \"0.1,0.3\"",
    ] {
        assert!(job.contains(line), "{line}: {job}");
    }
    let merge = std::fs::read_to_string(k8s.join("merge-job.yaml")).unwrap();
    assert!(merge.contains("\"merge\", \"/data/shards\"") && !merge.contains("Indexed"));
    let slurm = dir("plan-slurm");
    plan("slurm", &slurm);
    let array = std::fs::read_to_string(slurm.join("campaign.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=0-3") && array.contains("campaign --shard auto"));
    // 2 cases of 2 s on one CPU, three times over, plus five minutes.
    assert!(array.contains("#SBATCH --time=0:05:12"), "{array}");
    assert!(array.contains("export RAILQUAKE_SHARDS=4"), "{array}");
    let submit = std::fs::read_to_string(slurm.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterok:"));
    // The plan sets --shard and --out itself.
    let mut args = vec![
        "campaign",
        "plan",
        "--scheduler",
        "slurm",
        "--tasks",
        "2",
        "--out",
    ];
    let again = dir("plan-refused");
    args.push(again.to_str().unwrap());
    args.extend_from_slice(&["--", "--shard", "1/2"]);
    args.extend_from_slice(&matrix);
    let o = railquake(&args);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("without --shard and --out"));
}

/// `campaign --contact nonlinear` runs each case's core on the contact
/// section: manchester-8 at 200 km/h over ss32 (12 modes), the rocking
/// record at 0.6 g, gives `simulate --contact nonlinear`'s peaks for the
/// same crossing (the same engine on the same package: equal to the CSV's
/// printed digits), not the linked campaign's.
#[test]
fn a_campaign_on_contact_runs_the_core_on_contact() {
    let out = dir("campaign-contact");
    std::fs::create_dir_all(&out).unwrap();
    let record = common::rocking_record(&out);
    let run = |name: &str, extra: &[&str]| -> Vec<String> {
        let d = out.join(name);
        let mut args = vec![
            "campaign",
            "--bridge",
            "reduced-models/models/bridges/ss32.toml",
            "--train",
            "reduced-models/models/trains/manchester-8.toml",
            "--records",
            record.to_str().unwrap(),
            "--speeds",
            "200",
            "--pga",
            "0.6",
            "--modes",
            "12",
            "--across",
            "h1",
            "--out",
            d.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        ok(railquake(&args));
        let meta = std::fs::read_to_string(d.join("meta.json")).unwrap();
        let contact = if extra.is_empty() {
            "linked"
        } else {
            "nonlinear"
        };
        assert!(
            meta.contains(&format!("\"contact\": \"{contact}\"")),
            "{meta}"
        );
        rows(&d.join("cases.csv"))
    };
    let on_contact = run("nonlinear", &["--contact", "nonlinear"]);
    let linked = run("linked", &[]);
    let header: Vec<&str> = on_contact[0].split(',').collect();
    let field = |row: &str, name: &str| -> f64 {
        let k = header.iter().position(|h| *h == name).unwrap();
        row.split(',').nth(k).unwrap().parse().unwrap()
    };
    let (row, linked_row) = (&on_contact[1], &linked[1]);
    let entry = format!("--entry-time={}", field(row, "entry_time_s"));
    let sim = out.join("simulate");
    // The campaign's vertical: 2/3 of h1.
    let vertical = (2.0f64 / 3.0).to_string();
    let mut args = common::SIMULATE_SS32.to_vec();
    args.extend_from_slice(&[
        "--record",
        record.to_str().unwrap(),
        "--pga",
        "0.6",
        &entry,
        "--vertical-ratio",
        &vertical,
        "--contact",
        "nonlinear",
        "--out",
        sim.to_str().unwrap(),
    ]);
    ok(railquake(&args));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sim.join("summary.json")).unwrap()).unwrap();
    let d = field(row, "peak_D");
    let simulated = summary["peak_derailment_factor"].as_f64().unwrap();
    // The CSV prints 7 significant digits.
    assert!(
        (d / simulated - 1.0).abs() < 1e-6,
        "campaign D {d}, simulate {simulated}"
    );
    assert_ne!(
        field(linked_row, "peak_D"),
        d,
        "the linked campaign's D is another"
    );
}

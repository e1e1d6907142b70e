//! `railquake verify` on a small matrix: two bundled FEMA P695
//! far-field records × 300 km/h × 0.2 g, viaduct-10x32 with crh380a-8 and the
//! default 60 modes. The tolerances are re-checked here from the reported
//! peaks, not taken from the report's own pass flags.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn reduced_model_is_within_the_stated_tolerances_of_the_full_model() {
    let out_dir = std::env::temp_dir().join(format!("railquake-verify-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_railquake"))
        .current_dir(root())
        .args([
            "verify",
            "--bridge",
            "reduced-models/models/bridges/viaduct-10x32.toml",
            "--train",
            "reduced-models/models/trains/crh380a-8.toml",
            "--records",
            "data/ground-motions/fema-p695/farfield-01-RSN953.csv",
            "data/ground-motions/fema-p695/farfield-06-RSN174.csv",
            "--speeds",
            "300",
            "--pga",
            "0.2",
            "--json",
            "--out",
        ])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let cases = report["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        let (r, f) = (&c["reduced"], &c["full"]);
        for key in [
            "peak_derailment_factor",
            "peak_offload_factor",
            "peak_unloading_rate",
        ] {
            let (a, b) = (r[key].as_f64().unwrap(), f[key].as_f64().unwrap());
            assert!(b > 0.05, "{key}: the full model barely moved ({b})");
            // 2 % relative: the accuracy the reduced model is held to against
            // independent references; 60 modes measured within 0.5 % of the
            // full model on six far-field records (README, "Reduced against
            // full"). An absolute band would pass a 40 % error on D = 0.05.
            let ok = (a / b - 1.0).abs() <= 0.02;
            assert!(ok, "{}: {key} reduced {a} full {b}", c["record"]);
        }
        let observations = f["observations"].as_object().unwrap();
        assert_eq!(observations.len(), 3);
        for (name, fo) in observations {
            for key in ["peak_disp_z", "peak_disp_y"] {
                let (a, b) = (
                    r["observations"][name][key].as_f64().unwrap(),
                    fo[key].as_f64().unwrap(),
                );
                assert!(
                    (a / b - 1.0).abs() <= 0.02,
                    "{name} {key}: reduced {a} full {b}"
                );
            }
        }
        assert_eq!(r["max_advisory"], f["max_advisory"]);
        assert_eq!(c["pass"], Value::Bool(true));
    }
    assert_eq!(report["all_pass"], Value::Bool(true));
    for plot in ["worst_case.png", "peaks_scatter.png", "report.json"] {
        assert!(out_dir.join(plot).is_file(), "{plot} missing");
    }
    std::fs::remove_dir_all(&out_dir).unwrap();
}

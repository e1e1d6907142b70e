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

/// `railquake verify ARGS --json --out OUT`: its JSON report.
fn verify(args: &[&str], out: &std::path::Path) -> Value {
    let run = Command::new(env!("CARGO_BIN_EXE_railquake"))
        .current_dir(root())
        .arg("verify")
        .args(args)
        .arg("--json")
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_slice(&run.stdout).unwrap()
}

#[test]
fn reduced_model_is_within_the_stated_tolerances_of_the_full_model() {
    let out_dir = std::env::temp_dir().join(format!("railquake-verify-{}", std::process::id()));
    let report = verify(
        &[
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
        ],
        &out_dir,
    );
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
            // full model on six far-field records (docs/verification.md). An
            // absolute band would pass a 40 % error on D = 0.05.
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

/// `verify --contact nonlinear` on a small matrix: a 2 s record of lateral
/// rocking at 1.5 Hz × 200 km/h × 0.3 and 1.2 g, ss32 with manchester-8.
/// The report has its keys; its figures are re-derived from its cases
/// (the lowest PGA with a lift, the linear U there, and whether each
/// indicator's agreement flags match verify's tolerances); the plot exists.
#[test]
fn the_linear_model_is_compared_with_the_nonlinear_contact() {
    let out_dir =
        std::env::temp_dir().join(format!("railquake-verify-contact-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    let record = out_dir.join("rocking.csv");
    let mut text = String::from("# units: g\n# columns: time_s,h1_g,h2_g\n");
    for k in 0..=400 {
        let t = k as f64 * 0.005;
        let a = (2.0 * std::f64::consts::PI * 1.5 * t).sin();
        text.push_str(&format!("{t:.4},{a:.6e},0.0\n"));
    }
    std::fs::write(&record, text).unwrap();
    let record = record.to_str().unwrap();
    let report = verify(
        &[
            "--bridge",
            "reduced-models/models/bridges/ss32.toml",
            "--train",
            "reduced-models/models/trains/manchester-8.toml",
            "--speeds",
            "200",
            "--pga",
            "0.3,1.2",
            "--modes",
            "12",
            "--contact",
            "nonlinear",
            "--records",
            record,
        ],
        &out_dir,
    );
    let cases = report["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        for (name, p) in c["peaks"].as_object().unwrap() {
            let (l, n) = (
                p["linear"].as_f64().unwrap(),
                p["nonlinear"].as_f64().unwrap(),
            );
            let agree = if n < 0.4 {
                (l - n).abs() <= 0.02
            } else {
                (l / n - 1.0).abs() <= 0.05
            };
            assert_eq!(p["agree"], Value::Bool(agree), "{name}: {p}");
        }
        assert!(c["contact"]["derailed"].is_boolean());
    }
    // 0.3 g keeps the wheels down, 1.2 g rocks one off its rail.
    let lifted: Vec<&Value> = cases.iter().filter(|c| c["wheel_lift"] == true).collect();
    assert_eq!(lifted.len(), 1, "{cases:?}");
    let onset = &report["first_wheel_lift"][0];
    assert_eq!(onset["first_lift_pga_g"], lifted[0]["pga_g"]);
    assert_eq!(
        onset["linear_u_at_first_lift"],
        lifted[0]["peaks"]["unloading_rate"]["linear"]
    );
    assert!(out_dir.join("contact_divergence.png").exists());
}

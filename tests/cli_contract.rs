//! The CLI contract (README, "CLI") for the foundation commands: JSON keys that
//! external checks rely on, the closed form through the whole pipeline, and
//! clear errors for bad input.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn railquake(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railquake"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

/// Fails the test with the command's stderr unless it succeeded.
fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn json(out: &Output) -> Value {
    assert_ok(out);
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `modes --json` carries the contract's keys, and its first vertical
/// frequency is the Euler–Bernoulli one (the closed-form tests cover the
/// rest; this checks the numbers survive the CLI).
#[test]
fn modes_json_has_the_contract_keys() {
    let v = json(&railquake(&[
        "modes",
        "reduced-models/models/bridges/yang-yau-beam.toml",
        "--count",
        "12",
        "--json",
    ]));
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 12);
    // Each key with a value in its range: n counts from 1, frequencies rise,
    // Rayleigh damping ratios are small and positive, effective-mass
    // ratios are fractions, the dominant direction is one of four.
    let mut last_freq = 0.0;
    for (i, m) in modes.iter().enumerate() {
        assert_eq!(m["n"].as_u64(), Some(i as u64 + 1), "{m}");
        let f = m["freq_hz"].as_f64().unwrap();
        assert!(f > 0.0 && f >= last_freq, "{m}");
        last_freq = f;
        let zeta = m["damping_ratio"].as_f64().unwrap();
        assert!(zeta > 0.0 && zeta < 0.2, "{m}");
        assert!(
            ["vertical", "lateral", "longitudinal", "torsion"]
                .contains(&m["dominant"].as_str().unwrap()),
            "{m}"
        );
        for d in ["x", "y", "z"] {
            assert!(m["participation"][d].as_f64().unwrap().is_finite(), "{m}");
            let r = m["effective_mass_ratio"][d].as_f64().unwrap();
            assert!((0.0..=1.0 + 1e-9).contains(&r), "{m}");
        }
    }
    let first_vertical = modes.iter().find(|m| m["dominant"] == "vertical").unwrap();
    let exact = std::f64::consts::PI / (2.0 * 625.0) * (2.87e9 * 2.90 / 2303.0f64).sqrt();
    let f = first_vertical["freq_hz"].as_f64().unwrap();
    assert!((f - exact).abs() < 1e-3 * exact, "{f} vs {exact}");
}

#[test]
fn build_then_inspect_round_trips() {
    let dir = tempdir("build");
    let pkg = dir.join("ss32.rqmp");
    let out = railquake(&[
        "build",
        "reduced-models/models/bridges/ss32.toml",
        "--vehicles",
        "reduced-models/models/vehicles/manchester.toml",
        "reduced-models/models/trains/yang-yau-sprung-mass.toml",
        "--modes",
        "10",
        "-o",
        pkg.to_str().unwrap(),
    ]);
    assert_ok(&out);
    let v = json(&railquake(&["inspect", pkg.to_str().unwrap(), "--json"]));
    assert_eq!(v["provenance"]["bridge"], "ss32");
    assert_eq!(v["modes"].as_array().unwrap().len(), 10);
    let names: Vec<&str> = v["vehicles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["manchester", "sprung-mass"]);
    assert_eq!(v["observe"][0]["name"], "midspan");
    // The limits, each with its standard, and the form that decides.
    assert_eq!(v["limits"]["decide_on"], "standard");
    assert_eq!(v["limits"]["by_name"]["jnr_index"]["standard"], "JNR/RTRI");
    assert_eq!(v["limits"]["by_name"]["derailment_2m"]["value"], 0.8);
}

/// A bridge whose `[limits]` names a standard the build does not know is
/// refused, the field named.
#[test]
fn a_limit_of_an_unknown_standard_is_refused_by_field() {
    let dir = tempdir("limits");
    let bridge = dir.join("b.toml");
    let text = std::fs::read_to_string("reduced-models/models/bridges/ss32.toml").unwrap()
        + "\n[limits]\njnr_index = { value = 1.0, standard = \"UIC 518\" }\n";
    std::fs::write(&bridge, text).unwrap();
    let out = railquake(&[
        "build",
        bridge.to_str().unwrap(),
        "--vehicles",
        "reduced-models/models/vehicles/crh380a.toml",
        "--modes",
        "4",
        "-o",
        dir.join("p.rqmp").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("limits.jnr_index.standard") && err.contains("UIC 518"),
        "{err}"
    );
}

#[test]
fn a_corrupted_package_is_rejected_with_the_reason() {
    let dir = tempdir("corrupt");
    let pkg = dir.join("p.rqmp");
    assert!(railquake(&[
        "build",
        "reduced-models/models/bridges/yang-yau-beam.toml",
        "--vehicles",
        "reduced-models/models/vehicles/moving-force.toml",
        "--modes",
        "4",
        "-o",
        pkg.to_str().unwrap()
    ])
    .status
    .success());
    let mut bytes = std::fs::read(&pkg).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 1;
    std::fs::write(&pkg, &bytes).unwrap();
    let out = railquake(&["inspect", pkg.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("checksum mismatch"));
}

#[test]
fn a_bad_bridge_field_is_named() {
    let dir = tempdir("badfield");
    let text = std::fs::read_to_string(root().join("reduced-models/models/bridges/ss32.toml"))
        .unwrap()
        .replace("area = 8.9", "area = -8.9");
    let file = dir.join("bad.toml");
    std::fs::write(&file, text).unwrap();
    let out = railquake(&["modes", file.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("girder.area") && err.contains("positive"),
        "{err}"
    );
}

#[test]
fn vehicle_modes_json_lists_the_sprung_mass_frequency() {
    let v = json(&railquake(&[
        "vehicle-modes",
        "reduced-models/models/vehicles/sprung-mass.toml",
        "--json",
    ]));
    let f = v["modes"][0]["freq_hz"].as_f64().unwrap();
    let exact = (1595e3f64 / 5750.0).sqrt() / (2.0 * std::f64::consts::PI);
    assert!((f - exact).abs() < 1e-12 * exact);
}

fn tempdir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `simulate` of manchester-8 at 200 km/h over ss32 (12 modes) into `out`,
/// with the case's own options.
fn simulate_ss32(out: &Path, extra: &[&str]) -> Output {
    let mut args = common::SIMULATE_SS32.to_vec();
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    railquake(&args)
}

/// `simulate` writes the summary keys of the CLI contract (README, "CLI") and a time series, for a
/// real record through the whole pipeline (build in memory, read, map, scale),
/// for the reduced and for the full-order model.
#[test]
fn simulate_writes_the_contract_outputs() {
    for model in ["reduced", "full"] {
        check_simulate_outputs(model);
    }
}

fn check_simulate_outputs(model: &str) {
    let dir = tempdir(&format!("simulate-{model}"));
    let mut extra = vec![
        "--record",
        "data/ground-motions/el-centro-1940/elcentro-ns-chopra.csv",
        "--pga",
        "0.2",
        "--vertical-ratio",
        "0.5",
        "--duration",
        "12",
    ];
    if model == "full" {
        extra.push("--full");
    }
    assert_ok(&simulate_ss32(&dir, &extra));
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    const PEAKS: [&str; 6] = [
        "peak_derailment_factor",
        "peak_offload_factor",
        "peak_unloading_rate",
        "peak_lateral_axle_force_ratio",
        "peak_carbody_acc_z",
        "peak_carbody_acc_y",
    ];
    for key in PEAKS.iter().chain(&[
        "max_advisory",
        "contact_loss_events",
        "modes",
        "dt",
        "wall_time_s",
        "realtime_factor",
    ]) {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    // Values in their ranges: peaks are non-negative numbers (the record
    // moves the train: D is not 0), the advisory a level's name, the step
    // the default.
    for key in PEAKS {
        let v = s[key].as_f64().unwrap();
        assert!(v.is_finite() && v >= 0.0, "{key} = {v}");
    }
    assert!(s["peak_derailment_factor"].as_f64().unwrap() > 0.0);
    assert!(["Clear", "Caution", "ServiceBrake", "EmergencyBrake"]
        .contains(&s["max_advisory"].as_str().unwrap()));
    assert_eq!(s["dt"].as_f64(), Some(1e-3));
    assert!(s["realtime_factor"].as_f64().unwrap() > 0.0);
    assert_eq!(s["model"], model);
    assert!(
        s["observations"]["midspan"]["peak_disp_z"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    // Each level's first time: null (never) or a time within the run, in
    // the levels' order.
    let mut previous = 0.0;
    for level in ["Caution", "ServiceBrake", "EmergencyBrake"] {
        let t = &s["first_advisory_time_s"][level];
        match t.as_f64() {
            Some(t) => {
                assert!((previous..=12.0).contains(&t), "{level} at {t}");
                previous = t;
            }
            None => assert!(t.is_null(), "{level}: {t}"),
        }
    }
    // PGA scaled to 0.2 g of the horizontal (single) component.
    assert!((s["legacy"]["pga_mps2"].as_f64().unwrap() - 0.2 * 9.80665).abs() < 1e-9);
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t_s,") && header.contains("midspan_disp_z_m"));
    assert!(csv.lines().count() > 500);
}

/// Track options that cannot be honoured are refused with the reason.
#[test]
fn bad_track_options_are_refused() {
    let dir = tempdir("badtrack");
    let base = [
        "simulate",
        "--train",
        "reduced-models/models/trains/moving-force.toml",
        "--speed",
        "100",
        "--out",
        dir.to_str().unwrap(),
    ];
    let mut unknown = base.to_vec();
    unknown.extend([
        "--bridge",
        "reduced-models/models/bridges/ss32.toml",
        "--modes",
        "4",
    ]);
    unknown.extend(["--irregularity", "german-medium"]);
    let out = railquake(&unknown);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown --irregularity"));
    let pkg = dir.join("ss32.rqmp");
    let built = railquake(&[
        "build",
        "reduced-models/models/bridges/ss32.toml",
        "--vehicles",
        "reduced-models/models/trains/moving-force.toml",
        "--modes",
        "4",
        "--irregularity",
        "german-low",
        "-o",
        pkg.to_str().unwrap(),
    ]);
    assert_ok(&built);
    let mut full_from_package = base.to_vec();
    full_from_package.extend(["--model", pkg.to_str().unwrap(), "--full"]);
    let out = railquake(&full_from_package);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--full needs --bridge"));
}

#[test]
fn simulate_names_a_bad_record_line() {
    let dir = tempdir("badrecord");
    let record = dir.join("bad.csv");
    std::fs::write(&record, "time,acc (g)\n0,0\n0.01,0.1\n0.02,oops\n").unwrap();
    let out = railquake(&[
        "simulate",
        "--bridge",
        "reduced-models/models/bridges/ss32.toml",
        "--train",
        "reduced-models/models/trains/moving-force.toml",
        "--speed",
        "100",
        "--record",
        record.to_str().unwrap(),
        "--modes",
        "4",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("line 4") && err.contains("not a number"),
        "{err}"
    );
}

/// `railquake demo` runs the whole chain over iceoryx2, prints the timeline
/// and a summary, writes the plot, and exits 0; two at once do not meet.
#[test]
fn the_demo_runs_end_to_end_twice_at_once() {
    let dirs = [tempdir("demo-a"), tempdir("demo-b")];
    let runs: Vec<_> = dirs
        .iter()
        .map(|d| {
            Command::new(env!("CARGO_BIN_EXE_railquake"))
                .args(["demo", "--out", d.to_str().unwrap()])
                .current_dir(root())
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for (run, dir) in runs.into_iter().zip(&dirs) {
        let out = run.wait_with_output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            text.contains("advisory timeline") && text.contains("ServiceBrake"),
            "{text}"
        );
        assert!(text.contains("gaps 0, out of order 0, invalid 0"), "{text}");
        // The bundled decision table answers in both cases, and the second
        // case's truth needs the brake the table chose.
        assert_eq!(
            text.matches("decision table at the forecast").count(),
            2,
            "{text}"
        );
        assert!(text.contains("→ continue"), "{text}");
        assert!(
            text.contains("continue EXCEEDS") && text.contains("→ emergency_brake"),
            "{text}"
        );
        for name in [
            "demo.png",
            "advisories.csv",
            "demo-braking.png",
            "advisories-braking.csv",
        ] {
            assert!(dir.join(name).is_file(), "{name}");
        }
    }
}

/// `spectrum --json` carries the contract's keys for a one-component record
/// (at the top level) and a two-component one (under `components`), the
/// values are the library's (Chopra's El Centro ζ = 2 % at 0.5 s: 0.0679 m,
/// see reduced-models/tests/motion.rs), and the plot is written.
#[test]
fn spectrum_json_has_the_contract_keys() {
    let dir = tempdir("spectrum");
    let out = dir.to_str().unwrap();
    let keys = [
        "pga_mps2",
        "pgv_mps",
        "pgd_m",
        "arias_mps",
        "d5_95_s",
        "housner_si_m",
        "railway_si_cmps",
    ];
    let v = json(&railquake(&[
        "spectrum",
        "data/ground-motions/el-centro-1940/elcentro-ns-chopra.csv",
        "--damping",
        "0.02",
        "--periods",
        "0.5,1,2",
        "--json",
        "--out",
        out,
    ]));
    for k in keys {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }
    let spectra = v["spectra"].as_array().unwrap();
    assert_eq!(spectra.len(), 3);
    for s in spectra {
        for k in ["period_s", "damping", "sd_m", "sv_mps", "psa_mps2"] {
            assert!(s[k].as_f64().is_some(), "{k}");
        }
    }
    // (The reference uses g = 9.81 m/s²; see reduced-models/tests/motion.rs.)
    assert!((spectra[0]["sd_m"].as_f64().unwrap() * 9.81 / 9.80665 / 0.0679401 - 1.0).abs() < 1e-5);
    assert!(dir.join("elcentro-ns-chopra-spectrum.png").exists());
    let v = json(&railquake(&[
        "spectrum",
        "data/ground-motions/fema-p695/farfield-06-RSN174.csv",
        "--json",
        "--out",
        out,
    ]));
    let components = v["components"].as_array().unwrap();
    assert_eq!(components.len(), 2);
    assert_eq!(components[1]["component"], "h2");
    assert!(components[1]["railway_si_cmps"].as_f64().unwrap() > 0.0);
    let bad = railquake(&["spectrum", "Cargo.toml", "--out", out]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("Cargo.toml") && err.contains("fewer than two samples"),
        "{err}"
    );
    let bad = railquake(&[
        "spectrum",
        "data/ground-motions/el-centro-1940/elcentro-ns-chopra.csv",
        "--highpass",
        "100",
        "--out",
        out,
    ]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("Nyquist"), "{err}");
}

/// `synth` writes seeded records the readers take back: the same seed gives
/// the same file, each component peaks at the asked PGA (to the 7 digits
/// the file keeps), and `spectrum` reads it.
#[test]
fn synth_records_read_back() {
    let dir = tempdir("synth");
    let out = dir.to_str().unwrap();
    let args = [
        "synth",
        "--count",
        "2",
        "--duration",
        "20",
        "--pga",
        "0.25",
        "--out",
        out,
    ];
    assert!(railquake(&args).status.success());
    let first = std::fs::read_to_string(dir.join("synthetic-0001.csv")).unwrap();
    assert!(railquake(&args).status.success());
    assert_eq!(
        std::fs::read_to_string(dir.join("synthetic-0001.csv")).unwrap(),
        first
    );
    assert_ne!(
        std::fs::read_to_string(dir.join("synthetic-0002.csv")).unwrap(),
        first
    );
    assert!(dir.join("synthetic.png").exists());
    let v = json(&railquake(&[
        "spectrum",
        dir.join("synthetic-0001.csv").to_str().unwrap(),
        "--json",
        "--out",
        out,
    ]));
    for c in v["components"].as_array().unwrap() {
        let pga_g = c["pga_mps2"].as_f64().unwrap() / 9.80665;
        assert!((pga_g - 0.25).abs() < 1e-6, "{pga_g}");
    }
}

/// Ctrl-C (SIGINT) stops `monitor` normally: exit status 0 and its CSV
/// written (nothing lost), instead of the default death by signal.
#[test]
fn monitor_stops_cleanly_on_ctrl_c() {
    let dir = tempdir("monitor-sigint");
    let csv = dir.join("advisories.csv");
    let _ = std::fs::remove_file(&csv);
    let mut child = Command::new(env!("CARGO_BIN_EXE_railquake"))
        .args([
            "monitor",
            "--bridge",
            "viaduct-10x32",
            "--run",
            &format!("sigint-{}", std::process::id()),
            "--csv",
            csv.to_str().unwrap(),
        ])
        .current_dir(root())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Its first line comes after the signal handler is in place.
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    std::io::BufRead::read_line(&mut err, &mut line).unwrap();
    assert!(line.contains("Ctrl-C stops"), "{line}");
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?}");
    assert!(std::fs::read_to_string(&csv).unwrap().starts_with("seq"));
}

/// `simulate --azimuths 0,90 --track-azimuth 90` (a track running east: x is
/// the E component, y, to its left, the N one) gives the case the map
/// `h1=y,h2=x` gives for an N/E record: the rotation's convention through the
/// whole pipeline. cos 90° is 6e-17, not 0, so the two agree to round-off,
/// not bit for bit (1e-9 relative).
#[test]
fn rotating_to_the_track_matches_the_component_map() {
    let run = |name: &str, extra: &[&str]| -> Value {
        let dir = tempdir(name);
        let mut args = vec![
            "--record",
            "data/ground-motions/fema-p695/farfield-06-RSN174.csv",
            "--pga",
            "0.2",
            "--duration",
            "10",
        ];
        args.extend_from_slice(extra);
        assert_ok(&simulate_ss32(&dir, &args));
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let mapped = run("rotate-map", &["--components", "h1=y,h2=x"]);
    let rotated = run(
        "rotate-az",
        &["--azimuths", "0,90", "--track-azimuth", "90"],
    );
    for k in [
        "peak_derailment_factor",
        "peak_offload_factor",
        "peak_carbody_acc_y",
    ] {
        let (a, b) = (mapped[k].as_f64().unwrap(), rotated[k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9 * a.abs(), "{k}: {a} vs {b}");
    }
    let conflict = simulate_ss32(
        &tempdir("rotate-conflict"),
        &["--track-azimuth", "90", "--components", "h1=y"],
    );
    assert!(!conflict.status.success());
    let err = String::from_utf8_lossy(&conflict.stderr);
    assert!(
        err.contains("--track-azimuth")
            && err.contains("--components")
            && err.contains("cannot be used with"),
        "{err}"
    );
}

/// `simulate --scale-psa 1.0,0.05,0.4`: the lateral ground acceleration the
/// model was fed (timeseries.csv) has PSA(1 s, 5 %) = 0.4 g. The CSV keeps
/// 7 significant digits per sample; the linear SDOF carries their relative
/// rounding (≤ 5e-7) into its peak, so 1e-5 is a safe bound.
#[test]
fn simulate_scales_to_a_spectral_ordinate() {
    use railquake_rom::motion::spectrum::ordinate;
    use railquake_rom::motion::Accelerogram;
    let dir = tempdir("scale-psa");
    assert_ok(&simulate_ss32(
        &dir,
        &[
            "--record",
            "data/ground-motions/el-centro-1940/elcentro-ns-chopra.csv",
            "--scale-psa",
            "1.0,0.05,0.4",
        ],
    ));
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let (mut t, mut ay) = (Vec::new(), Vec::new());
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        t.push(f[0].parse::<f64>().unwrap());
        ay.push(f[2].parse::<f64>().unwrap());
    }
    let a = Accelerogram::from_times(&t, ay).unwrap();
    let psa_g = ordinate(&a, 1.0, 0.05).unwrap().psa_mps2 / 9.80665;
    assert!((psa_g / 0.4 - 1.0).abs() < 1e-5, "PSA {psa_g} g");
}

/// `forecast --json` reads the runtime's ShakeAlert fixture for a site in
/// its MMI 6 contour: the contour's PGA and PGV in SI units and the S
/// arrival 15.66 s after the origin (54.81 km at 3.5 km/s), printed as the
/// forecast form, which reads back to the same forecast; a site no contour
/// covers is an error that says so.
#[test]
fn forecast_reads_a_shakealert_message_for_a_site() {
    let fixture = "runtime/tests/data/shakealert-event.xml";
    let v = json(&railquake(&[
        "forecast",
        fixture,
        "--site",
        "35.80,-117.00",
        "--json",
    ]));
    assert!((v["pga_mps2"]["median"].as_f64().unwrap() - 1.18).abs() < 1e-12);
    assert!((v["pgv_mps"]["median"].as_f64().unwrap() - 0.115).abs() < 1e-12);
    let after_origin = v["s_arrival_s"].as_f64().unwrap() - v["origin_time_s"].as_f64().unwrap();
    assert!((after_origin - 15.6604).abs() < 1e-3, "{after_origin}");
    let dir = std::env::temp_dir().join(format!("railquake-forecast-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let form = dir.join("forecast.json");
    std::fs::write(&form, serde_json::to_string(&v).unwrap()).unwrap();
    let again = json(&railquake(&["forecast", form.to_str().unwrap(), "--json"]));
    assert_eq!(again, v);
    // The bundled example of the form reads, in TOML.
    let example = json(&railquake(&["forecast", "config/forecast.toml", "--json"]));
    assert_eq!(example["psa"][0]["period_s"], 1.0);
    std::fs::remove_dir_all(&dir).ok();
    let out = railquake(&["forecast", fixture, "--site", "38.5,-117.6"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no predicted contour covers the site"),
        "{err}"
    );
}

/// The final state's hash (`summary.json`'s `state_sha256`) of the
/// reference scenario (README, "Worked example") run in a fresh process
/// in `dir_name`, with `extra` arguments.
fn reference_state_hash(dir_name: &str, extra: &[&str]) -> Value {
    let dir = tempdir(dir_name);
    let mut args = vec![
        "simulate",
        "--bridge",
        "reduced-models/models/bridges/viaduct-10x32.toml",
        "--train",
        "reduced-models/models/trains/crh380a-8.toml",
        "--speed",
        "300",
        "--record",
        "data/ground-motions/fema-p695/farfield-06-RSN174.csv",
        "--components",
        "h1=y,h2=x",
        "--vertical-ratio",
        "0.6667",
        "--pga",
        "0.3",
        "--modes",
        "60",
        "--dt",
        "0.001",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = railquake(&args);
    assert_ok(&out);
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    s["state_sha256"].clone()
}

/// The reference scenario ends in the same state, bit for bit, in two
/// fresh processes, and that state is the golden one: a change of the
/// engine's arithmetic (or of the package builder's) changes this hash,
/// and the commit that makes it says why and updates it. Two runs in one
/// process could share a cache or a static; two processes share nothing
/// but the files.
#[test]
fn the_reference_scenario_ends_in_its_golden_state() {
    const GOLDEN: &str = "eb28bdd92cb4e539d7f4b8fc7c6b15e3a687e234be1364d632f12420354b0ede";
    for run in ["golden-a", "golden-b"] {
        assert_eq!(reference_state_hash(run, &[]), GOLDEN, "{run}");
    }
}

/// The same on nonlinear contact (the core's free wheelsets, whose motion
/// the cars' and the bridge's states carry): its own golden state.
#[test]
fn the_reference_scenario_on_contact_ends_in_its_golden_state() {
    const GOLDEN: &str = "81aee04599b5608bbc9bc96be112deceae011beb5ed8e302537d958102ac29c6";
    for run in ["golden-contact-a", "golden-contact-b"] {
        let hash = reference_state_hash(run, &["--contact", "nonlinear"]);
        assert_eq!(hash, GOLDEN, "{run}");
    }
}

/// The core logs advisory changes through the `log` facade and the CLI's
/// logger shows them with `-v` (info), not without (warnings only).
#[test]
fn verbose_logs_the_advisory_changes() {
    let run = |verbose: bool| {
        let dir = tempdir(if verbose { "log-v" } else { "log-quiet" });
        let mut extra = vec![
            "--record",
            "data/ground-motions/el-centro-1940/elcentro-ns-chopra.csv",
            "--pga",
            "1.0",
            "--duration",
            "8",
        ];
        if verbose {
            // A global option: it may follow the subcommand.
            extra.push("-v");
        }
        let out = simulate_ss32(&dir, &extra);
        assert_ok(&out);
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let loud = run(true);
    assert!(loud.contains("advisory Clear -> Caution"), "{loud}");
    assert!(!run(false).contains("advisory Clear -> "));
}

/// Regression: `build --dt` was written into the package and never used.
/// `simulate --model` runs at the package's own step unless `--dt` says
/// otherwise.
#[test]
fn simulate_runs_a_package_at_the_step_it_was_built_for() {
    let dir = tempdir("build-dt");
    let pkg = dir.join("ss32-2ms.rqmp");
    assert_ok(&railquake(&[
        "build",
        "reduced-models/models/bridges/ss32.toml",
        "--vehicles",
        "reduced-models/models/trains/manchester-8.toml",
        "--modes",
        "10",
        "--dt",
        "0.002",
        "-o",
        pkg.to_str().unwrap(),
    ]));
    let run = |extra: &[&str], out: &str| -> Value {
        let out = dir.join(out);
        let mut args = vec![
            "simulate",
            "--model",
            pkg.to_str().unwrap(),
            "--train",
            "reduced-models/models/trains/manchester-8.toml",
            "--speed",
            "200",
            "--duration",
            "2",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        assert_ok(&railquake(&args));
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };
    assert_eq!(run(&[], "own")["dt"].as_f64(), Some(0.002));
    assert_eq!(run(&["--dt", "0.001"], "asked")["dt"].as_f64(), Some(0.001));
}

/// `contact-geometry` writes its table and plot: the table's rows, its
/// columns, the cone's 2λy on the tread at small y, and the flange contact
/// at the table's ends (the flank's 70° angle); a bad profile is named.
#[test]
fn contact_geometry_writes_its_table() {
    let out = tempdir("contact-geometry");
    let o = railquake(&["contact-geometry", "--out", out.to_str().unwrap()]);
    assert_ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("flange contact from y ="));
    let text = std::fs::read_to_string(out.join("contact_geometry.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "y_m");
    assert_eq!(header[3], "delta_r_m");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 481);
    let centre = &rows[250];
    // y = 0.5 mm: Δr = 2 · 0.05 · 0.5 mm, to the CSV's 7 digits.
    assert!(
        (centre[3] - 2.0 * 0.05 * centre[0]).abs() < 1e-9,
        "{centre:?}"
    );
    assert!((rows[480][4] - 70f64.to_radians()).abs() < 1e-6);
    assert!(out.join("contact_geometry.png").exists());
    let bad = railquake(&[
        "contact-geometry",
        "--flange-angle-deg",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("flange_angle"));
}

/// `simulate --full --contact nonlinear` adds the contact's summary keys:
/// the contact, its event list (each event with its time, car, wheelset,
/// side, kind and duration), whether and how the train derailed, the
/// largest wheel lift; linked runs say `"contact": "linked"`. Without
/// --full the core runs on the same contact and reports its own figures; a
/// bad contact file is refused by name.
#[test]
fn simulate_on_nonlinear_contact_reports_its_events() {
    let dir = tempdir("simulate-contact");
    let record = common::rocking_record(&dir);
    let base = [
        "--record",
        record.to_str().unwrap(),
        "--entry-time",
        "0",
        "--full",
    ];
    let summary = |name: &str, extra: &[&str]| -> Value {
        let out = dir.join(name);
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        assert_ok(&simulate_ss32(&out, &args));
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };
    let linked = summary("linked", &[]);
    assert_eq!(linked["contact"], "linked");
    assert_eq!(linked["contact_events"], Value::Array(vec![]));
    let s = summary("nonlinear", &["--contact", "nonlinear"]);
    assert_eq!(s["contact"], "nonlinear");
    assert!(s["derailed"].is_boolean(), "{}", s["derailed"]);
    assert!(
        s["peak_wheel_lift_m"].as_f64().is_some_and(|v| v > 0.0),
        "{}",
        s["peak_wheel_lift_m"]
    );
    let events = s["contact_events"].as_array().unwrap();
    assert!(!events.is_empty(), "the rocking lifts a wheel");
    for e in events {
        for key in ["t_s", "car", "wheelset", "side", "kind", "duration_s"] {
            assert!(e.get(key).is_some(), "{key} missing in {e}");
        }
        assert!(["detach", "recontact"].contains(&e["kind"].as_str().unwrap()));
        assert!(["left", "right"].contains(&e["side"].as_str().unwrap()));
    }
    if s["derailed"] == Value::Bool(true) {
        for key in ["t_s", "car", "wheelset", "side", "mode"] {
            assert!(
                s["derailment"].get(key).is_some(),
                "{key}: {}",
                s["derailment"]
            );
        }
    }
    // The core on the same contact (no --full): its own contact figures.
    let core_out = dir.join("core");
    let core_args = [
        "--record",
        record.to_str().unwrap(),
        "--entry-time",
        "0",
        "--contact",
        "nonlinear",
    ];
    assert_ok(&simulate_ss32(&core_out, &core_args));
    let c: Value =
        serde_json::from_str(&std::fs::read_to_string(core_out.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(c["contact"], "nonlinear");
    assert!(
        c["peak_wheel_lift_m"].as_f64().is_some_and(|v| v > 0.0),
        "{}",
        c["peak_wheel_lift_m"]
    );
    for key in [
        "derailed",
        "peak_flange_climb_m",
        "detachments",
        "flange_contacts",
    ] {
        assert!(
            c["core_contact"].get(key).is_some(),
            "{key} missing in {}",
            c["core_contact"]
        );
    }
    let bad = dir.join("bad.toml");
    let text = std::fs::read_to_string(root().join("reduced-models/models/contact/default.toml"))
        .unwrap()
        .replace("friction = 0.3", "friction = 1.5");
    std::fs::write(&bad, text).unwrap();
    let mut args = base.to_vec();
    args.extend_from_slice(&[
        "--contact",
        "nonlinear",
        "--contact-model",
        bad.to_str().unwrap(),
    ]);
    let refused = simulate_ss32(&dir.join("bad"), &args);
    let err = String::from_utf8_lossy(&refused.stderr).into_owned();
    assert!(
        !refused.status.success() && err.contains("bad.toml: [material] friction = 1.5"),
        "{err}"
    );
}

/// A K-NET file carries its recorder's offset: read as-is its PGA is 8.4
/// gal, about twice the 4.383 gal of the file's own header (NIED's maximum
/// after removing the mean). `spectrum` removes the mean by default and
/// gets the header's value to its three decimals; the online filter
/// (0.05 Hz, causal) gets it within the filter's stated effect; `--offset
/// keep` reads it as recorded.
#[test]
fn a_knet_record_loses_its_offset() {
    let dir = tempdir("knet-offset");
    let out = dir.to_str().unwrap();
    let knet = "data/ground-motions/k-net/AKT0139608110312.EW";
    let pga_gal = |extra: &[&str]| -> f64 {
        let mut args = vec!["spectrum", knet, "--json", "--out", out];
        args.extend_from_slice(extra);
        100.0 * json(&railquake(&args))["pga_mps2"].as_f64().unwrap()
    };
    let (mean, online, kept) = (
        pga_gal(&[]),
        pga_gal(&["--offset", "online"]),
        pga_gal(&["--offset", "keep"]),
    );
    eprintln!("PGA mean {mean} online {online} kept {kept} gal");
    assert!((mean - 4.383).abs() < 0.0005, "{mean}");
    assert!(kept > 8.0, "{kept}");
    // The online filter's stated effect on a record with a quiet start:
    // within 1 % of PGA (docs/ground-motion-input.md; +0.17 % here).
    assert!((online / 4.383 - 1.0).abs() < 0.01, "{online}");
}

/// A record as a station streams it: FEMA far-field 06 in counts (41 943
/// per m/s²) with each channel's digitiser offset (−1800, +950 and +400
/// counts: −4.3, +2.3 and +1.0 cm/s²), Steim-2 in miniSEED, read through
/// its station file. `simulate` takes off the offset with the online
/// filter, which is linear and removes a constant exactly: the peaks are
/// the processed record's through the same filter (`--offset online`) to
/// the counts' quantisation (2.4e-5 m/s², 1e-4 of these peaks' inputs), with
/// the same advisory; the filter's own effect against the processed record
/// as it is is reported (docs/ground-motion-input.md). Without the station
/// file the record is refused by name.
#[test]
fn a_miniseed_record_in_counts_simulates_like_the_processed_one() {
    use miniseed_rs::{encode, EncodingFormat, MseedRecord, NanoTime, Samples};
    let dir = tempdir("miniseed");
    let csv = root().join("data/ground-motions/fema-p695/farfield-06-RSN174.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<[f64; 2]> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.trim().parse().unwrap()).collect();
            [f[1], f[2]]
        })
        .collect();
    let sensitivity = 41943.04;
    let g = 9.80665;
    let mut bytes = Vec::new();
    for (c, (code, offset)) in [("HNN", -1800.0), ("HNE", 950.0), ("HNZ", 400.0)]
        .into_iter()
        .enumerate()
    {
        let counts: Vec<i32> = rows
            .iter()
            .map(|r| {
                let a = if c < 2 { r[c] * g } else { 0.0 };
                (a * sensitivity + offset).round() as i32
            })
            .collect();
        for (k, chunk) in counts.chunks(1000).enumerate() {
            let ns = (k as u64) * 5_000_000_000;
            let record = MseedRecord::new()
                .with_nslc("XX", "BRG1", "00", code)
                .with_start_time(NanoTime {
                    year: 2024,
                    day: 200,
                    hour: 12,
                    minute: (ns / 60_000_000_000) as u8,
                    second: ((ns / 1_000_000_000) % 60) as u8,
                    nanosecond: (ns % 1_000_000_000) as u32,
                })
                .with_sample_rate(200.0)
                .with_encoding(EncodingFormat::Steim2)
                .with_record_length(8192)
                .with_samples(Samples::Int(chunk.to_vec()));
            bytes.extend(encode(&record).unwrap());
        }
    }
    let mseed = dir.join("brg1.mseed");
    std::fs::write(&mseed, bytes).unwrap();
    let station = dir.join("brg1.toml");
    let mut toml = String::from("network = \"XX\"\nstation = \"BRG1\"\n");
    for (code, az, dip) in [("HNN", 0.0, 0.0), ("HNE", 90.0, 0.0), ("HNZ", 0.0, -90.0)] {
        toml.push_str(&format!(
            "[[channels]]\ncode = \"{code}\"\nlocation = \"00\"\nsensitivity = {sensitivity}\nunits = \"m/s**2\"\nazimuth_deg = {az}\ndip_deg = {dip}\n"
        ));
    }
    std::fs::write(&station, toml).unwrap();
    let summary = |name: &str, record: &Path, extra: &[&str]| -> Value {
        let out = dir.join(name);
        let mut args = vec![
            "--record",
            record.to_str().unwrap(),
            "--components",
            "h1=y,h2=x",
        ];
        args.extend_from_slice(extra);
        assert_ok(&simulate_ss32(&out, &args));
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };
    let processed = summary("csv", &csv, &["--offset", "online"]);
    let as_is = summary("csv-kept", &csv, &[]);
    let streamed = summary("mseed", &mseed, &["--station", station.to_str().unwrap()]);
    for key in [
        "peak_derailment_factor",
        "peak_unloading_rate",
        "peak_offload_factor",
    ] {
        let (a, b) = (
            processed[key].as_f64().unwrap(),
            streamed[key].as_f64().unwrap(),
        );
        eprintln!(
            "{key}: processed {a} streamed {b}; the filter's effect {:+.2} %",
            100.0 * (a / as_is[key].as_f64().unwrap() - 1.0)
        );
        assert!((b / a - 1.0).abs() < 1e-3, "{key}: {b} against {a}");
    }
    assert_eq!(processed["max_advisory"], streamed["max_advisory"]);
    let refused = simulate_ss32(&dir.join("none"), &["--record", mseed.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&refused.stderr).into_owned();
    assert!(
        !refused.status.success() && err.contains("is miniSEED: give --station"),
        "{err}"
    );
}

/// `decision-table build` on two records writes a table the runtime's
/// reader accepts for the same package, an evaluation with a skill per
/// measure and the reliability figure; a table is refused for another
/// train.
#[test]
fn decision_table_build_writes_a_table_the_runtime_reads() {
    let out = tempdir("decision-table");
    let r = root();
    let record = |n: &str| {
        r.join("data/ground-motions/fema-p695")
            .join(n)
            .display()
            .to_string()
    };
    let (rec_a, rec_b) = (
        record("farfield-06-RSN174.csv"),
        record("farfield-03-RSN1602.csv"),
    );
    let bridge = r.join("reduced-models/models/bridges/viaduct-10x32.toml");
    let train = r.join("reduced-models/models/trains/crh380a-8.toml");
    let (bridge_arg, train_arg) = (bridge.display().to_string(), train.display().to_string());
    // Two records at 300 km/h, 0.3 g, h1 across, L = 5 s, and `extra`.
    let build = |extra: &[&str], out: &std::path::Path| {
        let out = out.display().to_string();
        let mut args = vec![
            "decision-table",
            "build",
            "--bridge",
            &bridge_arg,
            "--train",
            &train_arg,
            "--records",
            &rec_a,
            &rec_b,
            "--speeds",
            "300",
            "--pga",
            "0.3",
            "--across",
            "h1",
            "--leads",
            "5",
            "--out",
            &out,
        ];
        args.extend_from_slice(extra);
        railquake(&args)
    };
    let o = build(&["--published"], &out);
    assert_ok(&o);
    let table = railquake_runtime::decision_table_file::read(&out.join("table.json"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(table.identity().train.as_str(), "crh380a-8");
    let e: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("evaluation.json")).unwrap())
            .unwrap();
    assert!(
        e["skill_by_measure"]["psa_0.5s"]["binned"][0]["skill"].is_number(),
        "{e}"
    );
    assert!(out.join("reliability.png").exists());
    // The closed loop: every decider scored on the same cases and dangers;
    // the 40 gal decider acts at the first 40 gal of the continuing run (a
    // second path to the same time: lead 0) on every case.
    for row in e["published"].as_array().unwrap() {
        let deciders = row["deciders"].as_array().unwrap();
        assert_eq!(deciders.len(), 5, "{row}");
        let cases = deciders[0]["cases"].as_u64().unwrap();
        let dangers = deciders[0]["dangers"].as_u64().unwrap();
        assert!(cases > 0, "{row}");
        for d in deciders {
            assert_eq!(d["cases"].as_u64(), Some(cases), "{d}");
            assert_eq!(d["dangers"].as_u64(), Some(dangers), "{d}");
            let averted = d["averted"].as_u64().unwrap();
            assert_eq!(d["not_averted"].as_u64(), Some(dangers - averted), "{d}");
            assert_eq!(d["expected_cost"].as_array().unwrap().len(), 2, "{d}");
        }
        let legacy = &deciders[3];
        assert_eq!(legacy["decider"], "40 gal");
        assert_eq!(legacy["stops"].as_u64(), Some(cases), "{legacy}");
        assert_eq!(
            legacy["median_lead_over_40gal_s"].as_f64(),
            Some(0.0),
            "{legacy}"
        );
    }
    // Two shards of the truths, fitted together, are the whole run's.
    let mut dirs = Vec::new();
    for k in ["1/2", "2/2"] {
        let dir = tempdir(&format!("decision-table-shard-{}", &k[..1]));
        assert_ok(&build(&["--shard", k], &dir));
        dirs.push(dir.display().to_string());
    }
    let merged = tempdir("decision-table-merged");
    assert_ok(&build(&["--cases", &dirs[0], &dirs[1]], &merged));
    assert_eq!(
        std::fs::read_to_string(merged.join("cases.csv")).unwrap(),
        std::fs::read_to_string(out.join("cases.csv")).unwrap()
    );
    // The bundled package is the one the table was built on; another
    // train's name is refused.
    let text = std::fs::read_to_string(&bridge).unwrap();
    let bridge = railquake_rom::bridge::BridgeModel::from_toml(&text).unwrap();
    let t = railquake_rom::vehicle::Train::load(&train).unwrap();
    let (bytes, _) = railquake_rom::package::write_with(
        &bridge,
        railquake_rom::package::Basis::Global { modes: 60 },
        &text,
        &t.vehicles,
        railquake_rom::package::DEFAULT_DT,
        None,
    )
    .unwrap();
    let pkg = railquake_core::package::ModelPackage::parse(&bytes).unwrap();
    assert_eq!(table.check_for(&pkg, "crh380a-8"), Ok(()));
    assert_eq!(
        table.check_for(&pkg, "other-train"),
        Err(railquake_core::decision_table::TableError::OtherTrain)
    );
}

/// `serve` runs a package built on nonlinear contact (`build --contact
/// nonlinear`) with its wheelsets free, and its decisions reach a monitor:
/// manchester-8 standing with its first car on ss32, the rocking record
/// replayed at real time, lifts a wheel, and the published advisory is
/// EmergencyBrake for the wheel lift (a derailment in progress).
#[test]
fn serve_decides_on_a_contact_package() {
    let dir = tempdir("serve-contact");
    let pkg = dir.join("ss32-contact.rqmp");
    assert_ok(&railquake(&[
        "build",
        "reduced-models/models/bridges/ss32.toml",
        "--vehicles",
        "reduced-models/models/vehicles/manchester.toml",
        "--modes",
        "12",
        "--contact",
        "nonlinear",
        "-o",
        pkg.to_str().unwrap(),
    ]));
    let record = common::rocking_record(&dir);
    let config = dir.join("service.toml");
    std::fs::write(
        &config,
        format!(
            "deadline_ms = 1000\n[[bridges]]\nname = \"ss32-contact\"\npackage = \"{}\"\ntrain = \"{}\"\nstation = 1\ntrack = \"up\"\ns_head = 30.0\nspeed_kmh = 0.0\n",
            pkg.display(),
            root()
                .join("reduced-models/models/trains/manchester-8.toml")
                .display()
        ),
    )
    .unwrap();
    let run = format!("serve-contact-{}", std::process::id());
    let part = |name: &str, args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_railquake"))
            .args(args)
            .current_dir(root())
            .stderr(std::fs::File::create(dir.join(format!("{name}.err"))).unwrap())
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap_or_default();
    let mut serve = part(
        "serve",
        &[
            "serve",
            "--config",
            config.to_str().unwrap(),
            "--run",
            &run,
            "--duration",
            "10",
        ],
    );
    let started = std::time::Instant::now();
    while !read("serve.err").contains("serving 1 bridge(s)") {
        assert!(
            started.elapsed().as_secs() < 60,
            "serve: {}",
            read("serve.err")
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(
        read("serve.err")
            .contains("ss32-contact: wheelsets free on the package's nonlinear contact"),
        "{}",
        read("serve.err")
    );
    let csv = dir.join("advisories.csv");
    let mut monitor = part(
        "monitor",
        &[
            "monitor",
            "--bridge",
            "ss32-contact",
            "--run",
            &run,
            "--duration",
            "8",
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    std::thread::sleep(std::time::Duration::from_millis(500));
    assert_ok(&railquake(&[
        "replay",
        record.to_str().unwrap(),
        "--run",
        &run,
        "--realtime",
    ]));
    for (name, child) in [("monitor", &mut monitor), ("serve", &mut serve)] {
        let status = child.wait().unwrap();
        assert!(status.success(), "{name}: {}", read(&format!("{name}.err")));
    }
    let advisories = std::fs::read_to_string(&csv).unwrap();
    assert!(
        advisories
            .lines()
            .any(|row| row.contains("EmergencyBrake") && row.contains("wheel lift")),
        "{advisories}"
    );
}

/// `line check` on the bundled line: its segments, stations and trains
/// as the file says, in order; a bridge segment longer than its model's
/// track, or a train file that is not there, is refused naming it.
#[test]
fn line_check_reads_the_bundled_line_and_refuses_a_wrong_one() {
    let out = railquake(&["line", "check", "config/line.toml", "--json"]);
    assert_ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["length_m"], 3000.0);
    let names: Vec<&str> = v["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["approach", "viaduct-10x32", "departure"]);
    assert_eq!(v["segments"][1]["model_length_m"], 320.0);
    assert_eq!(v["trains"][1]["segment"], "departure");
    let dir = tempdir("line-check");
    let text = std::fs::read_to_string(root().join("config/line.toml"))
        .unwrap()
        .replace("../", &format!("{}/", root().display()));
    // The viaduct's segment made 10 m longer (the next one starting where
    // it ends), and a train file that is not there.
    let longer: &[(&str, &str)] = &[
        ("to_m = 1320.0", "to_m = 1330.0"),
        ("from_m = 1320.0", "from_m = 1330.0"),
    ];
    let missing: &[(&str, &str)] = &[(
        "crh380a-8.toml\"\ntrack = \"down\"",
        "nope.toml\"\ntrack = \"down\"",
    )];
    for (edits, said) in [
        (longer, "segment viaduct-10x32: 330 m long on the line (1000 to 1330 m), but its model's track is 320 m"),
        (missing, "train 2"),
    ] {
        let bad = edits.iter().fold(text.clone(), |t, (from, to)| t.replacen(from, to, 1));
        let path = dir.join("line.toml");
        std::fs::write(&path, bad).unwrap();
        let out = railquake(&["line", "check", path.to_str().unwrap()]);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(said), "{said}: {err}");
    }
}

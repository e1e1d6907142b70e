//! The full-order model (issue 4) against independent references: Frýba's
//! closed form, the reduced model with every mode (where modal and physical
//! coordinates describe the same system), and the reduced model of the
//! acceptance case (yang-yau beam, sprung mass, 100 km/h).

mod common;

use std::f64::consts::PI;

use railquake_core::engine::{Engine, EngineConfig, TrainState};
use railquake_core::package::ModelPackage;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::full::FullModel;

/// Same series as tests/engine_references.rs: max midspan deflection of an
/// undamped simply supported beam under a moving force over P L³ / 48 EI.
fn fryba_amplification(alpha: f64, l: f64, ei: f64, m: f64) -> f64 {
    let w1 = PI * PI * (ei / m).sqrt() / (l * l);
    let v = alpha * 2.0 * (w1 / (2.0 * PI)) * l;
    let omega = PI * v / l;
    let passage = l / v;
    let mut peak: f64 = 0.0;
    for k in 0..=20_000 {
        let t = passage * k as f64 / 20_000.0;
        let mut w = 0.0;
        for j in (1..200).step_by(2) {
            let jf = j as f64;
            let wj = jf * jf * w1;
            let sign = if (j / 2) % 2 == 0 { 1.0 } else { -1.0 };
            w += 2.0 / (m * l) * ((jf * omega * t).sin() - jf * omega / wj * (wj * t).sin())
                / (wj * wj - jf * jf * omega * omega)
                * sign;
        }
        peak = peak.max(w);
    }
    peak / (l.powi(3) / (48.0 * ei))
}

fn start(s_head: f64, speed: f64) -> TrainState {
    TrainState {
        t: 0.0,
        s_head,
        speed,
        acceleration: 0.0,
    }
}

#[test]
fn full_model_matches_frybas_amplification() {
    let text = common::undamped(&common::bridge_text("yang-yau-beam"));
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("moving-force");
    let bytes = common::package(&text, &train, 4);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let (l, ei, m, p): (f64, f64, f64, f64) = (25.0, 2.87e9 * 2.90, 2303.0, 100e3);
    let f1 = PI / (2.0 * l * l) * (ei / m).sqrt();
    for alpha in [0.2, 0.5] {
        let v = alpha * 2.0 * f1 * l;
        let cfg = EngineConfig::with_limits(pkg.limits());
        let mut full = FullModel::new(&bridge, pkg, &["moving-force"], cfg, start(0.5, v)).unwrap();
        let dt = cfg.dt;
        let mut peak: f64 = 0.0;
        for k in 0..=((l / v) / dt).round() as usize {
            full.push_ground(k as f64 * dt, [0.0; 3]).unwrap();
            peak = peak.max(-full.deck_response(12.5).unwrap()[0]);
        }
        let model = peak / (p * l.powi(3) / (48.0 * ei));
        let exact = fryba_amplification(alpha, l, ei, m);
        eprintln!(
            "alpha {alpha}: full {model:.5}, Fryba {exact:.5}, error {:+.3} %",
            100.0 * (model / exact - 1.0)
        );
        // 0.5 %: Newmark's period error (ω₁dt)²/12 ≈ 8e-5 for the first
        // mode, the time sampling of the peak (dt·Ω ≈ 1e-3 rad of the first
        // mode's phase, 1e-6 relative), 25 cubic elements (< 1e-4); no modal
        // truncation here. A wrong force, shape function or sign is ≫ 1 %.
        assert!(
            (model / exact - 1.0).abs() < 5e-3,
            "alpha {alpha}: {model} vs {exact}"
        );
    }
}

/// Runs both models with the same input, returning per step the reduced and
/// full (D, O, U, H ratio, deck z at midspan, deck y at midspan).
fn both_models(
    bridge_name: &str,
    train_name: &str,
    modes: usize,
    speed: f64,
    t_end: f64,
    coupling_tolerance: f64,
    ground: impl Fn(f64) -> [f64; 3],
) -> (Vec<[f64; 6]>, Vec<[f64; 6]>) {
    let text = common::bridge_text(bridge_name);
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train(train_name);
    let bytes = common::package(&text, &train, modes);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let consist = common::consist(&train);
    let cfg = EngineConfig {
        coupling_tolerance,
        max_coupling_iterations: 200,
        ..EngineConfig::with_limits(pkg.limits())
    };
    let s0 = start(pkg.track_length() * 0.5, speed);
    let mut reduced = Engine::new(pkg, &consist, cfg, s0).unwrap();
    let mut full = FullModel::new(&bridge, pkg, &consist, cfg, s0).unwrap();
    let mid = pkg.track_length() * 0.5;
    let (mut r, mut f) = (Vec::new(), Vec::new());
    for k in 0..=(t_end / cfg.dt).round() as usize {
        let t = k as f64 * cfg.dt;
        reduced.push_ground(t, ground(t)).unwrap();
        full.push_ground(t, ground(t)).unwrap();
        let row = |w: &railquake_core::engine::Peaks, deck: [f64; 3]| {
            [
                w.derailment.value,
                w.offload.value,
                w.unloading.value,
                w.lateral_force_ratio.value,
                deck[0],
                deck[1],
            ]
        };
        r.push(row(
            &reduced.last_step().worst,
            reduced.deck_response(mid).unwrap(),
        ));
        f.push(row(
            &full.last_step().worst,
            full.deck_response(mid).unwrap(),
        ));
    }
    (r, f)
}

/// With all 95 modes of ss32, the modal model spans the FE model and Rayleigh
/// damping is diagonal in it: the two are the same linear system in two
/// coordinate systems, so they must agree to the coupling tolerance, whatever
/// the shaking. A train stands across the span, then runs onto it at
/// 250 km/h, while the ground shakes in all three directions with
/// incommensurate sines.
#[test]
fn with_every_mode_the_reduced_model_is_the_full_model() {
    let shake = |t: f64| {
        [
            0.5 * (2.0 * PI * 1.3 * t).sin(),
            2.0 * (2.0 * PI * 2.9 * t).sin(),
            1.0 * (2.0 * PI * 4.1 * t).sin(),
        ]
    };
    for speed in [0.0, 250.0 / 3.6] {
        let (r, f) = both_models("ss32", "crh380a-8", 95, speed, 1.0, 1e-13, shake);
        let mut worst = [0.0f64; 6];
        let mut scale = [0.0f64; 6];
        for (a, b) in r.iter().zip(&f) {
            for k in 0..6 {
                worst[k] = worst[k].max((a[k] - b[k]).abs());
                scale[k] = scale[k].max(b[k].abs());
            }
        }
        eprintln!("{speed} m/s: max |reduced − full| {worst:?} of peaks {scale:?}");
        // Both coupling iterations run to 1e-13 (at the default 1e-8 the
        // differences are 5e-5 of D: a displacement residual δu ≈ 1e-8·|d|max
        // becomes a rail force a0·m_w·δu ≈ 0.4 N through the wheelset inertia
        // at a0 = 4/dt²). What is left is rounding through the same a0, and
        // mode shapes from the dense solver accurate to ~1e-13: 1e-8 of each
        // peak is a margin of ten over the differences seen (≤ 1e-9), and a
        // single wrong term (a missing convective, damping or ground-load
        // part) is ≫ 1e-8. Moving, the tables' cubic Hermite step on (φ, φ')
        // and linear step on φ'' are exact for the cubic shape functions.
        for k in 0..6 {
            assert!(scale[k] > 0.0, "quantity {k} never moved");
            assert!(
                worst[k] <= 1e-8 * scale[k],
                "{speed} m/s, quantity {k}: difference {} of {}",
                worst[k],
                scale[k]
            );
        }
    }
}

/// Acceptance (issue 4): yang-yau beam, Yang & Yau's sprung mass at 100 km/h:
/// the reduced model (12 modes, the package default for this bridge's
/// acceptance) within 0.5 % of the full model's peak midspan displacement and
/// 2 % of its peak vehicle acceleration.
#[test]
fn sprung_mass_reduced_against_full_at_100_kmh() {
    let text = common::bridge_text("yang-yau-beam");
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("yang-yau-sprung-mass");
    let bytes = common::package(&text, &train, 12);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let v = 100.0 / 3.6;
    let cfg = EngineConfig::with_limits(pkg.limits());
    let mut reduced = Engine::new(pkg, &["sprung-mass"], cfg, start(0.5, v)).unwrap();
    let mut full = FullModel::new(&bridge, pkg, &["sprung-mass"], cfg, start(0.5, v)).unwrap();
    let (mut wr, mut wf, mut ar, mut af) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..=((25.0 / v) / cfg.dt).round() as usize {
        let t = k as f64 * cfg.dt;
        reduced.push_ground(t, [0.0; 3]).unwrap();
        full.push_ground(t, [0.0; 3]).unwrap();
        wr = wr.max(-reduced.deck_response(12.5).unwrap()[0]);
        wf = wf.max(-full.deck_response(12.5).unwrap()[0]);
        ar = ar.max(reduced.car_state(0).unwrap().2[0].abs());
        af = af.max(full.car(0).unwrap().acc[0].abs());
    }
    let (ew, ea) = (wr / wf - 1.0, ar / af - 1.0);
    eprintln!(
        "sprung mass: midspan reduced {wr:.6e} full {wf:.6e} ({:+.3} %); acceleration {ar:.5} vs {af:.5} ({:+.3} %)",
        100.0 * ew,
        100.0 * ea
    );
    assert!(ew.abs() < 5e-3, "midspan {wr} vs {wf}");
    assert!(ea.abs() < 2e-2, "acceleration {ar} vs {af}");
}

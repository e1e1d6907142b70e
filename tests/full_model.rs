//! The full-order model against independent references: Frýba's
//! closed form, the reduced model with every mode (where modal and physical
//! coordinates describe the same system), and the reduced model of the
//! acceptance case (yang-yau beam, sprung mass, 100 km/h).

mod common;

use std::f64::consts::PI;

use railquake_core::engine::{Engine, EngineConfig};
use railquake_core::package::ModelPackage;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::full::modal_deck::ModalDeck;
use railquake_rom::full::FullModel;

/// (D, O, U, H ratio, deck z, deck y) of a step's worst indicators and a
/// deck response.
fn row(w: &railquake_core::engine::Peaks, deck: [f64; 3]) -> [f64; 6] {
    [
        w.derailment.value,
        w.offload.value,
        w.unloading.value,
        w.lateral_force_ratio.value,
        deck[0],
        deck[1],
    ]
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
        let mut full = FullModel::new(
            &bridge,
            pkg,
            &["moving-force"],
            cfg,
            common::cruising(0.5, v),
        )
        .unwrap();
        let dt = cfg.dt;
        let mut peak: f64 = 0.0;
        for k in 0..=((l / v) / dt).round() as usize {
            full.push_ground(k as f64 * dt, [0.0; 3]).unwrap();
            peak = peak.max(-full.deck_response(12.5).unwrap()[0]);
        }
        let model = peak / (p * l.powi(3) / (48.0 * ei));
        let exact = common::fryba_amplification(alpha, l, ei, m);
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
    let s0 = common::cruising(pkg.track_length() * 0.5, speed);
    let mut reduced = Engine::new(pkg, &consist, cfg, s0).unwrap();
    let mut full = FullModel::new(&bridge, pkg, &consist, cfg, s0).unwrap();
    let mid = pkg.track_length() * 0.5;
    let (mut r, mut f) = (Vec::new(), Vec::new());
    for k in 0..=(t_end / cfg.dt).round() as usize {
        let t = k as f64 * cfg.dt;
        reduced.push_ground(t, ground(t)).unwrap();
        full.push_ground(t, ground(t)).unwrap();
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

/// The yang-yau beam with Yang & Yau's sprung mass at 100 km/h:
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
    let mut reduced = Engine::new(pkg, &["sprung-mass"], cfg, common::cruising(0.5, v)).unwrap();
    let mut full = FullModel::new(
        &bridge,
        pkg,
        &["sprung-mass"],
        cfg,
        common::cruising(0.5, v),
    )
    .unwrap();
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

/// Histories of (D, O, U, H ratio, deck z, deck y at midspan) of ss32 under
/// crh380a-8 running on at 250 km/h during three-component shaking, for the
/// FE deck and for the modal deck with `modes` modes, with and without the
/// static correction.
fn modal_deck_runs(modes: usize, coupling_tolerance: f64) -> [Vec<[f64; 6]>; 3] {
    let text = common::bridge_text("ss32");
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("crh380a-8");
    let bytes = common::package(&text, &train, modes);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let computed = bridge.modes(modes).unwrap();
    let consist = common::consist(&train);
    let cfg = EngineConfig {
        coupling_tolerance,
        max_coupling_iterations: 200,
        ..EngineConfig::with_limits(pkg.limits())
    };
    let s0 = common::cruising(pkg.track_length() * 0.5, 250.0 / 3.6);
    let mid = pkg.track_length() * 0.5;
    let shake = |t: f64| {
        [
            0.5 * (2.0 * PI * 1.3 * t).sin(),
            2.0 * (2.0 * PI * 2.9 * t).sin(),
            1.0 * (2.0 * PI * 4.1 * t).sin(),
        ]
    };
    let mut fe = FullModel::new(&bridge, pkg, &consist, cfg, s0).unwrap();
    let plain = ModalDeck::new(&bridge, &computed, cfg.dt, false).unwrap();
    let corrected = ModalDeck::new(&bridge, &computed, cfg.dt, true).unwrap();
    let mut m0 = FullModel::with_deck(&bridge, pkg, &consist, cfg, s0, plain).unwrap();
    let mut m1 = FullModel::with_deck(&bridge, pkg, &consist, cfg, s0, corrected).unwrap();
    let mut out = [Vec::new(), Vec::new(), Vec::new()];
    for k in 0..=1000 {
        let t = k as f64 * cfg.dt;
        fe.push_ground(t, shake(t)).unwrap();
        m0.push_ground(t, shake(t)).unwrap();
        m1.push_ground(t, shake(t)).unwrap();
        out[0].push(row(&fe.last_step().worst, fe.deck_response(mid).unwrap()));
        out[1].push(row(&m0.last_step().worst, m0.deck_response(mid).unwrap()));
        out[2].push(row(&m1.last_step().worst, m1.deck_response(mid).unwrap()));
    }
    out
}

/// Max |a − b| per quantity over two histories, over the max |b|.
fn relative_differences(a: &[[f64; 6]], b: &[[f64; 6]]) -> [f64; 6] {
    let mut worst = [0.0f64; 6];
    let mut scale = [0.0f64; 6];
    for (x, y) in a.iter().zip(b) {
        for k in 0..6 {
            worst[k] = worst[k].max((x[k] - y[k]).abs());
            scale[k] = scale[k].max(y[k].abs());
        }
    }
    std::array::from_fn(|k| worst[k] / scale[k])
}

/// The modal deck without correction, in the full model's coupled step, is
/// the core engine's reduced model: same modes, kinematics exact for cubic
/// shapes on straight track. With the correction and every mode, the
/// residual K⁻¹ − ΦΩ⁻²Φᵀ is zero and it is the FE deck.
#[test]
fn the_modal_deck_reproduces_the_core_engine_and_with_every_mode_the_fe_deck() {
    let text = common::bridge_text("ss32");
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("crh380a-8");
    let bytes = common::package(&text, &train, 12);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let computed = bridge.modes(12).unwrap();
    let consist = common::consist(&train);
    let cfg = EngineConfig {
        coupling_tolerance: 1e-13,
        max_coupling_iterations: 200,
        ..EngineConfig::with_limits(pkg.limits())
    };
    let s0 = common::cruising(pkg.track_length() * 0.5, 250.0 / 3.6);
    let mid = pkg.track_length() * 0.5;
    let deck = ModalDeck::new(&bridge, &computed, cfg.dt, false).unwrap();
    let mut engine = Engine::new(pkg, &consist, cfg, s0).unwrap();
    let mut modal = FullModel::with_deck(&bridge, pkg, &consist, cfg, s0, deck).unwrap();
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for k in 0..=1000 {
        let t = k as f64 * cfg.dt;
        let a = [
            0.0,
            2.0 * (2.0 * PI * 2.9 * t).sin(),
            (2.0 * PI * 4.1 * t).sin(),
        ];
        engine.push_ground(t, a).unwrap();
        modal.push_ground(t, a).unwrap();
        let (e, m) = (
            engine.last_step().worst.derailment.value,
            modal.last_step().worst.derailment.value,
        );
        worst = worst.max((e - m).abs());
        scale = scale.max(e);
        let (ez, mz) = (
            engine.deck_response(mid).unwrap()[0],
            modal.deck_response(mid).unwrap()[0],
        );
        worst = worst.max((ez - mz).abs() / 1e-3);
    }
    eprintln!("modal deck against the core engine: max difference {worst:.2e} (D 0..{scale:.3}; z per mm)");
    // Same argument and margin as with_every_mode_the_reduced_model_is_the_full_model.
    assert!(worst < 1e-8 * scale.max(1.0), "{worst}");
    let [fe, plain, corrected] = modal_deck_runs(95, 1e-13);
    let p = relative_differences(&plain, &fe);
    let d = relative_differences(&corrected, &fe);
    eprintln!("all 95 modes against the FE deck: plain {p:?}, corrected {d:?}");
    // As the core engine against the FE deck: the coupling tolerance (1e-13)
    // and the modes' accuracy (≈ ε·κ(K), κ ≈ 2e7), amplified through the
    // wheelsets' inertia a0·m_w into the indicators (≤ 2.5e-8 seen) but not
    // into the deck displacement (≤ 1.4e-10). The correction's residual
    // K⁻¹ − ΦΩ⁻²Φᵀ is zero to that accuracy. Bounds: 1e-7 and 1e-8.
    assert!(p.iter().all(|v| *v < 1e-7), "{p:?}");
    assert!(d[..4].iter().all(|v| *v < 1e-7), "{d:?}");
    assert!(d[4..].iter().all(|v| *v < 1e-8), "{d:?}");
}

/// The mode-acceleration correction restores the truncated modes'
/// quasi-static deflection: with 8 of ss32's 95 modes, the midspan deck
/// displacement errors against the FE deck drop by more than a factor of
/// three (measured: z 2.2e-4 → 4.2e-5, y 3.5e-3 → 7.8e-5 of the peak); what
/// is left is the truncated modes' dynamic amplification, small because they
/// lie far above the loading's frequencies. The indicators, dominated by
/// wheelset and vehicle inertia, move little either way (reported, not
/// asserted).
#[test]
fn the_mode_acceleration_correction_reduces_the_deck_displacement_error() {
    let [fe, plain, corrected] = modal_deck_runs(8, 1e-8);
    let (p, c) = (
        relative_differences(&plain, &fe),
        relative_differences(&corrected, &fe),
    );
    eprintln!("8 modes against the FE deck: plain {p:?}, corrected {c:?}");
    for k in [4, 5] {
        assert!(
            c[k] < p[k] / 3.0,
            "quantity {k}: corrected {} plain {}",
            c[k],
            p[k]
        );
    }
}

/// Regression: the coupled step once Anderson-mixed the whole displacement
/// and took the rates from "mixed whole − last share", so a mixing step
/// moved part of the quasi-static share into the dynamic part, whose rates
/// carry a0 = 4/dt²; on viaduct-10x32 with 20 corrected modes the iteration
/// never converged and the deck blew up within 0.1 s. The dynamic part and
/// the share are now iterated and mixed as one state.
#[test]
fn regression_mixing_the_whole_displacement_leaked_the_static_share_into_the_rates() {
    let text = common::bridge_text("viaduct-10x32");
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("crh380a-8");
    let modes = bridge.modes(20).unwrap();
    let bytes =
        railquake_rom::package::write_for(&bridge, &modes, &text, &train.vehicles, 1e-3, None)
            .unwrap();
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let deck = ModalDeck::new(&bridge, &modes, cfg.dt, true).unwrap();
    let s0 = common::cruising(10.0, 300.0 / 3.6);
    let mut m =
        FullModel::with_deck(&bridge, pkg, &common::consist(&train), cfg, s0, deck).unwrap();
    for k in 0..=500 {
        let adv = m.push_ground(k as f64 * 1e-3, [0.0; 3]).unwrap();
        assert_eq!(adv.health, railquake_core::advisory::Health::Ok, "step {k}");
        assert!(
            m.last_step().iterations <= 5,
            "step {k}: {} passes",
            m.last_step().iterations
        );
    }
    // Train entering on smooth, still track: unloading from the deck's
    // deflection only, a few per cent.
    assert!(
        m.peaks().unloading.value < 0.05,
        "{}",
        m.peaks().unloading.value
    );
}

/// Regression: the full model flagged no fault on a refused sample,
/// ignored the sample-gap limit, and its faults never expired. It now takes
/// samples through the core's intake: on the same stream of good, NaN,
/// implausible, duplicate, late and gapped samples both models answer with
/// the same error or none, the same health, and the same level, sample for
/// sample, and both recover once the fault hold has passed.
#[test]
fn both_models_refuse_fault_and_recover_alike() {
    let text = common::bridge_text("ss32");
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("manchester-8");
    let bytes = common::package(&text, &train, 8);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let consist = common::consist(&train);
    let cfg = EngineConfig::with_limits(pkg.limits());
    let s0 = common::cruising(-100.0, 30.0);
    let mut reduced = Engine::new(pkg, &consist, cfg, s0).unwrap();
    let mut full = FullModel::new(&bridge, pkg, &consist, cfg, s0).unwrap();
    let g = 9.80665;
    let mut stream: Vec<(f64, [f64; 3])> = (0..50)
        .map(|k| (k as f64 * 0.01, [0.0, 0.1, 0.0]))
        .collect();
    stream.extend([
        (0.50, [f64::NAN, 0.0, 0.0]),
        (0.51, [0.0, 5.0 * g, 0.0]),
        (0.49, [0.0; 3]),
        (0.49, [0.0; 3]),
        (3.0, [0.0; 3]),
    ]);
    stream.extend((1..600).map(|k| (3.0 + k as f64 * 0.01, [0.0, 0.1, 0.0])));
    let mut refusals = 0;
    for (t, a) in stream {
        let (r, f) = (reduced.push_ground(t, a), full.push_ground(t, a));
        assert_eq!(r.is_err(), f.is_err(), "t = {t}: {r:?} vs {f:?}");
        if let (Err(er), Err(ef)) = (r, f) {
            assert_eq!(er, ef, "t = {t}");
            refusals += 1;
        }
        let (ar, af) = (reduced.advisory(), full.advisory());
        assert_eq!((ar.health, ar.level), (af.health, af.level), "t = {t}");
        if r.is_err() {
            assert_eq!(
                af.health,
                railquake_core::advisory::Health::Degraded,
                "t = {t}"
            );
        }
    }
    assert_eq!(refusals, 5);
    assert_eq!(full.advisory().health, railquake_core::advisory::Health::Ok);
}

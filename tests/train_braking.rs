//! Train braking: the reference train's brakes from its TOML, and a braked
//! train driven through the engine ending where its kinematics say.

mod common;

use railquake_core::advisory::Reasons;
use railquake_core::engine::{Engine, EngineConfig, InputError, TrainAction};
use railquake_core::package::ModelPackage;

/// The CRH380A-8 TOML carries its brakes (0.6 / 0.8 m/s², 1.3 s, 160 km/h).
#[test]
fn the_reference_train_carries_its_brakes() {
    let b = common::train("crh380a-8").brakes.unwrap();
    assert_eq!(
        (
            b.service_deceleration,
            b.emergency_deceleration,
            b.build_up_delay
        ),
        (0.6, 0.8, 1.3)
    );
    assert!((b.caution_speed - 160.0 / 3.6).abs() < 1e-12);
    // The other reference trains that run in service carry theirs (assumed,
    // as their descriptions say); the academic load models carry none.
    for name in ["manchester-8", "xia-test-train"] {
        let b = common::train(name).brakes;
        assert!(b.is_some_and(|b| b.is_valid()), "{name}: {b:?}");
    }
    for name in ["moving-force", "yang-yau-sprung-mass"] {
        assert!(common::train(name).brakes.is_none(), "{name}");
    }
}

/// A `[brakes]` value out of range is refused with the file and the field.
#[test]
fn bad_brakes_are_refused_by_field() {
    let dir = std::env::temp_dir().join(format!("railquake-brakes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let vehicle = common::models().join("vehicles/crh380a.toml");
    let text = format!(
        "name = \"bad\"\n[vehicles]\ncrh380a = {:?}\n[[cars]]\nvehicle = \"crh380a\"\n[brakes]\nservice_deceleration = 0.6\nemergency_deceleration = -0.8\nbuild_up_delay = 1.3\ncaution_speed_kmh = 160.0\n",
        vehicle.display().to_string()
    );
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let err = railquake_rom::vehicle::Train::load(&path)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("brakes.emergency_deceleration") && err.contains("-0.8"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// An emergency brake commanded at t = 1 s, the train running at 300 km/h
/// towards the still viaduct from 4.4 km before it: the engine's train
/// stops at s₀ + V₀(t_c + τ) + V₀²/(2b) (τ = 1.3 s, b = 0.8 m/s²), i.e.
/// on the bridge, and stays there; a bad command is refused.
#[test]
fn a_braked_train_stops_where_the_kinematics_say() {
    let text = common::bridge_text("viaduct-10x32");
    let train = common::train("crh380a-8");
    let bytes = common::package(&text, &train, 20);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let v0 = 300.0 / 3.6;
    let start = common::cruising(-4400.0, v0);
    let cfg = EngineConfig::with_limits(pkg.limits());
    let mut e = Engine::new(pkg, &common::consist(&train), cfg, start).unwrap();
    let brakes = train.brakes.unwrap();
    let command = brakes.command(TrainAction::EmergencyBrake, 1.0).unwrap();
    let bad = railquake_core::engine::BrakeCommand {
        deceleration: f64::NAN,
        ..command
    };
    assert_eq!(e.apply_brakes(bad), Err(InputError::BadBrakeCommand));
    e.apply_brakes(command).unwrap();
    // Regression: a bad brake command faulted as a bad train state.
    e.push_ground(0.0, [0.0; 3]).unwrap();
    let stepped = e.push_ground(0.01, [0.0; 3]).unwrap();
    assert!(stepped.reasons.any(Reasons::BAD_BRAKE_COMMAND));
    let t_stop = 1.0 + 1.3 + v0 / 0.8;
    for k in 2..=((t_stop + 5.0) / 0.01) as usize {
        e.push_ground(k as f64 * 0.01, [0.0; 3]).unwrap();
    }
    let s_stop = -4400.0 + v0 * 2.3 + v0 * v0 / (2.0 * 0.8);
    let now = e.train_state();
    assert!(now.speed == 0.0, "{}", now.speed);
    assert!(
        (now.s_head - s_stop).abs() < 1e-6,
        "{} {s_stop}",
        now.s_head
    );
    assert!(
        s_stop > 0.0 && s_stop < pkg.track_length(),
        "stops on the bridge: {s_stop}"
    );
}

/// A snapshot resumes bit for bit: run 2 s of shaking with the train on
/// the bridge, snapshot, brake and run 1.5 s more; restore and run the same
/// 1.5 s again: the same peaks, the same state, the same train position.
#[test]
fn a_restored_snapshot_resumes_bit_for_bit() {
    let text = common::bridge_text("viaduct-10x32");
    let train = common::train("crh380a-8");
    let bytes = common::package(&text, &train, 20);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let start = common::cruising(150.0, 300.0 / 3.6);
    let cfg = EngineConfig::with_limits(pkg.limits());
    let mut e = Engine::new(pkg, &common::consist(&train), cfg, start).unwrap();
    let ground = |t: f64| {
        [
            0.3 * (5.0 * t).sin(),
            2.0 * (9.0 * t).sin(),
            1.0 * (13.0 * t).cos(),
        ]
    };
    for k in 0..=400 {
        let t = k as f64 * 5e-3;
        e.push_ground(t, ground(t)).unwrap();
    }
    let snap = e.snapshot();
    let run = |e: &mut Engine<'_>| {
        e.apply_brakes(
            train
                .brakes
                .unwrap()
                .command(TrainAction::EmergencyBrake, 2.0)
                .unwrap(),
        )
        .unwrap();
        for k in 401..=700 {
            let t = k as f64 * 5e-3;
            e.push_ground(t, ground(t)).unwrap();
        }
        let (q, _, _) = e.modal_state();
        (*e.peaks(), q.to_vec(), e.train_state())
    };
    let first = run(&mut e);
    e.restore(&snap);
    let second = run(&mut e);
    assert_eq!(first.0, second.0);
    assert!(first
        .1
        .iter()
        .zip(&second.1)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(first.2, second.2);
    assert!(first.2.speed < 300.0 / 3.6, "the brakes acted");
}

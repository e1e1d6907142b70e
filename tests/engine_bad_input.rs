//! Bad input never panics: NaN and infinite samples, samples out of order or
//! duplicated, time jumps and bad train states become typed errors and a
//! degraded advisory, and the engine goes on.

mod common;

use proptest::prelude::*;
use railquake_core::advisory::{Health, Level, Reasons};
use railquake_core::engine::{
    Engine, EngineConfig, EngineError, InputError, Peak, TrainState, REST_BEFORE_FIRST_S, SATURATED,
};
use railquake_core::package::ModelPackage;
use std::sync::OnceLock;

fn bytes() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| {
        common::package(
            &common::bridge_text("ss32"),
            &common::train("manchester-8"),
            10,
        )
    })
}

fn engine() -> Engine<'static> {
    let pkg = ModelPackage::parse(bytes()).unwrap();
    let start = TrainState {
        t: 0.0,
        s_head: 10.0,
        speed: 50.0,
        acceleration: 0.0,
    };
    Engine::new(
        pkg,
        &["manchester"; 3],
        EngineConfig::with_limits(pkg.limits()),
        start,
    )
    .unwrap()
}

#[test]
fn each_fault_is_typed_and_degrades_the_advisory() {
    let mut e = engine();
    e.push_ground(0.0, [0.0; 3]).unwrap();
    e.push_ground(0.01, [0.1, 0.0, 0.0]).unwrap();
    assert_eq!(
        e.push_ground(0.02, [f64::NAN, 0.0, 0.0]),
        Err(InputError::NonFinite)
    );
    assert_eq!(e.advisory().health, Health::Degraded);
    assert!(e.advisory().level >= Level::Caution);
    assert_eq!(e.push_ground(0.01, [0.0; 3]), Err(InputError::Duplicate));
    assert_eq!(e.push_ground(0.005, [0.0; 3]), Err(InputError::OutOfOrder));
    assert_eq!(
        e.push_ground(f64::INFINITY, [0.0; 3]),
        Err(InputError::NonFinite)
    );
    assert_eq!(e.push_ground(2.0, [0.0; 3]), Err(InputError::TimeJump));
    assert!(
        (e.time() - 2.0).abs() < 1e-9,
        "the clock resumes at the new sample"
    );
    // A jump of an hour costs no hour of integration.
    let steps = e.steps();
    assert_eq!(e.push_ground(3602.0, [0.0; 3]), Err(InputError::TimeJump));
    // Regression: a jump longer than the fault hold cleared its own fault.
    assert_eq!(e.advisory().health, Health::Degraded);
    assert_eq!(e.steps(), steps);
    e.push_ground(3602.01, [0.0; 3]).unwrap();
    assert_eq!(e.steps(), steps + 10);
    let bad = TrainState {
        speed: -1.0,
        ..e.train_state()
    };
    assert_eq!(e.set_train_state(bad), Err(InputError::BadTrainState));
    // Regression: a negative speed faulted as a non-finite input.
    let reasons = e.push_ground(3602.02, [0.0; 3]).unwrap().reasons;
    assert!(reasons.any(Reasons::BAD_TRAIN_STATE) && !reasons.any(Reasons::NON_FINITE_INPUT));
    // Faults clear after the hold, the advisory steps down after its own.
    let mut t = 3602.02;
    while t < 3620.0 {
        t += 0.01;
        e.push_ground(t, [0.0; 3]).unwrap();
    }
    assert_eq!(e.advisory().health, Health::Ok);
    assert_eq!(e.advisory().level, Level::Clear);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_input_never_panics(
        samples in proptest::collection::vec(
            (prop_oneof![Just(0.0), -0.01f64..0.02, Just(f64::NAN), Just(1.0)],
             prop_oneof![-20.0f64..20.0, Just(f64::INFINITY), Just(f64::NAN)],
             -20.0f64..20.0, -20.0f64..20.0),
            1..120),
        states in proptest::collection::vec((0usize..120, -5.0f64..400.0, -10.0f64..120.0, -5.0f64..2.0), 0..4),
    ) {
        let mut e = engine();
        let mut t = 0.0;
        for (i, (dt, ax, ay, az)) in samples.into_iter().enumerate() {
            for (at, s, v, a) in &states {
                if *at == i {
                    let _ = e.set_train_state(TrainState { t, s_head: *s, speed: *v, acceleration: *a });
                }
            }
            t += dt;
            let refused = e.push_ground(t, [ax, ay, az]).is_err();
            let adv = e.advisory();
            // A refused sample leaves the advisory fail-safe at once.
            if refused {
                prop_assert!(adv.health == Health::Degraded && adv.level >= Level::Caution, "{adv:?}");
            }
            let (q, _, _) = e.modal_state();
            prop_assert!(q.iter().all(|v| v.is_finite()));
        }
    }
}

/// Regression: a record at 1e300 g ran to the end with a healthy status and
/// D = 6.8. A component beyond the plausible acceleration (4 g by default,
/// a strong-motion sensor's full scale) is refused as implausible, and the
/// advisory degrades; 3.9 g is accepted.
#[test]
fn a_record_at_1e300_g_is_refused_as_implausible() {
    let g = 9.80665;
    let mut e = engine();
    e.push_ground(0.0, [0.0; 3]).unwrap();
    e.push_ground(0.01, [0.0, 3.9 * g, 0.0]).unwrap();
    assert_eq!(e.advisory().health, Health::Ok);
    assert_eq!(
        e.push_ground(0.02, [0.0, 1e300 * g, 0.0]),
        Err(InputError::Implausible)
    );
    let a = e.advisory();
    assert_eq!(a.health, Health::Degraded);
    assert!(a.level >= Level::Caution);
    assert!(a.reasons.any(Reasons::IMPLAUSIBLE_INPUT));
    // The state did not take the sample in.
    let (q, _, _) = e.modal_state();
    assert!(q.iter().all(|v| v.abs() < 1.0));
}

/// Regression: `Peak::offer` ignored a NaN (read as "no exceedance"). A
/// non-finite value is kept as saturated, far above every limit, and
/// reported as not finite.
#[test]
fn a_nan_indicator_saturates_instead_of_vanishing() {
    let mut p = Peak::default();
    assert!(p.offer(0.3, 1.0, 0, 0));
    assert!(!p.offer(f64::NAN, 2.0, 1, 2));
    assert_eq!((p.value, p.t, p.car, p.wheelset), (SATURATED, 2.0, 1, 2));
    assert!(!p.offer(f64::INFINITY, 3.0, 0, 0));
    assert_eq!(p.value, SATURATED);
}

/// A configuration or initial state out of range is named with its value
/// and the range allowed.
#[test]
fn bad_configuration_is_named() {
    let pkg = ModelPackage::parse(bytes()).unwrap();
    let cfg = EngineConfig {
        dt: 0.1,
        ..EngineConfig::with_limits(pkg.limits())
    };
    let err = cfg.validate().unwrap_err();
    assert!(
        matches!(err, EngineError::Config { field: "dt", value, .. } if value == 0.1),
        "{err}"
    );
    assert!(
        err.to_string().contains("dt = 0.1") && err.to_string().contains("0.0125"),
        "{err}"
    );
    let cfg = EngineConfig {
        max_ground_acceleration: -1.0,
        ..EngineConfig::with_limits(pkg.limits())
    };
    assert!(matches!(
        cfg.validate(),
        Err(EngineError::Config {
            field: "max_ground_acceleration",
            ..
        })
    ));
    let start = TrainState {
        t: 0.0,
        s_head: 0.0,
        speed: f64::NAN,
        acceleration: 0.0,
    };
    let err = Engine::new(
        pkg,
        &["manchester"],
        EngineConfig::with_limits(pkg.limits()),
        start,
    )
    .err()
    .unwrap();
    assert!(
        matches!(
            err,
            EngineError::Config {
                field: "train.speed",
                ..
            }
        ),
        "{err}"
    );
}

/// The engine's fixed-capacity containers refuse what does not fit with a
/// typed error: a consist of more cars than `MAX_CARS`, or of more distinct
/// vehicle types than `MAX_TYPES` (each type is condensed once and kept).
#[test]
fn a_consist_beyond_its_capacity_is_refused() {
    use railquake_core::engine::{MAX_CARS, MAX_TYPES};
    let pkg = ModelPackage::parse(bytes()).unwrap();
    let start = common::cruising(10.0, 50.0);
    let cfg = EngineConfig::with_limits(pkg.limits());
    let long = vec!["manchester"; MAX_CARS + 1];
    assert!(matches!(
        Engine::new(pkg, &long, cfg, start),
        Err(EngineError::ConsistTooLarge)
    ));
    let names = ["manchester", "sprung-mass", "truck-5dof", "moving-force"];
    assert_eq!(names.len(), MAX_TYPES + 1);
    let vehicles: Vec<_> = names
        .iter()
        .map(|n| {
            railquake_rom::vehicle::train::load_vehicle(
                &common::models().join(format!("vehicles/{n}.toml")),
            )
            .unwrap()
        })
        .collect();
    let bytes =
        railquake_rom::package::build(&common::bridge_text("ss32"), &vehicles, 4, 1e-3).unwrap();
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    // Three types fit; the fourth does not.
    assert!(Engine::new(pkg, &names[..MAX_TYPES], cfg, start).is_ok());
    assert!(matches!(
        Engine::new(pkg, &names, cfg, start),
        Err(EngineError::ConsistTooLarge)
    ));
}

/// A stream joined an hour in (a service started late): the engine rests
/// only the last `REST_BEFORE_FIRST_S` before its first sample, not 3.6
/// million steps, and a standing train's response to the same shaking is
/// that of a stream that began 10 s after t = 0 (the same rest), to the
/// rounding of the later clock's step times.
#[test]
fn a_stream_joined_an_hour_in_rests_ten_seconds_not_an_hour() {
    assert_eq!(REST_BEFORE_FIRST_S, 10.0);
    let pkg = ModelPackage::parse(bytes()).unwrap();
    let run = |t0: f64| {
        let standing = TrainState {
            t: 0.0,
            s_head: 60.0,
            speed: 0.0,
            acceleration: 0.0,
        };
        let cfg = EngineConfig::with_limits(pkg.limits());
        let mut e = Engine::new(pkg, &["manchester"; 3], cfg, standing).unwrap();
        for k in 0..400 {
            let t = k as f64 * 0.005;
            let a = [0.0, 1.5 * (2.0 * std::f64::consts::PI * 2.0 * t).sin(), 0.0];
            let _ = e.push_ground(t0 + t, a);
        }
        (e.time(), *e.peaks())
    };
    let (t_early, early) = run(10.0);
    let (t_late, late) = run(3610.0);
    assert!(
        (t_late - t_early - 3600.0).abs() < 1e-6,
        "{t_early} {t_late}"
    );
    for (a, b) in [
        (early.derailment.value, late.derailment.value),
        (early.unloading.value, late.unloading.value),
        (
            early.lateral_force_ratio.value,
            late.lateral_force_ratio.value,
        ),
    ] {
        assert!(a > 0.0 && (a / b - 1.0).abs() < 1e-9, "{a} against {b}");
    }
}

/// A train at rest runs no distance: the standard forms' 2 m windows stand
/// still and keep their means, and the step says so; the JNR index, in
/// time, stays live. Nothing divides by the zero speed.
#[test]
fn a_train_at_rest_keeps_its_windows_and_says_so() {
    let pkg = ModelPackage::parse(bytes()).unwrap();
    let run = |speed: f64| {
        let start = TrainState {
            t: 0.0,
            s_head: 60.0,
            speed,
            acceleration: 0.0,
        };
        let cfg = EngineConfig::with_limits(pkg.limits());
        let mut e = Engine::new(pkg, &["manchester"; 3], cfg, start).unwrap();
        let mut held = Vec::new();
        for k in 0..400 {
            let t = k as f64 * 0.005;
            let a = [0.0, 1.5 * (2.0 * std::f64::consts::PI * 2.0 * t).sin(), 0.0];
            e.push_ground(t, a).unwrap();
            held.push(e.last_step().window_held);
        }
        (held, *e.peaks())
    };
    let (held, standing) = run(0.0);
    assert!(
        held.iter().skip(1).all(|h| *h),
        "a standing train's windows hold"
    );
    let s = &standing.standard;
    // The windows started full of the first step's state (the shaking's
    // first millisecond) and stood still: (Y/Q)2m and (SumY)2m stay at it
    // while the shaking loads the wheels (D grows); the JNR index and the
    // filtered loads follow the shaking.
    assert!(standing.derailment.value > 0.01, "{standing:?}");
    assert!(
        s.derailment.value < 0.01 * standing.derailment.value,
        "{s:?}"
    );
    assert!(
        s.lateral_force_ratio.value < 0.01 * standing.lateral_force_ratio.value,
        "{s:?}"
    );
    assert!(s.jnr.value > 0.0 && s.unloading.value > 0.0, "{s:?}");
    assert!(standing.standard.values().iter().all(|v| v.is_finite()));
    let (held, rolling) = run(20.0);
    assert!(held.iter().skip(1).all(|h| !*h));
    assert!(rolling.standard.derailment.value > 0.0);
}

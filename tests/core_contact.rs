//! The core engine on nonlinear wheel–rail contact against the full-order
//! model on the same contact (the model reduction's error alone), a
//! standing and a braking train that stay quiet, and what cannot run on
//! the contact refused by name.

mod common;

use std::f64::consts::PI;

use railquake_core::engine::{
    ContactTypeError, Engine, EngineConfig, EngineError, Peaks, WheelRail,
};
use railquake_core::package::ModelPackage;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::contact::section::with_contact_section;
use railquake_rom::contact::spec::ContactSpec;
use railquake_rom::full::FullModel;
use railquake_rom::vehicle::Train;

/// `bytes` with the bundled contact for `train`'s wheels.
fn on_contact(bytes: &[u8], train: &Train) -> Vec<u8> {
    let radii: Vec<f64> = train.vehicles.iter().map(|v| v.spec.wheel_radius).collect();
    with_contact_section(bytes, &ContactSpec::bundled(), &radii).unwrap()
}

fn sine(amplitude: [f64; 3], hz: f64) -> impl Fn(f64) -> [f64; 3] {
    move |t| amplitude.map(|a| a * (2.0 * PI * hz * t).sin())
}

/// One CRH380A car on the 32 m span, its head at `s_head` at `kmh` with
/// acceleration `accel` \[m/s²\] (to a stop), for `t_end` s under
/// `ground(t)`, on the core on contact and on the full model on the same
/// contact.
fn one_car(
    (s_head, kmh, accel): (f64, f64, f64),
    t_end: f64,
    ground: impl Fn(f64) -> [f64; 3],
) -> (Peaks, Peaks) {
    let text = common::bridge_text("ss32");
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("crh380a-8");
    let bytes = on_contact(&common::package(&text, &train, 12), &train);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let start = railquake_core::engine::TrainState {
        acceleration: accel,
        ..common::cruising(s_head, kmh / 3.6)
    };
    let mut core = Engine::new(pkg, &["crh380a"], cfg, start).unwrap();
    let mut full = FullModel::new(&bridge, pkg, &["crh380a"], cfg, start)
        .unwrap()
        .with_nonlinear_contact(&ContactSpec::bundled())
        .unwrap();
    let steps = (t_end / 1e-3).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * 1e-3;
        core.push_ground(t, ground(t)).unwrap();
        full.push_ground(t, ground(t)).unwrap();
    }
    (*core.peaks(), *full.peaks())
}

/// Standing and braking, the core's free wheelsets stay quiet: no creep
/// chatter, no detachment, the advisory Clear. Standing under a faint sway
/// (1e-3 m/s² at 1 Hz) each wheel's Y/Q approaches the cone's tan γ = 0.05
/// as the full model's does (the creep damper relaxes onto the pads), and
/// the two agree on D within 2 % (their integrators differ: RK4 at
/// shortened sub-steps against implicit–explicit Verlet at 0.1 ms). A car
/// braking from 10 km/h to a stop at 1 m/s² (crossing the smallest creep
/// speed on the way) reads the same D and H as the full model's, within
/// 2 %.
#[test]
fn standing_and_braking_cars_on_contact_stay_quiet() {
    let sway = sine([0.0, 1e-3, 0.0], 1.0);
    let (core, full) = one_car((28.5, 0.0, 0.0), 1.0, &sway);
    let d = core.derailment.value;
    assert!(d > 0.94 * 0.05 && d < 0.05 * 1.001, "standing Y/Q {d}");
    let (dc, df) = (core.derailment.value, full.derailment.value);
    assert!((dc / df - 1.0).abs() < 0.02, "standing D {dc} against {df}");
    // 10 km/h to a stop at 1 m/s² in 2.8 s over 3.9 m: the wheels stay on
    // the span (a span end is an impact to a free wheelset).
    let (core, full) = one_car((30.0, 10.0, -1.0), 4.0, &sway);
    for (name, c, f) in [
        ("D", core.derailment.value, full.derailment.value),
        (
            "H/H_lim",
            core.lateral_force_ratio.value,
            full.lateral_force_ratio.value,
        ),
    ] {
        assert!(
            (c / f - 1.0).abs() < 0.02,
            "braking {name}: {c} against {f}"
        );
    }
    assert_eq!(core.contact.detachments, 0);
    assert!(core.contact.derailment.is_none());
}

/// The core on contact against the full model on the same contact: FEMA
/// far-field `record` at `pga` g (h1 lateral, vertical 2/3 of h1), the
/// 8-car CRH380A at 300 km/h over viaduct-10x32, 60 modes, the crossing
/// centred on the peak. Held to the acceptance: every standard form within
/// 5 %, the peak wheel lift within 10 % where the full model lifts (and
/// under 0.05 mm where it does not: the core's measured worst is 17 µm),
/// the first contact event (a wheel's detachment, both timed by the
/// interference's zero crossing in a 0.1 ms sub-step) within 1 ms, the
/// same derailment verdict. Over 24 cases the worst standard form is
/// 1.8 % off (docs/verification.md): 5 % is the acceptance's, not a fit.
fn core_agrees_with_the_full_model(record: &str, pga: f64) {
    let text = common::bridge_text("viaduct-10x32");
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("crh380a-8");
    let bytes = on_contact(&common::package(&text, &train, 60), &train);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let consist = common::consist(&train);
    let cfg = EngineConfig::for_package(&pkg);
    let record = railquake_eval::record::read_samples(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/ground-motions/fema-p695")
            .join(record),
    )
    .unwrap();
    let ground = railquake_eval::record::ground_motion(
        &record,
        [Some(1), Some(0), None],
        Some(pga),
        Some(2.0 / 3.0),
    )
    .unwrap();
    let sc = railquake_eval::scenario::Scenario::new(
        &ground,
        (pkg.track_length(), train.length()),
        300.0 / 3.6,
        None,
        None,
        Vec::new(),
    )
    .unwrap();
    let mut core = Engine::new(pkg, &consist, cfg, sc.start()).unwrap();
    let core = railquake_eval::scenario::run(&mut core, &sc, &cfg, |_| ()).unwrap();
    let mut full = FullModel::new(&bridge, pkg, &consist, cfg, sc.start())
        .unwrap()
        .with_nonlinear_contact(&ContactSpec::bundled())
        .unwrap();
    let full_out = railquake_eval::scenario::run(&mut full, &sc, &cfg, |_| ()).unwrap();
    let (c, f) = (
        core.peaks.standard.values(),
        full_out.peaks.standard.values(),
    );
    eprintln!("core {c:?}\nfull {f:?}");
    for (k, name) in railquake_eval::scenario::STANDARD_NAMES.iter().enumerate() {
        assert!(
            (c[k] / f[k] - 1.0).abs() < 0.05,
            "{name}: core {} against full {}",
            c[k],
            f[k]
        );
    }
    let report = full.contact_report().unwrap();
    assert_eq!(
        core.peaks.contact.derailment.is_some(),
        report.derailment.is_some()
    );
    let (lift, full_lift) = (core.peaks.contact.wheel_lift.value, report.peak_wheel_lift);
    eprintln!("wheel lift: core {lift} m, full {full_lift} m");
    if full_lift > 0.0 {
        assert!(
            (lift / full_lift - 1.0).abs() < 0.1,
            "lift {lift} against {full_lift}"
        );
    } else {
        assert!(
            lift < 5e-5,
            "the core lifts {lift} m where the full model does not"
        );
    }
    let core_first = core.peaks.contact.first_detachment.map(|e| e.t);
    let full_first = report.events.first().map(|e| e.t);
    eprintln!("first detachment: core {core_first:?} s, full {full_first:?} s");
    match (core_first, full_first) {
        (Some(c), Some(f)) => assert!((c - f).abs() < 1e-3, "core {c} s, full {f} s"),
        // A core wheel that rises a few micrometres off its tread where
        // the full model's stays down is held by the lift's bound above.
        (Some(_), None) => {}
        (c, f) => assert_eq!(c.is_some(), f.is_some(), "core {c:?}, full {f:?}"),
    }
}

/// The reference scenario (far-field 06 at 0.3 g): flange contact, an
/// 11 mm shift; (ΣY)₂ₘ 1.051 against 1.052 once the core's rail bends as
/// the full model's (1.112 before).
#[test]
fn on_the_reference_scenario_the_core_on_contact_gives_the_full_models_indicators() {
    core_agrees_with_the_full_model("farfield-06-RSN174.csv", 0.3);
}

/// Far-field 07 at 0.6 g: wheels lift (0.94 mm in the full model) and
/// detach, so the lift and the event time are held too.
#[test]
fn where_wheels_lift_the_core_on_contact_lifts_them_as_the_full_model() {
    core_agrees_with_the_full_model("farfield-07-RSN1111.csv", 0.6);
}

/// What cannot run on the core's contact is refused by name: a car without
/// wheels (a moving force) on a package whose contact serves another
/// type's wheels, and a package of the span-local basis; the linked
/// wheelsets asked for on a contact package run as on a package without
/// the section, to the bit.
#[test]
fn what_the_contact_cannot_take_is_refused_and_linked_stays_linked() {
    let text = common::bridge_text("ss32");
    let mut train = common::train("crh380a-8");
    let forces = common::train("moving-force");
    train.vehicles.extend(forces.vehicles.iter().cloned());
    let plain = common::package(&text, &train, 8);
    let bytes = on_contact(&plain, &train);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let start = common::cruising(10.0, 20.0);
    let force_type = common::consist(&forces)[0];
    let e = Engine::new(pkg, &[force_type], cfg, start).err().unwrap();
    assert!(
        matches!(
            e,
            EngineError::ContactVehicle {
                car: 0,
                reason: ContactTypeError::NoWheel
            }
        ),
        "{e}"
    );
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let local = railquake_rom::package::write_with(
        &bridge,
        railquake_rom::package::Basis::Local(railquake_rom::bridge::substructure::LocalOptions {
            cutoff_hz: 30.0,
        }),
        &text,
        &train.vehicles,
        1e-3,
        None,
    )
    .unwrap()
    .0;
    let local = on_contact(&local, &train);
    let lpkg = ModelPackage::parse(&local).unwrap();
    let e = Engine::new(lpkg, &["crh380a"], EngineConfig::for_package(&lpkg), start)
        .err()
        .unwrap();
    assert!(matches!(e, EngineError::ContactNeedsGlobalBasis), "{e}");
    // Linked on the contact package, and on the plain one.
    let linked = EngineConfig {
        wheel_rail: WheelRail::Linked,
        ..cfg
    };
    let plain_pkg = ModelPackage::parse(&plain).unwrap();
    let shake = sine([0.0, 0.5, 0.3], 2.0);
    let mut a = Engine::new(pkg, &["crh380a"], linked, start).unwrap();
    let mut b = Engine::new(plain_pkg, &["crh380a"], cfg, start).unwrap();
    for k in 0..500 {
        let t = k as f64 * 1e-3;
        a.push_ground(t, shake(t)).unwrap();
        b.push_ground(t, shake(t)).unwrap();
    }
    assert_eq!(a.modal_state(), b.modal_state());
    assert_eq!(a.car_state(0), b.car_state(0));
}

/// An engine on contact hands a look-ahead a linked copy
/// (`Engine::linked`): after the fork its wheelsets follow the rails. A
/// car standing on still ground sits in static equilibrium on either
/// contact (the wheelsets' DOFs are measured from it), so a linked copy
/// forked there and then shaken (0.5 m/s² lateral at 1 Hz, 1 s) reads the
/// car body and the wheel forces of an engine linked from the start, to
/// what the free wheelsets' settling left at the fork; and a linked
/// engine's own linked copy is its clone, to the bit.
#[test]
fn a_linked_copy_of_an_engine_on_contact_steps_as_a_linked_engine() {
    let text = common::bridge_text("ss32");
    let train = common::train("crh380a-8");
    let bytes = on_contact(&common::package(&text, &train, 12), &train);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let start = common::cruising(28.5, 0.0);
    let on_contact_cfg = EngineConfig::with_limits(pkg.limits());
    let linked_cfg = EngineConfig {
        wheel_rail: WheelRail::Linked,
        ..on_contact_cfg
    };
    let mut on_contact = Engine::new(pkg, &["crh380a"], on_contact_cfg, start).unwrap();
    let mut linked = Engine::new(pkg, &["crh380a"], linked_cfg, start).unwrap();
    let shake = sine([0.0, 0.5, 0.0], 1.0);
    let feed = |e: &mut Engine<'_>, from: usize, to: usize, ground: &dyn Fn(f64) -> [f64; 3]| {
        for k in from..to {
            let t = k as f64 * 1e-3;
            e.push_ground(t, ground(t)).unwrap();
        }
    };
    feed(&mut on_contact, 0, 500, &|_| [0.0; 3]);
    feed(&mut linked, 0, 500, &|_| [0.0; 3]);
    let mut copy = on_contact.linked();
    let mut twin = linked.linked();
    copy.reset_peaks();
    linked.reset_peaks();
    twin.reset_peaks();
    let shaken = |t: f64| shake(t - 0.5);
    feed(&mut copy, 500, 1500, &shaken);
    feed(&mut linked, 500, 1500, &shaken);
    feed(&mut twin, 500, 1500, &shaken);
    let (c, l) = (copy.peaks(), linked.peaks());
    eprintln!("copy {:?}\nlinked {:?}", c.values(), l.values());
    assert_eq!(twin.peaks(), l);
    assert_eq!(c.contact.detachments, 0);
    // The settling's residue moves each peak by under 0.1 % of its limit
    // (measured: a_z by 9e-4 m/s², D by 8e-7), where a fork from another
    // state would move them by the shaking's own share.
    let names = ["D", "O", "U", "H/H_lim", "a_z", "a_y"];
    for ((name, limit), (a, b)) in names
        .iter()
        .zip(pkg.limits().values())
        .zip(c.values().into_iter().zip(l.values()))
    {
        assert!((a - b).abs() < 1e-3 * limit, "{name}: {a} against {b}");
    }
}

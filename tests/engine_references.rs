//! The core engine against independent references: Frýba's closed
//! form for a moving force, an RK4 integration of the sprung-mass equations,
//! statics, symmetry, energy balance and determinism.

mod common;

use std::f64::consts::PI;

use railquake_core::engine::{Engine, EngineConfig, TrainState};
use railquake_core::package::ModelPackage;
use railquake_rom::vehicle::Train;

/// The sprung mass on `pkg` at 100 km/h with step `dt`, its contact point
/// (0.5 m behind the head) at s = 0 at t = 0, the ground still at t = 0.
fn sprung_mass_engine<'a>(pkg: ModelPackage<'a>, dt: f64) -> Engine<'a> {
    let cfg = EngineConfig {
        dt,
        ..EngineConfig::with_limits(pkg.limits())
    };
    let start = common::cruising(0.5, 100.0 / 3.6);
    let mut e = Engine::new(pkg, &["sprung-mass"], cfg, start).unwrap();
    e.push_ground(0.0, [0.0; 3]).unwrap();
    e
}

/// An engine for the whole train with the package's limits, the head at
/// `s_head` at t = 0 moving at `speed`.
fn train_engine<'a>(pkg: ModelPackage<'a>, train: &Train, s_head: f64, speed: f64) -> Engine<'a> {
    let start = TrainState {
        t: 0.0,
        s_head,
        speed,
        acceleration: 0.0,
    };
    Engine::new(
        pkg,
        &common::consist(train),
        EngineConfig::with_limits(pkg.limits()),
        start,
    )
    .unwrap()
}

/// Steps the engine with a still ground every dt until `t_end`, calling
/// `each` after every step.
fn run_still(engine: &mut Engine<'_>, t_end: f64, mut each: impl FnMut(&Engine<'_>)) {
    let dt = engine.config().dt;
    let steps = (t_end / dt).round() as usize;
    for k in 1..=steps {
        engine.push_ground(k as f64 * dt, [0.0; 3]).unwrap();
        each(engine);
    }
}

#[test]
fn moving_force_matches_frybas_amplification() {
    let text = common::undamped(&common::bridge_text("yang-yau-beam"));
    let train = common::train("moving-force");
    let bytes = common::package(&text, &train, 20);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let (l, ei, m, p): (f64, f64, f64, f64) = (25.0, 2.87e9 * 2.90, 2303.0, 100e3);
    let f1 = PI / (2.0 * l * l) * (ei / m).sqrt();
    for alpha in [0.2, 0.3, 0.5] {
        let v = alpha * 2.0 * f1 * l;
        // The force sits 0.5 m behind the head (half the 1 m vehicle): start it at s = 0.
        let start = common::cruising(0.5, v);
        let mut e = Engine::new(
            pkg,
            &["moving-force"],
            EngineConfig::with_limits(pkg.limits()),
            start,
        )
        .unwrap();
        e.push_ground(0.0, [0.0; 3]).unwrap();
        let mut peak: f64 = 0.0;
        run_still(&mut e, l / v, |e| {
            peak = peak.max(-e.deck_response(12.5).unwrap()[0])
        });
        let engine = peak / (p * l.powi(3) / (48.0 * ei));
        let exact = common::fryba_amplification(alpha, l, ei, m);
        eprintln!(
            "alpha {alpha}: engine {engine:.5}, Fryba {exact:.5}, error {:+.3} %",
            100.0 * (engine / exact - 1.0)
        );
        // 1 %: Newmark's period error (ω₁dt)²/12 ≈ 8e-5, modal truncation
        // (vertical modes above the fifth) ≈ 1e-3 of the static part, FE
        // discretisation < 1e-4; a wrong force, mode shape or sign is ≫ 1 %.
        assert!(
            (engine / exact - 1.0).abs() < 0.01,
            "alpha {alpha}: {engine} vs {exact}"
        );
    }
}

/// RK4 at h = 1e-5 s on the same modal equations (the package's ω, ζ and
/// φ_z along the track) and the sprung mass: q̈ + 2ζωq̇ + ω²q = −φ_z(s) R,
/// m z̈ + k(z − u) = 0, R = k(u − z) + W, u = φ_z(s)·q, s = V t.
fn sprung_mass_rk4(pkg: &ModelPackage<'_>, v: f64, t_end: f64) -> (f64, f64) {
    let (m, k, w) = (5750.0, 1595e3, 5750.0 * 9.80665);
    let n = pkg.mode_count();
    let modes: Vec<_> = (0..n).map(|i| pkg.mode(i).unwrap()).collect();
    let phi = |s: f64| -> Vec<f64> {
        (0..n)
            .map(|i| pkg.shape_at(s.min(25.0), i).map_or(0.0, |a| a.z[0]))
            .collect()
    };
    let mid: Vec<f64> = phi(12.5);
    // y = [q (n), q̇ (n), z, ż]
    let f = |t: f64, y: &[f64]| -> Vec<f64> {
        let ph = phi(v * t);
        let u: f64 = ph.iter().zip(&y[..n]).map(|(a, b)| a * b).sum();
        let z = y[2 * n];
        let r = k * (u - z) + w;
        let mut d = vec![0.0; 2 * n + 2];
        for i in 0..n {
            d[i] = y[n + i];
            let (om, ze) = (modes[i].omega, modes[i].zeta);
            d[n + i] = -2.0 * ze * om * y[n + i] - om * om * y[i] - ph[i] * r;
        }
        d[2 * n] = y[2 * n + 1];
        d[2 * n + 1] = -k * (z - u) / m;
        d
    };
    let h = 1e-5;
    let mut y = vec![0.0; 2 * n + 2];
    let (mut peak_w, mut peak_a): (f64, f64) = (0.0, 0.0);
    let steps = (t_end / h).round() as usize;
    for s in 0..steps {
        let t = s as f64 * h;
        let k1 = f(t, &y);
        let y2: Vec<f64> = y.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
        let k2 = f(t + 0.5 * h, &y2);
        let y3: Vec<f64> = y.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
        let k3 = f(t + 0.5 * h, &y3);
        let y4: Vec<f64> = y.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        let k4 = f(t + h, &y4);
        for i in 0..y.len() {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let wmid: f64 = mid.iter().zip(&y[..n]).map(|(a, b)| a * b).sum();
        peak_w = peak_w.max(-wmid);
        peak_a = peak_a.max(f(t + h, &y)[2 * n + 1].abs());
    }
    (peak_w, peak_a)
}

#[test]
fn sprung_mass_matches_an_rk4_solution_of_the_same_equations() {
    let text = common::bridge_text("yang-yau-beam");
    let train = common::train("yang-yau-sprung-mass");
    let bytes = common::package(&text, &train, 12);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let v = 100.0 / 3.6;
    let t_end = 25.0 / v;
    let mut e = sprung_mass_engine(pkg, 1e-4);
    let (mut peak_w, mut peak_a): (f64, f64) = (0.0, 0.0);
    run_still(&mut e, t_end, |e| {
        peak_w = peak_w.max(-e.deck_response(12.5).unwrap()[0]);
        peak_a = peak_a.max(e.car_state(0).unwrap().2[0].abs());
    });
    let (rk_w, rk_a) = sprung_mass_rk4(&pkg, v, t_end);
    eprintln!("sprung mass: midspan {peak_w:.6e} vs RK4 {rk_w:.6e}; acceleration {peak_a:.5} vs {rk_a:.5}");
    // Newmark's error at dt = 1e-4 s is (ω dt)²/12: 6e-5 for the third
    // vertical mode (43 Hz), 5e-4 for the fifth; RK4 at 1e-5 s is exact to
    // far below that.
    assert!((peak_w / rk_w - 1.0).abs() < 1e-3, "{peak_w} vs {rk_w}");
    assert!((peak_a / rk_a - 1.0).abs() < 5e-3, "{peak_a} vs {rk_a}");
}

#[test]
fn a_vehicle_standing_on_rigid_track_keeps_its_static_loads_exactly() {
    let text = common::bridge_text("viaduct-10x32");
    let train = common::train("crh380a-8");
    let bytes = common::package(&text, &train, 20);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let mut e = train_engine(pkg, &train, -300.0, 0.0);
    e.push_ground(0.0, [0.0; 3]).unwrap();
    run_still(&mut e, 0.5, |_| {});
    let statics = &train.vehicles[0].static_loads;
    for car in 0..8 {
        let r = e.car_rail_forces(car).unwrap();
        for (j, w) in statics.iter().enumerate() {
            assert_eq!(
                [r[3 * j], r[3 * j + 1], r[3 * j + 2]],
                *w,
                "car {car} wheelset {j}"
            );
        }
    }
    assert_eq!(e.peaks().derailment.value, 0.0);
    assert_eq!(e.peaks().offload.value, 0.0);
}

/// A straight, laterally symmetric bridge shaken only vertically, under a
/// symmetric train: nothing pushes sideways or rolls, so H and M_θ — and with
/// them D and O — stay at rounding level.
#[test]
fn symmetric_vertical_shaking_gives_no_derailment_or_offload() {
    let text = common::bridge_text("viaduct-10x32");
    let train = common::train("crh380a-8");
    let bytes = common::package(&text, &train, 40);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let v = 300.0 / 3.6;
    let mut e = train_engine(pkg, &train, 0.0, v);
    for k in 0..=1000 {
        let t = k as f64 * 5e-3;
        e.push_ground(t, [0.0, 0.0, 1.5 * (2.0 * PI * 3.0 * t).sin()])
            .unwrap();
    }
    let p = e.peaks();
    assert!(
        p.unloading.value > 1e-3,
        "the shaking should unload wheels: {}",
        p.unloading.value
    );
    eprintln!(
        "symmetric: D {:e} O {:e} U {:e}",
        p.derailment.value, p.offload.value, p.unloading.value
    );
    // Rounding: forces of 1e5 N carry ~1e-11 N of noise per operation, a few
    // thousand operations a step: D and O of order 1e-15 (measured 5e-15,
    // 1e-15); 1e-12 leaves room and would still catch a leak of lateral
    // motion into the vertical modes (that was 1e-9 before the eigenvectors
    // were polished past the eigenvalues' convergence).
    assert!(
        p.derailment.value < 1e-12 && p.offload.value < 1e-12,
        "D {} O {}",
        p.derailment.value,
        p.offload.value
    );
}

/// Undamped bridge and sprung mass: the energy E = ½Σ(q̇² + ω²q²) + ½mż² +
/// ½k(z − u)² changes only by the work of the static load W on the moving
/// contact and of the contact force along the deflected track,
/// dE/dt = −W φ_z(s)·q̇ + (R − W) V φ_z'(s)·q (trapezoidal rule on the steps).
#[test]
fn energy_balance_of_the_undamped_coupled_system() {
    let text = common::undamped(&common::bridge_text("yang-yau-beam"));
    let train = common::train("yang-yau-sprung-mass");
    let bytes = common::package(&text, &train, 12);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let (m, k, w) = (5750.0, 1595e3, 5750.0 * 9.80665);
    let v = 100.0 / 3.6;
    let n = pkg.mode_count();
    let omega: Vec<f64> = (0..n).map(|i| pkg.mode(i).unwrap().omega).collect();
    let mut e = sprung_mass_engine(pkg, 2e-4);
    let state = |e: &Engine<'_>| {
        let (q, qd, _) = e.modal_state();
        let s = v * e.time();
        let shape: Vec<_> = (0..n)
            .map(|i| pkg.shape_at(s.min(25.0), i).unwrap().z)
            .collect();
        let u: f64 = shape.iter().zip(q).map(|(a, b)| a[0] * b).sum();
        let (x, xd, _) = e.car_state(0).unwrap();
        let energy = 0.5
            * (0..n)
                .map(|i| qd[i] * qd[i] + omega[i] * omega[i] * q[i] * q[i])
                .sum::<f64>()
            + 0.5 * m * xd[0] * xd[0]
            + 0.5 * k * (x[0] - u).powi(2);
        let r = e.car_rail_forces(0).unwrap()[1];
        let power = -w * shape.iter().zip(qd).map(|(a, b)| a[0] * b).sum::<f64>()
            + (r - w) * v * shape.iter().zip(q).map(|(a, b)| a[1] * b).sum::<f64>();
        (energy, power)
    };
    let (e0, mut p_prev) = state(&e);
    let mut work = 0.0;
    let mut peak_energy: f64 = 0.0;
    let mut worst: f64 = 0.0;
    run_still(&mut e, 24.0 / v, |e| {
        let (en, p) = state(e);
        work += 0.5 * (p + p_prev) * 2e-4;
        p_prev = p;
        peak_energy = peak_energy.max(en);
        worst = worst.max((en - e0 - work).abs());
    });
    eprintln!(
        "energy: peak {peak_energy:.4e} J, worst imbalance {worst:.3e} J ({:.4} %)",
        100.0 * worst / peak_energy
    );
    assert!(worst < 1e-3 * peak_energy);
}

#[test]
fn identical_inputs_give_identical_bits() {
    let text = common::bridge_text("viaduct-10x32");
    let train = common::train("crh380a-8");
    let bytes = common::package(&text, &train, 30);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let run = || {
        let mut e = train_engine(pkg, &train, 100.0, 80.0);
        for k in 0..400 {
            let t = k as f64 * 5e-3;
            let _ = e.push_ground(
                t,
                [
                    0.2 * (7.0 * t).sin(),
                    1.3 * (11.0 * t).sin(),
                    0.7 * (5.0 * t).cos(),
                ],
            );
        }
        let (q, qd, _) = e.modal_state();
        let bits: Vec<u64> = q.iter().chain(qd).map(|v| v.to_bits()).collect();
        (bits, *e.peaks())
    };
    let (a, pa) = run();
    let (b, pb) = run();
    assert_eq!(a, b);
    assert_eq!(pa, pb);
    assert!(pa.derailment.value > 0.0);
}

#[test]
fn a_package_that_does_not_match_the_consist_is_refused() {
    let text = common::bridge_text("ss32");
    let bytes = common::package(&text, &common::train("moving-force"), 4);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let err = Engine::new(
        pkg,
        &["moving-force", "crh380a"],
        EngineConfig::with_limits(pkg.limits()),
        TrainState::default(),
    )
    .err()
    .unwrap();
    assert_eq!(
        err,
        railquake_core::engine::EngineError::UnknownVehicle { car: 1 }
    );
    assert!(err.to_string().contains("does not match the consist"));
}

/// On a curve the rails carry the unbalanced lateral force: a train standing
/// (V = 0) on the canted xia-miandian curve has a_u = −g Δh / (2B₀) on every
/// body, and once its transients have died out the lateral rail forces of
/// all wheelsets add up to m_train · a_u (equilibrium of the vehicles; the
/// bridge's own deflection does not change the sum; tolerance 1e-3 for the
/// last of the decaying transients after 30 s).
#[test]
fn lateral_rail_forces_balance_the_unbalanced_acceleration() {
    let text = common::bridge_text("xia-miandian");
    let train = common::train("manchester-8");
    let bytes = common::package(&text, &train, 30);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let mass = train.total_mass();
    let cars = common::consist(&train);
    let cfg = EngineConfig {
        dt: 2e-3,
        ..EngineConfig::with_limits(pkg.limits())
    };
    // The first four cars (head at s = 100 m, 25 m cars) stand on the bridge; the rest are on the
    // straight approach, where a_u = 0.
    let standing = common::cruising(100.0, 0.0);
    let mut e = Engine::new(pkg, &cars, cfg, standing).unwrap();
    e.push_ground(0.0, [0.0; 3]).unwrap();
    for k in 1..=3000 {
        e.push_ground(k as f64 * 0.01, [0.0; 3]).unwrap();
    }
    let a_u = -9.80665 * 0.055 / 1.5;
    let expected = mass / 8.0 * a_u;
    for car in 0..8 {
        let h: f64 = e
            .car_rail_forces(car)
            .unwrap()
            .chunks(3)
            .map(|r| r[0])
            .sum();
        let want = if car < 4 { expected } else { 0.0 };
        assert!(
            (h - want).abs() < 1e-3 * expected.abs(),
            "car {car}: ΣH {h} vs {want}"
        );
    }
}

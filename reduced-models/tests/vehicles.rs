//! Multibody vehicles: symmetry, rigid-body modes, statics against hand
//! values, and frequencies against closed forms.

use std::f64::consts::PI;
use std::path::PathBuf;

use railquake_rom::linalg::dense_generalized;
use railquake_rom::vehicle::modes::rigid_track_modes;
use railquake_rom::vehicle::spec::{Dof, Follows, VehicleSpec};
use railquake_rom::vehicle::train::load_vehicle;
use railquake_rom::vehicle::{Train, VehicleModel};
use railquake_rom::GRAVITY;

fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

fn vehicle(name: &str) -> VehicleModel {
    load_vehicle(&models_dir().join(format!("vehicles/{name}.toml"))).unwrap()
}

const ALL: [&str; 8] = [
    "manchester",
    "crh380a",
    "locomotive-6axle",
    "hopper",
    "sprung-mass",
    "moving-force",
    "half-truck",
    "truck-5dof",
];

fn assert_symmetric(m: &nalgebra::DMatrix<f64>, what: &str) {
    let scale = m.amax().max(1.0);
    assert!(
        (m - m.transpose()).amax() <= 1e-12 * scale,
        "{what} not symmetric"
    );
}

#[test]
fn every_vehicle_has_symmetric_mass_damping_and_stiffness() {
    for name in ALL {
        let v = vehicle(name);
        for (m, what) in [
            (&v.m_vv, "M_vv"),
            (&v.c_vv, "C_vv"),
            (&v.k_vv, "K_vv"),
            (&v.m_ww, "M_ww"),
            (&v.c_ww, "C_ww"),
            (&v.k_ww, "K_ww"),
        ] {
            assert_symmetric(m, &format!("{name} {what}"));
        }
        if !v.free.is_empty() {
            assert!(
                v.m_vv.clone().cholesky().is_some(),
                "{name}: M_vv not positive definite"
            );
        }
    }
}

/// The Manchester car with nothing following the track floats: exactly six
/// zero frequencies. Two true mechanisms of the real car are removed first
/// so that "six" is a sharp check of the assembly: wheelset spin about the
/// axle (the pitch DOF is left out), and the pitch of each bogie with its
/// wheelsets about the line of its secondary springs (in the car they sit
/// side by side at one x; here each is split into two springs 0.5 m fore and
/// aft, which adds the missing pitch stiffness and nothing else).
#[test]
fn free_floating_vehicle_has_six_rigid_body_modes() {
    let text = std::fs::read_to_string(models_dir().join("vehicles/manchester.toml")).unwrap();
    let mut spec: VehicleSpec = toml::from_str(&text).unwrap();
    for s in spec
        .springs
        .iter_mut()
        .filter(|s| s.name.starts_with("secondary"))
    {
        s.at =
            s.at.iter()
                .flat_map(|p| [[p[0] + 0.5, p[1], p[2]], [p[0] - 0.5, p[1], p[2]]])
                .collect();
    }
    for b in &mut spec.bodies {
        b.dofs = if b.follows == Follows::Track {
            vec![Dof::X, Dof::Y, Dof::Z, Dof::Roll, Dof::Yaw]
        } else {
            vec![Dof::X, Dof::Y, Dof::Z, Dof::Roll, Dof::Pitch, Dof::Yaw]
        };
        b.follows = Follows::Free;
    }
    let (m, k) = VehicleModel::free_dof_matrices(&spec).unwrap();
    let n = m.nrows();
    let eig = dense_generalized(&k, &m, n).unwrap();
    let top = eig.values[n - 1];
    // Rounding in K (entries up to 3e7 N/m) leaves |λ| ≈ 1e-9 λ_max on the
    // rigid modes; the first elastic mode is ~1e-4 λ_max.
    let zeros = eig.values.iter().filter(|l| l.abs() < 1e-9 * top).count();
    assert_eq!(zeros, 6, "{:?}", &eig.values[..8]);
}

/// Rigid track carries the whole train: Σ N = Σ m g, to rounding.
#[test]
fn static_wheel_loads_add_up_to_the_train_weight() {
    for name in ["crh380a-8", "manchester-8", "xia-test-train"] {
        let t = Train::load(&models_dir().join(format!("trains/{name}.toml"))).unwrap();
        let weight = t.total_mass() * GRAVITY;
        assert!(
            (t.static_wheel_load_sum() - weight).abs() < 1e-9 * weight,
            "{name}"
        );
    }
}

/// Symmetric suspensions share the load by hand statics: every axle of the
/// locomotive carries 214 kN and of the hopper 204 kN (the Xia et al. axle
/// loads), a Manchester wheelset (m_c/4 + m_b/2 + m_w) g; and a vehicle
/// symmetric about its centre plane has no static lateral force or roll moment.
#[test]
fn axle_loads_equal_hand_statics() {
    let cases = [
        ("locomotive-6axle", 214e3),
        ("hopper", 204e3),
        (
            "manchester",
            (32000.0 / 4.0 + 2615.0 / 2.0 + 1813.0) * GRAVITY,
        ),
    ];
    for (name, hand) in cases {
        let v = vehicle(name);
        for w in &v.static_loads {
            assert!(
                (w[1] - hand).abs() < 1e-9 * hand,
                "{name}: {} vs {hand}",
                w[1]
            );
            assert!(
                w[0].abs() < 1e-6 && w[2].abs() < 1e-6,
                "{name}: H {} M {}",
                w[0],
                w[2]
            );
        }
    }
}

#[test]
fn sprung_mass_frequency_is_sqrt_k_over_m() {
    let modes = rigid_track_modes(&vehicle("sprung-mass")).unwrap();
    let exact = (1595e3f64 / 5750.0).sqrt() / (2.0 * PI);
    assert_eq!(modes.len(), 1);
    assert!((modes[0].freq_hz - exact).abs() < 1e-12 * exact);
}

/// The five-DOF truck's frequencies as published (given to four digits, so
/// 0.05 %): longitudinal and vertical follow from the published stiffnesses
/// and the 25 t mass alone.
#[test]
fn truck_5dof_frequencies_match_the_published_values() {
    let modes = rigid_track_modes(&vehicle("truck-5dof")).unwrap();
    let find = |dof: &str| {
        modes
            .iter()
            .find(|m| m.dominant == format!("body.{dof}"))
            .unwrap()
            .freq_hz
    };
    for (dof, f) in [
        ("x", 2.052),
        ("y", 2.052),
        ("z", 3.477),
        ("pitch", 2.697),
        ("roll", 1.739),
    ] {
        assert!(
            (find(dof) - f).abs() < 5e-4 * f,
            "{dof}: {} vs {f}",
            find(dof)
        );
    }
}

/// The moving force carries exactly its load and has no DOFs.
#[test]
fn moving_force_carries_its_load() {
    let v = vehicle("moving-force");
    assert!(v.free.is_empty());
    assert_eq!(v.static_loads, vec![[0.0, 100e3, 0.0]]);
}

/// Regression: a vehicle whose TOML names no output point reported car-body
/// accelerations of 0 (and so never met the comfort limits). Every vehicle
/// with a free body reports at least one point; without named points it is
/// the heaviest free body's centre of gravity, whose rows pick that body's
/// own lateral and vertical DOFs with weight 1 (a point at the CG moves
/// with the body's translation, whatever its rotations).
#[test]
fn every_vehicle_with_a_free_body_reports_car_body_accelerations() {
    for name in ALL {
        let v = vehicle(name);
        let spec: VehicleSpec = toml::from_str(
            &std::fs::read_to_string(models_dir().join(format!("vehicles/{name}.toml"))).unwrap(),
        )
        .unwrap();
        let has_free = spec.bodies.iter().any(|b| b.follows == Follows::Free);
        assert_eq!(!v.outputs.is_empty(), has_free, "{name}");
    }
    let v = vehicle("sprung-mass");
    assert_eq!(v.outputs.len(), 1);
    let (label, lateral, vertical) = &v.outputs[0];
    assert_eq!(label, "mass_cg");
    assert!(
        (vertical.sum() - 1.0).abs() < 1e-12 && vertical.iter().all(|w| *w == 0.0 || *w == 1.0)
    );
    assert!(lateral.iter().all(|w| *w == 0.0 || *w == 1.0));
}

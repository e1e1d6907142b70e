//! The full-order bridge against closed forms (Euler–Bernoulli beams, a
//! cantilever column, a two-span continuous beam), completeness of the modal
//! expansion, and statics of the curved bridge against hand values.

use std::f64::consts::PI;

use nalgebra::Vector3;
use railquake_core::package::format::Direction;
use railquake_rom::bridge::element::Section;
use railquake_rom::bridge::mesh::{FrameModel, Member, MemberKind, Node};
use railquake_rom::bridge::{assembly, geometry::Alignment, BridgeModel};
use railquake_rom::linalg::{dense_generalized, subspace_iteration, EigenOptions};
use railquake_rom::GRAVITY;

fn model(name: &str) -> BridgeModel {
    let path = format!("{}/models/bridges/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    BridgeModel::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// f_n = n²π/(2L²) √(EI/m) of a simply supported Euler–Bernoulli beam.
fn simply_supported(n: usize, l: f64, ei: f64, m: f64) -> f64 {
    (n * n) as f64 * PI / (2.0 * l * l) * (ei / m).sqrt()
}

fn frequencies(m: &BridgeModel, count: usize, dir: Direction) -> Vec<f64> {
    m.modes(count)
        .unwrap()
        .modes
        .iter()
        .filter(|x| x.dominant == dir)
        .map(|x| x.freq_hz())
        .collect()
}

/// Relative error; the tolerances below are the (0.1 %, 0.5 %). With
/// consistent-mass cubic elements the discretisation error of mode n falls as
/// (k_n h)⁴ (about 1e-4 for the third mode of these meshes) and the bearings
/// are exact constraints, so 0.1 % has room to spare, yet a wrong mass or
/// stiffness term (a factor, a missing term) would be far outside it.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b
}

#[test]
fn yang_yau_beam_vertical_frequencies_match_euler_bernoulli() {
    let m = model("yang-yau-beam");
    let f = frequencies(&m, 12, Direction::Vertical);
    for n in 1..=3 {
        let exact = simply_supported(n, 25.0, 2.87e9 * 2.90, 2303.0);
        assert!(
            rel(f[n - 1], exact) < 1e-3,
            "mode {n}: {} vs {exact}",
            f[n - 1]
        );
    }
}

#[test]
fn ss32_vertical_and_lateral_frequencies_match_euler_bernoulli() {
    let m = model("ss32");
    let vertical = frequencies(&m, 40, Direction::Vertical);
    let lateral = frequencies(&m, 40, Direction::Lateral);
    for n in 1..=3 {
        let fv = simply_supported(n, 32.0, 34.5e9 * 11.0, 30_000.0);
        let fl = simply_supported(n, 32.0, 34.5e9 * 95.0, 30_000.0);
        assert!(
            rel(vertical[n - 1], fv) < 1e-3,
            "vertical {n}: {} vs {fv}",
            vertical[n - 1]
        );
        assert!(
            rel(lateral[n - 1], fl) < 1e-3,
            "lateral {n}: {} vs {fl}",
            lateral[n - 1]
        );
    }
}

/// A 20 m column fixed at its base: f₁ = 1.8751² √(EI/(mL⁴)) / 2π.
#[test]
fn cantilever_pier_first_bending_frequency() {
    let (h, n_el) = (20.0, 8);
    let section = Section {
        youngs_modulus: 32.5e9,
        shear_modulus: 32.5e9 / 2.4,
        area: 10.0,
        i_y: 8.0,
        i_z: 8.0,
        torsion_constant: 16.0,
        mass_per_length: 25_000.0,
        torsional_mass_per_length: 2500.0 * 16.0,
    };
    let nodes = (0..=n_el)
        .map(|i| Node {
            position: Vector3::new(0.0, 0.0, h * i as f64 / n_el as f64),
            heading: 0.0,
            fixed: i == 0,
        })
        .collect();
    let members = (0..n_el)
        .map(|i| Member {
            nodes: [i, i + 1],
            section,
            kind: MemberKind::Column(0),
        })
        .collect();
    let frame = FrameModel {
        nodes,
        members,
        bearings: vec![],
        spans: vec![],
        alignment: Alignment { curvature: 0.0 },
        rail_height: 0.0,
    };
    let asm = assembly::assemble(&frame);
    let eig = dense_generalized(&asm.k.to_dense(), &asm.m.to_dense(), 2).unwrap();
    let exact = 1.8751f64.powi(2) * (32.5e9 * 8.0 / (25_000.0 * h.powi(4))).sqrt() / (2.0 * PI);
    for lambda in &eig.values {
        let f = lambda.sqrt() / (2.0 * PI);
        assert!(rel(f, exact) < 5e-3, "{f} vs {exact}");
    }
}

/// Two equal continuous spans on three rigid supports: the antisymmetric mode
/// is the simply supported span's, the symmetric one has λL = 3.9266 (a
/// clamped–pinned span).
#[test]
fn two_span_continuous_beam_matches_its_closed_form() {
    let text = std::fs::read_to_string(format!(
        "{}/models/bridges/ss32.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace(
        "spans = [32.0]",
        "spans = [32.0, 32.0]\ncontinuous_units = [2]",
    )
    .replace("name = \"ss32\"", "name = \"two-span\"");
    let m = BridgeModel::from_toml(&text).unwrap();
    let f = frequencies(&m, 20, Direction::Vertical);
    let scale = (34.5e9 * 11.0 / 30_000.0f64).sqrt() / (2.0 * PI * 32.0 * 32.0);
    assert!(
        rel(f[0], PI * PI * scale) < 1e-3,
        "{} vs {}",
        f[0],
        PI * PI * scale
    );
    assert!(
        rel(f[1], 3.9266f64.powi(2) * scale) < 1e-3,
        "{} vs {}",
        f[1],
        3.9266f64.powi(2) * scale
    );
}

/// Σ_n Γ_n,d² = r_dᵀ M r_d over all modes (completeness of the mass-orthonormal
/// basis), and the partial sums grow monotonically towards it.
#[test]
fn cumulative_effective_mass_tends_to_one() {
    let m = model("yang-yau-beam");
    let n = m.assembled.dofs.count;
    let modes = m.modes(n).unwrap();
    for d in 0..3 {
        let mut sum = 0.0;
        let mut last = 0.0;
        for (i, mode) in modes.modes.iter().enumerate() {
            sum += mode.effective_mass_ratio[d];
            assert!(sum >= last - 1e-12);
            last = sum;
            if i == 12 && d == 2 {
                assert!(sum > 0.9, "vertical after 13 modes: {sum}");
            }
        }
        assert!((sum - 1.0).abs() < 1e-8, "direction {d}: {sum}");
    }
}

/// The skyline subspace iteration and the dense solver agree on a 990-DOF
/// curved bridge (two independent algorithms). The dense QR solve is
/// backward stable: its eigenvalues carry an absolute error of order
/// ε·λ_max (λ_max ≈ 6e9 here, from the light rotational DOFs), i.e. up to
/// ~1e-7 relative on the lowest modes, far more than the subspace
/// iteration's 1e-12 convergence; the bound is 10 ε λ_max per eigenvalue.
#[test]
fn subspace_iteration_agrees_with_the_dense_solver() {
    let m = model("xia-miandian");
    let asm = &m.assembled;
    let n = asm.dofs.count;
    let dense = dense_generalized(&asm.k.to_dense(), &asm.m.to_dense(), n).unwrap();
    let sub = subspace_iteration(&asm.k, &asm.m, EigenOptions::lowest(30)).unwrap();
    let bound = 10.0 * f64::EPSILON * dense.values[n - 1];
    for (a, b) in dense.values.iter().zip(&sub.values) {
        assert!((a - b).abs() < bound, "{b} vs {a} (bound {bound:e})");
    }
}

#[test]
fn rayleigh_damping_reproduces_both_fitted_points() {
    let m = model("viaduct-10x32");
    let (alpha, beta) = m.spec.damping.rayleigh();
    for (f, z) in [(1.5, 0.02), (20.0, 0.02)] {
        let w = 2.0 * PI * f;
        assert!((alpha / (2.0 * w) + beta * w / 2.0 - z).abs() < 1e-12);
    }
}

/// Curved bridge: total mass from the chords, piers and caps by hand, and the
/// vertical reactions of the simply supported chords (half of each adjacent
/// chord's weight plus the pier's own) — statically determinate, so exact to
/// rounding whatever the bearing stiffness.
#[test]
fn curved_bridge_mass_and_static_reactions_equal_hand_values() {
    let m = model("xia-miandian");
    let spec = &m.spec;
    // Each chord joins support points moved outward by half the sagitta, so it
    // subtends the span's angle L/R at radius R + f/2.
    let (r, l) = (450.0f64, 20.0f64);
    let sagitta = r * (1.0 - (l / (2.0 * r)).cos());
    let chord = 2.0 * (r + 0.5 * sagitta) * (l / (2.0 * r)).sin();
    let mg = spec.girder.mass_per_length + spec.girder.added_mass_per_length;
    let p = spec.piers.as_ref().unwrap();
    let pier_mass: Vec<f64> = p
        .heights
        .iter()
        .map(|h| p.density * (p.area * h + p.cap.area * p.cap.height))
        .collect();
    let hand_total = 7.0 * chord * mg + pier_mass.iter().sum::<f64>();
    assert!(
        rel(m.frame.total_mass(), hand_total) < 1e-12,
        "{} vs {hand_total}",
        m.frame.total_mass()
    );

    let u = m.gravity_displacement().unwrap();
    let reactions = m.reactions(&u);
    let total_z: f64 = reactions.iter().map(|r| r.force.z).sum();
    assert!(rel(total_z, hand_total * GRAVITY) < 1e-9, "{total_z}");
    for (k, pm) in pier_mass.iter().enumerate() {
        let r = reactions
            .iter()
            .find(|r| r.support == format!("pier {} base", k + 1))
            .unwrap();
        let hand = (chord * mg + pm) * GRAVITY;
        assert!(
            rel(r.force.z, hand) < 1e-9,
            "pier {}: {} vs {hand}",
            k + 1,
            r.force.z
        );
    }
    let abutments: Vec<_> = reactions
        .iter()
        .filter(|r| r.support.starts_with("bearing"))
        .collect();
    assert_eq!(abutments.len(), 2);
    for r in abutments {
        assert!(
            rel(r.force.z, 0.5 * chord * mg * GRAVITY) < 1e-9,
            "{}: {}",
            r.support,
            r.force.z
        );
    }
}

//! The span-local (Craig–Bampton) basis against the full-order FE model.

use nalgebra::DVector;
use railquake_rom::bridge::substructure::{LocalBasis, LocalOptions};
use railquake_rom::bridge::BridgeModel;
use railquake_rom::linalg::dense_generalized;

fn bridge(name: &str) -> BridgeModel {
    let path = format!("{}/models/bridges/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    BridgeModel::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Rayleigh–Ritz: the CB basis spans a subspace of the FE space, so each of
/// its eigenvalues bounds the FE one of the same rank from above. The
/// truncation error of a mode grows as its frequency nears the cutoff of the
/// fixed-interface modes (60 Hz); below half the cutoff — the band the
/// wheel–rail indicators are judged on — the modes agree within 1 %.
/// Checked on the ss32 span and on the ten-span viaduct with its piers.
#[test]
fn reduced_frequencies_bound_and_match_the_full_model() {
    for (name, count) in [("ss32", 8), ("viaduct-10x32", 40)] {
        let b = bridge(name);
        let basis = LocalBasis::new(&b, LocalOptions::default()).unwrap();
        let (m, k) = basis.dense_matrices();
        let reduced = dense_generalized(&k, &m, count).unwrap();
        let full = b.modes(count).unwrap();
        let mut worst = 0.0f64;
        for (n, (lr, mode)) in reduced.values.iter().zip(&full.modes).enumerate() {
            let (fr, ff) = (lr.sqrt(), mode.omega);
            if ff > 0.5 * 2.0 * std::f64::consts::PI * LocalOptions::default().cutoff_hz {
                break;
            }
            worst = worst.max((fr - ff) / ff);
            assert!(
                fr >= ff * (1.0 - 1e-9),
                "{name} mode {n}: reduced {fr} below full {ff}"
            );
            assert!(
                (fr - ff) / ff < 0.01,
                "{name} mode {n}: reduced {} Hz, full {} Hz",
                fr / std::f64::consts::TAU,
                ff / std::f64::consts::TAU
            );
        }
        eprintln!("{name}: worst relative frequency error below 30 Hz {worst:.2e}");
    }
}

/// The reduced matrices are the congruence Tᵀ K T, Tᵀ M T of the FE
/// matrices: checked against the expansion of random reduced vectors.
#[test]
fn reduced_matrices_are_the_projection_of_the_full_ones() {
    let b = bridge("viaduct-10x32");
    let basis = LocalBasis::new(&b, LocalOptions::default()).unwrap();
    let (m, k) = basis.dense_matrices();
    let n = basis.coordinate_count();
    let x: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3).sin()).collect();
    let y: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).cos()).collect();
    let (dx, dy) = (basis.expand(&x), basis.expand(&y));
    let mut kdx = vec![0.0; dx.len()];
    let mut mdx = vec![0.0; dx.len()];
    b.assembled.k.mul_vec(dx.as_slice(), &mut kdx);
    b.assembled.m.mul_vec(dx.as_slice(), &mut mdx);
    let full_k = dy.dot(&DVector::from_vec(kdx));
    let full_m = dy.dot(&DVector::from_vec(mdx));
    let (xv, yv) = (DVector::from_vec(x), DVector::from_vec(y));
    let red_k = yv.dot(&(&k * &xv));
    let red_m = yv.dot(&(&m * &xv));
    assert!(
        (red_k - full_k).abs() <= 1e-9 * full_k.abs().max(1.0),
        "{red_k} {full_k}"
    );
    assert!(
        (red_m - full_m).abs() <= 1e-9 * full_m.abs().max(1.0),
        "{red_m} {full_m}"
    );
}

/// The Schur-complement solve of the Newmark matrix agrees with a dense
/// solve of S = a0 M̂ + a1 (αM̂ + βK̂) + K̂.
#[test]
fn newmark_solve_matches_a_dense_solve() {
    let b = bridge("viaduct-10x32");
    let basis = LocalBasis::new(&b, LocalOptions::default()).unwrap();
    let dt = 1e-3;
    let f = basis.newmark_factor(dt).unwrap();
    let (m, k) = basis.dense_matrices();
    let (alpha, beta) = basis.rayleigh;
    let (a0, a1) = (4.0 / (dt * dt), 2.0 / dt);
    let s = &m * (a0 + a1 * alpha) + &k * (1.0 + a1 * beta);
    let n = basis.coordinate_count();
    let g: Vec<f64> = (0..n).map(|i| 1e3 * (i as f64 * 0.9).sin()).collect();
    let mut x = g.clone();
    f.solve(&basis, &mut x);
    let dense = s.clone().lu().solve(&DVector::from_vec(g)).unwrap();
    let err = (DVector::from_vec(x) - &dense).amax() / dense.amax();
    assert!(err < 1e-10, "{err}");
}

/// Every girder element's shapes come from its own span: the coordinates it
/// touches number the same on every interior element of a span, far fewer
/// than the whole basis.
#[test]
fn a_girder_element_touches_only_its_span() {
    let b = bridge("viaduct-10x32");
    let basis = LocalBasis::new(&b, LocalOptions::default()).unwrap();
    let t = b.local_tables(&basis);
    let width = t.tables.modes;
    eprintln!(
        "coordinates {}, modes {}, interface {}, width {width}",
        basis.coordinate_count(),
        basis.mode_count(),
        basis.interface.len()
    );
    assert!(width * 5 < basis.coordinate_count(), "{width}");
    assert_eq!(t.columns.len(), t.tables.segments.len());
}

fn crh380a() -> Vec<railquake_rom::vehicle::VehicleModel> {
    let path = format!(
        "{}/models/trains/crh380a-8.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    railquake_rom::vehicle::Train::load(std::path::Path::new(&path))
        .unwrap()
        .vehicles
}

/// A local package round-trips through the core's validating reader with
/// the counts of the basis it was built from.
#[test]
fn local_package_is_read_back_by_the_core() {
    let text = std::fs::read_to_string(format!(
        "{}/models/bridges/viaduct-10x32.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let bytes =
        railquake_rom::package::build_local(&text, &crh380a(), LocalOptions::default(), 1e-3, None)
            .unwrap();
    let pkg = railquake_core::package::ModelPackage::parse(&bytes).unwrap();
    let local = pkg.local().unwrap();
    let basis = LocalBasis::new(&bridge("viaduct-10x32"), LocalOptions::default()).unwrap();
    assert_eq!(local.counts().coordinates(), basis.coordinate_count());
    assert_eq!(pkg.coordinate_count(), basis.coordinate_count());
    assert_eq!(pkg.mode_count(), 0);
}

/// The 40-span viaduct in the models directory is the generator's output,
/// and the generator's ten-span viaduct has the reference viaduct's modes.
#[test]
fn generated_viaducts_match_the_reference_files() {
    let dir = format!("{}/models/bridges", env!("CARGO_MANIFEST_DIR"));
    let stored = std::fs::read_to_string(format!("{dir}/viaduct-40x32.toml")).unwrap();
    assert_eq!(stored, railquake_rom::bridge::generate::viaduct(40));
    let ten = BridgeModel::from_toml(&railquake_rom::bridge::generate::viaduct(10)).unwrap();
    let a = ten.modes(12).unwrap();
    let b = bridge("viaduct-10x32").modes(12).unwrap();
    for (x, y) in a.modes.iter().zip(&b.modes) {
        assert!(
            (x.omega - y.omega).abs() <= 1e-9 * y.omega,
            "{} {}",
            x.omega,
            y.omega
        );
    }
}

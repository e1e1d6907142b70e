//! The engine's wheelset kinematics take φ'' as the second derivative of the
//! Hermite cubic through (φ, φ') at the two stations. Inside a table segment
//! (one finite element) the FE shape is that cubic, so on straight track this
//! must equal the stored φ'' interpolated linearly — to rounding.

mod common;

use railquake_core::engine::wheelset::{products, TablePosition};
use railquake_core::package::ModelPackage;

#[test]
fn hermite_curvature_equals_the_stored_curvature_on_straight_track() {
    let bytes = common::package(
        &common::bridge_text("viaduct-10x32"),
        &common::train("moving-force"),
        60,
    );
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let n = pkg.mode_count();
    let mut results = Vec::new();
    for m in 0..n {
        let mut unit = vec![0.0; n];
        unit[m] = 1.0;
        let (mut peak, mut worst): (f64, f64) = (0.0, 0.0);
        for k in 0..3000 {
            let s = 320.0 * (k as f64 + 0.41) / 3000.0;
            let at = TablePosition::at(&pkg, s).unwrap();
            let hermite = products(&pkg, &at, &unit);
            let stored = pkg.shape_at(s, m).unwrap();
            for (c, table) in [stored.y, stored.z, stored.theta].iter().enumerate() {
                peak = peak.max(table[2].abs());
                worst = worst.max((hermite[c][2] - table[2]).abs());
            }
        }
        results.push((m, worst, peak));
    }
    // Both are the FE element's linear curvature; they differ by the rounding
    // of (φ differences)/h². Relative to the largest curvature of any mode
    // (a longitudinal mode's own curvature is ~1e-19, pure rounding).
    let scale = results.iter().map(|r| r.2).fold(0.0, f64::max);
    for (m, worst, peak) in results {
        assert!(
            worst <= 1e-9 * scale,
            "mode {m}: {worst:e} (its peak {peak:e}, scale {scale:e})"
        );
    }
}

/// On a curve ξ(s) and e(s) bend the shape away from one cubic per station
/// interval; the engine's φ'' is then compared with the FE shapes evaluated
/// directly (reduced-models), relative to each mode's largest curvature.
#[test]
fn hermite_curvature_on_the_curved_bridge_stays_close_to_the_fe_shapes() {
    let text = common::bridge_text("xia-miandian");
    let model = railquake_rom::bridge::BridgeModel::from_toml(&text).unwrap();
    let modes = model.modes(30).unwrap();
    let bytes = common::package(&text, &common::train("moving-force"), 30);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let mut worst_rel: f64 = 0.0;
    for (m, mode) in modes.modes.iter().enumerate() {
        let mut unit = vec![0.0; 30];
        unit[m] = 1.0;
        let (mut peak, mut worst): (f64, f64) = (0.0, 0.0);
        for k in 0..2000 {
            let s = model.spec.length() * (k as f64 + 0.37) / 2000.0;
            let direct = model.shape_at(mode, model.span_at(s).unwrap(), s);
            let engine = products(&pkg, &TablePosition::at(&pkg, s).unwrap(), &unit);
            for c in 0..3 {
                peak = peak.max(direct[3 * c + 2].abs());
                worst = worst.max((engine[c][2] - direct[3 * c + 2]).abs());
            }
        }
        worst_rel = worst_rel.max(worst / peak);
    }
    eprintln!("xia-miandian: engine φ'' within {worst_rel:.1e} of each mode's peak curvature");
    // (h/R)² ≈ 2e-5 is the order of the chord/arc mismatch over a 2 m element.
    assert!(worst_rel < 1e-4, "{worst_rel:e}");
}

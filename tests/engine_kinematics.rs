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

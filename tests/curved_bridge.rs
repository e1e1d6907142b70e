//! The curved xia-miandian bridge under the Xia et al. test train:
//! the pier tops move outwards more the faster the train runs (centrifugal
//! force against the 55 mm cant, as Xia et al. measured), in proportion to the
//! unbalanced acceleration a_u = V²/R − gΔh/(2B₀) while the crossing is
//! quasi-static.

mod common;

use railquake_core::engine::EngineConfig;
use railquake_core::package::ModelPackage;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::full::FullModel;

/// Peak outward displacement of the tallest pier's top (pier 3, 41 m) during
/// the crossing at `kmh`, on still ground, full model.
fn pier_top_outward(
    bridge: &BridgeModel,
    pkg: ModelPackage<'_>,
    consist: &[&str],
    kmh: f64,
    train_len: f64,
) -> f64 {
    let v = kmh / 3.6;
    let cfg = EngineConfig::with_limits(pkg.limits());
    let start = common::cruising(0.0, v);
    let mut full = FullModel::new(bridge, pkg, consist, cfg, start).unwrap();
    let top = bridge.frame.pier_tops()[2];
    let t_end = (pkg.track_length() + train_len) / v;
    let mut peak: f64 = 0.0;
    for k in 0..=(t_end / 0.01).round() as usize {
        full.push_ground(k as f64 * 0.01, [0.0; 3]).unwrap();
        // Outward is −y on this left-hand curve.
        peak = peak.max(-full.node_lateral(top));
    }
    peak
}

#[test]
fn pier_tops_move_outwards_in_proportion_to_the_unbalanced_acceleration() {
    let text = common::bridge_text("xia-miandian");
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = common::train("xia-test-train");
    let bytes = common::package(&text, &train, 20);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let consist = common::consist(&train);
    let a_u = |kmh: f64| {
        let v: f64 = kmh / 3.6;
        v * v / 450.0 - 9.80665 * 0.055 / 1.5
    };
    // Below the balance speed (46 km/h) a_u < 0 (the cant pulls inwards);
    // above it a_u > 0 and grows with V².
    let speeds = [30.0, 60.0, 90.0, 120.0];
    let d: Vec<f64> = speeds
        .iter()
        .map(|s| pier_top_outward(&bridge, pkg, &consist, *s, train.length()))
        .collect();
    eprintln!(
        "pier 3 top, peak outward displacement at {speeds:?} km/h: {d:?} m; a_u {:?}",
        speeds.map(a_u)
    );
    assert!(d.windows(2).all(|w| w[1] > w[0]), "{d:?}");
    // Quasi-static: the crossing's load varies over seconds against the
    // pier's ~1 Hz lateral mode, so the peak scales with a_u; 15 % leaves
    // room for the dynamic part and the moving load's position at the peak.
    for k in 2..4 {
        let (ratio, expected) = (d[k] / d[1], a_u(speeds[k]) / a_u(speeds[1]));
        assert!(
            (ratio / expected - 1.0).abs() < 0.15,
            "{} km/h: ratio {ratio} vs {expected}",
            speeds[k]
        );
    }
}

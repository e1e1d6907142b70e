//! The bridge's mode shapes at the rail's level, for the core on nonlinear
//! contact: the rail on its pads follows the deck's line through its own
//! bending (`crate::full::rail_bending`: Hetényi's influence η over ±2π/β),
//! so a free wheel rides on, and loads the deck through,
//!
//!   φ_r(s) = ∫ η(x − s) φ_d(x) dx
//!
//! for each mode's deck shape φ_d (zero off the bridge), the lateral rows
//! with the lateral rail's η and the vertical and roll rows with the
//! vertical one: the same trapezoidal taps on the same 0.05 m grid the
//! full-order model applies to its FE shape functions, here to the
//! package's own shapes at each of its stations (value, slope and
//! curvature rows each blended, as the full model blends its rows). The
//! result has the Shapes section's layout, so that the core reads it with
//! the same code (`ModelPackage::at_rail_level`).

use railquake_core::package::format::{SHAPES_HEADER_LEN, SHAPE_VALUES};
use railquake_core::package::ModelPackage;

use crate::full::rail_bending::{BendingTaps, RailBending, SPACING};

/// The rail-level shapes block of `pkg` (a global basis) for the rail's
/// characteristic lengths `bending`: station count u32 | columns u32 | per
/// station its nine rows of one f64 per mode.
pub fn rail_level_shapes(pkg: &ModelPackage<'_>, bending: RailBending) -> Vec<u8> {
    let h = SPACING;
    let BendingTaps {
        half,
        lateral,
        vertical,
    } = bending.taps();
    let (stations, columns) = (pkg.station_count(), pkg.shape_columns());
    let mut rows = vec![0.0f64; stations * SHAPE_VALUES * columns];
    for k in 0..pkg.segment_count() {
        let Some(seg) = pkg.segment(k) else { continue };
        for i in 0..seg.count {
            let station = seg.first_station + i;
            // A station's s, inside its own segment: the taps at x = 0 read
            // this segment's shape even at a joint.
            let s = seg.s_start + i as f64 * seg.spacing;
            let inward = if i == 0 { 1e-9 } else { -1e-9 };
            let block = &mut rows[station * SHAPE_VALUES * columns..][..SHAPE_VALUES * columns];
            for (m, (wl, wv)) in lateral.iter().zip(&vertical).enumerate() {
                let x = (m as f64 - half as f64) * h;
                let at = if m == half { s + inward } else { s + x };
                for mode in 0..columns {
                    let Some(shape) = pkg.shape_at(at, mode) else {
                        continue;
                    };
                    let values = [shape.y, shape.z, shape.theta];
                    for (r, v) in values.iter().flatten().enumerate() {
                        let w = if r < 3 { wl } else { wv };
                        block[r * columns + mode] += w * v;
                    }
                }
            }
        }
    }
    let mut out = Vec::with_capacity(SHAPES_HEADER_LEN + 8 * rows.len());
    out.extend_from_slice(&(stations as u32).to_le_bytes());
    out.extend_from_slice(&(columns as u32).to_le_bytes());
    for v in rows {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

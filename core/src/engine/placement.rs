//! Where the train is in a step: each wheelset's track position and place
//! in the shape tables, which cars touch the bridge, and the acceleration
//! every car body feels (ground plus the curve's unbalanced acceleration).

use super::model::EngineModel;
use super::state::{EngineState, WheelsetStep};
use crate::bounded::nth;
use crate::package::ModelPackage;

use crate::G;
/// Half the distance between rail centres B₀ \[m\] (2B₀ = 1.5 m).
const HALF_RAIL_CENTRES: f64 = 0.75;

/// Unbalanced lateral acceleration a_u = V²κ − g Δh / (2B₀) \[m/s²\] at track
/// position s for speed V \[m/s\], with curvature κ and cant Δh interpolated
/// linearly between the package's stations (zero off the bridge). It enters
/// like a ground acceleration along +y (the inside of a left-hand curve):
/// a_u > 0 means the rails must push the vehicles inwards, and the vehicles
/// push the bridge outwards.
pub fn unbalanced_acceleration(pkg: &ModelPackage<'_>, s: f64, speed: f64) -> f64 {
    match pkg.locate(s) {
        Some((k, _, t)) => {
            let g0 = pkg.station_geometry(k).unwrap_or([0.0; 3]);
            // Past the last station the geometry holds its last value.
            let g1 = pkg.station_geometry(k + 1).unwrap_or(g0);
            let kappa = g0[0] + (g1[0] - g0[0]) * t;
            let cant = g0[1] + (g1[1] - g0[1]) * t;
            speed * speed * kappa - G * cant / (2.0 * HALF_RAIL_CENTRES)
        }
        None => 0.0,
    }
}

/// Places the train with its head at `s_head` and speed `speed` for a step
/// with ground acceleration `a`, and prepares every car's step constants.
/// Returns the number of wheelsets on the bridge.
pub(super) fn place(
    model: &EngineModel<'_>,
    state: &mut EngineState,
    s_head: f64,
    speed: f64,
    a: [f64; 3],
) -> usize {
    let mut on_count = 0usize;
    for c in 0..model.n_cars() {
        let Some((layout, ty)) = model.car(c) else {
            continue;
        };
        let mut on_bridge = false;
        for j in 0..ty.nt {
            let s = s_head - layout.front - nth(&ty.offsets, j);
            let at = super::wheelset::TablePosition::at(&model.pkg, s);
            if at.is_some() {
                on_bridge = true;
                on_count += 1;
            }
            if let Some(slot) = state.ws.get_mut(layout.first_ws + j) {
                // Off the bridge before and after, on smooth track: nothing to write.
                if at.is_some() || slot.at.is_some() || model.track_input {
                    *slot = WheelsetStep {
                        s,
                        at,
                        constants: None,
                    };
                }
            }
        }
        // Unbalanced lateral acceleration at the car's centre.
        let centre = s_head - layout.front - 0.5 * layout.length;
        let a_u = if model.curved {
            unbalanced_acceleration(&model.pkg, centre, speed)
        } else {
            0.0
        };
        if let Some(car) = state.cars.get_mut(c) {
            car.on_bridge = on_bridge;
            car.acc = [a[0], a[1] + a_u, a[2]];
            ty.prepare(car, &model.nm);
        }
    }
    on_count
}

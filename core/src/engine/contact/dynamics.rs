//! One free wheelset's equations at one instant (docs/engine.md, "nonlinear
//! contact"): the generalised forces on its DOFs and their damping, for the
//! sub-steps' integrator.
//!
//! DOFs, relative to the moving ground and to static equilibrium, at rail
//! level in the track's axes: Y, Z, Θ (the package's track DOFs), the yaw
//! ψ, and on a track with pads the rail under each wheel (y, z, left then
//! right). With R_c the contact's force ([`crate::contact::law`]), s the
//! car's suspension force K_vwᵀ x + C_vwᵀ ẋ and ã the ground acceleration
//! (with the curve's unbalanced a_u on the vehicle, not on the rails):
//!   M_ww (q̈ + r_w ã) = R_c − s − K_ww q − C_ww q̇ − W,
//!   I_z ψ̈ = M_z − k_ψ ψ − c_ψ ψ̇,
//!   m_r (ρ̈ + ã − a_u ŷ) = P₀ ẑ − k (ρ − u) − c (ρ̇ − u̇) − F_c,
//! u the deck's rail line under the wheel (its irregularity included) and
//! F_c the rail's force on the wheel. Without pads the rail is the deck's.
//! The deck carries the pads' forces, or the contact force itself.

use super::model::ContactType;
use crate::contact::{WheelForce, WheelMotion};

/// DOFs of a wheelset in its sub-steps.
pub(in crate::engine) const DOFS: usize = 8;
/// Index of the yaw.
pub(in crate::engine) const YAW: usize = 3;
/// Index of the left rail's lateral DOF (then its vertical, then the right's).
pub(in crate::engine) const RAIL: usize = 4;

/// A wheelset's state: displacements or velocities of its DOFs.
pub(in crate::engine) type Dofs = [f64; DOFS];

/// What a wheelset feels from outside at one instant.
#[derive(Clone, Copy, Debug, Default)]
pub(in crate::engine) struct Surroundings {
    /// The deck's rail line under it, (Y, Z, Θ) and their rates.
    pub(in crate::engine) rails: [[f64; 3]; 2],
    /// The car's suspension force on it, K_vwᵀ x + C_vwᵀ ẋ.
    pub(in crate::engine) suspension: [f64; 3],
    /// The vehicle's ground acceleration ã (a_u included) \[m/s²\].
    pub(in crate::engine) ground: [f64; 3],
    /// The curve's unbalanced lateral acceleration a_u \[m/s²\].
    pub(in crate::engine) unbalanced: f64,
    /// Forward speed \[m/s\].
    pub(in crate::engine) speed: f64,
}

/// The equations evaluated at one state.
#[derive(Clone, Copy, Debug)]
pub(in crate::engine) struct Evaluation {
    /// Generalised forces (M times the accelerations).
    pub(in crate::engine) force: Dofs,
    /// D = −∂force/∂velocity of the dampers and the creep (its saturation
    /// held), symmetric positive semi-definite.
    pub(in crate::engine) damping: [Dofs; DOFS],
    /// Each wheel's forces from its rail, left then right.
    pub(in crate::engine) wheels: [WheelForce; 2],
    /// What the deck carries under the wheelset (Y, Z, Θ).
    pub(in crate::engine) deck: [f64; 3],
}

fn add(v: &mut Dofs, i: usize, x: f64) {
    if let Some(slot) = v.get_mut(i) {
        *slot += x;
    }
}

fn add_sym(d: &mut [Dofs; DOFS], i: usize, k: usize, x: f64) {
    if let Some(slot) = d.get_mut(i).and_then(|r| r.get_mut(k)) {
        *slot += x;
    }
}

fn get(v: &Dofs, i: usize) -> f64 {
    v.get(i).copied().unwrap_or(0.0)
}

impl ContactType<'_> {
    /// DOFs in use: with pads 8, else 4.
    pub(in crate::engine) fn dofs(&self) -> usize {
        if self.rail.is_some() {
            DOFS
        } else {
            RAIL
        }
    }

    /// The mass matrix of wheelset `j`'s DOFs.
    pub(in crate::engine) fn mass_matrix(&self, j: usize) -> [Dofs; DOFS] {
        let mut m = [[0.0; DOFS]; DOFS];
        let block = self.mass.get(j).copied().unwrap_or_default();
        for (r, row) in block.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                add_sym(&mut m, r, c, *v);
            }
        }
        add_sym(&mut m, YAW, YAW, self.yaw.0);
        if let Some(t) = self.rail {
            for k in 0..2 {
                add_sym(&mut m, RAIL + 2 * k, RAIL + 2 * k, t.rail_mass.0);
                add_sym(&mut m, RAIL + 2 * k + 1, RAIL + 2 * k + 1, t.rail_mass.1);
            }
        }
        m
    }

    /// Wheelset `j`'s equations at displacements `x`, velocities `v`.
    pub(in crate::engine) fn evaluate(
        &self,
        j: usize,
        (x, v): (&Dofs, &Dofs),
        at: &Surroundings,
    ) -> Evaluation {
        let mut e = Evaluation {
            force: [0.0; DOFS],
            damping: [[0.0; DOFS]; DOFS],
            wheels: [WheelForce::default(); 2],
            deck: [0.0; 3],
        };
        let b = self.law.b;
        let [u, ud] = at.rails;
        for (k, side) in [1.0, -1.0].into_iter().enumerate() {
            let i = 2 * j + k;
            let deck_rail = [
                [u[0], ud[0]],
                [u[1] + side * b * u[2], ud[1] + side * b * ud[2]],
            ];
            let (ry, rz) = (RAIL + 2 * k, RAIL + 2 * k + 1);
            let rail = match self.rail {
                Some(_) => [[get(x, ry), get(v, ry)], [get(x, rz), get(v, rz)]],
                None => deck_rail,
            };
            let motion = WheelMotion {
                side,
                y: [get(x, 0) - rail[0][0], get(v, 0) - rail[0][1]],
                w: [
                    get(x, 1) + side * b * get(x, 2) - rail[1][0],
                    get(v, 1) + side * b * get(v, 2) - rail[1][1],
                ],
                yaw: [get(x, YAW), get(v, YAW)],
                speed: at.speed,
                static_interference: self.static_interference.get(i).copied().unwrap_or(0.0),
            };
            let f = self.law.wheel_force(&self.table, &motion);
            add(&mut e.force, 0, f.lateral);
            add(&mut e.force, 1, f.vertical);
            add(&mut e.force, 2, side * b * f.vertical);
            add(&mut e.force, YAW, -side * b * f.longitudinal);
            // The creep along each candidate's tangent, on the relative
            // velocity of wheel and rail: g = ∂(t · v_rel)/∂v.
            for d in f.damping.iter().filter(|d| d.tangent > 0.0 || d.yaw > 0.0) {
                let (sin, cos) = d.sin_cos;
                let mut g = [(0usize, 0.0f64); 5];
                g[0] = (0, cos);
                g[1] = (1, side * sin);
                g[2] = (2, b * sin);
                let used = if self.rail.is_some() {
                    g[3] = (ry, -cos);
                    g[4] = (rz, -side * sin);
                    5
                } else {
                    3
                };
                for &(r, gr) in g.iter().take(used) {
                    for &(c, gc) in g.iter().take(used) {
                        add_sym(&mut e.damping, r, c, d.tangent * gr * gc);
                    }
                }
                add_sym(&mut e.damping, YAW, YAW, d.yaw);
            }
            let carried = match self.rail {
                None => [f.lateral, f.vertical],
                Some(t) => {
                    let p0 = self.wheel_loads.get(i).copied().unwrap_or(0.0);
                    let pad_y = -t.lateral.0 * (rail[0][0] - deck_rail[0][0])
                        - t.lateral.1 * (rail[0][1] - deck_rail[0][1]);
                    let pad_z = p0
                        - t.vertical.0 * (rail[1][0] - deck_rail[1][0])
                        - t.vertical.1 * (rail[1][1] - deck_rail[1][1]);
                    let ground_y = at.ground[1] - at.unbalanced;
                    add(
                        &mut e.force,
                        ry,
                        pad_y - f.lateral - t.rail_mass.0 * ground_y,
                    );
                    add(
                        &mut e.force,
                        rz,
                        pad_z - f.vertical - t.rail_mass.1 * at.ground[2],
                    );
                    add_sym(&mut e.damping, ry, ry, t.lateral.1);
                    add_sym(&mut e.damping, rz, rz, t.vertical.1);
                    [pad_y, pad_z]
                }
            };
            e.deck[0] += carried[0];
            e.deck[1] += carried[1];
            e.deck[2] += side * b * carried[1];
            if let Some(w) = e.wheels.get_mut(k) {
                *w = f;
            }
        }
        // The wheelset's own springs, dampers, suspension, statics and
        // ground inertia on (Y, Z, Θ).
        let (m, c, kk) = (
            self.mass.get(j).copied().unwrap_or_default(),
            self.damping.get(j).copied().unwrap_or_default(),
            self.stiffness.get(j).copied().unwrap_or_default(),
        );
        let w = self.statics.get(j).copied().unwrap_or([0.0; 3]);
        let g = [at.ground[1], at.ground[2], 0.0];
        for r in 0..3 {
            let (mr, cr, kr) = (m.get(r), c.get(r), kk.get(r));
            let mut f =
                -at.suspension.get(r).copied().unwrap_or(0.0) - w.get(r).copied().unwrap_or(0.0);
            for col in 0..3 {
                let (mv, cv, kv) = (
                    mr.and_then(|row| row.get(col)).copied().unwrap_or(0.0),
                    cr.and_then(|row| row.get(col)).copied().unwrap_or(0.0),
                    kr.and_then(|row| row.get(col)).copied().unwrap_or(0.0),
                );
                f -= kv * get(x, col) + cv * get(v, col) + mv * g.get(col).copied().unwrap_or(0.0);
                add_sym(&mut e.damping, r, col, cv);
            }
            add(&mut e.force, r, f);
        }
        let (_, k_yaw, c_yaw) = self.yaw;
        add(
            &mut e.force,
            YAW,
            -k_yaw * get(x, YAW) - c_yaw * get(v, YAW),
        );
        add_sym(&mut e.damping, YAW, YAW, c_yaw);
        e
    }
}

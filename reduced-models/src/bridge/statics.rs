//! The bridge under its own weight: K u = −g M r_z (the consistent load of a
//! uniform gravity field is the mass matrix times the rigid vertical
//! translation), and the reactions at the supports.

use nalgebra::{DVector, SVector, Vector3};

use super::assembly::member_matrices;
use super::mesh::MemberKind;
use super::BridgeModel;
use crate::linalg::NotPositiveDefinite;
use crate::GRAVITY;

/// A support reaction: force exerted by the ground on the structure \[N\].
#[derive(Clone, Debug, PartialEq)]
pub struct Reaction {
    /// "pier k base" or "abutment at s = … m".
    pub support: String,
    /// Force in global axes \[N\] (z positive up).
    pub force: Vector3<f64>,
}

impl BridgeModel {
    /// Static displacement of the free DOFs under self-weight.
    pub fn gravity_displacement(&self) -> Result<DVector<f64>, NotPositiveDefinite> {
        let mut f: Vec<f64> = self.inertia_load(2).iter().map(|v| -GRAVITY * v).collect();
        let mut k = self.assembled.k.clone();
        k.factor_spd()?;
        k.solve_in_place(&mut f);
        Ok(DVector::from_vec(f))
    }

    /// End forces of member `i` on its nodes, K_e q_e − f_e with f_e its own
    /// consistent gravity load: the force each node exerts on the member.
    fn member_end_forces(&self, i: usize, u: &DVector<f64>) -> SVector<f64, 12> {
        let (ke, me) = member_matrices(&self.frame, i);
        let q: Vec<f64> = self.frame.members[i]
            .nodes
            .iter()
            .flat_map(|n| self.assembled.dofs.node_values(*n, u.as_slice()))
            .collect();
        let mut rz = SVector::<f64, 12>::zeros();
        rz[2] = 1.0;
        rz[8] = 1.0;
        ke * SVector::<f64, 12>::from_column_slice(&q) + me * rz * GRAVITY
    }

    /// Sum of the end forces at `node` of the members meeting there: the force
    /// its support must supply.
    fn support_force(&self, node: usize, u: &DVector<f64>) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        for (i, mem) in self.frame.members.iter().enumerate() {
            if let Some(k) = mem.nodes.iter().position(|n| *n == node) {
                f += self
                    .member_end_forces(i, u)
                    .fixed_rows::<3>(6 * k)
                    .into_owned();
            }
        }
        f
    }

    /// Reactions at pier bases and at ground-supported bearings, for
    /// displacements `u`: at each supported node, the sum of the attached
    /// members' end forces.
    pub fn reactions(&self, u: &DVector<f64>) -> Vec<Reaction> {
        let frame = &self.frame;
        let bases = frame
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.fixed)
            .map(|(i, _)| {
                let pier = frame.members.iter().find_map(|m| match m.kind {
                    MemberKind::Column(p) if m.nodes.contains(&i) => Some(p + 1),
                    _ => None,
                });
                Reaction {
                    support: format!("pier {} base", pier.unwrap_or(0)),
                    force: self.support_force(i, u),
                }
            });
        let ground = frame
            .bearings
            .iter()
            .filter(|b| b.support_node.is_none())
            .map(|b| Reaction {
                support: format!("bearing on ground at ({:.2}, {:.2}) m", b.seat.x, b.seat.y),
                force: self.support_force(b.girder_node, u),
            });
        bases.chain(ground).collect()
    }
}

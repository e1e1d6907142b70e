//! Assembly of the frame model into global K and M (skyline storage over the
//! equation DOFs).
//!
//! Rigid bearing components are imposed exactly by transformation
//! (master–slave elimination): a girder node resting on a bearing is a slave.
//! With A_G, A_S the 6×6 maps from the girder and support nodes' DOFs to the
//! relative motion ρ at the seat in bearing axes (translation through the
//! rigid offset d: R[I | −[d]×]; rotation: R), ρ = A_S q_S − A_G q_G, so
//!   q_G = A_G⁻¹ (A_S q_S − E ρ_free),
//! where ρ_free holds the released components (pitch, yaw, and x for a movable
//! bearing), which become equation DOFs of their own. Every physical DOF is
//! then a linear combination of equation DOFs (the rows of T), and
//! K = Tᵀ K_phys T, M = Tᵀ M_phys T element by element.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::element::{local_axes, local_mass, local_stiffness, to_global, Mat12};
use super::mesh::{Bearing, FrameModel};
use crate::kinematics::point_map;
use crate::linalg::Skyline;

/// What an equation DOF is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Equation {
    /// Component `comp` (u_x, u_y, u_z, θ_x, θ_y, θ_z, global axes) of a node.
    Node {
        /// Node.
        node: usize,
        /// Component 0–5.
        comp: usize,
    },
    /// A released relative-motion component of a bearing (bearing axes).
    Release {
        /// Bearing index.
        bearing: usize,
        /// Component 0–5 (x, y, z, roll, pitch, yaw).
        comp: usize,
    },
}

/// A physical DOF as a combination Σ c_k x_{e_k} of equation DOFs.
pub type Combination = Vec<(usize, f64)>;

/// Physical DOFs in terms of equation DOFs.
#[derive(Clone, Debug, PartialEq)]
pub struct DofMap {
    /// Per node, per component.
    pub of_node: Vec<[Combination; 6]>,
    /// What each equation DOF is.
    pub equations: Vec<Equation>,
    /// Number of equation DOFs.
    pub count: usize,
}

/// A = [[R, −R[d]×], [0, R]]: node DOFs → seat motion in bearing axes.
fn seat_map(axes: &Matrix3<f64>, offset: Vector3<f64>) -> SMatrix<f64, 6, 6> {
    let mut a = SMatrix::<f64, 6, 6>::zeros();
    a.fixed_view_mut::<3, 6>(0, 0)
        .copy_from(&(axes * point_map(offset)));
    a.fixed_view_mut::<3, 3>(3, 3).copy_from(axes);
    a
}

/// Rows x along the chord, y = Z × x, z up.
pub fn bearing_axes(b: &Bearing) -> Matrix3<f64> {
    let x = b.axis;
    let y = Vector3::z().cross(&x).normalize();
    let z = x.cross(&y);
    Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()])
}

impl DofMap {
    /// Numbers the equations node by node (a slave girder node's released
    /// bearing components take its place in the order) and builds T.
    pub fn new(model: &FrameModel) -> Self {
        let bearing_of: Vec<Option<usize>> = {
            let mut v = vec![None; model.nodes.len()];
            for (i, b) in model.bearings.iter().enumerate() {
                v[b.girder_node] = Some(i);
            }
            v
        };
        let mut equations = Vec::new();
        let mut own: Vec<[Option<usize>; 6]> = vec![[None; 6]; model.nodes.len()];
        let mut release: Vec<[Option<usize>; 6]> = vec![[None; 6]; model.bearings.len()];
        for (n, node) in model.nodes.iter().enumerate() {
            match bearing_of[n] {
                Some(b) => {
                    for comp in model.bearings[b].released() {
                        release[b][comp] = Some(equations.len());
                        equations.push(Equation::Release { bearing: b, comp });
                    }
                }
                None if !node.fixed => {
                    for (comp, slot) in own[n].iter_mut().enumerate() {
                        *slot = Some(equations.len());
                        equations.push(Equation::Node { node: n, comp });
                    }
                }
                None => {}
            }
        }
        let mut of_node: Vec<[Combination; 6]> = vec![Default::default(); model.nodes.len()];
        for (n, slots) in own.iter().enumerate() {
            for (comp, eq) in slots.iter().enumerate() {
                if let Some(e) = eq {
                    of_node[n][comp] = vec![(*e, 1.0)];
                }
            }
        }
        for (bi, b) in model.bearings.iter().enumerate() {
            let axes = bearing_axes(b);
            let g = b.girder_node;
            let a_g = seat_map(&axes, b.seat - model.nodes[g].position);
            let a_g_inv = a_g.try_inverse().unwrap_or_else(SMatrix::zeros);
            // q_G = A_G⁻¹ A_S q_S − A_G⁻¹ E ρ_free
            if let Some(s) = b.support_node {
                let a_s = seat_map(&axes, b.seat - model.nodes[s].position);
                let t = a_g_inv * a_s;
                for r in 0..6 {
                    for c in 0..6 {
                        if t[(r, c)] != 0.0 {
                            if let Some(e) = own[s][c] {
                                of_node[g][r].push((e, t[(r, c)]));
                            }
                        }
                    }
                }
            }
            for comp in b.released() {
                if let Some(e) = release[bi][comp] {
                    for r in 0..6 {
                        let v = -a_g_inv[(r, comp)];
                        if v != 0.0 {
                            of_node[g][r].push((e, v));
                        }
                    }
                }
            }
        }
        let count = equations.len();
        Self {
            of_node,
            equations,
            count,
        }
    }

    /// Value of a node's component for equation values `x`.
    pub fn value(&self, node: usize, comp: usize, x: &[f64]) -> f64 {
        self.of_node[node][comp]
            .iter()
            .map(|(e, c)| c * x[*e])
            .sum()
    }

    /// Tᵀ f: a force vector on the physical node DOFs as generalized forces
    /// on the equation DOFs.
    pub fn reduce_forces(&self, per_node: &[[f64; 6]]) -> Vec<f64> {
        let mut out = vec![0.0; self.count];
        for (node, f) in self.of_node.iter().zip(per_node) {
            for (comp, combo) in node.iter().enumerate() {
                for (e, c) in combo {
                    out[*e] += c * f[comp];
                }
            }
        }
        out
    }

    /// The six physical DOFs of a node.
    pub fn node_values(&self, node: usize, x: &[f64]) -> [f64; 6] {
        std::array::from_fn(|c| self.value(node, c, x))
    }
}

/// Global matrices of a bridge.
#[derive(Clone, Debug)]
pub struct Assembled {
    /// DOF numbering and constraints.
    pub dofs: DofMap,
    /// Stiffness.
    pub k: Skyline,
    /// Consistent mass.
    pub m: Skyline,
}

/// Global-axis stiffness and mass of member `i`.
pub fn member_matrices(model: &FrameModel, i: usize) -> (Mat12, Mat12) {
    let mem = &model.members[i];
    let [a, b] = mem.nodes;
    let (pa, pb) = (model.nodes[a].position, model.nodes[b].position);
    let axes = local_axes(pa, pb);
    let l = (pb - pa).norm();
    (
        to_global(&local_stiffness(&mem.section, l), &axes),
        to_global(&local_mass(&mem.section, l), &axes),
    )
}

/// Assembles K and M.
pub fn assemble(model: &FrameModel) -> Assembled {
    let dofs = DofMap::new(model);
    let rows_of = |i: usize| -> Vec<&Combination> {
        let [a, b] = model.members[i].nodes;
        [a, b]
            .iter()
            .flat_map(|n| dofs.of_node[*n].iter())
            .collect()
    };
    let mut first: Vec<usize> = (0..dofs.count).collect();
    for i in 0..model.members.len() {
        let eqs: Vec<usize> = rows_of(i)
            .iter()
            .flat_map(|c| c.iter().map(|(e, _)| *e))
            .collect();
        if let Some(lo) = eqs.iter().min() {
            for e in &eqs {
                first[*e] = first[*e].min(*lo);
            }
        }
    }
    let mut k = Skyline::with_profile(first);
    let mut m = k.zeros_like();
    for i in 0..model.members.len() {
        let (ke, me) = member_matrices(model, i);
        let rows = rows_of(i);
        for (r, cr) in rows.iter().enumerate() {
            for (c, cc) in rows.iter().enumerate() {
                let (kv, mv) = (ke[(r, c)], me[(r, c)]);
                if kv == 0.0 && mv == 0.0 {
                    continue;
                }
                for (er, wr) in cr.iter() {
                    for (ec, wc) in cc.iter() {
                        if er <= ec {
                            k.add(*er, *ec, wr * wc * kv);
                            m.add(*er, *ec, wr * wc * mv);
                        }
                    }
                }
            }
        }
    }
    Assembled { dofs, k, m }
}

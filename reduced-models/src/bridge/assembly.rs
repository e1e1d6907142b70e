//! Assembly of the frame model into global K and M (skyline storage over the
//! free DOFs), with the DOF map from (node, component) to equation number.

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};

use super::element::{local_axes, local_mass, local_stiffness, to_global};
use super::mesh::{Bearing, FrameModel};
use crate::kinematics::point_map;
use crate::linalg::Skyline;

/// Equation number of each node's six DOFs (`None` where restrained).
#[derive(Clone, Debug, PartialEq)]
pub struct DofMap {
    /// Per node, per component \[u_x, u_y, u_z, θ_x, θ_y, θ_z\].
    pub of_node: Vec<[Option<usize>; 6]>,
    /// Number of free DOFs.
    pub count: usize,
}

impl DofMap {
    /// Numbers the free DOFs node by node.
    pub fn new(model: &FrameModel) -> Self {
        let mut count = 0;
        let of_node = model
            .nodes
            .iter()
            .map(|n| {
                let mut dofs = [None; 6];
                if !n.fixed {
                    for d in &mut dofs {
                        *d = Some(count);
                        count += 1;
                    }
                }
                dofs
            })
            .collect();
        Self { of_node, count }
    }

    fn of_nodes(&self, nodes: &[Option<usize>]) -> Vec<Option<usize>> {
        nodes
            .iter()
            .flat_map(|n| match n {
                Some(n) => self.of_node[*n].to_vec(),
                None => vec![None; 6],
            })
            .collect()
    }
}

/// Global matrices of a bridge.
#[derive(Clone, Debug)]
pub struct Assembled {
    /// DOF numbering.
    pub dofs: DofMap,
    /// Stiffness.
    pub k: Skyline,
    /// Consistent mass.
    pub m: Skyline,
}

/// Bearing stiffness over [girder node DOFs; support node DOFs] (12 × 12):
/// relative motion of the two sides at the bearing seat, each side reaching
/// the seat through a rigid offset, resolved in bearing axes (x along the
/// chord, z up) and weighted by the six spring constants.
pub fn bearing_stiffness(b: &Bearing, girder_pos: Vector3<f64>, support_pos: Vector3<f64>) -> SMatrix<f64, 12, 12> {
    let x = b.axis;
    let y = Vector3::z().cross(&x).normalize();
    let z = x.cross(&y);
    let r = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    // Relative displacement δ = G_s q_s − G_g q_g; relative rotation θ_s − θ_g.
    let mut bmat = SMatrix::<f64, 6, 12>::zeros();
    let g_girder = point_map(b.seat - girder_pos);
    let g_support = point_map(b.seat - support_pos);
    bmat.fixed_view_mut::<3, 6>(0, 0).copy_from(&(-r * g_girder));
    bmat.fixed_view_mut::<3, 6>(0, 6).copy_from(&(r * g_support));
    bmat.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-r));
    bmat.fixed_view_mut::<3, 3>(3, 9).copy_from(&r);
    let k = SMatrix::<f64, 6, 6>::from_diagonal(&b.stiffness.into());
    bmat.transpose() * k * bmat
}

/// Assembles K and M.
pub fn assemble(model: &FrameModel) -> Assembled {
    let dofs = DofMap::new(model);
    // Element DOF lists and their matrices.
    let mut blocks: Vec<(Vec<Option<usize>>, DMatrix<f64>, Option<DMatrix<f64>>)> = Vec::new();
    for mem in &model.members {
        let [a, b] = mem.nodes;
        let (pa, pb) = (model.nodes[a].position, model.nodes[b].position);
        let axes = local_axes(pa, pb);
        let l = (pb - pa).norm();
        let k = to_global(&local_stiffness(&mem.section, l), &axes);
        let m = to_global(&local_mass(&mem.section, l), &axes);
        blocks.push((
            dofs.of_nodes(&[Some(a), Some(b)]),
            DMatrix::from_iterator(12, 12, k.iter().copied()),
            Some(DMatrix::from_iterator(12, 12, m.iter().copied())),
        ));
    }
    for br in &model.bearings {
        let gp = model.nodes[br.girder_node].position;
        let sp = br.support_node.map_or(br.seat, |n| model.nodes[n].position);
        let k = bearing_stiffness(br, gp, sp);
        blocks.push((
            dofs.of_nodes(&[Some(br.girder_node), br.support_node]),
            DMatrix::from_iterator(12, 12, k.iter().copied()),
            None,
        ));
    }
    let mut first: Vec<usize> = (0..dofs.count).collect();
    for (list, _, _) in &blocks {
        if let Some(lo) = list.iter().flatten().min() {
            for d in list.iter().flatten() {
                first[*d] = first[*d].min(*lo);
            }
        }
    }
    let mut k = Skyline::with_profile(first);
    let mut m = k.zeros_like();
    for (list, kb, mb) in &blocks {
        for (r, dr) in list.iter().enumerate() {
            let Some(i) = dr else { continue };
            for (c, dc) in list.iter().enumerate() {
                let Some(j) = dc else { continue };
                if i > j {
                    continue;
                }
                k.add(*i, *j, kb[(r, c)]);
                if let Some(mb) = mb {
                    m.add(*i, *j, mb[(r, c)]);
                }
            }
        }
    }
    Assembled { dofs, k, m }
}

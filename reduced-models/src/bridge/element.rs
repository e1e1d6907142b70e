//! The 12-DOF three-dimensional Euler–Bernoulli frame element.
//!
//! Local axes: x from node i to node j, z "up" (the projection of the global Z
//! axis, or of global X for vertical members), y = z × x. DOFs per node in
//! local axes: [u_x, u_y, u_z, θ_x, θ_y, θ_z]. Bending in the x–z plane
//! (deflection w, rotation θ_y = −w') uses I_y; bending in the x–y plane
//! (deflection v, θ_z = v') uses I_z. Consistent mass includes the torsional
//! mass moment per length ρI_p (given explicitly for girders, whose track and
//! ballast add to it). Rotary inertia of bending is neglected (Euler–Bernoulli).

use nalgebra::{Matrix3, SMatrix, Vector3};

/// 12 × 12 element matrix.
pub type Mat12 = SMatrix<f64, 12, 12>;

/// Section and material of a frame member.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Young's modulus E \[Pa\].
    pub youngs_modulus: f64,
    /// Shear modulus G \[Pa\].
    pub shear_modulus: f64,
    /// Area A \[m²\].
    pub area: f64,
    /// I_y: bending in the local x–z plane \[m⁴\] (vertical bending of a girder).
    pub i_y: f64,
    /// I_z: bending in the local x–y plane \[m⁴\] (lateral bending of a girder).
    pub i_z: f64,
    /// Saint-Venant torsion constant J \[m⁴\].
    pub torsion_constant: f64,
    /// Mass per length m \[kg/m\], added mass included.
    pub mass_per_length: f64,
    /// Torsional mass moment per length \[kg·m²/m\].
    pub torsional_mass_per_length: f64,
}

/// Bending stiffness block for (deflection, rotation, deflection, rotation)
/// with `s` = +1 for the x–y plane (θ = v') and −1 for x–z (θ = −w').
fn bending_stiffness(ei: f64, l: f64, s: f64) -> [[f64; 4]; 4] {
    let k = ei / (l * l * l);
    let (a, b) = (6.0 * l * s, l * l);
    [
        [12.0 * k, a * k, -12.0 * k, a * k],
        [a * k, 4.0 * b * k, -a * k, 2.0 * b * k],
        [-12.0 * k, -a * k, 12.0 * k, -a * k],
        [a * k, 2.0 * b * k, -a * k, 4.0 * b * k],
    ]
}

fn bending_mass(m: f64, l: f64, s: f64) -> [[f64; 4]; 4] {
    let c = m * l / 420.0;
    let (a, b, ll) = (22.0 * l * s, 13.0 * l * s, l * l);
    [
        [156.0 * c, a * c, 54.0 * c, -b * c],
        [a * c, 4.0 * ll * c, b * c, -3.0 * ll * c],
        [54.0 * c, b * c, 156.0 * c, -a * c],
        [-b * c, -3.0 * ll * c, -a * c, 4.0 * ll * c],
    ]
}

/// Scatters a 2×2 (axial, torsion) and two 4×4 (bending) blocks into 12×12.
fn assemble(two: [(usize, [[f64; 2]; 2]); 2], four: [([usize; 4], [[f64; 4]; 4]); 2]) -> Mat12 {
    let mut out = Mat12::zeros();
    for (d, blk) in two {
        let idx = [d, d + 6];
        for r in 0..2 {
            for c in 0..2 {
                out[(idx[r], idx[c])] += blk[r][c];
            }
        }
    }
    for (idx, blk) in four {
        for r in 0..4 {
            for c in 0..4 {
                out[(idx[r], idx[c])] += blk[r][c];
            }
        }
    }
    out
}

/// Local stiffness matrix of a member of length `l`.
pub fn local_stiffness(s: &Section, l: f64) -> Mat12 {
    let ea = s.youngs_modulus * s.area / l;
    let gj = s.shear_modulus * s.torsion_constant / l;
    assemble(
        [(0, [[ea, -ea], [-ea, ea]]), (3, [[gj, -gj], [-gj, gj]])],
        [
            (
                [1, 5, 7, 11],
                bending_stiffness(s.youngs_modulus * s.i_z, l, 1.0),
            ),
            (
                [2, 4, 8, 10],
                bending_stiffness(s.youngs_modulus * s.i_y, l, -1.0),
            ),
        ],
    )
}

/// Local consistent mass matrix of a member of length `l`.
pub fn local_mass(s: &Section, l: f64) -> Mat12 {
    let ax = s.mass_per_length * l / 6.0;
    let tor = s.torsional_mass_per_length * l / 6.0;
    assemble(
        [
            (0, [[2.0 * ax, ax], [ax, 2.0 * ax]]),
            (3, [[2.0 * tor, tor], [tor, 2.0 * tor]]),
        ],
        [
            ([1, 5, 7, 11], bending_mass(s.mass_per_length, l, 1.0)),
            ([2, 4, 8, 10], bending_mass(s.mass_per_length, l, -1.0)),
        ],
    )
}

/// Rows are the local x, y, z axes in global coordinates for a member from
/// `a` to `b`.
pub fn local_axes(a: Vector3<f64>, b: Vector3<f64>) -> Matrix3<f64> {
    let x = (b - a).normalize();
    let up = if x.z.abs() > 0.99 {
        Vector3::x()
    } else {
        Vector3::z()
    };
    let y = up.cross(&x).normalize();
    let z = x.cross(&y);
    Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()])
}

/// T with u_local = T u_global for the 12 DOFs.
pub fn transformation(axes: &Matrix3<f64>) -> Mat12 {
    let mut t = Mat12::zeros();
    for b in 0..4 {
        t.fixed_view_mut::<3, 3>(3 * b, 3 * b).copy_from(axes);
    }
    t
}

/// Tᵀ A T: a local matrix in global DOFs.
pub fn to_global(local: &Mat12, axes: &Matrix3<f64>) -> Mat12 {
    let t = transformation(axes);
    t.transpose() * local * t
}

/// Displacement and rotation at fraction ξ ∈ \[0, 1\] of a member of length
/// `l`, from its 12 local end DOFs: Hermite cubics for v and w, linear for u
/// and θ_x. Returns (u, v, w, θ_x, θ_y, θ_z) in local axes, and the same
/// differentiated once and twice with respect to the local x.
pub fn interpolate(q: &[f64; 12], l: f64, xi: f64) -> [[f64; 6]; 3] {
    let (t, t2, t3) = (xi, xi * xi, xi * xi * xi);
    // Hermite basis, first and second derivatives with respect to x.
    let n = [
        1.0 - 3.0 * t2 + 2.0 * t3,
        l * (t - 2.0 * t2 + t3),
        3.0 * t2 - 2.0 * t3,
        l * (t3 - t2),
    ];
    let dn = [
        (-6.0 * t + 6.0 * t2) / l,
        1.0 - 4.0 * t + 3.0 * t2,
        (6.0 * t - 6.0 * t2) / l,
        3.0 * t2 - 2.0 * t,
    ];
    let ddn = [
        (-6.0 + 12.0 * t) / (l * l),
        (-4.0 + 6.0 * t) / l,
        (6.0 - 12.0 * t) / (l * l),
        (6.0 * t - 2.0) / l,
    ];
    let cubic =
        |basis: &[f64; 4], d: [f64; 4]| basis.iter().zip(d).map(|(b, v)| b * v).sum::<f64>();
    let v_dofs = [q[1], q[5], q[7], q[11]];
    let w_dofs = [q[2], -q[4], q[8], -q[10]];
    let lin = |a: f64, b: f64| [a + (b - a) * t, (b - a) / l, 0.0];
    let (u, tx) = (lin(q[0], q[6]), lin(q[3], q[9]));
    let v = [cubic(&n, v_dofs), cubic(&dn, v_dofs), cubic(&ddn, v_dofs)];
    let w = [cubic(&n, w_dofs), cubic(&dn, w_dofs), cubic(&ddn, w_dofs)];
    // θ_y = −w', θ_z = v'; their derivatives need w''' and v''' (constant).
    let dddn = [
        12.0 / (l * l * l),
        6.0 / (l * l),
        -12.0 / (l * l * l),
        6.0 / (l * l),
    ];
    let v3 = cubic(&dddn, v_dofs);
    let w3 = cubic(&dddn, w_dofs);
    let mut out = [[0.0; 6]; 3];
    for d in 0..3 {
        out[d][0] = u[d];
        out[d][1] = v[d];
        out[d][2] = w[d];
        out[d][3] = tx[d];
    }
    out[0][4] = -w[1];
    out[1][4] = -w[2];
    out[2][4] = -w3;
    out[0][5] = v[1];
    out[1][5] = v[2];
    out[2][5] = v3;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::dense_generalized;
    use nalgebra::DMatrix;

    fn girder() -> Section {
        Section {
            youngs_modulus: 34.5e9,
            shear_modulus: 34.5e9 / 2.4,
            area: 8.9,
            i_y: 11.0,
            i_z: 95.0,
            torsion_constant: 20.0,
            mass_per_length: 30_000.0,
            torsional_mass_per_length: 2.7e5,
        }
    }

    fn skewed_member() -> (Vector3<f64>, Vector3<f64>) {
        (Vector3::new(1.0, -2.0, 0.5), Vector3::new(3.5, 0.2, 1.7))
    }

    #[test]
    fn element_matrices_are_symmetric_in_global_axes() {
        let (a, b) = skewed_member();
        let axes = local_axes(a, b);
        let l = (b - a).norm();
        for m in [
            to_global(&local_stiffness(&girder(), l), &axes),
            to_global(&local_mass(&girder(), l), &axes),
        ] {
            let scale = m.amax();
            assert!((m - m.transpose()).amax() <= 1e-14 * scale);
        }
    }

    /// A free element has exactly six rigid-body modes: six eigenvalues that
    /// vanish (relative to the largest), and the seventh well away from zero.
    #[test]
    fn unsupported_element_has_six_rigid_body_modes() {
        let (a, b) = skewed_member();
        let axes = local_axes(a, b);
        let l = (b - a).norm();
        let k = to_global(&local_stiffness(&girder(), l), &axes);
        let m = to_global(&local_mass(&girder(), l), &axes);
        let (k, m) = (
            DMatrix::from_iterator(12, 12, k.iter().copied()),
            DMatrix::from_iterator(12, 12, m.iter().copied()),
        );
        let eig = dense_generalized(&k, &m, 12).unwrap();
        let top = eig.values[11];
        let zeros = eig.values.iter().filter(|v| v.abs() < 1e-10 * top).count();
        assert_eq!(zeros, 6, "{:?}", eig.values);
        assert!(eig.values[6] > 1e-4 * top);
    }

    /// Interpolated rotation equals the derivative of the interpolated
    /// deflection, and end values reproduce the nodal DOFs.
    #[test]
    fn interpolation_matches_nodal_values_and_slopes() {
        let q = [
            0.1, 0.2, -0.3, 0.04, 0.05, -0.06, 0.7, -0.8, 0.9, -0.01, 0.02, 0.03,
        ];
        let l = 2.5;
        let start = interpolate(&q, l, 0.0);
        let end = interpolate(&q, l, 1.0);
        for c in 0..6 {
            assert!((start[0][c] - q[c]).abs() < 1e-14);
            assert!((end[0][c] - q[c + 6]).abs() < 1e-14);
        }
        let h = 1e-6;
        let (p, m) = (
            interpolate(&q, l, 0.4 + h / l),
            interpolate(&q, l, 0.4 - h / l),
        );
        for c in 0..6 {
            let fd = (p[0][c] - m[0][c]) / (2.0 * h);
            let mid = interpolate(&q, l, 0.4);
            assert!((fd - mid[1][c]).abs() < 1e-8, "component {c}");
        }
    }
}

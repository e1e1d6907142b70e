//! Small-rotation rigid-body kinematics shared by bridge bearings and vehicle
//! suspensions.
//!
//! A rigid body with translation u and small rotation vector θ at a reference
//! point O moves a point at offset d = p − O by u + θ × d = [I | −[d]×] [u; θ],
//! where [d]× is the cross-product matrix (d × v = [d]× v).

use nalgebra::{Matrix3, SMatrix, Vector3};

/// The cross-product matrix [d]× with [d]× v = d × v.
pub fn skew(d: Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -d.z, d.y, d.z, 0.0, -d.x, -d.y, d.x, 0.0)
}

/// The 3×6 map [I | −[d]×] from a body's [u; θ] at its reference point to the
/// displacement of a point at offset `d` from that reference point.
pub fn point_map(d: Vector3<f64>) -> SMatrix<f64, 3, 6> {
    let mut g = SMatrix::<f64, 3, 6>::zeros();
    g.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    g.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(d)));
    g
}

/// Rigid-body 6×6 mass matrix about a reference point, for mass `m`, inertia
/// tensor `i_cg` about the centre of gravity and CG offset `c` from the
/// reference point: kinetic energy ½ m |u̇ + θ̇ × c|² + ½ θ̇ᵀ I θ̇ gives
/// [[m I, −m[c]×], [m[c]×, I + m [c]×ᵀ[c]×]].
pub fn rigid_mass(m: f64, i_cg: Matrix3<f64>, c: Vector3<f64>) -> SMatrix<f64, 6, 6> {
    let s = skew(c);
    let mut out = SMatrix::<f64, 6, 6>::zeros();
    out.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * m));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s * m));
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(s * m));
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(i_cg + s.transpose() * s * m));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The point map reproduces θ × d for a rotation alone.
    #[test]
    fn point_map_is_the_cross_product() {
        let d = Vector3::new(0.3, -1.2, 2.0);
        let theta = Vector3::new(0.01, -0.02, 0.005);
        let q = nalgebra::Vector6::new(0.0, 0.0, 0.0, theta.x, theta.y, theta.z);
        let moved = point_map(d) * q;
        assert!((moved - theta.cross(&d)).norm() < 1e-15);
    }

    /// Kinetic energy from the mass matrix equals ½ m v_cg² + ½ ωᵀ I ω computed
    /// directly from the CG velocity.
    #[test]
    fn rigid_mass_gives_the_kinetic_energy_of_the_cg_motion() {
        let (m, c) = (1813.0, Vector3::new(0.1, 0.2, 0.46));
        let i = Matrix3::from_diagonal(&Vector3::new(1120.0, 200.0, 1120.0));
        let v = nalgebra::Vector6::new(0.3, -0.1, 0.2, 0.05, -0.02, 0.07);
        let (u, w) = (
            v.fixed_rows::<3>(0).into_owned(),
            v.fixed_rows::<3>(3).into_owned(),
        );
        let v_cg = u + w.cross(&c);
        let direct = 0.5 * m * v_cg.norm_squared() + 0.5 * (w.transpose() * i * w)[0];
        let from_matrix = 0.5 * (v.transpose() * rigid_mass(m, i, c) * v)[0];
        assert!((direct - from_matrix).abs() < 1e-12 * direct);
    }
}

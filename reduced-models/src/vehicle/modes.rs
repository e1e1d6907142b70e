//! Natural modes of a vehicle on rigid track (u_w = 0): K_vv φ = ω² M_vv φ,
//! each labelled by the free DOF holding the largest share of φᵀ M φ and given
//! its modal damping ratio ζ = φᵀ C_vv φ / (2ω) (mass-normalised φ; exact only
//! for classically damped vehicles, otherwise the usual diagonal estimate).

use super::VehicleModel;
use crate::linalg::{dense_generalized, EigenError};

/// One mode of a vehicle on rigid track.
#[derive(Clone, Debug)]
pub struct VehicleMode {
    /// f \[Hz\].
    pub freq_hz: f64,
    /// Modal damping ratio estimate.
    pub damping_ratio: f64,
    /// "body.dof" holding the largest share of the modal mass.
    pub dominant: String,
    /// That share (0–1).
    pub share: f64,
}

/// All modes of the vehicle on rigid track, lowest first.
pub fn rigid_track_modes(v: &VehicleModel) -> Result<Vec<VehicleMode>, EigenError> {
    let n = v.free.len();
    let pairs = dense_generalized(&v.k_vv, &v.m_vv, n)?;
    Ok((0..n)
        .map(|i| {
            let phi = pairs.vectors.column(i).into_owned();
            let omega = pairs.values[i].max(0.0).sqrt();
            let m_phi = &v.m_vv * &phi;
            let (best, share) = (0..n)
                .map(|d| (d, phi[d] * m_phi[d]))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, 0.0));
            let c = (phi.transpose() * &v.c_vv * &phi)[0];
            VehicleMode {
                freq_hz: omega / (2.0 * std::f64::consts::PI),
                damping_ratio: if omega > 0.0 { c / (2.0 * omega) } else { 0.0 },
                dominant: v.dof_name(best),
                share,
            }
        })
        .collect())
}

//! Modal analysis of the bridge: the lowest N modes of K φ = ω² M φ,
//! mass-normalised, with Rayleigh damping ratios ζ_n = α/(2ω_n) + βω_n/2,
//! participation Γ_n,d = φ_nᵀ M r_d (r_d: unit ground translation along global
//! d = X, Y, Z, which for a straight bridge are the track axes), effective-mass
//! ratios Γ_n,d² / (r_dᵀ M r_d), and each mode's dominant direction: the one of
//! longitudinal, lateral, vertical translation and roll about the local track
//! direction that holds the largest share of φᵀ M φ.

use nalgebra::{DVector, Matrix3};
use railquake_core::package::format::Direction;

use super::BridgeModel;
use crate::linalg::{dense_generalized, subspace_iteration, EigenError, EigenOptions};

/// Below this many DOFs the dense solver is used.
const DENSE_LIMIT: usize = 600;

/// One bridge mode.
#[derive(Clone, Debug)]
pub struct Mode {
    /// ω \[rad/s\].
    pub omega: f64,
    /// ζ from the Rayleigh fit.
    pub damping_ratio: f64,
    /// Γ_x, Γ_y, Γ_z \[kg^½\].
    pub participation: [f64; 3],
    /// Effective-mass ratios.
    pub effective_mass_ratio: [f64; 3],
    /// Dominant direction.
    pub dominant: Direction,
    /// Mass-normalised shape over the free DOFs.
    pub shape: DVector<f64>,
}

impl Mode {
    /// f \[Hz\].
    pub fn freq_hz(&self) -> f64 {
        self.omega / (2.0 * std::f64::consts::PI)
    }
}

/// The modes of a bridge.
#[derive(Clone, Debug)]
pub struct Modes {
    /// Lowest first.
    pub modes: Vec<Mode>,
    /// r_dᵀ M r_d for d = X, Y, Z \[kg\].
    pub total_mass: [f64; 3],
}

impl BridgeModel {
    /// Ground-translation influence vector r_d.
    pub fn influence(&self, d: usize) -> DVector<f64> {
        let mut r = DVector::zeros(self.assembled.dofs.count);
        for node in &self.assembled.dofs.of_node {
            if let Some(i) = node[d] {
                r[i] = 1.0;
            }
        }
        r
    }

    fn mass_times(&self, x: &DVector<f64>) -> DVector<f64> {
        let mut y = vec![0.0; x.len()];
        self.assembled.m.mul_vec(x.as_slice(), &mut y);
        DVector::from_vec(y)
    }

    /// Share of φᵀ M φ per direction, in each node's local track axes.
    fn dominant_direction(&self, phi: &DVector<f64>, m_phi: &DVector<f64>) -> Direction {
        let mut energy = [0.0f64; 4];
        for (node, dofs) in self.frame.nodes.iter().zip(&self.assembled.dofs.of_node) {
            let get = |v: &DVector<f64>, range: std::ops::Range<usize>| {
                nalgebra::Vector3::from_iterator(range.map(|c| dofs[c].map_or(0.0, |i| v[i])))
            };
            let (c, s) = (node.heading.cos(), node.heading.sin());
            let r = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
            let (u, mu) = (r * get(phi, 0..3), r * get(m_phi, 0..3));
            let (t, mt) = (r * get(phi, 3..6), r * get(m_phi, 3..6));
            for d in 0..3 {
                energy[d] += u[d] * mu[d];
            }
            energy[3] += t[0] * mt[0];
        }
        let best = (0..4).max_by(|a, b| energy[*a].total_cmp(&energy[*b])).unwrap_or(2);
        [Direction::Longitudinal, Direction::Lateral, Direction::Vertical, Direction::Torsion][best]
    }

    /// The lowest `count` modes (dense solver below 600 DOFs, subspace
    /// iteration above).
    pub fn modes(&self, count: usize) -> Result<Modes, EigenError> {
        let asm = &self.assembled;
        let pairs = if asm.dofs.count <= DENSE_LIMIT {
            dense_generalized(&asm.k.to_dense(), &asm.m.to_dense(), count)?
        } else {
            subspace_iteration(&asm.k, &asm.m, EigenOptions::lowest(count))?
        };
        let (alpha, beta) = self.spec.damping.rayleigh();
        let influences: Vec<DVector<f64>> = (0..3).map(|d| self.influence(d)).collect();
        let m_r: Vec<DVector<f64>> = influences.iter().map(|r| self.mass_times(r)).collect();
        let total_mass = [0, 1, 2].map(|d| influences[d].dot(&m_r[d]));
        let modes = pairs
            .values
            .iter()
            .enumerate()
            .map(|(n, &lambda)| {
                let omega = lambda.max(0.0).sqrt();
                let shape = pairs.vectors.column(n).into_owned();
                let participation = [0, 1, 2].map(|d| shape.dot(&m_r[d]));
                let m_phi = self.mass_times(&shape);
                Mode {
                    omega,
                    damping_ratio: alpha / (2.0 * omega) + beta * omega / 2.0,
                    participation,
                    effective_mass_ratio: [0, 1, 2].map(|d| participation[d].powi(2) / total_mass[d]),
                    dominant: self.dominant_direction(&shape, &m_phi),
                    shape,
                }
            })
            .collect();
        Ok(Modes { modes, total_mass })
    }
}

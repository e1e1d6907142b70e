//! Modal analysis of the bridge: the lowest N modes of K φ = ω² M φ,
//! mass-normalised, with Rayleigh damping ratios ζ_n = α/(2ω_n) + βω_n/2,
//! participation Γ_n,d = φ_nᵀ Tᵀ M r_d (r_d: unit ground translation along
//! global d = X, Y, Z, which for a straight bridge are the track axes),
//! effective-mass ratios Γ_n,d² over the mobile mass, and each mode's
//! dominant direction: the one of
//! longitudinal, lateral, vertical translation and roll about the local track
//! direction that holds the largest share of φᵀ M φ.

use nalgebra::{DVector, Matrix3, SVector};
use railquake_core::package::format::Direction;

use super::assembly::member_matrices;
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
    /// Mobile mass along X, Y, Z (see [`BridgeModel::mobile_mass`]) \[kg\].
    pub total_mass: [f64; 3],
}

impl BridgeModel {
    /// Inertia load of a unit ground acceleration along global d, as
    /// generalized forces on the equation DOFs: Tᵀ M_phys r_d, with r_d the
    /// rigid translation of every node (supports included, since all
    /// displacements are relative to the moving ground). Assembled member by
    /// member because r_d is not itself in the range of T where a girder rests
    /// on the ground.
    pub fn inertia_load(&self, d: usize) -> DVector<f64> {
        let mut per_node = vec![[0.0f64; 6]; self.frame.nodes.len()];
        for (i, mem) in self.frame.members.iter().enumerate() {
            let (_, me) = member_matrices(&self.frame, i);
            let mut r = SVector::<f64, 12>::zeros();
            r[d] = 1.0;
            r[6 + d] = 1.0;
            let f = me * r;
            for (k, n) in mem.nodes.iter().enumerate() {
                for c in 0..6 {
                    per_node[*n][c] += f[6 * k + c];
                }
            }
        }
        DVector::from_vec(self.assembled.dofs.reduce_forces(&per_node))
    }

    /// Mass the equation DOFs can carry along d: bᵀ M⁻¹ b with b = Tᵀ M_phys r_d,
    /// the sum of Γ_n,d² over all modes (the consistent-mass shares sitting on
    /// rigid supports excluded). Effective-mass ratios are relative to it, so
    /// they add up to exactly 1 over all modes.
    pub fn mobile_mass(&self, b: &DVector<f64>) -> f64 {
        let mut m = self.assembled.m.clone();
        if m.factor_spd().is_err() {
            return f64::NAN;
        }
        let mut x = b.as_slice().to_vec();
        m.solve_in_place(&mut x);
        b.dot(&DVector::from_vec(x))
    }

    /// Share of φᵀ M φ per direction: Σ over members of φ_eᵀ M_e φ_e split by
    /// DOF component, each node's components taken in its local track axes.
    fn dominant_direction(&self, phi: &DVector<f64>) -> Direction {
        let mut energy = [0.0f64; 4];
        let frame = &self.frame;
        for (i, mem) in frame.members.iter().enumerate() {
            let (_, me) = member_matrices(frame, i);
            let q: Vec<f64> = mem
                .nodes
                .iter()
                .flat_map(|n| self.assembled.dofs.node_values(*n, phi.as_slice()))
                .collect();
            let q = SVector::<f64, 12>::from_column_slice(&q);
            let mq = me * q;
            for (k, n) in mem.nodes.iter().enumerate() {
                let psi = frame.nodes[*n].heading;
                let (c, s) = (psi.cos(), psi.sin());
                let r = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
                let block = |v: &SVector<f64, 12>, at: usize| {
                    r * v.fixed_rows::<3>(6 * k + at).into_owned()
                };
                let (u, mu, t, mt) = (block(&q, 0), block(&mq, 0), block(&q, 3), block(&mq, 3));
                for d in 0..3 {
                    energy[d] += u[d] * mu[d];
                }
                energy[3] += t[0] * mt[0];
            }
        }
        let best = (0..4)
            .max_by(|a, b| energy[*a].total_cmp(&energy[*b]))
            .unwrap_or(2);
        [
            Direction::Longitudinal,
            Direction::Lateral,
            Direction::Vertical,
            Direction::Torsion,
        ][best]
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
        let m_r: Vec<DVector<f64>> = (0..3).map(|d| self.inertia_load(d)).collect();
        let total_mass = [0, 1, 2].map(|d| self.mobile_mass(&m_r[d]));
        let modes = pairs
            .values
            .iter()
            .enumerate()
            .map(|(n, &lambda)| {
                let omega = lambda.max(0.0).sqrt();
                let shape = pairs.vectors.column(n).into_owned();
                let participation = [0, 1, 2].map(|d| shape.dot(&m_r[d]));
                Mode {
                    omega,
                    damping_ratio: alpha / (2.0 * omega) + beta * omega / 2.0,
                    participation,
                    effective_mass_ratio: [0, 1, 2]
                        .map(|d| participation[d].powi(2) / total_mass[d]),
                    dominant: self.dominant_direction(&shape),
                    shape,
                }
            })
            .collect();
        Ok(Modes { modes, total_mass })
    }
}

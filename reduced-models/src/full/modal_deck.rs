//! The bridge in modal coordinates inside the full model's coupled step:
//! the reduced model with the FE kinematics, so that it can carry what the
//! core does not — the mode-acceleration (static) correction — and be
//! measured against the FE deck before anyone puts it in the core.
//!
//! Per mode n (mass-normalised φ_n, ω_n, ζ_n from the same Rayleigh fit):
//! q̈ + 2ζω q̇ + ω² q = −Γ_n·a_g − φ_nᵀ f, Newmark as in the core, and
//! d₁ = Φ q₁. With the correction, the truncated modes' quasi-static
//! response to the whole external load p = −f − Σ_d L_d a_g,d is added:
//!   d₁ += (K⁻¹ − Φ Ω⁻² Φᵀ) p,
//! the mode-acceleration method. The share has no inertia: the wheelsets
//! see it in their displacement (the suspension and contact springs), not
//! in their velocity and acceleration, which come from Φq by Newmark. (Taking
//! its rates by Newmark as well was tried: a moving load's static deflection
//! shape, differentiated by a0 = 4/dt² and fed back through the wheelset
//! inertia, diverged within a second on ss32.)

use nalgebra::{DMatrix, DVector};
use railquake_core::newmark::Newmark;

use super::deck::{commit_physical, physical_predictors, Deck, StepPredictors};
use crate::bridge::modal::Modes;
use crate::bridge::BridgeModel;
use crate::linalg::{NotPositiveDefinite, Skyline};

/// The static residual of the truncated modes.
#[derive(Clone, Debug)]
struct StaticCorrection {
    /// K, factored.
    k: Skyline,
    /// (K⁻¹ − ΦΩ⁻²Φᵀ) L_d for d = x, y, z.
    ground: [Vec<f64>; 3],
}

/// A modal bridge over the FE model's equations.
#[derive(Clone, Debug)]
pub struct ModalDeck {
    phi: DMatrix<f64>,
    omega2: DVector<f64>,
    damping: DVector<f64>,
    gamma: DMatrix<f64>,
    diag: DVector<f64>,
    correction: Option<StaticCorrection>,
    q: DVector<f64>,
    qd: DVector<f64>,
    qdd: DVector<f64>,
    /// Physical state of the dynamic part Φq (what the kinematics' rates use).
    d: Vec<f64>,
    v: Vec<f64>,
    acc: Vec<f64>,
    /// Φq plus the quasi-static share: the displacement for output.
    whole: Vec<f64>,
    nm: Newmark,
}

impl ModalDeck {
    /// The modal deck of `bridge` with `modes`, for step dt, with or
    /// without the static correction.
    pub fn new(
        bridge: &BridgeModel,
        modes: &Modes,
        dt: f64,
        static_correction: bool,
    ) -> Result<Self, NotPositiveDefinite> {
        let newmark = Newmark::new(dt);
        let n_eq = bridge.assembled.dofs.count;
        let n_modes = modes.modes.len();
        let phi = DMatrix::from_fn(n_eq, n_modes, |i, n| modes.modes[n].shape[i]);
        let omega2 = DVector::from_fn(n_modes, |n, _| modes.modes[n].omega.powi(2));
        let damping = DVector::from_fn(n_modes, |n, _| {
            2.0 * modes.modes[n].damping_ratio * modes.modes[n].omega
        });
        let gamma = DMatrix::from_fn(n_modes, 3, |n, d| modes.modes[n].participation[d]);
        let diag = DVector::from_fn(n_modes, |n, _| {
            newmark.effective(omega2[n], damping[n], 1.0)
        });
        let correction = if static_correction {
            let mut k = bridge.assembled.k.clone();
            k.factor_spd()?;
            let ground = [0, 1, 2].map(|d| {
                let load = bridge.inertia_load(d);
                let mut x = load.as_slice().to_vec();
                k.solve_in_place(&mut x);
                let modal = phi.tr_mul(&load).component_div(&omega2);
                let kept = &phi * modal;
                x.iter().zip(kept.iter()).map(|(a, b)| a - b).collect()
            });
            Some(StaticCorrection { k, ground })
        } else {
            None
        };
        let zero = DVector::zeros(n_modes);
        Ok(Self {
            phi,
            omega2,
            damping,
            gamma,
            diag,
            correction,
            q: zero.clone(),
            qd: zero.clone(),
            qdd: zero,
            d: vec![0.0; n_eq],
            v: vec![0.0; n_eq],
            acc: vec![0.0; n_eq],
            whole: vec![0.0; n_eq],
            nm: newmark,
        })
    }

    /// q₁ = (rhs − Φᵀ f) / (a0 + a1 2ζω + ω²) and Φᵀ f.
    fn modal_response(&self, p: &StepPredictors, f: &[f64]) -> (DVector<f64>, DVector<f64>) {
        let fq = self.phi.tr_mul(&DVector::from_column_slice(f));
        let q1 = (DVector::from_column_slice(&p.rhs) - &fq).component_div(&self.diag);
        (q1, fq)
    }
}

impl Deck for ModalDeck {
    fn dofs(&self) -> usize {
        self.d.len()
    }

    fn predictors(&self, a_g: [f64; 3]) -> StepPredictors {
        let Newmark { a0, a1, a2, .. } = self.nm;
        let (b1, b0) = physical_predictors(&self.nm, &self.d, &self.v, &self.acc);
        let b1q = &self.q * a1 + &self.qd;
        let b0q = &self.q * a0 + &self.qd * a2 + &self.qdd;
        let ground = &self.gamma * DVector::from_column_slice(&a_g);
        let rhs = &b0q + self.damping.component_mul(&b1q) - ground;
        StepPredictors {
            b1,
            b0,
            rhs: rhs.as_slice().to_vec(),
            a_g,
        }
    }

    /// Φ q₁.
    fn respond(&self, p: &StepPredictors, f: &[f64]) -> Vec<f64> {
        let (q1, _) = self.modal_response(p, f);
        (&self.phi * q1).as_slice().to_vec()
    }

    /// (K⁻¹ − ΦΩ⁻²Φᵀ)(−f − Σ L_d a_g,d), with the correction.
    fn quasi_static(&self, p: &StepPredictors, f: &[f64]) -> Option<Vec<f64>> {
        let c = self.correction.as_ref()?;
        let mut x = f.to_vec();
        c.k.solve_in_place(&mut x);
        let fq = self.phi.tr_mul(&DVector::from_column_slice(f));
        let kept = &self.phi * fq.component_div(&self.omega2);
        let mut s: Vec<f64> = x.iter().zip(kept.iter()).map(|(x, k)| k - x).collect();
        for (dir, r) in c.ground.iter().enumerate() {
            for (s, r) in s.iter_mut().zip(r) {
                *s -= r * p.a_g[dir];
            }
        }
        Some(s)
    }

    /// The modal state from q₁, the physical dynamic state from Φ q₁ by
    /// Newmark, and the whole displacement kept for output.
    fn commit(&mut self, p: &StepPredictors, f: &[f64], d1: &[f64]) {
        let Newmark { a0, a1, a2, .. } = self.nm;
        let (q1, _) = self.modal_response(p, f);
        let qd1 = (&q1 - &self.q) * a1 - &self.qd;
        let qdd1 = (&q1 - &self.q) * a0 - &self.qd * a2 - &self.qdd;
        let dynamic = (&self.phi * &q1).as_slice().to_vec();
        self.q = q1;
        self.qd = qd1;
        self.qdd = qdd1;
        commit_physical(
            &self.nm,
            p,
            &dynamic,
            [&mut self.d, &mut self.v, &mut self.acc],
        );
        self.whole.copy_from_slice(d1);
    }

    fn reset(&mut self) {
        for x in [&mut self.q, &mut self.qd, &mut self.qdd] {
            x.fill(0.0);
        }
        for x in [&mut self.d, &mut self.v, &mut self.acc, &mut self.whole] {
            x.iter_mut().for_each(|v| *v = 0.0);
        }
    }

    fn displacement(&self) -> &[f64] {
        &self.whole
    }

    fn acceleration(&self) -> &[f64] {
        &self.acc
    }
}

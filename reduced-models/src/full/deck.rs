//! The FE bridge in physical (equation) coordinates for the full-order time
//! integration: M d̈ + C ḋ + K d = −Σ_d L_d a_g,d − Σ_w N_wᵀ R_w, with the
//! constraint-reduced K and M of [`crate::bridge::assembly`], Rayleigh damping
//! C = αM + βK (the fit the modal model's ζ_n come from), and L_d = Tᵀ M r_d
//! the inertia load of a unit ground acceleration along d.
//!
//! Newmark average acceleration (β = ¼, γ = ½) at t_n+1: with
//! b1 = a1 d_n + ḋ_n and b0 = a0 d_n + a2 ḋ_n + d̈_n (a0 = 4/dt², a1 = 2/dt,
//! a2 = 4/dt), ḋ₁ = a1 d₁ − b1, d̈₁ = a0 d₁ − b0 and
//!   K̂ d₁ = M b0 + C b1 − Σ L_d a_g,d − f,   K̂ = K + a1 C + a0 M,
//! where f = Σ_w N_wᵀ R_w is the wheelsets' load. K̂ is constant: it is
//! factored once (skyline LDLᵀ) and every coupled iteration is one
//! back-substitution.

use crate::bridge::BridgeModel;
use crate::linalg::{NotPositiveDefinite, Skyline};
use railquake_core::newmark::Newmark;

/// The nine track values (φ_y φ_y' φ_y'' φ_z φ_z' φ_z'' φ_θ φ_θ' φ_θ'') at a
/// track position as sparse rows over the equation DOFs: value r is
/// Σ_k rows\[k\]\[r\] x\[eqs\[k\]\].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DeckPoint {
    /// Equation DOFs involved.
    pub eqs: Vec<usize>,
    /// Their coefficients, one per track value.
    pub rows: Vec<[f64; 9]>,
}

impl DeckPoint {
    /// The nine values for equation values `x`.
    pub fn values(&self, x: &[f64]) -> [f64; 9] {
        let mut out = [0.0; 9];
        for (e, row) in self.eqs.iter().zip(&self.rows) {
            let v = x[*e];
            for (o, c) in out.iter_mut().zip(row) {
                *o += c * v;
            }
        }
        out
    }

    /// The coefficient row of equation `eq`, added (zero) if the point does
    /// not involve it yet.
    pub fn row_mut(&mut self, eq: usize) -> &mut [f64; 9] {
        let slot = match self.eqs.iter().position(|e| *e == eq) {
            Some(i) => i,
            None => {
                self.eqs.push(eq);
                self.rows.push([0.0; 9]);
                self.eqs.len() - 1
            }
        };
        &mut self.rows[slot]
    }

    /// f += Nᵀ r: a rail force r = (lateral, vertical, roll moment) acting at
    /// the point, as generalized forces on the equations.
    pub fn scatter(&self, r: [f64; 3], f: &mut [f64]) {
        for (e, row) in self.eqs.iter().zip(&self.rows) {
            f[*e] += row[0] * r[0] + row[3] * r[1] + row[6] * r[2];
        }
    }
}

/// The bridge's constant Newmark matrices and its state.
#[derive(Clone, Debug)]
pub struct FeDeck {
    m: Skyline,
    k: Skyline,
    alpha: f64,
    beta: f64,
    /// K̂, factored.
    k_hat: Skyline,
    /// L_d = Tᵀ M r_d for d = x, y, z.
    ground: [Vec<f64>; 3],
    nm: Newmark,
    /// Displacement, velocity, acceleration at t_n over the equations.
    d: Vec<f64>,
    v: Vec<f64>,
    acc: Vec<f64>,
}

/// A step's known parts: the physical b1, b0 the wheelset kinematics need,
/// and the deck's own right-hand side.
#[derive(Clone, Debug, Default)]
pub struct StepPredictors {
    /// a1 d_n + ḋ_n (physical).
    pub b1: Vec<f64>,
    /// a0 d_n + a2 ḋ_n + d̈_n (physical).
    pub b0: Vec<f64>,
    /// The known part of the deck's step equation: M b0 + C b1 − Σ L_d a_g,d
    /// for the FE deck; per mode b0 + 2ζω b1 − Γ·a_g for the modal deck.
    pub rhs: Vec<f64>,
    /// Ground acceleration at t_n+1.
    pub a_g: [f64; 3],
}

/// A bridge in the full model's coupled step: what it needs to know from
/// the wheelsets is their load f = Σ N_wᵀ R_w on the equation DOFs (the
/// bridge feels −f), and what it gives back is the displacement d₁ at t_n+1
/// over the same equations, from which the linked kinematics follow.
pub trait Deck {
    /// Number of equation DOFs.
    fn dofs(&self) -> usize;
    /// The step's predictors for ground acceleration `a_g` at t_n+1.
    fn predictors(&self, a_g: [f64; 3]) -> StepPredictors;
    /// The dynamic response d₁ under wheelset load `f`.
    fn respond(&self, p: &StepPredictors, f: &[f64]) -> Vec<f64>;
    /// A quasi-static displacement under `f` added to the dynamic response,
    /// if the deck has one: without inertia, so the kinematics take it into
    /// the wheelsets' displacement but not into their rates.
    fn quasi_static(&self, _p: &StepPredictors, _f: &[f64]) -> Option<Vec<f64>> {
        None
    }
    /// Makes the step under load `f` (with whole displacement `d1`, the
    /// quasi-static share included) the state at t_n+1.
    fn commit(&mut self, p: &StepPredictors, f: &[f64], d1: &[f64]);
    /// Back to rest (the fail-safe restart after a non-finite step).
    fn reset(&mut self);
    /// Displacement d at t_n (quasi-static share included).
    fn displacement(&self) -> &[f64];
    /// Acceleration d̈ at t_n (of the dynamic part).
    fn acceleration(&self) -> &[f64];
}

impl FeDeck {
    /// The deck of `bridge` for time step dt, at rest.
    pub fn new(bridge: &BridgeModel, dt: f64) -> Result<Self, NotPositiveDefinite> {
        let nm = Newmark::new(dt);
        let (a0, a1) = (nm.a0, nm.a1);
        let asm = &bridge.assembled;
        let (alpha, beta) = bridge.spec.damping.rayleigh();
        // K̂ = (1 + a1 β) K + (a0 + a1 α) M.
        let mut k_hat = asm
            .k
            .plus_scaled(a1 * beta, &asm.k)
            .plus_scaled(a0 + a1 * alpha, &asm.m);
        k_hat.factor_spd()?;
        let n = asm.dofs.count;
        Ok(Self {
            m: asm.m.clone(),
            k: asm.k.clone(),
            alpha,
            beta,
            k_hat,
            ground: [0, 1, 2].map(|d| bridge.inertia_load(d).as_slice().to_vec()),
            nm,
            d: vec![0.0; n],
            v: vec![0.0; n],
            acc: vec![0.0; n],
        })
    }

    /// The linked kinematics at track position s (None off the bridge): the
    /// FE shape functions of the girder element under s with the rigid offset
    /// to the rail, mapped through the bearing constraints to the equations.
    pub fn point(bridge: &BridgeModel, s: f64) -> Option<DeckPoint> {
        let span = bridge.span_at(s)?;
        let element = bridge.element_at(span, s);
        let (member, rows) = bridge.element_kinematics(span, element, s);
        let nodes = bridge.frame.members[member].nodes;
        let mut point = DeckPoint::default();
        for (k, node) in nodes.iter().enumerate() {
            for comp in 0..6 {
                let col = 6 * k + comp;
                for (eq, c) in &bridge.assembled.dofs.of_node[*node][comp] {
                    let target = point.row_mut(*eq);
                    for (r, row) in rows.iter().enumerate() {
                        target[r] += c * row[col];
                    }
                }
            }
        }
        Some(point)
    }
}

/// b1 = a1 d + ḋ and b0 = a0 d + a2 ḋ + d̈.
pub(super) fn physical_predictors(
    nm: &Newmark,
    d: &[f64],
    v: &[f64],
    acc: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let b1 = d.iter().zip(v).map(|(d, v)| nm.b1(*d, *v)).collect();
    let b0 = d
        .iter()
        .zip(v.iter().zip(acc))
        .map(|(d, (v, a))| nm.b0(*d, *v, *a))
        .collect();
    (b1, b0)
}

/// Newmark for the physical state: ḋ₁ = a1 d₁ − b1, d̈₁ = a0 d₁ − b0.
pub(super) fn commit_physical(
    nm: &Newmark,
    p: &StepPredictors,
    d1: &[f64],
    state: [&mut Vec<f64>; 3],
) {
    let [d, v, acc] = state;
    let rows = d.iter_mut().zip(v.iter_mut().zip(acc.iter_mut()));
    for ((d, (v, ac)), (x, (b1, b0))) in rows.zip(d1.iter().zip(p.b1.iter().zip(&p.b0))) {
        *v = nm.a1 * x - b1;
        *ac = nm.a0 * x - b0;
        *d = *x;
    }
}

impl Deck for FeDeck {
    fn dofs(&self) -> usize {
        self.d.len()
    }

    /// rhs = M b0 + C b1 − Σ L_d a_g,d, with C b1 = α M b1 + β K b1.
    fn predictors(&self, a_g: [f64; 3]) -> StepPredictors {
        let (b1, b0) = physical_predictors(&self.nm, &self.d, &self.v, &self.acc);
        let n = self.dofs();
        let mass_part: Vec<f64> = b0
            .iter()
            .zip(&b1)
            .map(|(x, y)| x + self.alpha * y)
            .collect();
        let mut rhs = vec![0.0; n];
        let mut kb = vec![0.0; n];
        self.m.mul_vec(&mass_part, &mut rhs);
        self.k.mul_vec(&b1, &mut kb);
        for (i, r) in rhs.iter_mut().enumerate() {
            *r += self.beta * kb[i] - (0..3).map(|d| self.ground[d][i] * a_g[d]).sum::<f64>();
        }
        StepPredictors { b1, b0, rhs, a_g }
    }

    /// d₁ = K̂⁻¹ (rhs − f).
    fn respond(&self, p: &StepPredictors, f: &[f64]) -> Vec<f64> {
        let mut x: Vec<f64> = p.rhs.iter().zip(f).map(|(r, f)| r - f).collect();
        self.k_hat.solve_in_place(&mut x);
        x
    }

    fn commit(&mut self, p: &StepPredictors, _f: &[f64], d1: &[f64]) {
        commit_physical(&self.nm, p, d1, [&mut self.d, &mut self.v, &mut self.acc]);
    }

    fn reset(&mut self) {
        for x in [&mut self.d, &mut self.v, &mut self.acc] {
            x.iter_mut().for_each(|v| *v = 0.0);
        }
    }

    fn displacement(&self) -> &[f64] {
        &self.d
    }

    fn acceleration(&self) -> &[f64] {
        &self.acc
    }
}

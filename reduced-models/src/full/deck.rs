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
    a: [f64; 3],
    /// Displacement, velocity, acceleration at t_n over the equations.
    pub d: Vec<f64>,
    /// ḋ at t_n.
    pub v: Vec<f64>,
    /// d̈ at t_n.
    pub acc: Vec<f64>,
}

/// A step's known parts: b1, b0 and K̂ d₁ + f = rhs.
#[derive(Clone, Debug, Default)]
pub struct StepPredictors {
    /// a1 d_n + ḋ_n.
    pub b1: Vec<f64>,
    /// a0 d_n + a2 ḋ_n + d̈_n.
    pub b0: Vec<f64>,
    /// M b0 + C b1 − Σ L_d a_g,d.
    pub rhs: Vec<f64>,
}

impl FeDeck {
    /// The deck of `bridge` for time step dt, at rest.
    pub fn new(bridge: &BridgeModel, dt: f64) -> Result<Self, NotPositiveDefinite> {
        let (a0, a1, a2) = (4.0 / (dt * dt), 2.0 / dt, 4.0 / dt);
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
            a: [a0, a1, a2],
            d: vec![0.0; n],
            v: vec![0.0; n],
            acc: vec![0.0; n],
        })
    }

    /// Number of equation DOFs.
    pub fn dofs(&self) -> usize {
        self.d.len()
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
                    let slot = match point.eqs.iter().position(|e| e == eq) {
                        Some(i) => i,
                        None => {
                            point.eqs.push(*eq);
                            point.rows.push([0.0; 9]);
                            point.eqs.len() - 1
                        }
                    };
                    for (r, row) in rows.iter().enumerate() {
                        point.rows[slot][r] += c * row[col];
                    }
                }
            }
        }
        Some(point)
    }

    /// b1, b0 and the right-hand side of a step with ground acceleration
    /// `a_g` (track axes = global axes of the FE model) at t_n+1.
    pub fn predictors(&self, a_g: [f64; 3]) -> StepPredictors {
        let [a0, a1, a2] = self.a;
        let n = self.dofs();
        let b1: Vec<f64> = self
            .d
            .iter()
            .zip(&self.v)
            .map(|(d, v)| a1 * d + v)
            .collect();
        let b0: Vec<f64> = (0..n)
            .map(|i| a0 * self.d[i] + a2 * self.v[i] + self.acc[i])
            .collect();
        // M b0 + C b1 = M (b0 + α b1) + β K b1.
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
        StepPredictors { b1, b0, rhs }
    }

    /// Solves K̂ x = b in place.
    pub fn solve(&self, b: &mut [f64]) {
        self.k_hat.solve_in_place(b);
    }

    /// Commits d₁ as the state at t_n+1 (Newmark for ḋ₁, d̈₁).
    pub fn commit(&mut self, d1: &[f64], p: &StepPredictors) {
        let [a0, a1, _] = self.a;
        let state = self
            .d
            .iter_mut()
            .zip(self.v.iter_mut().zip(self.acc.iter_mut()));
        for ((d, (v, a)), (x, (b1, b0))) in state.zip(d1.iter().zip(p.b1.iter().zip(&p.b0))) {
            *v = a1 * x - b1;
            *a = a0 * x - b0;
            *d = *x;
        }
    }

    /// Back to rest (the fail-safe restart after a non-finite step).
    pub fn reset(&mut self) {
        for x in [&mut self.d, &mut self.v, &mut self.acc] {
            x.iter_mut().for_each(|v| *v = 0.0);
        }
    }
}

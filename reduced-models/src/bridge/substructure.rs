//! The span-local reduced basis: Craig–Bampton component-mode synthesis of
//! the bridge itself (docs/local-basis.md).
//!
//! The equation DOFs split into an *interface* — the pier-top nodes' six
//! DOFs and the released bearing components (pitch, yaw, and x of a movable
//! bearing), i.e. everything a girder and a pier share — and the *interior*
//! of each component: the connected groups of the remaining DOFs, one per
//! girder unit and one per pier. With the interface held fixed, each
//! component has its fixed-interface modes Φ_c (K_II Φ = M_II Φ Λ,
//! Φᵀ M_II Φ = I); with the interface moving, its interior follows
//! statically through the constraint modes Ψ_c = −K_II⁻¹ K_IB. The physical
//! displacement is
//!   d_I,c = Φ_c η_c + Ψ_c u_B,c,   d_B = u_B,
//! and the reduced matrices over x = [η; u_B] are
//!   K̂ = [[Λ, 0], [0, K̄]],  K̄ = K_BB + Σ_c K_BI Ψ_c,
//!   M̂ = [[I, C], [Cᵀ, M̄]],  C_c = Φ_cᵀ (M_II Ψ_c + M_IB),
//!   M̄ = M_BB + Σ_c (Ψ_cᵀ M_II Ψ_c + Ψ_cᵀ M_IB + M_BI Ψ_c),
//! with Rayleigh damping Ĉ = α M̂ + β K̂ (the full model's C = αM + βK
//! projected) and ground loads Γ̂ = Tᵀ M r_d. Every shape is nonzero on one
//! component and its interface only, so a wheelset on a girder element
//! touches that girder's modes and the constraint modes of its two ends.
//!
//! Newmark's average-acceleration matrix S = a0 M̂ + a1 Ĉ + K̂ (a0 = 4/dt²,
//! a1 = 2/dt) has a diagonal η block D = a0 + a1(α + βλ) + λ and the coupling
//! σ C with σ = a0 + a1 α; it is solved through the interface's Schur
//! complement Z = S_BB − σ² Σ_c C_cᵀ D_c⁻¹ C_c, banded along the bridge and
//! factored once (LDLᵀ in profile storage).

use std::collections::BTreeSet;

use nalgebra::{DMatrix, DVector};
use railquake_core::newmark::Newmark;

use super::assembly::{Assembled, Equation};
use super::tables::TrackTables;
use super::BridgeModel;
use crate::linalg::{dense_generalized, EigenError, Skyline};

/// How the local basis is cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalOptions {
    /// Fixed-interface modes are kept up to this frequency \[Hz\].
    pub cutoff_hz: f64,
}

impl Default for LocalOptions {
    /// 60 Hz: twice the highest frequency the wheel–rail indicators are
    /// judged on (car-body and wheelset loads up to ≈ 30 Hz); the measured
    /// effect of the cutoff is in docs/local-basis.md.
    fn default() -> Self {
        Self { cutoff_hz: 60.0 }
    }
}

/// Why a local basis could not be built.
#[derive(Debug, thiserror::Error)]
pub enum LocalBasisError {
    /// A component's interior stiffness is singular (a component not held by
    /// any interface or support).
    #[error("component {component} ({kind}) is not held by the interface: its interior stiffness is singular")]
    Unsupported {
        /// Component index.
        component: usize,
        /// What the component is.
        kind: &'static str,
    },
    /// The bridge has no interface: nothing for the components to share.
    #[error("the bridge has no interface DOFs (no pier tops, no bearing releases): a local basis needs them")]
    NoInterface,
    /// The fixed-interface eigen-solve failed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
    /// The Newmark interface matrix is not positive definite.
    #[error("the interface matrix of the Newmark step is not positive definite at interface DOF {dof} (pivot {pivot:e})")]
    NotPositiveDefinite {
        /// Interface DOF.
        dof: usize,
        /// The pivot.
        pivot: f64,
    },
}

/// One component: a girder unit or a pier, with its interface.
#[derive(Clone, Debug)]
pub struct Component {
    /// What it is ("girder" or "pier").
    pub kind: &'static str,
    /// Its interior equation DOFs.
    pub interior: Vec<usize>,
    /// The interface DOFs it touches (indices into [`LocalBasis::interface`]).
    pub boundary: Vec<usize>,
    /// Fixed-interface eigenvalues λ = ω² kept \[rad²/s²\].
    pub lambda: Vec<f64>,
    /// Fixed-interface modes Φ (interior × kept), mass-normalised.
    pub modes: DMatrix<f64>,
    /// Constraint modes Ψ (interior × boundary).
    pub constraint: DMatrix<f64>,
    /// Mass coupling C = Φᵀ(M_II Ψ + M_IB) (kept × boundary).
    pub coupling: DMatrix<f64>,
    /// Index of its first mode among the reduced coordinates.
    pub first_mode: usize,
}

/// Where an equation DOF lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Owner {
    Interior { component: usize, position: usize },
    Interface(usize),
}

/// The span-local basis of a bridge.
#[derive(Clone, Debug)]
pub struct LocalBasis {
    /// Components, girders and piers.
    pub components: Vec<Component>,
    /// Interface DOFs (equation indices), in the order of the reduced
    /// coordinates after the modes.
    pub interface: Vec<usize>,
    /// Condensed interface stiffness K̄ (profile over the interface).
    pub k_bar: Skyline,
    /// Condensed interface mass M̄ (same profile).
    pub m_bar: Skyline,
    /// Ground loads Γ̂_d (d = x, y, z) per reduced coordinate \[kg\].
    pub gamma: Vec<[f64; 3]>,
    /// Rayleigh coefficients α \[1/s\], β \[s\].
    pub rayleigh: (f64, f64),
    owner: Vec<Owner>,
}

/// The Newmark step's factored matrix for one dt.
#[derive(Clone, Debug)]
pub struct NewmarkFactor {
    /// Time step \[s\].
    pub dt: f64,
    /// Diagonal D of the modes' block.
    pub d_eta: Vec<f64>,
    /// σ = a0 + a1 α, the scale of the mass coupling in S.
    pub sigma: f64,
    /// LDLᵀ of the interface's Schur complement Z (profile of K̄).
    pub schur: Skyline,
}

/// The interface: the bearings' releases and the DOFs of their support
/// nodes (the piers' tops), in equation order.
fn interface_dofs(bridge: &BridgeModel) -> Vec<usize> {
    let asm = &bridge.assembled;
    let support_nodes: BTreeSet<usize> = bridge
        .frame
        .bearings
        .iter()
        .filter_map(|b| b.support_node)
        .collect();
    (0..asm.dofs.count)
        .filter(|e| match asm.dofs.equations[*e] {
            Equation::Release { .. } => true,
            Equation::Node { node, .. } => support_nodes.contains(&node),
        })
        .collect()
}

/// The interior DOFs (those not in `interface`) in connected components:
/// union–find over K's and M's shared profile, each group in equation
/// order, the groups in the order of their first DOF.
fn interior_groups(asm: &Assembled, interface: &[usize]) -> Vec<Vec<usize>> {
    let n = asm.dofs.count;
    let mut on_interface = vec![false; n];
    for e in interface {
        on_interface[*e] = true;
    }
    let interior_dof = |e: usize| !on_interface[e];
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for j in (0..n).filter(|j| interior_dof(*j)) {
        // K and M share one profile: entries left of it are zero.
        for i in asm.k.first(j)..j {
            if interior_dof(i) && (asm.k.get(i, j) != 0.0 || asm.m.get(i, j) != 0.0) {
                let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
                if ri != rj {
                    parent[ri.max(rj)] = ri.min(rj);
                }
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of_root = std::collections::BTreeMap::new();
    for e in (0..n).filter(|e| interior_dof(*e)) {
        let r = root(&mut parent, e);
        let g = *group_of_root.entry(r).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(e);
    }
    groups
}

/// Why a component's fixed-interface modes could not be found.
enum ComponentError {
    /// K_ii is not positive definite (the component is not held by the
    /// interface).
    Unsupported,
    /// The eigensolver failed.
    Eigen(EigenError),
}

impl Component {
    /// A component's Craig–Bampton reduction: its fixed-interface modes up
    /// to ω_cut (K_ii φ = λ M_ii φ), its static constraint modes
    /// Ψ = −K_ii⁻¹ K_ib and their coupling Φᵀ (M_ii Ψ + M_ib). The first
    /// mode's index is left 0 for the caller to place.
    fn fixed_interface(
        asm: &Assembled,
        interface: &[usize],
        (interior, kind): (Vec<usize>, &'static str),
        omega_cut: f64,
    ) -> Result<Self, ComponentError> {
        let boundary: Vec<usize> = (0..interface.len())
            .filter(|b| {
                interior.iter().any(|i| {
                    asm.k.get(*i, interface[*b]) != 0.0 || asm.m.get(*i, interface[*b]) != 0.0
                })
            })
            .collect();
        let b_eq: Vec<usize> = boundary.iter().map(|b| interface[*b]).collect();
        let k_ii = block(&asm.k, &interior, &interior);
        let m_ii = block(&asm.m, &interior, &interior);
        let k_ib = block(&asm.k, &interior, &b_eq);
        let m_ib = block(&asm.m, &interior, &b_eq);
        let chol = k_ii.clone().cholesky().ok_or(ComponentError::Unsupported)?;
        let constraint = -chol.solve(&k_ib);
        let pairs =
            dense_generalized(&k_ii, &m_ii, interior.len()).map_err(ComponentError::Eigen)?;
        let kept = pairs
            .values
            .iter()
            .take_while(|l| l.max(0.0).sqrt() <= omega_cut)
            .count();
        let modes = pairs.vectors.columns(0, kept).into_owned();
        let coupling = modes.transpose() * (&m_ii * &constraint + &m_ib);
        Ok(Self {
            kind,
            interior,
            boundary,
            lambda: pairs.values[..kept].to_vec(),
            modes,
            constraint,
            coupling,
            first_mode: 0,
        })
    }
}

/// The interface's condensed stiffness and mass: K̄ = K_bb + Σ K_biᵀ Ψ and
/// M̄ = M_bb + Σ (Ψᵀ M_ii Ψ + Ψᵀ M_ib + M_biΨ) over the components, on the
/// profile of the pairs coupled directly or through a component.
fn interface_matrices(
    asm: &Assembled,
    interface: &[usize],
    components: &[Component],
) -> (Skyline, Skyline) {
    let nb = interface.len();
    let mut first: Vec<usize> = (0..nb).collect();
    for (j, ej) in interface.iter().enumerate() {
        for (i, ei) in interface.iter().enumerate().take(j) {
            if asm.k.get(*ei, *ej) != 0.0 || asm.m.get(*ei, *ej) != 0.0 {
                first[j] = first[j].min(i);
                break;
            }
        }
    }
    for comp in components {
        if let Some(lo) = comp.boundary.iter().min() {
            for b in &comp.boundary {
                first[*b] = first[*b].min(*lo);
            }
        }
    }
    let mut k_bar = Skyline::with_profile(first);
    let mut m_bar = k_bar.zeros_like();
    for j in 0..nb {
        for i in 0..=j {
            let (kv, mv) = (
                asm.k.get(interface[i], interface[j]),
                asm.m.get(interface[i], interface[j]),
            );
            if kv != 0.0 || mv != 0.0 {
                k_bar.add(i, j, kv);
                m_bar.add(i, j, mv);
            }
        }
    }
    for comp in components {
        let b_eq: Vec<usize> = comp.boundary.iter().map(|b| interface[*b]).collect();
        let k_ib = block(&asm.k, &comp.interior, &b_eq);
        let m_ib = block(&asm.m, &comp.interior, &b_eq);
        let m_ii = block(&asm.m, &comp.interior, &comp.interior);
        let psi = &comp.constraint;
        let dk = k_ib.transpose() * psi;
        let mpsi = &m_ii * psi;
        let dm = psi.transpose() * &mpsi + psi.transpose() * &m_ib + m_ib.transpose() * psi;
        for (a, ba) in comp.boundary.iter().enumerate() {
            for (b, bb) in comp.boundary.iter().enumerate() {
                if ba <= bb {
                    k_bar.add(*ba, *bb, 0.5 * (dk[(a, b)] + dk[(b, a)]));
                    m_bar.add(*ba, *bb, 0.5 * (dm[(a, b)] + dm[(b, a)]));
                }
            }
        }
    }
    (k_bar, m_bar)
}

/// The ground loads in the local coordinates, Γ̂ = Tᵀ b_d for each
/// direction d: the `n_eta` modal rows first, then the interface's.
fn ground_loads(
    bridge: &BridgeModel,
    interface: &[usize],
    components: &[Component],
    n_eta: usize,
) -> Vec<[f64; 3]> {
    let loads: Vec<DVector<f64>> = (0..3).map(|d| bridge.inertia_load(d)).collect();
    let mut gamma = vec![[0.0; 3]; n_eta + interface.len()];
    for (b, e) in interface.iter().enumerate() {
        for d in 0..3 {
            gamma[n_eta + b][d] = loads[d][*e];
        }
    }
    for comp in components {
        for d in 0..3 {
            let b_i = DVector::from_iterator(
                comp.interior.len(),
                comp.interior.iter().map(|e| loads[d][*e]),
            );
            let g_eta = comp.modes.transpose() * &b_i;
            for (k, g) in g_eta.iter().enumerate() {
                gamma[comp.first_mode + k][d] = *g;
            }
            let g_b = comp.constraint.transpose() * &b_i;
            for (k, b) in comp.boundary.iter().enumerate() {
                gamma[n_eta + b][d] += g_b[k];
            }
        }
    }
    gamma
}

/// Dense block of a skyline matrix.
fn block(a: &Skyline, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| a.get(rows[i], cols[j]))
}

impl LocalBasis {
    /// Builds the basis: interface, components, their modes and constraint
    /// modes, the condensed interface matrices and the ground loads.
    pub fn new(bridge: &BridgeModel, opts: LocalOptions) -> Result<Self, LocalBasisError> {
        let asm = &bridge.assembled;
        let n = asm.dofs.count;
        let interface = interface_dofs(bridge);
        if interface.is_empty() {
            return Err(LocalBasisError::NoInterface);
        }
        let mut owner = vec![Owner::Interface(0); n];
        for (b, e) in interface.iter().enumerate() {
            owner[*e] = Owner::Interface(b);
        }
        let girder_nodes: BTreeSet<usize> = bridge
            .frame
            .members
            .iter()
            .filter(|m| matches!(m.kind, super::mesh::MemberKind::Girder(_)))
            .flat_map(|m| m.nodes)
            .collect();
        let omega_cut = 2.0 * std::f64::consts::PI * opts.cutoff_hz;
        let mut components = Vec::new();
        let mut first_mode = 0;
        for (c, interior) in interior_groups(asm, &interface).into_iter().enumerate() {
            for (position, e) in interior.iter().enumerate() {
                owner[*e] = Owner::Interior {
                    component: c,
                    position,
                };
            }
            let kind = match asm.dofs.equations[interior[0]] {
                Equation::Node { node, .. } if girder_nodes.contains(&node) => "girder",
                _ => "pier",
            };
            let comp = Component::fixed_interface(asm, &interface, (interior, kind), omega_cut)
                .map_err(|e| match e {
                    ComponentError::Unsupported => {
                        LocalBasisError::Unsupported { component: c, kind }
                    }
                    ComponentError::Eigen(e) => e.into(),
                })?;
            let comp = Component { first_mode, ..comp };
            first_mode += comp.lambda.len();
            components.push(comp);
        }
        let (k_bar, m_bar) = interface_matrices(asm, &interface, &components);
        let gamma = ground_loads(bridge, &interface, &components, first_mode);
        Ok(Self {
            components,
            interface,
            k_bar,
            m_bar,
            gamma,
            rayleigh: bridge.spec.damping.rayleigh(),
            owner,
        })
    }

    /// Number of modal coordinates η (they come first).
    pub fn mode_count(&self) -> usize {
        self.components.iter().map(|c| c.lambda.len()).sum()
    }

    /// Number of reduced coordinates (modes, then interface DOFs).
    pub fn coordinate_count(&self) -> usize {
        self.mode_count() + self.interface.len()
    }

    /// Component and local mode index of modal coordinate `r`.
    fn mode_owner(&self, r: usize) -> Option<(usize, usize)> {
        self.components.iter().enumerate().find_map(|(c, comp)| {
            (r >= comp.first_mode && r < comp.first_mode + comp.lambda.len())
                .then(|| (c, r - comp.first_mode))
        })
    }

    /// Entry `e` (an equation DOF) of reduced coordinate `r`'s shape T_r.
    pub fn shape_entry(&self, r: usize, e: usize) -> f64 {
        let n_eta = self.mode_count();
        match (self.owner[e], r < n_eta) {
            (
                Owner::Interior {
                    component,
                    position,
                },
                true,
            ) => match self.mode_owner(r) {
                Some((c, k)) if c == component => self.components[c].modes[(position, k)],
                _ => 0.0,
            },
            (
                Owner::Interior {
                    component,
                    position,
                },
                false,
            ) => {
                let comp = &self.components[component];
                comp.boundary
                    .iter()
                    .position(|b| *b == r - n_eta)
                    .map_or(0.0, |k| comp.constraint[(position, k)])
            }
            (Owner::Interface(b), false) => f64::from(u8::from(b == r - n_eta)),
            (Owner::Interface(_), true) => 0.0,
        }
    }

    /// The reduced coordinates whose shapes are nonzero on equation DOFs
    /// `eqs`, ascending.
    pub fn coordinates_touching(&self, eqs: &[usize]) -> Vec<usize> {
        let n_eta = self.mode_count();
        let mut out = BTreeSet::new();
        for e in eqs {
            match self.owner[*e] {
                Owner::Interior { component, .. } => {
                    let comp = &self.components[component];
                    out.extend(comp.first_mode..comp.first_mode + comp.lambda.len());
                    out.extend(comp.boundary.iter().map(|b| n_eta + b));
                }
                Owner::Interface(b) => {
                    out.insert(n_eta + b);
                }
            }
        }
        out.into_iter().collect()
    }

    /// The full equation-DOF vector of reduced coordinates `x`.
    pub fn expand(&self, x: &[f64]) -> DVector<f64> {
        let n = self.owner.len();
        let n_eta = self.mode_count();
        let mut d = DVector::zeros(n);
        for (b, e) in self.interface.iter().enumerate() {
            d[*e] = x[n_eta + b];
        }
        for comp in &self.components {
            let eta = DVector::from_column_slice(
                &x[comp.first_mode..comp.first_mode + comp.lambda.len()],
            );
            let ub = DVector::from_iterator(
                comp.boundary.len(),
                comp.boundary.iter().map(|b| x[n_eta + b]),
            );
            let di = &comp.modes * eta + &comp.constraint * ub;
            for (k, e) in comp.interior.iter().enumerate() {
                d[*e] = di[k];
            }
        }
        d
    }

    /// Dense reduced mass and stiffness M̂, K̂ (for tests and small bridges).
    pub fn dense_matrices(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let (ne, nb) = (self.mode_count(), self.interface.len());
        let n = ne + nb;
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        for comp in &self.components {
            for (a, l) in comp.lambda.iter().enumerate() {
                let r = comp.first_mode + a;
                m[(r, r)] = 1.0;
                k[(r, r)] = *l;
                for (bi, b) in comp.boundary.iter().enumerate() {
                    m[(r, ne + b)] = comp.coupling[(a, bi)];
                    m[(ne + b, r)] = comp.coupling[(a, bi)];
                }
            }
        }
        for i in 0..nb {
            for j in 0..nb {
                m[(ne + i, ne + j)] = self.m_bar.get(i, j);
                k[(ne + i, ne + j)] = self.k_bar.get(i, j);
            }
        }
        (m, k)
    }

    /// The Newmark matrix for time step `dt`, factored.
    pub fn newmark_factor(&self, dt: f64) -> Result<NewmarkFactor, LocalBasisError> {
        let Newmark { a0, a1, .. } = Newmark::new(dt);
        let (alpha, beta) = self.rayleigh;
        let sigma = a0 + a1 * alpha;
        let d_eta: Vec<f64> = self
            .components
            .iter()
            .flat_map(|c| c.lambda.iter())
            .map(|l| a0 + a1 * (alpha + beta * l) + l)
            .collect();
        // S_BB = σ M̄ + (1 + a1β) K̄.
        let mut z = self
            .m_bar
            .plus_scaled((1.0 + a1 * beta) / sigma, &self.k_bar);
        z.scale(sigma);
        for comp in &self.components {
            for (a, _) in comp.lambda.iter().enumerate() {
                let d = d_eta[comp.first_mode + a];
                for (x, bx) in comp.boundary.iter().enumerate() {
                    for (y, by) in comp.boundary.iter().enumerate() {
                        if bx <= by {
                            let v =
                                sigma * sigma * comp.coupling[(a, x)] * comp.coupling[(a, y)] / d;
                            z.add(*bx, *by, -v);
                        }
                    }
                }
            }
        }
        z.factor_spd()
            .map_err(|e| LocalBasisError::NotPositiveDefinite {
                dof: e.column,
                pivot: e.pivot,
            })?;
        Ok(NewmarkFactor {
            dt,
            d_eta,
            sigma,
            schur: z,
        })
    }
}

impl NewmarkFactor {
    /// Solves S x = g in place (g over the reduced coordinates).
    pub fn solve(&self, basis: &LocalBasis, g: &mut [f64]) {
        let ne = basis.mode_count();
        let (eta, iface) = g.split_at_mut(ne);
        let mut y: Vec<f64> = eta.iter().zip(&self.d_eta).map(|(g, d)| g / d).collect();
        for comp in &basis.components {
            for (a, _) in comp.lambda.iter().enumerate() {
                let ya = y[comp.first_mode + a];
                for (x, b) in comp.boundary.iter().enumerate() {
                    iface[*b] -= self.sigma * comp.coupling[(a, x)] * ya;
                }
            }
        }
        self.schur.solve_in_place(iface);
        for comp in &basis.components {
            for (a, _) in comp.lambda.iter().enumerate() {
                let r = comp.first_mode + a;
                let s: f64 = comp
                    .boundary
                    .iter()
                    .enumerate()
                    .map(|(x, b)| comp.coupling[(a, x)] * iface[*b])
                    .sum();
                y[r] -= self.sigma * s / self.d_eta[r];
            }
        }
        eta.copy_from_slice(&y);
    }
}

/// Per girder element: the reduced coordinates that touch it, and the track
/// tables over those (`tables.modes` is the widest list; shorter lists are
/// padded with `None` and zero shapes).
#[derive(Clone, Debug)]
pub struct LocalTables {
    /// Geometry and shape values, `tables.modes` values per station.
    pub tables: TrackTables,
    /// Per segment, the reduced coordinate of each table column.
    pub columns: Vec<Vec<Option<usize>>>,
}

impl BridgeModel {
    /// Track tables of the local basis: for each girder element, the shapes
    /// of the coordinates that touch its two nodes.
    pub fn local_tables(&self, basis: &LocalBasis) -> LocalTables {
        let dofs = &self.assembled.dofs;
        let mut lists = Vec::new();
        for chord in &self.frame.spans {
            for member in &chord.members {
                let eqs: Vec<usize> = self.frame.members[*member]
                    .nodes
                    .iter()
                    .flat_map(|n| dofs.of_node[*n].iter())
                    .flat_map(|combo| combo.iter().map(|(e, _)| *e))
                    .collect();
                lists.push(basis.coordinates_touching(&eqs));
            }
        }
        let width = lists.iter().map(Vec::len).max().unwrap_or(0);
        let tables = self.track_tables_with(width, |span, element, s| {
            let member = self.frame.spans[span].members[element];
            let list = &lists[segment_index(self, span, element)];
            let mut out = Vec::with_capacity(width);
            for r in list {
                let mut g = [0.0; 12];
                for (k, node) in self.frame.members[member].nodes.iter().enumerate() {
                    for comp in 0..6 {
                        g[6 * k + comp] = dofs.of_node[*node][comp]
                            .iter()
                            .map(|(e, c)| c * basis.shape_entry(*r, *e))
                            .sum();
                    }
                }
                out.push(self.track_values(span, member, s, &g));
            }
            out.resize(width, [0.0; 9]);
            out
        });
        let columns = lists
            .into_iter()
            .map(|l| {
                let mut c: Vec<Option<usize>> = l.into_iter().map(Some).collect();
                c.resize(width, None);
                c
            })
            .collect();
        LocalTables { tables, columns }
    }
}

/// Index of element `element` of span `span` among all girder elements.
fn segment_index(bridge: &BridgeModel, span: usize, element: usize) -> usize {
    bridge.frame.spans[..span]
        .iter()
        .map(|c| c.members.len())
        .sum::<usize>()
        + element
}

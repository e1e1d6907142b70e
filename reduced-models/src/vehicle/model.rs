//! Assembly of a multibody vehicle into partitioned matrices (docs/full-order-model.md).
//!
//! Every body gets six coordinates [u; θ] at its reference point (its CG, or
//! for a track-following body the contact reference point at rail level
//! below the CG). Springs add Bᵀ k B with B the relative motion of the two
//! attachment points (small rotations, [`crate::kinematics::point_map`]);
//! bodies add their rigid-body mass about the reference point. The free DOFs
//! (active DOFs of free bodies) and the prescribed DOFs (Y, Z, Θ of each
//! track-following body) are then picked out; all other coordinates are held
//! at zero.
//!
//! Statics on rigid track: K_vv x_s = F_v (gravity and applied forces), and the
//! static rail reaction on the track bodies W = K_wv x_s − F_w, so that in
//! motion about x_s the rail reaction is R_w = M_w(ü_w + r a_g) + K_wv x +
//! K_ww u_w + C_wv ẋ + C_ww u̇_w + W (docs/engine.md).

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::spec::{Dof, Follows, OutputSpec, VehicleSpec};
use crate::kinematics::{point_map, rigid_mass};
use crate::GRAVITY;

/// A vehicle description that cannot be assembled.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("vehicle {vehicle}: {reason}")]
pub struct VehicleError {
    /// Vehicle name.
    pub vehicle: String,
    /// What is wrong.
    pub reason: String,
}

/// Matrices of one vehicle type.
#[derive(Clone, Debug)]
pub struct VehicleModel {
    /// The description.
    pub spec: VehicleSpec,
    /// Free DOFs as (body index, DOF).
    pub free: Vec<(usize, Dof)>,
    /// Track-following bodies, in description order.
    pub track_bodies: Vec<usize>,
    /// M_vv.
    pub m_vv: DMatrix<f64>,
    /// C_vv.
    pub c_vv: DMatrix<f64>,
    /// K_vv.
    pub k_vv: DMatrix<f64>,
    /// M_ww (3 per track body: Y, Z, Θ).
    pub m_ww: DMatrix<f64>,
    /// C_ww.
    pub c_ww: DMatrix<f64>,
    /// K_ww.
    pub k_ww: DMatrix<f64>,
    /// C_vw.
    pub c_vw: DMatrix<f64>,
    /// K_vw.
    pub k_vw: DMatrix<f64>,
    /// Ground-translation influence on the free DOFs (columns x, y, z).
    pub ground_influence: DMatrix<f64>,
    /// Static displacement of the free DOFs on rigid track.
    pub static_displacement: DVector<f64>,
    /// Static rail reaction (H, N, M_θ) on each track body \[N, N, N·m\].
    pub static_loads: Vec<[f64; 3]>,
    /// Car-body output points: name, lateral and vertical rows over the free DOFs.
    pub outputs: Vec<(String, DVector<f64>, DVector<f64>)>,
}

fn err(spec: &VehicleSpec, reason: impl Into<String>) -> VehicleError {
    VehicleError {
        vehicle: spec.name.clone(),
        reason: reason.into(),
    }
}

/// The sub-matrix of `m` at `rows` × `cols`.
fn pick(m: &DMatrix<f64>, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |r, c| m[(rows[r], cols[c])])
}

fn finite_non_negative(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite() && *v >= 0.0)
}

impl VehicleModel {
    /// Parses and assembles a TOML description.
    pub fn from_toml(text: &str) -> Result<Self, VehicleError> {
        let spec: VehicleSpec = toml::from_str(text).map_err(|e| VehicleError {
            vehicle: "(toml)".into(),
            reason: e.to_string(),
        })?;
        Self::new(spec)
    }

    /// Reference point of body `b`: its CG, or the rail-level point below it.
    fn reference_point(spec: &VehicleSpec, b: usize) -> Vector3<f64> {
        let body = &spec.bodies[b];
        let cg = Vector3::from(body.cg);
        match body.follows {
            Follows::Free => cg,
            Follows::Track => Vector3::new(cg.x, 0.0, 0.0),
        }
    }

    fn validate(spec: &VehicleSpec) -> Result<HashMap<&str, usize>, VehicleError> {
        if spec.name.is_empty() || spec.name.len() > 31 {
            return Err(err(spec, "name must be 1 to 31 bytes"));
        }
        if !(spec.length.is_finite() && spec.length > 0.0) {
            return Err(err(spec, "length must be positive"));
        }
        if !finite_non_negative(&[spec.wheel_radius])
            || spec.contact_half_spacing.is_nan()
            || spec.contact_half_spacing <= 0.0
        {
            return Err(err(
                spec,
                "wheel_radius must be ≥ 0 and contact_half_spacing > 0",
            ));
        }
        let mut index = HashMap::new();
        for (i, b) in spec.bodies.iter().enumerate() {
            if index.insert(b.name.as_str(), i).is_some() {
                return Err(err(spec, format!("body name {} used twice", b.name)));
            }
            if !finite_non_negative(&[b.mass]) || !finite_non_negative(&b.inertia) {
                return Err(err(
                    spec,
                    format!("body {}: mass and inertia must be ≥ 0", b.name),
                ));
            }
            if b.follows == Follows::Free && b.mass == 0.0 && !b.dofs.is_empty() {
                return Err(err(
                    spec,
                    format!("body {}: a free body needs mass", b.name),
                ));
            }
        }
        for s in &spec.springs {
            for name in &s.between {
                if !index.contains_key(name.as_str()) {
                    return Err(err(spec, format!("spring {}: unknown body {name}", s.name)));
                }
            }
            let all = [
                s.stiffness,
                s.damping,
                s.rotational_stiffness,
                s.rotational_damping,
            ]
            .concat();
            if !finite_non_negative(&all) || s.at.is_empty() {
                return Err(err(
                    spec,
                    format!("spring {}: needs attachment points and values ≥ 0", s.name),
                ));
            }
        }
        for o in &spec.outputs {
            match index.get(o.body.as_str()) {
                Some(&b) if spec.bodies[b].follows == Follows::Free => {}
                _ => {
                    return Err(err(
                        spec,
                        format!("output {}: body {} is not a free body", o.name, o.body),
                    ))
                }
            }
        }
        Ok(index)
    }

    /// Mass and stiffness over the free DOFs of a description, without the
    /// partition into track DOFs or the statics: for a vehicle in which
    /// nothing follows the track (a free-floating multibody system).
    pub fn free_dof_matrices(
        spec: &VehicleSpec,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), VehicleError> {
        let index = Self::validate(spec)?;
        let (m6, k6, _, _) = Self::body_matrices(spec, &index);
        let vi: Vec<usize> = Self::free_dofs(spec)
            .iter()
            .map(|(b, d)| 6 * b + d.index())
            .collect();
        Ok((pick(&m6, &vi, &vi), pick(&k6, &vi, &vi)))
    }

    /// Free DOFs: the active DOFs of free bodies, in body order.
    fn free_dofs(spec: &VehicleSpec) -> Vec<(usize, Dof)> {
        let mut free = Vec::new();
        for (b, body) in spec.bodies.iter().enumerate() {
            if body.follows == Follows::Free {
                let mut dofs = body.dofs.clone();
                dofs.sort();
                dofs.dedup();
                free.extend(dofs.into_iter().map(|d| (b, d)));
            }
        }
        free
    }

    /// M, K, C over six coordinates per body, and the generalized gravity and
    /// applied forces.
    #[allow(clippy::type_complexity)]
    fn body_matrices(
        spec: &VehicleSpec,
        index: &HashMap<&str, usize>,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
        let n6 = 6 * spec.bodies.len();
        let mut m6 = DMatrix::<f64>::zeros(n6, n6);
        let mut k6 = DMatrix::<f64>::zeros(n6, n6);
        let mut c6 = DMatrix::<f64>::zeros(n6, n6);
        let mut f6 = DVector::<f64>::zeros(n6);
        for (b, body) in spec.bodies.iter().enumerate() {
            let o = Self::reference_point(spec, b);
            let c = Vector3::from(body.cg) - o;
            let i = Matrix3::from_diagonal(&Vector3::from(body.inertia));
            m6.view_mut((6 * b, 6 * b), (6, 6))
                .copy_from(&rigid_mass(body.mass, i, c));
            let force =
                Vector3::new(0.0, 0.0, -body.mass * GRAVITY) + Vector3::from(body.applied_force);
            f6.rows_mut(6 * b, 3).copy_from(&force);
            f6.rows_mut(6 * b + 3, 3).copy_from(&c.cross(&force));
        }
        for s in &spec.springs {
            let (a, b) = (index[s.between[0].as_str()], index[s.between[1].as_str()]);
            let k = [s.stiffness, s.rotational_stiffness].concat();
            let c = [s.damping, s.rotational_damping].concat();
            for p in &s.at {
                let p = Vector3::from(*p);
                let mut bm = DMatrix::<f64>::zeros(6, n6);
                let ga = point_map(p - Self::reference_point(spec, a));
                let gb = point_map(p - Self::reference_point(spec, b));
                for r in 0..3 {
                    for col in 0..6 {
                        bm[(r, 6 * a + col)] -= ga[(r, col)];
                        bm[(r, 6 * b + col)] += gb[(r, col)];
                    }
                    bm[(3 + r, 6 * a + 3 + r)] -= 1.0;
                    bm[(3 + r, 6 * b + 3 + r)] += 1.0;
                }
                let kd = DMatrix::from_diagonal(&DVector::from_column_slice(&k));
                let cd = DMatrix::from_diagonal(&DVector::from_column_slice(&c));
                k6 += bm.transpose() * kd * &bm;
                c6 += bm.transpose() * cd * &bm;
            }
        }
        (m6, k6, c6, f6)
    }

    /// Assembles a description whose track-following bodies carry it.
    pub fn new(spec: VehicleSpec) -> Result<Self, VehicleError> {
        let index = Self::validate(&spec)?;
        let track_bodies: Vec<usize> = (0..spec.bodies.len())
            .filter(|&b| spec.bodies[b].follows == Follows::Track)
            .collect();
        if track_bodies.is_empty() {
            return Err(err(
                &spec,
                "needs at least one body with follows = \"track\"",
            ));
        }
        let (m6, k6, c6, f6) = Self::body_matrices(&spec, &index);
        let free = Self::free_dofs(&spec);
        let vi: Vec<usize> = free.iter().map(|(b, d)| 6 * b + d.index()).collect();
        let wi: Vec<usize> = track_bodies
            .iter()
            .flat_map(|b| [Dof::Y, Dof::Z, Dof::Roll].map(|d| 6 * b + d.index()))
            .collect();
        let k_vv = pick(&k6, &vi, &vi);
        let f_v = DVector::from_iterator(vi.len(), vi.iter().map(|&i| f6[i]));
        let f_w = DVector::from_iterator(wi.len(), wi.iter().map(|&i| f6[i]));
        let k_wv = pick(&k6, &wi, &vi);
        let static_displacement = if vi.is_empty() {
            DVector::zeros(0)
        } else {
            k_vv.clone()
                .lu()
                .solve(&f_v)
                .filter(|x| x.iter().all(|v| v.is_finite()))
                .ok_or_else(|| {
                    err(
                        &spec,
                        "K_vv is singular on rigid track: some free DOF has no spring to the track",
                    )
                })?
        };
        let w = &k_wv * &static_displacement - f_w;
        let static_loads = (0..track_bodies.len())
            .map(|t| [w[3 * t], w[3 * t + 1], w[3 * t + 2]])
            .collect();
        let ground_influence =
            DMatrix::from_fn(
                vi.len(),
                3,
                |r, d| if free[r].1.index() == d { 1.0 } else { 0.0 },
            );
        // Without named points, the car body's centre of gravity: the
        // heaviest free body's (every vehicle reports car-body accelerations,
        // so the comfort limits are never silently 0).
        let default_point: Vec<OutputSpec> = if spec.outputs.is_empty() {
            spec.bodies
                .iter()
                .filter(|b| b.follows == Follows::Free)
                .max_by(|a, b| a.mass.total_cmp(&b.mass))
                .map(|b| OutputSpec {
                    name: format!("{}_cg", b.name),
                    body: b.name.clone(),
                    at: b.cg,
                })
                .into_iter()
                .collect()
        } else {
            Vec::new()
        };
        let outputs = spec
            .outputs
            .iter()
            .chain(&default_point)
            .map(|o| {
                let b = index[o.body.as_str()];
                let g = point_map(Vector3::from(o.at) - Self::reference_point(&spec, b));
                let row = |r: usize| {
                    DVector::from_iterator(
                        free.len(),
                        free.iter()
                            .map(|(fb, d)| if *fb == b { g[(r, d.index())] } else { 0.0 }),
                    )
                };
                (o.name.clone(), row(1), row(2))
            })
            .collect();
        Ok(Self {
            m_vv: pick(&m6, &vi, &vi),
            c_vv: pick(&c6, &vi, &vi),
            k_vv,
            m_ww: pick(&m6, &wi, &wi),
            c_ww: pick(&c6, &wi, &wi),
            k_ww: pick(&k6, &wi, &wi),
            c_vw: pick(&c6, &vi, &wi),
            k_vw: pick(&k6, &vi, &wi),
            ground_influence,
            static_displacement,
            static_loads,
            outputs,
            free,
            track_bodies,
            spec,
        })
    }

    /// Total mass \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.spec.bodies.iter().map(|b| b.mass).sum()
    }

    /// Distance of track body `t` behind the vehicle's front \[m\].
    pub fn track_offset(&self, t: usize) -> f64 {
        0.5 * self.spec.length - self.spec.bodies[self.track_bodies[t]].cg[0]
    }

    /// Name of a free DOF, "body.dof".
    pub fn dof_name(&self, i: usize) -> String {
        let (b, d) = self.free[i];
        format!("{}.{}", self.spec.bodies[b].name, d.name())
    }
}

//! Vehicles of the full-order model, read from the same package records the
//! core uses, but integrated directly (no condensation onto the wheelsets):
//! an independent implementation of the engine's vehicle equations (docs/engine.md).
//!
//! Free DOFs x (nf), wheelset DOFs u = \[Y, Z, Θ\] per track body (3nt):
//!   M_v ẍ + C_vv ẋ + K_vv x = −M_v r_v ã − C_vw u̇ − K_vw u,
//!   R = M_ww (ü + r_w ã) + K_vwᵀ x + K_ww u + C_vwᵀ ẋ + C_ww u̇ + W,
//! with ã the car's ground acceleration plus the unbalanced lateral
//! acceleration, r_w ã = (ã_y, ã_z, 0) per wheelset. Newmark average
//! acceleration at t_n+1: K̂_v x₁ = M_v(a0 x + a2 ẋ + ẍ − r_v ã) + C_vv(a1 x + ẋ)
//! − K_vw u₁ − C_vw u̇₁ with K̂_v = K_vv + a1 C_vv + a0 M_v (factored once).

use nalgebra::{DMatrix, DVector};
use railquake_core::indicators::WheelsetStatics;
use railquake_core::newmark::Newmark;
use railquake_core::package::format::VehicleBlock;
use railquake_core::package::VehicleView;

/// One vehicle type's matrices.
#[derive(Clone, Debug)]
pub struct VehicleType {
    /// Type name.
    pub name: String,
    /// Free DOFs.
    pub nf: usize,
    /// Track bodies (wheelsets or contact points).
    pub nt: usize,
    /// Car length \[m\].
    pub length: f64,
    /// Contact half-spacing b \[m\].
    pub b: f64,
    /// Wheel radius \[m\].
    pub wheel_radius: f64,
    /// Track body offsets behind the car front \[m\].
    pub offsets: Vec<f64>,
    /// Per-wheelset statics for the indicators.
    pub statics_w: Vec<WheelsetStatics>,
    pub(super) mvv: DMatrix<f64>,
    pub(super) cvv: DMatrix<f64>,
    pub(super) kvv: DMatrix<f64>,
    pub(super) kvw: DMatrix<f64>,
    pub(super) cvw: DMatrix<f64>,
    pub(super) mww: DMatrix<f64>,
    pub(super) kww: DMatrix<f64>,
    pub(super) cww: DMatrix<f64>,
    pub(super) ground: DMatrix<f64>,
    pub(super) statics: DVector<f64>,
    /// Car-body output rows (lateral, vertical per point) over ẍ.
    pub carbody_rows: DMatrix<f64>,
    k_hat: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    nm: Newmark,
}

/// A car's state.
#[derive(Clone, Debug)]
pub struct CarState {
    /// Index of its type.
    pub ty: usize,
    /// Distance of its front behind the train head \[m\].
    pub front: f64,
    /// Free DOFs at t_n.
    pub x: DVector<f64>,
    /// ẋ at t_n.
    pub v: DVector<f64>,
    /// ẍ at t_n.
    pub acc: DVector<f64>,
    /// Candidate x₁, ẋ₁, ẍ₁ of the current step.
    pub next: [DVector<f64>; 3],
    /// Rail forces of the current step (3nt).
    pub r: DVector<f64>,
}

impl VehicleType {
    /// Reads a vehicle record; `None` if K̂_v is not positive definite.
    pub fn new(view: &VehicleView<'_>, dt: f64) -> Option<Self> {
        let nm = Newmark::new(dt);
        let Newmark { a0, a1, .. } = nm;
        let l = view.layout();
        let (nf, nt) = (l.nf, l.nt);
        let nw = 3 * nt;
        let block = |b: VehicleBlock, rows: usize, cols: usize| {
            DMatrix::from_fn(rows, cols, |r, c| view.entry(b, r, c).unwrap_or(0.0))
        };
        let (mvv, cvv, kvv) = (
            block(VehicleBlock::Mvv, nf, nf),
            block(VehicleBlock::Cvv, nf, nf),
            block(VehicleBlock::Kvv, nf, nf),
        );
        let k_hat = nalgebra::Cholesky::new(&kvv + &cvv * a1 + &mvv * a0)?;
        let b = view.contact_half_spacing();
        let statics = DVector::from_fn(nw, |i, _| {
            view.value(VehicleBlock::StaticLoads, i).unwrap_or(0.0)
        });
        Some(Self {
            name: view.name().to_string(),
            nf,
            nt,
            length: view.length(),
            b,
            wheel_radius: view.wheel_radius(),
            offsets: (0..nt)
                .map(|t| view.value(VehicleBlock::TrackOffsets, t).unwrap_or(0.0))
                .collect(),
            statics_w: (0..nt)
                .map(|t| WheelsetStatics::new(statics[3 * t + 1], b))
                .collect(),
            mvv,
            cvv,
            kvv,
            kvw: block(VehicleBlock::Kvw, nf, nw),
            cvw: block(VehicleBlock::Cvw, nf, nw),
            mww: block(VehicleBlock::Mww, nw, nw),
            kww: block(VehicleBlock::Kww, nw, nw),
            cww: block(VehicleBlock::Cww, nw, nw),
            ground: block(VehicleBlock::GroundInfluence, nf, 3),
            statics,
            carbody_rows: block(VehicleBlock::CarbodyRows, 2 * l.np, nf),
            k_hat,
            nm,
        })
    }

    /// A car of this type at rest.
    pub fn car(&self, ty: usize, front: f64) -> CarState {
        let zero = DVector::zeros(self.nf);
        CarState {
            ty,
            front,
            x: zero.clone(),
            v: zero.clone(),
            acc: zero.clone(),
            next: [zero.clone(), zero.clone(), zero],
            r: self.statics.clone(),
        }
    }

    /// The car's candidate state at t_n+1 and its rail forces for wheelset
    /// motion (u, u̇, ü) at t_n+1 and ground acceleration `acc` (x, y, z).
    pub fn step(&self, car: &mut CarState, u: &[DVector<f64>; 3], acc: [f64; 3]) {
        let Newmark { a0, a1, a2, .. } = self.nm;
        let g = DVector::from_column_slice(&acc);
        let inertia = &car.x * a0 + &car.v * a2 + &car.acc - &self.ground * &g;
        let damping = &car.x * a1 + &car.v;
        let rhs = &self.mvv * inertia + &self.cvv * damping - &self.kvw * &u[0] - &self.cvw * &u[1];
        let x1 = self.k_hat.solve(&rhs);
        let v1 = (&x1 - &car.x) * a1 - &car.v;
        let acc1 = (&x1 - &car.x) * a0 - &car.v * a2 - &car.acc;
        let mut rw = DVector::zeros(3 * self.nt);
        for j in 0..self.nt {
            rw[3 * j] = acc[1];
            rw[3 * j + 1] = acc[2];
        }
        car.r = &self.mww * (&u[2] + rw)
            + self.kvw.tr_mul(&x1)
            + &self.kww * &u[0]
            + self.cvw.tr_mul(&v1)
            + &self.cww * &u[1]
            + &self.statics;
        car.next = [x1, v1, acc1];
    }

    /// Makes the candidate the state at t_n+1.
    pub fn commit(car: &mut CarState) {
        let [x, v, a] = car.next.clone();
        car.x = x;
        car.v = v;
        car.acc = a;
    }
}

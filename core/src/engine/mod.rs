//! The reduced-order train–bridge engine (DESIGN §3.3–3.6).
//!
//! State: bridge modal coordinates q (mass-normalised modes, displacements
//! relative to the moving ground and to the bridge's own-weight equilibrium)
//! and, per car, its free DOFs x relative to static equilibrium on rigid
//! track. Each ground sample advances the state to its time in steps of dt,
//! the excitation interpolated linearly between samples.
//!
//! Equations (DESIGN §3.4), with u_w = [Y, Z, Θ] of each wheelset linked to the
//! deck (§3.3) and ã = a_g + a_u ŷ (a_u = V²κ − g Δh/(2B₀), the unbalanced
//! lateral acceleration of the curve, on every vehicle body):
//!   vehicle:  M_v ẍ + C_vv ẋ + K_vv x + C_vw u̇ + K_vw u = −M_v r_v ã
//!   rail:     R_w = M_w(ü_w + r_w ã) + K_wv x + K_ww u_w + C_wv ẋ + C_ww u̇_w + W_w
//!   bridge:   q̈ + 2ζω q̇ + ω² q = −Γ a_g − Σ_w Φ_wᵀ R_w
//! integrated by Newmark's average acceleration (β = 1/4, γ = 1/2) with all
//! matrices at t_n+1.
//!
//! Solution of each step: the vehicles' effective matrices
//! K̂ = K_vv + (2/dt) C_vv + (4/dt²) M_v are constant and factored once; the
//! bridge is diagonal; they couple through rank-3 wheelset terms. The step is
//! solved by a fixed-point iteration on q_n+1: for a trial q the wheelset
//! kinematics follow, each car is solved exactly with its factor, the rail
//! forces give the bridge residual, and q is corrected by the residual divided
//! by the bridge's diagonal plus the wheelsets' inertia on it. The coupling
//! is weak (a wheelset adds a few per cent to a mode's mass), so the
//! iteration contracts by about that factor each pass; it stops when the
//! correction falls below `coupling_tolerance` × |q|, and the accepted q is
//! the one the vehicles were last solved with, so state and forces agree.

mod config;
pub mod wheelset;

pub use config::{EngineConfig, EngineError, InputError};

use crate::advisory::{Advisory, AdvisoryMachine, Assessment, Reasons};
use crate::indicators::{wheelset_indicators, WheelsetIndicators, WheelsetStatics};
use crate::linalg::Cholesky;
use crate::package::format::capacity::{MAX_MODES, MAX_TRACK_BODIES};
use crate::package::format::VehicleBlock;
use crate::package::{ModelPackage, TrackInput, VehicleView};
use crate::triggers::GroundTriggers;
use wheelset::TablePosition;

/// Free DOFs of one vehicle type the engine holds (the package allows more;
/// such a type is refused as too large).
pub const MAX_FREE_DOFS: usize = 24;
const MAX_N: usize = MAX_FREE_DOFS;
const MAX_POINTS: usize = crate::package::format::capacity::MAX_CARBODY_POINTS;

/// Cars an engine holds.
pub const MAX_CARS: usize = 16;
/// Distinct vehicle types in one consist.
pub const MAX_TYPES: usize = 3;
/// Wheelsets of one consist.
pub const MAX_WHEELSETS: usize = MAX_CARS * MAX_TRACK_BODIES;
const MAX_W: usize = 3 * MAX_TRACK_BODIES;
/// Standard gravity \[m/s²\].
const G: f64 = 9.80665;
/// Steps between refreshes of the coupled iteration's preconditioner (it
/// only sets the convergence rate, never the converged state; it is also
/// refreshed whenever a wheelset enters or leaves the bridge).
const PRECONDITIONER_REFRESH: u64 = 16;
/// Half the distance between rail centres B₀ \[m\] (2B₀ = 1.5 m).
const HALF_RAIL_CENTRES: f64 = 0.75;

/// Train motion: head position s_head(t) = s₀ + V₀ (t − t₀) + ½ A (t − t₀)².
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrainState {
    /// Time of the state \[s\].
    pub t: f64,
    /// Head position on the track (s from the start of the bridge) \[m\].
    pub s_head: f64,
    /// Speed \[m/s\] (≥ 0).
    pub speed: f64,
    /// Acceleration \[m/s²\] (negative when braking).
    pub acceleration: f64,
}

impl TrainState {
    /// Head position, speed and acceleration at time t; a braking train stops
    /// and stays stopped.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let dt = t - self.t;
        let a = self.acceleration;
        if a < 0.0 && self.speed + a * dt <= 0.0 {
            let stop = -self.speed / a;
            return (self.s_head + 0.5 * self.speed * stop, 0.0, 0.0);
        }
        (
            self.s_head + self.speed * dt + 0.5 * a * dt * dt,
            self.speed + a * dt,
            a,
        )
    }
}

/// A dense matrix over the track DOFs of one vehicle type.
type TrackMatrix = [[f64; MAX_W]; MAX_W];
/// A dense matrix over the free DOFs of one vehicle type.
type FreeMatrix = [[f64; MAX_N]; MAX_N];
/// A dense free × track matrix.
type CouplingMatrix = [[f64; MAX_W]; MAX_N];

/// The rows of a fixed-capacity matrix without their exact zeros.
#[derive(Clone, Debug)]
struct SparseRows<const C: usize, const R: usize> {
    values: [[f64; C]; R],
    cols: [[u8; C]; R],
    lens: [u8; R],
}

impl<const C: usize, const R: usize> SparseRows<C, R> {
    /// Keeps the nonzero entries of each row (C ≤ 256).
    fn from_dense(dense: &[[f64; C]; R]) -> Self {
        let mut out = Self {
            values: [[0.0; C]; R],
            cols: [[0; C]; R],
            lens: [0; R],
        };
        for (((row, vals), cols), len) in dense
            .iter()
            .zip(out.values.iter_mut())
            .zip(out.cols.iter_mut())
            .zip(out.lens.iter_mut())
        {
            let mut k = 0;
            for (c, v) in row.iter().enumerate() {
                if *v != 0.0 {
                    if let (Some(slot), Some(col), Ok(index)) =
                        (vals.get_mut(k), cols.get_mut(k), u8::try_from(c))
                    {
                        *slot = *v;
                        *col = index;
                        k += 1;
                    }
                }
            }
            *len = u8::try_from(k).unwrap_or(u8::MAX);
        }
        out
    }

    /// y += A x over the first `y.len()` rows.
    fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for ((vals, (cols, len)), yi) in self
            .values
            .iter()
            .zip(self.cols.iter().zip(self.lens.iter()))
            .zip(y.iter_mut())
        {
            let mut s = 0.0;
            for (v, c) in vals.iter().zip(cols.iter()).take(usize::from(*len)) {
                s += v * x.get(usize::from(*c)).copied().unwrap_or(0.0);
            }
            *yi += s;
        }
    }
}

/// Entry (i, k) of a fixed-size matrix, 0 outside it.
fn entry<const C: usize>(m: &[[f64; C]], i: usize, k: usize) -> f64 {
    m.get(i).and_then(|r| r.get(k)).copied().unwrap_or(0.0)
}

/// The transpose of a fixed-size matrix.
fn transposed<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> [[f64; R]; C] {
    core::array::from_fn(|j| core::array::from_fn(|i| entry(m, i, j)))
}

/// y += A x with A given by fixed-length columns (`cols[j]` is column j):
/// whole-column axpys, which vectorise without remainders.
fn columns_mul_add<const R: usize>(cols: &[[f64; R]], x: &[f64], y: &mut [f64; R]) {
    let mut acc = [0.0f64; R];
    for (col, xj) in cols.iter().zip(x) {
        for (a, c) in acc.iter_mut().zip(col) {
            *a += c * xj;
        }
    }
    for (yi, a) in y.iter_mut().zip(acc) {
        *yi += a;
    }
}

/// A matrix block given by its entries, and its used width.
type Block<'f> = (&'f dyn Fn(usize, usize) -> f64, usize);

/// Rows of blocks laid side by side, each block packed to its used width:
/// row i of the result is [b₀(i, 0..w₀), b₁(i, 0..w₁), …].
fn side_by_side<const C: usize, const R: usize>(
    rows: usize,
    blocks: &[Block<'_>],
) -> [[f64; C]; R] {
    let mut out = [[0.0; C]; R];
    for (i, row) in out.iter_mut().enumerate().take(rows) {
        let mut at = 0;
        for (block, width) in blocks {
            for k in 0..*width {
                if let Some(slot) = row.get_mut(at + k) {
                    *slot = block(i, k);
                }
            }
            at += width;
        }
    }
    out
}

/// Concatenates slices into a fixed-size vector (the layout of
/// [`side_by_side`]); returns it with its used length.
fn stacked<const C: usize>(parts: &[&[f64]]) -> ([f64; C], usize) {
    let mut out = [0.0; C];
    let mut at = 0;
    for part in parts {
        for v in part.iter() {
            if let Some(slot) = out.get_mut(at) {
                *slot = *v;
            }
            at += 1;
        }
    }
    (out, at.min(C))
}

/// One vehicle type of the consist: its factored effective matrix, and the
/// vehicle condensed onto its wheelsets. With S_u = K̂⁻¹ K_vw, S_d = K̂⁻¹ C_vw
/// and B = K_wv + (2/dt) C_wv, the rail force of a step is
/// R = R₀ + A_u u + A_d u̇ + M_ww ü with A_u = K_ww − B S_u, A_d = C_ww − B S_d
/// and R₀ from the state at t_n (see `prepare_car`): constant matrices, so
/// the coupled iteration never solves a vehicle.
#[derive(Clone, Debug)]
struct TypeData<'a> {
    view: VehicleView<'a>,
    nf: usize,
    nt: usize,
    /// Contact half-spacing b \[m\].
    b: f64,
    statics_w: [WheelsetStatics; MAX_TRACK_BODIES],
    offsets: [f64; MAX_TRACK_BODIES],
    /// [K̂⁻¹M_v | K̂⁻¹C_vv] (nf × 2nf): x_g from [a0x + a2ẋ + ẍ − r ã; a1x + ẋ].
    /// Stored by columns (`xg_cols[j]` is column j, zero past nf) so that
    /// x_g accumulates as whole-column axpys of fixed length.
    xg_cols: [[f64; MAX_N]; 2 * MAX_N],
    /// [M_ww | K_wv | C_wv] (3nt × (3nt + 2nf)): R₀ − W from [r_w ã; x_g; a1(x_g − x) − ẋ].
    /// Mostly zeros (a wheelset's rows reach only its own bogie), so kept sparse.
    r0_map: SparseRows<{ MAX_W + 2 * MAX_N }, MAX_W>,
    /// [A_u | A_d | M_ww] (3nt × 9nt): R − R₀ from [u; u̇; ü] (the M_ww third
    /// is block-diagonal, hence sparse rows).
    force_map: SparseRows<{ 3 * MAX_W }, MAX_W>,
    /// M_ww (for the coupled iteration's preconditioner).
    mww: TrackMatrix,
    /// [S_u | S_d] (nf × 6nt) by columns: x_g − x₁ from [u; u̇].
    finish_cols: [[f64; MAX_N]; 2 * MAX_W],
    /// Ground influence r_v (x, y, z) of each free DOF.
    ground: [[f64; 3]; MAX_N],
    /// Static rail reactions W.
    statics: [f64; MAX_W],
    /// Car-body output rows (lateral, vertical per point) over the free DOFs.
    rows: [[f64; MAX_N]; 2 * MAX_POINTS],
    points: usize,
}

/// State of one car.
#[derive(Clone, Copy, Debug)]
struct Car {
    ty: usize,
    /// Index of its first wheelset in the train.
    first_ws: usize,
    front: f64,
    length: f64,
    /// State at t_n.
    x: [f64; MAX_N],
    xd: [f64; MAX_N],
    xdd: [f64; MAX_N],
    /// Candidate at t_n+1.
    x1: [f64; MAX_N],
    xd1: [f64; MAX_N],
    xdd1: [f64; MAX_N],
    /// K̂⁻¹ times the part of the vehicle right-hand side that does not
    /// depend on u: the car's response on rigid track this step.
    x_g: [f64; MAX_N],
    /// R₀: the rail force of this step for u = u̇ = ü = 0.
    r_const: [f64; MAX_W],
    /// Wheelset kinematics and rail forces at t_n+1.
    u: [f64; MAX_W],
    ud: [f64; MAX_W],
    udd: [f64; MAX_W],
    r: [f64; MAX_W],
    /// ã for this car at t_n+1.
    acc: [f64; 3],
    on_bridge: bool,
}

impl Car {
    fn new(ty: usize, first_ws: usize, front: f64, length: f64) -> Self {
        Self {
            ty,
            first_ws,
            front,
            length,
            x: [0.0; MAX_N],
            xd: [0.0; MAX_N],
            xdd: [0.0; MAX_N],
            x1: [0.0; MAX_N],
            xd1: [0.0; MAX_N],
            xdd1: [0.0; MAX_N],
            x_g: [0.0; MAX_N],
            r_const: [0.0; MAX_W],
            u: [0.0; MAX_W],
            ud: [0.0; MAX_W],
            udd: [0.0; MAX_W],
            r: [0.0; MAX_W],
            acc: [0.0; 3],
            on_bridge: false,
        }
    }
}

/// A wheelset in one step: where it is, and its per-step modal constants
/// (computed in the step's first coupled pass).
#[derive(Clone, Copy, Debug, Default)]
struct WheelsetStep {
    /// Track position \[m\].
    s: f64,
    at: Option<TablePosition>,
    constants: Option<wheelset::StepConstants>,
}

/// Peak of an indicator with where it happened.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peak {
    /// Largest value.
    pub value: f64,
    /// Time \[s\].
    pub t: f64,
    /// Car index (0 = front).
    pub car: usize,
    /// Wheelset index within the car, or car-body output point.
    pub wheelset: usize,
}

impl Peak {
    /// Keeps `value` (with where and when) if it exceeds the peak so far.
    pub fn offer(&mut self, value: f64, t: f64, car: usize, wheelset: usize) {
        if value > self.value {
            *self = Self {
                value,
                t,
                car,
                wheelset,
            };
        }
    }
}

/// Indicator peaks since the start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peaks {
    /// Derailment factor.
    pub derailment: Peak,
    /// Offload factor.
    pub offload: Peak,
    /// Wheel unloading rate.
    pub unloading: Peak,
    /// Lateral axle force ratio.
    pub lateral_force_ratio: Peak,
    /// Car-body vertical acceleration (absolute) \[m/s²\].
    pub carbody_acc_z: Peak,
    /// Car-body lateral acceleration (absolute) \[m/s²\].
    pub carbody_acc_y: Peak,
    /// Transitions into contact loss.
    pub contact_loss_events: u32,
}

impl Peaks {
    /// Offers wheelset `ws` of car `car` at time t.
    pub fn offer_wheelset(&mut self, wi: &WheelsetIndicators, t: f64, car: usize, ws: usize) {
        self.derailment.offer(wi.derailment, t, car, ws);
        self.offload.offer(wi.offload, t, car, ws);
        self.unloading.offer(wi.unloading, t, car, ws);
        self.lateral_force_ratio
            .offer(wi.lateral_force_ratio, t, car, ws);
    }

    /// Offers the absolute car-body accelerations (lateral `ay`, vertical
    /// `az`, m/s²) at output point `point` of car `car`.
    pub fn offer_carbody(&mut self, ay: f64, az: f64, t: f64, car: usize, point: usize) {
        self.carbody_acc_y.offer(ay.abs(), t, car, point);
        self.carbody_acc_z.offer(az.abs(), t, car, point);
    }

    /// Running peaks: keeps each of `step`'s values that exceeds its peak so
    /// far and counts its contact-loss events.
    pub fn absorb(&mut self, step: &Peaks) {
        for (peak, now) in [
            (&mut self.derailment, step.derailment),
            (&mut self.offload, step.offload),
            (&mut self.unloading, step.unloading),
            (&mut self.lateral_force_ratio, step.lateral_force_ratio),
            (&mut self.carbody_acc_z, step.carbody_acc_z),
            (&mut self.carbody_acc_y, step.carbody_acc_y),
        ] {
            if now.value > peak.value {
                *peak = now;
            }
        }
        self.contact_loss_events += step.contact_loss_events;
    }
}

/// The indicators of the last step, worst over the train.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepIndicators {
    /// Time \[s\].
    pub t: f64,
    /// Worst wheelset values at this step (same meaning as [`Peaks`]).
    pub worst: Peaks,
    /// Coupling iterations of the step.
    pub iterations: u32,
}

/// The engine.
pub struct Engine<'a> {
    pkg: ModelPackage<'a>,
    cfg: EngineConfig,
    a0: f64,
    a1: f64,
    a2: f64,
    n: usize,
    omega: [f64; MAX_MODES],
    c_modal: [f64; MAX_MODES],
    gamma: [[f64; 3]; MAX_MODES],
    diag: [f64; MAX_MODES],
    q: [f64; MAX_MODES],
    qd: [f64; MAX_MODES],
    qdd: [f64; MAX_MODES],
    f_prev: [f64; MAX_MODES],
    /// This step's b1 = a1 q_n + q̇_n and b0 = a0 q_n + a2 q̇_n + q̈_n.
    b1: [f64; MAX_MODES],
    b0: [f64; MAX_MODES],
    /// The coupling force of the step before (for the predictor).
    f_prev2: [f64; MAX_MODES],
    /// (4/dt²) Σ_w φ_wᵀ M_w φ_w per mode: the linked wheelsets' inertia on the
    /// bridge diagonal, the coupled iteration's preconditioner.
    coupling_diag: [f64; MAX_MODES],
    linked_wheelsets: usize,
    types: [Option<TypeData<'a>>; MAX_TYPES],
    cars: [Option<Car>; MAX_CARS],
    n_cars: usize,
    ws: [WheelsetStep; MAX_WHEELSETS],
    contact_lost: [bool; MAX_WHEELSETS],
    /// Some station has curvature or cant (else a_u = 0 everywhere).
    curved: bool,
    /// The package carries track irregularities or hunting.
    track_input: bool,
    train: TrainState,
    /// Time of step 0.
    t_start: f64,
    t: f64,
    a_now: [f64; 3],
    last_sample: Option<(f64, [f64; 3])>,
    fault_until: f64,
    faults: u32,
    triggers: GroundTriggers,
    advisory: AdvisoryMachine,
    peaks: Peaks,
    step: StepIndicators,
    steps: u64,
}

/// Car `c` with its type, borrowed from the engine's two tables.
fn car_with_type<'s, 'a>(
    cars: &'s mut [Option<Car>; MAX_CARS],
    types: &'s [Option<TypeData<'a>>; MAX_TYPES],
    c: usize,
) -> Option<(&'s mut Car, &'s TypeData<'a>)> {
    let car = cars.get_mut(c)?.as_mut()?;
    let ty = types.get(car.ty)?.as_ref()?;
    Some((car, ty))
}

/// Unbalanced lateral acceleration a_u = V²κ − g Δh / (2B₀) \[m/s²\] at track
/// position s for speed V \[m/s\], with curvature κ and cant Δh interpolated
/// linearly between the package's stations (zero off the bridge). It enters
/// like a ground acceleration along +y (the inside of a left-hand curve):
/// a_u > 0 means the rails must push the vehicles inwards, and the vehicles
/// push the bridge outwards.
pub fn unbalanced_acceleration(pkg: &ModelPackage<'_>, s: f64, speed: f64) -> f64 {
    match pkg.locate(s) {
        Some((k, _, t)) => {
            let g0 = pkg.station_geometry(k).unwrap_or([0.0; 3]);
            let g1 = pkg.station_geometry(k + 1).unwrap_or(g0);
            let kappa = g0[0] + (g1[0] - g0[0]) * t;
            let cant = g0[1] + (g1[1] - g0[1]) * t;
            speed * speed * kappa - G * cant / (2.0 * HALF_RAIL_CENTRES)
        }
        None => 0.0,
    }
}

/// What the advisory machine is told about a step's worst indicators `w`:
/// the largest indicator-to-limit ratio and which indicator it is, car-body
/// comfort exceedances, and the legacy PGA / SI triggers. Faults and the
/// current contact state are the caller's to fill in.
pub fn assessment(w: &Peaks, cfg: &EngineConfig, triggers: &GroundTriggers) -> Assessment {
    let l = &cfg.limits;
    let ratios = [
        (
            w.derailment.value / l.derailment_factor,
            Reasons::DERAILMENT,
        ),
        (w.offload.value / l.offload_factor, Reasons::OFFLOAD),
        (w.unloading.value / l.unloading_rate, Reasons::UNLOADING),
        (
            w.lateral_force_ratio.value / l.lateral_axle_force_ratio,
            Reasons::LATERAL_FORCE,
        ),
    ];
    let (worst_ratio, worst_indicator) =
        ratios
            .iter()
            .copied()
            .fold((0.0, 0), |acc, r| if r.0 > acc.0 { r } else { acc });
    let mut carbody = 0;
    if w.carbody_acc_z.value > l.carbody_acc_z {
        carbody |= Reasons::CARBODY_Z;
    }
    if w.carbody_acc_y.value > l.carbody_acc_y {
        carbody |= Reasons::CARBODY_Y;
    }
    let mut legacy = 0;
    if triggers.pga() >= cfg.pga_trigger {
        legacy |= Reasons::LEGACY_PGA;
    }
    if triggers.si_cmps() >= cfg.si_trigger {
        legacy |= Reasons::LEGACY_SI;
    }
    Assessment {
        worst_ratio,
        worst_indicator,
        carbody,
        legacy,
        faults: 0,
        contact_loss: w.contact_loss_events > 0,
    }
}

/// Newmark average acceleration: q̇₁ = a1 (q₁ − q₀) − q̇₀, q̈₁ = a0 (q₁ − q₀) − a2 q̇₀ − q̈₀.
fn newmark(dt: f64) -> (f64, f64, f64) {
    (4.0 / (dt * dt), 2.0 / dt, 4.0 / dt)
}

impl<'a> Engine<'a> {
    /// Builds an engine on a validated package for a consist (vehicle type
    /// names from the front), with the train's head at `train.s_head` at
    /// `train.t`. The engine starts at rest at time `train.t`.
    pub fn new(
        pkg: ModelPackage<'a>,
        consist: &[&str],
        cfg: EngineConfig,
        train: TrainState,
    ) -> Result<Self, EngineError> {
        cfg.validate()?;
        if consist.is_empty() {
            return Err(EngineError::EmptyConsist);
        }
        if consist.len() > MAX_CARS
            || train.speed.is_nan()
            || train.speed < 0.0
            || ![train.t, train.s_head, train.acceleration]
                .iter()
                .all(|v| v.is_finite())
        {
            return Err(if consist.len() > MAX_CARS {
                EngineError::ConsistTooLarge
            } else {
                EngineError::BadConfig
            });
        }
        let (a0, a1, a2) = newmark(cfg.dt);
        let n = pkg.mode_count().min(MAX_MODES);
        let mut e = Self {
            pkg,
            cfg,
            a0,
            a1,
            a2,
            n,
            omega: [0.0; MAX_MODES],
            c_modal: [0.0; MAX_MODES],
            gamma: [[0.0; 3]; MAX_MODES],
            diag: [0.0; MAX_MODES],
            q: [0.0; MAX_MODES],
            qd: [0.0; MAX_MODES],
            qdd: [0.0; MAX_MODES],
            f_prev: [0.0; MAX_MODES],
            b1: [0.0; MAX_MODES],
            b0: [0.0; MAX_MODES],
            f_prev2: [0.0; MAX_MODES],
            coupling_diag: [0.0; MAX_MODES],
            linked_wheelsets: 0,
            types: [None, None, None],
            cars: [None; MAX_CARS],
            n_cars: 0,
            ws: [WheelsetStep::default(); MAX_WHEELSETS],
            contact_lost: [false; MAX_WHEELSETS],
            track_input: pkg.has_track_input(),
            curved: (0..pkg.station_count())
                .filter_map(|i| pkg.station_geometry(i))
                .any(|[kappa, cant, _]| kappa != 0.0 || cant != 0.0),
            train,
            t_start: train.t,
            t: train.t,
            a_now: [0.0; 3],
            last_sample: None,
            fault_until: f64::NEG_INFINITY,
            faults: 0,
            triggers: GroundTriggers::default(),
            advisory: AdvisoryMachine::new(cfg.advisory),
            peaks: Peaks::default(),
            step: StepIndicators::default(),
            steps: 0,
        };
        for m in 0..n {
            let info = pkg.mode(m).ok_or(EngineError::BadConfig)?;
            let (w, c) = (info.omega, 2.0 * info.zeta * info.omega);
            if let (Some(o), Some(cm), Some(g), Some(d)) = (
                e.omega.get_mut(m),
                e.c_modal.get_mut(m),
                e.gamma.get_mut(m),
                e.diag.get_mut(m),
            ) {
                *o = w;
                *cm = c;
                *g = info.participation;
                *d = a0 + a1 * c + w * w;
            }
        }
        let mut n_types = 0;
        let mut front = 0.0;
        let mut first_ws = 0;
        for (car, name) in consist.iter().enumerate() {
            let view = pkg
                .vehicle_by_name(name)
                .ok_or(EngineError::UnknownVehicle { car })?;
            let existing = e
                .types
                .iter()
                .position(|t| t.as_ref().is_some_and(|t| t.view.name() == *name));
            let ty = match existing {
                Some(i) => i,
                None => {
                    let slot = e
                        .types
                        .get_mut(n_types)
                        .ok_or(EngineError::ConsistTooLarge)?;
                    if view.layout().nf > MAX_FREE_DOFS || view.layout().nt > MAX_TRACK_BODIES {
                        return Err(EngineError::ConsistTooLarge);
                    }
                    *slot = Some(
                        Self::type_data(view, a0, a1).ok_or(EngineError::VehicleMatrix { car })?,
                    );
                    n_types += 1;
                    n_types - 1
                }
            };
            let slot = e.cars.get_mut(car).ok_or(EngineError::ConsistTooLarge)?;
            *slot = Some(Car::new(ty, first_ws, front, view.length()));
            front += view.length();
            first_ws += view.layout().nt;
            e.n_cars = car + 1;
        }
        Ok(e)
    }

    fn type_data(view: VehicleView<'a>, a0: f64, a1: f64) -> Option<TypeData<'a>> {
        let l = view.layout();
        let (nf, nt) = (l.nf, l.nt);
        if nf > MAX_N || nt > MAX_TRACK_BODIES {
            return None;
        }
        let at = |b: VehicleBlock, r: usize, c: usize| view.entry(b, r, c).unwrap_or(0.0);
        let chol = Cholesky::new(nf, |r, c| {
            at(VehicleBlock::Kvv, r, c)
                + a1 * at(VehicleBlock::Cvv, r, c)
                + a0 * at(VehicleBlock::Mvv, r, c)
        })
        .ok()?;
        let mut statics_w = [WheelsetStatics::default(); MAX_TRACK_BODIES];
        let b = view.contact_half_spacing();
        let mut offsets = [0.0; MAX_TRACK_BODIES];
        for t in 0..nt {
            if let (Some(s), Some(o)) = (statics_w.get_mut(t), offsets.get_mut(t)) {
                *s = WheelsetStatics::new(at(VehicleBlock::StaticLoads, t, 1), b);
                *o = view.value(VehicleBlock::TrackOffsets, t).unwrap_or(0.0);
            }
        }
        // K̂⁻¹ times the columns of a block, into a fixed-size matrix.
        fn solve_columns<const C: usize>(
            chol: &Cholesky,
            nf: usize,
            cols: usize,
            col: impl Fn(usize, usize) -> f64,
        ) -> [[f64; C]; MAX_N] {
            let mut out = [[0.0; C]; MAX_N];
            for k in 0..cols {
                let mut x = [0.0; MAX_N];
                for (j, v) in x.iter_mut().enumerate().take(nf) {
                    *v = col(j, k);
                }
                chol.solve(x.get_mut(..nf).unwrap_or(&mut []));
                for (row, v) in out.iter_mut().zip(x).take(nf) {
                    if let Some(slot) = row.get_mut(k) {
                        *slot = v;
                    }
                }
            }
            out
        }
        let nw = 3 * nt;
        let kim: FreeMatrix = solve_columns(&chol, nf, nf, |j, k| at(VehicleBlock::Mvv, j, k));
        let kic: FreeMatrix = solve_columns(&chol, nf, nf, |j, k| at(VehicleBlock::Cvv, j, k));
        let su_m: CouplingMatrix = solve_columns(&chol, nf, nw, |j, k| at(VehicleBlock::Kvw, j, k));
        let sd_m: CouplingMatrix = solve_columns(&chol, nf, nw, |j, k| at(VehicleBlock::Cvw, j, k));
        // Condensation onto the wheelsets (see TypeData).
        let mut au = [[0.0; MAX_W]; MAX_W];
        let mut ad = [[0.0; MAX_W]; MAX_W];
        let mut mww = [[0.0; MAX_W]; MAX_W];
        for k in 0..nw {
            let su: [f64; MAX_N] = core::array::from_fn(|j| {
                su_m.get(j).and_then(|r| r.get(k)).copied().unwrap_or(0.0)
            });
            let sd: [f64; MAX_N] = core::array::from_fn(|j| {
                sd_m.get(j).and_then(|r| r.get(k)).copied().unwrap_or(0.0)
            });
            for i in 0..nw {
                let (mut bu, mut bd) = (0.0, 0.0);
                for (j, (u, d)) in su.iter().zip(&sd).enumerate().take(nf) {
                    let b = at(VehicleBlock::Kvw, j, i) + a1 * at(VehicleBlock::Cvw, j, i);
                    bu += b * u;
                    bd += b * d;
                }
                let cell = |m: &mut TrackMatrix, v: f64| {
                    if let Some(x) = m.get_mut(i).and_then(|r| r.get_mut(k)) {
                        *x = v;
                    }
                };
                cell(&mut au, at(VehicleBlock::Kww, i, k) - bu);
                cell(&mut ad, at(VehicleBlock::Cww, i, k) - bd);
                cell(&mut mww, at(VehicleBlock::Mww, i, k));
            }
        }
        let xg_rows: [[f64; 2 * MAX_N]; MAX_N] = side_by_side(
            nf,
            &[
                (&|i, k| entry(&kim, i, k), nf),
                (&|i, k| entry(&kic, i, k), nf),
            ],
        );
        let xg_cols = transposed(&xg_rows);
        let r0_dense: [[f64; MAX_W + 2 * MAX_N]; MAX_W] = side_by_side(
            nw,
            &[
                (&|i, k| entry(&mww, i, k), nw),
                (&|i, k| at(VehicleBlock::Kvw, k, i), nf),
                (&|i, k| at(VehicleBlock::Cvw, k, i), nf),
            ],
        );
        let force_dense: [[f64; 3 * MAX_W]; MAX_W] = side_by_side(
            nw,
            &[
                (&|i, k| entry(&au, i, k), nw),
                (&|i, k| entry(&ad, i, k), nw),
                (&|i, k| entry(&mww, i, k), nw),
            ],
        );
        let finish_rows: [[f64; 2 * MAX_W]; MAX_N] = side_by_side(
            nf,
            &[
                (&|i, k| entry(&su_m, i, k), nw),
                (&|i, k| entry(&sd_m, i, k), nw),
            ],
        );
        let finish_cols = transposed(&finish_rows);
        let ground = core::array::from_fn(|j| {
            core::array::from_fn(|d| at(VehicleBlock::GroundInfluence, j, d))
        });
        let statics =
            core::array::from_fn(|k| view.value(VehicleBlock::StaticLoads, k).unwrap_or(0.0));
        let rows =
            core::array::from_fn(|r| core::array::from_fn(|j| at(VehicleBlock::CarbodyRows, r, j)));
        Some(TypeData {
            view,
            nf,
            nt,
            b,
            statics_w,
            offsets,
            xg_cols,
            r0_map: SparseRows::from_dense(&r0_dense),
            force_map: SparseRows::from_dense(&force_dense),
            mww,
            finish_cols,
            ground,
            statics,
            rows,
            points: view.layout().np,
        })
    }

    fn car(&self, c: usize) -> Option<&Car> {
        self.cars.get(c).and_then(Option::as_ref)
    }

    /// The package the engine runs on.
    pub fn package(&self) -> &ModelPackage<'a> {
        &self.pkg
    }

    /// Time of the state \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The configuration.
    pub fn config(&self) -> &EngineConfig {
        &self.cfg
    }

    /// Modal coordinates q, q̇, q̈ (first `mode_count` entries).
    pub fn modal_state(&self) -> (&[f64], &[f64], &[f64]) {
        let n = self.n;
        (
            self.q.get(..n).unwrap_or(&[]),
            self.qd.get(..n).unwrap_or(&[]),
            self.qdd.get(..n).unwrap_or(&[]),
        )
    }

    /// Free-DOF displacements, velocities, accelerations of car `i`.
    pub fn car_state(&self, i: usize) -> Option<(&[f64], &[f64], &[f64])> {
        let car = self.cars.get(i)?.as_ref()?;
        let nf = self.types.get(car.ty)?.as_ref()?.nf;
        Some((car.x.get(..nf)?, car.xd.get(..nf)?, car.xdd.get(..nf)?))
    }

    /// Rail reactions (H, N, M_θ per wheelset, static load included) of car
    /// `i` at the last step.
    pub fn car_rail_forces(&self, i: usize) -> Option<&[f64]> {
        let car = self.cars.get(i)?.as_ref()?;
        let nt = self.types.get(car.ty)?.as_ref()?.nt;
        car.r.get(..3 * nt)
    }

    /// Number of cars.
    pub fn car_count(&self) -> usize {
        self.n_cars
    }

    /// The current train motion.
    pub fn train_state(&self) -> TrainState {
        self.train
    }

    /// Replaces the train motion (from a train-state message).
    pub fn set_train_state(&mut self, state: TrainState) -> Result<(), InputError> {
        let finite = [state.t, state.s_head, state.speed, state.acceleration]
            .iter()
            .all(|v| v.is_finite());
        if !finite {
            self.fault(Reasons::NON_FINITE_INPUT);
            return Err(InputError::NonFinite);
        }
        if state.speed < 0.0 {
            self.fault(Reasons::NON_FINITE_INPUT);
            return Err(InputError::BadTrainState);
        }
        self.train = state;
        Ok(())
    }

    fn fault(&mut self, bits: u32) {
        self.faults |= bits;
        self.fault_until = self.t + self.cfg.fault_hold;
    }

    /// Reports a fault the engine cannot see from its samples alone — a
    /// stale stream, a sequence gap or a duplicate packet found by the
    /// transport — as `Reasons` bits (only the `Reasons::FAULTS` ones are
    /// kept): the advisory degrades at once and stays degraded for
    /// `fault_hold` seconds of model time. Returns the new advisory.
    pub fn report_fault(&mut self, reasons: u32) -> Advisory {
        self.fault(reasons & Reasons::FAULTS);
        self.assess_only();
        self.advisory()
    }

    /// Current advisory.
    pub fn advisory(&self) -> Advisory {
        self.advisory.current()
    }

    /// Releases a latched emergency brake.
    pub fn reset_advisory(&mut self) {
        self.advisory.reset();
    }

    /// Peaks since the start.
    pub fn peaks(&self) -> &Peaks {
        &self.peaks
    }

    /// Indicators of the last step.
    pub fn last_step(&self) -> &StepIndicators {
        &self.step
    }

    /// The online legacy triggers (PGA, SI).
    pub fn triggers(&self) -> &GroundTriggers {
        &self.triggers
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Deck response at track position s: vertical displacement at the track
    /// centre \[m\], lateral at the rail head \[m\], absolute vertical acceleration
    /// \[m/s²\]. `None` off the bridge.
    pub fn deck_response(&self, s: f64) -> Option<[f64; 3]> {
        let at = TablePosition::at(&self.pkg, s)?;
        let n = self.n;
        let q = self.q.get(..n)?;
        let qdd = self.qdd.get(..n)?;
        let pq = wheelset::products(&self.pkg, &at, q);
        let pa = wheelset::products(&self.pkg, &at, qdd);
        Some([pq[1][0], pq[0][0], pa[1][0] + self.a_now[2]])
    }

    /// Feeds a ground sample (track axes, m/s²) at time t: advances the state
    /// to t in steps of dt. Errors leave the state as it was and degrade the
    /// advisory; after a time jump (a gap longer than `max_sample_gap`) the
    /// state is held and the clock moves on to the new sample.
    pub fn push_ground(&mut self, t: f64, a: [f64; 3]) -> Result<Advisory, InputError> {
        if !t.is_finite() || a.iter().any(|v| !v.is_finite()) {
            self.fault(Reasons::NON_FINITE_INPUT);
            self.assess_only();
            return Err(InputError::NonFinite);
        }
        let Some((t_prev, a_prev)) = self.last_sample else {
            self.last_sample = Some((t, a));
            self.triggers.push(t, [a[0], a[1]]);
            self.a_now = a;
            if t > self.t {
                // Rest until the first sample: the ground is still.
                self.advance_to(t, (t, a), (t, a));
            }
            return Ok(self.advisory());
        };
        if t == t_prev {
            self.fault(Reasons::OUT_OF_ORDER);
            self.assess_only();
            return Err(InputError::Duplicate);
        }
        if t < t_prev {
            self.fault(Reasons::OUT_OF_ORDER);
            self.assess_only();
            return Err(InputError::OutOfOrder);
        }
        if t - t_prev > self.cfg.max_sample_gap {
            // The ground motion of the gap is unknown: do not invent it (nor
            // spend the time integrating a long gap). The state is held, the
            // clock moves to the new sample, the advisory degrades.
            self.fault(Reasons::SEQUENCE_GAP);
            let dt = self.cfg.dt;
            self.t_start = t - self.steps as f64 * dt;
            self.t = t;
            self.last_sample = Some((t, a));
            self.triggers.resume(t, [a[0], a[1]]);
            self.assess_only();
            return Err(InputError::TimeJump);
        }
        self.triggers.push(t, [a[0], a[1]]);
        self.advance_to(t, (t_prev, a_prev), (t, a));
        self.last_sample = Some((t, a));
        Ok(self.advisory())
    }

    fn advance_to(&mut self, t: f64, from: (f64, [f64; 3]), to: (f64, [f64; 3])) {
        let dt = self.cfg.dt;
        let span = to.0 - from.0;
        // Step k ends at t₀ + k·dt exactly (no drift from repeated additions).
        let t_start = self.t_start;
        let at = |k: u64| t_start + k as f64 * dt;
        while at(self.steps + 1) <= t + 1e-9 * dt {
            let t1 = at(self.steps + 1);
            let w = if span > 0.0 {
                ((t1 - from.0) / span).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let a: [f64; 3] = core::array::from_fn(|i| {
                let (p, q) = (
                    from.1.get(i).copied().unwrap_or(0.0),
                    to.1.get(i).copied().unwrap_or(0.0),
                );
                p + (q - p) * w
            });
            self.substep(t1, a);
        }
    }

    /// Re-evaluates the advisory without stepping (after a refused input).
    fn assess_only(&mut self) {
        let mut assessment = self.assessment_of(&self.step.worst);
        assessment.faults = self.active_faults();
        self.advisory.update(self.t, &assessment);
    }

    fn active_faults(&mut self) -> u32 {
        if self.t > self.fault_until {
            self.faults = 0;
        }
        self.faults
    }

    fn assessment_of(&self, w: &Peaks) -> Assessment {
        assessment(w, &self.cfg, &self.triggers)
    }

    /// One Newmark step to t1 with ground acceleration a at t1.
    fn substep(&mut self, t1: f64, a: [f64; 3]) {
        self.a_now = a;
        let (s_head, speed, accel) = self.train.at(t1);
        let n = self.n;
        let (a0, a1, a2) = (self.a0, self.a1, self.a2);
        // Bridge predictors b1, b0 and right-hand side.
        let mut rhs = [0.0; MAX_MODES];
        let state = self.q.iter().zip(self.qd.iter()).zip(self.qdd.iter());
        let modal = self.c_modal.iter().zip(self.gamma.iter());
        let outputs = self
            .b1
            .iter_mut()
            .zip(self.b0.iter_mut())
            .zip(rhs.iter_mut());
        for ((((q, qd), qdd), (c, g)), ((x1, x0), r)) in state.zip(modal).zip(outputs).take(n) {
            let (v1, v0) = (a1 * q + qd, a0 * q + a2 * qd + qdd);
            *x1 = v1;
            *x0 = v0;
            *r = v0 + c * v1 - (g[0] * a[0] + g[1] * a[1] + g[2] * a[2]);
        }
        // Wheelset positions and their per-step constants; per-car constants.
        let refresh_preconditioner = self.steps.is_multiple_of(PRECONDITIONER_REFRESH);
        let mut on_count = 0usize;
        let mut w_index = 0;
        for c in 0..self.n_cars {
            let Some((ty_index, front, length)) =
                self.car(c).map(|car| (car.ty, car.front, car.length))
            else {
                continue;
            };
            let Some(ty) = self.types.get(ty_index).and_then(|t| t.as_ref()) else {
                continue;
            };
            let (nt, offsets) = (ty.nt, ty.offsets);
            let mut on_bridge = false;
            for j in 0..nt {
                let s = s_head - front - offsets.get(j).copied().unwrap_or(0.0);
                let at = TablePosition::at(&self.pkg, s);
                let step = WheelsetStep {
                    s,
                    at,
                    ..WheelsetStep::default()
                };
                if at.is_some() {
                    on_bridge = true;
                    on_count += 1;
                }
                if let Some(slot) = self.ws.get_mut(w_index + j) {
                    // Off the bridge before and after, on smooth track: nothing to write.
                    if step.at.is_some() || slot.at.is_some() || self.track_input {
                        *slot = step;
                    }
                }
            }
            // Unbalanced lateral acceleration at the car's centre.
            let centre = s_head - front - 0.5 * length;
            let a_u = self.unbalanced_acceleration(centre, speed);
            if let Some(Some(cm)) = self.cars.get_mut(c) {
                cm.on_bridge = on_bridge;
                cm.acc = [a[0], a[1] + a_u, a[2]];
            }
            self.prepare_car(c);
            w_index += nt;
        }
        if refresh_preconditioner || on_count != self.linked_wheelsets {
            self.refresh_coupling_diagonal();
            self.linked_wheelsets = on_count;
        }
        // Coupled iteration on q, from the predictor q⁰ = (rhs − F̃)/D with the
        // coupling force extrapolated linearly, F̃ = 2F_n − F_n−1.
        let mut q = [0.0; MAX_MODES];
        let known = rhs
            .iter()
            .zip(self.f_prev.iter().zip(self.f_prev2.iter()))
            .zip(self.diag.iter());
        for (qi, ((r, (f, f2)), d)) in q.iter_mut().zip(known).take(n) {
            *qi = (r - (2.0 * f - f2)) / d;
        }
        // Cars off the bridge move only with the track's own input.
        if self.track_input {
            let rest = [0.0; MAX_MODES];
            for c in 0..self.n_cars {
                if self.car(c).is_some_and(|car| !car.on_bridge) {
                    self.car_forces(c, &rest, speed, accel);
                }
            }
        }
        let mut force = [0.0; MAX_MODES];
        let mut iterations = 0;
        let mut converged = on_count == 0;
        if on_count > 0 {
            while iterations < self.cfg.max_coupling_iterations {
                iterations += 1;
                force = [0.0; MAX_MODES];
                for c in 0..self.n_cars {
                    if self.car(c).is_some_and(|car| car.on_bridge) {
                        self.car_forces(c, &q, speed, accel);
                        self.scatter_car(c, &mut force);
                    }
                }
                let mut max_dq = 0.0f64;
                let mut max_q = 0.0f64;
                let known = rhs
                    .iter()
                    .zip(self.diag.iter())
                    .zip(force.iter().zip(self.coupling_diag.iter()));
                for (qi, ((r, d), (f, c))) in q.iter_mut().zip(known).take(n) {
                    let dq = (r - d * *qi - f) / (d + c);
                    *qi += dq;
                    max_dq = max_dq.max(dq.abs());
                    max_q = max_q.max(qi.abs());
                }
                if max_dq <= self.cfg.coupling_tolerance * max_q || max_dq == 0.0 {
                    converged = true;
                    break;
                }
            }
        }
        for c in 0..self.n_cars {
            self.finish_car(c);
        }
        let finite = q.iter().all(|v| v.is_finite());
        if !converged || !finite {
            self.fault(Reasons::NUMERICAL_DIVERGENCE);
        }
        if !finite {
            // Fail safe: restart the bridge and the vehicles from rest.
            q = [0.0; MAX_MODES];
            self.q = [0.0; MAX_MODES];
            self.qd = [0.0; MAX_MODES];
            self.qdd = [0.0; MAX_MODES];
            for car in self.cars.iter_mut().flatten() {
                *car = Car::new(car.ty, car.first_ws, car.front, car.length);
            }
            force = [0.0; MAX_MODES];
        }
        // Commit the step.
        if finite {
            let state = self
                .q
                .iter_mut()
                .zip(self.qd.iter_mut())
                .zip(self.qdd.iter_mut());
            for (((x, xd), xdd), (qi, (v1, v0))) in state
                .zip(q.iter().zip(self.b1.iter().zip(self.b0.iter())))
                .take(n)
            {
                *xd = a1 * qi - v1;
                *xdd = a0 * qi - v0;
                *x = *qi;
            }
        }
        // Keep F_n and F_n−1 for the predictor (only the n modes in use).
        if let (Some(p2), Some(p1)) = (self.f_prev2.get_mut(..n), self.f_prev.get(..n)) {
            p2.copy_from_slice(p1);
        }
        if let (Some(p1), Some(f)) = (self.f_prev.get_mut(..n), force.get(..n)) {
            p1.copy_from_slice(f);
        }
        if finite {
            for car in self.cars.iter_mut().flatten() {
                let nf = self
                    .types
                    .get(car.ty)
                    .and_then(|t| t.as_ref())
                    .map_or(0, |t| t.nf);
                for (to, from) in [
                    (&mut car.x, &car.x1),
                    (&mut car.xd, &car.xd1),
                    (&mut car.xdd, &car.xdd1),
                ] {
                    if let (Some(t), Some(f)) = (to.get_mut(..nf), from.get(..nf)) {
                        t.copy_from_slice(f);
                    }
                }
            }
        }
        self.t = t1;
        self.steps += 1;
        self.evaluate_indicators(t1, iterations);
    }

    /// Recomputes [`Self::coupling_diag`] from the wheelsets' positions.
    fn refresh_coupling_diagonal(&mut self) {
        let mut dc = [0.0; MAX_MODES];
        for car in self.cars.iter().flatten() {
            let Some(Some(ty)) = self.types.get(car.ty) else {
                continue;
            };
            for j in 0..ty.nt {
                let Some(Some(at)) = self.ws.get(car.first_ws + j).map(|w| w.at) else {
                    continue;
                };
                let phi = wheelset::shapes_of_all_modes(&self.pkg, &at);
                let m = |r: usize, k: usize| entry(&ty.mww, 3 * j + r, 3 * j + k);
                for (d, (py, (pz, pt))) in dc
                    .iter_mut()
                    .zip(phi[0].iter().zip(phi[1].iter().zip(phi[2].iter())))
                    .take(self.n)
                {
                    let p = [*py, *pz, *pt];
                    let mut quad = 0.0;
                    for (r, pr) in p.iter().enumerate() {
                        for (k, pk) in p.iter().enumerate() {
                            quad += pr * m(r, k) * pk;
                        }
                    }
                    *d += self.a0 * quad;
                }
            }
        }
        self.coupling_diag = dc;
    }

    /// a_u at s (see [`unbalanced_acceleration`]); zero on straight track.
    fn unbalanced_acceleration(&self, s: f64, speed: f64) -> f64 {
        if self.curved {
            unbalanced_acceleration(&self.pkg, s, speed)
        } else {
            0.0
        }
    }

    /// Per-step constants of car c: x_g = K̂⁻¹ g with
    /// g = −M r ã + M(a0 x + a2 ẋ + ẍ) + C(a1 x + ẋ), and
    /// R₀ = W + M_ww r_w ã + K_wv x_g + C_wv (a1 (x_g − x) − ẋ).
    fn prepare_car(&mut self, c: usize) {
        let (a0, a1, a2) = (self.a0, self.a1, self.a2);
        let Self { cars, types, .. } = self;
        let Some((car, ty)) = car_with_type(cars, types, c) else {
            return;
        };
        let (nf, nw) = (ty.nf, 3 * ty.nt);
        let mut inertia = [0.0; MAX_N];
        let mut damp = [0.0; MAX_N];
        for (i, row) in ty.ground.iter().enumerate().take(nf) {
            let r: f64 = row.iter().zip(car.acc).map(|(r, a)| r * a).sum();
            let (x, xd, xdd) = (car.x.get(i), car.xd.get(i), car.xdd.get(i));
            let (x, xd, xdd) = (
                x.copied().unwrap_or(0.0),
                xd.copied().unwrap_or(0.0),
                xdd.copied().unwrap_or(0.0),
            );
            if let (Some(m), Some(d)) = (inertia.get_mut(i), damp.get_mut(i)) {
                *m = a0 * x + a2 * xd + xdd - r;
                *d = a1 * x + xd;
            }
        }
        let mut xg = [0.0; MAX_N];
        let (v, used): ([f64; 2 * MAX_N], usize) = stacked(&[
            inertia.get(..nf).unwrap_or(&[]),
            damp.get(..nf).unwrap_or(&[]),
        ]);
        columns_mul_add(&ty.xg_cols, v.get(..used).unwrap_or(&[]), &mut xg);
        let mut rel = [0.0; MAX_N];
        for (i, r) in rel.iter_mut().enumerate().take(nf) {
            let (g, x, xd) = (
                xg.get(i).copied().unwrap_or(0.0),
                car.x.get(i).copied().unwrap_or(0.0),
                car.xd.get(i).copied().unwrap_or(0.0),
            );
            *r = a1 * (g - x) - xd;
        }
        let mut ground = [0.0; MAX_W];
        for (j, chunk) in ground.chunks_exact_mut(3).enumerate().take(ty.nt) {
            let _ = j;
            if let [y, z, _] = chunk {
                *y = car.acc[1];
                *z = car.acc[2];
            }
        }
        let mut r0 = ty.statics;
        let (v, used): ([f64; MAX_W + 2 * MAX_N], usize) = stacked(&[
            ground.get(..nw).unwrap_or(&[]),
            xg.get(..nf).unwrap_or(&[]),
            rel.get(..nf).unwrap_or(&[]),
        ]);
        ty.r0_map.mul_add(
            v.get(..used).unwrap_or(&[]),
            r0.get_mut(..nw).unwrap_or(&mut []),
        );
        car.x_g = xg;
        car.r_const = r0;
        for v in [&mut car.u, &mut car.ud, &mut car.udd] {
            v.iter_mut().take(nw).for_each(|x| *x = 0.0);
        }
        car.r = r0;
    }

    /// Rail forces of car c for trial modal coordinates q:
    /// R = R₀ + A_u u + A_d u̇ + M_ww ü, with the wheelsets' motion linked to
    /// the deck.
    fn car_forces(&mut self, c: usize, q: &[f64; MAX_MODES], speed: f64, accel: f64) {
        let Self {
            cars,
            types,
            ws,
            pkg,
            n,
            a0,
            a1,
            b1,
            b0,
            track_input,
            ..
        } = self;
        let (n, a0, a1) = (*n, *a0, *a1);
        let (b1, b0) = (b1.get(..n).unwrap_or(&[]), b0.get(..n).unwrap_or(&[]));
        let Some((car, ty)) = car_with_type(cars, types, c) else {
            return;
        };
        let (first_ws, nw) = (car.first_ws, 3 * ty.nt);
        let qs = q.get(..n).unwrap_or(&[]);
        for j in 0..ty.nt {
            let Some(step) = ws.get_mut(first_ws + j) else {
                continue;
            };
            // The rail's own motion: irregularities and hunting (d/dt = V d/ds).
            let track = if *track_input {
                pkg.track_input(step.s, ty.b)
            } else {
                TrackInput::default()
            };
            for (comp, [v, d1, d2]) in [track.y, track.z, track.theta].into_iter().enumerate() {
                let k = 3 * j + comp;
                if let (Some(u), Some(ud), Some(udd)) =
                    (car.u.get_mut(k), car.ud.get_mut(k), car.udd.get_mut(k))
                {
                    *u = v;
                    *ud = speed * d1;
                    *udd = speed * speed * d2 + accel * d1;
                }
            }
            let Some(at) = step.at else {
                continue;
            };
            let (p, constants) = match step.constants {
                Some(k) => (wheelset::products(pkg, &at, qs), k),
                None => {
                    let (p, k) = wheelset::products_with_constants(pkg, &at, qs, b1, b0);
                    step.constants = Some(k);
                    (p, k)
                }
            };
            for (comp, ((&[p0, p1, p2], &[b1v, b1s]), &b0v)) in p
                .iter()
                .zip(constants.b1.iter())
                .zip(constants.b0.iter())
                .enumerate()
            {
                let k = 3 * j + comp;
                if let (Some(u), Some(ud), Some(udd)) =
                    (car.u.get_mut(k), car.ud.get_mut(k), car.udd.get_mut(k))
                {
                    *u += p0;
                    *ud += a1 * p0 - b1v + speed * p1;
                    *udd += a0 * p0 - b0v
                        + 2.0 * speed * (a1 * p1 - b1s)
                        + (speed * speed * p2 + accel * p1);
                }
            }
        }
        let mut r = car.r_const;
        let (v, used): ([f64; 3 * MAX_W], usize) = stacked(&[
            car.u.get(..nw).unwrap_or(&[]),
            car.ud.get(..nw).unwrap_or(&[]),
            car.udd.get(..nw).unwrap_or(&[]),
        ]);
        ty.force_map.mul_add(
            v.get(..used).unwrap_or(&[]),
            r.get_mut(..nw).unwrap_or(&mut []),
        );
        car.r = r;
    }

    /// The car's state at t_n+1 from its wheelsets' final motion:
    /// x₁ = x_g − S_u u − S_d u̇, then Newmark for ẋ₁, ẍ₁.
    fn finish_car(&mut self, c: usize) {
        let (a0, a1, a2) = (self.a0, self.a1, self.a2);
        let track_input = self.track_input;
        let Self { cars, types, .. } = self;
        let Some((car, ty)) = car_with_type(cars, types, c) else {
            return;
        };
        let (nf, nw) = (ty.nf, 3 * ty.nt);
        let mut d = [0.0; MAX_N];
        if car.on_bridge || track_input {
            let (v, used): ([f64; 2 * MAX_W], usize) = stacked(&[
                car.u.get(..nw).unwrap_or(&[]),
                car.ud.get(..nw).unwrap_or(&[]),
            ]);
            columns_mul_add(&ty.finish_cols, v.get(..used).unwrap_or(&[]), &mut d);
        }
        for i in 0..nf {
            let (x, xd, xdd) = (
                car.x.get(i).copied().unwrap_or(0.0),
                car.xd.get(i).copied().unwrap_or(0.0),
                car.xdd.get(i).copied().unwrap_or(0.0),
            );
            let x1 = car.x_g.get(i).copied().unwrap_or(0.0) - d.get(i).copied().unwrap_or(0.0);
            if let (Some(a), Some(b), Some(cc)) =
                (car.x1.get_mut(i), car.xd1.get_mut(i), car.xdd1.get_mut(i))
            {
                *a = x1;
                *b = a1 * (x1 - x) - xd;
                *cc = a0 * (x1 - x) - a2 * xd - xdd;
            }
        }
    }

    /// Adds car c's wheelset forces on the bridge, Σ_w Φ_wᵀ R_w, to `force`.
    fn scatter_car(&self, c: usize, force: &mut [f64; MAX_MODES]) {
        let Some(Some(car)) = self.cars.get(c) else {
            return;
        };
        let Some(Some(ty)) = self.types.get(car.ty) else {
            return;
        };
        let f = force.get_mut(..self.n).unwrap_or(&mut []);
        for j in 0..ty.nt {
            let Some(Some(at)) = self.ws.get(car.first_ws + j).map(|w| w.at) else {
                continue;
            };
            let r = [
                car.r.get(3 * j).copied().unwrap_or(0.0),
                car.r.get(3 * j + 1).copied().unwrap_or(0.0),
                car.r.get(3 * j + 2).copied().unwrap_or(0.0),
            ];
            wheelset::scatter(&self.pkg, &at, r, f);
        }
    }

    /// Indicators of every wheelset and car body at t, peaks, advisory.
    fn evaluate_indicators(&mut self, t: f64, iterations: u32) {
        let mut contact_lost = self.contact_lost;
        let mut worst = Peaks::default();
        let mut w_index = 0;
        let mut new_losses = 0;
        for c in 0..self.n_cars {
            let Some(car) = self.cars.get(c).and_then(Option::as_ref) else {
                continue;
            };
            let Some(Some(ty)) = self.types.get(car.ty) else {
                continue;
            };
            for j in 0..ty.nt {
                let r = [
                    car.r.get(3 * j).copied().unwrap_or(0.0),
                    car.r.get(3 * j + 1).copied().unwrap_or(0.0),
                    car.r.get(3 * j + 2).copied().unwrap_or(0.0),
                ];
                let wi: WheelsetIndicators = wheelset_indicators(
                    r,
                    ty.statics_w.get(j).unwrap_or(&WheelsetStatics::default()),
                );
                worst.offer_wheelset(&wi, t, c, j);
                if let Some(lost) = contact_lost.get_mut(w_index + j) {
                    if wi.contact_loss && !*lost {
                        new_losses += 1;
                    }
                    *lost = wi.contact_loss;
                }
            }
            let nf = ty.nf;
            if nf > 0 {
                let xdd = car.xdd.get(..nf).unwrap_or(&[]);
                let dot = |r: Option<&[f64; MAX_N]>| {
                    r.map_or(0.0, |r| r.iter().zip(xdd).map(|(a, b)| a * b).sum::<f64>())
                };
                for (p, point) in ty.rows.chunks_exact(2).enumerate().take(ty.points) {
                    let ay = dot(point.first()) + self.a_now[1];
                    let az = dot(point.get(1)) + self.a_now[2];
                    worst.offer_carbody(ay, az, t, c, p);
                }
            }
            w_index += ty.nt;
        }
        self.contact_lost = contact_lost;
        worst.contact_loss_events = new_losses;
        self.peaks.absorb(&worst);
        self.step = StepIndicators {
            t,
            worst,
            iterations,
        };
        let mut assessment = self.assessment_of(&worst);
        assessment.contact_loss = self.contact_lost.iter().any(|l| *l);
        assessment.faults = self.active_faults();
        self.advisory.update(t, &assessment);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing, clippy::unwrap_used)]
    use super::*;

    /// Regression (named after the bug of an earlier row-wise kernel, which
    /// dropped the tail of a vector shorter than the fixed row): the column
    /// product uses every entry of a short vector, and rows past the used
    /// ones stay zero.
    #[test]
    fn columns_mul_add_uses_every_entry_of_a_short_vector() {
        let mut cols = [[0.0; MAX_N]; 2 * MAX_N];
        for (j, col) in cols.iter_mut().enumerate() {
            for (i, v) in col.iter_mut().enumerate().take(3) {
                *v = (i * 100 + j) as f64;
            }
        }
        for n in [1, 3, 4, 5, 7, 15, 30] {
            let x: std::vec::Vec<f64> = (0..n).map(|j| 1.0 + j as f64).collect();
            let mut y = [0.5; MAX_N];
            columns_mul_add(&cols, &x, &mut y);
            for i in 0..3 {
                let direct: f64 = 0.5 + (0..n).map(|j| cols[j][i] * x[j]).sum::<f64>();
                assert_eq!(y[i], direct, "n = {n}, row {i}");
            }
            assert!(y[3..].iter().all(|v| *v == 0.5));
        }
    }

    /// The engine state stays within the 256 KiB budget of the issue.
    #[test]
    fn engine_state_fits_its_budget() {
        let size = core::mem::size_of::<Engine<'static>>();
        std::eprintln!("engine state: {size} bytes");
        assert!(size < 256 * 1024, "{size}");
    }
}

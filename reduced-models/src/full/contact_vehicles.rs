//! The package's vehicles on free wheelsets and nonlinear contact: the
//! wheelsets' lateral, vertical and roll DOFs (the package's u = \[Y, Z, Θ\]
//! at rail level) and a yaw ψ each are free, and the rails act on them
//! through [`ContactLaw`] instead of prescribing their motion.
//!
//! With x the free DOFs and q the wheelsets' (docs/engine.md's equations,
//! the rail reaction R now the contact's force R_c on the wheelset):
//!   M_v ẍ = −M_v r_v ã − C_vv ẋ − K_vv x − C_vw q̇ − K_vw q,
//!   M_ww (q̈ + r_w ã) = R_c − K_vwᵀ x − C_vwᵀ ẋ − K_ww q − C_ww q̇ − W,
//!   I_z ψ̈ = M_z − k_ψ ψ − c_ψ ψ̇,
//! with M_z the creep forces' yaw moment and k_ψ the primary springs' yaw
//! stiffness to the track's direction (the package carries no wheelset yaw,
//! so the bogie frame's yaw is not fed back into it).
//!
//! On a supported track (the contact file's `[track]`) the rail under each
//! wheel is a mass m_r with lateral and vertical position ρ = (ρ_y, ρ_z),
//! in the frame of the deck's rail line u (bent by the rail,
//! `rail_bending`), the pads stretched by ρ − u:
//!   m_r (ρ̈ + ã) = P₀ e_z − k (ρ − u) − c (ρ̇ − u̇) − F_c,
//! F_c the rail's force on the wheel, P₀ the static wheel load the pads
//! carry at rest; the deck then carries the pads' forces.
//!
//! Stepping: over each step of the coupled deck–vehicle iteration the rails'
//! motion is the cubic Hermite of their (u, u̇) at the step's ends and the
//! ground acceleration is linear; the car and its wheelsets are integrated
//! by classical Runge–Kutta in sub-steps h ≤ the contact file's `substep`
//! (the Hertz contact's vertical period is about 5 ms: 50 sub-steps per
//! period at 0.1 ms). Detachment and recontact are found at sub-step ends
//! and timed by linear interpolation of the interference. The deck takes
//! the trapezoidal mean of the contact force over the step (the impulse the
//! rails received, so no impact is lost between the deck's steps).

use nalgebra::{DMatrix, DVector};
use railquake_core::indicators::WheelForces;

use super::vehicles::{CarState, VehicleType};
use crate::contact::spec::{ContactSpec, TrackSupport};
use crate::contact::table::WheelTable;
use railquake_core::contact::{ContactLaw, WheelForce, WheelMotion};

/// The speed at which the static interference balances the spin creep's
/// vertical part \[m/s\] (that part does not depend on the speed above
/// the smallest creep speed).
const STATIC_SPEED: f64 = 50.0;

/// hλ the sub-steps keep for the creep's fastest decay λ: RK4 is stable
/// along the negative real axis to hλ = 2.785; at 2 its amplification
/// there is 1/3 (the decay is damped, as it should be), and the normal
/// force may rise by 60 % within a sub-step (λ ∝ N^{2/3}) before the bound
/// is reached.
const CREEP_STABILITY: f64 = 2.0;

/// Why a vehicle cannot run on nonlinear contact.
#[derive(Debug, thiserror::Error)]
pub enum ContactVehicleError {
    /// A wheelset without mass or roll inertia cannot leave its rail.
    #[error("vehicle {vehicle}: its wheelsets' mass matrix is singular (a moving force or massless wheelset cannot run on nonlinear contact)")]
    MasslessWheelset {
        /// The vehicle type.
        vehicle: String,
    },
    /// The free DOFs' mass matrix is singular.
    #[error("vehicle {vehicle}: the free DOFs' mass matrix is singular")]
    MasslessBody {
        /// The vehicle type.
        vehicle: String,
    },
    /// The wheel's profile or its contact table.
    #[error("vehicle {vehicle}: {message}")]
    Profile {
        /// The vehicle type.
        vehicle: String,
        /// What is wrong.
        message: String,
    },
}

/// Side of a wheel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// At +y.
    Left,
    /// At −y.
    Right,
}

impl Side {
    /// "left" or "right".
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// σ: +1 for the left wheel, −1 for the right.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    fn of(wheel: usize) -> Self {
        if wheel.is_multiple_of(2) {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// What a wheel did at an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Its last contact opened.
    Detach,
    /// It touched again.
    Recontact,
}

/// A detachment or recontact of one wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactEvent {
    /// Time \[s\].
    pub t: f64,
    /// Car index in the consist.
    pub car: usize,
    /// Wheelset index in the car.
    pub wheelset: usize,
    /// Which wheel.
    pub side: Side,
    /// Detach or recontact.
    pub kind: EventKind,
    /// Time until the wheel's next event (in the air after a detachment,
    /// on the rail after a recontact); `None` if none followed \[s\].
    pub duration: Option<f64>,
}

/// How a wheel left the track: the core's (its engine on contact and this
/// model judge derailment alike).
pub use railquake_core::engine::DerailmentMode;

/// The first wheel to leave the track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derailment {
    /// Time \[s\].
    pub t: f64,
    /// Car index.
    pub car: usize,
    /// Wheelset index in the car.
    pub wheelset: usize,
    /// Which wheel.
    pub side: Side,
    /// How.
    pub mode: DerailmentMode,
}

/// The rails' motion under one wheelset: (u, u̇) for Y, Z, Θ.
pub type RailMotion = [[f64; 3]; 2];

/// A state's rate and the forces that go with it.
struct Rate {
    rate: Vec<f64>,
    force: Vec<f64>,
    deck: Vec<f64>,
    wheels: Vec<WheelForce>,
}

/// One vehicle type's explicit equations.
#[derive(Clone, Debug)]
pub struct ContactVehicle {
    nf: usize,
    nt: usize,
    /// M_v⁻¹ and the blocks it multiplies.
    mv_inv: DMatrix<f64>,
    mv_ground: DMatrix<f64>,
    kvv: DMatrix<f64>,
    cvv: DMatrix<f64>,
    kvw: DMatrix<f64>,
    cvw: DMatrix<f64>,
    /// M_ww⁻¹ and the wheelsets' own blocks.
    mw_inv: DMatrix<f64>,
    kww: DMatrix<f64>,
    cww: DMatrix<f64>,
    statics: DVector<f64>,
    law: ContactLaw,
    table: WheelTable,
    /// Δ₀ per wheel (left, right of each wheelset).
    static_interference: Vec<f64>,
    /// Static vertical load per wheel \[N\].
    static_loads: Vec<f64>,
    track: Option<TrackSupport>,
    yaw: (f64, f64, f64),
    flange_height: f64,
    substep: f64,
}

/// What a step of one car found, kept until the step is committed.
#[derive(Clone, Debug, Default)]
pub struct StepFindings {
    /// Events (wheelset, side, kind, time).
    pub events: Vec<(usize, Side, EventKind, f64)>,
    /// The first derailment within the step.
    pub derailment: Option<(usize, Side, DerailmentMode, f64)>,
    /// Largest wheel lift over the sub-steps \[m\].
    pub peak_lift: f64,
    /// Largest normal force of a wheel over the sub-steps \[N\].
    pub peak_normal: f64,
    /// Largest outward shift of a wheel over the sub-steps \[m\].
    pub peak_shift: f64,
    /// Sub-steps taken.
    pub substeps: usize,
}

/// A car's free-wheelset state.
#[derive(Clone, Debug)]
pub struct ContactCar {
    /// \[x, q, ψ, ẋ, q̇, ψ̇\] at t_n, and its candidate.
    state: Vec<f64>,
    next: Vec<f64>,
    /// Rails and ground at t_n, and their candidates.
    rails: Vec<RailMotion>,
    rails_next: Vec<RailMotion>,
    ground: [f64; 3],
    ground_next: [f64; 3],
    /// The deck's load per wheelset at t_n (3nt), and at the candidate's end.
    deck_load: Vec<f64>,
    deck_load_next: Vec<f64>,
    /// Each wheel's interference at t_n and at the candidate's end.
    interference: Vec<f64>,
    interference_next: Vec<f64>,
    /// Each wheel's forces at the candidate's end.
    pub wheels: Vec<WheelForce>,
    /// The trapezoidal mean of the deck's load over the candidate step (3nt).
    pub mean_deck_load: DVector<f64>,
    /// What the candidate step found.
    pub findings: StepFindings,
    /// Whether a step has been committed (before it, the wheelsets are put
    /// onto the rails' first position).
    started: bool,
}

impl ContactVehicle {
    /// The explicit form of `ty`'s equations on `spec`'s contact.
    pub fn new(ty: &VehicleType, spec: &ContactSpec) -> Result<Self, ContactVehicleError> {
        let vehicle = ty.name.clone();
        let m = ty;
        let mv_inv =
            m.mvv
                .clone()
                .try_inverse()
                .ok_or_else(|| ContactVehicleError::MasslessBody {
                    vehicle: vehicle.clone(),
                })?;
        let mw_inv = match m.mww.clone().cholesky() {
            Some(c) => c.inverse(),
            None => return Err(ContactVehicleError::MasslessWheelset { vehicle }),
        };
        let profile = |message: String| ContactVehicleError::Profile {
            vehicle: vehicle.clone(),
            message,
        };
        let table = spec.wheel_table(ty.wheel_radius).map_err(profile)?;
        let law = ContactLaw {
            shear: spec.shear_modulus,
            friction: spec.friction,
            r0: table.header().centre_radius,
            b: ty.b,
            min_speed: spec.min_creep_speed,
        };
        let static_loads: Vec<f64> = (0..ty.nt)
            .flat_map(|j| {
                let (n, moment) = (ty.statics[3 * j + 1], ty.statics[3 * j + 2]);
                let half = moment / (2.0 * ty.b);
                [0.5 * n + half, 0.5 * n - half]
            })
            .collect();
        let static_interference = static_loads
            .iter()
            .map(|p0| law.static_interference(&table, *p0, STATIC_SPEED))
            .collect();
        Ok(Self {
            nf: ty.nf,
            nt: ty.nt,
            mv_ground: &m.mvv * &m.ground,
            mv_inv,
            kvv: m.kvv.clone(),
            cvv: m.cvv.clone(),
            kvw: m.kvw.clone(),
            cvw: m.cvw.clone(),
            mw_inv,
            kww: m.kww.clone(),
            cww: m.cww.clone(),
            statics: m.statics.clone(),
            law,
            table,
            static_interference,
            static_loads,
            track: spec.track,
            yaw: (spec.yaw_inertia, spec.yaw_stiffness, spec.yaw_damping),
            flange_height: spec.wheel.flange_height,
            substep: spec.substep,
        })
    }

    /// The wheel's contact table.
    pub fn table(&self) -> &WheelTable {
        &self.table
    }

    /// State length: \[x, q, ψ, ρ\] and their rates, ρ the supported
    /// rails' (y, z) under each wheel.
    fn len(&self) -> usize {
        let rails = if self.track.is_some() { 4 * self.nt } else { 0 };
        2 * (self.nf + 4 * self.nt + rails)
    }

    /// A car at rest on undisturbed rails.
    pub fn car(&self) -> ContactCar {
        let (n, nw) = (self.len(), 3 * self.nt);
        let mut car = ContactCar {
            state: vec![0.0; n],
            next: vec![0.0; n],
            rails: vec![[[0.0; 3]; 2]; self.nt],
            rails_next: vec![[[0.0; 3]; 2]; self.nt],
            ground: [0.0; 3],
            ground_next: [0.0; 3],
            deck_load: vec![0.0; nw],
            deck_load_next: vec![0.0; nw],
            interference: vec![0.0; 2 * self.nt],
            interference_next: vec![0.0; 2 * self.nt],
            wheels: vec![WheelForce::default(); 2 * self.nt],
            mean_deck_load: DVector::zeros(nw),
            findings: StepFindings::default(),
            started: false,
        };
        self.settle(&mut car, 0.0);
        car
    }

    /// The contact force and interference of the car's state at t_n on its
    /// rails at speed `speed`.
    fn settle(&self, car: &mut ContactCar, speed: f64) {
        let r = self.rate(&car.state, &car.rails, (car.ground, 0.0), speed);
        car.deck_load = r.deck;
        car.interference = r.wheels.iter().map(|w| w.interference).collect();
        car.interference_next = car.interference.clone();
        car.wheels = r.wheels;
    }

    /// Before the first step: the wheelsets at rest on the rails where they
    /// stand (the rails' own irregularity, as the linked wheelsets start).
    fn place_on_rails(&self, car: &mut ContactCar, rails: &[RailMotion], speed: f64) {
        let (nf, nt, m) = (self.nf, self.nt, self.len() / 2);
        let b = self.law.b;
        for (j, [u, ud]) in rails.iter().enumerate() {
            for c in 0..3 {
                car.state[nf + 3 * j + c] = u[c];
                car.state[m + nf + 3 * j + c] = ud[c];
            }
            if self.track.is_some() {
                for (k, side) in [1.0, -1.0].into_iter().enumerate() {
                    let at = nf + 4 * nt + 4 * j + 2 * k;
                    car.state[at] = u[0];
                    car.state[at + 1] = u[1] + side * b * u[2];
                    car.state[m + at] = ud[0];
                    car.state[m + at + 1] = ud[1] + side * b * ud[2];
                }
            }
        }
        car.rails.copy_from_slice(rails);
        self.settle(car, speed);
        car.started = true;
    }

    /// The state's rate, the contact force on each wheelset (3nt), the load
    /// the deck takes under it (3nt: the contact force itself on rigid rails,
    /// the pads' forces on a supported track) and each wheel's forces, for
    /// the deck's rails `rails`, ground `g` and speed `speed`.
    /// `unbalanced` is the part of g's lateral component that is the car's
    /// own curving (the rails, fixed to the ground, do not feel it).
    fn rate(
        &self,
        s: &[f64],
        rails: &[RailMotion],
        (g, unbalanced): ([f64; 3], f64),
        speed: f64,
    ) -> Rate {
        let (nf, nt) = (self.nf, self.nt);
        let m = self.len() / 2;
        let x = DVector::from_column_slice(&s[..nf]);
        let q = DVector::from_column_slice(&s[nf..nf + 3 * nt]);
        let xd = DVector::from_column_slice(&s[m..m + nf]);
        let qd = DVector::from_column_slice(&s[m + nf..m + nf + 3 * nt]);
        let (psi, psid) = (
            &s[nf + 3 * nt..nf + 4 * nt],
            &s[m + nf + 3 * nt..m + nf + 4 * nt],
        );
        // The supported rails' (y, z) under each wheel and their rates.
        let (rho, rhod) = (&s[nf + 4 * nt..m], &s[m + nf + 4 * nt..]);
        let gv = DVector::from_column_slice(&g);
        let fv = -(&self.mv_ground * &gv)
            - &self.cvv * &xd
            - &self.kvv * &x
            - &self.cvw * &qd
            - &self.kvw * &q;
        let xdd = &self.mv_inv * fv;
        let mut force = vec![0.0; 3 * nt];
        let mut deck = vec![0.0; 3 * nt];
        let mut wheels = Vec::with_capacity(2 * nt);
        let mut yaw_acc = vec![0.0; nt];
        let mut rail_acc = vec![0.0; rho.len()];
        let (inertia, k_yaw, c_yaw) = self.yaw;
        let b = self.law.b;
        for j in 0..nt {
            let [u, ud] = rails[j];
            let mut moment = 0.0;
            for (k, side) in [1.0, -1.0].into_iter().enumerate() {
                let i = 2 * j + k;
                // The deck's rail under the wheel, and the rail itself.
                let deck_rail = [
                    [u[0], ud[0]],
                    [u[1] + side * b * u[2], ud[1] + side * b * ud[2]],
                ];
                let rail = match self.track {
                    Some(_) => [[rho[2 * i], rhod[2 * i]], [rho[2 * i + 1], rhod[2 * i + 1]]],
                    None => deck_rail,
                };
                let wheel_z = q[3 * j + 1] + side * b * q[3 * j + 2];
                let wheel_zd = qd[3 * j + 1] + side * b * qd[3 * j + 2];
                let f = self.law.wheel_force(
                    &self.table,
                    &WheelMotion {
                        side,
                        y: [q[3 * j] - rail[0][0], qd[3 * j] - rail[0][1]],
                        w: [wheel_z - rail[1][0], wheel_zd - rail[1][1]],
                        yaw: [psi[j], psid[j]],
                        speed,
                        static_interference: self.static_interference[i],
                    },
                );
                force[3 * j] += f.lateral;
                force[3 * j + 1] += f.vertical;
                force[3 * j + 2] += side * b * f.vertical;
                moment -= side * b * f.longitudinal;
                // What the deck carries under this wheel: the contact force,
                // or the pads' (with the static wheel load they preload).
                let carried = match self.track {
                    None => [f.lateral, f.vertical],
                    Some(t) => {
                        let pad_y = -t.lateral.0 * (rail[0][0] - deck_rail[0][0])
                            - t.lateral.1 * (rail[0][1] - deck_rail[0][1]);
                        let pad_z = self.static_loads[i]
                            - t.vertical.0 * (rail[1][0] - deck_rail[1][0])
                            - t.vertical.1 * (rail[1][1] - deck_rail[1][1]);
                        let (m_lateral, m_vertical) = t.rail_mass;
                        rail_acc[2 * i] = (pad_y - f.lateral) / m_lateral - (g[1] - unbalanced);
                        rail_acc[2 * i + 1] = (pad_z - f.vertical) / m_vertical - g[2];
                        [pad_y, pad_z]
                    }
                };
                deck[3 * j] += carried[0];
                deck[3 * j + 1] += carried[1];
                deck[3 * j + 2] += side * b * carried[1];
                wheels.push(f);
            }
            yaw_acc[j] = (moment - k_yaw * psi[j] - c_yaw * psid[j]) / inertia;
        }
        let fw = DVector::from_column_slice(&force)
            - self.kvw.tr_mul(&x)
            - self.cvw.tr_mul(&xd)
            - &self.kww * &q
            - &self.cww * &qd
            - &self.statics;
        let mut qdd = &self.mw_inv * fw;
        for j in 0..nt {
            qdd[3 * j] -= g[1];
            qdd[3 * j + 1] -= g[2];
        }
        let mut rate = Vec::with_capacity(2 * m);
        rate.extend_from_slice(&s[m..]);
        rate.extend(xdd.iter());
        rate.extend(qdd.iter());
        rate.extend(yaw_acc);
        rate.extend(rail_acc);
        Rate {
            rate,
            force,
            deck,
            wheels,
        }
    }

    /// The car's candidate over a step of `dt` to rails `rails_end` and
    /// the car's ground acceleration `g_end` at its end (its lateral part
    /// `unbalanced` the car's curving), at speed `speed`; fills `state`'s
    /// candidate free-DOF state and end force for the indicators.
    pub fn step(
        &self,
        car: &mut ContactCar,
        state: &mut CarState,
        (rails_end, g_end, unbalanced): (&[RailMotion], [f64; 3], f64),
        speed: f64,
        (t0, dt): (f64, f64),
    ) {
        if !car.started {
            self.place_on_rails(car, rails_end, speed);
        }
        // The sub-step the contact file allows, for accuracy.
        let h_accurate = dt / (dt / self.substep).ceil().max(1.0);
        car.rails_next.copy_from_slice(rails_end);
        car.ground_next = g_end;
        let rails_at = |tau: f64| -> Vec<RailMotion> {
            car.rails
                .iter()
                .zip(rails_end)
                .map(|(a, b)| railquake_core::contact::rail_motion_between(a, b, dt, tau))
                .collect()
        };
        let ground_at = |tau: f64| -> [f64; 3] {
            core::array::from_fn(|c| car.ground[c] + tau * (g_end[c] - car.ground[c]))
        };
        let eval =
            |tau: f64, s: &[f64]| self.rate(s, &rails_at(tau), (ground_at(tau), unbalanced), speed);
        let axpy = |s: &[f64], k: &[f64], c: f64| -> Vec<f64> {
            s.iter().zip(k).map(|(a, b)| a + c * b).collect()
        };
        let mut s = car.state.clone();
        let mut findings = StepFindings::default();
        let mut deck_before = DVector::from_column_slice(&car.deck_load);
        let mut mean = DVector::zeros(deck_before.len());
        let mut before = car.interference.clone();
        // The step's start: its rate, and the wheels' forces the first
        // sub-step's creep bound takes (those of the state, not of an
        // earlier coupling pass's candidate).
        let start = eval(0.0, &s);
        let mut rate = start.rate;
        let mut force = Vec::new();
        let mut wheels_now = start.wheels;
        let mut done = 0.0;
        while done < 1.0 {
            // The rest of the step in equal sub-steps, none longer than the
            // accurate one nor than the creep's stability allows now.
            // (At most a thousand times shorter: a faster decay is a state
            // gone wrong, which the step's finiteness check then catches.)
            let stable = CREEP_STABILITY / self.creep_decay_rate(&wheels_now, speed);
            let longest = h_accurate.min(stable).max(1e-3 * h_accurate);
            let rest = (1.0 - done) * dt;
            let h = rest / (rest / longest * (1.0 - 1e-12)).ceil().max(1.0);
            let (ta, tb) = (done, (done + h / dt).min(1.0));
            let tm = 0.5 * (ta + tb);
            let k1 = rate;
            let k2 = eval(tm, &axpy(&s, &k1, 0.5 * h)).rate;
            let k3 = eval(tm, &axpy(&s, &k2, 0.5 * h)).rate;
            let k4 = eval(tb, &axpy(&s, &k3, h)).rate;
            for (i, v) in s.iter_mut().enumerate() {
                *v += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            let at_end = eval(tb, &s);
            rate = at_end.rate;
            let deck_after = DVector::from_column_slice(&at_end.deck);
            mean += (&deck_before + &deck_after) * (0.5 * (tb - ta));
            deck_before = deck_after;
            self.observe(
                &at_end.wheels,
                &mut before,
                (t0 + ta * dt, h),
                &mut findings,
            );
            car.interference_next = at_end.wheels.iter().map(|w| w.interference).collect();
            car.deck_load_next = at_end.deck;
            wheels_now.clone_from(&at_end.wheels);
            car.wheels = at_end.wheels;
            force = at_end.force;
            findings.substeps += 1;
            done = if tb >= 1.0 - 1e-12 { 1.0 } else { tb };
        }
        car.mean_deck_load = mean;
        car.findings = findings;
        let (nf, m) = (self.nf, self.len() / 2);
        state.next = [
            DVector::from_column_slice(&s[..nf]),
            DVector::from_column_slice(&s[m..m + nf]),
            DVector::from_column_slice(&rate[m..m + nf]),
        ];
        state.r = DVector::from_column_slice(&force);
        car.next = s;
    }

    /// An upper bound of the fastest decay rate λ \[1/s\] the creep forces
    /// give the state with the wheels' forces `wheels` at `speed`: a
    /// creep force −f ξ with ξ = (slip velocity)/V acts as a damper f/V
    /// (the saturation's slope is at most 1), between the wheelset and the
    /// rail under it (their inverse masses add) and, through the wheels' b
    /// either side, on the yaw (2b²f/V over I_z). f = G ab max(C₁₁, C₂₂)
    /// summed over the wheel's candidates: with the wheel's normal force N
    /// shared among n of them, Σ N_k^{2/3} ≤ n^{1/3} N^{2/3} (concavity), so
    /// f ≤ n^{1/3} G max(area_unit·C) N^{2/3}. The wheelset's inverse mass
    /// in the contact's tangent (cos γ, sin γ) on (Y, Z + σbΘ) is at most
    /// (√A_YY + √A_ZZ + b√A_ΘΘ)² of its inverse mass matrix A (|A_ij| ≤
    /// √(A_ii A_jj)). V = max(V, V_c). At 300 km/h this is some 10³ s⁻¹ and
    /// the accurate sub-step rules; on a standing train on its pads some
    /// 10⁵ s⁻¹, and the sub-steps shorten to some 10 µs.
    fn creep_decay_rate(&self, wheels: &[WheelForce], speed: f64) -> f64 {
        let v = speed.max(self.law.min_speed);
        let rail = self
            .track
            .map_or(0.0, |t| 1.0 / t.rail_mass.0.min(t.rail_mass.1));
        let b = self.law.b;
        let (inertia, _, _) = self.yaw;
        let mut fastest: f64 = 0.0;
        for (i, w) in wheels.iter().enumerate() {
            if w.normal <= 0.0 {
                continue;
            }
            let j = i / 2;
            let a = |c: usize| self.mw_inv[(3 * j + c, 3 * j + c)].max(0.0).sqrt();
            let wheelset = (a(0) + a(1) + b * a(2)).powi(2);
            let Some(row) = self.table.at(w.shift) else {
                continue;
            };
            let candidates = core::iter::once(row.tread).chain(row.flange);
            let (count, widest) = candidates.fold((0.0f64, 0.0f64), |(n, m), c| {
                (n + 1.0, m.max(c.area_unit * c.kalker[0].max(c.kalker[1])))
            });
            let f = self.law.shear * widest * count.cbrt() * w.normal.cbrt().powi(2);
            fastest = fastest
                .max(f / v * (rail + wheelset))
                .max(2.0 * b * b * f / (v * inertia));
        }
        fastest
    }

    /// Events, lift, shift and derailment at a sub-step's end (the sub-step
    /// from `t` over `h`), against each wheel's interference `before`.
    fn observe(
        &self,
        wheels: &[WheelForce],
        before: &mut [f64],
        (t, h): (f64, f64),
        out: &mut StepFindings,
    ) {
        for (i, (w, was)) in wheels.iter().zip(before.iter_mut()).enumerate() {
            let (j, side) = (i / 2, Side::of(i));
            let (touching, touched) = (w.interference > 0.0, *was > 0.0);
            if touching != touched {
                let f = railquake_core::contact::crossing_fraction(*was, w.interference);
                let kind = if touched {
                    EventKind::Detach
                } else {
                    EventKind::Recontact
                };
                out.events.push((j, side, kind, t + f * h));
            }
            *was = w.interference;
            // Off the table's reach the wheel is off its rail head: no gap
            // to measure (its derailment is the climb's, below).
            let lift = if w.on_table {
                (-w.interference).max(0.0)
            } else {
                0.0
            };
            out.peak_lift = out.peak_lift.max(lift);
            out.peak_normal = out.peak_normal.max(w.normal);
            out.peak_shift = out.peak_shift.max(w.shift);
            // A wheel higher than its flange is off the rail whatever its
            // shift; one on its rail past the climb shift has climbed.
            let mode = if lift > self.flange_height {
                Some(DerailmentMode::WheelLift)
            } else if w.shift >= self.table.header().climb_shift || !w.on_table {
                Some(DerailmentMode::FlangeClimb)
            } else {
                None
            };
            if let (Some(mode), None) = (mode, out.derailment) {
                out.derailment = Some((j, side, mode, t + h));
            }
        }
    }

    /// After a jump in time (a gap in the input): the wheelsets are put
    /// onto the rails again at the next step, as at the start, instead of
    /// being swept across the rails' change over one step.
    pub fn restart(car: &mut ContactCar) {
        car.started = false;
    }

    /// Makes the candidate the state at t_n+1.
    pub fn commit(car: &mut ContactCar) {
        std::mem::swap(&mut car.state, &mut car.next);
        std::mem::swap(&mut car.rails, &mut car.rails_next);
        car.ground = car.ground_next;
        std::mem::swap(&mut car.deck_load, &mut car.deck_load_next);
        std::mem::swap(&mut car.interference, &mut car.interference_next);
    }

    /// Each wheel's lateral and vertical force at the last step's end
    /// (left then right per wheelset) \[N\].
    pub fn wheel_forces(car: &ContactCar) -> impl Iterator<Item = (usize, Side, &WheelForce)> {
        car.wheels
            .iter()
            .enumerate()
            .map(|(i, w)| (i / 2, Side::of(i), w))
    }

    /// Wheelset j's wheel forces as the indicators take them: each wheel's
    /// Y towards the track centre and its Q, from its own contacts.
    pub fn indicator_forces(car: &ContactCar, j: usize) -> WheelForces {
        let wheel = |k: usize| car.wheels.get(2 * j + k).copied().unwrap_or_default();
        let (l, r) = (wheel(0), wheel(1));
        WheelForces {
            lateral: [
                l.flange_side_lateral(Side::Left.sign()),
                r.flange_side_lateral(Side::Right.sign()),
            ],
            vertical: [l.vertical, r.vertical],
        }
    }
}

//! One car's step on nonlinear contact (docs/engine.md, "nonlinear
//! contact"), partitioned: the car's free DOFs take the engine's Newmark
//! step, its wheelsets (and the rails under them) take sub-steps.
//!
//! 1. The car steps to t_n+1 with its wheelsets' motion predicted
//!    (q* = q + dt q̇ + dt²/2 q̈), by the condensed Newmark step of the linked
//!    engine (`TypeData::finish`); its suspension force on each wheelset is
//!    then linear between t_n and t_n+1.
//! 2. Each wheelset, independently, takes sub-steps h ≤ the package's
//!    sub-step over the step, the deck's rails between their states at t_n
//!    and at t_n+1 as the cubic Hermite of their (u, u̇), the ground linear.
//!    The integrator is leapfrog (a half kick, then per sub-step a drift
//!    and a kick, the last one half: symplectic and of second order for the
//!    position forces, the Hertz springs among them) with each kick
//!    implicit in the dampers and the creep, (M + κ D) Δv = κ F for a kick
//!    of length κ, F at the positions after the drift and the velocities
//!    before the kick: for a damper alone the velocity falls by 1/(1 + hλ)
//!    a sub-step, monotonically at any hλ, so the creep's decay rate (some
//!    10⁵ s⁻¹ on a standing train's rail masses, where an explicit kick
//!    would diverge) never sets h: accuracy does. One evaluation and one
//!    factor per sub-step.
//! 3. The car's step is finished again with the wheelsets' actual motion
//!    at t_n+1; the deck takes the trapezoidal mean of the load it carried
//!    over the sub-steps.
//!
//! Contact events are found at sub-step ends and timed by linear
//! interpolation of the interference, as in the full-order model.

use super::dynamics::{Dofs, Evaluation, Surroundings, DOFS, RAIL};
use super::model::ContactType;
use crate::engine::peaks::{ContactPeaks, Derailment, Peak, WheelEvent};
use crate::engine::vehicle::{CarState, TypeData};
use crate::indicators::WheelForces;
use crate::linalg::Cholesky;
use crate::newmark::Newmark;
use crate::package::format::capacity::MAX_TRACK_BODIES;

use super::super::MAX_FREE_DOFS as MAX_N;

/// How a wheel left its rail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DerailmentMode {
    /// Its flange's contact reached the flange's tip (or the wheel left the
    /// contact table's reach).
    FlangeClimb,
    /// It lifted higher than its flange.
    WheelLift,
}

impl DerailmentMode {
    /// "flange_climb" or "wheel_lift".
    pub fn name(self) -> &'static str {
        match self {
            Self::FlangeClimb => "flange_climb",
            Self::WheelLift => "wheel_lift",
        }
    }
}

/// A wheel's forces at a step's end, as the indicators take them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(in crate::engine) struct WheelEnd {
    /// Y: the rail's lateral force on the wheel towards the track centre
    /// (`WheelForce::flange_side_lateral`) \[N\].
    pub(in crate::engine) flange_lateral: f64,
    /// Q: the vertical force \[N\].
    pub(in crate::engine) vertical: f64,
    /// Largest interference of its candidates (negative: the gap) \[m\].
    pub(in crate::engine) interference: f64,
    /// The loaded flange contact's rise over the centred wheel \[m\] (0
    /// without flange contact).
    pub(in crate::engine) flange_rise: f64,
}

/// What one car's step found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(in crate::engine) struct StepFindings {
    /// Largest wheel lift \[m\] and its wheelset.
    pub(in crate::engine) lift: (f64, usize),
    /// Largest rise of a loaded flange contact over the centred wheel's
    /// \[m\], and its wheelset.
    pub(in crate::engine) climb: (f64, usize),
    /// Detachments and transitions into flange contact.
    pub(in crate::engine) detachments: u32,
    pub(in crate::engine) flange_contacts: u32,
    /// The step's first detachment: time, wheelset, side (0 left).
    pub(in crate::engine) first_detachment: Option<(f64, usize, usize)>,
    /// The first derailment: time, wheelset, side (0 left), mode.
    pub(in crate::engine) derailment: Option<(f64, usize, usize, DerailmentMode)>,
    /// The step's end \[s\].
    pub(in crate::engine) t_end: f64,
    /// Whether every sub-step stayed finite.
    pub(in crate::engine) finite: bool,
}

/// One free wheelset at t_n.
#[derive(Clone, Copy, Debug, Default)]
struct WheelsetState {
    /// Its DOFs and their rates.
    pos: Dofs,
    vel: Dofs,
    /// q̈ of (Y, Z, Θ) (the predictor's).
    acc: [f64; 3],
    /// The deck's rails under it: (u, u̇).
    rails: [[f64; 3]; 2],
    /// The suspension's force on it.
    suspension: [f64; 3],
}

impl WheelsetState {
    const REST: Self = Self {
        pos: [0.0; DOFS],
        vel: [0.0; DOFS],
        acc: [0.0; 3],
        rails: [[0.0; 3]; 2],
        suspension: [0.0; 3],
    };
}

/// A car's free wheelsets between steps.
#[derive(Clone, Copy, Debug)]
pub(in crate::engine) struct ContactCar {
    /// Each wheelset at t_n.
    wheelsets: [WheelsetState; MAX_TRACK_BODIES],
    /// The vehicle's ground acceleration and a_u at t_n.
    ground: [f64; 3],
    unbalanced: f64,
    /// Each wheel's forces at the last step's end.
    pub(in crate::engine) wheels: [WheelEnd; 2 * MAX_TRACK_BODIES],
    /// What the last step found.
    pub(in crate::engine) findings: StepFindings,
    /// Whether the wheelsets have been put on their rails.
    started: bool,
}

impl ContactCar {
    /// Before its first step: the wheelsets are put on the rails where the
    /// first step begins.
    pub(in crate::engine) const REST: Self = Self {
        wheelsets: [WheelsetState::REST; MAX_TRACK_BODIES],
        ground: [0.0; 3],
        unbalanced: 0.0,
        wheels: [WheelEnd {
            flange_lateral: 0.0,
            vertical: 0.0,
            interference: 0.0,
            flange_rise: 0.0,
        }; 2 * MAX_TRACK_BODIES],
        findings: StepFindings {
            lift: (0.0, 0),
            climb: (0.0, 0),
            detachments: 0,
            flange_contacts: 0,
            first_detachment: None,
            derailment: None,
            t_end: 0.0,
            finite: true,
        },
        started: false,
    };

    /// Keeps wheelset j's state at t_n.
    fn keep(&mut self, j: usize, state: WheelsetState) {
        if let Some(w) = self.wheelsets.get_mut(j) {
            *w = state;
        }
    }

    /// Wheelset j at t_n.
    fn wheelset(&self, j: usize) -> WheelsetState {
        self.wheelsets.get(j).copied().unwrap_or_default()
    }

    /// After a jump in time: put on the rails again at the next step.
    pub(in crate::engine) fn restart(&mut self) {
        self.started = false;
    }

    /// Wheelset j's wheel forces as the indicators take them: each wheel's
    /// Y towards the track centre and its Q.
    pub(in crate::engine) fn wheel_forces(&self, j: usize) -> WheelForces {
        let wheel = |k: usize| self.wheels.get(2 * j + k).copied().unwrap_or_default();
        let (l, r) = (wheel(0), wheel(1));
        WheelForces {
            lateral: [l.flange_lateral, r.flange_lateral],
            vertical: [l.vertical, r.vertical],
        }
    }

    /// The last step's findings as car `car`'s contact peaks.
    pub(in crate::engine) fn peaks(&self, ty: &ContactType<'_>, car: usize) -> ContactPeaks {
        let f = &self.findings;
        let t = f.t_end;
        let peak = |(value, wheelset): (f64, usize)| Peak {
            value,
            t,
            car,
            wheelset,
        };
        ContactPeaks {
            wheel_lift: peak(f.lift),
            flange_climb: peak(f.climb),
            flange_height: ty.table.header().flange_height,
            detachments: f.detachments,
            flange_contacts: f.flange_contacts,
            first_detachment: f.first_detachment.map(|(t, wheelset, side)| WheelEvent {
                t,
                car,
                wheelset,
                side,
            }),
            derailment: f.derailment.map(|(t, wheelset, side, mode)| Derailment {
                t,
                car,
                wheelset,
                side,
                mode,
            }),
        }
    }
}

/// The suspension's force on wheelset j, K_vwᵀ x + C_vwᵀ ẋ.
fn suspension(ty: &ContactType<'_>, j: usize, x: &[f64; MAX_N], xd: &[f64; MAX_N]) -> [f64; 3] {
    let (Some(kt), Some(ct)) = (ty.kvw_t.get(j), ty.cvw_t.get(j)) else {
        return [0.0; 3];
    };
    core::array::from_fn(|c| {
        let (Some(k), Some(d)) = (kt.get(c), ct.get(c)) else {
            return 0.0;
        };
        k.iter().zip(x).take(ty.nf).map(|(a, b)| a * b).sum::<f64>()
            + d.iter()
                .zip(xd)
                .take(ty.nf)
                .map(|(a, b)| a * b)
                .sum::<f64>()
    })
}

/// The deck's rails under wheelset j at t_n+1, from the pass that linked
/// them (car.u and car.ud hold them).
fn rails_at_end(car: &CarState, j: usize) -> [[f64; 3]; 2] {
    let at = |v: &[f64], c: usize| v.get(3 * j + c).copied().unwrap_or(0.0);
    [
        core::array::from_fn(|c| at(&car.u, c)),
        core::array::from_fn(|c| at(&car.ud, c)),
    ]
}

fn lerp3(a: &[f64; 3], b: &[f64; 3], f: f64) -> [f64; 3] {
    let mut out = *a;
    for (o, (x, y)) in out.iter_mut().zip(a.iter().zip(b)) {
        *o = x + f * (y - x);
    }
    out
}

/// The step's two ends of what a car's wheelsets feel.
struct StepEnds<'s> {
    cc: &'s ContactCar,
    rails_end: [[[f64; 3]; 2]; MAX_TRACK_BODIES],
    suspension_end: [[f64; 3]; MAX_TRACK_BODIES],
    ground_end: [f64; 3],
    unbalanced_end: f64,
    speed: f64,
    dt: f64,
}

impl StepEnds<'_> {
    /// Wheelset j's surroundings at τ ∈ [0, 1] of the step.
    fn at(&self, j: usize, tau: f64) -> Surroundings {
        let start = self.cc.wheelset(j);
        let r1 = self.rails_end.get(j).copied().unwrap_or_default();
        let s1 = self.suspension_end.get(j).copied().unwrap_or_default();
        Surroundings {
            rails: crate::contact::rail_motion_between(&start.rails, &r1, self.dt, tau),
            suspension: lerp3(&start.suspension, &s1, tau),
            ground: lerp3(&self.cc.ground, &self.ground_end, tau),
            unbalanced: self.cc.unbalanced + tau * (self.unbalanced_end - self.cc.unbalanced),
            speed: self.speed,
        }
    }
}

/// M + κ D over the first n DOFs, factored, for a kick of length κ.
fn kick_matrix(m: &[Dofs; DOFS], e: &Evaluation, kappa: f64, n: usize) -> Option<Cholesky<DOFS>> {
    let mut a = *m;
    for (row, drow) in a.iter_mut().zip(e.damping.iter()) {
        for (x, d) in row.iter_mut().zip(drow) {
            *x += kappa * d;
        }
    }
    Cholesky::leading(&a, n).ok()
}

/// A kick of length κ: v += (M + κ D)⁻¹ κ f, implicit in the dampers (the
/// force taken at the kick's end velocity, linearly through D).
fn kick(v: &mut Dofs, factor: &Cholesky<DOFS>, f: &Dofs, kappa: f64) {
    let mut dv = f.map(|x| kappa * x);
    factor.solve(&mut dv);
    for (x, d) in v.iter_mut().zip(dv) {
        *x += d;
    }
}

/// f − D (v − v_eval): the force of an evaluation moved to velocity v.
fn moved_force(e: &Evaluation, v: &Dofs, v_eval: &Dofs) -> Dofs {
    core::array::from_fn(|i| {
        let d = e.damping.get(i).copied().unwrap_or([0.0; DOFS]);
        let shift: f64 = d
            .iter()
            .zip(v.iter().zip(v_eval))
            .map(|(dik, (a, b))| dik * (a - b))
            .sum();
        e.force.get(i).copied().unwrap_or(0.0) - shift
    })
}

/// The car's step to t_n+1 (module docs). `car` holds the car's state at
/// t_n, its step constants (`TypeData::prepare` done) and, in u and u̇,
/// the deck's rails under its wheelsets at t_n+1; `unbalanced` is the part
/// of car.acc's lateral that is the curve's. On return car.x1.. is the
/// car's state at t_n+1, car.r the deck's load per wheelset (its mean over
/// the step), and `cc` the wheelsets at t_n+1.
#[allow(clippy::too_many_arguments)]
pub(in crate::engine) fn step(
    ty: &ContactType<'_>,
    data: &TypeData<'_>,
    nm: &Newmark,
    car: &mut CarState,
    cc: &mut ContactCar,
    (unbalanced, speed): (f64, f64),
    (t0, dt): (f64, f64),
) {
    let nt = ty.nt;
    let mut rails_end = [[[0.0; 3]; 2]; MAX_TRACK_BODIES];
    for (j, r) in rails_end.iter_mut().enumerate().take(nt) {
        *r = rails_at_end(car, j);
    }
    if !cc.started {
        place_on_rails(ty, car, cc, &rails_end, (car.acc, unbalanced));
    }
    // 1. The car with its wheelsets predicted.
    for j in 0..nt {
        let WheelsetState {
            pos: q,
            vel: qd,
            acc: qdd,
            ..
        } = cc.wheelset(j);
        for (c, ((x, v), a)) in q.iter().zip(qd).zip(qdd).enumerate() {
            let k = 3 * j + c;
            if let (Some(u), Some(ud)) = (car.u.get_mut(k), car.ud.get_mut(k)) {
                *u = x + dt * v + 0.5 * dt * dt * a;
                *ud = v + dt * a;
            }
        }
    }
    data.finish(car, nm, true);
    let mut suspension_end = [[0.0; 3]; MAX_TRACK_BODIES];
    for (j, s) in suspension_end.iter_mut().enumerate().take(nt) {
        *s = suspension(ty, j, &car.x1, &car.xd1);
    }
    // 2. The wheelsets' sub-steps.
    let ends = StepEnds {
        cc,
        rails_end,
        suspension_end,
        ground_end: car.acc,
        unbalanced_end: unbalanced,
        speed,
        dt,
    };
    let substeps = libm::ceil(dt / ty.substep).clamp(1.0, 1e4) as usize;
    let h = dt / substeps as f64;
    let mut out = WheelsetsAfter::default();
    let mut findings = StepFindings {
        finite: true,
        t_end: t0 + dt,
        ..StepFindings::default()
    };
    for j in 0..nt {
        let after = substep_wheelset(ty, j, &ends, (substeps, h), (t0, &mut findings));
        out.set(j, after);
    }
    // 3. The car finished with the wheelsets' motion, and what carries over.
    for j in 0..nt {
        let w = out.get(j);
        for (c, ((x, v), load)) in w.pos.iter().zip(w.vel).zip(w.mean_deck).enumerate() {
            let k = 3 * j + c;
            if let (Some(u), Some(ud), Some(r)) =
                (car.u.get_mut(k), car.ud.get_mut(k), car.r.get_mut(k))
            {
                *u = *x;
                *ud = v;
                *r = load;
            }
        }
    }
    data.finish(car, nm, true);
    for j in 0..nt {
        let w = out.get(j);
        cc.keep(
            j,
            WheelsetState {
                pos: w.pos,
                vel: w.vel,
                acc: w.acc,
                rails: rails_end.get(j).copied().unwrap_or_default(),
                suspension: suspension(ty, j, &car.x1, &car.xd1),
            },
        );
        for k in 0..2 {
            if let (Some(slot), Some(end)) = (cc.wheels.get_mut(2 * j + k), w.wheels.get(k)) {
                *slot = *end;
            }
        }
    }
    cc.ground = car.acc;
    cc.unbalanced = unbalanced;
    cc.findings = findings;
}

/// One wheelset at a step's end.
#[derive(Clone, Copy, Debug, Default)]
struct WheelsetAfter {
    pos: Dofs,
    vel: Dofs,
    acc: [f64; 3],
    mean_deck: [f64; 3],
    wheels: [WheelEnd; 2],
}

/// The wheelsets of a car at a step's end.
#[derive(Default)]
struct WheelsetsAfter([Option<WheelsetAfter>; MAX_TRACK_BODIES]);

impl WheelsetsAfter {
    fn set(&mut self, j: usize, w: WheelsetAfter) {
        if let Some(slot) = self.0.get_mut(j) {
            *slot = Some(w);
        }
    }

    fn get(&self, j: usize) -> WheelsetAfter {
        self.0.get(j).copied().flatten().unwrap_or_default()
    }
}

/// A wheel's end forces from an evaluation.
fn wheel_ends(e: &Evaluation) -> [WheelEnd; 2] {
    let [left, right] = e.wheels;
    [(left, 1.0), (right, -1.0)].map(|(w, side)| WheelEnd {
        flange_lateral: w.flange_side_lateral(side),
        vertical: w.vertical,
        interference: if w.on_table {
            w.interference
        } else {
            f64::NEG_INFINITY
        },
        flange_rise: if w.flange_normal > 0.0 {
            w.flange_rise
        } else {
            0.0
        },
    })
}

/// Wheelset j's sub-steps over the step (module docs).
fn substep_wheelset(
    ty: &ContactType<'_>,
    j: usize,
    ends: &StepEnds<'_>,
    (substeps, h): (usize, f64),
    (t0, findings): (f64, &mut StepFindings),
) -> WheelsetAfter {
    let n = ty.dofs();
    let m = ty.mass_matrix(j);
    let half_h = 0.5 * h;
    let WheelsetState {
        pos: mut x,
        vel: mut v,
        ..
    } = ends.cc.wheelset(j);
    let mut e = ty.evaluate(j, (&x, &v), &ends.at(j, 0.0));
    let mut deck_before = e.deck;
    let mut mean = [0.0; 3];
    let mut before = wheel_ends(&e);
    // Half a kick to v_1/2; then per sub-step a drift, an evaluation at
    // (x_k+1, v_k+1/2) and a whole kick to v_k+3/2, the last one half.
    let mut kick_length = half_h;
    let mut v_eval = v;
    for k in 0..substeps {
        let Some(factor) = kick_matrix(&m, &e, kick_length, n) else {
            findings.finite = false;
            break;
        };
        kick(&mut v, &factor, &e.force, kick_length);
        for (xi, vi) in x.iter_mut().zip(v.iter()).take(n) {
            *xi += h * vi;
        }
        let tau = (k + 1) as f64 / substeps as f64;
        e = ty.evaluate(j, (&x, &v), &ends.at(j, tau));
        v_eval = v;
        for (acc, (d0, d1)) in mean.iter_mut().zip(deck_before.iter().zip(e.deck)) {
            *acc += 0.5 * (d0 + d1) / substeps as f64;
        }
        deck_before = e.deck;
        let now = wheel_ends(&e);
        observe(ty, j, (&before, &now), (t0 + h * k as f64, h), findings);
        before = now;
        kick_length = h;
    }
    // The last half kick: the velocities at t_n+1.
    match kick_matrix(&m, &e, half_h, n) {
        Some(factor) => kick(&mut v, &factor, &e.force, half_h),
        None => findings.finite = false,
    }
    if !x.iter().chain(v.iter()).all(|z| z.is_finite()) {
        findings.finite = false;
    }
    // q̈ at the end, for the next predictor: M_ww⁻¹ of the force moved to
    // the end velocity (the ground's inertia is in it).
    let f = moved_force(&e, &v, &v_eval);
    let mass = ty.mass.get(j).copied().unwrap_or_default();
    let acc = Cholesky::<3>::leading(&mass, 3).map_or([0.0; 3], |c| {
        let mut a = [f[0], f[1], f[2]];
        c.solve(&mut a);
        a
    });
    WheelsetAfter {
        pos: x,
        vel: v,
        acc,
        mean_deck: mean,
        wheels: before,
    }
}

/// Events, lift, climb and derailment at a sub-step's end (the sub-step
/// from `t` over `h`), against each wheel's state `before`.
fn observe(
    ty: &ContactType<'_>,
    j: usize,
    (before, now): (&[WheelEnd; 2], &[WheelEnd; 2]),
    (t, h): (f64, f64),
    out: &mut StepFindings,
) {
    let header = ty.table.header();
    for (side, (was, is)) in before.iter().zip(now).enumerate() {
        let (touching, touched) = (is.interference > 0.0, was.interference > 0.0);
        if touched && !touching {
            out.detachments += 1;
            // The earliest of the car's wheelsets, which take their
            // sub-steps one after another.
            let at = t + crate::contact::crossing_fraction(was.interference, is.interference) * h;
            if out.first_detachment.is_none_or(|(first, _, _)| at < first) {
                out.first_detachment = Some((at, j, side));
            }
        }
        if is.flange_rise > 0.0 && was.flange_rise <= 0.0 {
            out.flange_contacts += 1;
        }
        // Off the table's reach (interference −∞) the wheel is off its rail
        // head: no gap to measure, and its derailment is the climb's.
        let lift = if is.interference.is_finite() {
            (-is.interference).max(0.0)
        } else {
            0.0
        };
        if lift > out.lift.0 {
            out.lift = (lift, j);
        }
        let climb = is.flange_rise;
        if climb > out.climb.0 {
            out.climb = (climb, j);
        }
        let mode = if !is.interference.is_finite() {
            Some(DerailmentMode::FlangeClimb)
        } else if lift > header.flange_height {
            Some(DerailmentMode::WheelLift)
        } else {
            None
        };
        // The earliest of the car's wheelsets (as the detachment's).
        let earlier = out.derailment.is_none_or(|(first, ..)| t + h < first);
        if let (Some(mode), true) = (mode, earlier) {
            out.derailment = Some((t + h, j, side, mode));
        }
    }
}

/// Before the first step: each wheelset at rest on the rails where it
/// stands, the rails on their pads at the deck's rail line.
fn place_on_rails(
    ty: &ContactType<'_>,
    car: &CarState,
    cc: &mut ContactCar,
    rails: &[[[f64; 3]; 2]; MAX_TRACK_BODIES],
    (ground, unbalanced): ([f64; 3], f64),
) {
    let b = ty.law.b;
    for j in 0..ty.nt {
        let [u, ud] = rails.get(j).copied().unwrap_or_default();
        let [uy, uz, ut] = u;
        let [vy, vz, vt] = ud;
        let (mut p, mut v) = ([0.0; DOFS], [0.0; DOFS]);
        (p[0], p[1], p[2], v[0], v[1], v[2]) = (uy, uz, ut, vy, vz, vt);
        if ty.rail.is_some() {
            // Left rail then right: (y, z) each, at the deck's rail line.
            (p[RAIL], p[RAIL + 1], p[RAIL + 2], p[RAIL + 3]) = (uy, uz + b * ut, uy, uz - b * ut);
            (v[RAIL], v[RAIL + 1], v[RAIL + 2], v[RAIL + 3]) = (vy, vz + b * vt, vy, vz - b * vt);
        }
        cc.keep(
            j,
            WheelsetState {
                pos: p,
                vel: v,
                acc: [0.0; 3],
                rails: [u, ud],
                suspension: suspension(ty, j, &car.x, &car.xd),
            },
        );
    }
    cc.ground = ground;
    cc.unbalanced = unbalanced;
    cc.started = true;
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing, clippy::unwrap_used)]
    use std::vec::Vec;

    use super::*;
    use crate::contact::table::{row_bytes, TableHeader};
    use crate::contact::{Candidate, ContactLaw, ContactTable, Row};
    use crate::package::RailSupport;

    const CONICITY: f64 = 0.05;
    const STIFFNESS: f64 = 1.0e11;
    const WHEELSET_MASS: f64 = 2000.0;
    const LOAD: f64 = 70e3;

    /// A cone on a flat head: the tread's rise λ s, its angle atan λ, its
    /// rolling radius r₀ + λ s, one Hertz constant; no flange.
    fn cone_table() -> Vec<u8> {
        let rows = 81;
        let header = TableHeader {
            rows,
            tape_radius: 0.43,
            centre_radius: 0.43,
            first_shift: -0.04,
            step: 1e-3,
            centre_height: 0.43,
            climb_shift: 0.03,
            flange_height: 0.028,
        };
        let mut blob = header.to_bytes().to_vec();
        for k in 0..rows {
            let s = -0.04 + 1e-3 * k as f64;
            let tread = Candidate {
                rise: CONICITY * s,
                angle: libm::atan(CONICITY),
                radius: 0.43 + CONICITY * s,
                wheel_s: -s,
                stiffness: STIFFNESS,
                area_unit: 1e-9,
                kalker: [4.0, 3.5, 1.5],
            };
            let row = Row {
                shift: s,
                tread,
                flange: None,
            };
            blob.extend_from_slice(&row_bytes(&row, 0.43));
        }
        blob
    }

    /// A wheelset of mass m (roll inertia 1000 kg m²) carrying 2 × 70 kN
    /// on rails of 100 kg on undamped pads of 85 MN/m, without friction
    /// (no creep), suspension or damping.
    fn frictionless<'t>(table: ContactTable<&'t [u8]>) -> ContactType<'t> {
        let law = ContactLaw {
            shear: 8e10,
            friction: 0.0,
            r0: 0.43,
            b: 0.7465,
            min_speed: 1.0,
        };
        let rail = RailSupport {
            rail_mass: (80.0, 100.0),
            lateral: (2.7e7, 0.0),
            vertical: (8.5e7, 0.0),
            bending_lengths: (0.68, 0.85),
        };
        let mut ty =
            ContactType::unfilled((table, law), (0, 1), ((967.0, 0.0, 0.0), Some(rail), 1e-4));
        ty.mass[0] = [
            [WHEELSET_MASS, 0.0, 0.0],
            [0.0, WHEELSET_MASS, 0.0],
            [0.0, 0.0, 1000.0],
        ];
        ty.statics[0] = [0.0, 2.0 * LOAD, 0.0];
        for i in 0..2 {
            ty.wheel_loads[i] = LOAD;
            ty.static_interference[i] = law.static_interference(&ty.table, LOAD, 0.0);
        }
        ty
    }

    /// A 1 ms step of a standing wheelset on still rails and ground,
    /// without suspension.
    fn still(cc: &ContactCar) -> StepEnds<'_> {
        StepEnds {
            cc,
            rails_end: [[[0.0; 3]; 2]; MAX_TRACK_BODIES],
            suspension_end: [[0.0; 3]; MAX_TRACK_BODIES],
            ground_end: [0.0; 3],
            unbalanced_end: 0.0,
            speed: 0.0,
            dt: 1e-3,
        }
    }

    /// The energy: kinetic, the statics' W_N Z (the weight, q being
    /// measured from static equilibrium), the pads' ½ k ρ² − P₀ ρ_z and
    /// each wheel's Hertz energy (2/5) C_H cos^{5/2}γ Δ^{5/2} with
    /// Δ = λ σ (Y − y_r) + Δ₀ − (Z + σ b Θ − z_r): with tan γ = λ the
    /// contact's normal force is −∂/∂q of it, lateral part included.
    fn energy(ty: &ContactType<'_>, x: &Dofs, v: &Dofs) -> f64 {
        let pads = ty.rail.unwrap();
        let cos = libm::cos(libm::atan(CONICITY));
        let m = ty.mass_matrix(0);
        let mut e = 2.0 * LOAD * x[1];
        for i in 0..DOFS {
            for k in 0..DOFS {
                e += 0.5 * v[i] * m[i][k] * v[k];
            }
        }
        for (k, side) in [1.0, -1.0].into_iter().enumerate() {
            let (y, z) = (x[RAIL + 2 * k], x[RAIL + 2 * k + 1]);
            e += 0.5 * pads.lateral.0 * y * y + 0.5 * pads.vertical.0 * z * z - LOAD * z;
            let wheel = x[1] + side * ty.law.b * x[2];
            let delta: f64 = CONICITY * side * (x[0] - y) + ty.static_interference[k] - (wheel - z);
            if delta > 0.0 {
                e += 0.4 * STIFFNESS * cos.powf(2.5) * delta.powf(2.5);
            }
        }
        e
    }

    /// A wheelset let fall from 1 mm above its static place, without
    /// damping or creep, over 0.5 s in `n` sub-steps per 1 ms step: the
    /// worst energy error, the drift of its mean (last 0.1 s against the
    /// first), the fall's energy and the detachments.
    fn fall(n: usize) -> (f64, f64, f64, u32) {
        let blob = cone_table();
        let table = ContactTable::parse(blob.as_slice()).unwrap();
        let ty = frictionless(table);
        let mut cc = ContactCar::REST;
        cc.wheelsets[0].pos[1] = 1e-3;
        cc.started = true;
        let e0 = energy(&ty, &cc.wheelsets[0].pos, &cc.wheelsets[0].vel);
        let (mut series, mut detachments) = (Vec::new(), 0);
        for step in 0..500 {
            let mut findings = StepFindings::default();
            let snapshot = cc;
            let ends = still(&snapshot);
            let t = step as f64 * 1e-3;
            let h = 1e-3 / n as f64;
            let after = substep_wheelset(&ty, 0, &ends, (n, h), (t, &mut findings));
            cc.wheelsets[0].pos = after.pos;
            cc.wheelsets[0].vel = after.vel;
            detachments += findings.detachments;
            series.push(energy(&ty, &cc.wheelsets[0].pos, &cc.wheelsets[0].vel) - e0);
        }
        let worst = series.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
        let drift = (mean(&series[400..]) - mean(&series[..100])).abs();
        (worst, drift, 2.0 * LOAD * 1e-3, detachments)
    }

    /// Without damping and creep the sub-steps conserve energy to second
    /// order: a wheelset let fall 1 mm onto rails on undamped pads lands,
    /// and wheel and rails then chatter (some 300 detachments in 0.5 s,
    /// nothing to damp them); the energy error falls by 16 from 0.1 ms to
    /// 25 µs sub-steps for a second-order scheme (measured 26: 14.2 J and
    /// 0.55 J of the fall's 140 J), at least 10 asserted, and at 25 µs it
    /// stays within 1 % of the fall with its mean drifting less than
    /// 0.5 %. At the bundled 0.1 ms the error is 10 % of the fall here: the
    /// 100 kg rail mass on its 1.3 GN/m Hertz spring has ωh = 0.37, and
    /// each of the undamped impacts adds Verlet's O((ωh)²) error
    /// (docs/engine.md, "Nonlinear contact").
    #[test]
    fn without_damping_and_creep_the_sub_steps_conserve_energy() {
        let (coarse, _, fall_energy, bounces) = fall(10);
        let (fine, drift, _, _) = fall(40);
        std::eprintln!("worst {coarse} J at 0.1 ms, {fine} J at 25 µs (drift {drift} J) of {fall_energy} J; {bounces} detachments");
        assert!(bounces >= 2, "the wheelset must bounce: {bounces}");
        assert!(fine < coarse / 10.0, "{fine} J against {coarse} J");
        assert!(fine < 0.01 * fall_energy, "{fine} J of {fall_energy} J");
        assert!(drift < 0.005 * fall_energy, "{drift} J of {fall_energy} J");
    }

    /// A wheel beyond the table's reach has left its rail head: a flange
    /// climb derailment, named, with no lift measured and nothing
    /// non-finite (the table is never extrapolated).
    #[test]
    fn a_wheel_beyond_the_tables_reach_is_a_flange_climb() {
        let blob = cone_table();
        let table = ContactTable::parse(blob.as_slice()).unwrap();
        let ty = frictionless(table);
        let mut cc = ContactCar::REST;
        // 45 mm to the left: each wheel 45 mm from centre, the table
        // reaches 40.
        cc.wheelsets[0].pos[0] = 0.045;
        cc.started = true;
        let snapshot = cc;
        let ends = still(&snapshot);
        let mut findings = StepFindings {
            finite: true,
            ..StepFindings::default()
        };
        let after = substep_wheelset(&ty, 0, &ends, (10, 1e-4), (0.0, &mut findings));
        let (_, wheelset, side, mode) = findings.derailment.unwrap();
        assert_eq!((wheelset, side, mode), (0, 0, DerailmentMode::FlangeClimb));
        assert_eq!(findings.lift.0, 0.0);
        assert!(findings.finite && after.pos.iter().chain(&after.vel).all(|x| x.is_finite()));
    }
}

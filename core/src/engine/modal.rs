//! The coupled step on the global modal basis.
//!
//! The bridge is diagonal in its modes: q̈ + 2ζω q̇ + ω² q = −Γ a_g − f_w.
//! The vehicles' effective matrices are constant and factored once; the
//! step is solved by a fixed-point iteration on q_n+1: for a trial q the
//! wheelset kinematics follow, each car's rail forces follow from its
//! condensed matrices, the forces give the bridge residual, and q is
//! corrected by the residual divided by the bridge's diagonal plus the
//! wheelsets' inertia on it. The coupling is weak (a wheelset adds a few
//! per cent to a mode's mass), so the iteration contracts by about that
//! factor each pass; it stops when the correction falls below
//! `coupling_tolerance` × |q|.

use super::coupling::{Pass, Predictors, Trial};
use super::dense::entry;
use super::model::{EngineModel, ModalBridge};
use super::state::{BridgeState, EngineState};
use super::wheelset;
use super::{Outcome, StepInput};
use crate::package::format::capacity::MAX_MODES;

/// Steps between refreshes of the coupled iteration's preconditioner (it
/// only sets the convergence rate, never the converged state; it is also
/// refreshed whenever a wheelset enters or leaves the bridge).
const PRECONDITIONER_REFRESH: u64 = 16;

/// Recomputes the preconditioner (4/dt²) Σ_w φ_wᵀ M_w φ_w per mode from the
/// wheelsets' positions.
fn refresh_coupling_diagonal(model: &EngineModel<'_>, n: usize, state: &mut EngineState) {
    let mut dc = [0.0; MAX_MODES];
    for c in 0..model.n_cars() {
        let Some((layout, ty)) = model.car(c) else {
            continue;
        };
        for j in 0..ty.nt {
            let Some(Some(at)) = state.ws.get(layout.first_ws + j).map(|w| w.at) else {
                continue;
            };
            let phi = wheelset::shapes_of_all_modes(&model.wheel_shapes, &at);
            let m = |r: usize, k: usize| entry(&ty.mww, 3 * j + r, 3 * j + k);
            for (d, (py, (pz, pt))) in dc
                .iter_mut()
                .zip(phi[0].iter().zip(phi[1].iter().zip(phi[2].iter())))
                .take(n)
            {
                let p = [*py, *pz, *pt];
                let mut quad = 0.0;
                for (r, pr) in p.iter().enumerate() {
                    for (k, pk) in p.iter().enumerate() {
                        quad += pr * m(r, k) * pk;
                    }
                }
                *d += model.nm.a0 * quad;
            }
        }
    }
    state.bridge.coupling_diag = dc;
}

/// One step's Newmark predictors b1, b0, its right-hand side and the
/// modal coordinates q being solved for (first `n` entries in use).
struct Predicted {
    pred1: [f64; MAX_MODES],
    pred0: [f64; MAX_MODES],
    rhs: [f64; MAX_MODES],
    q: [f64; MAX_MODES],
}

impl Predicted {
    /// The step's predictors, right-hand side and first guess (`predict`).
    fn for_step(model: &EngineModel<'_>, mb: &ModalBridge, br: &BridgeState, a: [f64; 3]) -> Self {
        let mut p = Self {
            pred1: [0.0; MAX_MODES],
            pred0: [0.0; MAX_MODES],
            rhs: [0.0; MAX_MODES],
            q: [0.0; MAX_MODES],
        };
        predict(model, mb, br, a, &mut p);
        p
    }
}

/// A coupled pass over the train with the step's predictors `(b1, b0)`.
fn pass_of<'m, 's, 'a>(
    model: &'m EngineModel<'a>,
    (cars, ws): (
        &'s mut [super::vehicle::CarState; super::MAX_CARS],
        &'s mut [super::state::WheelsetStep; super::MAX_WHEELSETS],
    ),
    (b1, b0): (&'s [f64], &'s [f64]),
    input: &StepInput,
) -> Pass<'m, 's, 'a> {
    Pass {
        model,
        cars,
        ws,
        predictors: Predictors::Arrays { b1, b0 },
        speed: input.speed,
        accel: input.accel,
    }
}

/// One coupled step on the modal basis with ground acceleration `a` at
/// t_n+1: predict, iterate the wheelset force to convergence, commit the
/// bridge if the result is finite.
#[inline(never)]
pub(super) fn step(
    model: &EngineModel<'_>,
    mb: &ModalBridge,
    state: &mut EngineState,
    input: StepInput,
) -> Outcome {
    let on_count = input.on_count;
    if state
        .intake
        .clock
        .steps
        .is_multiple_of(PRECONDITIONER_REFRESH)
        || on_count != state.bridge.linked_wheelsets
    {
        refresh_coupling_diagonal(model, mb.n, state);
        state.bridge.linked_wheelsets = on_count;
    }
    let EngineState {
        bridge: br,
        cars,
        ws,
        ..
    } = state;
    let mut p = Predicted::for_step(model, mb, br, input.a);
    let mut pass = pass_of(model, (cars, ws), (&p.pred1, &p.pred0), &input);
    pass.rigid_track_forces();
    let mut force = [0.0; MAX_MODES];
    let (iterations, converged) = if on_count > 0 {
        let (rhs, q) = (&p.rhs, &mut p.q);
        iterate(
            model,
            mb,
            &mut pass,
            (rhs, &br.coupling_diag),
            q,
            &mut force,
        )
    } else {
        (0, true)
    };
    let finite = commit(model, mb, br, &p, &mut force);
    Outcome {
        iterations,
        converged,
        finite,
    }
}

/// One step on the modal basis with the cars on nonlinear contact
/// (docs/engine.md, "nonlinear contact"), partitioned: the deck's rails at
/// t_n+1 are those of the predicted q⁰ (the wheelset force extrapolated
/// from the last two steps), each car steps on them (its wheelsets in
/// sub-steps), and the deck then takes the mean loads the cars put on it,
/// q = (rhs − F)/D: a wheelset weighs a few per cent of a mode's mass, so
/// the deck's rails move by O(dt³) between the predicted and the solved q.
#[inline(never)]
pub(super) fn step_on_contact(
    model: &EngineModel<'_>,
    mb: &ModalBridge,
    state: &mut EngineState,
    input: StepInput,
    t0: f64,
) -> Outcome {
    let EngineState {
        bridge: br,
        cars,
        ws,
        contact,
        ..
    } = state;
    let mut p = Predicted::for_step(model, mb, br, input.a);
    let mut pass = pass_of(model, (cars, ws), (&p.pred1, &p.pred0), &input);
    let mut force = [0.0; MAX_MODES];
    let mut finite = true;
    for c in 0..model.n_cars() {
        let on_bridge = pass.cars.get(c).is_some_and(|car| car.on_bridge);
        pass.rail_motion(c, on_bridge.then_some(Trial::of(&p.q)));
        let (Some((_, ty)), Some(cty), Some(car), Some(cc)) = (
            model.car(c),
            model.contact_type(c),
            pass.cars.get_mut(c),
            contact.get_mut(c),
        ) else {
            continue;
        };
        let unbalanced = car.acc[1] - input.a[1];
        super::contact::step(
            cty,
            ty,
            &model.nm,
            car,
            cc,
            (unbalanced, input.speed),
            (t0, model.cfg.dt),
        );
        finite &= cc.findings.finite;
        if on_bridge {
            pass.scatter_car(c, &mut force);
        }
    }
    for ((q, r), (f, d)) in
        p.q.iter_mut()
            .zip(p.rhs.iter())
            .zip(force.iter().zip(mb.diag.iter()))
            .take(mb.n)
    {
        *q = (r - f) / d;
    }
    let bridge_finite = commit(model, mb, br, &p, &mut force);
    Outcome {
        iterations: 1,
        converged: true,
        finite: finite && bridge_finite,
    }
}

/// The predictors b1, b0 of each mode, the right-hand side
/// b0 + c b1 − Γ·a, and the first guess q⁰ = (rhs − F̃)/D with the coupling
/// force extrapolated linearly, F̃ = 2F_n − F_n−1, into `p`.
#[inline(always)]
fn predict(
    model: &EngineModel<'_>,
    mb: &ModalBridge,
    br: &BridgeState,
    a: [f64; 3],
    p: &mut Predicted,
) {
    let (n, nm) = (mb.n, model.nm);
    let st = br.x.iter().zip(br.xd.iter()).zip(br.xdd.iter());
    let modal = mb.c_modal.iter().zip(mb.gamma.iter());
    let outputs = p
        .pred1
        .iter_mut()
        .zip(p.pred0.iter_mut())
        .zip(p.rhs.iter_mut());
    for ((((q, qd), qdd), (c, g)), ((x1, x0), r)) in st.zip(modal).zip(outputs).take(n) {
        let (v1, v0) = (nm.b1(*q, *qd), nm.b0(*q, *qd, *qdd));
        *x1 = v1;
        *x0 = v0;
        *r = v0 + c * v1 - (g[0] * a[0] + g[1] * a[1] + g[2] * a[2]);
    }
    let known = p
        .rhs
        .iter()
        .zip(br.force.iter().zip(br.force_prev.iter()))
        .zip(mb.diag.iter());
    for (qi, ((r, (f, f2)), d)) in p.q.iter_mut().zip(known).take(n) {
        *qi = (r - (2.0 * f - f2)) / d;
    }
}

/// The fixed point on the wheelset force, preconditioned by the coupling's
/// diagonal: q += (rhs − D q − F(q))/(D + C) until the largest change is
/// below `coupling_tolerance` × max|q|. Returns the passes made and
/// whether they converged; the last force is in `force`.
#[inline(always)]
fn iterate(
    model: &EngineModel<'_>,
    mb: &ModalBridge,
    pass: &mut Pass<'_, '_, '_>,
    (rhs, coupling_diag): (&[f64; MAX_MODES], &[f64; MAX_MODES]),
    q: &mut [f64; MAX_MODES],
    force: &mut [f64; MAX_MODES],
) -> (u32, bool) {
    let mut iterations = 0;
    while iterations < model.cfg.max_coupling_iterations {
        iterations += 1;
        pass.linked_forces(Trial::of(q), force);
        let mut max_dq = 0.0f64;
        let mut max_q = 0.0f64;
        let known = rhs
            .iter()
            .zip(mb.diag.iter())
            .zip(force.iter().zip(coupling_diag.iter()));
        for (qi, ((r, d), (f, c))) in q.iter_mut().zip(known).take(mb.n) {
            let dq = (r - d * *qi - f) / (d + c);
            *qi += dq;
            max_dq = max_dq.max(dq.abs());
            max_q = max_q.max(qi.abs());
        }
        if max_dq <= model.cfg.coupling_tolerance * max_q || max_dq == 0.0 {
            return (iterations, true);
        }
    }
    (iterations, false)
}

/// Commits q when it is finite (ẋ = a1 q − b1, ẍ = a0 q − b0, x = q; a
/// non-finite step keeps the state and zeroes the force), then keeps F_n
/// and F_n−1 for the next predictor. Returns whether q was finite.
#[inline(always)]
fn commit(
    model: &EngineModel<'_>,
    mb: &ModalBridge,
    br: &mut BridgeState,
    p: &Predicted,
    force: &mut [f64; MAX_MODES],
) -> bool {
    let (n, nm) = (mb.n, model.nm);
    let finite = p.q.iter().all(|v| v.is_finite());
    if finite {
        let st = br.x.iter_mut().zip(br.xd.iter_mut()).zip(br.xdd.iter_mut());
        for (((x, xd), xdd), (qi, (v1, v0))) in st
            .zip(p.q.iter().zip(p.pred1.iter().zip(p.pred0.iter())))
            .take(n)
        {
            *xd = nm.a1 * qi - v1;
            *xdd = nm.a0 * qi - v0;
            *x = *qi;
        }
    } else {
        *force = [0.0; MAX_MODES];
    }
    if let (Some(p2), Some(p1)) = (br.force_prev.get_mut(..n), br.force.get(..n)) {
        p2.copy_from_slice(p1);
    }
    if let (Some(p1), Some(f)) = (br.force.get_mut(..n), force.get(..n)) {
        p1.copy_from_slice(f);
    }
    finite
}

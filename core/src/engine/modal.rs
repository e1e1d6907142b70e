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
use super::state::EngineState;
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
            let phi = wheelset::shapes_of_all_modes(&model.pkg, &at);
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

/// One coupled step on the modal basis with ground acceleration `a` at
/// t_n+1; commits the bridge if the result is finite.
#[inline(never)]
pub(super) fn step(
    model: &EngineModel<'_>,
    mb: &ModalBridge,
    state: &mut EngineState,
    input: StepInput,
) -> Outcome {
    let StepInput {
        a,
        speed,
        accel,
        on_count,
    } = input;
    let n = mb.n;
    let nm = model.nm;
    if state
        .intake
        .clock
        .steps
        .is_multiple_of(PRECONDITIONER_REFRESH)
        || on_count != state.bridge.linked_wheelsets
    {
        refresh_coupling_diagonal(model, n, state);
        state.bridge.linked_wheelsets = on_count;
    }
    let EngineState {
        bridge: br,
        cars,
        ws,
        ..
    } = state;
    // Predictors b1, b0 and the right-hand side.
    let mut rhs = [0.0; MAX_MODES];
    let (mut pred1, mut pred0) = ([0.0; MAX_MODES], [0.0; MAX_MODES]);
    let st = br.x.iter().zip(br.xd.iter()).zip(br.xdd.iter());
    let modal = mb.c_modal.iter().zip(mb.gamma.iter());
    let outputs = pred1.iter_mut().zip(pred0.iter_mut()).zip(rhs.iter_mut());
    for ((((q, qd), qdd), (c, g)), ((x1, x0), r)) in st.zip(modal).zip(outputs).take(n) {
        let (v1, v0) = (nm.b1(*q, *qd), nm.b0(*q, *qd, *qdd));
        *x1 = v1;
        *x0 = v0;
        *r = v0 + c * v1 - (g[0] * a[0] + g[1] * a[1] + g[2] * a[2]);
    }
    // Predictor q⁰ = (rhs − F̃)/D with the coupling force extrapolated
    // linearly, F̃ = 2F_n − F_n−1.
    let mut q = [0.0; MAX_MODES];
    let known = rhs
        .iter()
        .zip(br.force.iter().zip(br.force_prev.iter()))
        .zip(mb.diag.iter());
    for (qi, ((r, (f, f2)), d)) in q.iter_mut().zip(known).take(n) {
        *qi = (r - (2.0 * f - f2)) / d;
    }
    let mut pass = Pass {
        model,
        cars,
        ws,
        predictors: Predictors::Arrays {
            b1: &pred1,
            b0: &pred0,
        },
        speed,
        accel,
    };
    pass.rigid_track_forces();
    let mut force = [0.0; MAX_MODES];
    let mut iterations = 0;
    let mut converged = on_count == 0;
    if on_count > 0 {
        while iterations < model.cfg.max_coupling_iterations {
            iterations += 1;
            pass.linked_forces(Trial::of(&q), &mut force);
            let mut max_dq = 0.0f64;
            let mut max_q = 0.0f64;
            let known = rhs
                .iter()
                .zip(mb.diag.iter())
                .zip(force.iter().zip(br.coupling_diag.iter()));
            for (qi, ((r, d), (f, c))) in q.iter_mut().zip(known).take(n) {
                let dq = (r - d * *qi - f) / (d + c);
                *qi += dq;
                max_dq = max_dq.max(dq.abs());
                max_q = max_q.max(qi.abs());
            }
            if max_dq <= model.cfg.coupling_tolerance * max_q || max_dq == 0.0 {
                converged = true;
                break;
            }
        }
    }
    let finite = q.iter().all(|v| v.is_finite());
    if finite {
        let st = br.x.iter_mut().zip(br.xd.iter_mut()).zip(br.xdd.iter_mut());
        for (((x, xd), xdd), (qi, (v1, v0))) in
            st.zip(q.iter().zip(pred1.iter().zip(pred0.iter()))).take(n)
        {
            *xd = nm.a1 * qi - v1;
            *xdd = nm.a0 * qi - v0;
            *x = *qi;
        }
    } else {
        force = [0.0; MAX_MODES];
    }
    // Keep F_n and F_n−1 for the predictor (only the n modes in use).
    if let (Some(p2), Some(p1)) = (br.force_prev.get_mut(..n), br.force.get(..n)) {
        p2.copy_from_slice(p1);
    }
    if let (Some(p1), Some(f)) = (br.force.get_mut(..n), force.get(..n)) {
        p1.copy_from_slice(f);
    }
    Outcome {
        iterations,
        converged,
        finite,
    }
}

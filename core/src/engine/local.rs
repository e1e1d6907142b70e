//! The coupled step on the span-local basis (docs/local-basis.md).
//!
//! Bridge: M̂ẍ + Ĉẋ + K̂x = F, F = −Γ̂ a_g − f_w (f_w = Σ_w Φ_wᵀ R_w, the
//! wheelsets' rail forces on the bridge), Ĉ = αM̂ + βK̂. Newmark's step in
//! increments, with the state in equilibrium with the force F_n its own
//! solve used:
//!   S Δx = g,  g = F_n+1 + F_n + a2 p_n − 2 k_n,  S = σM̂ + (1 + a1β)K̂,
//! where p = M̂ẋ and k = K̂x are carried along (p₁ = a1 M̂Δx − p,
//! k₁ = k + K̂Δx, and M̂Δx = (g − (1 + a1β) K̂Δx)/σ from the solve itself),
//! so a step costs one solve with the stored factor and one product with
//! K̂ (diagonal on the modes, the banded K̄ on the interface) — no product
//! with M̂. The wheelset force of step n+1 is predicted as 2f_n − f_n−1;
//! the rail forces at the solved x₁ then give the actual f_w, the
//! correction S⁻¹(f̃ − f_w) they imply is solved for and added, and the
//! step is accepted once that correction is below `coupling_tolerance` ×
//! max|x₁|, both measured in mass-scaled coordinates √M_ii x_i (the modal
//! coordinates' own scale, so that the tolerance means what it means on the
//! global basis). Each pass contracts the error about a hundredfold.

use super::coupling::{Pass, Predictors, Trial};
use super::model::{EngineModel, LocalBridge};
use super::state::{BridgeState, Coordinates, EngineState, StepScratch, MAX_COORDINATES};
use super::wheelset::dot;
use super::{Outcome, StepInput};
use crate::bounded::{nth, span, span_mut};
use crate::package::{LocalView, ProfileMatrix};

/// `f64` at byte `at` of a record (0 past its end, which validation excludes).
#[inline(always)]
fn f64_le(rec: &[u8], at: usize) -> f64 {
    rec.get(at..at + 8)
        .and_then(|b| b.try_into().ok())
        .map_or(0.0, f64::from_le_bytes)
}

/// `u32` at byte `at` of a record, as an index.
#[inline(always)]
fn index_le(rec: &[u8], at: usize) -> usize {
    rec.get(at..at + 4)
        .and_then(|b| b.try_into().ok())
        .map_or(usize::MAX, |b| u32::from_le_bytes(b) as usize)
}

/// Each mode's Newmark diagonal D with its coupling records (interface DOF,
/// M̂ value), in order: the records of consecutive modes follow each other
/// (validated), so both tables are read front to back.
fn modes<'a>(v: &LocalView<'a>) -> impl Iterator<Item = (f64, f64, &'a [[u8; 16]])> + 'a {
    let mut rest = v.coupling_bytes().as_chunks::<16>().0;
    v.mode_bytes().as_chunks::<24>().0.iter().map(move |r| {
        let count = index_le(r, 20).min(rest.len());
        let (mine, after) = rest.split_at(count);
        rest = after;
        (f64_le(r, 0), f64_le(r, 8), mine)
    })
}

/// Each interface row's first column and its values in `which` (first
/// column to the diagonal), in order.
fn rows<'a>(
    v: &LocalView<'a>,
    which: ProfileMatrix,
) -> impl Iterator<Item = (usize, &'a [[u8; 8]])> + 'a {
    let mut rest = v.profile_bytes(which).as_chunks::<8>().0;
    v.interface_bytes()
        .as_chunks::<8>()
        .0
        .iter()
        .enumerate()
        .map(move |(j, r)| {
            let first = index_le(r, 0).min(j);
            let (mine, after) = rest.split_at((j - first + 1).min(rest.len()));
            rest = after;
            (first, mine)
        })
}

/// M_ii of every coordinate: 1 for the modes, M̄_jj for the interface.
fn mass_diagonal<'a>(lb: &LocalBridge<'a>) -> impl Iterator<Item = f64> + 'a {
    let iface = rows(&lb.view, ProfileMatrix::Mass)
        .map(|(_, vals)| vals.last().map_or(1.0, |d| f64::from_le_bytes(*d)).abs());
    core::iter::repeat_n(1.0, lb.modes).chain(iface)
}

/// Interface DOF and value of one coupling record.
#[inline(always)]
fn coupling(rec: &[u8; 16]) -> (usize, f64) {
    (index_le(rec, 0), f64_le(rec, 8))
}

/// Solves S y = g in place (first `lb.n` entries): modes eliminated
/// (diagonal D), the interface Schur complement solved with the stored
/// LDLᵀ, modes back-substituted.
pub(super) fn solve(lb: &LocalBridge<'_>, g: &mut [f64]) {
    let v = &lb.view;
    let (eta, iface) = g.split_at_mut(lb.modes.min(g.len()));
    for (e, (_, d, recs)) in eta.iter_mut().zip(modes(v)) {
        *e /= d;
        let y = lb.sigma * *e;
        for rec in recs {
            let (b, c) = coupling(rec);
            if let Some(slot) = iface.get_mut(b) {
                *slot -= c * y;
            }
        }
    }
    profile_solve(v, iface);
    for (e, (_, d, recs)) in eta.iter_mut().zip(modes(v)) {
        let mut s = 0.0;
        for rec in recs {
            let (b, c) = coupling(rec);
            s += c * nth(iface, b);
        }
        *e -= lb.sigma * s / d;
    }
}

/// L D Lᵀ y = b in place over the interface (rows: L below the diagonal,
/// D on it): L z = b forward, z / D, Lᵀ y = z backward.
fn profile_solve(v: &LocalView<'_>, b: &mut [f64]) {
    for (j, (first, vals)) in rows(v, ProfileMatrix::Factor).enumerate() {
        let (off, _) = vals.split_at(vals.len().saturating_sub(1));
        let s = dot(off.as_flattened(), span(b, first..j));
        if let Some(x) = b.get_mut(j) {
            *x -= s;
        }
    }
    for (x, (_, vals)) in b.iter_mut().zip(rows(v, ProfileMatrix::Factor)) {
        *x /= vals.last().map_or(1.0, |d| f64::from_le_bytes(*d));
    }
    let nb = v.counts().interface.min(b.len());
    // Backward: rows in reverse; each row's offsets are found from the
    // interface records (the profile is read back to front).
    let mut end = v.profile_bytes(ProfileMatrix::Factor).len() / 8;
    let recs = v.interface_bytes().as_chunks::<8>().0;
    let factor = v.profile_bytes(ProfileMatrix::Factor).as_chunks::<8>().0;
    for j in (0..nb).rev() {
        let first = recs.get(j).map_or(j, |r| index_le(r, 0).min(j));
        let len = j - first + 1;
        let start = end.saturating_sub(len);
        let vals = span(factor, start..end.saturating_sub(1));
        end = start;
        let bj = nth(b, j);
        for (x, l) in span_mut(b, first..j).iter_mut().zip(vals) {
            *x -= f64::from_le_bytes(*l) * bj;
        }
    }
}

/// out = A x over the interface for a symmetric profile matrix.
fn profile_product(v: &LocalView<'_>, which: ProfileMatrix, x: &[f64], out: &mut [f64]) {
    let nb = v.counts().interface.min(out.len());
    out.iter_mut().take(nb).for_each(|o| *o = 0.0);
    for (j, (first, vals)) in rows(v, which).enumerate() {
        let (off, diag) = vals.split_at(vals.len().saturating_sub(1));
        let xj = nth(x, j);
        let xs = span(x, first..j);
        let acc =
            diag.first().map_or(0.0, |d| f64::from_le_bytes(*d)) * xj + dot(off.as_flattened(), xs);
        for (a, o) in off.iter().zip(span_mut(out, first..j)) {
            *o += f64::from_le_bytes(*a) * xj;
        }
        if let Some(o) = out.get_mut(j) {
            *o += acc;
        }
    }
}

/// out = K̂ x: λ x on the modes, K̄ x on the interface.
pub(super) fn stiffness_product(lb: &LocalBridge<'_>, x: &[f64], out: &mut [f64]) {
    let m = lb.modes.min(x.len()).min(out.len());
    let (xe, xb) = x.split_at(m);
    let (oe, ob) = out.split_at_mut(m);
    for ((o, xi), (lambda, _, _)) in oe.iter_mut().zip(xe).zip(modes(&lb.view)) {
        *o = lambda * xi;
    }
    profile_product(&lb.view, ProfileMatrix::Stiffness, xb, ob);
}

/// out = M̂ x: x_η + C x_B on the modes, Cᵀ x_η + M̄ x_B on the interface.
pub(super) fn mass_product(lb: &LocalBridge<'_>, x: &[f64], out: &mut [f64]) {
    let m = lb.modes.min(x.len()).min(out.len());
    let (xe, xb) = x.split_at(m);
    let (oe, ob) = out.split_at_mut(m);
    profile_product(&lb.view, ProfileMatrix::Mass, xb, ob);
    for ((o, xi), (_, _, recs)) in oe.iter_mut().zip(xe).zip(modes(&lb.view)) {
        let mut s = *xi;
        for rec in recs {
            let (b, c) = coupling(rec);
            s += c * nth(xb, b);
            if let Some(slot) = ob.get_mut(b) {
                *slot += c * xi;
            }
        }
        *o = s;
    }
}

/// Checks that the stored factor solves the stored matrices: for a fixed
/// right-hand side g and y = S⁻¹g from the factor, the residual of
/// S y = σM̂y + (1 + a1β)K̂y against g is at most 1e-9 of the size of the
/// terms summed, |σM̂y| + |(1 + a1β)K̂y| (round-off of a correct factor is
/// about 1e-15 of it; a factor of other matrices or another dt misses by
/// orders of magnitude).
#[inline(never)]
pub(super) fn factor_solves_matrices(lb: &LocalBridge<'_>) -> bool {
    let n = lb.n.min(MAX_COORDINATES);
    let mut g: Coordinates = [0.0; MAX_COORDINATES];
    for (i, v) in g.iter_mut().enumerate().take(n) {
        *v = 1.0 + libm::sin(0.7 * i as f64);
    }
    let mut y = g;
    solve(lb, &mut y);
    let mut my: Coordinates = [0.0; MAX_COORDINATES];
    let mut ky: Coordinates = [0.0; MAX_COORDINATES];
    mass_product(lb, &y, &mut my);
    stiffness_product(lb, &y, &mut ky);
    let (mut err, mut scale) = (0.0f64, 0.0f64);
    for i in 0..n {
        let (m, k) = (lb.sigma * nth(&my, i), lb.stiff * nth(&ky, i));
        err = err.max((m + k - nth(&g, i)).abs());
        scale = scale.max(m.abs() + k.abs());
    }
    err.is_finite() && err <= 1e-9 * scale
}

/// Γ̂_i · s for one coordinate's ground-load factors `g` and the summed
/// ground accelerations `s` (aₙ₊₁ + aₙ) \[m/s²\].
#[inline(always)]
fn ground_load(g: &[[u8; 8]; 3], s: [f64; 3]) -> f64 {
    f64::from_le_bytes(g[0]) * s[0]
        + f64::from_le_bytes(g[1]) * s[1]
        + f64::from_le_bytes(g[2]) * s[2]
}

/// One coupled step on the local basis with ground acceleration `a` at
/// t_n+1: predict the right-hand side, iterate the wheelset force to
/// convergence, commit the bridge if the result is finite.
#[inline(never)]
pub(super) fn step(
    model: &EngineModel<'_>,
    lb: &LocalBridge<'_>,
    state: &mut EngineState,
    input: StepInput,
) -> Outcome {
    let EngineState {
        bridge: br,
        cars,
        ws,
        scratch,
        ..
    } = state;
    predict(model, lb, br, scratch, input.a);
    let mut pass = Pass {
        model,
        cars,
        ws,
        predictors: Predictors::Newmark {
            x: &br.x,
            xd: &br.xd,
            xdd: &br.xdd,
        },
        speed: input.speed,
        accel: input.accel,
    };
    pass.rigid_track_forces();
    let forces = (&mut br.force, &mut br.force_used);
    let (iterations, converged) = iterate(
        model,
        lb,
        &mut pass,
        (&br.x, forces),
        scratch,
        input.on_count,
    );
    let finite = commit(model, lb, br, scratch, input.a);
    Outcome {
        iterations,
        converged,
        finite,
    }
}

/// The right-hand side g = −Γ̂(aₙ₊₁ + aₙ) − f̃ₙ₊₁ − f̃ₙ + a2 pₙ − 2kₙ with
/// the predicted wheelset force f̃ₙ₊₁ = 2fₙ − fₙ₋₁ (into dx, kept in rhs);
/// the force this solve assumes into force_used, the history shifted; then
/// the first solve S Δx = g.
fn predict(
    model: &EngineModel<'_>,
    lb: &LocalBridge<'_>,
    br: &mut BridgeState,
    scratch: &mut StepScratch,
    a: [f64; 3],
) {
    let n = lb.n.min(MAX_COORDINATES);
    let nm = model.nm;
    let a_n = br.a_step;
    let sum = [a[0] + a_n[0], a[1] + a_n[1], a[2] + a_n[2]];
    let StepScratch { dx, rhs, .. } = scratch;
    for (i, g3) in lb.gamma.iter().enumerate().take(n) {
        let f = nth(&br.force, i);
        let predicted = 2.0 * f - nth(&br.force_prev, i);
        let used = nth(&br.force_used, i);
        let g = -ground_load(g3, sum) - predicted - used + nm.a2 * nth(&br.momentum, i)
            - 2.0 * nth(&br.elastic, i);
        if let (Some(u), Some(p), Some(d), Some(r)) = (
            br.force_used.get_mut(i),
            br.force_prev.get_mut(i),
            dx.get_mut(i),
            rhs.get_mut(i),
        ) {
            (*u, *p, *d, *r) = (predicted, f, g, g);
        }
    }
    solve(lb, dx);
}

/// The fixed point on the wheelset force: the rail forces at the solved
/// x₁, the correction S⁻¹(f̃ − f_w) they imply added, until it is below
/// `coupling_tolerance` × max|x₁| in mass-scaled coordinates √M_ii x_i (the
/// modes are mass-normalised already, the interface DOFs scaled by √M̄_jj,
/// so that the test means what the global basis's test means). Returns
/// the passes made and whether they converged.
fn iterate(
    model: &EngineModel<'_>,
    lb: &LocalBridge<'_>,
    pass: &mut Pass<'_, '_, '_>,
    (x, (force, force_used)): (&Coordinates, (&mut Coordinates, &mut Coordinates)),
    scratch: &mut StepScratch,
    on_count: usize,
) -> (u32, bool) {
    let n = lb.n.min(MAX_COORDINATES);
    let StepScratch { dx, rhs, corr } = scratch;
    let tol = model.cfg.coupling_tolerance;
    let mut iterations = 0;
    while iterations < model.cfg.max_coupling_iterations {
        iterations += 1;
        if on_count > 0 {
            let trial = Trial {
                base: x,
                delta: Some(dx),
            };
            pass.linked_forces(trial, force);
        } else {
            force.iter_mut().take(n).for_each(|f| *f = 0.0);
        }
        // The correction of the force the solve assumed, and its effect on x.
        let mut any = false;
        for ((c, f), u) in corr
            .iter_mut()
            .zip(force.iter())
            .zip(force_used.iter())
            .take(n)
        {
            *c = u - f;
            any |= *c != 0.0;
        }
        if !any {
            return (iterations, true);
        }
        for (r, c) in rhs.iter_mut().zip(corr.iter()).take(n) {
            *r += c;
        }
        solve(lb, corr);
        let (mut max_dx2, mut max_x2) = (0.0f64, 0.0f64);
        for (((d, c), x), m) in dx
            .iter_mut()
            .zip(corr.iter())
            .zip(x.iter())
            .zip(mass_diagonal(lb))
            .take(n)
        {
            *d += c;
            let x1 = x + *d;
            max_dx2 = max_dx2.max(m * c * c);
            max_x2 = max_x2.max(m * x1 * x1);
        }
        force_used
            .iter_mut()
            .zip(force.iter())
            .take(n)
            .for_each(|(u, f)| *u = *f);
        if max_dx2 <= tol * tol * max_x2 {
            return (iterations, true);
        }
    }
    (iterations, false)
}

/// Commits Δx when every x + Δx is finite: K̂Δx, then M̂Δx =
/// (g − (1 + a1β)K̂Δx)/σ, Newmark's rates, p₁ = a1 M̂Δx − p, k₁ = k + K̂Δx.
/// Returns whether it was finite (a non-finite step is not committed).
fn commit(
    model: &EngineModel<'_>,
    lb: &LocalBridge<'_>,
    br: &mut BridgeState,
    scratch: &mut StepScratch,
    a: [f64; 3],
) -> bool {
    let n = lb.n.min(MAX_COORDINATES);
    let nm = model.nm;
    let StepScratch { dx, rhs, corr } = scratch;
    let finite =
        br.x.iter()
            .zip(dx.iter())
            .take(n)
            .all(|(x, d)| (x + d).is_finite());
    if !finite {
        return false;
    }
    stiffness_product(lb, dx, corr);
    for i in 0..n {
        let (d, kd, g) = (
            nth(dx.as_slice(), i),
            nth(corr.as_slice(), i),
            nth(rhs.as_slice(), i),
        );
        let md = (g - lb.stiff * kd) / lb.sigma;
        if let (Some(x), Some(xd), Some(xdd), Some(p), Some(k)) = (
            br.x.get_mut(i),
            br.xd.get_mut(i),
            br.xdd.get_mut(i),
            br.momentum.get_mut(i),
            br.elastic.get_mut(i),
        ) {
            let (v, acc) = nm.rates(d, *xd, *xdd);
            *x += d;
            *xd = v;
            *xdd = acc;
            *p = nm.a1 * md - *p;
            *k += kd;
        }
    }
    br.a_step = a;
    true
}

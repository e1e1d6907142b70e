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
//! the rail forces at the solved x₁ then give the actual f_w, and the step
//! is accepted when the displacement correction S⁻¹(f̃ − f_w) they imply is
//! below `coupling_tolerance` × max|x₁|, bounded without solving by
//! ‖f̃ − f_w‖₂ / λ_min(S) (λ_min's lower bound is stored in the package);
//! otherwise the correction is solved for, added, and the forces re-evaluated.

use super::coupling::{Pass, Trial};
use super::model::{EngineModel, LocalBridge};
use super::state::{Coordinates, EngineState, MAX_COORDINATES};
use super::Outcome;
use crate::package::{LocalView, ProfileRow};

fn f64s(b: &[u8]) -> impl Iterator<Item = f64> + '_ {
    b.as_chunks::<8>().0.iter().map(|c| f64::from_le_bytes(*c))
}

/// Solves S y = g in place (first `lb.n` entries): modes eliminated
/// (diagonal D), the interface Schur complement solved with the stored
/// LDLᵀ, modes back-substituted.
pub(super) fn solve(lb: &LocalBridge<'_>, g: &mut [f64]) {
    let v = &lb.view;
    let (eta, iface) = g.split_at_mut(lb.modes.min(g.len()));
    for (m, e) in eta.iter_mut().enumerate() {
        let (_, d, _, _) = v.mode(m).unwrap_or((0.0, 1.0, 0, 0));
        *e /= d;
        let y = *e;
        for rec in v.mode_coupling(m).unwrap_or(&[]).as_chunks::<16>().0 {
            let (b, c) = coupling(rec);
            if let Some(slot) = iface.get_mut(b) {
                *slot -= lb.sigma * c * y;
            }
        }
    }
    profile_solve(v, iface);
    for (m, e) in eta.iter_mut().enumerate() {
        let (_, d, _, _) = v.mode(m).unwrap_or((0.0, 1.0, 0, 0));
        let mut s = 0.0;
        for rec in v.mode_coupling(m).unwrap_or(&[]).as_chunks::<16>().0 {
            let (b, c) = coupling(rec);
            s += c * iface.get(b).copied().unwrap_or(0.0);
        }
        *e -= lb.sigma * s / d;
    }
}

/// Interface DOF and value of one coupling record.
#[inline(always)]
fn coupling(rec: &[u8; 16]) -> (usize, f64) {
    let (b, rest) = rec.split_at(4);
    let (_, c) = rest.split_at(4);
    let b: [u8; 4] = b.try_into().unwrap_or([0xff; 4]);
    let c: [u8; 8] = c.try_into().unwrap_or([0; 8]);
    (u32::from_le_bytes(b) as usize, f64::from_le_bytes(c))
}

/// L D Lᵀ y = b in place over the interface (rows: L below the diagonal,
/// D on it): L z = b forward, z / D, Lᵀ y = z backward.
fn profile_solve(v: &LocalView<'_>, b: &mut [f64]) {
    let nb = v.counts().interface.min(b.len());
    for j in 0..nb {
        let Some(row) = v.profile_row(j) else { continue };
        let vals = v.factor_row(row).unwrap_or(&[]);
        let mut s = 0.0;
        for (k, l) in f64s(vals).take(row.len.saturating_sub(1)).enumerate() {
            s += l * b.get(row.first + k).copied().unwrap_or(0.0);
        }
        if let Some(x) = b.get_mut(j) {
            *x -= s;
        }
    }
    for j in 0..nb {
        let Some(row) = v.profile_row(j) else { continue };
        let d = f64s(v.factor_row(row).unwrap_or(&[])).last().unwrap_or(1.0);
        if let Some(x) = b.get_mut(j) {
            *x /= d;
        }
    }
    for j in (0..nb).rev() {
        let Some(row) = v.profile_row(j) else { continue };
        let vals = v.factor_row(row).unwrap_or(&[]);
        let bj = b.get(j).copied().unwrap_or(0.0);
        for (k, l) in f64s(vals).take(row.len.saturating_sub(1)).enumerate() {
            if let Some(x) = b.get_mut(row.first + k) {
                *x -= l * bj;
            }
        }
    }
}

/// out = A x for a symmetric profile matrix given by `rows(j)` (interface
/// only; first `nb` entries).
fn profile_product<'a>(
    v: &LocalView<'a>,
    rows: impl Fn(&LocalView<'a>, ProfileRow) -> Option<&'a [u8]>,
    x: &[f64],
    out: &mut [f64],
) {
    let nb = v.counts().interface;
    out.iter_mut().take(nb).for_each(|o| *o = 0.0);
    for j in 0..nb {
        let Some(row) = v.profile_row(j) else {
            continue;
        };
        let vals = rows(v, row).unwrap_or(&[]);
        let xj = x.get(j).copied().unwrap_or(0.0);
        let mut acc = 0.0;
        for (k, a) in f64s(vals).enumerate() {
            let i = row.first + k;
            if i == j {
                acc += a * xj;
            } else {
                acc += a * x.get(i).copied().unwrap_or(0.0);
                if let Some(o) = out.get_mut(i) {
                    *o += a * xj;
                }
            }
        }
        if let Some(o) = out.get_mut(j) {
            *o += acc;
        }
    }
}

/// out = K̂ x: λ x on the modes, K̄ x on the interface.
pub(super) fn stiffness_product(lb: &LocalBridge<'_>, x: &[f64], out: &mut [f64]) {
    let m = lb.modes;
    for (i, (o, xi)) in out.iter_mut().zip(x).enumerate().take(m) {
        *o = lb.view.mode(i).map_or(0.0, |r| r.0) * xi;
    }
    let (_, xb) = x.split_at(m.min(x.len()));
    let (_, ob) = out.split_at_mut(m.min(out.len()));
    profile_product(&lb.view, LocalView::k_row, xb, ob);
}

/// out = M̂ x: x_η + C x_B on the modes, Cᵀ x_η + M̄ x_B on the interface.
pub(super) fn mass_product(lb: &LocalBridge<'_>, x: &[f64], out: &mut [f64]) {
    let m = lb.modes.min(x.len());
    let (xe, xb) = x.split_at(m);
    let (oe, ob) = out.split_at_mut(m.min(out.len()));
    profile_product(&lb.view, LocalView::m_row, xb, ob);
    for (i, (o, xi)) in oe.iter_mut().zip(xe).enumerate() {
        let mut s = *xi;
        for rec in lb.view.mode_coupling(i).unwrap_or(&[]).as_chunks::<16>().0 {
            let (b, c) = coupling(rec);
            s += c * xb.get(b).copied().unwrap_or(0.0);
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
        let (m, k) = (
            lb.sigma * my.get(i).copied().unwrap_or(0.0),
            lb.stiff * ky.get(i).copied().unwrap_or(0.0),
        );
        err = err.max((m + k - g.get(i).copied().unwrap_or(0.0)).abs());
        scale = scale.max(m.abs() + k.abs());
    }
    err.is_finite() && err <= 1e-9 * scale
}

/// One coupled step on the local basis with ground acceleration `a` at
/// t_n+1; commits the bridge if the result is finite.
#[inline(never)]
pub(super) fn step(
    model: &EngineModel<'_>,
    lb: &LocalBridge<'_>,
    state: &mut EngineState,
    a: [f64; 3],
    speed: f64,
    accel: f64,
    on_count: usize,
) -> Outcome {
    let n = lb.n.min(MAX_COORDINATES);
    let nm = model.nm;
    let EngineState {
        bridge: br,
        cars,
        ws,
        ..
    } = state;
    let a_n = br.a_step;
    // Predictors, the right-hand side g (kept in `rhs`), the force this solve
    // assumes (into force_used), and the force history shifted.
    let mut dx: Coordinates = [0.0; MAX_COORDINATES];
    let (mut pred1, mut pred0): (Coordinates, Coordinates) =
        ([0.0; MAX_COORDINATES], [0.0; MAX_COORDINATES]);
    let gamma = lb.view.gamma().as_chunks::<24>().0;
    for (i, g3) in gamma.iter().enumerate().take(n) {
        let gam = |d: usize| {
            let b: [u8; 8] = g3
                .get(8 * d..8 * d + 8)
                .and_then(|s| s.try_into().ok())
                .unwrap_or([0; 8]);
            f64::from_le_bytes(b)
        };
        let ground = gam(0) * (a[0] + a_n[0]) + gam(1) * (a[1] + a_n[1]) + gam(2) * (a[2] + a_n[2]);
        let (Some(x), Some(xd), Some(xdd)) = (br.x.get(i), br.xd.get(i), br.xdd.get(i)) else {
            continue;
        };
        let (b1, b0) = (nm.b1(*x, *xd), nm.b0(*x, *xd, *xdd));
        let f = br.force.get(i).copied().unwrap_or(0.0);
        let predicted = 2.0 * f - br.force_prev.get(i).copied().unwrap_or(0.0);
        let used = br.force_used.get(i).copied().unwrap_or(0.0);
        let g = -ground - predicted - used + nm.a2 * br.momentum.get(i).copied().unwrap_or(0.0)
            - 2.0 * br.elastic.get(i).copied().unwrap_or(0.0);
        if let (Some(s1), Some(s0), Some(u), Some(p), Some(d)) = (
            pred1.get_mut(i),
            pred0.get_mut(i),
            br.force_used.get_mut(i),
            br.force_prev.get_mut(i),
            dx.get_mut(i),
        ) {
            (*s1, *s0, *u, *p, *d) = (b1, b0, predicted, f, g);
        }
    }
    let mut rhs = dx;
    solve(lb, &mut dx);
    let mut pass = Pass {
        model,
        cars,
        ws,
        b1: &pred1,
        b0: &pred0,
        speed,
        accel,
    };
    pass.rigid_track_forces();
    let mut iterations = 0;
    let mut converged = false;
    let tol = model.cfg.coupling_tolerance;
    let bound = 1.0 / lb.view.lambda_min();
    let mut corr: Coordinates = [0.0; MAX_COORDINATES];
    while iterations < model.cfg.max_coupling_iterations {
        iterations += 1;
        if on_count > 0 {
            let trial = Trial {
                base: &br.x,
                delta: Some(&dx),
            };
            pass.linked_forces(trial, &mut br.force);
        } else {
            br.force.iter_mut().take(n).for_each(|f| *f = 0.0);
        }
        let mut norm2 = 0.0f64;
        let mut max_x = 0.0f64;
        for ((((c, f), u), x), d) in corr
            .iter_mut()
            .zip(&br.force)
            .zip(&br.force_used)
            .zip(&br.x)
            .zip(&dx)
            .take(n)
        {
            *c = u - f;
            norm2 += *c * *c;
            max_x = max_x.max((x + d).abs());
        }
        let shift = libm::sqrt(norm2) * bound;
        if shift <= tol * max_x || norm2 == 0.0 {
            converged = true;
            break;
        }
        if iterations >= model.cfg.max_coupling_iterations {
            break;
        }
        for (r, c) in rhs.iter_mut().zip(&corr).take(n) {
            *r += c;
        }
        solve(lb, &mut corr);
        for (d, c) in dx.iter_mut().zip(&corr).take(n) {
            *d += c;
        }
        let (used, force) = (&mut br.force_used, &br.force);
        used.iter_mut()
            .zip(force)
            .take(n)
            .for_each(|(u, f)| *u = *f);
    }
    let finite =
        br.x.iter()
            .zip(&dx)
            .take(n)
            .all(|(x, d)| (x + d).is_finite());
    if finite {
        // K̂Δx into corr, then M̂Δx = (g − (1 + a1β)K̂Δx)/σ.
        stiffness_product(lb, &dx, &mut corr);
        for i in 0..n {
            let (d, kd, g) = (
                dx.get(i).copied().unwrap_or(0.0),
                corr.get(i).copied().unwrap_or(0.0),
                rhs.get(i).copied().unwrap_or(0.0),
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
    }
    Outcome {
        iterations,
        converged,
        finite,
    }
}

//! Wheel–rail contact on nonlinear contact mechanics (docs/contact-references.md): one
//! wheel's contact candidates tabulated against its shift ([`table`]), and
//! the Hertz normal and Kalker–Shen–Hedrick–Elkins creep forces they give
//! for a wheel's motion over its rail ([`law`]). The full-order model in
//! `railquake-rom` steps its free wheelsets on these same functions.

pub mod law;
pub mod table;

pub use law::{saturated_resultant, ContactLaw, CreepDamping, WheelForce, WheelMotion};
pub use table::{Candidate, ContactTable, Row, TableError, TableField, TableHeader};

/// Where in a sub-step a wheel's contact changed (detach or recontact):
/// the fraction at which its interference, linear from `before` to
/// `after` over the sub-step, crosses zero; the sub-step's end (1) when
/// either side is off the table's reach (no finite gap).
pub fn crossing_fraction(before: f64, after: f64) -> f64 {
    if before.is_finite() && after.is_finite() {
        before / (before - after)
    } else {
        1.0
    }
}

/// The rails' motion (u, u̇ of Y, Z, Θ) at τ ∈ [0, 1] of a step of `dt`
/// from `a` to `b`: the cubic Hermite of the values and rates at the step's
/// ends, and its derivative — what a wheelset's sub-steps ride on between
/// the deck's steps.
pub fn rail_motion_between(
    a: &[[f64; 3]; 2],
    b: &[[f64; 3]; 2],
    dt: f64,
    tau: f64,
) -> [[f64; 3]; 2] {
    let (t2, t3) = (tau * tau, tau * tau * tau);
    let (h00, h10, h01, h11) = (
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + tau,
        -2.0 * t3 + 3.0 * t2,
        t3 - t2,
    );
    let (d00, d10, d01, d11) = (
        (6.0 * t2 - 6.0 * tau) / dt,
        3.0 * t2 - 4.0 * tau + 1.0,
        (6.0 * tau - 6.0 * t2) / dt,
        3.0 * t2 - 2.0 * tau,
    );
    let ([u0, v0], [u1, v1]) = (a, b);
    let (mut values, mut rates) = ([0.0; 3], [0.0; 3]);
    for (((u0, v0), (u1, v1)), (value, rate)) in u0
        .iter()
        .zip(v0)
        .zip(u1.iter().zip(v1))
        .zip(values.iter_mut().zip(rates.iter_mut()))
    {
        *value = h00 * u0 + h10 * dt * v0 + h01 * u1 + h11 * dt * v1;
        *rate = d00 * u0 + d10 * v0 + d01 * u1 + d11 * v1;
    }
    [values, rates]
}

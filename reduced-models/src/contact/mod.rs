//! Wheel–rail contact mechanics for the full-order model's nonlinear
//! contact (docs/contact-references.md gives the formulas and their
//! sources).
//!
//! - [`hertz`]: the Hertz contact ellipse and the normal force–approach law
//!   N = C_H δ^{3/2} from the principal relative curvatures.
//! - [`profile`]: parametric wheel (cone and flange) and rail-head (crown and
//!   gauge corner) profiles.
//! - [`geometry`]: the contact points, angles and rolling radii of a wheel on
//!   its rail and of a wheelset at a lateral displacement.
//! - [`wheelset`]: a free wheelset's lateral and yaw motion on rigid rails
//!   under these contacts (Klingel's kinematic oscillation at low speed).
//! - [`normal`]: a wheel's unilateral Hertz contact in time, detachment and
//!   recontact located by the stepping.
//! - [`climb`]: Nadal's limit and a one-wheel flange-climb rig that checks it.
//! - [`creep`]: Kalker's linear creep coefficients and the Shen–Hedrick–Elkins
//!   saturation of the creep forces.
//! - [`spec`]: the contact's parameters as a validated TOML file.
//! - [`table`]: one wheel's contact candidates tabulated against its shift
//!   (the core's table, which the full-order model and the core step on).
//! - [`section`]: the package's contact section, one table per wheel radius.

pub mod climb;
pub mod creep;
pub mod geometry;
pub mod hertz;
pub mod normal;
pub mod profile;
pub mod rail_shapes;
pub mod section;
pub mod spec;
pub mod table;
pub mod wheelset;

/// One classical Runge–Kutta step of ṡ = f(t, s) from (t, s) over h.
pub fn rk4_step<const N: usize>(
    f: impl Fn(f64, [f64; N]) -> [f64; N],
    t: f64,
    s: [f64; N],
    h: f64,
) -> [f64; N] {
    let add = |a: [f64; N], k: [f64; N], c: f64| -> [f64; N] {
        core::array::from_fn(|i| a[i] + c * k[i])
    };
    let k1 = f(t, s);
    let k2 = f(t + 0.5 * h, add(s, k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, add(s, k2, 0.5 * h));
    let k4 = f(t + h, add(s, k3, h));
    core::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

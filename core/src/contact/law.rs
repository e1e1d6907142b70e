//! One wheel's forces from its rail on nonlinear contact (docs/contact-references.md):
//! Hertz normal forces at each contact candidate of the wheel's shift (tread
//! and flange, [`ContactTable`]), Kalker's linear creep with spin, saturated
//! by Shen–Hedrick–Elkins.
//!
//! Axes are the track's: y to the left, z up, x forward; side σ = +1 for the
//! left wheel (at y = +b), −1 for the right. Per wheel, relative to its rail:
//! - outward shift s = σ y (y the wheelset's lateral displacement over the
//!   rail's, at rail level);
//! - vertical position w = z + σ b θ (θ the roll, positive raising the left
//!   wheel) above the wheel's static place;
//! - each candidate k's vertical interference Δ_k = H_k(s) − H₀ + Δ₀ − w,
//!   with H₀ the centred wheel's rest height and Δ₀ its static interference;
//!   normal approach δ_k = Δ_k cos γ_k, N_k = C_H,k δ_k^{3/2} (0 when apart);
//! - the normal from rail to wheel n = (−σ sin γ, cos γ) in (y, z), the
//!   tangent across t = (cos γ, σ sin γ);
//! - creepages at speed V (axle spin V/r₀): ξ_x = −σ b ψ̇/V − (r_k − r₀)/r₀,
//!   ξ_y = (ẏ cos γ + σ ẇ sin γ)/V − ψ cos γ, spin φ = ψ̇ cos γ/V − σ sin γ/r₀;
//!   below the smallest creep speed V_c the slip velocities are divided by
//!   V_c instead, the rolling terms (r_k − r₀)/r₀, ψ and sin γ/r₀ scaled by
//!   V/V_c (they are slips of the rolling, which stops);
//!   creep forces F_x = −f₁₁ ξ_x, F_y = −f₂₂ ξ_y − f₂₃ φ with
//!   f₁₁ = G ab C₁₁, f₂₂ = G ab C₂₂, f₂₃ = G (ab)^{3/2} C₂₃, their resultant
//!   saturated at μN;
//! - the rail's force on the wheel: lateral N n_y + F_y t_y, vertical
//!   N n_z + F_y t_z, longitudinal F_x (its yaw moment −σ b F_x).
//!
//! A wheel shifted beyond the table's reach has left its rail head: it
//! feels no force, and [`WheelForce::on_table`] says so.

use super::table::{Candidate, ContactTable};

/// Shen–Hedrick–Elkins: the saturated resultant F′ for a linear-theory
/// resultant `linear` ≥ 0 under the friction limit `limit` = μN ≥ 0 \[N\]:
/// F′ = μN (β − β²/3 + β³/27) for β = F/μN < 3, μN beyond.
pub fn saturated_resultant(linear: f64, limit: f64) -> f64 {
    if limit <= 0.0 {
        return 0.0;
    }
    let beta = linear / limit;
    if beta >= 3.0 {
        limit
    } else {
        limit * (beta - beta * beta / 3.0 + beta * beta * beta / 27.0)
    }
}

/// The contact's material constants and the centred wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Shear modulus G \[Pa\].
    pub shear: f64,
    /// Friction coefficient μ.
    pub friction: f64,
    /// Centred rolling radius r₀ \[m\].
    pub r0: f64,
    /// Contact half-spacing b \[m\].
    pub b: f64,
    /// Speed below which creepages are formed at it \[m/s\].
    pub min_speed: f64,
}

/// A wheel's motion relative to its rail.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelMotion {
    /// Side σ: +1 left, −1 right.
    pub side: f64,
    /// Lateral displacement y and its rate \[m, m/s\].
    pub y: [f64; 2],
    /// Vertical position w over the static place and its rate \[m, m/s\].
    pub w: [f64; 2],
    /// Yaw ψ and its rate \[rad, rad/s\].
    pub yaw: [f64; 2],
    /// Forward speed V \[m/s\].
    pub speed: f64,
    /// Static vertical interference Δ₀ \[m\].
    pub static_interference: f64,
}

/// The rail's force on one wheel and what it says about the contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelForce {
    /// Lateral force, +y \[N\].
    pub lateral: f64,
    /// Vertical force, +z \[N\].
    pub vertical: f64,
    /// Longitudinal creep force \[N\].
    pub longitudinal: f64,
    /// The largest interference of its candidates (negative: the gap) \[m\].
    pub interference: f64,
    /// Sum of the normal forces \[N\].
    pub normal: f64,
    /// Outward shift \[m\].
    pub shift: f64,
    /// Whether the shift lies within the table's reach (the wheel is over
    /// its rail head).
    pub on_table: bool,
    /// Each touching candidate's creep damping (tread first), for an
    /// integrator that takes the creep implicitly.
    pub damping: [CreepDamping; 2],
    /// The flange candidate's normal force \[N\] (0 when it does not touch).
    pub flange_normal: f64,
    /// The flange candidate's rise H − H₀ \[m\]: how far up its flange the
    /// wheel stands while the flange is loaded.
    pub flange_rise: f64,
}

/// How one candidate's creep force falls with the slip velocities, its
/// saturation held at the present state: F_y along the contact's tangent
/// t = (cos γ, σ sin γ) in (y, w) is −d_t (t · v_rel), and the yaw moment
/// of F_x is −d_ψ ψ̇. With the saturation's secant s = F′/F_lin:
/// d_t = s f₂₂/V and d_ψ = s f₁₁ b²/V. Zero for a candidate apart.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CreepDamping {
    /// d_t \[N s/m\].
    pub tangent: f64,
    /// d_ψ \[N m s/rad\].
    pub yaw: f64,
    /// sin γ and cos γ of the candidate.
    pub sin_cos: (f64, f64),
}

impl WheelForce {
    /// The lateral force towards the track centre, against the wheel's
    /// flange (the Y of Y/Q): −σ times the lateral force \[N\].
    pub fn flange_side_lateral(&self, side: f64) -> f64 {
        -side * self.lateral
    }
}

/// x^{3/2} for x ≥ 0.
fn pow_three_halves(x: f64) -> f64 {
    x * libm::sqrt(x)
}

/// x^{2/3}.
fn pow_two_thirds(x: f64) -> f64 {
    let c = libm::cbrt(x);
    c * c
}

impl ContactLaw {
    /// The forces of `table`'s wheel in motion `m`.
    pub fn wheel_force<B: AsRef<[u8]>>(
        &self,
        table: &ContactTable<B>,
        m: &WheelMotion,
    ) -> WheelForce {
        let sigma = m.side;
        let shift = sigma * m.y[0];
        let mut out = WheelForce {
            interference: f64::NEG_INFINITY,
            shift,
            ..WheelForce::default()
        };
        let Some(row) = table.at(shift) else {
            return out;
        };
        out.on_table = true;
        let v = m.speed.max(self.min_speed);
        let rolling = m.speed.max(0.0) / v;
        let w = m.w[0] - m.static_interference;
        let candidates = core::iter::once(row.tread).chain(row.flange);
        for (k, (c, damping)) in candidates.zip(out.damping.iter_mut()).enumerate() {
            let interference = c.rise - w;
            out.interference = out.interference.max(interference);
            if interference <= 0.0 {
                continue;
            }
            let (sin, cos) = (libm::sin(c.angle), libm::cos(c.angle));
            let n = c.stiffness * pow_three_halves(interference * cos);
            let (fx, fy, d) = self.creep(&c, n, m, (v, rolling), (sin, cos));
            out.lateral += -sigma * n * sin + fy * cos;
            out.vertical += n * cos + sigma * fy * sin;
            out.longitudinal += fx;
            out.normal += n;
            *damping = d;
            if k == 1 {
                out.flange_normal = n;
                out.flange_rise = c.rise;
            }
        }
        out
    }

    /// Saturated creep forces (F_x, F_y) of candidate `c` under normal `n`,
    /// and their damping.
    fn creep(
        &self,
        c: &Candidate,
        n: f64,
        m: &WheelMotion,
        (v, rolling): (f64, f64),
        (sin, cos): (f64, f64),
    ) -> (f64, f64, CreepDamping) {
        let sigma = m.side;
        let xi_x = -sigma * self.b * m.yaw[1] / v - rolling * (c.radius - self.r0) / self.r0;
        let xi_y = (m.y[1] * cos + sigma * m.w[1] * sin) / v - rolling * m.yaw[0] * cos;
        let spin = m.yaw[1] * cos / v - rolling * sigma * sin / self.r0;
        let ab = c.area_unit * pow_two_thirds(n);
        let [c11, c22, c23] = c.kalker;
        let fx = -self.shear * ab * c11 * xi_x;
        let fy = -self.shear * ab * c22 * xi_y - self.shear * ab * libm::sqrt(ab) * c23 * spin;
        let linear = libm::hypot(fx, fy);
        // At zero creep the saturation's slope is 1 (0 without friction).
        let scale = if self.friction * n <= 0.0 {
            0.0
        } else if linear == 0.0 {
            1.0
        } else {
            saturated_resultant(linear, self.friction * n) / linear
        };
        let damping = CreepDamping {
            tangent: scale * self.shear * ab * c22 / v,
            yaw: scale * self.shear * ab * c11 * self.b * self.b / v,
            sin_cos: (sin, cos),
        };
        (scale * fx, scale * fy, damping)
    }

    /// Δ₀ for a static vertical wheel load `p0` \[N\] on the centred tread
    /// rolling at `speed`: the vertical force of [`Self::wheel_force`] at
    /// rest is p0. Its normal part N cos γ with N = C_H (Δ cos γ)^{3/2}
    /// gives the first guess; the spin creep's vertical part (F_y σ sin γ,
    /// below 0.5 % of p0 on a tread) is then taken out by the fixed point
    /// Δ ← Δ (p0 / P(Δ))^{2/3}, which contracts by that fraction per pass.
    pub fn static_interference<B: AsRef<[u8]>>(
        &self,
        table: &ContactTable<B>,
        p0: f64,
        speed: f64,
    ) -> f64 {
        let c = table.centre();
        let cos = libm::cos(c.angle);
        let mut delta = pow_two_thirds(p0.max(0.0) / (c.stiffness * cos)) / cos;
        if p0 <= 0.0 {
            return delta;
        }
        for _ in 0..40 {
            let at_rest = WheelMotion {
                side: 1.0,
                speed,
                static_interference: delta,
                ..WheelMotion::default()
            };
            let p = self.wheel_force(table, &at_rest).vertical;
            if p <= 0.0 || (p / p0 - 1.0).abs() < 1e-14 {
                break;
            }
            delta *= pow_two_thirds(p0 / p);
        }
        delta
    }
}

//! Tangential contact: Kalker's linear creep coefficients and the
//! Shen–Hedrick–Elkins saturation.
//!
//! For a contact ellipse of semi-axes a (rolling direction) and b, shear
//! modulus G, longitudinal and lateral creepages ξ_x, ξ_y (dimensionless)
//! and spin φ \[1/m\], Kalker's linear theory gives
//!
//!   F_x = −G ab C11 ξ_x,   F_y = −G ab C22 ξ_y − G (ab)^{3/2} C23 φ,
//!
//! with C_ij(a/b, ν) from Kalker's table (Kalker 1990, Table E.3: a/b from
//! 0.1 to 10, ν = 0, 0.25, 0.5), linear in a/b between its rows and
//! quadratic in ν through its three columns, on 1/C: as a/b → 0, C₁₁ →
//! π²/(4(1 − ν)), whose inverse is linear in ν, so the interpolation in ν is
//! exact there. Beyond the table's a/b range its asymptotes for a thin
//! ellipse take over (Kalker's, as Vollebregt's CONTACT states them), with
//! g the ratio of the short semi-axis to the long one:
//!
//! - a ≪ b (g = a/b → 0): C₁₁ = π²/(4(1 − ν)), C₂₂ = π²/4,
//!   C₂₃ = π√g/(3(1 − ν)) · (1 + ν(ln(16/g) − 5));
//! - a ≫ b (g = b/a → 0, Λ = ln(16/g²)):
//!   C₁₁ = 2π/((Λ − 2ν) g) · (1 + (3 − ln 4)/(Λ − 2ν)),
//!   C₂₂ = 2π/g · (1 + (1 − ν)(3 − ln 4)/((1 − ν)Λ + 2ν)) / ((1 − ν)Λ + 2ν),
//!   C₂₃ = 2π/(3 g^{3/2} ((1 − ν)Λ − 2 + 4ν)).
//!
//! The asymptotes lie within 2–6 % of the table at its edges (g = 0.1:
//! C11 and C22 2–4.5 % below it at a/b = 10, C23 5–6 % at a/b = 0.1); the
//! difference is carried in and let go linearly in g, C = C_asym(g)·(1 +
//! (C_tab(0.1)/C_asym(0.1) − 1)·g/0.1), so that the coefficients are
//! continuous at the edge and tend to the asymptote. A flange contact's
//! ellipse (a/b ≈ 18 on the 13 mm gauge corner) is in that range.
//!
//! The resultant saturates by Shen–Hedrick–Elkins: with β = F/(μN),
//! F′ = μN (β − β²/3 + β³/27) for β ≤ 3 and μN beyond, each component
//! scaled by F′/F. It is chosen over Polach's method because it is smooth
//! (C¹ at saturation), needs no fitted parameters and its cost is a few
//! multiplications; Polach's fall of adhesion with slip velocity matters for
//! traction and braking near the adhesion limit, not for the lateral creep
//! of a shaken wheelset.

use core::f64::consts::PI;

pub use railquake_core::contact::saturated_resultant;

/// Kalker's Table E.3: a/b, then C₁₁, C₂₂, C₂₃ each at ν = 0, 0.25, 0.5.
// C22 = 3.14 at a/b = 0.6 is the table's value, not an approximation of π.
#[allow(clippy::approx_constant)]
#[rustfmt::skip]
const KALKER: [[f64; 10]; 19] = [
    [0.1,       2.51, 3.31, 4.85,  2.51, 2.52, 2.53,  0.334, 0.473, 0.731],
    [0.2,       2.59, 3.37, 4.81,  2.59, 2.63, 2.66,  0.483, 0.603, 0.809],
    [0.3,       2.68, 3.44, 4.80,  2.68, 2.75, 2.81,  0.607, 0.715, 0.889],
    [0.4,       2.78, 3.53, 4.82,  2.78, 2.88, 2.98,  0.720, 0.823, 0.977],
    [0.5,       2.88, 3.62, 4.83,  2.88, 3.01, 3.14,  0.827, 0.929, 1.07],
    [0.6,       2.98, 3.72, 4.91,  2.98, 3.14, 3.31,  0.930, 1.03,  1.18],
    [0.7,       3.09, 3.81, 4.97,  3.09, 3.28, 3.48,  1.03,  1.14,  1.29],
    [0.8,       3.19, 3.91, 5.05,  3.19, 3.41, 3.65,  1.13,  1.25,  1.40],
    [0.9,       3.29, 4.01, 5.12,  3.29, 3.54, 3.82,  1.23,  1.36,  1.51],
    [1.0,       3.40, 4.12, 5.20,  3.40, 3.67, 3.98,  1.33,  1.47,  1.63],
    [1.0 / 0.9, 3.51, 4.22, 5.30,  3.51, 3.81, 4.16,  1.44,  1.59,  1.77],
    [1.0 / 0.8, 3.65, 4.36, 5.42,  3.65, 3.99, 4.39,  1.58,  1.75,  1.94],
    [1.0 / 0.7, 3.82, 4.54, 5.58,  3.82, 4.21, 4.67,  1.76,  1.95,  2.18],
    [1.0 / 0.6, 4.06, 4.78, 5.80,  4.06, 4.50, 5.04,  2.01,  2.23,  2.50],
    [2.0,       4.37, 5.10, 6.11,  4.37, 4.90, 5.56,  2.35,  2.62,  2.96],
    [2.5,       4.84, 5.57, 6.57,  4.84, 5.48, 6.31,  2.88,  3.24,  3.70],
    [1.0 / 0.3, 5.57, 6.34, 7.34,  5.57, 6.40, 7.51,  3.79,  4.32,  5.01],
    [5.0,       6.96, 7.78, 8.82,  6.96, 8.14, 9.79,  5.72,  6.63,  7.89],
    [10.0,      10.7, 11.7, 12.9,  10.7, 12.8, 16.0,  12.2,  14.6,  18.0],
];

/// The table's a/b range.
const TABLE_RANGE: (f64, f64) = (0.1, 10.0);
/// The ellipses the coefficients are given for: a/b from 1/1000 to 1000
/// (beyond, the contact is a line, not an ellipse).
const RANGE: (f64, f64) = (1e-3, 1e3);

/// Quadratic through (0, y₀), (0.25, y₁), (0.5, y₂) at ν.
fn in_nu(y: [f64; 3], nu: f64) -> f64 {
    let l0 = (nu - 0.25) * (nu - 0.5) / 0.125;
    let l1 = nu * (nu - 0.5) / -0.0625;
    let l2 = nu * (nu - 0.25) / 0.125;
    l0 * y[0] + l1 * y[1] + l2 * y[2]
}

/// The table at a/b within its range, for ν.
fn tabulated(a_over_b: f64, nu: f64) -> Option<[f64; 3]> {
    let row = KALKER.windows(2).find(|w| a_over_b <= w[1][0])?;
    let (lo, hi) = (row[0], row[1]);
    let f = (a_over_b - lo[0]) / (hi[0] - lo[0]);
    let at = |k: usize| lo[k] + f * (hi[k] - lo[k]);
    Some([1, 4, 7].map(|k| 1.0 / in_nu([1.0 / at(k), 1.0 / at(k + 1), 1.0 / at(k + 2)], nu)))
}

/// Kalker's asymptotes for a thin ellipse: `a_over_b` below or above 1.
fn asymptotic(a_over_b: f64, nu: f64) -> [f64; 3] {
    if a_over_b < 1.0 {
        let g = a_over_b;
        [
            PI * PI / (4.0 * (1.0 - nu)),
            PI * PI / 4.0,
            PI * g.sqrt() / (3.0 * (1.0 - nu)) * (1.0 + nu * ((16.0 / g).ln() - 5.0)),
        ]
    } else {
        let g = 1.0 / a_over_b;
        let lambda = (16.0 / (g * g)).ln();
        let k = 3.0 - 4f64.ln();
        let d22 = (1.0 - nu) * lambda + 2.0 * nu;
        [
            2.0 * PI / ((lambda - 2.0 * nu) * g) * (1.0 + k / (lambda - 2.0 * nu)),
            2.0 * PI / g * (1.0 + (1.0 - nu) * k / d22) / d22,
            2.0 * PI / (3.0 * g.powf(1.5) * ((1.0 - nu) * lambda - 2.0 + 4.0 * nu)),
        ]
    }
}

/// Kalker's C₁₁, C₂₂, C₂₃ at semi-axis ratio `a_over_b` (a along the
/// rolling direction) and Poisson's ratio `nu`: the table within a/b 0.1
/// to 10, its asymptotes beyond (module docs); `None` for a/b outside
/// 1/1000 to 1000 or ν outside 0 to 0.5.
pub fn kalker_coefficients(a_over_b: f64, nu: f64) -> Option<[f64; 3]> {
    if !((RANGE.0..=RANGE.1).contains(&a_over_b) && (0.0..=0.5).contains(&nu)) {
        return None;
    }
    let (lo, hi) = TABLE_RANGE;
    if (lo..=hi).contains(&a_over_b) {
        return tabulated(a_over_b, nu);
    }
    let edge = if a_over_b < lo { lo } else { hi };
    let (table, asym_edge) = (tabulated(edge, nu)?, asymptotic(edge, nu));
    // g / 0.1: the thin ratio against the table's edge (both below 1).
    let fade = if a_over_b < lo {
        a_over_b / lo
    } else {
        hi / a_over_b
    };
    let asym = asymptotic(a_over_b, nu);
    Some(core::array::from_fn(|i| {
        asym[i] * (1.0 + (table[i] / asym_edge[i] - 1.0) * fade)
    }))
}

/// Creep forces (F_x, F_y) \[N\] of a contact: Kalker's linear law
/// saturated by Shen–Hedrick–Elkins at μN. `axes` are (a, b) \[m\],
/// `(shear, nu)` G \[Pa\] and Poisson's ratio, `creep` (ξ_x, ξ_y, φ \[1/m\]).
pub fn creep_forces(
    axes: (f64, f64),
    (shear, nu): (f64, f64),
    creep: (f64, f64, f64),
    normal: f64,
    friction: f64,
) -> Option<(f64, f64)> {
    let (a, b) = axes;
    let [c11, c22, c23] = kalker_coefficients(a / b, nu)?;
    let ab = a * b;
    let fx = -shear * ab * c11 * creep.0;
    let fy = -shear * ab * c22 * creep.1 - shear * ab.powf(1.5) * c23 * creep.2;
    let resultant = fx.hypot(fy);
    if resultant == 0.0 {
        return Some((0.0, 0.0));
    }
    let scale = saturated_resultant(resultant, friction * normal.max(0.0)) / resultant;
    Some((scale * fx, scale * fy))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The saturation law's own properties: slope 1 at zero (the linear
    /// law for small creep), μN with zero slope at β = 3 (C¹ onto the
    /// friction limit), monotone and never above μN.
    #[test]
    fn the_saturation_is_linear_at_first_and_meets_the_friction_limit_smoothly() {
        let limit = 1e4;
        let small = 1e-6 * limit;
        assert!((saturated_resultant(small, limit) / small - 1.0).abs() < 1e-6);
        assert!((saturated_resultant(3.0 * limit, limit) - limit).abs() < 1e-9);
        let h = 1e-6 * limit;
        let slope = (saturated_resultant(3.0 * limit, limit)
            - saturated_resultant(3.0 * limit - h, limit))
            / h;
        assert!(slope.abs() < 1e-5, "slope at saturation {slope}");
        let mut previous = 0.0;
        for k in 1..=400 {
            let f = saturated_resultant(f64::from(k) * 0.01 * limit, limit);
            assert!(f >= previous && f <= limit);
            previous = f;
        }
        assert_eq!(saturated_resultant(5.0, 0.0), 0.0);
    }

    /// Small creepage gives Kalker's linear forces; large creepage gives a
    /// resultant of μN in the linear law's direction.
    #[test]
    fn creep_forces_follow_kalker_then_saturate_in_the_same_direction() {
        let (axes, g, n, mu) = ((6.15e-3, 4.84e-3), (80.8e9, 0.3), 70e3, 0.3);
        let [c11, c22, _] = kalker_coefficients(axes.0 / axes.1, g.1).unwrap();
        let g0 = g.0;
        let ab = axes.0 * axes.1;
        let (fx, fy) = creep_forces(axes, g, (1e-7, -2e-7, 0.0), n, mu).unwrap();
        assert!((fx / (-g0 * ab * c11 * 1e-7) - 1.0).abs() < 1e-4);
        assert!((fy / (g0 * ab * c22 * 2e-7) - 1.0).abs() < 1e-4);
        let (fx, fy) = creep_forces(axes, g, (0.03, -0.04, 0.0), n, mu).unwrap();
        assert!((fx.hypot(fy) - mu * n).abs() < 1e-6 * n);
        let linear = (-c11 * 0.03, c22 * 0.04);
        assert!((fy / fx - linear.1 / linear.0).abs() < 1e-12);
        assert_eq!(
            creep_forces(axes, g, (0.0, 0.0, 0.0), n, mu),
            Some((0.0, 0.0))
        );
    }

    /// At its rows and columns the interpolation is the table itself
    /// (Lagrange through its own nodes); between rows it is linear in a/b.
    #[test]
    fn the_coefficients_are_the_table_at_its_rows_and_columns() {
        for row in KALKER {
            for (j, nu) in [0.0, 0.25, 0.5].into_iter().enumerate() {
                let c = kalker_coefficients(row[0], nu).unwrap();
                for (i, got) in c.iter().enumerate() {
                    let want = row[1 + 3 * i + j];
                    assert!(
                        (got / want - 1.0).abs() < 1e-12,
                        "a/b {} ν {nu}: {got} against {want}",
                        row[0]
                    );
                }
            }
        }
        let c = kalker_coefficients(0.75, 0.25).unwrap();
        assert!((c[0] - 0.5 * (3.81 + 3.91)).abs() < 1e-12);
        // C11, C22, C23 rise with a/b across the table in each column, but
        // for C11 at ν = 0.5, which dips from 4.85 to 4.80 below a/b = 0.4.
        for w in KALKER.windows(2) {
            assert!((1..10).filter(|k| *k != 3).all(|k| w[1][k] > w[0][k]));
        }
    }

    /// ν = 0.3 (the contact's steel) lies between the 0.25 and 0.5 columns:
    /// on a round ellipse +4.4 % on C11, +1.6 % on C22 and +2.0 % on C23
    /// over the 0.25 column the coefficients used to be taken from. As
    /// a/b → 0 the interpolation meets Kalker's closed form
    /// C11 = π²/(4(1 − ν)) (its inverse is linear in ν), to the table's
    /// difference from it at its edge (at most 2 %) carried in at a/b = 1e-3
    /// with the weight 0.01: 2e-4.
    #[test]
    fn poisson_03_lies_between_the_columns_and_meets_the_closed_form() {
        let c = kalker_coefficients(1.0, 0.3).unwrap();
        let rise = [c[0] / 4.12, c[1] / 3.67, c[2] / 1.47].map(|r| r - 1.0);
        for (r, want) in rise.iter().zip([0.044, 0.016, 0.020]) {
            assert!((r - want).abs() < 0.002, "{rise:?}");
        }
        for (got, (lo, hi)) in c.iter().zip([(4.12, 5.20), (3.67, 3.98), (1.47, 1.63)]) {
            assert!(*got > lo && *got < hi);
        }
        for nu in [0.0, 0.3, 0.45] {
            let c11 = kalker_coefficients(1e-3, nu).unwrap()[0];
            let closed = PI * PI / (4.0 * (1.0 - nu));
            assert!(
                (c11 / closed - 1.0).abs() < 2e-4,
                "ν {nu}: {c11} against {closed}"
            );
        }
    }

    /// Beyond the table (a flange's thin ellipse) the asymptotes continue
    /// the coefficients without a jump at the table's edges, rising on: at
    /// a/b = 18 they are 1.5 (C11), 1.6 (C22) and 2.1 (C23) times the
    /// values at a/b = 10 the table used to be clamped at; far out they are
    /// Kalker's asymptotes.
    #[test]
    fn beyond_the_table_the_asymptotes_continue_it() {
        let nu = 0.3;
        for edge in [0.1, 10.0] {
            let inside = kalker_coefficients(edge, nu).unwrap();
            let out = kalker_coefficients(
                if edge < 1.0 {
                    edge * (1.0 - 1e-9)
                } else {
                    edge * (1.0 + 1e-9)
                },
                nu,
            )
            .unwrap();
            for (a, b) in inside.iter().zip(out) {
                assert!(
                    (b / a - 1.0).abs() < 1e-6,
                    "edge {edge}: {inside:?} {out:?}"
                );
            }
        }
        let (clamped, flange) = (
            kalker_coefficients(10.0, nu).unwrap(),
            kalker_coefficients(18.0, nu).unwrap(),
        );
        let ratio: Vec<f64> = flange.iter().zip(clamped).map(|(f, c)| f / c).collect();
        for (r, (lo, hi)) in ratio.iter().zip([(1.4, 1.6), (1.5, 1.7), (2.0, 2.2)]) {
            assert!(*r > lo && *r < hi, "{ratio:?}");
        }
        let mut previous = clamped;
        for k in 1..=40 {
            let c = kalker_coefficients(10.0 * 1.1f64.powi(k), nu).unwrap();
            assert!(c.iter().zip(previous).all(|(a, b)| *a > b));
            previous = c;
        }
        let far = kalker_coefficients(1e3, nu).unwrap();
        for (f, a) in far.iter().zip(asymptotic(1e3, nu)) {
            assert!((f / a - 1.0).abs() < 1e-3, "{far:?}");
        }
    }

    #[test]
    fn ratios_and_poisson_outside_the_ranges_are_refused() {
        for (r, nu) in [
            (5e-4, 0.3),
            (2e3, 0.3),
            (f64::NAN, 0.3),
            (1.0, -0.1),
            (1.0, 0.6),
            (1.0, f64::NAN),
        ] {
            assert!(kalker_coefficients(r, nu).is_none(), "{r} {nu}");
        }
    }
}

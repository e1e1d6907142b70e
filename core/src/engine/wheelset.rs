//! Linked wheel–rail kinematics (DESIGN §3.3) of one wheelset on the bridge
//! in one step: where it is in the shape tables, and the modal products it
//! needs.
//!
//! With Hermite weights at the wheelset's position, a modal vector z gives
//! for each component c ∈ {y, z, θ}:
//!   P0_c(z) = Σ_n z_n φ_c,n(s), P1_c(z) = Σ_n z_n φ'_c,n(s), P2_c(z) = Σ_n z_n φ''_c,n(s),
//! from nine dot products with the table rows of the two stations around s.
//! The wheelset's motion then follows by the convective derivatives:
//!   u = P0(q), u̇ = P0(q̇) + V P1(q), ü = P0(q̈) + 2V P1(q̇) + (V² P2 + V̇ P1)(q).

use crate::linalg::values;
use crate::package::ModelPackage;

/// Position of a wheelset in the tables, with its interpolation weights.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TablePosition {
    /// Left station.
    pub station: usize,
    /// Weights of (φ_k, φ'_k, φ_k+1, φ'_k+1) for the value.
    pub value: [f64; 4],
    /// Weights of the same for the first derivative.
    pub slope: [f64; 4],
    /// Weights of (φ''_k, φ''_k+1) for the second derivative.
    pub curvature: [f64; 2],
}

impl TablePosition {
    /// Weights at track position `s`; `None` off the bridge.
    pub fn at(pkg: &ModelPackage<'_>, s: f64) -> Option<Self> {
        let (k, h, t) = pkg.locate(s)?;
        let (t2, t3) = (t * t, t * t * t);
        Some(Self {
            station: k,
            value: [
                2.0 * t3 - 3.0 * t2 + 1.0,
                h * (t3 - 2.0 * t2 + t),
                -2.0 * t3 + 3.0 * t2,
                h * (t3 - t2),
            ],
            slope: [
                (6.0 * t2 - 6.0 * t) / h,
                3.0 * t2 - 4.0 * t + 1.0,
                (6.0 * t - 6.0 * t2) / h,
                3.0 * t2 - 2.0 * t,
            ],
            curvature: [1.0 - t, t],
        })
    }
}

/// Dot product of a table row (little-endian bytes) with a modal vector.
fn dot(row: &[u8], z: &[f64]) -> f64 {
    values(row).zip(z).map(|(a, b)| a * b).sum()
}

/// P0, P1, P2 of each component for modal vector `z` (first `n` modes).
pub fn products(pkg: &ModelPackage<'_>, at: &TablePosition, z: &[f64]) -> [[f64; 3]; 3] {
    let mut out = [[0.0; 3]; 3];
    let row = |station: usize, r: usize| pkg.shape_row(station, r).unwrap_or(&[]);
    for (c, o) in out.iter_mut().enumerate() {
        let (k0, k1) = (at.station, at.station + 1);
        let d = [
            dot(row(k0, 3 * c), z),
            dot(row(k0, 3 * c + 1), z),
            dot(row(k1, 3 * c), z),
            dot(row(k1, 3 * c + 1), z),
        ];
        let w = |wt: &[f64; 4]| wt.iter().zip(d).map(|(a, b)| a * b).sum::<f64>();
        o[0] = w(&at.value);
        o[1] = w(&at.slope);
        o[2] = at.curvature[0] * dot(row(k0, 3 * c + 2), z)
            + at.curvature[1] * dot(row(k1, 3 * c + 2), z);
    }
    out
}

/// P0 and P1 only (for the per-step constants).
pub fn value_and_slope(pkg: &ModelPackage<'_>, at: &TablePosition, z: &[f64]) -> [[f64; 2]; 3] {
    let mut out = [[0.0; 2]; 3];
    let row = |station: usize, r: usize| pkg.shape_row(station, r).unwrap_or(&[]);
    for (c, o) in out.iter_mut().enumerate() {
        let (k0, k1) = (at.station, at.station + 1);
        let d = [
            dot(row(k0, 3 * c), z),
            dot(row(k0, 3 * c + 1), z),
            dot(row(k1, 3 * c), z),
            dot(row(k1, 3 * c + 1), z),
        ];
        o[0] = at.value.iter().zip(d).map(|(a, b)| a * b).sum();
        o[1] = at.slope.iter().zip(d).map(|(a, b)| a * b).sum();
    }
    out
}

/// f_n += Σ_c r_c φ_c,n(s): the modal force of a wheelset force `r` (y, z, θ).
pub fn scatter(pkg: &ModelPackage<'_>, at: &TablePosition, r: [f64; 3], f: &mut [f64]) {
    let row = |station: usize, rr: usize| pkg.shape_row(station, rr).unwrap_or(&[]);
    for (c, rc) in r.iter().enumerate() {
        let parts = [
            (row(at.station, 3 * c), at.value[0]),
            (row(at.station, 3 * c + 1), at.value[1]),
            (row(at.station + 1, 3 * c), at.value[2]),
            (row(at.station + 1, 3 * c + 1), at.value[3]),
        ];
        for (bytes, w) in parts {
            let k = rc * w;
            for (fi, phi) in f.iter_mut().zip(values(bytes)) {
                *fi += k * phi;
            }
        }
    }
}

/// φ_c,n(s) for mode n and the three components.
pub fn shape_of_mode(pkg: &ModelPackage<'_>, at: &TablePosition, n: usize) -> [f64; 3] {
    let v = |station: usize, r: usize| {
        pkg.shape_row(station, r)
            .and_then(|b| b.get(8 * n..8 * n + 8))
            .map_or(0.0, |b| values(b).next().unwrap_or(0.0))
    };
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        *o = at.value[0] * v(at.station, 3 * c)
            + at.value[1] * v(at.station, 3 * c + 1)
            + at.value[2] * v(at.station + 1, 3 * c)
            + at.value[3] * v(at.station + 1, 3 * c + 1);
    }
    out
}

//! The rail's bending between the deck and a free wheel: a continuous rail
//! on its fastenings (a Winkler beam of bending stiffness EI on a foundation
//! of modulus k) follows the deck's rail line u_d(x) not point by point but
//! through the static influence of the beam,
//!
//!   u_r(s) = ∫ η(x − s) u_d(x) dx,  η(x) = (β/2) e^{−β|x|} (cos β|x| + sin β|x|),
//!
//! β = (k / 4EI)^{1/4} (Hetényi): η integrates to 1 and has zero first,
//! second and third moments, so a deck line that is a cubic in x passes
//! unchanged, while a kink (the deck's end rotation at a span joint, which
//! the FE shape functions carry as a jump in slope) is rounded over about
//! ±2/β. The rail's own inertia along the track is not in it (the rail mass
//! under the wheel is the pads' lumped mass).
//!
//! The integral is a trapezoidal sum on a grid of spacing h over ±2π/β (one
//! period of η; the tail beyond holds e^{−2π} ≈ 0.2 % of |η|'s weight),
//! evaluated once for the whole track at the grid's nodes ([`RailLine`]), so
//! that a wheel's rail point in a step is a linear blend of two nodes.

use super::deck::DeckPoint;

/// Grid spacing of the rail line \[m\]: 0.05 m, so that the linear blend
/// between nodes is within (βh)²/8 ≈ 0.07 % of the line's local variation
/// and the trapezoid on η (C¹ at 0) within O((βh)²).
pub const SPACING: f64 = 0.05;

/// The rail's characteristic lengths 1/β \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailBending {
    /// For the lateral line (the rail's lateral EI on its lateral fastening).
    pub lateral: f64,
    /// For the vertical line and the roll (vertical EI on the pads).
    pub vertical: f64,
}

/// The trapezoidal taps w_k of η for characteristic length `length` at
/// offsets k·h, k = −n..=n, n = `half`: normalised to sum to 1 exactly (a
/// uniform deck motion passes as it is); zero past ±2π/β.
pub fn taps(length: f64, h: f64, half: usize) -> Vec<f64> {
    let beta = 1.0 / length;
    let reach = 2.0 * std::f64::consts::PI * length;
    let eta = |x: f64| {
        let a = beta * x.abs();
        if x.abs() > reach + 1e-12 {
            0.0
        } else {
            0.5 * beta * (-a).exp() * (a.cos() + a.sin())
        }
    };
    let mut w: Vec<f64> = (0..=2 * half)
        .map(|k| {
            let x = (k as f64 - half as f64) * h;
            let end = (x.abs() - reach).abs() < 0.5 * h;
            eta(x) * h * if end { 0.5 } else { 1.0 }
        })
        .collect();
    let total: f64 = w.iter().sum();
    w.iter_mut().for_each(|v| *v /= total);
    w
}

/// The lateral and vertical taps of a rail's bending on the [`SPACING`]
/// grid, both over the longer reach: offsets k·h, k = −half..=half.
pub struct BendingTaps {
    /// Taps each side of the centre.
    pub half: usize,
    /// The lateral rail's taps.
    pub lateral: Vec<f64>,
    /// The vertical rail's taps (the vertical and roll rows).
    pub vertical: Vec<f64>,
}

impl From<railquake_core::package::RailSupport> for RailBending {
    /// The rail support's characteristic lengths (lateral, vertical).
    fn from(support: railquake_core::package::RailSupport) -> Self {
        Self {
            lateral: support.bending_lengths.0,
            vertical: support.bending_lengths.1,
        }
    }
}

impl RailBending {
    /// Its taps on the [`SPACING`] grid over ±2π/β of the longer length.
    pub fn taps(&self) -> BendingTaps {
        let longest = self.lateral.max(self.vertical);
        let half = (2.0 * std::f64::consts::PI * longest / SPACING).ceil() as usize;
        BendingTaps {
            half,
            lateral: taps(self.lateral, SPACING, half),
            vertical: taps(self.vertical, SPACING, half),
        }
    }
}

/// The rail's line along the whole track: at each node s_j = s₀ + j h, the
/// deck point Σ_k w_k N(s_j + k h), lateral rows with the lateral taps,
/// vertical and roll rows with the vertical ones.
#[derive(Clone, Debug)]
pub struct RailLine {
    start: f64,
    nodes: Vec<Option<DeckPoint>>,
}

impl RailLine {
    /// The line over [s_min, s_max] for deck points `point(s)` (`None` off
    /// the bridge) on equations 0..`equations`.
    pub fn new(
        bending: RailBending,
        (s_min, s_max): (f64, f64),
        equations: usize,
        point: impl Fn(f64) -> Option<DeckPoint>,
    ) -> Self {
        let h = SPACING;
        let BendingTaps {
            half,
            lateral: lat,
            vertical: ver,
        } = bending.taps();
        let start = s_min - half as f64 * h;
        let count = ((s_max - s_min) / h).ceil() as usize + 2 * half + 1;
        let deck: Vec<Option<DeckPoint>> =
            (0..count).map(|i| point(start + i as f64 * h)).collect();
        // A sparse accumulator: each equation's slot in the node being built.
        let mut slot = vec![usize::MAX; equations];
        let nodes = (0..count)
            .map(|j| {
                let mut out = DeckPoint::default();
                for k in 0..=2 * half {
                    let Some(p) = (j + k)
                        .checked_sub(half)
                        .and_then(|i| deck.get(i)?.as_ref())
                    else {
                        continue;
                    };
                    let (wl, wv) = (lat[k], ver[k]);
                    for (eq, row) in p.eqs.iter().zip(&p.rows) {
                        let Some(s) = slot.get_mut(*eq) else { continue };
                        if *s == usize::MAX {
                            *s = out.eqs.len();
                            out.eqs.push(*eq);
                            out.rows.push([0.0; 9]);
                        }
                        let target = &mut out.rows[*s];
                        for (r, v) in row.iter().enumerate() {
                            target[r] += if r < 3 { wl } else { wv } * v;
                        }
                    }
                }
                out.eqs.iter().for_each(|e| slot[*e] = usize::MAX);
                (!out.eqs.is_empty()).then_some(out)
            })
            .collect();
        Self { start, nodes }
    }

    /// The rail point at s: the linear blend of its two nodes (a node off
    /// the line counts as the still ground); `None` where neither node
    /// touches the deck.
    pub fn at(&self, s: f64) -> Option<DeckPoint> {
        let x = (s - self.start) / SPACING;
        if x.is_nan() || x < 0.0 {
            return None;
        }
        let j = x.floor() as usize;
        let f = x - j as f64;
        let (a, b) = (
            self.nodes.get(j)?.as_ref(),
            self.nodes.get(j + 1).and_then(Option::as_ref),
        );
        let mut out = DeckPoint::default();
        for (p, w) in [(a, 1.0 - f), (b, f)] {
            let Some(p) = p else { continue };
            for (eq, row) in p.eqs.iter().zip(&p.rows) {
                let target = out.row_mut(*eq);
                for (t, v) in target.iter_mut().zip(row) {
                    *t += w * v;
                }
            }
        }
        (!out.eqs.is_empty()).then_some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The taps' moments against the closed forms of η's: ∫η = 1,
    /// ∫η x = ∫η x³ = 0 (symmetry), ∫η x² = 0 (Hetényi's influence bends a
    /// parabola without foundation force), and a kink |x| rounded to
    /// ∫η |x| = 1/(2β) at the joint. Tolerances: the tail beyond R = 2π/β,
    /// bounded with |η| ≤ (β/√2) e^{−β|x|}: for xⁿ it is at most
    /// √2 ∫_R^∞ β e^{−βx} xⁿ dx, i.e. √2 e^{−2π} (R² + 2R/β + 2/β²) for x²
    /// and √2 e^{−2π} (R + 1/β) for |x|; the trapezoid's own error on η
    /// (C¹, its second derivative jumps by 2β³ at 0) is of order (βh)²/12
    /// of the moment's scale at the joint.
    #[test]
    fn the_taps_have_hetenyis_moments() {
        for length in [0.68, 0.85] {
            let half = (2.0 * std::f64::consts::PI * 0.85 / SPACING).ceil() as usize;
            let w = taps(length, SPACING, half);
            let moment = |f: &dyn Fn(f64) -> f64| {
                w.iter()
                    .enumerate()
                    .map(|(k, w)| w * f((k as f64 - half as f64) * SPACING))
                    .sum::<f64>()
            };
            assert!((moment(&|_| 1.0) - 1.0).abs() < 1e-14);
            assert!(moment(&|x| x).abs() < 1e-14);
            assert!(moment(&|x| x * x * x).abs() < 1e-13);
            let r = 2.0 * std::f64::consts::PI * length;
            let tail = 2f64.sqrt() * (-2.0 * std::f64::consts::PI).exp();
            let quad = (SPACING / length).powi(2) / 12.0;
            let second = moment(&|x| x * x);
            let bound = tail * (r * r + 2.0 * r * length + 2.0 * length * length);
            assert!(second.abs() < bound, "{second} against {bound}");
            let kink = moment(&|x| x.abs());
            let bound = tail * (r + length) + quad * length;
            assert!((kink - 0.5 * length).abs() < bound, "{kink}");
        }
    }

    /// A deck line linear in s passes unchanged, row by row, and between
    /// the line's nodes too.
    #[test]
    fn a_straight_deck_line_passes_unchanged() {
        let bending = RailBending {
            lateral: 0.68,
            vertical: 0.85,
        };
        let point = |s: f64| {
            Some(DeckPoint {
                eqs: vec![3, 7],
                rows: vec![[s; 9], [2.0 - s; 9]],
            })
        };
        let line = RailLine::new(bending, (0.0, 4.0), 8, point);
        for s in [1.3, 2.0125] {
            let r = line.at(s).unwrap();
            assert_eq!(r.eqs, vec![3, 7]);
            for (row, want) in r.rows.iter().zip([s, 2.0 - s]) {
                assert!(row.iter().all(|v| (v - want).abs() < 1e-12), "{row:?}");
            }
        }
    }
}

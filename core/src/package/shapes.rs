//! Mode shapes along the track.
//!
//! The track on the bridge is split into *segments*, each with uniformly
//! spaced stations including both of its ends; segments abut, and a station
//! shared by two segments is stored twice, once for each side. The builder
//! makes one segment per girder element, so a shape whose slope or curvature
//! jumps at an element node or a girder joint is stored exactly on both
//! sides.
//!
//! Interpolation between stations k and k+1 (spacing h, t = (s − s_k)/h):
//! φ and φ' from the cubic Hermite polynomial through (φ_k, φ'_k, φ_k+1, φ'_k+1);
//! φ'' linear between φ''_k and φ''_k+1. Inside an element the FE shape is a
//! single cubic (bending) or linear (torsion) polynomial, which these steps
//! reproduce exactly on straight track.

use super::ModelPackage;

/// One track segment: stations `first_station .. first_station + count` at
/// `s_start + i × spacing`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackSegment {
    /// s of the first station \[m\].
    pub s_start: f64,
    /// Station spacing \[m\].
    pub spacing: f64,
    /// Global index of the first station.
    pub first_station: usize,
    /// Number of stations (≥ 2).
    pub count: usize,
}

impl TrackSegment {
    /// s of the last station \[m\].
    pub fn s_end(&self) -> f64 {
        self.s_start + self.spacing * (self.count as f64 - 1.0)
    }
}

/// A mode's shape at one track position: value, first and second derivative
/// with respect to s of the lateral (rail head), vertical (track centre) and
/// roll components.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShapeAt {
    /// φ_y, φ_y', φ_y'' \[m, m/m, m/m²\] per unit modal coordinate.
    pub y: [f64; 3],
    /// φ_z, φ_z', φ_z''.
    pub z: [f64; 3],
    /// φ_θ, φ_θ', φ_θ'' \[rad, rad/m, rad/m²\].
    pub theta: [f64; 3],
}

/// Cubic Hermite value and slope, plus linear second derivative, on one
/// interval of length `h` at fraction `t`, from `a` = (v, v', v'') at the left
/// station and `b` at the right.
fn hermite(a: [f64; 3], b: [f64; 3], h: f64, t: f64) -> [f64; 3] {
    let t2 = t * t;
    let t3 = t2 * t;
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + t;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    let d00 = 6.0 * t2 - 6.0 * t;
    let d10 = 3.0 * t2 - 4.0 * t + 1.0;
    let d11 = 3.0 * t2 - 2.0 * t;
    [
        h00 * a[0] + h10 * h * a[1] + h01 * b[0] + h11 * h * b[1],
        d00 * (a[0] - b[0]) / h + d10 * a[1] + d11 * b[1],
        (1.0 - t) * a[2] + t * b[2],
    ]
}

impl ModelPackage<'_> {
    /// The segment holding `s` and the station interval in it: (global index of
    /// the left station, spacing, fraction t in \[0, 1\]). At a joint the later
    /// segment wins. `None` off the bridge.
    pub fn locate(&self, s: f64) -> Option<(usize, f64, f64)> {
        self.locate_in_segment(s).map(|(_, k, h, t)| (k, h, t))
    }

    /// [`Self::locate`] with the index of the segment first.
    pub fn locate_in_segment(&self, s: f64) -> Option<(usize, usize, f64, f64)> {
        if s.is_nan() || s < 0.0 || s > self.track_length() {
            return None;
        }
        // Binary search for the last segment starting at or before s.
        let (mut lo, mut hi) = (0usize, self.segment_count());
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.segment(mid)?.s_start <= s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let seg = self.segment(lo)?;
        if s > seg.s_end() {
            return None;
        }
        let x = (s - seg.s_start) / seg.spacing;
        let last_interval = seg.count - 2;
        let k = (x as usize).min(last_interval);
        let t = (x - k as f64).clamp(0.0, 1.0);
        Some((lo, seg.first_station + k, seg.spacing, t))
    }

    /// Mode `mode`'s shape at track position `s`; `None` off the bridge or for
    /// an unknown mode.
    pub fn shape_at(&self, s: f64, mode: usize) -> Option<ShapeAt> {
        let (k, h, t) = self.locate(s)?;
        let a = self.shape_values(k, mode)?;
        let b = self.shape_values(k + 1, mode)?;
        let [ay, ay1, ay2, az, az1, az2, at, at1, at2] = a;
        let [by, by1, by2, bz, bz1, bz2, bt, bt1, bt2] = b;
        Some(ShapeAt {
            y: hermite([ay, ay1, ay2], [by, by1, by2], h, t),
            z: hermite([az, az1, az2], [bz, bz1, bz2], h, t),
            theta: hermite([at, at1, at2], [bt, bt1, bt2], h, t),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::hermite;

    /// A cubic is reproduced exactly by the Hermite step, with its slope; the
    /// second derivative, being linear, by the linear part.
    #[test]
    fn hermite_reproduces_a_cubic() {
        let p = |x: f64| 0.3 - 1.2 * x + 0.7 * x * x - 0.25 * x * x * x;
        let dp = |x: f64| -1.2 + 1.4 * x - 0.75 * x * x;
        let ddp = |x: f64| 1.4 - 1.5 * x;
        let (x0, h) = (0.8, 0.5);
        let a = [p(x0), dp(x0), ddp(x0)];
        let b = [p(x0 + h), dp(x0 + h), ddp(x0 + h)];
        for i in 0..=10 {
            let t = f64::from(i) / 10.0;
            let x = x0 + t * h;
            let v = hermite(a, b, h, t);
            assert!((v[0] - p(x)).abs() < 1e-14);
            assert!((v[1] - dp(x)).abs() < 1e-13);
            assert!((v[2] - ddp(x)).abs() < 1e-13);
        }
    }
}

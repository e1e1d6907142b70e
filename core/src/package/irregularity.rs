//! Track input from the optional irregularity section (docs/engine.md): the
//! vertical profile z, alignment y and cross level c sampled along the track
//! (bridge and approaches), and wheel hunting y_h = A_h sin(2πs/L_h + α),
//! θ_h = λ y_h / b. At a wheelset the rail-level input is
//! (y + y_h, z, c/(2b) + θ_h), with first and second derivatives along s.
//! Between samples the profile is the Catmull–Rom cubic (the Hermite cubic
//! with slopes from central differences), which is C¹ and reproduces a
//! sampled sine of wavelength λ to about (2πh/λ)⁴/24.

use super::bytes::f64_at;
use super::format::{IRREGULARITY_HEADER_LEN, IRREGULARITY_RECORD_LEN};
use super::ModelPackage;

/// The track's motion at a wheelset: value, d/ds and d²/ds² of the lateral
/// (m), vertical (m) and roll (rad) input at rail level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackInput {
    /// Lateral: alignment plus hunting.
    pub y: [f64; 3],
    /// Vertical profile.
    pub z: [f64; 3],
    /// Roll: cross level / 2b plus hunting roll.
    pub theta: [f64; 3],
}

impl ModelPackage<'_> {
    fn irregularity_header(&self, i: usize) -> f64 {
        self.irregularity.map_or(0.0, |r| {
            f64_at(self.bytes, r.start + 8 + 8 * i).unwrap_or(0.0)
        })
    }

    fn irregularity_sample(&self, i: usize) -> [f64; 3] {
        let Some(r) = self.irregularity else {
            return [0.0; 3];
        };
        let at = r.start + IRREGULARITY_HEADER_LEN + IRREGULARITY_RECORD_LEN * i;
        core::array::from_fn(|c| f64_at(self.bytes, at + 8 * c).unwrap_or(0.0))
    }

    /// Whether the package carries irregularities or hunting.
    pub fn has_track_input(&self) -> bool {
        self.n_irregularity > 0
    }

    /// The hunting amplitude A_h \[m\] (0: no hunting).
    pub fn hunting_amplitude(&self) -> f64 {
        if self.has_track_input() {
            self.irregularity_header(2)
        } else {
            0.0
        }
    }

    /// The track input at s for contact half-spacing b (zero where the
    /// section does not reach, or without the section).
    pub fn track_input(&self, s: f64, b: f64) -> TrackInput {
        let n = self.n_irregularity;
        if n < 4 || s.is_nan() || b <= 0.0 {
            return TrackInput::default();
        }
        let (s0, h) = (self.irregularity_header(0), self.irregularity_header(1));
        let x = (s - s0) / h;
        let mut out = TrackInput::default();
        if x >= 0.0 && x <= (n - 1) as f64 {
            let i = (x as usize).min(n - 2);
            let t = x - i as f64;
            let p = |k: isize| self.irregularity_sample(k.clamp(0, n as isize - 1) as usize);
            let ii = i as isize;
            let (pm, p0, p1, p2) = (p(ii - 1), p(ii), p(ii + 1), p(ii + 2));
            let (t2, t3) = (t * t, t * t * t);
            let points = pm.into_iter().zip(p0).zip(p1.into_iter().zip(p2));
            for (c, ((qm, a), (bb, q2))) in points.enumerate() {
                let (ma, mb) = ((bb - qm) / 2.0, (q2 - a) / 2.0);
                let v = (2.0 * t3 - 3.0 * t2 + 1.0) * a
                    + (t3 - 2.0 * t2 + t) * ma
                    + (-2.0 * t3 + 3.0 * t2) * bb
                    + (t3 - t2) * mb;
                let d1 = ((6.0 * t2 - 6.0 * t) * a
                    + (3.0 * t2 - 4.0 * t + 1.0) * ma
                    + (6.0 * t - 6.0 * t2) * bb
                    + (3.0 * t2 - 2.0 * t) * mb)
                    / h;
                let d2 = ((12.0 * t - 6.0) * a
                    + (6.0 * t - 4.0) * ma
                    + (6.0 - 12.0 * t) * bb
                    + (6.0 * t - 2.0) * mb)
                    / (h * h);
                let slot = match c {
                    0 => &mut out.z,
                    1 => &mut out.y,
                    _ => &mut out.theta,
                };
                *slot = [v, d1, d2];
            }
            out.theta = out.theta.map(|v| v / (2.0 * b));
        }
        let (amp, wavelength, phase, conicity) = (
            self.irregularity_header(2),
            self.irregularity_header(3),
            self.irregularity_header(4),
            self.irregularity_header(5),
        );
        if amp > 0.0 {
            let k = 2.0 * core::f64::consts::PI / wavelength;
            let (sn, cs) = hunting_phase(k * s + phase);
            let yh = [amp * sn, amp * k * cs, -amp * k * k * sn];
            for (o, v) in out.y.iter_mut().zip(yh) {
                *o += v;
            }
            for (o, v) in out.theta.iter_mut().zip(yh) {
                *o += conicity * v / b;
            }
        }
        out
    }
}

/// sin and cos of the hunting phase φ = 2πs/L_h + α, by micromath in f32:
/// its documented maximum error is 0.002 (absolute, on sin and cos), plus
/// the f32 rounding of φ (below 1e-4 rad for |φ| < 2000 rad, i.e. 6 km of a
/// 20 m wavelength), so y_h is off by at most ~0.002 A_h — micrometres for a
/// hunting amplitude of millimetres, far below the rail's own irregularity.
fn hunting_phase(phi: f64) -> (f64, f64) {
    // Called through the trait: with std, f32's inherent sin_cos would win.
    let (sn, cs) = micromath::F32Ext::sin_cos(phi as f32);
    (f64::from(sn), f64::from(cs))
}

#[cfg(test)]
mod tests {
    use super::hunting_phase;

    /// The f32 phase against libm's f64 sin and cos over ±2000 rad: within
    /// micromath's documented 0.002 plus the phase's f32 rounding (half an
    /// ulp of 2000 in f32, 6.1e-5 rad).
    #[test]
    fn the_hunting_phase_is_within_its_documented_error() {
        let mut worst: f64 = 0.0;
        for i in -20_000..=20_000 {
            let phi = f64::from(i) * 0.1 + 0.013;
            let (sn, cs) = hunting_phase(phi);
            worst = worst
                .max((sn - libm::sin(phi)).abs())
                .max((cs - libm::cos(phi)).abs());
        }
        assert!(worst < 0.002 + 6.2e-5, "worst error {worst}");
    }
}

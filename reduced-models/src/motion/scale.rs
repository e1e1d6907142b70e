//! Scaling and rotation. Both are linear: a response spectrum scales with
//! the record, and a rotation keeps the horizontal vector's length.

use super::spectrum::ordinate;
use railquake_core::rotation::TrackRotation;

use super::{Accelerogram, MotionError};

/// The factor that brings the peak |a| of `a` to `target` \[m/s²\].
pub fn factor_to_pga(a: &Accelerogram, target: f64) -> Result<f64, MotionError> {
    let peak = a.values().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    factor(peak, target)
}

/// The factor that brings PSA(T, ζ) of `a` to `target` \[m/s²\].
pub fn factor_to_psa(
    a: &Accelerogram,
    period: f64,
    damping: f64,
    target: f64,
) -> Result<f64, MotionError> {
    factor(ordinate(a, period, damping)?.psa_mps2, target)
}

fn factor(now: f64, target: f64) -> Result<f64, MotionError> {
    if !(target.is_finite() && target > 0.0) {
        return Err(MotionError::BadParameter(format!(
            "a scaling target must be positive (got {target})"
        )));
    }
    if now <= 0.0 {
        return Err(MotionError::BadParameter(
            "the record has no motion to scale".into(),
        ));
    }
    Ok(target / now)
}

/// `a` multiplied by `k`.
pub fn scaled(a: &Accelerogram, k: f64) -> Accelerogram {
    Accelerogram {
        dt: a.dt(),
        values: a.values().iter().map(|v| k * v).collect(),
    }
}

/// Two orthogonal horizontal components, of azimuths `azimuths_deg`
/// (clockwise from north, as recorded: 0 and 90 for N and E), resolved on a
/// track whose +x points to azimuth `track_deg`: x along the track, y to its
/// left (track axes, z up), i.e. towards azimuth track − 90°, sample by
/// sample by the core's [`TrackRotation`] (its docs give the projection).
/// Non-orthogonal pairs are refused.
pub fn rotate_to_track(
    h: [&[f64]; 2],
    azimuths_deg: [f64; 2],
    track_deg: f64,
) -> Result<(Vec<f64>, Vec<f64>), MotionError> {
    let rotation = TrackRotation::new(azimuths_deg, track_deg)
        .map_err(|e| MotionError::BadParameter(e.to_string()))?;
    if h[0].len() != h[1].len() {
        return Err(MotionError::BadParameter(format!(
            "the two horizontal components differ in length ({} and {} samples)",
            h[0].len(),
            h[1].len()
        )));
    }
    Ok(h[0]
        .iter()
        .zip(h[1])
        .map(|(a, b)| {
            let [x, y] = rotation.apply([*a, *b]);
            (x, y)
        })
        .unzip())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rotation keeps the horizontal vector's length at every sample and
    /// maps N/E to a northbound track as x = N, y = −E (left of north is
    /// west).
    #[test]
    fn rotation_keeps_the_vector_and_its_sense() {
        let n = [0.3, -0.1, 0.7];
        let e = [0.2, 0.5, -0.4];
        let (x, y) = rotate_to_track([&n, &e], [0.0, 90.0], 0.0).unwrap();
        for i in 0..3 {
            assert!((x[i] - n[i]).abs() < 1e-15);
            assert!((y[i] + e[i]).abs() < 1e-15);
        }
        let (x, y) = rotate_to_track([&n, &e], [0.0, 90.0], 37.0).unwrap();
        for i in 0..3 {
            let before = n[i] * n[i] + e[i] * e[i];
            assert!((x[i] * x[i] + y[i] * y[i] - before).abs() < 1e-15);
        }
        assert!(rotate_to_track([&n, &e], [0.0, 80.0], 0.0).is_err());
    }

    /// Scaling to a spectral ordinate hits it exactly (the SDOF is linear).
    #[test]
    fn scaling_to_psa_hits_the_target() {
        let dt = 0.01;
        let a = Accelerogram::new(
            dt,
            (0..2000)
                .map(|i| (0.9 * i as f64 * dt).sin() * (-(i as f64) * dt / 8.0).exp())
                .collect(),
        )
        .unwrap();
        let k = factor_to_psa(&a, 1.0, 0.05, 3.0).unwrap();
        let psa = ordinate(&scaled(&a, k), 1.0, 0.05).unwrap().psa_mps2;
        assert!((psa - 3.0).abs() < 1e-12 * 3.0);
    }
}

//! Two horizontal sensor components resolved on track axes, one sample at a
//! time (the stream's and the file's rotation are this one).
//!
//! A component of azimuth α (clockwise from north, degrees) is the ground
//! vector's projection on the unit vector (sin α, cos α) in (east, north).
//! For an orthogonal pair the vector is h₁ e₁ + h₂ e₂, so its projection on
//! azimuth γ is h₁ cos(γ − α₁) + h₂ cos(γ − α₂). Track axes: +x along the
//! track, towards azimuth `track`; +y to its left, towards track − 90°;
//! z up, unchanged.

/// Why a rotation was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RotationError {
    /// An azimuth that is not finite.
    NotFinite,
    /// The two horizontals are not orthogonal (their azimuths, degrees).
    NotOrthogonal(f64, f64),
}

impl core::fmt::Display for RotationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotFinite => write!(f, "an azimuth is not a finite number"),
            Self::NotOrthogonal(a, b) => write!(
                f,
                "the two horizontal components must be orthogonal (azimuths {a}° and {b}°)"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for RotationError {}

/// The projection coefficients of (h₁, h₂) on the track's x and y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackRotation {
    x: [f64; 2],
    y: [f64; 2],
}

impl TrackRotation {
    /// Components of azimuths `azimuths_deg` on a track towards `track_deg`
    /// (degrees clockwise from north). Pairs more than ~1e-7° from
    /// orthogonal are refused: the projection formula holds only for them.
    pub fn new(azimuths_deg: [f64; 2], track_deg: f64) -> Result<Self, RotationError> {
        if !(azimuths_deg.iter().all(|a| a.is_finite()) && track_deg.is_finite()) {
            return Err(RotationError::NotFinite);
        }
        let [a1, a2] = azimuths_deg.map(f64::to_radians);
        if libm::cos(a1 - a2).abs() > 1e-9 {
            return Err(RotationError::NotOrthogonal(
                azimuths_deg[0],
                azimuths_deg[1],
            ));
        }
        let gx = track_deg.to_radians();
        let gy = gx - core::f64::consts::FRAC_PI_2;
        let on = |g: f64| [libm::cos(g - a1), libm::cos(g - a2)];
        Ok(Self {
            x: on(gx),
            y: on(gy),
        })
    }

    /// (a_x, a_y) on the track of one sample's horizontals (h₁, h₂).
    pub fn apply(&self, h: [f64; 2]) -> [f64; 2] {
        [
            self.x[0] * h[0] + self.x[1] * h[1],
            self.y[0] * h[0] + self.y[1] * h[1],
        ]
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// By hand: N/E on a track heading 30° east of north. x = N cos 30° +
    /// E cos(30° − 90°) = N √3/2 + E/2; y (towards −60°) = N cos(−60°) +
    /// E cos(−150°) = N/2 − E √3/2.
    #[test]
    fn north_east_on_a_track_heading_30_degrees() {
        let r = TrackRotation::new([0.0, 90.0], 30.0).unwrap();
        let [x, y] = r.apply([1.0, 2.0]);
        let s3 = 3.0_f64.sqrt();
        assert!((x - (s3 / 2.0 + 1.0)).abs() < 1e-15, "{x}");
        assert!((y - (0.5 - s3)).abs() < 1e-15, "{y}");
    }

    /// The rotation keeps the horizontal vector's length (orthogonal pair).
    #[test]
    fn the_vector_keeps_its_length() {
        let r = TrackRotation::new([200.0, 290.0], 117.0).unwrap();
        let [x, y] = r.apply([0.3, -0.7]);
        assert!((x * x + y * y - (0.09 + 0.49)).abs() < 1e-15);
    }

    #[test]
    fn a_skewed_pair_or_a_nan_is_refused() {
        assert_eq!(
            TrackRotation::new([0.0, 80.0], 0.0),
            Err(RotationError::NotOrthogonal(0.0, 80.0))
        );
        assert_eq!(
            TrackRotation::new([0.0, f64::NAN], 0.0),
            Err(RotationError::NotFinite)
        );
    }
}

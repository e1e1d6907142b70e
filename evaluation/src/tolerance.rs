//! The tolerances the reduced model is verified against the full model with
//! (docs/verification.md), and the relative difference both verifications
//! report.

/// Relative tolerance on an indicator's peak (at or above
/// [`INDICATOR_ABS_BELOW`]).
pub const INDICATOR_REL: f64 = 0.05;
/// Absolute tolerance on an indicator's peak below [`INDICATOR_ABS_BELOW`],
/// where a relative one would pass nothing or anything.
pub const INDICATOR_ABS: f64 = 0.02;
/// Below this full-model peak the tolerance is absolute.
pub const INDICATOR_ABS_BELOW: f64 = 0.4;
/// Relative tolerance on the deck's responses.
pub const DECK_REL: f64 = 0.02;

/// Whether a reduced peak `r` agrees with the full model's `f` within the
/// stated tolerances, and the error over its tolerance.
pub fn indicator_agrees(r: f64, f: f64) -> (bool, f64) {
    let abs = (r - f).abs();
    if f < INDICATOR_ABS_BELOW {
        (abs <= INDICATOR_ABS, abs / INDICATOR_ABS)
    } else {
        let rel = abs / f;
        (rel <= INDICATOR_REL, rel / INDICATOR_REL)
    }
}

/// (r − f)/f, 0 when both are 0, ∞ when only f is.
pub fn relative(r: f64, f: f64) -> f64 {
    if f == 0.0 {
        if r == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        (r - f) / f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each side of the switch from the absolute to the relative band, and
    /// the relative difference's edge cases.
    #[test]
    fn the_bands_switch_at_their_stated_peak() {
        let (ok, over) = indicator_agrees(0.119, 0.1);
        assert!(ok && (over - 0.95).abs() < 1e-12, "{over}");
        assert!(!indicator_agrees(0.121, 0.1).0);
        assert!(indicator_agrees(1.049, 1.0).0);
        assert!(!indicator_agrees(1.051, 1.0).0);
        assert_eq!(relative(0.0, 0.0), 0.0);
        assert_eq!(relative(1.0, 0.0), f64::INFINITY);
        assert_eq!(relative(1.5, 1.0), 0.5);
    }
}

//! Ground-motion tools (docs/ground-motions.md): one uniformly sampled component of
//! an accelerogram and what is done to it offline.
//! - [`baseline`]: polynomial detrend and the zero-phase Butterworth
//!   high-pass filter, before integrating;
//! - [`integrate`]: velocity and displacement, exact for the piecewise-linear
//!   acceleration the samples define;
//! - [`spectrum`]: exact elastic response spectra (Nigam–Jennings) and the
//!   Fourier amplitude spectrum;
//! - [`intensity`]: PGA, PGV, PGD, Arias intensity, D5–95, Housner's spectrum
//!   intensity and the railway SI;
//! - [`scale`]: scaling to a PGA or a spectral ordinate, rotation of two
//!   horizontals to track axes;
//! - [`stochastic`]: Kanai–Tajimi / Clough–Penzien filtered white noise in a
//!   time envelope.
//!
//! Units: s, m/s², m/s, m.

pub mod baseline;
pub mod integrate;
pub mod intensity;
pub mod scale;
pub mod spectrum;
pub mod stochastic;

/// What is wrong with an accelerogram.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// Fewer than two samples.
    #[error("an accelerogram needs at least two samples")]
    TooShort,
    /// The time step is not positive and finite.
    #[error("the time step must be positive and finite (got {0})")]
    BadStep(f64),
    /// Samples are not uniformly spaced.
    #[error("samples are not uniformly spaced (step {step} s, then {found} s at sample {index})")]
    NotUniform {
        /// The first step.
        step: f64,
        /// The differing step.
        found: f64,
        /// Index of the sample ending it.
        index: usize,
    },
    /// A value is not finite.
    #[error("sample {0} is not finite")]
    NonFinite(usize),
    /// A parameter is out of range (the message names it and its value).
    #[error("{0}")]
    BadParameter(String),
}

/// One component of an accelerogram, uniformly sampled from t = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Accelerogram {
    dt: f64,
    values: Vec<f64>,
}

impl Accelerogram {
    /// Samples `values` \[m/s²\] every `dt` \[s\]; checked for length, step and
    /// finiteness.
    pub fn new(dt: f64, values: Vec<f64>) -> Result<Self, MotionError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MotionError::BadStep(dt));
        }
        if values.len() < 2 {
            return Err(MotionError::TooShort);
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(MotionError::NonFinite(i));
        }
        Ok(Self { dt, values })
    }

    /// From sample times and values: the times must be uniform to 1e-6 of
    /// the step (records store rounded times).
    pub fn from_times(t: &[f64], values: Vec<f64>) -> Result<Self, MotionError> {
        let (Some(&t0), Some(&t1)) = (t.first(), t.get(1)) else {
            return Err(MotionError::TooShort);
        };
        let step = t1 - t0;
        if let Some(index) = t
            .windows(2)
            .position(|w| ((w[1] - w[0]) - step).abs() > 1e-6 * step.abs() + 1e-9)
        {
            return Err(MotionError::NotUniform {
                step,
                found: t[index + 1] - t[index],
                index: index + 1,
            });
        }
        // The mean step, so that rounded times do not bias the duration.
        let dt = (t[t.len() - 1] - t0) / (t.len() - 1) as f64;
        Self::new(dt, values)
    }

    /// Time step \[s\].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The samples \[m/s²\].
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Duration from the first to the last sample \[s\].
    pub fn duration(&self) -> f64 {
        (self.values.len() - 1) as f64 * self.dt
    }

    /// The same step with new values (of any length ≥ 2).
    pub fn with_values(&self, values: Vec<f64>) -> Result<Self, MotionError> {
        Self::new(self.dt, values)
    }
}

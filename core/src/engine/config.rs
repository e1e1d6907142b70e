//! Engine configuration, validated once before the hot path, and the errors
//! of construction and of input.

use crate::advisory::AdvisoryConfig;
use crate::package::{Limits, PackageError};

/// How the engine is run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineConfig {
    /// Integration step \[s\] (Newmark, average acceleration).
    pub dt: f64,
    /// Safety limits (usually the package's defaults).
    pub limits: Limits,
    /// Advisory thresholds and hold time.
    pub advisory: AdvisoryConfig,
    /// Legacy PGA trigger \[m/s²\] (40 gal).
    pub pga_trigger: f64,
    /// Legacy SI trigger \[cm/s\].
    pub si_trigger: f64,
    /// A gap between samples longer than this is a time jump \[s\].
    pub max_sample_gap: f64,
    /// How long an input fault keeps the advisory degraded \[s\].
    pub fault_hold: f64,
    /// Relative tolerance of the coupled bridge–vehicle iteration.
    pub coupling_tolerance: f64,
    /// Iteration limit of the coupled solve.
    pub max_coupling_iterations: u32,
}

impl EngineConfig {
    /// Defaults (README, "The core engine") with the package's limits: dt = 1 ms, 40 gal,
    /// 18 cm/s, gaps over 0.5 s are time jumps, faults hold 2 s, coupling
    /// tolerance 1e-10 in at most 50 iterations.
    pub fn with_limits(limits: Limits) -> Self {
        Self {
            dt: 1e-3,
            limits,
            advisory: AdvisoryConfig::default(),
            pga_trigger: 0.4,
            si_trigger: 18.0,
            max_sample_gap: 0.5,
            fault_hold: 2.0,
            coupling_tolerance: 1e-8,
            max_coupling_iterations: 50,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), EngineError> {
        let others = [
            self.dt,
            self.pga_trigger,
            self.si_trigger,
            self.max_sample_gap,
            self.coupling_tolerance,
        ];
        if self
            .limits
            .values()
            .iter()
            .chain(&others)
            .any(|v| v.is_nan() || *v <= 0.0 || v.is_infinite())
            || self.dt > 0.05
            || self.fault_hold.is_nan()
            || self.fault_hold < 0.0
            || self.max_coupling_iterations == 0
        {
            return Err(EngineError::BadConfig);
        }
        if !self.advisory.is_valid() {
            return Err(EngineError::BadConfig);
        }
        Ok(())
    }
}

/// Why an engine could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineError {
    /// The package was rejected.
    Package(PackageError),
    /// A configuration value is out of range (dt ≤ 0 or > 50 ms, a limit ≤ 0,
    /// thresholds out of order, …).
    BadConfig,
    /// A car names a vehicle type the package does not hold.
    UnknownVehicle {
        /// Index of the car in the consist.
        car: usize,
    },
    /// More cars or distinct types than the engine holds.
    ConsistTooLarge,
    /// A consist without cars.
    EmptyConsist,
    /// A vehicle's effective Newmark matrix is not positive definite.
    VehicleMatrix {
        /// Index of the car.
        car: usize,
    },
    /// The package's local basis carries its Newmark matrix factored for
    /// another time step.
    TimeStepMismatch {
        /// dt of the package's factor \[ns\].
        package_ns: u64,
        /// dt asked for \[ns\].
        requested_ns: u64,
    },
}

impl core::fmt::Display for EngineError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Package(e) => write!(f, "model package: {e}"),
            Self::BadConfig => write!(f, "engine configuration out of range"),
            Self::UnknownVehicle { car } => {
                write!(f, "car {car}: vehicle type not in the model package (package does not match the consist)")
            }
            Self::ConsistTooLarge => write!(
                f,
                "consist has more cars or vehicle types than the engine holds"
            ),
            Self::EmptyConsist => write!(f, "consist has no cars"),
            Self::VehicleMatrix { car } => write!(
                f,
                "car {car}: effective vehicle matrix not positive definite"
            ),
            Self::TimeStepMismatch {
                package_ns,
                requested_ns,
            } => write!(
                f,
                "dt {} s asked for, but the package's local basis is factored for dt {} s: run with that dt or rebuild the package with --dt",
                *requested_ns as f64 * 1e-9,
                *package_ns as f64 * 1e-9
            ),
        }
    }
}

/// A ground sample or train state the engine refused; the state is unchanged
/// except for the fault it records (the advisory degrades).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputError {
    /// A NaN or infinite value.
    NonFinite,
    /// Time not after the previous sample's.
    OutOfOrder,
    /// Same time as the previous sample.
    Duplicate,
    /// A gap longer than the configured maximum: the state is held over the
    /// gap (its ground motion is unknown), the clock resumes at the new
    /// sample, and the advisory degrades.
    TimeJump,
    /// A train state with negative speed.
    BadTrainState,
}

impl core::fmt::Display for InputError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            Self::NonFinite => "sample not finite",
            Self::OutOfOrder => "sample out of order",
            Self::Duplicate => "duplicate sample",
            Self::TimeJump => "time jump in the input",
            Self::BadTrainState => "train state not valid",
        };
        f.write_str(s)
    }
}

#[cfg(feature = "std")]
impl std::error::Error for EngineError {}
#[cfg(feature = "std")]
impl std::error::Error for InputError {}

//! Engine configuration, validated once before the hot path, and the errors
//! of construction and of input.

use crate::advisory::AdvisoryConfig;
use crate::package::{Limits, ModelPackage, PackageError};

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
    /// Largest plausible ground acceleration component \[m/s²\] (the
    /// sensor's full scale): a sample beyond it is refused as implausible.
    pub max_ground_acceleration: f64,
    /// The wheel–rail contact the wheelsets run on.
    pub wheel_rail: WheelRail,
    /// On nonlinear contact, the fraction of the flange height at which a
    /// wheel's lift or a loaded flange's climb is a derailment in progress
    /// (`EmergencyBrake`); the derailment itself is at 1.
    pub contact_alarm: f64,
}

/// Which wheel–rail contact an engine runs its wheelsets on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WheelRail {
    /// Nonlinear contact where the package carries its contact section,
    /// linked wheelsets otherwise.
    #[default]
    Package,
    /// Linked wheelsets whatever the package carries (where the model's
    /// linearity is the point: ensembles, superposition).
    Linked,
}

use crate::G;

/// The longest engine step \[s\]: 1/(4 · 20 Hz).
pub const MAX_DT: f64 = 0.25 / crate::standards::lowpass::EN14363_CUTOFF_HZ;

impl EngineConfig {
    /// Defaults (docs/engine.md) with the package's limits: dt = 1 ms, 40 gal,
    /// 18 cm/s, gaps over 0.5 s are time jumps, faults hold 2 s, coupling
    /// tolerance 1e-8 in at most 50 iterations, samples beyond 4 g (a
    /// strong-motion sensor's common full scale) implausible; nonlinear
    /// contact where the package carries it, a derailment in progress at a
    /// quarter of the flange height.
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
            max_ground_acceleration: 4.0 * G,
            wheel_rail: WheelRail::Package,
            contact_alarm: 0.25,
        }
    }

    /// The defaults of [`Self::with_limits`] for `pkg`: its limits, at the
    /// step it was built for (a span-local package's Newmark factor holds
    /// only there; a global one's shapes were checked there).
    pub fn for_package(pkg: &ModelPackage<'_>) -> Self {
        Self {
            dt: pkg.provenance().dt,
            ..Self::with_limits(pkg.limits())
        }
    }

    /// What its samples are checked against.
    pub fn sample_bounds(&self) -> crate::input::SampleBounds {
        crate::input::SampleBounds {
            max_ground_acceleration: self.max_ground_acceleration,
            max_sample_gap: self.max_sample_gap,
        }
    }

    /// Checks every field; the first out of range is named with its value
    /// and the range allowed.
    pub fn validate(&self) -> Result<(), EngineError> {
        let out = |field: &'static str, value: f64, allowed: &'static str| {
            Err(EngineError::Config {
                field,
                value,
                allowed,
            })
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        // EN 14363's 20 Hz low-pass needs four steps per period of its
        // cut-off (docs/indicators.md); the JNR rule's 50 ms are then at
        // least four steps too.
        if !(positive(self.dt) && self.dt <= MAX_DT) {
            return out(
                "dt",
                self.dt,
                "0 < dt <= 0.0125 s (four steps per period of EN 14363's 20 Hz filter)",
            );
        }
        if !(positive(self.contact_alarm) && self.contact_alarm <= 1.0) {
            return out(
                "contact_alarm",
                self.contact_alarm,
                "a fraction of the flange height in (0, 1]",
            );
        }
        let l = &self.limits;
        for (field, v) in [
            ("limits.derailment_factor", l.derailment_factor),
            ("limits.offload_factor", l.offload_factor),
            ("limits.unloading_rate", l.unloading_rate),
            (
                "limits.lateral_axle_force_ratio",
                l.lateral_axle_force_ratio,
            ),
            ("limits.carbody_acc_z", l.carbody_acc_z),
            ("limits.carbody_acc_y", l.carbody_acc_y),
            ("limits.standard.derailment", l.standard.derailment),
            (
                "limits.standard.lateral_force_ratio",
                l.standard.lateral_force_ratio,
            ),
            ("limits.standard.jnr", l.standard.jnr),
            ("limits.standard.unloading", l.standard.unloading),
            ("limits.standard.offload", l.standard.offload),
            ("pga_trigger", self.pga_trigger),
            ("si_trigger", self.si_trigger),
            ("max_sample_gap", self.max_sample_gap),
            ("coupling_tolerance", self.coupling_tolerance),
            ("max_ground_acceleration", self.max_ground_acceleration),
        ] {
            if !positive(v) {
                return out(field, v, "a positive finite number");
            }
        }
        if !(self.fault_hold.is_finite() && self.fault_hold >= 0.0) {
            return out("fault_hold", self.fault_hold, "a finite number >= 0 s");
        }
        if self.max_coupling_iterations == 0 {
            return out("max_coupling_iterations", 0.0, "at least 1");
        }
        if !self.advisory.is_valid() {
            return out(
                "advisory",
                self.advisory.caution,
                "0 < caution <= service <= emergency, hold_s >= 0",
            );
        }
        Ok(())
    }
}

/// Why an engine could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EngineError {
    /// The package was rejected.
    Package(PackageError),
    /// A configuration or initial-state value is out of range.
    Config {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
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
    /// A car cannot run on the package's nonlinear contact.
    ContactVehicle {
        /// Index of the car.
        car: usize,
        /// Why.
        reason: super::contact::ContactTypeError,
    },
    /// Nonlinear contact is built for the global modal basis only.
    ContactNeedsGlobalBasis,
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
            Self::Config {
                field,
                value,
                allowed,
            } => write!(f, "engine configuration: {field} = {value} is out of range ({allowed})"),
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
            Self::ContactVehicle { car, reason } => write!(
                f,
                "car {car} cannot run on the package's nonlinear contact: its vehicle type {}",
                reason.describe()
            ),
            Self::ContactNeedsGlobalBasis => write!(
                f,
                "nonlinear contact runs on a global modal basis only (the span-local step on contact is not built): build the package with --modes, or run linked wheelsets"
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

#[cfg(feature = "std")]
impl std::error::Error for EngineError {}

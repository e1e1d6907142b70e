//! The part of an engine that steps: bridge coordinates, cars, wheelsets,
//! clock, faults, triggers, advisory and peaks. It is plain data of fixed
//! size (see `engine_state_fits_its_budget`): resetting it to rest is one
//! assignment, and a copy of it is a fork of the simulation.

use super::contact::ContactCar;
use super::peaks::{Peaks, StepIndicators, WheelsetMemory};
use super::vehicle::CarState;
use super::wheelset::{StepConstants, TablePosition};
use super::{EngineConfig, TrainMotion, TrainState, MAX_CARS, MAX_WHEELSETS};
use crate::advisory::AdvisoryMachine;
use crate::input::Intake;
use crate::package::format::capacity::{MAX_LOCAL_COORDINATES, MAX_MODES};

/// Bridge coordinates the state holds (the larger of the two bases).
pub(super) const MAX_COORDINATES: usize = MAX_LOCAL_COORDINATES;
/// One value per bridge coordinate.
pub(super) type Coordinates = [f64; MAX_COORDINATES];

/// The bridge's reduced coordinates and what the step carries between
/// steps (only the first `coordinates()` entries are used).
#[derive(Clone, Debug)]
pub(super) struct BridgeState {
    /// Displacement, velocity, acceleration at t_n (modal coordinates, or
    /// the local basis's modes then interface DOFs).
    pub(super) x: Coordinates,
    pub(super) xd: Coordinates,
    pub(super) xdd: Coordinates,
    /// Wheelset forces on the bridge Σ_w Φ_wᵀ R_w computed in the last step
    /// and in the step before (for the predictor 2F_n − F_n−1).
    pub(super) force: Coordinates,
    pub(super) force_prev: Coordinates,
    /// Local basis: the wheelset force the last step's bridge solve used
    /// (the state is in equilibrium with it), M̂ẋ and K̂x at t_n.
    pub(super) force_used: Coordinates,
    pub(super) momentum: Coordinates,
    pub(super) elastic: Coordinates,
    /// Ground acceleration of the last step \[m/s²\].
    pub(super) a_step: [f64; 3],
    /// Modal basis: (4/dt²) Σ_w φ_wᵀ M_w φ_w per mode, the linked wheelsets'
    /// inertia on the bridge diagonal (the coupled iteration's preconditioner).
    pub(super) coupling_diag: [f64; MAX_MODES],
    /// Wheelsets on the bridge when `coupling_diag` was computed.
    pub(super) linked_wheelsets: usize,
}

impl BridgeState {
    /// At rest in static equilibrium, ground still.
    pub(super) const REST: Self = Self {
        x: [0.0; MAX_COORDINATES],
        xd: [0.0; MAX_COORDINATES],
        xdd: [0.0; MAX_COORDINATES],
        force: [0.0; MAX_COORDINATES],
        force_prev: [0.0; MAX_COORDINATES],
        force_used: [0.0; MAX_COORDINATES],
        momentum: [0.0; MAX_COORDINATES],
        elastic: [0.0; MAX_COORDINATES],
        a_step: [0.0; 3],
        coupling_diag: [0.0; MAX_MODES],
        linked_wheelsets: 0,
    };
}

/// Per-step work space of the local basis's solve (its contents mean
/// nothing between steps; kept here so that a step zeroes nothing).
#[derive(Clone, Debug)]
pub(super) struct StepScratch {
    /// The displacement increment Δx.
    pub(super) dx: Coordinates,
    /// The right-hand side Δx solves.
    pub(super) rhs: Coordinates,
    /// A force correction, then K̂Δx.
    pub(super) corr: Coordinates,
}

/// A wheelset in one step: where it is, and its per-step constants
/// (computed in the step's first coupled pass).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct WheelsetStep {
    /// Track position \[m\].
    pub(super) s: f64,
    /// Its place in the shape tables; `None` off the bridge.
    pub(super) at: Option<TablePosition>,
    pub(super) constants: Option<StepConstants>,
}

/// Everything that changes as the engine steps.
#[derive(Clone, Debug)]
pub(super) struct EngineState {
    pub(super) bridge: BridgeState,
    pub(super) scratch: StepScratch,
    pub(super) cars: [CarState; MAX_CARS],
    /// Each car's free wheelsets on nonlinear contact (unused when linked).
    pub(super) contact: [ContactCar; MAX_CARS],
    pub(super) ws: [WheelsetStep; MAX_WHEELSETS],
    /// Each wheelset's contact state and standard forms, consist order.
    pub(super) memory: [WheelsetMemory; MAX_WHEELSETS],
    /// The train's head at the last step (the standard forms' windows run
    /// in distance) \[m\].
    pub(super) s_head_last: Option<f64>,
    pub(super) train: TrainMotion,
    /// Time of the state \[s\].
    pub(super) t: f64,
    /// Ground acceleration at t \[m/s²\].
    pub(super) a_now: [f64; 3],
    /// The last sample, the step clock, the triggers and the faults.
    pub(super) intake: Intake,
    pub(super) advisory: AdvisoryMachine,
    pub(super) peaks: Peaks,
    pub(super) step: StepIndicators,
}

impl EngineState {
    /// At rest at time `train.t`, no sample seen.
    pub(super) fn new(cfg: &EngineConfig, train: TrainState) -> Self {
        Self {
            bridge: BridgeState::REST,
            scratch: StepScratch {
                dx: [0.0; MAX_COORDINATES],
                rhs: [0.0; MAX_COORDINATES],
                corr: [0.0; MAX_COORDINATES],
            },
            cars: [CarState::REST; MAX_CARS],
            contact: [ContactCar::REST; MAX_CARS],
            ws: [WheelsetStep::default(); MAX_WHEELSETS],
            memory: [WheelsetMemory::default(); MAX_WHEELSETS],
            s_head_last: None,
            train: TrainMotion {
                state: train,
                brake: None,
            },
            t: train.t,
            a_now: [0.0; 3],
            intake: Intake::new(train.t),
            advisory: AdvisoryMachine::new(cfg.advisory),
            peaks: Peaks::default(),
            step: StepIndicators::default(),
        }
    }

    /// Fail-safe restart after a numerical divergence: the bridge and every
    /// car back at rest (wheelsets on contact put on their rails again);
    /// clock, faults, triggers, advisory and peaks kept.
    pub(super) fn reset_motion(&mut self) {
        self.bridge = BridgeState::REST;
        self.cars = [CarState::REST; MAX_CARS];
        self.contact = [ContactCar::REST; MAX_CARS];
    }
}

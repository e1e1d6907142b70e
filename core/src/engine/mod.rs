//! The reduced-order train–bridge engine (docs/engine.md).
//!
//! State: the bridge's reduced coordinates x (modal coordinates of a global
//! basis, or the span-local basis's component modes and interface DOFs;
//! displacements relative to the moving ground and to the bridge's
//! own-weight equilibrium) and, per car, its free DOFs relative to static
//! equilibrium on rigid track. Each ground sample advances the state to its
//! time in steps of dt, the excitation interpolated linearly between samples.
//!
//! Equations, with u_w = [Y, Z, Θ] of each wheelset linked to the deck and
//! ã = a_g + a_u ŷ (a_u = V²κ − g Δh/(2B₀), the unbalanced lateral
//! acceleration of the curve, on every vehicle body):
//!   vehicle:  M_v ẍ + C_vv ẋ + K_vv x + C_vw u̇ + K_vw u = −M_v r_v ã
//!   rail:     R_w = M_w(ü_w + r_w ã) + K_wv x + K_ww u_w + C_wv ẋ + C_ww u̇_w + W_w
//!   bridge:   M̂ẍ + Ĉẋ + K̂x = −Γ̂ a_g − Σ_w Φ_wᵀ R_w
//! integrated by Newmark's average acceleration ([`crate::newmark`]) with all
//! matrices at t_n+1.
//!
//! Where each job lives:
//! - `model.rs`: the validated, immutable model (`Engine::new`'s work);
//!   `state.rs`: what steps, resettable and copyable;
//! - `vehicle.rs`: a vehicle type condensed onto its wheelsets (constant
//!   matrices, factored once) and a car's per-step work;
//! - `placement.rs`: where the train is in a step;
//! - `coupling.rs` and `wheelset.rs`: the linked kinematics and the rail
//!   forces of a coupled pass;
//! - `modal.rs` / `local.rs`: the coupled solve and bridge commit of the
//!   global modal basis (diagonal, fixed-point iteration) and of the
//!   span-local basis (banded, factored Newmark matrix);
//! - `peaks.rs`: indicator peaks and the advisory's assessment;
//! - `contact/`: the cars on nonlinear wheel–rail contact, when the package
//!   carries it (free wheelsets in sub-steps, the deck on their mean load;
//!   docs/engine.md, "Nonlinear contact").

mod config;
mod contact;
mod coupling;
mod dense;
mod local;
mod modal;
mod model;
mod peaks;
mod placement;
mod state;
mod train;
mod vehicle;
pub mod wheelset;

pub use crate::input::InputError;
pub use config::{EngineConfig, EngineError, WheelRail};
pub use contact::{ContactTypeError, DerailmentMode};
pub use peaks::{
    assessment, indicator_of, ContactPeaks, Derailment, Gathered, Peak, Peaks, StandardPeaks,
    StepGather, StepIndicators, WheelEvent, WheelsetMemory, REASON_OF_INDICATOR, SATURATED,
};
pub use placement::unbalanced_acceleration;
pub use train::{BrakeCommand, Brakes, TrainAction, TrainMotion, TrainState};

use crate::advisory::{Advisory, Assessment, Reasons};
use crate::bounded::{head, nth};
use crate::indicators::WheelForces;
use crate::input;
use crate::package::format::capacity::MAX_TRACK_BODIES;
use crate::package::ModelPackage;
use crate::triggers::GroundTriggers;
use model::{BridgeBasis, EngineModel};
use state::EngineState;
use wheelset::TablePosition;

/// Free DOFs of one vehicle type the engine holds (the package allows more;
/// such a type is refused as too large).
pub const MAX_FREE_DOFS: usize = 24;
const MAX_POINTS: usize = crate::package::format::capacity::MAX_CARBODY_POINTS;

/// Cars an engine holds.
pub const MAX_CARS: usize = 16;
/// Distinct vehicle types in one consist.
pub const MAX_TYPES: usize = 3;
/// Wheelsets of one consist.
pub const MAX_WHEELSETS: usize = MAX_CARS * MAX_TRACK_BODIES;
const MAX_W: usize = 3 * MAX_TRACK_BODIES;

/// The bridge basis of an engine's package.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basis {
    /// The lowest modes of the whole bridge.
    Global,
    /// The span-local (component-mode) basis.
    Local,
}

/// What a basis's coupled step is given: the ground acceleration at t_n+1
/// \[m/s²\], the train's speed \[m/s\] and acceleration \[m/s²\], and how
/// many wheelsets are on the bridge.
#[derive(Clone, Copy, Debug)]
struct StepInput {
    a: [f64; 3],
    speed: f64,
    accel: f64,
    on_count: usize,
}

/// What a basis's coupled step reports.
#[derive(Clone, Copy, Debug)]
struct Outcome {
    iterations: u32,
    converged: bool,
    finite: bool,
}

/// The longest rest before the first sample \[s\]: ten seconds, four
/// decay times of a 2 %-damped 3 Hz bridge mode (1/(ζω) = 2.7 s), so that a
/// train already on the bridge when the stream begins has settled under
/// its weight.
pub const REST_BEFORE_FIRST_S: f64 = 10.0;

/// The engine: its validated model and its state. A clone is an
/// independent engine at the same state (what a look-ahead's workers run).
#[derive(Clone)]
pub struct Engine<'a> {
    model: EngineModel<'a>,
    state: EngineState,
}

/// A copy of an engine's state (bridge, cars, clock, faults, triggers,
/// advisory, peaks): restored into an engine of the same model, it resumes
/// the simulation exactly where the snapshot was taken. What a look-ahead
/// forks from.
#[derive(Clone, Debug)]
pub struct Snapshot(EngineState);

/// The engine on the shared sample intake (docs/engine.md): before its
/// first sample it rests (still ground) for at most
/// [`REST_BEFORE_FIRST_S`].
impl input::SampleModel for Engine<'_> {
    fn intake(&mut self) -> &mut input::Intake {
        &mut self.state.intake
    }

    fn step_and_bounds(&self) -> (f64, input::SampleBounds) {
        (self.model.cfg.dt, self.model.cfg.sample_bounds())
    }

    fn raise_fault(&mut self, fault: Reasons) {
        self.fault(fault);
    }

    fn first_sample(&mut self, t: f64, a: [f64; 3]) {
        self.state.a_now = a;
        // Rest until the first sample: the ground is still. A stream joined
        // late (a service started hours into it) rests only the last
        // REST_BEFORE_FIRST_S of that time: the train's position comes from
        // its state at any time, and the steps before would cost t/dt for
        // the same rest.
        let start = t - REST_BEFORE_FIRST_S;
        if start > self.state.t {
            self.state.intake.clock.resume_at(start, self.model.cfg.dt);
            self.state.t = start;
        }
    }

    fn step(&mut self, t1: f64, a: [f64; 3]) {
        self.substep(t1, a);
    }

    fn hold_at(&mut self, t: f64) {
        self.state.t = t;
        // Wheelsets on contact are put on their rails again rather than
        // swept across the rails' change over one step.
        for cc in self.state.contact.iter_mut() {
            cc.restart();
        }
    }

    fn assess_only(&mut self) {
        Engine::assess_only(self);
    }
}

impl<'a> Engine<'a> {
    /// Builds an engine on a validated package for a consist (vehicle type
    /// names from the front), with the train's head at `train.s_head` at
    /// `train.t`. The engine starts at rest at time `train.t`. A local
    /// basis's stored factor is checked here against its stored matrices.
    pub fn new(
        pkg: ModelPackage<'a>,
        consist: &[&str],
        cfg: EngineConfig,
        train: TrainState,
    ) -> Result<Self, EngineError> {
        let model = EngineModel::new(pkg, consist, cfg)?;
        for (field, value) in [
            ("train.t", train.t),
            ("train.s_head", train.s_head),
            ("train.acceleration", train.acceleration),
        ] {
            if !value.is_finite() {
                return Err(EngineError::Config {
                    field,
                    value,
                    allowed: "a finite number",
                });
            }
        }
        if !(train.speed.is_finite() && train.speed >= 0.0) {
            return Err(EngineError::Config {
                field: "train.speed",
                value: train.speed,
                allowed: "a finite speed >= 0 m/s",
            });
        }
        if let BridgeBasis::Local(lb) = &model.bridge {
            if !local::factor_solves_matrices(lb) {
                return Err(model::factor_mismatch());
            }
        }
        let state = EngineState::new(&model.cfg, train);
        Ok(Self { model, state })
    }

    /// The package the engine runs on.
    pub fn package(&self) -> &ModelPackage<'a> {
        &self.model.pkg
    }

    /// The last ground sample taken (t, a), if any.
    pub fn last_sample(&self) -> Option<(f64, [f64; 3])> {
        self.state.intake.last_sample
    }

    /// Time of the state \[s\].
    pub fn time(&self) -> f64 {
        self.state.t
    }

    /// The configuration.
    pub fn config(&self) -> &EngineConfig {
        &self.model.cfg
    }

    /// Bridge coordinates x, ẋ, ẍ: the modal coordinates of a global
    /// basis, or the local basis's modes then interface DOFs.
    pub fn modal_state(&self) -> (&[f64], &[f64], &[f64]) {
        let n = self.model.bridge.coordinates();
        let b = &self.state.bridge;
        (head(&b.x, n), head(&b.xd, n), head(&b.xdd, n))
    }

    /// Which basis the package carries.
    pub fn basis(&self) -> Basis {
        match self.model.bridge {
            BridgeBasis::Modal(_) => Basis::Global,
            BridgeBasis::Local(_) => Basis::Local,
        }
    }

    /// Free-DOF displacements, velocities, accelerations of car `i`.
    pub fn car_state(&self, i: usize) -> Option<(&[f64], &[f64], &[f64])> {
        let (_, ty) = self.model.car(i)?;
        let car = self.state.cars.get(i)?;
        let nf = ty.nf;
        Some((car.x.get(..nf)?, car.xd.get(..nf)?, car.xdd.get(..nf)?))
    }

    /// Rail reactions (H, N, M_θ per wheelset, static load included) of car
    /// `i` at the last step.
    pub fn car_rail_forces(&self, i: usize) -> Option<&[f64]> {
        let (_, ty) = self.model.car(i)?;
        self.state.cars.get(i)?.r.get(..3 * ty.nt)
    }

    /// Number of cars.
    pub fn car_count(&self) -> usize {
        self.model.n_cars()
    }

    /// Whether its wheelsets run free on the package's nonlinear contact
    /// (else they are linked to the rails).
    pub fn on_contact(&self) -> bool {
        self.model.on_contact()
    }

    /// A copy of this engine whose wheelsets are linked to their rails from
    /// here on, whatever the package carries (docs/engine.md, "Nonlinear
    /// contact"): what an ensemble steps, where the linked model's
    /// linearity and speed are the point. Wheelsets on contact give up
    /// their motion over the rails (micrometres on the tread, the flange's
    /// clearance at most): the copy's first step takes its suspension
    /// forces from the rails' line. The copy of a linked engine is a clone.
    pub fn linked(&self) -> Self {
        let mut e = self.clone();
        e.model.cfg.wheel_rail = WheelRail::Linked;
        e.model.contact_types.clear();
        e.model.wheel_shapes = e.model.pkg;
        e
    }

    /// A copy of the state, to resume from later with [`Engine::restore`].
    pub fn snapshot(&self) -> Snapshot {
        Snapshot(self.state.clone())
    }

    /// Puts the engine back at `snapshot` (taken from this engine, or from
    /// one built on the same package, consist and configuration: the state
    /// means nothing to another model).
    pub fn restore(&mut self, snapshot: &Snapshot) {
        self.state.clone_from(&snapshot.0);
    }

    /// The train's motion at the engine's time, as a state.
    pub fn train_state(&self) -> TrainState {
        self.state.train.state_at(self.state.t)
    }

    /// The train's motion (its last state and the brake application in
    /// force, if any).
    pub fn train_motion(&self) -> TrainMotion {
        self.state.train
    }

    /// Applies the brakes: from `command.t_command + command.delay` the
    /// train decelerates to the command's target speed (docs/engine.md); a
    /// command after another continues from the present motion
    /// (`TrainMotion::rebrake`). A command that is not finite, or has a
    /// negative delay or target or a deceleration ≤ 0, is refused and
    /// degrades the advisory.
    pub fn apply_brakes(&mut self, command: BrakeCommand) -> Result<(), InputError> {
        if !command.is_valid() {
            self.fault(Reasons::BAD_BRAKE_COMMAND);
            return Err(InputError::BadBrakeCommand);
        }
        self.state.train.rebrake(self.state.t, command);
        Ok(())
    }

    /// Replaces the train motion (from a train-state message).
    pub fn set_train_state(&mut self, state: TrainState) -> Result<(), InputError> {
        let finite = [state.t, state.s_head, state.speed, state.acceleration]
            .iter()
            .all(|v| v.is_finite());
        if !finite || state.speed < 0.0 {
            self.fault(Reasons::BAD_TRAIN_STATE);
            return Err(InputError::BadTrainState);
        }
        // A measured state supersedes the motion planned so far.
        self.state.train = TrainMotion { state, brake: None };
        Ok(())
    }

    fn fault(&mut self, bits: Reasons) {
        log::warn!("t = {:.3} s: fault {:#x}", self.state.t, bits.bits());
        self.state
            .intake
            .faults
            .raise(bits, self.state.t, self.model.cfg.fault_hold);
    }

    /// Reports a fault the engine cannot see from its samples alone — a
    /// stale stream, a sequence gap or a duplicate packet found by the
    /// transport — as `Reasons` bits (only the `Reasons::FAULTS` ones are
    /// kept): the advisory degrades at once and stays degraded for
    /// `fault_hold` seconds of model time. Returns the new advisory.
    pub fn report_fault(&mut self, reasons: Reasons) -> Advisory {
        self.fault(reasons.intersection(Reasons::FAULTS));
        self.assess_only();
        self.advisory()
    }

    /// Current advisory.
    pub fn advisory(&self) -> Advisory {
        self.state.advisory.current()
    }

    /// Releases a latched emergency brake.
    pub fn reset_advisory(&mut self) {
        self.state.advisory.reset();
    }

    /// Peaks since the start, or since the last [`Engine::reset_peaks`].
    pub fn peaks(&self) -> &Peaks {
        &self.state.peaks
    }

    /// Restarts the peaks from zero (a look-ahead's horizon counts from its
    /// fork); the advisory and everything else are kept.
    pub fn reset_peaks(&mut self) {
        self.state.peaks = Peaks::default();
    }

    /// Indicators of the last step.
    pub fn last_step(&self) -> &StepIndicators {
        &self.state.step
    }

    /// The online legacy triggers (PGA, SI).
    pub fn triggers(&self) -> &GroundTriggers {
        &self.state.intake.triggers
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.state.intake.clock.steps
    }

    /// Deck response at track position s: vertical displacement at the track
    /// centre \[m\], lateral at the rail head \[m\], absolute vertical acceleration
    /// \[m/s²\]. `None` off the bridge.
    pub fn deck_response(&self, s: f64) -> Option<[f64; 3]> {
        let at = TablePosition::at(&self.model.pkg, s)?;
        let b = &self.state.bridge;
        let (mut bq, mut ba) = ([0.0; coupling::COLUMNS], [0.0; coupling::COLUMNS]);
        let q = coupling::gather(&self.model, &at, coupling::Trial::of(&b.x), &mut bq);
        let qdd = coupling::gather(&self.model, &at, coupling::Trial::of(&b.xdd), &mut ba);
        let pq = wheelset::products(&self.model.pkg, &at, q);
        let pa = wheelset::products(&self.model.pkg, &at, qdd);
        Some([pq[1][0], pq[0][0], pa[1][0] + self.state.a_now[2]])
    }

    /// Feeds a ground sample (track axes, m/s²) at time t: advances the state
    /// to t in steps of dt. Errors leave the state as it was and degrade the
    /// advisory; after a time jump (a gap longer than `max_sample_gap`) the
    /// state is held and the clock moves on to the new sample.
    pub fn push_ground(&mut self, t: f64, a: [f64; 3]) -> Result<Advisory, InputError> {
        let result = self.take_ground(t, a);
        if let Err(e) = &result {
            log::warn!("ground sample at t = {t} s refused: {e}");
        }
        result
    }

    /// [`Engine::push_ground`] without its log line.
    fn take_ground(&mut self, t: f64, a: [f64; 3]) -> Result<Advisory, InputError> {
        input::take_sample(self, t, a)?;
        Ok(self.advisory())
    }

    /// Re-evaluates the advisory without stepping (after a refused input).
    fn assess_only(&mut self) {
        let mut assessment = self.assessment_of(&self.state.step.worst);
        assessment.faults = self.active_faults();
        self.state.advisory.update(self.state.t, &assessment);
    }

    fn active_faults(&mut self) -> Reasons {
        self.state.intake.faults.active(self.state.t)
    }

    fn assessment_of(&self, w: &Peaks) -> Assessment {
        assessment(w, &self.model.cfg, &self.state.intake.triggers)
    }

    /// One Newmark step to t1 with ground acceleration a at t1.
    fn substep(&mut self, t1: f64, a: [f64; 3]) {
        self.state.a_now = a;
        let (s_head, speed, accel) = self.state.train.at(t1);
        let on_count = placement::place(&self.model, &mut self.state, s_head, speed, a);
        let input = StepInput {
            a,
            speed,
            accel,
            on_count,
        };
        let on_contact = self.model.on_contact();
        let t0 = self.state.t;
        let outcome = match &self.model.bridge {
            // `Engine::new` refused contact on a local basis.
            BridgeBasis::Modal(mb) if on_contact => {
                modal::step_on_contact(&self.model, mb, &mut self.state, input, t0)
            }
            BridgeBasis::Modal(mb) => modal::step(&self.model, mb, &mut self.state, input),
            BridgeBasis::Local(lb) => local::step(&self.model, lb, &mut self.state, input),
        };
        // On contact each car's step was finished with its wheelsets'.
        let moved_by_track = self.model.track_input;
        for c in (0..self.model.n_cars()).filter(|_| !on_contact) {
            if let (Some((_, ty)), Some(car)) = (self.model.car(c), self.state.cars.get_mut(c)) {
                let moved = car.on_bridge || moved_by_track;
                ty.finish(car, &self.model.nm, moved);
            }
        }
        let cars_finite = (0..self.model.n_cars()).all(|c| {
            self.model
                .car(c)
                .zip(self.state.cars.get(c))
                .is_none_or(|((_, ty), car)| car.is_finite(ty.nf))
        });
        let finite = outcome.finite && cars_finite;
        if !outcome.converged || !finite {
            self.fault(Reasons::NUMERICAL_DIVERGENCE);
        }
        if finite {
            for c in 0..self.model.n_cars() {
                if let (Some((_, ty)), Some(car)) = (self.model.car(c), self.state.cars.get_mut(c))
                {
                    car.commit(ty.nf);
                }
            }
        } else {
            // Fail safe: restart the bridge and the vehicles from rest.
            self.state.reset_motion();
        }
        self.state.t = t1;
        self.state.intake.clock.steps += 1;
        self.evaluate_indicators(t1, s_head, outcome.iterations);
    }

    /// Indicators of every wheelset and car body at t (the train's head at
    /// `s_head`), peaks, advisory.
    fn evaluate_indicators(&mut self, t: f64, s_head: f64, iterations: u32) {
        let ds = self
            .state
            .s_head_last
            .map_or(0.0, |last| (s_head - last).max(0.0));
        self.state.s_head_last = Some(s_head);
        let mut gather = StepGather::new(&mut self.state.memory, &self.model.standards, ds);
        for c in 0..self.model.n_cars() {
            let (Some((_, ty)), Some(car)) = (self.model.car(c), self.state.cars.get(c)) else {
                continue;
            };
            let on_contact = self.model.contact_type(c).zip(self.state.contact.get(c));
            for j in 0..ty.nt {
                debug_assert!(
                    j < ty.statics_w.len(),
                    "nt validated against MAX_TRACK_BODIES"
                );
                let statics = ty.statics_w.get(j).copied().unwrap_or_default();
                let forces = match on_contact {
                    // The wheels' own forces: Y towards the track centre.
                    Some((_, cc)) => cc.wheel_forces(j),
                    None => WheelForces::linked(
                        [
                            nth(&car.r, 3 * j),
                            nth(&car.r, 3 * j + 1),
                            nth(&car.r, 3 * j + 2),
                        ],
                        &statics,
                    ),
                };
                gather.wheelset(&forces, &statics, t, c, j);
            }
            if let Some((cty, cc)) = on_contact {
                gather.contact(&cc.peaks(cty, c));
            }
            let nf = ty.nf;
            if nf > 0 {
                let xdd = head(&car.xdd, nf);
                let dot = |r: Option<&[f64; MAX_FREE_DOFS]>| {
                    r.map_or(0.0, |r| r.iter().zip(xdd).map(|(a, b)| a * b).sum::<f64>())
                };
                for (p, point) in ty.rows.chunks_exact(2).enumerate().take(ty.points) {
                    let ay = dot(point.first()) + self.state.a_now[1];
                    let az = dot(point.get(1)) + self.state.a_now[2];
                    gather.carbody(ay, az, t, c, p);
                }
            }
        }
        let step = gather.finish();
        self.conclude_step(t, iterations, step);
    }

    /// What follows a step's gathering: a non-finite value is a numerical
    /// fault (the value itself is saturated), the peaks absorb the step,
    /// and the advisory machine assesses it.
    fn conclude_step(&mut self, t: f64, iterations: u32, step: Gathered) {
        if !step.finite {
            self.fault(Reasons::NUMERICAL_DIVERGENCE);
        }
        self.state.step = step.absorb(t, iterations, &mut self.state.peaks);
        let faults = self.active_faults();
        let a = step.assess(&self.model.cfg, &self.state.intake.triggers, faults);
        self.state.advisory.update(t, &a);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing, clippy::unwrap_used)]
    use super::*;

    /// What steps stays within 512 KiB, so that a fork of it (the
    /// look-ahead's) is a copy of microseconds against a member's run of
    /// tenths of a second; the immutable model is apart. Of it, the
    /// standard indicators' memory (filters, 2 m windows, JNR queues) is
    /// 1.55 KiB for each of the 128 wheelsets an engine holds.
    #[test]
    fn engine_state_fits_its_budget() {
        let state = core::mem::size_of::<EngineState>();
        let model = core::mem::size_of::<EngineModel<'static>>();
        std::eprintln!("engine state: {state} bytes, model: {model} bytes");
        assert!(state < 512 * 1024, "{state}");
    }
}

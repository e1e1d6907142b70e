//! The interface every model that runs a case offers — the reduced engine
//! and the full-order model (either deck) — so that one case loop feeds
//! them the same samples and reads the same outputs, and `verify` compares
//! like with like. Both take their samples through the core's intake
//! (`railquake_core::input`) and assess with the core's indicators.

use railquake_core::advisory::Advisory;
use railquake_core::engine::{Engine, InputError, Peaks, StepIndicators, TrainState};
use railquake_core::triggers::GroundTriggers;

use crate::full::modal_deck::ModalDeck;
use crate::full::FullModel;

/// What the case loop needs from a model.
pub trait Simulator {
    /// Feeds one ground sample.
    fn push_ground(&mut self, t: f64, a: [f64; 3]) -> Result<Advisory, InputError>;
    /// The last step's worst indicators.
    fn last_step(&self) -> &StepIndicators;
    /// Current advisory.
    fn advisory(&self) -> Advisory;
    /// Online PGA / SI.
    fn triggers(&self) -> &GroundTriggers;
    /// The train.
    fn train_state(&self) -> TrainState;
    /// Deck (z, y, a_z) at s.
    fn deck_response(&self, s: f64) -> Option<[f64; 3]>;
    /// Running peaks.
    fn peaks(&self) -> &Peaks;
    /// Time of the state.
    fn time(&self) -> f64;
    /// Steps taken.
    fn steps(&self) -> u64;
}

macro_rules! simulator_by_delegation {
    ($t:ty) => {
        impl Simulator for $t {
            fn push_ground(&mut self, t: f64, a: [f64; 3]) -> Result<Advisory, InputError> {
                <$t>::push_ground(self, t, a)
            }
            fn last_step(&self) -> &StepIndicators {
                <$t>::last_step(self)
            }
            fn advisory(&self) -> Advisory {
                <$t>::advisory(self)
            }
            fn triggers(&self) -> &GroundTriggers {
                <$t>::triggers(self)
            }
            fn train_state(&self) -> TrainState {
                <$t>::train_state(self)
            }
            fn deck_response(&self, s: f64) -> Option<[f64; 3]> {
                <$t>::deck_response(self, s)
            }
            fn peaks(&self) -> &Peaks {
                <$t>::peaks(self)
            }
            fn time(&self) -> f64 {
                <$t>::time(self)
            }
            fn steps(&self) -> u64 {
                <$t>::steps(self)
            }
        }
    };
}
simulator_by_delegation!(Engine<'_>);
simulator_by_delegation!(FullModel<'_>);
simulator_by_delegation!(FullModel<'_, ModalDeck>);

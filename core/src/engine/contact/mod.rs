//! The engine's cars on nonlinear wheel–rail contact (docs/engine.md,
//! "nonlinear contact"): each wheelset freed in lateral, vertical, roll and
//! yaw over its rails, on the contact table and law of the package's
//! contact section (the full-order model's own, `crate::contact`), the
//! rails on their pads.
//!
//! - `model.rs`: a vehicle type's constants on contact, validated once;
//! - `dynamics.rs`: one wheelset's equations at one instant;
//! - `car.rs`: a car's partitioned step (the car at the engine's step, the
//!   wheelsets in implicit–explicit sub-steps) and its contact events.

mod car;
mod dynamics;
mod model;

pub use car::DerailmentMode;
pub(super) use car::{step, ContactCar};
pub(super) use model::ContactType;
pub use model::ContactTypeError;

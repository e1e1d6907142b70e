//! The full-order train–bridge model (the engine's equations, docs/engine.md, in physical coordinates):
//! the reference the reduced (modal) model is verified against.
//!
//! - [`deck`]: the FE bridge with its constant Newmark matrix factored once,
//!   and the linked wheel–rail kinematics from the FE shape functions.
//! - [`modal_deck`]: the same bridge in modal coordinates, with or without
//!   the mode-acceleration correction, in the same coupled step.
//! - [`vehicles`]: the package's vehicles integrated directly, their
//!   wheelsets linked to the rails.
//! - [`contact_vehicles`]: the same vehicles on free wheelsets and nonlinear
//!   wheel–rail contact (the core's `contact::law`), reported by
//!   [`contact_report`].
//! - [`FullModel`]: the coupled step, with the core's indicators, peaks and
//!   advisory machine.

mod anderson;
pub mod contact_report;
pub mod contact_vehicles;
pub mod deck;
pub mod modal_deck;
mod model;
pub mod rail_bending;
pub mod vehicles;

pub use model::{FullError, FullModel};

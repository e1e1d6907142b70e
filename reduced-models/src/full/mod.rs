//! The full-order train–bridge model (DESIGN §3.4 in physical coordinates):
//! the reference the reduced (modal) model is verified against.
//!
//! - [`deck`]: the FE bridge with its constant Newmark matrix factored once,
//!   and the linked wheel–rail kinematics from the FE shape functions.
//! - [`vehicles`]: the package's vehicles integrated directly.
//! - [`FullModel`]: the coupled step, with the core's indicators, peaks and
//!   advisory machine.

pub mod deck;
mod model;
pub mod vehicles;

pub use model::{FullError, FullModel};

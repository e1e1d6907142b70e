//! Data-defined multibody vehicles, their natural modes on rigid track, and
//! trains.

pub mod model;
pub mod modes;
pub mod spec;
pub mod train;

pub use model::{VehicleError, VehicleModel};
pub use train::Train;

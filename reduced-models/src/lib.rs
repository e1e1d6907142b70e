//! # railquake-rom
//!
//! The offline half of railquake: full-order models and their reduction.
//! - [`bridge`]: a TOML description → 3D frame finite-element model (girders,
//!   piers with caps, bearings, straight or curved alignment) → modes and the
//!   mode-shape tables along the track.
//! - [`vehicle`]: data-defined multibody vehicles and trains.
//! - [`package`]: the model package writer (the core reads it).
//! - [`irregularity`]: track and road profiles from their spectra.
//! - [`full`]: the full-order time integration the reduced model is checked
//!   against.

pub mod bridge;
pub mod contact;
pub mod full;
pub mod irregularity;
pub mod kinematics;
pub mod linalg;
pub mod motion;
pub mod package;
pub mod random;
pub mod simulator;
pub mod vehicle;

/// Standard gravity \[m/s²\]: the core's, one value for every crate.
pub use railquake_core::G as GRAVITY;

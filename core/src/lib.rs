//! # railquake-core
//!
//! The trackside half of railquake: `#![no_std]`, no allocation, no panics, no
//! `unsafe`. Everything it knows about a bridge and its trains arrives as a
//! *model package* (see [`package`]), a little-endian binary file written
//! offline by `railquake-rom` and validated here once, before any hot path.
//!
//! Axes: x along the track (arc length `s` from the start of the
//! bridge, positive in the direction of travel), y lateral (positive to the
//! left looking forward), z up. SI units throughout.
#![no_std]
#![forbid(unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing,
    missing_docs
)]

#[cfg(any(feature = "std", test))]
extern crate std;

/// Standard gravity \[m/s²\] (CGPM 1901): the g of every "in g" input and
/// output, and of the train's and the bridge's own weight, in every crate.
pub const G: f64 = 9.80665;

pub mod advisory;
mod bounded;
pub mod contact;
pub mod crc32;
pub mod decision_table;
pub mod engine;
pub mod forecast;
pub mod indicators;
pub mod input;
pub mod linalg;
pub mod newmark;
pub mod offset;
pub mod package;
pub mod records;
pub mod rotation;
pub mod standards;
pub mod stochastic;
pub mod triggers;

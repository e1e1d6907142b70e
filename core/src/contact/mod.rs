//! Wheel–rail contact on nonlinear contact mechanics (docs/contact-references.md): one
//! wheel's contact candidates tabulated against its shift ([`table`]), and
//! the Hertz normal and Kalker–Shen–Hedrick–Elkins creep forces they give
//! for a wheel's motion over its rail ([`law`]). The full-order model in
//! `railquake-rom` steps its free wheelsets on these same functions.

pub mod law;
pub mod table;

pub use law::{saturated_resultant, ContactLaw, CreepDamping, WheelForce, WheelMotion};
pub use table::{Candidate, ContactTable, Row, TableError, TableField, TableHeader};

//! Linear algebra for the full-order models: a symmetric skyline (profile)
//! matrix with an LDLᵀ factorisation, and generalized symmetric eigen-solvers.
//!
//! Why a skyline and not a general sparse library: a bridge is a line
//! structure. With nodes numbered span by span (girder, then the pier under its
//! end), the profile of K and M stays narrow (a few pier heights of DOFs), so a
//! profile LDLᵀ costs O(n·w²) with no fill-reducing ordering needed.

mod eigen;
mod skyline;

pub use eigen::{dense_generalized, subspace_iteration, EigenError, EigenOptions, Eigenpairs};
pub use skyline::{NotPositiveDefinite, Skyline};

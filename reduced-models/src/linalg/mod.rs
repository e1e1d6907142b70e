//! Linear algebra for the full-order models: a symmetric skyline (profile)
//! matrix with an LDLᵀ factorisation, generalized symmetric eigen-solvers,
//! and a radix-2 FFT.
//!
//! Why a skyline and not a general sparse library: a bridge is a line
//! structure. With nodes numbered span by span (girder, then the pier under its
//! end), the profile of K and M stays narrow (a few pier heights of DOFs), so a
//! profile LDLᵀ costs O(n·w²) with no fill-reducing ordering needed.

mod eigen;
mod fft;
mod skyline;

pub use eigen::{dense_generalized, subspace_iteration, EigenError, EigenOptions, Eigenpairs};
pub use fft::inverse_dft_unscaled;
pub use skyline::{NotPositiveDefinite, Skyline};

//! Generalized symmetric eigenproblems K φ = λ M φ (K symmetric positive
//! semi-definite, M symmetric positive definite), lowest modes first, vectors
//! mass-normalised (φᵀ M φ = 1) with their largest component positive.
//!
//! Two independent solvers, so each can check the other:
//! - [`dense_generalized`]: Cholesky M = L Lᵀ, then the standard problem
//!   L⁻¹ K L⁻ᵀ y = λ y by nalgebra's symmetric QR algorithm. O(n³); for
//!   vehicles, projected problems and tests.
//! - [`subspace_iteration`]: Bathe's subspace iteration on the shifted pencil
//!   (K − σM)⁻¹ M with a skyline LDLᵀ, Rayleigh–Ritz in a q = max(2p, p + 8)
//!   subspace, then a Sturm-sequence check (the count of negative pivots of
//!   K − μM just below the p-th eigenvalue) that no mode was skipped.

use nalgebra::{DMatrix, DVector};

use super::Skyline;

/// Eigenvalues λ = ω² (ascending) and mass-normalised vectors (columns).
#[derive(Clone, Debug)]
pub struct Eigenpairs {
    /// λ_n = ω_n² \[rad²/s²\].
    pub values: Vec<f64>,
    /// φ_n as columns.
    pub vectors: DMatrix<f64>,
}

/// Why an eigen-solve failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EigenError {
    /// The mass matrix (or the shifted stiffness) is not positive definite.
    #[error("matrix not positive definite at column {column} (pivot {pivot:e})")]
    NotPositiveDefinite {
        /// Column of the failing pivot.
        column: usize,
        /// The pivot.
        pivot: f64,
    },
    /// More modes asked for than DOFs.
    #[error("asked for {asked} modes of a model with {dofs} DOFs")]
    TooManyModes {
        /// Modes asked for.
        asked: usize,
        /// DOFs of the model.
        dofs: usize,
    },
    /// Subspace iteration did not converge.
    #[error("subspace iteration did not converge in {iterations} iterations")]
    NoConvergence {
        /// Iterations run.
        iterations: usize,
    },
    /// The Sturm check found more eigenvalues below the last one than computed.
    #[error("Sturm check: {found} eigenvalues lie where {expected} were computed")]
    MissedModes {
        /// Computed eigenvalues below the Sturm shift.
        expected: usize,
        /// Eigenvalues the Sturm count finds below it.
        found: usize,
    },
}

impl From<super::NotPositiveDefinite> for EigenError {
    fn from(e: super::NotPositiveDefinite) -> Self {
        Self::NotPositiveDefinite {
            column: e.column,
            pivot: e.pivot,
        }
    }
}

/// Options of [`subspace_iteration`].
#[derive(Clone, Copy, Debug)]
pub struct EigenOptions {
    /// Modes wanted (p).
    pub count: usize,
    /// Relative change of every wanted eigenvalue between iterations at
    /// convergence.
    pub tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Shift σ \[rad²/s²\] (negative, so K − σM is positive definite even with
    /// rigid-body modes).
    pub shift: f64,
    /// Iterations run after the eigenvalues have converged: vectors converge
    /// at half the rate of the values (their error is the square root of the
    /// values'), and each further pass shrinks it by λ_i/λ_q+1.
    pub polish_iterations: usize,
}

impl EigenOptions {
    /// `count` modes, eigenvalue tolerance 1e-12 then 30 polishing passes,
    /// 1000 iterations at most, σ = −1 s⁻².
    pub fn lowest(count: usize) -> Self {
        Self {
            count,
            tolerance: 1e-12,
            max_iterations: 1000,
            shift: -1.0,
            polish_iterations: 30,
        }
    }
}

/// Sorts ascending, keeps `count`, normalises signs.
fn finish(mut pairs: Vec<(f64, DVector<f64>)>, count: usize) -> Eigenpairs {
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs.truncate(count);
    let n = pairs.first().map_or(0, |p| p.1.len());
    let mut vectors = DMatrix::zeros(n, pairs.len());
    let mut values = Vec::with_capacity(pairs.len());
    for (c, (lambda, v)) in pairs.into_iter().enumerate() {
        let big = v
            .iter()
            .copied()
            .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
        let sign = if big < 0.0 { -1.0 } else { 1.0 };
        vectors.set_column(c, &(v * sign));
        values.push(lambda);
    }
    Eigenpairs { values, vectors }
}

/// All (or the lowest `count`) eigenpairs of the dense pencil (K, M).
pub fn dense_generalized(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    count: usize,
) -> Result<Eigenpairs, EigenError> {
    let n = k.nrows();
    if count > n {
        return Err(EigenError::TooManyModes {
            asked: count,
            dofs: n,
        });
    }
    let chol = m
        .clone()
        .cholesky()
        .ok_or(EigenError::NotPositiveDefinite {
            column: 0,
            pivot: 0.0,
        })?;
    let l = chol.l();
    let b = l
        .solve_lower_triangular(k)
        .ok_or(EigenError::NotPositiveDefinite {
            column: 0,
            pivot: 0.0,
        })?;
    let a = l
        .solve_lower_triangular(&b.transpose())
        .ok_or(EigenError::NotPositiveDefinite {
            column: 0,
            pivot: 0.0,
        })?;
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let lt = l.transpose();
    let pairs = (0..n)
        .map(|i| {
            let y = eig.eigenvectors.column(i).into_owned();
            let phi = lt.solve_upper_triangular(&y).unwrap_or(y);
            (eig.eigenvalues[i], phi)
        })
        .collect();
    Ok(finish(pairs, count))
}

/// Deterministic pseudo-random start vectors in (−½, ½).
fn start_vectors(n: usize, q: usize) -> DMatrix<f64> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    DMatrix::from_fn(n, q, |_, _| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    })
}

fn mul_columns(a: &Skyline, x: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(x.nrows(), x.ncols());
    for c in 0..x.ncols() {
        let mut y = vec![0.0; x.nrows()];
        a.mul_vec(x.column(c).as_slice(), &mut y);
        out.set_column(c, &DVector::from_vec(y));
    }
    out
}

/// The lowest `opts.count` eigenpairs of the skyline pencil (K, M).
pub fn subspace_iteration(
    k: &Skyline,
    m: &Skyline,
    opts: EigenOptions,
) -> Result<Eigenpairs, EigenError> {
    let n = k.n();
    let p = opts.count;
    if p > n {
        return Err(EigenError::TooManyModes { asked: p, dofs: n });
    }
    let q = (2 * p).max(p + 8).min(n);
    let mut shifted = k.plus_scaled(-opts.shift, m);
    shifted.factor_spd()?;
    let mut x = start_vectors(n, q);
    let mut previous = vec![f64::INFINITY; q];
    let mut polish: Option<usize> = None;
    for iteration in 1..=opts.max_iterations {
        // Inverse iteration on the whole block: (K − σM) X̄ = M X.
        let mx = mul_columns(m, &x);
        let mut xbar = mx.clone();
        for c in 0..q {
            let mut col = xbar.column(c).iter().copied().collect::<Vec<_>>();
            shifted.solve_in_place(&mut col);
            xbar.set_column(c, &DVector::from_vec(col));
        }
        // Rayleigh–Ritz: (K − σM) projected is X̄ᵀ M X, M projected is X̄ᵀ M X̄.
        let kr = xbar.transpose() * &mx;
        let kr = (&kr + kr.transpose()) * 0.5;
        let mxbar = mul_columns(m, &xbar);
        let mr = xbar.transpose() * &mxbar;
        let mr = (&mr + mr.transpose()) * 0.5;
        let small = dense_generalized(&kr, &mr, q)?;
        x = &xbar * &small.vectors;
        let converged = (0..p).all(|i| {
            let (now, before) = (small.values[i], previous[i]);
            ((now - before) / now).abs() <= opts.tolerance
        });
        previous.clone_from(&small.values);
        let values: Vec<f64> = small
            .values
            .iter()
            .take(p)
            .map(|v| v + opts.shift)
            .collect();
        if converged && polish.is_none() {
            polish = Some(iteration + opts.polish_iterations);
        }
        if polish.is_some_and(|end| iteration >= end) {
            sturm_check(k, m, &values)?;
            let pairs = (0..p)
                .map(|i| (values[i], x.column(i).into_owned()))
                .collect();
            return Ok(finish(pairs, p));
        }
        if iteration == opts.max_iterations {
            break;
        }
    }
    Err(EigenError::NoConvergence {
        iterations: opts.max_iterations,
    })
}

/// Sturm-sequence check: the inertia of K − μM counts the eigenvalues below
/// μ; with μ just below λ_p it must equal the number of computed values below
/// μ, or a mode was skipped. (μ is taken just *below* λ_p so that a cluster of
/// nearly equal eigenvalues straddling λ_p cannot raise a false alarm.)
fn sturm_check(k: &Skyline, m: &Skyline, values: &[f64]) -> Result<(), EigenError> {
    let Some(&last) = values.last() else {
        return Ok(());
    };
    let mu = last - 1e-8 * last.abs().max(1.0);
    let expected = values.iter().filter(|&&v| v < mu).count();
    let mut pencil = k.plus_scaled(-mu, m);
    let found = pencil.factor_ldlt()?;
    if found != expected {
        return Err(EigenError::MissedModes { expected, found });
    }
    Ok(())
}

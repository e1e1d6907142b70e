//! Small dense kernels: decoding little-endian `f64` read in place from
//! package bytes, and a Cholesky factor of up to N unknowns on the stack
//! (N = [`MAX_N`] when the engine condenses a vehicle type, 8 for a free
//! wheelset's sub-steps on nonlinear contact).

/// Largest system a [`Cholesky`] factor holds.
pub const MAX_N: usize = crate::package::format::capacity::MAX_VEHICLE_FREE_DOFS;

/// `f64` values of little-endian bytes (a whole number of values).
pub fn values(bytes: &[u8]) -> impl Iterator<Item = f64> + '_ {
    bytes
        .as_chunks::<8>()
        .0
        .iter()
        .map(|c| f64::from_le_bytes(*c))
}

/// A Cholesky factor L (A = L Lᵀ) of a symmetric positive definite matrix of
/// order n ≤ N, lower triangle row-major.
#[derive(Clone, Copy, Debug)]
pub struct Cholesky<const N: usize = MAX_N> {
    n: usize,
    l: [[f64; N]; N],
}

/// The matrix was not positive definite (pivot index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotPositiveDefinite(pub usize);

impl<const N: usize> Cholesky<N> {
    /// Factors the leading n × n part of `a`.
    pub fn leading(a: &[[f64; N]; N], n: usize) -> Result<Self, NotPositiveDefinite> {
        Self::new(n, |i, j| {
            a.get(i)
                .and_then(|row| row.get(j))
                .copied()
                .unwrap_or(f64::NAN)
        })
    }

    /// Factors the n × n matrix `a(i, j)`.
    pub fn new(n: usize, a: impl Fn(usize, usize) -> f64) -> Result<Self, NotPositiveDefinite> {
        let mut l = [[0.0; N]; N];
        if n > N {
            return Err(NotPositiveDefinite(N));
        }
        for i in 0..n {
            for j in 0..=i {
                let mut s = a(i, j);
                if let (Some(ri), Some(rj)) = (l.get(i), l.get(j)) {
                    s -= ri.iter().zip(rj).take(j).map(|(p, q)| p * q).sum::<f64>();
                }
                let diag = l.get(j).and_then(|r| r.get(j)).copied().unwrap_or(0.0);
                let v = if i == j {
                    if s.is_nan() || s <= 0.0 {
                        return Err(NotPositiveDefinite(i));
                    }
                    libm::sqrt(s)
                } else {
                    s / diag
                };
                if let Some(slot) = l.get_mut(i).and_then(|r| r.get_mut(j)) {
                    *slot = v;
                }
            }
        }
        Ok(Self { n, l })
    }

    /// Solves A x = b in place (the first n entries of `b`).
    pub fn solve(&self, b: &mut [f64]) {
        let n = self.n.min(b.len());
        for (i, row) in self.l.iter().enumerate().take(n) {
            let s: f64 = row.iter().zip(b.iter()).take(i).map(|(l, x)| l * x).sum();
            let d = row.get(i).copied().unwrap_or(1.0);
            if let Some(x) = b.get_mut(i) {
                *x = (*x - s) / d;
            }
        }
        // Lᵀ x = y by columns of Lᵀ, i.e. rows of L: once x_i is known,
        // subtract L_ik x_i from every b_k, k < i.
        for (i, row) in self.l.iter().enumerate().take(n).rev() {
            let d = row.get(i).copied().unwrap_or(1.0);
            let Some((head, tail)) = b.split_at_mut_checked(i) else {
                continue;
            };
            let Some(xi) = tail.first_mut() else {
                continue;
            };
            *xi /= d;
            let x = *xi;
            for (bk, l) in head.iter_mut().zip(row.iter()) {
                *bk -= l * x;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    #[test]
    fn cholesky_solves_a_spd_system() {
        let n = 5;
        let a = |i: usize, j: usize| {
            if i == j {
                4.0 + i as f64
            } else {
                1.0 / (1.0 + (i + j) as f64)
            }
        };
        let c: Cholesky = Cholesky::new(n, a).unwrap();
        let x = [1.0, -2.0, 0.5, 3.0, -1.0];
        let mut b = [0.0; 5];
        for (i, bi) in b.iter_mut().enumerate() {
            *bi = (0..n).map(|j| a(i, j) * x[j]).sum();
        }
        c.solve(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-13);
        }
        assert!(Cholesky::<2>::new(2, |i, j| if i == j { -1.0 } else { 0.0 }).is_err());
        // A fixed-size factor of a full matrix.
        let small = [[4.0, 1.0], [1.0, 3.0]];
        let mut b = [6.0, 7.0];
        Cholesky::leading(&small, 2).unwrap().solve(&mut b);
        assert!(
            (b[0] - 1.0).abs() < 1e-14 && (b[1] - 2.0).abs() < 1e-14,
            "{b:?}"
        );
    }
}

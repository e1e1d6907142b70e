//! A Cholesky factor of a small symmetric positive definite matrix of
//! fixed size (a wheelset's implicit sub-step matrix, at most 8 × 8), on
//! the stack.

/// L with A = L Lᵀ over the first `n` ≤ N rows.
#[derive(Clone, Copy, Debug)]
pub(in crate::engine) struct SmallCholesky<const N: usize> {
    n: usize,
    l: [[f64; N]; N],
}

/// A 3 × 3 factor (a wheelset's mass block).
pub(in crate::engine) type Cholesky3 = SmallCholesky<3>;

impl<const N: usize> SmallCholesky<N> {
    /// Factors the leading n × n part of `a` (n = N); `None` if it is not
    /// positive definite.
    pub(in crate::engine) fn new(a: &[[f64; N]; N]) -> Option<Self> {
        Self::leading(a, N)
    }

    /// Factors the leading `n` × `n` part of `a` (row by row: L_ij for
    /// j < i from the rows above, then the pivot).
    pub(in crate::engine) fn leading(a: &[[f64; N]; N], n: usize) -> Option<Self> {
        let n = n.min(N);
        let mut l = [[0.0; N]; N];
        for (i, arow) in a.iter().enumerate().take(n) {
            let (above, below) = l.split_at_mut(i);
            let row = below.first_mut()?;
            for (j, lj) in above.iter().enumerate() {
                let s: f64 = row.iter().zip(lj.iter()).take(j).map(|(p, q)| p * q).sum();
                let (aij, ljj) = (arow.get(j)?, lj.get(j)?);
                *row.get_mut(j)? = (aij - s) / ljj;
            }
            let s: f64 = row.iter().take(i).map(|p| p * p).sum();
            let pivot = arow.get(i)? - s;
            // Not positive, or NaN.
            if pivot.is_nan() || pivot <= 0.0 {
                return None;
            }
            *row.get_mut(i)? = libm::sqrt(pivot);
        }
        Some(Self { n, l })
    }

    /// Solves A x = b in place (the first n entries): L y = b forwards,
    /// then Lᵀ x = y backwards by the columns of L.
    pub(in crate::engine) fn solve(&self, b: &mut [f64; N]) {
        let n = self.n;
        for (i, row) in self.l.iter().enumerate().take(n) {
            let (done, rest) = b.split_at_mut(i);
            let Some(x) = rest.first_mut() else {
                return;
            };
            let s: f64 = row.iter().zip(done.iter()).map(|(l, y)| l * y).sum();
            *x = (*x - s) / row.get(i).copied().unwrap_or(1.0);
        }
        for (i, row) in self.l.iter().enumerate().take(n).rev() {
            let (head, rest) = b.split_at_mut(i);
            let Some(x) = rest.first_mut() else {
                return;
            };
            *x /= row.get(i).copied().unwrap_or(1.0);
            let xi = *x;
            for (bk, lik) in head.iter_mut().zip(row.iter()) {
                *bk -= lik * xi;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing, clippy::unwrap_used)]
    use super::*;

    /// A x = b solved against the product of a known x.
    #[test]
    fn solves_what_it_factors() {
        let a = [
            [4.0, 1.0, 0.5, 0.0],
            [1.0, 3.0, 0.2, 0.1],
            [0.5, 0.2, 2.0, 0.3],
            [0.0, 0.1, 0.3, 1.5],
        ];
        let x = [1.0, -2.0, 0.5, 3.0];
        let mut b = [0.0; 4];
        for i in 0..4 {
            b[i] = (0..4).map(|j| a[i][j] * x[j]).sum();
        }
        SmallCholesky::new(&a).unwrap().solve(&mut b);
        for i in 0..4 {
            assert!((b[i] - x[i]).abs() < 1e-14, "{b:?}");
        }
        assert!(SmallCholesky::new(&[[1.0, 2.0], [2.0, 1.0]]).is_none());
    }
}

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

    /// Factors the leading `n` × `n` part of `a`.
    pub(in crate::engine) fn leading(a: &[[f64; N]; N], n: usize) -> Option<Self> {
        let n = n.min(N);
        let mut l = [[0.0; N]; N];
        for i in 0..n {
            for j in 0..=i {
                let mut s = a.get(i)?.get(j).copied()?;
                for k in 0..j {
                    s -= l.get(i)?.get(k)? * l.get(j)?.get(k)?;
                }
                if i == j {
                    // Not positive, or NaN.
                    if s.is_nan() || s <= 0.0 {
                        return None;
                    }
                    *l.get_mut(i)?.get_mut(j)? = libm::sqrt(s);
                } else {
                    let d = *l.get(j)?.get(j)?;
                    *l.get_mut(i)?.get_mut(j)? = s / d;
                }
            }
        }
        Some(Self { n, l })
    }

    /// Solves A x = b in place (the first n entries).
    pub(in crate::engine) fn solve(&self, b: &mut [f64; N]) {
        let n = self.n;
        for i in 0..n {
            let (Some(row), Some(&bi)) = (self.l.get(i), b.get(i)) else {
                return;
            };
            let mut s = bi;
            for (k, lik) in row.iter().enumerate().take(i) {
                s -= lik * b.get(k).copied().unwrap_or(0.0);
            }
            if let (Some(x), Some(d)) = (b.get_mut(i), row.get(i)) {
                *x = s / d;
            }
        }
        for i in (0..n).rev() {
            let mut s = b.get(i).copied().unwrap_or(0.0);
            for k in i + 1..n {
                let lki = self.l.get(k).and_then(|r| r.get(i)).copied().unwrap_or(0.0);
                s -= lki * b.get(k).copied().unwrap_or(0.0);
            }
            let d = self.l.get(i).and_then(|r| r.get(i)).copied().unwrap_or(1.0);
            if let Some(x) = b.get_mut(i) {
                *x = s / d;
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

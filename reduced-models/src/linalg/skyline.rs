//! Symmetric matrix in skyline (profile) storage: column j holds rows
//! `first[j] ..= j` of the upper triangle, contiguously.

/// A symmetric matrix stored by its upper-triangle profile.
#[derive(Clone, Debug, PartialEq)]
pub struct Skyline {
    first: Vec<usize>,
    col_start: Vec<usize>,
    data: Vec<f64>,
}

/// An LDLᵀ factorisation met a pivot that is not positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotPositiveDefinite {
    /// Column of the failing pivot.
    pub column: usize,
    /// The pivot.
    pub pivot: f64,
}

impl Skyline {
    /// An all-zero matrix whose column j may hold rows `first[j] ..= j`.
    /// `first[j] <= j` is required (it is clamped otherwise).
    pub fn with_profile(first: Vec<usize>) -> Self {
        let mut first = first;
        let mut col_start = Vec::with_capacity(first.len() + 1);
        let mut total = 0;
        for (j, f) in first.iter_mut().enumerate() {
            *f = (*f).min(j);
            col_start.push(total);
            total += j - *f + 1;
        }
        col_start.push(total);
        Self {
            first,
            col_start,
            data: vec![0.0; total],
        }
    }

    /// Same profile, all zeros.
    pub fn zeros_like(&self) -> Self {
        Self {
            first: self.first.clone(),
            col_start: self.col_start.clone(),
            data: vec![0.0; self.data.len()],
        }
    }

    /// First stored row of column j (the profile).
    pub fn first(&self, j: usize) -> usize {
        self.first[j]
    }

    /// Order of the matrix.
    pub fn n(&self) -> usize {
        self.first.len()
    }

    fn slot(&self, i: usize, j: usize) -> Option<usize> {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        let f = *self.first.get(j)?;
        (i >= f).then(|| self.col_start[j] + i - f)
    }

    /// Entry (i, j); zero outside the profile.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.slot(i, j).map_or(0.0, |k| self.data[k])
    }

    /// Adds `v` to entry (i, j) (and so to (j, i)). Panics outside the profile:
    /// the profile is computed from the same connectivity, so that is a bug.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self
            .slot(i, j)
            .unwrap_or_else(|| panic!("entry ({i}, {j}) outside the skyline profile"));
        self.data[k] += v;
    }

    /// `self + a × other` for a matrix of the same profile.
    pub fn plus_scaled(&self, a: f64, other: &Skyline) -> Skyline {
        assert_eq!(self.first, other.first, "profiles differ");
        let mut out = self.clone();
        for (o, b) in out.data.iter_mut().zip(&other.data) {
            *o += a * b;
        }
        out
    }

    /// Multiplies every entry by `a`.
    pub fn scale(&mut self, a: f64) {
        self.data.iter_mut().for_each(|v| *v *= a);
    }

    /// y = A x.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.n() {
            let f = self.first[j];
            let col = &self.data[self.col_start[j]..self.col_start[j + 1]];
            let (off, diag) = col.split_at(col.len() - 1);
            let mut acc = diag[0] * x[j];
            for (k, a) in off.iter().enumerate() {
                let i = f + k;
                acc += a * x[i];
                y[i] += a * x[j];
            }
            y[j] += acc;
        }
    }

    /// Dense copy (row-major n × n).
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let n = self.n();
        nalgebra::DMatrix::from_fn(n, n, |i, j| self.get(i, j))
    }

    /// In-place LDLᵀ (Crout, column by column). Afterwards column j holds
    /// L_ji above the diagonal and d_j on it. Returns the number of negative
    /// pivots (the Sturm count: eigenvalues of the pencil below the shift) and
    /// fails on a zero pivot. Use [`Skyline::factor_spd`] to require SPD.
    pub fn factor_ldlt(&mut self) -> Result<usize, NotPositiveDefinite> {
        let mut negatives = 0;
        for j in 0..self.n() {
            let fj = self.first[j];
            let cj = self.col_start[j];
            // g_ij = a_ij − Σ_k l_ki g_kj for i in fj+1 .. j
            for i in fj + 1..j {
                let fi = self.first[i];
                let k0 = fi.max(fj);
                if k0 >= i {
                    continue;
                }
                let ci = self.col_start[i];
                let mut s = 0.0;
                for k in k0..i {
                    s += self.data[ci + k - fi] * self.data[cj + k - fj];
                }
                self.data[cj + i - fj] -= s;
            }
            let mut d = self.data[cj + j - fj];
            for i in fj..j {
                let g = self.data[cj + i - fj];
                let di = self.data[self.col_start[i] + i - self.first[i]];
                let l = g / di;
                self.data[cj + i - fj] = l;
                d -= g * l;
            }
            if d == 0.0 || !d.is_finite() {
                return Err(NotPositiveDefinite {
                    column: j,
                    pivot: d,
                });
            }
            if d < 0.0 {
                negatives += 1;
            }
            self.data[cj + j - fj] = d;
        }
        Ok(negatives)
    }

    /// LDLᵀ that requires every pivot positive.
    pub fn factor_spd(&mut self) -> Result<(), NotPositiveDefinite> {
        let scale = self.max_abs_diag();
        self.factor_ldlt()?;
        for j in 0..self.n() {
            let d = self.get(j, j);
            if d <= 1e-14 * scale {
                return Err(NotPositiveDefinite {
                    column: j,
                    pivot: d,
                });
            }
        }
        Ok(())
    }

    fn max_abs_diag(&self) -> f64 {
        (0..self.n())
            .map(|j| self.get(j, j).abs())
            .fold(0.0, f64::max)
    }

    /// Solves A x = b in place with a factor from [`Skyline::factor_ldlt`].
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.n();
        for j in 0..n {
            let f = self.first[j];
            let col = &self.data[self.col_start[j]..self.col_start[j + 1] - 1];
            let s: f64 = col.iter().enumerate().map(|(k, l)| l * b[f + k]).sum();
            b[j] -= s;
        }
        for (j, v) in b.iter_mut().enumerate() {
            *v /= self.get(j, j);
        }
        for j in (0..n).rev() {
            let f = self.first[j];
            let col = &self.data[self.col_start[j]..self.col_start[j + 1] - 1];
            let bj = b[j];
            for (k, l) in col.iter().enumerate() {
                b[f + k] -= l * bj;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Skyline;

    /// A random SPD matrix with a ragged profile, factored and solved, gives
    /// back the right-hand side, and the Sturm count of A − σI matches the
    /// eigenvalues of the dense copy below σ.
    #[test]
    fn ldlt_solves_and_counts_like_the_dense_matrix() {
        let n = 12;
        let first: Vec<usize> = (0..n).map(|j: usize| j.saturating_sub(1 + j % 4)).collect();
        let mut a = Skyline::with_profile(first);
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for j in 0..n {
            for i in 0..j {
                if a.slot(i, j).is_some() {
                    a.add(i, j, rnd());
                }
            }
            a.add(j, j, 4.0 + rnd());
        }
        let dense = a.to_dense();
        let x: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut b = vec![0.0; n];
        a.mul_vec(&x, &mut b);
        let b_dense = &dense * nalgebra::DVector::from_column_slice(&x);
        for i in 0..n {
            assert!((b[i] - b_dense[i]).abs() < 1e-12);
        }
        let mut f = a.clone();
        f.factor_spd().unwrap();
        f.solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{} vs {}", b[i], x[i]);
        }
        let eig = dense.clone().symmetric_eigenvalues();
        let sigma = eig.iter().sum::<f64>() / n as f64;
        let mut identity = a.zeros_like();
        for j in 0..n {
            identity.add(j, j, 1.0);
        }
        let mut shifted = a.plus_scaled(-sigma, &identity);
        let below = shifted.factor_ldlt().unwrap();
        assert_eq!(below, eig.iter().filter(|&&l| l < sigma).count());
    }
}

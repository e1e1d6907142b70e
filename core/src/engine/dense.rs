//! Small fixed-capacity matrix kernels of the vehicle condensation: sparse
//! rows, column-major products, and packing of blocks side by side.

/// The rows of a fixed-capacity matrix without their exact zeros.
#[derive(Clone, Debug)]
pub(super) struct SparseRows<const C: usize, const R: usize> {
    values: [[f64; C]; R],
    cols: [[u8; C]; R],
    lens: [u8; R],
}

impl<const C: usize, const R: usize> SparseRows<C, R> {
    /// Keeps the nonzero entries of each row (C ≤ 256).
    pub(super) fn from_dense(dense: &[[f64; C]; R]) -> Self {
        let mut out = Self {
            values: [[0.0; C]; R],
            cols: [[0; C]; R],
            lens: [0; R],
        };
        for (((row, vals), cols), len) in dense
            .iter()
            .zip(out.values.iter_mut())
            .zip(out.cols.iter_mut())
            .zip(out.lens.iter_mut())
        {
            let mut k = 0;
            for (c, v) in row.iter().enumerate() {
                if *v != 0.0 {
                    if let (Some(slot), Some(col), Ok(index)) =
                        (vals.get_mut(k), cols.get_mut(k), u8::try_from(c))
                    {
                        *slot = *v;
                        *col = index;
                        k += 1;
                    }
                }
            }
            *len = u8::try_from(k).unwrap_or(u8::MAX);
        }
        out
    }

    /// y += A x over the first `y.len()` rows.
    pub(super) fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for ((vals, (cols, len)), yi) in self
            .values
            .iter()
            .zip(self.cols.iter().zip(self.lens.iter()))
            .zip(y.iter_mut())
        {
            let mut s = 0.0;
            for (v, c) in vals.iter().zip(cols.iter()).take(usize::from(*len)) {
                s += v * x.get(usize::from(*c)).copied().unwrap_or(0.0);
            }
            *yi += s;
        }
    }
}

/// Entry (i, k) of a fixed-size matrix, 0 outside it.
pub(super) fn entry<const C: usize>(m: &[[f64; C]], i: usize, k: usize) -> f64 {
    m.get(i).and_then(|r| r.get(k)).copied().unwrap_or(0.0)
}

/// The transpose of a fixed-size matrix.
pub(super) fn transposed<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> [[f64; R]; C] {
    core::array::from_fn(|j| core::array::from_fn(|i| entry(m, i, j)))
}

/// y += A x with A given by fixed-length columns (`cols[j]` is column j):
/// whole-column axpys, which vectorise without remainders.
pub(super) fn columns_mul_add<const R: usize>(cols: &[[f64; R]], x: &[f64], y: &mut [f64; R]) {
    let mut acc = [0.0f64; R];
    for (col, xj) in cols.iter().zip(x) {
        for (a, c) in acc.iter_mut().zip(col) {
            *a += c * xj;
        }
    }
    for (yi, a) in y.iter_mut().zip(acc) {
        *yi += a;
    }
}

/// A matrix block given by its entries, and its used width.
pub(super) type Block<'f> = (&'f dyn Fn(usize, usize) -> f64, usize);

/// Rows of blocks laid side by side, each block packed to its used width:
/// row i of the result is [b₀(i, 0..w₀), b₁(i, 0..w₁), …].
pub(super) fn side_by_side<const C: usize, const R: usize>(
    rows: usize,
    blocks: &[Block<'_>],
) -> [[f64; C]; R] {
    let mut out = [[0.0; C]; R];
    for (i, row) in out.iter_mut().enumerate().take(rows) {
        let mut at = 0;
        for (block, width) in blocks {
            for k in 0..*width {
                if let Some(slot) = row.get_mut(at + k) {
                    *slot = block(i, k);
                }
            }
            at += width;
        }
    }
    out
}

/// Concatenates slices into a fixed-size vector (the layout of
/// [`side_by_side`]); returns it with its used length.
pub(super) fn stacked<const C: usize>(parts: &[&[f64]]) -> ([f64; C], usize) {
    let mut out = [0.0; C];
    let mut at = 0;
    for part in parts {
        for v in part.iter() {
            if let Some(slot) = out.get_mut(at) {
                *slot = *v;
            }
            at += 1;
        }
    }
    (out, at.min(C))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing, clippy::unwrap_used)]
    use super::*;
    const MAX_N: usize = super::super::MAX_FREE_DOFS;

    /// Regression (named after the bug of an earlier row-wise kernel, which
    /// dropped the tail of a vector shorter than the fixed row): the column
    /// product uses every entry of a short vector, and rows past the used
    /// ones stay zero.
    #[test]
    fn columns_mul_add_uses_every_entry_of_a_short_vector() {
        let mut cols = [[0.0; MAX_N]; 2 * MAX_N];
        for (j, col) in cols.iter_mut().enumerate() {
            for (i, v) in col.iter_mut().enumerate().take(3) {
                *v = (i * 100 + j) as f64;
            }
        }
        for n in [1, 3, 4, 5, 7, 15, 30] {
            let x: std::vec::Vec<f64> = (0..n).map(|j| 1.0 + j as f64).collect();
            let mut y = [0.5; MAX_N];
            columns_mul_add(&cols, &x, &mut y);
            for i in 0..3 {
                let direct: f64 = 0.5 + (0..n).map(|j| cols[j][i] * x[j]).sum::<f64>();
                assert_eq!(y[i], direct, "n = {n}, row {i}");
            }
            assert!(y[3..].iter().all(|v| *v == 0.5));
        }
    }
}

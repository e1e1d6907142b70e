//! Anderson acceleration of the coupled step's fixed point d = G(d), where
//! G(d) is the deck's response to the wheelset load the trial d produces.
//!
//! Plain iteration converges when the wheelsets' inertia is small against
//! the deck's (the FE deck: a contraction of ~0.01), but not when the deck
//! answers a load with a large static flexibility (the modal deck with the
//! mode-acceleration correction: a0·m_w times the residual flexibility is
//! ≫ 1). The map is affine, and Anderson's least-squares mixing of the last
//! m residuals r = G(d) − d is then a GMRES in disguise (Walker & Ni 2011):
//!   γ = argmin ‖r_k − ΔR γ‖,  d_k+1 = G(d_k) − ΔG γ.

use std::collections::VecDeque;

use nalgebra::{DMatrix, DVector};

/// The mixing history.
#[derive(Clone, Debug)]
pub struct Anderson {
    depth: usize,
    dg: VecDeque<DVector<f64>>,
    dr: VecDeque<DVector<f64>>,
    last: Option<(DVector<f64>, DVector<f64>)>,
}

impl Anderson {
    /// Keeps the last `depth` differences.
    pub fn new(depth: usize) -> Self {
        Self {
            depth,
            dg: VecDeque::new(),
            dr: VecDeque::new(),
            last: None,
        }
    }

    /// The next iterate from the trial `x` and its image `g` = G(x).
    pub fn next(&mut self, x: &[f64], g: &[f64]) -> Vec<f64> {
        let g = DVector::from_column_slice(g);
        let r = &g - DVector::from_column_slice(x);
        if let Some((g0, r0)) = self.last.take() {
            self.dg.push_back(&g - g0);
            self.dr.push_back(&r - r0);
            if self.dg.len() > self.depth {
                self.dg.pop_front();
                self.dr.pop_front();
            }
        }
        self.last = Some((g.clone(), r.clone()));
        if self.dr.is_empty() {
            return g.as_slice().to_vec();
        }
        let dr = DMatrix::from_columns(self.dr.make_contiguous());
        let dg = DMatrix::from_columns(self.dg.make_contiguous());
        match dr
            .svd(true, true)
            .solve(&r, 1e-12 * r.norm().max(f64::MIN_POSITIVE))
        {
            Ok(gamma) => (g - dg * gamma).as_slice().to_vec(),
            Err(_) => g.as_slice().to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On an affine map whose plain iteration diverges (spectral radius 5),
    /// the accelerated iteration reaches the fixed point.
    #[test]
    fn converges_where_plain_iteration_diverges() {
        let a = DMatrix::from_row_slice(3, 3, &[-5.0, 1.0, 0.0, 0.5, -2.0, 0.3, 0.0, 0.2, -3.0]);
        let b = DVector::from_column_slice(&[1.0, 2.0, 3.0]);
        let exact = (DMatrix::identity(3, 3) - &a).lu().solve(&b).unwrap();
        let mut x = vec![0.0; 3];
        let mut acc = Anderson::new(5);
        for _ in 0..12 {
            let g = &a * DVector::from_column_slice(&x) + &b;
            x = acc.next(&x, g.as_slice());
        }
        let err = (DVector::from_column_slice(&x) - exact).norm();
        assert!(err < 1e-10, "{err}");
    }
}

//! The inverse DFT of the spectral representation of random profiles and
//! stochastic records, and of the Fourier amplitude spectrum, by rustfft.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// Σ_k x_k e^{+i2πjk/N} for every j, in place (the inverse DFT without the
/// 1/N factor). `re.len()` must equal `im.len()` and be a power of two (the
/// callers pad to one); otherwise nothing is done and `false` is returned.
pub fn inverse_dft_unscaled(re: &mut [f64], im: &mut [f64]) -> bool {
    let n = re.len();
    if n != im.len() || !n.is_power_of_two() {
        return false;
    }
    let mut buffer: Vec<Complex<f64>> = re
        .iter()
        .zip(im.iter())
        .map(|(&r, &i)| Complex::new(r, i))
        .collect();
    FftPlanner::new().plan_fft_inverse(n).process(&mut buffer);
    for ((r, i), z) in re.iter_mut().zip(im.iter_mut()).zip(&buffer) {
        (*r, *i) = (z.re, z.im);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Against the direct sum on a random complex vector.
    #[test]
    fn matches_the_direct_sum() {
        let n = 64;
        let re0: Vec<f64> = (0..n).map(|i| ((i * 7 + 3) % 11) as f64 - 5.0).collect();
        let im0: Vec<f64> = (0..n).map(|i| ((i * 5 + 1) % 13) as f64 - 6.0).collect();
        let (mut re, mut im) = (re0.clone(), im0.clone());
        assert!(inverse_dft_unscaled(&mut re, &mut im));
        for j in 0..n {
            let (mut sr, mut si) = (0.0, 0.0);
            for k in 0..n {
                let (s, c) = (2.0 * PI * (j * k) as f64 / n as f64).sin_cos();
                sr += re0[k] * c - im0[k] * s;
                si += re0[k] * s + im0[k] * c;
            }
            assert!((sr - re[j]).abs() < 1e-10 && (si - im[j]).abs() < 1e-10);
        }
        assert!(!inverse_dft_unscaled(&mut [0.0; 3], &mut [0.0; 3]));
    }
}

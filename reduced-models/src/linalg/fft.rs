//! In-place radix-2 FFT (iterative Cooley–Tukey) for the spectral
//! representation of random profiles.

use std::f64::consts::PI;

/// Σ_k x_k e^{+i2πjk/N} for every j, in place (the inverse DFT without the
/// 1/N factor). `re.len()` must equal `im.len()` and be a power of two;
/// otherwise nothing is done and `false` is returned.
pub fn inverse_dft_unscaled(re: &mut [f64], im: &mut [f64]) -> bool {
    let n = re.len();
    if n != im.len() || !n.is_power_of_two() {
        return false;
    }
    // Bit-reversal permutation.
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let angle = 2.0 * PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (angle * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let (br, bi) = (re[b] * c - im[b] * s, re[b] * s + im[b] * c);
                re[b] = re[a] - br;
                im[b] = im[a] - bi;
                re[a] += br;
                im[a] += bi;
            }
        }
        len <<= 1;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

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

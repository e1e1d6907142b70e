//! Velocity and displacement of a piecewise-linear acceleration, from rest.
//!
//! Over a step of length h with a going linearly from a₀ to a₁:
//!   v₁ = v₀ + h (a₀ + a₁)/2,
//!   d₁ = d₀ + h v₀ + h² (a₀/3 + a₁/6),
//! exact for that acceleration (the trapezoidal rule for v, and d integrated
//! with the same linear a, not a second trapezoid).

use super::Accelerogram;

/// Velocity \[m/s\] and displacement \[m\] at every sample, zero at t = 0.
pub fn velocity_displacement(a: &Accelerogram) -> (Vec<f64>, Vec<f64>) {
    let h = a.dt();
    let n = a.values().len();
    let (mut v, mut d) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let (mut vi, mut di) = (0.0, 0.0);
    v.push(vi);
    d.push(di);
    for w in a.values().windows(2) {
        let (a0, a1) = (w[0], w[1]);
        di += h * vi + h * h * (a0 / 3.0 + a1 / 6.0);
        vi += 0.5 * h * (a0 + a1);
        v.push(vi);
        d.push(di);
    }
    (v, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A piecewise-linear (here: linear) acceleration is integrated exactly:
    /// a = c t gives v = c t²/2, d = c t³/6 to round-off.
    #[test]
    fn linear_acceleration_is_integrated_exactly() {
        let (h, c) = (0.01, 3.0);
        let a = Accelerogram::new(h, (0..501).map(|i| c * i as f64 * h).collect()).unwrap();
        let (v, d) = velocity_displacement(&a);
        let t = 5.0;
        assert!((v[500] - c * t * t / 2.0).abs() < 1e-12 * c * t * t);
        assert!((d[500] - c * t * t * t / 6.0).abs() < 1e-12 * c * t * t * t);
    }
}

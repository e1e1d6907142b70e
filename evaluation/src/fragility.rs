//! Log-normal fragility curves by maximum likelihood.
//!
//! P(exceed | IM = x) = Φ((ln x − ln θ) / β), θ the median \[IM's unit\],
//! β the log-standard deviation. Written as a probit regression,
//! P = Φ(a + b ln x) with b = 1/β and a = −ln θ / β, the log-likelihood
//! Σ wᵢ [yᵢ ln P(xᵢ) + (1 − yᵢ) ln(1 − P(xᵢ))] is concave in (a, b), so
//! Fisher scoring from (0, 1) converges to the unique maximum when one
//! exists (each step halved until the likelihood rises: the plain step
//! overshoots from a poor start). It does not exist when the outcomes are separated (every
//! exceedance at a larger IM than every non-exceedance, or all outcomes
//! alike): then no finite β fits, and the fit says so.

/// A fitted curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragility {
    /// Median θ \[the IM's unit\].
    pub median: f64,
    /// Log-standard deviation β.
    pub beta: f64,
}

/// Why no curve was fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoFit {
    /// Every outcome is the same (all exceed, or none does).
    AllAlike,
    /// The outcomes are separated by the IM: β → 0.
    Separated,
}

impl NoFit {
    /// The reason in words.
    pub fn reason(&self) -> &'static str {
        match self {
            Self::AllAlike => "every case alike: no curve to fit",
            Self::Separated => "outcomes separated by the IM: the likelihood has no finite maximum",
        }
    }
}

impl Fragility {
    /// P(exceed | IM = x) = Φ((ln x − ln θ)/β).
    pub fn probability(&self, x: f64) -> f64 {
        phi_cdf((x / self.median).ln() / self.beta)
    }
}

/// Φ(z).
fn phi_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / core::f64::consts::SQRT_2)
}

/// φ(z).
fn phi_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * core::f64::consts::PI).sqrt()
}

/// Fits (x, y, w): IM x > 0, outcome y ∈ \[0, 1\] (a fraction of cases when
/// w counts several), weight w > 0. Points with x ≤ 0 are left out.
pub fn fit(points: &[(f64, f64, f64)]) -> Result<Fragility, NoFit> {
    let pts: Vec<(f64, f64, f64)> = points
        .iter()
        .filter(|(x, _, w)| *x > 0.0 && *w > 0.0)
        .map(|&(x, y, w)| (x.ln(), y, w))
        .collect();
    let total: f64 = pts.iter().map(|p| p.2).sum();
    let exceed: f64 = pts.iter().map(|p| p.1 * p.2).sum();
    if pts.is_empty() || exceed <= 0.0 || exceed >= total {
        return Err(NoFit::AllAlike);
    }
    let log_likelihood = |a: f64, b: f64| -> f64 {
        pts.iter()
            .map(|&(u, y, w)| {
                let p = phi_cdf(a + b * u).clamp(1e-300, 1.0 - 1e-16);
                w * (y * p.ln() + (1.0 - y) * (1.0 - p).ln())
            })
            .sum()
    };
    let (mut a, mut b) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let (mut g, mut info) = ([0.0f64; 2], [[0.0f64; 2]; 2]);
        for &(u, y, w) in &pts {
            let eta = a + b * u;
            let p = phi_cdf(eta).clamp(1e-300, 1.0 - 1e-16);
            let d = phi_pdf(eta);
            let s = w * (y - p) * d / (p * (1.0 - p));
            let f = w * d * d / (p * (1.0 - p));
            g[0] += s;
            g[1] += s * u;
            info[0][0] += f;
            info[0][1] += f * u;
            info[1][1] += f * u * u;
        }
        let det = info[0][0] * info[1][1] - info[0][1] * info[0][1];
        if !(det.is_finite() && det > 0.0) {
            return Err(NoFit::Separated);
        }
        let (mut da, mut db) = (
            (info[1][1] * g[0] - info[0][1] * g[1]) / det,
            (info[0][0] * g[1] - info[0][1] * g[0]) / det,
        );
        let here = log_likelihood(a, b);
        while log_likelihood(a + da, b + db) < here && (da.abs() + db.abs()) > 1e-14 {
            da *= 0.5;
            db *= 0.5;
        }
        a += da;
        b += db;
        // β below 1e-3 (the IM known to 0.1 %) is a step, not a curve.
        if !(a.is_finite() && b.is_finite()) || b > 1e3 {
            return Err(NoFit::Separated);
        }
        if da.abs() < 1e-12 && db.abs() < 1e-12 {
            return if b > 0.0 {
                Ok(Fragility {
                    median: (-a / b).exp(),
                    beta: 1.0 / b,
                })
            } else {
                // A falling curve: exceedances at the lower IM.
                Err(NoFit::Separated)
            };
        }
    }
    Err(NoFit::Separated)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// When each level's observed fraction is the model's probability, the
    /// likelihood's maximum is the model itself (the score vanishes there
    /// and the maximum is unique): the fit returns θ and β to 1e-9.
    #[test]
    fn fit_recovers_the_curve_its_data_follow() {
        let (theta, beta) = (0.3, 0.45);
        let points: Vec<(f64, f64, f64)> = [0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.9]
            .iter()
            .map(|&x: &f64| (x, phi_cdf((x / theta).ln() / beta), 44.0))
            .collect();
        let f = fit(&points).unwrap_or_else(|e| panic!("{}", e.reason()));
        assert!((f.median - theta).abs() < 1e-9, "{f:?}");
        assert!((f.beta - beta).abs() < 1e-9, "{f:?}");
    }

    /// All alike and separated outcomes are named, not fitted.
    #[test]
    fn degenerate_outcomes_are_named() {
        assert_eq!(
            fit(&[(0.1, 0.0, 1.0), (0.2, 0.0, 1.0)]),
            Err(NoFit::AllAlike)
        );
        assert_eq!(
            fit(&[
                (0.1, 0.0, 1.0),
                (0.2, 0.0, 1.0),
                (0.3, 1.0, 1.0),
                (0.4, 1.0, 1.0)
            ]),
            Err(NoFit::Separated)
        );
        // Overlapping outcomes fit.
        assert!(fit(&[
            (0.1, 0.0, 1.0),
            (0.2, 1.0, 1.0),
            (0.3, 0.0, 1.0),
            (0.4, 1.0, 1.0)
        ])
        .is_ok());
    }
}

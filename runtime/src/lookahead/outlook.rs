//! What an ensemble says about each action, and the action it recommends.
//!
//! For each action the ensemble gives, per indicator (the six
//! instantaneous values and the five standard forms, the core's
//! `LIMIT_NAMES` order), the fraction of members whose peak within the
//! horizon reaches the limit, and the median and 90 % quantile of the peak
//! (nearest rank). A member is *dangerous* for an action when any of the
//! wheel–rail safety indicators of the form the limits decide on reaches
//! its limit (`Limits::exceeded_by`); the car-body accelerations are
//! comfort limits and are reported, not decided on.
//!
//! A fraction of a few members is not a probability to decide on: "P ≤ 1 %"
//! read as "0 of 8" would continue half the time when the true risk is 8 %.
//! The rules therefore carry the sampling uncertainty of k dangerous
//! members in n:
//! - the risk rule compares the one-sided 95 % Clopper–Pearson upper bound
//!   on the rate (1 − 0.05^(1/n) after none in n) with the accepted risk;
//! - the cost rule weighs the Jeffreys posterior mean (k + ½)/(n + 1).
//!
//! Actions whose members' peaks are all equal within the horizon (a
//! Caution whose slow-down outlasts it is a service brake) are one action,
//! the stronger; when no action meets the risk rule the rule takes the
//! action of least risk (not blindly the strongest), the most protective
//! of equal risks.

use railquake_core::engine::TrainAction;
use railquake_core::package::{Limits, LIMIT_COUNT};

/// The actions, mildest first.
pub const ACTIONS: [TrainAction; 4] = TrainAction::ALL;

/// How the recommended action is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DecisionRule {
    /// The mildest action whose 95 % upper bound on the probability of
    /// any safety exceedance is at most `max_probability`; when none is,
    /// the action of least bound, the stronger of equals (nothing shown
    /// safe: protect).
    Risk {
        /// Accepted probability (default 0.01).
        max_probability: f64,
    },
    /// The action of least expected cost: an exceedance costs 1; a stop
    /// (ServiceBrake, EmergencyBrake) that continuing would not have needed
    /// costs `stop_cost`, a Caution `caution_cost`, each times the
    /// probability that continuing is safe.
    Cost {
        /// Cost of an unneeded stop over the cost of an exceedance.
        stop_cost: f64,
        /// Cost of an unneeded Caution over the cost of an exceedance.
        caution_cost: f64,
    },
}

impl Default for DecisionRule {
    fn default() -> Self {
        Self::Risk {
            max_probability: 0.01,
        }
    }
}

impl DecisionRule {
    /// Values finite and not negative; a probability at most 1.
    pub fn is_valid(&self) -> bool {
        match *self {
            Self::Risk { max_probability } => (0.0..=1.0).contains(&max_probability),
            Self::Cost {
                stop_cost,
                caution_cost,
            } => {
                stop_cost.is_finite()
                    && stop_cost >= 0.0
                    && caution_cost.is_finite()
                    && caution_cost >= 0.0
            }
        }
    }
}

/// What the ensemble predicts for one action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionOutlook {
    /// The action.
    pub action: TrainAction,
    /// Fraction of members whose peak reaches each limit.
    pub p_exceed: [f64; LIMIT_COUNT],
    /// Fraction of members with any safety exceedance.
    pub p_danger: f64,
    /// Members with a safety exceedance.
    pub dangerous: usize,
    /// Members.
    pub members: usize,
    /// Median peak of each indicator.
    pub median: [f64; LIMIT_COUNT],
    /// 90 % quantile of each indicator's peak.
    pub p90: [f64; LIMIT_COUNT],
}

/// The q-quantile of `v` by nearest rank (`v` not empty).
fn nearest_rank(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let rank = (q * v.len() as f64).ceil().max(1.0) as usize;
    v[rank.min(v.len()) - 1]
}

impl ActionOutlook {
    /// The statistics of `peaks` (one row per member) against `limits`;
    /// `None` without members.
    pub fn of(action: TrainAction, peaks: &[[f64; LIMIT_COUNT]], limits: &Limits) -> Option<Self> {
        if peaks.is_empty() {
            return None;
        }
        let n = peaks.len() as f64;
        let values = limits.all_values();
        let exceeds = |p: &[f64; LIMIT_COUNT], i: usize| p[i] >= values[i];
        let p_exceed =
            core::array::from_fn(|i| peaks.iter().filter(|p| exceeds(p, i)).count() as f64 / n);
        let danger = peaks.iter().filter(|p| limits.exceeded_by(p)).count();
        let mut column = vec![0.0; peaks.len()];
        let mut quantile = |i: usize, q: f64| {
            for (c, p) in column.iter_mut().zip(peaks) {
                *c = p[i];
            }
            nearest_rank(&mut column, q)
        };
        let median = core::array::from_fn(|i| quantile(i, 0.5));
        let p90 = core::array::from_fn(|i| quantile(i, 0.9));
        Some(Self {
            action,
            p_exceed,
            p_danger: danger as f64 / n,
            dangerous: danger,
            members: peaks.len(),
            median,
            p90,
        })
    }

    /// The one-sided 95 % upper bound on the danger rate.
    pub fn p_upper(&self) -> f64 {
        upper_bound(self.dangerous, self.members, 0.05)
    }

    /// The Jeffreys posterior mean of the danger rate, (k + ½)/(n + 1).
    pub fn p_mean(&self) -> f64 {
        (self.dangerous as f64 + 0.5) / (self.members as f64 + 1.0)
    }
}

/// P(X ≤ k) for X binomial(n, p), summed in logarithms (the first term,
/// (1 − p)ⁿ, underflows for large n at high p).
fn binomial_cdf(k: usize, n: usize, p: f64) -> f64 {
    if p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return if k >= n { 1.0 } else { 0.0 };
    }
    let ln_ratio = (p / (1.0 - p)).ln();
    let mut ln_term = n as f64 * (-p).ln_1p();
    let mut ln_terms = Vec::with_capacity(k.min(n) + 1);
    ln_terms.push(ln_term);
    for j in 0..k.min(n) {
        ln_term += ((n - j) as f64 / (j + 1) as f64).ln() + ln_ratio;
        ln_terms.push(ln_term);
    }
    let top = ln_terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let sum: f64 = ln_terms.iter().map(|l| (l - top).exp()).sum();
    (top + sum.ln()).exp().min(1.0)
}

/// The Clopper–Pearson one-sided upper bound on a rate after `k` in `n`
/// at level `alpha`: the p with P(X ≤ k | n, p) = alpha (1 when k = n; 1
/// without trials), by bisection to 1e-12.
pub fn upper_bound(k: usize, n: usize, alpha: f64) -> f64 {
    if n == 0 || k >= n {
        return 1.0;
    }
    let (mut lo, mut hi) = (k as f64 / n as f64, 1.0f64);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if binomial_cdf(k, n, mid) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Which action each action is the same run as (its own index when
/// distinct): equal peaks of every indicator in every member. An action
/// whose peaks equal Continue's is Continue (it changed nothing);
/// otherwise the stronger names both (a Caution whose slow-down outlasts
/// the horizon is a service brake).
pub fn same_runs(peaks: &[Vec<[f64; LIMIT_COUNT]>; 4]) -> [usize; 4] {
    let mut same = [0, 1, 2, 3];
    let equal = |a: usize, b: usize| !peaks[a].is_empty() && peaks[a] == peaks[b];
    for (k, s) in same.iter_mut().enumerate().skip(1) {
        if equal(k, 0) {
            *s = 0;
        }
    }
    for k in (1..3).rev() {
        if same[k] == k {
            if let Some(j) = (k + 1..4).find(|&j| same[j] != 0 && equal(k, j)) {
                same[k] = same[j];
            }
        }
    }
    same
}

/// The recommended action of four outlooks (in [`ACTIONS`] order), among
/// the distinct actions of `same` (see [`same_runs`]).
pub fn recommend(
    outlooks: &[ActionOutlook; 4],
    same: [usize; 4],
    rule: &DecisionRule,
) -> TrainAction {
    let distinct: Vec<&ActionOutlook> = outlooks
        .iter()
        .enumerate()
        .filter(|(k, _)| same[*k] == *k)
        .map(|(_, o)| o)
        .collect();
    // The least value; of equals the mildest, or with `stronger` the
    // strongest.
    let least = |value: &dyn Fn(&ActionOutlook) -> f64, stronger: bool| {
        distinct
            .iter()
            .fold(None::<(&ActionOutlook, f64)>, |best, o| match best {
                Some((_, v)) if v < value(o) || (v == value(o) && !stronger) => best,
                _ => Some((o, value(o))),
            })
            .map_or(TrainAction::EmergencyBrake, |(o, _)| o.action)
    };
    match *rule {
        // Nothing shown safe: the least risk, and of equal risks the most
        // protective (16 of 16 members dangerous whatever is done is no
        // reason to continue).
        DecisionRule::Risk { max_probability } => distinct
            .iter()
            .find(|o| o.p_upper() <= max_probability)
            .map_or_else(|| least(&ActionOutlook::p_upper, true), |o| o.action),
        DecisionRule::Cost {
            stop_cost,
            caution_cost,
        } => {
            let safe_if_continuing = 1.0 - outlooks[0].p_mean();
            least(
                &|o: &ActionOutlook| {
                    let unneeded = match o.action {
                        TrainAction::Continue => 0.0,
                        TrainAction::Caution => caution_cost,
                        TrainAction::ServiceBrake | TrainAction::EmergencyBrake => stop_cost,
                    };
                    o.p_mean() + unneeded * safe_if_continuing
                },
                false,
            )
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Outlooks of `n` members, `k[a]` of them dangerous for action a.
    fn outlooks(k: [usize; 4], n: usize) -> [ActionOutlook; 4] {
        core::array::from_fn(|a| {
            let p = k[a] as f64 / n as f64;
            let mut p_exceed = [0.0; LIMIT_COUNT];
            p_exceed[6] = p;
            ActionOutlook {
                action: ACTIONS[a],
                p_exceed,
                p_danger: p,
                dangerous: k[a],
                members: n,
                median: [0.0; LIMIT_COUNT],
                p90: [0.0; LIMIT_COUNT],
            }
        })
    }

    const DISTINCT: [usize; 4] = [0, 1, 2, 3];

    /// Fractions, medians and 90 % quantiles by hand on ten members; a
    /// car-body exceedance alone is no danger, nor is the instantaneous D
    /// when the standard forms decide.
    #[test]
    fn statistics_follow_their_definitions() {
        let limits = Limits::DEFAULT;
        let peaks: Vec<[f64; LIMIT_COUNT]> = (1..=10)
            .map(|k| {
                let d = 0.1 * k as f64;
                let mut p = [0.0; LIMIT_COUNT];
                (p[0], p[4], p[6]) = (1.0, 3.0, d);
                p
            })
            .collect();
        let o = ActionOutlook::of(TrainAction::Continue, &peaks, &limits).unwrap();
        // (Y/Q)2m = 0.8, 0.9, 1.0 reach 0.8 (0.8 within rounding: 0.1·8).
        let reaching = peaks.iter().filter(|p| p[6] >= 0.8).count() as f64 / 10.0;
        assert_eq!(o.p_exceed[6], reaching);
        assert_eq!(o.p_danger, reaching);
        assert_eq!((o.p_exceed[0], o.p_exceed[4]), (1.0, 1.0));
        assert!((o.median[6] - 0.5).abs() < 1e-12);
        assert!((o.p90[6] - 0.9).abs() < 1e-12);
        assert!(ActionOutlook::of(TrainAction::Continue, &[], &limits).is_none());
    }

    /// The risk rule takes the mildest action whose 95 % upper bound is
    /// within the risk, and the least-risk action when none is; the cost
    /// rule weighs an unneeded stop against the exceedance it avoids, on
    /// the Jeffreys means.
    #[test]
    fn rules_pick_the_expected_action() {
        let risk = DecisionRule::default();
        // 0 of 1000: the bound is 1 − 0.05^(1/1000) = 0.0030 ≤ 0.01.
        assert_eq!(
            recommend(&outlooks([0, 0, 0, 0], 1000), DISTINCT, &risk),
            TrainAction::Continue
        );
        assert_eq!(
            recommend(&outlooks([200, 50, 0, 0], 1000), DISTINCT, &risk),
            TrainAction::ServiceBrake
        );
        // None within the risk: the least risk, not the strongest.
        assert_eq!(
            recommend(&outlooks([5, 5, 2, 3], 10), DISTINCT, &risk),
            TrainAction::ServiceBrake
        );
        let cost = DecisionRule::Cost {
            stop_cost: 0.1,
            caution_cost: 0.02,
        };
        // Means 0.0504, 0.0405, 0.0005, 0.0005: continue 0.050; Caution
        // 0.0405 + 0.02·0.95 = 0.059; stop 0.0005 + 0.1·0.95 = 0.095.
        assert_eq!(
            recommend(&outlooks([50, 40, 0, 0], 1000), DISTINCT, &cost),
            TrainAction::Continue
        );
        // Continue 0.5; Caution 0.3 + 0.01; stop ≈ 0.05: the stop wins.
        assert_eq!(
            recommend(&outlooks([500, 300, 0, 0], 1000), DISTINCT, &cost),
            TrainAction::ServiceBrake
        );
        assert!(!DecisionRule::Risk {
            max_probability: 1.5
        }
        .is_valid());
    }

    /// Regression: with 8 members "P ≤ 1 %" meant "0 of 8", so the risk
    /// rule continued half the time at a true risk of 8 %. After none in
    /// 8 the 95 % bound is 1 − 0.05^(1/8) = 0.312 (the closed form): not
    /// within a 1 % risk, so 0 of 8 never reads as safe; the brakes,
    /// dangerous in 0 of 8 against continuing's 1 of 8, are the least risk,
    /// and of equal risks the rule takes the most protective.
    #[test]
    fn none_dangerous_in_eight_members_is_not_a_one_percent_risk() {
        let closed = 1.0 - 0.05f64.powf(1.0 / 8.0);
        assert!((upper_bound(0, 8, 0.05) - closed).abs() < 1e-9);
        let o = outlooks([0, 0, 0, 0], 8);
        assert!((o[0].p_upper() - closed).abs() < 1e-9);
        assert!(o[0].p_upper() > 0.01);
        assert_eq!(
            recommend(
                &outlooks([1, 1, 0, 0], 8),
                DISTINCT,
                &DecisionRule::default()
            ),
            TrainAction::EmergencyBrake
        );
        // Every action as dangerous as the others: protect, not continue.
        assert_eq!(
            recommend(
                &outlooks([16, 16, 16, 16], 16),
                DISTINCT,
                &DecisionRule::default()
            ),
            TrainAction::EmergencyBrake
        );
        assert_eq!(
            recommend(
                &outlooks([0, 0, 0, 0], 8),
                DISTINCT,
                &DecisionRule::default()
            ),
            TrainAction::EmergencyBrake
        );
        // Regression: the CDF's first term (1 − p)ⁿ underflowed at large n
        // and high p, and the bound came out low. After 990 of 1000 the
        // bound lies above the rate and meets its definition.
        let p = upper_bound(990, 1000, 0.05);
        assert!(
            p > 0.99 && (binomial_cdf(990, 1000, p) - 0.05).abs() < 1e-9,
            "{p}"
        );
        // The bound meets its definition at k > 0: P(X ≤ 3 | 20, p_u) = 0.05.
        let p = upper_bound(3, 20, 0.05);
        assert!((binomial_cdf(3, 20, p) - 0.05).abs() < 1e-9);
        assert!((o[0].p_mean() - 0.5 / 9.0).abs() < 1e-15);
    }

    /// Regression: at 300 km/h a Caution (to 160 km/h, 66 s away) is the
    /// same run as a service brake within the horizon, so the service
    /// brake was never chosen and a recommended Caution scored as a miss.
    /// The same run is one action, the stronger.
    #[test]
    fn an_action_whose_run_is_a_stronger_ones_is_that_action() {
        let row = |v: f64| {
            let mut p = [0.0; LIMIT_COUNT];
            p[6] = v;
            p
        };
        let peaks: [Vec<[f64; LIMIT_COUNT]>; 4] = [
            vec![row(0.9), row(0.85)],
            vec![row(0.5), row(0.4)],
            vec![row(0.5), row(0.4)],
            vec![row(0.3), row(0.2)],
        ];
        let same = same_runs(&peaks);
        assert_eq!(same, [0, 2, 2, 3]);
        // Caution would be the mildest within the risk; it is ServiceBrake.
        let o = outlooks([1000, 0, 0, 0], 1000);
        assert_eq!(
            recommend(&o, same, &DecisionRule::default()),
            TrainAction::ServiceBrake
        );
    }
}

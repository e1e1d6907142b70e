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

use railquake_core::engine::TrainAction;
use railquake_core::package::{Limits, LIMIT_COUNT};

/// The actions, mildest first.
pub const ACTIONS: [TrainAction; 4] = TrainAction::ALL;

/// How the recommended action is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DecisionRule {
    /// The mildest action whose estimated probability of any safety
    /// exceedance is at most `max_probability` (the most protective,
    /// EmergencyBrake, when none is).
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
            median,
            p90,
        })
    }
}

/// The recommended action of four outlooks (in [`ACTIONS`] order).
pub fn recommend(outlooks: &[ActionOutlook; 4], rule: &DecisionRule) -> TrainAction {
    match *rule {
        DecisionRule::Risk { max_probability } => outlooks
            .iter()
            .find(|o| o.p_danger <= max_probability)
            .map_or(TrainAction::EmergencyBrake, |o| o.action),
        DecisionRule::Cost {
            stop_cost,
            caution_cost,
        } => {
            let safe_if_continuing = 1.0 - outlooks[0].p_danger;
            let cost = |o: &ActionOutlook| {
                let unneeded = match o.action {
                    TrainAction::Continue => 0.0,
                    TrainAction::Caution => caution_cost,
                    TrainAction::ServiceBrake | TrainAction::EmergencyBrake => stop_cost,
                };
                o.p_danger + unneeded * safe_if_continuing
            };
            // The first (mildest) of equal costs wins.
            outlooks
                .iter()
                .fold(None::<(&ActionOutlook, f64)>, |best, o| match best {
                    Some((_, c)) if c <= cost(o) => best,
                    _ => Some((o, cost(o))),
                })
                .map_or(TrainAction::EmergencyBrake, |(o, _)| o.action)
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn outlooks(p: [f64; 4]) -> [ActionOutlook; 4] {
        core::array::from_fn(|k| {
            let mut p_exceed = [0.0; LIMIT_COUNT];
            p_exceed[6] = p[k];
            ActionOutlook {
                action: ACTIONS[k],
                p_exceed,
                p_danger: p[k],
                median: [0.0; LIMIT_COUNT],
                p90: [0.0; LIMIT_COUNT],
            }
        })
    }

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

    /// The risk rule takes the mildest action within the risk, and the
    /// emergency brake when none is; the cost rule weighs an unneeded stop
    /// against the exceedance it avoids.
    #[test]
    fn rules_pick_the_expected_action() {
        let risk = DecisionRule::default();
        assert_eq!(
            recommend(&outlooks([0.0, 0.0, 0.0, 0.0]), &risk),
            TrainAction::Continue
        );
        assert_eq!(
            recommend(&outlooks([0.2, 0.05, 0.0, 0.0]), &risk),
            TrainAction::ServiceBrake
        );
        assert_eq!(
            recommend(&outlooks([0.5, 0.5, 0.5, 0.3]), &risk),
            TrainAction::EmergencyBrake
        );
        let cost = DecisionRule::Cost {
            stop_cost: 0.1,
            caution_cost: 0.02,
        };
        // Continue 0.05; Caution 0.04 + 0.02·0.95 = 0.059; stop 0 + 0.1·0.95.
        assert_eq!(
            recommend(&outlooks([0.05, 0.04, 0.0, 0.0]), &cost),
            TrainAction::Continue
        );
        // Continue 0.5; Caution 0.3 + 0.01; stop 0.05: the stop wins.
        assert_eq!(
            recommend(&outlooks([0.5, 0.3, 0.0, 0.0]), &cost),
            TrainAction::ServiceBrake
        );
        assert!(!DecisionRule::Risk {
            max_probability: 1.5
        }
        .is_valid());
    }
}

//! Decision tables (docs/decision-tables.md): per action, fragility curves
//! fitted offline against a forecast's intensity measure, read here to give
//! each action's probability of a safety exceedance at once, and the action
//! of least expected cost.
//!
//! A bin covers a range of train speed, of the train head's position
//! relative to the bridge's start at the S arrival, and of the warning lead
//! (the S arrival's time after the decision). For action a it holds the
//! log-normal curve P(danger | IM = x, a) = Φ((ln x − ln θ_a)/β_a). A
//! forecast of the IM, ln IM ~ N(ln μ, σ²), gives the exceedance
//! probability
//!
//!   P_a = ∫ Φ((ln x − ln θ_a)/β_a) dN(ln x; ln μ, σ²)
//!       = Φ((ln μ − ln θ_a)/√(β_a² + σ²))
//!
//! (the sum of two independent normals). The decision minimises the
//! expected cost C_a = c(a) + c_x P_a, with c(Continue) = 0, c(Caution) the
//! cost of an unneeded slow-down, c(ServiceBrake) = c(EmergencyBrake) the
//! cost of an unneeded stop and c_x that of an exceedance (Minson et al.'s
//! cost-ratio treatment of alerts); or, under the risk rule, the least
//! disruptive action with P_a ≤ the accepted risk. When no action meets the
//! rule it takes the action of least P_a. Actions whose runs are the same
//! within the table's horizon (a Caution whose slow-down outlasts it is a
//! service brake) are one action: the table names the one they equal.
//!
//! Everything is validated in [`DecisionTable::new`]; the lookup and the
//! decision allocate nothing and cannot panic.

use heapless::Vec;

use crate::engine::{TrainAction, TrainState};
use crate::forecast::{Forecast, LogNormal};
use crate::package::ModelPackage;

/// Bins a table may hold.
pub const MAX_BINS: usize = 64;

/// Bytes of a bridge's or a train's name in a table.
pub const MAX_NAME: usize = 64;

/// The actions in the order of a bin's curves.
pub const ACTIONS: [TrainAction; 4] = TrainAction::ALL;

/// The intensity measure a table's curves are fitted against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measure {
    /// Peak ground acceleration of the horizontal vector \[m/s²\].
    Pga,
    /// Pseudo-spectral acceleration at a period \[s\], 5 % damping, of the
    /// component across the track \[m/s²\].
    Psa(f64),
}

/// The relative distance within which a forecast's PSA period is the
/// table's (periods are written to a few digits).
const PERIOD_MATCH: f64 = 1e-3;

impl Measure {
    /// The forecast's prediction of this measure: its PGA, or its PSA at
    /// this period (a period within 0.1 % of it).
    pub fn of_forecast(self, f: &Forecast) -> Result<LogNormal, TableError> {
        match self {
            Self::Pga => Ok(f.pga),
            Self::Psa(t) => f
                .psa
                .iter()
                .flatten()
                .find(|(period, _)| (period - t).abs() <= PERIOD_MATCH * t)
                .map(|(_, psa)| *psa)
                .ok_or(TableError::MeasureMissing { period: t }),
        }
    }
}

/// One log-normal curve P(danger | IM = x) = Φ((ln x − ln θ)/β).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curve {
    /// Median θ \[the measure's unit\].
    pub median: f64,
    /// Log-standard deviation β.
    pub beta: f64,
}

impl Curve {
    /// P(danger) under a forecast ln IM ~ N(ln μ, σ²):
    /// Φ((ln μ − ln θ)/√(β² + σ²)).
    pub fn probability(&self, forecast: LogNormal) -> f64 {
        let spread = libm::sqrt(self.beta * self.beta + forecast.sigma_ln * forecast.sigma_ln);
        normal_cdf(libm::log(forecast.median / self.median) / spread)
    }
}

/// Φ(z), the standard normal distribution function.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / core::f64::consts::SQRT_2)
}

/// A closed range \[lo, hi\] of one of a bin's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Span {
    fn covers(&self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }
}

/// One bin: where it applies and each action's curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bin {
    /// Train speed \[m/s\].
    pub speed: Span,
    /// The head's position relative to the bridge's start at the S
    /// arrival \[m\] (negative: before the bridge).
    pub position: Span,
    /// Warning lead: the S arrival's time after the decision \[s\].
    pub lead: Span,
    /// Each action's curve, in the order of [`ACTIONS`].
    pub curves: [Curve; 4],
    /// The action each is the same run as within the horizon (its own
    /// index when it is distinct), in the order of [`ACTIONS`].
    pub same_as: [u8; 4],
}

/// Whose table it is: the package it was built on and the train.
#[derive(Clone, Debug, PartialEq)]
pub struct TableIdentity {
    /// The bridge's name (the package's).
    pub bridge: heapless::String<MAX_NAME>,
    /// The train's name.
    pub train: heapless::String<MAX_NAME>,
    /// The package's CRC-32 (its trailer): another package, or the same
    /// bridge rebuilt, has another.
    pub package_crc: u32,
}

impl TableIdentity {
    /// The identity of a table for `bridge` and `train` on the package of
    /// CRC `package_crc`.
    pub fn new(bridge: &str, train: &str, package_crc: u32) -> Result<Self, TableError> {
        let name = |s: &str| heapless::String::try_from(s).map_err(|_| TableError::NameTooLong);
        Ok(Self {
            bridge: name(bridge)?,
            train: name(train)?,
            package_crc,
        })
    }
}

/// Why a table was refused, or gives no answer for a train.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TableError {
    /// No bins, or more than [`MAX_BINS`].
    BinCount(usize),
    /// A name longer than [`MAX_NAME`] bytes.
    NameTooLong,
    /// A PSA period that is not a positive number.
    Period(f64),
    /// A curve whose median or β is not a positive finite number.
    Curve {
        /// The bin.
        bin: usize,
        /// The action's index.
        action: usize,
    },
    /// A span that is not finite with lo ≤ hi.
    Span {
        /// The bin.
        bin: usize,
    },
    /// An action named the same as one that is not itself distinct, or
    /// outside the four.
    SameAs {
        /// The bin.
        bin: usize,
        /// The action's index.
        action: usize,
    },
    /// Built for another bridge.
    OtherBridge,
    /// Built for another train.
    OtherTrain,
    /// Built on another package (or an older build of this bridge).
    OtherPackage {
        /// The table's package CRC.
        table: u32,
        /// The package's.
        package: u32,
    },
    /// No bin covers the train's speed, position and lead.
    NotCovered,
    /// A forecast whose median is not positive or whose σ is negative.
    Forecast,
    /// The forecast does not give the PSA the table is fitted against.
    MeasureMissing {
        /// The table's period \[s\].
        period: f64,
    },
}

impl core::fmt::Display for TableError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BinCount(n) => write!(f, "{n} bins (1 to {MAX_BINS})"),
            Self::NameTooLong => write!(f, "a name longer than {MAX_NAME} bytes"),
            Self::Period(t) => write!(f, "PSA period {t} s is not positive"),
            Self::Curve { bin, action } => write!(
                f,
                "bin {bin}, action {action}: the curve's median and β must be positive numbers"
            ),
            Self::Span { bin } => write!(f, "bin {bin}: a span is not finite with lo ≤ hi"),
            Self::SameAs { bin, action } => write!(
                f,
                "bin {bin}, action {action}: it is named the same as an action that is not distinct"
            ),
            Self::OtherBridge => write!(f, "the table is for another bridge"),
            Self::OtherTrain => write!(f, "the table is for another train"),
            Self::OtherPackage { table, package } => write!(
                f,
                "the table was built on package {table:08x}, this is {package:08x} (another or a newer build)"
            ),
            Self::NotCovered => write!(
                f,
                "no bin covers the train's speed, position and lead"
            ),
            Self::Forecast => write!(f, "the forecast's median must be positive and σ ≥ 0"),
            Self::MeasureMissing { period } => write!(
                f,
                "the forecast gives no PSA({period} s), the table's measure"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for TableError {}

/// Where a train is when the decision is taken, in a table's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrainAtArrival {
    /// Its speed \[m/s\].
    pub speed: f64,
    /// Its head's position relative to the bridge's start at the S
    /// arrival \[m\].
    pub position: f64,
    /// The S arrival's time after now \[s\].
    pub lead: f64,
}

impl TrainAtArrival {
    /// Where a train in `state` (at its time `state.t`) will be at the S
    /// arrival `s_arrival` if it runs on at its speed: the table's bins are
    /// of trains not yet braked.
    pub fn of(state: TrainState, s_arrival: f64) -> Self {
        let lead = s_arrival - state.t;
        Self {
            speed: state.speed,
            position: state.s_head + state.speed * lead,
            lead,
        }
    }
}

/// The costs an action's expected cost is made of (any unit, the same for
/// all).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Costs {
    /// An unneeded Caution (a slow-down).
    pub caution: f64,
    /// An unneeded stop (service or emergency brake).
    pub stop: f64,
    /// A safety exceedance.
    pub exceedance: f64,
}

impl Costs {
    /// A stop costs 1 and an exceedance `ratio` stops; a Caution a quarter
    /// of a stop.
    pub fn ratio(ratio: f64) -> Self {
        Self {
            caution: 0.25,
            stop: 1.0,
            exceedance: ratio,
        }
    }

    /// What taking action `action` (its index in [`ACTIONS`]) costs when
    /// it was not needed: nothing to continue, a Caution's or a stop's.
    pub fn of(&self, action: usize) -> f64 {
        match action {
            0 => 0.0,
            1 => self.caution,
            _ => self.stop,
        }
    }

    /// The expected cost of action `action` whose P(danger) is `p`.
    pub fn expected(&self, action: usize, p: f64) -> f64 {
        self.of(action) + self.exceedance * p
    }
}

/// How the action is chosen from the probabilities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// The action of least expected cost.
    LeastCost(Costs),
    /// The least disruptive action whose P is at most this.
    Risk(f64),
}

/// A table's answer for one train.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableDecision {
    /// Each action's probability of a safety exceedance.
    pub p_danger: [f64; 4],
    /// The action taken.
    pub action: TrainAction,
    /// Each action's expected cost (least-cost rule; zeros under the risk
    /// rule).
    pub expected_cost: [f64; 4],
    /// No action met the risk rule: the least-risk one was taken.
    pub none_safe: bool,
}

/// A validated decision table.
#[derive(Clone, Debug, PartialEq)]
pub struct DecisionTable {
    identity: TableIdentity,
    measure: Measure,
    bins: Vec<Bin, MAX_BINS>,
}

impl DecisionTable {
    /// Validates a table: 1 to [`MAX_BINS`] bins, finite spans, positive
    /// finite curves, actions named the same only as distinct ones.
    pub fn new(
        identity: TableIdentity,
        measure: Measure,
        bins: &[Bin],
    ) -> Result<Self, TableError> {
        if let Measure::Psa(t) = measure {
            if !(t.is_finite() && t > 0.0) {
                return Err(TableError::Period(t));
            }
        }
        if bins.is_empty() || bins.len() > MAX_BINS {
            return Err(TableError::BinCount(bins.len()));
        }
        for (bin, b) in bins.iter().enumerate() {
            let spans = [b.speed, b.position, b.lead];
            if !spans
                .iter()
                .all(|s| s.lo.is_finite() && s.hi.is_finite() && s.lo <= s.hi)
            {
                return Err(TableError::Span { bin });
            }
            for (action, (c, same)) in b.curves.iter().zip(b.same_as).enumerate() {
                let ok = |v: f64| v.is_finite() && v > 0.0;
                if !(ok(c.median) && ok(c.beta)) {
                    return Err(TableError::Curve { bin, action });
                }
                let target = usize::from(same);
                let distinct = b
                    .same_as
                    .get(target)
                    .is_some_and(|t| usize::from(*t) == target);
                if !distinct {
                    return Err(TableError::SameAs { bin, action });
                }
            }
        }
        let mut v = Vec::new();
        for b in bins {
            // Cannot fail: the count was checked against the capacity.
            let _ = v.push(*b);
        }
        Ok(Self {
            identity,
            measure,
            bins: v,
        })
    }

    /// Whose table it is.
    pub fn identity(&self) -> &TableIdentity {
        &self.identity
    }

    /// The measure its curves are fitted against.
    pub fn measure(&self) -> Measure {
        self.measure
    }

    /// Its bins.
    pub fn bins(&self) -> &[Bin] {
        &self.bins
    }

    /// Refuses the table for a package and train it was not built for.
    pub fn check_for(&self, pkg: &ModelPackage<'_>, train: &str) -> Result<(), TableError> {
        if self.identity.bridge.as_str() != pkg.provenance().bridge {
            return Err(TableError::OtherBridge);
        }
        if self.identity.train.as_str() != train {
            return Err(TableError::OtherTrain);
        }
        let package = package_crc(pkg);
        if self.identity.package_crc != package {
            return Err(TableError::OtherPackage {
                table: self.identity.package_crc,
                package,
            });
        }
        Ok(())
    }

    /// The bin covering a train (the first that does).
    pub fn bin_for(&self, at: TrainAtArrival) -> Result<&Bin, TableError> {
        self.bins
            .iter()
            .find(|b| {
                b.speed.covers(at.speed) && b.position.covers(at.position) && b.lead.covers(at.lead)
            })
            .ok_or(TableError::NotCovered)
    }

    /// Each action's P(danger) and the action `rule` takes, for a train
    /// and a forecast of the table's measure.
    pub fn decide(
        &self,
        at: TrainAtArrival,
        forecast: LogNormal,
        rule: Rule,
    ) -> Result<TableDecision, TableError> {
        if !(forecast.median.is_finite()
            && forecast.median > 0.0
            && forecast.sigma_ln.is_finite()
            && forecast.sigma_ln >= 0.0)
        {
            return Err(TableError::Forecast);
        }
        let bin = self.bin_for(at)?;
        let p_danger = bin.curves.map(|c| c.probability(forecast));
        Ok(choose(p_danger, bin.same_as, rule))
    }
}

impl DecisionTable {
    /// [`Self::decide`] for a train in `state` on a forecast: the train
    /// where it will be at the forecast's S arrival, the forecast's value
    /// of the table's measure.
    pub fn decide_on_forecast(
        &self,
        state: TrainState,
        forecast: &Forecast,
        rule: Rule,
    ) -> Result<TableDecision, TableError> {
        let im = self.measure.of_forecast(forecast)?;
        self.decide(TrainAtArrival::of(state, forecast.s_arrival), im, rule)
    }
}

/// The package's CRC-32, its last four bytes.
pub fn package_crc(pkg: &ModelPackage<'_>) -> u32 {
    let bytes = pkg.as_bytes();
    let n = bytes.len();
    match bytes.get(n.saturating_sub(4)..) {
        Some(&[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]),
        _ => 0,
    }
}

/// The distinct action of least value (the least disruptive of equals; a
/// NaN never wins); EmergencyBrake when no value is a number.
fn least(values: &[f64; 4], distinct: [bool; 4]) -> usize {
    let mut best: Option<(usize, f64)> = None;
    for (k, (v, d)) in values.iter().zip(distinct).enumerate() {
        if d && !v.is_nan() && best.is_none_or(|(_, b)| *v < b) {
            best = Some((k, *v));
        }
    }
    best.map_or(3, |(k, _)| k)
}

/// The action `rule` takes among the distinct actions (an action the same
/// as another stands for it: its P and cost are that action's).
pub fn choose(p_danger: [f64; 4], same_as: [u8; 4], rule: Rule) -> TableDecision {
    let mut distinct = [false; 4];
    for (k, (d, same)) in distinct.iter_mut().zip(same_as).enumerate() {
        *d = usize::from(same) == k;
    }
    let (chosen, expected_cost, none_safe) = match rule {
        Rule::LeastCost(costs) => {
            let mut cost = [0.0; 4];
            for (k, (c, p)) in cost.iter_mut().zip(p_danger).enumerate() {
                *c = costs.expected(k, p);
            }
            (least(&cost, distinct), cost, false)
        }
        Rule::Risk(max) => match (0..4).find(|k| {
            distinct.get(*k) == Some(&true) && p_danger.get(*k).is_some_and(|p| *p <= max)
        }) {
            Some(k) => (k, [0.0; 4], false),
            None => (least(&p_danger, distinct), [0.0; 4], true),
        },
    };
    TableDecision {
        p_danger,
        action: ACTIONS
            .get(chosen)
            .copied()
            .unwrap_or(TrainAction::EmergencyBrake),
        expected_cost,
        none_safe,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn identity() -> TableIdentity {
        TableIdentity::new("b", "t", 7).unwrap()
    }

    fn bin(curves: [Curve; 4], same_as: [u8; 4]) -> Bin {
        Bin {
            speed: Span { lo: 40.0, hi: 90.0 },
            position: Span {
                lo: -2000.0,
                hi: 500.0,
            },
            lead: Span { lo: 0.0, hi: 12.0 },
            curves,
            same_as,
        }
    }

    /// The closed form P = Φ((ln μ − ln θ)/√(β² + σ²)) against the
    /// integral of the curve over the forecast's log-normal density, by the
    /// trapezoid rule on ±10σ (its error is far below 1e-9 at 20 000
    /// intervals for these smooth integrands).
    #[test]
    fn the_forecast_probability_is_the_curve_integrated_over_the_forecast() {
        let c = Curve {
            median: 2.5,
            beta: 0.4,
        };
        for (mu, sigma) in [(1.0, 0.3), (2.5, 0.6), (6.0, 0.2), (0.5, 1.0)] {
            let f = LogNormal {
                median: mu,
                sigma_ln: sigma,
            };
            let n = 20_000;
            let (lo, hi) = (-10.0 * sigma, 10.0 * sigma);
            let h = (hi - lo) / n as f64;
            let integrand = |k: usize| {
                let z = lo + h * k as f64;
                let density = libm::exp(-0.5 * (z / sigma) * (z / sigma))
                    / (sigma * libm::sqrt(2.0 * core::f64::consts::PI));
                let x = mu * libm::exp(z);
                normal_cdf(libm::log(x / c.median) / c.beta) * density
            };
            let sum: f64 = (0..=n)
                .map(|k| if k == 0 || k == n { 0.5 } else { 1.0 } * integrand(k))
                .sum();
            assert!((c.probability(f) - sum * h).abs() < 1e-9, "{mu} {sigma}");
        }
        // σ = 0: the curve itself; at the median, one half.
        let at = |m| {
            c.probability(LogNormal {
                median: m,
                sigma_ln: 0.0,
            })
        };
        assert!((at(2.5) - 0.5).abs() < 1e-15);
    }

    /// Least cost: with a stop costing 1 and an exceedance 10, continuing
    /// (cost 10 P₀) wins while P₀ < (1 + 10 P₂)/10; the risk rule takes the
    /// least disruptive action within its risk; when none is, the least
    /// risk, never EmergencyBrake by default.
    #[test]
    fn the_decision_is_the_least_cost_or_the_least_disruptive_within_the_risk() {
        let d = choose(
            [0.05, 0.04, 0.01, 0.02],
            [0, 1, 2, 3],
            Rule::LeastCost(Costs::ratio(10.0)),
        );
        // Costs: 0.5, 0.65, 1.1, 1.2.
        assert_eq!(d.action, TrainAction::Continue);
        let d = choose(
            [0.3, 0.2, 0.01, 0.02],
            [0, 1, 2, 3],
            Rule::LeastCost(Costs::ratio(10.0)),
        );
        // Costs: 3, 2.25, 1.1, 1.2.
        assert_eq!(d.action, TrainAction::ServiceBrake);
        let d = choose([0.3, 0.2, 0.01, 0.02], [0, 1, 2, 3], Rule::Risk(0.05));
        assert_eq!((d.action, d.none_safe), (TrainAction::ServiceBrake, false));
        let d = choose([0.9, 0.8, 0.3, 0.5], [0, 1, 2, 3], Rule::Risk(0.05));
        assert_eq!((d.action, d.none_safe), (TrainAction::ServiceBrake, true));
    }

    /// A Caution that is the same run as ServiceBrake is never chosen as
    /// Caution: ServiceBrake stands for it.
    #[test]
    fn an_action_the_same_as_another_is_that_action() {
        let p = [0.3, 0.01, 0.01, 0.02];
        let d = choose(p, [0, 2, 2, 3], Rule::LeastCost(Costs::ratio(10.0)));
        assert_eq!(d.action, TrainAction::ServiceBrake);
        let d = choose(p, [0, 2, 2, 3], Rule::Risk(0.05));
        assert_eq!(d.action, TrainAction::ServiceBrake);
    }

    #[test]
    fn bad_tables_and_bad_lookups_are_refused_by_name() {
        let good = Curve {
            median: 2.0,
            beta: 0.5,
        };
        let mut curves = [good; 4];
        curves[2].beta = f64::NAN;
        assert_eq!(
            DecisionTable::new(identity(), Measure::Pga, &[bin(curves, [0, 1, 2, 3])]),
            Err(TableError::Curve { bin: 0, action: 2 })
        );
        curves[2].beta = 0.5;
        curves[1].median = 0.0;
        assert_eq!(
            DecisionTable::new(identity(), Measure::Pga, &[bin(curves, [0, 1, 2, 3])]),
            Err(TableError::Curve { bin: 0, action: 1 })
        );
        assert_eq!(
            DecisionTable::new(identity(), Measure::Pga, &[bin([good; 4], [0, 2, 1, 3])]),
            Err(TableError::SameAs { bin: 0, action: 1 })
        );
        assert_eq!(
            DecisionTable::new(
                identity(),
                Measure::Psa(-1.0),
                &[bin([good; 4], [0, 1, 2, 3])]
            ),
            Err(TableError::Period(-1.0))
        );
        assert_eq!(
            DecisionTable::new(identity(), Measure::Pga, &[]),
            Err(TableError::BinCount(0))
        );
        let t =
            DecisionTable::new(identity(), Measure::Pga, &[bin([good; 4], [0, 1, 2, 3])]).unwrap();
        let f = LogNormal {
            median: 2.0,
            sigma_ln: 0.3,
        };
        let rule = Rule::Risk(0.01);
        let at = TrainAtArrival {
            speed: 83.0,
            position: 0.0,
            lead: 5.0,
        };
        assert!(t.decide(at, f, rule).is_ok());
        let fast = TrainAtArrival { speed: 100.0, ..at };
        assert_eq!(t.decide(fast, f, rule), Err(TableError::NotCovered));
        let bad = LogNormal {
            median: 0.0,
            sigma_ln: 0.3,
        };
        assert_eq!(t.decide(at, bad, rule), Err(TableError::Forecast));
    }

    /// On a forecast the train is placed where it runs to by the S arrival
    /// (head + v·lead) and the forecast's PSA at the table's period is the
    /// measure; a forecast without that period is refused by name.
    #[test]
    fn a_forecast_is_read_at_the_tables_measure_and_the_trains_arrival() {
        let curve = Curve {
            median: 2.0,
            beta: 0.5,
        };
        let t = DecisionTable::new(
            identity(),
            Measure::Psa(0.75),
            &[bin([curve; 4], [0, 1, 2, 3])],
        )
        .unwrap();
        let state = TrainState {
            t: 10.0,
            s_head: -100.0,
            speed: 80.0,
            acceleration: 0.0,
        };
        let at = TrainAtArrival::of(state, 14.0);
        assert_eq!(
            at,
            TrainAtArrival {
                speed: 80.0,
                position: 220.0,
                lead: 4.0
            }
        );
        let psa = LogNormal {
            median: 3.0,
            sigma_ln: 0.6,
        };
        let mut f = Forecast {
            s_arrival: 14.0,
            pga: LogNormal {
                median: 1.0,
                sigma_ln: 0.3,
            },
            ..Forecast::default()
        };
        f.psa[1] = Some((0.7502, psa));
        let rule = Rule::Risk(0.01);
        assert_eq!(
            t.decide_on_forecast(state, &f, rule),
            t.decide(at, psa, rule)
        );
        f.psa[1] = Some((1.0, psa));
        assert_eq!(
            t.decide_on_forecast(state, &f, rule),
            Err(TableError::MeasureMissing { period: 0.75 })
        );
    }
}

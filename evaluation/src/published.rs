//! What the service publishes, evaluated in closed loop
//! (docs/decision-tables.md, "What is published"): each decider's braking
//! is applied in the engine at its own time, with the train's brake delay,
//! so each has its own braked truth.
//!
//! The deciders:
//! - **published**: the decision service's own predictive join (the
//!   runtime's `Predictive`, the same code): the forecast at t_d answered by
//!   the decision table fitted on the *other* records (record-wise
//!   cross-validation), its level held to the end of the strong motion,
//!   the published level the higher of it and the reactive level, a table
//!   that cannot answer degrading the advisory to at least Caution (the
//!   service here has no look-ahead to fall back on);
//! - **table**: the same join without the reactive level;
//! - **reactive**: the engine's advisory on the present response;
//! - **40 gal** and **SI 18 kine**: the legacy triggers, each an
//!   EmergencyBrake when it fires (a power cut).
//!
//! A decider acts when its level rises: Caution slows to the train's
//! Caution speed, ServiceBrake and EmergencyBrake brake (the train's
//! `Brakes::command`), each applied at once in the engine.

use railquake_core::advisory::{Advisory, Level};
use railquake_core::decision_table::{Costs, Measure};
use railquake_core::engine::TrainAction;
use railquake_core::forecast::Forecast;
use railquake_core::package::{Limits, LIMIT_COUNT};
use railquake_core::records::Sample;
use railquake_runtime::lookahead::LookaheadConfig;
use railquake_runtime::predictive::{Answer, Predictive, TableSetup};

use serde_json::{json, Value};

use crate::campaign_summary::median;
use crate::decision_table::{forecast_of, TableCase};
use crate::predict::{case_forecast, Case, Shared};
use crate::record::{horizontal_peak, lateral_psa, record_measures};
use crate::scenario::Scenario;

/// The deciders, in the order of [`PublishedCase::fixed`] after the two
/// forecast deciders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decider {
    /// The service's published level (table joined with reactive).
    Published,
    /// The table's level alone.
    Table,
    /// The reactive advisory alone.
    Reactive,
    /// The legacy 40 gal PGA trigger.
    Pga40,
    /// The legacy SI 18 kine trigger.
    Si18,
}

impl Decider {
    /// Every decider.
    pub const ALL: [Decider; 5] = [
        Self::Published,
        Self::Table,
        Self::Reactive,
        Self::Pga40,
        Self::Si18,
    ];

    /// Its name in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Published => "published",
            Self::Table => "table",
            Self::Reactive => "reactive",
            Self::Pga40 => "40 gal",
            Self::Si18 => "SI 18 kine",
        }
    }
}

/// A decider's run with its own braking.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Braked {
    /// When it first acted \[s\] (none: it never did).
    pub acted_s: Option<f64>,
    /// The strongest level it acted on.
    pub strongest: Level,
    /// Its peaks from the start of the record.
    pub peaks: [f64; LIMIT_COUNT],
    /// Whether they reach a safety limit of the deciding form.
    pub danger: bool,
    /// Whether the table could not answer its forecast (no bin covers
    /// the train, or the forecast lacks the measure): the advisory was
    /// degraded to at least Caution instead.
    pub table_missed: bool,
    /// The table's answer to the forecast, for a forecast decider.
    pub answer: Option<Answer>,
}

/// The forecast deciders at one lead and σ.
#[derive(Clone, Debug)]
pub struct PublishedAt {
    /// Warning lead \[s\].
    pub lead_s: f64,
    /// The forecast's σ_ln.
    pub sigma: f64,
    /// Whether some action taken at t_d stays safe in truth.
    pub avertable: bool,
    /// The published and the table-only runs.
    pub runs: [Braked; 2],
}

/// One case in closed loop.
#[derive(Clone, Debug)]
pub struct PublishedCase {
    /// The case's index (as the table cases').
    pub case: usize,
    /// The record's index.
    pub record: usize,
    /// The first 40 gal \[s\].
    pub t40_s: f64,
    /// The train continuing, never braked.
    pub continuing: Braked,
    /// Reactive, 40 gal and SI.
    pub fixed: [Braked; 3],
    /// Per lead and σ.
    pub at: Vec<PublishedAt>,
}

/// The level's action, applied when a decider reaches it.
fn action_of(level: Level) -> Option<TrainAction> {
    match level {
        Level::Clear => None,
        Level::Caution => Some(TrainAction::Caution),
        Level::ServiceBrake => Some(TrainAction::ServiceBrake),
        Level::EmergencyBrake => Some(TrainAction::EmergencyBrake),
    }
}

impl Shared<'_> {
    /// Runs `sc` with `decider` braking the train; a forecast decider gets
    /// `forecast` at its issue, answered by `table`.
    fn closed_loop(
        &self,
        sc: &Scenario,
        decider: Option<Decider>,
        forecast: Option<(&TableSetup, Forecast)>,
    ) -> anyhow::Result<Braked> {
        let mut engine = self.engine(sc)?;
        // No brakes: a forecast the table cannot answer is refused (the
        // service here has no look-ahead).
        let mut join = forecast.map(|(t, f)| {
            (
                Predictive::new(LookaheadConfig::default(), None, Some(Ok(t.clone()))),
                Some(f),
            )
        });
        let (mut strongest, mut acted_s, mut answer) = (Level::Clear, None, None);
        for &(t, a) in &sc.feed {
            if let Some((p, pending)) = &mut join {
                if let Some(f) = pending.take_if(|f| t >= f.issued) {
                    p.on_forecast(f, engine.train_state());
                    answer = p.status().1.copied();
                }
            }
            engine
                .push_ground(t, a)
                .map_err(|e| anyhow::anyhow!("sample at t = {t} s refused: {e}"))?;
            if let Some((p, _)) = &mut join {
                p.expire(t);
            }
            let predicted = |reactive: Advisory| {
                join.as_ref()
                    .map_or(reactive.level, |(p, _)| p.advisory(reactive).level)
            };
            let level = match decider {
                None => Level::Clear,
                Some(Decider::Published) => predicted(engine.advisory()),
                Some(Decider::Table) => predicted(Advisory::default()),
                Some(Decider::Reactive) => engine.advisory().level,
                Some(Decider::Pga40) if engine.triggers().pga() >= self.cfg.pga_trigger => {
                    Level::EmergencyBrake
                }
                Some(Decider::Si18) if engine.triggers().si_cmps() >= self.cfg.si_trigger => {
                    Level::EmergencyBrake
                }
                Some(_) => Level::Clear,
            };
            if level > strongest {
                if let Some(cmd) = action_of(level).and_then(|a| self.brakes.command(a, t)) {
                    engine
                        .apply_brakes(cmd)
                        .map_err(|e| anyhow::anyhow!("brake command at t = {t} s: {e}"))?;
                }
                strongest = level;
                acted_s.get_or_insert(t);
            }
        }
        let peaks = engine.peaks().all_values();
        Ok(Braked {
            acted_s,
            strongest,
            peaks,
            danger: self.cfg.limits.exceeded_by(&peaks),
            table_missed: join.as_ref().is_some_and(|(p, _)| p.stats.table_misses > 0),
            answer,
        })
    }

    /// Case `c` in closed loop: continuing, the fixed deciders, and at
    /// each of its table cases (one per lead) and σ the forecast deciders
    /// on `table` (fitted without this case's record, of measure index
    /// `m`); the forecast's error is the table evaluation's first draw.
    pub fn run_published(
        &self,
        c: &Case,
        samples: &[Sample],
        (cases, table, m): (&[&TableCase], &TableSetup, usize),
        (sigmas, seed): (&[f64], u64),
    ) -> anyhow::Result<Option<PublishedCase>> {
        let (ground, sc) = self.scenario(c, samples)?;
        let continuing = self.closed_loop(&sc, None, None)?;
        let fixed = [Decider::Reactive, Decider::Pga40, Decider::Si18]
            .map(|d| self.closed_loop(&sc, Some(d), None));
        let [a, b, d] = fixed;
        let fixed = [a?, b?, d?];
        let Some(t40) = fixed[1].acted_s else {
            return Ok(None);
        };
        let (pga, _) = horizontal_peak(&ground);
        let (_, pgv, d595) = record_measures(&ground)?;
        let period = match table.table.measure() {
            Measure::Psa(t) => Some((t, lateral_psa(&ground, t)?)),
            Measure::Pga => None,
        };
        let first = sc.feed.first().map_or(0.0, |s| s.0);
        let mut at = Vec::new();
        for tc in cases {
            let t_d = (t40 - tc.lead_s).max(first);
            for (si, &sigma) in sigmas.iter().enumerate() {
                let draw = forecast_of(tc, m, sigma, seed, (si, 0));
                let factor = draw.median / tc.measures[m];
                let forecast = case_forecast((t_d, t40), (pga, pgv, d595), period, (factor, sigma));
                let run = |d| self.closed_loop(&sc, Some(d), Some((table, forecast)));
                at.push(PublishedAt {
                    lead_s: tc.lead_s,
                    sigma,
                    avertable: tc.danger.iter().any(|d| !d),
                    runs: [run(Decider::Published)?, run(Decider::Table)?],
                });
            }
        }
        Ok(Some(PublishedCase {
            case: c.index,
            record: c.base.record,
            t40_s: t40,
            continuing,
            fixed,
            at,
        }))
    }
}

/// One decider's scores over a set of cases.
#[derive(Clone, Debug, Default)]
struct Tally {
    cases: usize,
    stops: usize,
    cautions: usize,
    unneeded_stops: usize,
    unneeded_cautions: usize,
    dangers: usize,
    averted: usize,
    missed_avertable: usize,
    table_missed: usize,
    ratios: Vec<f64>,
    leads: Vec<f64>,
    costs: Vec<f64>,
}

impl Tally {
    /// Adds a run of the decider, against `continuing` and the first 40
    /// gal at `t40`, scored at `cost_ratios`.
    fn add(
        &mut self,
        run: &Braked,
        (continuing, avertable, t40): (&Braked, bool, f64),
        limits: &Limits,
        cost_ratios: &[f64],
    ) {
        self.cases += 1;
        let stop = run.strongest >= Level::ServiceBrake;
        let caution = run.strongest == Level::Caution;
        let needless = !continuing.danger;
        self.stops += usize::from(stop);
        self.cautions += usize::from(caution);
        self.unneeded_stops += usize::from(stop && needless);
        self.unneeded_cautions += usize::from(caution && needless);
        if continuing.danger {
            self.dangers += 1;
            self.averted += usize::from(!run.danger);
        }
        self.missed_avertable += usize::from(run.danger && avertable);
        self.table_missed += usize::from(run.table_missed);
        if let Some(t) = run.acted_s {
            self.leads.push(t40 - t);
            let all = limits.all_values();
            let ratio = limits
                .safety_indices()
                .iter()
                .map(|&i| (run.peaks[i] / all[i]) / (continuing.peaks[i] / all[i]).max(1e-12))
                .fold(0.0f64, f64::max);
            self.ratios.push(ratio);
        }
        if self.costs.len() < cost_ratios.len() {
            self.costs.resize(cost_ratios.len(), 0.0);
        }
        // The table's own costs (`Costs::ratio`), with the action taken and
        // its truth in place of a probability.
        let taken = if needless { run.strongest as usize } else { 0 };
        for (c, r) in self.costs.iter_mut().zip(cost_ratios) {
            *c += Costs::ratio(*r).expected(taken, f64::from(u8::from(run.danger)));
        }
    }

    fn value(&self, name: &str, cost_ratios: &[f64]) -> Value {
        let n = self.cases.max(1) as f64;
        let costs: Vec<Value> = cost_ratios
            .iter()
            .zip(&self.costs)
            .map(|(r, c)| json!({"cost_ratio": r, "expected_cost_per_case": c / n}))
            .collect();
        json!({
            "decider": name,
            "cases": self.cases,
            "stops": self.stops,
            "cautions": self.cautions,
            "unneeded_stops": self.unneeded_stops,
            "unneeded_cautions": self.unneeded_cautions,
            "dangers": self.dangers,
            "averted": self.averted,
            "not_averted": self.dangers - self.averted,
            "missed_avertable": self.missed_avertable,
            "table_could_not_answer": self.table_missed,
            "median_peak_ratio_to_continuing": median(self.ratios.clone()),
            "median_lead_over_40gal_s": median(self.leads.clone()),
            "expected_cost": costs,
        })
    }
}

/// Per lead and σ, every decider's scores: stops and cautions, unneeded
/// ones (continuing was safe), dangers (continuing exceeded) averted and
/// not, dangers some action at t_d would have averted that the decider's
/// own run still has, the median ratio of its braked peaks to
/// continuing's, its median lead over 40 gal, and its expected cost per
/// case (an unneeded stop 1, an unneeded Caution 1/4, an exceedance the
/// cost ratio).
pub fn summarise(cases: &[PublishedCase], limits: &Limits, cost_ratios: &[f64]) -> Value {
    let mut groups: Vec<(f64, f64)> = Vec::new();
    for c in cases {
        for a in &c.at {
            if !groups.contains(&(a.lead_s, a.sigma)) {
                groups.push((a.lead_s, a.sigma));
            }
        }
    }
    let rows: Vec<Value> = groups
        .iter()
        .map(|&(lead, sigma)| {
            let mut tallies = vec![Tally::default(); Decider::ALL.len()];
            for c in cases {
                for a in c.at.iter().filter(|a| (a.lead_s, a.sigma) == (lead, sigma)) {
                    let against = (&c.continuing, a.avertable, c.t40_s);
                    let runs = a.runs.iter().chain(&c.fixed);
                    for (t, run) in tallies.iter_mut().zip(runs) {
                        t.add(run, against, limits, cost_ratios);
                    }
                }
            }
            let deciders: Vec<Value> = tallies
                .iter()
                .zip(Decider::ALL)
                .map(|(t, d)| t.value(d.name(), cost_ratios))
                .collect();
            json!({"lead_s": lead, "sigma": sigma, "deciders": deciders})
        })
        .collect();
    Value::Array(rows)
}

/// published.csv: one row per case, lead and σ — the case, whether some
/// action at t_d was safe, the table's P per action and action, and per
/// decider when it first acted, its strongest level and whether its own
/// run exceeded a limit.
pub fn csv(cases: &[PublishedCase], names: &[String]) -> String {
    let mut out = String::from(
        "record,case,lead_s,sigma,t40_s,danger_continue,avertable,table_p_continue,table_p_caution,table_p_service,table_p_emergency,table_action",
    );
    for d in Decider::ALL {
        let n = d.name().replace(' ', "_");
        out.push_str(&format!(",{n}_acted_s,{n}_level,{n}_danger"));
    }
    out.push('\n');
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.3}"));
    for c in cases {
        let record = names.get(c.record).map_or("", String::as_str);
        for a in &c.at {
            let p = a.runs[1].answer;
            let ps = p.map_or_else(
                || ",,,".to_string(),
                |p| p.p_danger.map(|v| format!("{v:.4}")).join(","),
            );
            let action = p.map_or("", |p| crate::predict::action_name(p.action));
            out.push_str(&format!(
                "{record},{},{},{},{:.3},{},{},{ps},{action}",
                c.case, a.lead_s, a.sigma, c.t40_s, c.continuing.danger, a.avertable
            ));
            for run in a.runs.iter().chain(&c.fixed) {
                out.push_str(&format!(
                    ",{},{},{}",
                    opt(run.acted_s),
                    run.strongest.name(),
                    run.danger
                ));
            }
            out.push('\n');
        }
    }
    out
}

//! The predictive advisory against the reactive one and the legacy
//! triggers, over records × orientations × speeds × PGA × train positions
//! (docs/predictive.md) — what `campaign --predict` runs.
//!
//! For each case the reduced model first runs the record with the train
//! continuing: that run gives the record's first 40 gal at the bridge
//! (t₄₀, the legacy PGA trigger), the SI trigger, the reactive physics
//! advisory's first ServiceBrake, and the truth of "continue". For each
//! warning lead L the engine is forked at t_d = t₄₀ − L:
//! - the *truth* of every action is the same engine fed the real record
//!   from t_d with that action's brake command (a look-ahead whose one
//!   continuation is the record);
//! - for each σ, a forecast is issued at t_d: the record's true PGA times
//!   exp(σ ε) (ε standard normal, one draw per case and σ, the same at every
//!   lead), σ_ln = σ, S arrival at t₄₀, the record's D5–95 as its duration;
//!   the look-ahead's ensemble drawn from it recommends an action (risk
//!   rule).
//!
//! Every record is preceded by still ground for the longest lead (plus
//! 1 s), so that a warning can come before its first motion.
//!
//! Each decider stops or not: predictive (ServiceBrake or EmergencyBrake
//! recommended at t_d), reactive (the physics advisory reaches
//! ServiceBrake), legacy PGA (40 gal) and SI (18 cm/s). A stop is
//! unnecessary when continuing was safe in truth; a danger is missed when
//! the decider did not stop and continuing exceeded a safety limit in
//! truth. Lead times are t₄₀ minus the stop's time (positive: earlier).

use anyhow::bail;
use railquake_core::advisory::Level;
use railquake_core::engine::{Brakes, Engine, EngineConfig, TrainAction};
use railquake_core::forecast::{Forecast, LogNormal};
use railquake_core::package::ModelPackage;
use railquake_core::package::{Limits, LIMIT_COUNT, LIMIT_NAMES};
use railquake_core::records::Sample;
use railquake_core::stochastic::SplitMix64;
use railquake_core::G;
use railquake_runtime::lookahead::{
    look_ahead, Continuation, DecisionRule, LookaheadConfig, ACTIONS,
};
use railquake_runtime::predictive::level_of;
use serde_json::{json, Value};

use crate::campaign::{case_ground, ACROSS};
use crate::campaign_summary::median;
use crate::fragility::{self, Fragility};
use crate::record::{horizontal_peak, lateral_spectrum, record_measures, still_before, PERIODS};
use crate::rows::optional;
use crate::scenario::{self, Scenario};

/// What a predictive evaluation varies and decides with.
#[derive(Clone, Debug)]
pub struct Options {
    /// Warning leads L before the record's first 40 gal \[s\].
    pub leads: Vec<f64>,
    /// σ_ln of the forecast's PGA error.
    pub sigmas: Vec<f64>,
    /// Ensemble members per forecast.
    pub members: usize,
    /// Train positions.
    pub positions: Vec<Position>,
    /// Accepted probability of a safety exceedance (the risk rule).
    pub risk: f64,
    /// Seed of the forecast errors and the members.
    pub forecast_seed: u64,
}

impl Options {
    /// Refuses leads, σ, members or a risk that cannot be evaluated.
    pub fn check(&self) -> anyhow::Result<()> {
        self.check_truths()?;
        anyhow::ensure!(
            !self.sigmas.is_empty() && self.sigmas.iter().all(|s| s.is_finite() && *s >= 0.0),
            "--sigmas must be numbers ≥ 0 (got {:?})",
            self.sigmas
        );
        anyhow::ensure!(self.members >= 1, "--members must be at least 1");
        anyhow::ensure!(
            (0.0..=1.0).contains(&self.risk),
            "--risk must be a probability (got {})",
            self.risk
        );
        Ok(())
    }

    /// Refuses leads or positions the truths cannot be run at (all a run
    /// of truths alone, without forecasts, needs).
    pub fn check_truths(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            !self.leads.is_empty() && self.leads.iter().all(|l| l.is_finite() && *l >= 0.0),
            "--leads must be seconds ≥ 0 (got {:?})",
            self.leads
        );
        anyhow::ensure!(!self.positions.is_empty(), "--positions names no position");
        Ok(())
    }
}

/// Where the train is when the shaking comes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Position {
    /// Its middle at mid-bridge at the record's peak.
    On,
    /// Its head at the bridge's start at the record's peak.
    Approach,
}

impl Position {
    /// `on` or `approach`.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        match text {
            "on" => Ok(Self::On),
            "approach" => Ok(Self::Approach),
            other => bail!("--positions {other:?}: use on and/or approach"),
        }
    }

    /// The position's name in predict.csv.
    pub fn name(self) -> &'static str {
        match self {
            Self::On => "on",
            Self::Approach => "approach",
        }
    }
}

/// One case: a case of the plain matrix, and a train position.
pub struct Case {
    /// Its index over the whole evaluation.
    pub index: usize,
    /// The plain matrix's case.
    pub base: crate::campaign::Case,
    /// Where the train is at the record's peak.
    pub position: Position,
}

/// Every case of the matrix at every position.
pub fn cases(matrix: Vec<crate::campaign::Case>, positions: &[Position]) -> Vec<Case> {
    matrix
        .into_iter()
        .flat_map(|base| positions.iter().map(move |&position| (base, position)))
        .enumerate()
        .map(|(index, (base, position))| Case {
            index,
            base,
            position,
        })
        .collect()
}

/// The forecast's decision at one lead and σ.
#[derive(Clone, Debug)]
pub struct Forecasted {
    pub sigma_ln: f64,
    pub forecast_pga_g: f64,
    pub recommended: TrainAction,
    /// Each action's P(danger): the ensemble's Jeffreys mean.
    pub p_danger: [f64; 4],
    pub wall_s: f64,
}

/// The truth and the forecasts at one lead.
#[derive(Clone, Debug)]
pub struct AtLead {
    pub lead_s: f64,
    pub t_decision_s: f64,
    pub truth_danger: [bool; 4],
    /// Each action's peaks in truth, from the start of the record (the
    /// peaks before t_d included).
    pub truth_peaks: [[f64; LIMIT_COUNT]; 4],
    pub forecasts: Vec<Forecasted>,
}

/// A base case's results.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub case: usize,
    pub record: String,
    pub across: &'static str,
    pub speed_kmh: f64,
    pub pga_g: f64,
    pub position: Position,
    pub psa1_g: f64,
    /// PSA(T, 5 %) of the component across the track at each of
    /// `record::PERIODS` \[g\].
    pub lateral_psa_g: [f64; PERIODS.len()],
    /// The head's position relative to the bridge's start at the first
    /// 40 gal \[m\] (the train continuing).
    pub head_at_t40_m: Option<f64>,
    pub peaks: [f64; LIMIT_COUNT],
    pub danger_continue: bool,
    pub t40_s: Option<f64>,
    pub reactive_s: Option<f64>,
    pub legacy_si_s: Option<f64>,
    pub leads: Vec<AtLead>,
}

/// What every case shares.
pub struct Shared<'p> {
    pub pkg: ModelPackage<'p>,
    pub consist: &'p [&'p str],
    pub cfg: EngineConfig,
    pub brakes: Brakes,
    pub train_length: f64,
    pub vertical_ratio: f64,
    pub predict: &'p Options,
}

impl Shared<'_> {
    /// A fresh engine at the scenario's start.
    pub fn engine(&self, sc: &Scenario) -> anyhow::Result<Engine<'_>> {
        Engine::new(self.pkg, self.consist, self.cfg, sc.start())
            .map_err(|e| anyhow::anyhow!("{e}"))
    }

    /// A case's ground motion (after still ground for the longest lead,
    /// plus 1 s) and its scenario: the train on the bridge through the
    /// strong shaking, or its head reaching the bridge at the record's
    /// peak.
    pub fn scenario(
        &self,
        c: &Case,
        samples: &[Sample],
    ) -> anyhow::Result<(crate::record::GroundMotion, Scenario)> {
        let ground = still_before(
            case_ground(samples, c.base.across, c.base.pga_g, self.vertical_ratio)?,
            self.predict.leads.iter().fold(0.0f64, |m, l| m.max(*l)) + 1.0,
        );
        let (_, t_peak) = horizontal_peak(&ground);
        let entry = match c.position {
            Position::On => None,
            Position::Approach => Some(format!("{t_peak}")),
        };
        let sc = Scenario::new(
            &ground,
            (self.pkg.track_length(), self.train_length),
            c.base.speed_kmh / 3.6,
            entry.as_deref(),
            None,
            Vec::new(),
        )?;
        Ok((ground, sc))
    }

    /// Runs one case: continuing, then every lead's truth and forecasts.
    pub fn run_case(
        &self,
        c: &Case,
        (name, samples): &(String, Vec<Sample>),
    ) -> anyhow::Result<CaseResult> {
        let p = self.predict;
        let (ground, sc) = self.scenario(c, samples)?;
        let (pga, _) = horizontal_peak(&ground);
        let (psa1, pgv, d595) = record_measures(&ground)?;
        let limits = self.cfg.limits;
        let mut plain = self.engine(&sc)?;
        let o = scenario::run(&mut plain, &sc, &self.cfg, |_| ())?;
        let peaks = o.peaks.all_values();
        let t40 = o.first_legacy[0];
        let measures = (pga, pgv, psa1, d595);
        let leads = match t40 {
            Some(t40) => p
                .leads
                .iter()
                .map(|&lead| self.at_lead(c, &sc, (t40, lead), measures))
                .collect::<anyhow::Result<_>>()?,
            None => Vec::new(),
        };
        Ok(CaseResult {
            case: c.index,
            record: name.clone(),
            across: ACROSS[c.base.across].0,
            speed_kmh: c.base.speed_kmh,
            pga_g: c.base.pga_g,
            position: c.position,
            psa1_g: psa1 / G,
            lateral_psa_g: lateral_spectrum(&ground)?.map(|v| v / G),
            head_at_t40_m: t40.map(|t| sc.speed * (t - sc.entry)),
            peaks,
            danger_continue: limits.exceeded_by(&peaks),
            t40_s: t40,
            reactive_s: o.first_level[2],
            legacy_si_s: o.first_legacy[1],
            leads,
        })
    }

    /// The truth of each action and the forecasts' decisions when the
    /// warning comes `lead` seconds before the first 40 gal at `t40`.
    fn at_lead(
        &self,
        c: &Case,
        sc: &Scenario,
        (t40, lead): (f64, f64),
        (pga, pgv, psa1, d595): (f64, f64, f64, f64),
    ) -> anyhow::Result<AtLead> {
        let p = self.predict;
        let limits = self.cfg.limits;
        let first = sc.feed.first().map_or(0.0, |s| s.0);
        let t_d = (t40 - lead).max(first);
        let (fork, truth_peaks) = action_truths(self.engine(sc)?, sc, t_d, &self.brakes)?;
        let single = single_thread();
        let truth_danger = truth_peaks.map(|p| limits.exceeded_by(&p));
        let mut forecasts = Vec::new();
        for (si, &sigma_ln) in p.sigmas.iter().enumerate() {
            let eps = SplitMix64::stream(p.forecast_seed, (c.index * 16 + si) as u64).next_normal();
            let factor = (sigma_ln * eps).exp();
            let now = fork.time();
            let forecast = case_forecast(
                (now, t40),
                (pga, pgv, d595),
                Some((1.0, psa1)),
                (factor, sigma_ln),
            );
            let ensemble = LookaheadConfig {
                members: p.members,
                min_members: p.members,
                seed: p.forecast_seed ^ (c.index as u64).wrapping_mul(0x9E37_79B9),
                rule: DecisionRule::Risk {
                    max_probability: p.risk,
                },
                ..single
            };
            let out = look_ahead(
                &fork,
                &self.brakes,
                Continuation::Forecast(&forecast),
                &ensemble,
            )?;
            forecasts.push(Forecasted {
                sigma_ln,
                forecast_pga_g: pga * factor / G,
                recommended: out.recommended,
                p_danger: out.actions.map(|a| a.p_mean()),
                wall_s: out.wall_s,
            });
        }
        Ok(AtLead {
            lead_s: lead,
            t_decision_s: t_d,
            truth_danger,
            truth_peaks,
            forecasts,
        })
    }
}

/// The forecast a case gets at `now`: the record's PGA, PGV and PSA at
/// `psa`'s period (each \[m/s²\] or \[m/s\]) times `factor` (its error
/// exp(σ ε)) with σ_ln `sigma`; the S arrival at the first 40 gal `t40`
/// (just after `now` at a lead of 0); the record's D5–95 as the duration
/// (at least 1 s).
pub fn case_forecast(
    (now, t40): (f64, f64),
    (pga, pgv, d595): (f64, f64, f64),
    psa: Option<(f64, f64)>,
    (factor, sigma): (f64, f64),
) -> Forecast {
    let ln = |median: f64| LogNormal {
        median: median * factor,
        sigma_ln: sigma,
    };
    let mut spectrum = [None; 4];
    spectrum[0] = psa.map(|(t, v)| (t, ln(v)));
    Forecast {
        issued: now,
        // A case has no origin: the decisions do not use it.
        origin_time: now,
        s_arrival: t40.max(now + 1e-3),
        pga: ln(pga),
        pgv: ln(pgv),
        psa: spectrum,
        duration: d595.max(1.0),
    }
}

/// A look-ahead on the calling thread, without a budget (an evaluation's
/// cases run in parallel already), at the caller's priority: under the
/// service's SCHED_IDLE an offline run starved behind any other work (a
/// test of 10 s took 683 s beside a campaign).
fn single_thread() -> LookaheadConfig {
    LookaheadConfig {
        budget: None,
        threads: 1,
        nice: 0,
        idle_policy: false,
        ..LookaheadConfig::default()
    }
}

/// `engine` fed `sc`'s record up to `t_d`, and each action's peaks in
/// truth when it is commanded at `t_d`, from the start of the record (the
/// peaks before `t_d` included): the same engine fed the real record from
/// `t_d` with that action's brake command (a look-ahead whose one
/// continuation is the record).
pub fn action_truths<'p>(
    mut engine: Engine<'p>,
    sc: &Scenario,
    t_d: f64,
    brakes: &Brakes,
) -> anyhow::Result<(Engine<'p>, [[f64; LIMIT_COUNT]; 4])> {
    let split = sc.feed.partition_point(|(t, _)| *t <= t_d).max(1);
    for &(t, a) in &sc.feed[..split] {
        engine
            .push_ground(t, a)
            .map_err(|e| anyhow::anyhow!("sample at t = {t} s refused: {e}"))?;
    }
    let pre = engine.peaks().all_values();
    let single = single_thread();
    let truth = look_ahead(
        &engine,
        brakes,
        Continuation::Record(&sc.feed[split..]),
        &single,
    )?;
    let peaks = core::array::from_fn(|k| {
        let after = truth.actions[k].median;
        core::array::from_fn(|i| pre[i].max(after[i]))
    });
    Ok((engine, peaks))
}

/// An action's name in predict.csv.
pub fn action_name(a: TrainAction) -> &'static str {
    match a {
        TrainAction::Continue => "continue",
        TrainAction::Caution => "caution",
        TrainAction::ServiceBrake => "service_brake",
        TrainAction::EmergencyBrake => "emergency_brake",
    }
}

/// Whether an action stops the train (its level is ServiceBrake or above).
pub fn is_stop(a: TrainAction) -> bool {
    level_of(a) >= Level::ServiceBrake
}

/// predict.csv: one row per case, lead and σ.
pub fn csv(results: &[CaseResult]) -> String {
    let mut text = String::from(
        "case,record,across,speed_kmh,pga_g,position,psa1_g,t40_s,reactive_s,legacy_si_s,",
    );
    text.push_str(&LIMIT_NAMES.join(","));
    text.push_str(",danger_continue,lead_s,t_decision_s,");
    for a in ACTIONS {
        text.push_str(&format!("truth_danger_{},", action_name(a)));
    }
    text.push_str("sigma_ln,forecast_pga_g,recommended,");
    for a in ACTIONS {
        text.push_str(&format!("p_danger_{},", action_name(a)));
    }
    text.push_str("lookahead_wall_s\n");
    for r in results {
        let base = format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            r.case,
            r.record,
            r.across,
            r.speed_kmh,
            r.pga_g,
            r.position.name(),
            r.psa1_g,
            optional(r.t40_s),
            optional(r.reactive_s),
            optional(r.legacy_si_s),
            r.peaks.map(|v| v.to_string()).join(","),
            r.danger_continue
        );
        if r.leads.is_empty() {
            text.push_str(&format!("{base}{}\n", ",".repeat(14)));
        }
        for l in &r.leads {
            for f in &l.forecasts {
                text.push_str(&format!(
                    "{base},{},{},{},{},{},{},{},{}\n",
                    l.lead_s,
                    l.t_decision_s,
                    l.truth_danger.map(|d| d.to_string()).join(","),
                    f.sigma_ln,
                    f.forecast_pga_g,
                    action_name(f.recommended),
                    f.p_danger.map(|v| v.to_string()).join(","),
                    f.wall_s
                ));
            }
        }
    }
    text
}

/// The decider names of summary.json.
pub const DECIDERS: [&str; 4] = ["predictive", "reactive", "legacy_pga", "legacy_si"];

/// A decider's counts over cases: (stopped at, danger in truth).
fn decider_value(outcomes: &[(Option<f64>, bool, f64)]) -> Value {
    let stops = outcomes.iter().filter(|o| o.0.is_some()).count();
    let unnecessary = outcomes.iter().filter(|o| o.0.is_some() && !o.1).count();
    let missed = outcomes.iter().filter(|o| o.0.is_none() && o.1).count();
    let leads: Vec<f64> = outcomes
        .iter()
        .filter_map(|o| o.0.map(|t| o.2 - t))
        .collect();
    json!({
        "stops": stops,
        "unnecessary_stops": unnecessary,
        "missed_dangers": missed,
        "median_lead_s": median(leads),
    })
}

/// summary.json: per lead and σ the four deciders; the fragility fits.
pub fn summarise(results: &[CaseResult], p: &Options, limits: &Limits) -> Value {
    let values = limits.all_values();
    let triggered: Vec<&CaseResult> = results.iter().filter(|r| r.t40_s.is_some()).collect();
    let mut groups = Vec::new();
    for (li, &lead) in p.leads.iter().enumerate() {
        for (si, &sigma) in p.sigmas.iter().enumerate() {
            let mut per: [Vec<(Option<f64>, bool, f64)>; 4] = Default::default();
            let mut after_action = 0usize;
            for r in &triggered {
                let (Some(t40), Some(l)) = (r.t40_s, r.leads.get(li)) else {
                    continue;
                };
                let Some(f) = l.forecasts.get(si) else {
                    continue;
                };
                let dc = r.danger_continue;
                per[0].push((is_stop(f.recommended).then_some(l.t_decision_s), dc, t40));
                per[1].push((r.reactive_s, dc, t40));
                per[2].push((Some(t40), dc, t40));
                per[3].push((r.legacy_si_s, dc, t40));
                let k = ACTIONS
                    .iter()
                    .position(|a| *a == f.recommended)
                    .unwrap_or(0);
                after_action += usize::from(l.truth_danger[k]);
            }
            let deciders: serde_json::Map<String, Value> = DECIDERS
                .iter()
                .zip(&per)
                .map(|(n, o)| (n.to_string(), decider_value(o)))
                .collect();
            groups.push(json!({
                "lead_s": lead,
                "sigma_ln": sigma,
                "cases": per[0].len(),
                "dangers_in_truth": per[0].iter().filter(|o| o.1).count(),
                "predictive_dangers_after_action": after_action,
                "deciders": deciders,
            }));
        }
    }
    let fit = |im: &dyn Fn(&CaseResult) -> f64| -> Value {
        LIMIT_NAMES
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let pts: Vec<(f64, f64, f64)> = results
                    .iter()
                    .map(|r| (im(r), f64::from(u8::from(r.peaks[i] >= values[i])), 1.0))
                    .collect();
                let v = match fragility::fit(&pts) {
                    Ok(Fragility { median, beta }) => json!({"median": median, "beta": beta}),
                    Err(e) => json!({"median": null, "beta": null, "reason": e.reason()}),
                };
                (name.to_string(), v)
            })
            .collect::<serde_json::Map<String, Value>>()
            .into()
    };
    json!({
        "cases": results.len(),
        "cases_without_40gal": results.len() - triggered.len(),
        "leads_s": p.leads,
        "sigmas_ln": p.sigmas,
        "groups": groups,
        "fragility": {
            "pga_g": fit(&|r| r.pga_g),
            "psa_1s_g": fit(&|r| r.psa1_g),
        },
        "definitions": {
            "stop": "predictive: ServiceBrake or EmergencyBrake recommended at t40 - L; reactive: the physics advisory reaches ServiceBrake; legacy: the trigger fires",
            "unnecessary_stop": "the decider stops although continuing was safe in truth (the record, the train continuing)",
            "missed_danger": "the decider does not stop although continuing exceeded a safety limit of the deciding form in truth (standard: (Y/Q)2m, (SumY)2m, JNR index, U and O at 20 Hz; instantaneous: D, O, U, H)",
            "median_lead_s": "median over stops of the record's first 40 gal at the bridge minus the stop's time (positive: earlier)",
            "predictive_dangers_after_action": "cases where the recommended action itself exceeded a safety limit in truth",
            "fragility": "log-normal P(peak >= limit | IM) by maximum likelihood over every case (all speeds and positions)",
        },
    })
}

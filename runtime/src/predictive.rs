//! The predictive side of a bridge's decision (docs/predictive.md): the
//! forecast in force, the answer of the bridge's decision table and the
//! look-ahead running on it in the background, and how they join the
//! reactive advisory.
//!
//! - A forecast is checked when it arrives (finite, in range, S arrival
//!   after its issue and origin, not older than the look-ahead accepts); a
//!   refused one makes the decision the reactive one, *degraded* (health
//!   Degraded, reason `FORECAST_REFUSED`, and so at least Caution) for
//!   [`REFUSAL_HOLD`] seconds of model time or until a good forecast comes.
//! - **The table answers first**, at once, on the forecast's thread: the
//!   train where it will be at the S arrival, the forecast's value of the
//!   table's measure, each action's P and the action of the table's rule
//!   (docs/decision-tables.md). A table refused for the bridge (another
//!   bridge, train or package; a bad file) or one that cannot answer (no
//!   bin covers the train; the forecast lacks its measure) hands the
//!   forecast to the look-ahead; with no look-ahead either (no brakes) the
//!   forecast is refused as above: never Clear for want of a prediction.
//! - A look-ahead (when the table did not answer, or as a refinement when
//!   asked for) forks the engine at each new forecast and then every
//!   [`RELAUNCH_INTERVAL`] of model time while the forecast is in force; it
//!   runs on the bridge's look-ahead thread and its workers, never on the
//!   per-packet path, which only copies the engine's state (a quarter of a
//!   megabyte) into a channel and polls another. Its outlook replaces the
//!   table's answer; a failed one degrades as a refused forecast does.
//! - The answer's action maps to a level (Continue → Clear, Caution,
//!   ServiceBrake, EmergencyBrake). The published level is the higher of
//!   the reactive level and that level; a predicted level holds until the
//!   end of its answer's horizon (a later answer may raise it, not lower
//!   it), so that a stop once advised is not withdrawn by the next draw;
//!   a predicted EmergencyBrake latches, as the reactive one does, and ends
//!   the look-aheads (nothing stronger is left to advise).
//! - The forecast leaves force, quietly, once its strong motion has ended
//!   (S arrival + duration).

use std::sync::mpsc;
use std::thread::Scope;

use railquake_core::advisory::{Advisory, Health, Level, Reasons};
use railquake_core::decision_table::{DecisionTable, Rule};
use railquake_core::engine::{Brakes, Engine, Snapshot, TrainAction, TrainState};
use railquake_core::forecast::Forecast;

use crate::lookahead::{look_ahead, Continuation, LookaheadConfig, LookaheadError, Outlook};
use crate::payload::{PREDICTION_CURRENT, PREDICTION_NONE, PREDICTION_REFUSED};

/// How long a refusal keeps the decision degraded \[s\] (model time).
pub const REFUSAL_HOLD: f64 = 10.0;
/// Model time between two look-aheads on one forecast \[s\].
pub const RELAUNCH_INTERVAL: f64 = 1.0;

/// The level an action asks for.
pub fn level_of(action: TrainAction) -> Level {
    match action {
        TrainAction::Continue => Level::Clear,
        TrainAction::Caution => Level::Caution,
        TrainAction::ServiceBrake => Level::ServiceBrake,
        TrainAction::EmergencyBrake => Level::EmergencyBrake,
    }
}

/// A bridge's decision table and how it decides.
#[derive(Clone, Debug)]
pub struct TableSetup {
    /// The table, checked against the bridge's package and train.
    pub table: DecisionTable,
    /// The rule its probabilities decide by.
    pub rule: Rule,
    /// Whether a look-ahead still runs after the table has answered, its
    /// outlook replacing the table's answer (off by default: the
    /// look-ahead has not been shown to beat the table,
    /// docs/decision-tables.md).
    pub refine: bool,
}

impl TableSetup {
    /// The table of file `path`, checked against `pkg` and the train
    /// `train`; the refusal in words (a file that cannot be read or parsed,
    /// a table for another bridge, train or package build).
    pub fn load(
        path: &std::path::Path,
        (pkg, train): (&railquake_core::package::ModelPackage<'_>, &str),
        rule: Rule,
        refine: bool,
    ) -> Result<Self, String> {
        let table = crate::decision_table_file::read(path).map_err(|e| e.to_string())?;
        table
            .check_for(pkg, train)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Self {
            table,
            rule,
            refine,
        })
    }
}

/// Where the prediction in force comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Source {
    /// The bridge's decision table.
    Table = 1,
    /// A look-ahead ensemble.
    LookAhead = 2,
}

/// The prediction in force: each action's P(danger) and the action taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Answer {
    /// Who gave it.
    pub source: Source,
    /// Model time it was taken at (the look-ahead's fork) \[s\].
    pub now: f64,
    /// P(danger) per action, in the order of `TrainAction::ALL`.
    pub p_danger: [f64; 4],
    /// The action taken.
    pub action: TrainAction,
    /// Members it rests on (0 for the table).
    pub members: usize,
    /// Until when its level holds \[s\].
    pub horizon_end: f64,
}

impl Answer {
    fn of_outlook(o: &Outlook) -> Self {
        Self {
            source: Source::LookAhead,
            now: o.now,
            // The estimate with its sampling uncertainty, never 0 or 1.
            p_danger: o.actions.map(|a| a.p_mean()),
            action: o.recommended,
            members: o.members,
            horizon_end: o.horizon_end,
        }
    }
}

/// A look-ahead to run: the engine's state to fork from, and what the
/// look-ahead needs.
struct Job {
    snapshot: Snapshot,
    forecast: Forecast,
    brakes: Brakes,
    reply: mpsc::Sender<Result<Outlook, LookaheadError>>,
}

/// Starts a bridge's look-ahead thread: it keeps `engine` (a copy of the
/// bridge's), restores each job's state into it and runs the look-ahead; it
/// ends when the job channel closes.
fn spawn_worker<'scope, 'env: 'scope, 'a: 'env>(
    scope: &'scope Scope<'scope, 'env>,
    mut engine: Engine<'a>,
    cfg: LookaheadConfig,
) -> std::io::Result<mpsc::Sender<Job>> {
    let (jobs, inbox) = mpsc::channel::<Job>();
    std::thread::Builder::new()
        .name("lookahead".into())
        .stack_size(8 << 20)
        .spawn_scoped(scope, move || {
            // A forecast's age is checked when it arrives; a relaunch on it
            // seconds later must not refuse it for having aged.
            let cfg = LookaheadConfig {
                max_forecast_age: f64::INFINITY,
                ..cfg
            };
            for job in inbox {
                engine.restore(&job.snapshot);
                let outlook = look_ahead(
                    &engine,
                    &job.brakes,
                    Continuation::Forecast(&job.forecast),
                    &cfg,
                );
                // The service may have stopped listening: nothing to do.
                let _ = job.reply.send(outlook);
            }
        })?;
    Ok(jobs)
}

/// What the predictive side counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PredictiveStats {
    /// Forecasts received.
    pub forecasts: u64,
    /// Forecasts refused.
    pub refused_forecasts: u64,
    /// Look-aheads started.
    pub launched: u64,
    /// Outlooks received.
    pub outlooks: u64,
    /// Look-aheads that failed.
    pub failed: u64,
    /// Forecasts the decision table answered.
    pub table_answers: u64,
    /// Forecasts the table could not answer (handed to the look-ahead).
    pub table_misses: u64,
}

/// A bridge's predictive state.
pub struct Predictive {
    cfg: LookaheadConfig,
    brakes: Option<Brakes>,
    table: Option<TableSetup>,
    forecast: Option<Forecast>,
    /// Whether the forecast in force wants look-aheads.
    looks_ahead: bool,
    fresh: bool,
    last_launch: Option<f64>,
    pending: Option<mpsc::Receiver<Result<Outlook, LookaheadError>>>,
    jobs: Option<mpsc::Sender<Job>>,
    answer: Option<Answer>,
    held: Option<(Level, f64)>,
    refused_until: Option<f64>,
    /// What happened.
    pub stats: PredictiveStats,
    /// The last refusal, in words.
    pub last_refusal: Option<String>,
}

impl Predictive {
    /// The predictive side of a bridge whose train brakes as `brakes`
    /// (without brakes the look-ahead cannot model an action: a forecast
    /// the table does not answer is refused), answering from `table` first
    /// when it was accepted (a refusal, in words, is logged and kept in
    /// [`Self::last_refusal`]; the look-ahead then answers).
    pub fn new(
        cfg: LookaheadConfig,
        brakes: Option<Brakes>,
        table: Option<Result<TableSetup, String>>,
    ) -> Self {
        let (table, last_refusal) = match table {
            Some(Ok(t)) => (Some(t), None),
            Some(Err(why)) => {
                log::warn!("decision table refused: {why}; the look-ahead answers instead");
                (None, Some(format!("decision table refused: {why}")))
            }
            None => (None, None),
        };
        Self {
            cfg,
            brakes,
            table,
            forecast: None,
            looks_ahead: false,
            fresh: false,
            last_launch: None,
            pending: None,
            jobs: None,
            answer: None,
            held: None,
            refused_until: None,
            stats: PredictiveStats::default(),
            last_refusal,
        }
    }

    fn refuse(&mut self, now: f64, why: String) {
        log::warn!("t = {now:.2} s: prediction refused: {why}");
        self.refused_until = Some(now + REFUSAL_HOLD);
        self.last_refusal = Some(why);
    }

    /// A forecast arrives with the train in `train` (at the engine's time):
    /// checked, answered by the table if it can, else handed to the
    /// look-ahead, else refused.
    pub fn on_forecast(&mut self, f: Forecast, train: TrainState) {
        let now = train.t;
        self.stats.forecasts += 1;
        if let Err(e) = f.validate(now, self.cfg.max_forecast_age) {
            self.stats.refused_forecasts += 1;
            self.forecast = None;
            self.refuse(now, e.to_string());
            return;
        }
        // An outlook still running on the previous forecast is not about
        // this one: its result is dropped.
        self.pending = None;
        log::info!(
            "forecast at t = {now:.2} s: PGA {:.2} m/s2 (sigma_ln {}), S waves at {:.2} s",
            f.pga.median,
            f.pga.sigma_ln,
            f.s_arrival
        );
        let answered = self.table_answer(&f, train);
        if let (Err(why), None) = (&answered, self.brakes) {
            self.stats.refused_forecasts += 1;
            self.forecast = None;
            let why = format!("forecast: {why}, and the train has no brakes to look ahead with");
            self.refuse(now, why);
            return;
        }
        let answered = answered.is_ok();
        let refine = self.table.as_ref().is_some_and(|t| t.refine);
        self.forecast = Some(f);
        self.looks_ahead = (!answered || refine) && self.brakes.is_some();
        self.fresh = true;
        self.refused_until = None;
    }

    /// The table's answer to `f` for the train in `train`, held as an
    /// outlook's is; why not, when there is no table or it cannot answer.
    fn table_answer(&mut self, f: &Forecast, train: TrainState) -> Result<(), String> {
        let Some(setup) = &self.table else {
            return Err("no decision table".into());
        };
        match setup.table.decide_on_forecast(train, f, setup.rule) {
            Ok(d) => {
                self.stats.table_answers += 1;
                log::info!(
                    "decision table at t = {:.2} s: {:?}; P(exceedance) {:?}",
                    train.t,
                    d.action,
                    d.p_danger
                );
                let answer = Answer {
                    source: Source::Table,
                    now: train.t,
                    p_danger: d.p_danger,
                    action: d.action,
                    members: 0,
                    horizon_end: f.s_arrival + f.duration,
                };
                self.hold(answer, train.t);
                Ok(())
            }
            Err(e) => {
                self.stats.table_misses += 1;
                log::warn!("decision table: {e}; the look-ahead answers instead");
                Err(format!("decision table: {e}"))
            }
        }
    }

    /// Holds `answer`'s level: a milder answer neither lowers nor prolongs
    /// a level held, the same level prolongs it, a stronger one replaces
    /// it.
    fn hold(&mut self, answer: Answer, now: f64) {
        let level = level_of(answer.action);
        let until = answer.horizon_end;
        self.held = Some(match self.held {
            Some((held, held_until)) if held_until > now && held > level => (held, held_until),
            Some((held, held_until)) if held_until > now && held == level => {
                (held, held_until.max(until))
            }
            _ => (level, until),
        });
        self.answer = Some(answer);
    }

    /// Whether a look-ahead should start at `now`: a forecast in force, none
    /// running, and the forecast new or the last fork a relaunch interval
    /// ago.
    pub fn due(&self, now: f64) -> bool {
        self.forecast.is_some()
            && self.looks_ahead
            && self.pending.is_none()
            && !self.latched()
            && (self.fresh
                || self
                    .last_launch
                    .is_none_or(|t| now - t >= RELAUNCH_INTERVAL))
    }

    /// Starts a look-ahead from `engine`'s present state on the bridge's
    /// look-ahead thread (started on `scope` at the first launch with its
    /// own copy of the engine). The per-packet path pays a copy of the engine's state (a quarter
    /// of a megabyte) and a channel send, nothing more.
    pub fn launch<'scope, 'env: 'scope, 'a: 'env>(
        &mut self,
        scope: &'scope Scope<'scope, 'env>,
        engine: &Engine<'a>,
    ) {
        let (Some(forecast), Some(brakes)) = (self.forecast, self.brakes) else {
            return;
        };
        self.fresh = false;
        self.last_launch = Some(engine.time());
        if self.jobs.is_none() {
            match spawn_worker(scope, engine.clone(), self.cfg) {
                Ok(jobs) => self.jobs = Some(jobs),
                Err(e) => {
                    self.stats.failed += 1;
                    self.refuse(engine.time(), format!("look-ahead: worker thread: {e}"));
                    return;
                }
            }
        }
        let (tx, rx) = mpsc::channel();
        let job = Job {
            snapshot: engine.snapshot(),
            forecast,
            brakes,
            reply: tx,
        };
        // A refused send hands the job back; it is not needed.
        match self.jobs.as_ref().map(|jobs| jobs.send(job).is_ok()) {
            Some(true) => {
                self.stats.launched += 1;
                self.pending = Some(rx);
            }
            _ => {
                self.jobs = None;
                self.stats.failed += 1;
                self.refuse(
                    engine.time(),
                    "look-ahead: the worker thread has ended".into(),
                );
            }
        }
    }

    /// Ends the look-ahead thread (after the look-ahead it is running).
    pub fn stop_worker(&mut self) {
        self.jobs = None;
    }

    /// Takes a finished look-ahead's result, if any; true when it changed
    /// the state.
    pub fn poll(&mut self, now: f64) -> bool {
        let Some(rx) = &self.pending else {
            return false;
        };
        let result = match rx.try_recv() {
            Ok(r) => r,
            Err(mpsc::TryRecvError::Empty) => return false,
            Err(mpsc::TryRecvError::Disconnected) => Err(LookaheadError::Thread(
                "worker ended without an outlook".into(),
            )),
        };
        self.pending = None;
        match result {
            Ok(o) => {
                log::info!(
                    "outlook forked at t = {:.2} s: {:?} on {} members in {:.2} s; P(exceedance) {:?}",
                    o.now,
                    o.recommended,
                    o.members,
                    o.wall_s,
                    o.actions.map(|a| a.p_danger)
                );
                self.stats.outlooks += 1;
                self.hold(Answer::of_outlook(&o), now);
            }
            Err(e) => {
                self.stats.failed += 1;
                self.refuse(now, e.to_string());
            }
        }
        true
    }

    /// Whether a predicted EmergencyBrake is latched.
    pub fn latched(&self) -> bool {
        self.held
            .is_some_and(|(level, _)| level == Level::EmergencyBrake)
    }

    /// Whether a look-ahead is running.
    pub fn running(&self) -> bool {
        self.pending.is_some()
    }

    /// Drops what has expired at `now`: the refusal after its hold, the held
    /// level after its horizon, the forecast after its strong motion.
    pub fn expire(&mut self, now: f64) {
        if self.refused_until.is_some_and(|t| now > t) {
            self.refused_until = None;
        }
        if !self.latched() && self.held.is_some_and(|(_, until)| now > until) {
            self.held = None;
        }
        if self
            .forecast
            .is_some_and(|f| now > f.s_arrival + f.duration)
        {
            self.forecast = None;
        }
        if self.forecast.is_none() && self.held.is_none() {
            self.answer = None;
        }
    }

    /// The advisory to publish, from the reactive one: raised to the held
    /// predicted level (reason `PREDICTED`), or, after a refusal, degraded
    /// to at least Caution (reason `FORECAST_REFUSED`).
    pub fn advisory(&self, reactive: Advisory) -> Advisory {
        let mut a = reactive;
        if let Some((level, _)) = self.held {
            if level > a.level {
                a.level = level;
                a.reasons |= Reasons::PREDICTED;
            }
        }
        if self.refused_until.is_some() {
            a.health = Health::Degraded;
            a.reasons |= Reasons::FORECAST_REFUSED;
            a.level = a.level.max(Level::Caution);
        }
        a
    }

    /// The prediction fields of an advisory packet: state code, the
    /// answer in force (when current).
    pub fn status(&self) -> (u8, Option<&Answer>) {
        if self.refused_until.is_some() {
            (PREDICTION_REFUSED, self.answer.as_ref())
        } else if self.held.is_some() || self.forecast.is_some() {
            (PREDICTION_CURRENT, self.answer.as_ref())
        } else {
            (PREDICTION_NONE, None)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railquake_core::forecast::LogNormal;
    use railquake_core::package::LIMIT_COUNT;

    fn brakes() -> Brakes {
        Brakes {
            service_deceleration: 0.6,
            emergency_deceleration: 0.8,
            build_up_delay: 1.3,
            caution_speed: 44.0,
        }
    }

    /// A train 500 m before the bridge at 80 m/s, at `t`.
    fn at(t: f64) -> TrainState {
        TrainState {
            t,
            s_head: -500.0,
            speed: 80.0,
            acceleration: 0.0,
        }
    }

    fn forecast(issued: f64) -> Forecast {
        Forecast {
            issued,
            origin_time: issued - 5.0,
            s_arrival: issued + 8.0,
            pga: LogNormal {
                median: 2.0,
                sigma_ln: 0.6,
            },
            pgv: LogNormal {
                median: 0.2,
                sigma_ln: 0.6,
            },
            psa: [None; 4],
            duration: 10.0,
        }
    }

    fn outlook(action: TrainAction, horizon_end: f64) -> Outlook {
        let a = crate::lookahead::ActionOutlook {
            action,
            p_exceed: [0.0; LIMIT_COUNT],
            p_danger: 0.0,
            dangerous: 0,
            members: 4,
            median: [0.0; LIMIT_COUNT],
            p90: [0.0; LIMIT_COUNT],
        };
        Outlook {
            now: 0.0,
            horizon_end,
            actions: [a; 4],
            recommended: action,
            members: 4,
            requested: 4,
            wall_s: 0.0,
            peaks: Default::default(),
        }
    }

    fn deliver(p: &mut Predictive, r: Result<Outlook, LookaheadError>, now: f64) {
        let (tx, rx) = mpsc::channel();
        tx.send(r).unwrap_or(());
        p.pending = Some(rx);
        assert!(p.poll(now));
    }

    /// A stale or non-finite forecast degrades the reactive advisory (never
    /// below Caution) for the hold, and a good forecast clears that.
    #[test]
    fn a_refused_forecast_degrades_to_at_least_caution_until_it_expires() {
        let mut p = Predictive::new(LookaheadConfig::default(), Some(brakes()), None);
        let clear = Advisory::default();
        p.on_forecast(forecast(0.0), at(100.0));
        let a = p.advisory(clear);
        assert_eq!((a.level, a.health), (Level::Caution, Health::Degraded));
        assert!(a.reasons.any(Reasons::FORECAST_REFUSED));
        assert_eq!(p.status().0, PREDICTION_REFUSED);
        assert!(p.last_refusal.as_deref().unwrap_or("").contains("old"));
        let mut nan = forecast(100.0);
        nan.pga.sigma_ln = f64::NAN;
        p.on_forecast(nan, at(100.0));
        assert!(p
            .last_refusal
            .as_deref()
            .unwrap_or("")
            .contains("pga.sigma_ln"));
        p.on_forecast(forecast(100.0), at(101.0));
        assert_eq!(p.advisory(clear), clear);
        assert!(p.due(101.0));
        // A failed look-ahead degrades too.
        deliver(
            &mut p,
            Err(LookaheadError::TooFewMembers {
                done: 1,
                needed: 4,
                budget_s: 1.0,
            }),
            102.0,
        );
        assert_eq!(p.advisory(clear).health, Health::Degraded);
        p.expire(102.0 + REFUSAL_HOLD + 0.1);
        assert_eq!(p.advisory(clear).health, Health::Ok);
        // Without brakes nothing can be predicted: refused.
        let mut q = Predictive::new(LookaheadConfig::default(), None, None);
        q.on_forecast(forecast(0.0), at(1.0));
        assert_eq!(q.advisory(clear).health, Health::Degraded);
    }

    /// A predicted stop raises the advisory and holds to its horizon's end
    /// against a milder later outlook; afterwards the reactive level returns.
    #[test]
    fn a_predicted_stop_holds_to_its_horizon() {
        let mut p = Predictive::new(LookaheadConfig::default(), Some(brakes()), None);
        p.on_forecast(forecast(0.0), at(0.5));
        deliver(&mut p, Ok(outlook(TrainAction::ServiceBrake, 18.0)), 1.0);
        let a = p.advisory(Advisory::default());
        assert_eq!(a.level, Level::ServiceBrake);
        assert!(a.reasons.any(Reasons::PREDICTED));
        deliver(&mut p, Ok(outlook(TrainAction::Continue, 19.0)), 2.0);
        assert_eq!(p.advisory(Advisory::default()).level, Level::ServiceBrake);
        // The reactive level wins when higher.
        let emergency = Advisory {
            level: Level::EmergencyBrake,
            ..Advisory::default()
        };
        assert_eq!(p.advisory(emergency).level, Level::EmergencyBrake);
        p.expire(19.5);
        assert_eq!(p.advisory(Advisory::default()).level, Level::Clear);
        assert_eq!(p.status().0, PREDICTION_NONE);
        // A predicted EmergencyBrake latches and stops the look-aheads.
        p.on_forecast(forecast(20.0), at(20.0));
        deliver(&mut p, Ok(outlook(TrainAction::EmergencyBrake, 30.0)), 21.0);
        assert!(!p.due(25.0));
        p.expire(100.0);
        assert_eq!(p.advisory(Advisory::default()).level, Level::EmergencyBrake);
    }

    /// An outlook of the same level prolongs the hold (a stop every draw
    /// agrees on does not lapse between outlooks); a new forecast drops the
    /// result of a look-ahead still running on the previous one.
    #[test]
    fn the_same_level_prolongs_and_a_new_forecast_drops_the_old_outlook() {
        let mut p = Predictive::new(LookaheadConfig::default(), Some(brakes()), None);
        p.on_forecast(forecast(0.0), at(0.5));
        deliver(&mut p, Ok(outlook(TrainAction::ServiceBrake, 18.0)), 1.0);
        deliver(&mut p, Ok(outlook(TrainAction::ServiceBrake, 25.0)), 2.0);
        p.expire(20.0);
        assert_eq!(p.advisory(Advisory::default()).level, Level::ServiceBrake);
        let (tx, rx) = mpsc::channel();
        p.pending = Some(rx);
        p.on_forecast(forecast(21.0), at(21.0));
        assert!(p.pending.is_none());
        // The old look-ahead's answer goes nowhere.
        assert!(tx
            .send(Ok(outlook(TrainAction::EmergencyBrake, 40.0)))
            .is_err());
        assert!(!p.poll(21.5));
    }

    /// A table whose PGA curves have medians 1, 2, 4, 4 m/s² (β 0.4), for
    /// trains at 0–100 m/s anywhere within 5 km of the bridge, leads 0–60 s.
    fn table(refine: bool) -> TableSetup {
        use railquake_core::decision_table::{Bin, Curve, Measure, Span, TableIdentity};
        let curve = |median| Curve { median, beta: 0.4 };
        let bin = Bin {
            speed: Span { lo: 0.0, hi: 100.0 },
            position: Span {
                lo: -5000.0,
                hi: 5000.0,
            },
            lead: Span { lo: 0.0, hi: 60.0 },
            curves: [curve(1.0), curve(2.0), curve(4.0), curve(4.0)],
            same_as: [0, 1, 2, 3],
        };
        let identity = TableIdentity::new("b", "t", 0).unwrap_or_else(|e| panic!("{e}"));
        TableSetup {
            table: DecisionTable::new(identity, Measure::Pga, &[bin])
                .unwrap_or_else(|e| panic!("{e}")),
            rule: Rule::Risk(0.2),
            refine,
        }
    }

    /// The table answers on the forecast itself, before any look-ahead:
    /// PGA 2 m/s², σ 0.6 gives P = Φ(ln(2/θ)/√(0.4² + 0.6²)) = 0.83, 0.50,
    /// 0.17, 0.17, so the least disruptive action within 0.2 is
    /// ServiceBrake; no look-ahead is due unless the table asks to be
    /// refined.
    #[test]
    fn the_table_answers_at_once_and_the_look_ahead_only_refines_when_asked() {
        let mut p = Predictive::new(
            LookaheadConfig::default(),
            Some(brakes()),
            Some(Ok(table(false))),
        );
        p.on_forecast(forecast(1.0), at(1.0));
        let a = p.advisory(Advisory::default());
        assert_eq!(a.level, Level::ServiceBrake);
        assert!(a.reasons.any(Reasons::PREDICTED));
        let (state, answer) = p.status();
        assert_eq!(state, PREDICTION_CURRENT);
        let answer = answer.copied().unwrap_or_else(|| panic!("no answer"));
        assert_eq!((answer.source, answer.members), (Source::Table, 0));
        let z = (2.0f64 / 1.0).ln() / (0.4f64.powi(2) + 0.6f64.powi(2)).sqrt();
        let expected = railquake_core::decision_table::normal_cdf(z);
        assert!((answer.p_danger[0] - expected).abs() < 1e-12);
        assert!(!p.due(1.0));
        assert_eq!(p.stats.table_answers, 1);
        let mut q = Predictive::new(
            LookaheadConfig::default(),
            Some(brakes()),
            Some(Ok(table(true))),
        );
        q.on_forecast(forecast(1.0), at(1.0));
        assert!(q.due(1.0));
    }

    /// A table refused for the bridge, or one that does not cover the
    /// train, hands the forecast to the look-ahead; without brakes to look
    /// ahead with, the advisory degrades to at least Caution.
    #[test]
    fn a_table_that_cannot_answer_falls_back_to_the_look_ahead_then_to_degraded() {
        let mut p = Predictive::new(
            LookaheadConfig::default(),
            Some(brakes()),
            Some(Err("the table is for another train".into())),
        );
        assert!(p
            .last_refusal
            .as_deref()
            .is_some_and(|w| w.contains("another train")));
        p.on_forecast(forecast(1.0), at(1.0));
        assert!(p.due(1.0));
        assert_eq!(p.advisory(Advisory::default()).level, Level::Clear);
        let fast = TrainState {
            speed: 120.0,
            ..at(1.0)
        };
        let mut q = Predictive::new(LookaheadConfig::default(), None, Some(Ok(table(false))));
        q.on_forecast(forecast(1.0), fast);
        assert_eq!(q.stats.table_misses, 1);
        let a = q.advisory(Advisory::default());
        assert_eq!((a.level, a.health), (Level::Caution, Health::Degraded));
        assert!(a.reasons.any(Reasons::FORECAST_REFUSED));
        assert!(q
            .last_refusal
            .as_deref()
            .is_some_and(|w| w.contains("no bin covers")));
    }
}

//! The look-ahead (docs/predictive.md): from the engine's present state,
//! what each action — Continue, Caution, ServiceBrake, EmergencyBrake —
//! would do to the train over the coming seconds, over an ensemble of
//! ground-motion continuations, and the action that a decision rule
//! recommends.
//!
//! Each member is one continuation of the ground motion ([`members`]); for
//! each action the engine is forked from one snapshot (its peaks restarted
//! at the fork), the action's brake command is applied at `now`, and the
//! member is fed to the horizon. The part every member shares (the splice
//! before a forecast's envelope starts) is run once per action, and the
//! members fork from the end of it: the same arithmetic, done once. The peaks of the six indicators over the
//! horizon make the member's row; the rows make the [`outlook`].
//!
//! Workers take members in index order from a shared counter, each on its
//! own copy of the engine, at background priority: on a machine whose
//! cores the per-packet path also uses, the look-ahead takes what is left.
//! With a wall-time budget a worker starts a member only when the mean
//! member so far would still finish within it, and abandons a member that
//! runs past it; the outlook then states how many members it rests on.

pub mod members;
pub mod outlook;

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use railquake_core::engine::{Brakes, Engine, InputError, Snapshot, TrainAction};
use railquake_core::forecast::{Forecast, ForecastError};
use railquake_core::package::LIMIT_COUNT;

pub use members::MemberShape;
pub use outlook::{ActionOutlook, DecisionRule, ACTIONS};

/// How a look-ahead runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookaheadConfig {
    /// Members to draw from a forecast.
    pub members: usize,
    /// Fewest members an outlook may rest on (fewer within the budget is
    /// an error, and the decision stays reactive).
    pub min_members: usize,
    /// Horizon from now \[s\]; `None`: to the forecast's strong-motion end
    /// (S arrival + duration), between `min_horizon` and `max_horizon`.
    pub horizon: Option<f64>,
    /// Shortest horizon \[s\].
    pub min_horizon: f64,
    /// Longest horizon \[s\] (a forecast of long shaking is looked at
    /// this far ahead, and again at the next look-ahead).
    pub max_horizon: f64,
    /// How the action is chosen.
    pub rule: DecisionRule,
    /// Seed of the members.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Wall-time budget of one look-ahead; `None`: every member.
    pub budget: Option<Duration>,
    /// Nice value of the workers (0: unchanged).
    pub nice: i32,
    /// Run the workers under SCHED_IDLE (where the OS has it): they then
    /// yield the CPU to the per-packet path at once, not by a weighted
    /// share.
    pub idle_policy: bool,
    /// Oldest forecast accepted \[s\] (infinite: any).
    pub max_forecast_age: f64,
    /// How members are drawn.
    pub shape: MemberShape,
}

impl Default for LookaheadConfig {
    /// 16 members (at least 4), the risk rule at 1 %, both cores, a 1 s
    /// budget, nice 10 and SCHED_IDLE, forecasts up to 30 s old, horizons
    /// of 5 to 60 s.
    fn default() -> Self {
        Self {
            members: 16,
            min_members: 4,
            horizon: None,
            min_horizon: 5.0,
            max_horizon: 60.0,
            rule: DecisionRule::default(),
            seed: 0x5EED,
            threads: 2,
            budget: Some(Duration::from_secs(1)),
            nice: 10,
            idle_policy: true,
            max_forecast_age: 30.0,
            shape: MemberShape::default(),
        }
    }
}

/// The ground motion after now.
#[derive(Clone, Copy, Debug)]
pub enum Continuation<'r> {
    /// Members drawn from a forecast.
    Forecast(&'r Forecast),
    /// One known continuation (samples after now, in order): a record, or
    /// a test's truth.
    Record(&'r [(f64, [f64; 3])]),
}

/// What a look-ahead predicts.
#[derive(Clone, Debug, PartialEq)]
pub struct Outlook {
    /// The fork \[s\].
    pub now: f64,
    /// End of the horizon \[s\].
    pub horizon_end: f64,
    /// Per action, in [`ACTIONS`] order.
    pub actions: [ActionOutlook; 4],
    /// The rule's choice.
    pub recommended: TrainAction,
    /// Members the outlook rests on.
    pub members: usize,
    /// Members asked for.
    pub requested: usize,
    /// Per action (in [`ACTIONS`] order), each member's peaks over the
    /// horizon (every indicator, the core's `LIMIT_NAMES` order), in member
    /// order.
    pub peaks: [Vec<[f64; LIMIT_COUNT]>; 4],
    /// Wall time \[s\].
    pub wall_s: f64,
}

impl Outlook {
    /// The outlook of `action`.
    pub fn of(&self, action: TrainAction) -> &ActionOutlook {
        let k = ACTIONS.iter().position(|a| *a == action).unwrap_or(0);
        &self.actions[k]
    }
}

/// Why a look-ahead gave no outlook (the decision stays reactive, and
/// degraded).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LookaheadError {
    /// A configuration value is out of range.
    #[error("look-ahead configuration: {0} is out of range")]
    Config(&'static str),
    /// The train's brakes are not valid.
    #[error("look-ahead: the train's brakes are not valid")]
    Brakes,
    /// The forecast was refused.
    #[error("look-ahead: {0}")]
    Forecast(ForecastError),
    /// The continuation ends before the first sample after now.
    #[error("look-ahead: no ground motion after t = {now} s")]
    EmptyHorizon {
        /// The fork \[s\].
        now: f64,
    },
    /// The engine refused a member's sample.
    #[error("look-ahead: member {member}: sample at t = {t} s refused: {error}")]
    Refused {
        /// The member.
        member: usize,
        /// The sample's time \[s\].
        t: f64,
        /// The engine's reason.
        error: InputError,
    },
    /// The budget ran out before enough members.
    #[error("look-ahead: {done} members within the {budget_s} s budget, {needed} needed")]
    TooFewMembers {
        /// Members done.
        done: usize,
        /// Members needed.
        needed: usize,
        /// The budget \[s\].
        budget_s: f64,
    },
    /// A worker thread could not start.
    #[error("look-ahead: worker thread: {0}")]
    Thread(String),
}

impl LookaheadConfig {
    fn validate(&self) -> Result<(), LookaheadError> {
        let bad = LookaheadError::Config;
        if self.members == 0 || self.min_members == 0 || self.min_members > self.members {
            return Err(bad("members"));
        }
        if self.horizon.is_some_and(|h| !(h.is_finite() && h > 0.0)) {
            return Err(bad("horizon"));
        }
        if !(self.min_horizon.is_finite() && self.min_horizon > 0.0) {
            return Err(bad("min_horizon"));
        }
        if !(self.max_horizon.is_finite() && self.max_horizon >= self.min_horizon) {
            return Err(bad("max_horizon"));
        }
        if !self.rule.is_valid() {
            return Err(bad("rule"));
        }
        if self.threads == 0 {
            return Err(bad("threads"));
        }
        if !(0..=19).contains(&self.nice) {
            return Err(bad("nice"));
        }
        // Not NaN, not negative; infinite accepts any age.
        if self.max_forecast_age.is_nan() || self.max_forecast_age < 0.0 {
            return Err(bad("max_forecast_age"));
        }
        if !self.shape.is_valid() {
            return Err(bad("shape"));
        }
        Ok(())
    }
}

/// Stack of a worker: an engine is a value of about 0.4 MB.
const WORKER_STACK: usize = 8 << 20;

/// A member's peaks for each action (in [`ACTIONS`] order).
type MemberRow = [[f64; LIMIT_COUNT]; 4];

/// What every worker shares.
struct Shared<'s, 'a> {
    engine: &'s Engine<'a>,
    /// Per action: the engine after the shared prefix, brakes applied and
    /// peaks counted from the fork.
    starts: Vec<Snapshot>,
    /// The action each action's run is the same as within the horizon
    /// (its own index when it is run): see [`same_by_kinematics`].
    same: [usize; 4],
    /// How members are drawn: the configured shape matched to the
    /// forecast's spectrum.
    shape: members::MemberShape,
    /// Time of the last shared sample (the fork itself without a prefix).
    after: f64,
    continuation: Continuation<'s>,
    /// The ground acceleration the engine last took (a forecast member's
    /// splice point).
    last: [f64; 3],
    end: f64,
    cfg: &'s LookaheadConfig,
    next: AtomicUsize,
    member_ns: AtomicU64,
    members_done: AtomicUsize,
    started: Instant,
    rows: Mutex<Vec<(usize, Result<MemberRow, LookaheadError>)>>,
}

/// Runs the look-ahead from the engine's present state; forecast members
/// are spliced onto the last ground sample it took (still ground before
/// any). The members run on linked wheelsets ([`Engine::linked`]): an
/// engine on nonlinear contact forks a linked copy, some 6× cheaper per
/// member (docs/engine.md, "Nonlinear contact").
pub fn look_ahead(
    engine: &Engine<'_>,
    brakes: &Brakes,
    continuation: Continuation<'_>,
    cfg: &LookaheadConfig,
) -> Result<Outlook, LookaheadError> {
    cfg.validate()?;
    if !brakes.is_valid() {
        return Err(LookaheadError::Brakes);
    }
    let linked = engine.linked();
    let engine = &linked;
    let now = engine.time();
    let last = engine.last_sample().map_or([0.0; 3], |s| s.1);
    let (end, requested) = match continuation {
        Continuation::Forecast(f) => {
            f.validate(now, cfg.max_forecast_age)
                .map_err(LookaheadError::Forecast)?;
            let end = cfg.horizon.map_or_else(
                || {
                    members::strong_motion_end(f)
                        .min(now + cfg.max_horizon)
                        .max(now + cfg.min_horizon)
                },
                |h| now + h,
            );
            (end, cfg.members)
        }
        Continuation::Record(samples) => {
            let last_t = samples.last().map_or(now, |s| s.0);
            (cfg.horizon.map_or(last_t, |h| last_t.min(now + h)), 1)
        }
    };
    if end <= now {
        return Err(LookaheadError::EmptyHorizon { now });
    }
    let started = Instant::now();
    let shape = match continuation {
        Continuation::Forecast(f) => members::matched_to(&cfg.shape, f),
        Continuation::Record(_) => cfg.shape,
    };
    let prefix = match continuation {
        Continuation::Forecast(f) => {
            let until = members::shared_until(&shape, f).min(end);
            let mut p = members::forecast_member(
                &shape,
                f,
                (now, last),
                until,
                (
                    engine.triggers().pga(),
                    engine.config().max_ground_acceleration,
                ),
                (cfg.seed, 0),
            );
            p.retain(|s| s.0 < until);
            p
        }
        Continuation::Record(_) => Vec::new(),
    };
    let same = same_by_kinematics(engine, brakes, end);
    let starts = action_starts(engine, brakes, (&prefix, same), cfg, started)?;
    let shared = Shared {
        engine,
        starts,
        same,
        shape,
        after: prefix.last().map_or(now, |s| s.0),
        continuation,
        last,
        end,
        cfg,
        next: AtomicUsize::new(0),
        member_ns: AtomicU64::new(0),
        members_done: AtomicUsize::new(0),
        started,
        rows: Mutex::new(Vec::with_capacity(requested)),
    };
    let threads = cfg.threads.min(requested);
    // Each worker is joined here: one that panicked is an error of the
    // look-ahead (the decision degrades), not a panic of its caller.
    let spawned: Result<(), LookaheadError> = std::thread::scope(|scope| {
        let mut workers = Vec::with_capacity(threads);
        let mut failed = None;
        for w in 0..threads {
            match std::thread::Builder::new()
                .name(format!("lookahead-{w}"))
                .stack_size(WORKER_STACK)
                .spawn_scoped(scope, || work(&shared, requested))
            {
                Ok(h) => workers.push(h),
                Err(e) => failed = Some(LookaheadError::Thread(e.to_string())),
            }
        }
        for h in workers {
            if h.join().is_err() {
                failed = Some(LookaheadError::Thread("a member worker panicked".into()));
            }
        }
        failed.map_or(Ok(()), Err)
    });
    spawned?;
    let mut rows = shared.rows.into_inner().unwrap_or_else(|e| e.into_inner());
    rows.sort_by_key(|(k, _)| *k);
    let mut peaks: [Vec<[f64; LIMIT_COUNT]>; 4] = Default::default();
    for (_, row) in rows {
        let row = row?;
        for (p, r) in peaks.iter_mut().zip(row) {
            p.push(r);
        }
    }
    let done = peaks[0].len();
    let needed = cfg.min_members.min(requested);
    if done < needed {
        return Err(LookaheadError::TooFewMembers {
            done,
            needed,
            budget_s: cfg.budget.map_or(f64::INFINITY, |b| b.as_secs_f64()),
        });
    }
    let limits = engine.config().limits;
    let mut actions = [ActionOutlook {
        action: TrainAction::Continue,
        p_exceed: [0.0; LIMIT_COUNT],
        p_danger: 0.0,
        dangerous: 0,
        members: 0,
        median: [0.0; LIMIT_COUNT],
        p90: [0.0; LIMIT_COUNT],
    }; 4];
    for (k, slot) in actions.iter_mut().enumerate() {
        if let Some(o) = ActionOutlook::of(ACTIONS[k], &peaks[k], &limits) {
            *slot = o;
        }
    }
    Ok(Outlook {
        now,
        horizon_end: end,
        recommended: outlook::recommend(&actions, outlook::same_runs(&peaks), &cfg.rule),
        actions,
        members: done,
        requested,
        peaks,
        wall_s: shared.started.elapsed().as_secs_f64(),
    })
}

/// Lowers the calling worker's priority as configured. Best effort: a
/// thread left at normal priority computes the same outlook.
fn into_background(cfg: &LookaheadConfig) {
    if cfg.nice > 0 {
        let _ = crate::placement::background_priority(cfg.nice);
    }
    if cfg.idle_policy {
        let _ = crate::placement::idle_policy();
    }
}

/// Per action, the engine forked at now with the action's brake command,
/// its peaks restarted, fed `prefix`, in [`ACTIONS`] order (the actions
/// spread over the configured threads); abandoned, like a member, when the
/// budget from `started` runs out.
fn action_starts(
    engine: &Engine<'_>,
    brakes: &Brakes,
    (prefix, same): (&[(f64, [f64; 3])], [usize; 4]),
    cfg: &LookaheadConfig,
    started: Instant,
) -> Result<Vec<Snapshot>, LookaheadError> {
    let threads = cfg.threads;
    let now = engine.time();
    let start = |action: TrainAction| -> Result<Snapshot, LookaheadError> {
        let mut e = engine.clone();
        e.reset_peaks();
        let refused = |t: f64| {
            move |error| LookaheadError::Refused {
                member: 0,
                t,
                error,
            }
        };
        if let Some(command) = brakes.command(action, now) {
            e.apply_brakes(command).map_err(refused(now))?;
        }
        for (j, &(t, a)) in prefix.iter().enumerate() {
            let over = |b: Duration| started.elapsed() > b;
            if j % BUDGET_CHECK_EVERY == 0 && cfg.budget.is_some_and(over) {
                return Err(LookaheadError::TooFewMembers {
                    done: 0,
                    needed: cfg.min_members,
                    budget_s: cfg.budget.map_or(f64::INFINITY, |b| b.as_secs_f64()),
                });
            }
            e.push_ground(t, a).map_err(refused(t))?;
        }
        Ok(e.snapshot())
    };
    let threads = threads.clamp(1, ACTIONS.len());
    let mut out: Vec<Option<Result<Snapshot, LookaheadError>>> =
        (0..ACTIONS.len()).map(|_| None).collect();
    std::thread::scope(|scope| -> Result<(), LookaheadError> {
        let mut handles = Vec::new();
        for w in 0..threads {
            let start = &start;
            let handle = std::thread::Builder::new()
                .name(format!("lookahead-start-{w}"))
                .stack_size(WORKER_STACK)
                .spawn_scoped(scope, move || {
                    into_background(cfg);
                    (w..ACTIONS.len())
                        .step_by(threads)
                        .filter(|&k| same[k] == k)
                        .map(|k| (k, start(ACTIONS[k])))
                        .collect::<Vec<_>>()
                })
                .map_err(|e| LookaheadError::Thread(e.to_string()))?;
            handles.push(handle);
        }
        for h in handles {
            let done = h
                .join()
                .map_err(|_| LookaheadError::Thread("a prefix worker panicked".into()))?;
            for (k, r) in done {
                out[k] = Some(r);
            }
        }
        Ok(())
    })?;
    // An action the same as another starts from that one's state.
    for k in 0..ACTIONS.len() {
        if same[k] != k {
            out[k] = match &out[same[k]] {
                Some(Ok(snapshot)) => Some(Ok(snapshot.clone())),
                _ => None,
            };
        }
    }
    out.into_iter()
        .map(|r| r.unwrap_or_else(|| Err(LookaheadError::Thread("a prefix was not run".into()))))
        .collect()
}

/// Which action each action's run is the same as within the horizon
/// ending at `end`, from the train's kinematics alone (its own index when
/// it must be run): for a train cruising (no brake in force, no
/// acceleration) faster than the Caution speed, a Caution whose slow-down,
/// t + τ + (v − v_c)/a_service, ends at or after the horizon is the
/// service brake over it, bit for bit (the two decelerate alike until the
/// Caution's target), so it is ServiceBrake and members run three actions,
/// not four. (A Caution of a train already slower than its target does
/// nothing either, but its run is Continue's only to the coupling
/// iteration's tolerance, not bit for bit: it is run.)
fn same_by_kinematics(engine: &Engine<'_>, brakes: &Brakes, end: f64) -> [usize; 4] {
    let mut same = [0, 1, 2, 3];
    let motion = engine.train_motion();
    let state = engine.train_state();
    if motion.brake.is_some() || state.acceleration != 0.0 {
        return same;
    }
    let slowed = state.t
        + brakes.build_up_delay
        + (state.speed - brakes.caution_speed) / brakes.service_deceleration;
    if state.speed > brakes.caution_speed && slowed >= end {
        same[1] = 2;
    }
    same
}

/// One worker: members in index order until none is left or the budget
/// would be overrun.
fn work(shared: &Shared<'_, '_>, requested: usize) {
    let cfg = shared.cfg;
    into_background(cfg);
    let mut engine = shared.engine.clone();
    loop {
        if let Some(budget) = cfg.budget {
            let done = shared.members_done.load(Ordering::Acquire) as u64;
            let mean_ns = shared
                .member_ns
                .load(Ordering::Acquire)
                .checked_div(done)
                .unwrap_or(0);
            if shared.started.elapsed() + Duration::from_nanos(mean_ns) > budget {
                return;
            }
        }
        let k = shared.next.fetch_add(1, Ordering::AcqRel);
        if k >= requested {
            return;
        }
        let started = Instant::now();
        let row = match run_member(shared, &mut engine, k) {
            Ok(Some(row)) => Ok(row),
            // Abandoned at the budget: not a member of the outlook.
            Ok(None) => return,
            Err(e) => Err(e),
        };
        shared
            .member_ns
            .fetch_add(started.elapsed().as_nanos() as u64, Ordering::AcqRel);
        shared.members_done.fetch_add(1, Ordering::AcqRel);
        let failed = row.is_err();
        if let Ok(mut rows) = shared.rows.lock() {
            rows.push((k, row));
        }
        if failed {
            return;
        }
    }
}

/// Samples between two looks at the budget inside a member.
const BUDGET_CHECK_EVERY: usize = 64;

/// Member `k`'s peaks for each action; `None` when the budget ran out
/// during it (the member is abandoned: the look-ahead ends within its
/// budget whatever a member costs).
fn run_member(
    shared: &Shared<'_, '_>,
    engine: &mut Engine<'_>,
    k: usize,
) -> Result<Option<MemberRow>, LookaheadError> {
    let now = shared.engine.time();
    let drawn;
    let samples: &[(f64, [f64; 3])] = match shared.continuation {
        Continuation::Forecast(f) => {
            drawn = members::forecast_member(
                &shared.shape,
                f,
                (now, shared.last),
                shared.end,
                (
                    shared.engine.triggers().pga(),
                    shared.engine.config().max_ground_acceleration,
                ),
                (shared.cfg.seed, k as u64),
            );
            &drawn
        }
        Continuation::Record(samples) => samples,
    };
    let mut rows = [[0.0; LIMIT_COUNT]; 4];
    for (k_action, (row, start)) in rows.iter_mut().zip(&shared.starts).enumerate() {
        if shared.same[k_action] != k_action {
            continue;
        }
        engine.restore(start);
        let fed = samples
            .iter()
            .filter(|(t, _)| *t > shared.after && *t <= shared.end);
        for (j, &(t, a)) in fed.enumerate() {
            let over = |b: Duration| shared.started.elapsed() > b;
            if j % BUDGET_CHECK_EVERY == 0 && shared.cfg.budget.is_some_and(over) {
                return Ok(None);
            }
            engine
                .push_ground(t, a)
                .map_err(|error| LookaheadError::Refused {
                    member: k,
                    t,
                    error,
                })?;
        }
        *row = engine.peaks().all_values();
    }
    for k_action in 0..rows.len() {
        rows[k_action] = rows[shared.same[k_action]];
    }
    Ok(Some(rows))
}

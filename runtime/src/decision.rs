//! The decision service: one core engine per monitored bridge, fed by its
//! station's ground packets and its track's train states, publishing an
//! advisory after every packet. It blocks on one WaitSet — a deadline on each
//! ground stream (a stream silent for longer is stale), a notification on each
//! train stream — and never polls. An advisory is published after every
//! packet, and at once whenever a sample changes the level or the health.
//!
//! Every packet is validated before the core sees it; sequence numbers catch
//! gaps, duplicates and reordering (reported to the engine as faults, so the
//! advisory degrades and fails safe to at least Caution); a stale stream
//! republishes the last advisory, degraded, and so does every report of an
//! unhealthy station stream from its ingest (`health/<station>`). Nothing a publisher sends can
//! stop the service: bad input is counted and answered, never unwrapped.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use iceoryx2::prelude::*;
use railquake_core::advisory::{Advisory, Reasons};
use railquake_core::engine::{Brakes, Engine, TrainState};

use crate::ingest::health::flag_text;
use crate::live::telemetry::{Observation, StationView, Telemetry, MAX_STATIONS};
use crate::lookahead::LookaheadConfig;
use crate::payload::{
    AdvisoryPacket, ForecastPacket, GroundPacket, StationHealthPacket, TrainStatePacket,
};
use crate::predictive::{Predictive, PredictiveStats, TableSetup};
use crate::services::{Names, Receiver, Sender, TransportError};
use crate::stations::StationSet;

/// One monitored bridge: its engine and its streams' names.
pub struct Bridge<'a> {
    /// Bridge name (the advisory service's).
    pub name: String,
    /// Model id published with every advisory.
    pub model: u32,
    /// Station whose ground packets drive it.
    pub station: u32,
    /// Stations that take over, in this order, when the one in use fails
    /// (see `stations`).
    pub standby: Vec<u32>,
    /// Track whose train states it follows.
    pub track: String,
    /// The train whose states it takes (the train-state packets'
    /// `consist`); a state of another is refused. None: any on its track.
    pub train_id: Option<u32>,
    /// The engine.
    pub engine: Engine<'a>,
    /// Predictive advisories from the forecasts of a site, if configured.
    pub prediction: Option<PredictionSetup>,
}

/// What a bridge's predictive advisories need.
#[derive(Clone, Debug)]
pub struct PredictionSetup {
    /// Site whose forecasts (`forecast/<site>`) the bridge follows.
    pub site: String,
    /// The train's brakes (without them every forecast is refused).
    pub brakes: Option<Brakes>,
    /// How the look-ahead runs.
    pub lookahead: LookaheadConfig,
    /// The bridge's decision table (checked against its package and
    /// train), or why it was refused; none: the look-ahead answers.
    pub table: Option<Result<TableSetup, String>>,
}

/// A train state whose head is this far behind the last one taken is
/// refused: a train runs forward along its track, and a localisation
/// (balises, odometry) is good to a few metres \[m\].
pub const MAX_BACKWARD_M: f64 = 10.0;

/// Packet timings kept in [`ServiceStats::compute_ns`] (8 MB).
pub const MAX_TIMINGS: usize = 1_000_000;

/// What the service counted.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ServiceStats {
    /// Ground packets accepted.
    pub packets: u64,
    /// Packets refused by validation.
    pub invalid: u64,
    /// Sequence gaps seen (packets missing).
    pub gaps: u64,
    /// Duplicate or out-of-order packets dropped.
    pub out_of_order: u64,
    /// Deadlines missed (stale stream).
    pub stale: u64,
    /// Advisories published.
    pub advisories: u64,
    /// Wall time of each ground packet from receipt to its advisory's
    /// publication \[ns\] (validation, the engine's steps, publishing); the
    /// first [`MAX_TIMINGS`] packets only, so that a long-running service
    /// does not grow.
    pub compute_ns: Vec<u64>,
    /// Forecasts and look-aheads, over every bridge.
    pub prediction: PredictiveStats,
    /// The last refusal of a forecast or a look-ahead (bridge: reason).
    pub last_prediction_refusal: Option<String>,
    /// Station health reports received.
    pub station_reports: u64,
    /// Of them, reports of an unhealthy stream (each degrades the advisory).
    pub station_fault_reports: u64,
    /// Every station health flag seen (see `ingest::health`).
    pub station_flags_seen: u32,
    /// Switches to a standby station.
    pub failovers: u64,
    /// Publishers seen to start again (numbering from below, later in
    /// time).
    pub restarts: u64,
}

/// A bridge's streams (borrowed by the WaitSet's guards).
struct Streams {
    /// Per station, in the `StationSet`'s order.
    ground: Vec<Receiver<GroundPacket>>,
    health: Vec<Receiver<StationHealthPacket>>,
    train: Receiver<TrainStatePacket>,
    forecast: Option<Receiver<ForecastPacket>>,
    out: Sender<AdvisoryPacket>,
}

/// A bridge's mutable state.
struct Running<'a> {
    bridge: Bridge<'a>,
    stations: StationSet,
    published: u64,
    predictive: Option<Predictive>,
    /// The service's telemetry and this bridge's index in it.
    live: Option<(Arc<Telemetry>, usize)>,
    /// The head position of the last train state taken \[m\].
    last_train_s: Option<f64>,
}

impl Running<'_> {
    /// The advisory to publish: the engine's, joined with the prediction.
    fn advisory(&self) -> Advisory {
        let reactive = self.bridge.engine.advisory();
        self.predictive
            .as_ref()
            .map_or(reactive, |p| p.advisory(reactive))
    }

    fn publish(
        &mut self,
        out: &Sender<AdvisoryPacket>,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError> {
        let e = &self.bridge.engine;
        let mut packet = AdvisoryPacket::from_state(
            self.published,
            e.time(),
            self.advisory(),
            e.config().limits.decide_on,
            &e.last_step().worst,
            e.peaks(),
            [e.triggers().pga(), e.triggers().si_cmps()],
            self.bridge.model,
        );
        packet.reactive_level = e.advisory().level as u8;
        if let Some(p) = &self.predictive {
            let (state, outlook) = p.status();
            packet.prediction = state;
            if let Some(o) = outlook {
                packet.p_danger = o.p_danger;
                packet.prediction_t_ns = (o.now * 1e9).round() as i64;
                packet.prediction_members = o.members.min(usize::from(u16::MAX)) as u16;
                packet.predicted = o.action as u8;
                packet.prediction_source = o.source as u8;
            }
        }
        out.send(packet)?;
        self.published += 1;
        stats.advisories += 1;
        if let Some((live, k)) = &self.live {
            live.observe(self.observation(*k, packet));
        }
        Ok(())
    }

    /// What the observers are shown of a published advisory.
    fn observation(&self, bridge: usize, advisory: AdvisoryPacket) -> Observation {
        let e = &self.bridge.engine;
        let (s_head, speed, _) = e.train_motion().at(e.time());
        let mut stations = [StationView::default(); MAX_STATIONS];
        let n_stations = self.stations.views(&mut stations);
        Observation {
            bridge,
            advisory,
            ground: e.last_sample().map_or([f64::NAN; 3], |(_, a)| a),
            train: [s_head, speed],
            stations,
            n_stations,
        }
    }

    /// Validates, orders and feeds one ground packet of the station in use
    /// (its samples up to `after` skipped: a standby's kept packets after a
    /// switch); an advisory goes out at once whenever a sample changes the
    /// level or the health (with the indicators of that very step: what
    /// caused it), and one after the packet.
    fn ground_packet(
        &mut self,
        p: &GroundPacket,
        after: Option<f64>,
        out: &Sender<AdvisoryPacket>,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError> {
        let engine = &mut self.bridge.engine;
        if let Err(e) = p.validate() {
            log::warn!(
                "{}: ground packet {} refused: {e}",
                self.bridge.name,
                p.sequence
            );
            stats.invalid += 1;
            engine.report_fault(e.fault());
            return self.publish(out, stats);
        }
        // A publisher started again numbers from 0, on the same clock: a
        // packet numbered below the expected one but later than every
        // sample taken is a new run of the stream, not a repeat.
        let later = engine
            .last_sample()
            .is_none_or(|(t, _)| p.time_of(0) > t + 1e-9);
        let next_sequence = self.stations.next_sequence();
        match *next_sequence {
            Some(next) if p.sequence < next && later => {
                log::warn!(
                    "{}: ground packet {} after {next} but later in time: the publisher started again",
                    self.bridge.name,
                    p.sequence
                );
                stats.restarts += 1;
                engine.report_fault(Reasons::SEQUENCE_GAP);
            }
            Some(next) if p.sequence < next => {
                log::warn!(
                    "{}: ground packet {} out of order (expected {next})",
                    self.bridge.name,
                    p.sequence
                );
                stats.out_of_order += 1;
                engine.report_fault(Reasons::OUT_OF_ORDER);
                return self.publish(out, stats);
            }
            Some(next) if p.sequence > next => {
                log::warn!(
                    "{}: {} ground packet(s) missing before {}",
                    self.bridge.name,
                    p.sequence - next,
                    p.sequence
                );
                stats.gaps += p.sequence - next;
                engine.report_fault(Reasons::SEQUENCE_GAP);
            }
            _ => {}
        }
        *next_sequence = Some(p.sequence + 1);
        stats.packets += 1;
        for (i, a) in p.samples.iter().take(p.n as usize).enumerate() {
            if after.is_some_and(|t| p.time_of(i) <= t + 1e-9) {
                continue;
            }
            let before = self.advisory();
            // Refused samples degrade the advisory inside the engine.
            let _ = self.bridge.engine.push_ground(p.time_of(i), *a);
            let after = self.advisory();
            let last = i + 1 == p.n as usize;
            if !last && (after.level != before.level || after.health != before.health) {
                self.publish(out, stats)?;
            }
        }
        self.publish(out, stats)
    }

    /// A health report of station `j`: an unhealthy stream in use is a
    /// fault (the advisory degrades, published at once) and a reason to
    /// switch to a standby; a change is logged by name.
    fn health_packet(
        &mut self,
        j: usize,
        p: &StationHealthPacket,
        out: &Sender<AdvisoryPacket>,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError> {
        let previous = self.stations.flags(j);
        stats.station_reports += 1;
        stats.station_flags_seen |= p.flags;
        if p.flags != previous {
            log::warn!(
                "{}: station {} {}",
                self.bridge.name,
                p.station,
                flag_text(p.flags)
            );
        }
        self.stations.health(j, p.flags);
        if p.flags == 0 {
            return Ok(());
        }
        stats.station_fault_reports += 1;
        if self.stations.is_active(j) {
            self.bridge.engine.report_fault(Reasons::STATION_FAULT);
            self.publish(out, stats)?;
        }
        self.fail_over(out, stats)
    }

    /// Switches to a healthy standby if the station in use is not, and
    /// feeds its kept packets from the engine's last sample on.
    fn fail_over(
        &mut self,
        out: &Sender<AdvisoryPacket>,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError> {
        let Some(switch) = self.stations.fail_over() else {
            return Ok(());
        };
        log::warn!(
            "{}: station {} failed: station {} takes over ({} packets kept)",
            self.bridge.name,
            switch.from,
            switch.to,
            switch.held.len()
        );
        stats.failovers += 1;
        let after = self.bridge.engine.last_sample().map(|(t, _)| t);
        for p in &switch.held {
            self.ground_packet(p, after, out, stats)?;
        }
        Ok(())
    }

    /// A train state: validated, of the bridge's train (if it names one),
    /// not behind the last one taken by more than [`MAX_BACKWARD_M`]; a
    /// refused state degrades the advisory (`BAD_TRAIN_STATE`).
    fn train_packet(&mut self, p: &TrainStatePacket, stats: &mut ServiceStats) {
        let engine = &mut self.bridge.engine;
        if let Err(e) = p.validate() {
            stats.invalid += 1;
            engine.report_fault(e.fault());
            return;
        }
        let refusal = match (self.bridge.train_id, self.last_train_s) {
            (Some(id), _) if p.consist != id => Some(format!(
                "train {} on track {}: this bridge follows train {id}",
                p.consist, self.bridge.track
            )),
            (_, Some(s)) if p.s_head < s - MAX_BACKWARD_M => Some(format!(
                "train {}: its head at {:.1} m, {:.1} m behind its last state",
                p.consist,
                p.s_head,
                s - p.s_head
            )),
            _ => None,
        };
        if let Some(why) = refusal {
            log::warn!(
                "{}: train state {} refused: {why}",
                self.bridge.name,
                p.sequence
            );
            stats.invalid += 1;
            engine.report_fault(Reasons::BAD_TRAIN_STATE);
            return;
        }
        let state = TrainState {
            t: p.t_ns as f64 * 1e-9,
            s_head: p.s_head,
            speed: p.speed,
            acceleration: p.acceleration,
        };
        if engine.set_train_state(state).is_err() {
            stats.invalid += 1;
        } else {
            self.last_train_s = Some(p.s_head);
        }
    }

    /// A forecast for the bridge's site: checked by the predictive side (a
    /// refusal degrades the advisory, published at once).
    fn forecast_packet(
        &mut self,
        p: &ForecastPacket,
        out: &Sender<AdvisoryPacket>,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError> {
        let train = self.bridge.engine.train_state();
        if let Some(pred) = &mut self.predictive {
            pred.on_forecast(p.forecast(), train);
        }
        self.publish(out, stats)
    }

    /// Between wake-ups: takes a finished outlook (published at once),
    /// expires what is over, and starts a look-ahead when one is due.
    fn predict<'scope, 'env: 'scope>(
        &mut self,
        scope: &'scope std::thread::Scope<'scope, 'env>,
        out: &Sender<AdvisoryPacket>,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError>
    where
        Self: 'env,
    {
        let now = self.bridge.engine.time();
        let Some(pred) = &mut self.predictive else {
            return Ok(());
        };
        let changed = pred.poll(now);
        pred.expire(now);
        // A look-ahead forks from a state that has taken a sample.
        if self.bridge.engine.last_sample().is_some() && pred.due(now) {
            pred.launch(scope, &self.bridge.engine);
        }
        if changed {
            self.publish(out, stats)?;
        }
        Ok(())
    }
}

/// A bridge's WaitSet attachments: its stations' ground streams (with the
/// deadline), its train stream, its stations' health and its forecasts.
struct Guards<'w, 'a> {
    ground: Vec<WaitSetGuard<'w, 'a, ipc::Service>>,
    train: WaitSetGuard<'w, 'a, ipc::Service>,
    health: Vec<WaitSetGuard<'w, 'a, ipc::Service>>,
    forecast: Option<WaitSetGuard<'w, 'a, ipc::Service>>,
}

/// Runs the service until `stop` is set: `deadline` is how long a ground
/// stream may stay silent before it is stale. `ready` is set once every
/// stream is open (a publisher started after it loses nothing). With
/// `live`, the service keeps its counts there and hands it every advisory
/// it publishes (`live::telemetry`: never waiting for an observer).
pub fn serve(
    node: &Node<ipc::Service>,
    names: &Names,
    bridges: Vec<Bridge<'_>>,
    deadline: Duration,
    (ready, stop): (&AtomicBool, &AtomicBool),
    live: Option<Arc<Telemetry>>,
) -> Result<ServiceStats, TransportError> {
    let (streams, mut running) = open_streams(node, names, bridges, live.as_ref())?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| transport("waitset", e))?;
    let guards = streams
        .iter()
        .map(|s| attach(&waitset, s, deadline))
        .collect::<Result<Vec<_>, _>>()?;
    log::info!(
        "decision service: {} bridge(s) under {}",
        running.len(),
        names.advisory("*")
    );
    ready.store(true, Ordering::Release);
    let mut stats = ServiceStats::default();
    let mut events: Vec<(usize, Wake)> = Vec::new();
    // Look-aheads run on threads of this scope: they borrow the engines'
    // packages, and the scope joins them before the service returns.
    std::thread::scope(|scope| -> Result<(), TransportError> {
        let mut serve_loop = || -> Result<(), TransportError> {
            while !stop.load(Ordering::Relaxed) {
                events.clear();
                let on_event = |id: WaitSetAttachmentId<ipc::Service>| {
                    wakes(&id, &guards, &mut events);
                    CallbackProgression::Continue
                };
                // While a look-ahead runs, wake often enough to publish its
                // outlook soon after it is ready.
                let pending = running
                    .iter()
                    .any(|r| r.predictive.as_ref().is_some_and(Predictive::running));
                let timeout = Duration::from_millis(if pending { 10 } else { 100 });
                waitset
                    .wait_and_process_once_with_timeout(on_event, timeout)
                    .map_err(|e| transport("wait", e))?;
                for &(k, wake) in &events {
                    running[k].wake(&streams[k], wake, &mut stats)?;
                }
                for (s, r) in streams.iter().zip(running.iter_mut()) {
                    r.predict(scope, &s.out, &mut stats)?;
                }
                if let Some(live) = &live {
                    live.beat(&stats);
                    for (k, r) in running.iter().enumerate() {
                        if let Some(p) = &r.predictive {
                            live.prediction(k, &p.stats);
                        }
                    }
                }
            }
            Ok(())
        };
        let result = serve_loop();
        // The look-ahead threads end with their job channels; the scope
        // waits for them, so the channels close after an error too.
        for r in running.iter_mut() {
            if let Some(p) = &mut r.predictive {
                p.stop_worker();
            }
        }
        result
    })?;
    for r in &running {
        r.add_prediction_stats(&mut stats);
    }
    Ok(stats)
}

/// Every bridge's streams opened, and its running state.
fn open_streams<'a>(
    node: &Node<ipc::Service>,
    names: &Names,
    bridges: Vec<Bridge<'a>>,
    live: Option<&Arc<Telemetry>>,
) -> Result<(Vec<Streams>, Vec<Running<'a>>), TransportError> {
    let mut streams = Vec::with_capacity(bridges.len());
    let mut running = Vec::with_capacity(bridges.len());
    for (k, bridge) in bridges.into_iter().enumerate() {
        let forecast = match &bridge.prediction {
            Some(setup) => Some(Receiver::open(node, &names.forecast(&setup.site))?),
            None => None,
        };
        let stations = StationSet::new(bridge.station, &bridge.standby);
        let ids = stations.ids();
        streams.push(Streams {
            ground: ids
                .iter()
                .map(|id| Receiver::open(node, &names.ground(*id)))
                .collect::<Result<_, _>>()?,
            health: ids
                .iter()
                .map(|id| Receiver::open(node, &names.health(*id)))
                .collect::<Result<_, _>>()?,
            train: Receiver::open(node, &names.train(&bridge.track))?,
            forecast,
            out: Sender::open(node, &names.advisory(&bridge.name))?,
        });
        let predictive = bridge
            .prediction
            .as_ref()
            .map(|setup| Predictive::new(setup.lookahead, setup.brakes, setup.table.clone()));
        running.push(Running {
            bridge,
            stations,
            published: 0,
            predictive,
            live: live.map(|t| (Arc::clone(t), k)),
            last_train_s: None,
        });
    }
    Ok((streams, running))
}

/// A bridge's streams attached to `waitset`, the ground ones with
/// `deadline`.
fn attach<'w, 'a>(
    waitset: &'w WaitSet<ipc::Service>,
    s: &'a Streams,
    deadline: Duration,
) -> Result<Guards<'w, 'a>, TransportError> {
    let attached = |e| transport("attach", e);
    Ok(Guards {
        ground: s
            .ground
            .iter()
            .map(|g| waitset.attach_deadline(g.listener(), deadline))
            .collect::<Result<Vec<_>, _>>()
            .map_err(attached)?,
        train: waitset
            .attach_notification(s.train.listener())
            .map_err(attached)?,
        health: s
            .health
            .iter()
            .map(|h| waitset.attach_notification(h.listener()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(attached)?,
        forecast: match &s.forecast {
            Some(f) => Some(
                waitset
                    .attach_notification(f.listener())
                    .map_err(attached)?,
            ),
            None => None,
        },
    })
}

/// What woke the WaitSet at attachment `id`: (bridge, wake) pairs.
fn wakes(
    id: &WaitSetAttachmentId<ipc::Service>,
    guards: &[Guards<'_, '_>],
    events: &mut Vec<(usize, Wake)>,
) {
    for (k, g) in guards.iter().enumerate() {
        for (j, ground) in g.ground.iter().enumerate() {
            if id.has_event_from(ground) {
                events.push((k, Wake::Ground(j)));
            } else if id.has_missed_deadline(ground) {
                events.push((k, Wake::Stale(j)));
            }
        }
        for (j, h) in g.health.iter().enumerate() {
            if id.has_event_from(h) {
                events.push((k, Wake::Health(j)));
            }
        }
        if id.has_event_from(&g.train) {
            events.push((k, Wake::Train));
        } else if g.forecast.as_ref().is_some_and(|f| id.has_event_from(f)) {
            events.push((k, Wake::Forecast));
        }
    }
}

impl Running<'_> {
    /// Handles one wake of this bridge's streams `s`.
    fn wake(
        &mut self,
        s: &Streams,
        wake: Wake,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError> {
        match wake {
            Wake::Ground(j) => {
                for p in s.ground[j].drain()? {
                    self.stations.arrived(j, &p);
                    if !self.stations.is_active(j) {
                        continue;
                    }
                    let started = std::time::Instant::now();
                    self.ground_packet(&p, None, &s.out, stats)?;
                    let compute_ns = started.elapsed().as_nanos() as u64;
                    if stats.compute_ns.len() < MAX_TIMINGS {
                        stats.compute_ns.push(compute_ns);
                    }
                    if let Some((live, _)) = &self.live {
                        live.compute.observe_ns(compute_ns);
                        if let Some(age) = utc_age_ns(&p) {
                            live.packet_age.observe_ns(age);
                        }
                    }
                }
            }
            Wake::Stale(j) => {
                self.stations.stale(j);
                if self.stations.is_active(j) {
                    log::warn!("{}: ground stream stale", self.bridge.name);
                    stats.stale += 1;
                    self.bridge.engine.report_fault(Reasons::STALE_STREAM);
                    self.publish(&s.out, stats)?;
                }
                self.fail_over(&s.out, stats)?;
            }
            Wake::Health(j) => {
                for p in s.health[j].drain()? {
                    self.health_packet(j, &p, &s.out, stats)?;
                }
            }
            Wake::Train => {
                for p in s.train.drain()? {
                    self.train_packet(&p, stats);
                }
            }
            Wake::Forecast => {
                if let Some(f) = &s.forecast {
                    for p in f.drain()? {
                        self.forecast_packet(&p, &s.out, stats)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// Adds this bridge's look-ahead counts (and its last refusal) to
    /// `stats`.
    fn add_prediction_stats(&self, stats: &mut ServiceStats) {
        if let Some(p) = &self.predictive {
            let (a, b) = (&mut stats.prediction, p.stats);
            a.forecasts += b.forecasts;
            a.refused_forecasts += b.refused_forecasts;
            a.launched += b.launched;
            a.outlooks += b.outlooks;
            a.failed += b.failed;
            a.table_answers += b.table_answers;
            a.table_misses += b.table_misses;
            if let Some(why) = &p.last_refusal {
                stats.last_prediction_refusal = Some(format!("{}: {why}", self.bridge.name));
            }
        }
    }
}

/// Records dated before this are not on the UTC clock (a replay's clock
/// starts at the record's zero) \[ns since 1970, 2000-01-01\].
const UTC_CLOCK_FROM_NS: i64 = 946_684_800_000_000_000;

/// How long after its last sample a packet's advisory went out \[ns\], for
/// a stream on the UTC clock (None otherwise, or for a packet dated ahead).
fn utc_age_ns(p: &GroundPacket) -> Option<u64> {
    let last_ns = p.t0_ns + (f64::from(p.n.saturating_sub(1)) / p.sample_rate_hz * 1e9) as i64;
    if p.t0_ns < UTC_CLOCK_FROM_NS {
        return None;
    }
    let now_ns = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .ok()?
        .as_nanos() as i64;
    u64::try_from(now_ns - last_ns).ok()
}

/// Why the WaitSet woke for a bridge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wake {
    Ground(usize),
    Stale(usize),
    Train,
    Health(usize),
    Forecast,
}

fn transport(what: &str, e: impl core::fmt::Debug) -> TransportError {
    TransportError {
        what: what.to_string(),
        detail: format!("{e:?}"),
    }
}

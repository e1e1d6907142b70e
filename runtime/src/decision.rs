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
//! republishes the last advisory, degraded. Nothing a publisher sends can
//! stop the service: bad input is counted and answered, never unwrapped.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use iceoryx2::prelude::*;
use railquake_core::advisory::Reasons;
use railquake_core::engine::{Engine, TrainState};

use crate::payload::{AdvisoryPacket, GroundPacket, TrainStatePacket};
use crate::services::{Names, Receiver, Sender, TransportError};

/// One monitored bridge: its engine and its streams' names.
pub struct Bridge<'a> {
    /// Bridge name (the advisory service's).
    pub name: String,
    /// Model id published with every advisory.
    pub model: u32,
    /// Station whose ground packets drive it.
    pub station: u32,
    /// Track whose train states it follows.
    pub track: String,
    /// The engine.
    pub engine: Engine<'a>,
}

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
}

/// A bridge's streams (borrowed by the WaitSet's guards).
struct Streams {
    ground: Receiver<GroundPacket>,
    train: Receiver<TrainStatePacket>,
    out: Sender<AdvisoryPacket>,
}

/// A bridge's mutable state.
struct Running<'a> {
    bridge: Bridge<'a>,
    next_sequence: Option<u64>,
    published: u64,
}

impl Running<'_> {
    fn publish(
        &mut self,
        out: &Sender<AdvisoryPacket>,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError> {
        let e = &self.bridge.engine;
        let packet = AdvisoryPacket::from_state(
            self.published,
            e.time(),
            e.advisory(),
            &e.last_step().worst,
            e.peaks(),
            [e.triggers().pga(), e.triggers().si_cmps()],
            self.bridge.model,
        );
        out.send(packet)?;
        self.published += 1;
        stats.advisories += 1;
        Ok(())
    }

    /// Validates, orders and feeds one ground packet; an advisory goes out
    /// at once whenever a sample changes the level or the health (with the
    /// indicators of that very step: what caused it), and one after the
    /// packet.
    fn ground_packet(
        &mut self,
        p: &GroundPacket,
        out: &Sender<AdvisoryPacket>,
        stats: &mut ServiceStats,
    ) -> Result<(), TransportError> {
        let engine = &mut self.bridge.engine;
        if p.validate().is_err() {
            stats.invalid += 1;
            engine.report_fault(Reasons::NON_FINITE_INPUT);
            return self.publish(out, stats);
        }
        match self.next_sequence {
            Some(next) if p.sequence < next => {
                stats.out_of_order += 1;
                engine.report_fault(Reasons::OUT_OF_ORDER);
                return self.publish(out, stats);
            }
            Some(next) if p.sequence > next => {
                stats.gaps += p.sequence - next;
                engine.report_fault(Reasons::SEQUENCE_GAP);
            }
            _ => {}
        }
        self.next_sequence = Some(p.sequence + 1);
        stats.packets += 1;
        for (i, a) in p.samples.iter().take(p.n as usize).enumerate() {
            let before = self.bridge.engine.advisory();
            // Refused samples degrade the advisory inside the engine.
            let _ = self.bridge.engine.push_ground(p.time_of(i), *a);
            let after = self.bridge.engine.advisory();
            let last = i + 1 == p.n as usize;
            if !last && (after.level != before.level || after.health != before.health) {
                self.publish(out, stats)?;
            }
        }
        self.publish(out, stats)
    }

    fn train_packet(&mut self, p: &TrainStatePacket, stats: &mut ServiceStats) {
        let engine = &mut self.bridge.engine;
        if p.validate().is_err() {
            stats.invalid += 1;
            engine.report_fault(Reasons::NON_FINITE_INPUT);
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
        }
    }
}

/// Runs the service until `stop` is set: `deadline` is how long a ground
/// stream may stay silent before it is stale. `ready` is set once every
/// stream is open (a publisher started after it loses nothing).
pub fn serve(
    node: &Node<ipc::Service>,
    names: &Names,
    bridges: Vec<Bridge<'_>>,
    deadline: Duration,
    (ready, stop): (&AtomicBool, &AtomicBool),
) -> Result<ServiceStats, TransportError> {
    let mut streams = Vec::with_capacity(bridges.len());
    let mut running = Vec::with_capacity(bridges.len());
    for bridge in bridges {
        streams.push(Streams {
            ground: Receiver::open(node, &names.ground(bridge.station))?,
            train: Receiver::open(node, &names.train(&bridge.track))?,
            out: Sender::open(node, &names.advisory(&bridge.name))?,
        });
        running.push(Running {
            bridge,
            next_sequence: None,
            published: 0,
        });
    }
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| transport("waitset", e))?;
    let mut guards = Vec::with_capacity(streams.len());
    for s in &streams {
        let ground = waitset
            .attach_deadline(s.ground.listener(), deadline)
            .map_err(|e| transport("attach", e))?;
        let train = waitset
            .attach_notification(s.train.listener())
            .map_err(|e| transport("attach", e))?;
        guards.push((ground, train));
    }
    ready.store(true, Ordering::Release);
    let mut stats = ServiceStats::default();
    let mut events: Vec<(usize, Wake)> = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        events.clear();
        let on_event = |id: WaitSetAttachmentId<ipc::Service>| {
            for (k, (ground, train)) in guards.iter().enumerate() {
                if id.has_event_from(ground) {
                    events.push((k, Wake::Ground));
                } else if id.has_missed_deadline(ground) {
                    events.push((k, Wake::Stale));
                } else if id.has_event_from(train) {
                    events.push((k, Wake::Train));
                }
            }
            CallbackProgression::Continue
        };
        waitset
            .wait_and_process_once_with_timeout(on_event, Duration::from_millis(100))
            .map_err(|e| transport("wait", e))?;
        for &(k, wake) in &events {
            let (s, r) = (&streams[k], &mut running[k]);
            match wake {
                Wake::Ground => {
                    for p in s.ground.drain()? {
                        let started = std::time::Instant::now();
                        r.ground_packet(&p, &s.out, &mut stats)?;
                        if stats.compute_ns.len() < MAX_TIMINGS {
                            stats.compute_ns.push(started.elapsed().as_nanos() as u64);
                        }
                    }
                }
                Wake::Stale => {
                    stats.stale += 1;
                    r.bridge.engine.report_fault(Reasons::STALE_STREAM);
                    r.publish(&s.out, &mut stats)?;
                }
                Wake::Train => {
                    for p in s.train.drain()? {
                        r.train_packet(&p, &mut stats);
                    }
                }
            }
        }
    }
    Ok(stats)
}

/// Why the WaitSet woke for a bridge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wake {
    Ground,
    Stale,
    Train,
}

fn transport(what: &str, e: impl core::fmt::Debug) -> TransportError {
    TransportError {
        what: what.to_string(),
        detail: format!("{e:?}"),
    }
}

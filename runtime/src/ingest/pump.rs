//! A station's SeedLink stream into the decision service: the connection
//! thread's frames ([`crate::seedlink`]) are decoded (miniSEED v2, the
//! checks of [`crate::seismic::miniseed`]), turned to m/s² by the station's
//! metadata and handed to the [`Ingest`], which merges the channels, removes
//! the offset, rotates to the track and cuts ground packets; they go out on
//! `ground/<station>`, and the stream's health on `health/<station>` at every
//! change and every second.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use railquake_core::offset::OffsetConfig;
use railquake_core::rotation::{RotationError, TrackRotation};

use super::assembler::ChannelRecord;
use super::health::flag_text;
use super::{Ingest, IngestConfig, IngestError};
use crate::payload::{GroundPacket, StationHealthPacket};
use crate::seedlink::LinkEvent;
use crate::seismic::miniseed::{records, station_record};
use crate::seismic::station::Station;
use crate::services::{Sender, TransportError};

/// Why a station's ingest could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum StationIngestError {
    /// The station's horizontals cannot be resolved on the track.
    #[error("{0}")]
    Rotation(RotationError),
    /// The ingest's bounds are refused.
    #[error(transparent)]
    Ingest(#[from] IngestError),
    /// A `NET.STA.LOC.CHA` selection that is not one of the station's.
    #[error("--select {text}: {why}")]
    Select {
        /// The selection as given.
        text: String,
        /// What is wrong with it.
        why: String,
    },
}

/// Why the pump stopped before it was asked to.
#[derive(Debug, thiserror::Error)]
pub enum PumpError {
    /// A packet could not be published.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The connection thread hung up.
    #[error("the connection thread ended")]
    LinkEnded,
}

/// How a stream is cut and judged (see [`IngestConfig`]'s fields of the
/// same names).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamBounds {
    /// Samples per ground packet.
    pub samples_per_packet: usize,
    /// Late after \[s\].
    pub late_after_s: f64,
    /// Channel skew \[s\].
    pub max_skew_s: f64,
    /// Dated ahead \[s\].
    pub max_ahead_s: f64,
    /// The service's deadline \[s\].
    pub deadline_s: Option<f64>,
}

/// The ingest of `station` as station `id` on a track towards `track_deg`
/// \[degrees clockwise from north\], cut and judged by `bounds`, the offset
/// filter at its default corner, times from `origin_s` (or the first
/// record).
pub fn station_ingest(
    station: &Station,
    id: u32,
    track_deg: f64,
    bounds: StreamBounds,
    origin_s: Option<f64>,
) -> Result<Ingest, StationIngestError> {
    let rotation =
        TrackRotation::new(station.azimuths(), track_deg).map_err(StationIngestError::Rotation)?;
    Ok(Ingest::new(IngestConfig {
        station: id,
        rotation,
        samples_per_packet: bounds.samples_per_packet,
        late_after_s: bounds.late_after_s,
        max_skew_s: bounds.max_skew_s,
        max_ahead_s: bounds.max_ahead_s,
        deadline_s: bounds.deadline_s,
        offset_corner_hz: OffsetConfig::DEFAULT_CORNER_HZ,
        origin_s,
    })?)
}

/// The SeedLink v3 selectors `LLCCC.D` of `select` (NET.STA.LOC.CHA, each
/// checked against the station), or of the station's three channels when
/// `select` is empty.
pub fn selectors(station: &Station, select: &[String]) -> Result<Vec<String>, StationIngestError> {
    if select.is_empty() {
        return Ok(station
            .channels()
            .iter()
            .map(|c| format!("{}{}.D", c.location, c.code))
            .collect());
    }
    select.iter().map(|s| selector(s, station)).collect()
}

fn selector(text: &str, station: &Station) -> Result<String, StationIngestError> {
    let refuse = |why: String| StationIngestError::Select {
        text: text.to_string(),
        why,
    };
    let parts: Vec<&str> = text.split('.').collect();
    let [net, sta, loc, cha] = parts.as_slice() else {
        return Err(refuse("use NET.STA.LOC.CHA, e.g. XX.BRG1.00.HNE".into()));
    };
    if *net != station.network || *sta != station.station {
        return Err(refuse(format!(
            "the station file is {}.{}",
            station.network, station.station
        )));
    }
    let known = station
        .channels()
        .iter()
        .any(|c| c.code == *cha && c.location == *loc);
    if !known {
        return Err(refuse(format!(
            "channel {loc}.{cha} is not in the station file"
        )));
    }
    Ok(format!("{loc}{cha}.D"))
}

/// The streams an ingest publishes on.
pub struct Outputs {
    /// Its station's ground packets.
    pub ground: Sender<GroundPacket>,
    /// Its station's health reports.
    pub health: Sender<StationHealthPacket>,
}

/// What the pump tells its caller as it goes.
pub enum PumpEvent<'a> {
    /// A ground packet published, with its record's arrival.
    Packet(&'a GroundPacket, SystemTime),
    /// The status line, at every health report.
    Status(String),
    /// A change worth a line of its own: a lost connection, a new state.
    Notice(String),
}

/// Seconds since 1970 of `t` (0 before it).
pub fn seconds(t: SystemTime) -> f64 {
    t.duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Takes the connection's events until `stop` is set: decodes each frame,
/// feeds the ingest and publishes its ground packets, and publishes the
/// health at every change and every second; `observe` sees each packet, the
/// status line and the notices. Returns the last health report.
pub fn pump(
    ingest: &mut Ingest,
    station: &Station,
    events: &mpsc::Receiver<LinkEvent>,
    out: &Outputs,
    stop: &AtomicBool,
    mut observe: impl FnMut(PumpEvent),
) -> Result<StationHealthPacket, PumpError> {
    let id = ingest.config().station;
    let mut last_flags = u32::MAX;
    let mut last_report = Instant::now();
    let mut health = ingest.health(0);
    while !stop.load(Ordering::Relaxed) {
        match events.recv_timeout(Duration::from_millis(100)) {
            Ok(LinkEvent::Connected) => ingest.connection(true),
            Ok(LinkEvent::Disconnected(why)) => {
                observe(PumpEvent::Notice(format!("{why}; reconnecting")));
                ingest.connection(false);
            }
            Ok(LinkEvent::Frame {
                sequence,
                payload,
                arrival,
            }) => {
                for p in frame(ingest, station, sequence, &payload, arrival) {
                    out.ground.send(p)?;
                    observe(PumpEvent::Packet(&p, arrival));
                }
                if let Some(warning) = ingest.deadline_warning() {
                    log::warn!("{warning}");
                    observe(PumpEvent::Notice(warning));
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => return Err(PumpError::LinkEnded),
        }
        ingest.tick(seconds(SystemTime::now()));
        let flags = ingest.flags();
        if flags != last_flags || last_report.elapsed() >= Duration::from_secs(1) {
            let wall = (seconds(SystemTime::now()) * 1e9).round() as i64;
            health = ingest.health(wall);
            out.health.send(health)?;
            if flags != last_flags {
                observe(PumpEvent::Notice(format!(
                    "station {id} {}",
                    flag_text(flags)
                )));
            }
            last_flags = flags;
            last_report = Instant::now();
            observe(PumpEvent::Status(status_line(ingest, &health)));
        }
    }
    Ok(health)
}

/// One frame's records into the ingest: the ground packets they complete.
/// A record that does not decode, or that the station file refuses, is a
/// corrupt record (named in the log).
fn frame(
    ingest: &mut Ingest,
    station: &Station,
    sequence: u64,
    payload: &[u8],
    arrival: SystemTime,
) -> Vec<GroundPacket> {
    let at = seconds(arrival);
    let decoded = match records(payload) {
        Ok(r) => r,
        Err(why) => {
            ingest.corrupt(&format!("frame {sequence:06X}: {why}"));
            return Vec::new();
        }
    };
    let mut out = Vec::new();
    for r in decoded {
        match station_record(&r, station) {
            Ok(Some(mine)) => {
                let record = ChannelRecord {
                    channel: mine.channel,
                    start_s: mine.start_s,
                    rate_hz: mine.rate_hz,
                    values: &mine.values,
                };
                out.extend(ingest.record(&record, at, mine.over_range));
            }
            Ok(None) => {}
            Err(why) => ingest.corrupt(&format!("frame {sequence:06X}: {why}")),
        }
    }
    out
}

/// Packets, latency, gaps, reconnections and the state, on one line.
pub fn status_line(ingest: &Ingest, h: &StationHealthPacket) -> String {
    let c = ingest.counters();
    // The health packet's latency is NaN until a record has arrived.
    let latency = if h.latency_s.is_finite() {
        format!("{:.3} s", h.latency_s)
    } else {
        "none (no record yet)".to_string()
    };
    format!(
        "{} records, {} packets; latency {}; gaps {} samples; corrupt {}; refused {}; duplicates {}; reconnects {}; {}",
        c.records,
        c.packets,
        latency,
        c.gap_samples,
        c.corrupt_records,
        c.refused_records,
        c.duplicate_samples,
        c.reconnects,
        flag_text(h.flags)
    )
}

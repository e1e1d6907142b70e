//! A station's streamed records turned into the decision service's input
//! (docs/ground-motion-input.md, "Streams"): the three channels merged on
//! the sample grid ([`assembler`]), the digitiser offset taken off by the
//! core's online filter, the horizontals rotated to the bridge's track axes,
//! and the samples cut into [`GroundPacket`]s; alongside, the stream's
//! health ([`health`]) as a [`StationHealthPacket`].
//!
//! Times in the ground packets are seconds since the station's first sample
//! (the engine's clock starts there); the health reports carry wall time.
//! [`Ingest`] does not touch the network: [`pump`] feeds it the records and
//! connection events of a SeedLink connection thread ([`crate::seedlink`]).

pub mod assembler;
pub mod health;
pub mod pump;

use railquake_core::offset::{OffsetConfig, OffsetFilter};
use railquake_core::rotation::TrackRotation;

use self::assembler::{Assembler, ChannelRecord, Note};
use self::health::HealthFlags;
use crate::payload::{GroundPacket, StationHealthPacket, MAX_SAMPLES};

/// How a station's stream is ingested.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IngestConfig {
    /// Station id of the ground and health packets.
    pub station: u32,
    /// The horizontals on the track.
    pub rotation: TrackRotation,
    /// Samples per ground packet (1–64).
    pub samples_per_packet: usize,
    /// A record arriving later than this after its last sample makes the
    /// stream late \[s\].
    pub late_after_s: f64,
    /// A channel silent this long while the others run on is missing \[s\].
    pub max_skew_s: f64,
    /// A record whose last sample is dated more than this ahead of its
    /// arrival on the wall clock is refused (`FUTURE_RECORD`) \[s\]: a
    /// datalogger's clock gone wrong, or a source faster than real time.
    pub max_ahead_s: f64,
    /// The decision service's deadline for this station's stream \[s\], if
    /// known: the first record's fill and transit time is checked against
    /// it ([`Ingest::deadline_warning`]).
    pub deadline_s: Option<f64>,
    /// The offset filter's corner \[Hz\] (see `railquake_core::offset`).
    pub offset_corner_hz: f64,
    /// Time 0 of the ground packets \[s since 1970\]; `None`: the
    /// station's first sample. Stations that back each other up on a bridge
    /// share one.
    pub origin_s: Option<f64>,
}

/// A configuration refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IngestError {
    /// Samples per packet outside 1–64.
    #[error("samples per packet {0} outside 1..=64")]
    PacketSize(usize),
    /// A bound that is not a positive finite number of seconds.
    #[error("{0} must be a positive number of seconds")]
    Bound(&'static str),
    /// The offset corner is not positive and finite.
    #[error("the offset filter's corner must be a positive frequency")]
    Corner,
    /// A time origin that is not a finite time.
    #[error("the time origin must be a finite number of seconds since 1970")]
    Origin,
}

impl IngestConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), IngestError> {
        if !(1..=MAX_SAMPLES).contains(&self.samples_per_packet) {
            return Err(IngestError::PacketSize(self.samples_per_packet));
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.late_after_s) {
            return Err(IngestError::Bound("the late bound"));
        }
        if !positive(self.max_skew_s) {
            return Err(IngestError::Bound("the channel skew bound"));
        }
        if !positive(self.max_ahead_s) {
            return Err(IngestError::Bound("the bound on records dated ahead"));
        }
        if self.deadline_s.is_some_and(|d| !positive(d)) {
            return Err(IngestError::Bound("the service's deadline"));
        }
        if !positive(self.offset_corner_hz) {
            return Err(IngestError::Corner);
        }
        if self.origin_s.is_some_and(|t| !t.is_finite()) {
            return Err(IngestError::Origin);
        }
        Ok(())
    }
}

/// What the ingest counted since it started.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IngestCounters {
    /// Records taken.
    pub records: u64,
    /// Ground packets made.
    pub packets: u64,
    /// Samples missing from the merged stream.
    pub gap_samples: u64,
    /// Records that did not decode.
    pub corrupt_records: u64,
    /// Reconnections.
    pub reconnects: u64,
    /// Repeated samples dropped.
    pub duplicate_samples: u64,
    /// Records with counts beyond full scale.
    pub over_range_records: u64,
    /// Records refused for their rate or channel, or dated ahead of the
    /// wall clock.
    pub refused_records: u64,
}

/// The warning when a station's records, `fill_s` long and arriving
/// `latency_s` after their last sample, reach the service later than its
/// `deadline_s` after the previous one: the stream would be stale between
/// records.
fn deadline_warning(station: u32, fill_s: f64, latency_s: f64, deadline_s: f64) -> Option<String> {
    let gap = fill_s + latency_s.max(0.0);
    (gap > deadline_s).then(|| {
        format!(
            "station {station}: its records take {fill_s:.3} s to fill and arrive {:.3} s after their last sample, {gap:.3} s between records, more than the decision service's deadline of {deadline_s:.3} s (deadline_ms): the service will mark every advisory between two records `stale stream`; raise deadline_ms above {gap:.3} s, or have the datalogger send shorter records",
            latency_s.max(0.0)
        )
    })
}

/// A station stream being ingested.
pub struct Ingest {
    cfg: IngestConfig,
    assembler: Assembler,
    filter: Option<OffsetFilter>,
    flags: HealthFlags,
    counters: IngestCounters,
    latency_s: f64,
    newest_end_s: Option<f64>,
    connected_once: bool,
    last_index: Option<i64>,
    packet: Option<GroundPacket>,
    next_sequence: u64,
    health_sequence: u64,
    merged: Vec<(i64, [f64; 3])>,
    notes: Vec<Note>,
    /// The deadline check's warning, until taken; `Some(None)` once the
    /// check is done.
    deadline_check: Option<Option<String>>,
}

impl Ingest {
    /// A stream not yet connected (its health says `DISCONNECTED`).
    pub fn new(cfg: IngestConfig) -> Result<Self, IngestError> {
        cfg.validate()?;
        let mut flags = HealthFlags::default();
        flags.set_condition(health::DISCONNECTED, true);
        Ok(Self {
            cfg,
            assembler: Assembler::new(cfg.max_skew_s, cfg.origin_s),
            filter: None,
            flags,
            counters: IngestCounters::default(),
            latency_s: f64::NAN,
            newest_end_s: None,
            connected_once: false,
            last_index: None,
            packet: None,
            next_sequence: 0,
            health_sequence: 0,
            merged: Vec::new(),
            notes: Vec::new(),
            deadline_check: None,
        })
    }

    /// The connection came up (`true`) or went down.
    pub fn connection(&mut self, up: bool) {
        if up && self.connected_once {
            self.counters.reconnects += 1;
        }
        self.connected_once |= up;
        self.flags.set_condition(health::DISCONNECTED, !up);
    }

    /// The first record's check against the service's deadline: a warning
    /// when the records take longer to fill and arrive than the deadline
    /// (every advisory between two records would be `stale stream`);
    /// given once.
    pub fn deadline_warning(&mut self) -> Option<String> {
        self.deadline_check.as_mut().and_then(Option::take)
    }

    /// A record that did not decode; `why` is logged.
    pub fn corrupt(&mut self, why: &str) {
        log::warn!("station {}: record refused: {why}", self.cfg.station);
        self.counters.corrupt_records += 1;
        self.flags.event(health::CORRUPT_RECORD);
    }

    /// A decoded record of the station, arrived at `arrival_s` \[s since
    /// 1970\]; `over_range` when some of its counts pass full scale.
    /// Returns the ground packets it completes, in order.
    pub fn record(
        &mut self,
        r: &ChannelRecord<'_>,
        arrival_s: f64,
        over_range: bool,
    ) -> Vec<GroundPacket> {
        self.counters.records += 1;
        if over_range {
            self.counters.over_range_records += 1;
            self.flags.event(health::OVER_RANGE);
        }
        if r.rate_hz.is_finite() && r.rate_hz > 0.0 {
            let fill_s = r.values.len() as f64 / r.rate_hz;
            let end = r.start_s + fill_s;
            if end - arrival_s > self.cfg.max_ahead_s {
                // Named once per health report, not once per record.
                if self.flags.peek() & health::FUTURE_RECORD == 0 {
                    log::warn!(
                        "station {}: record refused (channel {} of 3): its last sample is dated {:.3} s ahead of the wall clock (bound {} s)",
                        self.cfg.station,
                        r.channel + 1,
                        end - arrival_s,
                        self.cfg.max_ahead_s
                    );
                }
                self.counters.refused_records += 1;
                self.flags.event(health::FUTURE_RECORD);
                return Vec::new();
            }
            self.latency_s = arrival_s - end;
            if self.deadline_check.is_none() {
                self.deadline_check =
                    Some(self.cfg.deadline_s.and_then(|d| {
                        deadline_warning(self.cfg.station, fill_s, self.latency_s, d)
                    }));
            }
            self.newest_end_s = Some(self.newest_end_s.map_or(end, |e| e.max(end)));
            self.flags
                .set_condition(health::LATE, self.latency_s > self.cfg.late_after_s);
        }
        let (mut merged, mut notes) = (
            std::mem::take(&mut self.merged),
            std::mem::take(&mut self.notes),
        );
        merged.clear();
        notes.clear();
        self.assembler.push(r, &mut merged, &mut notes);
        for note in &notes {
            self.note(*note);
        }
        self.flags
            .set_condition(health::CHANNEL_MISSING, self.assembler.missing() != 0);
        let mut out = Vec::new();
        for &(index, a) in &merged {
            self.sample(index, a, &mut out);
        }
        if let Some(p) = self.packet.take() {
            out.push(p);
        }
        self.counters.packets += out.len() as u64;
        self.merged = merged;
        self.notes = notes;
        out
    }

    fn note(&mut self, note: Note) {
        log::warn!("station {}: {note:?}", self.cfg.station);
        match note {
            Note::Gap { .. } => self.flags.event(health::GAP),
            Note::Duplicate { samples, .. } => {
                self.counters.duplicate_samples += samples.unsigned_abs();
                self.flags.event(health::DUPLICATE);
            }
            Note::TimeJump { .. } => self.flags.event(health::GAP),
            Note::Rate { .. } | Note::Channel(_) => {
                self.counters.refused_records += 1;
                self.flags.event(health::BAD_RATE);
            }
        }
    }

    /// One merged sample: filtered, rotated, put in the open packet (a jump
    /// in the index or a full packet closes it first).
    fn sample(&mut self, index: i64, a: [f64; 3], out: &mut Vec<GroundPacket>) {
        let Some(rate) = self.assembler.rate_hz() else {
            return;
        };
        if let Some(last) = self.last_index {
            let missing = index - last - 1;
            if missing > 0 {
                self.counters.gap_samples += missing.unsigned_abs();
                self.flags.event(health::GAP);
                if let Some(p) = self.packet.take() {
                    out.push(p);
                }
            }
        }
        self.last_index = Some(index);
        let filter = self.filter.get_or_insert_with(|| {
            OffsetFilter::new(OffsetConfig {
                corner_hz: self.cfg.offset_corner_hz,
                interval_s: 1.0 / rate,
            })
            // The configuration and the rate were validated.
            .unwrap_or_else(|_| unreachable!())
        });
        let [h1, h2, up] = filter.apply(a);
        let [x, y] = self.cfg.rotation.apply([h1, h2]);
        if self
            .packet
            .as_ref()
            .is_some_and(|p| p.n as usize >= self.cfg.samples_per_packet)
        {
            out.extend(self.packet.take());
        }
        let station = self.cfg.station;
        let sequence = &mut self.next_sequence;
        let p = self.packet.get_or_insert_with(|| {
            let t0_ns = (index as f64 / rate * 1e9).round() as i64;
            let p = GroundPacket::new(station, *sequence, t0_ns, rate);
            *sequence += 1;
            p
        });
        p.samples[p.n as usize] = [x, y, up];
        p.n += 1;
    }

    /// The wall clock reads `now_s` \[s since 1970\]: a station whose
    /// newest sample is older than the late bound is late, records or
    /// not (a connected but silent station).
    pub fn tick(&mut self, now_s: f64) {
        if let Some(end) = self.newest_end_s {
            if now_s - end > self.cfg.late_after_s {
                self.flags.set_condition(health::LATE, true);
            }
        }
    }

    /// The health report to publish now (its events are cleared).
    pub fn health(&mut self, wall_ns: i64) -> StationHealthPacket {
        let c = self.counters;
        let packet = StationHealthPacket {
            sequence: self.health_sequence,
            station: self.cfg.station,
            flags: self.flags.report(),
            wall_ns,
            latency_s: self.latency_s,
            gap_samples: c.gap_samples,
            corrupt_records: c.corrupt_records,
            reconnects: c.reconnects,
            duplicate_samples: c.duplicate_samples,
            over_range_records: c.over_range_records,
            missing_channels: self.assembler.missing(),
            reserved: 0,
        };
        self.health_sequence += 1;
        packet
    }

    /// Its configuration.
    pub fn config(&self) -> &IngestConfig {
        &self.cfg
    }

    /// The flags the next report will carry.
    pub fn flags(&self) -> u32 {
        self.flags.peek()
    }

    /// What was counted.
    pub fn counters(&self) -> IngestCounters {
        self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> IngestConfig {
        IngestConfig {
            station: 7,
            rotation: TrackRotation::new([0.0, 90.0], 90.0).unwrap_or_else(|e| panic!("{e}")),
            samples_per_packet: 4,
            late_after_s: 2.0,
            max_skew_s: 3.0,
            max_ahead_s: 1.0,
            deadline_s: None,
            offset_corner_hz: 0.05,
            origin_s: None,
        }
    }

    /// A record whose last sample is dated beyond the bound ahead of its
    /// arrival is refused by name (`FUTURE_RECORD`, counted refused) and
    /// makes no packet; one within the bound is taken.
    #[test]
    fn a_record_from_the_future_is_refused_by_name() {
        let mut ingest = Ingest::new(config()).unwrap_or_else(|e| panic!("{e}"));
        ingest.connection(true);
        let v = vec![0.0; 100];
        // 1 s of samples from t = 1000: its last sample ends at 1001.
        let record = |channel| ChannelRecord {
            channel,
            start_s: 1000.0,
            rate_hz: 100.0,
            values: &v,
        };
        assert!(ingest.record(&record(0), 999.9, false).is_empty());
        let h = ingest.health(0);
        assert_eq!(health::flag_text(h.flags), "FUTURE_RECORD");
        assert_eq!(ingest.counters().refused_records, 1);
        assert!(h.latency_s.is_nan(), "a refused record sets no latency");
        // Within the bound (0.5 s ahead): taken.
        let mut packets = Vec::new();
        for c in 0..3 {
            packets.extend(ingest.record(&record(c), 1000.5, false));
        }
        assert_eq!(packets.len(), 25);
        assert_eq!(ingest.health(1).flags, 0);
    }

    /// The first record is checked against the service's deadline: 1.28 s
    /// records (256 samples at 200 Hz) arriving 0.2 s after their last
    /// sample leave 1.48 s between records, more than a 0.5 s deadline:
    /// one warning naming both; none for a 2 s deadline.
    #[test]
    fn records_longer_than_the_deadline_are_named_at_the_first() {
        let v = vec![0.0; 256];
        let r = ChannelRecord {
            channel: 0,
            start_s: 0.0,
            rate_hz: 200.0,
            values: &v,
        };
        for (deadline, warned) in [(0.5, true), (2.0, false)] {
            let mut ingest = Ingest::new(IngestConfig {
                deadline_s: Some(deadline),
                ..config()
            })
            .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(ingest.deadline_warning(), None, "before any record");
            let _ = ingest.record(&r, 1.48, false);
            let w = ingest.deadline_warning();
            assert_eq!(w.is_some(), warned, "{w:?}");
            if let Some(w) = w {
                assert!(
                    w.contains("1.280 s to fill") && w.contains("1.480 s between records"),
                    "{w}"
                );
                assert!(w.contains("deadline of 0.500 s"), "{w}");
            }
            assert_eq!(ingest.deadline_warning(), None, "given once");
        }
    }

    /// A constant offset on every channel is gone from the first sample;
    /// on an eastbound track (azimuth 90°) x = E and y = N; packets hold
    /// at most 4 samples, times from the first sample.
    #[test]
    fn records_become_rotated_offset_free_packets() {
        let mut ingest = Ingest::new(config()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(ingest.health(0).flags, health::DISCONNECTED);
        ingest.connection(true);
        let n: Vec<f64> = (0..6).map(|k| 0.5 + f64::from(k)).collect();
        let e = vec![-0.3; 6];
        let z = vec![9.0; 6];
        let mut packets = Vec::new();
        for (c, v) in [&n, &e, &z].into_iter().enumerate() {
            let r = ChannelRecord {
                channel: c,
                start_s: 1000.0,
                rate_hz: 100.0,
                values: v,
            };
            packets.extend(ingest.record(&r, 1000.1, false));
        }
        assert_eq!(packets.len(), 2);
        assert_eq!((packets[0].n, packets[1].n), (4, 2));
        assert_eq!(packets[1].sequence, 1);
        assert_eq!(packets[1].t0_ns, 40_000_000);
        let first = packets[0].samples[0];
        assert!(first.iter().all(|v| v.abs() < 1e-12), "{first:?}");
        // The second sample: N rose by 1 over a running mean of two → +0.5.
        let second = packets[0].samples[1];
        assert!((second[0]).abs() < 1e-12 && (second[1] - 0.5).abs() < 1e-12);
        assert_eq!(ingest.health(1).flags, 0);
        assert!((ingest.health(2).latency_s - 0.04).abs() < 1e-9);
    }

    /// A record late by more than the bound, a gap, a reconnection and
    /// over-range counts are each reported by name; the gap closes the
    /// open packet.
    #[test]
    fn late_records_gaps_and_reconnects_are_reported() {
        let mut ingest = Ingest::new(config()).unwrap_or_else(|e| panic!("{e}"));
        ingest.connection(true);
        let v = vec![0.0; 2];
        let push = |ingest: &mut Ingest, start_s: f64, arrival: f64| {
            (0..3)
                .flat_map(|c| {
                    let r = ChannelRecord {
                        channel: c,
                        start_s,
                        rate_hz: 100.0,
                        values: &v,
                    };
                    ingest.record(&r, arrival, false)
                })
                .collect::<Vec<_>>()
        };
        push(&mut ingest, 0.0, 0.05);
        let after_gap = push(&mut ingest, 0.05, 9.0);
        assert_eq!(after_gap[0].t0_ns, 50_000_000);
        let h = ingest.health(0);
        assert_eq!(health::flag_text(h.flags), "GAP|LATE");
        assert_eq!(h.gap_samples, 3);
        ingest.connection(false);
        ingest.connection(true);
        ingest.corrupt("test");
        let h = ingest.health(1);
        assert_eq!(health::flag_text(h.flags), "LATE|CORRUPT_RECORD");
        assert_eq!((h.reconnects, h.corrupt_records), (1, 1));
        let r = ChannelRecord {
            channel: 0,
            start_s: 0.07,
            rate_hz: 100.0,
            values: &v,
        };
        let _ = ingest.record(&r, 0.1, true);
        let h = ingest.health(2);
        assert_eq!(health::flag_text(h.flags), "OVER_RANGE");
        assert_eq!(h.over_range_records, 1);
        // Silent: the newest sample ended at 0.09 s; 2 s later it is late.
        ingest.tick(1.0);
        assert_eq!(ingest.flags(), 0);
        ingest.tick(2.2);
        assert_eq!(health::flag_text(ingest.flags()), "LATE");
    }

    #[test]
    fn a_bad_configuration_is_refused() {
        let bad = IngestConfig {
            samples_per_packet: 65,
            ..config()
        };
        assert_eq!(Ingest::new(bad).err(), Some(IngestError::PacketSize(65)));
        let bad = IngestConfig {
            late_after_s: f64::NAN,
            ..config()
        };
        assert_eq!(
            Ingest::new(bad).err(),
            Some(IngestError::Bound("the late bound"))
        );
    }
}

//! What the decision service shares with its observers while it runs
//! (docs/operations.md): counters and histograms in atomics, a heartbeat,
//! and a bounded feed of what it publishes. The decision thread only stores
//! atomics and `try_send`s: nothing an observer does (a slow page, a stalled
//! scrape) can make it wait. An observation the feed has no room for is
//! dropped and counted.

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::Arc;
use std::time::Instant;

use tokio::sync::mpsc;

use crate::decision::ServiceStats;
use crate::payload::AdvisoryPacket;
use crate::predictive::PredictiveStats;

/// Observations the feed holds before it drops (at 200 advisories a second
/// per bridge, 40 s of one bridge; ~3 MB).
pub const FEED_CAPACITY: usize = 8192;

/// Stations an observation describes per bridge (the one in use and its
/// standbys); a bridge with more shows its first ones.
pub const MAX_STATIONS: usize = 8;

/// Upper bounds of the per-packet histograms \[s\] (+Inf implied): 20 µs to
/// 1 s, about three per decade, around the 5 ms packet period.
pub const BUCKETS_S: [f64; 15] = [
    20e-6, 50e-6, 100e-6, 200e-6, 500e-6, 1e-3, 2e-3, 5e-3, 10e-3, 20e-3, 50e-3, 0.1, 0.2, 0.5, 1.0,
];

/// A histogram of durations, as Prometheus keeps one: a count per bucket
/// (not cumulative here; the exposition sums them), the total count and the
/// sum \[ns\].
#[derive(Debug, Default)]
pub struct Histogram {
    buckets: [AtomicU64; BUCKETS_S.len() + 1],
    count: AtomicU64,
    sum_ns: AtomicU64,
}

impl Histogram {
    /// Records one duration \[ns\].
    pub fn observe_ns(&self, ns: u64) {
        let s = ns as f64 * 1e-9;
        let k = BUCKETS_S
            .iter()
            .position(|&b| s <= b)
            .unwrap_or(BUCKETS_S.len());
        self.buckets[k].fetch_add(1, Relaxed);
        self.count.fetch_add(1, Relaxed);
        self.sum_ns.fetch_add(ns, Relaxed);
    }

    /// Cumulative counts per bound of [`BUCKETS_S`] then +Inf, the count
    /// and the sum \[s\].
    pub fn read(&self) -> ([u64; BUCKETS_S.len() + 1], u64, f64) {
        let mut out = [0; BUCKETS_S.len() + 1];
        let mut total = 0;
        for (o, b) in out.iter_mut().zip(&self.buckets) {
            total += b.load(Relaxed);
            *o = total;
        }
        (
            out,
            self.count.load(Relaxed),
            self.sum_ns.load(Relaxed) as f64 * 1e-9,
        )
    }
}

/// The service's counts ([`ServiceStats`]' scalars), as atomics.
#[derive(Debug, Default)]
pub struct Counters {
    /// Ground packets accepted.
    pub packets: AtomicU64,
    /// Packets refused by validation.
    pub invalid: AtomicU64,
    /// Packets missing in sequence gaps.
    pub gaps: AtomicU64,
    /// Duplicate or out-of-order packets dropped.
    pub out_of_order: AtomicU64,
    /// Stale periods (deadlines missed).
    pub stale: AtomicU64,
    /// Advisories published.
    pub advisories: AtomicU64,
    /// Station health reports, and those of an unhealthy stream.
    pub station_reports: AtomicU64,
    /// Reports of an unhealthy stream.
    pub station_fault_reports: AtomicU64,
    /// Switches to a standby station.
    pub failovers: AtomicU64,
    /// Publishers seen to start again.
    pub restarts: AtomicU64,
}

impl Counters {
    fn store(&self, s: &ServiceStats) {
        for (a, v) in [
            (&self.packets, s.packets),
            (&self.invalid, s.invalid),
            (&self.gaps, s.gaps),
            (&self.out_of_order, s.out_of_order),
            (&self.stale, s.stale),
            (&self.advisories, s.advisories),
            (&self.station_reports, s.station_reports),
            (&self.station_fault_reports, s.station_fault_reports),
            (&self.failovers, s.failovers),
            (&self.restarts, s.restarts),
        ] {
            a.store(v, Relaxed);
        }
    }
}

/// A bridge's forecast and look-ahead counts ([`PredictiveStats`]), in
/// this order: forecasts received, forecasts refused, look-aheads started,
/// outlooks received, look-aheads failed, forecasts the decision table
/// answered.
#[derive(Debug, Default)]
pub struct PredictionCounters(pub [AtomicU64; 6]);

impl PredictionCounters {
    fn store(&self, s: &PredictiveStats) {
        let values = [
            s.forecasts,
            s.refused_forecasts,
            s.launched,
            s.outlooks,
            s.failed,
            s.table_answers,
        ];
        for (a, v) in self.0.iter().zip(values) {
            a.store(v, Relaxed);
        }
    }
}

/// One station of a bridge as the service sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StationView {
    /// Station id.
    pub id: u32,
    /// Its ingest's health flags in force (`ingest::health`).
    pub flags: u32,
    /// Silent beyond the deadline.
    pub stale: bool,
    /// Has sent a packet.
    pub seen: bool,
    /// The one the bridge's engine is fed from.
    pub active: bool,
}

/// What the service published for a bridge, with what it was decided on.
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    /// Bridge index (the service's order).
    pub bridge: usize,
    /// The advisory as published.
    pub advisory: AdvisoryPacket,
    /// The last ground sample (a_x, a_y, a_z) in track axes \[m/s²\] (NaN
    /// before the first).
    pub ground: [f64; 3],
    /// The train's head position on the bridge's track \[m\] and speed
    /// \[m/s\].
    pub train: [f64; 2],
    /// The bridge's stations, the first `n_stations`.
    pub stations: [StationView; MAX_STATIONS],
    /// How many of `stations` are used.
    pub n_stations: usize,
}

/// The service's side of the telemetry, shared with its observers.
#[derive(Debug)]
pub struct Telemetry {
    /// The service's counts.
    pub counters: Counters,
    /// Per bridge, its predictions' counts.
    pub prediction: Vec<PredictionCounters>,
    /// Wall time of each ground packet from receipt to its advisory's
    /// publication.
    pub compute: Histogram,
    /// Age of each ground packet's last sample when its advisory is
    /// published (wall clock minus the sample's UTC time), for streams on
    /// the UTC clock only.
    pub packet_age: Histogram,
    /// Observations the feed had no room for.
    pub feed_dropped: AtomicU64,
    started: Instant,
    heartbeat_ns: AtomicU64,
    feed: mpsc::Sender<Observation>,
}

/// The observers' end of the feed.
pub type Feed = mpsc::Receiver<Observation>;

impl Telemetry {
    /// Telemetry for `bridges` bridges, and the feed's receiving end.
    pub fn new(bridges: usize) -> (Arc<Self>, Feed) {
        let (feed, rx) = mpsc::channel(FEED_CAPACITY);
        let t = Self {
            counters: Counters::default(),
            prediction: (0..bridges)
                .map(|_| PredictionCounters::default())
                .collect(),
            compute: Histogram::default(),
            packet_age: Histogram::default(),
            feed_dropped: AtomicU64::new(0),
            started: Instant::now(),
            heartbeat_ns: AtomicU64::new(0),
            feed,
        };
        (Arc::new(t), rx)
    }

    /// The service's loop is alive: called once per wake-up (at least every
    /// 100 ms), with the counts so far.
    pub fn beat(&self, stats: &ServiceStats) {
        self.counters.store(stats);
        self.heartbeat_ns
            .store(self.started.elapsed().as_nanos() as u64, Relaxed);
    }

    /// Bridge `k`'s prediction counts so far.
    pub fn prediction(&self, k: usize, s: &PredictiveStats) {
        if let Some(c) = self.prediction.get(k) {
            c.store(s);
        }
    }

    /// Time since the service's loop last beat \[s\] (None: never).
    pub fn since_beat(&self) -> Option<f64> {
        let beat = self.heartbeat_ns.load(Relaxed);
        (beat > 0)
            .then(|| (self.started.elapsed().as_nanos() as u64).saturating_sub(beat) as f64 * 1e-9)
    }

    /// Hands an observation to the feed, or drops and counts it when the
    /// feed is full or its reader is gone; never waits.
    pub fn observe(&self, o: Observation) {
        if self.feed.try_send(o).is_err() {
            self.feed_dropped.fetch_add(1, Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each duration lands in the first bucket whose bound holds it (a
    /// bound is inclusive, `le`), and the cumulative counts end at the
    /// total: 15 µs and 20 µs in the first, 21 µs in the second, 2 s beyond
    /// the last bound.
    #[test]
    fn a_duration_counts_in_the_first_bucket_that_holds_it() {
        let h = Histogram::default();
        for ns in [15_000, 20_000, 21_000, 2_000_000_000] {
            h.observe_ns(ns);
        }
        let (cum, count, sum) = h.read();
        assert_eq!(cum[0], 2);
        assert_eq!(cum[1], 3);
        assert_eq!(cum[BUCKETS_S.len() - 1], 3);
        assert_eq!(cum[BUCKETS_S.len()], 4);
        assert_eq!(count, 4);
        assert!((sum - 2.000_056).abs() < 1e-12);
    }

    /// A full feed drops and counts; it never blocks the caller.
    #[test]
    fn a_full_feed_drops_and_counts() {
        let (t, _rx) = Telemetry::new(1);
        let o = Observation {
            bridge: 0,
            advisory: AdvisoryPacket::default(),
            ground: [0.0; 3],
            train: [0.0; 2],
            stations: [StationView::default(); MAX_STATIONS],
            n_stations: 0,
        };
        for _ in 0..FEED_CAPACITY + 5 {
            t.observe(o);
        }
        assert_eq!(t.feed_dropped.load(Relaxed), 5);
    }
}

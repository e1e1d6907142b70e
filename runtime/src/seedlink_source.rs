//! A station's SeedLink server for a record (docs/ground-motion-input.md):
//! each channel in counts by the station file, with the digitiser's
//! offsets, as 512-byte Steim-2 miniSEED v2 records, paced at real time
//! (or faster) and stamped from the wall clock, so that a record's latency
//! is real. The server is the `seedlink-rs-server` crate's, behind the
//! project's front (`seedlink_front`), which speaks the protocol where the
//! crate does not: CR-ended commands, INFO packets, `DATA` from the next
//! packet.
//!
//! With a journal directory the server's ring buffer lives on disk and the
//! source's progress beside it: restarted on the same directory it resumes
//! the stream where it stopped, with the same times and sequence numbers (a
//! server restart). Faults for the tests: `gap@K` (chunk K never sent),
//! `corrupt@K` (a flipped bit in a Steim difference of the first channel's
//! record K) and a channel never sent.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use railquake_core::records::Sample;
use seedlink_rs_server::{SeedLinkServer, ServerConfig};

use crate::seismic::miniseed::{encode_steim2, MseedError};
use crate::seismic::station::Station;

/// Why the source could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// A fault that is neither `gap@K` nor `corrupt@K`.
    #[error("fault {0:?}: use gap@K or corrupt@K")]
    Fault(String),
    /// A setting out of its range.
    #[error("{0}")]
    Setting(String),
    /// A chunk the encoder refused.
    #[error(transparent)]
    Encode(#[from] MseedError),
    /// The SeedLink server could not bind or say its address.
    #[error("{0}")]
    Server(String),
    /// The server's store refused a record.
    #[error("push: {0}")]
    Push(String),
    /// The journal or the server's socket.
    #[error("{what}: {cause}")]
    Io {
        /// What was being done.
        what: String,
        /// Why it failed.
        cause: std::io::Error,
    },
}

/// A fault of the source, by chunk index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceFault {
    /// The chunk is never sent.
    Gap(usize),
    /// The first channel's record of the chunk has a flipped bit.
    Corrupt(usize),
}

impl std::str::FromStr for SourceFault {
    type Err = SourceError;

    fn from_str(text: &str) -> Result<Self, SourceError> {
        let bad = || SourceError::Fault(text.to_string());
        let (kind, at) = text.split_once('@').ok_or_else(bad)?;
        let k: usize = at.trim().parse().map_err(|_| bad())?;
        match kind.trim() {
            "gap" => Ok(Self::Gap(k)),
            "corrupt" => Ok(Self::Corrupt(k)),
            _ => Err(bad()),
        }
    }
}

/// What the source streams and how.
#[derive(Clone, Debug)]
pub struct SourceConfig {
    /// Address to listen on (port 0: any free port).
    pub listen: String,
    /// The station: its channels and their counts per m/s².
    pub station: Station,
    /// The record's samples \[s, m/s²\], at a constant step.
    pub samples: Vec<Sample>,
    /// Digitiser offsets of the three channels \[counts\].
    pub offsets: [i32; 3],
    /// Samples per chunk (a record also ends when its 512 bytes are full).
    pub record_samples: usize,
    /// Record seconds per wall second.
    pub speedup: f64,
    /// The ring buffer's and the progress's directory.
    pub journal: Option<PathBuf>,
    /// Faults by chunk.
    pub faults: Vec<SourceFault>,
    /// A channel code never sent.
    pub missing: Option<String>,
    /// Time of the record's first sample \[s since 1970\] (`None`: now; a
    /// resumed journal keeps its own).
    pub start_s: Option<f64>,
}

impl SourceConfig {
    /// The record's sample step \[s\], after checking the settings.
    fn checked_step(&self) -> Result<f64, SourceError> {
        let bad = |m: &str| Err(SourceError::Setting(m.to_string()));
        if !(self.speedup.is_finite() && self.speedup > 0.0) {
            return bad("--speedup must be positive");
        }
        if self.record_samples == 0 {
            return bad("--record-samples must be ≥ 1");
        }
        if let Some(m) = &self.missing {
            if !self.station.channels().iter().any(|c| &c.code == m) {
                return bad(&format!("--missing {m}: not a channel of the station file"));
            }
        }
        if self.start_s.is_some_and(|s| !s.is_finite()) {
            return bad("--start must be a time in seconds since 1970");
        }
        match self.samples.as_slice() {
            [a, b, ..] if b.t > a.t => Ok(b.t - a.t),
            _ => bad("the record has fewer than two samples"),
        }
    }
}

/// The progress file beside the journal.
const PROGRESS: &str = "railquake-source.progress";

/// The progress beside the journal: the stream's start \[ns since 1970\]
/// and the chunks already pushed.
fn read_progress(dir: &Path) -> Option<(i64, usize)> {
    let text = std::fs::read_to_string(dir.join(PROGRESS)).ok()?;
    let mut words = text.split_whitespace();
    Some((words.next()?.parse().ok()?, words.next()?.parse().ok()?))
}

/// Writes the progress aside and renames it into place.
fn write_progress(dir: &Path, start_ns: i64, chunks: usize) -> Result<(), SourceError> {
    let path = dir.join(PROGRESS);
    let tmp = dir.join(format!("{PROGRESS}.tmp"));
    std::fs::write(&tmp, format!("{start_ns} {chunks}\n"))
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|cause| SourceError::Io {
            what: format!("cannot write {}", path.display()),
            cause,
        })
}

/// Flips the lowest bit of the first Steim difference word after X₀ and
/// X_n (frame 0, word 3): the record still parses.
fn corrupt(record: &mut [u8]) {
    let data = usize::from(u16::from_be_bytes([record[44], record[45]]));
    if let Some(b) = record.get_mut(data + 15) {
        *b ^= 1;
    }
}

/// Seconds since 1970 now.
fn wall_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The stream's first sample's wall time \[ns since 1970\] and the chunks
/// already sent: the journal's, or the configured start (default now) and
/// none.
fn start_point(cfg: &SourceConfig) -> (i64, usize) {
    if let Some(p) = cfg.journal.as_deref().and_then(read_progress) {
        return p;
    }
    (
        (cfg.start_s.unwrap_or_else(wall_now) * 1e9).round() as i64,
        0,
    )
}

/// One chunk of the record: its first sample's time \[ns\], the rate
/// \[Hz\], its samples and whether its first channel's record is corrupted.
struct Chunk {
    t0: i64,
    rate: f64,
    range: std::ops::Range<usize>,
    corrupted: bool,
}

/// Encodes `chunk` of each channel's `counts` (but the `missing` one) as
/// Steim-2 records and pushes them into the server's store.
fn push_chunk(
    store: &seedlink_rs_server::DataStore,
    station: &Station,
    (counts, missing): (&[Vec<i32>; 3], Option<&str>),
    chunk: &Chunk,
) -> Result<(), SourceError> {
    for (c, ch) in station.channels().iter().enumerate() {
        if missing == Some(ch.code.as_str()) {
            continue;
        }
        let nslc = (
            station.network.as_str(),
            station.station.as_str(),
            ch.location.as_str(),
            ch.code.as_str(),
        );
        let records = encode_steim2(nslc, chunk.t0, chunk.rate, &counts[c][chunk.range.clone()])?;
        for mut r in records {
            if c == 0 && chunk.corrupted {
                corrupt(&mut r);
            }
            store
                .push(&station.network, &station.station, &r)
                .map_err(|e| SourceError::Push(e.to_string()))?;
        }
    }
    Ok(())
}

/// Runs the source until `stop` is set: binds the server, calls
/// `listening` with its address and whether (at which chunk) a journal
/// resumed it, streams the record's chunks as they fall due, then serves
/// until stopped.
pub fn serve(
    cfg: &SourceConfig,
    stop: &AtomicBool,
    listening: impl FnOnce(SocketAddr, usize),
) -> Result<(), SourceError> {
    let dt = cfg.checked_step()?;
    let io = |what: String| move |cause: std::io::Error| SourceError::Io { what, cause };
    let counts = cfg.station.counts(&cfg.samples, cfg.offsets);
    let (start_ns, done) = start_point(cfg);
    if let Some(dir) = &cfg.journal {
        std::fs::create_dir_all(dir).map_err(io(format!("cannot create {}", dir.display())))?;
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(io("cannot start the server's runtime".into()))?;
    // The crate's server listens on a loopback port of its own; clients
    // reach it through the front (`seedlink_front`) on the configured one.
    let server = runtime
        .block_on(SeedLinkServer::bind_with_config(
            "127.0.0.1:0",
            ServerConfig {
                persist_dir: cfg.journal.clone(),
                ..ServerConfig::default()
            },
        ))
        .map_err(|e| SourceError::Server(format!("cannot start the SeedLink server: {e}")))?;
    let front = runtime
        .block_on(tokio::net::TcpListener::bind(&cfg.listen))
        .map_err(|e| SourceError::Server(format!("cannot listen on {}: {e}", cfg.listen)))?;
    let address = front
        .local_addr()
        .map_err(|e| SourceError::Server(format!("the server's address: {e}")))?;
    let store = server.store().clone();
    let connector = server.local_connector();
    let shutdown = server.shutdown_handle();
    let (stop_front, front_stopped) = tokio::sync::watch::channel(false);
    runtime.spawn(server.run());
    runtime.spawn(crate::seedlink_front::serve(
        front,
        connector,
        front_stopped,
    ));
    listening(address, done);
    let result = stream(cfg, (&store, &counts), (start_ns, done, dt), stop);
    if result.is_ok() {
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    let _ = stop_front.send(true);
    shutdown.shutdown();
    runtime.shutdown_timeout(Duration::from_secs(1));
    result
}

/// Pushes chunks `done..` of the record as each falls due (when its last
/// sample has been recorded, at the configured speed-up), until the record
/// ends or `stop` is set.
fn stream(
    cfg: &SourceConfig,
    (store, counts): (&seedlink_rs_server::DataStore, &[Vec<i32>; 3]),
    (start_ns, done, dt): (i64, usize, f64),
    stop: &AtomicBool,
) -> Result<(), SourceError> {
    let n = cfg.samples.len();
    let chunks = n.div_ceil(cfg.record_samples);
    let wall_start = start_ns as f64 * 1e-9;
    for k in done..chunks {
        let from = k * cfg.record_samples;
        let to = (from + cfg.record_samples).min(n);
        let due = wall_start + to as f64 * dt / cfg.speedup;
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            let now = wall_now();
            if now >= due {
                break;
            }
            std::thread::sleep(Duration::from_secs_f64((due - now).min(0.05)));
        }
        if !cfg.faults.contains(&SourceFault::Gap(k)) {
            let chunk = Chunk {
                t0: start_ns + ((from as f64 * dt) * 1e9).round() as i64,
                rate: 1.0 / dt,
                range: from..to,
                corrupted: cfg.faults.contains(&SourceFault::Corrupt(k)),
            };
            push_chunk(
                store,
                &cfg.station,
                (counts, cfg.missing.as_deref()),
                &chunk,
            )?;
        }
        if let Some(dir) = &cfg.journal {
            write_progress(dir, start_ns, k + 1)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_by_kind_and_chunk_and_refuse_anything_else() {
        assert_eq!(
            "gap@3".parse::<SourceFault>().ok(),
            Some(SourceFault::Gap(3))
        );
        assert_eq!(
            " corrupt @ 12".parse::<SourceFault>().ok(),
            Some(SourceFault::Corrupt(12))
        );
        for bad in ["gap", "gap@", "gap@x", "drop@2"] {
            assert!(
                matches!(bad.parse::<SourceFault>(), Err(SourceError::Fault(t)) if t == bad),
                "{bad}"
            );
        }
    }
}

//! `railquake seedlink-source`: a SeedLink server (the `seedlink-rs-server`
//! crate) on this machine that streams a record as a station would — each
//! channel in counts by the station file, with the digitiser's offsets, as
//! 512-byte Steim-2 miniSEED v2 records, paced at real time (or faster) and
//! stamped from the wall clock, so that a record's latency is real.
//!
//! With `--journal DIR` the server's ring buffer lives on disk and this
//! source's progress beside it: restarted on the same directory it resumes
//! the stream where it stopped, with the same times and sequence numbers (a
//! server restart). Faults for the tests: `gap@K` (chunk K never sent),
//! `corrupt@K` (a flipped bit in a Steim difference of the first
//! channel's record K) and `--missing CHA` (a channel never sent).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context};
use miniseed_rs::{encode, EncodingFormat, MseedRecord, Samples};
use railquake_core::records::Sample;
use railquake_runtime::seismic::miniseed::nano_time;
use railquake_runtime::seismic::station::Station;
use seedlink_rs_server::{SeedLinkServer, ServerConfig};

use super::parts::{stop_after, stop_on_signals};
use railquake_eval::record::{read_samples_with, read_station, Offset};

/// Options of `seedlink-source`.
#[derive(Debug, clap::Args)]
pub struct SeedLinkSourceArgs {
    /// Address to listen on (port 0: any free port; the chosen address is
    /// printed on the first line of stdout).
    #[arg(long, default_value = "127.0.0.1:18000")]
    pub listen: String,
    /// The record (components: first horizontal, second, optional
    /// vertical), processed, in m/s² after reading.
    #[arg(long)]
    pub record: PathBuf,
    /// Station file: whose channels, and their counts per m/s².
    #[arg(long)]
    pub station: PathBuf,
    /// Digitiser offsets of the three channels \[counts\].
    #[arg(long, value_delimiter = ',', default_value = "0,0,0")]
    pub offsets: Vec<i32>,
    /// Samples per record at most (the record also ends when its 512 bytes
    /// are full).
    #[arg(long, default_value_t = 100)]
    pub record_samples: usize,
    /// Record seconds per wall second (the records keep the record's own
    /// times and rate; their latency is real only at 1).
    #[arg(long, default_value_t = 1.0)]
    pub speedup: f64,
    /// Keep the ring buffer and the progress in this directory (a restart
    /// on it resumes the stream).
    #[arg(long)]
    pub journal: Option<PathBuf>,
    /// Faults: gap@K, corrupt@K (K: the chunk of `--record-samples`).
    #[arg(long, value_delimiter = ',')]
    pub faults: Vec<String>,
    /// A channel code never sent.
    #[arg(long)]
    pub missing: Option<String>,
    /// Time of the record's first sample \[s since 1970\] (default: now;
    /// a resumed journal keeps its own).
    #[arg(long)]
    pub start: Option<f64>,
    /// Stop after this many seconds (default: until Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
}

/// A fault of the source.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SourceFault {
    Gap(usize),
    Corrupt(usize),
}

fn parse_fault(text: &str) -> anyhow::Result<SourceFault> {
    let bad = || format!("fault {text:?}: use gap@K or corrupt@K");
    let (kind, at) = text.split_once('@').with_context(bad)?;
    let k: usize = at.trim().parse().ok().with_context(bad)?;
    match kind.trim() {
        "gap" => Ok(SourceFault::Gap(k)),
        "corrupt" => Ok(SourceFault::Corrupt(k)),
        _ => bail!(bad()),
    }
}

/// The progress beside the journal: the stream's start \[ns since 1970\]
/// and the chunks already pushed.
fn read_progress(dir: &Path) -> Option<(i64, usize)> {
    let text = std::fs::read_to_string(dir.join("railquake-source.progress")).ok()?;
    let mut words = text.split_whitespace();
    Some((words.next()?.parse().ok()?, words.next()?.parse().ok()?))
}

fn write_progress(dir: &Path, start_ns: i64, chunks: usize) -> anyhow::Result<()> {
    let path = dir.join("railquake-source.progress");
    let tmp = dir.join("railquake-source.progress.tmp");
    std::fs::write(&tmp, format!("{start_ns} {chunks}\n"))?;
    std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))
}

/// Steim-2 records of 512 bytes for `counts` from `start_ns`: as many
/// samples each as fit, at most `per_record`.
pub fn encode_records(
    (network, station, location, channel): (&str, &str, &str, &str),
    start_ns: i64,
    rate: f64,
    counts: &[i32],
) -> anyhow::Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    let mut from = 0;
    while from < counts.len() {
        let mut n = counts.len() - from;
        loop {
            let t = start_ns + ((from as f64 / rate) * 1e9).round() as i64;
            let record = MseedRecord::new()
                .with_nslc(network, station, location, channel)
                .with_start_time(nano_time(t))
                .with_sample_rate(rate)
                .with_encoding(EncodingFormat::Steim2)
                .with_record_length(512)
                .with_samples(Samples::Int(counts[from..from + n].to_vec()));
            match encode(&record) {
                Ok(bytes) => {
                    out.push(bytes);
                    break;
                }
                Err(_) if n > 1 => n = n.div_ceil(2),
                Err(e) => bail!("cannot encode {channel}: {e}"),
            }
        }
        from += n;
    }
    Ok(out)
}

/// Flips the lowest bit of the first Steim difference word after X₀ and
/// X_n (frame 0, word 3): the record still parses.
fn corrupt(record: &mut [u8]) {
    let data = usize::from(u16::from_be_bytes([record[44], record[45]]));
    if let Some(b) = record.get_mut(data + 15) {
        *b ^= 1;
    }
}

/// Each channel's counts: acceleration = sign × counts × size, so counts =
/// acceleration / (sign × size), plus the channel's digitiser offset.
fn channel_counts(samples: &[Sample], station: &Station, offsets: &[i32]) -> Vec<Vec<i32>> {
    station
        .channels()
        .iter()
        .enumerate()
        .map(|(c, ch)| {
            let per_count = ch.acceleration(1.0);
            samples
                .iter()
                .map(|s| {
                    let a = if usize::from(s.components) > c {
                        s.a[c]
                    } else {
                        0.0
                    };
                    (a / per_count + f64::from(offsets[c])).round() as i32
                })
                .collect()
        })
        .collect()
}

/// The stream's first sample's wall time \[ns since 1970\] and the chunks
/// already sent: the journal's, or `--start` (default now) and none.
fn start_point(args: &SeedLinkSourceArgs) -> anyhow::Result<(i64, usize)> {
    if let Some(p) = args.journal.as_deref().and_then(read_progress) {
        return Ok(p);
    }
    let now = SystemTime::now().duration_since(UNIX_EPOCH)?.as_secs_f64();
    let start = args.start.unwrap_or(now);
    anyhow::ensure!(
        start.is_finite(),
        "--start must be a time in seconds since 1970"
    );
    Ok(((start * 1e9).round() as i64, 0))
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
    (counts, missing): (&[Vec<i32>], Option<&str>),
    chunk: &Chunk,
) -> anyhow::Result<()> {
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
        let records = encode_records(nslc, chunk.t0, chunk.rate, &counts[c][chunk.range.clone()])?;
        for mut r in records {
            if c == 0 && chunk.corrupted {
                corrupt(&mut r);
            }
            store
                .push(&station.network, &station.station, &r)
                .map_err(|e| anyhow::anyhow!("push: {e}"))?;
        }
    }
    Ok(())
}

/// Runs the source.
pub fn run(args: &SeedLinkSourceArgs) -> anyhow::Result<()> {
    stop_on_signals();
    let station = read_station(&args.station)?;
    let samples = read_samples_with(&args.record, Some(Offset::Keep), Offset::Keep, None)?;
    let faults = args
        .faults
        .iter()
        .map(|f| parse_fault(f))
        .collect::<anyhow::Result<Vec<_>>>()?;
    anyhow::ensure!(
        args.offsets.len() == 3,
        "--offsets takes the three channels' offsets"
    );
    anyhow::ensure!(
        args.speedup.is_finite() && args.speedup > 0.0,
        "--speedup must be positive"
    );
    anyhow::ensure!(args.record_samples >= 1, "--record-samples must be ≥ 1");
    let channels = station.channels();
    if let Some(m) = &args.missing {
        anyhow::ensure!(
            channels.iter().any(|c| &c.code == m),
            "--missing {m}: not a channel of the station file"
        );
    }
    let dt = match samples.as_slice() {
        [a, b, ..] => b.t - a.t,
        _ => bail!("{}: fewer than two samples", args.record.display()),
    };
    let rate = 1.0 / dt;
    let counts = channel_counts(&samples, &station, &args.offsets);
    let (start_ns, done) = start_point(args)?;
    if let Some(dir) = &args.journal {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()?;
    let server = runtime.block_on(SeedLinkServer::bind_with_config(
        &args.listen,
        ServerConfig {
            persist_dir: args.journal.clone(),
            ..ServerConfig::default()
        },
    ))?;
    let address = server.local_addr()?;
    let store = server.store().clone();
    let shutdown = server.shutdown_handle();
    runtime.spawn(server.run());
    println!("listening on {address}");
    eprintln!(
        "seedlink-source: {}.{} from {} on {address}, {} samples at {rate} Hz{}",
        station.network,
        station.station,
        args.record.display(),
        samples.len(),
        if done > 0 {
            format!(" (resuming at chunk {done})")
        } else {
            String::new()
        }
    );
    let stop = AtomicBool::new(false);
    let result = std::thread::scope(|s| -> anyhow::Result<()> {
        s.spawn(|| stop_after(args.duration, &stop));
        let chunks = samples.len().div_ceil(args.record_samples);
        let wall_start = start_ns as f64 * 1e-9;
        for k in done..chunks {
            let from = k * args.record_samples;
            let to = (from + args.record_samples).min(samples.len());
            // Sent when its last sample has been recorded.
            let due = wall_start + to as f64 * dt / args.speedup;
            loop {
                if stop.load(Ordering::Relaxed) {
                    return Ok(());
                }
                let now = SystemTime::now().duration_since(UNIX_EPOCH)?.as_secs_f64();
                if now >= due {
                    break;
                }
                std::thread::sleep(Duration::from_secs_f64((due - now).min(0.05)));
            }
            if !faults.contains(&SourceFault::Gap(k)) {
                let t0 = start_ns + ((from as f64 * dt) * 1e9).round() as i64;
                let corrupted = faults.contains(&SourceFault::Corrupt(k));
                let chunk = Chunk {
                    t0,
                    rate,
                    range: from..to,
                    corrupted,
                };
                push_chunk(&store, &station, (&counts, args.missing.as_deref()), &chunk)?;
            }
            if let Some(dir) = &args.journal {
                write_progress(dir, start_ns, k + 1)?;
            }
        }
        eprintln!("seedlink-source: record sent; serving until stopped");
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
        }
        Ok(())
    });
    shutdown.shutdown();
    runtime.shutdown_timeout(Duration::from_secs(1));
    result
}

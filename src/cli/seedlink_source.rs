//! `railquake seedlink-source`: a SeedLink server on this machine that
//! streams a record as a station would
//! (`railquake_runtime::seedlink_source`): each channel in counts by the
//! station file, as Steim-2 miniSEED records paced at real time.
//!
//! With `--journal DIR` a restart on the same directory resumes the stream
//! where it stopped. Faults for the tests: `gap@K`, `corrupt@K` and
//! `--missing CHA`.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use railquake_eval::record::{read_samples_with, read_station, Offset};
use railquake_runtime::seedlink_source::{serve, SourceConfig, SourceFault};

use super::parts::{stop_after, stop_on_signals};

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

/// Runs the source.
pub fn run(args: &SeedLinkSourceArgs) -> anyhow::Result<()> {
    stop_on_signals();
    let offsets: [i32; 3] = args
        .offsets
        .as_slice()
        .try_into()
        .map_err(|_| anyhow::anyhow!("--offsets takes the three channels' offsets"))?;
    let cfg = SourceConfig {
        listen: args.listen.clone(),
        station: read_station(&args.station)?,
        samples: read_samples_with(&args.record, Some(Offset::Keep), Offset::Keep, None)?,
        offsets,
        record_samples: args.record_samples,
        speedup: args.speedup,
        journal: args.journal.clone(),
        faults: args
            .faults
            .iter()
            .map(|f| f.parse::<SourceFault>())
            .collect::<Result<_, _>>()?,
        missing: args.missing.clone(),
        start_s: args.start,
    };
    let stop = AtomicBool::new(false);
    std::thread::scope(|s| {
        s.spawn(|| stop_after(args.duration, &stop));
        let served = serve(&cfg, &stop, |address, done| {
            println!("listening on {address}");
            eprintln!(
                "seedlink-source: {}.{} from {} on {address}, {} samples{}",
                cfg.station.network,
                cfg.station.station,
                args.record.display(),
                cfg.samples.len(),
                if done > 0 {
                    format!(" (resuming at chunk {done})")
                } else {
                    String::new()
                }
            );
        });
        // The stop thread ends with the source.
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        served
    })?;
    Ok(())
}

//! `railquake ingest`: a station's SeedLink stream into the decision
//! service, through the runtime's connection thread (`seedlink`) and
//! pump (`ingest::pump`); this command reads the station file and the
//! service configuration, prints the status and writes the arrivals.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use anyhow::Context;
use indicatif::ProgressBar;
use railquake_runtime::ingest::pump::{
    pump, seconds, selectors, station_ingest, status_line, Outputs, PumpEvent, StreamBounds,
};
use railquake_runtime::seedlink::{self, LinkConfig};
use railquake_runtime::services::{node, quiet_logs, Sender};

use super::parts::{bridge_station, stop_after, stop_on_signals, RunArgs};
use railquake_eval::record::read_station_choosing;
use railquake_runtime::seismic::station_xml::Choice;

/// Options of `ingest`.
#[derive(Debug, clap::Args)]
pub struct IngestArgs {
    /// The SeedLink server, HOST:PORT.
    #[arg(long)]
    pub seedlink: String,
    /// Streams to take, NET.STA.LOC.CHA (default: the station file's
    /// three channels; of a StationXML document with several
    /// accelerometers, these choose one); each must be one of the station
    /// file's.
    #[arg(long, value_delimiter = ',')]
    pub select: Vec<String>,
    /// Station file (TOML or StationXML): sensitivities, orientations.
    #[arg(long)]
    pub station: PathBuf,
    /// The service configuration …
    #[arg(long)]
    pub config: PathBuf,
    /// … and the bridge in it that this station feeds (its `station` id and
    /// `track_azimuth_deg`).
    #[arg(long)]
    pub bridge: String,
    /// Which of the bridge's stations this is (its `station` or one of its
    /// `standby_stations`; default: its `station`).
    #[arg(long)]
    pub station_id: Option<u32>,
    /// Time 0 of the ground packets \[s since 1970\] (default: the
    /// station's first sample); give standby stations the same.
    #[arg(long)]
    pub origin: Option<f64>,
    /// Track azimuth \[degrees clockwise from north\], instead of the
    /// configuration's.
    #[arg(long)]
    pub track_azimuth: Option<f64>,
    /// Samples per ground packet (1–64).
    #[arg(long, default_value_t = 10)]
    pub samples_per_packet: usize,
    /// A record arriving later than this after its last sample makes the
    /// stream LATE \[s\].
    #[arg(long, default_value_t = 2.0)]
    pub late_after: f64,
    /// A channel silent this long while the others run on is
    /// CHANNEL_MISSING \[s\] (longer than a record lasts).
    #[arg(long, default_value_t = 10.0)]
    pub max_skew: f64,
    /// A record whose last sample is dated more than this ahead of the wall
    /// clock is refused (FUTURE_RECORD) \[s\]. A source faster than real
    /// time (`seedlink-source --speedup X`) dates its records ahead by
    /// (1 − 1/X) of the time streamed: give it more than that.
    #[arg(long, default_value_t = 1.0)]
    pub max_ahead: f64,
    /// A connection silent this long is dropped and made again \[s\].
    #[arg(long, default_value_t = 30.0)]
    pub network_timeout: f64,
    /// Write, per ground packet, its sequence, the stream time after its
    /// last sample \[ns\] and the wall time its record arrived \[ns\] (CSV).
    #[arg(long)]
    pub arrivals: Option<PathBuf>,
    /// Stop after this many seconds (default: until Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs the ingest.
pub fn run(args: &IngestArgs) -> anyhow::Result<()> {
    quiet_logs();
    stop_on_signals();
    // Of a StationXML document, the accelerometer of the selected streams
    // (or the only one) in force now.
    let choice = Choice {
        streams: args.select.clone(),
        ..Choice::now()
    };
    let station = read_station_choosing(&args.station, &choice)?;
    let (ids, azimuth, deadline_s) = bridge_station(&args.config, &args.bridge)?;
    let id = args.station_id.unwrap_or(ids[0]);
    anyhow::ensure!(
        ids.contains(&id),
        "--station-id {id}: bridge {} is fed by station(s) {ids:?}",
        args.bridge
    );
    anyhow::ensure!(
        ids.len() == 1 || args.origin.is_some(),
        "bridge {} has standby stations ({ids:?}): give each of their ingests the same --origin, so that they share the sample clock",
        args.bridge
    );
    let track = args.track_azimuth.or(azimuth).with_context(|| {
        format!(
            "bridge {} has no track_azimuth_deg in {}: give --track-azimuth",
            args.bridge,
            args.config.display()
        )
    })?;
    let selectors = selectors(&station, &args.select)?;
    let mut ingest = station_ingest(
        &station,
        id,
        track,
        StreamBounds {
            samples_per_packet: args.samples_per_packet,
            late_after_s: args.late_after,
            max_skew_s: args.max_skew,
            max_ahead_s: args.max_ahead,
            deadline_s: Some(deadline_s),
        },
        args.origin,
    )
    .with_context(|| format!("with {}", args.station.display()))?;
    anyhow::ensure!(
        args.network_timeout.is_finite() && args.network_timeout > 0.0,
        "--network-timeout must be a positive number of seconds"
    );
    let link = LinkConfig::for_station(
        &args.seedlink,
        &station,
        selectors,
        Duration::from_secs_f64(args.network_timeout),
    );
    let names = args.run.names();
    let n = node("railquake-ingest")?;
    let out = Outputs {
        ground: Sender::open(&n, &names.ground(id))?,
        health: Sender::open(&n, &names.health(id))?,
    };
    let (tx, rx) = mpsc::channel();
    // The connection thread ends with the process (it blocks on reads).
    std::thread::spawn(move || seedlink::run(&link, &tx));
    eprintln!(
        "ingest: {}.{} from {} → station {id} (bridge {}, track {track}°)",
        station.network, station.station, args.seedlink, args.bridge
    );
    let stop = AtomicBool::new(false);
    // Kept only when asked for: a long run would grow it.
    let mut arrivals = args
        .arrivals
        .as_ref()
        .map(|_| String::from("sequence,t_end_ns,arrival_wall_ns\n"));
    let status = ProgressBar::new_spinner();
    let last = std::thread::scope(|s| {
        s.spawn(|| stop_after(args.duration, &stop));
        let observe = |event: PumpEvent| match event {
            PumpEvent::Packet(p, at) => {
                if let Some(text) = arrivals.as_mut() {
                    let end = p.t0_ns + (p.duration() * 1e9).round() as i64;
                    let wall = (seconds(at) * 1e9).round() as i64;
                    let _ = writeln!(text, "{},{end},{wall}", p.sequence);
                }
            }
            PumpEvent::Status(line) => status.set_message(line),
            PumpEvent::Notice(line) => status.suspend(|| eprintln!("ingest: {line}")),
        };
        let result = pump(&mut ingest, &station, &rx, &out, &stop, observe);
        stop.store(true, Ordering::Relaxed);
        result
    })?;
    status.finish_and_clear();
    eprintln!("ingest: {}", status_line(&ingest, &last));
    if let (Some(path), Some(arrivals)) = (&args.arrivals, arrivals) {
        std::fs::write(path, arrivals)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

//! `railquake ingest`: a station's SeedLink stream into the decision
//! service. Frames come from the connection thread (`seedlink_link`); each
//! is decoded (miniSEED v2, the checks of `motion::miniseed`), turned to
//! m/s² by the station file, and handed to the runtime's `Ingest`, which
//! merges the channels, removes the offset, rotates to the track and cuts
//! ground packets; they go out on `ground/<station>`, and the stream's
//! health on `health/<station>` at every change and every second.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context};
use indicatif::ProgressBar;
use railquake_core::offset::OffsetConfig;
use railquake_core::rotation::TrackRotation;
use railquake_rom::motion::miniseed::{records, station_record};
use railquake_rom::motion::station::Station;
use railquake_runtime::ingest::assembler::ChannelRecord;
use railquake_runtime::ingest::health::flag_text;
use railquake_runtime::ingest::{Ingest, IngestConfig};
use railquake_runtime::payload::{GroundPacket, StationHealthPacket};
use railquake_runtime::services::{node, quiet_logs, Sender};

use super::parts::{bridge_station, stop_after, stop_on_signals, RunArgs};
use super::record::read_station;
use super::seedlink_link::{self, LinkConfig, LinkEvent};

/// Options of `ingest`.
#[derive(Debug, clap::Args)]
pub struct IngestArgs {
    /// The SeedLink server, HOST:PORT.
    #[arg(long)]
    pub seedlink: String,
    /// Streams to take, NET.STA.LOC.CHA (default: the station file's
    /// three channels); each must be one of the station file's.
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

/// The SeedLink v3 selector `LLCCC.D` of NET.STA.LOC.CHA, checked against
/// the station.
fn selector(text: &str, station: &Station) -> anyhow::Result<String> {
    let parts: Vec<&str> = text.split('.').collect();
    let [net, sta, loc, cha] = parts.as_slice() else {
        bail!("--select {text:?}: use NET.STA.LOC.CHA, e.g. XX.BRG1.00.HNE");
    };
    if *net != station.network || *sta != station.station {
        bail!(
            "--select {text}: the station file is {}.{}",
            station.network,
            station.station
        );
    }
    let known = station
        .channels()
        .iter()
        .any(|c| c.code == *cha && c.location == *loc);
    anyhow::ensure!(
        known,
        "--select {text}: channel {loc}.{cha} is not in the station file"
    );
    Ok(format!("{loc}{cha}.D"))
}

/// The ingest of `station` as station `id` on a track towards `track_deg`
/// (its packets' size, the late and the skew bounds), the offset filter at
/// its default corner, times from `origin_s` (or the first record).
pub fn new_ingest(
    station: &Station,
    id: u32,
    track_deg: f64,
    (samples_per_packet, late_after_s, max_skew_s): (usize, f64, f64),
    origin_s: Option<f64>,
) -> anyhow::Result<Ingest> {
    let rotation =
        TrackRotation::new(station.azimuths(), track_deg).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(Ingest::new(IngestConfig {
        station: id,
        rotation,
        samples_per_packet,
        late_after_s,
        max_skew_s,
        offset_corner_hz: OffsetConfig::DEFAULT_CORNER_HZ,
        origin_s,
    })?)
}

/// The connection to `address` for `station`'s `selectors` (all its
/// channels when empty): reconnecting after 0.2 s, doubling to 5 s.
pub fn link_config(
    address: &str,
    station: &Station,
    selectors: Vec<String>,
    read_timeout: Duration,
) -> LinkConfig {
    LinkConfig {
        address: address.to_string(),
        network: station.network.clone(),
        station: station.station.clone(),
        selectors,
        read_timeout,
        backoff: (Duration::from_millis(200), Duration::from_secs(5)),
    }
}

fn seconds(t: SystemTime) -> f64 {
    t.duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Runs the ingest.
pub fn run(args: &IngestArgs) -> anyhow::Result<()> {
    quiet_logs();
    stop_on_signals();
    let station = read_station(&args.station)?;
    let (ids, azimuth) = bridge_station(&args.config, &args.bridge)?;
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
    let selectors = if args.select.is_empty() {
        station
            .channels()
            .iter()
            .map(|c| format!("{}{}.D", c.location, c.code))
            .collect()
    } else {
        args.select
            .iter()
            .map(|s| selector(s, &station))
            .collect::<anyhow::Result<Vec<_>>>()?
    };
    let mut ingest = new_ingest(
        &station,
        id,
        track,
        (args.samples_per_packet, args.late_after, args.max_skew),
        args.origin,
    )
    .with_context(|| format!("with {}", args.station.display()))?;
    anyhow::ensure!(
        args.network_timeout.is_finite() && args.network_timeout > 0.0,
        "--network-timeout must be a positive number of seconds"
    );
    let link = link_config(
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
    std::thread::spawn(move || seedlink_link::run(&link, &tx));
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
        let each = |p: &GroundPacket, at: SystemTime| {
            if let Some(text) = arrivals.as_mut() {
                let end = p.t0_ns + (p.duration() * 1e9).round() as i64;
                let wall = (seconds(at) * 1e9).round() as i64;
                let _ = writeln!(text, "{},{end},{wall}", p.sequence);
            }
        };
        let report = |line: String| status.set_message(line);
        let result = pump(&mut ingest, &station, &rx, &out, &stop, each, report);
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

/// The streams an ingest publishes on.
pub struct Outputs {
    /// Its station's ground packets.
    pub ground: Sender<GroundPacket>,
    /// Its station's health reports.
    pub health: Sender<StationHealthPacket>,
}

/// Takes the connection's events until `stop` is set: decodes each frame,
/// feeds the ingest and publishes its ground packets (`each` sees every one
/// with its record's arrival), and publishes the health at every change
/// and every second (`report` gets the status line then; a change is
/// printed). Returns the last health report.
pub fn pump(
    ingest: &mut Ingest,
    station: &Station,
    events: &mpsc::Receiver<LinkEvent>,
    out: &Outputs,
    stop: &AtomicBool,
    mut each: impl FnMut(&GroundPacket, SystemTime),
    mut report: impl FnMut(String),
) -> anyhow::Result<StationHealthPacket> {
    let id = ingest.config().station;
    let mut last_flags = u32::MAX;
    let mut last_report = Instant::now();
    let mut health = ingest.health(0);
    while !stop.load(Ordering::Relaxed) {
        match events.recv_timeout(Duration::from_millis(100)) {
            Ok(LinkEvent::Connected) => ingest.connection(true),
            Ok(LinkEvent::Disconnected(why)) => {
                eprintln!("ingest: {why}; reconnecting");
                ingest.connection(false);
            }
            Ok(LinkEvent::Frame {
                sequence,
                payload,
                arrival,
            }) => {
                for p in frame(ingest, station, sequence, &payload, arrival) {
                    out.ground.send(p)?;
                    each(&p, arrival);
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => bail!("the connection thread ended"),
        }
        ingest.tick(seconds(SystemTime::now()));
        let flags = ingest.flags();
        if flags != last_flags || last_report.elapsed() >= Duration::from_secs(1) {
            let wall = (seconds(SystemTime::now()) * 1e9).round() as i64;
            health = ingest.health(wall);
            out.health.send(health)?;
            if flags != last_flags {
                eprintln!("ingest: station {id} {}", flag_text(flags));
            }
            last_flags = flags;
            last_report = Instant::now();
            report(status_line(ingest, &health));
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
fn status_line(ingest: &Ingest, h: &StationHealthPacket) -> String {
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

//! `railquake serve`, `railquake replay`, `railquake monitor`: the demo's three
//! parts as separate processes, meeting over iceoryx2 under a service prefix
//! (`railquake/<run>` with `--run`, `railquake` without).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{bail, Context};
use railquake_core::engine::{Engine, EngineConfig, TrainState};
use railquake_core::package::ModelPackage;
use railquake_rom::vehicle::Train;
use railquake_runtime::decision::{serve, Bridge, PredictionSetup};
use railquake_runtime::ingest::health::flag_text;
use railquake_runtime::lookahead::LookaheadConfig;
use railquake_runtime::monitor::{timeline_line, to_csv, watch};
use railquake_runtime::payload::GroundPacket;
use railquake_runtime::placement::{fifo_priority, pin_current_thread};
use railquake_runtime::replay::{replay, Fault, ReplayOptions};
use railquake_runtime::services::{node, quiet_logs, Names, Sender};
use railquake_runtime::shutdown;
use serde::Deserialize;

use super::record::{ground_motion, parse_components, read_samples_with, Offset};

/// Standard gravity \[m/s²\].
const G: f64 = railquake_core::records::G;

/// Which service names to use.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Run id: services under `railquake/<RUN>/` (default: `railquake/`).
    #[arg(long)]
    pub run: Option<String>,
}

impl RunArgs {
    pub fn names(&self) -> Names {
        self.run
            .as_deref()
            .map_or_else(Names::production, Names::for_run)
    }
}

/// The service configuration (TOML).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ServiceConfig {
    /// A ground stream silent this long is stale \[ms\].
    deadline_ms: u64,
    /// Pin the service's thread to this CPU (its tables stay in that core's
    /// cache).
    #[serde(default)]
    cpu: Option<usize>,
    /// Run the service's thread under SCHED_FIFO at this priority (1–99;
    /// needs the privilege).
    #[serde(default)]
    fifo_priority: Option<i32>,
    /// The stations' full scale \[g\]: a sample beyond it is refused as
    /// implausible (default 4 g).
    #[serde(default)]
    full_scale_g: Option<f64>,
    bridges: Vec<BridgeEntry>,
}

/// One monitored bridge.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BridgeEntry {
    /// Name of its advisory service.
    name: String,
    /// Bridge TOML (a package is built) …
    bridge: Option<PathBuf>,
    /// … or a model package.
    package: Option<PathBuf>,
    /// Train TOML (vehicle types and consist).
    train: PathBuf,
    /// Modes when building from the bridge TOML.
    #[serde(default = "default_modes")]
    modes: usize,
    /// Station whose ground packets drive it.
    station: u32,
    /// Stations that take over, in this order, when the one in use fails
    /// (redundancy: the engine takes one uniform ground motion).
    #[serde(default)]
    standby_stations: Vec<u32>,
    /// Azimuth of the track's +x \[degrees clockwise from north\]: how
    /// `ingest` turns the station's horizontals to track axes.
    #[serde(default)]
    track_azimuth_deg: Option<f64>,
    /// Track whose train states it follows.
    track: String,
    /// Train state until the first train packet: head position \[m\] and
    /// speed \[km/h\].
    s_head: f64,
    speed_kmh: f64,
    /// Site whose forecasts (`forecast/<site>`) drive predictive
    /// advisories (the train TOML's `[brakes]` give the actions).
    #[serde(default)]
    forecast_site: Option<String>,
    /// Look-ahead members per forecast.
    #[serde(default)]
    lookahead_members: Option<usize>,
    /// The look-ahead's wall-time budget \[s\] (default 1 s).
    #[serde(default)]
    lookahead_budget_s: Option<f64>,
}

fn default_modes() -> usize {
    60
}

fn read_config(path: &std::path::Path) -> anyhow::Result<ServiceConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("in {}", path.display()))
}

/// The station ids (the one in use first, then the standbys) and the
/// track azimuth (if given) of bridge `name` in the service configuration
/// `path`.
pub fn bridge_station(
    path: &std::path::Path,
    name: &str,
) -> anyhow::Result<(Vec<u32>, Option<f64>)> {
    let cfg = read_config(path)?;
    let b = cfg
        .bridges
        .iter()
        .find(|b| b.name == name)
        .with_context(|| {
            let names: Vec<&str> = cfg.bridges.iter().map(|b| b.name.as_str()).collect();
            format!(
                "{}: no bridge {name:?} (it has {})",
                path.display(),
                names.join(", ")
            )
        })?;
    let ids = std::iter::once(b.station)
        .chain(b.standby_stations.iter().copied())
        .collect();
    Ok((ids, b.track_azimuth_deg))
}

/// Sets `stop` after `duration` seconds (never without one) or at Ctrl-C /
/// SIGTERM once [`stop_on_signals`] ran (the part then ends normally: its
/// summary printed, its files written); returns as soon as someone else
/// sets it.
pub fn stop_after(duration: Option<f64>, stop: &AtomicBool) {
    let started = std::time::Instant::now();
    while !stop.load(Ordering::Relaxed) {
        if shutdown::requested() {
            eprintln!("stopping (signal)");
            stop.store(true, Ordering::Relaxed);
            return;
        }
        if duration.is_some_and(|d| started.elapsed().as_secs_f64() >= d) {
            stop.store(true, Ordering::Relaxed);
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Routes Ctrl-C and SIGTERM to [`stop_after`].
pub fn stop_on_signals() {
    if let Err(e) = shutdown::install() {
        eprintln!("warning: Ctrl-C will not stop cleanly: {e}");
    }
}

/// Options of `serve`.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Service configuration TOML.
    #[arg(long)]
    pub config: PathBuf,
    /// Stop after this many seconds (default: until Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs the decision service.
pub fn run_serve(args: &ServeArgs) -> anyhow::Result<()> {
    quiet_logs();
    stop_on_signals();
    let cfg = read_config(&args.config)?;
    anyhow::ensure!(
        !cfg.bridges.is_empty(),
        "{}: no bridges",
        args.config.display()
    );
    let base = args.config.parent().map(PathBuf::from).unwrap_or_default();
    let mut packages = Vec::new();
    let mut trains = Vec::new();
    for b in &cfg.bridges {
        let train = Train::load(&base.join(&b.train))?;
        super::check_speeds(&train, &[b.speed_kmh])?;
        let bytes = match (&b.bridge, &b.package) {
            (Some(bridge), None) => {
                let t = std::fs::read_to_string(base.join(bridge))
                    .with_context(|| format!("cannot read {}", bridge.display()))?;
                railquake_rom::package::build(&t, &train.vehicles, b.modes, 1e-3)?
            }
            (None, Some(p)) => std::fs::read(base.join(p))
                .with_context(|| format!("cannot read {}", p.display()))?,
            _ => bail!(
                "bridge {}: give exactly one of `bridge` and `package`",
                b.name
            ),
        };
        packages.push(bytes);
        trains.push(train);
    }
    let mut bridges = Vec::new();
    for (k, b) in cfg.bridges.iter().enumerate() {
        let pkg = ModelPackage::parse(&packages[k])
            .map_err(|e| anyhow::anyhow!("bridge {}: {e}", b.name))?;
        let start = TrainState {
            t: 0.0,
            s_head: b.s_head,
            speed: b.speed_kmh / 3.6,
            acceleration: 0.0,
        };
        // The engine runs at the step its package was built for.
        let defaults = EngineConfig::with_limits(pkg.limits());
        let engine_cfg = EngineConfig {
            dt: pkg.provenance().dt,
            max_ground_acceleration: cfg
                .full_scale_g
                .map_or(defaults.max_ground_acceleration, |g| g * G),
            ..defaults
        };
        let engine = Engine::new(pkg, &trains[k].consist(), engine_cfg, start)
            .map_err(|e| anyhow::anyhow!("bridge {}: {e}", b.name))?;
        bridges.push(Bridge {
            name: b.name.clone(),
            model: k as u32 + 1,
            station: b.station,
            standby: b.standby_stations.clone(),
            track: b.track.clone(),
            engine,
            prediction: b.forecast_site.as_ref().map(|site| PredictionSetup {
                site: site.clone(),
                brakes: trains[k].brakes,
                lookahead: LookaheadConfig {
                    members: b
                        .lookahead_members
                        .unwrap_or(LookaheadConfig::default().members),
                    budget: b
                        .lookahead_budget_s
                        .map(Duration::from_secs_f64)
                        .or(LookaheadConfig::default().budget),
                    ..LookaheadConfig::default()
                },
            }),
        });
    }
    let names = args.run.names();
    let (ready, stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let n = node("railquake-serve")?;
    let stats = std::thread::scope(|s| {
        s.spawn(|| stop_after(args.duration, &stop));
        s.spawn(|| {
            while !ready.load(Ordering::Acquire) {
                std::thread::sleep(Duration::from_millis(5));
            }
            eprintln!(
                "serving {} bridge(s); stale after {} ms",
                cfg.bridges.len(),
                cfg.deadline_ms
            );
        });
        // Placement is an optimisation: refused, the service still runs.
        if let Some(cpu) = cfg.cpu {
            if let Err(e) = pin_current_thread(cpu) {
                eprintln!("warning: cannot pin the service to CPU {cpu}: {e}");
            }
        }
        if let Some(p) = cfg.fifo_priority {
            if let Err(e) = fifo_priority(p) {
                eprintln!("warning: cannot run the service under SCHED_FIFO {p}: {e}");
            }
        }
        let result = serve(
            &n,
            &names,
            bridges,
            Duration::from_millis(cfg.deadline_ms),
            (&ready, &stop),
        );
        ready.store(true, Ordering::Release);
        stop.store(true, Ordering::Relaxed);
        result
    })?;
    eprintln!(
        "served: {} packets, {} advisories; refused {}, gaps {}, out of order {}, stale {}",
        stats.packets, stats.advisories, stats.invalid, stats.gaps, stats.out_of_order, stats.stale
    );
    if stats.restarts > 0 {
        eprintln!("publishers started again: {}", stats.restarts);
    }
    if stats.failovers > 0 {
        eprintln!("fail-overs to a standby station: {}", stats.failovers);
    }
    if stats.station_reports > 0 {
        eprintln!(
            "station health: {} reports, {} unhealthy; seen: {}",
            stats.station_reports,
            stats.station_fault_reports,
            flag_text(stats.station_flags_seen)
        );
    }
    let p = &stats.prediction;
    if p.forecasts > 0 {
        eprintln!(
            "forecasts: {} received, {} refused; look-aheads: {} started, {} outlooks, {} failed",
            p.forecasts, p.refused_forecasts, p.launched, p.outlooks, p.failed
        );
    }
    if let Some(why) = &stats.last_prediction_refusal {
        eprintln!("last refusal: {why}");
    }
    Ok(())
}

/// Options of `replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// Record (AT2, K-NET, CSV).
    pub record: PathBuf,
    /// Station id.
    #[arg(long, default_value_t = 1)]
    pub station: u32,
    /// Samples per packet (1–64).
    #[arg(long, default_value_t = 10)]
    pub samples_per_packet: usize,
    /// Pace at real time.
    #[arg(long, conflicts_with_all = ["fast", "speedup"])]
    pub realtime: bool,
    /// As fast as possible.
    #[arg(long, conflicts_with = "speedup")]
    pub fast: bool,
    /// Record seconds per wall second (default 1: real time).
    #[arg(long)]
    pub speedup: Option<f64>,
    /// Faults: drop@N, duplicate@N, reorder@N, nan@N, pause@N:SECONDS, kill@N.
    #[arg(long, value_delimiter = ',')]
    pub faults: Vec<String>,
    /// Component map.
    #[arg(long, default_value = "h1=y,h2=x")]
    pub components: String,
    /// The record's offset: `online` (the causal filter; the default for
    /// K-NET and miniSEED), `mean`, `keep` (the default for processed records).
    #[arg(long, value_enum)]
    pub offset: Option<Offset>,
    /// Station file (TOML) of a miniSEED record.
    #[arg(long = "station-file")]
    pub station_file: Option<PathBuf>,
    /// Scale to this horizontal PGA \[g\].
    #[arg(long)]
    pub pga: Option<f64>,
    /// Vertical = ratio × first component.
    #[arg(long)]
    pub vertical_ratio: Option<f64>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs the replay publisher.
pub fn run_replay(args: &ReplayArgs) -> anyhow::Result<()> {
    quiet_logs();
    anyhow::ensure!(
        (1..=64).contains(&args.samples_per_packet),
        "--samples-per-packet must be 1 to 64"
    );
    let faults = args
        .faults
        .iter()
        .map(|f| {
            Fault::parse(f).with_context(|| {
                format!(
                    "fault {f:?}: use drop@N, duplicate@N, reorder@N, nan@N, pause@N:S or kill@N"
                )
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let samples = read_samples_with(
        &args.record,
        args.offset,
        Offset::Online,
        args.station_file.as_deref(),
    )?;
    // A station's record carries its vertical as the third component.
    let components = match &args.station_file {
        Some(_) if !args.components.contains("v=") => {
            format!("{},v=z", args.components)
        }
        _ => args.components.clone(),
    };
    let g = ground_motion(
        &samples,
        parse_components(&components)?,
        args.pga,
        args.vertical_ratio,
    )?;
    let feed: Vec<(f64, [f64; 3])> = g.t.iter().copied().zip(g.a.iter().copied()).collect();
    let speedup = if args.fast {
        None
    } else {
        let s = args.speedup.unwrap_or(1.0);
        anyhow::ensure!(s.is_finite() && s > 0.0, "--speedup must be positive");
        Some(s)
    };
    let n = node("railquake-replay")?;
    let sender: Sender<GroundPacket> = Sender::open(&n, &args.run.names().ground(args.station))?;
    let opts = ReplayOptions {
        station: args.station,
        samples_per_packet: args.samples_per_packet,
        speedup,
        faults,
    };
    let report = replay(&sender, &feed, &opts)?;
    eprintln!(
        "replayed {}: {} packets sent{}",
        args.record.display(),
        report.sent,
        if report.killed {
            " (killed by a fault)"
        } else {
            ""
        }
    );
    Ok(())
}

/// Options of `monitor`.
#[derive(Debug, clap::Args)]
pub struct MonitorArgs {
    /// Bridge whose advisories to follow.
    #[arg(long)]
    pub bridge: String,
    /// Also write every advisory to this CSV at the end.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Stop after this many seconds (default: until Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs the monitor.
pub fn run_monitor(args: &MonitorArgs) -> anyhow::Result<()> {
    quiet_logs();
    stop_on_signals();
    let names = args.run.names();
    let (ready, stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let n = node("railquake-monitor")?;
    let packets = std::thread::scope(|s| {
        s.spawn(|| stop_after(args.duration, &stop));
        eprintln!("monitor: following {} (Ctrl-C stops)", args.bridge);
        let result = watch(&n, &names, &args.bridge, (&ready, &stop), |p, changed| {
            if changed {
                println!("{}", timeline_line(p));
            }
        });
        stop.store(true, Ordering::Relaxed);
        result
    })?;
    if let Some(path) = &args.csv {
        std::fs::write(path, to_csv(&packets))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

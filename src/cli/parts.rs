//! `railquake serve`, `railquake replay`, `railquake monitor`: the demo's three
//! parts as separate processes, meeting over iceoryx2 under a service prefix
//! (`railquake/<run>` with `--run`, `railquake` without).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use railquake_core::package::ModelPackage;
use railquake_rom::vehicle::Train;
use railquake_runtime::config::{BridgeEntry, ModelSource, ServiceConfig};
use railquake_runtime::ingest::health::flag_text;
use railquake_runtime::live::board::BridgeInfo;
use railquake_runtime::live::http::{HttpConfig, LiveServer};
use railquake_runtime::live::telemetry::Telemetry;
use railquake_runtime::monitor::{timeline_line, to_csv, watch};
use railquake_runtime::payload::GroundPacket;
use railquake_runtime::replay::{replay, Fault, ReplayOptions};
use railquake_runtime::service_thread::{spawn_service, Placement, ServiceFlags, ServiceSetup};
use railquake_runtime::services::{node, quiet_logs, Names, Sender};
use railquake_runtime::shutdown;
use std::path::Path;

use railquake_eval::record::{ground_motion, parse_components, read_samples_with, Offset};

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

/// What an ingest needs of its bridge in the service configuration `path`:
/// the station ids (the one in use first, then the standbys), the track
/// azimuth (if given) and the service's deadline \[s\].
pub fn bridge_station(
    path: &std::path::Path,
    name: &str,
) -> anyhow::Result<(Vec<u32>, Option<f64>, f64)> {
    let cfg = ServiceConfig::read(path)?;
    let b = cfg.bridge_named(path, name)?;
    Ok((
        b.stations(),
        b.track_azimuth_deg,
        cfg.deadline().as_secs_f64(),
    ))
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
    /// Serve the operators' page, /metrics and /healthz at this address
    /// (e.g. 127.0.0.1:8080; port 0: any free port, printed).
    #[arg(long, value_name = "ADDR:PORT")]
    pub http: Option<std::net::SocketAddr>,
    /// Token every HTTP request must carry (`?token=` or `Authorization:
    /// Bearer`); needed for an address other than the loopback.
    #[arg(
        long,
        env = "RAILQUAKE_HTTP_TOKEN",
        hide_env_values = true,
        requires = "http"
    )]
    pub http_token: Option<String>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// The package bytes of `b`: read, or built from its bridge TOML for
/// `train` (a convenience of the CLI: the rom builds it, at 1 ms).
fn package_bytes(b: &BridgeEntry, base: &Path, train: &Train) -> anyhow::Result<Vec<u8>> {
    Ok(match b.model_source()? {
        ModelSource::Bridge(bridge) => {
            let t = std::fs::read_to_string(base.join(bridge))
                .with_context(|| format!("cannot read {}", bridge.display()))?;
            railquake_rom::package::build(
                &t,
                &train.vehicles,
                b.modes,
                railquake_rom::package::DEFAULT_DT,
            )?
        }
        ModelSource::Package(p) => {
            std::fs::read(base.join(p)).with_context(|| format!("cannot read {}", p.display()))?
        }
    })
}

/// Runs the decision service.
pub fn run_serve(args: &ServeArgs) -> anyhow::Result<()> {
    quiet_logs();
    stop_on_signals();
    let cfg = ServiceConfig::read(&args.config)?;
    let base = args.config.parent().map(PathBuf::from).unwrap_or_default();
    let mut packages = Vec::new();
    let mut trains = Vec::new();
    for b in &cfg.bridges {
        let train = Train::load(&base.join(&b.train))?;
        super::check_speeds(&train, &[b.speed_kmh])?;
        packages.push(package_bytes(b, &base, &train)?);
        trains.push(train);
    }
    let mut bridges = Vec::new();
    for (k, b) in cfg.bridges.iter().enumerate() {
        let pkg = ModelPackage::parse(&packages[k])
            .map_err(|e| anyhow::anyhow!("bridge {}: {e}", b.name))?;
        let consist = trains[k].consist();
        let train = (
            trains[k].spec.name.as_str(),
            consist.as_slice(),
            trains[k].brakes,
        );
        let bridge = b.bridge(k as u32 + 1, pkg, train, (cfg.full_scale_g, &base))?;
        eprintln!(
            "bridge {}: wheelsets {}",
            b.name,
            if bridge.engine.on_contact() {
                "free on the package's nonlinear contact"
            } else {
                "linked to the rails"
            }
        );
        bridges.push(bridge);
    }
    // The page's server first: an address in use is named before anything
    // runs.
    let (live, _server) = match args.http {
        Some(addr) => {
            let infos = bridges
                .iter()
                .zip(&trains)
                .map(|(b, t)| {
                    let e = &b.engine;
                    BridgeInfo::new(
                        &b.name,
                        e.package().track_length(),
                        t.length(),
                        e.config().limits.all_values(),
                    )
                })
                .collect();
            let (telemetry, feed) = Telemetry::new(bridges.len());
            let cfg = HttpConfig {
                addr,
                token: args.http_token.clone(),
            };
            let server = LiveServer::start(cfg, Arc::clone(&telemetry), feed, infos)?;
            eprintln!(
                "operators' page on http://{}/ (metrics /metrics, health /healthz{})",
                server.addr(),
                if args.http_token.is_some() {
                    "; token required"
                } else {
                    ""
                }
            );
            (Some(telemetry), Some(server))
        }
        None => (None, None),
    };
    let flags = ServiceFlags::default();
    let setup = ServiceSetup {
        node: "railquake-serve".into(),
        names: args.run.names(),
        bridges,
        deadline: cfg.deadline(),
        placement: Placement {
            cpu: cfg.cpu,
            fifo_priority: cfg.fifo_priority,
            strict: false,
        },
        live,
    };
    let stats = std::thread::scope(|s| -> anyhow::Result<_> {
        let service = spawn_service(s, &flags, setup)?.wait_ready(Duration::from_secs(10))?;
        eprintln!(
            "serving {} bridge(s); stale after {} ms",
            cfg.bridges.len(),
            cfg.deadline_ms
        );
        stop_after(args.duration, flags.stop_flag());
        Ok(service.join()?)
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
            "forecasts: {} received, {} refused; decision table: {} answered, {} could not; look-aheads: {} started, {} outlooks, {} failed",
            p.forecasts, p.refused_forecasts, p.table_answers, p.table_misses, p.launched, p.outlooks, p.failed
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

//! `railquake latency`: end-to-end latency from the publish of a ground
//! packet to the receipt of its advisory, over iceoryx2, with the decision
//! service on one thread and the publisher/receiver on another (the
//! machine's two cores), optionally with a third thread spinning to load a
//! core. In the same run it measures the service's compute time per packet
//! and a bare iceoryx2 publish → receive hop between two threads.
//!
//! Case: crh380a-8 standing across viaduct-10x32 (all 32 wheelsets on the
//! bridge: the most expensive step; linked, or with `--contact nonlinear`
//! free on the bundled contact file's section), 60 modes, fed FEMA far-field record 06 at 0.3 g
//! in a loop. Packets of K samples are published at `rate` packets per
//! second; the samples are consecutive, so the stream's sample rate is
//! K × rate and a packet lasts 1 / rate (the record is resampled to that
//! rate, so the motion keeps its own time scale).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::Context;
use iceoryx2::prelude::*;
use railquake_core::engine::{Engine, EngineConfig, TrainState};
use railquake_core::forecast::{Forecast, LogNormal};
use railquake_core::package::ModelPackage;
use railquake_runtime::decision::{PredictionSetup, ServiceStats};
use railquake_runtime::lookahead::LookaheadConfig;
use railquake_runtime::payload::{AdvisoryPacket, ForecastPacket, GroundPacket};
use railquake_runtime::placement::pin_current_thread;
use railquake_runtime::service_thread::{spawn_service, Placement, ServiceFlags, ServiceSetup};
use railquake_runtime::services::{node, quiet_logs, Names, Receiver, Sender};
use serde_json::json;

use railquake_runtime::seismic::station::Station;

use super::bundled;
use super::contact_summary::{with_contact_section, ContactMode};
use railquake_eval::record::{read_station, GroundMotion};
use railquake_runtime::ingest::pump::{pump, station_ingest, Outputs, StreamBounds};
use railquake_runtime::seedlink::{self, LinkConfig};
use railquake_runtime::seismic::miniseed::encode_steim2;

/// Options of `latency`.
#[derive(Debug, clap::Args)]
pub struct LatencyArgs {
    /// Packets to time.
    #[arg(long, default_value_t = 2000)]
    pub packets: usize,
    /// The bridge basis of the service's reduced model.
    #[command(flatten)]
    pub basis: super::basis::BasisArgs,
    /// Samples per packet (1–64).
    #[arg(long, default_value_t = 1)]
    pub samples_per_packet: usize,
    /// Packets per second.
    #[arg(long, default_value_t = 200.0)]
    pub rate: f64,
    /// Keep the other core busy with a spinning thread.
    #[arg(long)]
    pub load: bool,
    /// Run look-aheads in the background the whole time (a forecast in
    /// force from the start: one look-ahead per second of stream, on both
    /// cores at background priority), to measure what they cost the
    /// per-packet path.
    #[arg(long)]
    pub lookahead: bool,
    /// Feed the service through a SeedLink server on 127.0.0.1 and the
    /// ingest instead of publishing ground packets: each packet's samples
    /// go out as three Steim-2 records (station XX.BRG1 in counts), and the
    /// time runs from the push of its last record to the advisory.
    #[arg(long)]
    pub seedlink: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Pin the service to this CPU.
    #[arg(long)]
    pub service_cpu: Option<usize>,
    /// Pin the publisher to this CPU.
    #[arg(long)]
    pub publisher_cpu: Option<usize>,
    /// Pin the load to this CPU.
    #[arg(long)]
    pub load_cpu: Option<usize>,
    /// Run the service under SCHED_FIFO at this priority.
    #[arg(long)]
    pub fifo: Option<i32>,
    /// The wheel–rail contact of the service's engine: `nonlinear` adds the
    /// bundled contact file's section to the package, and the engine runs
    /// its wheelsets free on it.
    #[arg(long, value_enum, default_value_t = ContactMode::Linked)]
    pub contact: ContactMode,
}

fn percentile(sorted: &[u64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() as f64 - 1.0) * q).round() as usize;
    sorted[i.min(sorted.len() - 1)] as f64 / 1e3
}

/// A bare publish → receive hop, `n` times, between this thread and another
/// blocking on a WaitSet \[ns each\].
fn raw_hop(names: &Names, n: usize) -> anyhow::Result<Vec<u64>> {
    let name = format!("{}-hop", names.ground(0));
    let (ready, stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let epoch = Instant::now();
    let hops = std::thread::scope(|s| -> anyhow::Result<Vec<u64>> {
        let receiver = s.spawn(|| -> anyhow::Result<Vec<u64>> {
            let nd = node("railquake-latency-hop-rx")?;
            let rx: Receiver<u64> = Receiver::open(&nd, &name)?;
            let ws = WaitSetBuilder::new()
                .signal_handling_mode(SignalHandlingMode::Disabled)
                .create::<ipc::Service>()
                .map_err(|e| anyhow::anyhow!("waitset: {e:?}"))?;
            let _g = ws
                .attach_notification(rx.listener())
                .map_err(|e| anyhow::anyhow!("attach: {e:?}"))?;
            ready.store(true, Ordering::Release);
            let mut out = Vec::with_capacity(n);
            while out.len() < n && !stop.load(Ordering::Relaxed) {
                ws.wait_and_process_once_with_timeout(
                    |_| CallbackProgression::Continue,
                    Duration::from_millis(100),
                )
                .map_err(|e| anyhow::anyhow!("wait: {e:?}"))?;
                for sent in rx.drain()? {
                    out.push(epoch.elapsed().as_nanos() as u64 - sent);
                }
            }
            Ok(out)
        });
        while !ready.load(Ordering::Acquire) {
            std::thread::sleep(Duration::from_millis(1));
        }
        let nd = node("railquake-latency-hop-tx")?;
        let tx: Sender<u64> = Sender::open(&nd, &name)?;
        for _ in 0..n {
            tx.send(epoch.elapsed().as_nanos() as u64)?;
            std::thread::sleep(Duration::from_micros(500));
        }
        std::thread::sleep(Duration::from_millis(50));
        stop.store(true, Ordering::Relaxed);
        receiver
            .join()
            .map_err(|_| anyhow::anyhow!("hop receiver panicked"))?
    })?;
    Ok(hops)
}

/// The record at time t (linear between its samples, repeated after its
/// end), so that any stream rate replays the motion at its own pace.
fn record_at(g: &railquake_eval::record::GroundMotion, t: f64) -> [f64; 3] {
    let (Some(&t0), Some(&t1)) = (g.t.first(), g.t.last()) else {
        return [0.0; 3];
    };
    let span = t1 - t0;
    if span <= 0.0 || g.t.len() < 2 {
        return g.a.first().copied().unwrap_or([0.0; 3]);
    }
    let tau = t0 + t.rem_euclid(span);
    let h = span / (g.t.len() - 1) as f64;
    let x = (tau - t0) / h;
    let j = (x.floor() as usize).min(g.t.len() - 2);
    let w = x - j as f64;
    std::array::from_fn(|c| g.a[j][c] * (1.0 - w) + g.a[j + 1][c] * w)
}

/// How the driver hands a packet to the service.
enum Feed<'a> {
    /// Published as a ground packet.
    Direct(Box<Sender<GroundPacket>>),
    /// Pushed into a local SeedLink server as station records; the ingest
    /// publishes them.
    SeedLink(&'a SeedLinkFeed),
}

/// The SeedLink path: the server (on its runtime), the station, and the
/// wall time the stream starts at \[ns since 1970\].
struct SeedLinkFeed {
    runtime: tokio::runtime::Runtime,
    store: seedlink_rs_server::DataStore,
    address: String,
    station: Station,
    epoch_ns: i64,
}

impl SeedLinkFeed {
    fn start() -> anyhow::Result<Self> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()?;
        let server = runtime.block_on(seedlink_rs_server::SeedLinkServer::bind("127.0.0.1:0"))?;
        let address = server.local_addr()?.to_string();
        let store = server.store().clone();
        runtime.spawn(server.run());
        Ok(Self {
            runtime,
            store,
            address,
            station: read_station(&bundled::path("runtime/tests/data/station-brg1.toml"))?,
            epoch_ns: SystemTime::now().duration_since(UNIX_EPOCH)?.as_nanos() as i64,
        })
    }

    /// The packet's samples as the station's three channels: on a
    /// northbound track (azimuth 0) x is N and y is −E.
    fn push(&self, p: &GroundPacket) -> anyhow::Result<()> {
        let s = &self.station;
        let channels = s.channels();
        let n = p.n as usize;
        for (c, ch) in channels.iter().enumerate() {
            let per_count = ch.acceleration(1.0);
            let counts: Vec<i32> = p.samples[..n]
                .iter()
                .map(|a| ([a[0], -a[1], a[2]][c] / per_count).round() as i32)
                .collect();
            let nslc = (
                s.network.as_str(),
                s.station.as_str(),
                ch.location.as_str(),
                ch.code.as_str(),
            );
            for r in encode_steim2(nslc, self.epoch_ns + p.t0_ns, p.sample_rate_hz, &counts)? {
                self.store
                    .push(&s.network, &s.station, &r)
                    .map_err(|e| anyhow::anyhow!("push: {e}"))?;
            }
        }
        Ok(())
    }
}

impl Feed<'_> {
    fn send(&self, p: &GroundPacket) -> anyhow::Result<()> {
        match self {
            Self::Direct(tx) => Ok(tx.send(*p)?),
            Self::SeedLink(f) => f.push(p),
        }
    }
}

/// The ingest of the SeedLink path, until `stop`: its connection thread
/// and its pump publishing on `names`.
fn run_ingest(
    feed: &SeedLinkFeed,
    names: &Names,
    samples_per_packet: usize,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let station = feed.station.clone();
    let mut ingest = station_ingest(
        &station,
        1,
        0.0,
        StreamBounds {
            samples_per_packet,
            late_after_s: 2.0,
            max_skew_s: 10.0,
            max_ahead_s: 1.0,
            deadline_s: None,
        },
        None,
    )?;
    let link =
        LinkConfig::for_station(&feed.address, &station, Vec::new(), Duration::from_secs(30));
    let (tx, rx) = std::sync::mpsc::channel();
    // Blocked on its socket, the connection thread ends with the process.
    std::thread::spawn(move || seedlink::run(&link, &tx));
    let n = node("railquake-latency-ingest")?;
    let out = Outputs {
        ground: Sender::open(&n, &names.ground(1))?,
        health: Sender::open(&n, &names.health(1))?,
    };
    pump(&mut ingest, &station, &rx, &out, stop, |_| {})?;
    Ok(())
}

/// Runs the command.
pub fn run(args: &LatencyArgs) -> anyhow::Result<()> {
    quiet_logs();
    anyhow::ensure!(
        (1..=64).contains(&args.samples_per_packet),
        "--samples-per-packet must be 1 to 64"
    );
    anyhow::ensure!(
        args.rate.is_finite() && args.rate > 0.0,
        "--rate must be positive"
    );
    anyhow::ensure!(args.packets > 0, "--packets must be positive");
    let k = args.samples_per_packet;
    let (train, mut bytes) = bundled::model(args.basis.basis()?)?;
    if args.contact == ContactMode::Nonlinear {
        let radii: Vec<f64> = train.vehicles.iter().map(|v| v.spec.wheel_radius).collect();
        bytes = with_contact_section(&bytes, &radii, None)?;
    }
    let pkg = ModelPackage::parse(&bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
    let cfg = EngineConfig::for_package(&pkg);
    // Standing with the head at the far abutment: every wheelset on the bridge.
    let start = TrainState {
        t: 0.0,
        s_head: pkg.track_length() - 10.0,
        speed: 0.0,
        acceleration: 0.0,
    };
    let engine =
        Engine::new(pkg, &train.consist(), cfg, start).map_err(|e| anyhow::anyhow!("{e}"))?;
    let g = bundled::ground()?;
    let names = Names::for_run(&format!("latency-{}", std::process::id()));
    let hop = raw_hop(&names, 2000.min(args.packets.max(200)))?;
    let spin = AtomicBool::new(args.load);
    let bar = super::progress::cases_bar(args.packets);
    let seedlink = args.seedlink.then(SeedLinkFeed::start).transpose()?;
    let ingest_stop = AtomicBool::new(false);
    let flags = ServiceFlags::default();
    let setup = ServiceSetup {
        node: "railquake-latency-service".into(),
        names: names.clone(),
        bridges: vec![bundled::bridge(
            engine,
            args.lookahead.then(|| PredictionSetup {
                site: SITE.into(),
                brakes: train.brakes,
                lookahead: LookaheadConfig::default(),
                // The look-ahead's load on the reactive path is what
                // `--lookahead` measures: no table answers first.
                table: None,
            }),
        )],
        deadline: Duration::from_secs(2),
        placement: Placement {
            cpu: args.service_cpu,
            fifo_priority: args.fifo,
            strict: true,
        },
        live: None,
    };
    let (e2e, stats) = std::thread::scope(|s| -> anyhow::Result<_> {
        if args.load {
            s.spawn(|| load_the_other_core(args.load_cpu, &spin));
        }
        let service = spawn_service(s, &flags, setup)?.wait_ready(Duration::from_secs(10))?;
        if let Some(cpu) = args.publisher_cpu {
            pin_current_thread(cpu).context("pinning the publisher")?;
        }
        let n = node("railquake-latency-driver")?;
        let (feed, ingest) = match &seedlink {
            Some(f) => {
                let (names, stop) = (&names, &ingest_stop);
                (
                    Feed::SeedLink(f),
                    Some(s.spawn(move || run_ingest(f, names, k, stop))),
                )
            }
            None => (
                Feed::Direct(Box::new(Sender::open(&n, &names.ground(1))?)),
                None,
            ),
        };
        let e2e = drive(args, (&n, &names), &feed, &g, &bar);
        bar.finish_and_clear();
        let stats = service.stop();
        spin.store(false, Ordering::Relaxed);
        ingest_stop.store(true, Ordering::Relaxed);
        if let Some(i) = ingest {
            i.join()
                .map_err(|_| anyhow::anyhow!("the ingest panicked"))??;
        }
        Ok((e2e?, stats?))
    })?;
    if let Some(f) = seedlink {
        f.runtime.shutdown_background();
    }
    report(args, e2e, &stats, hop)
}

/// Prints the run's percentiles (JSON with `--json`) and the look-aheads'
/// counts.
fn report(
    args: &LatencyArgs,
    mut e2e: Vec<u64>,
    stats: &ServiceStats,
    mut hop: Vec<u64>,
) -> anyhow::Result<()> {
    let k = args.samples_per_packet;
    e2e.sort_unstable();
    let mut compute = stats.compute_ns.clone();
    compute.sort_unstable();
    hop.sort_unstable();
    let report = json!({
        "p50_us": percentile(&e2e, 0.5),
        "p99_us": percentile(&e2e, 0.99),
        "p999_us": percentile(&e2e, 0.999),
        "max_us": e2e.last().map_or(f64::NAN, |v| *v as f64 / 1e3),
        "compute_p50_us": percentile(&compute, 0.5),
        "compute_p99_us": percentile(&compute, 0.99),
        "raw_hop_p50_us": percentile(&hop, 0.5),
        "packets": e2e.len(),
        "samples_per_packet": k,
        "rate_hz": args.rate,
        "packet_duration_us": 1e6 / args.rate,
        "load": args.load,
        "seedlink": args.seedlink,
        "lookahead": args.lookahead,
        "contact": match args.contact {
            ContactMode::Linked => "linked",
            ContactMode::Nonlinear => "nonlinear",
        },
        "lookaheads": stats.prediction.launched,
        "outlooks": stats.prediction.outlooks,
        "lookaheads_failed": stats.prediction.failed,
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{} packets of {k} sample(s) at {} Hz{}{}{}: end to end p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; compute p50 {:.1} µs, p99 {:.1} µs; bare hop p50 {:.1} µs",
            e2e.len(),
            args.rate,
            match args.contact {
                ContactMode::Linked => "",
                ContactMode::Nonlinear => " on nonlinear contact",
            },
            if args.seedlink {
                " through SeedLink and the ingest"
            } else {
                ""
            },
            match (args.load, args.lookahead) {
                (true, true) => " with the other core loaded and look-aheads running",
                (true, false) => " with the other core loaded",
                (false, true) => " with look-aheads running",
                (false, false) => "",
            },
            report["p50_us"].as_f64().unwrap_or(f64::NAN),
            report["p99_us"].as_f64().unwrap_or(f64::NAN),
            report["p999_us"].as_f64().unwrap_or(f64::NAN),
            report["max_us"].as_f64().unwrap_or(f64::NAN),
            report["compute_p50_us"].as_f64().unwrap_or(f64::NAN),
            report["compute_p99_us"].as_f64().unwrap_or(f64::NAN),
            report["raw_hop_p50_us"].as_f64().unwrap_or(f64::NAN),
        );
    }
    if args.lookahead {
        let p = &stats.prediction;
        println!(
            "look-aheads: {} started, {} outlooks, {} failed{}",
            p.launched,
            p.outlooks,
            p.failed,
            stats
                .last_prediction_refusal
                .as_deref()
                .map_or(String::new(), |w| format!(" (last: {w})"))
        );
    }
    Ok(())
}

/// Spins a core until `spin` clears (the "other core loaded" case).
fn load_the_other_core(cpu: Option<usize>, spin: &AtomicBool) {
    if let Some(cpu) = cpu {
        let _ = pin_current_thread(cpu);
    }
    let mut x = 1.0f64;
    while spin.load(Ordering::Relaxed) {
        for _ in 0..10_000 {
            x = (x * 1.000_000_1).sin() + 1.0;
        }
        std::hint::black_box(x);
    }
}

/// Publishes `args.packets` ground packets of the record `g` at the
/// packet rate through `feed` and times each to its advisory \[ns\].
fn drive(
    args: &LatencyArgs,
    (n, names): (&Node<ipc::Service>, &Names),
    feed: &Feed<'_>,
    g: &GroundMotion,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<u64>> {
    let k = args.samples_per_packet;
    let sample_rate = args.rate * k as f64;
    let period = Duration::from_secs_f64(1.0 / args.rate);
    // Kept open for the run: a sample lives as long as its publisher.
    let forecasts: Sender<ForecastPacket> = Sender::open(n, &names.forecast(SITE))?;
    if args.lookahead {
        forecasts.send(ForecastPacket::from_forecast(0, &standing_forecast()))?;
    }
    let rx: Receiver<AdvisoryPacket> = Receiver::open(n, &names.advisory(bundled::BRIDGE_NAME))?;
    let ws = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("waitset: {e:?}"))?;
    let _guard = ws
        .attach_notification(rx.listener())
        .map_err(|e| anyhow::anyhow!("attach: {e:?}"))?;
    let mut e2e = Vec::with_capacity(args.packets);
    let mut next = Instant::now();
    let mut i = 0usize;
    for seq in 0..args.packets as u64 {
        let t0 = seq as f64 * k as f64 / sample_rate;
        let mut p = GroundPacket::new(1, seq, (t0 * 1e9).round() as i64, sample_rate);
        p.n = k as u32;
        for slot in p.samples.iter_mut().take(k) {
            *slot = record_at(g, i as f64 / sample_rate);
            i += 1;
        }
        let t_last_ns = (p.time_of(k - 1) * 1e9).round() as i64;
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        next += period;
        let sent = Instant::now();
        feed.send(&p)?;
        // Its advisory: the first whose model time reaches the packet's
        // last sample.
        'wait: loop {
            ws.wait_and_process_once_with_timeout(
                |_| CallbackProgression::Continue,
                Duration::from_secs(2),
            )
            .map_err(|e| anyhow::anyhow!("wait: {e:?}"))?;
            for a in rx.drain()? {
                // (The engine's clock stops at the last whole step.)
                if a.t_ns >= t_last_ns - 500_000 {
                    e2e.push(sent.elapsed().as_nanos() as u64);
                    break 'wait;
                }
            }
            anyhow::ensure!(
                sent.elapsed() < Duration::from_secs(2),
                "no advisory for packet {seq}"
            );
        }
        if seq % 100 == 0 {
            bar.set_position(seq);
        }
    }
    Ok(e2e)
}

/// The forecast site of the latency run.
const SITE: &str = "latency-site";

/// A forecast in force for the whole run: S waves 2 s in, an hour of
/// strong motion at 0.3 g (the look-ahead's horizon is capped).
fn standing_forecast() -> Forecast {
    Forecast {
        issued: 0.0,
        origin_time: -5.0,
        s_arrival: 2.0,
        pga: LogNormal {
            median: 0.3 * railquake_core::G,
            sigma_ln: 0.6,
        },
        pgv: LogNormal {
            median: 0.3,
            sigma_ln: 0.6,
        },
        psa: [None; 4],
        duration: 3600.0,
    }
}

//! `railquake demo`: the whole chain on the bundled default case, over real
//! iceoryx2 shared memory. The decision service (one core engine for
//! viaduct-10x32), a monitor and a replay publisher run as three parts with
//! their own nodes; the replay sends FEMA P695 far-field record 06 (RSN 174,
//! 1979 Imperial Valley, scaled to PGA 0.3 g; h1 lateral, h2 longitudinal,
//! vertical 2/3 of h1) at ten times real time in packets of ten samples,
//! while crh380a-8 crosses at 300 km/h during the strong shaking. Service
//! names carry a per-run id, so two demos at once do not meet, and dead
//! nodes of a crashed run are cleaned up when a node is created.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use railquake_core::advisory::Level;
use railquake_core::engine::{Engine, EngineConfig};
use railquake_core::package::ModelPackage;
use railquake_rom::vehicle::Train;
use railquake_runtime::decision::{serve, Bridge};
use railquake_runtime::monitor::{timeline_line, to_csv, watch};
use railquake_runtime::payload::{AdvisoryPacket, TrainStatePacket};
use railquake_runtime::replay::{replay, ReplayOptions};
use railquake_runtime::services::{node, Names, Sender};

use super::record::{ground_motion, parse_components, read_samples};
use super::scenario::Scenario;
use crate::plot::{limit_line, Figure, Mark, Panel, Series, PALETTE};

fn bundled(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Runs the demo; output in `out`.
pub fn run(out: &Path) -> anyhow::Result<()> {
    let started = Instant::now();
    railquake_runtime::services::quiet_logs();
    let train = Train::load(&bundled("reduced-models/models/trains/crh380a-8.toml"))?;
    let bridge_path = bundled("reduced-models/models/bridges/viaduct-10x32.toml");
    let text = std::fs::read_to_string(&bridge_path)
        .with_context(|| format!("cannot read {}", bridge_path.display()))?;
    println!(
        "railquake demo: building the reduced model of viaduct-10x32 (60 modes) with crh380a-8 ..."
    );
    let bytes = railquake_rom::package::build(&text, &train.vehicles, 60, 1e-3)?;
    let pkg =
        ModelPackage::parse(&bytes).map_err(|e| anyhow::anyhow!("model package rejected: {e}"))?;
    let record = bundled("data/ground-motions/fema-p695/farfield-06-RSN174.csv");
    let samples = read_samples(&record)?;
    let ground = ground_motion(
        &samples,
        parse_components("h1=y,h2=x")?,
        Some(0.3),
        Some(2.0 / 3.0),
    )?;
    let sc = Scenario::new(
        &ground,
        (pkg.track_length(), train.length()),
        300.0 / 3.6,
        None,
        None,
        Vec::new(),
    )?;
    let cfg = EngineConfig::with_limits(pkg.limits());
    let consist = train.consist();
    let engine = Engine::new(pkg, &consist, cfg, sc.start()).map_err(|e| anyhow::anyhow!("{e}"))?;
    let run_id = format!(
        "demo-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis())
    );
    let names = Names::for_run(&run_id);
    println!(
        "record {} (PGA 0.3 g), train head reaches the bridge at t = {:.2} s; services under railquake/{run_id}/",
        record.file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
        sc.entry
    );
    println!("advisory timeline (each change of level, health, legacy trigger or fault):");
    let (service_ready, service_stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let (monitor_ready, monitor_stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let bridge_name = "viaduct-10x32";
    let (packets, stats, sent) = std::thread::scope(|s| -> anyhow::Result<_> {
        let service = s.spawn(|| -> anyhow::Result<_> {
            let n = node("railquake-demo-service")?;
            let bridges = vec![Bridge {
                name: bridge_name.into(),
                model: 1,
                station: 1,
                track: "up".into(),
                engine,
                prediction: None,
            }];
            Ok(serve(
                &n,
                &names,
                bridges,
                Duration::from_millis(500),
                (&service_ready, &service_stop),
            )?)
        });
        let monitor = s.spawn(|| -> anyhow::Result<Vec<AdvisoryPacket>> {
            let n = node("railquake-demo-monitor")?;
            Ok(watch(
                &n,
                &names,
                bridge_name,
                (&monitor_ready, &monitor_stop),
                |p, changed| {
                    if changed {
                        println!("  {}", timeline_line(p));
                    }
                },
            )?)
        });
        let wait_for = |flag: &AtomicBool, what: &str| -> anyhow::Result<()> {
            let t = Instant::now();
            while !flag.load(Ordering::Acquire) {
                anyhow::ensure!(
                    t.elapsed() < Duration::from_secs(10),
                    "the {what} did not start"
                );
                std::thread::sleep(Duration::from_millis(5));
            }
            Ok(())
        };
        let replayed = wait_for(&service_ready, "decision service")
            .and_then(|()| wait_for(&monitor_ready, "monitor"))
            .and_then(|()| {
                let n = node("railquake-demo-replay")?;
                let trains: Sender<TrainStatePacket> = Sender::open(&n, &names.train("up"))?;
                let st = sc.start();
                trains.send(TrainStatePacket {
                    sequence: 0,
                    t_ns: 0,
                    consist: 1,
                    reserved: 0,
                    s_head: st.s_head,
                    speed: st.speed,
                    acceleration: 0.0,
                })?;
                let ground = Sender::open(&n, &names.ground(1))?;
                let opts = ReplayOptions {
                    station: 1,
                    samples_per_packet: 10,
                    speedup: Some(10.0),
                    faults: Vec::new(),
                };
                Ok(replay(&ground, &sc.feed, &opts)?)
            });
        // Let the service answer the last packets, then stop both.
        std::thread::sleep(Duration::from_millis(300));
        service_stop.store(true, Ordering::Relaxed);
        let stats = service
            .join()
            .map_err(|_| anyhow::anyhow!("the decision service panicked"))?;
        std::thread::sleep(Duration::from_millis(100));
        monitor_stop.store(true, Ordering::Relaxed);
        let packets = monitor
            .join()
            .map_err(|_| anyhow::anyhow!("the monitor panicked"))?;
        Ok((packets?, stats?, replayed?))
    })?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    std::fs::write(out.join("advisories.csv"), to_csv(&packets))
        .with_context(|| format!("cannot write {}", out.join("advisories.csv").display()))?;
    let limits = pkg.limits();
    plot(
        &packets,
        [limits.derailment_factor, limits.offload_factor],
        &out.join("demo.png"),
    )?;
    summary(&packets, &cfg);
    println!(
        "transport: {} ground packets sent, {} accepted, {} advisories published; gaps {}, out of order {}, invalid {}, stale {}",
        sent.sent, stats.packets, stats.advisories, stats.gaps, stats.out_of_order, stats.invalid, stats.stale
    );
    println!(
        "wrote {}/advisories.csv and {}/demo.png; {:.1} s in all",
        out.display(),
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn summary(packets: &[AdvisoryPacket], cfg: &EngineConfig) {
    let Some(last) = packets.last() else {
        println!("summary: no advisory received");
        return;
    };
    let max = packets
        .iter()
        .map(AdvisoryPacket::level)
        .max()
        .unwrap_or(Level::Clear);
    println!("summary:");
    println!("  highest advisory: {}", max.name());
    for level in Level::ALL.iter().skip(1) {
        let first = packets
            .iter()
            .find(|p| p.level() >= *level)
            .map(AdvisoryPacket::time);
        println!(
            "  first {:<15} {}",
            level.name(),
            first.map_or_else(|| "never".to_string(), |t| format!("t = {t:.2} s"))
        );
    }
    let p = &last.peak;
    println!(
        "  peaks: D {:.3}  O {:.3}  U {:.3}  H/Hlim {:.3}  car body z {:.2} y {:.2} m/s2",
        p[0], p[1], p[2], p[3], p[4], p[5]
    );
    let pga = packets
        .iter()
        .find(|p| p.legacy[0] >= cfg.pga_trigger)
        .map(AdvisoryPacket::time);
    let si = packets
        .iter()
        .find(|p| p.legacy[1] >= cfg.si_trigger)
        .map(AdvisoryPacket::time);
    let at = |t: Option<f64>| t.map_or_else(|| "never".to_string(), |t| format!("t = {t:.2} s"));
    println!(
        "  legacy triggers (reported, not acted on): PGA >= 40 gal {}, SI >= 18 cm/s {} (PGA {:.2} m/s2, SI {:.1} cm/s)",
        at(pga),
        at(si),
        last.legacy[0],
        last.legacy[1]
    );
}

/// D and O against time with their limits.
fn plot(packets: &[AdvisoryPacket], limits: [f64; 2], path: &Path) -> anyhow::Result<()> {
    let panel = |k: usize, name: &str| {
        let pts: Vec<(f64, f64)> = packets.iter().map(|p| (p.time(), p.current[k])).collect();
        let limit = limit_line("limit", limits[k], &pts, PALETTE[1]);
        Panel {
            title: format!(
                "{name}, worst wheelset of crh380a-8 on viaduct-10x32 (FEMA far-field 06 at 0.3 g)"
            ),
            x_label: "t [s]".into(),
            y_label: name.to_string(),
            series: vec![Series::new(name, pts, PALETTE[0], Mark::Line), limit],
            legend_left: false,
        }
    };
    Figure::new(vec![
        panel(0, "derailment factor D"),
        panel(1, "offload factor O"),
    ])
    .save(path)
}

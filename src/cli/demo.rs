//! `railquake demo`: the whole chain over real iceoryx2 shared memory, on
//! two cases. The decision service (one core engine for viaduct-10x32,
//! with the bundled decision table), a monitor and a replay publisher run
//! as three parts with their own nodes; the replay sends a FEMA P695
//! far-field record (h1 lateral, h2 longitudinal, vertical 2/3 of h1), after
//! 10 s of still ground, at four times real time in packets of ten
//! samples, while crh380a-8 crosses. An early-warning forecast for the
//! bridge's site is published on `forecast/<site>` 10 s before the record's
//! first 40 gal (medians the record's own PGA, PGV and PSA at the table's
//! period, σ_ln 0.3; S arrival at that first 40 gal; duration its D5–95):
//! the service's decision table answers it at once with P per action and
//! the action of least expected cost (docs/decision-tables.md). The demo
//! then runs each action's truth offline (the record run on from the
//! forecast with that action) and says whether the decision was right.
//!
//! - Case 1, the bundled case: far-field 06 (RSN 174, 1979 Imperial
//!   Valley) at 0.3 g, the train at 300 km/h on the bridge through the
//!   strong shaking; every action stays under every limit.
//! - Case 2, braking needed: far-field 15 (RSN 1633, 1990 Manjil) at
//!   0.3 g, the train approaching at 160 km/h (its head at the bridge at
//!   the record's peak); continuing exceeds (ΣY)₂ₘ, braking averts it.
//!
//! Four times real time, not faster: should the table be refused, the
//! look-ahead answers within its wall-time budget, which must end before
//! the shaking it predicts. Service names carry a per-run id, so two demos
//! at once do not meet, and dead nodes of a crashed run are cleaned up
//! when a node is created.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use railquake_core::advisory::Level;
use railquake_core::advisory::Reasons;
use railquake_core::decision_table::Measure;
use railquake_core::engine::{Engine, EngineConfig};
use railquake_core::forecast::{Forecast, LogNormal};
use railquake_core::package::{Limits, ModelPackage, LIMIT_COUNT, LIMIT_NAMES};
use railquake_rom::package::Basis;
use railquake_rom::vehicle::Train;
use railquake_runtime::decision::{PredictionSetup, ServiceStats};
use railquake_runtime::lookahead::LookaheadConfig;
use railquake_runtime::monitor::{timeline_line, to_csv, watch};
use railquake_runtime::payload::{
    AdvisoryPacket, ForecastPacket, TrainStatePacket, PREDICTION_CURRENT,
};
use railquake_runtime::predictive::{level_of, Source, TableSetup};
use railquake_runtime::replay::{replay, ReplayOptions, ReplayReport};
use railquake_runtime::service_thread::{spawn_service, Placement, ServiceFlags, ServiceSetup};
use railquake_runtime::services::{node, Names, Sender};

use super::bundled;
use crate::plot::{limit_line, Band, Figure, Mark, Panel, Rule, Series, PALETTE};
use railquake_eval::record::{record_measures, still_before};
use railquake_eval::scenario::Scenario;

/// One case of the demo.
struct DemoCase {
    /// What it shows.
    title: &'static str,
    /// Its outputs' names: `demo{suffix}.png`, `advisories{suffix}.csv`.
    suffix: &'static str,
    /// Its record (in the repository).
    record: &'static str,
    /// The record's scaled PGA \[g\].
    pga_g: f64,
    /// The train's speed \[km/h\].
    speed_kmh: f64,
    /// Whether the train's head reaches the bridge at the record's peak
    /// (the train approaching at the warning) rather than the default
    /// placement (on the bridge through the strong shaking).
    approach: bool,
}

/// The demo's two cases: the bundled one, and one where braking is
/// needed and averts the exceedance (docs/decision-tables.md).
const CASES: [DemoCase; 2] = [
    DemoCase {
        title: "the bundled case: FEMA far-field 06 at 0.3 g, crh380a-8 at 300 km/h",
        suffix: "",
        record: bundled::RECORD,
        pga_g: 0.3,
        speed_kmh: 300.0,
        approach: false,
    },
    DemoCase {
        title: BRAKING_TITLE,
        suffix: "-braking",
        record: BRAKING_RECORD,
        pga_g: BRAKING_PGA_G,
        speed_kmh: 160.0,
        approach: true,
    },
];

/// Runs the demo; output in `out`.
pub fn run(out: &Path) -> anyhow::Result<()> {
    let started = Instant::now();
    railquake_runtime::services::quiet_logs();
    println!(
        "railquake demo: building the reduced model of viaduct-10x32 (60 modes) with crh380a-8 ..."
    );
    let (train, bytes) = bundled::model(Basis::Global { modes: 60 })?;
    let pkg =
        ModelPackage::parse(&bytes).map_err(|e| anyhow::anyhow!("model package rejected: {e}"))?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    for (k, case) in CASES.iter().enumerate() {
        println!("\ncase {}: {}", k + 1, case.title);
        run_case(case, (&train, pkg), out)?;
    }
    println!("\n{:.1} s in all", started.elapsed().as_secs_f64());
    Ok(())
}

/// One case over iceoryx2: the service, with the bundled decision table,
/// the monitor and the replay; then the summary, the table's answer and
/// each action's truth, the figure and the advisories.
fn run_case(
    case: &DemoCase,
    (train, pkg): (&Train, ModelPackage<'_>),
    out: &Path,
) -> anyhow::Result<()> {
    let ground = still_before(bundled::ground_of(case.record, case.pga_g)?, STILL_S);
    let entry = case
        .approach
        .then(|| format!("{}", railquake_eval::record::horizontal_peak(&ground).1));
    let sc = Scenario::new(
        &ground,
        (pkg.track_length(), train.length()),
        case.speed_kmh / 3.6,
        entry.as_deref(),
        None,
        Vec::new(),
    )?;
    let cfg = EngineConfig::for_package(&pkg);
    let table = TableSetup::load(
        &bundled::path(bundled::DECISION_TABLE),
        (&pkg, &train.spec.name),
        railquake_eval::decision_table::least_cost(COST_RATIO),
        false,
    );
    let measure = table.as_ref().ok().map(|t| t.table.measure());
    let forecast = demo_forecast(&ground, cfg.pga_trigger, measure)?;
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
        "record {} (PGA {} g), train head reaches the bridge at t = {:.2} s; services under railquake/{run_id}/",
        Path::new(case.record).file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
        case.pga_g,
        sc.entry
    );
    print_forecast(&forecast);
    println!("advisory timeline (each change of level, health, legacy trigger or fault):");
    let setup = ServiceSetup {
        node: "railquake-demo-service".into(),
        names: names.clone(),
        bridges: vec![bundled::bridge(
            engine,
            Some(PredictionSetup {
                site: SITE.into(),
                brakes: train.brakes,
                lookahead: LookaheadConfig {
                    budget: Some(Duration::from_secs_f64(BUDGET_S)),
                    ..LookaheadConfig::default()
                },
                table: Some(table.clone()),
            }),
        )],
        deadline: Duration::from_millis(500),
        placement: Placement::default(),
        live: None,
    };
    let (packets, stats, sent) = run_parts(setup, &names, &sc, &forecast)?;
    let csv = out.join(format!("advisories{}.csv", case.suffix));
    std::fs::write(&csv, to_csv(&packets))
        .with_context(|| format!("cannot write {}", csv.display()))?;
    let [legacy_pga, legacy_si] = legacy_times(&packets, &cfg);
    let marks = Marks {
        record: format!(
            "{} at {} g",
            Path::new(case.record)
                .file_stem()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
            case.pga_g
        ),
        decision: table_packet(&packets).map(|p| {
            format!(
                "table: P(exceedance) {:.2} / {:.2} / {:.2} / {:.2} → {}",
                p.p_danger[0],
                p.p_danger[1],
                p.p_danger[2],
                p.p_danger[3],
                railquake_eval::predict::action_name(
                    railquake_runtime::lookahead::ACTIONS[usize::from(p.predicted.min(3))]
                )
            )
        }),
        forecast: forecast.issued,
        legacy: [legacy_pga, legacy_si],
        entry: sc.entry,
        exit: sc.entry + (pkg.track_length() + train.length()) / sc.speed,
    };
    let png = out.join(format!("demo{}.png", case.suffix));
    plot(&packets, &sc.feed, &pkg.limits(), &marks, &png)?;
    summary(&packets, &cfg);
    println!("  (the demo's train runs on whatever is advised: the peaks above are continuing's)");
    match &table {
        Ok(_) => table_summary(&packets),
        Err(why) => println!("  decision table: refused ({why}); the look-ahead answers"),
    }
    let truth = Engine::new(pkg, &consist, cfg, sc.start())
        .map_err(|e| anyhow::anyhow!("{e}"))
        .and_then(|e| {
            railquake_eval::predict::action_truths(
                e,
                &sc,
                forecast.issued,
                &train.brakes.context("the train has no brakes")?,
            )
        });
    print_truths(&truth?.1, &cfg.limits, forecast.issued);
    predictive_summary(&packets, &forecast, &cfg);
    print_counts(&stats, &sent);
    println!("wrote {} and {}", csv.display(), png.display());
    Ok(())
}

/// The forecast's intensity measures, as published.
fn print_forecast(f: &Forecast) {
    let psa: String = f
        .psa
        .iter()
        .flatten()
        .map(|(t, p)| format!(", PSA({t} s) {:.2} m/s2", p.median))
        .collect();
    println!(
        "forecast for the site published at t = {:.2} s: PGA {:.2} m/s2, PGV {:.3} m/s{psa} (each sigma_ln {}), S waves at t = {:.2} s, {:.1} s of strong motion",
        f.issued, f.pga.median, f.pgv.median, f.pga.sigma_ln, f.s_arrival, f.duration
    );
}

/// The first advisory carrying the decision table's answer.
fn table_packet(packets: &[AdvisoryPacket]) -> Option<&AdvisoryPacket> {
    packets
        .iter()
        .find(|p| p.prediction_source == Source::Table as u8)
}

/// The decision table's answer as the service published it: P per action
/// and the action of least expected cost.
fn table_summary(packets: &[AdvisoryPacket]) {
    let Some(p) = table_packet(packets) else {
        println!("  decision table: no answer was published");
        return;
    };
    let action = railquake_runtime::lookahead::ACTIONS[usize::from(p.predicted.min(3))];
    let costs = railquake_core::decision_table::Costs::ratio(COST_RATIO);
    let cost = |k: usize| costs.expected(k, p.p_danger[k]);
    println!(
        "  decision table at the forecast (published at t = {:.2} s): P(exceedance) continue {:.2}, caution {:.2}, service {:.2}, emergency {:.2}; expected cost (an exceedance = {COST_RATIO} stops, a caution 1/4) {:.2}, {:.2}, {:.2}, {:.2} → {}",
        p.time(),
        p.p_danger[0],
        p.p_danger[1],
        p.p_danger[2],
        p.p_danger[3],
        cost(0),
        cost(1),
        cost(2),
        cost(3),
        railquake_eval::predict::action_name(action)
    );
}

/// Each action's truth: the record run on from the forecast's issue with
/// that action commanded then (offline, the same engine).
fn print_truths(peaks: &[[f64; LIMIT_COUNT]; 4], limits: &Limits, t_d: f64) {
    let all = limits.all_values();
    let words: Vec<String> = peaks
        .iter()
        .zip(railquake_runtime::lookahead::ACTIONS)
        .map(|(p, a)| {
            let (i, ratio) = limits
                .safety_indices()
                .iter()
                .map(|&i| (i, p[i] / all[i]))
                .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
            format!(
                "{} {} ({} at {:.2} of its limit)",
                railquake_eval::predict::action_name(a),
                if limits.exceeded_by(p) {
                    "EXCEEDS"
                } else {
                    "safe"
                },
                LIMIT_NAMES[i],
                ratio
            )
        })
        .collect();
    println!(
        "  in truth (the record run on with each action from t = {t_d:.2} s): {}",
        words.join("; ")
    );
}

/// The look-ahead's and the transport's counts.
fn print_counts(stats: &ServiceStats, sent: &ReplayReport) {
    let p = &stats.prediction;
    println!(
        "prediction: {} forecast(s), {} refused; decision table: {} answered, {} could not; {} look-aheads, {} outlooks, {} failed",
        p.forecasts, p.refused_forecasts, p.table_answers, p.table_misses, p.launched, p.outlooks, p.failed
    );
    if let Some(why) = &stats.last_prediction_refusal {
        println!("  last refusal: {why}");
    }
    println!(
        "transport: {} ground packets sent, {} accepted, {} advisories published; gaps {}, out of order {}, invalid {}, stale {}",
        sent.sent, stats.packets, stats.advisories, stats.gaps, stats.out_of_order, stats.invalid, stats.stale
    );
}

/// The demo's three parts over iceoryx2: the decision service of `setup`,
/// the monitor printing the timeline, and the replay of the scenario's
/// record with its forecast; returns the advisories the monitor received,
/// the service's counts and the replay's.
fn run_parts(
    setup: ServiceSetup<'_>,
    names: &Names,
    sc: &Scenario,
    forecast: &Forecast,
) -> anyhow::Result<(Vec<AdvisoryPacket>, ServiceStats, ReplayReport)> {
    let service_flags = ServiceFlags::default();
    let (monitor_ready, monitor_stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let bridge_name = bundled::BRIDGE_NAME;
    std::thread::scope(|s| -> anyhow::Result<_> {
        let service = spawn_service(s, &service_flags, setup)?;
        let monitor = s.spawn(|| -> anyhow::Result<Vec<AdvisoryPacket>> {
            let n = node("railquake-demo-monitor")?;
            Ok(watch(
                &n,
                names,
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
        let service = service.wait_ready(Duration::from_secs(10))?;
        let replayed =
            wait_for(&monitor_ready, "monitor").and_then(|()| publish(names, sc, forecast));
        // Let the service answer the last packets, then stop both.
        std::thread::sleep(Duration::from_millis(300));
        let stats = service.stop();
        std::thread::sleep(Duration::from_millis(100));
        monitor_stop.store(true, Ordering::Relaxed);
        let packets = monitor
            .join()
            .map_err(|_| anyhow::anyhow!("the monitor panicked"))?;
        Ok((packets?, stats?, replayed?))
    })
}

/// The replay's part: the train's state, then the record at twice real
/// time with the forecast published when the replay's clock reaches its
/// issue time.
fn publish(names: &Names, sc: &Scenario, forecast: &Forecast) -> anyhow::Result<ReplayReport> {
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
        speedup: Some(SPEEDUP),
        faults: Vec::new(),
    };
    // The forecast goes out when the replay's clock reaches its
    // issue time.
    let first = sc.feed.first().map_or(0.0, |s| s.0);
    let due = Duration::from_secs_f64(((forecast.issued - first) / SPEEDUP).max(0.0));
    let replay_start = Instant::now();
    let replay_done = AtomicBool::new(false);
    std::thread::scope(|inner| -> anyhow::Result<_> {
        // Ports stay on the thread that made them.
        let warned = inner.spawn(|| -> anyhow::Result<()> {
            let n = node("railquake-demo-forecast")?;
            let out: Sender<ForecastPacket> = Sender::open(&n, &names.forecast(SITE))?;
            if let Some(wait) = due.checked_sub(replay_start.elapsed()) {
                std::thread::sleep(wait);
            }
            out.send(ForecastPacket::from_forecast(0, forecast))?;
            // A sample lives as long as its publisher: hold it
            // until the replay is over.
            while !replay_done.load(Ordering::Acquire) {
                std::thread::sleep(Duration::from_millis(20));
            }
            Ok(())
        });
        let sent = replay(&ground, &sc.feed, &opts);
        replay_done.store(true, Ordering::Release);
        let sent = sent?;
        warned
            .join()
            .map_err(|_| anyhow::anyhow!("the forecast publisher panicked"))??;
        Ok(sent)
    })
}

/// Still ground before the record \[s\].
const STILL_S: f64 = 10.0;
/// Warning lead of the demo's forecast before the first 40 gal \[s\].
const LEAD_S: f64 = 10.0;
/// Record seconds per wall second.
const SPEEDUP: f64 = 4.0;
/// The second case's record, PGA and title: a case where continuing
/// exceeds a limit and braking at the forecast averts it (found in
/// `decision-table build` at 160 km/h, approach, L 10 s, 0.3 g).
const BRAKING_RECORD: &str = "data/ground-motions/fema-p695/farfield-15-RSN1633.csv";
const BRAKING_PGA_G: f64 = 0.3;
const BRAKING_TITLE: &str =
    "braking needed: FEMA far-field 15 (1990 Manjil) at 0.3 g, crh380a-8 approaching at 160 km/h";
/// The look-ahead's wall-time budget \[s\], should the table be refused:
/// with the whole train on the bridge a member costs about a second of one
/// core (docs/performance.md), so the default 1 s allows too few; 2 s at
/// four times real time is 8 s of record, within the forecast's 10 s lead.
const BUDGET_S: f64 = 2.0;
/// The table's cost ratio: an exceedance costs this many unneeded stops.
const COST_RATIO: f64 = 10.0;
/// The bridge's forecast site.
const SITE: &str = "viaduct-10x32-site";

/// The forecast an early-warning network could have issued for the record:
/// `LEAD_S` before its first 40 gal, the record's own PGA, PGV and (for a
/// table on a PSA) lateral PSA at the table's period as medians with σ_ln
/// 0.3, the S arrival at that first 40 gal and the record's D5–95 as the
/// duration.
fn demo_forecast(
    ground: &railquake_eval::record::GroundMotion,
    trigger: f64,
    measure: Option<Measure>,
) -> anyhow::Result<Forecast> {
    let (pga, _) = railquake_eval::record::horizontal_peak(ground);
    let (_, pgv, d595) = record_measures(ground)?;
    let t40 = ground
        .t
        .iter()
        .zip(&ground.a)
        .find(|(_, a)| a[0].hypot(a[1]) >= trigger)
        .map(|(t, _)| *t)
        .context("the demo record never reaches 40 gal")?;
    let issued = (t40 - LEAD_S).max(0.0);
    let sigma = |median| LogNormal {
        median,
        sigma_ln: 0.3,
    };
    let mut psa = [None; 4];
    if let Some(Measure::Psa(t)) = measure {
        psa[0] = Some((t, sigma(railquake_eval::record::lateral_psa(ground, t)?)));
    }
    Ok(Forecast {
        issued,
        origin_time: issued - 5.0,
        s_arrival: t40,
        pga: sigma(pga),
        pgv: sigma(pgv),
        psa,
        duration: d595,
    })
}

/// When the predictive advisory first stopped the train, and its lead
/// over the reactive advisory and the legacy triggers.
fn predictive_summary(packets: &[AdvisoryPacket], f: &Forecast, cfg: &EngineConfig) {
    let at = |t: Option<f64>| t.map_or_else(|| "never".to_string(), |t| format!("t = {t:.2} s"));
    let first_outlook = packets.iter().find(|p| {
        p.prediction == PREDICTION_CURRENT && p.prediction_source == Source::LookAhead as u8
    });
    if let Some(o) = first_outlook {
        let action = railquake_runtime::lookahead::ACTIONS[usize::from(o.predicted.min(3))];
        println!(
            "  look-ahead: first outlook at {} ({} members, forked at t = {:.2} s): recommends {} (P(exceedance) continue {:.2}, caution {:.2}, service {:.2}, emergency {:.2})",
            at(Some(o.time())),
            o.prediction_members,
            o.prediction_t_ns as f64 * 1e-9,
            level_of(action).name(),
            o.p_danger[0],
            o.p_danger[1],
            o.p_danger[2],
            o.p_danger[3]
        );
    }
    let stop = |pred: &dyn Fn(&AdvisoryPacket) -> bool| {
        packets
            .iter()
            .find(|p| p.level() >= Level::ServiceBrake && pred(p))
            .map(AdvisoryPacket::time)
    };
    let predicted = stop(&|p| p.reasons().any(Reasons::PREDICTED));
    let reactive = packets
        .iter()
        .find(|p| p.reactive_level >= Level::ServiceBrake as u8)
        .map(AdvisoryPacket::time);
    let [legacy, si] = legacy_times(packets, cfg);
    let lead = |other: Option<f64>| match (predicted, other) {
        (Some(p), Some(o)) => format!("{:+.2} s", o - p),
        _ => "-".into(),
    };
    println!(
        "  predictive stop (ServiceBrake or above) {}: lead over the 40 gal trigger {}, over SI {}, over the reactive stop {} (forecast issued {:.1} s before the S arrival)",
        at(predicted),
        lead(legacy),
        lead(si),
        lead(reactive),
        f.s_arrival - f.issued
    );
}

/// When the legacy PGA (40 gal) and SI triggers first fired.
fn legacy_times(packets: &[AdvisoryPacket], cfg: &EngineConfig) -> [Option<f64>; 2] {
    let first = |k: usize, trigger: f64| {
        packets
            .iter()
            .find(|p| p.legacy[k] >= trigger)
            .map(AdvisoryPacket::time)
    };
    [first(0, cfg.pga_trigger), first(1, cfg.si_trigger)]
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
    println!(
        "  standard forms ({} decide): (Y/Q)2m {:.3}  (SumY)2m/lim {:.3}  JNR index {:.3}  U 20 Hz {:.3}  O 20 Hz {:.3}",
        last.decided_on().name(),
        p[6],
        p[7],
        p[8],
        p[9],
        p[10]
    );
    let [pga, si] = legacy_times(packets, cfg);
    let at = |t: Option<f64>| t.map_or_else(|| "never".to_string(), |t| format!("t = {t:.2} s"));
    println!(
        "  legacy triggers (reported, not acted on): PGA >= 40 gal {}, SI >= 18 cm/s {} (PGA {:.2} m/s2, SI {:.1} cm/s)",
        at(pga),
        at(si),
        last.legacy[0],
        last.legacy[1]
    );
}

/// Times the figure marks: the forecast's issue, the legacy triggers, the
/// train's entry onto the bridge and the exit of its tail \[s\].
struct Marks {
    /// What the ground panel shows (record and scale).
    record: String,
    /// The table's answer in a few words, for the levels panel.
    decision: Option<String>,
    forecast: f64,
    legacy: [Option<f64>; 2],
    entry: f64,
    exit: f64,
}

/// Colours of the advisory levels' bands: Caution, ServiceBrake,
/// EmergencyBrake (Clear is left blank).
const LEVEL_COLOURS: [[u8; 3]; 3] = [[255, 200, 0], [255, 127, 14], [214, 39, 40]];

/// The published advisory level as bands: one per run of packets at a
/// level above Clear, from its first packet to the next change.
fn level_bands(packets: &[AdvisoryPacket]) -> Vec<Band> {
    let mut bands: Vec<Band> = Vec::new();
    let mut open: Option<(Level, f64)> = None;
    let end = packets.last().map_or(0.0, AdvisoryPacket::time);
    for p in packets {
        if open.map(|(l, _)| l) != Some(p.level()) {
            if let Some((l, from)) = open.take() {
                bands.extend(band_of(l, from, p.time()));
            }
            open = Some((p.level(), p.time()));
        }
    }
    if let Some((l, from)) = open {
        bands.extend(band_of(l, from, end));
    }
    bands
}

/// The band of a level above Clear (Clear has none).
fn band_of(level: Level, from: f64, to: f64) -> Option<Band> {
    let k = (level as usize).checked_sub(1)?;
    Some(Band {
        label: format!("advisory {}", level.name()),
        from,
        to,
        color: *LEVEL_COLOURS.get(k)?,
    })
}

/// demo.png: the ground acceleration, the deciding form's safety
/// indicators against their limits (the standard forms with the
/// instantaneous value they filter beside them), and the advisory levels
/// (published, reactive, the predicted action, with the table's P per
/// action in the title); every panel shades the published level and marks the
/// forecast's issue, the legacy triggers' times and the train's entry and
/// exit.
fn plot(
    packets: &[AdvisoryPacket],
    ground: &[(f64, [f64; 3])],
    limits: &Limits,
    marks: &Marks,
    path: &Path,
) -> anyhow::Result<()> {
    let rule = |label: &str, x: f64, color: [u8; 3]| Rule {
        label: label.into(),
        x,
        color,
    };
    let mut rules = vec![rule("forecast issued", marks.forecast, PALETTE[2])];
    if let Some(t) = marks.legacy[0] {
        rules.push(rule("legacy 40 gal trigger", t, PALETTE[3]));
    }
    if let Some(t) = marks.legacy[1] {
        rules.push(rule("legacy SI trigger", t, PALETTE[4]));
    }
    rules.push(rule("train on / off the bridge", marks.entry, PALETTE[5]));
    rules.push(rule("", marks.exit, PALETTE[5]));
    let bands = level_bands(packets);
    let panel = |title: String, y_label: &str, series: Vec<Series>| Panel {
        title,
        x_label: "t [s]".into(),
        y_label: y_label.into(),
        series,
        bands: bands.clone(),
        rules: rules.clone(),
        ..Panel::default()
    };
    let lateral: Vec<(f64, f64)> = ground.iter().map(|(t, a)| (*t, a[1])).collect();
    let along: Vec<(f64, f64)> = ground.iter().map(|(t, a)| (*t, a[0])).collect();
    let mut panels = vec![panel(
        format!("ground acceleration at the bridge ({})", marks.record),
        "a [m/s²]",
        vec![
            Series::new("lateral a_y", lateral, PALETTE[0], Mark::Line),
            Series::new("longitudinal a_x", along, PALETTE[1], Mark::Line),
        ],
    )];
    // Title and symbol of each indicator (LIMIT_NAMES' order), and the
    // instantaneous value a standard form filters.
    let names: [(&str, &str, Option<usize>); LIMIT_COUNT] = [
        ("derailment factor", "D [–]", None),
        ("offload factor", "O [–]", None),
        ("wheel unloading", "U [–]", None),
        ("lateral axle force", "H/H_lim [–]", None),
        ("car body, vertical", "a_z [m/s²]", None),
        ("car body, lateral", "a_y [m/s²]", None),
        ("(Y/Q) over 2 m, EN 14363", "(Y/Q)2m [–]", Some(0)),
        ("(SumY) over 2 m, EN 14363", "(SumY)2m/lim [–]", Some(3)),
        ("JNR duration rule", "JNR index [–]", None),
        ("wheel unloading, 20 Hz", "U 20 Hz [–]", Some(2)),
        ("offload factor, 20 Hz", "O 20 Hz [–]", Some(1)),
    ];
    let values = limits.all_values();
    for &k in limits.safety_indices() {
        let (name, symbol, raw) = names[k];
        let trace = |i: usize| -> Vec<(f64, f64)> {
            packets.iter().map(|p| (p.time(), p.current[i])).collect()
        };
        let pts = trace(k);
        let mut series = vec![
            Series::new(symbol, pts.clone(), PALETTE[0], Mark::Line),
            limit_line("limit", values[k], &pts, PALETTE[1]),
        ];
        // Beneath the standard form it filters.
        if let Some(i) = raw {
            series.insert(
                0,
                Series::new("instantaneous", trace(i), PALETTE[3], Mark::Line),
            );
        }
        panels.push(panel(
            format!("{name}, worst wheelset of crh380a-8 on viaduct-10x32"),
            symbol,
            series,
        ));
    }
    let level = |f: &dyn Fn(&AdvisoryPacket) -> Option<f64>| -> Vec<(f64, f64)> {
        packets
            .iter()
            .filter_map(|p| Some((p.time(), f(p)?)))
            .collect()
    };
    let mut levels = panel(
        match &marks.decision {
            Some(d) => format!("advisory level (0 Clear … 3 EmergencyBrake); {d}"),
            None => "advisory level (0 Clear, 1 Caution, 2 ServiceBrake, 3 EmergencyBrake)".into(),
        },
        "level",
        vec![
            Series::new(
                "published",
                level(&|p| Some(f64::from(p.level))),
                PALETTE[0],
                Mark::Line,
            ),
            Series::new(
                "reactive (present response)",
                level(&|p| Some(f64::from(p.reactive_level))),
                PALETTE[1],
                Mark::Line,
            ),
            Series::new(
                "predicted action",
                level(&|p| {
                    (p.prediction == PREDICTION_CURRENT && p.prediction_source != 0)
                        .then_some(f64::from(p.predicted))
                }),
                PALETTE[2],
                Mark::Dots,
            ),
        ],
    );
    levels.y_range = Some((-0.2, 3.2));
    panels.push(levels);
    Figure {
        panel_height: 260,
        ..Figure::new(panels)
    }
    .save(path)
}

//! Fault handling of the decision service over real iceoryx2 shared memory:
//! the service, the replay publisher and a reader run on their own
//! nodes and threads, under a service prefix private to each test. Each
//! fault must give its health state and a fail-safe advisory (at least
//! Caution while degraded), and the service must keep running.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use railquake_core::advisory::{Level, Reasons};
use railquake_core::engine::{Engine, EngineConfig, TrainState};
use railquake_core::package::ModelPackage;
use railquake_runtime::decision::{Bridge, ServiceStats};
use railquake_runtime::monitor::watch;
use railquake_runtime::payload::{AdvisoryPacket, GroundPacket, TrainStatePacket};
use railquake_runtime::replay::{replay, Fault, ReplayOptions};
use railquake_runtime::service_thread::{spawn_service, Placement, ServiceFlags, ServiceSetup};
use railquake_runtime::services::{node, quiet_logs, Names, Sender};

/// Ten seconds of a 100 Hz record: a 1.5 Hz lateral sine of 1 m/s².
fn record() -> Vec<(f64, [f64; 3])> {
    (0..1000)
        .map(|k| {
            let t = k as f64 * 0.01;
            (t, [0.0, (2.0 * std::f64::consts::PI * 1.5 * t).sin(), 0.0])
        })
        .collect()
}

/// The test model: ss32 (8 modes) with the 100 kN moving force.
fn ss32_package() -> Vec<u8> {
    common::package(
        &common::bridge_text("ss32"),
        &common::train("moving-force"),
        8,
    )
}

/// The force 20 m before the bridge at 10 m/s.
fn approaching() -> TrainState {
    common::cruising(-20.0, 10.0)
}

/// What a run gave: the service's counts and every advisory received.
struct Run {
    stats: ServiceStats,
    advisories: Vec<AdvisoryPacket>,
}

/// Runs the service on ss32 (8 modes) with a 100 kN moving force, replays
/// `record()` at 20× real time in packets of 5 samples with `faults`, and
/// collects the advisories until `grace` after the replay ends.
fn run_with(test: &str, faults: Vec<Fault>, deadline: Duration, grace: Duration) -> Run {
    run_feeding(test, deadline, grace, |ground| {
        let opts = ReplayOptions {
            station: 3,
            samples_per_packet: 5,
            speedup: Some(20.0),
            faults,
        };
        replay(ground, &record(), &opts).unwrap();
    })
}

/// The service and reader of [`run_with`], the ground stream fed by `feed`.
fn run_feeding(
    test: &str,
    deadline: Duration,
    grace: Duration,
    feed: impl FnOnce(&Sender<GroundPacket>),
) -> Run {
    run_following(test, None, deadline, grace, feed)
}

/// [`run_feeding`] with the bridge following train `train_id` only.
fn run_following(
    test: &str,
    train_id: Option<u32>,
    deadline: Duration,
    grace: Duration,
    feed: impl FnOnce(&Sender<GroundPacket>),
) -> Run {
    quiet_logs();
    let bytes = ss32_package();
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let start = approaching();
    let engine = Engine::new(pkg, &["moving-force"], cfg, start).unwrap();
    let names = Names::for_run(&format!("test-{test}-{}", std::process::id()));
    let flags = ServiceFlags::default();
    let (reader_ready, reader_stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let mut setup = common::ss32_service(test, &names, (engine, None), deadline);
    setup.bridges[0].train_id = train_id;
    let (stats, advisories) = std::thread::scope(|s| {
        // Samples die with their publisher: the reader drains while the
        // service still runs, and stops first.
        let reader = s.spawn(|| {
            let n = node(&format!("{test}-reader")).unwrap();
            watch(&n, &names, "ss32", (&reader_ready, &reader_stop), |_, _| {})
        });
        let service = spawn_service(s, &flags, setup)
            .unwrap()
            .wait_ready(Duration::from_secs(10))
            .unwrap();
        let t0 = Instant::now();
        while !reader_ready.load(Ordering::Acquire) {
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "reader did not start"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        let n = node(&format!("{test}-replay")).unwrap();
        let ground: Sender<GroundPacket> = Sender::open(&n, &names.ground(3)).unwrap();
        feed(&ground);
        std::thread::sleep(grace);
        reader_stop.store(true, Ordering::Relaxed);
        let advisories = reader.join().unwrap().unwrap();
        (service.stop().unwrap(), advisories)
    });
    Run { stats, advisories }
}

/// The advisories that carry a reason bit.
fn with_reason(run: &Run, flag: Reasons) -> Vec<&AdvisoryPacket> {
    run.advisories
        .iter()
        .filter(|p| p.reasons().any(flag))
        .collect()
}

/// Degraded and at least Caution: the fail-safe state.
fn fail_safe(p: &AdvisoryPacket) -> bool {
    p.health == 1 && p.level() >= Level::Caution
}

#[test]
fn a_clean_stream_keeps_the_advisory_healthy() {
    let run = run_with(
        "clean",
        vec![],
        Duration::from_millis(500),
        Duration::from_millis(100),
    );
    assert_eq!(run.stats.packets, 200);
    assert_eq!(
        (
            run.stats.gaps,
            run.stats.out_of_order,
            run.stats.invalid,
            run.stats.stale
        ),
        (0, 0, 0, 0)
    );
    assert!(run.advisories.len() >= 200);
    assert!(
        run.advisories.iter().all(|p| p.health == 0),
        "a clean run degraded"
    );
    assert!(run.advisories.iter().all(|p| p.model == 7));
}

#[test]
fn a_sequence_gap_degrades_the_advisory() {
    let run = run_with(
        "gap",
        vec![Fault::Drop(40)],
        Duration::from_millis(500),
        Duration::from_millis(100),
    );
    assert_eq!(run.stats.gaps, 1);
    assert_eq!(run.stats.packets, 199);
    let flagged = with_reason(&run, Reasons::SEQUENCE_GAP);
    assert!(!flagged.is_empty());
    assert!(flagged.iter().all(|p| fail_safe(p)));
    // The fault holds for 2 s of model time, then the advisory recovers.
    assert_eq!(run.advisories.last().unwrap().health, 0);
}

#[test]
fn a_duplicate_is_dropped_and_flagged() {
    let run = run_with(
        "duplicate",
        vec![Fault::Duplicate(40)],
        Duration::from_millis(500),
        Duration::from_millis(100),
    );
    assert_eq!((run.stats.out_of_order, run.stats.packets), (1, 200));
    let flagged = with_reason(&run, Reasons::OUT_OF_ORDER);
    assert!(!flagged.is_empty() && flagged.iter().all(|p| fail_safe(p)));
}

#[test]
fn a_reordered_pair_is_a_gap_then_a_late_packet() {
    let run = run_with(
        "reorder",
        vec![Fault::Reorder(40)],
        Duration::from_millis(500),
        Duration::from_millis(100),
    );
    // 41 arrives before 40: a gap of one, then 40 is late and dropped.
    assert_eq!(
        (run.stats.gaps, run.stats.out_of_order, run.stats.packets),
        (1, 1, 199)
    );
    assert!(!with_reason(&run, Reasons::SEQUENCE_GAP).is_empty());
    assert!(!with_reason(&run, Reasons::OUT_OF_ORDER).is_empty());
}

#[test]
fn a_nan_sample_refuses_the_packet() {
    let run = run_with(
        "nan",
        vec![Fault::Nan(40)],
        Duration::from_millis(500),
        Duration::from_millis(100),
    );
    assert_eq!((run.stats.invalid, run.stats.packets), (1, 199));
    let flagged = with_reason(&run, Reasons::NON_FINITE_INPUT);
    assert!(!flagged.is_empty() && flagged.iter().all(|p| fail_safe(p)));
}

#[test]
fn a_paused_publisher_is_a_stale_stream_and_the_last_advisory_is_republished() {
    // A 1.5 s pause with a 0.2 s deadline: several missed deadlines.
    let run = run_with(
        "pause",
        vec![Fault::Pause(60, 1.5)],
        Duration::from_millis(200),
        Duration::from_millis(100),
    );
    assert!(run.stats.stale >= 3, "{} stale wake-ups", run.stats.stale);
    let stale = with_reason(&run, Reasons::STALE_STREAM);
    assert!(stale.len() >= 3 && stale.iter().all(|p| fail_safe(p)));
    // Republished at the same model time: the clock stood still.
    let t = stale[0].time();
    assert!(stale.iter().take(3).all(|p| p.time() == t));
    // The stream resumed: every packet was accepted in the end.
    assert_eq!(run.stats.packets, 200);
}

#[test]
fn a_killed_publisher_leaves_the_service_running_and_fail_safe() {
    let run = run_with(
        "kill",
        vec![Fault::Kill(60)],
        Duration::from_millis(100),
        Duration::from_millis(500),
    );
    assert_eq!(run.stats.packets, 60);
    // After the kill the service keeps answering its deadline, degraded.
    let last = run.advisories.last().unwrap();
    assert!(last.reasons().any(Reasons::STALE_STREAM) && fail_safe(last));
    assert!(run.stats.stale >= 2);
}

/// A restarted service (new process state, same service names) picks the
/// stream up where it is: the readers and publishers keep their ports, the
/// new engine starts at rest at the first packet it sees, and its advisories
/// continue the old one's model time.
#[test]
fn a_restarted_service_takes_the_stream_over() {
    quiet_logs();
    let bytes = ss32_package();
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let start = approaching();
    let names = Names::for_run(&format!("test-restart-{}", std::process::id()));
    let samples = record();
    let packets: Vec<GroundPacket> = samples
        .chunks(5)
        .enumerate()
        .map(|(k, c)| {
            let mut p = GroundPacket::new(3, k as u64, (c[0].0 * 1e9).round() as i64, 100.0);
            p.n = 5;
            for (slot, (_, a)) in p.samples.iter_mut().zip(c) {
                *slot = *a;
            }
            p
        })
        .collect();
    let (reader_ready, reader_stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let advisories = std::thread::scope(|s| {
        let reader = s.spawn(|| {
            let n = node("restart-reader").unwrap();
            watch(&n, &names, "ss32", (&reader_ready, &reader_stop), |_, _| {})
        });
        let n = node("restart-replay").unwrap();
        let ground: Sender<GroundPacket> = Sender::open(&n, &names.ground(3)).unwrap();
        for (model, range) in [(1u32, 0..100usize), (2, 100..200)] {
            let flags = ServiceFlags::default();
            let engine = Engine::new(pkg, &["moving-force"], cfg, start).unwrap();
            let setup = ServiceSetup {
                node: format!("restart-service-{model}"),
                names: names.clone(),
                bridges: vec![Bridge {
                    name: "ss32".into(),
                    model,
                    station: 3,
                    standby: Vec::new(),
                    track: "t".into(),
                    train_id: None,
                    engine,
                    prediction: None,
                }],
                deadline: Duration::from_secs(1),
                placement: Placement::default(),
                live: None,
            };
            let (ground, packets) = (&ground, &packets);
            let stats = std::thread::scope(|inner| {
                let service = spawn_service(inner, &flags, setup)
                    .unwrap()
                    .wait_ready(Duration::from_secs(10))
                    .unwrap();
                while !reader_ready.load(Ordering::Acquire) {
                    std::thread::sleep(Duration::from_millis(2));
                }
                for p in &packets[range] {
                    ground.send(*p).unwrap();
                    std::thread::sleep(Duration::from_micros(500));
                }
                std::thread::sleep(Duration::from_millis(200));
                service.stop().unwrap()
            });
            assert_eq!(
                (stats.packets, stats.gaps, stats.invalid),
                (100, 0, 0),
                "service {model}"
            );
        }
        reader_stop.store(true, Ordering::Relaxed);
        reader.join().unwrap().unwrap()
    });
    let (first, second): (Vec<&AdvisoryPacket>, Vec<&AdvisoryPacket>) =
        advisories.iter().partition(|p| p.model == 1);
    assert!(
        first.len() >= 100 && second.len() >= 100,
        "{} and {}",
        first.len(),
        second.len()
    );
    let (end_first, start_second) = (first.last().unwrap().time(), second[0].time());
    assert!(start_second > end_first, "{start_second} after {end_first}");
    assert!(second.iter().all(|p| p.health == 0));
}

/// A publisher started again mid-stream numbers its packets from 0 but
/// carries later times: the service takes it as a new run of the stream
/// (one restart, a sequence gap fault, no packet dropped as out of order),
/// not as 100 repeats.
#[test]
fn a_publisher_started_again_is_a_new_run_not_a_repeat() {
    let run = run_feeding(
        "restarted-publisher",
        Duration::from_millis(500),
        Duration::from_millis(100),
        |ground| {
            let all = record();
            let opts = ReplayOptions {
                station: 3,
                samples_per_packet: 5,
                speedup: Some(20.0),
                faults: vec![],
            };
            replay(ground, &all[..500], &opts).unwrap();
            replay(ground, &all[500..], &opts).unwrap();
        },
    );
    assert_eq!(run.stats.packets, 200);
    assert_eq!((run.stats.restarts, run.stats.out_of_order), (1, 0));
    assert!(!with_reason(&run, Reasons::SEQUENCE_GAP).is_empty());
}

/// Train states the bridge cannot take are refused by name and degrade the
/// advisory (`BAD_TRAIN_STATE`, fail-safe): one of another train than the
/// bridge follows, and one whose head is 20 m behind the last state taken
/// (more than the 10 m a localisation may be off); the states around them
/// are taken.
#[test]
fn a_train_state_of_another_train_or_running_backwards_is_refused() {
    let test = "train-states";
    let run = run_following(
        test,
        Some(1),
        Duration::from_secs(1),
        Duration::from_millis(300),
        |ground| {
            let names = Names::for_run(&format!("test-{test}-{}", std::process::id()));
            let n = node(&format!("{test}-train")).unwrap();
            let trains: Sender<TrainStatePacket> = Sender::open(&n, &names.train("t")).unwrap();
            for (k, (consist, s_head)) in [(2, -20.0), (1, -20.0), (1, -40.0), (1, -15.0)]
                .into_iter()
                .enumerate()
            {
                trains
                    .send(TrainStatePacket {
                        sequence: k as u64,
                        t_ns: k as i64 * 1_000_000,
                        consist,
                        s_head,
                        speed: 10.0,
                        ..TrainStatePacket::default()
                    })
                    .unwrap();
                std::thread::sleep(Duration::from_millis(20));
            }
            let opts = ReplayOptions {
                station: 3,
                samples_per_packet: 5,
                speedup: Some(20.0),
                faults: Vec::new(),
            };
            replay(ground, &record()[..200], &opts).unwrap();
        },
    );
    assert_eq!(run.stats.invalid, 2, "{:?}", run.stats);
    let bad = with_reason(&run, Reasons::BAD_TRAIN_STATE);
    assert!(!bad.is_empty(), "no advisory says bad train state");
    assert!(bad.iter().all(|p| fail_safe(p)));
}

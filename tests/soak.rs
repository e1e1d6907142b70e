//! The soak test (docs/operations.md, "Soak test"): a long stream through
//! the whole trackside chain — `seedlink-source` (with its journal) →
//! a relay → `ingest` → `serve` → `monitor`, each its own process over
//! SeedLink and iceoryx2 — at 30× real time, with faults injected at
//! seeded random times: network cuts, bursts (the relay holding the
//! stream back, then releasing it at once), server restarts (killed and
//! started again on its journal), a service restart, and records never
//! sent (gaps) or sent corrupt. It checks:
//! - memory flat: the service's and the ingest's RSS, sampled every
//!   half-second, grow by no more than a bound after the warm-up;
//! - nothing lost that the protocol kept: the samples the ingest found
//!   missing are exactly those of the records the source never sent or
//!   sent corrupt (cuts and restarts lose none: SeedLink resumes by
//!   sequence number);
//! - every fault named: each cut and restart a `DISCONNECTED`, the gaps
//!   `GAP`, the corrupt records `CORRUPT_RECORD`, the bursts and the
//!   restarts a `stale stream` in the advisories;
//! - no advisory Clear during a fault: every Degraded advisory is at least
//!   Caution, and each fault's advisory says so.
//!
//! `soak_ten_minutes_of_stream` (20 s of wall time) runs with the tests;
//! `soak_an_hour_of_stream` (2 min) is the figure in the docs:
//! `cargo test --release --test soak -- --ignored --nocapture`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use common::fault_proxy::FaultProxy;
use common::processes::{free_port, spawn, text, wait_for_count};

const STATION: &str = "runtime/tests/data/station-brg1.toml";
const SPEEDUP: f64 = 30.0;
/// The record's rate and the source's record length: one record a second
/// of stream per channel.
const RATE_HZ: f64 = 100.0;
const RECORD_SAMPLES: usize = 100;

/// A small generator for the fault schedule and the record's noise
/// (SplitMix64): the same seed, the same soak.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `stream_s` of microtremor: two horizontals of uniform noise, ±3 mg.
fn record(dir: &Path, stream_s: f64, rng: &mut Random) -> PathBuf {
    use std::fmt::Write as _;
    let path = dir.join("microtremor.csv");
    let mut text = String::from("# units: g\n# columns: time_s,h1_g,h2_g\n");
    let n = (stream_s * RATE_HZ) as usize;
    for k in 0..n {
        let t = k as f64 / RATE_HZ;
        let (a, b) = (0.006 * (rng.unit() - 0.5), 0.006 * (rng.unit() - 0.5));
        let _ = writeln!(text, "{t:.2},{a:.6e},{b:.6e}");
    }
    std::fs::write(&path, text).unwrap();
    path
}

/// Ends a part as Ctrl-C would (it prints its summary, writes its files).
fn terminate(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Resident memory of a process \[KiB\] (0 once it is gone).
fn rss_kib(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmRSS:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        })
        .unwrap_or(0)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    Cut,
    Burst,
    SourceRestart,
    ServiceRestart,
}

/// What a soak measured.
#[derive(Debug)]
struct Figures {
    wall_s: f64,
    faults: Vec<(f64, Fault)>,
    rss_serve_kib: (u64, u64),
    rss_ingest_kib: (u64, u64),
    gap_samples: u64,
    expected_gap_samples: u64,
    advisories: usize,
    degraded: usize,
    scrapes: usize,
    scrape_attempts: usize,
}

fn soak(name: &str, stream_s: f64, seed: u64) -> Figures {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = Random(seed);
    let record = record(&dir, stream_s, &mut rng);
    let wall_s = stream_s / SPEEDUP;
    // Records never sent, and sent corrupt: three of each, in the middle
    // four fifths (chunk K is stream second K).
    let chunks = (stream_s * RATE_HZ) as usize / RECORD_SAMPLES;
    let mut lost: Vec<usize> = Vec::new();
    while lost.len() < 6 {
        let k = chunks / 10 + (rng.unit() * (chunks as f64 * 0.8)) as usize;
        if lost.iter().all(|&j| j.abs_diff(k) > 5) {
            lost.push(k);
        }
    }
    let faults_arg = lost
        .iter()
        .enumerate()
        .map(|(i, k)| format!("{}@{k}", if i % 2 == 0 { "gap" } else { "corrupt" }))
        .collect::<Vec<_>>()
        .join(",");
    // The wall-time schedule: a fault every 3–5 s, a service restart once
    // near the middle, none in the first and last 3 s.
    let mut schedule = Vec::new();
    let mut t = 3.0;
    let kinds = [Fault::Cut, Fault::Burst, Fault::SourceRestart];
    let mut restarted = false;
    while t < wall_s - 3.0 {
        let kind = if !restarted && t > wall_s / 2.0 {
            restarted = true;
            Fault::ServiceRestart
        } else {
            kinds[(rng.next() % 3) as usize]
        };
        schedule.push((t, kind));
        t += 3.0 + 2.0 * rng.unit();
    }
    let config = common::live::service_config(&dir, 1000);
    let config = config.to_str().unwrap().to_string();
    let run = format!("{name}-{}", std::process::id());
    let port = free_port();
    let listen = format!("127.0.0.1:{port}");
    let journal = dir.join("journal");
    let start = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
        + 4.0;
    let source_args = [
        "seedlink-source".to_string(),
        "--listen".into(),
        listen.clone(),
        "--record".into(),
        record.to_str().unwrap().into(),
        "--station".into(),
        STATION.into(),
        "--speedup".into(),
        SPEEDUP.to_string(),
        "--record-samples".into(),
        RECORD_SAMPLES.to_string(),
        "--journal".into(),
        journal.to_str().unwrap().into(),
        "--faults".into(),
        faults_arg,
        "--start".into(),
        format!("{start:.3}"),
    ];
    let source_args: Vec<&str> = source_args.iter().map(String::as_str).collect();
    let serve_args = [
        "serve",
        "--config",
        &config,
        "--run",
        &run,
        "--http",
        "127.0.0.1:0",
    ];
    let mut serve = spawn(&dir, "serve", &serve_args);
    wait_for_count(&dir, "serve.err", "serving 1 bridge(s)", 1);
    let mut monitor = spawn(
        &dir,
        "monitor",
        &[
            "monitor",
            "--bridge",
            "ss32",
            "--run",
            &run,
            "--csv",
            dir.join("monitor.csv").to_str().unwrap(),
        ],
    );
    let mut source = spawn(&dir, "source", &source_args);
    wait_for_count(&dir, "source.out", "listening on", 1);
    let proxy = FaultProxy::start(port);
    let upstream = format!("127.0.0.1:{}", proxy.port);
    let mut ingest = spawn(
        &dir,
        "ingest",
        &[
            "ingest",
            "--seedlink",
            &upstream,
            "--config",
            &config,
            "--bridge",
            "ss32",
            "--station",
            STATION,
            "--run",
            &run,
            "--max-ahead",
            "1e9",
            "--network-timeout",
            "3",
        ],
    );
    // The stream starts 4 s from the source's start; the schedule counts
    // from the first sample.
    let t0 = Instant::now()
        + Duration::from_secs_f64(
            start
                - std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .unwrap()
                    .as_secs_f64(),
        );
    while Instant::now() < t0 {
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut rss: Vec<(f64, u64, u64)> = Vec::new();
    // The page server is scraped as Prometheus would, each second.
    let (mut scrapes, mut scrape_attempts) = (0, 0);
    let mut next = schedule.iter().peekable();
    let mut service_starts = 1;
    while t0.elapsed().as_secs_f64() < wall_s + 2.0 {
        let now = t0.elapsed().as_secs_f64();
        rss.push((now, rss_kib(serve.id()), rss_kib(ingest.id())));
        if rss.len().is_multiple_of(2) {
            scrape_attempts += 1;
            let said = text(&dir, "serve.err");
            if common::live::page_address(&said)
                .and_then(|a| common::http::get(a, "/metrics").ok())
                .is_some_and(|r| r.status == 200)
            {
                scrapes += 1;
            }
        }
        if let Some(&&(at, kind)) = next.peek() {
            if now >= at {
                next.next();
                match kind {
                    Fault::Cut => proxy.cut(),
                    Fault::Burst => proxy.hold(Duration::from_millis(1500)),
                    Fault::SourceRestart => {
                        let _ = source.kill();
                        let _ = source.wait();
                        std::thread::sleep(Duration::from_millis(500));
                        source = spawn(&dir, "source", &source_args);
                    }
                    Fault::ServiceRestart => {
                        terminate(&mut serve);
                        serve = spawn(&dir, "serve", &serve_args);
                        service_starts += 1;
                        wait_for_count(&dir, "serve.err", "serving 1 bridge(s)", service_starts);
                    }
                }
            }
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    terminate(&mut ingest);
    terminate(&mut serve);
    terminate(&mut monitor);
    let _ = source.kill();
    let _ = source.wait();

    let ingest_err = text(&dir, "ingest.err");
    let status = ingest_err
        .lines()
        .rev()
        .find(|l| l.contains(" records, "))
        .unwrap_or("")
        .to_string();
    let gap_samples: u64 = status
        .split("gaps ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no gap count in {status:?}"));
    let csv = text(&dir, "monitor.csv");
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // After the warm-up (the first fifth), per process: the lowest and the
    // highest RSS.
    let warm: Vec<_> = rss.iter().filter(|r| r.0 > wall_s / 5.0).collect();
    let span = |f: fn(&(f64, u64, u64)) -> u64| {
        let v: Vec<u64> = warm.iter().map(|r| f(r)).filter(|&k| k > 0).collect();
        (
            v.iter().copied().min().unwrap_or(0),
            v.iter().copied().max().unwrap_or(0),
        )
    };
    let figures = Figures {
        wall_s,
        faults: schedule.clone(),
        rss_serve_kib: span(|r| r.1),
        rss_ingest_kib: span(|r| r.2),
        gap_samples,
        expected_gap_samples: (lost.len() * RECORD_SAMPLES) as u64,
        advisories: rows.len(),
        degraded: rows
            .iter()
            .filter(|r| r.get(3) == Some(&"Degraded"))
            .count(),
        scrapes,
        scrape_attempts,
    };
    eprintln!("soak {name}: {figures:#?}\nlast ingest status: {status}");

    // Memory flat: after the warm-up, each process within 8 MiB (the
    // service restart starts its RSS again: its own range is within it).
    for (who, (lo, hi)) in [
        ("serve", figures.rss_serve_kib),
        ("ingest", figures.rss_ingest_kib),
    ] {
        assert!(
            hi > 0 && hi - lo <= 8 * 1024,
            "{who}: RSS {lo}–{hi} KiB after the warm-up"
        );
    }
    // Nothing lost that the protocol kept.
    assert_eq!(
        figures.gap_samples, figures.expected_gap_samples,
        "{status}"
    );
    // Every fault named.
    let cuts = schedule
        .iter()
        .filter(|f| matches!(f.1, Fault::Cut | Fault::SourceRestart))
        .count();
    let disconnected = ingest_err.matches("station 1 DISCONNECTED").count();
    assert!(
        disconnected >= cuts,
        "{cuts} cuts and restarts, {disconnected} DISCONNECTED: {ingest_err}"
    );
    for state in ["GAP", "CORRUPT_RECORD"] {
        assert!(ingest_err.contains(state), "{state}: {ingest_err}");
    }
    let stale_rows = rows
        .iter()
        .filter(|r| r.get(4).is_some_and(|x| x.contains("stale stream")))
        .count();
    assert!(stale_rows > 0, "no stale stream in the advisories");
    let fault_rows = rows
        .iter()
        .filter(|r| r.get(4).is_some_and(|x| x.contains("station fault")))
        .count();
    assert!(fault_rows > 0, "no station fault in the advisories");
    assert!(
        !figures.faults.is_empty() && figures.degraded > 0,
        "no fault seen in {:.0} s",
        figures.wall_s
    );
    assert!(
        figures.advisories > figures.degraded,
        "the service never recovered"
    );
    // The page server answers every scrape but those while the service
    // restarts (its new port is printed once it serves: one or two).
    assert!(
        figures.scrapes + 3 >= figures.scrape_attempts,
        "{} of {} scrapes of /metrics answered",
        figures.scrapes,
        figures.scrape_attempts
    );
    // No advisory Clear during a fault.
    let clear_degraded = rows
        .iter()
        .filter(|r| r.get(3) == Some(&"Degraded") && r.get(2) == Some(&"Clear"))
        .count();
    assert_eq!(clear_degraded, 0, "Degraded advisories at Clear");
    figures
}

#[test]
fn soak_ten_minutes_of_stream() {
    soak("soak-short", 600.0, 1);
}

#[test]
#[ignore = "an hour of stream, 2 min of wall time: the figures of docs/operations.md"]
fn soak_an_hour_of_stream() {
    soak("soak-hour", 3600.0, 7);
}

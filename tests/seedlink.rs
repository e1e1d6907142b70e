//! The whole ingest chain over a real SeedLink server (docs/ground-motion-input.md,
//! "Streams"): `seedlink-source` streams FEMA far-field 06 as station
//! XX.BRG1 would — counts, digitiser offsets, 512-byte Steim-2 records —
//! and `ingest` → `serve` → `monitor` run as their own processes over
//! iceoryx2. The advisories must be `simulate`'s on the processed record
//! through the same offset filter; faults over the real server each give
//! their named health state and the service keeps running.

mod common;

use common::processes::{free_port, spawn, text, wait_for_count};

use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::Duration;

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tempdir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const RECORD: &str = "data/ground-motions/fema-p695/farfield-06-RSN174.csv";
const STATION: &str = "runtime/tests/data/station-brg1.toml";
/// Record seconds per wall second: the 39 s record in under 5 s.
const SPEEDUP: &str = "8";

/// `--start` for a source whose first sample is `seconds` from now: its
/// first record falls due after the ingest is streaming, which, as a
/// SeedLink client's `DATA` without a sequence number should, starts at the
/// next packet (the buffer before it is not replayed).
fn start_in(seconds: f64) -> String {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    format!("{:.3}", now + seconds)
}

/// The service configuration: manchester-8 at 200 km/h entering ss32 5 s
/// after the first sample, fed by station 1 on an eastbound track (so the
/// station's N is the track's y and E its x: `--components h1=y,h2=x`).
fn service(dir: &Path, extra: &str) -> PathBuf {
    let root = root();
    let path = dir.join("service.toml");
    std::fs::write(
        &path,
        format!(
            "deadline_ms = 1000\n[[bridges]]\nname = \"ss32\"\nbridge = \"{}\"\ntrain = \"{}\"\nmodes = 12\nstation = 1\ntrack_azimuth_deg = 90.0\ntrack = \"up\"\ns_head = {}\nspeed_kmh = 200.0\n{extra}",
            root.join("reduced-models/models/bridges/ss32.toml").display(),
            root.join("reduced-models/models/trains/manchester-8.toml").display(),
            -200.0 / 3.6 * 5.0
        ),
    )
    .unwrap();
    path
}

fn source_args<'a>(port: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "seedlink-source",
        "--listen",
        port,
        "--record",
        RECORD,
        "--station",
        STATION,
        "--offsets=-1800,950,400",
        "--speedup",
        SPEEDUP,
        "--duration",
        "12",
    ];
    args.extend_from_slice(extra);
    args
}

/// serve, monitor and one ingest per entry of `ingests` (its name and its
/// own options: at least `--seedlink`) under run id `run`, the service's
/// bridge with `extra` in its entry; returns them, named, once the service
/// is ready.
fn chain(dir: &Path, run: &str, extra: &str, ingests: &[(&str, &[&str])]) -> Vec<(String, Child)> {
    let config = service(dir, extra);
    let config = config.to_str().unwrap();
    let serve = spawn(
        dir,
        "serve",
        &[
            "serve",
            "--config",
            config,
            "--run",
            run,
            "--duration",
            "16",
        ],
    );
    wait_for_count(dir, "serve.err", "serving 1 bridge(s)", 1);
    let csv = dir.join("monitor.csv");
    let monitor = spawn(
        dir,
        "monitor",
        &[
            "monitor",
            "--bridge",
            "ss32",
            "--run",
            run,
            "--duration",
            "15",
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    let mut parts = vec![
        ("serve".to_string(), serve),
        ("monitor".to_string(), monitor),
    ];
    for (name, own) in ingests {
        let mut args = vec![
            "ingest",
            "--config",
            config,
            "--bridge",
            "ss32",
            "--run",
            run,
            "--duration",
            "14",
            // The source at 8× real time dates its records ahead of the
            // wall clock by 7/8 of the time streamed: the refusal of
            // future-dated records is not what these tests are about.
            "--max-ahead",
            "3600",
        ];
        if !own.contains(&"--station") {
            args.extend_from_slice(&["--station", STATION]);
        }
        args.extend_from_slice(own);
        parts.push((name.to_string(), spawn(dir, name, &args)));
    }
    parts
}

fn wait_all(parts: Vec<(String, Child)>, dir: &Path) {
    for (name, mut p) in parts {
        let status = p.wait().unwrap();
        assert!(
            status.success(),
            "{name}: {}",
            text(dir, &format!("{name}.err"))
        );
    }
}

/// The last advisory row of the monitor's CSV, by column name.
fn last_advisory(dir: &Path) -> std::collections::HashMap<String, String> {
    let csv = text(dir, "monitor.csv");
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let last = lines.last().expect("no advisories");
    header
        .into_iter()
        .zip(last.split(',').map(String::from))
        .collect()
}

/// The most severe level the monitor saw.
fn max_level(dir: &Path) -> &'static str {
    let csv = text(dir, "monitor.csv");
    ["EmergencyBrake", "ServiceBrake", "Caution", "Clear"]
        .into_iter()
        .find(|l| csv.lines().skip(1).any(|r| r.split(',').nth(2) == Some(*l)))
        .unwrap_or("none")
}

fn simulate(dir: &Path) -> Value {
    let out = dir.join("simulate");
    let status = Command::new(env!("CARGO_BIN_EXE_railquake"))
        .args(common::SIMULATE_SS32)
        .args([
            "--entry-time",
            "5",
            "--record",
            RECORD,
            "--components",
            "h1=y,h2=x",
            "--offset",
            "online",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    serde_json::from_str(&text(&out, "summary.json")).unwrap()
}

/// A TCP relay to the server at `upstream`: the first connection that
/// reaches it is cut after `cut` bytes from the server (in the middle of a
/// 520-byte frame); later ones relay everything.
fn cutting_proxy(upstream: u16, cut: usize) -> u16 {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        let mut relayed = 0;
        for client in listener.incoming() {
            let Ok(client) = client else { continue };
            let Ok(server) = TcpStream::connect(("127.0.0.1", upstream)) else {
                let _ = client.shutdown(Shutdown::Both);
                continue;
            };
            let limit = if relayed == 0 { cut } else { usize::MAX };
            relayed += 1;
            let (mut c_in, mut s_out) = (client.try_clone().unwrap(), server.try_clone().unwrap());
            std::thread::spawn(move || {
                let _ = std::io::copy(&mut c_in, &mut s_out);
            });
            std::thread::spawn(move || relay(server, client, limit));
        }
    });
    port
}

fn relay(mut from: TcpStream, mut to: TcpStream, limit: usize) {
    let mut sent = 0;
    let mut buf = [0u8; 4096];
    while let Ok(n) = from.read(&mut buf) {
        if n == 0 {
            break;
        }
        let take = n.min(limit - sent);
        if to.write_all(&buf[..take]).is_err() {
            break;
        }
        sent += take;
        if sent >= limit {
            break;
        }
    }
    let _ = to.shutdown(Shutdown::Both);
    let _ = from.shutdown(Shutdown::Both);
}

/// The record streamed in counts with offsets over a real SeedLink server,
/// through a connection cut in the middle of a frame and a server killed
/// and restarted on its journal: the ingest reconnects and resumes by
/// sequence number, the stream reaches the service without a gap or a
/// repeated packet, and the advisories are `simulate`'s.
#[test]
fn a_streamed_record_survives_a_cut_and_a_server_restart_and_advises_like_simulate() {
    let dir = tempdir("seedlink-resume");
    let journal = dir.join("journal");
    let port = free_port();
    let listen = format!("127.0.0.1:{port}");
    let journal_arg = journal.to_str().unwrap().to_string();
    let proxy = format!("127.0.0.1:{}", cutting_proxy(port, 40 * 520 + 200));
    let parts = chain(
        &dir,
        &format!("sl-resume-{}", std::process::id()),
        "",
        &[("ingest", &["--seedlink", &proxy])],
    );
    let start = start_in(2.0);
    let mut source = spawn(
        &dir,
        "source",
        &source_args(&listen, &["--journal", &journal_arg, "--start", &start]),
    );
    // Once the ingest is streaming again after the cut, the server is
    // killed (a crash, no clean shutdown) and restarted on the same port and
    // journal half a second later.
    wait_for_count(&dir, "ingest.err", "station 1 OK", 2);
    source.kill().unwrap();
    source.wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let mut restarted = spawn(
        &dir,
        "source2",
        &source_args(&listen, &["--journal", &journal_arg]),
    );
    wait_all(parts, &dir);
    restarted.kill().unwrap();
    let _ = restarted.wait();
    assert!(
        text(&dir, "source2.err").contains("resuming at chunk"),
        "{}",
        text(&dir, "source2.err")
    );
    let ingest = text(&dir, "ingest.err");
    assert!(ingest.contains("station 1 DISCONNECTED"), "{ingest}");
    let summary = ingest.lines().last().unwrap();
    assert!(
        summary.contains("gaps 0 samples") && summary.contains("corrupt 0"),
        "{summary}"
    );
    let reconnects: u64 = summary
        .split("reconnects ")
        .nth(1)
        .and_then(|s| s.split(';').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap();
    assert!(reconnects >= 2, "{summary}");
    let serve = text(&dir, "serve.err");
    assert!(serve.contains("gaps 0, out of order 0"), "{serve}");
    assert!(serve.contains("seen: DISCONNECTED"), "{serve}");
    advises_like_simulate(&dir);
}

/// The monitor's last peaks against `simulate`'s on the processed record
/// through the same filter, to 1e-3 (the counts' quantisation is
/// 2.4e-5 m/s², 1e-4 of the peaks' inputs: the same bound as the
/// file-level test of a miniSEED record), and the same most severe level.
fn advises_like_simulate(dir: &Path) {
    let streamed = last_advisory(dir);
    let simulated = simulate(dir);
    for (column, key) in [
        ("peak_D", "peak_derailment_factor"),
        ("peak_O", "peak_offload_factor"),
        ("peak_U", "peak_unloading_rate"),
        ("peak_H/Hlim", "peak_lateral_axle_force_ratio"),
    ] {
        let a: f64 = streamed[column].parse().unwrap();
        let b = simulated[key].as_f64().unwrap();
        assert!(
            (a / b - 1.0).abs() < 1e-3,
            "{column}: streamed {a}, simulate {b}"
        );
    }
    assert_eq!(max_level(dir), simulated["max_advisory"].as_str().unwrap());
}

/// Data faults over the real server — a chunk never sent (a gap), a
/// record with a flipped bit in a Steim difference (caught by its reverse
/// integration constant) and a channel never sent — each reach the service
/// as their named health states; the service degrades (the stream is stale
/// without its east channel) and keeps running to its end.
#[test]
fn gaps_corrupt_frames_and_a_missing_channel_are_named_health_states() {
    let dir = tempdir("seedlink-faults");
    let port = free_port();
    let listen = format!("127.0.0.1:{port}");
    let parts = chain(
        &dir,
        &format!("sl-faults-{}", std::process::id()),
        "",
        &[("ingest", &["--seedlink", &listen, "--max-skew", "1"])],
    );
    let mut source = spawn(
        &dir,
        "source",
        &source_args(
            &listen,
            &["--faults", "gap@20,corrupt@30", "--missing", "HNE"],
        ),
    );
    wait_all(parts, &dir);
    source.kill().unwrap();
    let _ = source.wait();
    let ingest = text(&dir, "ingest.err");
    for state in ["GAP", "CORRUPT_RECORD", "CHANNEL_MISSING"] {
        assert!(ingest.contains(state), "{state}: {ingest}");
    }
    assert!(ingest.contains("reverse integration constant"), "{ingest}");
    let serve = text(&dir, "serve.err");
    let seen = serve
        .lines()
        .find(|l| l.starts_with("station health:"))
        .unwrap_or_else(|| panic!("{serve}"));
    for state in ["GAP", "CORRUPT_RECORD", "CHANNEL_MISSING"] {
        assert!(seen.contains(state), "{state}: {seen}");
    }
    assert!(!serve.contains("stale 0"), "{serve}");
    let last = last_advisory(&dir);
    assert_eq!(last["health"], "Degraded");
    assert!(last["reasons"].contains("station fault") || last["reasons"].contains("stale"));
}

/// Two stations on one bridge, streaming the same record from the same
/// start over two servers: the first is in use; killed mid-record, its
/// ingest reports DISCONNECTED, the service hands over to the standby and
/// replays its kept packets from the engine's last sample, so the
/// advisories are still `simulate`'s.
#[test]
fn a_standby_station_takes_over_when_the_one_in_use_fails() {
    let dir = tempdir("seedlink-standby");
    let brg2 = dir.join("station-brg2.toml");
    let brg1 = std::fs::read_to_string(root().join(STATION)).unwrap();
    std::fs::write(&brg2, brg1.replace("BRG1", "BRG2")).unwrap();
    let brg2 = brg2.to_str().unwrap().to_string();
    let start = start_in(4.0);
    let (p1, p2) = (free_port(), free_port());
    let (l1, l2) = (format!("127.0.0.1:{p1}"), format!("127.0.0.1:{p2}"));
    let parts = chain(
        &dir,
        &format!("sl-standby-{}", std::process::id()),
        "standby_stations = [2]\n",
        &[
            (
                "ingest1",
                &["--seedlink", &l1, "--station-id", "1", "--origin", &start],
            ),
            (
                "ingest2",
                &[
                    "--seedlink",
                    &l2,
                    "--station",
                    &brg2,
                    "--station-id",
                    "2",
                    "--origin",
                    &start,
                ],
            ),
        ],
    );
    let mut first = spawn(&dir, "source1", &source_args(&l1, &["--start", &start]));
    let mut second = spawn(&dir, "source2", &{
        let mut a = source_args(&l2, &["--start", &start]);
        a[6] = &brg2;
        a
    });
    // 2.5 s into the stream (20 s of record at 8×): station 1 dies.
    let wait = start.parse::<f64>().unwrap() + 2.5
        - std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64();
    std::thread::sleep(Duration::from_secs_f64(wait.max(0.0)));
    first.kill().unwrap();
    let _ = first.wait();
    wait_all(parts, &dir);
    second.kill().unwrap();
    let _ = second.wait();
    let serve = text(&dir, "serve.err");
    assert!(
        serve.contains("fail-overs to a standby station: 1"),
        "{serve}"
    );
    assert!(serve.contains("station 2 takes over"), "{serve}");
    assert!(text(&dir, "ingest1.err").contains("station 1 DISCONNECTED"));
    advises_like_simulate(&dir);
}

/// Time against the wall clock, over the real server. At 8× real time the
/// source dates its records ahead of the wall clock (7/8 of the time
/// streamed): an ingest with the default 1 s bound takes the first (0.56 s
/// ahead) and refuses the later ones by name (`FUTURE_RECORD`, counted
/// refused). At real time with 512-sample chunks (2.56 s at 200 Hz), longer
/// than the service's 1 s deadline, the ingest says so at its first
/// record, naming both.
#[test]
fn future_dated_records_and_records_longer_than_the_deadline_are_named() {
    let dir = tempdir("seedlink-time");
    let config = service(&dir, "");
    let config = config.to_str().unwrap();
    for (case, speedup, record_samples) in [("future", SPEEDUP, "128"), ("long", "1", "512")] {
        let listen = format!("127.0.0.1:{}", free_port());
        let source = spawn(
            &dir,
            &format!("{case}-source"),
            &[
                "seedlink-source",
                "--listen",
                &listen,
                "--record",
                RECORD,
                "--station",
                STATION,
                "--speedup",
                speedup,
                "--record-samples",
                record_samples,
                "--start",
                &start_in(1.0),
                "--duration",
                "8",
            ],
        );
        wait_for_count(&dir, &format!("{case}-source.out"), "listening on", 1);
        let run = format!("seedlink-time-{case}-{}", std::process::id());
        let ingest = spawn(
            &dir,
            &format!("{case}-ingest"),
            &[
                "ingest",
                "--seedlink",
                &listen,
                "--config",
                config,
                "--bridge",
                "ss32",
                "--station",
                STATION,
                "--run",
                &run,
                "--duration",
                "6",
            ],
        );
        wait_all(
            vec![("source".into(), source), ("ingest".into(), ingest)],
            &dir,
        );
        let said = text(&dir, &format!("{case}-ingest.err"));
        if case == "future" {
            assert!(said.contains("FUTURE_RECORD"), "{said}");
            assert!(
                said.contains("dated") && said.contains("ahead of the wall clock (bound 1 s)"),
                "{said}"
            );
            // The last status line counts the refusals.
            let status = said
                .lines()
                .rev()
                .find(|l| l.contains(" records, "))
                .unwrap_or("");
            assert!(
                !status.contains("refused 0;") && status.contains("refused "),
                "{said}"
            );
        } else {
            assert!(!said.contains("FUTURE_RECORD"), "{said}");
            // A 512-sample chunk goes as two full 512-byte records of 256
            // samples (1.28 s each), sent together when the chunk is due:
            // 2.56 s from one arrival to the next.
            let warning = said
                .lines()
                .find(|l| l.contains("between records"))
                .unwrap_or("");
            assert!(
                warning.contains("1.280 s to fill")
                    && warning.contains(" 2.56")
                    && warning.contains("deadline of 1.000 s (deadline_ms)"),
                "{said}"
            );
        }
    }
}

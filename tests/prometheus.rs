//! A real Prometheus scrapes the decision service (docs/operations.md):
//! Debian's `prometheus`, bound to 127.0.0.1 with its data in the test's
//! directory, scrapes `railquake serve --http` every second while a record
//! is replayed; the test reads the service's packet count back through
//! Prometheus' HTTP API and finds it equal to what `/metrics` says once
//! the replay is over.
//!
//! It installs a Debian package (`scripts/debian-packages.sh prometheus`),
//! which needs root, so `cargo test` reports it ignored with that reason;
//! `.ci/run` (as root) runs it with `--ignored`.

mod common;

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::http::get;

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The value of `metric` (unlabelled) in an exposition.
fn exposed(text: &str, metric: &str) -> Option<f64> {
    text.lines()
        .find_map(|l| l.strip_prefix(metric)?.strip_prefix(' ')?.parse().ok())
}

/// The value Prometheus holds for `query` now (its first series).
fn queried(addr: &str, query: &str) -> Option<f64> {
    let r = get(addr, &format!("/api/v1/query?query={query}")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&r.body).ok()?;
    v["data"]["result"][0]["value"][1].as_str()?.parse().ok()
}

#[test]
#[ignore = "needs root: installs Debian's prometheus (run by .ci/run with --ignored)"]
fn prometheus_scrapes_the_service_and_reads_a_metric_back() {
    common::processes::install_debian(&["prometheus"]);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("prometheus");
    let _ = std::fs::remove_dir_all(&dir);
    let service = common::live::serve(&dir, "prometheus", 60);
    let port = common::processes::free_port();
    let prom = format!("127.0.0.1:{port}");
    let config = dir.join("prometheus.yml");
    std::fs::write(
        &config,
        format!(
            "global:\n  scrape_interval: 1s\nscrape_configs:\n  - job_name: railquake\n    static_configs:\n      - targets: ['{}']\n",
            service.addr
        ),
    )
    .unwrap();
    let _prometheus = Killed(
        Command::new("prometheus")
            .arg(format!("--config.file={}", config.display()))
            .arg(format!(
                "--storage.tsdb.path={}",
                dir.join("data").display()
            ))
            .arg(format!("--web.listen-address={prom}"))
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(dir.join("prometheus.err")).unwrap())
            .spawn()
            .expect("prometheus"),
    );
    let record = common::live::quiet_then_rocking(&dir, 2.0);
    let mut replay = service.replay(&record, &["--speedup", "2"]);
    assert!(replay.wait().unwrap().success());
    // Once the replay is over the count stands still: Prometheus must come
    // to hold the very value the service exposes.
    let metrics = get(&service.addr, "/metrics").unwrap().body;
    let packets = exposed(&metrics, "railquake_ground_packets_total").unwrap();
    // 4 s at 200 Hz in packets of 10, and the record's last sample.
    assert_eq!(packets, 81.0, "{metrics}");
    let started = Instant::now();
    loop {
        let held = queried(&prom, "railquake_ground_packets_total");
        if held == Some(packets) {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "Prometheus holds {held:?}, the service {packets}: {}",
            std::fs::read_to_string(dir.join("prometheus.err")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    // A labelled gauge too: the bridge's level, EmergencyBrake (3).
    let level = queried(&prom, "railquake_advisory_level%7Bbridge%3D%22ss32%22%7D");
    assert_eq!(level, Some(3.0));
    let up = queried(&prom, "up%7Bjob%3D%22railquake%22%7D");
    assert_eq!(up, Some(1.0));
}

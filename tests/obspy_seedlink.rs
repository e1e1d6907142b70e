//! ObsPy's SeedLink client (1.5.2 from PyPI, in the test's own virtual
//! environment: `scripts/obspy-venv.sh`) against `railquake seedlink-source`
//! (the crate's server behind the project's front, docs/ground-motion-input.md):
//! the client ends its commands with a lone CR, asks INFO ID and INFO
//! CAPABILITIES (it needs `multistation` to select a stream), selects
//! station XX.BRG1's channels and streams. Its own Steim-2 decoder must give
//! back, sample for sample, the counts the source encoded.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde_json::Value;

mod common;

const RECORD: &str = "data/ground-motions/fema-p695/farfield-06-RSN174.csv";
const STATION: &str = "runtime/tests/data/station-brg1.toml";
const OFFSETS: [i32; 3] = [-1800, 950, 400];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn obspys_seedlink_client_streams_the_counts_the_source_sent() {
    let python = common::processes::obspy_python();
    let port = common::processes::free_port();
    let address = format!("127.0.0.1:{port}");
    // The record's first sample a second from now: the client, whose DATA
    // starts at the next packet, is streaming before the first is due.
    let t0 = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
        + 1.0;
    let mut source = Command::new(env!("CARGO_BIN_EXE_railquake"))
        .args([
            "seedlink-source",
            "--listen",
            &address,
            "--record",
            RECORD,
            "--station",
            STATION,
            &format!("--offsets={},{},{}", OFFSETS[0], OFFSETS[1], OFFSETS[2]),
            "--speedup",
            "8",
            "--duration",
            "20",
            "--start",
            &format!("{t0:.6}"),
        ])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut listening = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(source.stdout.take().unwrap()),
        &mut listening,
    )
    .unwrap();
    assert!(listening.starts_with("listening on"), "{listening}");
    let started = Instant::now();
    let client = Command::new(&python)
        .arg(root().join("tests/data/obspy_seedlink_client.py"))
        .args([&address, "XX", "BRG1", "00HN?", "12"])
        .output()
        .unwrap();
    let _ = source.kill();
    let _ = source.wait();
    assert!(
        client.status.success(),
        "ObsPy's client: {}",
        String::from_utf8_lossy(&client.stderr)
    );
    assert!(started.elapsed() < Duration::from_secs(60));
    let out: Value = serde_json::from_slice(&client.stdout).unwrap();
    assert!(
        out["id"].as_str().unwrap().contains("<seedlink"),
        "{}",
        out["id"]
    );
    let capabilities: Vec<&str> = out["capabilities"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(capabilities.contains(&"multistation"), "{capabilities:?}");
    // The counts the source encoded, as it forms them.
    let station = railquake_eval::record::read_station(&root().join(STATION)).unwrap();
    let samples = railquake_eval::record::read_samples_with(
        &root().join(RECORD),
        Some(railquake_eval::record::Offset::Keep),
        railquake_eval::record::Offset::Keep,
        None,
    )
    .unwrap();
    let counts = station.counts(&samples, OFFSETS);
    let traces = out["traces"].as_array().unwrap();
    assert_eq!(traces.len(), 12);
    let mut per_channel = [0usize; 3];
    let mut earliest = usize::MAX;
    for t in traces {
        let id = t["id"].as_str().unwrap();
        let c = ["XX.BRG1.00.HNN", "XX.BRG1.00.HNE", "XX.BRG1.00.HNZ"]
            .iter()
            .position(|name| *name == id)
            .unwrap_or_else(|| panic!("a channel the station has not: {id}"));
        per_channel[c] += 1;
        let rate = t["rate"].as_f64().unwrap();
        let first = ((t["start"].as_f64().unwrap() - t0) * rate).round() as usize;
        earliest = earliest.min(first);
        let data: Vec<i32> = t["data"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_i64().unwrap() as i32)
            .collect();
        assert_eq!(
            data,
            counts[c][first..first + data.len()],
            "{id} from sample {first}"
        );
    }
    // From the record's first sample: every channel's records in turn.
    assert_eq!(earliest, 0);
    assert_eq!(per_channel, [4, 4, 4]);
}

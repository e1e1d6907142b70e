//! Station metadata as networks publish it (docs/ground-motion-input.md,
//! "Station metadata"), written by ObsPy 1.5.2 (from PyPI, in the test's own
//! virtual environment: `scripts/obspy-venv.sh`): XX.BRG1 with an
//! accelerometer under location "" in two epochs, a second one under "2C"
//! from 2018, and a broadband seismometer (HH?, m/s) under "00". The reader
//! must take the accelerometer that the data's streams and time (or the
//! user's selection) name, and refuse a choice left open, naming the
//! candidates.

use std::path::{Path, PathBuf};
use std::process::Command;

use railquake_eval::record::{
    read_record_station, read_samples_with, read_station, read_station_choosing, Offset,
};
use railquake_runtime::seismic::station_xml::{epoch_seconds, Choice};
use serde_json::Value;

mod common;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The inventory and the record ObsPy wrote, and what it says it wrote.
fn written() -> (PathBuf, PathBuf, Value) {
    let python = common::processes::obspy_python();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("obspy-stationxml");
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(&python)
        .arg(root().join("tests/data/obspy_station_inventory.py"))
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    (
        PathBuf::from(v["xml"].as_str().unwrap()),
        PathBuf::from(v["mseed"].as_str().unwrap()),
        v,
    )
}

fn streams(loc: &str) -> Vec<String> {
    ["HNN", "HNE", "HNZ"]
        .iter()
        .map(|c| format!("XX.BRG1.{loc}.{c}"))
        .collect()
}

#[test]
fn the_accelerometer_is_chosen_by_streams_and_time() {
    let (xml, mseed, v) = written();
    let sens = |k: &str| v["sensitivity"][k].as_f64().unwrap();
    // Now, unselected: two accelerometers are in force ("" since its
    // recalibration, "2C"); the broadband is not one. Refused, both named.
    let e = read_station(&xml).unwrap_err().to_string();
    assert!(e.contains("several accelerometers"), "{e}");
    assert!(
        e.contains("XX.BRG1..HN?") && e.contains("XX.BRG1.2C.HN?"),
        "{e}"
    );
    assert!(!e.contains("HH?"), "{e}");
    // Selected: each location's own sensitivity (m/s² per count = 1/S).
    let now = Choice::now();
    for (loc, s) in [("", sens("new")), ("2C", sens("2c"))] {
        let choice = Choice {
            streams: streams(loc),
            ..now.clone()
        };
        let st = read_station_choosing(&xml, &choice).unwrap();
        for c in st.channels() {
            assert_eq!(c.location, loc);
            assert!(
                (c.mps2_per_count * s - 1.0).abs() < 1e-12,
                "{loc}: {}",
                c.mps2_per_count
            );
        }
        assert_eq!(st.vertical.code, "HNZ");
    }
    // In 2017 only the first accelerometer was there, at its first
    // calibration.
    let y2017 = Choice {
        streams: Vec::new(),
        at_s: epoch_seconds("2017-06-01T00:00:00"),
    };
    let st = read_station_choosing(&xml, &y2017).unwrap();
    assert_eq!(st.horizontals[0].location, "");
    assert!((st.horizontals[0].mps2_per_count * sens("old") - 1.0).abs() < 1e-12);
    // In 2014 nothing was: refused, naming what the document has.
    let y2014 = Choice {
        streams: Vec::new(),
        at_s: epoch_seconds("2014-06-01T00:00:00"),
    };
    let e = read_station_choosing(&xml, &y2014).unwrap_err().to_string();
    assert!(
        e.contains("no accelerometer") && e.contains("XX.BRG1.00.HHZ (M/S)"),
        "{e}"
    );
    // A broadband stream selected by name is refused by its units.
    let hh = Choice {
        streams: ["HHN", "HHE", "HHZ"]
            .iter()
            .map(|c| format!("XX.BRG1.00.{c}"))
            .collect(),
        ..now
    };
    let e = read_station_choosing(&xml, &hh).unwrap_err().to_string();
    assert!(e.contains("channel HHN is in \"M/S\""), "{e}");
    // A record of the "2C" accelerometer names its own channels and time:
    // its counts become m/s² by 2C's sensitivity, untouched (`keep`).
    let st = read_record_station(&mseed, &xml).unwrap();
    assert_eq!(st.horizontals[0].location, "2C");
    let samples =
        read_samples_with(&mseed, Some(Offset::Keep), Offset::Online, Some(&xml)).unwrap();
    assert_eq!(samples.len(), 200);
    for (i, s) in samples.iter().enumerate() {
        for (k, a) in s.a.iter().enumerate() {
            let counts = (i as f64 - 100.0) * (k + 1) as f64;
            // The vertical's dip −90° points up: no sign change.
            assert!(
                (a - counts / sens("2c")).abs() < 1e-12,
                "sample {i}, component {k}: {a}"
            );
        }
    }
}

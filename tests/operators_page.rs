//! The operators' page in a real browser (docs/operations.md): Debian's
//! headless Chromium, driven over WebDriver by Debian's ChromeDriver,
//! follows `railquake serve --http` while a record is replayed into it: 6 s
//! of still ground with the stream paused for 1.5 s at 3 s (past the
//! 500 ms deadline: the station goes stale), then 2 s of rocking at 1.2 g
//! (ServiceBrake, then EmergencyBrake). The page must show the level change as the
//! advisories do, its traces must grow, the stale station must show as a
//! fault, and a screenshot is written
//! (`target/operators-page/operators-page.png`; the README's is one).
//!
//! It installs Debian packages (`scripts/debian-packages.sh chromium
//! chromium-driver`), which needs root, so `cargo test` reports it ignored
//! with that reason; `.ci/run` (as root) runs it with `--ignored`.

mod common;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use common::webdriver::{decode_base64, Browser};

/// What the page shows of the bridge, read in the page.
const READ_PAGE: &str = r#"
const card = document.querySelector('[data-bridge="ss32"]');
if (!card) return null;
const trace = card.querySelector('canvas[data-indicator="D"]');
const station = card.querySelector('tr[data-station="1"]');
return {
  level: card.querySelector('.level').textContent,
  points: Number(trace.dataset.points),
  station: station ? station.cells[1].textContent : null,
  fault: station ? station.classList.contains('fault') : null,
  history: Array.from(card.querySelectorAll('.history div'), d => d.textContent).reverse(),
};"#;

#[test]
fn base64_decodes_the_rfc_4648_vectors() {
    for (plain, coded) in [
        ("f", "Zg=="),
        ("fo", "Zm8="),
        ("foo", "Zm9v"),
        ("foobar", "Zm9vYmFy"),
    ] {
        assert_eq!(decode_base64(coded), plain.as_bytes());
    }
}

#[test]
#[ignore = "needs root: installs Debian's chromium and chromium-driver (run by .ci/run with --ignored)"]
fn the_page_follows_the_advisories_in_a_browser() {
    common::processes::install_debian(&["chromium", "chromium-driver"]);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("operators-page");
    let _ = std::fs::remove_dir_all(&dir);
    let service = common::live::serve(&dir, "page", 60);
    let browser = Browser::start(&dir.join("profile"), 1400, 1300);
    browser.open(&format!("http://{}/", service.addr));
    let record = common::live::quiet_then_rocking(&dir, 6.0);
    // The page is up before the replay starts: it sees every change.
    let started = Instant::now();
    while browser.eval(READ_PAGE).is_null() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the page did not load"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // 10-sample packets at 200 Hz: packet 60 starts at 3 s.
    let mut replay = service.replay(&record, &["--realtime", "--faults", "pause@60:1.5"]);
    let mut seen = Vec::new();
    let mut levels: Vec<String> = Vec::new();
    let mut screenshot = None;
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(40) {
        let v = browser.eval(READ_PAGE);
        let level = v["level"].as_str().unwrap_or_default().to_string();
        if levels.last() != Some(&level) {
            levels.push(level.clone());
        }
        seen.push(v);
        if level == "EmergencyBrake" && screenshot.is_none() {
            // A second more of traces, then the picture.
            std::thread::sleep(Duration::from_secs(1));
            screenshot = Some(browser.screenshot());
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = replay.wait();
    let png = screenshot.unwrap_or_else(|| {
        panic!(
            "never EmergencyBrake; levels {levels:?}\n{}",
            service.stderr()
        )
    });
    assert_eq!(&png[1..4], b"PNG");
    std::fs::write(dir.join("operators-page.png"), &png).unwrap();
    // The level shown changed as the advisories did: the start-up's stale
    // stream (no packet yet) is Caution, held through the pause (the
    // advisory de-escalates only after 10 s), and the rocking raises it to
    // EmergencyBrake (through a ServiceBrake of some 40 ms, shorter than
    // the page's 200 ms tick: its history has it).
    levels.retain(|l| l != "no advisory yet");
    assert_eq!(
        levels.first().map(String::as_str),
        Some("Caution"),
        "{levels:?}"
    );
    assert_eq!(
        levels.last().map(String::as_str),
        Some("EmergencyBrake"),
        "{levels:?}"
    );
    let history: Vec<String> = seen.last().unwrap()["history"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_str().unwrap().to_string())
        .collect();
    let mut changes: Vec<&str> = history
        .iter()
        .filter_map(|h| {
            ["Caution", "ServiceBrake", "EmergencyBrake"]
                .into_iter()
                .find(|l| h.contains(&format!(" {l} (")))
        })
        .collect();
    changes.dedup();
    assert_eq!(
        changes,
        ["Caution", "ServiceBrake", "EmergencyBrake"],
        "{history:?}"
    );
    // The pause is in the history too: healthy, then degraded by the
    // stale stream, then healthy again.
    let stale = history
        .iter()
        .skip(1)
        .position(|h| h.contains("(Degraded): stale stream"));
    assert!(stale.is_some(), "{history:?}");
    // A trace grew: its bins counted at the first reading with data and
    // at the last.
    let points: Vec<u64> = seen
        .iter()
        .filter_map(|v| v["points"].as_u64())
        .filter(|&n| n > 0)
        .collect();
    assert!(
        points.len() > 10 && points.last() > points.first(),
        "trace bins: {points:?}"
    );
    // The pause showed the station as a fault, between healthy readings.
    let statuses: Vec<(&str, bool)> = seen
        .iter()
        .filter_map(|v| Some((v["station"].as_str()?, v["fault"].as_bool()?)))
        .collect();
    let healthy = statuses.iter().position(|&(s, f)| s == "OK" && !f);
    let stale = statuses.iter().rposition(|&(s, f)| s == "STALE" && f);
    assert!(
        matches!((healthy, stale), (Some(h), Some(s)) if h < s),
        "station readings: {statuses:?}"
    );
    let back = statuses.iter().rposition(|&(s, f)| s == "OK" && !f);
    assert!(stale < back, "the station never came back: {statuses:?}");
}

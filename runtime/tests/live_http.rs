//! The operators' HTTP server on a real socket: what it serves, what it
//! refuses, its event stream, and the bad input the service must never see
//! (docs/operations.md).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::time::Duration;

use railquake_core::package::LIMIT_COUNT;
use railquake_runtime::decision::ServiceStats;
use railquake_runtime::live::board::BridgeInfo;
use railquake_runtime::live::http::{HttpConfig, HttpError, LiveServer};
use railquake_runtime::live::telemetry::{Observation, StationView, Telemetry, MAX_STATIONS};
use railquake_runtime::payload::AdvisoryPacket;

const TOKEN: &str = "s3cret";

fn server(token: Option<&str>) -> (LiveServer, Arc<Telemetry>) {
    let (t, feed) = Telemetry::new(1);
    let info = BridgeInfo::new("ss32", 32.0, 200.0, [1.0; LIMIT_COUNT]);
    let cfg = HttpConfig {
        addr: "127.0.0.1:0".parse().unwrap(),
        token: token.map(String::from),
    };
    (
        LiveServer::start(cfg, Arc::clone(&t), feed, vec![info]).unwrap(),
        t,
    )
}

/// One request; the status code and the body.
fn request(addr: SocketAddr, head: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(head.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let code = out[9..12].parse().unwrap();
    let body = out
        .split_once("\r\n\r\n")
        .map_or("", |(_, b)| b)
        .to_string();
    (code, body)
}

fn get(addr: SocketAddr, path: &str) -> (u16, String) {
    request(addr, &format!("GET {path} HTTP/1.1\r\nHost: x\r\n\r\n"))
}

fn observation(t: f64, level: u8, stale: bool) -> Observation {
    let mut stations = [StationView::default(); MAX_STATIONS];
    stations[0] = StationView {
        id: 1,
        flags: 0,
        stale,
        seen: true,
        active: true,
    };
    let mut advisory = AdvisoryPacket {
        t_ns: (t * 1e9) as i64,
        level,
        ..AdvisoryPacket::default()
    };
    advisory.current[0] = 0.3;
    Observation {
        bridge: 0,
        advisory,
        ground: [0.1, -0.2, 0.05],
        train: [10.0, 80.0],
        stations,
        n_stations: 1,
    }
}

/// Without a token configured: the page, its assets, /metrics and
/// /healthz are served; anything else is 404, and a POST 405.
#[test]
fn the_page_and_its_endpoints_are_served_and_nothing_else() {
    let (srv, t) = server(None);
    let a = srv.addr();
    let (code, body) = get(a, "/");
    assert_eq!(code, 200);
    assert!(body.contains("<script src=\"app.js\">"), "{body}");
    assert_eq!(get(a, "/app.js").0, 200);
    assert_eq!(get(a, "/style.css").0, 200);
    assert_eq!(get(a, "/etc/passwd").0, 404);
    assert_eq!(get(a, "/../Cargo.toml").0, 404);
    assert_eq!(get(a, "/metricsx").0, 404);
    assert_eq!(
        request(a, "POST /metrics HTTP/1.1\r\nContent-Length: 0\r\n\r\n").0,
        405
    );
    assert_eq!(request(a, "garbage\r\n\r\n").0, 400);
    // Before the service's loop has beaten, it is not healthy.
    let (code, body) = get(a, "/healthz");
    assert_eq!(code, 503, "{body}");
    assert!(body.contains("\"status\":\"stalled\""), "{body}");
    let stats = ServiceStats {
        packets: 12,
        gaps: 3,
        ..ServiceStats::default()
    };
    t.beat(&stats);
    t.compute.observe_ns(700_000);
    t.observe(observation(1.0, 1, false));
    std::thread::sleep(Duration::from_millis(300));
    let (code, body) = get(a, "/healthz");
    assert_eq!(code, 200, "{body}");
    assert!(body.contains("\"level\":\"Caution\""), "{body}");
    let (code, m) = get(a, "/metrics");
    assert_eq!(code, 200);
    for line in [
        "railquake_ground_packets_total 12\n",
        "railquake_sequence_gap_packets_total 3\n",
        "railquake_packet_compute_seconds_bucket{le=\"0.0005\"} 0\n",
        "railquake_packet_compute_seconds_bucket{le=\"0.001\"} 1\n",
        "railquake_advisory_level{bridge=\"ss32\"} 1\n",
        "railquake_station_healthy{bridge=\"ss32\",station=\"1\"} 1\n",
        "railquake_indicator_ratio{bridge=\"ss32\",indicator=\"derailment_factor\"} 0.3\n",
        // The three 404s, the 405 and the 400 above (a 503 of /healthz
        // is an answer, not a refusal).
        "railquake_http_refused_total 5\n",
    ] {
        assert!(m.contains(line), "{line} missing from\n{m}");
    }
    srv.stop();
}

/// With a token: a request for data without it, or with a wrong one, is
/// 401, and so is one for a path that does not exist; with it (query or
/// bearer), served. The page and its assets hold no data: served to all
/// (the browser fetches them by their own URLs).
#[test]
fn a_wrong_token_is_refused() {
    let (srv, _t) = server(Some(TOKEN));
    let a = srv.addr();
    for path in ["/", "/app.js", "/style.css"] {
        assert_eq!(get(a, path).0, 200, "{path}");
    }
    for path in [
        "/metrics",
        "/healthz",
        "/events",
        "/metrics?token=s3cre",
        "/events?token=",
        "/nope",
    ] {
        assert_eq!(get(a, path).0, 401, "{path}");
    }
    assert_eq!(get(a, &format!("/nope?token={TOKEN}")).0, 404);
    let bearer = format!("GET /metrics HTTP/1.1\r\nAuthorization: Bearer {TOKEN}\r\n\r\n");
    assert_eq!(request(a, &bearer).0, 200);
}

/// An address in use is named at start-up, and so is an open address
/// without a token.
#[test]
fn a_port_in_use_is_named() {
    let taken = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap();
    let (t, feed) = Telemetry::new(1);
    let info = BridgeInfo::new("ss32", 32.0, 200.0, [1.0; LIMIT_COUNT]);
    let e = LiveServer::start(
        HttpConfig { addr, token: None },
        Arc::clone(&t),
        feed,
        vec![info.clone()],
    )
    .err()
    .unwrap();
    assert!(matches!(e, HttpError::Bind { .. }));
    assert!(e.to_string().contains(&addr.to_string()), "{e}");
    assert!(e.to_string().contains("in use"), "{e}");
    let (t, feed) = Telemetry::new(1);
    let open = HttpConfig {
        addr: "0.0.0.0:0".parse().unwrap(),
        token: None,
    };
    let e = LiveServer::start(open, t, feed, vec![info]).err().unwrap();
    assert!(matches!(e, HttpError::OpenWithoutToken(_)), "{e}");
}

/// The event stream: a snapshot with the bridge's description on
/// connecting, then updates carrying the new state and the trace bins
/// completed since the last tick, and a stale station shown as such.
#[test]
fn the_event_stream_gives_a_snapshot_then_updates() {
    let (srv, t) = server(None);
    let mut s = TcpStream::connect(srv.addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(b"GET /events HTTP/1.1\r\n\r\n").unwrap();
    let mut r = BufReader::new(s);
    let mut events = Vec::new();
    let mut name = String::new();
    let mut fed = false;
    while events.len() < 40 {
        let mut line = String::new();
        r.read_line(&mut line).unwrap();
        if let Some(n) = line.strip_prefix("event: ") {
            name = n.trim().to_string();
        } else if let Some(d) = line.strip_prefix("data: ") {
            let v: serde_json::Value = serde_json::from_str(d).unwrap();
            events.push((name.clone(), v));
            if !fed {
                // 1 s of advisories at 200 Hz: Clear, then Caution on a
                // stale stream from 0.5 s.
                for i in 0..200 {
                    let t_s = i as f64 * 0.005;
                    t.observe(observation(t_s, u8::from(t_s >= 0.5), t_s >= 0.5));
                }
                fed = true;
            }
            let bins: usize = events
                .iter()
                .skip(1)
                .map(|(_, v)| v[0]["points"].as_array().unwrap().len())
                .sum();
            if bins >= 19 {
                break;
            }
        }
    }
    assert_eq!(events[0].0, "snapshot");
    assert_eq!(events[0].1[0]["info"]["name"], "ss32");
    assert_eq!(events[0].1[0]["info"]["indicators"][3], "H/Hlim");
    let last = &events.last().unwrap().1[0];
    assert_eq!(events.last().unwrap().0, "update");
    assert_eq!(last["state"]["level"], "Caution");
    assert_eq!(last["state"]["stations"][0]["status"], "STALE");
    assert_eq!(last["state"]["stations"][0]["healthy"], false);
    // 20 bins of 50 ms in 1 s; the last still open, so 19 sent.
    let bins: Vec<f64> = events
        .iter()
        .skip(1)
        .flat_map(|(_, v)| v[0]["points"].as_array().unwrap().clone())
        .map(|p| p["t"].as_f64().unwrap())
        .collect();
    assert_eq!(bins.len(), 19, "{bins:?}");
    assert!((bins[18] - 0.9).abs() < 1e-9);
    let changes: Vec<String> = events
        .iter()
        .flat_map(|(_, v)| v[0]["changes"].as_array().unwrap().clone())
        .map(|c| c["level"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(changes, ["Clear", "Caution"]);
}

/// The Grafana dashboard in the repository plots only what the service
/// exposes: every `railquake_…` name in its queries is a family of
/// `/metrics` (a histogram's `_bucket` its family's), and every family is
/// plotted somewhere.
#[test]
fn the_grafana_dashboard_names_only_exposed_metrics() {
    let (srv, t) = server(None);
    t.beat(&ServiceStats::default());
    t.observe(observation(0.0, 0, false));
    std::thread::sleep(Duration::from_millis(300));
    let (_, m) = get(srv.addr(), "/metrics");
    let families: std::collections::BTreeSet<&str> = m
        .lines()
        .filter_map(|l| l.strip_prefix("# TYPE "))
        .filter_map(|l| l.split(' ').next())
        .collect();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/grafana/railquake.json"
    );
    let dashboard: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut plotted = std::collections::BTreeSet::new();
    for panel in dashboard["panels"].as_array().unwrap() {
        for target in panel["targets"].as_array().unwrap() {
            let expr = target["expr"].as_str().unwrap();
            let mut rest = expr;
            while let Some(at) = rest.find("railquake_") {
                let name: String = rest[at..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                rest = &rest[at + name.len()..];
                let family = name.strip_suffix("_bucket").unwrap_or(&name).to_string();
                assert!(
                    families.contains(family.as_str()),
                    "{expr}: {family} is not exposed"
                );
                plotted.insert(family);
            }
        }
    }
    let unplotted: Vec<_> = families.iter().filter(|f| !plotted.contains(**f)).collect();
    assert!(
        unplotted.is_empty(),
        "exposed, never plotted: {unplotted:?}"
    );
}

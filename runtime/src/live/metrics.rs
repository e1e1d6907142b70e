//! The service's metrics in Prometheus' text exposition format (version
//! 0.0.4): `# HELP` and `# TYPE` before each family, counters ending in
//! `_total`, histograms as cumulative `_bucket{le=…}` with `_sum` and
//! `_count`, label values escaped (`\\`, `\"`, `\n`). docs/operations.md lists
//! every family; `config/grafana/railquake.json` plots them.

use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use railquake_core::advisory::Level;

use super::board::{Board, BridgeState};
use super::telemetry::{Histogram, Telemetry, BUCKETS_S};

/// The page server's own counts.
#[derive(Debug, Default)]
pub struct PageCounters {
    /// Event-stream clients connected now.
    pub clients: AtomicU64,
    /// Updates a client's full queue had no room for (a slow page).
    pub dropped: AtomicU64,
    /// Requests refused: 400, 401, 404, 405, and 503 for a page beyond
    /// the limit.
    pub refused: AtomicU64,
}

/// A label value escaped for the exposition format.
fn escaped(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

/// The exposition writer: families in order, each introduced once.
struct Exposition(String);

impl Exposition {
    fn family(&mut self, name: &str, kind: &str, help: &str) {
        let _ = writeln!(self.0, "# HELP {name} {help}\n# TYPE {name} {kind}");
    }

    fn sample(&mut self, name: &str, labels: &[(&str, &str)], value: f64) {
        self.0.push_str(name);
        if !labels.is_empty() {
            self.0.push('{');
            for (i, (k, v)) in labels.iter().enumerate() {
                if i > 0 {
                    self.0.push(',');
                }
                let _ = write!(self.0, "{k}=\"{}\"", escaped(v));
            }
            self.0.push('}');
        }
        // The format's own spellings of the non-finite values.
        let _ = if value.is_nan() {
            writeln!(self.0, " NaN")
        } else if value.is_infinite() {
            writeln!(self.0, " {}Inf", if value > 0.0 { "+" } else { "-" })
        } else {
            writeln!(self.0, " {value}")
        };
    }

    fn counter(&mut self, name: &str, help: &str, v: &AtomicU64) {
        self.family(name, "counter", help);
        self.sample(name, &[], v.load(Relaxed) as f64);
    }

    fn histogram(&mut self, name: &str, help: &str, h: &Histogram) {
        self.family(name, "histogram", help);
        let (cumulative, count, sum) = h.read();
        for (k, c) in cumulative.iter().enumerate() {
            let le = BUCKETS_S
                .get(k)
                .map_or("+Inf".to_string(), |b| format!("{b}"));
            self.sample(&format!("{name}_bucket"), &[("le", &le)], *c as f64);
        }
        self.sample(&format!("{name}_sum"), &[], sum);
        self.sample(&format!("{name}_count"), &[], count as f64);
    }
}

/// A per-bridge gauge: its name, its help and its value of a bridge's
/// state.
type BridgeGauge = (&'static str, &'static str, fn(&BridgeState) -> f64);

fn level_code(name: &str) -> f64 {
    Level::ALL
        .iter()
        .position(|l| l.name() == name)
        .map_or(f64::NAN, |k| k as f64)
}

/// Every metric, now.
pub fn render(t: &Telemetry, board: &Board, page: &PageCounters) -> String {
    let mut x = Exposition(String::new());
    let c = &t.counters;
    for (name, help, v) in [
        (
            "railquake_ground_packets_total",
            "Ground packets accepted.",
            &c.packets,
        ),
        (
            "railquake_packets_refused_total",
            "Packets refused by validation (ground and train states).",
            &c.invalid,
        ),
        (
            "railquake_sequence_gap_packets_total",
            "Ground packets missing in sequence gaps.",
            &c.gaps,
        ),
        (
            "railquake_out_of_order_packets_total",
            "Duplicate or out-of-order ground packets dropped.",
            &c.out_of_order,
        ),
        (
            "railquake_stale_periods_total",
            "Deadlines missed by the station in use (stale stream).",
            &c.stale,
        ),
        (
            "railquake_advisories_total",
            "Advisories published.",
            &c.advisories,
        ),
        (
            "railquake_publisher_restarts_total",
            "Ground publishers seen to start again.",
            &c.restarts,
        ),
        (
            "railquake_station_reports_total",
            "Station health reports received.",
            &c.station_reports,
        ),
        (
            "railquake_station_fault_reports_total",
            "Station health reports of an unhealthy stream.",
            &c.station_fault_reports,
        ),
        (
            "railquake_station_failovers_total",
            "Switches to a standby station.",
            &c.failovers,
        ),
        (
            "railquake_live_feed_dropped_total",
            "Advisories the operators' board had no room for.",
            &t.feed_dropped,
        ),
        (
            "railquake_page_updates_dropped_total",
            "Page updates dropped for a slow client.",
            &page.dropped,
        ),
        (
            "railquake_http_refused_total",
            "HTTP requests refused: 400, 401, 404, 405, and 503 for a page beyond the limit.",
            &page.refused,
        ),
    ] {
        x.counter(name, help, v);
    }
    x.family(
        "railquake_page_clients",
        "gauge",
        "Operators' pages connected to the event stream.",
    );
    x.sample(
        "railquake_page_clients",
        &[],
        page.clients.load(Relaxed) as f64,
    );
    x.family(
        "railquake_service_heartbeat_age_seconds",
        "gauge",
        "Time since the decision loop last woke (it wakes at least every 100 ms).",
    );
    x.sample(
        "railquake_service_heartbeat_age_seconds",
        &[],
        t.since_beat().unwrap_or(f64::NAN),
    );
    x.histogram(
        "railquake_packet_compute_seconds",
        "Wall time from a ground packet's receipt to its advisory's publication.",
        &t.compute,
    );
    x.histogram("railquake_packet_age_seconds", "Age of a ground packet's last sample when its advisory is published (streams on the UTC clock).", &t.packet_age);

    let per_bridge: [BridgeGauge; 5] = [
        (
            "railquake_advisory_level",
            "Published advisory level (0 Clear, 1 Caution, 2 ServiceBrake, 3 EmergencyBrake).",
            |s| level_code(s.level),
        ),
        (
            "railquake_advisory_degraded",
            "1 when the published advisory is Degraded.",
            |s| f64::from(u8::from(s.health == "Degraded")),
        ),
        (
            "railquake_reactive_level",
            "The engine's own level, before a prediction raises it.",
            |s| level_code(s.reactive),
        ),
        (
            "railquake_predicted_level",
            "The outlook's recommended level while one is in force (NaN otherwise).",
            |s| s.predicted.map_or(f64::NAN, level_code),
        ),
        (
            "railquake_lookahead_members",
            "Members the outlook in force rests on.",
            |s| f64::from(s.members),
        ),
    ];
    for (name, help, value) in per_bridge {
        x.family(name, "gauge", help);
        for (info, state) in board.states() {
            if let Some(s) = state {
                x.sample(name, &[("bridge", &info.name)], value(s));
            }
        }
    }
    for (name, help, peak) in [
        (
            "railquake_indicator_ratio",
            "Indicator at the last step over its limit.",
            false,
        ),
        (
            "railquake_indicator_peak_ratio",
            "Indicator's peak so far over its limit.",
            true,
        ),
    ] {
        x.family(name, "gauge", help);
        for (info, state) in board.states() {
            let Some(s) = state else { continue };
            let values = if peak { &s.peak } else { &s.current };
            for (i, v) in values.iter().enumerate() {
                let limit = info.limits.get(i).copied().unwrap_or(f64::NAN);
                x.sample(
                    name,
                    &[
                        ("bridge", &info.name),
                        ("indicator", info.indicator_names[i]),
                    ],
                    v / limit,
                );
            }
        }
    }
    for (name, help, active) in [
        (
            "railquake_station_healthy",
            "1 when the station sends on time with no health flag.",
            false,
        ),
        (
            "railquake_station_active",
            "1 for the station the bridge's engine is fed from.",
            true,
        ),
    ] {
        x.family(name, "gauge", help);
        for (info, state) in board.states() {
            let Some(s) = state else { continue };
            for st in &s.stations {
                let on = if active { st.active } else { st.healthy };
                x.sample(
                    name,
                    &[("bridge", &info.name), ("station", &st.id.to_string())],
                    f64::from(u8::from(on)),
                );
            }
        }
    }
    // In `PredictionCounters`' order.
    let prediction = [
        ("railquake_forecasts_total", "Forecasts received."),
        ("railquake_forecasts_refused_total", "Forecasts refused."),
        (
            "railquake_lookaheads_launched_total",
            "Look-aheads started.",
        ),
        (
            "railquake_lookahead_outlooks_total",
            "Look-ahead outlooks received.",
        ),
        (
            "railquake_lookaheads_failed_total",
            "Look-aheads that failed.",
        ),
        (
            "railquake_table_answers_total",
            "Forecasts the decision table answered.",
        ),
    ];
    for (k, (name, help)) in prediction.into_iter().enumerate() {
        x.family(name, "counter", help);
        for ((info, _), p) in board.states().zip(&t.prediction) {
            x.sample(name, &[("bridge", &info.name)], p.0[k].load(Relaxed) as f64);
        }
    }
    x.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_values_are_escaped() {
        assert_eq!(escaped("a\"b\\c\nd"), "a\\\"b\\\\c\\nd");
    }

    /// Every sample line is `name{labels} value` with a family declared
    /// before it, and the histograms' buckets are cumulative, ending at
    /// +Inf with the count.
    #[test]
    fn the_exposition_is_well_formed() {
        let (t, _rx) = Telemetry::new(1);
        t.compute.observe_ns(30_000);
        t.compute.observe_ns(3_000_000);
        let board = Board::new(vec![super::super::board::BridgeInfo::new(
            "b\"1",
            10.0,
            20.0,
            [1.0; railquake_core::package::LIMIT_COUNT],
        )]);
        let text = render(&t, &board, &PageCounters::default());
        let mut declared = std::collections::HashSet::new();
        for line in text.lines() {
            if let Some(rest) = line.strip_prefix("# TYPE ") {
                declared.insert(rest.split(' ').next().unwrap().to_string());
                continue;
            }
            if line.starts_with("# HELP ") {
                continue;
            }
            let name = line.split(['{', ' ']).next().unwrap();
            let family = ["_bucket", "_sum", "_count"]
                .iter()
                .find_map(|s| name.strip_suffix(s).filter(|f| declared.contains(*f)))
                .unwrap_or(name);
            assert!(declared.contains(family), "{line}: no family declared");
            let value = line.rsplit(' ').next().unwrap();
            assert!(
                value.parse::<f64>().is_ok() || ["NaN", "+Inf", "-Inf"].contains(&value),
                "{line}"
            );
        }
        assert!(text.contains("railquake_packet_compute_seconds_bucket{le=\"0.00002\"} 0\n"));
        assert!(text.contains("railquake_packet_compute_seconds_bucket{le=\"0.00005\"} 1\n"));
        assert!(text.contains("railquake_packet_compute_seconds_bucket{le=\"+Inf\"} 2\n"));
        assert!(text.contains("railquake_packet_compute_seconds_count 2\n"));
    }
}

//! A campaign's summary from its rows: the fraction of cases above each
//! limit against PGA (fragility-style), the lead time of the physics
//! advisory over the legacy triggers, and where the two disagree.
//!
//! Definitions. The physics advisory *stops* a train when it reaches
//! ServiceBrake (an indicator above 75 % of its limit) and finds it *safe*
//! otherwise (Clear or Caution). A legacy trigger stops it when it fires
//! (PGA ≥ 40 gal, SI ≥ 18 cm/s, computed online from the same samples).
//! Lead time = t(legacy trigger) − t(physics ServiceBrake): positive when
//! the physics asks for braking first; defined when both happen.

use std::collections::BTreeMap;

use railquake_core::advisory::Level;
use railquake_core::package::{Limits, LIMIT_NAMES};
use serde_json::{json, Value};

use crate::rows::CaseRow;

/// Names of the legacy triggers, in the rows' order.
pub const LEGACY: [&str; 2] = ["PGA 40 gal", "SI 18 cm/s"];

/// Exact key of a float level (PGA, speed) for grouping.
pub fn key(v: f64) -> i64 {
    (v * 1e6).round() as i64
}

/// Rows grouped by one float field, in increasing order.
pub fn grouped<'r>(
    rows: impl IntoIterator<Item = &'r CaseRow>,
    by: impl Fn(&CaseRow) -> f64,
) -> Vec<(f64, Vec<&'r CaseRow>)> {
    let mut m: BTreeMap<i64, (f64, Vec<&CaseRow>)> = BTreeMap::new();
    for r in rows {
        m.entry(key(by(r))).or_insert((by(r), Vec::new())).1.push(r);
    }
    m.into_values().collect()
}

pub fn fraction(rows: &[&CaseRow], pred: impl Fn(&CaseRow) -> bool) -> f64 {
    if rows.is_empty() {
        return 0.0;
    }
    rows.iter().filter(|r| pred(r)).count() as f64 / rows.len() as f64
}

/// The 2 × 2 table of one legacy trigger against the physics advisory.
pub fn agreement(rows: &[&CaseRow], trigger: usize) -> Value {
    let count = |legacy: bool, physics: bool| {
        rows.iter()
            .filter(|r| {
                r.legacy_trigger_s[trigger].is_some() == legacy && r.physics_stops() == physics
            })
            .count()
    };
    json!({
        "both_stop": count(true, true),
        "legacy_stops_model_safe": count(true, false),
        "model_stops_legacy_silent": count(false, true),
        "neither": count(false, false),
    })
}

/// Lead times of the physics braking over legacy trigger `trigger` \[s\].
pub fn lead_times(rows: &[&CaseRow], trigger: usize) -> Vec<(f64, f64)> {
    rows.iter()
        .filter_map(|r| Some((r.pga_g, r.lead_time_s(trigger)?)))
        .collect()
}

pub fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// summary.json's body.
pub fn summarise(rows: &[CaseRow], limits: &Limits) -> Value {
    let values = limits.all_values();
    let all: Vec<&CaseRow> = rows.iter().collect();
    let by_pga = grouped(rows, |r| r.pga_g);
    let fragility: Vec<Value> = by_pga
        .iter()
        .map(|(pga, rs)| {
            let exceed: serde_json::Map<String, Value> = LIMIT_NAMES
                .iter()
                .enumerate()
                .map(|(k, n)| ((*n).to_string(), json!(fraction(rs, |r| r.peaks[k] > values[k]))))
                .collect();
            let by_speed: Vec<Value> = grouped(rs.iter().copied(), |r| r.speed_kmh)
                .iter()
                .map(|(v, s)| json!({"speed_kmh": v, "cases": s.len(), "physics_stops": fraction(s, CaseRow::physics_stops)}))
                .collect();
            json!({
                "pga_g": pga,
                "cases": rs.len(),
                "exceeds_limit": exceed,
                "physics_stops": fraction(rs, CaseRow::physics_stops),
                "emergency_brake": fraction(rs, |r| r.max_advisory == Level::EmergencyBrake),
                "legacy_pga_fires": fraction(rs, |r| r.legacy_trigger_s[0].is_some()),
                "legacy_si_fires": fraction(rs, |r| r.legacy_trigger_s[1].is_some()),
                "by_speed": by_speed,
            })
        })
        .collect();
    let disagreements: Vec<Value> = LEGACY
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let per_pga: Vec<Value> = by_pga
                .iter()
                .map(|(pga, rs)| json!({"pga_g": pga, "table": agreement(rs, j)}))
                .collect();
            json!({"trigger": name, "all": agreement(&all, j), "by_pga": per_pga})
        })
        .collect();
    let leads: Vec<Value> = LEGACY
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let l: Vec<f64> = lead_times(&all, j).into_iter().map(|(_, d)| d).collect();
            json!({
                "trigger": name,
                "cases": l.len(),
                "median_s": median(l.clone()),
                "physics_first": l.iter().filter(|d| **d > 0.0).count(),
                "legacy_first": l.iter().filter(|d| **d < 0.0).count(),
            })
        })
        .collect();
    let levels: serde_json::Map<String, Value> = Level::ALL
        .iter()
        .map(|l| {
            (
                l.name().to_string(),
                json!(rows.iter().filter(|r| r.max_advisory == *l).count()),
            )
        })
        .collect();
    let limit_map: serde_json::Map<String, Value> = LIMIT_NAMES
        .iter()
        .zip(values)
        .map(|(n, v)| ((*n).to_string(), json!(v)))
        .collect();
    json!({
        "cases": rows.len(),
        "limits": limit_map,
        "decided_on": limits.decide_on.name(),
        "max_advisory_counts": levels,
        "fragility": fragility,
        "lead_time": leads,
        "disagreements": disagreements,
        "definitions": {
            "physics_stops": "max advisory ServiceBrake or EmergencyBrake",
            "lead_time_s": "legacy trigger time minus the physics ServiceBrake time (positive: physics first)",
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(pga_g: f64, level: Level, brake_s: Option<f64>, legacy: [Option<f64>; 2]) -> CaseRow {
        CaseRow {
            case: 0,
            record: "r".into(),
            across: "h1".into(),
            speed_kmh: 300.0,
            pga_g,
            peaks: [0.9, 0.1, 0.1, 0.1, 0.1, 0.1, 0.9, 0.1, 0.1, 0.1, 0.1],
            contact_loss_events: 0,
            max_advisory: level,
            first_level_s: [brake_s, brake_s, None],
            legacy_trigger_s: legacy,
            legacy_values: [0.0, 0.0],
            entry_time_s: 0.0,
            wall_s: 0.0,
        }
    }

    /// The 2 × 2 tables and lead times follow the module's definitions.
    #[test]
    fn disagreements_and_lead_times_follow_the_definitions() {
        let rows = [
            // Legacy PGA fires, physics safe (Caution only).
            row(0.1, Level::Caution, None, [Some(5.0), None]),
            // Both stop; physics 1.5 s before the PGA trigger, after SI's.
            row(0.2, Level::ServiceBrake, Some(4.0), [Some(5.5), Some(3.0)]),
            // Physics stops, both legacy silent.
            row(0.2, Level::EmergencyBrake, Some(6.0), [None, None]),
        ];
        let s = summarise(&rows, &Limits::DEFAULT);
        let pga = &s["disagreements"][0]["all"];
        assert_eq!(pga["legacy_stops_model_safe"], 1);
        assert_eq!(pga["both_stop"], 1);
        assert_eq!(pga["model_stops_legacy_silent"], 1);
        assert_eq!(pga["neither"], 0);
        let si = &s["disagreements"][1]["all"];
        assert_eq!(si["neither"], 1);
        assert_eq!(s["lead_time"][0]["median_s"], 1.5);
        assert_eq!(s["lead_time"][1]["median_s"], -1.0);
        // D and (Y/Q)2m 0.9 > 0.8 in every case: the fragility curve is 1
        // at both PGA.
        for f in s["fragility"].as_array().unwrap() {
            assert_eq!(f["exceeds_limit"]["derailment_factor"], 1.0);
            assert_eq!(f["exceeds_limit"]["derailment_2m"], 1.0);
        }
    }
}

//! A campaign's summary printed and plotted; the summary itself is
//! `railquake_eval::campaign_summary`'s.

use std::path::Path;

use serde_json::Value;

use crate::plot::{Figure, Mark, Panel, Series, PALETTE};
use railquake_core::package::{Limits, LIMIT_NAMES};
pub use railquake_eval::campaign_summary::summarise;
use railquake_eval::campaign_summary::{fraction, grouped, key, LEGACY};
use railquake_eval::rows::CaseRow;

/// Prints the disagreement table.
pub fn print_table(summary: &Value) {
    println!(
        "{:<12} {:>7}  {:>10} {:>24} {:>26} {:>8}",
        "legacy",
        "PGA g",
        "both stop",
        "legacy stops, model safe",
        "model stops, legacy silent",
        "neither"
    );
    for d in summary["disagreements"].as_array().into_iter().flatten() {
        let name = d["trigger"].as_str().unwrap_or("");
        let line = |pga: &str, t: &Value| {
            let n = |k: &str| t[k].as_u64().unwrap_or(0);
            println!(
                "{:<12} {:>7}  {:>10} {:>24} {:>26} {:>8}",
                name,
                pga,
                n("both_stop"),
                n("legacy_stops_model_safe"),
                n("model_stops_legacy_silent"),
                n("neither")
            );
        };
        for p in d["by_pga"].as_array().into_iter().flatten() {
            line(
                &format!("{}", p["pga_g"].as_f64().unwrap_or(f64::NAN)),
                &p["table"],
            );
        }
        line("all", &d["all"]);
    }
    for l in summary["lead_time"].as_array().into_iter().flatten() {
        println!(
            "lead time over {} (cases where both stop): {} cases, median {} s, physics first in {}, legacy first in {}",
            l["trigger"].as_str().unwrap_or(""),
            l["cases"].as_u64().unwrap_or(0),
            l["median_s"].as_f64().map_or("-".into(), |m| format!("{m:.2}")),
            l["physics_first"].as_u64().unwrap_or(0),
            l["legacy_first"].as_u64().unwrap_or(0)
        );
    }
}

/// fragility.png: the fraction above each limit, and the fraction stopped
/// per speed and by the legacy triggers, against PGA.
pub fn plot_fragility(rows: &[CaseRow], limits: &Limits, path: &Path) -> anyhow::Result<()> {
    let values = limits.all_values();
    let by_pga = grouped(rows, |r| r.pga_g);
    let curve = |pred: &dyn Fn(&CaseRow) -> bool| -> Vec<(f64, f64)> {
        by_pga
            .iter()
            .map(|(p, rs)| (*p, fraction(rs, pred)))
            .collect()
    };
    let mut exceed = Vec::new();
    // The deciding form's safety indicators and the car body's comfort.
    for (c, &k) in limits.safety_indices().iter().chain(&[4, 5]).enumerate() {
        exceed.push(Series::new(
            &format!("{} > {}", LIMIT_NAMES[k], values[k]),
            curve(&|r| r.peaks[k] > values[k]),
            PALETTE[c % PALETTE.len()],
            Mark::Line,
        ));
    }
    let mut stops = Vec::new();
    for (i, (v, at_speed)) in grouped(rows, |r| r.speed_kmh).iter().enumerate() {
        let points = grouped(at_speed.iter().copied(), |r| r.pga_g)
            .iter()
            .map(|(p, rs)| (*p, fraction(rs, CaseRow::physics_stops)))
            .collect();
        stops.push(Series::new(
            &format!("physics, {v} km/h"),
            points,
            PALETTE[i % PALETTE.len()],
            Mark::Line,
        ));
    }
    for (j, name) in LEGACY.iter().enumerate() {
        stops.push(Series::new(
            &format!("legacy {name}"),
            curve(&|r| r.legacy_trigger_s[j].is_some()),
            PALETTE[(4 + j) % PALETTE.len()],
            // Dots: they stay visible where a physics curve runs at 1 too.
            Mark::Dots,
        ));
    }
    Figure::new(vec![
        Panel {
            title: "Fraction of cases above each limit".into(),
            x_label: "PGA [g]".into(),
            y_label: "fraction of cases".into(),
            series: exceed,
            y_range: Some((0.0, 1.0)),
            ..Panel::default()
        },
        Panel {
            title: "Fraction of cases stopped (physics: ServiceBrake or above)".into(),
            x_label: "PGA [g]".into(),
            y_label: "fraction of cases".into(),
            series: stops,
            y_range: Some((0.0, 1.0)),
            ..Panel::default()
        },
    ])
    .save(path)
}

/// lead_times.png: lead time of the physics braking over each legacy
/// trigger, per case, against PGA (speeds side by side).
pub fn plot_lead_times(rows: &[CaseRow], path: &Path) -> anyhow::Result<()> {
    let speeds = grouped(rows, |r| r.speed_kmh);
    let mut series = Vec::new();
    for (j, name) in LEGACY.iter().enumerate() {
        let points: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|r| {
                let lead = r.lead_time_s(j)?;
                let slot = speeds
                    .iter()
                    .position(|(v, _)| key(*v) == key(r.speed_kmh))?;
                // Spread the speeds ±0.01 g around each PGA so they stay apart.
                let offset = 0.01 * (slot as f64 - 0.5 * (speeds.len() - 1) as f64);
                Some((r.pga_g + offset + 0.004 * j as f64, lead))
            })
            .collect();
        series.push(Series::new(
            &format!("over {name}"),
            points,
            PALETTE[j],
            Mark::Dots,
        ));
    }
    let zero: Vec<(f64, f64)> = grouped(rows, |r| r.pga_g)
        .iter()
        .map(|(p, _)| (*p, 0.0))
        .collect();
    series.push(Series::new("0 (same time)", zero, PALETTE[5], Mark::Dashed));
    Figure::new(vec![Panel {
        title: "Lead time of the physics braking advisory (positive: before the legacy trigger)"
            .into(),
        x_label: "PGA [g] (speeds side by side)".into(),
        y_label: "lead time [s]".into(),
        series,
        ..Panel::default()
    }])
    .save(path)
}

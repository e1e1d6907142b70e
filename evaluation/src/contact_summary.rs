//! The contact's part of `simulate`'s and `verify`'s summaries: which
//! contact ran, its detachments and recontacts, derailment, wheel lift and
//! the L/V criteria (docs/contact-references.md); and the contact file a
//! case runs on.

use std::path::Path;

use anyhow::Context;
use railquake_rom::contact::spec::ContactSpec;
use railquake_rom::full::contact_report::ContactReport;
use serde_json::{json, Value};

/// The name of the contact file in messages.
pub fn contact_file(path: Option<&Path>) -> String {
    path.map_or_else(
        || "reduced-models/models/contact/default.toml".to_string(),
        |p| p.display().to_string(),
    )
}

/// The contact file: `path`'s, or the bundled one.
pub fn contact_spec(path: Option<&Path>) -> anyhow::Result<ContactSpec> {
    match path {
        None => Ok(ContactSpec::bundled()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            Ok(ContactSpec::from_toml(&text, &p.display().to_string())?)
        }
    }
}

/// Adds the contact fields to `summary`: with `report` those of the
/// nonlinear contact, without it those of linked wheelsets (no events, no
/// derailment the model could show, no lift).
pub fn add_fields(summary: &mut Value, report: Option<&ContactReport>) {
    let Some(r) = report else {
        summary["contact"] = json!("linked");
        summary["contact_events"] = json!([]);
        summary["derailed"] = json!(false);
        summary["peak_wheel_lift_m"] = Value::Null;
        return;
    };
    let events: Vec<Value> = r
        .events
        .iter()
        .map(|e| {
            json!({
                "t_s": e.t, "car": e.car, "wheelset": e.wheelset, "side": e.side.name(),
                "kind": match e.kind {
                    railquake_rom::full::contact_vehicles::EventKind::Detach => "detach",
                    railquake_rom::full::contact_vehicles::EventKind::Recontact => "recontact",
                },
                "duration_s": e.duration,
            })
        })
        .collect();
    summary["contact"] = json!("nonlinear");
    summary["contact_events"] = json!(events);
    summary["contact_events_total"] = json!(r.events_total);
    summary["derailed"] = json!(r.derailed());
    summary["derailment"] = match r.derailment {
        Some(d) => json!({
            "t_s": d.t, "car": d.car, "wheelset": d.wheelset, "side": d.side.name(),
            "mode": d.mode.name(),
        }),
        None => Value::Null,
    };
    summary["peak_wheel_lift_m"] = json!(r.peak_wheel_lift);
    summary["peak_lateral_shift_m"] = json!(r.peak_lateral_shift);
    summary["peak_normal_force_n"] = json!(r.peak_normal_force);
    summary["nadal"] = json!({"limit": r.nadal_limit, "peak_lv": r.peak_lv});
    summary["jnr"] = json!({
        "violated": r.jnr.first_violation.is_some(),
        "peak_index": summary["standard"]["jnr_index"],
        "first_violation": r.jnr.first_violation.map(|(t, car, wheelset)| json!({
            "t_s": t, "car": car, "wheelset": wheelset,
        })),
    });
}

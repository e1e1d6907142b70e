//! The linear reduced model (the core engine, its wheelsets linked to the
//! rails) and the core engine on nonlinear contact against the full-order
//! model on free wheelsets and nonlinear contact (docs/verification.md):
//! the core on contact against the full model is the model reduction's
//! error alone, like with like; per case the peaks of every indicator,
//! instantaneous and standard form (docs/indicators.md); per indicator,
//! record and speed the PGA up to which the two agree within 10 % and, where
//! they part, on which side the linear model is; per record and speed the
//! linear model's U at the nonlinear model's first wheel lift.

use railquake_rom::full::contact_report::ContactReport;
use serde_json::{json, Value};

use crate::contact_summary;
use crate::scenario::{Outcome, STANDARD_NAMES};
use crate::tolerance::{indicator_agrees, relative};
use crate::verify::{peak_values, Case, Records, PEAK_NAMES};

/// One case's results.
pub struct CaseResult {
    /// On the linear reduced model (the core engine).
    pub linear: Outcome,
    /// On the core engine with the package's nonlinear contact.
    pub core_contact: Outcome,
    /// On the full model with nonlinear contact.
    pub nonlinear: Outcome,
    /// The nonlinear model's contact events.
    pub contact: ContactReport,
}

/// One case's comparison.
pub fn case_report(case: &Case, record: &str, res: &CaseResult) -> Value {
    let (l, n) = (compared(&res.linear), compared(&res.nonlinear));
    let c = compared(&res.core_contact);
    let mut peaks = serde_json::Map::new();
    for (k, (name, form)) in compared_names().into_iter().enumerate() {
        peaks.insert(
            name.into(),
            json!({"form": form, "linear": l[k], "core_contact": c[k], "nonlinear": n[k],
                   "relative": relative(l[k], n[k]), "agree": indicator_agrees(l[k], n[k]).0,
                   "core_contact_relative": relative(c[k], n[k])}),
        );
    }
    let core = &res.core_contact.peaks.contact;
    // The JNR verdict takes its peak index from the case's standard forms.
    let mut contact = json!({"standard": {"jnr_index": res.nonlinear.peaks.standard.jnr.value}});
    contact_summary::add_fields(&mut contact, Some(&res.contact));
    let first_detach = res
        .contact
        .events
        .iter()
        .map(|e| e.t)
        .fold(f64::INFINITY, f64::min);
    json!({
        "record": record,
        "speed_kmh": case.speed_kmh,
        "pga_g": case.pga_g,
        "peaks": peaks,
        "max_advisory": {"linear": res.linear.max_level().name(),
                         "core_contact": res.core_contact.max_level().name(),
                         "nonlinear": res.nonlinear.max_level().name()},
        "core_contact": {
            "derailed": core.derailment.is_some(),
            "derailment": core.derailment.map(|d| json!({"t_s": d.t, "car": d.car, "wheelset": d.wheelset,
                                                         "side": d.side, "mode": d.mode.name()})),
            "peak_wheel_lift_m": core.wheel_lift.value,
            "peak_flange_climb_m": core.flange_climb.value,
            "detachments": core.detachments,
            "flange_contacts": core.flange_contacts,
            "first_detach_s": core.first_detachment.map(|e| e.t),
        },
        "wheel_lift": res.contact.peak_wheel_lift > 0.0,
        "first_detach_s": first_detach.is_finite().then_some(first_detach),
        // The core's first detachment after the full model's [ms] (both
        // timed by the interference's zero crossing within a sub-step).
        "first_detach_core_minus_full_ms": core
            .first_detachment
            .filter(|_| first_detach.is_finite())
            .map(|e| 1e3 * (e.t - first_detach)),
        "contact": {
            "derailed": contact["derailed"], "derailment": contact["derailment"],
            "peak_wheel_lift_m": contact["peak_wheel_lift_m"],
            "peak_lateral_shift_m": contact["peak_lateral_shift_m"],
            "peak_normal_force_n": contact["peak_normal_force_n"],
            "contact_events_total": contact["contact_events_total"],
            "nadal": contact["nadal"], "jnr": contact["jnr"],
        },
        "wall_time_s": {"linear": res.linear.wall, "core_contact": res.core_contact.wall,
                        "nonlinear": res.nonlinear.wall},
    })
}

/// Per indicator: the PGA levels at which every case agrees, and the lowest
/// at which one parts.
pub fn agreement(done: &[(&Case, CaseResult)]) -> Value {
    let mut out = serde_json::Map::new();
    for (k, name) in PEAK_NAMES.iter().enumerate() {
        let parts = done
            .iter()
            .filter(|(_, r)| {
                let (l, n) = (peak_values(&r.linear)[k], peak_values(&r.nonlinear)[k]);
                !indicator_agrees(l, n).0
            })
            .map(|(c, _)| c.pga_g)
            .fold(f64::INFINITY, f64::min);
        let agreeing = done
            .iter()
            .filter(|(c, _)| c.pga_g < parts)
            .map(|(c, _)| c.pga_g)
            .fold(f64::NEG_INFINITY, f64::max);
        out.insert(
            (*name).into(),
            json!({
                "all_agree_up_to_pga_g": agreeing.is_finite().then_some(agreeing),
                "first_parts_at_pga_g": parts.is_finite().then_some(parts),
            }),
        );
    }
    Value::Object(out)
}

/// How far apart the two models may be and still agree in the parting
/// analysis: 10 % of the nonlinear (reference) peak.
pub const AGREE_WITHIN: f64 = 0.10;

/// Every indicator compared, instantaneous then standard: (name, form).
pub fn compared_names() -> Vec<(&'static str, &'static str)> {
    PEAK_NAMES
        .iter()
        .map(|n| (*n, "instantaneous"))
        .chain(STANDARD_NAMES.iter().map(|n| (*n, "standard")))
        .collect()
}

/// A case's peaks of every compared indicator (the order of
/// [`compared_names`]).
pub fn compared(o: &Outcome) -> Vec<f64> {
    peak_values(o)
        .into_iter()
        .chain(o.peaks.standard.values())
        .collect()
}

/// Per indicator and per record and speed: the PGA up to which the linear
/// model is within 10 % of the nonlinear one, the PGA at which it first is
/// not, and which side it is then on; the PGA up to which it is not below
/// the nonlinear one by more than 10 % (conservative, or within 10 %) and
/// the first at which it is; and over the groups, the lowest parting PGA,
/// how many groups part on each side, and the lowest PGA at which the
/// linear model reads low.
pub fn parting(done: &[(&Case, CaseResult)], records: &Records) -> Value {
    let mut out = serde_json::Map::new();
    for (k, (name, form)) in compared_names().into_iter().enumerate() {
        let mut groups = Vec::new();
        let (mut higher, mut lower, mut lowest) = (0, 0, f64::INFINITY);
        let mut lowest_low = f64::INFINITY;
        for (record, speed) in record_speeds(done) {
            let mut rows: Vec<&(&Case, CaseResult)> = done
                .iter()
                .filter(|(c, _)| c.record == record && c.speed_kmh == speed)
                .collect();
            rows.sort_by(|a, b| a.0.pga_g.total_cmp(&b.0.pga_g));
            let pair = |r: &CaseResult| (compared(&r.linear)[k], compared(&r.nonlinear)[k]);
            let apart = |(l, n): (f64, f64)| (l - n).abs() > AGREE_WITHIN * n.abs();
            let first = rows.iter().position(|(_, r)| apart(pair(r)));
            let agree_to = match first {
                Some(0) => None,
                Some(i) => Some(rows[i - 1].0.pga_g),
                None => rows.last().map(|r| r.0.pga_g),
            };
            let side = first.map(|i| {
                let (l, n) = pair(&rows[i].1);
                if l > n {
                    higher += 1;
                    "linear higher (conservative)"
                } else {
                    lower += 1;
                    "linear lower (not conservative)"
                }
            });
            if let Some(i) = first {
                lowest = lowest.min(rows[i].0.pga_g);
            }
            let reads_low = |(l, n): (f64, f64)| l < (1.0 - AGREE_WITHIN) * n;
            let low = rows.iter().position(|(_, r)| reads_low(pair(r)));
            let safe_to = match low {
                Some(0) => None,
                Some(i) => Some(rows[i - 1].0.pga_g),
                None => rows.last().map(|r| r.0.pga_g),
            };
            if let Some(i) = low {
                lowest_low = lowest_low.min(rows[i].0.pga_g);
            }
            groups.push(json!({
                "record": records[record].0,
                "speed_kmh": speed,
                "agree_up_to_pga_g": agree_to,
                "part_at_pga_g": first.map(|i| rows[i].0.pga_g),
                "then": side,
                "at_parting": first.map(|i| {
                    let (l, n) = pair(&rows[i].1);
                    json!({"linear": l, "nonlinear": n})
                }),
                "not_below_up_to_pga_g": safe_to,
                "below_from_pga_g": low.map(|i| rows[i].0.pga_g),
            }));
        }
        out.insert(
            name.into(),
            json!({
                "form": form,
                "agree_within": AGREE_WITHIN,
                "lowest_parting_pga_g": lowest.is_finite().then_some(lowest),
                "groups_parting_linear_higher": higher,
                "groups_parting_linear_lower": lower,
                "lowest_pga_linear_below_g": lowest_low.is_finite().then_some(lowest_low),
                "groups": groups,
            }),
        );
    }
    Value::Object(out)
}

/// The (record, speed) pairs of the cases, in the cases' order.
pub fn record_speeds(done: &[(&Case, CaseResult)]) -> Vec<(usize, f64)> {
    let mut groups: Vec<(usize, f64)> = Vec::new();
    for (c, _) in done {
        if !groups.contains(&(c.record, c.speed_kmh)) {
            groups.push((c.record, c.speed_kmh));
        }
    }
    groups
}

/// Per record and speed: the lowest PGA at which the nonlinear model lifts
/// a wheel, the linear model's U there and at the PGA below it.
pub fn lift_onsets(done: &[(&Case, CaseResult)], records: &Records, u_limit: f64) -> Vec<Value> {
    record_speeds(done)
        .into_iter()
        .map(|(record, speed)| {
            let mut rows: Vec<&(&Case, CaseResult)> = done
                .iter()
                .filter(|(c, _)| c.record == record && c.speed_kmh == speed)
                .collect();
            rows.sort_by(|a, b| a.0.pga_g.total_cmp(&b.0.pga_g));
            let u = |r: &CaseResult| r.linear.peaks.unloading.value;
            let first = rows
                .iter()
                .position(|(_, r)| r.contact.peak_wheel_lift > 0.0);
            let at = first.map(|i| (rows[i].0.pga_g, u(&rows[i].1)));
            let below = first.and_then(|i| i.checked_sub(1)).map(|i| u(&rows[i].1));
            json!({
                "record": records[record].0,
                "speed_kmh": speed,
                "first_lift_pga_g": at.map(|a| a.0),
                "linear_u_at_first_lift": at.map(|a| a.1),
                "linear_u_at_pga_below": below,
                "linear_u_over_limit_at_first_lift": at.map(|a| a.1 / u_limit),
            })
        })
        .collect()
}

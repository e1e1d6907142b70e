//! `railquake inspect MODEL.rqmp [--json]`: a package's summary.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use railquake_core::package::format::VehicleBlock;
use railquake_core::package::ModelPackage;
use serde_json::{json, Value};

/// The summary of a validated package as JSON.
pub fn summary(p: &ModelPackage<'_>) -> Value {
    let prov = p.provenance();
    let sha = prov.source_sha256.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    });
    let modes: Vec<Value> = (0..p.mode_count())
        .filter_map(|n| p.mode(n).map(|m| (n, m)))
        .map(|(n, m)| {
            json!({"n": n + 1, "freq_hz": m.omega / (2.0 * std::f64::consts::PI), "damping_ratio": m.zeta,
                   "dominant": m.dominant.name(),
                   "participation": {"x": m.participation[0], "y": m.participation[1], "z": m.participation[2]},
                   "effective_mass_ratio": {"x": m.effective_mass_ratio[0], "y": m.effective_mass_ratio[1],
                                            "z": m.effective_mass_ratio[2]}})
        })
        .collect();
    let segments: Vec<Value> = (0..p.segment_count())
        .filter_map(|k| p.segment(k))
        .map(|s| json!({"s_start": s.s_start, "s_end": s.s_end(), "spacing": s.spacing, "stations": s.count}))
        .collect();
    let observe: Vec<Value> = (0..p.observe_count())
        .filter_map(|i| p.observe_point(i))
        .map(|(name, s)| json!({"name": name, "s": s}))
        .collect();
    let vehicles: Vec<Value> = (0..p.vehicle_count())
        .filter_map(|i| p.vehicle(i))
        .map(|v| {
            let l = v.layout();
            let loads: Vec<f64> = (0..l.nt).filter_map(|t| v.entry(VehicleBlock::StaticLoads, t, 1)).collect();
            json!({"name": v.name(), "free_dofs": l.nf, "track_bodies": l.nt, "output_points": l.np,
                   "length_m": v.length(), "mass_kg": v.total_mass(), "wheel_radius_m": v.wheel_radius(),
                   "static_vertical_loads_n": loads})
        })
        .collect();
    json!({
        "bytes": p.as_bytes().len(),
        "contact": contact_summary(p),
        "provenance": {"bridge": prov.bridge, "builder": prov.builder, "source_sha256": sha, "dt": prov.dt,
                       "rail_height_m": prov.rail_height},
        "modes": modes,
        "track": {"length_m": p.track_length(), "stations": p.station_count(), "segments": segments},
        "observe": observe,
        "limits": super::limits::to_json(&p.limits()),
        "vehicles": vehicles,
    })
}

/// The contact section's summary (`null` for linked wheelsets only).
fn contact_summary(p: &ModelPackage<'_>) -> Value {
    let Some(c) = p.contact() else {
        return Value::Null;
    };
    let k = c.constants();
    let tables: Vec<Value> = (0..c.table_count())
        .filter_map(|i| c.table(i))
        .map(|t| {
            let h = t.header();
            let (first, last) = h.reach();
            json!({"tape_radius_m": h.tape_radius, "centre_rolling_radius_m": h.centre_radius,
                   "rows": h.rows, "row_step_m": h.step, "reach_m": [first, last],
                   "climb_shift_m": h.climb_shift, "flange_height_m": h.flange_height,
                   "bytes": t.as_bytes().len()})
        })
        .collect();
    let track = c.track().map(|t| {
        json!({"rail_mass_kg": [t.rail_mass.0, t.rail_mass.1],
               "lateral_stiffness_n_per_m": t.lateral.0, "lateral_damping_n_s_per_m": t.lateral.1,
               "vertical_stiffness_n_per_m": t.vertical.0, "vertical_damping_n_s_per_m": t.vertical.1,
               "bending_lengths_m": [t.bending_lengths.0, t.bending_lengths.1]})
    });
    json!({"shear_modulus_pa": k.shear, "friction": k.friction, "min_creep_speed_m_s": k.min_creep_speed,
           "yaw_inertia_kg_m2": k.yaw_inertia, "yaw_stiffness_n_m_per_rad": k.yaw_stiffness,
           "yaw_damping_n_m_s_per_rad": k.yaw_damping, "substep_s": k.substep,
           "rail_on_pads": track, "tables": tables,
           "rail_level_shapes_bytes": c.rail_shapes_bytes()})
}

/// Validates a package and prints its summary.
pub fn run(path: &Path, as_json: bool) -> anyhow::Result<()> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let p = ModelPackage::parse(&bytes)
        .map_err(|e| anyhow::anyhow!("{}: rejected: {e}", path.display()))?;
    let s = summary(&p);
    if as_json {
        println!("{}", serde_json::to_string_pretty(&s)?);
        return Ok(());
    }
    let prov = &s["provenance"];
    println!(
        "{}: model package of bridge {}",
        path.display(),
        prov["bridge"].as_str().unwrap_or("")
    );
    println!(
        "  built by {}, dt {} s, source sha256 {}",
        prov["builder"].as_str().unwrap_or(""),
        prov["dt"],
        prov["source_sha256"].as_str().unwrap_or("")
    );
    println!(
        "  track {:.1} m, {} stations in {} segments",
        p.track_length(),
        p.station_count(),
        p.segment_count()
    );
    println!("  {} modes:", p.mode_count());
    for m in s["modes"].as_array().into_iter().flatten() {
        println!(
            "    {:>3} {:>9.4} Hz  zeta {:.4}  {}",
            m["n"],
            m["freq_hz"].as_f64().unwrap_or(0.0),
            m["damping_ratio"].as_f64().unwrap_or(0.0),
            m["dominant"].as_str().unwrap_or("")
        );
    }
    for o in s["observe"].as_array().into_iter().flatten() {
        println!(
            "  observe {} at s = {} m",
            o["name"].as_str().unwrap_or(""),
            o["s"]
        );
    }
    for v in s["vehicles"].as_array().into_iter().flatten() {
        println!(
            "  vehicle {}: {} free DOFs, {} track bodies, {:.0} kg, {} m",
            v["name"].as_str().unwrap_or(""),
            v["free_dofs"],
            v["track_bodies"],
            v["mass_kg"].as_f64().unwrap_or(0.0),
            v["length_m"]
        );
    }
    println!("  limits: {}", s["limits"]);
    print_contact(&s["contact"]);
    Ok(())
}

/// The contact section's lines.
fn print_contact(c: &Value) {
    if c.is_null() {
        println!("  contact: linked wheelsets only (no contact section)");
        return;
    }
    println!(
        "  contact: nonlinear, μ {}, G {:.3e} Pa, sub-step {} s, rail {}",
        c["friction"],
        c["shear_modulus_pa"].as_f64().unwrap_or(0.0),
        c["substep_s"],
        match (
            c["rail_on_pads"].is_null(),
            c["rail_level_shapes_bytes"].as_u64()
        ) {
            (true, _) => "follows the deck".to_string(),
            (false, Some(0) | None) => "on pads".to_string(),
            (false, Some(b)) =>
                format!("on pads, bent between deck and wheel ({b} bytes of rail-level shapes)"),
        }
    );
    for t in c["tables"].as_array().into_iter().flatten() {
        println!(
            "    table for wheel radius {} m: {} rows at {} m over {} m, climb at {:.4} m, {} bytes",
            t["tape_radius_m"],
            t["rows"],
            t["row_step_m"],
            t["reach_m"],
            t["climb_shift_m"].as_f64().unwrap_or(0.0),
            t["bytes"]
        );
    }
}

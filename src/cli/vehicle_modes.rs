//! `railquake vehicle-modes VEHICLE.toml [--json]`.

use std::path::Path;

use railquake_rom::vehicle::modes::rigid_track_modes;
use railquake_rom::vehicle::train::load_vehicle;
use serde_json::json;

/// Prints a vehicle's natural frequencies on rigid track.
pub fn run(vehicle: &Path, as_json: bool) -> anyhow::Result<()> {
    let v = load_vehicle(vehicle)?;
    let modes = rigid_track_modes(&v)?;
    if as_json {
        let list: Vec<_> = modes
            .iter()
            .enumerate()
            .map(|(i, m)| {
                json!({"n": i + 1, "freq_hz": m.freq_hz, "damping_ratio": m.damping_ratio,
                       "dominant": m.dominant, "share": m.share})
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"vehicle": v.spec.name, "free_dofs": v.free.len(), "modes": list})
            )?
        );
        return Ok(());
    }
    println!(
        "{}: {} free DOFs, {:.0} kg, on rigid track",
        v.spec.name,
        v.free.len(),
        v.total_mass()
    );
    println!("{:>4} {:>9} {:>7}  dominant (share)", "n", "f [Hz]", "zeta");
    for (i, m) in modes.iter().enumerate() {
        println!(
            "{:>4} {:>9.4} {:>7.4}  {} ({:.2})",
            i + 1,
            m.freq_hz,
            m.damping_ratio,
            m.dominant,
            m.share
        );
    }
    Ok(())
}

//! `railquake modes BRIDGE.toml [--count N] [--json]`.

use std::path::Path;

use serde_json::json;

/// Prints the lowest `count` modes of a bridge.
pub fn run(bridge: &Path, count: usize, as_json: bool) -> anyhow::Result<()> {
    let model = super::load_bridge(bridge)?;
    let modes = model.modes(count)?;
    if as_json {
        let list: Vec<_> = modes
            .modes
            .iter()
            .enumerate()
            .map(|(i, m)| {
                json!({
                    "n": i + 1,
                    "freq_hz": m.freq_hz(),
                    "damping_ratio": m.damping_ratio,
                    "participation": {"x": m.participation[0], "y": m.participation[1], "z": m.participation[2]},
                    "effective_mass_ratio": {
                        "x": m.effective_mass_ratio[0],
                        "y": m.effective_mass_ratio[1],
                        "z": m.effective_mass_ratio[2],
                    },
                    "dominant": m.dominant.name(),
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({ "modes": list }))?
        );
        return Ok(());
    }
    println!(
        "{}: {} DOFs, total mass {:.1} t ({:.1} t mobile vertically)",
        model.spec.name,
        model.assembled.dofs.count,
        model.frame.total_mass() / 1000.0,
        modes.total_mass[2] / 1000.0
    );
    println!(
        "{:>4} {:>10} {:>8} {:>13} {:>24}",
        "n", "f [Hz]", "zeta", "dominant", "eff. mass x / y / z"
    );
    let mut cumulative = [0.0; 3];
    for (i, m) in modes.modes.iter().enumerate() {
        for (c, e) in cumulative.iter_mut().zip(m.effective_mass_ratio) {
            *c += e;
        }
        println!(
            "{:>4} {:>10.4} {:>8.4} {:>13} {:>7.4} {:>7.4} {:>7.4}",
            i + 1,
            m.freq_hz(),
            m.damping_ratio,
            m.dominant.name(),
            m.effective_mass_ratio[0],
            m.effective_mass_ratio[1],
            m.effective_mass_ratio[2]
        );
    }
    println!(
        "cumulative effective mass: x {:.4}, y {:.4}, z {:.4}",
        cumulative[0], cumulative[1], cumulative[2]
    );
    Ok(())
}

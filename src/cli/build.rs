//! `railquake build BRIDGE.toml --vehicles V.toml... [--modes N]
//! [--irregularity SPECTRUM --seed N] [--hunting]
//! [--contact nonlinear [--contact-model FILE]] -o MODEL.rqmp`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::vehicle::train::load_vehicle;
use railquake_rom::vehicle::{Train, VehicleModel};

use super::basis::BasisArgs;
use super::contact_summary::{self, ContactMode};
use super::track::TrackArgs;

/// Loads vehicle types from vehicle TOMLs, or all types of a train TOML.
pub fn load_vehicle_types(files: &[PathBuf]) -> anyhow::Result<Vec<VehicleModel>> {
    let mut out: Vec<VehicleModel> = Vec::new();
    for f in files {
        let text =
            std::fs::read_to_string(f).with_context(|| format!("cannot read {}", f.display()))?;
        let is_train = toml::from_str::<toml::Table>(&text)
            .with_context(|| format!("{} is not TOML", f.display()))?
            .contains_key("cars");
        let types = if is_train {
            Train::load(f)?.vehicles
        } else {
            vec![load_vehicle(f)?]
        };
        for v in types {
            if !out.iter().any(|w| w.spec.name == v.spec.name) {
                out.push(v);
            }
        }
    }
    Ok(out)
}

/// Builds and writes a model package.
pub fn run(
    bridge: &Path,
    vehicles: &[PathBuf],
    (basis, dt): (&BasisArgs, f64),
    (track, (contact, contact_model)): (&TrackArgs, (ContactMode, Option<&Path>)),
    output: &Path,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        dt.is_finite() && dt > 0.0,
        "--dt must be a positive number of seconds"
    );
    let started = Instant::now();
    let source = std::fs::read_to_string(bridge)
        .with_context(|| format!("cannot read {}", bridge.display()))?;
    let types = load_vehicle_types(vehicles)?;
    let model =
        BridgeModel::from_toml(&source).with_context(|| format!("in {}", bridge.display()))?;
    let section = track.section(model.spec.length(), &types)?;
    let (bytes, _) = railquake_rom::package::write_with(
        &model,
        basis.basis()?,
        &source,
        &types,
        dt,
        section.as_ref(),
    )
    .with_context(|| format!("building a package from {}", bridge.display()))?;
    let bytes = match contact {
        ContactMode::Linked => bytes,
        ContactMode::Nonlinear => {
            let radii: Vec<f64> = types.iter().map(|t| t.spec.wheel_radius).collect();
            contact_summary::with_contact_section(&bytes, &radii, contact_model)?
        }
    };
    // Refuse to write what the core would reject.
    railquake_core::package::ModelPackage::parse(&bytes)
        .map_err(|e| anyhow::anyhow!("the built package fails validation: {e}"))?;
    let tmp = output.with_extension("rqmp.partial");
    std::fs::write(&tmp, &bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, output).with_context(|| format!("cannot write {}", output.display()))?;
    eprintln!(
        "wrote {} ({} bytes, {}, {} vehicle types, track {}, {} contact) in {:.2} s",
        output.display(),
        bytes.len(),
        basis.label(),
        types.len(),
        track.label(),
        match contact {
            ContactMode::Linked => "linked".to_string(),
            ContactMode::Nonlinear => format!(
                "nonlinear from {}",
                contact_summary::contact_file(contact_model)
            ),
        },
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

//! The bundled default case of `demo` and `latency`, from the repository's
//! own files: crh380a-8 over viaduct-10x32, its package built at start-up,
//! and FEMA P695 far-field 06 (h1 across the track, h2 along, the vertical
//! 2/3 of h1) at PGA 0.3 g.

use std::path::{Path, PathBuf};

use anyhow::Context;
use railquake_core::engine::Engine;
use railquake_rom::package::{write_with, Basis, DEFAULT_DT};
use railquake_rom::vehicle::Train;
use railquake_runtime::decision::{Bridge, PredictionSetup};

use railquake_eval::record::{ground_motion, parse_components, read_samples, GroundMotion};

/// The bundled case's record, relative to the repository.
pub const RECORD: &str = "data/ground-motions/fema-p695/farfield-06-RSN174.csv";

/// The bundled case's decision table (`decision-table build` on the FEMA
/// P695 far-field set, docs/decision-tables.md), relative to the repository.
pub const DECISION_TABLE: &str = "data/decision-tables/viaduct-10x32-crh380a-8.json";

/// The bundled bridge's name (its advisory service's).
pub const BRIDGE_NAME: &str = "viaduct-10x32";

/// A file of the repository.
pub fn path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The bundled train and its package on `basis` at the default step.
pub fn model(basis: Basis) -> anyhow::Result<(Train, Vec<u8>)> {
    let train = Train::load(&path("reduced-models/models/trains/crh380a-8.toml"))?;
    let bridge_path = path("reduced-models/models/bridges/viaduct-10x32.toml");
    let text = std::fs::read_to_string(&bridge_path)
        .with_context(|| format!("cannot read {}", bridge_path.display()))?;
    let bridge = railquake_rom::bridge::BridgeModel::from_toml(&text)
        .with_context(|| format!("in {}", bridge_path.display()))?;
    let (bytes, _) = write_with(&bridge, basis, &text, &train.vehicles, DEFAULT_DT, None)?;
    Ok((train, bytes))
}

/// The bundled bridge for the decision service: model 1, fed by station 1,
/// following track "up".
pub fn bridge(engine: Engine<'_>, prediction: Option<PredictionSetup>) -> Bridge<'_> {
    Bridge {
        name: BRIDGE_NAME.into(),
        model: 1,
        station: 1,
        standby: Vec::new(),
        track: "up".into(),
        train_id: None,
        engine,
        prediction,
    }
}

/// The bundled record, scaled and resolved on the track.
pub fn ground() -> anyhow::Result<GroundMotion> {
    ground_of(RECORD, 0.3)
}

/// A record of the repository scaled to `pga_g` and resolved on the track
/// as the bundled one is.
pub fn ground_of(record: &str, pga_g: f64) -> anyhow::Result<GroundMotion> {
    let samples = read_samples(&path(record))?;
    ground_motion(
        &samples,
        parse_components("h1=y,h2=x")?,
        Some(pga_g),
        Some(2.0 / 3.0),
    )
}

//! What the case-matrix commands (`verify`, `campaign`) share: the records
//! named on the command line, the reduced model built once for all cases,
//! and a pool of threads that runs the cases with a progress bar.

use std::path::{Path, PathBuf};

use anyhow::Context;
use railquake_rom::bridge::modal::Modes;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::vehicle::Train;

use super::progress::cases_bar;
use super::track::TrackArgs;

/// The options every case matrix takes: the model, the records, the speeds
/// and PGA levels, and how to run the cases.
#[derive(Debug, clap::Args)]
pub struct MatrixArgs {
    /// Bridge TOML.
    #[arg(long, required = true)]
    pub bridge: Option<PathBuf>,
    /// Train TOML.
    #[arg(long, required = true)]
    pub train: Option<PathBuf>,
    /// Record files, or directories (every .csv, .AT2, .V2 inside).
    #[arg(long, num_args = 1.., required = true)]
    pub records: Vec<PathBuf>,
    /// Speeds \[km/h\], comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub speeds: Vec<f64>,
    /// PGA \[g\], comma-separated (horizontal vector).
    #[arg(long, value_delimiter = ',', required = true)]
    pub pga: Vec<f64>,
    /// The reduced model's bridge basis.
    #[command(flatten)]
    pub basis: super::basis::BasisArgs,
    /// Vertical = this ratio × the first component (records without one).
    #[arg(long, default_value_t = 2.0 / 3.0)]
    pub vertical_ratio: f64,
    /// Time step \[s\].
    #[arg(long, default_value_t = railquake_rom::package::DEFAULT_DT)]
    pub dt: f64,
    /// Parallel cases (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Track irregularities and hunting.
    #[command(flatten)]
    pub track: TrackArgs,
}

impl MatrixArgs {
    /// The bridge and train paths, after checking the speeds and PGA levels.
    pub fn checked(&self) -> anyhow::Result<(&Path, &Path)> {
        anyhow::ensure!(
            self.speeds
                .iter()
                .chain(&self.pga)
                .all(|v| v.is_finite() && *v > 0.0),
            "--speeds and --pga must be positive numbers (got --speeds {:?} --pga {:?})",
            self.speeds,
            self.pga
        );
        match (&self.bridge, &self.train) {
            (Some(b), Some(t)) => Ok((b, t)),
            _ => anyhow::bail!("--bridge and --train are required"),
        }
    }

    /// The reduced model of the matrix.
    pub fn reduced_model(&self) -> anyhow::Result<ReducedModel> {
        let (bridge, train) = self.checked()?;
        let model = ReducedModel::build(bridge, train, (&self.basis, self.dt), &self.track)?;
        super::check_speeds(&model.train, &self.speeds)?;
        Ok(model)
    }
}

/// The bridge, its modes and the reduced model package for a train, built
/// once for every case of a matrix.
pub struct ReducedModel {
    /// The train.
    pub train: Train,
    /// The full-order bridge.
    pub bridge: BridgeModel,
    /// Its modes, when the basis is global.
    pub modes: Option<Modes>,
    /// The package bytes (parse with `ModelPackage::parse`).
    pub bytes: Vec<u8>,
}

impl ReducedModel {
    /// The package, read back with the core's reader.
    pub fn package(&self) -> anyhow::Result<railquake_core::package::ModelPackage<'_>> {
        railquake_core::package::ModelPackage::parse(&self.bytes)
            .map_err(|e| anyhow::anyhow!("model package rejected: {e}"))
    }

    /// Builds the package of `bridge_path` for `train_path` with `basis`
    /// at step `dt`, with the track input of `track`.
    pub fn build(
        bridge_path: &Path,
        train_path: &Path,
        (basis, dt): (&super::basis::BasisArgs, f64),
        track: &TrackArgs,
    ) -> anyhow::Result<Self> {
        let train = Train::load(train_path)?;
        let text = std::fs::read_to_string(bridge_path)
            .with_context(|| format!("cannot read {}", bridge_path.display()))?;
        let bridge = BridgeModel::from_toml(&text)
            .with_context(|| format!("in {}", bridge_path.display()))?;
        let section = track.section(bridge.spec.length(), &train.vehicles)?;
        eprintln!(
            "building the reduced model ({}, track {})",
            basis.label(),
            track.label()
        );
        let (bytes, found) = railquake_rom::package::write_with(
            &bridge,
            basis.basis()?,
            &text,
            &train.vehicles,
            dt,
            section.as_ref(),
        )?;
        Ok(Self {
            train,
            bridge,
            modes: found,
            bytes,
        })
    }
}

/// Runs `f` on every case in `jobs` threads (default: the machine's cores)
/// with a progress bar; the results come back in the cases' order.
pub fn run_parallel<C: Sync, R: Send>(
    cases: &[C],
    jobs: Option<usize>,
    f: impl Fn(&C) -> R + Sync,
) -> Vec<R> {
    let bar = cases_bar(cases.len());
    let results = railquake_eval::pool::run_parallel(cases, jobs, f, || bar.inc(1));
    bar.finish_and_clear();
    results
}

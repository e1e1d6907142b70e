//! A campaign's cases (docs/campaigns.md): the records × orientations ×
//! speeds × PGA of a matrix, each case's ground motion, and one case run on
//! the reduced model into its row.

use std::path::PathBuf;

use anyhow::bail;
use railquake_core::engine::{Engine, EngineConfig};
use railquake_core::package::ModelPackage;
use railquake_core::records::Sample;

use crate::record::{ground_motion, parse_components, read_samples, record_files, GroundMotion};
use crate::rows::CaseRow;
use crate::scenario::{self, Scenario};

/// One case of the matrix.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    /// Its index in the matrix.
    pub index: usize,
    /// Its record's index.
    pub record: usize,
    /// Its orientation (an index of [`ACROSS`]).
    pub across: usize,
    /// Train speed \[km/h\].
    pub speed_kmh: f64,
    /// PGA \[g\].
    pub pga_g: f64,
}

/// The component maps of "h1 across" and "h2 across".
pub const ACROSS: [(&str, &str); 2] = [("h1", "h1=y,h2=x"), ("h2", "h2=y,h1=x")];

/// The records named on the command line, read (name, samples); a record
/// that does not read, or whose name holds a comma (the CSV's separator),
/// is an error.
pub fn load_records(inputs: &[PathBuf]) -> anyhow::Result<Vec<(String, Vec<Sample>)>> {
    record_files(inputs)?
        .iter()
        .map(|f| {
            let name = f.file_name().map_or_else(
                || f.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            anyhow::ensure!(!name.contains(','), "record name {name:?} contains a comma");
            Ok((name, read_samples(f)?))
        })
        .collect()
}

/// A case's ground motion in track axes: orientation `across` (an index of
/// [`ACROSS`]) scaled to `pga_g`; a record's own vertical drives z,
/// otherwise `vertical_ratio` × h1.
pub fn case_ground(
    samples: &[Sample],
    across: usize,
    pga_g: f64,
    vertical_ratio: f64,
) -> anyhow::Result<GroundMotion> {
    let components = samples.first().map_or(1, |s| s.components);
    let map = parse_components(&match components {
        0 | 1 => "h1=y".to_string(),
        2 => ACROSS[across].1.to_string(),
        _ => format!("{},v=z", ACROSS[across].1),
    })?;
    ground_motion(samples, map, Some(pga_g), Some(vertical_ratio))
}

/// The matrix's cases in order: records × orientations (those a record
/// has) × speeds × PGA.
pub fn matrix(
    records: &[(String, Vec<Sample>)],
    orientations: usize,
    speeds: &[f64],
    pga: &[f64],
) -> Vec<Case> {
    let mut cases = Vec::new();
    for (record, (_, samples)) in records.iter().enumerate() {
        let components = samples.first().map_or(1, |s| usize::from(s.components));
        for across in 0..orientations.min(components.max(1)) {
            for &speed_kmh in speeds {
                for &pga_g in pga {
                    cases.push(Case {
                        index: cases.len(),
                        record,
                        across,
                        speed_kmh,
                        pga_g,
                    });
                }
            }
        }
    }
    cases
}

/// What every case of a matrix run shares.
pub struct Bench<'a> {
    /// The records (name, samples).
    pub records: &'a [(String, Vec<Sample>)],
    /// The reduced model.
    pub pkg: ModelPackage<'a>,
    /// The train's vehicle types, car by car.
    pub consist: &'a [&'a str],
    /// The engine's configuration.
    pub cfg: EngineConfig,
    /// The train's length \[m\].
    pub train_length: f64,
    /// Vertical = this × h1 for records without a vertical.
    pub vertical_ratio: f64,
}

impl Bench<'_> {
    /// Runs one case on the reduced model.
    pub fn run(&self, case: &Case) -> anyhow::Result<CaseRow> {
        let (name, samples) = &self.records[case.record];
        let ground = case_ground(samples, case.across, case.pga_g, self.vertical_ratio)?;
        let sc = Scenario::new(
            &ground,
            (self.pkg.track_length(), self.train_length),
            case.speed_kmh / 3.6,
            None,
            None,
            Vec::new(),
        )?;
        let mut engine = Engine::new(self.pkg, self.consist, self.cfg, sc.start())
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let o = scenario::run(&mut engine, &sc, &self.cfg, |_| ())?;
        Ok(CaseRow {
            case: case.index,
            record: name.clone(),
            across: ACROSS[case.across].0.to_string(),
            speed_kmh: case.speed_kmh,
            pga_g: case.pga_g,
            peaks: o.peaks.all_values(),
            contact_loss_events: o.peaks.contact_loss_events,
            max_advisory: o.max_level(),
            first_level_s: [o.first_level[1], o.first_level[2], o.first_level[3]],
            legacy_trigger_s: o.first_legacy,
            legacy_values: o.legacy_values,
            entry_time_s: sc.entry,
            wall_s: o.wall,
        })
    }
}

/// How many orientations `--across` asks for.
pub fn orientations(across: &str) -> anyhow::Result<usize> {
    match across {
        "both" => Ok(2),
        "h1" => Ok(1),
        other => bail!("--across {other:?}: use both or h1"),
    }
}

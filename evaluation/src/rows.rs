//! One CSV row per case: what a case produced, written by a run and read
//! back by `campaign merge`, so that a merged campaign and a single run are
//! summarised by the same code. The row holds results only, so that a
//! merged campaign's cases.csv is byte for byte a single run's; each case's
//! wall time goes to timings.csv beside it.

use std::path::Path;

use anyhow::{bail, Context};
use railquake_core::advisory::Level;
use railquake_core::package::LIMIT_COUNT;

/// One case's results.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseRow {
    /// Index of the case in the whole matrix (shards keep it).
    pub case: usize,
    /// Record file name.
    pub record: String,
    /// Which record component drives the track's lateral axis (`h1`, `h2`).
    pub across: String,
    /// Train speed \[km/h\].
    pub speed_kmh: f64,
    /// Horizontal-vector PGA the record was scaled to \[g\].
    pub pga_g: f64,
    /// Peaks of every indicator: D, O, U, H/H_lim, car-body a_z, a_y, then
    /// the standard forms (the core's `LIMIT_NAMES` order).
    pub peaks: [f64; LIMIT_COUNT],
    /// Wheelsets that lost contact.
    pub contact_loss_events: u32,
    /// Highest advisory.
    pub max_advisory: Level,
    /// First time at or above Caution, ServiceBrake, EmergencyBrake \[s\].
    pub first_level_s: [Option<f64>; 3],
    /// First time of the legacy 40 gal and SI triggers \[s\].
    pub legacy_trigger_s: [Option<f64>; 2],
    /// Online PGA \[m/s²\] and SI \[cm/s\] of the record as fed.
    pub legacy_values: [f64; 2],
    /// Time the train's head reaches the bridge \[s\].
    pub entry_time_s: f64,
    /// Wall time of the case \[s\] (in timings.csv, not in the row).
    pub wall_s: f64,
}

/// The CSV header.
pub const HEADER: &str = "case,record,across,speed_kmh,pga_g,peak_D,peak_O,peak_U,peak_H_ratio,peak_carbody_acc_z_mps2,peak_carbody_acc_y_mps2,peak_derailment_2m,peak_lateral_force_ratio_2m,peak_jnr_index,peak_unloading_rate_20hz,peak_offload_factor_20hz,contact_loss_events,max_advisory,first_caution_s,first_service_brake_s,first_emergency_brake_s,legacy_pga_trigger_s,legacy_si_trigger_s,legacy_pga_mps2,legacy_si_cmps,entry_time_s,lead_vs_pga_trigger_s,lead_vs_si_trigger_s";

/// The first peak's field (0-based); the fields after the peaks follow
/// from it.
const PEAKS_AT: usize = 5;

/// An optional value as a CSV field (empty when absent).
pub fn optional(v: Option<f64>) -> String {
    v.map_or_else(String::new, |t| format!("{t}"))
}

fn level(name: &str) -> Option<Level> {
    Level::ALL.into_iter().find(|l| l.name() == name)
}

impl CaseRow {
    /// The row as a CSV line (no line end).
    pub fn to_csv(&self) -> String {
        let mut f: Vec<String> = vec![
            self.case.to_string(),
            self.record.clone(),
            self.across.clone(),
            format!("{}", self.speed_kmh),
            format!("{}", self.pga_g),
        ];
        f.extend(self.peaks.iter().map(|v| format!("{v}")));
        f.push(self.contact_loss_events.to_string());
        f.push(self.max_advisory.name().to_string());
        f.extend(self.first_level_s.iter().map(|v| optional(*v)));
        f.extend(self.legacy_trigger_s.iter().map(|v| optional(*v)));
        f.extend(self.legacy_values.iter().map(|v| format!("{v}")));
        f.push(format!("{}", self.entry_time_s));
        f.extend((0..2).map(|j| optional(self.lead_time_s(j))));
        f.join(",")
    }

    /// Parses a line written by [`Self::to_csv`].
    fn from_csv(line: &str) -> anyhow::Result<Self> {
        // The field after the peaks.
        const A: usize = PEAKS_AT + LIMIT_COUNT;
        let f: Vec<&str> = line.split(',').collect();
        let expected = HEADER.split(',').count();
        if f.len() != expected {
            bail!("{} fields where the header has {expected}", f.len());
        }
        // The last two fields (the lead times) are derived from the others:
        // recomputed, not read.
        let num = |i: usize| -> anyhow::Result<f64> {
            f[i].parse::<f64>()
                .with_context(|| format!("field {} ({:?}) is not a number", i + 1, f[i]))
        };
        let opt = |i: usize| -> anyhow::Result<Option<f64>> {
            if f[i].is_empty() {
                Ok(None)
            } else {
                num(i).map(Some)
            }
        };
        Ok(Self {
            case: f[0].parse().context("field 1 (case) is not an index")?,
            record: f[1].to_string(),
            across: f[2].to_string(),
            speed_kmh: num(3)?,
            pga_g: num(4)?,
            peaks: {
                let mut peaks = [0.0; LIMIT_COUNT];
                for (k, p) in peaks.iter_mut().enumerate() {
                    *p = num(PEAKS_AT + k)?;
                }
                peaks
            },
            contact_loss_events: f[A]
                .parse()
                .with_context(|| format!("field {} is not a count", A + 1))?,
            max_advisory: level(f[A + 1]).with_context(|| {
                format!("field {} ({:?}) is not an advisory level", A + 2, f[A + 1])
            })?,
            first_level_s: [opt(A + 2)?, opt(A + 3)?, opt(A + 4)?],
            legacy_trigger_s: [opt(A + 5)?, opt(A + 6)?],
            legacy_values: [num(A + 7)?, num(A + 8)?],
            entry_time_s: num(A + 9)?,
            wall_s: 0.0,
        })
    }

    /// First time the physics advisory asks for braking (ServiceBrake or
    /// above) \[s\].
    pub fn physics_brake_s(&self) -> Option<f64> {
        self.first_level_s[1]
    }

    /// Lead time of the physics braking over legacy trigger `j` (0: 40 gal,
    /// 1: SI) \[s\]: the trigger's time less the physics ServiceBrake time,
    /// when both happen (positive: the physics first).
    pub fn lead_time_s(&self, j: usize) -> Option<f64> {
        Some(self.legacy_trigger_s.get(j).copied().flatten()? - self.physics_brake_s()?)
    }

    /// Whether the physics advisory asks for braking at all.
    pub fn physics_stops(&self) -> bool {
        self.max_advisory >= Level::ServiceBrake
    }
}

/// Writes rows with the header.
pub fn write(path: &Path, rows: &[CaseRow]) -> anyhow::Result<()> {
    let mut text = String::from(HEADER);
    text.push('\n');
    for r in rows {
        text.push_str(&r.to_csv());
        text.push('\n');
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// The header of timings.csv.
const TIMINGS_HEADER: &str = "case,wall_s";

/// Writes each row's case and wall time.
pub fn write_timings(path: &Path, rows: &[CaseRow]) -> anyhow::Result<()> {
    let mut text = format!("{TIMINGS_HEADER}\n");
    for r in rows {
        text.push_str(&format!("{},{}\n", r.case, r.wall_s));
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// Sets the rows' wall times from a timings.csv (rows it does not name keep
/// theirs); a missing file leaves them all.
pub fn read_timings(path: &Path, rows: &mut [CaseRow]) -> anyhow::Result<()> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(());
    };
    for (i, line) in text.lines().enumerate().skip(1) {
        let parsed = line
            .split_once(',')
            .and_then(|(c, w)| Some((c.parse::<usize>().ok()?, w.parse::<f64>().ok()?)));
        let (case, wall) = parsed
            .with_context(|| format!("{}: line {} is not case,wall_s", path.display(), i + 1))?;
        if let Some(r) = rows.iter_mut().find(|r| r.case == case) {
            r.wall_s = wall;
        }
    }
    Ok(())
}

/// Reads a cases.csv, naming the file and line of a bad row.
pub fn read(path: &Path) -> anyhow::Result<Vec<CaseRow>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    if lines.next() != Some(HEADER) {
        bail!(
            "{}: line 1 is not the campaign header (written by another version?)",
            path.display()
        );
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            CaseRow::from_csv(l).with_context(|| format!("{}: line {}", path.display(), i + 2))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_round_trips_through_csv() {
        let row = CaseRow {
            case: 17,
            record: "farfield-06-RSN174.csv".into(),
            across: "h2".into(),
            speed_kmh: 300.0,
            pga_g: 0.2,
            peaks: [0.61, 0.28, 0.33, 0.4, 0.9, 1.1, 0.52, 0.37, 0.41, 0.3, 0.25],
            contact_loss_events: 0,
            max_advisory: Level::ServiceBrake,
            first_level_s: [Some(7.9), Some(9.66), None],
            legacy_trigger_s: [Some(5.6), None],
            legacy_values: [1.96, 12.5],
            entry_time_s: 3.25,
            wall_s: 0.0,
        };
        let back = CaseRow::from_csv(&row.to_csv()).unwrap();
        assert_eq!(back, row);
        assert!(CaseRow::from_csv("1,2,3").is_err());
    }
}

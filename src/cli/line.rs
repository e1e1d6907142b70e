//! `railquake line check`: a line file read and checked by the runtime
//! (`runtime::line`), each bridge segment's length against its model's
//! track, each train file read; a table, or JSON.

use std::path::{Path, PathBuf};

use anyhow::Context;
use railquake_core::package::ModelPackage;
use railquake_rom::vehicle::Train;
use railquake_runtime::line::{Line, Segment, SegmentKind, JOINT_TOLERANCE_M};

/// `railquake line …`.
#[derive(Debug, clap::Subcommand)]
pub enum LineCommand {
    /// Read and check a line file: segments in order without overlap or
    /// gap, stations and trains known, each bridge as long as its model.
    Check {
        /// The line file (TOML).
        line: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a `line` command.
pub fn run(command: &LineCommand) -> anyhow::Result<()> {
    let LineCommand::Check { line: path, json } = command;
    let line = Line::read(path)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut rows = Vec::new();
    for g in &line.segments {
        let model_m = model_length(g, &base)?;
        if let Some(m) = model_m {
            anyhow::ensure!(
                (m - (g.to_m - g.from_m)).abs() <= JOINT_TOLERANCE_M,
                "{}: segment {}: {} m long on the line ({} to {} m), but its model's track is {m} m",
                path.display(),
                g.name,
                g.to_m - g.from_m,
                g.from_m,
                g.to_m
            );
        }
        rows.push((g, model_m));
    }
    for t in &line.trains {
        let train = Train::load(&base.join(&t.train))
            .with_context(|| format!("{}: train {}", path.display(), t.id))?;
        super::check_speeds(&train, &[t.speed_kmh])?;
    }
    if *json {
        let segments: Vec<_> = rows
            .iter()
            .map(|(g, m)| {
                serde_json::json!({
                    "name": g.name, "kind": kind(g.kind), "from_m": g.from_m, "to_m": g.to_m,
                    "station": g.station, "standby_stations": g.standby_stations, "model_length_m": m,
                })
            })
            .collect();
        let trains: Vec<_> = line
            .trains
            .iter()
            .map(|t| {
                serde_json::json!({
                    "id": t.id, "track": t.track, "s_head_m": t.s_head_m, "speed_kmh": t.speed_kmh,
                    "segment": line.segment_at(t.s_head_m).map(|g| g.name.as_str()),
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({"name": line.name, "length_m": line.length_m(), "tracks": line.tracks, "segments": segments, "trains": trains})
        );
        return Ok(());
    }
    println!(
        "line {}: {:.0} m, {} segment(s), {} station(s), tracks {}",
        line.name,
        line.length_m(),
        line.segments.len(),
        line.stations.len(),
        line.tracks.join(", ")
    );
    println!(
        "{:<20} {:<10} {:>10} {:>10}  station(s)",
        "segment", "kind", "from [m]", "to [m]"
    );
    for (g, _) in &rows {
        let standby: Vec<String> = g.standby_stations.iter().map(u32::to_string).collect();
        println!(
            "{:<20} {:<10} {:>10.1} {:>10.1}  {}{}",
            g.name,
            kind(g.kind),
            g.from_m,
            g.to_m,
            g.station.map_or(String::new(), |s| s.to_string()),
            if standby.is_empty() {
                String::new()
            } else {
                format!(" (standby {})", standby.join(", "))
            }
        );
    }
    for t in &line.trains {
        println!(
            "train {} on {}: head at {:.1} m ({}), {:.0} km/h",
            t.id,
            t.track,
            t.s_head_m,
            line.segment_at(t.s_head_m).map_or("-", |g| g.name.as_str()),
            t.speed_kmh
        );
    }
    Ok(())
}

fn kind(k: SegmentKind) -> &'static str {
    match k {
        SegmentKind::Bridge => "bridge",
        SegmentKind::Grade => "grade",
        SegmentKind::Embankment => "embankment",
    }
}

/// The track length of a bridge segment's model \[m\] (None for track on
/// the ground).
fn model_length(g: &Segment, base: &Path) -> anyhow::Result<Option<f64>> {
    if let Some(bridge) = &g.bridge {
        return Ok(Some(super::load_bridge(&base.join(bridge))?.spec.length()));
    }
    if let Some(p) = &g.package {
        let path = base.join(p);
        let bytes =
            std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        let pkg =
            ModelPackage::parse(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        return Ok(Some(pkg.track_length()));
    }
    Ok(None)
}

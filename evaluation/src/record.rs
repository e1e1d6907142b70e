//! Ground motion for a case: a record file read with the core's streaming
//! readers, its components mapped to track axes, scaled, and the vertical
//! completed from a ratio when the record has none.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use railquake_core::offset::{OffsetConfig, OffsetFilter};
use railquake_core::records::{Format, RecordReader, Sample, Units};
use railquake_core::G;
use railquake_runtime::seismic::miniseed;
use railquake_runtime::seismic::station::Station;
use railquake_runtime::seismic::station_xml::Choice;

/// The records named on a command line: files as given, directories expanded
/// to their .csv / .at2 / .v2 files, sorted; a directory's `INDEX.csv` (the
/// record set's index, data/ground-motions/PROVENANCE.md) is not a record.
pub fn record_files(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("cannot list {}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.file_name().is_some_and(|n| n != "INDEX.csv"))
                .filter(|f| {
                    f.extension().and_then(|x| x.to_str()).is_some_and(|x| {
                        ["csv", "at2", "v2", "v2c"]
                            .iter()
                            .any(|e| x.eq_ignore_ascii_case(e))
                    })
                })
                .collect();
            found.sort();
            out.extend(found);
        } else {
            out.push(p.clone());
        }
    }
    anyhow::ensure!(!out.is_empty(), "no records found in {inputs:?}");
    Ok(out)
}

/// A ground-motion history in track axes \[s, m/s²\].
#[derive(Clone, Debug, Default)]
pub struct GroundMotion {
    /// Sample times.
    pub t: Vec<f64>,
    /// (a_x, a_y, a_z) per sample.
    pub a: Vec<[f64; 3]>,
}

/// Which track axis each record component drives: `h1=y,h2=x` maps the first
/// component to lateral and the second to longitudinal; `v` or `h3` names a
/// vertical column.
pub fn parse_components(spec: &str) -> anyhow::Result<[Option<usize>; 3]> {
    let mut map = [None; 3];
    for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
        let (name, axis) = part
            .split_once('=')
            .with_context(|| format!("component map entry {part:?} is not NAME=AXIS"))?;
        let index = match name.trim() {
            "h1" => 0,
            "h2" => 1,
            "v" | "h3" | "up" => 2,
            other => bail!("unknown record component {other:?} (use h1, h2, v)"),
        };
        let slot = match axis.trim() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            other => bail!("unknown track axis {other:?} (use x, y, z)"),
        };
        if map[slot].is_some() {
            bail!("track axis {} given twice in {spec:?}", axis.trim());
        }
        map[slot] = Some(index);
    }
    Ok(map)
}

/// What is done with a record's offset (docs/ground-motion-input.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Offset {
    /// The causal online filter a live stream gets (`railquake_core::offset`,
    /// corner 0.05 Hz): what the decision service would see.
    Online,
    /// The whole record's mean, per component (offline).
    Mean,
    /// As recorded.
    Keep,
}

impl std::str::FromStr for Offset {
    type Err = String;

    /// `online`, `mean` or `keep`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "online" => Ok(Self::Online),
            "mean" => Ok(Self::Mean),
            "keep" => Ok(Self::Keep),
            _ => Err(format!("{s:?}: use online, mean or keep")),
        }
    }
}

/// Whether a text format's samples carry the recorder's offset: K-NET's are
/// counts as recorded; AT2, COSMOS V2 and the CSVs are processed records
/// (miniSEED, counts as recorded, carries one too).
pub fn carries_offset(format: Format) -> bool {
    format == Format::Knet
}

/// Reads a record for a simulation or a stream: its samples in m/s², a
/// format that carries an offset through the online filter (as a live
/// stream would be), others as recorded.
pub fn read_samples(path: &Path) -> anyhow::Result<Vec<Sample>> {
    read_samples_with(path, None, Offset::Online, None)
}

/// Whether `bytes` begin like a miniSEED record: v3's "MS3" or v2's six
/// sequence digits (or spaces) and a quality letter.
fn is_miniseed(bytes: &[u8]) -> bool {
    match bytes {
        [b'M', b'S', 3, ..] => true,
        [seq @ .., _] if bytes.len() >= 48 => {
            seq[..6].iter().all(|b| b.is_ascii_digit() || *b == b' ')
                && matches!(bytes[6], b'D' | b'R' | b'Q' | b'M')
                && matches!(bytes[7], b' ' | 0)
        }
        _ => false,
    }
}

/// A station file, read and validated (of a StationXML document, the
/// accelerometer in force now).
pub fn read_station(path: &Path) -> anyhow::Result<Station> {
    read_station_choosing(path, &Choice::now())
}

/// A station file, read and validated; of a StationXML document, the
/// accelerometer `choice` picks (by streams and time).
pub fn read_station_choosing(path: &Path, choice: &Choice) -> anyhow::Result<Station> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read station {}", path.display()))?;
    Ok(Station::from_text_choosing(
        &text,
        &path.display().to_string(),
        choice,
    )?)
}

/// The station of a record: for miniSEED, the accelerometer of the
/// record's own streams at its start; for other formats, as
/// [`read_station`].
pub fn read_record_station(record: &Path, station: &Path) -> anyhow::Result<Station> {
    let bytes = std::fs::read(record)
        .with_context(|| format!("cannot read record {}", record.display()))?;
    station_of(&bytes, record, station)
}

fn station_of(bytes: &[u8], record: &Path, station: &Path) -> anyhow::Result<Station> {
    if !is_miniseed(bytes) {
        return read_station(station);
    }
    let choice =
        miniseed::data_choice(bytes).map_err(|e| anyhow::anyhow!("{}: {e}", record.display()))?;
    read_station_choosing(station, &choice)
}

/// Reads a record (format detected from its first bytes; CSV without units
/// taken as g; miniSEED through `station`'s channels, as first horizontal,
/// second horizontal and up) and returns its samples in m/s², its offset
/// treated as `offset` asks (`None`: `carried` for formats that carry one —
/// K-NET and miniSEED — and [`Offset::Keep`] for others).
pub fn read_samples_with(
    path: &Path,
    offset: Option<Offset>,
    carried: Offset,
    station: Option<&Path>,
) -> anyhow::Result<Vec<Sample>> {
    let bytes =
        std::fs::read(path).with_context(|| format!("cannot read record {}", path.display()))?;
    let (mut out, raw) = if is_miniseed(&bytes) {
        let Some(station) = station else {
            bail!(
                "{} is miniSEED: give --station STATION.toml (replay: --station-file), the channels' sensitivities and orientations",
                path.display()
            )
        };
        let station = station_of(&bytes, path, station)?;
        let (_, dt, a) = miniseed::ground(&bytes, &station)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let samples = a
            .into_iter()
            .enumerate()
            .map(|(k, a)| Sample {
                t: k as f64 * dt,
                a,
                components: 3,
            })
            .collect();
        (samples, true)
    } else {
        let text = String::from_utf8(bytes)
            .map_err(|_| anyhow::anyhow!("{}: neither text nor miniSEED", path.display()))?;
        let first = text.lines().next().unwrap_or("");
        let format = Format::detect(first);
        let mut reader = RecordReader::new(format, Units::G);
        let mut out = Vec::new();
        for line in text.lines() {
            let samples = reader
                .feed_line(line)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            out.extend_from_slice(samples.as_slice());
        }
        (out, carries_offset(format))
    };
    if out.len() < 2 {
        bail!("{}: fewer than two samples", path.display());
    }
    let offset = offset.unwrap_or(if raw { carried } else { Offset::Keep });
    remove_offset(&mut out, offset).with_context(|| format!("in {}", path.display()))?;
    Ok(out)
}

/// Removes the samples' offset as `offset` asks.
pub fn remove_offset(samples: &mut [Sample], offset: Offset) -> anyhow::Result<()> {
    match offset {
        Offset::Keep => {}
        Offset::Mean => {
            let n = samples.len().max(1) as f64;
            let mean: [f64; 3] =
                std::array::from_fn(|c| samples.iter().map(|s| s.a[c]).sum::<f64>() / n);
            for s in samples.iter_mut() {
                s.a = std::array::from_fn(|c| s.a[c] - mean[c]);
            }
        }
        Offset::Online => {
            let interval_s = match samples {
                [a, b, ..] => b.t - a.t,
                _ => 0.0,
            };
            let mut filter = OffsetFilter::new(OffsetConfig {
                corner_hz: OffsetConfig::DEFAULT_CORNER_HZ,
                interval_s,
            })
            .map_err(|e| anyhow::anyhow!("{e}"))?;
            for s in samples.iter_mut() {
                s.a = filter.apply(s.a);
            }
        }
    }
    Ok(())
}

/// Peak of the horizontal vector √(a_x² + a_y²) and its time.
pub fn horizontal_peak(g: &GroundMotion) -> (f64, f64) {
    g.t.iter()
        .zip(&g.a)
        .map(|(t, a)| ((a[0] * a[0] + a[1] * a[1]).sqrt(), *t))
        .fold((0.0, 0.0), |best, x| if x.0 > best.0 { x } else { best })
}

/// Maps, scales (to a horizontal-vector PGA `pga_g` in g, if given) and
/// completes the vertical (`vertical_ratio` × the first component, if the map
/// has no vertical).
pub fn ground_motion(
    samples: &[Sample],
    map: [Option<usize>; 3],
    pga_g: Option<f64>,
    vertical_ratio: Option<f64>,
) -> anyhow::Result<GroundMotion> {
    let components = samples.first().map_or(0, |s| usize::from(s.components));
    for i in map.iter().flatten() {
        if *i >= components {
            bail!(
                "the record has {components} component(s); the component map asks for component {}",
                i + 1
            );
        }
    }
    let mut g = GroundMotion::default();
    for s in samples {
        let mut a = [0.0; 3];
        for (axis, src) in map.iter().enumerate() {
            if let Some(i) = src {
                a[axis] = s.a[*i];
            }
        }
        if let (None, Some(r)) = (map[2], vertical_ratio) {
            a[2] = r * s.a[0];
        }
        g.t.push(s.t);
        g.a.push(a);
    }
    if let Some(target) = pga_g {
        anyhow::ensure!(
            target.is_finite() && target > 0.0,
            "--pga must be a positive number of g"
        );
        let (peak, _) = horizontal_peak(&g);
        anyhow::ensure!(peak > 0.0, "the record has no horizontal motion to scale");
        let k = target * G / peak;
        g.a.iter_mut()
            .for_each(|a| a.iter_mut().for_each(|v| *v *= k));
    }
    Ok(g)
}

/// The record's horizontal intensities: PSA(1 s, 5 %) \[m/s²\] (larger
/// horizontal), PGV \[m/s\] (larger horizontal) and D5–95 \[s\] (across).
pub fn record_measures(g: &GroundMotion) -> anyhow::Result<(f64, f64, f64)> {
    let dt = match g.t.as_slice() {
        [t0, t1, ..] => t1 - t0,
        _ => bail!("the record has fewer than two samples"),
    };
    let (mut psa, mut pgv, mut d595) = (0.0f64, 0.0f64, 0.0f64);
    for axis in [1, 0] {
        let acc =
            railquake_rom::motion::Accelerogram::new(dt, g.a.iter().map(|a| a[axis]).collect())?;
        psa = psa.max(railquake_rom::motion::spectrum::ordinate(&acc, 1.0, 0.05)?.psa_mps2);
        let m = railquake_rom::motion::intensity::intensities(&acc)?;
        pgv = pgv.max(m.pgv_mps);
        if axis == 1 {
            d595 = m.d5_95_s;
        }
    }
    Ok((psa, pgv, d595))
}

/// Periods \[s\] of the spectral ordinates a case's forecast can carry.
pub const PERIODS: [f64; 7] = [0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0];

/// PSA(T, 5 %) \[m/s²\] of the component across the track (y) at each of
/// [`PERIODS`].
pub fn lateral_spectrum(g: &GroundMotion) -> anyhow::Result<[f64; PERIODS.len()]> {
    let acc = lateral(g)?;
    let mut out = [0.0; PERIODS.len()];
    for (o, t) in out.iter_mut().zip(PERIODS) {
        *o = railquake_rom::motion::spectrum::ordinate(&acc, t, 0.05)?.psa_mps2;
    }
    Ok(out)
}

/// PSA(T, 5 %) \[m/s²\] of the component across the track (y).
pub fn lateral_psa(g: &GroundMotion, period: f64) -> anyhow::Result<f64> {
    Ok(railquake_rom::motion::spectrum::ordinate(&lateral(g)?, period, 0.05)?.psa_mps2)
}

/// The component across the track (y) as an accelerogram.
fn lateral(g: &GroundMotion) -> anyhow::Result<railquake_rom::motion::Accelerogram> {
    let dt = match g.t.as_slice() {
        [t0, t1, ..] => t1 - t0,
        _ => bail!("the record has fewer than two samples"),
    };
    Ok(railquake_rom::motion::Accelerogram::new(
        dt,
        g.a.iter().map(|a| a[1]).collect(),
    )?)
}

/// The record preceded by `pad` seconds of still ground: a record starts
/// with its own first motion, and a warning L seconds before its first
/// 40 gal needs those seconds before it.
pub fn still_before(g: GroundMotion, pad: f64) -> GroundMotion {
    let dt = match g.t.as_slice() {
        [t0, t1, ..] => t1 - t0,
        _ => return g,
    };
    let n = (pad / dt).ceil() as usize;
    let shift = n as f64 * dt;
    let t = (0..n)
        .map(|k| k as f64 * dt)
        .chain(g.t.iter().map(|t| t + shift))
        .collect();
    let a = std::iter::repeat_n([0.0; 3], n).chain(g.a).collect();
    GroundMotion { t, a }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A directory gives its records sorted, and neither its index nor a
    /// file of another kind.
    #[test]
    fn a_directory_gives_its_records_but_not_its_index() {
        let dir = std::env::temp_dir().join(format!("railquake-records-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["INDEX.csv", "b.csv", "a.AT2", "notes.txt"] {
            std::fs::write(dir.join(f), "").unwrap();
        }
        let found = record_files(std::slice::from_ref(&dir)).unwrap();
        let names: Vec<_> = found
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.AT2", "b.csv"]);
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(record_files(&[]).is_err());
    }
}

//! A decision table's file (`table.json`, written by
//! `railquake decision-table build`; docs/decision-tables.md), read into
//! the core's validated [`DecisionTable`].
//!
//! The file names its bridge, train and package (the package's CRC-32),
//! its measure (`pga` or `psa_<T>s`, in g) and its bins: the speed span
//! \[m/s\], the head's position span at the S arrival \[m\], the lead span
//! \[s\], each action's curve (`median` in g, `beta`) and the action each
//! is the same run as. Medians are turned to m/s² here, as the forecasts
//! carry them.

use std::path::Path;

use railquake_core::decision_table::{
    Bin, Curve, DecisionTable, Measure, Span, TableError, TableIdentity,
};
use railquake_core::G;
use serde_json::Value;

/// Why a table file was refused.
#[derive(Debug, thiserror::Error)]
pub enum TableFileError {
    /// The file could not be read.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        cause: std::io::Error,
    },
    /// Not JSON.
    #[error("{path} is not JSON: {message}")]
    Json {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A field missing or of the wrong kind.
    #[error("{path}: field {field} is missing or not {kind}")]
    Field {
        /// The file.
        path: String,
        /// The field, as a path (`bins[3].curves[1].beta`).
        field: String,
        /// What it must be.
        kind: &'static str,
    },
    /// The core refused the table.
    #[error("{path}: {cause}")]
    Table {
        /// The file.
        path: String,
        /// Why.
        cause: TableError,
    },
}

/// Reads and validates a table file.
pub fn read(path: &Path) -> Result<DecisionTable, TableFileError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|cause| TableFileError::Io {
        path: name.clone(),
        cause,
    })?;
    parse(&text, &name)
}

/// Parses and validates a table file's text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<DecisionTable, TableFileError> {
    let v: Value = serde_json::from_str(text).map_err(|e| TableFileError::Json {
        path: file.to_string(),
        message: e.to_string(),
    })?;
    let field = |field: String, kind| TableFileError::Field {
        path: file.to_string(),
        field,
        kind,
    };
    let string = |key: &str| {
        v[key]
            .as_str()
            .ok_or_else(|| field(key.to_string(), "a string"))
    };
    let crc = u32::from_str_radix(string("package_crc")?, 16)
        .map_err(|_| field("package_crc".into(), "8 hexadecimal digits"))?;
    let table = |cause| TableFileError::Table {
        path: file.to_string(),
        cause,
    };
    let identity = TableIdentity::new(string("bridge")?, string("train")?, crc).map_err(table)?;
    let measure = match string("measure")? {
        "pga" => Measure::Pga,
        m => m
            .strip_prefix("psa_")
            .and_then(|t| t.strip_suffix('s'))
            .and_then(|t| t.parse::<f64>().ok())
            .map(Measure::Psa)
            .ok_or_else(|| field("measure".into(), "pga or psa_<period>s"))?,
    };
    let bins = v["bins"]
        .as_array()
        .ok_or_else(|| field("bins".into(), "a list"))?
        .iter()
        .enumerate()
        .map(|(i, b)| bin(b, &|f, kind| field(format!("bins[{i}].{f}"), kind)))
        .collect::<Result<Vec<Bin>, _>>()?;
    DecisionTable::new(identity, measure, &bins).map_err(table)
}

/// One bin of the file; `field` names a bad field.
fn bin(
    b: &Value,
    field: &dyn Fn(String, &'static str) -> TableFileError,
) -> Result<Bin, TableFileError> {
    let span = |key: &str| -> Result<Span, TableFileError> {
        match b[key].as_array().map(|a| a.as_slice()) {
            Some([lo, hi]) => match (lo.as_f64(), hi.as_f64()) {
                (Some(lo), Some(hi)) => Ok(Span { lo, hi }),
                _ => Err(field(key.to_string(), "two numbers")),
            },
            _ => Err(field(key.to_string(), "two numbers")),
        }
    };
    let curves = b["curves"]
        .as_array()
        .filter(|c| c.len() == 4)
        .ok_or_else(|| field("curves".into(), "a list of four curves"))?;
    let mut out = [Curve {
        median: 0.0,
        beta: 0.0,
    }; 4];
    for (k, (o, c)) in out.iter_mut().zip(curves).enumerate() {
        let number = |key: &str| {
            c[key]
                .as_f64()
                .ok_or_else(|| field(format!("curves[{k}].{key}"), "a number"))
        };
        *o = Curve {
            median: number("median")? * G,
            beta: number("beta")?,
        };
    }
    let same: Vec<u8> = b["same_as"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_u64().and_then(|x| u8::try_from(x).ok()))
                .collect()
        })
        .unwrap_or_default();
    let same_as: [u8; 4] = same
        .try_into()
        .map_err(|_| field("same_as".into(), "four action indices"))?;
    Ok(Bin {
        speed: span("speed_mps")?,
        position: span("position_m")?,
        lead: span("lead_s")?,
        curves: out,
        same_as,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{
        "bridge": "b", "train": "t", "package_crc": "0000002a", "measure": "psa_0.5s",
        "bins": [{"speed_mps": [40, 90], "position_m": [-800, 0], "lead_s": [0, 7.5],
                  "curves": [{"median": 0.3, "beta": 0.5}, {"median": 0.35, "beta": 0.5},
                             {"median": 0.5, "beta": 0.4}, {"median": 0.6, "beta": 0.4}],
                  "same_as": [0, 2, 2, 3]}]
    }"#;

    #[test]
    fn a_table_file_reads_into_the_cores_table_in_si_units() {
        let t = parse(GOOD, "t.json").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(t.measure(), Measure::Psa(0.5));
        assert_eq!(t.identity().package_crc, 42);
        let b = &t.bins()[0];
        assert!((b.curves[0].median - 0.3 * G).abs() < 1e-12);
        assert_eq!(b.same_as, [0, 2, 2, 3]);
    }

    #[test]
    fn bad_table_files_are_refused_by_field() {
        let cases = [
            (GOOD.replace("\"psa_0.5s\"", "\"psv\""), "measure"),
            (
                GOOD.replace("\"beta\": 0.4}, {", "\"beta\": -1}, {"),
                "action 2",
            ),
            (GOOD.replace("[0, 2, 2, 3]", "[0, 2]"), "same_as"),
            (GOOD.replace("\"0000002a\"", "\"xyz\""), "package_crc"),
            (GOOD.replace("[40, 90]", "[40]"), "speed_mps"),
        ];
        for (text, named) in cases {
            let e = parse(&text, "t.json").err().map(|e| e.to_string());
            assert!(
                e.as_deref().is_some_and(|e| e.contains(named)),
                "{named}: {e:?}"
            );
        }
    }
}

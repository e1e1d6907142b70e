//! CSV: `time, a1[, a2[, a3]]` per line, separated by commas, semicolons or
//! white space, with or without a header line; `#` lines are comments. The
//! project's ground-motion files are of this kind, with their units in a
//! `# units:` comment. Units come from a `# units:` comment, else from the
//! header's column names (`_g` or `(g)`, `gal`, `m/s2`), else from the
//! caller's default.

use super::at2::contains_ignore_case;
use super::number::finite;
use super::{LineSamples, RecordError, RecordErrorKind, Sample, G};

/// Acceleration units of a CSV file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// Standard gravity.
    G,
    /// cm/s².
    Gal,
    /// m/s².
    MetresPerSecondSquared,
}

impl Units {
    /// m/s² per unit.
    pub fn to_mps2(self) -> f64 {
        match self {
            Self::G => G,
            Self::Gal => 0.01,
            Self::MetresPerSecondSquared => 1.0,
        }
    }

    /// Units named in a text, if any (checked most specific first).
    fn named_in(text: &str) -> Option<Self> {
        if contains_ignore_case(text, "gal") || contains_ignore_case(text, "cm/s") {
            Some(Self::Gal)
        } else if contains_ignore_case(text, "m/s") || contains_ignore_case(text, "mps2") {
            Some(Self::MetresPerSecondSquared)
        } else if contains_ignore_case(text, "_g")
            || contains_ignore_case(text, "(g)")
            || text.trim() == "g"
        {
            Some(Self::G)
        } else {
            None
        }
    }
}

/// Streaming CSV reader.
#[derive(Clone, Debug)]
pub struct CsvReader {
    line: usize,
    units: Units,
    units_fixed: bool,
    fields: usize,
    last_t: f64,
}

fn split(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c == ',' || c == ';' || c.is_whitespace())
        .filter(|f| !f.is_empty())
}

impl CsvReader {
    /// A reader assuming `default_units` unless the file names its own.
    pub fn new(default_units: Units) -> Self {
        Self {
            line: 0,
            units: default_units,
            units_fixed: false,
            fields: 0,
            last_t: f64::NEG_INFINITY,
        }
    }

    /// Feeds the next line.
    pub fn feed_line(&mut self, line: &str) -> Result<LineSamples, RecordError> {
        let err = super::next_line(&mut self.line);
        let out = LineSamples::default();
        let trimmed = line.trim();
        if trimmed.is_empty() {
            return Ok(out);
        }
        if let Some(comment) = trimmed.strip_prefix('#') {
            if let Some(u) = comment.trim().strip_prefix("units:") {
                let first = u.split_whitespace().next().unwrap_or("");
                if let Some(units) = Units::named_in(first) {
                    self.units = units;
                    self.units_fixed = true;
                }
            }
            return Ok(out);
        }
        let first = split(trimmed).next().unwrap_or("");
        if self.fields == 0 && finite(first, 1).is_err() {
            // A header line.
            if !self.units_fixed {
                if let Some(units) = Units::named_in(trimmed) {
                    self.units = units;
                }
            }
            return Ok(out);
        }
        let mut values = [0.0f64; 4];
        let mut n = 0;
        for (i, field) in split(trimmed).enumerate() {
            let slot = values
                .get_mut(i)
                .ok_or(err(RecordErrorKind::TooManyFields))?;
            *slot = finite(field, i + 1).map_err(err)?;
            n = i + 1;
        }
        if n < 2 {
            return Err(err(RecordErrorKind::BadNumber { field: 2 }));
        }
        if self.fields == 0 {
            self.fields = n;
        } else if n != self.fields {
            return Err(err(RecordErrorKind::FieldCountChanged {
                expected: self.fields,
                found: n,
            }));
        }
        let [t, a1, a2, a3] = values;
        if t <= self.last_t {
            return Err(err(RecordErrorKind::TimeNotIncreasing));
        }
        self.last_t = t;
        let k = self.units.to_mps2();
        let mut out = out;
        out.push(Sample {
            t,
            a: [a1 * k, a2 * k, a3 * k],
            components: (n - 1) as u8,
        })
        .map_err(err)?;
        Ok(out)
    }
}

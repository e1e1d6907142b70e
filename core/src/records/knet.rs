//! NIED K-NET ASCII: 17 header lines (`Sampling Freq(Hz) 100Hz`, `Scale Factor
//! 2000(gal)/8388608`, ...), then integer counts, 8 per line. Acceleration =
//! count × scale (gal) × 0.01 → m/s². The counts carry the recorder's offset;
//! removing it is baseline correction, not reading.

use super::number::finite;
use super::{LineSamples, RecordError, RecordErrorKind, Sample};

/// Header lines of the format.
const HEADER_LINES: usize = 17;

/// Streaming K-NET reader.
#[derive(Clone, Debug, Default)]
pub struct KnetReader {
    line: usize,
    rate_hz: f64,
    scale_gal: f64,
    count: usize,
}

/// The value after the 18-character label of a header line.
fn value(line: &str) -> &str {
    line.get(18..).unwrap_or("").trim()
}

impl KnetReader {
    /// Feeds the next line.
    pub fn feed_line(&mut self, line: &str) -> Result<LineSamples, RecordError> {
        let err = super::next_line(&mut self.line);
        let mut out = LineSamples::default();
        if self.line <= HEADER_LINES {
            if line.starts_with("Sampling Freq") {
                let v = value(line).trim_end_matches("Hz");
                self.rate_hz = finite(v, 2).map_err(|_| err(RecordErrorKind::BadHeader))?;
            } else if line.starts_with("Scale Factor") {
                // "2000(gal)/8388608"
                let v = value(line);
                let (num, den) = v.split_once('/').ok_or(err(RecordErrorKind::BadHeader))?;
                let num = num.trim().trim_end_matches("(gal)");
                let n = finite(num, 2).map_err(|_| err(RecordErrorKind::BadHeader))?;
                let d = finite(den, 2).map_err(|_| err(RecordErrorKind::BadHeader))?;
                if d == 0.0 {
                    return Err(err(RecordErrorKind::BadHeader));
                }
                self.scale_gal = n / d;
            } else if self.line == 1 && !line.starts_with("Origin Time") {
                return Err(err(RecordErrorKind::BadHeader));
            }
            if self.line == HEADER_LINES && (self.rate_hz <= 0.0 || self.scale_gal == 0.0) {
                return Err(err(RecordErrorKind::BadSampling));
            }
            return Ok(out);
        }
        for (i, field) in line.split_whitespace().enumerate() {
            let counts = finite(field, i + 1).map_err(err)?;
            out.push(Sample {
                t: self.count as f64 / self.rate_hz,
                a: [counts * self.scale_gal * 0.01, 0.0, 0.0],
                components: 1,
            })
            .map_err(err)?;
            self.count += 1;
        }
        Ok(out)
    }
}

//! PEER AT2: four header lines, then acceleration values in g, any number per
//! line. Line 4 is either `NPTS=   5372, DT=   .0100 SEC` (NGA-West2) or
//! `   5372    0.0100    NPTS, DT` (the older NGA form).

use super::number::finite;
use super::{LineSamples, RecordError, RecordErrorKind, Sample, G};

/// Streaming AT2 reader.
#[derive(Clone, Debug, Default)]
pub struct At2Reader {
    line: usize,
    npts: usize,
    dt: f64,
    count: usize,
}

/// NPTS and DT from line 4 in either form.
fn npts_dt(line: &str) -> Option<(usize, f64)> {
    if contains_ignore_case(line, "NPTS=") {
        // NPTS=   5372, DT=   .0100 SEC
        let mut npts = None;
        let mut dt = None;
        for part in line.split(',') {
            let Some((key, value)) = part.split_once('=') else {
                continue;
            };
            let (key, value) = (key.trim(), value.trim());
            let number = value.split_whitespace().next()?;
            if key.eq_ignore_ascii_case("NPTS") {
                npts = number.parse::<usize>().ok();
            } else if key.eq_ignore_ascii_case("DT") {
                dt = finite(number, 2).ok();
            }
        }
        Some((npts?, dt?))
    } else {
        let mut it = line.split_whitespace();
        let npts = it.next()?.parse::<usize>().ok()?;
        let dt = finite(it.next()?, 2).ok()?;
        Some((npts, dt))
    }
}

/// ASCII case-insensitive substring test.
pub(super) fn contains_ignore_case(haystack: &str, key: &str) -> bool {
    let (h, k) = (haystack.as_bytes(), key.as_bytes());
    h.windows(k.len()).any(|w| w.eq_ignore_ascii_case(k))
}

impl At2Reader {
    /// Feeds the next line.
    pub fn feed_line(&mut self, line: &str) -> Result<LineSamples, RecordError> {
        let err = super::next_line(&mut self.line);
        let mut out = LineSamples::default();
        match self.line {
            1..=3 => Ok(out),
            4 => {
                let (npts, dt) = npts_dt(line).ok_or(err(RecordErrorKind::BadHeader))?;
                if dt <= 0.0 {
                    return Err(err(RecordErrorKind::BadSampling));
                }
                self.npts = npts;
                self.dt = dt;
                Ok(out)
            }
            _ => {
                for (i, field) in line.split_whitespace().enumerate() {
                    let v = finite(field, i + 1).map_err(err)?;
                    if self.count >= self.npts {
                        return Err(err(RecordErrorKind::TooManySamples));
                    }
                    out.push(Sample {
                        t: self.count as f64 * self.dt,
                        a: [v * G, 0.0, 0.0],
                        components: 1,
                    })
                    .map_err(err)?;
                    self.count += 1;
                }
                Ok(out)
            }
        }
    }

    /// Samples announced by the header (0 before line 4).
    pub fn npts(&self) -> usize {
        self.npts
    }
}

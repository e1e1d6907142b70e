//! COSMOS V2 (COSMOS Strong-Motion Data Format v1.20, corrected records):
//! one channel per record, in blocks that each announce their own length.
//! - text header: line 1 names the data type in its first 25 characters
//!   (`Corrected acceleration`) and how many text lines there are
//!   (`(Format v01.20 with 13 text lines)`);
//! - `100 Integer-header values follow on 10 lines, Format= (10I8)`, then
//!   those lines (skipped);
//! - `100 Real-header values follow on 20 lines, Format= (5F15.6)`, then
//!   those values, read in their Fortran fields: R62 is the sampling
//!   interval in milliseconds (R34 belongs to the raw record, which may have
//!   been resampled), −999 marks an unknown value;
//! - `N Comment line(s) follow, each starting with a "|":`, then N lines;
//! - the data line `42000 acceleration pts, approx 210 secs,
//!   units=cm/sec2(04),Format=(1E15.6)`: the count, the quantity, the units
//!   code (2 g, 4 cm/s², 10 gal, 11 mg) and the values' Fortran format;
//! - the values, then `End-of-data for Chan …`.
//!
//! Only the first acceleration record of a file is read; velocity and
//! displacement records that may follow it are passed over.

use super::number::finite;
use super::{LineSamples, RecordError, RecordErrorKind, Sample, G};

/// Index (1-based) of the real header's sampling interval \[ms\].
const REAL_DT_MS: usize = 62;

/// A Fortran edit descriptor `(nFw.d)` / `(nEw.d)` / `(nIw)`: fields per line
/// and their width.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Fields {
    per_line: usize,
    width: usize,
}

impl Fields {
    /// Parses the text after `Format=`, e.g. ` (5F15.6)` or `(8(1PE10.4))`
    /// (a scale-factor prefix `1P` is allowed).
    fn parse(text: &str) -> Option<Self> {
        let inner = text.trim().trim_start_matches('(').trim_end_matches(')');
        let inner = inner.trim_start_matches('(');
        let letter = inner.find(['F', 'E', 'I', 'f', 'e', 'i'])?;
        let (count, rest) = inner.split_at(letter);
        let count = count.split(['(', 'P', 'p']).next().unwrap_or("");
        let per_line = if count.trim().is_empty() {
            1
        } else {
            count.trim().parse().ok()?
        };
        let width = rest
            .get(1..)?
            .split(['.', ')'])
            .next()?
            .trim()
            .parse()
            .ok()?;
        (per_line > 0 && width > 0).then_some(Self { per_line, width })
    }

    /// The fields of a line, blank ones as `None`: its fixed-width columns
    /// (fields may touch, "-2.00000-100.00000"), or its whitespace-separated
    /// words when it is not laid out in them (longer than the format's
    /// line, or a column holding two numbers: a free-format line).
    fn split<'l>(&self, line: &'l str) -> impl Iterator<Item = Option<&'l str>> {
        let line = line.trim_end();
        let (w, n) = (self.width, line.len());
        let column = move |k: usize| line.get(k * w..((k + 1) * w).min(n));
        let columns = n.div_ceil(w);
        let fixed = line.is_ascii()
            && n <= self.per_line * w
            && (0..columns).all(|k| column(k).is_some_and(|c| !c.trim().contains(' ')));
        let fixed_fields = (0..columns)
            .filter(move |_| fixed)
            .map(move |k| column(k).map(str::trim).filter(|c| !c.is_empty()));
        let words = line.split_whitespace().filter(move |_| !fixed).map(Some);
        fixed_fields.chain(words)
    }
}

/// Where the reader is in the file.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
enum Block {
    /// The text header.
    #[default]
    Text,
    /// Expecting the integer header's count line.
    IntegerCount,
    /// Integer-header value lines still to skip.
    Integers(usize),
    /// Expecting the real header's count line.
    RealCount,
    /// Real-header values: lines left, and the next value's 1-based index.
    Reals { lines: usize, next: usize },
    /// Expecting the comment count line.
    CommentCount,
    /// Comment lines still to skip.
    Comments(usize),
    /// Expecting the data line.
    DataLine,
    /// Values still to read.
    Values(usize),
    /// After the first acceleration record.
    Done,
}

/// Streaming COSMOS V2 reader.
#[derive(Clone, Debug, Default)]
pub struct CosmosReader {
    line: usize,
    text_lines: usize,
    block: Block,
    header_fields: Fields,
    data_fields: Fields,
    dt: f64,
    scale: f64,
    count: usize,
}

/// The integer before `key` on a line ("13 text lines" → 13 for "text lines").
fn number_before(line: &str, key: &str) -> Option<usize> {
    let at = line.find(key)?;
    line.get(..at)?.split_whitespace().last()?.parse().ok()
}

/// The line's leading integer and the count of lines it announces ("N …
/// follow on M lines, Format= (…)").
fn block_header(line: &str) -> Option<(usize, Fields)> {
    let lines = number_before(line, "lines")?;
    let format = line.split_once("Format")?.1.trim_start_matches([' ', '=']);
    Some((lines, Fields::parse(format)?))
}

/// m/s² per unit of a COSMOS acceleration units code.
fn units_scale(code: u32) -> Option<f64> {
    match code {
        2 => Some(G),
        4 | 10 => Some(0.01),
        11 => Some(G * 1e-3),
        _ => None,
    }
}

impl CosmosReader {
    /// Feeds the next line.
    pub fn feed_line(&mut self, line: &str) -> Result<LineSamples, RecordError> {
        let err = super::next_line(&mut self.line);
        let bad = err(RecordErrorKind::BadHeader);
        let mut out = LineSamples::default();
        match self.block {
            Block::Text => {
                if self.line == 1 {
                    if !line.get(..25).unwrap_or(line).contains("acceleration") {
                        return Err(bad);
                    }
                    self.text_lines = number_before(line, "text lines").ok_or(bad)?;
                }
                if self.line >= self.text_lines {
                    self.block = Block::IntegerCount;
                }
            }
            Block::IntegerCount => {
                let (lines, _) = block_header(line).ok_or(bad)?;
                self.block = Block::Integers(lines);
                self.after_integers();
            }
            Block::Integers(left) => {
                self.block = Block::Integers(left.saturating_sub(1));
                self.after_integers();
            }
            Block::RealCount => {
                let (lines, fields) = block_header(line).ok_or(bad)?;
                self.header_fields = fields;
                if lines == 0 {
                    // No real header: no sampling interval either.
                    return Err(err(RecordErrorKind::BadSampling));
                }
                self.block = Block::Reals { lines, next: 1 };
            }
            Block::Reals { lines, mut next } => {
                // A blank field is a value too (unknown): counting it keeps
                // R62 where it is.
                for (i, field) in self.header_fields.split(line).enumerate() {
                    if next == REAL_DT_MS {
                        let ms = finite(field.unwrap_or(""), i + 1).map_err(err)?;
                        if ms <= 0.0 {
                            return Err(err(RecordErrorKind::BadSampling));
                        }
                        self.dt = ms * 1e-3;
                    }
                    next += 1;
                }
                self.block = if lines <= 1 {
                    if self.dt <= 0.0 {
                        return Err(err(RecordErrorKind::BadSampling));
                    }
                    Block::CommentCount
                } else {
                    Block::Reals {
                        lines: lines - 1,
                        next,
                    }
                };
            }
            Block::CommentCount => {
                let n = number_before(line, "Comment").ok_or(bad)?;
                self.block = if n == 0 {
                    Block::DataLine
                } else {
                    Block::Comments(n)
                };
            }
            Block::Comments(left) => {
                self.block = if left <= 1 {
                    Block::DataLine
                } else {
                    Block::Comments(left - 1)
                };
            }
            Block::DataLine => {
                let npts = number_before(line, "acceleration").ok_or(bad)?;
                let units = line.split_once("units=").ok_or(bad)?.1;
                let code = units
                    .split_once('(')
                    .and_then(|(_, r)| r.split_once(')'))
                    .and_then(|(c, _)| c.trim().parse::<u32>().ok())
                    .ok_or(bad)?;
                self.scale = units_scale(code).ok_or(bad)?;
                let format = line
                    .split_once("Format")
                    .ok_or(bad)?
                    .1
                    .trim_start_matches([' ', '=']);
                self.data_fields = Fields::parse(format).ok_or(bad)?;
                self.block = Block::Values(npts);
            }
            Block::Values(0) | Block::Done => self.block = Block::Done,
            Block::Values(left) => {
                if line.trim_start().starts_with("End-of-data") {
                    return Err(err(RecordErrorKind::TooFewSamples { missing: left }));
                }
                let mut left = left;
                for (i, field) in self.data_fields.split(line).enumerate() {
                    // Blank columns (a short last line) hold nothing.
                    let Some(field) = field else { continue };
                    if left == 0 {
                        return Err(err(RecordErrorKind::TooManySamples));
                    }
                    let v = finite(field, i + 1).map_err(err)?;
                    out.push(Sample {
                        t: self.count as f64 * self.dt,
                        a: [v * self.scale, 0.0, 0.0],
                        components: 1,
                    })
                    .map_err(err)?;
                    self.count += 1;
                    left -= 1;
                }
                self.block = Block::Values(left);
            }
        }
        Ok(out)
    }

    /// After the integer header's last line, the real header follows.
    fn after_integers(&mut self) {
        if self.block == Block::Integers(0) {
            self.block = Block::RealCount;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing, clippy::unwrap_used)]
    use super::*;

    /// A V2 acceleration record laid out as the format prescribes (header
    /// values invented; R62 = 10 ms; cm/s² in 8F10.5), followed by a
    /// velocity record that must be ignored.
    fn fixture(dt_ms: &str, units: &str, values: &str) -> std::string::String {
        let mut s = std::string::String::new();
        let text = [
            "Corrected acceleration    (Format v01.20 with 13 text lines) Src: test",
            "Record of Test Earthquake of Mon Jan  1, 2024 00:00 UTC",
            "Hypocenter: 35.000 -120.000 H= 10km Mw=6.0",
            "Origin: 01/01/2024, 00:00:00.0 UTC (test)",
            "Statn No: 01-00001 Code:XX-TST  Test network  Test station",
            "Coords: 35.100 -120.100   Site geology: unknown",
            "Recorder: test s/n 1 ( 3 Chns of  3 at Sta) Sensor: test",
            "Rcrd start time: 1/ 1/2024, 00:00:00.000 UTC (Q=5) RcrdId: test",
            "Sta Chan   1: 360 deg (Rcrdr Chan  1) Location: ground",
            "Raw record length = 0.05 sec, Uncor max = -999.0 cm/s2 at -999.0 sec",
            "Processed: 01/01/24 Max = 2.000 cm/sec2 at 0.030 sec",
            "Record filtered below 0.10 Hz (periods over 10.0 secs) and above 25.0 Hz",
            "Values used when parameter or data value is unknown/unspecified:   -999, -999.00",
        ];
        for l in text {
            s.push_str(l);
            s.push('\n');
        }
        s.push_str(" 100 Integer-header values follow on  10 lines, Format= (10I8)\n");
        for _ in 0..10 {
            s.push_str("       2       1       4     120    -999    -999    -999    -999    -999    -999\n");
        }
        s.push_str(" 100 Real-header values follow on  20 lines, Format= (5F15.6)\n");
        for line in 0..20 {
            for k in 0..5 {
                let index = line * 5 + k + 1;
                let field = if index == 62 {
                    dt_ms
                } else {
                    "    -999.000000"
                };
                s.push_str(field);
            }
            s.push('\n');
        }
        s.push_str("   2 Comment line(s) follow, each starting with a \"|\":\n");
        s.push_str("| test record\n|<SCNL>TST.HNZ.XX.--\n");
        s.push_str("       5 acceleration pts, approx    0 secs, units=");
        s.push_str(units);
        s.push_str(",Format=(8F10.5)\n");
        s.push_str(values);
        s.push_str("End-of-data for Chan  1 acceleration\n");
        s.push_str("Velocity data             (Format v01.20 with 13 text lines)\n");
        s.push_str("   1.00000   2.00000\n");
        s
    }

    fn read(text: &str) -> Result<[f64; 10], RecordError> {
        let mut r = CosmosReader::default();
        let mut got = [0.0; 10];
        let mut n = 0;
        for line in text.lines() {
            for s in r.feed_line(line)?.as_slice() {
                got[n] = s.t;
                got[n + 5] = s.a[0];
                n += 1;
            }
        }
        assert_eq!(n, 5);
        Ok(got)
    }

    #[test]
    fn reads_the_acceleration_record_in_its_units() {
        // Fixed-width fields that touch (no blank between them) as well.
        let text = fixture(
            "      10.000000",
            "cm/sec2(04)",
            "   1.00000  -2.00000-100.00000\n   0.50000   0.25000\n",
        );
        let got = read(&text).unwrap();
        for (i, t) in got[..5].iter().enumerate() {
            assert!((t - 0.01 * i as f64).abs() < 1e-15);
        }
        assert_eq!(&got[5..], &[0.01, -0.02, -1.0, 0.005, 0.0025]);
        let g = read(&fixture(
            "      10.000000",
            "g(02)",
            "   1.00000   0.00000   0.00000   0.00000   0.00000\n",
        ))
        .unwrap();
        assert_eq!(g[5], G);
    }

    #[test]
    fn a_bad_line_is_named() {
        let e = read(&fixture("    -999.000000", "cm/sec2(04)", "   1.00000\n")).unwrap_err();
        assert_eq!(e.kind, RecordErrorKind::BadSampling);
        // The real-header line that holds R62 (values 61–65).
        assert_eq!(e.line, 13 + 11 + 1 + 13);
        let e = read(&fixture("      10.000000", "cm/sec(05)", "   1.00000\n")).unwrap_err();
        assert_eq!(e.kind, RecordErrorKind::BadHeader);
        let e = read(&fixture(
            "      10.000000",
            "cm/sec2(04)",
            "   1.00000   x.00000\n",
        ))
        .unwrap_err();
        assert_eq!(e.kind, RecordErrorKind::BadNumber { field: 2 });
    }

    /// A blank real-header field before R62 is counted (R62 stays R62); a
    /// file that ends its data early says how many values are missing.
    #[test]
    fn blanks_and_short_data_are_handled() {
        let text = fixture(
            "      10.000000",
            "cm/sec2(04)",
            "   1.00000   2.00000   3.00000   4.00000   5.00000\n",
        );
        // Blank out R61 (the field before R62) on its line.
        let blanked = text.replacen(
            "    -999.000000      10.000000",
            concat!("               ", "      10.000000"),
            1,
        );
        assert_ne!(blanked, text);
        let got = read(&blanked).unwrap();
        assert!((got[1] - 0.01).abs() < 1e-15);
        let short = fixture("      10.000000", "cm/sec2(04)", "   1.00000   2.00000\n");
        let mut r = CosmosReader::default();
        let e = short
            .lines()
            .map(|l| r.feed_line(l))
            .find_map(Result::err)
            .unwrap();
        assert_eq!(e.kind, RecordErrorKind::TooFewSamples { missing: 3 });
    }

    #[test]
    fn free_format_lines_split_on_white_space() {
        let f = Fields {
            per_line: 8,
            width: 10,
        };
        let got: std::vec::Vec<_> = f.split("1.0 2.0").collect();
        assert_eq!(got, [Some("1.0"), Some("2.0")]);
        let got: std::vec::Vec<_> = f.split("   1.00000-100.00000          ").collect();
        assert_eq!(got, [Some("1.00000"), Some("-100.00000")]);
        let got: std::vec::Vec<_> = f.split("             1.00000").collect();
        assert_eq!(got, [None, Some("1.00000")]);
    }

    #[test]
    fn fortran_formats_parse() {
        assert_eq!(
            Fields::parse("(5F15.6)"),
            Some(Fields {
                per_line: 5,
                width: 15
            })
        );
        assert_eq!(
            Fields::parse(" (1E15.6)"),
            Some(Fields {
                per_line: 1,
                width: 15
            })
        );
        assert_eq!(Fields::parse("(8(1PE10.4))").map(|f| f.width), Some(10));
        assert_eq!(Fields::parse("(garbage)"), None);
    }
}

//! Streaming accelerogram readers (README, "CLI"), `no_std` and allocation-free:
//! the caller feeds one line at a time and receives the samples that line
//! completes, in m/s². Formats: PEER AT2 (both forms of line 4), NIED K-NET
//! ASCII, COSMOS V2, plain CSV (time plus one to three components, with or without a
//! header) and the commented CSV of the project's ground-motion data. A bad
//! line gives a [`RecordError`] with its line number and the reason; nothing
//! already returned is taken back.

mod at2;
mod cosmos;
mod csv;
mod knet;
mod number;

pub use at2::At2Reader;
pub use cosmos::CosmosReader;
pub use csv::{CsvReader, Units};
pub use knet::KnetReader;

use crate::G;

/// Most samples one line can complete (K-NET: 8 per line; COSMOS files
/// written as (10F8.5): 10).
pub const MAX_SAMPLES_PER_LINE: usize = 10;

/// One sample of a record: time and up to three components in file order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Time from the start of the record \[s\].
    pub t: f64,
    /// Components \[m/s²\]; only the first `components` are meaningful.
    pub a: [f64; 3],
    /// Number of components (1–3).
    pub components: u8,
}

/// The samples a line completed (at most `MAX_SAMPLES_PER_LINE`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LineSamples {
    samples: heapless::Vec<Sample, MAX_SAMPLES_PER_LINE>,
}

impl LineSamples {
    fn push(&mut self, s: Sample) -> Result<(), RecordErrorKind> {
        self.samples
            .push(s)
            .map_err(|_| RecordErrorKind::TooManyFields)
    }

    /// The samples, in time order.
    pub fn as_slice(&self) -> &[Sample] {
        &self.samples
    }
}

/// What is wrong with a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordErrorKind {
    /// A header line is not what the format requires.
    BadHeader,
    /// A field is not a number.
    BadNumber {
        /// 1-based field index on the line.
        field: usize,
    },
    /// A value is NaN or infinite.
    NonFinite {
        /// 1-based field index.
        field: usize,
    },
    /// A line has more fields than the format allows.
    TooManyFields,
    /// A CSV line has a different number of fields from the first data line.
    FieldCountChanged {
        /// Fields on the first data line.
        expected: usize,
        /// Fields on this line.
        found: usize,
    },
    /// Time does not increase.
    TimeNotIncreasing,
    /// More samples than the header's NPTS.
    TooManySamples,
    /// The data ended before the header's count of samples.
    TooFewSamples {
        /// Samples still announced.
        missing: usize,
    },
    /// The sampling interval or frequency is not positive.
    BadSampling,
}

/// A bad line: its 1-based number and the reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecordError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub kind: RecordErrorKind,
}

impl core::fmt::Display for RecordError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let l = self.line;
        match self.kind {
            RecordErrorKind::BadHeader => {
                write!(f, "line {l}: header line not in the expected format")
            }
            RecordErrorKind::BadNumber { field } => {
                write!(f, "line {l}: field {field} is not a number")
            }
            RecordErrorKind::NonFinite { field } => {
                write!(f, "line {l}: field {field} is not finite")
            }
            RecordErrorKind::TooManyFields => write!(f, "line {l}: too many fields"),
            RecordErrorKind::FieldCountChanged { expected, found } => {
                write!(
                    f,
                    "line {l}: {found} fields where earlier lines have {expected}"
                )
            }
            RecordErrorKind::TimeNotIncreasing => write!(f, "line {l}: time does not increase"),
            RecordErrorKind::TooManySamples => {
                write!(f, "line {l}: more samples than the header's NPTS")
            }
            RecordErrorKind::TooFewSamples { missing } => {
                write!(
                    f,
                    "line {l}: the data ends {missing} samples short of the header's count"
                )
            }
            RecordErrorKind::BadSampling => {
                write!(f, "line {l}: sampling interval is not positive")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for RecordError {}

/// Counts one more line and returns the error constructor for it.
fn next_line(line: &mut usize) -> impl Fn(RecordErrorKind) -> RecordError + Copy {
    *line += 1;
    let line = *line;
    move |kind| RecordError { line, kind }
}

/// A record format, recognised from the first line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// PEER AT2.
    At2,
    /// NIED K-NET ASCII.
    Knet,
    /// COSMOS V2.
    Cosmos,
    /// CSV (plain or commented).
    Csv,
}

impl Format {
    /// Guesses the format from a file's first line.
    pub fn detect(first_line: &str) -> Self {
        let l = first_line.trim_start();
        if l.starts_with("PEER") {
            Self::At2
        } else if l.starts_with("Origin Time") {
            Self::Knet
        } else if l.contains("(Format v") && l.contains("text lines") {
            Self::Cosmos
        } else {
            Self::Csv
        }
    }
}

/// Any of the readers, behind one interface.
#[derive(Clone, Debug)]
pub enum RecordReader {
    /// PEER AT2.
    At2(At2Reader),
    /// K-NET.
    Knet(KnetReader),
    /// COSMOS V2.
    Cosmos(CosmosReader),
    /// CSV.
    Csv(CsvReader),
}

impl RecordReader {
    /// A reader for `format`; `csv_units` applies to CSV files whose header
    /// does not name units.
    pub fn new(format: Format, csv_units: Units) -> Self {
        match format {
            Format::At2 => Self::At2(At2Reader::default()),
            Format::Knet => Self::Knet(KnetReader::default()),
            Format::Cosmos => Self::Cosmos(CosmosReader::default()),
            Format::Csv => Self::Csv(CsvReader::new(csv_units)),
        }
    }

    /// Feeds the next line (without its line terminator).
    pub fn feed_line(&mut self, line: &str) -> Result<LineSamples, RecordError> {
        match self {
            Self::At2(r) => r.feed_line(line),
            Self::Knet(r) => r.feed_line(line),
            Self::Cosmos(r) => r.feed_line(line),
            Self::Csv(r) => r.feed_line(line),
        }
    }
}

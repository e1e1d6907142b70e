//! Why a model package was rejected.

use super::format::SectionId;

/// A package the core refuses to run on. Each variant names the reason; where a
/// value is at fault, the section and the index of the record are given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PackageError {
    /// Shorter than a header, a table and a trailer.
    TooShort {
        /// Bytes present.
        len: usize,
    },
    /// Does not start with `RQMP`.
    BadMagic,
    /// Written by a newer (or unknown) format version.
    UnsupportedVersion {
        /// Version in the file.
        found: u16,
        /// Version this reader understands.
        supported: u16,
    },
    /// The header's length field disagrees with the buffer (truncated or padded).
    LengthMismatch {
        /// Length the header declares.
        declared: usize,
        /// Length of the buffer.
        actual: usize,
    },
    /// The CRC-32 trailer does not match the contents (a flipped byte).
    ChecksumMismatch {
        /// CRC stored in the trailer.
        stored: u32,
        /// CRC computed over the contents.
        computed: u32,
    },
    /// A section id the reader does not know.
    UnknownSection {
        /// Raw id.
        id: u32,
    },
    /// A section appears twice.
    DuplicateSection(SectionId),
    /// A required section is absent.
    MissingSection(SectionId),
    /// A section extends past the end of the contents or is shorter than its layout.
    SectionBounds(SectionId),
    /// A count exceeds the core's compile-time capacity.
    Capacity {
        /// Section holding the count.
        section: SectionId,
        /// Count in the file.
        count: usize,
        /// Capacity of the core.
        max: usize,
    },
    /// Counts in two sections disagree (e.g. modes in the modal and shape sections).
    Inconsistent(SectionId),
    /// A NaN or infinite value.
    NonFinite {
        /// Section holding it.
        section: SectionId,
        /// Index of the value within the section's floats.
        index: usize,
    },
    /// A natural frequency that is not positive.
    NonPositiveFrequency {
        /// Mode index (0-based).
        mode: usize,
    },
    /// A damping ratio that is negative or not finite.
    DampingOutOfRange {
        /// Mode index (0-based).
        mode: usize,
    },
    /// Track segments whose stations do not increase or do not abut.
    StationsNotIncreasing {
        /// Segment index.
        segment: usize,
    },
    /// A dominant-direction byte that names no direction.
    BadDirection {
        /// Mode index.
        mode: usize,
    },
    /// A vehicle record whose matrices are not symmetric, or whose mass matrix has
    /// a negative diagonal.
    BadVehicleMatrix {
        /// Vehicle type index.
        vehicle: usize,
    },
    /// A name field that is not UTF-8.
    BadName(SectionId),
    /// A limit that is not positive.
    BadLimit {
        /// Index in the limits section.
        index: usize,
    },
}

impl core::fmt::Display for PackageError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TooShort { len } => write!(f, "package too short ({len} bytes)"),
            Self::BadMagic => write!(f, "not a model package (magic is not RQMP)"),
            Self::UnsupportedVersion { found, supported } => write!(
                f,
                "package format version {found} is not supported (this reader knows {supported})"
            ),
            Self::LengthMismatch { declared, actual } => write!(
                f,
                "package length mismatch: header says {declared} bytes, buffer has {actual} (truncated?)"
            ),
            Self::ChecksumMismatch { stored, computed } => write!(
                f,
                "package checksum mismatch: stored CRC-32 {stored:08x}, contents give {computed:08x} (corrupted)"
            ),
            Self::UnknownSection { id } => write!(f, "unknown section id {id}"),
            Self::DuplicateSection(s) => write!(f, "section {s:?} appears twice"),
            Self::MissingSection(s) => write!(f, "required section {s:?} is missing"),
            Self::SectionBounds(s) => write!(f, "section {s:?} is out of bounds or too short"),
            Self::Capacity { section, count, max } => write!(
                f,
                "section {section:?}: count {count} exceeds the core's capacity {max}"
            ),
            Self::Inconsistent(s) => write!(f, "section {s:?}: counts disagree with other sections"),
            Self::NonFinite { section, index } => {
                write!(f, "section {section:?}: value {index} is not finite")
            }
            Self::NonPositiveFrequency { mode } => {
                write!(f, "mode {mode}: natural frequency is not positive")
            }
            Self::DampingOutOfRange { mode } => {
                write!(f, "mode {mode}: damping ratio is negative or not finite")
            }
            Self::StationsNotIncreasing { segment } => write!(
                f,
                "track segment {segment}: stations do not increase or segments do not abut"
            ),
            Self::BadDirection { mode } => write!(f, "mode {mode}: unknown dominant direction"),
            Self::BadVehicleMatrix { vehicle } => write!(
                f,
                "vehicle type {vehicle}: matrices not symmetric or mass not positive"
            ),
            Self::BadName(s) => write!(f, "section {s:?}: a name is not UTF-8"),
            Self::BadLimit { index } => write!(f, "limit {index} is not positive"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for PackageError {}

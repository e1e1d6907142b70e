//! Why a model package was rejected.

use super::format::SectionId;
use crate::contact::TableError;

/// The field of the contact section at fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactField {
    /// No tables, or more than one per vehicle type.
    TableCount,
    /// Unknown flags.
    Flags,
    /// A shear modulus, friction, creep speed, yaw inertia or sub-step not
    /// positive, or a yaw stiffness or damping negative.
    Constants,
    /// A rail mass, pad stiffness or bending length not positive, or a pad
    /// damping negative.
    Track,
    /// A vehicle type with wheels has no table of its wheel radius: the
    /// tables were built for another wheel (the index is the vehicle type).
    NoTableForWheel,
    /// Rail-level shapes without pads, of other stations or columns than
    /// the package's Shapes, cut short, or not finite.
    RailShapes,
}

impl ContactField {
    /// Name of the field in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::TableCount => "table count",
            Self::Flags => "flags",
            Self::Constants => "contact constants",
            Self::Track => "rail support",
            Self::NoTableForWheel => {
                "table for the vehicle's wheel radius (none: built for another wheel)"
            }
            Self::RailShapes => "rail-level shapes",
        }
    }
}

/// The field of the local-basis section at fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LocalField {
    /// No interface or no shape columns.
    Counts,
    /// Its segment count differs from the track's, or a track segment has
    /// other than two stations (the kernel table's layout).
    Segments,
    /// Rayleigh coefficients negative.
    Damping,
    /// The factor's dt differs from the provenance's (or is not positive).
    TimeStep,
    /// A mode's eigenvalue is negative or not finite.
    ModeEigenvalue,
    /// A Newmark diagonal or factor pivot that is not positive: the interface
    /// matrix is not positive definite.
    NotPositiveDefinite,
    /// A mode's coupling entries do not follow the previous mode's.
    CouplingRange,
    /// A coupling entry names an interface DOF out of range.
    InterfaceIndex,
    /// A profile row starts after its diagonal or does not follow the row before.
    Profile,
    /// A factor value is not finite, or the factor does not solve the stored matrices.
    Factor,
    /// A shape column names a coordinate out of range.
    ColumnIndex,
    /// A segment (part of a span) has no shape columns at all.
    EmptySegment,
    /// The kernel table differs from the Shapes section it lays out.
    Kernel,
}

impl LocalField {
    /// Name of the field in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Counts => "counts",
            Self::Segments => "segment count",
            Self::Damping => "rayleigh damping",
            Self::TimeStep => "factor time step",
            Self::ModeEigenvalue => "mode eigenvalue",
            Self::NotPositiveDefinite => "newmark matrix (not positive definite)",
            Self::CouplingRange => "mode coupling range",
            Self::InterfaceIndex => "coupling interface index",
            Self::Profile => "interface profile",
            Self::Factor => "interface factor",
            Self::ColumnIndex => "segment column index",
            Self::EmptySegment => "segment without shapes",
            Self::Kernel => "kernel table (differs from the shape tables)",
        }
    }
}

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
        /// Index in the limits section (`LIMIT_NAMES` names it).
        index: usize,
    },
    /// A limit names a standard this reader does not know.
    UnknownStandard {
        /// Index in the limits section (`LIMIT_NAMES` names it).
        index: usize,
        /// The stored code.
        code: u32,
    },
    /// The limits' decision form is neither standard nor instantaneous.
    BadDecisionForm(u32),
    /// The local-basis section is inconsistent.
    Local {
        /// The field at fault.
        field: LocalField,
        /// Index of the record (mode, entry, interface row or segment).
        index: usize,
    },
    /// A package carries both bases, or neither.
    BasisAmbiguous,
    /// The contact section is inconsistent.
    Contact {
        /// The field at fault.
        field: ContactField,
        /// The record (table or vehicle type) it concerns.
        index: usize,
    },
    /// A contact table was refused.
    ContactTable {
        /// Table index in the section.
        table: usize,
        /// What is wrong with it.
        error: TableError,
    },
}

impl core::fmt::Display for PackageError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TooShort { len } => write!(f, "package too short ({len} bytes)"),
            Self::BadMagic => write!(f, "not a model package (magic is not RQMP)"),
            Self::UnsupportedVersion { found, supported } => write!(
                f,
                "package format version {found} is not supported (this reader knows {supported}); rebuild it with `railquake build`"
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
            Self::BadLimit { index } => write!(f, "limit {} is not positive", limit_name(*index)),
            Self::UnknownStandard { index, code } => write!(
                f,
                "limit {}: standard code {code} is not one this reader knows",
                limit_name(*index)
            ),
            Self::BadDecisionForm(code) => write!(
                f,
                "limits: decision form {code} is neither 0 (standard) nor 1 (instantaneous)"
            ),
            Self::Local { field, index } => {
                write!(f, "section Local: {} at record {index} is not valid", field.name())
            }
            Self::Contact { field, index } => {
                write!(f, "section Contact: {} at record {index} is not valid", field.name())
            }
            Self::ContactTable { table, error } => {
                write!(f, "section Contact, table {table}: {error}")
            }
            Self::BasisAmbiguous => write!(
                f,
                "a package holds exactly one basis: section Modal (global) or Local, not both or neither"
            ),
        }
    }
}

/// The name of limit `index` (its index if there is none).
fn limit_name(index: usize) -> &'static str {
    super::limits::LIMIT_NAMES
        .get(index)
        .copied()
        .unwrap_or("(beyond the known limits)")
}

#[cfg(feature = "std")]
impl std::error::Error for PackageError {}

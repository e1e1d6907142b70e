//! Byte layout of a model package, format version 2. The writer in
//! `railquake-rom` and the reader here share these constants, so the layout is
//! written down exactly once.
//!
//! ```text
//! header   magic "RQMP" | version u16 | reserved u16 | file length u32 | section count u32
//! table    section count × (id u32 | offset u32 | length u32)
//! sections at their offsets, in any order, each at most once
//! trailer  CRC-32 (IEEE) u32 of every byte before it
//! ```
//! All integers and floats are little endian; floats are IEEE-754 `f64`,
//! except the contact tables' rows (`f32`, see `contact::table`).
//! Fixed-size names are UTF-8, NUL-padded to [`NAME_LEN`] bytes.

/// The four bytes every package starts with.
pub const MAGIC: [u8; 4] = *b"RQMP";
/// The format version this reader understands (and the writer writes).
/// Version 2 added the span-local basis (section [`SectionId::Local`]) and
/// per-segment shape columns; version 3 the limits of the standard forms,
/// each limit's standard and the form that decides. Older packages must be
/// rebuilt.
pub const FORMAT_VERSION: u16 = 3;
/// Header bytes before the section table.
pub const HEADER_LEN: usize = 16;
/// Bytes per section-table entry.
pub const SECTION_ENTRY_LEN: usize = 12;
/// Bytes of the CRC trailer.
pub const TRAILER_LEN: usize = 4;
/// Length of fixed-size name fields.
pub const NAME_LEN: usize = 32;

/// Section identifiers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum SectionId {
    /// Where the package came from (hash of the source TOML, builder, dt).
    Provenance = 1,
    /// ω, ζ, Γ per mode of the global basis (a package carries either this
    /// or [`SectionId::Local`]).
    Modal = 2,
    /// Track segments and stations (curvature, cant, eccentricity).
    Track = 3,
    /// Mode-shape tables φ_y, φ_z, φ_θ with first and second derivatives.
    Shapes = 4,
    /// Named observation points on the deck.
    Observe = 5,
    /// Default safety limits.
    Limits = 6,
    /// Vehicle types (matrices, static loads, car-body output points).
    Vehicles = 7,
    /// Optional: track irregularities along the bridge and its approaches, and
    /// wheel hunting.
    Irregularity = 8,
    /// The span-local basis: reduced matrices, Newmark factor and the reduced
    /// coordinates of each track segment's shape columns.
    Local = 9,
    /// Optional: the nonlinear wheel–rail contact (its constants, the rail
    /// on its pads, and one contact table per wheel radius).
    Contact = 10,
}

impl SectionId {
    /// Every section a package may carry. `Irregularity` and `Contact` are
    /// optional, and exactly one of `Modal` (global basis) and `Local` is
    /// present.
    pub const ALL: [SectionId; 10] = [
        SectionId::Provenance,
        SectionId::Modal,
        SectionId::Track,
        SectionId::Shapes,
        SectionId::Observe,
        SectionId::Limits,
        SectionId::Vehicles,
        SectionId::Irregularity,
        SectionId::Local,
        SectionId::Contact,
    ];

    /// The id for a raw table value, if known.
    pub fn from_raw(raw: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|s| *s as u32 == raw)
    }
}

/// Provenance: sha256 \[32\] | builder \[NAME\] | bridge name \[NAME\] |
/// basis coordinate count u32 (modes of the global basis, or modes plus
/// interface DOFs of the local one) | reserved u32 | dt f64 | rail height f64.
pub const PROVENANCE_LEN: usize = 32 + 2 * NAME_LEN + 4 + 4 + 8 + 8;

/// Modal header: mode count u32 | reserved u32.
pub const MODAL_HEADER_LEN: usize = 8;
/// Per mode: ω \[rad/s\] | ζ | Γ_x Γ_y Γ_z \[kg^½\] | effective-mass ratios x y z |
/// dominant direction u8 | 7 padding bytes.
pub const MODE_RECORD_LEN: usize = 8 * 8 + 8;

/// Track header: segment count u32 | station count u32 | track length on the bridge
/// \[m\] f64 | rail height above the girder shear centre \[m\] f64.
pub const TRACK_HEADER_LEN: usize = 24;
/// Per segment: s of its first station \[m\] f64 | station spacing \[m\] f64 |
/// index of its first station u32 | station count u32.
pub const SEGMENT_RECORD_LEN: usize = 24;
/// Per station: curvature 1/R \[1/m\] (positive: curve to the left) | cant \[m\]
/// (outer rail raised) | eccentricity e \[m\] (track centre left of girder centreline).
pub const STATION_RECORD_LEN: usize = 24;

/// Shapes header: station count u32 | columns per row u32 (the mode count
/// of a global basis, the width of the local one).
pub const SHAPES_HEADER_LEN: usize = 8;
/// Rows per station: φ_y φ_y' φ_y'' φ_z φ_z' φ_z'' φ_θ φ_θ' φ_θ'' (m or rad per
/// unit coordinate, derivatives per metre of s). Each row holds one value
/// per column, so that a station is 9 contiguous rows (`[station][row][column]`)
/// and the engine's loops over columns run on contiguous memory. Column k is
/// mode k of a global basis; in a local basis it is the reduced coordinate
/// the segment's column list names.
pub const SHAPE_VALUES: usize = 9;

/// Observe header: point count u32 | reserved u32.
pub const OBSERVE_HEADER_LEN: usize = 8;
/// Per observation point: name \[NAME\] | s \[m\] f64.
pub const OBSERVE_RECORD_LEN: usize = NAME_LEN + 8;

/// Limits: the layout is [`super::limits`]'s (each limit with its
/// standard, and the form that decides).
pub const LIMITS_LEN: usize = super::limits::LIMITS_LEN;

/// Irregularity header: sample count u32 | reserved u32 | s of the first
/// sample \[m\] (negative on the approach) | sample spacing \[m\] | hunting
/// amplitude A_h \[m\] (0: no hunting) | hunting wavelength L_h \[m\] | hunting
/// phase α \[rad\] | conicity λ; then per sample: vertical profile z, alignment
/// y, cross level c \[m\].
pub const IRREGULARITY_HEADER_LEN: usize = 8 + 6 * 8;
/// Per irregularity sample: z, y, c.
pub const IRREGULARITY_RECORD_LEN: usize = 24;

/// Contact header: table count u32 | flags u32 ([`CONTACT_HAS_TRACK`]) |
/// [`CONTACT_CONSTANTS`] f64: shear modulus G \[Pa\], friction μ, smallest
/// creep speed \[m/s\], wheelset yaw inertia \[kg m²\], yaw stiffness
/// \[N m/rad\], yaw damping \[N m s/rad\], largest contact sub-step \[s\];
/// the rail under a wheel: mass lateral, vertical \[kg\], pads' lateral
/// stiffness \[N/m\] and damping \[N s/m\], vertical stiffness and damping,
/// the rail's characteristic lengths 1/β lateral, vertical \[m\] (zeros
/// without the flag). Then per table: blob length u32 | reserved u32 | the
/// blob of `contact::table` (its rows are f32). Then, with
/// [`CONTACT_HAS_RAIL_SHAPES`], the rail-level shapes: length u32 |
/// reserved u32 | a block laid out as the Shapes section (its header and
/// rows, the same stations and columns), each row the deck's blended by the
/// rail's bending (docs/engine.md, "Nonlinear contact").
pub const CONTACT_HEADER_LEN: usize = 8 + 8 * CONTACT_CONSTANTS;
/// f64 constants in the contact header.
pub const CONTACT_CONSTANTS: usize = 15;
/// Contact flag: the rail stands on pads (otherwise it follows the deck).
pub const CONTACT_HAS_TRACK: u32 = 1;
/// Contact flag: the section ends with the rail-level shapes (with
/// [`CONTACT_HAS_TRACK`] only).
pub const CONTACT_HAS_RAIL_SHAPES: u32 = 2;

/// Vehicles header: type count u32 | reserved u32.
pub const VEHICLES_HEADER_LEN: usize = 8;
/// Per vehicle type, fixed part: record length u32 | free DOFs u32 |
/// track-following bodies u32 | car-body output points u32 | name \[NAME\] |
/// length \[m\] | wheel radius \[m\] | contact half-spacing b \[m\] | total mass \[kg\].
pub const VEHICLE_FIXED_LEN: usize = 16 + NAME_LEN + 4 * 8;

/// Local header: modes u32 | interface DOFs u32 | coupling entries u32 |
/// profile entries u32 | shape columns per segment u32 | segment count u32 |
/// reserved u32 × 2 | Rayleigh α \[1/s\] f64 | Rayleigh β \[s\] f64 | dt of the
/// factor \[s\] f64 | reserved f64. Then, in order:
/// - per coordinate (modes, then interface DOFs): Γ̂_x, Γ̂_y, Γ̂_z \[kg\];
/// - per mode: λ = ω² \[rad²/s²\] | Newmark diagonal D = a0 + a1(α + βλ) + λ |
///   first coupling entry u32 | coupling entry count u32;
/// - per coupling entry: interface DOF u32 | reserved u32 | M̂ value;
/// - per interface DOF: first profile column u32 | offset of its profile
///   row u32 (rows stored from the first column to the diagonal);
/// - K̄, M̄ and the LDLᵀ factor of the interface Schur complement (L below
///   the diagonal, D on it), each over the profile;
/// - per track segment: its shape columns' coordinates, u32 each
///   ([`LOCAL_PADDING`] for an unused column);
/// - per track segment and shape column, the [`LOCAL_KERNEL_VALUES`] values
///   the engine's wheelset kernel reads: φ and φ' (y, z, θ) at the
///   segment's first station, then at its second (the same numbers as the
///   Shapes section, laid out column by column so that one contiguous read
///   serves a column).
pub const LOCAL_HEADER_LEN: usize = 8 * 4 + 4 * 8;
/// Per mode of a local basis.
pub const LOCAL_MODE_RECORD_LEN: usize = 24;
/// Per mass-coupling entry of a local basis.
pub const LOCAL_COUPLING_RECORD_LEN: usize = 16;
/// Per interface DOF of a local basis.
pub const LOCAL_INTERFACE_RECORD_LEN: usize = 8;
/// Values per column in a local basis's kernel table: (φ_y, φ_z, φ_θ),
/// then (φ'_y, φ'_z, φ'_θ), at the first station, then at the second.
pub const LOCAL_KERNEL_VALUES: usize = 12;
/// A shape column that holds no coordinate (its shape values are zero).
pub const LOCAL_PADDING: u32 = u32::MAX;

/// Capacities the core is built for; a package that exceeds one is rejected.
pub mod capacity {
    /// Bridge modes of a global basis.
    pub const MAX_MODES: usize = 128;
    /// Reduced coordinates of a local basis (a 100-span viaduct needs about
    /// 2000).
    pub const MAX_LOCAL_COORDINATES: usize = 2048;
    /// Shape columns per segment of a local basis.
    pub const MAX_LOCAL_COLUMNS: usize = 64;
    /// Profile entries of a local basis's interface matrices.
    pub const MAX_LOCAL_PROFILE: usize = 1 << 20;
    /// Track stations over all segments.
    pub const MAX_STATIONS: usize = 1 << 15;
    /// Track segments (one per girder element).
    pub const MAX_SEGMENTS: usize = 1 << 14;
    /// Free DOFs of one vehicle type.
    pub const MAX_VEHICLE_FREE_DOFS: usize = 32;
    /// Track-following bodies (wheelsets, contact points) of one vehicle type.
    pub const MAX_TRACK_BODIES: usize = 8;
    /// Car-body output points of one vehicle type.
    pub const MAX_CARBODY_POINTS: usize = 4;
    /// Vehicle types in one package.
    pub const MAX_VEHICLE_TYPES: usize = 16;
    /// Observation points on the deck.
    pub const MAX_OBSERVE_POINTS: usize = 64;
    /// Irregularity samples.
    pub const MAX_IRREGULARITY_SAMPLES: usize = 1 << 20;
}

/// Layout of one vehicle-type record's variable part, all `f64`, in order.
/// `nf` free DOFs, `nt` track-following bodies, `np` output points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VehicleLayout {
    /// Free DOFs.
    pub nf: usize,
    /// Track-following bodies.
    pub nt: usize,
    /// Car-body output points.
    pub np: usize,
}

/// Which block of a vehicle record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VehicleBlock {
    /// Distance of each track body behind the vehicle's front \[m\]: nt.
    TrackOffsets,
    /// Static rail reaction (H, N, M_θ) per track body \[N, N, N·m\]: nt × 3.
    StaticLoads,
    /// Ground-acceleration influence r_v (columns x, y, z): nf × 3.
    GroundInfluence,
    /// M_vv: nf × nf.
    Mvv,
    /// C_vv: nf × nf.
    Cvv,
    /// K_vv: nf × nf.
    Kvv,
    /// M_ww: 3nt × 3nt.
    Mww,
    /// C_ww: 3nt × 3nt.
    Cww,
    /// K_ww: 3nt × 3nt.
    Kww,
    /// C_vw: nf × 3nt.
    Cvw,
    /// K_vw: nf × 3nt.
    Kvw,
    /// Car-body output rows: np × 2 × nf (lateral row, then vertical row), each
    /// mapping free-DOF accelerations to the point's acceleration.
    CarbodyRows,
}

impl VehicleLayout {
    const ORDER: [VehicleBlock; 12] = [
        VehicleBlock::TrackOffsets,
        VehicleBlock::StaticLoads,
        VehicleBlock::GroundInfluence,
        VehicleBlock::Mvv,
        VehicleBlock::Cvv,
        VehicleBlock::Kvv,
        VehicleBlock::Mww,
        VehicleBlock::Cww,
        VehicleBlock::Kww,
        VehicleBlock::Cvw,
        VehicleBlock::Kvw,
        VehicleBlock::CarbodyRows,
    ];

    /// Number of `f64` in a block.
    pub fn len(&self, block: VehicleBlock) -> usize {
        let (nf, nw, np) = (self.nf, 3 * self.nt, self.np);
        match block {
            VehicleBlock::TrackOffsets => self.nt,
            VehicleBlock::StaticLoads => nw,
            VehicleBlock::GroundInfluence => nf * 3,
            VehicleBlock::Mvv | VehicleBlock::Cvv | VehicleBlock::Kvv => nf * nf,
            VehicleBlock::Mww | VehicleBlock::Cww | VehicleBlock::Kww => nw * nw,
            VehicleBlock::Cvw | VehicleBlock::Kvw => nf * nw,
            VehicleBlock::CarbodyRows => np * 2 * nf,
        }
    }

    /// Offset of a block, in `f64` values from the start of the variable part.
    pub fn offset(&self, block: VehicleBlock) -> usize {
        let mut off = 0;
        for b in Self::ORDER {
            if b == block {
                break;
            }
            off += self.len(b);
        }
        off
    }

    /// Total `f64` values of the variable part.
    pub fn total(&self) -> usize {
        Self::ORDER.iter().map(|b| self.len(*b)).sum()
    }

    /// Bytes of the whole record, fixed part included.
    pub fn record_len(&self) -> usize {
        VEHICLE_FIXED_LEN + 8 * self.total()
    }

    /// The blocks in file order.
    pub fn blocks() -> [VehicleBlock; 12] {
        Self::ORDER
    }
}

/// Dominant direction of a mode, as stored in the modal section.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Direction {
    /// Along the track (x).
    Longitudinal = 0,
    /// Lateral (y).
    Lateral = 1,
    /// Vertical (z).
    Vertical = 2,
    /// Rotation about the track axis.
    Torsion = 3,
}

impl Direction {
    /// From the stored byte.
    pub fn from_raw(raw: u8) -> Option<Self> {
        match raw {
            0 => Some(Self::Longitudinal),
            1 => Some(Self::Lateral),
            2 => Some(Self::Vertical),
            3 => Some(Self::Torsion),
            _ => None,
        }
    }

    /// Lower-case name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Longitudinal => "longitudinal",
            Self::Lateral => "lateral",
            Self::Vertical => "vertical",
            Self::Torsion => "torsion",
        }
    }
}

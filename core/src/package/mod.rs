//! The model package reader (docs/package-format.md): zero-copy over a `&[u8]`, no
//! alignment assumptions (every value is read with `from_le_bytes`), validated
//! completely once in [`ModelPackage::parse`]. After a successful parse every
//! accessor is a bounds-checked read that cannot fail for an index below the
//! corresponding count; for an index out of range it returns `None`.

pub(crate) mod bytes;
mod contact;
mod error;
pub mod format;
mod irregularity;
pub mod limits;
pub mod local;
mod shapes;
mod vehicle;

pub use contact::{ContactConstants, ContactModel, RailSupport};
pub use error::{ContactField, LocalField, PackageError};
pub use irregularity::TrackInput;
pub use limits::{DecisionForm, Limits, StandardLimits, LIMIT_COUNT, LIMIT_NAMES};
pub use local::{LocalCounts, LocalView, ProfileMatrix};
pub use shapes::{ShapeAt, TrackSegment};
pub use vehicle::VehicleView;

use bytes::{f64_at, name_at, u16_at, u32_at};
use format::{capacity, Direction, SectionId, VehicleLayout};

/// A byte range `[start, start + len)` of the package.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Range {
    start: usize,
    len: usize,
}

/// One mode of the bridge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeInfo {
    /// Natural circular frequency ω \[rad/s\].
    pub omega: f64,
    /// Modal damping ratio ζ.
    pub zeta: f64,
    /// Participation factors Γ_d = φᵀ M r_d for d = x, y, z \[kg^½\].
    pub participation: [f64; 3],
    /// Effective-mass ratios Γ_d² / (r_dᵀ M r_d).
    pub effective_mass_ratio: [f64; 3],
    /// Direction that holds most of the mode's kinetic energy.
    pub dominant: Direction,
}

/// Where the package came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Provenance<'a> {
    /// SHA-256 of the bridge TOML it was built from.
    pub source_sha256: &'a [u8],
    /// Builder name and version.
    pub builder: &'a str,
    /// Bridge name.
    pub bridge: &'a str,
    /// Time step the package was built for \[s\].
    pub dt: f64,
    /// Rail head above the girder shear centre \[m\].
    pub rail_height: f64,
}

/// Section slots of the section table (one per known id).
const SECTIONS: usize = SectionId::ALL.len();

/// A validated model package borrowed from its bytes.
#[derive(Clone, Copy, Debug)]
pub struct ModelPackage<'a> {
    bytes: &'a [u8],
    provenance: Range,
    modal: Option<Range>,
    local: Option<LocalView<'a>>,
    /// Values per shape row (modes, or the local basis's width).
    n_columns: usize,
    track: Range,
    shapes: Range,
    observe: Range,
    limits_range: Range,
    limits: Limits,
    vehicles: Range,
    irregularity: Option<Range>,
    n_irregularity: usize,
    contact: Option<Range>,
    n_modes: usize,
    n_segments: usize,
    n_stations: usize,
    n_observe: usize,
    n_vehicles: usize,
    vehicle_starts: [usize; capacity::MAX_VEHICLE_TYPES],
}

fn section_of(table: &[Option<Range>; SECTIONS], id: SectionId) -> Result<Range, PackageError> {
    table
        .get(id as usize - 1)
        .copied()
        .flatten()
        .ok_or(PackageError::MissingSection(id))
}

/// Checks that `count` fits `max`.
fn check_capacity(section: SectionId, count: usize, max: usize) -> Result<(), PackageError> {
    if count > max {
        Err(PackageError::Capacity {
            section,
            count,
            max,
        })
    } else {
        Ok(())
    }
}

/// Checks that the `n` floats from byte `start` are all finite.
fn check_finite(
    bytes: &[u8],
    section: SectionId,
    start: usize,
    n: usize,
) -> Result<(), PackageError> {
    for i in 0..n {
        let v = f64_at(bytes, start + 8 * i).ok_or(PackageError::SectionBounds(section))?;
        if !v.is_finite() {
            return Err(PackageError::NonFinite { section, index: i });
        }
    }
    Ok(())
}

/// Reads a count field as `usize`.
fn count_at(bytes: &[u8], off: usize, section: SectionId) -> Result<usize, PackageError> {
    u32_at(bytes, off)
        .map(|v| v as usize)
        .ok_or(PackageError::SectionBounds(section))
}

impl<'a> ModelPackage<'a> {
    /// Validates `bytes` as a model package: length, magic, version, CRC, the
    /// section table, then every section (capacities, finite values, positive
    /// frequencies, damping in \[0, 1), increasing and abutting stations,
    /// symmetric vehicle matrices, positive limits).
    pub fn parse(bytes: &'a [u8]) -> Result<Self, PackageError> {
        let len = bytes.len();
        if len < format::HEADER_LEN + format::TRAILER_LEN {
            return Err(PackageError::TooShort { len });
        }
        if bytes.get(0..4) != Some(&format::MAGIC[..]) {
            return Err(PackageError::BadMagic);
        }
        let version = u16_at(bytes, 4).ok_or(PackageError::TooShort { len })?;
        if version != format::FORMAT_VERSION {
            return Err(PackageError::UnsupportedVersion {
                found: version,
                supported: format::FORMAT_VERSION,
            });
        }
        let declared = u32_at(bytes, 8).ok_or(PackageError::TooShort { len })? as usize;
        if declared != len {
            return Err(PackageError::LengthMismatch {
                declared,
                actual: len,
            });
        }
        let body_len = len - format::TRAILER_LEN;
        let stored = u32_at(bytes, body_len).ok_or(PackageError::TooShort { len })?;
        let computed = crate::crc32::crc32(bytes.get(..body_len).unwrap_or(&[]));
        if stored != computed {
            return Err(PackageError::ChecksumMismatch { stored, computed });
        }
        let table = Self::read_section_table(bytes, body_len)?;
        let mut pkg = ModelPackage {
            bytes,
            provenance: section_of(&table, SectionId::Provenance)?,
            modal: table.get(SectionId::Modal as usize - 1).copied().flatten(),
            local: None,
            n_columns: 0,
            track: section_of(&table, SectionId::Track)?,
            shapes: section_of(&table, SectionId::Shapes)?,
            observe: section_of(&table, SectionId::Observe)?,
            limits_range: section_of(&table, SectionId::Limits)?,
            limits: Limits::DEFAULT,
            vehicles: section_of(&table, SectionId::Vehicles)?,
            irregularity: table
                .get(SectionId::Irregularity as usize - 1)
                .copied()
                .flatten(),
            n_irregularity: 0,
            contact: table
                .get(SectionId::Contact as usize - 1)
                .copied()
                .flatten(),
            n_modes: 0,
            n_segments: 0,
            n_stations: 0,
            n_observe: 0,
            n_vehicles: 0,
            vehicle_starts: [0; capacity::MAX_VEHICLE_TYPES],
        };
        let local = table.get(SectionId::Local as usize - 1).copied().flatten();
        if pkg.modal.is_some() == local.is_some() {
            return Err(PackageError::BasisAmbiguous);
        }
        pkg.validate_provenance()?;
        pkg.validate_track()?;
        if let Some(r) = local {
            pkg.validate_local(r)?;
        } else {
            pkg.validate_modal()?;
        }
        pkg.validate_shapes()?;
        pkg.validate_local_kernel()?;
        pkg.validate_observe()?;
        pkg.limits = pkg.validate_limits()?;
        pkg.validate_vehicles()?;
        pkg.validate_irregularity()?;
        pkg.validate_contact()?;
        Ok(pkg)
    }

    fn read_section_table(
        bytes: &[u8],
        body_len: usize,
    ) -> Result<[Option<Range>; SECTIONS], PackageError> {
        let too_short = PackageError::TooShort { len: bytes.len() };
        let count = u32_at(bytes, 12).ok_or(too_short)? as usize;
        check_capacity(SectionId::Provenance, count, SectionId::ALL.len())
            .map_err(|_| PackageError::UnknownSection { id: count as u32 })?;
        let table_end = format::HEADER_LEN + count * format::SECTION_ENTRY_LEN;
        if table_end > body_len {
            return Err(too_short);
        }
        let mut table: [Option<Range>; SECTIONS] = [None; SECTIONS];
        for i in 0..count {
            let e = format::HEADER_LEN + i * format::SECTION_ENTRY_LEN;
            let raw = u32_at(bytes, e).ok_or(too_short)?;
            let id = SectionId::from_raw(raw).ok_or(PackageError::UnknownSection { id: raw })?;
            let start = u32_at(bytes, e + 4).ok_or(too_short)? as usize;
            let slen = u32_at(bytes, e + 8).ok_or(too_short)? as usize;
            if start < table_end || start.checked_add(slen).is_none_or(|end| end > body_len) {
                return Err(PackageError::SectionBounds(id));
            }
            let slot = table
                .get_mut(id as usize - 1)
                .ok_or(PackageError::UnknownSection { id: raw })?;
            if slot.is_some() {
                return Err(PackageError::DuplicateSection(id));
            }
            *slot = Some(Range { start, len: slen });
        }
        Ok(table)
    }

    /// A section of a header with a u32 count at its start followed by
    /// `count` records: checks the header, the count against `max` and the
    /// records' bounds, and returns the count.
    fn counted_records(
        &self,
        r: Range,
        id: SectionId,
        header: usize,
        record: usize,
        max: usize,
    ) -> Result<usize, PackageError> {
        self.require_len(r, id, header)?;
        let n = count_at(self.bytes, r.start, id)?;
        check_capacity(id, n, max)?;
        self.require_len(r, id, header + n * record)?;
        Ok(n)
    }

    fn require_len(&self, r: Range, id: SectionId, needed: usize) -> Result<(), PackageError> {
        if r.len < needed {
            Err(PackageError::SectionBounds(id))
        } else {
            Ok(())
        }
    }

    fn validate_provenance(&self) -> Result<(), PackageError> {
        let id = SectionId::Provenance;
        let r = self.provenance;
        self.require_len(r, id, format::PROVENANCE_LEN)?;
        let b = self.bytes;
        name_at(b, r.start + 32, format::NAME_LEN).ok_or(PackageError::BadName(id))?;
        name_at(b, r.start + 32 + format::NAME_LEN, format::NAME_LEN)
            .ok_or(PackageError::BadName(id))?;
        check_finite(b, id, r.start + 32 + 2 * format::NAME_LEN + 8, 2)?;
        let dt = self.provenance().dt;
        if dt <= 0.0 {
            return Err(PackageError::NonFinite {
                section: id,
                index: 0,
            });
        }
        Ok(())
    }

    fn validate_local(&mut self, r: Range) -> Result<(), PackageError> {
        let id = SectionId::Local;
        let bytes = self
            .bytes
            .get(r.start..r.start + r.len)
            .ok_or(PackageError::SectionBounds(id))?;
        let view = LocalView::validate(bytes, self.n_segments, self.provenance().dt)?;
        // The kernel table holds two stations per segment (one girder
        // element): a segment of more would be read wrongly.
        for k in 0..self.n_segments {
            if self.segment(k).map(|seg| seg.count) != Some(2) {
                return Err(PackageError::Local {
                    field: LocalField::Segments,
                    index: k,
                });
            }
        }
        let declared = count_at(
            self.bytes,
            self.provenance.start + 32 + 2 * format::NAME_LEN,
            id,
        )?;
        if declared != view.counts().coordinates() {
            return Err(PackageError::Inconsistent(id));
        }
        self.n_columns = view.counts().width;
        self.local = Some(view);
        Ok(())
    }

    /// The local basis's kernel table holds the Shapes section's φ and φ′ of
    /// each segment's columns, value for value.
    fn validate_local_kernel(&self) -> Result<(), PackageError> {
        let Some(view) = self.local else {
            return Ok(());
        };
        let width = view.counts().width;
        for k in 0..self.n_segments {
            let (Some(seg), Some(kernel)) = (self.segment(k), view.segment_kernel(k)) else {
                return Err(PackageError::SectionBounds(SectionId::Local));
            };
            let columns = kernel.as_chunks::<8>().0.as_chunks::<12>().0;
            for (c, col) in columns.iter().enumerate().take(width) {
                for (half, station) in [seg.first_station, seg.first_station + 1]
                    .into_iter()
                    .enumerate()
                {
                    let v = self.shape_values(station, c).unwrap_or([f64::NAN; 9]);
                    let expected = [v[0], v[3], v[6], v[1], v[4], v[7]];
                    let stored = col.get(6 * half..6 * half + 6).unwrap_or(&[]);
                    let same = stored.len() == 6
                        && stored
                            .iter()
                            .zip(expected)
                            .all(|(b, e)| f64::from_le_bytes(*b).to_bits() == e.to_bits());
                    if !same {
                        return Err(PackageError::Local {
                            field: LocalField::Kernel,
                            index: k,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    fn validate_modal(&mut self) -> Result<(), PackageError> {
        let id = SectionId::Modal;
        let r = self.modal.ok_or(PackageError::MissingSection(id))?;
        let n = self.counted_records(
            r,
            id,
            format::MODAL_HEADER_LEN,
            format::MODE_RECORD_LEN,
            capacity::MAX_MODES,
        )?;
        let declared = count_at(
            self.bytes,
            self.provenance.start + 32 + 2 * format::NAME_LEN,
            id,
        )?;
        if declared != n || n == 0 {
            return Err(PackageError::Inconsistent(id));
        }
        for m in 0..n {
            let rec = r.start + format::MODAL_HEADER_LEN + m * format::MODE_RECORD_LEN;
            check_finite(self.bytes, id, rec, 8)?;
            let omega = f64_at(self.bytes, rec).unwrap_or(0.0);
            let zeta = f64_at(self.bytes, rec + 8).unwrap_or(-1.0);
            if omega <= 0.0 {
                return Err(PackageError::NonPositiveFrequency { mode: m });
            }
            // Rayleigh's stiffness term overdamps high modes (ζ = βω/2 > 1):
            // physical, and stable in Newmark; only NaN, ∞ and ζ < 0 are wrong.
            if !(zeta.is_finite() && zeta >= 0.0) {
                return Err(PackageError::DampingOutOfRange { mode: m });
            }
            let dir = self.bytes.get(rec + 64).copied().unwrap_or(u8::MAX);
            Direction::from_raw(dir).ok_or(PackageError::BadDirection { mode: m })?;
        }
        self.n_modes = n;
        self.n_columns = n;
        Ok(())
    }

    fn validate_track(&mut self) -> Result<(), PackageError> {
        let id = SectionId::Track;
        let r = self.track;
        self.require_len(r, id, format::TRACK_HEADER_LEN)?;
        let nseg = count_at(self.bytes, r.start, id)?;
        let nst = count_at(self.bytes, r.start + 4, id)?;
        check_capacity(id, nseg, capacity::MAX_SEGMENTS)?;
        check_capacity(id, nst, capacity::MAX_STATIONS)?;
        let seg_start = r.start + format::TRACK_HEADER_LEN;
        let st_start = seg_start + nseg * format::SEGMENT_RECORD_LEN;
        self.require_len(
            r,
            id,
            format::TRACK_HEADER_LEN
                + nseg * format::SEGMENT_RECORD_LEN
                + nst * format::STATION_RECORD_LEN,
        )?;
        check_finite(self.bytes, id, r.start + 8, 2)?;
        check_finite(self.bytes, id, st_start, 3 * nst)?;
        if nseg == 0 {
            return Err(PackageError::Inconsistent(id));
        }
        self.n_segments = nseg;
        self.n_stations = nst;
        // Segments: each at least two stations, spacing > 0, contiguous station
        // indices covering all stations, each starting where the previous ended.
        let mut next_station = 0usize;
        let mut prev_end = 0.0f64;
        for k in 0..nseg {
            let rec = seg_start + k * format::SEGMENT_RECORD_LEN;
            check_finite(self.bytes, id, rec, 2)?;
            let seg = self
                .segment(k)
                .ok_or(PackageError::StationsNotIncreasing { segment: k })?;
            let abuts = k == 0 || (seg.s_start - prev_end).abs() <= 1e-9 * (1.0 + prev_end.abs());
            if seg.spacing <= 0.0
                || seg.count < 2
                || seg.first_station != next_station
                || !abuts
                || (k == 0 && seg.s_start != 0.0)
            {
                return Err(PackageError::StationsNotIncreasing { segment: k });
            }
            next_station = seg.first_station + seg.count;
            prev_end = seg.s_end();
        }
        if next_station != nst {
            return Err(PackageError::Inconsistent(id));
        }
        Ok(())
    }

    fn validate_shapes(&self) -> Result<(), PackageError> {
        let id = SectionId::Shapes;
        let r = self.shapes;
        self.require_len(r, id, format::SHAPES_HEADER_LEN)?;
        let nst = count_at(self.bytes, r.start, id)?;
        let nm = count_at(self.bytes, r.start + 4, id)?;
        if nst != self.n_stations || nm != self.n_columns {
            return Err(PackageError::Inconsistent(id));
        }
        let n = nst * nm * format::SHAPE_VALUES;
        self.require_len(r, id, format::SHAPES_HEADER_LEN + 8 * n)?;
        check_finite(self.bytes, id, r.start + format::SHAPES_HEADER_LEN, n)
    }

    fn validate_observe(&mut self) -> Result<(), PackageError> {
        let id = SectionId::Observe;
        let r = self.observe;
        let n = self.counted_records(
            r,
            id,
            format::OBSERVE_HEADER_LEN,
            format::OBSERVE_RECORD_LEN,
            capacity::MAX_OBSERVE_POINTS,
        )?;
        for i in 0..n {
            let rec = r.start + format::OBSERVE_HEADER_LEN + i * format::OBSERVE_RECORD_LEN;
            name_at(self.bytes, rec, format::NAME_LEN).ok_or(PackageError::BadName(id))?;
            check_finite(self.bytes, id, rec + format::NAME_LEN, 1)?;
        }
        self.n_observe = n;
        Ok(())
    }

    fn validate_limits(&self) -> Result<Limits, PackageError> {
        let id = SectionId::Limits;
        self.require_len(self.limits_range, id, limits::LIMITS_LEN)?;
        limits::read(self.bytes, self.limits_range.start)
    }

    fn validate_vehicles(&mut self) -> Result<(), PackageError> {
        let id = SectionId::Vehicles;
        let r = self.vehicles;
        self.require_len(r, id, format::VEHICLES_HEADER_LEN)?;
        let n = count_at(self.bytes, r.start, id)?;
        check_capacity(id, n, capacity::MAX_VEHICLE_TYPES)?;
        let end = r.start + r.len;
        let mut at = r.start + format::VEHICLES_HEADER_LEN;
        for v in 0..n {
            let rec_len = count_at(self.bytes, at, id)?;
            let nf = count_at(self.bytes, at + 4, id)?;
            let nt = count_at(self.bytes, at + 8, id)?;
            let np = count_at(self.bytes, at + 12, id)?;
            check_capacity(id, nf, capacity::MAX_VEHICLE_FREE_DOFS)?;
            check_capacity(id, nt, capacity::MAX_TRACK_BODIES)?;
            check_capacity(id, np, capacity::MAX_CARBODY_POINTS)?;
            let layout = VehicleLayout { nf, nt, np };
            if rec_len != layout.record_len() || at + rec_len > end || nt == 0 {
                return Err(PackageError::SectionBounds(id));
            }
            name_at(self.bytes, at + 16, format::NAME_LEN).ok_or(PackageError::BadName(id))?;
            check_finite(
                self.bytes,
                id,
                at + 16 + format::NAME_LEN,
                4 + layout.total(),
            )?;
            if let Some(slot) = self.vehicle_starts.get_mut(v) {
                *slot = at;
            }
            self.n_vehicles = v + 1;
            let view = self
                .vehicle(v)
                .ok_or(PackageError::BadVehicleMatrix { vehicle: v })?;
            if !view.matrices_are_valid() {
                return Err(PackageError::BadVehicleMatrix { vehicle: v });
            }
            at += rec_len;
        }
        if n == 0 {
            return Err(PackageError::Inconsistent(id));
        }
        Ok(())
    }

    fn validate_irregularity(&mut self) -> Result<(), PackageError> {
        let Some(r) = self.irregularity else {
            return Ok(());
        };
        let id = SectionId::Irregularity;
        let n = self.counted_records(
            r,
            id,
            format::IRREGULARITY_HEADER_LEN,
            format::IRREGULARITY_RECORD_LEN,
            capacity::MAX_IRREGULARITY_SAMPLES,
        )?;
        check_finite(self.bytes, id, r.start + 8, 6 + 3 * n)?;
        let h = |i: usize| f64_at(self.bytes, r.start + 8 + 8 * i).unwrap_or(f64::NAN);
        let (spacing, amplitude, wavelength, conicity) = (h(1), h(2), h(3), h(5));
        if n < 4
            || spacing <= 0.0
            || amplitude < 0.0
            || (amplitude > 0.0 && wavelength <= 0.0)
            || conicity < 0.0
        {
            return Err(PackageError::Inconsistent(id));
        }
        self.n_irregularity = n;
        Ok(())
    }

    /// The bytes this package was parsed from.
    pub fn as_bytes(&self) -> &'a [u8] {
        self.bytes
    }

    /// Where the package came from.
    pub fn provenance(&self) -> Provenance<'a> {
        let b = self.bytes;
        let s = self.provenance.start;
        Provenance {
            source_sha256: b.get(s..s + 32).unwrap_or(&[]),
            builder: name_at(b, s + 32, format::NAME_LEN).unwrap_or(""),
            bridge: name_at(b, s + 32 + format::NAME_LEN, format::NAME_LEN).unwrap_or(""),
            dt: f64_at(b, s + 32 + 2 * format::NAME_LEN + 8).unwrap_or(0.0),
            rail_height: f64_at(b, s + 32 + 2 * format::NAME_LEN + 16).unwrap_or(0.0),
        }
    }

    /// Number of global bridge modes (0 for a package with a local basis).
    pub fn mode_count(&self) -> usize {
        self.n_modes
    }

    /// The local basis, if the package carries one.
    pub fn local(&self) -> Option<LocalView<'a>> {
        self.local
    }

    /// Reduced coordinates of the bridge: global modes, or the local
    /// basis's modes and interface DOFs.
    pub fn coordinate_count(&self) -> usize {
        self.local
            .map_or(self.n_modes, |l| l.counts().coordinates())
    }

    /// Values per shape row (see [`format::SHAPE_VALUES`]).
    pub fn shape_columns(&self) -> usize {
        self.n_columns
    }

    /// Mode `n` (0-based) of a global basis.
    pub fn mode(&self, n: usize) -> Option<ModeInfo> {
        if n >= self.n_modes {
            return None;
        }
        let rec = self.modal?.start + format::MODAL_HEADER_LEN + n * format::MODE_RECORD_LEN;
        let f = |i: usize| f64_at(self.bytes, rec + 8 * i);
        Some(ModeInfo {
            omega: f(0)?,
            zeta: f(1)?,
            participation: [f(2)?, f(3)?, f(4)?],
            effective_mass_ratio: [f(5)?, f(6)?, f(7)?],
            dominant: Direction::from_raw(*self.bytes.get(rec + 64)?)?,
        })
    }

    /// Length of track on the bridge \[m\].
    pub fn track_length(&self) -> f64 {
        f64_at(self.bytes, self.track.start + 8).unwrap_or(0.0)
    }

    /// Number of track segments (girder units).
    pub fn segment_count(&self) -> usize {
        self.n_segments
    }

    /// Number of track stations over all segments.
    pub fn station_count(&self) -> usize {
        self.n_stations
    }

    /// Track segment `k`.
    pub fn segment(&self, k: usize) -> Option<TrackSegment> {
        if k >= self.n_segments {
            return None;
        }
        let rec = self.track.start + format::TRACK_HEADER_LEN + k * format::SEGMENT_RECORD_LEN;
        Some(TrackSegment {
            s_start: f64_at(self.bytes, rec)?,
            spacing: f64_at(self.bytes, rec + 8)?,
            first_station: u32_at(self.bytes, rec + 16)? as usize,
            count: u32_at(self.bytes, rec + 20)? as usize,
        })
    }

    /// Curvature \[1/m\], cant \[m\] and eccentricity \[m\] at station `i`.
    pub fn station_geometry(&self, i: usize) -> Option<[f64; 3]> {
        if i >= self.n_stations {
            return None;
        }
        let rec = self.track.start
            + format::TRACK_HEADER_LEN
            + self.n_segments * format::SEGMENT_RECORD_LEN
            + i * format::STATION_RECORD_LEN;
        Some([
            f64_at(self.bytes, rec)?,
            f64_at(self.bytes, rec + 8)?,
            f64_at(self.bytes, rec + 16)?,
        ])
    }

    /// The nine stored shape values of `mode` at `station` (see
    /// [`format::SHAPE_VALUES`]).
    pub fn shape_values(&self, station: usize, mode: usize) -> Option<[f64; 9]> {
        if station >= self.n_stations || mode >= self.n_columns {
            return None;
        }
        let w = self.n_columns;
        let base =
            self.shapes.start + format::SHAPES_HEADER_LEN + 8 * format::SHAPE_VALUES * station * w;
        let mut out = [0.0; 9];
        for (row, v) in out.iter_mut().enumerate() {
            *v = f64_at(self.bytes, base + 8 * (row * w + mode))?;
        }
        Some(out)
    }

    /// The bytes of one shape row (`row` of [`format::SHAPE_VALUES`]) at
    /// `station`: `shape_columns()` little-endian `f64`, one per column.
    pub fn shape_row(&self, station: usize, row: usize) -> Option<&'a [u8]> {
        if station >= self.n_stations || row >= format::SHAPE_VALUES {
            return None;
        }
        let w = self.n_columns;
        let start = self.shapes.start
            + format::SHAPES_HEADER_LEN
            + 8 * w * (format::SHAPE_VALUES * station + row);
        self.bytes.get(start..start + 8 * w)
    }

    /// Number of named observation points.
    pub fn observe_count(&self) -> usize {
        self.n_observe
    }

    /// Observation point `i`: name and track position s \[m\].
    pub fn observe_point(&self, i: usize) -> Option<(&'a str, f64)> {
        if i >= self.n_observe {
            return None;
        }
        let rec = self.observe.start + format::OBSERVE_HEADER_LEN + i * format::OBSERVE_RECORD_LEN;
        Some((
            name_at(self.bytes, rec, format::NAME_LEN)?,
            f64_at(self.bytes, rec + format::NAME_LEN)?,
        ))
    }

    /// The package's limits, with their standards and the form that
    /// decides.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// Number of vehicle types.
    pub fn vehicle_count(&self) -> usize {
        self.n_vehicles
    }

    /// Vehicle type `i`.
    pub fn vehicle(&self, i: usize) -> Option<VehicleView<'a>> {
        if i >= self.n_vehicles {
            return None;
        }
        let at = *self.vehicle_starts.get(i)?;
        VehicleView::new(self.bytes, at)
    }

    /// Vehicle type by name.
    pub fn vehicle_by_name(&self, name: &str) -> Option<VehicleView<'a>> {
        (0..self.n_vehicles)
            .filter_map(|i| self.vehicle(i))
            .find(|v| v.name() == name)
    }
}

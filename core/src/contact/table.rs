//! One wheel's contact on its rail tabulated against its outward shift
//! (docs/contact-references.md): at each shift the tread's and, where the flange has a
//! surface of its own facing the gauge corner, the flange's contact
//! candidate, linear between rows.
//!
//! A candidate's rest height H_k(s) is the axle height at which the wheel
//! would just touch that surface; a wheel whose axle stands at h over it
//! has the vertical interference Δ_k = H_k − h, and a two-point contact
//! (tread and flange) is two independent Hertz springs.
//!
//! Stored as a blob of its own (a package's contact section holds one per
//! wheel radius), little endian:
//!
//! ```text
//! header  rows u32 | reserved u32 | tape radius | centre rolling radius r₀ |
//!         first shift | row step | centre height H₀ | climb shift |
//!         flange height (f64 each, m)
//! rows    flags u32 (bit 0: a flange candidate) | tread [f32; 9] | flange [f32; 9]
//! ```
//!
//! A candidate's nine values are its rise H − H₀, contact angle γ, rolling
//! radius less r₀, wheel coordinate, Hertz constant C_H, ellipse area a·b
//! at 1 N and Kalker's C₁₁, C₂₂, C₂₃. Rise and radius are stored as
//! differences from the centred wheel's so that f32 keeps them to about
//! 1e-9 m (their whole range is the flange height): the Hertz approach they
//! give is then within 2e-5 of a static interference of some 8e-5 m.

use crate::package::bytes::{f64_at, u32_at};

/// Header bytes of a table blob.
pub const HEADER_LEN: usize = 8 + 7 * 8;
/// Values per candidate.
pub const CANDIDATE_VALUES: usize = 9;
/// Bytes per row: flags, then the tread's and the flange's values as f32.
pub const ROW_LEN: usize = 4 + 2 * CANDIDATE_VALUES * 4;
/// Row flag: the row has a flange candidate.
pub const HAS_FLANGE: u32 = 1;
/// Most rows a table may hold (±35 mm at 5 µm).
pub const MAX_ROWS: usize = 1 << 14;

/// One contact candidate of a row.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Candidate {
    /// Rest height of the axle over the centred wheel's, H − H₀ \[m\].
    pub rise: f64,
    /// Contact angle γ \[rad\] (positive where the head slopes down to the
    /// gauge side: a flange contact has γ near the flank angle).
    pub angle: f64,
    /// Rolling radius \[m\].
    pub radius: f64,
    /// Lateral position on the wheel from the tape circle, outwards \[m\].
    pub wheel_s: f64,
    /// Hertz constant C_H in N = C_H δ^{3/2} \[N/m^{3/2}\].
    pub stiffness: f64,
    /// a·b of the ellipse at N = 1 N (a·b ∝ N^{2/3}) \[m²\].
    pub area_unit: f64,
    /// Kalker's C₁₁, C₂₂, C₂₃ of its ellipse.
    pub kalker: [f64; 3],
}

impl Candidate {
    fn lerp(&self, other: &Self, f: f64) -> Self {
        let l = |a: f64, b: f64| a + f * (b - a);
        Self {
            rise: l(self.rise, other.rise),
            angle: l(self.angle, other.angle),
            radius: l(self.radius, other.radius),
            wheel_s: l(self.wheel_s, other.wheel_s),
            stiffness: l(self.stiffness, other.stiffness),
            area_unit: l(self.area_unit, other.area_unit),
            kalker: [
                l(self.kalker[0], other.kalker[0]),
                l(self.kalker[1], other.kalker[1]),
                l(self.kalker[2], other.kalker[2]),
            ],
        }
    }

    /// The nine stored values (rise and radius relative to the centred
    /// wheel's rolling radius `r0`).
    fn stored(&self, r0: f64) -> [f64; CANDIDATE_VALUES] {
        let [c11, c22, c23] = self.kalker;
        [
            self.rise,
            self.angle,
            self.radius - r0,
            self.wheel_s,
            self.stiffness,
            self.area_unit,
            c11,
            c22,
            c23,
        ]
    }

    fn from_stored(v: [f64; CANDIDATE_VALUES], r0: f64) -> Self {
        let [rise, angle, radius, wheel_s, stiffness, area_unit, c11, c22, c23] = v;
        Self {
            rise,
            angle,
            radius: r0 + radius,
            wheel_s,
            stiffness,
            area_unit,
            kalker: [c11, c22, c23],
        }
    }
}

/// A row: the tread candidate and, where the flange has its own surface
/// facing the gauge corner, the flange's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    /// Outward shift of the wheel on its rail \[m\].
    pub shift: f64,
    /// The candidate of largest lateral position on the head (the tread's).
    pub tread: Candidate,
    /// The candidate of smallest lateral position, if it is another one.
    pub flange: Option<Candidate>,
}

impl Row {
    /// The candidate the axle rests on: the higher one.
    pub fn top(&self) -> Candidate {
        match self.flange {
            Some(f) if f.rise > self.tread.rise => f,
            _ => self.tread,
        }
    }
}

/// The table's scalars.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableHeader {
    /// Rows.
    pub rows: usize,
    /// The wheel's tape-circle radius, the vehicle's wheel radius \[m\].
    pub tape_radius: f64,
    /// Rolling radius of the centred wheel, r₀ \[m\].
    pub centre_radius: f64,
    /// Shift of the first row \[m\].
    pub first_shift: f64,
    /// Row spacing \[m\].
    pub step: f64,
    /// Axle height of the centred wheel over the rail's reference, H₀ \[m\].
    pub centre_height: f64,
    /// Outward shift at which the flange's contact reaches its tip: the
    /// flange has climbed onto the head \[m\].
    pub climb_shift: f64,
    /// Flange height \[m\]: a wheel lifted higher is off its rail.
    pub flange_height: f64,
}

impl TableHeader {
    /// The shifts the table covers \[m\].
    pub fn reach(&self) -> (f64, f64) {
        (
            self.first_shift,
            self.first_shift + self.step * (self.rows.saturating_sub(1)) as f64,
        )
    }

    /// Bytes of the blob this header describes.
    pub fn blob_len(&self) -> usize {
        HEADER_LEN + ROW_LEN * self.rows
    }

    /// The header's bytes.
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut out = [0u8; HEADER_LEN];
        let rows = u32::try_from(self.rows).unwrap_or(u32::MAX);
        put(&mut out, 0, &rows.to_le_bytes());
        let values = [
            self.tape_radius,
            self.centre_radius,
            self.first_shift,
            self.step,
            self.centre_height,
            self.climb_shift,
            self.flange_height,
        ];
        for (i, v) in values.iter().enumerate() {
            put(&mut out, 8 + 8 * i, &v.to_le_bytes());
        }
        out
    }
}

/// Copies `src` into `out` at `at`, as far as `out` reaches.
fn put(out: &mut [u8], at: usize, src: &[u8]) {
    for (o, s) in out.iter_mut().skip(at).zip(src) {
        *o = *s;
    }
}

/// A row's bytes for a table of centred rolling radius `r0`.
pub fn row_bytes(row: &Row, r0: f64) -> [u8; ROW_LEN] {
    let mut out = [0u8; ROW_LEN];
    let flags = if row.flange.is_some() { HAS_FLANGE } else { 0 };
    put(&mut out, 0, &flags.to_le_bytes());
    let flange = row.flange.unwrap_or_default();
    for (k, c) in [row.tread, flange].iter().enumerate() {
        for (i, v) in c.stored(r0).iter().enumerate() {
            let at = 4 + 4 * (CANDIDATE_VALUES * k + i);
            put(&mut out, at, &(*v as f32).to_le_bytes());
        }
    }
    out
}

/// The field of a table at fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableField {
    /// Fewer than two rows, more than [`MAX_ROWS`], or a blob whose length
    /// is not the rows'.
    Rows,
    /// A header value not finite, or a radius, step or flange height not
    /// positive.
    Header,
    /// A row value not finite, or a row's flags unknown.
    Finite,
    /// A Hertz constant, ellipse area or Kalker coefficient not positive.
    Positive,
    /// The axle's rest height falls as the wheel shifts outwards (the
    /// wheel's radius grows towards its flange, so it must rise).
    HeightNotMonotone,
    /// The tread's rolling radius falls as the wheel shifts outwards.
    RadiusNotMonotone,
    /// The table does not reach the flange's climb either way, or no row
    /// climbs.
    Reach,
    /// The row at zero shift is not the centred wheel (rise 0, r₀).
    Centre,
}

impl TableField {
    /// Name of the field in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rows => "row count",
            Self::Header => "header",
            Self::Finite => "row values (not finite)",
            Self::Positive => "Hertz or Kalker constants (not positive)",
            Self::HeightNotMonotone => "rest height (falls with the outward shift)",
            Self::RadiusNotMonotone => "tread rolling radius (falls with the outward shift)",
            Self::Reach => "reach (short of the flange's climb)",
            Self::Centre => "centre row",
        }
    }
}

/// Why a contact table was refused: the field and the row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TableError {
    /// The field at fault.
    pub field: TableField,
    /// The row (0 for the header).
    pub row: usize,
}

impl core::fmt::Display for TableError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "contact table: {} at row {}",
            self.field.name(),
            self.row
        )
    }
}

/// Tolerance of the monotone checks \[m\]: an f32 of the rise or radius
/// difference is good to about 2e-9 m over the flange height.
const MONOTONE_SLACK: f64 = 1e-8;

/// A validated contact table over its bytes: borrowed from a package
/// (`B = &[u8]`) or owned by the host that built it (`B = Vec<u8>`).
#[derive(Clone, Copy, Debug)]
pub struct ContactTable<B> {
    bytes: B,
    header: TableHeader,
}

impl<B: AsRef<[u8]>> ContactTable<B> {
    /// Validates `bytes` as a table blob: counts, finite values, positive
    /// constants, the rest height and the tread's radius non-decreasing
    /// with the outward shift, the centre row, and a reach past the
    /// flange's climb either way (the other wheel shifts inwards as far).
    pub fn parse(bytes: B) -> Result<Self, TableError> {
        let table = Self::with_header(bytes)?;
        table.validate_rows()?;
        Ok(table)
    }

    /// A table whose rows were validated by [`Self::parse`] before: the
    /// header is read and checked again, the rows are not (the package
    /// validates its tables once, at its own parse).
    pub(crate) fn revalidated_header(bytes: B) -> Option<Self> {
        Self::with_header(bytes).ok()
    }

    /// The header read and checked against the blob's length.
    fn with_header(bytes: B) -> Result<Self, TableError> {
        let err = |field, row| TableError { field, row };
        let raw = bytes.as_ref();
        let f = |i: usize| f64_at(raw, 8 + 8 * i).unwrap_or(f64::NAN);
        let rows = u32_at(raw, 0).ok_or(err(TableField::Rows, 0))? as usize;
        let header = TableHeader {
            rows,
            tape_radius: f(0),
            centre_radius: f(1),
            first_shift: f(2),
            step: f(3),
            centre_height: f(4),
            climb_shift: f(5),
            flange_height: f(6),
        };
        if !(2..=MAX_ROWS).contains(&rows) || raw.len() != header.blob_len() {
            return Err(err(TableField::Rows, 0));
        }
        let positive = [
            header.tape_radius,
            header.centre_radius,
            header.step,
            header.flange_height,
        ];
        if (0..7).any(|i| !f(i).is_finite()) || positive.iter().any(|v| *v <= 0.0) {
            return Err(err(TableField::Header, 0));
        }
        Ok(Self { bytes, header })
    }

    /// The rows' values, monotonicity, centre and reach.
    fn validate_rows(&self) -> Result<(), TableError> {
        let err = |field, row| TableError { field, row };
        let (table, header) = (self, self.header);
        let mut previous: Option<Row> = None;
        for k in 0..header.rows {
            let row = table.stored_row(k).ok_or(err(TableField::Finite, k))?;
            for c in core::iter::once(row.tread).chain(row.flange) {
                let constants = [
                    c.stiffness,
                    c.area_unit,
                    c.kalker[0],
                    c.kalker[1],
                    c.kalker[2],
                ];
                if constants.iter().any(|v| *v <= 0.0) {
                    return Err(err(TableField::Positive, k));
                }
            }
            if let Some(p) = previous {
                if row.top().rise < p.top().rise - MONOTONE_SLACK {
                    return Err(err(TableField::HeightNotMonotone, k));
                }
                if row.tread.radius < p.tread.radius - MONOTONE_SLACK {
                    return Err(err(TableField::RadiusNotMonotone, k));
                }
            }
            previous = Some(row);
        }
        let (first, last) = header.reach();
        let climb = header.climb_shift;
        if !(climb > 0.0 && first <= -climb && last > climb) {
            return Err(err(TableField::Reach, 0));
        }
        let centre = table.at(0.0).ok_or(err(TableField::Centre, 0))?.tread;
        if centre.rise.abs() > MONOTONE_SLACK
            || (centre.radius - header.centre_radius).abs() > MONOTONE_SLACK
        {
            return Err(err(TableField::Centre, 0));
        }
        Ok(())
    }

    /// The table's scalars.
    pub fn header(&self) -> TableHeader {
        self.header
    }

    /// The blob's bytes.
    pub fn as_bytes(&self) -> &[u8] {
        self.bytes.as_ref()
    }

    /// Row `k` as stored; `None` past the rows or where a value is not
    /// finite or the flags unknown.
    fn stored_row(&self, k: usize) -> Option<Row> {
        let at = HEADER_LEN.checked_add(ROW_LEN.checked_mul(k)?)?;
        let flags = u32_at(self.bytes.as_ref(), at)?;
        if flags & !HAS_FLANGE != 0 || k >= self.header.rows {
            return None;
        }
        let candidate = |c: usize| -> Option<Candidate> {
            let mut v = [0.0; CANDIDATE_VALUES];
            for (i, slot) in v.iter_mut().enumerate() {
                let off = at + 4 + 4 * (CANDIDATE_VALUES * c + i);
                let raw = u32_at(self.bytes.as_ref(), off)?;
                let x = f64::from(f32::from_bits(raw));
                if !x.is_finite() {
                    return None;
                }
                *slot = x;
            }
            Some(Candidate::from_stored(v, self.header.centre_radius))
        };
        let tread = candidate(0)?;
        let flange = if flags & HAS_FLANGE != 0 {
            Some(candidate(1)?)
        } else {
            None
        };
        Some(Row {
            shift: self.header.first_shift + self.header.step * k as f64,
            tread,
            flange,
        })
    }

    /// The contact at outward shift `s` \[m\], linear between rows; the
    /// flange candidate only where both rows have it. `None` outside the
    /// table's reach: a wheel there has left its rail (the caller's
    /// derailment), never an extrapolation.
    pub fn at(&self, s: f64) -> Option<Row> {
        let h = &self.header;
        let (first, last) = h.reach();
        if !(s >= first && s <= last) {
            return None;
        }
        let x = (s - first) / h.step;
        let top = h.rows.saturating_sub(2);
        // x ≥ 0 here, and the cast saturates; the row is clamped to the
        // last pair.
        let k = (libm::floor(x) as usize).min(top);
        let (lo, hi) = (self.stored_row(k)?, self.stored_row(k + 1)?);
        let f = x - k as f64;
        Some(Row {
            shift: s,
            tread: lo.tread.lerp(&hi.tread, f),
            flange: match (lo.flange, hi.flange) {
                (Some(a), Some(b)) => Some(a.lerp(&b, f)),
                _ => None,
            },
        })
    }

    /// The centred wheel's tread candidate.
    pub fn centre(&self) -> Candidate {
        self.at(0.0).map(|r| r.tread).unwrap_or_default()
    }
}

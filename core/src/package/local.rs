//! The span-local basis section (docs/local-basis.md): a zero-copy view of
//! the reduced matrices, the factored Newmark matrix and the per-segment
//! shape columns, validated once by [`LocalView::validate`].
//!
//! Coordinates x = [η; u_B]: component modes first (M̂ block I, K̂ block Λ),
//! then interface DOFs (M̄, K̄ in profile storage); modes couple to the
//! interface through M̂'s coupling entries only. The Newmark matrix
//! S = a0 M̂ + a1 (αM̂ + βK̂) + K̂ is solved by eliminating η (diagonal D),
//! solving the interface Schur complement with its stored LDLᵀ, and
//! substituting back.

use super::bytes::{f64_at, u32_at};
use super::error::{LocalField, PackageError};
use super::format::{self, capacity, SectionId};

/// Counts of a local basis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LocalCounts {
    /// Component modes η.
    pub modes: usize,
    /// Interface DOFs.
    pub interface: usize,
    /// Mass-coupling entries.
    pub coupling: usize,
    /// Profile entries of the interface matrices.
    pub profile: usize,
    /// Shape columns per segment.
    pub width: usize,
    /// Track segments.
    pub segments: usize,
}

impl LocalCounts {
    /// Reduced coordinates.
    pub fn coordinates(&self) -> usize {
        self.modes + self.interface
    }
}

/// The local-basis section of a validated package.
#[derive(Clone, Copy, Debug)]
pub struct LocalView<'a> {
    counts: LocalCounts,
    header: &'a [u8],
    gamma: &'a [u8],
    modes: &'a [u8],
    coupling: &'a [u8],
    interface: &'a [u8],
    k_bar: &'a [u8],
    m_bar: &'a [u8],
    factor: &'a [u8],
    columns: &'a [u8],
    kernel: &'a [u8],
}

fn f64s(b: &[u8]) -> impl Iterator<Item = f64> + '_ {
    b.as_chunks::<8>().0.iter().map(|c| f64::from_le_bytes(*c))
}

fn err(field: LocalField, index: usize) -> PackageError {
    PackageError::Local { field, index }
}

/// Which matrix over the interface profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileMatrix {
    /// K̄.
    Stiffness,
    /// M̄.
    Mass,
    /// LDLᵀ of the Schur complement.
    Factor,
}

impl<'a> LocalView<'a> {
    /// Splits and validates the section `bytes`: counts against capacities and
    /// the track's segments, finite values, positive Newmark diagonals and
    /// factor pivots, coupling entries inside the interface, a profile whose
    /// rows start at or before their diagonal and follow each other, columns
    /// that name coordinates, and a segment with no column at all refused.
    pub fn validate(bytes: &'a [u8], segments: usize, dt: f64) -> Result<Self, PackageError> {
        let counts = Self::checked_counts(bytes, segments)?;
        let view = Self::split(bytes, counts)?;
        view.check_values(dt)?;
        view.check_modes()?;
        view.check_interface()?;
        view.check_segments()?;
        Ok(view)
    }

    /// The header's counts, within the core's capacities and matching the
    /// track's `segments`.
    fn checked_counts(bytes: &[u8], segments: usize) -> Result<LocalCounts, PackageError> {
        let id = SectionId::Local;
        let bounds = PackageError::SectionBounds(id);
        let h = |i: usize| u32_at(bytes, 4 * i).map(|v| v as usize).ok_or(bounds);
        let counts = LocalCounts {
            modes: h(0)?,
            interface: h(1)?,
            coupling: h(2)?,
            profile: h(3)?,
            width: h(4)?,
            segments: h(5)?,
        };
        let n = counts.coordinates();
        for (count, max) in [
            (n, capacity::MAX_LOCAL_COORDINATES),
            (counts.width, capacity::MAX_LOCAL_COLUMNS),
            (counts.profile, capacity::MAX_LOCAL_PROFILE),
            (counts.coupling, capacity::MAX_LOCAL_PROFILE),
        ] {
            if count > max {
                return Err(PackageError::Capacity {
                    section: id,
                    count,
                    max,
                });
            }
        }
        if counts.segments != segments {
            return Err(err(LocalField::Segments, counts.segments));
        }
        if counts.interface == 0 || counts.width == 0 {
            return Err(err(LocalField::Counts, 0));
        }
        Ok(counts)
    }

    /// The section cut into its parts by `counts`; its length must be
    /// theirs exactly.
    fn split(bytes: &'a [u8], counts: LocalCounts) -> Result<Self, PackageError> {
        let bounds = PackageError::SectionBounds(SectionId::Local);
        let n = counts.coordinates();
        let lens = [
            format::LOCAL_HEADER_LEN,
            24 * n,
            format::LOCAL_MODE_RECORD_LEN * counts.modes,
            format::LOCAL_COUPLING_RECORD_LEN * counts.coupling,
            format::LOCAL_INTERFACE_RECORD_LEN * counts.interface,
            8 * counts.profile,
            8 * counts.profile,
            8 * counts.profile,
            4 * counts.segments * counts.width,
            8 * format::LOCAL_KERNEL_VALUES * counts.segments * counts.width,
        ];
        if bytes.len() != lens.iter().sum::<usize>() {
            return Err(bounds);
        }
        let mut parts: [&[u8]; 10] = [&[]; 10];
        let mut at = 0;
        for (part, len) in parts.iter_mut().zip(lens) {
            *part = bytes.get(at..at + len).ok_or(bounds)?;
            at += len;
        }
        let [header, gamma, modes, coupling, interface, k_bar, m_bar, factor, columns, kernel] =
            parts;
        Ok(Self {
            counts,
            header,
            gamma,
            modes,
            coupling,
            interface,
            k_bar,
            m_bar,
            factor,
            columns,
            kernel,
        })
    }

    /// The header's numbers, Γ̂, K̄ and M̄ finite; the damping non-negative;
    /// the step the package's.
    fn check_values(&self, dt: f64) -> Result<(), PackageError> {
        let id = SectionId::Local;
        for (i, v) in f64s(self.header.get(32..).unwrap_or(&[])).enumerate() {
            if !v.is_finite() {
                return Err(PackageError::NonFinite {
                    section: id,
                    index: i,
                });
            }
        }
        if !(self.alpha() >= 0.0 && self.beta() >= 0.0) {
            return Err(err(LocalField::Damping, 0));
        }
        if self.dt() != dt || dt <= 0.0 {
            return Err(err(LocalField::TimeStep, 0));
        }
        for (i, v) in f64s(self.gamma)
            .chain(f64s(self.k_bar))
            .chain(f64s(self.m_bar))
            .enumerate()
        {
            if !v.is_finite() {
                return Err(PackageError::NonFinite {
                    section: id,
                    index: i,
                });
            }
        }
        Ok(())
    }

    /// Each mode's eigenvalue ≥ 0 and pivot > 0, and its coupling entries
    /// following the previous mode's, all of them in use, each naming an
    /// interface coordinate.
    fn check_modes(&self) -> Result<(), PackageError> {
        let bounds = PackageError::SectionBounds(SectionId::Local);
        let mut next_coupling = 0;
        for m in 0..self.counts.modes {
            let (lambda, d, first, count) = self.mode(m).ok_or(bounds)?;
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(err(LocalField::ModeEigenvalue, m));
            }
            if !(d.is_finite() && d > 0.0) {
                return Err(err(LocalField::NotPositiveDefinite, m));
            }
            let end = first.saturating_add(count);
            if first != next_coupling || end > self.counts.coupling {
                return Err(err(LocalField::CouplingRange, m));
            }
            next_coupling = end;
        }
        if next_coupling != self.counts.coupling {
            return Err(err(LocalField::CouplingRange, self.counts.modes));
        }
        for e in 0..self.counts.coupling {
            let (b, v) = self.coupling_entry(e).ok_or(bounds)?;
            if b >= self.counts.interface || !v.is_finite() {
                return Err(err(LocalField::InterfaceIndex, e));
            }
        }
        Ok(())
    }

    /// The interface's skyline profile consistent, its factor's pivots
    /// positive and every factor value finite.
    fn check_interface(&self) -> Result<(), PackageError> {
        let bounds = PackageError::SectionBounds(SectionId::Local);
        let mut next = 0;
        for j in 0..self.counts.interface {
            let (first, offset) = self.interface_record(j).ok_or(bounds)?;
            if first > j || offset != 8 * next {
                return Err(err(LocalField::Profile, j));
            }
            next += j - first + 1;
            // The row's last value is its pivot D_j.
            let pivot = f64_at(self.factor, 8 * (next - 1)).unwrap_or(f64::NAN);
            if !(pivot.is_finite() && pivot > 0.0) {
                return Err(err(LocalField::NotPositiveDefinite, self.counts.modes + j));
            }
        }
        if next != self.counts.profile {
            return Err(err(LocalField::Profile, self.counts.interface));
        }
        for (i, v) in f64s(self.factor).enumerate() {
            if !v.is_finite() {
                return Err(err(LocalField::Factor, i));
            }
        }
        Ok(())
    }

    /// Every segment's columns name coordinates (or padding), and at least
    /// one.
    fn check_segments(&self) -> Result<(), PackageError> {
        let bounds = PackageError::SectionBounds(SectionId::Local);
        let n = self.counts.coordinates();
        for k in 0..self.counts.segments {
            let cols = self.segment_columns(k).ok_or(bounds)?;
            let mut used = 0;
            for c in cols.as_chunks::<4>().0 {
                let c = u32::from_le_bytes(*c);
                if c == format::LOCAL_PADDING {
                    continue;
                }
                if c as usize >= n {
                    return Err(err(LocalField::ColumnIndex, k));
                }
                used += 1;
            }
            if used == 0 {
                return Err(err(LocalField::EmptySegment, k));
            }
        }
        Ok(())
    }

    /// Counts.
    pub fn counts(&self) -> LocalCounts {
        self.counts
    }

    fn header_f64(&self, i: usize) -> f64 {
        f64_at(self.header, 32 + 8 * i).unwrap_or(f64::NAN)
    }

    /// Rayleigh α \[1/s\].
    pub fn alpha(&self) -> f64 {
        self.header_f64(0)
    }

    /// Rayleigh β \[s\].
    pub fn beta(&self) -> f64 {
        self.header_f64(1)
    }

    /// Time step the Newmark factor was built for \[s\].
    pub fn dt(&self) -> f64 {
        self.header_f64(2)
    }

    /// The per-mode records, in order (see `format::LOCAL_MODE_RECORD_LEN`).
    pub fn mode_bytes(&self) -> &'a [u8] {
        self.modes
    }

    /// The coupling records of all modes, in order.
    pub fn coupling_bytes(&self) -> &'a [u8] {
        self.coupling
    }

    /// The interface records (first profile column, offset), in order.
    pub fn interface_bytes(&self) -> &'a [u8] {
        self.interface
    }

    /// K̄, M̄ or the factor over the whole profile, row after row.
    pub fn profile_bytes(&self, which: ProfileMatrix) -> &'a [u8] {
        match which {
            ProfileMatrix::Stiffness => self.k_bar,
            ProfileMatrix::Mass => self.m_bar,
            ProfileMatrix::Factor => self.factor,
        }
    }

    /// Ground loads Γ̂ of every coordinate, x, y, z interleaved.
    pub fn gamma(&self) -> &'a [u8] {
        self.gamma
    }

    /// Mode `m`: λ, Newmark diagonal D, first coupling entry, entry count.
    pub fn mode(&self, m: usize) -> Option<(f64, f64, usize, usize)> {
        let at = format::LOCAL_MODE_RECORD_LEN * m;
        Some((
            f64_at(self.modes, at)?,
            f64_at(self.modes, at + 8)?,
            u32_at(self.modes, at + 16)? as usize,
            u32_at(self.modes, at + 20)? as usize,
        ))
    }

    /// Coupling entry `e`: interface DOF and M̂ value.
    pub fn coupling_entry(&self, e: usize) -> Option<(usize, f64)> {
        let at = format::LOCAL_COUPLING_RECORD_LEN * e;
        Some((
            u32_at(self.coupling, at)? as usize,
            f64_at(self.coupling, at + 8)?,
        ))
    }

    /// Interface row `j`'s first profile column and the byte offset of its
    /// first value in each profile array.
    fn interface_record(&self, j: usize) -> Option<(usize, usize)> {
        let at = format::LOCAL_INTERFACE_RECORD_LEN * j;
        Some((
            u32_at(self.interface, at)? as usize,
            u32_at(self.interface, at + 4)? as usize,
        ))
    }

    /// The kernel table of segment `k`: per shape column its
    /// [`format::LOCAL_KERNEL_VALUES`] values.
    pub fn segment_kernel(&self, k: usize) -> Option<&'a [u8]> {
        let w = 8 * format::LOCAL_KERNEL_VALUES * self.counts.width;
        self.kernel.get(w * k..w * (k + 1))
    }

    /// Shape columns of segment `k` (u32 each).
    pub fn segment_columns(&self, k: usize) -> Option<&'a [u8]> {
        let w = 4 * self.counts.width;
        self.columns.get(w * k..w * (k + 1))
    }
}

//! The model package writer (docs/package-format.md). The layout lives in
//! `railquake_core::package::format`; this module only fills it, and the
//! core's reader validates what it writes (tests parse every package built).

use railquake_core::package::format::{
    self, capacity, SectionId, VehicleBlock, VehicleLayout, NAME_LEN,
};
use railquake_core::package::Limits;
use sha2::{Digest, Sha256};

use crate::bridge::modal::Modes;
use crate::bridge::substructure::{
    LocalBasis, LocalBasisError, LocalOptions, LocalTables, NewmarkFactor,
};
use crate::bridge::tables::TrackTables;
use crate::bridge::BridgeModel;
use crate::vehicle::VehicleModel;

/// Why a package could not be written.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WriteError {
    /// A count exceeds what the core is built for.
    #[error("{what}: {count} exceeds the core's capacity of {max}")]
    Capacity {
        /// What was counted.
        what: String,
        /// The count.
        count: usize,
        /// The capacity.
        max: usize,
    },
    /// A name does not fit its fixed-size field.
    #[error("name {0:?} is longer than 31 bytes")]
    NameTooLong(String),
    /// The same vehicle type name appears twice.
    #[error("vehicle type {0} given twice")]
    DuplicateVehicle(String),
    /// A package to add a section to is not one.
    #[error("not a model package: {0}")]
    NotAPackage(String),
}

/// Track input for the optional irregularity section: samples of the
/// vertical profile z, alignment y and cross level c (m) at `spacing` from
/// `s_start` (negative on the approach), and wheel hunting.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackIrregularity {
    /// s of the first sample \[m\].
    pub s_start: f64,
    /// Sample spacing \[m\].
    pub spacing: f64,
    /// (z, y, c) per sample \[m\].
    pub samples: Vec<[f64; 3]>,
    /// Hunting, if any.
    pub hunting: Option<Hunting>,
}

/// Wheel hunting y_h = A sin(2πs/L + α), θ_h = λ y_h / b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hunting {
    /// A_h \[m\].
    pub amplitude: f64,
    /// L_h \[m\].
    pub wavelength: f64,
    /// α \[rad\].
    pub phase: f64,
    /// Conicity λ.
    pub conicity: f64,
}

/// The reduced basis a package carries, with its shape tables.
pub enum BasisContents<'a> {
    /// The lowest modes of the whole bridge.
    Global {
        /// The modes kept.
        modes: &'a Modes,
        /// Their shape tables.
        tables: &'a TrackTables,
    },
    /// The span-local Craig–Bampton basis.
    Local {
        /// The basis.
        basis: &'a LocalBasis,
        /// Its Newmark matrix, factored for the package's dt.
        factor: &'a NewmarkFactor,
        /// Its per-segment shape tables.
        tables: &'a LocalTables,
    },
}

impl BasisContents<'_> {
    fn tables(&self) -> &TrackTables {
        match self {
            Self::Global { tables, .. } => tables,
            Self::Local { tables, .. } => &tables.tables,
        }
    }

    fn coordinates(&self) -> usize {
        match self {
            Self::Global { modes, .. } => modes.modes.len(),
            Self::Local { basis, .. } => basis.coordinate_count(),
        }
    }
}

/// Everything a package holds.
pub struct PackageContents<'a> {
    /// The bridge.
    pub bridge: &'a BridgeModel,
    /// Its reduced basis.
    pub basis: BasisContents<'a>,
    /// Vehicle types.
    pub vehicles: &'a [VehicleModel],
    /// Text of the bridge TOML (hashed into the provenance).
    pub source_toml: &'a str,
    /// Time step the package is built for \[s\].
    pub dt: f64,
    /// Default limits.
    pub limits: Limits,
    /// Optional track irregularities and hunting.
    pub irregularity: Option<&'a TrackIrregularity>,
}

#[derive(Default)]
struct Buf(Vec<u8>);

impl Buf {
    fn u32(&mut self, v: usize) {
        self.0.extend_from_slice(&(v as u32).to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: impl IntoIterator<Item = f64>) {
        for x in v {
            self.f64(x);
        }
    }
    fn name(&mut self, s: &str) -> Result<(), WriteError> {
        if s.len() >= NAME_LEN {
            return Err(WriteError::NameTooLong(s.into()));
        }
        let mut field = [0u8; NAME_LEN];
        field[..s.len()].copy_from_slice(s.as_bytes());
        self.0.extend_from_slice(&field);
        Ok(())
    }
}

fn check(what: &str, count: usize, max: usize) -> Result<(), WriteError> {
    if count > max {
        Err(WriteError::Capacity {
            what: what.into(),
            count,
            max,
        })
    } else {
        Ok(())
    }
}

fn row_major(m: &nalgebra::DMatrix<f64>) -> impl Iterator<Item = f64> + '_ {
    (0..m.nrows()).flat_map(move |r| (0..m.ncols()).map(move |c| m[(r, c)]))
}

fn vehicle_record(v: &VehicleModel) -> Result<Vec<u8>, WriteError> {
    let layout = VehicleLayout {
        nf: v.free.len(),
        nt: v.track_bodies.len(),
        np: v.outputs.len(),
    };
    check(
        &format!("{} free DOFs", v.spec.name),
        layout.nf,
        capacity::MAX_VEHICLE_FREE_DOFS,
    )?;
    check(
        &format!("{} track bodies", v.spec.name),
        layout.nt,
        capacity::MAX_TRACK_BODIES,
    )?;
    check(
        &format!("{} output points", v.spec.name),
        layout.np,
        capacity::MAX_CARBODY_POINTS,
    )?;
    let mut b = Buf::default();
    b.u32(layout.record_len());
    b.u32(layout.nf);
    b.u32(layout.nt);
    b.u32(layout.np);
    b.name(&v.spec.name)?;
    b.f64s([
        v.spec.length,
        v.spec.wheel_radius,
        v.spec.contact_half_spacing,
        v.total_mass(),
    ]);
    for block in VehicleLayout::blocks() {
        match block {
            VehicleBlock::TrackOffsets => b.f64s((0..layout.nt).map(|t| v.track_offset(t))),
            VehicleBlock::StaticLoads => b.f64s(v.static_loads.iter().flatten().copied()),
            VehicleBlock::GroundInfluence => b.f64s(row_major(&v.ground_influence)),
            VehicleBlock::Mvv => b.f64s(row_major(&v.m_vv)),
            VehicleBlock::Cvv => b.f64s(row_major(&v.c_vv)),
            VehicleBlock::Kvv => b.f64s(row_major(&v.k_vv)),
            VehicleBlock::Mww => b.f64s(row_major(&v.m_ww)),
            VehicleBlock::Cww => b.f64s(row_major(&v.c_ww)),
            VehicleBlock::Kww => b.f64s(row_major(&v.k_ww)),
            VehicleBlock::Cvw => b.f64s(row_major(&v.c_vw)),
            VehicleBlock::Kvw => b.f64s(row_major(&v.k_vw)),
            VehicleBlock::CarbodyRows => {
                for (_, lateral, vertical) in &v.outputs {
                    b.f64s(lateral.iter().copied());
                    b.f64s(vertical.iter().copied());
                }
            }
        }
    }
    debug_assert_eq!(b.0.len(), layout.record_len());
    Ok(b.0)
}

/// The modal section of a global basis.
fn modal_section(modes: &Modes) -> Vec<u8> {
    let mut m = Buf::default();
    m.u32(modes.modes.len());
    m.u32(0);
    for mode in &modes.modes {
        m.f64(mode.omega);
        m.f64(mode.damping_ratio);
        m.f64s(mode.participation);
        m.f64s(mode.effective_mass_ratio);
        m.0.push(mode.dominant as u8);
        m.0.extend_from_slice(&[0u8; 7]);
    }
    m.0
}

/// The local-basis section (layout in `format::LOCAL_HEADER_LEN`).
fn local_section(
    basis: &LocalBasis,
    factor: &NewmarkFactor,
    tables: &LocalTables,
) -> Result<Vec<u8>, WriteError> {
    let n_coupling: usize = basis
        .components
        .iter()
        .map(|c| c.lambda.len() * c.boundary.len())
        .sum();
    let nb = basis.interface.len();
    let firsts: Vec<usize> = (0..nb).map(|j| basis.k_bar.first(j)).collect();
    let n_profile: usize = firsts.iter().enumerate().map(|(j, f)| j - f + 1).sum();
    check(
        "local profile entries",
        n_profile,
        capacity::MAX_LOCAL_PROFILE,
    )?;
    check(
        "local coupling entries",
        n_coupling,
        capacity::MAX_LOCAL_PROFILE,
    )?;
    let mut b = Buf::default();
    for v in [
        basis.mode_count(),
        nb,
        n_coupling,
        n_profile,
        tables.tables.modes,
        tables.columns.len(),
        0,
        0,
    ] {
        b.u32(v);
    }
    let (alpha, beta) = basis.rayleigh;
    b.f64s([alpha, beta, factor.dt, 0.0]);
    b.f64s(basis.gamma.iter().flatten().copied());
    let mut entry = 0;
    for comp in &basis.components {
        for (a, lambda) in comp.lambda.iter().enumerate() {
            b.f64(*lambda);
            b.f64(factor.d_eta[comp.first_mode + a]);
            b.u32(entry);
            b.u32(comp.boundary.len());
            entry += comp.boundary.len();
        }
    }
    for comp in &basis.components {
        for a in 0..comp.lambda.len() {
            for (x, iface) in comp.boundary.iter().enumerate() {
                b.u32(*iface);
                b.u32(0);
                b.f64(comp.coupling[(a, x)]);
            }
        }
    }
    let mut offset = 0;
    for (j, f) in firsts.iter().enumerate() {
        b.u32(*f);
        b.u32(8 * offset);
        offset += j - f + 1;
    }
    for m in [&basis.k_bar, &basis.m_bar, &factor.schur] {
        for (j, f) in firsts.iter().enumerate() {
            b.f64s((*f..=j).map(|i| m.get(i, j)));
        }
    }
    for cols in &tables.columns {
        for c in cols {
            b.0.extend_from_slice(&c.map_or(format::LOCAL_PADDING, |r| r as u32).to_le_bytes());
        }
    }
    // The kernel table: per segment and column, (φ, φ') of y, z, θ at the
    // segment's two stations (values are [φy φy' φy'' φz φz' φz'' φθ φθ' φθ'']).
    let t = &tables.tables;
    for seg in &t.segments {
        for col in 0..t.modes {
            for station in [seg.first_station, seg.first_station + 1] {
                let v = t.values[station * t.modes + col];
                b.f64s([v[0], v[3], v[6], v[1], v[4], v[7]]);
            }
        }
    }
    Ok(b.0)
}

/// Serialises a package.
pub fn write(c: &PackageContents<'_>) -> Result<Vec<u8>, WriteError> {
    check_capacities(c)?;
    let tables = c.basis.tables();
    let mut sections: Vec<(SectionId, Vec<u8>)> =
        vec![(SectionId::Provenance, provenance_section(c)?)];
    match &c.basis {
        BasisContents::Global { modes, .. } => {
            sections.push((SectionId::Modal, modal_section(modes)));
        }
        BasisContents::Local {
            basis,
            factor,
            tables,
        } => sections.push((SectionId::Local, local_section(basis, factor, tables)?)),
    }
    sections.push((SectionId::Track, track_section(c, tables)));
    sections.push((SectionId::Shapes, shapes_section(tables)));
    sections.push((SectionId::Observe, observe_section(c)?));
    sections.push((
        SectionId::Limits,
        railquake_core::package::limits::section_bytes(&c.limits).to_vec(),
    ));
    sections.push((SectionId::Vehicles, vehicles_section(c)?));
    if let Some(irr) = c.irregularity {
        sections.push((SectionId::Irregularity, irregularity_section(irr)?));
    }
    Ok(assemble(&sections))
}

/// Refuses contents beyond the core's capacities, and two vehicle types of
/// one name.
fn check_capacities(c: &PackageContents<'_>) -> Result<(), WriteError> {
    let n_coordinates = c.basis.coordinates();
    let tables = c.basis.tables();
    match c.basis {
        BasisContents::Global { .. } => check("modes", n_coordinates, capacity::MAX_MODES)?,
        BasisContents::Local { .. } => {
            check(
                "local coordinates",
                n_coordinates,
                capacity::MAX_LOCAL_COORDINATES,
            )?;
            check(
                "local shape columns",
                tables.modes,
                capacity::MAX_LOCAL_COLUMNS,
            )?;
        }
    }
    check(
        "track stations",
        tables.geometry.len(),
        capacity::MAX_STATIONS,
    )?;
    check(
        "track segments",
        tables.segments.len(),
        capacity::MAX_SEGMENTS,
    )?;
    check(
        "vehicle types",
        c.vehicles.len(),
        capacity::MAX_VEHICLE_TYPES,
    )?;
    check(
        "observation points",
        c.bridge.spec.observe.len(),
        capacity::MAX_OBSERVE_POINTS,
    )?;
    for (i, v) in c.vehicles.iter().enumerate() {
        if c.vehicles[..i].iter().any(|w| w.spec.name == v.spec.name) {
            return Err(WriteError::DuplicateVehicle(v.spec.name.clone()));
        }
    }
    Ok(())
}

/// Provenance: the source TOML's SHA-256, the writer, the bridge's name,
/// the coordinate count, dt \[s\] and the rail height \[m\].
fn provenance_section(c: &PackageContents<'_>) -> Result<Vec<u8>, WriteError> {
    let n_coordinates = c.basis.coordinates();
    let mut p = Buf::default();
    p.0.extend_from_slice(&Sha256::digest(c.source_toml.as_bytes()));
    p.name(concat!("railquake-rom ", env!("CARGO_PKG_VERSION")))?;
    p.name(&c.bridge.spec.name)?;
    p.u32(n_coordinates);
    p.u32(0);
    p.f64(c.dt);
    p.f64(c.bridge.frame.rail_height);

    Ok(p.0)
}

/// Track: the segments and the stations' geometry.
fn track_section(c: &PackageContents<'_>, tables: &TrackTables) -> Vec<u8> {
    let mut t = Buf::default();
    t.u32(tables.segments.len());
    t.u32(tables.geometry.len());
    t.f64(c.bridge.spec.length());
    t.f64(c.bridge.frame.rail_height);
    for s in &tables.segments {
        t.f64(s.s_start);
        t.f64(s.spacing);
        t.u32(s.first_station);
        t.u32(s.count);
    }
    t.f64s(tables.geometry.iter().flatten().copied());

    t.0
}

/// Shapes: each station's shape values, row by row.
fn shapes_section(tables: &TrackTables) -> Vec<u8> {
    let mut s = Buf::default();
    s.u32(tables.geometry.len());
    s.u32(tables.modes);
    // [station][row][column]: the tables hold [station][column][row].
    for station in tables.values.chunks(tables.modes.max(1)) {
        for row in 0..format::SHAPE_VALUES {
            s.f64s(station.iter().map(|v| v[row]));
        }
    }

    s.0
}

/// Observation points: their names and stations \[m\].
fn observe_section(c: &PackageContents<'_>) -> Result<Vec<u8>, WriteError> {
    let mut o = Buf::default();
    o.u32(c.bridge.spec.observe.len());
    o.u32(0);
    for point in &c.bridge.spec.observe {
        o.name(&point.name)?;
        o.f64(point.s);
    }

    Ok(o.0)
}

/// Vehicles: one record per vehicle type.
fn vehicles_section(c: &PackageContents<'_>) -> Result<Vec<u8>, WriteError> {
    let mut v = Buf::default();
    v.u32(c.vehicles.len());
    v.u32(0);
    for veh in c.vehicles {
        v.0.extend_from_slice(&vehicle_record(veh)?);
    }

    Ok(v.0)
}

/// Irregularity: the samples, their start and spacing \[m\], and the
/// hunting (zero amplitude when none).
fn irregularity_section(irr: &TrackIrregularity) -> Result<Vec<u8>, WriteError> {
    check(
        "irregularity samples",
        irr.samples.len(),
        capacity::MAX_IRREGULARITY_SAMPLES,
    )?;
    let mut b = Buf::default();
    b.u32(irr.samples.len());
    b.u32(0);
    let h = irr.hunting.unwrap_or(Hunting {
        amplitude: 0.0,
        wavelength: 1.0,
        phase: 0.0,
        conicity: 0.0,
    });
    b.f64s([
        irr.s_start,
        irr.spacing,
        h.amplitude,
        h.wavelength,
        h.phase,
        h.conicity,
    ]);
    b.f64s(irr.samples.iter().flatten().copied());
    Ok(b.0)
}

/// The package: header, section table, sections, CRC-32 trailer.
fn assemble(sections: &[(SectionId, Vec<u8>)]) -> Vec<u8> {
    let table_len = sections.len() * format::SECTION_ENTRY_LEN;
    let mut offset = format::HEADER_LEN + table_len;
    let body_len = offset + sections.iter().map(|(_, b)| b.len()).sum::<usize>();
    let total = body_len + format::TRAILER_LEN;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&format::MAGIC);
    out.extend_from_slice(&format::FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(sections.len() as u32).to_le_bytes());
    for (id, bytes) in sections {
        out.extend_from_slice(&(*id as u32).to_le_bytes());
        out.extend_from_slice(&(offset as u32).to_le_bytes());
        out.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
        offset += bytes.len();
    }
    for (_, bytes) in sections {
        out.extend_from_slice(bytes);
    }
    let crc = railquake_core::crc32::crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// The package `bytes` with section `id` set to `section` (added, or in
/// place of the one it held), its length and checksum rewritten: how an
/// optional section (the contact's) joins a package built without it.
pub fn with_section(bytes: &[u8], id: SectionId, section: Vec<u8>) -> Result<Vec<u8>, WriteError> {
    railquake_core::package::ModelPackage::parse(bytes)
        .map_err(|e| WriteError::NotAPackage(e.to_string()))?;
    let word = |at: usize| -> usize {
        bytes
            .get(at..at + 4)
            .and_then(|b| b.try_into().ok())
            .map_or(0, |b| u32::from_le_bytes(b) as usize)
    };
    let count = word(12);
    let mut sections: Vec<(SectionId, Vec<u8>)> = (0..count)
        .filter_map(|i| {
            let e = format::HEADER_LEN + i * format::SECTION_ENTRY_LEN;
            let kept = SectionId::from_raw(word(e) as u32)?;
            let (start, len) = (word(e + 4), word(e + 8));
            Some((kept, bytes.get(start..start + len)?.to_vec()))
        })
        .filter(|(kept, _)| *kept != id)
        .collect();
    sections.push((id, section));
    Ok(assemble(&sections))
}

/// Why a package could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The bridge TOML is invalid.
    #[error(transparent)]
    Spec(#[from] crate::bridge::spec::SpecError),
    /// The eigen-solve failed.
    #[error(transparent)]
    Eigen(#[from] crate::linalg::EigenError),
    /// The local basis could not be built.
    #[error(transparent)]
    Local(#[from] LocalBasisError),
    /// Serialisation failed.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// The step a package is built for when none is asked \[s\]: the engine's
/// default (docs/engine.md), 1 ms.
pub const DEFAULT_DT: f64 = 1e-3;

/// Builds a package from bridge TOML text and vehicle types: modes, tables,
/// serialisation.
pub fn build(
    source_toml: &str,
    vehicles: &[VehicleModel],
    n_modes: usize,
    dt: f64,
) -> Result<Vec<u8>, BuildError> {
    build_with_track(source_toml, vehicles, n_modes, dt, None)
}

/// [`build`] with track irregularities and hunting.
pub fn build_with_track(
    source_toml: &str,
    vehicles: &[VehicleModel],
    n_modes: usize,
    dt: f64,
    irregularity: Option<&TrackIrregularity>,
) -> Result<Vec<u8>, BuildError> {
    let bridge = BridgeModel::from_toml(source_toml)?;
    let modes = bridge.modes(n_modes)?;
    write_for(&bridge, &modes, source_toml, vehicles, dt, irregularity)
}

/// [`build_with_track`] for a bridge model and modes already computed (so
/// that one FE model serves several packages, and the modes other uses).
pub fn write_for(
    bridge: &BridgeModel,
    modes: &Modes,
    source_toml: &str,
    vehicles: &[VehicleModel],
    dt: f64,
    irregularity: Option<&TrackIrregularity>,
) -> Result<Vec<u8>, BuildError> {
    let tables = bridge.track_tables(&modes.modes);
    let basis = BasisContents::Global {
        modes,
        tables: &tables,
    };
    write_basis(bridge, basis, source_toml, vehicles, dt, irregularity)
}

/// Serialises the package of `bridge` with `basis` and the bridge's limits.
fn write_basis(
    bridge: &BridgeModel,
    basis: BasisContents<'_>,
    source_toml: &str,
    vehicles: &[VehicleModel],
    dt: f64,
    irregularity: Option<&TrackIrregularity>,
) -> Result<Vec<u8>, BuildError> {
    Ok(write(&PackageContents {
        bridge,
        basis,
        vehicles,
        source_toml,
        dt,
        limits: bridge.spec.limits.resolve()?,
        irregularity,
    })?)
}

/// Builds a package with the span-local basis (fixed-interface modes to
/// `opts.cutoff_hz`, its Newmark matrix factored for `dt`).
pub fn build_local(
    source_toml: &str,
    vehicles: &[VehicleModel],
    opts: LocalOptions,
    dt: f64,
    irregularity: Option<&TrackIrregularity>,
) -> Result<Vec<u8>, BuildError> {
    let bridge = BridgeModel::from_toml(source_toml)?;
    write_local_for(&bridge, opts, source_toml, vehicles, dt, irregularity)
}

/// [`build_local`] for a bridge model already built.
pub fn write_local_for(
    bridge: &BridgeModel,
    opts: LocalOptions,
    source_toml: &str,
    vehicles: &[VehicleModel],
    dt: f64,
    irregularity: Option<&TrackIrregularity>,
) -> Result<Vec<u8>, BuildError> {
    let basis = LocalBasis::new(bridge, opts)?;
    let factor = basis.newmark_factor(dt)?;
    let tables = bridge.local_tables(&basis);
    let contents = BasisContents::Local {
        basis: &basis,
        factor: &factor,
        tables: &tables,
    };
    write_basis(bridge, contents, source_toml, vehicles, dt, irregularity)
}

/// Which reduced basis to build a package with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Basis {
    /// The lowest `modes` modes of the whole bridge.
    Global {
        /// Modes kept.
        modes: usize,
    },
    /// The span-local Craig–Bampton basis.
    Local(LocalOptions),
}

/// Builds the package of `bridge` with `basis`; returns the global modes
/// too when the basis is global (the full model's mode-acceleration
/// option uses them).
pub fn write_with(
    bridge: &BridgeModel,
    basis: Basis,
    source_toml: &str,
    vehicles: &[VehicleModel],
    dt: f64,
    irregularity: Option<&TrackIrregularity>,
) -> Result<(Vec<u8>, Option<Modes>), BuildError> {
    match basis {
        Basis::Global { modes } => {
            // Refuse before the eigen-solve what the core cannot hold.
            check("modes", modes, capacity::MAX_MODES)?;
            let found = bridge.modes(modes)?;
            let bytes = write_for(bridge, &found, source_toml, vehicles, dt, irregularity)?;
            Ok((bytes, Some(found)))
        }
        Basis::Local(opts) => Ok((
            write_local_for(bridge, opts, source_toml, vehicles, dt, irregularity)?,
            None,
        )),
    }
}

//! The optional contact section (layout in [`super::format`]): the
//! constants of the nonlinear wheel–rail contact, the rail on its pads, and
//! one contact table per wheel radius (docs/contact-references.md). A
//! package without it runs on linked wheelsets only.

use super::bytes::{f64_at, u32_at};
use super::format::{
    capacity::MAX_VEHICLE_TYPES, SectionId, CONTACT_CONSTANTS, CONTACT_HAS_RAIL_SHAPES,
    CONTACT_HAS_TRACK, CONTACT_HEADER_LEN, SHAPES_HEADER_LEN, SHAPE_VALUES,
};
use super::{ContactField, ModelPackage, PackageError, Range};
use crate::contact::ContactTable;

/// How far a table's tape radius may differ from a vehicle's wheel radius
/// and still be that wheel's \[m\] (the radii are copied, not computed).
const RADIUS_MATCH: f64 = 1e-9;

/// The contact's scalar constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactConstants {
    /// Shear modulus G \[Pa\].
    pub shear: f64,
    /// Friction coefficient μ.
    pub friction: f64,
    /// Speed below which creepages are formed at it \[m/s\].
    pub min_creep_speed: f64,
    /// Wheelset yaw inertia I_z \[kg m²\].
    pub yaw_inertia: f64,
    /// Yaw stiffness of the primary suspension to the track \[N m/rad\].
    pub yaw_stiffness: f64,
    /// Yaw damping \[N m s/rad\].
    pub yaw_damping: f64,
    /// Largest sub-step of the contact's integration \[s\].
    pub substep: f64,
}

/// The rail under each wheel on its pads, to the deck's rail line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailSupport {
    /// Rail mass under one wheel, lateral and vertical \[kg\].
    pub rail_mass: (f64, f64),
    /// Pads' lateral stiffness \[N/m\] and damping \[N s/m\].
    pub lateral: (f64, f64),
    /// Pads' vertical stiffness \[N/m\] and damping \[N s/m\].
    pub vertical: (f64, f64),
    /// The rail's characteristic lengths 1/β, lateral and vertical \[m\].
    pub bending_lengths: (f64, f64),
}

/// A validated contact section.
#[derive(Clone, Copy, Debug)]
pub struct ContactModel<'a> {
    bytes: &'a [u8],
    range: Range,
}

fn constant(bytes: &[u8], r: Range, i: usize) -> f64 {
    f64_at(bytes, r.start + 8 + 8 * i).unwrap_or(f64::NAN)
}

impl<'a> ContactModel<'a> {
    /// The section's constants.
    pub fn constants(&self) -> ContactConstants {
        let c = |i| constant(self.bytes, self.range, i);
        ContactConstants {
            shear: c(0),
            friction: c(1),
            min_creep_speed: c(2),
            yaw_inertia: c(3),
            yaw_stiffness: c(4),
            yaw_damping: c(5),
            substep: c(6),
        }
    }

    /// The rail on its pads; `None` where the rail follows the deck.
    pub fn track(&self) -> Option<RailSupport> {
        let flags = u32_at(self.bytes, self.range.start + 4)?;
        if flags & CONTACT_HAS_TRACK == 0 {
            return None;
        }
        let c = |i| constant(self.bytes, self.range, i);
        Some(RailSupport {
            rail_mass: (c(7), c(8)),
            lateral: (c(9), c(10)),
            vertical: (c(11), c(12)),
            bending_lengths: (c(13), c(14)),
        })
    }

    fn flags(&self) -> u32 {
        u32_at(self.bytes, self.range.start + 4).unwrap_or(0)
    }

    /// The block after the tables (the rail-level shapes), `None` without
    /// its flag or past the section.
    fn rail_shapes_block(&self) -> Option<Range> {
        if self.flags() & CONTACT_HAS_RAIL_SHAPES == 0 {
            return None;
        }
        let end = self.range.start + self.range.len;
        let mut at = self.range.start + CONTACT_HEADER_LEN;
        for _ in 0..self.table_count() {
            at = at.checked_add(8 + u32_at(self.bytes, at)? as usize)?;
        }
        let len = u32_at(self.bytes, at)? as usize;
        let start = at + 8;
        (start.checked_add(len)? <= end).then_some(Range { start, len })
    }

    /// Whether the section carries the shapes at the rail's level (bytes
    /// of the block, 0 without it).
    pub fn rail_shapes_bytes(&self) -> usize {
        self.rail_shapes_block().map_or(0, |b| b.len)
    }

    /// Number of tables.
    pub fn table_count(&self) -> usize {
        u32_at(self.bytes, self.range.start).map_or(0, |n| n as usize)
    }

    /// Table `k`'s bytes (bounds-checked; `None` past the section).
    fn table_bytes(&self, k: usize) -> Option<&'a [u8]> {
        let end = self.range.start + self.range.len;
        let mut at = self.range.start + CONTACT_HEADER_LEN;
        for i in 0..=k {
            let len = u32_at(self.bytes, at)? as usize;
            let blob = self
                .bytes
                .get(at + 8..(at + 8).checked_add(len)?.min(end))?;
            if i == k {
                return (blob.len() == len).then_some(blob);
            }
            at += 8 + len;
        }
        None
    }

    /// Table `k`.
    pub fn table(&self, k: usize) -> Option<ContactTable<&'a [u8]>> {
        ContactTable::revalidated_header(self.table_bytes(k)?)
    }

    /// The table of a wheel of tape radius `radius` \[m\].
    pub fn table_for(&self, radius: f64) -> Option<ContactTable<&'a [u8]>> {
        (0..self.table_count())
            .filter_map(|k| self.table(k))
            .find(|t| (t.header().tape_radius - radius).abs() <= RADIUS_MATCH)
    }
}

impl<'a> ModelPackage<'a> {
    /// The nonlinear contact, if the package carries it.
    pub fn contact(&self) -> Option<ContactModel<'a>> {
        self.contact.map(|range| ContactModel {
            bytes: self.bytes,
            range,
        })
    }

    /// The package as a wheel on contact sees the bridge: its shapes those
    /// of the rail's line on its pads (the deck's blended by the rail's
    /// bending) where the contact section carries them, else itself.
    pub fn at_rail_level(&self) -> ModelPackage<'a> {
        let mut view = *self;
        if let Some(block) = self.contact().and_then(|c| c.rail_shapes_block()) {
            view.shapes = block;
        }
        view
    }

    /// Checks the rail-level shapes against the package's Shapes: same
    /// station count and columns, the whole block present, finite.
    fn validate_rail_shapes(&self, model: &ContactModel<'a>) -> Result<(), PackageError> {
        let bad = PackageError::Contact {
            field: ContactField::RailShapes,
            index: 0,
        };
        if model.flags() & CONTACT_HAS_RAIL_SHAPES == 0 {
            return Ok(());
        }
        let block = match (model.track(), model.rail_shapes_block()) {
            (Some(_), Some(block)) => block,
            _ => return Err(bad),
        };
        let stations = u32_at(self.bytes, block.start).map(|n| n as usize);
        let columns = u32_at(self.bytes, block.start + 4).map(|n| n as usize);
        let values = self.n_stations * SHAPE_VALUES * self.n_columns;
        if stations != Some(self.n_stations)
            || columns != Some(self.n_columns)
            || block.len != SHAPES_HEADER_LEN + 8 * values
        {
            return Err(bad);
        }
        let finite = (0..values).all(|i| {
            f64_at(self.bytes, block.start + SHAPES_HEADER_LEN + 8 * i).is_some_and(f64::is_finite)
        });
        if finite {
            Ok(())
        } else {
            Err(bad)
        }
    }

    /// Checks the contact section: constants finite and in range, every
    /// table valid ([`ContactTable::parse`]), and a table for every
    /// vehicle type that has wheels.
    pub(super) fn validate_contact(&self) -> Result<(), PackageError> {
        let Some(model) = self.contact() else {
            return Ok(());
        };
        let (r, id) = (model.range, SectionId::Contact);
        let field = |field, index| PackageError::Contact { field, index };
        self.require_len(r, id, CONTACT_HEADER_LEN)?;
        let n = model.table_count();
        if n == 0 || n > MAX_VEHICLE_TYPES {
            return Err(field(ContactField::TableCount, n));
        }
        let flags = u32_at(self.bytes, r.start + 4).ok_or(PackageError::SectionBounds(id))?;
        if flags & !(CONTACT_HAS_TRACK | CONTACT_HAS_RAIL_SHAPES) != 0 {
            return Err(field(ContactField::Flags, 0));
        }
        for i in 0..CONTACT_CONSTANTS {
            if !constant(self.bytes, r, i).is_finite() {
                return Err(PackageError::NonFinite {
                    section: id,
                    index: i,
                });
            }
        }
        let c = model.constants();
        let positive = [
            c.shear,
            c.friction,
            c.min_creep_speed,
            c.yaw_inertia,
            c.substep,
        ];
        if positive.iter().any(|v| *v <= 0.0) || c.yaw_stiffness < 0.0 || c.yaw_damping < 0.0 {
            return Err(field(ContactField::Constants, 0));
        }
        if let Some(t) = model.track() {
            let (m, l, v, b) = (t.rail_mass, t.lateral, t.vertical, t.bending_lengths);
            let positive = [m.0, m.1, l.0, v.0, b.0, b.1];
            if positive.iter().any(|x| *x <= 0.0) || l.1 < 0.0 || v.1 < 0.0 {
                return Err(field(ContactField::Track, 0));
            }
        }
        for k in 0..n {
            let bytes = model
                .table_bytes(k)
                .ok_or(PackageError::SectionBounds(id))?;
            ContactTable::parse(bytes)
                .map_err(|error| PackageError::ContactTable { table: k, error })?;
        }
        self.validate_rail_shapes(&model)?;
        for v in 0..self.vehicle_count() {
            let radius = self.vehicle(v).map_or(0.0, |view| view.wheel_radius());
            if radius > 0.0 && model.table_for(radius).is_none() {
                return Err(field(ContactField::NoTableForWheel, v));
            }
        }
        Ok(())
    }
}

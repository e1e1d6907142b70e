//! The package's contact section: what the writer puts in, the core's reader
//! gets out, and a section the core cannot step on is refused by field —
//! a non-finite or non-monotone table, one short of the flange's climb, and
//! tables built for another wheel than the vehicles'.

use std::path::PathBuf;
use std::sync::OnceLock;

use railquake_core::contact::TableField;
use railquake_core::package::format::SectionId;
use railquake_core::package::{ContactField, ModelPackage, PackageError};
use railquake_rom::contact::section::contact_section;
use railquake_rom::contact::spec::ContactSpec;
use railquake_rom::contact::table::{wheel_table, TABLE_REACH, TABLE_STEP};
use railquake_rom::package::with_section;
use railquake_rom::vehicle::Train;

fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

fn package_of(train: &str) -> Vec<u8> {
    let text = std::fs::read_to_string(models_dir().join("bridges/ss32.toml")).unwrap();
    let train = Train::load(&models_dir().join(format!("trains/{train}.toml"))).unwrap();
    railquake_rom::package::build(&text, &train.vehicles, 10, 1e-3).unwrap()
}

/// ss32 with the CRH380A (wheel radius 0.43 m), without a contact section.
fn linked() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| package_of("crh380a-8"))
}

/// The bundled contact's section for wheel radius 0.43 m.
fn section() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| contact_section(&ContactSpec::bundled(), &[0.43, 0.43, 0.0]).unwrap())
}

/// The section header's length, then the first table's blob length field.
const FIRST_BLOB: usize = railquake_core::package::format::CONTACT_HEADER_LEN + 8;

fn with(section: Vec<u8>) -> Result<(), PackageError> {
    let bytes = with_section(linked(), SectionId::Contact, section).unwrap();
    ModelPackage::parse(&bytes).map(|_| ())
}

/// A row value of the first table's row `row`, candidate value `value`
/// (0 rise, 1 angle, … of the tread), set to `v` as f32.
fn set_row_value(section: &mut [u8], row: usize, value: usize, v: f32) {
    let at = FIRST_BLOB
        + railquake_core::contact::table::HEADER_LEN
        + railquake_core::contact::table::ROW_LEN * row
        + 4
        + 4 * value;
    section[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

#[test]
fn the_reader_returns_the_contact_the_writer_wrote() {
    let bytes = with_section(linked(), SectionId::Contact, section().to_vec()).unwrap();
    let p = ModelPackage::parse(&bytes).unwrap();
    let c = p.contact().expect("a contact section");
    let spec = ContactSpec::bundled();
    let k = c.constants();
    assert_eq!(
        (k.shear, k.friction, k.substep, k.yaw_stiffness),
        (
            spec.shear_modulus,
            spec.friction,
            spec.substep,
            spec.yaw_stiffness
        )
    );
    let t = spec.track.unwrap();
    assert_eq!(c.track().unwrap().rail_mass, t.rail_mass);
    assert_eq!(c.track().unwrap().bending_lengths, t.bending_lengths);
    // One table for the one radius, byte for byte the one the full model
    // builds for that wheel.
    assert_eq!(c.table_count(), 1);
    let wheel = spec.wheel.with_radius(0.43).unwrap();
    let own = wheel_table(
        &wheel,
        &spec.rail,
        (spec.contact_modulus, spec.poisson),
        TABLE_REACH,
        TABLE_STEP,
    )
    .unwrap();
    assert_eq!(c.table_for(0.43).unwrap().as_bytes(), own.as_bytes());
    assert!(c.table_for(0.46).is_none());
    // A package without the section has no contact.
    assert!(ModelPackage::parse(linked()).unwrap().contact().is_none());
}

#[test]
fn a_non_finite_row_is_refused_by_field() {
    let mut s = section().to_vec();
    set_row_value(&mut s, 17, 1, f32::NAN);
    let e = with(s).unwrap_err();
    assert!(
        matches!(e, PackageError::ContactTable { table: 0, error } if error.field == TableField::Finite && error.row == 17),
        "{e}"
    );
}

#[test]
fn a_rest_height_that_falls_outwards_is_refused_by_field() {
    let mut s = section().to_vec();
    // Row 900 (10 mm outwards; the centre is row 700) given a rest height
    // below the centred wheel's.
    set_row_value(&mut s, 900, 0, -0.01);
    let e = with(s).unwrap_err();
    assert!(
        matches!(e, PackageError::ContactTable { error, .. } if error.field == TableField::HeightNotMonotone && error.row == 900),
        "{e}"
    );
}

#[test]
fn a_table_short_of_the_climb_is_refused_by_field() {
    let mut s = section().to_vec();
    // The climb shift (header value 5) moved past the table's reach.
    let at = FIRST_BLOB + 8 + 8 * 5;
    s[at..at + 8].copy_from_slice(&0.04f64.to_le_bytes());
    let e = with(s).unwrap_err();
    assert!(
        matches!(e, PackageError::ContactTable { error, .. } if error.field == TableField::Reach),
        "{e}"
    );
}

#[test]
fn tables_for_another_wheel_are_refused_by_field() {
    // The Manchester car's wheels are 0.46 m; the section holds 0.43 m.
    let other = package_of("manchester-8");
    let bytes = with_section(&other, SectionId::Contact, section().to_vec()).unwrap();
    let e = ModelPackage::parse(&bytes).unwrap_err();
    assert!(
        matches!(
            e,
            PackageError::Contact {
                field: ContactField::NoTableForWheel,
                index: 0
            }
        ),
        "{e}"
    );
}

#[test]
fn bad_constants_are_refused_by_field() {
    let mut s = section().to_vec();
    // The friction coefficient (constant 1) set to zero.
    s[16..24].copy_from_slice(&0.0f64.to_le_bytes());
    let e = with(s).unwrap_err();
    assert!(
        matches!(
            e,
            PackageError::Contact {
                field: ContactField::Constants,
                ..
            }
        ),
        "{e}"
    );
}

/// Bit flips all over the contact section (every 97th byte, three bits)
/// give a typed error or a package whose tables answer without panicking.
#[test]
fn the_contact_section_survives_bit_flips() {
    for at in (0..section().len()).step_by(97) {
        for bit in [0u8, 4, 7] {
            let mut s = section().to_vec();
            s[at] ^= 1 << bit;
            let bytes = with_section(linked(), SectionId::Contact, s).unwrap();
            if let Ok(p) = ModelPackage::parse(&bytes) {
                let c = p.contact().unwrap();
                for k in 0..c.table_count() {
                    let t = c.table(k).unwrap();
                    for shift in [-0.05, -0.01, 0.0, 0.0123, 0.05] {
                        let _ = t.at(shift);
                    }
                }
            }
        }
    }
}

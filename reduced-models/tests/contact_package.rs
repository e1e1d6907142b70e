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

/// The core's rail-level shapes (`ModelPackage::at_rail_level`, written by
/// `with_contact_section` on pads) against a second implementation: the
/// full-order model's rail line (`RailLine`, the same Hetényi taps applied
/// to the FE shape functions on a 0.05 m grid) projected on each mode's
/// FE vector. viaduct-10x32, 12 modes, every 0.1 m along the deck, the
/// lateral, vertical and roll values. The package's own deck shapes match
/// the FE projection to round-off (the same modes, checked first). The
/// rail's line parts from the deck's where it rounds a span joint's kink
/// over ±2/β; the rail-level shapes are stored at the package's 2 m
/// stations and read by their cubic Hermite, whose error on that rounding
/// is of order (βh)⁴/384 ≈ 8 % of it (h = 2 m, 1/β = 0.85 m): held to
/// 15 % of the parting (measured 2–8 %) and 0.2 % of each mode's largest
/// value (measured 0.13 %), so the test tells a rail level from a deck
/// level.
#[test]
fn the_rail_level_shapes_are_the_full_models_rail_line() {
    use railquake_rom::bridge::BridgeModel;
    use railquake_rom::full::deck::FeDeck;
    use railquake_rom::full::rail_bending::{RailBending, RailLine};

    let text = std::fs::read_to_string(models_dir().join("bridges/viaduct-10x32.toml")).unwrap();
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let train = Train::load(&models_dir().join("trains/crh380a-8.toml")).unwrap();
    let n = 12;
    let linked = railquake_rom::package::build(&text, &train.vehicles, n, 1e-3).unwrap();
    let spec = ContactSpec::bundled();
    let bytes =
        railquake_rom::contact::section::with_contact_section(&linked, &spec, &[0.43]).unwrap();
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let rail = pkg.at_rail_level();
    let track = spec.track.unwrap();
    let modes = bridge.modes(n).unwrap();
    let line = RailLine::new(
        RailBending::from(track),
        (0.0, bridge.spec.length()),
        bridge.assembled.dofs.count,
        |s| FeDeck::point(&bridge, s),
    );
    // Value rows of y, z, θ in a DeckPoint's nine.
    let project = |p: &railquake_rom::full::deck::DeckPoint, mode: usize| -> [f64; 3] {
        let phi = &modes.modes[mode].shape;
        [0, 3, 6].map(|r| {
            p.eqs
                .iter()
                .zip(&p.rows)
                .map(|(e, row)| row[r] * phi[*e])
                .sum()
        })
    };
    let values = |a: railquake_core::package::ShapeAt| [a.y[0], a.z[0], a.theta[0]];
    let length = bridge.spec.length();
    for mode in 0..n {
        let samples: Vec<f64> = (1..(length / 0.1) as usize)
            .map(|k| k as f64 * 0.1)
            .collect();
        let largest = samples
            .iter()
            .flat_map(|&s| values(pkg.shape_at(s, mode).unwrap()))
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let (mut deck_error, mut rail_error, mut parted) = (0.0f64, 0.0f64, 0.0f64);
        for &s in &samples {
            let deck = values(pkg.shape_at(s, mode).unwrap());
            let fe = project(&FeDeck::point(&bridge, s).unwrap(), mode);
            let full_rail = project(&line.at(s).unwrap(), mode);
            let core_rail = values(rail.shape_at(s, mode).unwrap());
            for c in 0..3 {
                deck_error = deck_error.max((deck[c] - fe[c]).abs());
                rail_error = rail_error.max((core_rail[c] - full_rail[c]).abs());
                parted = parted.max((full_rail[c] - fe[c]).abs());
            }
        }
        eprintln!(
            "mode {mode}: deck {:.2e}, rail {:.2e}, rail parted from deck {:.2e} of {largest:.3e}",
            deck_error / largest,
            rail_error / largest,
            parted / largest
        );
        assert!(
            deck_error < 1e-9 * largest,
            "mode {mode}: the package's shapes are not the FE modes'"
        );
        assert!(
            rail_error < 0.15 * parted && rail_error < 2e-3 * largest,
            "mode {mode}: {rail_error} against a parting of {parted} (largest {largest})"
        );
    }
}

/// Rail-level shapes the core cannot read as the package's are refused by
/// field: a value not finite, a block cut short, another station count,
/// and shapes without the pads they belong to.
#[test]
fn rail_level_shapes_that_are_not_the_packages_are_refused() {
    use railquake_rom::contact::rail_shapes::rail_level_shapes;
    use railquake_rom::full::rail_bending::RailBending;

    let track = ContactSpec::bundled().track.unwrap();
    let good = rail_level_shapes(
        &ModelPackage::parse(linked()).unwrap(),
        RailBending::from(track),
    );
    let with_block = |block: &[u8], flags: u32| {
        let mut s = section().to_vec();
        s[4..8].copy_from_slice(&flags.to_le_bytes());
        s.extend_from_slice(&(block.len() as u32).to_le_bytes());
        s.extend_from_slice(&0u32.to_le_bytes());
        s.extend_from_slice(block);
        with(s)
    };
    let refused = Err(PackageError::Contact {
        field: ContactField::RailShapes,
        index: 0,
    });
    assert_eq!(with_block(&good, 3), Ok(()));
    let mut nan = good.clone();
    nan[8..16].copy_from_slice(&f64::NAN.to_le_bytes());
    assert_eq!(with_block(&nan, 3), refused);
    assert_eq!(with_block(&good[..good.len() - 8], 3), refused);
    let mut other = good.clone();
    let stations = u32::from_le_bytes(other[0..4].try_into().unwrap());
    other[0..4].copy_from_slice(&(stations + 1).to_le_bytes());
    assert_eq!(with_block(&other, 3), refused);
    assert_eq!(with_block(&good, 2), refused);
}

//! The engine on the span-local basis: the same physics as the full-order
//! model and the global basis, and a local section that does not hold
//! together refused by name.

mod common;

use railquake_core::engine::{Basis, Engine, EngineConfig, EngineError, TrainState};
use railquake_core::package::format::{self, SectionId, LOCAL_PADDING};
use railquake_core::package::{LocalField, ModelPackage, PackageError};
use railquake_rom::bridge::substructure::LocalOptions;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::full::FullModel;

fn local_package(text: &str, train: &railquake_rom::vehicle::Train) -> Vec<u8> {
    railquake_rom::package::build_local(text, &train.vehicles, LocalOptions::default(), 1e-3, None)
        .unwrap()
}

/// Shaking with the whole train crossing: 4 s of a 2.5 Hz lateral, 3.1 Hz
/// vertical and 1.7 Hz longitudinal ground motion of 0.2–0.3 g, head on the
/// bridge from the start.
fn ground(t: f64) -> [f64; 3] {
    use std::f64::consts::PI;
    [
        2.0 * (2.0 * PI * 1.7 * t).sin(),
        3.0 * (2.0 * PI * 2.5 * t).sin(),
        2.0 * (2.0 * PI * 3.1 * t).cos() - 2.0,
    ]
}

fn start() -> TrainState {
    TrainState {
        t: 0.0,
        s_head: 60.0,
        speed: 300.0 / 3.6,
        acceleration: 0.0,
    }
}

/// The local basis reproduces the full-order model as closely as the
/// 60-mode global basis does: every peak within the verify tolerance
/// (5 %, or 0.02 where the full value is below 0.4) and, in fact, within
/// 1 % — the fixed-interface modes to 60 Hz plus exact statics leave less
/// truncation than 60 global modes (measured: docs/local-basis.md).
#[test]
fn local_basis_agrees_with_the_full_model() {
    let text = common::bridge_text("viaduct-10x32");
    let train = common::train("crh380a-8");
    let consist = common::consist(&train);
    let local = local_package(&text, &train);
    let pkg = ModelPackage::parse(&local).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let mut e = Engine::new(pkg, &consist, cfg, start()).unwrap();
    assert_eq!(e.basis(), Basis::Local);
    let peaks = |p: &railquake_core::engine::Peaks| {
        [
            p.derailment.value,
            p.offload.value,
            p.unloading.value,
            p.lateral_force_ratio.value,
        ]
    };
    let mut deck_local: f64 = 0.0;
    for k in 0..=800 {
        let t = k as f64 * 5e-3;
        e.push_ground(t, ground(t)).unwrap();
        deck_local = deck_local.max(e.deck_response(144.0).unwrap()[0].abs());
    }
    let reduced = peaks(e.peaks());
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let mut full = FullModel::new(&bridge, pkg, &consist, cfg, start()).unwrap();
    let (full_peaks, deck_full) = {
        let mut deck: f64 = 0.0;
        for k in 0..=800 {
            let t = k as f64 * 5e-3;
            full.push_ground(t, ground(t)).unwrap();
            deck = deck.max(full.deck_response(144.0).unwrap()[0].abs());
        }
        (peaks(full.peaks()), deck)
    };
    for (name, r, f) in ["D", "O", "U", "H"]
        .iter()
        .zip(reduced)
        .zip(full_peaks)
        .map(|((n, r), f)| (n, r, f))
    {
        assert!(f > 0.01, "{name}: the shaking should load the wheels ({f})");
        assert!((r - f).abs() <= 0.01 * f, "{name}: local {r}, full {f}");
    }
    assert!(
        (deck_local - deck_full).abs() <= 0.01 * deck_full,
        "deck: local {deck_local}, full {deck_full}"
    );
}

/// Byte offset and length of a section.
fn section(bytes: &[u8], id: SectionId) -> (usize, usize) {
    let n = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    (0..n)
        .map(|i| {
            let e = format::HEADER_LEN + i * format::SECTION_ENTRY_LEN;
            let f = |k: usize| u32::from_le_bytes(bytes[e + k..e + k + 4].try_into().unwrap());
            (f(0), f(4) as usize, f(8) as usize)
        })
        .find(|(raw, _, _)| *raw == id as u32)
        .map(|(_, o, l)| (o, l))
        .unwrap()
}

fn reseal(bytes: &mut [u8]) {
    let body = bytes.len() - 4;
    let crc = railquake_core::crc32::crc32(&bytes[..body]);
    bytes[body..].copy_from_slice(&crc.to_le_bytes());
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize
}

/// Each kind of inconsistency in the local section is refused with the
/// field it breaks: a coupling entry pointing past the interface, a
/// negative Newmark pivot (the interface matrix not positive definite), a
/// segment whose shape columns are all empty, a kernel table that differs
/// from the shape tables, a factor that does not solve
/// the stored matrices (refused when an engine is built), and a dt other
/// than the factor's.
#[test]
fn an_inconsistent_local_section_is_refused_by_name() {
    let text = common::bridge_text("ss32");
    let train = common::train("crh380a-8");
    let consist = common::consist(&train);
    let good = local_package(&text, &train);
    let pkg = ModelPackage::parse(&good).unwrap();
    let counts = pkg.local().unwrap().counts();
    let (local_at, _) = section(&good, SectionId::Local);
    let n = counts.coordinates();
    let modes_at = local_at + format::LOCAL_HEADER_LEN + 24 * n;
    let coupling_at = modes_at + format::LOCAL_MODE_RECORD_LEN * counts.modes;
    let interface_at = coupling_at + format::LOCAL_COUPLING_RECORD_LEN * counts.coupling;
    let k_at = interface_at + format::LOCAL_INTERFACE_RECORD_LEN * counts.interface;
    let factor_at = k_at + 2 * 8 * counts.profile;
    let columns_at = factor_at + 8 * counts.profile;
    let refused = |edit: &dyn Fn(&mut Vec<u8>)| {
        let mut bad = good.clone();
        edit(&mut bad);
        reseal(&mut bad);
        ModelPackage::parse(&bad).unwrap_err()
    };
    // A coupling entry's interface DOF out of range.
    let err = refused(&|b| {
        b[coupling_at..coupling_at + 4].copy_from_slice(&(counts.interface as u32).to_le_bytes())
    });
    assert_eq!(
        err,
        PackageError::Local {
            field: LocalField::InterfaceIndex,
            index: 0
        }
    );
    assert!(
        err.to_string().contains("coupling interface index"),
        "{err}"
    );
    // The first interface row's pivot (its only value: row 0 starts at 0).
    assert_eq!(u32_at(&good, interface_at), 0);
    let err = refused(&|b| b[factor_at..factor_at + 8].copy_from_slice(&(-1.0f64).to_le_bytes()));
    assert_eq!(
        err,
        PackageError::Local {
            field: LocalField::NotPositiveDefinite,
            index: counts.modes
        }
    );
    assert!(err.to_string().contains("not positive definite"), "{err}");
    // Segment 3 without any shape column.
    let seg = columns_at + 4 * counts.width * 3;
    let err = refused(&|b| {
        for k in 0..counts.width {
            b[seg + 4 * k..seg + 4 * k + 4].copy_from_slice(&LOCAL_PADDING.to_le_bytes());
        }
    });
    assert_eq!(
        err,
        PackageError::Local {
            field: LocalField::EmptySegment,
            index: 3
        }
    );
    assert!(err.to_string().contains("segment without shapes"), "{err}");
    // A kernel value that no longer matches the shape tables it lays out.
    let kernel_at = columns_at + 4 * counts.width * counts.segments;
    let err = refused(&|b| {
        let v = f64::from_le_bytes(b[kernel_at..kernel_at + 8].try_into().unwrap());
        b[kernel_at..kernel_at + 8].copy_from_slice(&(v + 1e-3).to_le_bytes())
    });
    assert_eq!(
        err,
        PackageError::Local {
            field: LocalField::Kernel,
            index: 0
        }
    );
    // A factor that no longer solves the matrices: the package parses, the
    // engine refuses it.
    let mut bad = good.clone();
    let pivot = f64::from_le_bytes(bad[factor_at..factor_at + 8].try_into().unwrap());
    bad[factor_at..factor_at + 8].copy_from_slice(&(1.5 * pivot).to_le_bytes());
    reseal(&mut bad);
    let pkg = ModelPackage::parse(&bad).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let err = Engine::new(pkg, &consist, cfg, start()).err().unwrap();
    assert_eq!(
        err,
        EngineError::Package(PackageError::Local {
            field: LocalField::Factor,
            index: 0
        })
    );
    // Another dt than the factor's.
    let pkg = ModelPackage::parse(&good).unwrap();
    let cfg = EngineConfig {
        dt: 5e-4,
        ..EngineConfig::with_limits(pkg.limits())
    };
    let err = Engine::new(pkg, &consist, cfg, start()).err().unwrap();
    assert!(
        matches!(
            err,
            EngineError::TimeStepMismatch {
                package_ns: 1_000_000,
                requested_ns: 500_000
            }
        ),
        "{err:?}"
    );
    assert!(
        err.to_string().contains("rebuild the package with --dt"),
        "{err}"
    );
}

/// Track irregularities and hunting keep working on the local basis: with
/// an alignment and a vertical profile of 2 mm and 12 m and the default
/// hunting, the whole train crossing the still viaduct at 300 km/h, the
/// local engine's peaks agree with the full-order model's within 1 % (the
/// rail's own motion enters both identically; what differs is the
/// bridge's truncation).
#[test]
fn track_irregularities_and_hunting_work_on_the_local_basis() {
    use railquake_rom::package::{Hunting, TrackIrregularity};
    use std::f64::consts::PI;
    let text = common::bridge_text("viaduct-10x32");
    let train = common::train("crh380a-8");
    let consist = common::consist(&train);
    let (s_start, spacing) = (-400.0, 0.25);
    let track = TrackIrregularity {
        s_start,
        spacing,
        samples: (0..=4000)
            .map(|i| {
                let s = s_start + spacing * i as f64;
                let w = (2.0 * PI * s / 12.0).sin();
                [2e-3 * w, 2e-3 * w, 0.0]
            })
            .collect(),
        hunting: Some(Hunting {
            amplitude: 3.5e-3,
            wavelength: 10.0,
            phase: 0.0,
            conicity: 0.2,
        }),
    };
    let bridge = BridgeModel::from_toml(&text).unwrap();
    let bytes = railquake_rom::package::write_local_for(
        &bridge,
        LocalOptions::default(),
        &text,
        &train.vehicles,
        1e-3,
        Some(&track),
    )
    .unwrap();
    let pkg = ModelPackage::parse(&bytes).unwrap();
    assert!(pkg.has_track_input() && pkg.local().is_some());
    let cfg = EngineConfig::with_limits(pkg.limits());
    let mut e = Engine::new(pkg, &consist, cfg, start()).unwrap();
    let mut full = FullModel::new(&bridge, pkg, &consist, cfg, start()).unwrap();
    for k in 0..=600 {
        let t = k as f64 * 5e-3;
        e.push_ground(t, [0.0; 3]).unwrap();
        full.push_ground(t, [0.0; 3]).unwrap();
    }
    let (r, f) = (e.peaks(), full.peaks());
    for (name, r, f) in [
        ("D", r.derailment.value, f.derailment.value),
        ("O", r.offload.value, f.offload.value),
        ("U", r.unloading.value, f.unloading.value),
    ] {
        assert!(f > 0.01, "{name}: the track should load the wheels ({f})");
        assert!((r - f).abs() <= 0.01 * f, "{name}: local {r}, full {f}");
    }
}

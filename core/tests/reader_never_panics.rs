//! The package reader on arbitrary bytes: a typed error, never a panic.

use proptest::prelude::*;
use railquake_core::package::{ModelPackage, PackageError};

/// A header that passes the magic, version, length and CRC checks, followed
/// by arbitrary section-table and section bytes: the validation of the
/// sections themselves is what gets exercised.
fn sealed(body: &[u8]) -> Vec<u8> {
    let mut bytes = Vec::new();
    bytes.extend_from_slice(b"RQMP");
    bytes.extend_from_slice(&railquake_core::package::format::FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&0u16.to_le_bytes());
    let total = 16 + body.len() + 4;
    bytes.extend_from_slice(&(total as u32).to_le_bytes());
    bytes.extend_from_slice(&body.get(..4).map_or(0, |_| 7u32).to_le_bytes());
    bytes.extend_from_slice(body);
    let crc = railquake_core::crc32::crc32(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let _ = ModelPackage::parse(&bytes);
    }

    #[test]
    fn sealed_random_sections_never_panic(body in proptest::collection::vec(any::<u8>(), 0..1024)) {
        let bytes = sealed(&body);
        if let Ok(p) = ModelPackage::parse(&bytes) {
            let _ = p.shape_at(1.0, 0);
        }
    }

    /// Section tables that point at plausible offsets, with random contents.
    #[test]
    fn sealed_plausible_tables_never_panic(
        entries in proptest::collection::vec((1u32..10, 0u32..2048, 0u32..2048), 0..10),
        fill in proptest::collection::vec(any::<u8>(), 0..2048),
    ) {
        let mut body = Vec::new();
        for (id, off, len) in &entries {
            body.extend_from_slice(&id.to_le_bytes());
            body.extend_from_slice(&off.to_le_bytes());
            body.extend_from_slice(&len.to_le_bytes());
        }
        body.extend_from_slice(&fill);
        let mut bytes = sealed(&body);
        bytes[12..16].copy_from_slice(&(entries.len() as u32).to_le_bytes());
        let n = bytes.len() - 4;
        let crc = railquake_core::crc32::crc32(&bytes[..n]);
        bytes[n..].copy_from_slice(&crc.to_le_bytes());
        let _ = ModelPackage::parse(&bytes);
    }
}

#[test]
fn wrong_magic_and_short_input_are_named() {
    assert_eq!(
        ModelPackage::parse(b"RQ").unwrap_err(),
        PackageError::TooShort { len: 2 }
    );
    assert_eq!(
        ModelPackage::parse(b"NOPE0000000000000000").unwrap_err(),
        PackageError::BadMagic
    );
}

#[test]
fn an_empty_but_sealed_package_misses_its_sections() {
    let bytes = sealed(&[]);
    let mut bytes = bytes;
    bytes[12..16].copy_from_slice(&0u32.to_le_bytes());
    let n = bytes.len() - 4;
    let crc = railquake_core::crc32::crc32(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
    assert!(matches!(
        ModelPackage::parse(&bytes),
        Err(PackageError::MissingSection(_))
    ));
}

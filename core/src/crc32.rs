//! CRC-32 (IEEE 802.3, CRC-32/ISO-HDLC: reflected polynomial 0xEDB88320,
//! initial value and final XOR 0xFFFF_FFFF): the checksum of zlib, PNG and
//! gzip, so a package can be checked with any standard tool. Computed by the
//! `crc` crate (no_std, its table built at compile time).

use crc::{Crc, CRC_32_ISO_HDLC};

const IEEE: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// CRC-32 of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    IEEE.checksum(bytes)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing)]
    use super::crc32;

    /// The standard check value of CRC-32/ISO-HDLC (the "123456789" test vector).
    #[test]
    fn check_value_of_the_standard_test_vector() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn empty_input_is_zero() {
        assert_eq!(crc32(b""), 0);
    }

    /// The definition, bit by bit (no table), as the independent reference.
    fn bitwise(bytes: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        c ^ 0xFFFF_FFFF
    }

    /// The crate agrees with the bitwise definition on inputs of every
    /// length up to 300 bytes (every alignment of its table loop).
    #[test]
    fn agrees_with_the_bitwise_definition() {
        let data: [u8; 300] =
            core::array::from_fn(|i| (i as u32).wrapping_mul(2_654_435_761) as u8);
        for n in 0..=data.len() {
            assert_eq!(crc32(&data[..n]), bitwise(&data[..n]), "length {n}");
        }
    }
}

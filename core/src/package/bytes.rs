//! Bounds-checked little-endian reads from a byte slice. Every read returns
//! `None` instead of panicking when it would leave the slice.

/// `u32` at byte offset `off`.
pub fn u32_at(bytes: &[u8], off: usize) -> Option<u32> {
    let b = bytes.get(off..off.checked_add(4)?)?;
    let arr: [u8; 4] = b.try_into().ok()?;
    Some(u32::from_le_bytes(arr))
}

/// `u16` at byte offset `off`.
pub fn u16_at(bytes: &[u8], off: usize) -> Option<u16> {
    let b = bytes.get(off..off.checked_add(2)?)?;
    let arr: [u8; 2] = b.try_into().ok()?;
    Some(u16::from_le_bytes(arr))
}

/// `f64` at byte offset `off`.
pub fn f64_at(bytes: &[u8], off: usize) -> Option<f64> {
    let b = bytes.get(off..off.checked_add(8)?)?;
    let arr: [u8; 8] = b.try_into().ok()?;
    Some(f64::from_le_bytes(arr))
}

/// NUL-padded UTF-8 name of `len` bytes at `off`.
pub fn name_at(bytes: &[u8], off: usize, len: usize) -> Option<&str> {
    let b = bytes.get(off..off.checked_add(len)?)?;
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    core::str::from_utf8(b.get(..end)?).ok()
}

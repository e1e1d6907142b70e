//! Links `railquake-core` into a `#![no_std]` static library with its own
//! panic handler. If anything in the core's dependency graph pulled in `std`,
//! its `panic_impl` lang item would clash with the one below and the build
//! would fail.
#![no_std]

use core::panic::PanicInfo;

/// Validates a model package held in a caller-owned buffer; returns the
/// number of modes, or -1 if the package is rejected. Exported so that the
/// linker keeps the reader's code in the archive.
///
/// # Safety
/// `ptr` must point to `len` readable bytes.
#[no_mangle]
pub unsafe extern "C" fn rq_check_package(ptr: *const u8, len: usize) -> i32 {
    // SAFETY: the caller guarantees `ptr`/`len` describe a readable buffer.
    let bytes = unsafe { core::slice::from_raw_parts(ptr, len) };
    match railquake_core::package::ModelPackage::parse(bytes) {
        Ok(p) => p.mode_count() as i32,
        Err(_) => -1,
    }
}

#[panic_handler]
fn panic(_info: &PanicInfo) -> ! {
    loop {}
}

//! Number fields.

use super::RecordErrorKind;

/// Parses field `index` (1-based, for the error) as a finite `f64`. Accepts
/// the Fortran forms of the formats (".9984852E-03", "1.0D-03").
pub fn finite(text: &str, index: usize) -> Result<f64, RecordErrorKind> {
    let t = text.trim();
    let v: f64 = match t.parse() {
        Ok(v) => v,
        Err(_) => {
            // Fortran double-precision exponent.
            let mut buf = [0u8; 40];
            let bytes = t.as_bytes();
            let out = buf
                .get_mut(..bytes.len())
                .ok_or(RecordErrorKind::BadNumber { field: index })?;
            for (o, b) in out.iter_mut().zip(bytes) {
                *o = if *b == b'D' || *b == b'd' { b'E' } else { *b };
            }
            core::str::from_utf8(out)
                .ok()
                .and_then(|s| s.parse().ok())
                .ok_or(RecordErrorKind::BadNumber { field: index })?
        }
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(RecordErrorKind::NonFinite { field: index })
    }
}

//! Number formatting as the SCR server writes it: C++ stream / printf `%g` with 6 significant digits.

use std::fmt::Write as _;

/// A stack buffer for one formatted number (no allocation on the hot path).
struct Buf {
    bytes: [u8; 48],
    len: usize,
}

impl Buf {
    fn new() -> Self {
        Self { bytes: [0; 48], len: 0 }
    }
    fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

impl std::fmt::Write for Buf {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let b = s.as_bytes();
        let end = self.len + b.len();
        if end > self.bytes.len() {
            return Err(std::fmt::Error);
        }
        self.bytes[self.len..end].copy_from_slice(b);
        self.len = end;
        Ok(())
    }
}

/// Removes trailing zeros of a fractional part, and the point if nothing is left after it.
fn strip_fraction_zeros(s: &[u8]) -> &[u8] {
    if !s.contains(&b'.') {
        return s;
    }
    let mut end = s.len();
    while end > 0 && s[end - 1] == b'0' {
        end -= 1;
    }
    if end > 0 && s[end - 1] == b'.' {
        end -= 1;
    }
    &s[..end]
}

/// Appends `v` as C's `printf("%g", v)` (precision 6) does: the exponent X of the `%e` form decides
/// between fixed (−4 ≤ X < 6, precision 5 − X) and scientific notation; trailing zeros are removed;
/// the exponent has a sign and at least two digits (`3.01992e-07`). Non-finite values print as C
/// prints them (`nan`, `inf`, `-inf`).
pub fn push_g(out: &mut Vec<u8>, v: f64) {
    if v.is_nan() {
        out.extend_from_slice(b"nan");
        return;
    }
    if v.is_infinite() {
        out.extend_from_slice(if v > 0.0 { b"inf" } else { b"-inf" });
        return;
    }
    let mut e = Buf::new();
    // "{:.5e}" cannot fail for a finite f64 in 48 bytes.
    let _ = write!(e, "{v:.5e}");
    let s = e.as_bytes();
    let epos = s.iter().position(|&c| c == b'e').unwrap_or(s.len());
    let exp: i32 =
        std::str::from_utf8(&s[(epos + 1).min(s.len())..]).ok().and_then(|t| t.parse().ok()).unwrap_or(0);
    if !(-4..6).contains(&exp) {
        out.extend_from_slice(strip_fraction_zeros(&s[..epos]));
        out.push(b'e');
        out.push(if exp < 0 { b'-' } else { b'+' });
        let a = exp.unsigned_abs();
        if a < 10 {
            out.push(b'0');
        }
        let mut d = Buf::new();
        let _ = write!(d, "{a}");
        out.extend_from_slice(d.as_bytes());
    } else {
        let mut f = Buf::new();
        let _ = write!(f, "{:.*}", (5 - exp) as usize, v);
        out.extend_from_slice(strip_fraction_zeros(f.as_bytes()));
    }
}

/// `v` formatted by [`push_g`], as a `String`.
pub fn format_g(v: f64) -> String {
    let mut out = Vec::with_capacity(16);
    push_g(&mut out, v);
    String::from_utf8(out).unwrap_or_default()
}

/// Appends `v` with exactly `decimals` digits after the point (printf `%.Nf`).
pub(crate) fn push_fixed(out: &mut Vec<u8>, v: f64, decimals: usize) {
    let mut f = Buf::new();
    if write!(f, "{v:.decimals$}").is_err() {
        // Only huge magnitudes overflow the buffer; fall back to %g for them.
        push_g(out, v);
        return;
    }
    out.extend_from_slice(f.as_bytes());
}

/// Appends an integer in decimal.
pub(crate) fn push_int(out: &mut Vec<u8>, v: i64) {
    let mut f = Buf::new();
    let _ = write!(f, "{v}");
    out.extend_from_slice(f.as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_matches_printf_on_hand_checked_values() {
        // Expected strings are what glibc printf("%g") prints for these values.
        let cases: &[(f64, &str)] = &[
            (0.0, "0"),
            (-0.0, "-0"),
            (200.0, "200"),
            (-1.0, "-1"),
            (3.01992e-07, "3.01992e-07"),
            (6351.65, "6351.65"),
            (0.000488281, "0.000488281"),
            (0.0001, "0.0001"),
            (0.00001, "1e-05"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e+06"),
            (999999.5, "1e+06"),
            (9.999996, "10"),
            (0.3, "0.3"),
            (-2.54862e-05, "-2.54862e-05"),
            (1e100, "1e+100"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for &(v, want) in cases {
            assert_eq!(format_g(v), want, "value {v:e}");
        }
    }

    #[test]
    fn fixed_keeps_the_sign_of_small_negatives() {
        let mut out = Vec::new();
        push_fixed(&mut out, -0.00001, 4);
        assert_eq!(out, b"-0.0000");
        out.clear();
        push_fixed(&mut out, 0.005, 4);
        assert_eq!(out, b"0.0050");
    }
}

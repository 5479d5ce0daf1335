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

/// Powers of ten exactly representable in f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18,
    1e19, 1e20, 1e21, 1e22,
];

/// `|v|` rounded to 6 significant digits as (digits in 100000..=999999, decimal exponent), by exact
/// f64 operations; `None` when the result could be a rounding tie or is out of the fast range (the
/// caller then uses the exact, slower formatter).
fn six_digits(a: f64) -> Option<(u32, i32)> {
    let mut e = a.log10().floor() as i32;
    for _ in 0..2 {
        let k = 5 - e;
        if k.unsigned_abs() as usize >= POW10.len() {
            return None;
        }
        let p = POW10[k.unsigned_abs() as usize];
        // One correctly rounded operation: the error is below 1e-10 of a unit for |scaled| < 1e6.
        let scaled = if k >= 0 { a * p } else { a / p };
        let r = scaled.round();
        if (scaled - scaled.floor() - 0.5).abs() < 1e-6 {
            return None;
        }
        if r >= 1_000_000.0 {
            e += 1;
            continue;
        }
        if r < 100_000.0 {
            e -= 1;
            continue;
        }
        return Some((r as u32, e));
    }
    None
}

fn push_digits(out: &mut Vec<u8>, digits: &[u8]) {
    out.extend_from_slice(digits);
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
    if v.is_sign_negative() {
        out.push(b'-');
    }
    let a = v.abs();
    if a == 0.0 {
        out.push(b'0');
        return;
    }
    let (m, exp) = match six_digits(a) {
        Some(x) => x,
        None => return push_g_exact(out, a),
    };
    let mut d = [0u8; 6];
    let mut x = m;
    for slot in d.iter_mut().rev() {
        *slot = b'0' + (x % 10) as u8;
        x /= 10;
    }
    let mut sig = 6;
    while sig > 1 && d[sig - 1] == b'0' {
        sig -= 1;
    }
    if !(-4..6).contains(&exp) {
        out.push(d[0]);
        if sig > 1 {
            out.push(b'.');
            push_digits(out, &d[1..sig]);
        }
        out.push(b'e');
        out.push(if exp < 0 { b'-' } else { b'+' });
        // Exponent digits: at least two.
        let ae = exp.unsigned_abs();
        if ae < 10 {
            out.push(b'0');
        }
        push_int(out, i64::from(ae));
    } else if exp >= 0 {
        let int_len = exp as usize + 1;
        push_digits(out, &d[..int_len]);
        if sig > int_len {
            out.push(b'.');
            push_digits(out, &d[int_len..sig]);
        }
    } else {
        out.extend_from_slice(b"0.");
        for _ in 0..(-exp - 1) {
            out.push(b'0');
        }
        push_digits(out, &d[..sig]);
    }
}

/// The exact (slow) path of [`push_g`] for a finite `a > 0`, via core's exact `{:.5e}`.
fn push_g_exact(out: &mut Vec<u8>, a: f64) {
    let mut e = Buf::new();
    // "{:.5e}" cannot fail for a finite f64 in 48 bytes.
    let _ = write!(e, "{a:.5e}");
    let s = e.as_bytes();
    let epos = s.iter().position(|&c| c == b'e').unwrap_or(s.len());
    let exp: i32 =
        std::str::from_utf8(&s[(epos + 1).min(s.len())..]).ok().and_then(|t| t.parse().ok()).unwrap_or(0);
    if !(-4..6).contains(&exp) {
        out.extend_from_slice(strip_fraction_zeros(&s[..epos]));
        out.push(b'e');
        out.push(if exp < 0 { b'-' } else { b'+' });
        let ae = exp.unsigned_abs();
        if ae < 10 {
            out.push(b'0');
        }
        push_int(out, i64::from(ae));
    } else {
        let mut f = Buf::new();
        let _ = write!(f, "{:.*}", (5 - exp) as usize, a);
        out.extend_from_slice(strip_fraction_zeros(f.as_bytes()));
    }
}

/// `v` formatted by [`push_g`], as a `String`.
pub fn format_g(v: f64) -> String {
    let mut out = Vec::with_capacity(16);
    push_g(&mut out, v);
    String::from_utf8(out).unwrap_or_default()
}

/// Appends `v` with exactly `decimals` digits after the point (printf `%.Nf`; a negative value
/// that rounds to zero keeps its sign, `-0.0000`, as printf does).
pub(crate) fn push_fixed(out: &mut Vec<u8>, v: f64, decimals: usize) {
    if v.is_finite() && decimals < 10 && v.abs() < 1e9 {
        let scaled = v.abs() * POW10[decimals];
        if (scaled - scaled.floor() - 0.5).abs() >= 1e-6 {
            let r = scaled.round() as u64;
            if v.is_sign_negative() {
                out.push(b'-');
            }
            let p = 10u64.pow(decimals as u32);
            push_int(out, (r / p) as i64);
            if decimals > 0 {
                out.push(b'.');
                let mut frac = r % p;
                let mut d = [b'0'; 10];
                for slot in d[..decimals].iter_mut().rev() {
                    *slot = b'0' + (frac % 10) as u8;
                    frac /= 10;
                }
                out.extend_from_slice(&d[..decimals]);
            }
            return;
        }
    }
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
    if v < 0 {
        out.push(b'-');
    }
    let mut x = v.unsigned_abs();
    let mut d = [0u8; 20];
    let mut i = d.len();
    loop {
        i -= 1;
        d[i] = b'0' + (x % 10) as u8;
        x /= 10;
        if x == 0 {
            break;
        }
    }
    out.extend_from_slice(&d[i..]);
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
    fn fast_path_equals_the_exact_formatter() {
        // A second, naive implementation: core's exact `{:.5e}` / `{:.4}` formatting.
        let mut rng = 0x1234_5678_9abc_def0u64;
        for i in 0..200_000 {
            rng = rl_core::rng::splitmix64(rng);
            let bits = (rng >> 32) as u32;
            let v = f64::from(f32::from_bits(bits));
            if !v.is_finite() {
                continue;
            }
            let v = if i % 2 == 0 { v } else { (rng as i32) as f64 / 1000.0 };
            let (mut fast, mut exact) = (Vec::new(), Vec::new());
            push_g(&mut fast, v);
            if v.is_sign_negative() {
                exact.push(b'-');
            }
            if v == 0.0 {
                exact.push(b'0');
            } else {
                push_g_exact(&mut exact, v.abs());
            }
            assert_eq!(String::from_utf8_lossy(&fast), String::from_utf8_lossy(&exact), "{v:e}");
            if v.abs() < 1e8 {
                let mut fixed = Vec::new();
                push_fixed(&mut fixed, v, 4);
                assert_eq!(String::from_utf8_lossy(&fixed), format!("{v:.4}"), "{v:e}");
            }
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

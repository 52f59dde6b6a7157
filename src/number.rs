//! Number formatting shared by the text outputs (reports, tables,
//! diagnostics): fixed decimals for ordinary magnitudes, and exponent
//! notation where fixed decimals would mislead — a nonzero number that
//! would print as `0.0000`, or a huge one spelled out digit by digit; and
//! [`push_exponent`], [`push_exponent_aligned`] and [`push_unsigned`],
//! std's `{:.P$e}`, `{:>W.P$e}` and `{}` of an integer without `core::fmt`
//! for the bulk outputs.

mod exponent;

pub use exponent::{push_exponent, push_exponent_aligned};

/// Appends `n` as `format!("{n}")` writes it.
pub fn push_unsigned(out: &mut String, n: usize) {
    let mut digits = [b'0'; 20];
    let mut start = digits.len();
    let mut rest = n;
    loop {
        start -= 1;
        digits[start] = b'0' + (rest % 10) as u8;
        rest /= 10;
        if rest == 0 {
            break;
        }
    }
    out.extend(digits[start..].iter().map(|&digit| char::from(digit)));
}

/// Magnitudes at or above this print in exponent notation.
const HUGE: f64 = 1e12;

/// True when `v` is too small (nonzero, below `10^-decimals` in magnitude)
/// or too large for `decimals` fixed decimals to show it faithfully.
fn needs_exponent(v: f64, decimals: usize) -> bool {
    let a = v.abs();
    let tiny = 10f64.powi(-(decimals.min(300) as i32));
    a.is_finite() && a != 0.0 && (a < tiny || a >= HUGE)
}

/// `v` with `decimals` decimals, as `{:.decimals$}` prints it, or as
/// `{:.decimals$e}` when fixed decimals would hide it (`1e-200` is
/// `1.0000e-200`, not `0.0000`).
pub fn fixed(v: f64, decimals: usize) -> String {
    if needs_exponent(v, decimals) {
        format!("{v:.decimals$e}")
    } else {
        format!("{v:.decimals$}")
    }
}

/// `v` with at most `decimals` decimals and no trailing zeros (`0.5`, `4`,
/// `-0` as `0`), or in the shortest exponent notation (`1e-200`) when fixed
/// decimals would hide it.
pub fn trimmed(v: f64, decimals: usize) -> String {
    if needs_exponent(v, decimals) {
        return format!("{v:e}");
    }
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

/// `v` as a message writes it: at most 6 decimals without trailing zeros
/// from 0.001 to 100,000, else in exponent notation with at most 5
/// significant digits (`1e9`, `1e-9`, `1.6331e15`).
pub fn short(v: f64) -> String {
    let a = v.abs();
    if a.is_finite() && a != 0.0 && !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.4e}");
        match s.split_once('e') {
            Some((mantissa, exponent)) if mantissa.contains('.') => {
                let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
                format!("{mantissa}e{exponent}")
            }
            _ => s,
        }
    } else {
        trimmed(v, 6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsigned_integers_print_as_std_writes_them() {
        let mut text = String::new();
        let mut expected = String::new();
        let mut n = 1usize;
        for v in [0, 1, 9, 10, 99, 100, 12345, usize::MAX - 1, usize::MAX] {
            push_unsigned(&mut text, v);
            expected.push_str(&format!("{v},"));
            text.push(',');
        }
        while let Some(next) = n.checked_mul(3) {
            push_unsigned(&mut text, next - 1);
            expected.push_str(&format!("{},", next - 1));
            text.push(',');
            n = next;
        }
        assert_eq!(text, expected);
    }

    #[test]
    fn ordinary_values_print_with_fixed_decimals() {
        assert_eq!(fixed(0.1234, 4), "0.1234");
        assert_eq!(fixed(12.0, 4), "12.0000");
        assert_eq!(fixed(0.0, 4), "0.0000");
        assert_eq!(fixed(-3.5, 2), "-3.50");
        assert_eq!(fixed(f64::NAN, 4), "NaN");
        assert_eq!(trimmed(0.5, 6), "0.5");
        assert_eq!(trimmed(4.0, 6), "4");
        assert_eq!(trimmed(-0.0, 6), "0");
        assert_eq!(trimmed(1234.5678, 3), "1234.568");
    }

    #[test]
    fn tiny_nonzero_values_print_in_exponent_notation() {
        assert_eq!(fixed(1e-200, 4), "1.0000e-200");
        assert_eq!(fixed(-2.5e-7, 4), "-2.5000e-7");
        assert_eq!(trimmed(1e-200, 6), "1e-200");
        assert_eq!(trimmed(3e-9, 6), "3e-9");
    }

    #[test]
    fn messages_write_large_and_small_numbers_as_exponents() {
        assert_eq!(short(1e9), "1e9");
        assert_eq!(short(1e-9), "1e-9");
        assert_eq!(short(1000.0), "1000");
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(f64::INFINITY), "inf");
        assert_eq!(short(1.633123935319537e15), "1.6331e15");
        assert_eq!(short(-2.5e-7), "-2.5e-7");
    }

    #[test]
    fn huge_values_print_in_exponent_notation() {
        assert_eq!(fixed(1e308, 4), "1.0000e308");
        assert_eq!(trimmed(2.5e15, 6), "2.5e15");
        assert_eq!(fixed(999_999_999_999.0, 1), "999999999999.0");
    }
}

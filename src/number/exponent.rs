//! `{:.P$e}` without `core::fmt`: the same bytes as std's exponent notation
//! with `P` decimals, for every `f64`, at a fraction of the cost (the
//! trajectory CSV writes tens of thousands of `{:.9e}` fields per run, the
//! LMI text and SDPA files thousands of `{:>14.6e}` and `{:.16e}`).
//!
//! Std prints the exact binary value rounded to `P + 1` significant digits,
//! ties to even. Here that value is scaled by a power of ten in exact
//! 128-bit integer arithmetic: `v = m 2^k` times `10^q` is
//! `m 5^q 2^(k+q)` (or `m 2^(k-p) / 5^p` for `q = -p`), so the integer part
//! and the remainder's comparison with one half are exact. A value whose
//! product does not fit 128 bits (magnitudes outside about `1e-22 ..
//! 1e40` for 9 decimals, `1e-15 .. 1e40` for 16) and the non-finite values
//! are handed to std itself.

use std::cmp::Ordering;
use std::io::Write as _;

/// The most decimals the integer path serves: `P + 1` digits fit a `u64`.
const MAX_DECIMALS: usize = 18;

/// `5^i` for every `i` whose power fits a `u128`.
const POW5: [u128; 56] = {
    let mut table = [1u128; 56];
    let mut i = 1;
    while i < table.len() {
        table[i] = table[i - 1] * 5;
        i += 1;
    }
    table
};

/// The largest `q` whose `5^q` fits 63 bits: `m 5^q` then fits 116 bits.
const NARROW_POW5: usize = 27;

/// `10^i` for every `i` whose power fits a `u64`.
const POW10: [u64; 20] = {
    let mut table = [1u64; 20];
    let mut i = 1;
    while i < table.len() {
        table[i] = table[i - 1] * 10;
        i += 1;
    }
    table
};

/// `00`, `01`, .. `99`: two decimal digits per lookup.
const DIGIT_PAIRS: [u8; 200] = {
    let mut table = [0u8; 200];
    let mut i = 0;
    while i < 100 {
        table[2 * i] = b'0' + (i / 10) as u8;
        table[2 * i + 1] = b'0' + (i % 10) as u8;
        i += 1;
    }
    table
};

/// The longest text the integer path writes: a sign, the first digit, the
/// point, [`MAX_DECIMALS`] decimals, `e`, the exponent's sign and three
/// digits.
const MAX_LEN: usize = MAX_DECIMALS + 8;

/// Appends `v` as `format!("{v:.decimals$e}")` writes it.
pub fn push_exponent(out: &mut Vec<u8>, v: f64, decimals: usize) {
    match exponent_text(v, decimals) {
        Some((text, len)) => out.extend_from_slice(&text[..len]),
        // Writing to a `Vec` cannot fail.
        None => {
            let _ = write!(out, "{v:.decimals$e}");
        }
    }
}

/// Appends `v` as `format!("{v:>width$.decimals$e}")` writes it: the text
/// of [`push_exponent`], right-aligned in `width` columns.
pub fn push_exponent_aligned(out: &mut String, v: f64, decimals: usize, width: usize) {
    match exponent_text(v, decimals) {
        // The integer path's text is ASCII: each byte is its char.
        Some((text, len)) => {
            out.extend(std::iter::repeat_n(' ', width.saturating_sub(len)));
            out.extend(text[..len].iter().map(|&byte| char::from(byte)));
        }
        None => {
            use std::fmt::Write as _;
            // Writing to a `String` cannot fail.
            let _ = write!(out, "{v:>width$.decimals$e}");
        }
    }
}

/// `v`'s `{:.decimals$e}` text and its length, or `None` where the integer
/// path does not serve it (std formats those). Inlined into its two
/// callers, as [`digits`] and [`scaled`] are (the CSV's hot path).
#[inline(always)]
fn exponent_text(v: f64, decimals: usize) -> Option<([u8; MAX_LEN], usize)> {
    let (significand, exponent) = if v == 0.0 && decimals <= MAX_DECIMALS {
        (0, 0)
    } else {
        digits(v.abs(), decimals)?
    };
    // All zeros: the digits of a zero's significand are left as they are.
    let mut text = [b'0'; MAX_LEN];
    let mut len = 0;
    if v.is_sign_negative() {
        text[0] = b'-';
        len = 1;
    }
    // The significand's decimals + 1 digits, most significant first, at
    // text[len + 1..]; then the first digit moves before the point.
    let first = len;
    let mut end = len + 2 + decimals;
    let mut rest = significand;
    while rest >= 100 {
        let pair = 2 * (rest % 100) as usize;
        rest /= 100;
        end -= 2;
        text[end..end + 2].copy_from_slice(&DIGIT_PAIRS[pair..pair + 2]);
    }
    if rest >= 10 {
        let pair = 2 * rest as usize;
        text[end - 2..end].copy_from_slice(&DIGIT_PAIRS[pair..pair + 2]);
    } else {
        text[end - 1] = b'0' + rest as u8;
    }
    text[first] = text[first + 1];
    len = first + 1;
    if decimals > 0 {
        text[len] = b'.';
        len += 1 + decimals;
    }
    text[len] = b'e';
    len += 1;
    if exponent < 0 {
        text[len] = b'-';
        len += 1;
    }
    let power = exponent.unsigned_abs() as usize;
    if power >= 100 {
        text[len] = b'0' + (power / 100) as u8;
        text[len + 1..len + 3]
            .copy_from_slice(&DIGIT_PAIRS[2 * (power % 100)..2 * (power % 100) + 2]);
        len += 3;
    } else if power >= 10 {
        text[len..len + 2].copy_from_slice(&DIGIT_PAIRS[2 * power..2 * power + 2]);
        len += 2;
    } else {
        text[len] = b'0' + power as u8;
        len += 1;
    }
    Some((text, len))
}

/// The `decimals + 1` significant digits of the positive finite `a`
/// (correctly rounded, ties to even) and its decimal exponent, or `None`
/// where the exact integer arithmetic does not fit (std formats those).
#[inline(always)]
fn digits(a: f64, decimals: usize) -> Option<(u64, i32)> {
    if !a.is_finite() || a == 0.0 || decimals > MAX_DECIMALS {
        return None;
    }
    let bits = a.to_bits();
    let field = (bits >> 52) as i32;
    let fraction = bits & ((1 << 52) - 1);
    let (m, k) = if field == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1 << 52), field - 1075)
    };
    let (low, high) = (POW10[decimals], POW10[decimals + 1]);
    // floor(log2 a) times log10(2), floored: the decimal exponent or one
    // below it (corrected by the range check of the scaled value).
    let log2 = k + (63 - m.leading_zeros() as i32);
    let mut exponent = (log2 * 78_913) >> 18;
    for _ in 0..3 {
        let (floor, half) = scaled(m, k, decimals as i32 - exponent)?;
        if floor < u128::from(low) {
            exponent -= 1;
            continue;
        }
        if floor >= u128::from(high) {
            exponent += 1;
            continue;
        }
        let floor = floor as u64;
        let up = match half {
            Ordering::Greater => true,
            Ordering::Equal => floor % 2 == 1,
            Ordering::Less => false,
        };
        let rounded = floor + u64::from(up);
        return Some(if rounded == high {
            (low, exponent + 1)
        } else {
            (rounded, exponent)
        });
    }
    None
}

/// `m 2^k 10^q`: its integer part and how the fraction compares with one
/// half, exactly, or `None` when it does not fit 128 bits.
#[inline(always)]
fn scaled(m: u64, k: i32, q: i32) -> Option<(u128, Ordering)> {
    let m = u128::from(m);
    if q >= 0 {
        let power = *POW5.get(q as usize)?;
        let product = if q as usize <= NARROW_POW5 {
            // 53 bits times 63 bits: one widening multiplication.
            u128::from(m as u64) * u128::from(power as u64)
        } else {
            m.checked_mul(power)?
        };
        let shift = k + q;
        if shift >= 0 {
            let shift = shift as u32;
            if shift >= product.leading_zeros() {
                return None;
            }
            return Some((product << shift, Ordering::Less));
        }
        let shift = shift.unsigned_abs();
        if shift >= 128 {
            return Some((0, Ordering::Less));
        }
        let floor = product >> shift;
        let rest = product & ((1u128 << shift) - 1);
        let half = 1u128 << (shift - 1);
        Some((floor, rest.cmp(&half)))
    } else {
        let divisor = *POW5.get(q.unsigned_abs() as usize)?;
        let shift = k + q;
        let (numerator, divisor) = if shift >= 0 {
            let shift = shift as u32;
            if shift >= m.leading_zeros() {
                return None;
            }
            (m << shift, divisor)
        } else {
            let shift = shift.unsigned_abs();
            if shift >= divisor.leading_zeros() {
                return None;
            }
            (m, divisor << shift)
        };
        let rest = numerator % divisor;
        Some((numerator / divisor, rest.cmp(&(divisor - rest))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64: a reproducible stream of bit patterns.
    struct Bits(u64);

    impl Bits {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
    }

    /// Checks `v` against std for the decimals the outputs use (and a few
    /// more); returns how many formats were compared.
    fn same_as_std(v: f64, out: &mut Vec<u8>) -> usize {
        let mut compared = 0;
        for decimals in [9, 16, 0, 1, 4, 17] {
            out.clear();
            push_exponent(out, v, decimals);
            let expected = format!("{v:.decimals$e}");
            assert_eq!(
                std::str::from_utf8(out),
                Ok(expected.as_str()),
                "{v:?} ({:#018x}) with {decimals} decimals",
                v.to_bits()
            );
            compared += 1;
            for width in [0, 14] {
                let mut aligned = String::new();
                push_exponent_aligned(&mut aligned, v, decimals, width);
                assert_eq!(
                    aligned,
                    format!("{v:>width$.decimals$e}"),
                    "{v:?} ({:#018x}) with {decimals} decimals in {width} columns",
                    v.to_bits()
                );
            }
        }
        compared
    }

    /// Random bit patterns (every exponent, subnormals and non-finite values
    /// included) and random values of the magnitudes a simulation writes.
    fn random_values(count: usize, seed: u64) {
        let mut bits = Bits(seed);
        let mut out = Vec::new();
        for i in 0..count {
            let raw = bits.next();
            let v = if i % 2 == 0 {
                f64::from_bits(raw)
            } else {
                // Magnitudes 1e-12 .. 1e4 with every mantissa.
                let scale = 10f64.powi((raw % 17) as i32 - 12);
                scale
                    * f64::from_bits((raw >> 12) | 0x3FF0_0000_0000_0000)
                    * if raw & 1 == 0 { 1.0 } else { -1.0 }
            };
            same_as_std(v, &mut out);
        }
    }

    #[test]
    fn matches_std_on_special_values() {
        let mut out = Vec::new();
        let specials = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::from_bits(1),
            f64::from_bits(0x000F_FFFF_FFFF_FFFF),
            1.0,
            0.5,
            9.9999999995,
            9.999999999499999,
            0.1,
        ];
        for v in specials {
            same_as_std(v, &mut out);
        }
        // Every subnormal exponent's extremes.
        for shift in 0..52 {
            same_as_std(f64::from_bits(1 << shift), &mut out);
            same_as_std(f64::from_bits((2 << shift) - 1), &mut out);
        }
    }

    #[test]
    fn matches_std_at_powers_of_ten_and_their_neighbours() {
        let mut out = Vec::new();
        for e in -323..=308 {
            let Ok(v) = format!("1e{e}").parse::<f64>() else {
                continue;
            };
            for step in -3i64..=3 {
                let w = f64::from_bits((v.to_bits() as i64 + step) as u64);
                same_as_std(w, &mut out);
                same_as_std(-w, &mut out);
            }
        }
    }

    #[test]
    fn matches_std_on_ties_to_even() {
        // (2N + 1) 10^(e - 9) / 2 is exactly representable for e from 9 on:
        // the halfway cases of 10 significant digits.
        let mut bits = Bits(7);
        let mut out = Vec::new();
        let mut ties = 0;
        for e in 9..=22 {
            for _ in 0..2000 {
                let n = 1_000_000_000 + bits.next() % 9_000_000_000;
                let exact = u128::from(2 * n + 1) * 10u128.pow(e - 9) / 2;
                let v = exact as f64;
                if v as u128 == exact {
                    same_as_std(v, &mut out);
                    ties += 1;
                }
            }
        }
        // 1234567890.5 and its kind: halfway below 10^10.
        for n in [
            1_234_567_890u64,
            1_234_567_891,
            9_999_999_999,
            1_000_000_000,
        ] {
            same_as_std(n as f64 + 0.5, &mut out);
            same_as_std(-(n as f64) - 0.5, &mut out);
        }
        assert!(
            ties > 10_000,
            "only {ties} halfway cases were representable"
        );
    }

    #[test]
    fn the_integer_path_serves_the_magnitudes_of_a_simulation() {
        // Not std's fallback: the comparisons above test the integer path.
        for (decimals, magnitudes) in [(9, -22..=40), (16, -15..=40)] {
            for e in magnitudes {
                for mantissa in [1.0, 1.5, 2.2250738585072014, 9.999999999999998] {
                    let v = mantissa * 10f64.powi(e);
                    assert!(
                        digits(v, decimals).is_some(),
                        "{v:e} with {decimals} decimals"
                    );
                }
            }
        }
        assert_eq!(digits(1234567890.5, 9), Some((1234567890, 9)));
        assert_eq!(digits(1234567891.5, 9), Some((1234567892, 9)));
        assert_eq!(digits(9.9999999995e-3, 9), Some((1_000_000_000, -2)));
    }

    #[test]
    fn matches_std_on_a_million_random_values() {
        random_values(1_000_000, 1);
    }

    /// The long form of the property (200 million values, 1.2 billion
    /// comparisons, minutes in release):
    /// `cargo test --release --lib number::exponent -- --ignored`.
    #[test]
    #[ignore]
    fn matches_std_on_two_hundred_million_random_values() {
        random_values(200_000_000, 2);
    }
}

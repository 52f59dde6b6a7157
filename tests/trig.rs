//! syncc's trigonometry (`src/trig.rs`) against the `libm` crate, bit for
//! bit (the tape's lanes call the same functions): on special values, on both
//! sides of every branch boundary of musl's `sin`, `cos` and `__rem_pio2`,
//! and on random values across all magnitudes.

use syncc::trig;

#[path = "support/splitmix.rs"]
mod splitmix;
/// The stream of test words (`support/splitmix.rs`).
use splitmix::SplitMix64 as Words;

/// The draws of these tests.
trait Draws {
    /// A double of any sign and exponent (every bit pattern equally likely,
    /// NaNs and infinities included).
    fn any_bits(&mut self) -> f64;
    /// A uniform double in `[-hi, hi]`.
    fn within(&mut self, hi: f64) -> f64;
}

impl Draws for Words {
    fn any_bits(&mut self) -> f64 {
        f64::from_bits(self.next())
    }

    fn within(&mut self, hi: f64) -> f64 {
        (2.0 * self.between(0.0, 1.0) - 1.0) * hi
    }
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

fn check(x: f64) {
    let (es, ec) = (libm::sin(x), libm::cos(x));
    assert!(
        same(trig::sin(x), es),
        "sin({x:e}) = {} vs {es}",
        trig::sin(x)
    );
    assert!(
        same(trig::cos(x), ec),
        "cos({x:e}) = {} vs {ec}",
        trig::cos(x)
    );
    let (s, c) = trig::sin_cos(x);
    assert!(same(s, es) && same(c, ec), "sin_cos({x:e})");
}

/// `x` and its neighbours up to `ulps` doubles away on both sides.
fn around(x: f64, ulps: u64) -> impl Iterator<Item = f64> {
    let b = x.to_bits();
    (0..=2 * ulps).map(move |i| f64::from_bits((b + i).wrapping_sub(ulps)))
}

#[test]
fn special_values_match_libm() {
    let specials = [
        0.0,
        -0.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7ff0_0000_0000_0001),
        f64::from_bits(0xfff8_0000_dead_beef),
        f64::MIN_POSITIVE,
        f64::from_bits(1),
        f64::from_bits(0x000f_ffff_ffff_ffff),
        f64::MAX,
        f64::MIN,
        f64::EPSILON,
        1.0,
        -1.0,
        1e-300,
        1e-10,
        1e300,
    ];
    for &x in &specials {
        for y in around(x, 3) {
            check(y);
            check(-y);
        }
    }
}

#[test]
fn multiples_of_a_quarter_pi_match_libm() {
    let quarter = std::f64::consts::FRAC_PI_4;
    let ks = (0..=80u64).chain([
        1000,
        4095,
        4096,
        65_535,
        1 << 20,
        3 << 20,
        (1 << 22) - 1,
        1 << 22,
        1 << 30,
        1 << 40,
    ]);
    for k in ks {
        for y in around(k as f64 * quarter, 6) {
            check(y);
            check(-y);
        }
    }
}

#[test]
fn branch_boundaries_match_libm() {
    // The high words musl compares |x| with (sin.rs, cos.rs, rem_pio2.rs).
    let highs: [u64; 16] = [
        0x0010_0000,
        0x3e46_a09e,
        0x3e50_0000,
        0x3fe9_21fb,
        0x3ff9_21fb,
        0x4002_d97c,
        0x4009_21fb,
        0x400f_6a7a,
        0x4012_d97c,
        0x4015_fdbc,
        0x4019_21fb,
        0x401c_463b,
        0x4139_21fb,
        0x7fef_ffff,
        0x7ff0_0000,
        0x3fe9_21fa,
    ];
    for &h in &highs {
        for edge in [h << 32, ((h + 1) << 32) - 1, (h + 1) << 32] {
            for y in around(f64::from_bits(edge), 4) {
                check(y);
                check(-y);
            }
        }
    }
}

/// `n` random values per class: every bit pattern, `|x| < 10`, `|x| < 2^20 π/2`,
/// every exponent with a random mantissa, and near `k π/2`.
fn random_values_match_libm(n: usize, seed: u64) {
    let mut w = Words(seed);
    let half_pi = std::f64::consts::FRAC_PI_2;
    for _ in 0..n {
        let a = w.any_bits();
        check(a);
        let b = w.within(10.0);
        check(b);
        let c = w.within(1_647_099.0);
        check(c);
        let exponent = w.next() % 2047;
        let d = f64::from_bits((exponent << 52) | (w.next() >> 12) | (w.next() & (1 << 63)));
        check(d);
        let k = (w.next() % (1 << 21)) as f64;
        let e = f64::from_bits(
            (k * half_pi)
                .to_bits()
                .wrapping_add(w.next() % 64)
                .wrapping_sub(32),
        );
        check(e);
    }
}

#[test]
fn random_values_across_magnitudes_match_libm() {
    random_values_match_libm(200_000, 4);
}

#[test]
#[ignore = "tens of millions of values; run with --ignored"]
fn many_random_values_match_libm() {
    random_values_match_libm(10_000_000, 5);
}

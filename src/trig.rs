//! syncc's sine and cosine: the one owner of `sin`/`cos` for every
//! evaluation of a compiled model (the tape of `src/symbolic/tape.rs`, its
//! scalar and lane runs) and of the simulated reference signals.
//!
//! Every function here returns, bit for bit, what the pure-Rust `libm`
//! crate (a port of musl, itself FreeBSD's msun) returns for `libm::sin` and
//! `libm::cos`, so the numbers of a simulation are the same on every
//! platform and every build (the platform's libm may differ in the last
//! bit). musl documents these as "nearly rounded": below one ulp of error
//! (docs/simulate.md, "Trigonometry").
//!
//! The lane functions over `[f64; L]` port musl's algorithm branch-free for
//! the common range — `|x|` below `2^20 π/2`, the first Cody–Waite step of
//! `__rem_pio2` enough, then the `__sin`/`__cos` kernels — so LLVM
//! vectorises them; a lane outside it (non-finite, huge, or needing the
//! second or third reduction step near a multiple of `π/2`) is recomputed by
//! scalar `libm`. Plain `f64` operations only, no fused multiply-add, in
//! musl's order. The scalar functions are the one-lane case, so a scalar and
//! a lane evaluation of one value agree by construction.

/// `sin x`, bit for bit `libm::sin(x)`.
#[inline]
pub fn sin(x: f64) -> f64 {
    sin_lanes([x])[0]
}

/// `cos x`, bit for bit `libm::cos(x)`.
#[inline]
pub fn cos(x: f64) -> f64 {
    cos_lanes([x])[0]
}

/// `(sin x, cos x)`, bit for bit `(libm::sin(x), libm::cos(x))`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_lanes([x]);
    (s[0], c[0])
}

/// [`sin`] of every lane.
#[inline]
pub fn sin_lanes<const L: usize>(x: [f64; L]) -> [f64; L] {
    let mut s = [0.0; L];
    let mut any_scalar = false;
    for l in 0..L {
        let k = Kernels::of(x[l]);
        s[l] = k.sin();
        any_scalar |= k.scalar;
    }
    if any_scalar {
        for l in 0..L {
            if Kernels::of(x[l]).scalar {
                s[l] = libm::sin(x[l]);
            }
        }
    }
    s
}

/// [`cos`] of every lane.
#[inline]
pub fn cos_lanes<const L: usize>(x: [f64; L]) -> [f64; L] {
    let mut c = [0.0; L];
    let mut any_scalar = false;
    for l in 0..L {
        let k = Kernels::of(x[l]);
        c[l] = k.cos();
        any_scalar |= k.scalar;
    }
    if any_scalar {
        for l in 0..L {
            if Kernels::of(x[l]).scalar {
                c[l] = libm::cos(x[l]);
            }
        }
    }
    c
}

/// [`sin_cos`] of every lane: the sines and the cosines.
#[inline]
pub fn sin_cos_lanes<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    let mut any_scalar = false;
    for l in 0..L {
        let k = Kernels::of(x[l]);
        s[l] = k.sin();
        c[l] = k.cos();
        any_scalar |= k.scalar;
    }
    if any_scalar {
        for l in 0..L {
            if Kernels::of(x[l]).scalar {
                s[l] = libm::sin(x[l]);
                c[l] = libm::cos(x[l]);
            }
        }
    }
    (s, c)
}

// musl's constants (src/math/__rem_pio2.c, __sin.c, __cos.c), by their bits
// as musl gives them, the same values as the libm crate's rem_pio2.rs,
// k_sin.rs and k_cos.rs (the decimal spelling after each).

/// `1.5 / EPSILON`: adding and subtracting it rounds to an integer.
const TO_INT: f64 = 1.5 / f64::EPSILON;
/// 53 bits of `2/π`.
const INV_PIO2: f64 = f64::from_bits(0x3fe4_5f30_6dc9_c883); // 6.36619772367581382433e-01
/// The first 33 bits of `π/2`.
const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000); // 1.57079632673412561417e+00
/// `π/2 - PIO2_1`.
const PIO2_1T: f64 = f64::from_bits(0x3dd0_b461_1a62_6331); // 6.07710050650619224932e-11

// `__sin`'s polynomial: sin x ≈ x + S1 x^3 + ... + S6 x^13 on [-π/4, π/4].
const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549); // -1.66666666666666324348e-01
const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6); // 8.33333333332248946124e-03
const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5); // -1.98412698298579493134e-04
const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d); // 2.75573137070700676789e-06
const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb); // -2.50507602534068634195e-08
const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c); // 1.58969099521155010221e-10

// `__cos`'s polynomial: cos x ≈ 1 - x^2/2 + C1 x^4 + ... + C6 x^14.
const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c); // 4.16666666666666019037e-02
const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177); // -1.38888888888741095749e-03
const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590); // 2.48015872894767294178e-05
const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad); // -2.75573143513906633035e-07
const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4); // 2.08757232129817482790e-09
const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4); // -1.13596475577881948265e-11

/// The smallest `|x|` whose high word exceeds `high`: `ix <= high` in
/// musl is `|x| < above(high)` (positive doubles order as their bits).
const fn above(high: u64) -> f64 {
    f64::from_bits((high + 1) << 32)
}

/// The sign bit of a double.
const SIGN: u64 = 1 << 63;
/// The exponent bits of a double.
const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
/// `2^-16`.
const TWO_TO_MINUS_16: f64 = 1.0 / 65536.0;

/// The kernel values of one argument: the reduced argument's sine and
/// cosine kernels, the quadrant, the sign bits musl gives the result, and
/// whether musl answers on a path not ported here (`scalar`).
struct Kernels {
    x: f64,
    /// `__sin(y0, y1)` (`iy` as musl chooses it).
    ks: f64,
    /// `__cos(y0, y1)`.
    kc: f64,
    /// All ones when the quadrant `n` is odd (sine and cosine swap).
    swap: u64,
    /// `n & 2` moved to the sign bit: the sine's negation.
    sin_sign: u64,
    /// `(n + 1) & 2` moved to the sign bit: the cosine's negation.
    cos_sign: u64,
    /// `|x| < 2^-26`: musl's `sin` returns `x`.
    tiny_sin: bool,
    /// `|x| < 2^-27 sqrt 2`: musl's `cos` returns 1.
    tiny_cos: bool,
    /// Recompute with scalar `libm`.
    scalar: bool,
}

impl Kernels {
    #[inline(always)]
    fn of(x: f64) -> Kernels {
        let a = x.abs();
        // __rem_pio2's choice of k = round(x / (π/2)): none below π/4, fixed
        // by the high word up to 9π/4 (except next to π/2, π, 3π/2 and 2π,
        // where the medium case takes over), else rint.
        let no_reduction = a < above(0x3fe921fb);
        let near = |high: u64| a >= f64::from_bits(high << 32) && a < above(high);
        let medium = a >= above(0x401c463b)
            || near(0x3ff921fb)
            || near(0x400921fb)
            || near(0x4012d97c)
            || near(0x401921fb);
        let fixed: f64 = if a < above(0x4002d97c) {
            1.0
        } else if a < above(0x400f6a7a) {
            2.0
        } else if a < above(0x4015fdbc) {
            3.0
        } else {
            4.0
        };
        let fixed = f64::from_bits(fixed.to_bits() | (x.to_bits() & SIGN));
        let rint = (x * INV_PIO2 + TO_INT) - TO_INT;
        let f_n = if no_reduction {
            0.0
        } else if medium {
            rint
        } else {
            fixed
        };
        // The first Cody–Waite step (exactly musl's for f_n = ±1..±4 too:
        // `x - k PIO2_1`, `k PIO2_1T`; and for f_n = 0, y0 = x and y1 = 0).
        let r = x - f_n * PIO2_1;
        let w = f_n * PIO2_1T;
        let y0 = r - w;
        let y1 = (r - y0) - w;
        // The medium case takes a second step when y0's exponent is more
        // than 16 below x's: |y0| < 2^(ex - 16), ex x's exponent.
        let x_exponent = f64::from_bits(a.to_bits() & EXPONENT);
        let cancels = y0.abs() < x_exponent * TWO_TO_MINUS_16;
        // n & 3 from the bits of f_n + TO_INT, whose unit is 1 (f_n is an
        // integer below 2^51 on every lane not sent to scalar).
        let n = (f_n + TO_INT).to_bits();
        Kernels {
            x,
            ks: k_sin(y0, y1, no_reduction),
            kc: k_cos(y0, y1),
            swap: 0u64.wrapping_sub(n & 1),
            sin_sign: (n & 2) << 62,
            cos_sign: (n.wrapping_add(1) & 2) << 62,
            tiny_sin: a < above(0x3e4fffff),
            tiny_cos: a < above(0x3e46a09d),
            // NaN, infinite, or huge (2^20 π/2 and above).
            scalar: a.is_nan() || a >= above(0x413921fb - 1) || (medium && cancels),
        }
    }

    /// musl's `sin` (of a lane not `scalar`).
    #[inline(always)]
    fn sin(&self) -> f64 {
        let (s, c) = (self.ks.to_bits(), self.kc.to_bits());
        let v = f64::from_bits(((s & !self.swap) | (c & self.swap)) ^ self.sin_sign);
        if self.tiny_sin {
            self.x
        } else {
            v
        }
    }

    /// musl's `cos` (of a lane not `scalar`).
    #[inline(always)]
    fn cos(&self) -> f64 {
        let (s, c) = (self.ks.to_bits(), self.kc.to_bits());
        let v = f64::from_bits(((c & !self.swap) | (s & self.swap)) ^ self.cos_sign);
        if self.tiny_cos {
            1.0
        } else {
            v
        }
    }
}

/// musl's `__sin(x, y, iy)` on `[-π/4, π/4]`, `y` the tail of `x`;
/// `untailed` is musl's `iy == 0` (`y` is zero).
#[inline(always)]
fn k_sin(x: f64, y: f64, untailed: bool) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    let plain = x + v * (S1 + z * r);
    let tailed = x - ((z * (0.5 * y - v * r) - y) - v * S1);
    if untailed {
        plain
    } else {
        tailed
    }
}

/// musl's `__cos(x, y)` on `[-π/4, π/4]`, `y` the tail of `x`.
#[inline(always)]
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

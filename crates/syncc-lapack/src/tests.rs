//! Unit and property tests of the provider: every routine against reference
//! properties on random matrices, the contract details Clarabel relies on
//! (untouched triangles, beta = 0, workspace queries, jobz = 'N'), argument
//! errors, and the FFI layer with Clarabel's exact call patterns.

use super::blas::{gemm, gemv, symv, syr2k, syrk};
use super::lapack::{gesdd, gesv, gesvd, potrf, potrs, syevr};
use super::{ProviderError, PANIC_INFO};
use nalgebra::DMatrix;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SENTINEL: f64 = f64::NAN;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Column-major `rows x cols` array with leading dimension `ld`; the padding
/// rows hold `pad`.
fn random_array(r: &mut ChaCha8Rng, rows: usize, cols: usize, ld: usize, pad: f64) -> Vec<f64> {
    let mut v = vec![pad; ld * cols.max(1)];
    for j in 0..cols {
        for i in 0..rows {
            v[i + j * ld] = r.gen_range(-1.0..1.0);
        }
    }
    v
}

fn to_dmatrix(v: &[f64], rows: usize, cols: usize, ld: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| v[i + j * ld])
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

fn random_symmetric(r: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
    let b = DMatrix::from_fn(n, n, |_, _| r.gen_range(-1.0..1.0));
    (&b + b.transpose()) * 0.5
}

fn random_spd(r: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
    let b = DMatrix::from_fn(n, n, |_, _| r.gen_range(-1.0..1.0));
    &b * b.transpose() + DMatrix::identity(n, n) * (n as f64)
}

fn trans_of(t: bool) -> u8 {
    if t {
        b'T'
    } else {
        b'N'
    }
}

fn uplo_of(u: bool) -> u8 {
    if u {
        b'U'
    } else {
        b'L'
    }
}

// ------------------------------------------------ gemm's fixed-size path ---

/// Bit pattern of a float, to compare results bit for bit: the sign of
/// zero and infinities included, every NaN one pattern. Rust does not
/// specify the sign and payload of a NaN an operation returns (an
/// optimised build may swap the operands of `a * b`, and so which NaN
/// survives), so only "a NaN" is a property the two paths can share.
trait Bits: super::Real {
    fn bits(self) -> u64;
}

/// The one pattern [`Bits::bits`] gives every NaN (none of the finite or
/// infinite values has it in either width).
const ANY_NAN: u64 = u64::MAX;

impl Bits for f64 {
    fn bits(self) -> u64 {
        if self.is_nan() {
            ANY_NAN
        } else {
            self.to_bits()
        }
    }
}

impl Bits for f32 {
    fn bits(self) -> u64 {
        if self.is_nan() {
            ANY_NAN
        } else {
            u64::from(self.to_bits())
        }
    }
}

/// A random entry, now and then one of the values whose arithmetic is
/// special (signed zeros, infinities, NaNs, huge and tiny), so the
/// comparison also covers the sign of zero and where NaNs propagate.
fn entry<T: Bits>(r: &mut ChaCha8Rng, specials: bool) -> T {
    // Two NaNs with different payloads, as Clarabel's data may hold.
    let nan2 = f64::from_bits(0xfff8_0000_0000_0123);
    let x: f64 = if specials && r.gen_range(0..6) == 0 {
        [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            nan2,
            1e300,
            -1e-300,
        ][r.gen_range(0..8)]
    } else {
        r.gen_range(-1.0..1.0)
    };
    nalgebra::convert(x)
}

/// Runs the square product of order `d` through `gemm_checked` (which takes
/// the fixed-size path for d in 1..=8) and through `gemm_general`, on the
/// same padded inputs (padding and, for beta = 0, C itself hold NaN), and
/// requires every element of C, padding included, to have the same bits.
#[allow(clippy::too_many_arguments)]
fn square_gemm_case<T: Bits>(
    r: &mut ChaCha8Rng,
    d: usize,
    ta: bool,
    tb: bool,
    alpha: T,
    beta: T,
    pad: usize,
    specials: bool,
) {
    use super::blas::{gemm_checked, gemm_general, GemmDims};
    let ld = d.max(1) + pad;
    let nan: T = nalgebra::convert(f64::NAN);
    let fill = |r: &mut ChaCha8Rng, nan_block: bool| -> Vec<T> {
        let mut v = vec![nan; ld * d.max(1)];
        for j in 0..d {
            for i in 0..d {
                v[i + j * ld] = if nan_block { nan } else { entry(r, specials) };
            }
        }
        v
    };
    let a = fill(r, false);
    let b = fill(r, false);
    let c0 = fill(r, beta == T::zero());
    let dims = GemmDims {
        m: d,
        n: d,
        k: d,
        lda: ld,
        ldb: ld,
        ldc: ld,
    };
    let mut fast = c0.clone();
    gemm_checked(ta, tb, dims, alpha, &a, &b, beta, &mut fast);
    let mut general = c0.clone();
    gemm_general(ta, tb, dims, alpha, &a, &b, beta, &mut general);
    for (idx, (x, y)) in fast.iter().zip(general.iter()).enumerate() {
        assert_eq!(
            x.bits(),
            y.bits(),
            "order {d}, transa {ta}, transb {tb}, alpha {alpha:?}, beta {beta:?}, pad {pad}: \
             C[{idx}] = {x:?} on the fixed-size path, {y:?} on the general one"
        );
    }
}

fn square_gemm_all_cases<T: Bits>(seed: u64) {
    let mut r = rng(seed);
    for d in 0..=10 {
        for (ta, tb) in [(false, false), (false, true), (true, false), (true, true)] {
            for pad in 0..2 {
                for specials in [false, true] {
                    let ra: T = entry(&mut r, false);
                    let rb: T = entry(&mut r, false);
                    let (zero, one): (T, T) = (T::zero(), T::one());
                    let minus: T = nalgebra::convert(-1.5);
                    for alpha in [zero, one, minus, ra] {
                        for beta in [zero, one, minus, rb] {
                            square_gemm_case(&mut r, d, ta, tb, alpha, beta, pad, specials);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn gemm_fixed_size_path_is_bit_identical_to_general_f64() {
    for seed in 0..8 {
        square_gemm_all_cases::<f64>(seed);
    }
}

#[test]
fn gemm_fixed_size_path_is_bit_identical_to_general_f32() {
    for seed in 0..4 {
        square_gemm_all_cases::<f32>(seed);
    }
}

/// Runs `?syrk` and `?syr2k` with `n = k = d` through their `*_checked`
/// entry (the fixed-size path for d in 1..=8) and their general loop, on the
/// same padded inputs (C's other triangle, its padding and, for beta = 0,
/// the named triangle hold NaN), and requires the same bits everywhere.
#[allow(clippy::too_many_arguments)]
fn square_rank_case<T: Bits>(
    r: &mut ChaCha8Rng,
    d: usize,
    upper: bool,
    trans: bool,
    alpha: T,
    beta: T,
    pad: usize,
    specials: bool,
) {
    use super::blas::{syr2k_checked, syr2k_general, syrk_checked, syrk_general, RankDims};
    let ld = d.max(1) + pad;
    let nan: T = nalgebra::convert(f64::NAN);
    let mut fill = |named_only: bool| -> Vec<T> {
        let mut v = vec![nan; ld * d.max(1)];
        for j in 0..d {
            for i in 0..d {
                let named = if upper { i <= j } else { i >= j };
                if !named_only || (named && beta != T::zero()) {
                    v[i + j * ld] = entry(r, specials);
                }
            }
        }
        v
    };
    let a = fill(false);
    let b = fill(false);
    let c0 = fill(true);
    let dims = RankDims {
        upper,
        trans,
        n: d,
        k: d,
        lda: ld,
        ldb: ld,
        ldc: ld,
    };
    let (mut fast, mut general) = (c0.clone(), c0.clone());
    syrk_checked(dims, alpha, &a, beta, &mut fast);
    syrk_general(dims, alpha, &a, beta, &mut general);
    let (mut fast2, mut general2) = (c0.clone(), c0.clone());
    syr2k_checked(dims, alpha, &a, &b, beta, &mut fast2);
    syr2k_general(dims, alpha, &a, &b, beta, &mut general2);
    for (routine, f, g) in [("syrk", &fast, &general), ("syr2k", &fast2, &general2)] {
        for (idx, (x, y)) in f.iter().zip(g.iter()).enumerate() {
            assert_eq!(
                x.bits(),
                y.bits(),
                "{routine} order {d}, upper {upper}, trans {trans}, alpha {alpha:?}, \
                 beta {beta:?}, pad {pad}: C[{idx}] = {x:?} on the fixed-size path, \
                 {y:?} on the general one"
            );
        }
    }
}

fn square_rank_all_cases<T: Bits>(seed: u64) {
    let mut r = rng(seed);
    for d in 0..=10 {
        for (upper, trans) in [(false, false), (false, true), (true, false), (true, true)] {
            for pad in 0..2 {
                for specials in [false, true] {
                    let ra: T = entry(&mut r, false);
                    let rb: T = entry(&mut r, false);
                    let (zero, one): (T, T) = (T::zero(), T::one());
                    let half: T = nalgebra::convert(0.5);
                    for alpha in [zero, one, half, ra] {
                        for beta in [zero, one, half, rb] {
                            square_rank_case(&mut r, d, upper, trans, alpha, beta, pad, specials);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn syrk_and_syr2k_fixed_size_paths_are_bit_identical_to_general_f64() {
    for seed in 0..8 {
        square_rank_all_cases::<f64>(seed);
    }
}

#[test]
fn syrk_and_syr2k_fixed_size_paths_are_bit_identical_to_general_f32() {
    for seed in 0..4 {
        square_rank_all_cases::<f32>(seed);
    }
}

/// `gemm_check`'s quick acceptance of square calls gives exactly what the
/// general check gives (lengths or the error), over square and near-square
/// shapes, leading dimensions around the order and every option character
/// (valid, lower case, `C`, invalid).
#[test]
fn gemm_check_quick_path_agrees_with_general_check() {
    use super::blas::{gemm_check, gemm_check_general};
    let opts = [b'N', b'T', b'C', b'n', b't', b'c', b'X', 0];
    for m in -1..=9 {
        for (dn, dk) in [(0, 0), (1, 0), (0, 1), (0, -1)] {
            let (n, k) = (m + dn, m + dk);
            for ld in [m - 1, m, m + 1, 0, 1] {
                for (lda, ldb, ldc) in [(ld, m, m), (m, ld, m), (m, m, ld), (ld, ld, ld)] {
                    for ta in opts {
                        for tb in opts {
                            assert_eq!(
                                gemm_check(ta, tb, m, n, k, lda, ldb, ldc),
                                gemm_check_general(ta, tb, m, n, k, lda, ldb, ldc),
                                "{ta} {tb} m {m} n {n} k {k} ld {lda} {ldb} {ldc}"
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Runs the Jacobi sweeps with the order as a constant (`N`, what
/// `sym_eigen` uses for orders 2 to 8) and as a run-time value (`N = 0`, the
/// general path) on the same symmetric matrix, with and without
/// eigenvectors, and requires the same bits in the matrix, the rotations
/// and the verdict.
fn jacobi_fixed_matches_general<const N: usize>(r: &mut ChaCha8Rng) {
    use super::jacobi::sweeps;
    for kind in 0..4 {
        let mut a = vec![0.0f64; N * N];
        for j in 0..N {
            for i in 0..=j {
                let x: f64 = match kind {
                    // dense random
                    0 => r.gen_range(-1.0..1.0),
                    // nearly diagonal, as near an interior-point solution
                    1 if i == j => r.gen_range(-1.0..1.0),
                    1 => r.gen_range(-1e-9..1e-9),
                    // repeated eigenvalues and exact zeros
                    2 if i == j => [0.0, 0.5, 0.5][r.gen_range(0..3)],
                    2 => [0.0, -0.0, 1e-300][r.gen_range(0..3)],
                    // already diagonal
                    _ if i == j => r.gen_range(-1.0..1.0),
                    _ => 0.0,
                };
                a[i + j * N] = x;
                a[j + i * N] = x;
            }
        }
        let eye: Vec<f64> = (0..N * N)
            .map(|k| if k % (N + 1) == 0 { 1.0 } else { 0.0 })
            .collect();
        let (mut a1, mut a2) = (a.clone(), a.clone());
        let (mut v1, mut v2) = (eye.clone(), eye.clone());
        let c1 = sweeps::<f64, N>(&mut a1, Some(&mut v1), N);
        let c2 = sweeps::<f64, 0>(&mut a2, Some(&mut v2), N);
        assert_eq!(c1, c2, "order {N}, kind {kind}");
        for (x, y) in a1.iter().zip(&a2).chain(v1.iter().zip(&v2)) {
            assert!(same_bits(*x, *y), "order {N}, kind {kind}: {x} against {y}");
        }
        let (mut a3, mut a4) = (a.clone(), a.clone());
        assert_eq!(
            sweeps::<f64, N>(&mut a3, None, N),
            sweeps::<f64, 0>(&mut a4, None, N)
        );
        assert!(
            a3.iter().zip(&a4).all(|(x, y)| same_bits(*x, *y)),
            "order {N}, kind {kind}"
        );
        assert!(
            a3.iter().zip(&a1).all(|(x, y)| same_bits(*x, *y)),
            "vectors change the values"
        );
    }
}

#[test]
fn jacobi_fixed_order_sweeps_are_bit_identical_to_general() {
    let mut r = rng(21);
    for _ in 0..40 {
        jacobi_fixed_matches_general::<2>(&mut r);
        jacobi_fixed_matches_general::<3>(&mut r);
        jacobi_fixed_matches_general::<4>(&mut r);
        jacobi_fixed_matches_general::<5>(&mut r);
        jacobi_fixed_matches_general::<6>(&mut r);
        jacobi_fixed_matches_general::<7>(&mut r);
        jacobi_fixed_matches_general::<8>(&mut r);
    }
}

/// The safe `gemm` (which validates, then calls `gemm_checked`) gives the
/// general loop's bits too, with different leading dimensions for A, B and C.
#[test]
fn safe_gemm_square_matches_general_with_distinct_leading_dims() {
    use super::blas::{gemm_general, GemmDims};
    let mut r = rng(7);
    for d in 1..=9 {
        for (ta, tb) in [(false, false), (false, true), (true, false), (true, true)] {
            let (lda, ldb, ldc) = (d, d + 2, d + 1);
            let a = random_array(&mut r, d, d, lda, SENTINEL);
            let b = random_array(&mut r, d, d, ldb, SENTINEL);
            let c0 = random_array(&mut r, d, d, ldc, SENTINEL);
            let (alpha, beta) = (r.gen_range(-2.0..2.0), r.gen_range(-2.0..2.0));
            let mut c = c0.clone();
            let res = gemm(
                trans_of(ta),
                trans_of(tb),
                d as i32,
                d as i32,
                d as i32,
                alpha,
                &a,
                lda as i32,
                &b,
                ldb as i32,
                beta,
                &mut c,
                ldc as i32,
            );
            assert_eq!(res, Ok(()));
            let mut want = c0.clone();
            let dims = GemmDims {
                m: d,
                n: d,
                k: d,
                lda,
                ldb,
                ldc,
            };
            gemm_general(ta, tb, dims, alpha, &a, &b, beta, &mut want);
            for (x, y) in c.iter().zip(want.iter()) {
                assert!(same_bits(*x, *y), "order {d}, {ta} {tb}: {x} against {y}");
            }
        }
    }
}

// ------------------------------------------------------------------ gemm ---

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn gemm_matches_naive(
        seed in any::<u64>(),
        m in 0usize..6, n in 0usize..6, k in 0usize..6,
        ta in any::<bool>(), tb in any::<bool>(),
        pad_a in 0usize..3, pad_b in 0usize..3, pad_c in 0usize..3,
        alpha in prop_oneof![Just(1.0), Just(0.0), -2.0f64..2.0],
        beta in prop_oneof![Just(0.0), Just(1.0), -2.0f64..2.0],
    ) {
        let mut r = rng(seed);
        let (ra, ca) = if ta { (k, m) } else { (m, k) };
        let (rb, cb) = if tb { (n, k) } else { (k, n) };
        let (lda, ldb, ldc) = (ra.max(1) + pad_a, rb.max(1) + pad_b, m.max(1) + pad_c);
        let a = random_array(&mut r, ra, ca, lda, SENTINEL);
        let b = random_array(&mut r, rb, cb, ldb, SENTINEL);
        // beta = 0 must never read C: fill the block with NaN then.
        let mut c = if beta == 0.0 {
            vec![SENTINEL; ldc * n.max(1)]
        } else {
            random_array(&mut r, m, n, ldc, SENTINEL)
        };
        let c0 = c.clone();
        let res = gemm(trans_of(ta), trans_of(tb), m as i32, n as i32, k as i32, alpha,
            &a, lda as i32, &b, ldb as i32, beta, &mut c, ldc as i32);
        prop_assert_eq!(res, Ok(()));
        let am = to_dmatrix(&a, ra, ca, lda);
        let bm = to_dmatrix(&b, rb, cb, ldb);
        let opa = if ta { am.transpose() } else { am };
        let opb = if tb { bm.transpose() } else { bm };
        for j in 0..n.max(1) {
            for i in 0..ldc {
                let idx = i + j * ldc;
                if i < m && j < n {
                    let mut s = 0.0;
                    for l in 0..k {
                        s += opa[(i, l)] * opb[(l, j)];
                    }
                    let old = if beta == 0.0 { 0.0 } else { c0[idx] };
                    let want = if alpha == 0.0 && beta == 1.0 { c0[idx] } else { alpha * s + beta * old };
                    prop_assert!(close(c[idx], want, 1e-12), "C[{},{}] = {} want {}", i, j, c[idx], want);
                } else {
                    prop_assert!(same_bits(c[idx], c0[idx]), "padding touched at {}", idx);
                }
            }
        }
    }

    // ------------------------------------------------------------ syrk ---

    #[test]
    fn syrk_writes_only_named_triangle(
        seed in any::<u64>(), n in 0usize..6, k in 0usize..6,
        upper in any::<bool>(), t in any::<bool>(), pad in 0usize..3,
        alpha in prop_oneof![Just(1.0), -2.0f64..2.0],
        beta in prop_oneof![Just(0.0), Just(1.0), -2.0f64..2.0],
    ) {
        let mut r = rng(seed);
        let (ra, ca) = if t { (k, n) } else { (n, k) };
        let lda = ra.max(1) + pad;
        let ldc = n.max(1) + pad;
        let a = random_array(&mut r, ra, ca, lda, SENTINEL);
        let full = random_array(&mut r, n, n, ldc, SENTINEL);
        let mut c = full.clone();
        for j in 0..n {
            for i in 0..n {
                let named = if upper { i <= j } else { i >= j };
                if !named || beta == 0.0 {
                    c[i + j * ldc] = SENTINEL;
                }
            }
        }
        let c0 = c.clone();
        let res = syrk(uplo_of(upper), trans_of(t), n as i32, k as i32, alpha, &a, lda as i32, beta, &mut c, ldc as i32);
        prop_assert_eq!(res, Ok(()));
        let am = to_dmatrix(&a, ra, ca, lda);
        let prod = if t { am.transpose() * &am } else { &am * am.transpose() };
        for j in 0..n.max(1) {
            for i in 0..ldc {
                let idx = i + j * ldc;
                let named = i < n && j < n && if upper { i <= j } else { i >= j };
                if named {
                    let old = if beta == 0.0 { 0.0 } else { c0[idx] };
                    let want = alpha * prod[(i, j)] + beta * old;
                    prop_assert!(close(c[idx], want, 1e-12));
                } else {
                    prop_assert!(same_bits(c[idx], c0[idx]), "outside the triangle touched at {}", idx);
                }
            }
        }
    }

    // ----------------------------------------------------------- syr2k ---

    #[test]
    fn syr2k_writes_only_named_triangle(
        seed in any::<u64>(), n in 0usize..6, k in 0usize..6,
        upper in any::<bool>(), t in any::<bool>(), pad in 0usize..3,
        alpha in prop_oneof![Just(0.5), -2.0f64..2.0],
        beta in prop_oneof![Just(0.0), Just(1.0), -2.0f64..2.0],
    ) {
        let mut r = rng(seed);
        let (ra, ca) = if t { (k, n) } else { (n, k) };
        let lda = ra.max(1) + pad;
        let ldb = ra.max(1) + 2 * pad;
        let ldc = n.max(1) + pad;
        let a = random_array(&mut r, ra, ca, lda, SENTINEL);
        let b = random_array(&mut r, ra, ca, ldb, SENTINEL);
        let mut c = random_array(&mut r, n, n, ldc, SENTINEL);
        for j in 0..n {
            for i in 0..n {
                let named = if upper { i <= j } else { i >= j };
                if !named || beta == 0.0 {
                    c[i + j * ldc] = SENTINEL;
                }
            }
        }
        let c0 = c.clone();
        let res = syr2k(uplo_of(upper), trans_of(t), n as i32, k as i32, alpha, &a, lda as i32,
            &b, ldb as i32, beta, &mut c, ldc as i32);
        prop_assert_eq!(res, Ok(()));
        let am = to_dmatrix(&a, ra, ca, lda);
        let bm = to_dmatrix(&b, ra, ca, ldb);
        let prod = if t {
            am.transpose() * &bm + bm.transpose() * &am
        } else {
            &am * bm.transpose() + &bm * am.transpose()
        };
        for j in 0..n.max(1) {
            for i in 0..ldc {
                let idx = i + j * ldc;
                let named = i < n && j < n && if upper { i <= j } else { i >= j };
                if named {
                    let old = if beta == 0.0 { 0.0 } else { c0[idx] };
                    prop_assert!(close(c[idx], alpha * prod[(i, j)] + beta * old, 1e-12));
                } else {
                    prop_assert!(same_bits(c[idx], c0[idx]));
                }
            }
        }
    }

    // ----------------------------------------------------------- potrf ---

    #[test]
    fn potrf_factors_and_keeps_other_triangle(
        seed in any::<u64>(), n in 0usize..8, upper in any::<bool>(), pad in 0usize..3,
    ) {
        let mut r = rng(seed);
        let am = random_spd(&mut r, n);
        let lda = n.max(1) + pad;
        let mut a = vec![SENTINEL; lda * n.max(1)];
        for j in 0..n {
            for i in 0..n {
                let named = if upper { i <= j } else { i >= j };
                a[i + j * lda] = if named { am[(i, j)] } else { 1234.5 + (i * 10 + j) as f64 };
            }
        }
        let a0 = a.clone();
        prop_assert_eq!(potrf(uplo_of(upper), n as i32, &mut a, lda as i32), Ok(()));
        let l = DMatrix::from_fn(n, n, |i, j| {
            if i < j { 0.0 } else if upper { a[j + i * lda] } else { a[i + j * lda] }
        });
        let rec = &l * l.transpose();
        for j in 0..n {
            for i in 0..n {
                prop_assert!(close(rec[(i, j)], am[(i, j)], 1e-12));
            }
        }
        for idx in 0..a.len() {
            let (i, j) = (idx % lda, idx / lda);
            let named = i < n && j < n && if upper { i <= j } else { i >= j };
            if !named {
                prop_assert!(same_bits(a[idx], a0[idx]), "untouched entry {} changed", idx);
            }
        }
    }

    #[test]
    fn potrf_reports_first_failing_minor(seed in any::<u64>(), n in 1usize..8, upper in any::<bool>()) {
        let mut r = rng(seed);
        let am = random_symmetric(&mut r, n) * 3.0;
        let expected = (1..=n).find(|&k| {
            let minor = am.view((0, 0), (k, k)).into_owned();
            nalgebra::SymmetricEigen::new(minor).eigenvalues.min() <= 0.0
        });
        let mut a: Vec<f64> = am.iter().copied().collect();
        let res = potrf(uplo_of(upper), n as i32, &mut a, n as i32);
        match expected {
            Some(k) => prop_assert_eq!(res.map_err(|e| e.info()), Err(k as i32)),
            None => prop_assert_eq!(res, Ok(())),
        }
    }

    // ----------------------------------------------------------- potrs ---

    #[test]
    fn potrs_solves(seed in any::<u64>(), n in 1usize..8, nrhs in 0usize..4, upper in any::<bool>(), pad in 0usize..2) {
        let mut r = rng(seed);
        let am = random_spd(&mut r, n);
        let lda = n + pad;
        let mut a = vec![0.0; lda * n];
        for j in 0..n {
            for i in 0..n {
                a[i + j * lda] = am[(i, j)];
            }
        }
        let ul = uplo_of(upper);
        prop_assert_eq!(potrf(ul, n as i32, &mut a, lda as i32), Ok(()));
        let ldb = n + pad;
        let b0 = random_array(&mut r, n, nrhs, ldb, SENTINEL);
        let mut b = b0.clone();
        prop_assert_eq!(potrs(ul, n as i32, nrhs as i32, &a, lda as i32, &mut b, ldb as i32), Ok(()));
        let x = to_dmatrix(&b, n, nrhs, ldb);
        let ax = &am * &x;
        for j in 0..nrhs {
            for i in 0..n {
                prop_assert!(close(ax[(i, j)], b0[i + j * ldb], 1e-10));
            }
        }
    }

    // ----------------------------------------------------------- syevr ---

    #[test]
    fn syevr_eigenpairs(
        seed in any::<u64>(), n in 0usize..12, upper in any::<bool>(), pad in 0usize..2,
        kind in 0u8..3,
    ) {
        let mut r = rng(seed);
        let am = match kind {
            // repeated eigenvalues: I + u u' (n - 1 ones) or a multiple of I
            1 => {
                let u = DMatrix::from_fn(n, 1, |_, _| r.gen_range(-1.0..1.0));
                DMatrix::identity(n, n) + &u * u.transpose()
            }
            2 => DMatrix::identity(n, n) * r.gen_range(-2.0..2.0),
            _ => random_symmetric(&mut r, n),
        };
        let lda = n.max(1) + pad;
        let mut a = vec![SENTINEL; lda * n.max(1)];
        for j in 0..n {
            for i in 0..n {
                let named = if upper { i <= j } else { i >= j };
                if named {
                    a[i + j * lda] = am[(i, j)];
                }
            }
        }
        let a0 = a.clone();
        let ldz = n.max(1) + pad;
        let mut z = vec![SENTINEL; ldz * n.max(1)];
        let mut w = vec![SENTINEL; n.max(1)];
        let mut isuppz = vec![0; 2 * n.max(1)];
        let mut m = -1;
        let (mut work, mut iwork) = (vec![0.0; 26 * n.max(1)], vec![0; 10 * n.max(1)]);
        let (lw, liw) = (work.len() as i32, iwork.len() as i32);
        let res = syevr(b'V', b'A', uplo_of(upper), n as i32, &a, lda as i32, 0.0, 0.0, 0, 0, -1.0,
            &mut m, &mut w, &mut z, ldz as i32, &mut isuppz, &mut work, lw, &mut iwork, liw);
        prop_assert_eq!(res, Ok(()));
        prop_assert_eq!(m, n as i32);
        for (x, y) in a.iter().zip(&a0) {
            prop_assert!(same_bits(*x, *y), "A modified");
        }
        for i in 1..n {
            prop_assert!(w[i - 1] <= w[i], "not ascending");
        }
        let zm = to_dmatrix(&z, n, n, ldz);
        let az = &am * &zm;
        let ztz = zm.transpose() * &zm;
        for j in 0..n {
            for i in 0..n {
                prop_assert!((az[(i, j)] - zm[(i, j)] * w[j]).abs() < 1e-12 * (n as f64 + 1.0));
                let id = if i == j { 1.0 } else { 0.0 };
                prop_assert!((ztz[(i, j)] - id).abs() < 1e-12 * (n as f64 + 1.0));
            }
        }
        // jobz = 'N' gives the same eigenvalues and never writes Z.
        let mut z1 = [SENTINEL];
        let mut w1 = vec![SENTINEL; n.max(1)];
        let res = syevr(b'N', b'A', uplo_of(upper), n as i32, &a, lda as i32, 0.0, 0.0, 0, 0, -1.0,
            &mut m, &mut w1, &mut z1, n.max(1) as i32, &mut isuppz, &mut work, lw, &mut iwork, liw);
        prop_assert_eq!(res, Ok(()));
        prop_assert!(z1[0].is_nan());
        for i in 0..n {
            prop_assert!((w1[i] - w[i]).abs() < 1e-12 * (n as f64 + 1.0));
        }
        // Subsets by index and by value.
        if n >= 2 {
            let (il, iu) = (2, n);
            let mut wi = vec![SENTINEL; n];
            let res = syevr(b'N', b'I', uplo_of(upper), n as i32, &a, lda as i32, 0.0, 0.0, il as i32, iu as i32, -1.0,
                &mut m, &mut wi, &mut z1, 1, &mut isuppz, &mut work, lw, &mut iwork, liw);
            prop_assert_eq!(res, Ok(()));
            prop_assert_eq!(m as usize, iu - il + 1);
            for i in 0..(iu - il + 1) {
                prop_assert!((wi[i] - w[il - 1 + i]).abs() < 1e-12 * (n as f64 + 1.0));
            }
            let (vl, vu) = (-0.25, 0.5);
            let res = syevr(b'N', b'V', uplo_of(upper), n as i32, &a, lda as i32, vl, vu, 0, 0, -1.0,
                &mut m, &mut wi, &mut z1, 1, &mut isuppz, &mut work, lw, &mut iwork, liw);
            prop_assert_eq!(res, Ok(()));
            let want: Vec<f64> = w[..n].iter().copied().filter(|&x| x > vl && x <= vu).collect();
            prop_assert_eq!(m as usize, want.len());
        }
    }

    // ------------------------------------------------------------- SVD ---

    #[test]
    fn gesdd_and_gesvd_decompose(
        seed in any::<u64>(), m in 1usize..7, n in 1usize..7, pad in 0usize..2,
        job in prop_oneof![Just(b'S'), Just(b'A'), Just(b'O'), Just(b'N')],
        qr in any::<bool>(), rank in 0usize..8,
    ) {
        let mut r = rng(seed);
        let lda = m + pad;
        let mut a0 = random_array(&mut r, m, n, lda, SENTINEL);
        if rank < m.min(n) {
            // rank-deficient: A = X Y' with inner dimension `rank` (0: zero matrix)
            let x = DMatrix::from_fn(m, rank, |_, _| r.gen_range(-1.0..1.0));
            let y = DMatrix::from_fn(n, rank, |_, _| r.gen_range(-1.0..1.0));
            let p = x * y.transpose();
            for j in 0..n {
                for i in 0..m {
                    a0[i + j * lda] = p[(i, j)];
                }
            }
        }
        let am = to_dmatrix(&a0, m, n, lda);
        let mn = m.min(n);
        let (ucols, vtrows) = match job {
            b'A' => (m, n),
            b'S' => (mn, mn),
            _ => (m, n),
        };
        let ldu = m + pad;
        let ldvt = vtrows.max(n) + pad;
        let mut a = a0.clone();
        let mut s = vec![SENTINEL; mn];
        let mut u = vec![SENTINEL; ldu * m];
        let mut vt = vec![SENTINEL; ldvt * n];
        let mut q = [0.0];
        let mut iwork = vec![0; 8 * mn];
        // query, then compute with exactly the size returned
        let res = if qr {
            gesvd(job, job, m as i32, n as i32, &mut a, lda as i32, &mut s, &mut u, ldu as i32,
                &mut vt, ldvt as i32, &mut q, -1)
        } else {
            gesdd(job, m as i32, n as i32, &mut a, lda as i32, &mut s, &mut u, ldu as i32,
                &mut vt, ldvt as i32, &mut q, -1, &mut iwork)
        };
        if qr && job == b'O' {
            // jobu = jobvt = 'O' is illegal for ?gesvd
            prop_assert_eq!(res.map_err(|e| e.info()), Err(-2));
            return Ok(());
        }
        prop_assert_eq!(res, Ok(()));
        prop_assert!(a.iter().zip(&a0).all(|(x, y)| same_bits(*x, *y)), "query touched A");
        prop_assert!(s.iter().all(|x| x.is_nan()), "query touched S");
        let lwork = q[0] as usize;
        let mut work = vec![0.0; lwork];
        let res = if qr {
            gesvd(job, job, m as i32, n as i32, &mut a, lda as i32, &mut s, &mut u, ldu as i32,
                &mut vt, ldvt as i32, &mut work, lwork as i32)
        } else {
            gesdd(job, m as i32, n as i32, &mut a, lda as i32, &mut s, &mut u, ldu as i32,
                &mut vt, ldvt as i32, &mut work, lwork as i32, &mut iwork)
        };
        prop_assert_eq!(res, Ok(()));
        for i in 1..mn {
            prop_assert!(s[i - 1] >= s[i], "not descending");
        }
        prop_assert!(s.iter().all(|&x| x >= 0.0));
        let sv = nalgebra::SVD::new(am.clone(), false, false).singular_values;
        let mut want: Vec<f64> = sv.iter().copied().collect();
        want.sort_by(|x, y| y.total_cmp(x));
        for i in 0..mn {
            prop_assert!((s[i] - want[i]).abs() < 1e-12 * (m + n) as f64);
        }
        if job == b'N' {
            prop_assert!(u.iter().all(|x| x.is_nan()) && vt.iter().all(|x| x.is_nan()));
            return Ok(());
        }
        // Where U and VT ended up.
        let (uu, vv) = match job {
            b'O' if !qr && m >= n => (to_dmatrix(&a, m, mn, lda), to_dmatrix(&vt, n, n, ldvt)),
            b'O' if !qr => (to_dmatrix(&u, m, m, ldu), to_dmatrix(&a, m, n, lda)),
            _ => (to_dmatrix(&u, m, ucols, ldu), to_dmatrix(&vt, vtrows, n, ldvt)),
        };
        let k = mn;
        let rec = uu.columns(0, k) * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&s)) * vv.rows(0, k);
        for j in 0..n {
            for i in 0..m {
                prop_assert!((rec[(i, j)] - am[(i, j)]).abs() < 1e-12 * (m + n) as f64);
            }
        }
        let utu = uu.transpose() * &uu;
        let vvt = &vv * vv.transpose();
        prop_assert!((utu - DMatrix::identity(uu.ncols(), uu.ncols())).amax() < 1e-12 * (m + n) as f64);
        prop_assert!((vvt - DMatrix::identity(vv.nrows(), vv.nrows())).amax() < 1e-12 * (m + n) as f64);
    }

    // ------------------------------------------------- gesv/gemv/symv ---

    #[test]
    fn gesv_solves(seed in any::<u64>(), n in 1usize..8, nrhs in 0usize..3) {
        let mut r = rng(seed);
        let am = DMatrix::from_fn(n, n, |_, _| r.gen_range(-1.0..1.0)) + DMatrix::identity(n, n) * 0.1;
        let mut a: Vec<f64> = am.iter().copied().collect();
        let b0 = random_array(&mut r, n, nrhs, n, 0.0);
        let mut b = b0.clone();
        let mut ipiv = vec![0; n];
        prop_assert_eq!(gesv(n as i32, nrhs as i32, &mut a, n as i32, &mut ipiv, &mut b, n as i32), Ok(()));
        let x = to_dmatrix(&b, n, nrhs, n);
        let ax = &am * &x;
        let cond = am.clone().svd(false, false).singular_values;
        let kappa = cond.max() / cond.min();
        for j in 0..nrhs {
            for i in 0..n {
                prop_assert!((ax[(i, j)] - b0[i + j * n]).abs() < 1e-13 * kappa * (1.0 + x.amax()));
            }
        }
    }

    #[test]
    fn gemv_and_symv_match_naive(
        seed in any::<u64>(), m in 0usize..6, n in 0usize..6, t in any::<bool>(),
        incx in prop_oneof![Just(1i32), Just(2), Just(-1), Just(-2)],
        incy in prop_oneof![Just(1i32), Just(3), Just(-1)],
        beta in prop_oneof![Just(0.0), -1.0f64..1.0], upper in any::<bool>(),
    ) {
        let mut r = rng(seed);
        let lda = m.max(1) + 1;
        let a = random_array(&mut r, m, n, lda, SENTINEL);
        let am = to_dmatrix(&a, m, n, lda);
        let (lx, ly) = if t { (m, n) } else { (n, m) };
        let xs: Vec<f64> = (0..lx).map(|_| r.gen_range(-1.0..1.0)).collect();
        let place = |v: &[f64], inc: i32, fill: f64| {
            let s = inc.unsigned_abs() as usize;
            let mut out = vec![fill; if v.is_empty() { 0 } else { (v.len() - 1) * s + 1 }];
            for (i, x) in v.iter().enumerate() {
                let k = if inc > 0 { i * s } else { (v.len() - 1 - i) * s };
                out[k] = *x;
            }
            out
        };
        let x = place(&xs, incx, SENTINEL);
        let ys: Vec<f64> = (0..ly).map(|_| if beta == 0.0 { SENTINEL } else { r.gen_range(-1.0..1.0) }).collect();
        let mut y = place(&ys, incy, SENTINEL);
        prop_assert_eq!(gemv(trans_of(t), m as i32, n as i32, 1.5, &a, lda as i32, &x, incx, beta, &mut y, incy), Ok(()));
        let opa = if t { am.transpose() } else { am };
        for i in 0..ly {
            let s: f64 = (0..lx).map(|l| opa[(i, l)] * xs[l]).sum();
            let old = if beta == 0.0 { 0.0 } else { ys[i] };
            let want = if m == 0 || n == 0 { ys[i] } else { 1.5 * s + beta * old };
            let k = if incy > 0 { i * incy as usize } else { (ly - 1 - i) * incy.unsigned_abs() as usize };
            prop_assert!(same_bits(y[k], want) || close(y[k], want, 1e-12));
        }
        // symv on the leading n x n symmetric part
        let sm = random_symmetric(&mut r, n);
        let lds = n.max(1);
        let mut s = vec![SENTINEL; lds * n.max(1)];
        for j in 0..n {
            for i in 0..n {
                if if upper { i <= j } else { i >= j } {
                    s[i + j * lds] = sm[(i, j)];
                }
            }
        }
        let xs: Vec<f64> = (0..n).map(|_| r.gen_range(-1.0..1.0)).collect();
        let x = place(&xs, incx, SENTINEL);
        let ys: Vec<f64> = (0..n).map(|_| r.gen_range(-1.0..1.0)).collect();
        let mut y = place(&ys, incy, SENTINEL);
        prop_assert_eq!(symv(uplo_of(upper), n as i32, 2.0, &s, lds as i32, &x, incx, beta, &mut y, incy), Ok(()));
        for i in 0..n {
            let sum: f64 = (0..n).map(|l| sm[(i, l)] * xs[l]).sum();
            let want = 2.0 * sum + beta * ys[i];
            let k = if incy > 0 { i * incy as usize } else { (n - 1 - i) * incy.unsigned_abs() as usize };
            prop_assert!(close(y[k], want, 1e-12));
        }
    }
}

// ------------------------------------------------------ contract details ---

#[test]
fn syevr_query_touches_only_work_and_iwork() {
    for n in [0usize, 1, 4, 7] {
        let a: Vec<f64> = (0..n * n).map(|i| i as f64).collect();
        let mut w = vec![SENTINEL; n.max(1)];
        let mut z = vec![SENTINEL; n.max(1) * n.max(1)];
        let mut isuppz = vec![-7; 2 * n.max(1)];
        let (mut work, mut iwork) = ([0.0], [0]);
        let mut m = -5;
        let res = syevr(
            b'V',
            b'A',
            b'U',
            n as i32,
            &a,
            n.max(1) as i32,
            0.0,
            0.0,
            0,
            0,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            n.max(1) as i32,
            &mut isuppz,
            &mut work,
            -1,
            &mut iwork,
            -1,
        );
        assert_eq!(res, Ok(()));
        assert_eq!(work[0], (26 * n).max(1) as f64);
        assert_eq!(iwork[0], (10 * n).max(1) as i32);
        assert_eq!(m, -5);
        assert!(w.iter().chain(&z).all(|x| x.is_nan()));
        assert!(isuppz.iter().all(|&x| x == -7));
    }
}

#[test]
fn syevr_rejects_small_workspaces_and_bad_arguments() {
    let n = 4;
    let a = vec![1.0; 16];
    let mut w = vec![0.0; 4];
    let mut z = vec![0.0; 16];
    let mut isuppz = vec![0; 8];
    let mut m = 0;
    let info = |jobz: u8, range: u8, uplo: u8, lda: i32, ldz: i32, lw: usize, liw: usize| {
        let mut work = vec![0.0; lw.max(1)];
        let mut iwork = vec![0; liw.max(1)];
        let (mut w, mut z, mut isuppz, mut m) = (w.clone(), z.clone(), isuppz.clone(), m);
        syevr(
            jobz,
            range,
            uplo,
            n,
            &a,
            lda,
            1.0,
            0.0,
            3,
            1,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            ldz,
            &mut isuppz,
            &mut work,
            lw as i32,
            &mut iwork,
            liw as i32,
        )
        .map_err(|e| e.info())
    };
    assert_eq!(info(b'N', b'A', b'U', 4, 4, 104, 40), Ok(()));
    assert_eq!(info(b'N', b'A', b'U', 4, 4, 103, 40), Err(-18));
    assert_eq!(info(b'N', b'A', b'U', 4, 4, 104, 39), Err(-20));
    assert_eq!(info(b'X', b'A', b'U', 4, 4, 104, 40), Err(-1));
    assert_eq!(info(b'N', b'X', b'U', 4, 4, 104, 40), Err(-2));
    assert_eq!(info(b'N', b'A', b'X', 4, 4, 104, 40), Err(-3));
    assert_eq!(info(b'N', b'A', b'U', 3, 4, 104, 40), Err(-6));
    assert_eq!(info(b'N', b'V', b'U', 4, 4, 104, 40), Err(-8)); // vu <= vl
    assert_eq!(info(b'N', b'I', b'U', 4, 4, 104, 40), Err(-10)); // iu < il
    assert_eq!(info(b'V', b'A', b'U', 4, 3, 104, 40), Err(-15));
    assert_eq!(info(b'n', b'a', b'u', 4, 4, 104, 40), Ok(())); // case-insensitive
    let _ = (&mut w, &mut z, &mut isuppz, &mut m);
}

/// Entries near the overflow and underflow thresholds still decompose
/// (the Jacobi kernels work on A / max|a_ij|).
#[test]
fn extreme_scales_decompose() {
    for scale in [1e300, 1e-300, 1e-310] {
        let mut r = rng(5);
        let base = random_symmetric(&mut r, 5);
        let am = &base * scale;
        let a: Vec<f64> = am.iter().copied().collect();
        let (mut w, mut z, mut isuppz, mut m) = (vec![0.0; 5], vec![0.0; 25], vec![0; 10], 0);
        let (mut work, mut iwork) = (vec![0.0; 130], vec![0; 50]);
        let res = syevr(
            b'V',
            b'A',
            b'U',
            5,
            &a,
            5,
            0.0,
            0.0,
            0,
            0,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            5,
            &mut isuppz,
            &mut work,
            130,
            &mut iwork,
            50,
        );
        assert_eq!(res, Ok(()));
        let (wb, _) = super::jacobi::sym_eigen(base.clone(), false).expect("converges");
        for i in 0..5 {
            assert!(
                (w[i] / scale - wb[i]).abs() < 1e-10,
                "scale {scale:e}: {} vs {}",
                w[i] / scale,
                wb[i]
            );
        }
        let mut g = a.clone();
        let (mut s, mut u, mut vt) = (vec![0.0; 5], vec![0.0; 25], vec![0.0; 25]);
        let mut work = vec![0.0; 200];
        let res = gesdd(
            b'S',
            5,
            5,
            &mut g,
            5,
            &mut s,
            &mut u,
            5,
            &mut vt,
            5,
            &mut work,
            200,
            &mut [],
        );
        assert_eq!(res, Ok(()));
        let mut abs_w: Vec<f64> = wb.iter().map(|x| x.abs()).collect();
        abs_w.sort_by(|x, y| y.total_cmp(x));
        for i in 0..5 {
            assert!((s[i] / scale - abs_w[i]).abs() < 1e-10, "scale {scale:e}");
        }
    }
}

#[test]
fn syevr_nan_input_is_an_error_not_a_hang() {
    let mut a = vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    a[4] = f64::NAN;
    let (mut w, mut z, mut isuppz, mut m) = (vec![0.0; 3], vec![0.0; 9], vec![0; 6], 0);
    let (mut work, mut iwork) = (vec![0.0; 78], vec![0; 30]);
    let res = syevr(
        b'V',
        b'A',
        b'U',
        3,
        &a,
        3,
        0.0,
        0.0,
        0,
        0,
        -1.0,
        &mut m,
        &mut w,
        &mut z,
        3,
        &mut isuppz,
        &mut work,
        78,
        &mut iwork,
        30,
    );
    assert_eq!(res.map_err(|e| e.info()), Err(1));
}

#[test]
fn potrf_negative_diagonal_reports_its_minor_and_keeps_upper() {
    // diag(4, 9, -1, 16): leading minor 3 fails
    let mut a = vec![0.0; 16];
    for (i, d) in [4.0, 9.0, -1.0, 16.0].iter().enumerate() {
        a[i + 4 * i] = *d;
    }
    for j in 0..4 {
        for i in 0..j {
            a[i + 4 * j] = SENTINEL;
        }
    }
    let err = potrf(b'L', 4, &mut a, 4).map_err(|e| e.info());
    assert_eq!(err, Err(3));
    assert_eq!(a[0], 2.0);
    assert_eq!(a[5], 3.0);
    for j in 0..4 {
        for i in 0..j {
            assert!(a[i + 4 * j].is_nan());
        }
    }
}

#[test]
fn argument_errors_follow_xerbla_positions() {
    let a = [1.0; 16];
    let mut c = [0.0; 16];
    let e = |r: Result<(), ProviderError>| r.map_err(|e| e.info());
    assert_eq!(
        e(gemm(b'X', b'N', 2, 2, 2, 1.0, &a, 2, &a, 2, 0.0, &mut c, 2)),
        Err(-1)
    );
    assert_eq!(
        e(gemm(b'N', b'X', 2, 2, 2, 1.0, &a, 2, &a, 2, 0.0, &mut c, 2)),
        Err(-2)
    );
    assert_eq!(
        e(gemm(
            b'N', b'N', -1, 2, 2, 1.0, &a, 2, &a, 2, 0.0, &mut c, 2
        )),
        Err(-3)
    );
    assert_eq!(
        e(gemm(b'N', b'N', 2, 2, 2, 1.0, &a, 1, &a, 2, 0.0, &mut c, 2)),
        Err(-8)
    );
    assert_eq!(
        e(gemm(b'N', b'N', 2, 2, 2, 1.0, &a, 2, &a, 1, 0.0, &mut c, 2)),
        Err(-10)
    );
    assert_eq!(
        e(gemm(b'N', b'N', 2, 2, 2, 1.0, &a, 2, &a, 2, 0.0, &mut c, 1)),
        Err(-13)
    );
    assert_eq!(
        e(gemm(
            b'N',
            b'N',
            4,
            4,
            4,
            1.0,
            &a[..15],
            4,
            &a,
            4,
            0.0,
            &mut c,
            4
        )),
        Err(-7)
    );
    assert_eq!(
        e(syrk(b'X', b'N', 2, 2, 1.0, &a, 2, 0.0, &mut c, 2)),
        Err(-1)
    );
    assert_eq!(
        e(syrk(b'U', b'N', 2, 2, 1.0, &a, 1, 0.0, &mut c, 2)),
        Err(-7)
    );
    assert_eq!(
        e(syrk(b'U', b'N', 2, 2, 1.0, &a, 2, 0.0, &mut c, 1)),
        Err(-10)
    );
    assert_eq!(
        e(syr2k(b'U', b'N', 2, 2, 1.0, &a, 2, &a, 1, 0.0, &mut c, 2)),
        Err(-9)
    );
    assert_eq!(
        e(syr2k(b'U', b'N', 2, 2, 1.0, &a, 2, &a, 2, 0.0, &mut c, 1)),
        Err(-12)
    );
    let mut m = [4.0, 0.0, 0.0, 4.0];
    assert_eq!(e(potrf(b'X', 2, &mut m, 2)), Err(-1));
    assert_eq!(e(potrf(b'L', -1, &mut m, 2)), Err(-2));
    assert_eq!(e(potrf(b'L', 2, &mut m, 1)), Err(-4));
    let mut b = [1.0; 4];
    assert_eq!(e(potrs(b'L', 2, -1, &m, 2, &mut b, 2)), Err(-3));
    assert_eq!(e(potrs(b'L', 2, 2, &m, 2, &mut b, 1)), Err(-7));
    let (mut s, mut u, mut vt, mut w) = ([0.0; 2], [0.0; 4], [0.0; 4], [0.0; 100]);
    let mut am = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(
        e(gesdd(
            b'X',
            2,
            2,
            &mut am,
            2,
            &mut s,
            &mut u,
            2,
            &mut vt,
            2,
            &mut w,
            100,
            &mut []
        )),
        Err(-1)
    );
    assert_eq!(
        e(gesdd(
            b'S',
            2,
            2,
            &mut am,
            1,
            &mut s,
            &mut u,
            2,
            &mut vt,
            2,
            &mut w,
            100,
            &mut []
        )),
        Err(-5)
    );
    assert_eq!(
        e(gesdd(
            b'S',
            2,
            2,
            &mut am,
            2,
            &mut s,
            &mut u,
            1,
            &mut vt,
            2,
            &mut w,
            100,
            &mut []
        )),
        Err(-8)
    );
    assert_eq!(
        e(gesdd(
            b'S',
            2,
            2,
            &mut am,
            2,
            &mut s,
            &mut u,
            2,
            &mut vt,
            1,
            &mut w,
            100,
            &mut []
        )),
        Err(-10)
    );
    // minimum for jobz = 'S', mn = 2: 4*4 + 14 = 30
    assert_eq!(
        e(gesdd(
            b'S',
            2,
            2,
            &mut am,
            2,
            &mut s,
            &mut u,
            2,
            &mut vt,
            2,
            &mut w,
            29,
            &mut []
        )),
        Err(-12)
    );
    assert_eq!(
        e(gesdd(
            b'S',
            2,
            2,
            &mut am,
            2,
            &mut s,
            &mut u,
            2,
            &mut vt,
            2,
            &mut w,
            30,
            &mut []
        )),
        Ok(())
    );
    let mut am = [1.0, 2.0, 3.0, 4.0];
    // gesvd minimum: max(3*2 + 2, 5*2) = 10
    assert_eq!(
        e(gesvd(
            b'S', b'S', 2, 2, &mut am, 2, &mut s, &mut u, 2, &mut vt, 2, &mut w, 9
        )),
        Err(-13)
    );
    assert_eq!(
        e(gesvd(
            b'S', b'X', 2, 2, &mut am, 2, &mut s, &mut u, 2, &mut vt, 2, &mut w, 10
        )),
        Err(-2)
    );
    assert_eq!(
        e(gesvd(
            b'S', b'S', 2, 2, &mut am, 2, &mut s, &mut u, 2, &mut vt, 2, &mut w, 10
        )),
        Ok(())
    );
    let mut nan = [f64::NAN, 0.0, 0.0, 1.0];
    assert_eq!(
        e(gesdd(
            b'S',
            2,
            2,
            &mut nan,
            2,
            &mut s,
            &mut u,
            2,
            &mut vt,
            2,
            &mut w,
            30,
            &mut []
        )),
        Err(-4)
    );
    let mut sing = [1.0, 2.0, 2.0, 4.0];
    let mut ipiv = [0; 2];
    assert_eq!(e(gesv(2, 1, &mut sing, 2, &mut ipiv, &mut b, 2)), Err(2));
}

#[test]
fn errors_have_messages_and_codes() {
    let e = ProviderError::InvalidArgument {
        routine: "dgemm",
        position: 3,
    };
    assert_eq!(e.info(), -3);
    assert!(e
        .to_string()
        .starts_with("illegal argument to dgemm: expected"));
    let p = ProviderError::Panicked { routine: "x" };
    assert_eq!(p.info(), PANIC_INFO);
}

// --------------------------------------------------------------- FFI layer ---

/// Tests of the Fortran-ABI symbols, declared here as a caller (Clarabel's
/// `blas-sys`/`lapack-sys`) declares them: they run against this provider by
/// default and against the system library with `--features system-blas`.
mod ffi_layer {
    use super::*;
    use std::ffi::c_char;

    type C = c_char;
    extern "C" {
        fn dgemm_(
            ta: *const C,
            tb: *const C,
            m: *const i32,
            n: *const i32,
            k: *const i32,
            alpha: *const f64,
            a: *const f64,
            lda: *const i32,
            b: *const f64,
            ldb: *const i32,
            beta: *const f64,
            c: *mut f64,
            ldc: *const i32,
        );
        fn dsyrk_(
            uplo: *const C,
            trans: *const C,
            n: *const i32,
            k: *const i32,
            alpha: *const f64,
            a: *const f64,
            lda: *const i32,
            beta: *const f64,
            c: *mut f64,
            ldc: *const i32,
        );
        fn dsyr2k_(
            uplo: *const C,
            trans: *const C,
            n: *const i32,
            k: *const i32,
            alpha: *const f64,
            a: *const f64,
            lda: *const i32,
            b: *const f64,
            ldb: *const i32,
            beta: *const f64,
            c: *mut f64,
            ldc: *const i32,
        );
        fn dpotrf_(uplo: *const C, n: *const i32, a: *mut f64, lda: *const i32, info: *mut i32);
        fn dpotrs_(
            uplo: *const C,
            n: *const i32,
            nrhs: *const i32,
            a: *const f64,
            lda: *const i32,
            b: *mut f64,
            ldb: *const i32,
            info: *mut i32,
        );
        fn dsyevr_(
            jobz: *const C,
            range: *const C,
            uplo: *const C,
            n: *const i32,
            a: *mut f64,
            lda: *const i32,
            vl: *const f64,
            vu: *const f64,
            il: *const i32,
            iu: *const i32,
            abstol: *const f64,
            m: *mut i32,
            w: *mut f64,
            z: *mut f64,
            ldz: *const i32,
            isuppz: *mut i32,
            work: *mut f64,
            lwork: *const i32,
            iwork: *mut i32,
            liwork: *const i32,
            info: *mut i32,
        );
        fn dgesdd_(
            jobz: *const C,
            m: *const i32,
            n: *const i32,
            a: *mut f64,
            lda: *const i32,
            s: *mut f64,
            u: *mut f64,
            ldu: *const i32,
            vt: *mut f64,
            ldvt: *const i32,
            work: *mut f64,
            lwork: *const i32,
            iwork: *mut i32,
            info: *mut i32,
        );
        fn dgesvd_(
            jobu: *const C,
            jobvt: *const C,
            m: *const i32,
            n: *const i32,
            a: *mut f64,
            lda: *const i32,
            s: *mut f64,
            u: *mut f64,
            ldu: *const i32,
            vt: *mut f64,
            ldvt: *const i32,
            work: *mut f64,
            lwork: *const i32,
            info: *mut i32,
        );
        fn ssyrk_(
            uplo: *const C,
            trans: *const C,
            n: *const i32,
            k: *const i32,
            alpha: *const f32,
            a: *const f32,
            lda: *const i32,
            beta: *const f32,
            c: *mut f32,
            ldc: *const i32,
        );
        fn spotrf_(uplo: *const C, n: *const i32, a: *mut f32, lda: *const i32, info: *mut i32);
        fn ssyevr_(
            jobz: *const C,
            range: *const C,
            uplo: *const C,
            n: *const i32,
            a: *mut f32,
            lda: *const i32,
            vl: *const f32,
            vu: *const f32,
            il: *const i32,
            iu: *const i32,
            abstol: *const f32,
            m: *mut i32,
            w: *mut f32,
            z: *mut f32,
            ldz: *const i32,
            isuppz: *mut i32,
            work: *mut f32,
            lwork: *const i32,
            iwork: *mut i32,
            liwork: *const i32,
            info: *mut i32,
        );
        fn sgesdd_(
            jobz: *const C,
            m: *const i32,
            n: *const i32,
            a: *mut f32,
            lda: *const i32,
            s: *mut f32,
            u: *mut f32,
            ldu: *const i32,
            vt: *mut f32,
            ldvt: *const i32,
            work: *mut f32,
            lwork: *const i32,
            iwork: *mut i32,
            info: *mut i32,
        );
        fn sgemv_(
            trans: *const C,
            m: *const i32,
            n: *const i32,
            alpha: *const f32,
            a: *const f32,
            lda: *const i32,
            x: *const f32,
            incx: *const i32,
            beta: *const f32,
            y: *mut f32,
            incy: *const i32,
        );
        fn ssymv_(
            uplo: *const C,
            n: *const i32,
            alpha: *const f32,
            a: *const f32,
            lda: *const i32,
            x: *const f32,
            incx: *const i32,
            beta: *const f32,
            y: *mut f32,
            incy: *const i32,
        );
        fn sgesv_(
            n: *const i32,
            nrhs: *const i32,
            a: *mut f32,
            lda: *const i32,
            ipiv: *mut i32,
            b: *mut f32,
            ldb: *const i32,
            info: *mut i32,
        );
    }

    fn ch(c: u8) -> c_char {
        c as c_char
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// The FFI layer sizes its slices correctly for padded leading
        /// dimensions (a wrong size would make a BLAS call silently do
        /// nothing): results equal the safe API's (or, with `system-blas`,
        /// the system library's agree with it).
        #[test]
        fn ffi_matches_safe_api_with_padding(
            seed in any::<u64>(), m in 1usize..6, n in 1usize..6, k in 1usize..6,
            ta in any::<bool>(), tb in any::<bool>(), upper in any::<bool>(), pad in 0usize..3,
        ) {
            let mut r = rng(seed);
            let (ra, ca) = if ta { (k, m) } else { (m, k) };
            let (rb, cb) = if tb { (n, k) } else { (k, n) };
            let (lda, ldb, ldc) = (ra + pad, rb + pad, m + pad);
            let a = random_array(&mut r, ra, ca, lda, SENTINEL);
            let b = random_array(&mut r, rb, cb, ldb, SENTINEL);
            let c0 = random_array(&mut r, m, n, ldc, SENTINEL);
            let (mut c1, mut c2) = (c0.clone(), c0.clone());
            let (mi, ni, ki) = (m as i32, n as i32, k as i32);
            let (li, lj, lk) = (lda as i32, ldb as i32, ldc as i32);
            // SAFETY: arrays hold (cols - 1) * ld + rows elements or more.
            unsafe {
                dgemm_(&ch(trans_of(ta)), &ch(trans_of(tb)), &mi, &ni, &ki, &0.7, a.as_ptr(), &li,
                    b.as_ptr(), &lj, &0.3, c1.as_mut_ptr(), &lk);
            }
            gemm(trans_of(ta), trans_of(tb), mi, ni, ki, 0.7, &a, li, &b, lj, 0.3, &mut c2, lk)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            for (x, y) in c1.iter().zip(&c2) {
                prop_assert!(same_bits(*x, *y) || close(*x, *y, 1e-13));
            }
            // syrk / syr2k on an n x n C with A, B of n x k (or k x n)
            let (rs, cs) = if ta { (k, n) } else { (n, k) };
            let lds = rs + pad;
            let a = random_array(&mut r, rs, cs, lds, SENTINEL);
            let b = random_array(&mut r, rs, cs, lds, SENTINEL);
            let ldc = n + pad;
            let c0 = random_array(&mut r, n, n, ldc, SENTINEL);
            let (mut c1, mut c2) = (c0.clone(), c0.clone());
            let (mut d1, mut d2) = (c0.clone(), c0.clone());
            let (ul, tr) = (uplo_of(upper), trans_of(ta));
            let (lsi, lci) = (lds as i32, ldc as i32);
            // SAFETY: as above.
            unsafe {
                dsyrk_(&ch(ul), &ch(tr), &ni, &ki, &1.1, a.as_ptr(), &lsi, &0.5, c1.as_mut_ptr(), &lci);
                dsyr2k_(&ch(ul), &ch(tr), &ni, &ki, &0.5, a.as_ptr(), &lsi, b.as_ptr(), &lsi, &0.0,
                    d1.as_mut_ptr(), &lci);
            }
            syrk(ul, tr, ni, ki, 1.1, &a, lsi, 0.5, &mut c2, lci)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            syr2k(ul, tr, ni, ki, 0.5, &a, lsi, &b, lsi, 0.0, &mut d2, lci)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            for (x, y) in c1.iter().zip(&c2).chain(d1.iter().zip(&d2)) {
                prop_assert!(same_bits(*x, *y) || close(*x, *y, 1e-13));
            }
            // potrf / potrs / syevr / gesdd with padded leading dimensions
            let spd = random_spd(&mut r, n);
            let lda = n + pad;
            let mut f = vec![SENTINEL; lda * n];
            for j in 0..n {
                for i in 0..n {
                    f[i + j * lda] = spd[(i, j)];
                }
            }
            let f0 = f.clone();
            let mut info = -99;
            let lai = lda as i32;
            // SAFETY: as above.
            unsafe { dpotrf_(&ch(ul), &ni, f.as_mut_ptr(), &lai, &mut info) };
            prop_assert_eq!(info, 0);
            let mut x = random_array(&mut r, n, 2, lda, SENTINEL);
            let x0 = x.clone();
            // SAFETY: as above.
            unsafe { dpotrs_(&ch(ul), &ni, &2, f.as_ptr(), &lai, x.as_mut_ptr(), &lai, &mut info) };
            prop_assert_eq!(info, 0);
            let ax = &spd * to_dmatrix(&x, n, 2, lda);
            prop_assert!((ax - to_dmatrix(&x0, n, 2, lda)).amax() < 1e-10);
            let mut e = f0.clone();
            let (mut w, mut z, mut isuppz) = (vec![0.0; n], vec![SENTINEL; lda * n], vec![0; 2 * n]);
            let (mut work, mut iwork) = (vec![0.0; 26 * n + 64 * n], vec![0; 10 * n]);
            let (lw, liw) = (work.len() as i32, iwork.len() as i32);
            let mut mm = 0;
            // SAFETY: Z has lda >= n rows and n columns; workspaces above minimum.
            unsafe {
                dsyevr_(&ch(b'V'), &ch(b'A'), &ch(ul), &ni, e.as_mut_ptr(), &lai, &0.0, &0.0, &0, &0,
                    &-1.0, &mut mm, w.as_mut_ptr(), z.as_mut_ptr(), &lai, isuppz.as_mut_ptr(),
                    work.as_mut_ptr(), &lw, iwork.as_mut_ptr(), &liw, &mut info);
            }
            prop_assert_eq!((info, mm), (0, ni));
            let zm = to_dmatrix(&z, n, n, lda);
            let res = &spd * &zm - &zm * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&w));
            prop_assert!(res.amax() < 1e-12 * spd.amax() * n as f64);
            for (i, zi) in z.iter().enumerate() {
                if i % lda >= n {
                    prop_assert!(zi.is_nan(), "Z padding written");
                }
            }
            let mut g = f0.clone();
            let (mut sv, mut u, mut vt) = (vec![0.0; n], vec![SENTINEL; lda * n], vec![SENTINEL; lda * n]);
            let mut iw = vec![0; 8 * n];
            // SAFETY: U and VT have lda >= n rows and n columns.
            unsafe {
                dgesdd_(&ch(b'S'), &ni, &ni, g.as_mut_ptr(), &lai, sv.as_mut_ptr(), u.as_mut_ptr(),
                    &lai, vt.as_mut_ptr(), &lai, work.as_mut_ptr(), &lw, iw.as_mut_ptr(), &mut info);
            }
            prop_assert_eq!(info, 0);
            let rec = to_dmatrix(&u, n, n, lda)
                * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&sv))
                * to_dmatrix(&vt, n, n, lda);
            prop_assert!((rec - &spd).amax() < 1e-12 * spd.amax() * n as f64);
        }
    }

    /// `dgemm_` with Clarabel's square shapes (orders 1 to 10, so both the
    /// fixed-size path and the general loop, every transposition, alpha and
    /// beta including 0 and 1, padded leading dimensions) gives exactly the
    /// bits of the general loop: the symbol validates once and calls the same
    /// kernels as the safe API.
    #[cfg(not(feature = "system-blas"))]
    #[test]
    fn dgemm_square_is_bit_identical_to_general_loop() {
        use super::super::blas::{gemm_general, GemmDims};
        let mut r = rng(12);
        for d in 1..=10usize {
            for (ta, tb) in [(false, false), (false, true), (true, false), (true, true)] {
                for (alpha, beta) in [(1.0, 0.0), (1.0, 1.0), (0.0, 0.5), (-0.5, 2.0), (0.5, 0.0)] {
                    let (lda, ldb, ldc) = (d + 1, d, d + 2);
                    let a = random_array(&mut r, d, d, lda, SENTINEL);
                    let b = random_array(&mut r, d, d, ldb, SENTINEL);
                    let c0 = random_array(&mut r, d, d, ldc, SENTINEL);
                    let mut c = c0.clone();
                    let (di, li, lj, lk) = (d as i32, lda as i32, ldb as i32, ldc as i32);
                    // SAFETY: arrays hold (cols - 1) * ld + rows elements or more.
                    unsafe {
                        dgemm_(
                            &ch(trans_of(ta)),
                            &ch(trans_of(tb)),
                            &di,
                            &di,
                            &di,
                            &alpha,
                            a.as_ptr(),
                            &li,
                            b.as_ptr(),
                            &lj,
                            &beta,
                            c.as_mut_ptr(),
                            &lk,
                        );
                    }
                    let mut want = c0.clone();
                    let dims = GemmDims {
                        m: d,
                        n: d,
                        k: d,
                        lda,
                        ldb,
                        ldc,
                    };
                    gemm_general(ta, tb, dims, alpha, &a, &b, beta, &mut want);
                    for (x, y) in c.iter().zip(&want) {
                        assert!(
                            same_bits(*x, *y),
                            "order {d}, {ta} {tb}, {alpha} {beta}: {x} against {y}"
                        );
                    }
                }
            }
        }
    }

    /// `dsyrk_` and `dsyr2k_` with square shapes (orders 1 to 10), both
    /// triangles, both transpositions, give the general loops' bits.
    #[cfg(not(feature = "system-blas"))]
    #[test]
    fn dsyrk_and_dsyr2k_square_are_bit_identical_to_general_loops() {
        use super::super::blas::{syr2k_general, syrk_general, RankDims};
        let mut r = rng(13);
        for d in 1..=10usize {
            for (upper, trans) in [(false, false), (false, true), (true, false), (true, true)] {
                for (alpha, beta) in [(1.0, 0.0), (0.5, 0.0), (1.0, 1.0), (-0.5, 2.0)] {
                    let (lda, ldb, ldc) = (d + 1, d, d + 2);
                    let a = random_array(&mut r, d, d, lda, SENTINEL);
                    let b = random_array(&mut r, d, d, ldb, SENTINEL);
                    let c0 = random_array(&mut r, d, d, ldc, SENTINEL);
                    let (mut c1, mut c2) = (c0.clone(), c0.clone());
                    let (di, li, lj, lk) = (d as i32, lda as i32, ldb as i32, ldc as i32);
                    let (ul, tr) = (ch(uplo_of(upper)), ch(trans_of(trans)));
                    // SAFETY: arrays hold (cols - 1) * ld + rows elements or more.
                    unsafe {
                        dsyrk_(
                            &ul,
                            &tr,
                            &di,
                            &di,
                            &alpha,
                            a.as_ptr(),
                            &li,
                            &beta,
                            c1.as_mut_ptr(),
                            &lk,
                        );
                        dsyr2k_(
                            &ul,
                            &tr,
                            &di,
                            &di,
                            &alpha,
                            a.as_ptr(),
                            &li,
                            b.as_ptr(),
                            &lj,
                            &beta,
                            c2.as_mut_ptr(),
                            &lk,
                        );
                    }
                    let dims = RankDims {
                        upper,
                        trans,
                        n: d,
                        k: d,
                        lda,
                        ldb,
                        ldc,
                    };
                    let (mut w1, mut w2) = (c0.clone(), c0.clone());
                    syrk_general(dims, alpha, &a, beta, &mut w1);
                    syr2k_general(dims, alpha, &a, &b, beta, &mut w2);
                    for (x, y) in c1.iter().zip(&w1).chain(c2.iter().zip(&w2)) {
                        assert!(
                            same_bits(*x, *y),
                            "order {d}, {upper} {trans}, {alpha} {beta}: {x} against {y}"
                        );
                    }
                }
            }
        }
    }

    #[cfg(not(feature = "system-blas"))]
    #[test]
    fn panics_become_info_and_never_unwind() {
        use super::super::ffi::{blas_call, lapack_call};
        let mut info = 0;
        // SAFETY: `info` is a valid i32.
        unsafe {
            lapack_call(&mut info, || panic!("provider bug"));
        }
        assert_eq!(info, PANIC_INFO);
        blas_call(|| panic!("provider bug"));
    }

    /// Clarabel's `EigEngine::syevr` pattern: query with lwork = liwork = -1
    /// and one-element buffers, then the real call with exactly the returned
    /// sizes; jobz = 'N' with a one-element placeholder Z and ldz = n.
    #[test]
    fn dsyevr_clarabel_pattern() {
        let n = 5i32;
        let mut r = rng(7);
        let am = random_symmetric(&mut r, 5);
        let mut a: Vec<f64> = am.iter().copied().collect();
        let a0 = a.clone();
        let (mut w, mut isuppz) = (vec![0.0; 5], vec![0; 10]);
        let (mut work, mut iwork) = (vec![1.0], vec![1]);
        let mut z = [SENTINEL];
        let (mut m, mut info) = (0, 0);
        for jobz in [b'N', b'V'] {
            // LAPACK destroys A's triangle; this provider leaves it intact.
            a.copy_from_slice(&a0);
            let mut zfull = vec![SENTINEL; 25];
            let zp = if jobz == b'V' {
                zfull.as_mut_ptr()
            } else {
                z.as_mut_ptr()
            };
            let (mut lwork, mut liwork) = (-1, -1);
            for round in 0..2 {
                // SAFETY: every pointer refers to a live buffer of the size
                // LAPACK requires for these arguments.
                unsafe {
                    dsyevr_(
                        &ch(jobz),
                        &ch(b'A'),
                        &ch(b'U'),
                        &n,
                        a.as_mut_ptr(),
                        &n,
                        &0.0,
                        &0.0,
                        &0,
                        &0,
                        &-1.0,
                        &mut m,
                        w.as_mut_ptr(),
                        zp,
                        &n,
                        isuppz.as_mut_ptr(),
                        work.as_mut_ptr(),
                        &lwork,
                        iwork.as_mut_ptr(),
                        &liwork,
                        &mut info,
                    );
                }
                assert_eq!(info, 0);
                if round == 0 {
                    assert_eq!(a, a0, "query touched A");
                    lwork = work[0] as i32;
                    liwork = iwork[0];
                    assert!(lwork >= 130 && liwork >= 50, "{lwork} {liwork}");
                    work.resize(lwork as usize, 0.0);
                    iwork.resize(liwork as usize, 0);
                }
            }
            assert_eq!(m, 5);
            let mut want: Vec<f64> = nalgebra::SymmetricEigen::new(am.clone())
                .eigenvalues
                .iter()
                .copied()
                .collect();
            want.sort_by(f64::total_cmp);
            for i in 0..5 {
                assert!((w[i] - want[i]).abs() < 1e-12);
            }
            if jobz == b'N' {
                assert!(z[0].is_nan(), "jobz = N wrote Z");
            } else {
                assert!(zfull.iter().all(|x| x.is_finite()));
                assert!(isuppz.iter().all(|&i| (1..=5).contains(&i)));
            }
        }
    }

    /// Clarabel's `SVDEngine` pattern: query with lwork = -1 and a one-element
    /// work buffer, resize, then call; jobz = 'S', square, ldvt = min(m, n).
    #[test]
    fn dgesdd_and_dgesvd_clarabel_pattern() {
        let (m, n) = (4i32, 4i32);
        let mut r = rng(11);
        let a0 = random_array(&mut r, 4, 4, 4, 0.0);
        for qr in [false, true] {
            let mut a = a0.clone();
            let (mut s, mut u, mut vt) = (vec![0.0; 4], vec![0.0; 16], vec![0.0; 16]);
            let mut work = vec![1.0];
            let mut iwork = vec![0; 32];
            let mut lwork = -1;
            let mut info = 0;
            for round in 0..2 {
                // SAFETY: buffers sized as LAPACK requires for these arguments.
                unsafe {
                    if qr {
                        dgesvd_(
                            &ch(b'S'),
                            &ch(b'S'),
                            &m,
                            &n,
                            a.as_mut_ptr(),
                            &m,
                            s.as_mut_ptr(),
                            u.as_mut_ptr(),
                            &m,
                            vt.as_mut_ptr(),
                            &n,
                            work.as_mut_ptr(),
                            &lwork,
                            &mut info,
                        );
                    } else {
                        dgesdd_(
                            &ch(b'S'),
                            &m,
                            &n,
                            a.as_mut_ptr(),
                            &m,
                            s.as_mut_ptr(),
                            u.as_mut_ptr(),
                            &m,
                            vt.as_mut_ptr(),
                            &n,
                            work.as_mut_ptr(),
                            &lwork,
                            iwork.as_mut_ptr(),
                            &mut info,
                        );
                    }
                }
                assert_eq!(info, 0);
                if round == 0 {
                    lwork = work[0] as i32;
                    work.resize(lwork as usize, 0.0);
                }
            }
            let um = to_dmatrix(&u, 4, 4, 4);
            let vm = to_dmatrix(&vt, 4, 4, 4);
            let rec = &um * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&s)) * &vm;
            let am = to_dmatrix(&a0, 4, 4, 4);
            assert!((rec - am).amax() < 1e-12);
            assert!(s.windows(2).all(|p| p[0] >= p[1]));
        }
    }

    #[test]
    fn level3_and_cholesky_through_ffi() {
        // Clarabel's patterns: syrk('U','N'), syr2k('U','N', 0.5, 0),
        // gemm (all N/T), potrf('L'), potrs('L').
        let n = 5i32;
        let mut r = rng(3);
        let a = random_array(&mut r, 5, 5, 5, 0.0);
        let b = random_array(&mut r, 5, 5, 5, 0.0);
        let am = to_dmatrix(&a, 5, 5, 5);
        let bm = to_dmatrix(&b, 5, 5, 5);
        let mut c = vec![SENTINEL; 25];
        // SAFETY: 5 x 5 buffers with leading dimension 5.
        unsafe {
            dsyrk_(
                &ch(b'U'),
                &ch(b'N'),
                &n,
                &n,
                &1.0,
                a.as_ptr(),
                &n,
                &0.0,
                c.as_mut_ptr(),
                &n,
            );
        }
        let aat = &am * am.transpose();
        for j in 0..5 {
            for i in 0..5 {
                if i <= j {
                    assert!(close(c[i + 5 * j], aat[(i, j)], 1e-12));
                } else {
                    assert!(c[i + 5 * j].is_nan());
                }
            }
        }
        let mut c = vec![SENTINEL; 25];
        // SAFETY: as above.
        unsafe {
            dsyr2k_(
                &ch(b'U'),
                &ch(b'N'),
                &n,
                &n,
                &0.5,
                a.as_ptr(),
                &n,
                b.as_ptr(),
                &n,
                &0.0,
                c.as_mut_ptr(),
                &n,
            );
        }
        let sym = (&am * bm.transpose() + &bm * am.transpose()) * 0.5;
        for j in 0..5 {
            for i in 0..=j {
                assert!(close(c[i + 5 * j], sym[(i, j)], 1e-12));
            }
        }
        for (ta, tb) in [(b'N', b'N'), (b'N', b'T'), (b'T', b'N'), (b'T', b'T')] {
            let mut c = vec![SENTINEL; 25];
            // SAFETY: as above.
            unsafe {
                dgemm_(
                    &ch(ta),
                    &ch(tb),
                    &n,
                    &n,
                    &n,
                    &1.0,
                    a.as_ptr(),
                    &n,
                    b.as_ptr(),
                    &n,
                    &0.0,
                    c.as_mut_ptr(),
                    &n,
                );
            }
            let opa = if ta == b'T' {
                am.transpose()
            } else {
                am.clone()
            };
            let opb = if tb == b'T' {
                bm.transpose()
            } else {
                bm.clone()
            };
            let want = opa * opb;
            for j in 0..5 {
                for i in 0..5 {
                    assert!(close(c[i + 5 * j], want[(i, j)], 1e-12));
                }
            }
        }
        let spd = random_spd(&mut r, 5);
        let mut l: Vec<f64> = spd.iter().copied().collect();
        let mut info = -9;
        // SAFETY: as above.
        unsafe { dpotrf_(&ch(b'L'), &n, l.as_mut_ptr(), &n, &mut info) };
        assert_eq!(info, 0);
        let mut x = vec![1.0; 10];
        let two = 2;
        // SAFETY: L is 5 x 5, B is 5 x 2, leading dimensions 5.
        unsafe {
            dpotrs_(
                &ch(b'L'),
                &n,
                &two,
                l.as_ptr(),
                &n,
                x.as_mut_ptr(),
                &n,
                &mut info,
            )
        };
        assert_eq!(info, 0);
        let xm = to_dmatrix(&x, 5, 2, 5);
        assert!((&spd * xm - DMatrix::from_element(5, 2, 1.0)).amax() < 1e-12);
        let mut bad = vec![-1.0; 25];
        // SAFETY: as above.
        unsafe { dpotrf_(&ch(b'L'), &n, bad.as_mut_ptr(), &n, &mut info) };
        assert_eq!(info, 1);
        let lda_bad = 4;
        // SAFETY: argument check fails before any array is touched.
        unsafe { dpotrf_(&ch(b'L'), &n, bad.as_mut_ptr(), &lda_bad, &mut info) };
        assert_eq!(info, -4);
    }

    #[test]
    fn single_precision_symbols() {
        let n = 4i32;
        let a: Vec<f32> = (0..16).map(|i| ((i * 7 % 5) as f32) - 2.0).collect();
        let mut spd = vec![0.0f32; 16];
        // SAFETY: 4 x 4 buffers with leading dimension 4.
        unsafe {
            ssyrk_(
                &ch(b'L'),
                &ch(b'T'),
                &n,
                &n,
                &1.0,
                a.as_ptr(),
                &n,
                &0.0,
                spd.as_mut_ptr(),
                &n,
            );
        }
        for i in 0..4 {
            spd[i + 4 * i] += 4.0;
        }
        let full = DMatrix::from_fn(4, 4, |i, j| spd[i.max(j) + 4 * i.min(j)] as f64);
        let spd0 = spd.clone(); // ?syevr may destroy its input
        let (mut w, mut z, mut isuppz) = (vec![0.0f32; 4], vec![0.0f32; 16], vec![0; 8]);
        let (mut work, mut iwork) = (vec![0.0f32; 104], vec![0; 40]);
        let (mut m, mut info) = (0, 0);
        // SAFETY: buffers sized for n = 4 with jobz = 'V'.
        unsafe {
            ssyevr_(
                &ch(b'V'),
                &ch(b'A'),
                &ch(b'L'),
                &n,
                spd.as_mut_ptr(),
                &n,
                &0.0,
                &0.0,
                &0,
                &0,
                &-1.0,
                &mut m,
                w.as_mut_ptr(),
                z.as_mut_ptr(),
                &n,
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &104,
                iwork.as_mut_ptr(),
                &40,
                &mut info,
            );
        }
        assert_eq!((info, m), (0, 4));
        let mut want: Vec<f64> = nalgebra::SymmetricEigen::new(full.clone())
            .eigenvalues
            .iter()
            .copied()
            .collect();
        want.sort_by(f64::total_cmp);
        for i in 0..4 {
            assert!((w[i] as f64 - want[i]).abs() < 1e-4 * (1.0 + want[i].abs()));
        }
        let mut l = spd0.clone();
        // SAFETY: as above.
        unsafe { spotrf_(&ch(b'L'), &n, l.as_mut_ptr(), &n, &mut info) };
        assert_eq!(info, 0);
        let mut s = vec![0.0f32; 4];
        let (mut u, mut vt) = (vec![0.0f32; 16], vec![0.0f32; 16]);
        let mut work = vec![0.0f32; 200];
        let mut sa: Vec<f32> = (0..16)
            .map(|k| spd0[(k % 4).max(k / 4) + 4 * (k % 4).min(k / 4)])
            .collect();
        // SAFETY: 4 x 4 buffers, work of 200 >= minimum.
        unsafe {
            sgesdd_(
                &ch(b'S'),
                &n,
                &n,
                sa.as_mut_ptr(),
                &n,
                s.as_mut_ptr(),
                u.as_mut_ptr(),
                &n,
                vt.as_mut_ptr(),
                &n,
                work.as_mut_ptr(),
                &200,
                [0i32; 32].as_mut_ptr(),
                &mut info,
            );
        }
        assert_eq!(info, 0);
        // symmetric positive definite: singular values = eigenvalues
        for i in 0..4 {
            assert!((s[i] as f64 - want[3 - i]).abs() < 1e-4 * (1.0 + want[3 - i]));
        }
        let mut x = vec![1.0f32; 4];
        let mut y = vec![0.0f32; 4];
        let one = 1;
        // SAFETY: 4 x 4 matrix, vectors of 4 with unit stride.
        unsafe {
            sgemv_(
                &ch(b'N'),
                &n,
                &n,
                &1.0,
                a.as_ptr(),
                &n,
                x.as_ptr(),
                &one,
                &0.0,
                y.as_mut_ptr(),
                &one,
            );
            ssymv_(
                &ch(b'L'),
                &n,
                &1.0,
                spd0.as_ptr(),
                &n,
                x.as_ptr(),
                &one,
                &0.0,
                y.as_mut_ptr(),
                &one,
            );
        }
        let mut ipiv = vec![0; 4];
        let mut lu: Vec<f32> = (0..16)
            .map(|k| spd0[(k % 4).max(k / 4) + 4 * (k % 4).min(k / 4)])
            .collect();
        // SAFETY: 4 x 4 matrix, 4 x 1 rhs, 4 pivots.
        unsafe {
            sgesv_(
                &n,
                &one,
                lu.as_mut_ptr(),
                &n,
                ipiv.as_mut_ptr(),
                y.as_mut_ptr(),
                &n,
                &mut info,
            )
        };
        assert_eq!(info, 0);
        for v in &mut x {
            *v -= 1.0;
        }
        assert!(y.iter().all(|v| (v - 1.0).abs() < 1e-4), "{y:?}");
    }

    #[test]
    fn ensure_linked_is_callable() {
        super::super::ensure_linked();
    }
}

/// The Jacobi decompositions reach LAPACK-level residuals and
/// orthogonality (nalgebra 0.33's SVD/SymmetricEigen left 1e-12 .. 2e-10
/// on the same matrices, which is why the provider does not use them).
#[test]
fn jacobi_residuals_are_lapack_level() {
    let mut worst: f64 = 0.0;
    let mut worst_o: f64 = 0.0;
    for seed in 0..150u64 {
        let mut r = rng(seed);
        let m = 1 + (seed % 9) as usize;
        let n = 1 + (seed / 9 % 9) as usize;
        let am = DMatrix::from_fn(m, n, |_, _| r.gen_range(-1.0..1.0));
        let (sv, u, v) = super::jacobi::svd(&am).unwrap();
        let v = v.transpose();
        let rec = &u * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(sv)) * &v;
        worst = worst.max((rec - &am).amax());
        worst_o =
            worst_o.max((u.transpose() * &u - DMatrix::identity(u.ncols(), u.ncols())).amax());
        worst_o =
            worst_o.max((&v * v.transpose() - DMatrix::identity(v.nrows(), v.nrows())).amax());
    }
    let mut we: f64 = 0.0;
    for seed in 0..150u64 {
        let mut r = rng(seed);
        let n = 1 + (seed % 12) as usize;
        let am = random_symmetric(&mut r, n);
        let (w, v) = super::jacobi::sym_eigen(am.clone(), true).unwrap();
        let v = v.unwrap();
        let res = &am * &v - &v * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(w));
        we = we.max(res.amax());
    }
    assert!(worst < 2e-14, "svd residual {worst:e}");
    assert!(worst_o < 2e-14, "svd orthogonality {worst_o:e}");
    assert!(we < 2e-14, "eigen residual {we:e}");
}

//! Verified positive definiteness in floating-point arithmetic: the one
//! test behind every "holds" syncc claims (the LMI certificate, the
//! inertia's positive-definiteness proof at the vertices). It proves
//! `lambda_min(A) > bound` for the exact symmetric part `A` of a matrix,
//! also when the matrix itself is known only up to a perturbation of
//! bounded 2-norm, with every rounding error bounded rigorously.
//!
//! The test is Rump's (S. M. Rump, "Verification of positive
//! definiteness", BIT Numer. Math. 46 (2006) 433–452): if the
//! floating-point Cholesky factorisation of `A - c I` runs to completion
//! (every pivot positive), where `c` bounds the backward error of that
//! factorisation, then `A` is positive definite. For a dense `n x n`
//! matrix with nonnegative diagonal the bound is
//!
//! ```text
//! c = alpha_n * tr(A) + 6 n (2n + max_i a_ii) eta,
//! alpha_n = gamma_{n+1} / (1 - gamma_{n+1}),  gamma_k = k u / (1 - k u)
//! ```
//!
//! (`u = 2^-53` the unit roundoff, `eta = 2^-1074` the smallest subnormal:
//! the second term covers underflow in the factorisation). `alpha_n` is
//! bounded above by `(n + 2) u` for `n < 2^25`. Rust has no directed
//! rounding, so every quantity is computed in round-to-nearest and then
//! moved outward by a bounded factor or by one unit in the last place
//! (`f64::next_up` / `next_down`); the argument is in `docs/linalg.md`,
//! "Verified positive definiteness".

use nalgebra::DMatrix;

/// The unit roundoff `u = 2^-53` of `f64` (half of `f64::EPSILON`).
pub const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;

/// The smallest positive subnormal `f64`, `eta = 2^-1074`.
pub const ETA: f64 = 5e-324;

/// The largest order the bound `alpha_n <= (n + 2) u` is used for; a
/// larger matrix is not verified (syncc's LMIs are far smaller).
pub const MAX_VERIFIED_ORDER: usize = 1 << 20;

/// The outcome of [`verify_lower_bound`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verification {
    /// Proved: `lambda_min(A + E) > bound` for the exact symmetric part
    /// `A` and every symmetric `E` with `||E||_2 <= radius`.
    pub proved: bool,
    /// The total shift the proof subtracts beyond `bound`: the given
    /// radius, the rounding of the symmetric part, Rump's backward-error
    /// constant and the outward rounding. An eigenvalue closer than this to
    /// `bound` cannot be proved (NaN when the matrix is not square or not
    /// finite).
    pub rounding_bound: f64,
}

/// What nothing was proved about: no bound to report either.
const REFUSED: Verification = Verification {
    proved: false,
    rounding_bound: f64::NAN,
};

/// `x` moved outward (up) by a relative `k` units of roundoff and one
/// unit in the last place: an upper bound of the exact value of a
/// nonnegative expression whose floating-point evaluation `x` took at most
/// `k` roundings of nonnegative terms (each relative error `<= u`, so the
/// total is `<= gamma_k < 2 k u` for `k u < 1/2`).
fn up(x: f64, k: usize) -> f64 {
    (x * (1.0 + 2.0 * (k as f64 + 2.0) * UNIT_ROUNDOFF)).next_up()
}

/// Proves, if it can, that `lambda_min(A + E) > bound` for the exact
/// symmetric part `A = (m + m')/2` of `m` and every symmetric
/// perturbation `E` with `||E||_2 <= radius` (`radius` bounds what is not
/// known about `m`, e.g. the rounding of its evaluation). `bound` may be
/// negative (a lower bound on an indefinite matrix's spectrum); `radius`
/// must be nonnegative. Never claims what it cannot prove: a
/// non-square, non-finite or too large matrix, a pivot that is not
/// positive, or an overflow gives `proved: false`.
pub fn verify_lower_bound(m: &DMatrix<f64>, bound: f64, radius: f64) -> Verification {
    let n = m.nrows();
    if !m.is_square()
        || n > MAX_VERIFIED_ORDER
        || !bound.is_finite()
        || !radius.is_finite()
        || radius < 0.0
        || m.as_slice().iter().any(|x| !x.is_finite())
    {
        return REFUSED;
    }
    if n == 0 {
        // no eigenvalue to show anything
        return REFUSED;
    }
    // The matrix from order 1 to SMALL_ORDER (an inertia sampled thousands
    // of times per robot, most LMI instances) takes a copy of the same code
    // with the order a constant, so its loops unroll and its work area is
    // an array on the stack; a larger one the general path on the heap.
    // Both do the same arithmetic in the same order: the same verdicts and
    // bounds, bit for bit.
    macro_rules! fixed {
        ($($order:literal)*) => {
            match n {
                $($order => return verify_fixed::<$order>(m.as_slice(), bound, radius),)*
                _ => {}
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8);
    verify_general(m.as_slice(), n, bound, radius)
}

/// Whether [`verify_lower_bound`]`(m, 0.0, 0.0)` proves `m` positive
/// definite: exactly its `proved`, for a matrix known exactly (a sampled
/// inertia evaluated at a point, thousands of times per robot). A `2 x 2`
/// matrix is first tried by [`order_two_proved`], a shorter sufficient test
/// that implies the general one's success; when it cannot decide, the
/// general test decides.
pub fn proves_positive_definite(m: &DMatrix<f64>) -> bool {
    (m.shape() == (2, 2) && order_two_proved(m.as_slice()))
        || verify_lower_bound(m, 0.0, 0.0).proved
}

/// The smallest and largest `P = S_00 + S_11 + 2 |S_01|` that
/// [`order_two_proved`] decides: within them no square of an entry of `S`
/// overflows, and no step of [`verify_lower_bound`]'s bound underflows
/// by more than a vanishing fraction of `u P`.
const ORDER_TWO_RANGE: (f64, f64) = (
    f64::from_bits((1023 - 400) << 52),
    f64::from_bits((1023 + 400) << 52),
);

/// A sufficient condition for [`verify_lower_bound`]`(m, 0.0, 0.0)` to
/// prove the column-major `2 x 2` matrix `m` positive definite, cheaper
/// than the test itself: `true` only when that test succeeds (`false`
/// decides nothing). It factorises `S - 8 u P I`, `S` as the general test
/// computes it and `P = S_00 + S_11 + 2 |S_01|` in [`ORDER_TWO_RANGE`]:
/// there the general test's shift is below `5.01 u P`, and every step of a
/// `2 x 2` factorisation is monotone in the shift, so success with the
/// larger shift implies the general test's success (the argument in
/// docs/linalg.md, "The order-two shortcut").
pub(super) fn order_two_proved(m: &[f64]) -> bool {
    let [m00, m10, m01, m11] = [m[0], m[1], m[2], m[3]];
    // S as `symmetric_part_into` computes it (the factorisation reads
    // S_01, stored at column-major index 2)
    let (s00, s01, s11) = ((m00 + m00) * 0.5, (m01 + m10) * 0.5, (m11 + m11) * 0.5);
    let p = (s00 + s11) + 2.0 * s01.abs();
    // also false for a NaN or infinite entry: no shortcut then
    if !(ORDER_TWO_RANGE.0..=ORDER_TWO_RANGE.1).contains(&p) {
        return false;
    }
    let shift = 8.0 * UNIT_ROUNDOFF * p;
    let first = (s00 - shift).next_down();
    let r01 = s01 / first.sqrt();
    let second = (s11 - shift).next_down() - r01 * r01;
    first > 0.0 && r01.is_finite() && second > 0.0 && second.is_finite()
}

/// The order up to which [`verify_lower_bound`] takes [`verify_fixed`].
const SMALL_ORDER: usize = 8;

/// [`verify_lower_bound`] of the column-major `N x N` matrix `m` (checked
/// square and finite), with its work area on the stack.
#[inline(never)]
fn verify_fixed<const N: usize>(m: &[f64], bound: f64, radius: f64) -> Verification {
    const { assert!(N <= SMALL_ORDER) };
    let mut work = [[0.0f64; N]; N];
    let work = work.as_flattened_mut();
    symmetric_part_into(m, N, work);
    shifted_cholesky(work, N, bound, radius)
}

/// [`verify_lower_bound`] of the column-major `n x n` matrix `m` (checked
/// square and finite) of any order, with its work area on the heap; the
/// reference [`verify_fixed`] must match bit for bit (the tests compare
/// them).
pub(super) fn verify_general(m: &[f64], n: usize, bound: f64, radius: f64) -> Verification {
    let mut work = vec![0.0; n * n];
    symmetric_part_into(m, n, &mut work);
    shifted_cholesky(&mut work, n, bound, radius)
}

/// `S = fl((m + m')/2)` of the column-major `n x n` matrix `m`, written
/// column-major to `work`.
#[inline(always)]
fn symmetric_part_into(m: &[f64], n: usize, work: &mut [f64]) {
    let (m, work) = (&m[..n * n], &mut work[..n * n]);
    for j in 0..n {
        for i in 0..n {
            work[i + j * n] = (m[i + j * n] + m[j + i * n]) * 0.5;
        }
    }
}

/// The rest of [`verify_lower_bound`] on `s = fl((m + m')/2)`, stored
/// column-major in `s` (`n x n`, overwritten by the factorisation).
#[inline(always)]
fn shifted_cholesky(s: &mut [f64], n: usize, bound: f64, radius: f64) -> Verification {
    // Each entry of S is one rounding of the sum (the halving is exact
    // unless it underflows, covered by eta), so |S - A| <= u |S| + eta
    // entrywise, whose Frobenius norm bounds the 2-norm of S - A.
    let sym_sq: f64 = s.iter().map(|x| x * x).sum();
    let sym_radius = up(
        (UNIT_ROUNDOFF * up(sym_sq.sqrt(), n * n + 1) + ETA * n as f64).next_up(),
        2,
    );
    // Rump's constant from the diagonal of the factorised matrix, which is
    // at most S_ii - bound (subtracting the rest of the shift only lowers
    // it); each term of the trace is positive, so the sum's first step is
    // exact whatever the sign of the zero it starts from.
    let mut diagonal_sum = 0.0;
    let mut max_diagonal = 0.0f64;
    for i in 0..n {
        let diagonal = (s[i + i * n] - bound).next_up();
        if diagonal <= 0.0 {
            // a diagonal entry at most the bound: lambda_min <= a_ii <= bound
            return Verification {
                proved: false,
                rounding_bound: sym_radius,
            };
        }
        diagonal_sum += diagonal;
        max_diagonal = max_diagonal.max(diagonal);
    }
    let trace = up(diagonal_sum, n);
    let alpha = up((n as f64 + 2.0) * UNIT_ROUNDOFF, 1);
    let underflow = up(6.0 * n as f64 * (2.0 * n as f64 + max_diagonal) * ETA, 3);
    let rump = up(alpha * trace + underflow, 2);
    let rounding_bound = up(radius + sym_radius + rump, 3);
    // bound + rounding_bound, rounded up
    let shift = (bound + rounding_bound).next_up();
    if !shift.is_finite() {
        return REFUSED;
    }
    // A - shift I with the diagonal rounded down: the factorised matrix is
    // S - D with D diagonal, D_ii >= shift.
    for i in 0..n {
        s[i + i * n] = (s[i + i * n] - shift).next_down();
    }
    Verification {
        proved: cholesky_succeeds(s, n),
        rounding_bound,
    }
}

/// The textbook floating-point Cholesky factorisation `A = R'R` (column by
/// column, plain dot products; no fused multiply-add) of the column-major
/// `n x n` matrix `a`: true when it runs to completion with every pivot
/// positive and finite. The error analysis of Rump's theorem holds for any
/// order of the sums.
#[inline(always)]
fn cholesky_succeeds(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        for i in 0..j {
            let mut sum = a[i + j * n];
            for k in 0..i {
                sum -= a[k + i * n] * a[k + j * n];
            }
            a[i + j * n] = sum / a[i + i * n];
        }
        let mut pivot = a[j + j * n];
        for k in 0..j {
            pivot -= a[k + j * n] * a[k + j * n];
        }
        if !(pivot > 0.0 && pivot.is_finite()) {
            return false;
        }
        a[j + j * n] = pivot.sqrt();
        if (0..j).any(|i| !a[i + j * n].is_finite()) {
            return false;
        }
    }
    true
}

/// An upper bound on the 2-norm of the rounding error of evaluating
/// `F0 + sum_k x_k F_k` term by term in floating point: with
/// `B = |F0| + sum_k |x_k| |F_k|` (entrywise) and `K` terms, every entry's
/// error is at most `gamma_{2K+1} B_ij` (one rounding per product and per
/// sum), and `||B||_F` bounds the 2-norm. `magnitude` is `B`.
pub fn evaluation_radius(magnitude: &DMatrix<f64>, terms: usize) -> f64 {
    let frobenius_sq: f64 = magnitude.iter().map(|x| x * x).sum();
    let frobenius = up(frobenius_sq.sqrt(), magnitude.len() + 1);
    let gamma = up(2.0 * (2.0 * terms as f64 + 2.0) * UNIT_ROUNDOFF, 2);
    // the magnitude itself was evaluated with the same number of roundings
    up(
        gamma * up(frobenius, 2 * terms + 1) + ETA * magnitude.len() as f64,
        2,
    )
}

/// A proved lower bound `L` of the smallest eigenvalue of the symmetric
/// part of `m` known up to `radius` (`lambda_min(A + E) > L`; `L` may be
/// negative): the computed smallest eigenvalue moved down until
/// [`verify_lower_bound`] proves it, `-inf` when nothing can be proved.
pub fn verified_lower_eigenvalue(m: &DMatrix<f64>, radius: f64) -> f64 {
    let Ok(eig) = super::symmetric_eigenvalues(m) else {
        return f64::NEG_INFINITY;
    };
    let Some(lowest) = eig.min() else {
        return f64::NEG_INFINITY;
    };
    let first = verify_lower_bound(m, lowest, radius).rounding_bound;
    if !first.is_finite() {
        return f64::NEG_INFINITY;
    }
    let step = 2.0 * (first + eig.rounding_level()) + f64::MIN_POSITIVE;
    for k in [1.0, 16.0, 256.0] {
        let candidate = lowest - k * step;
        if verify_lower_bound(m, candidate, radius).proved {
            return candidate;
        }
    }
    f64::NEG_INFINITY
}

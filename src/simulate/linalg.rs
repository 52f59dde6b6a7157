//! Small allocation-free dense linear algebra for the hot loop: an in-place
//! Cholesky factorisation and solve (the plant's inertia matrix is
//! symmetric positive definite, eq. 1).

use nalgebra::{DMatrix, DVector};

/// Factorises the symmetric positive definite `a` in place (lower triangle
/// receives `L` with `a = L L'`; only the lower triangle of `a` is read) and
/// solves `a x = b`, overwriting `b` with `x`. Returns `false`, leaving the
/// buffers in an unspecified state, if `a` is not (numerically) positive
/// definite or contains non-finite entries.
pub fn cholesky_solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    let n = a.nrows();
    cholesky_solve(n, a.as_mut_slice(), b.as_mut_slice())
}

/// [`cholesky_solve_in_place`] on a column-major `n x n` slice `a` (entry
/// (i, j) at `a[j n + i]`) and a slice `b` of `n`: the same operations in
/// the same order. Inlined, so that a caller with a constant `n` gets the
/// loops unrolled and the bounds checks removed.
#[inline(always)]
pub fn cholesky_solve(n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
    let (a, b) = (&mut a[..n * n], &mut b[..n]);
    for j in 0..n {
        let mut s = a[j * n + j];
        for k in 0..j {
            s -= a[k * n + j] * a[k * n + j];
        }
        if !s.is_finite() || s <= 0.0 {
            return false;
        }
        let d = s.sqrt();
        a[j * n + j] = d;
        for i in (j + 1)..n {
            let mut s = a[j * n + i];
            for k in 0..j {
                s -= a[k * n + i] * a[k * n + j];
            }
            a[j * n + i] = s / d;
        }
    }
    // Forward substitution L y = b.
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    // Back substitution L' x = y.
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    true
}

/// `[f(0), ..., f(W - 1), 0, ..., 0]`: a lane vector of which only the
/// first `W` lanes are computed (the lane kernels below compute no more).
#[inline(always)]
pub fn first_lanes<const W: usize, const L: usize>(mut f: impl FnMut(usize) -> f64) -> [f64; L] {
    const { assert!(W <= L) };
    let mut v = [0.0; L];
    for (l, x) in v.iter_mut().enumerate().take(W) {
        *x = f(l);
    }
    v
}

/// [`cholesky_solve`] of the systems in the first `W` of `L` lanes at
/// once, lane `l` of every entry being system `l` (`a` column-major
/// `n x n`, `b` of `n`): each lane gets exactly the operations of
/// [`cholesky_solve`], in its order, so a lane whose flag is `true` holds
/// the same solution bit for bit; a lane whose flag is `false` is one for
/// which [`cholesky_solve`] returns `false` (or a lane from `W` on, which
/// is not computed), its values unspecified. The lanes' divisions and
/// square roots are independent, so the processor overlaps them.
#[inline(always)]
pub fn cholesky_solve_lanes<const W: usize, const L: usize>(
    n: usize,
    a: &mut [[f64; L]],
    b: &mut [[f64; L]],
) -> [bool; L] {
    let (a, b) = (&mut a[..n * n], &mut b[..n]);
    let mut ok: [bool; L] = std::array::from_fn(|l| l < W);
    for j in 0..n {
        let mut s = a[j * n + j];
        for k in 0..j {
            let v = a[k * n + j];
            for l in 0..W {
                s[l] -= v[l] * v[l];
            }
        }
        for l in 0..W {
            ok[l] &= s[l].is_finite() && s[l] > 0.0;
        }
        let d = first_lanes::<W, L>(|l| s[l].sqrt());
        a[j * n + j] = d;
        for i in (j + 1)..n {
            let terms = (0..j).map(|k| (a[k * n + i], a[k * n + j]));
            a[j * n + i] = reduce_then_divide::<W, L>(a[j * n + i], terms, d);
        }
    }
    // Forward substitution L y = b.
    for i in 0..n {
        let terms = (0..i).map(|k| (a[k * n + i], b[k]));
        b[i] = reduce_then_divide::<W, L>(b[i], terms, a[i * n + i]);
    }
    // Back substitution L' x = y.
    for i in (0..n).rev() {
        let terms = ((i + 1)..n).map(|k| (a[i * n + k], b[k]));
        b[i] = reduce_then_divide::<W, L>(b[i], terms, a[i * n + i]);
    }
    ok
}

/// `(s - x_1 y_1 - x_2 y_2 - ...) / d` in the first `W` lanes, the
/// products subtracted in the order of `terms`: the step
/// [`cholesky_solve_lanes`] takes for every entry below the diagonal and
/// every substitution.
#[inline(always)]
fn reduce_then_divide<const W: usize, const L: usize>(
    mut s: [f64; L],
    terms: impl Iterator<Item = ([f64; L], [f64; L])>,
    d: [f64; L],
) -> [f64; L] {
    for (x, y) in terms {
        for l in 0..W {
            s[l] -= x[l] * y[l];
        }
    }
    for l in 0..W {
        s[l] /= d[l];
    }
    s
}

/// `y += alpha * m * x` for a column-major `n x n` slice `m`, column by
/// column: `y_i += m_ij (alpha x_j)` for j = 0, 1, ... (the order of
/// [`gemv`] with `beta = 1`). Inlined, like [`cholesky_solve`].
#[inline(always)]
pub fn mat_vec_add(n: usize, y: &mut [f64], alpha: f64, m: &[f64], x: &[f64]) {
    let (y, m, x) = (&mut y[..n], &m[..n * n], &x[..n]);
    for j in 0..n {
        let s = alpha * x[j];
        let col = &m[j * n..(j + 1) * n];
        for i in 0..n {
            y[i] += col[i] * s;
        }
    }
}

/// [`mat_vec_add`] of the systems in the first `W` of `L` lanes at once,
/// lane `l` of every entry being system `l`: each lane gets exactly its
/// operations, in its order (the lanes from `W` on are not computed).
#[inline(always)]
pub fn lane_mat_vec_add<const W: usize, const L: usize>(
    n: usize,
    y: &mut [[f64; L]],
    alpha: f64,
    m: &[[f64; L]],
    x: &[[f64; L]],
) {
    let (y, m, x) = (&mut y[..n], &m[..n * n], &x[..n]);
    for j in 0..n {
        let s: [f64; L] = first_lanes::<W, L>(|l| alpha * x[j][l]);
        let col = &m[j * n..(j + 1) * n];
        for i in 0..n {
            for l in 0..W {
                y[i][l] += col[i][l] * s[l];
            }
        }
    }
}

/// `y = alpha * m * x + beta * y` for a square or rectangular column-major
/// `m` (`beta = 0` ignores the old `y`), written out for the small matrices of
/// manipulator models; allocation-free.
#[inline]
pub fn gemv(y: &mut DVector<f64>, alpha: f64, m: &DMatrix<f64>, x: &DVector<f64>, beta: f64) {
    let rows = m.nrows();
    let ys = y.as_mut_slice();
    if beta == 0.0 {
        ys.fill(0.0);
    } else if beta != 1.0 {
        ys.iter_mut().for_each(|v| *v *= beta);
    }
    for (col, &xj) in m.as_slice().chunks_exact(rows).zip(x.as_slice()) {
        let s = alpha * xj;
        for (yi, mij) in ys.iter_mut().zip(col) {
            *yi += mij * s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd_system() {
        let a0 = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let x = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let mut b = &a0 * &x;
        let mut a = a0.clone();
        assert!(cholesky_solve_in_place(&mut a, &mut b));
        assert!((b - x).norm() < 1e-12);
    }

    #[test]
    fn gemv_matches_nalgebra() {
        let m = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, -4.0, 5.0, 0.5]);
        let x = DVector::from_vec(vec![0.3, -1.0, 2.0]);
        let y0 = DVector::from_vec(vec![7.0, f64::NAN]);
        let mut y = y0.clone();
        gemv(&mut y, 2.0, &m, &x, 0.0);
        assert!((&y - 2.0 * &m * &x).norm() < 1e-14);
        let mut z = DVector::from_vec(vec![1.0, 2.0]);
        gemv(&mut z, -1.0, &m, &x, 0.5);
        let want = DVector::from_vec(vec![0.5, 1.0]) - &m * &x;
        assert!((z - want).norm() < 1e-14);
    }

    #[test]
    fn lanes_solve_bit_for_bit_as_one_system_each() {
        let systems: [([f64; 9], [f64; 3]); 3] = [
            (
                [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0],
                [1.0, -2.0, 0.5],
            ),
            (
                [2.3, -0.7, 0.1, -0.7, 1.9, 0.4, 0.1, 0.4, 0.9],
                [0.3, 0.7, -1.1],
            ),
            (
                [1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ),
        ];
        let mut a: Vec<[f64; 3]> = (0..9).map(|k| systems.map(|s| s.0[k])).collect();
        let mut b: Vec<[f64; 3]> = (0..3).map(|k| systems.map(|s| s.1[k])).collect();
        let ok = cholesky_solve_lanes::<3, 3>(3, &mut a, &mut b);
        for (l, (a0, b0)) in systems.iter().enumerate() {
            let (mut a1, mut b1) = (*a0, *b0);
            assert_eq!(ok[l], cholesky_solve(3, &mut a1, &mut b1));
            if ok[l] {
                for k in 0..3 {
                    assert_eq!(b[k][l].to_bits(), b1[k].to_bits());
                }
            }
        }
        assert_eq!(ok, [true, true, false]);
        // the first two lanes alone: the same solutions, the third untouched
        let mut a2: Vec<[f64; 3]> = (0..9).map(|k| systems.map(|s| s.0[k])).collect();
        let mut b2: Vec<[f64; 3]> = (0..3).map(|k| systems.map(|s| s.1[k])).collect();
        let ok2 = cholesky_solve_lanes::<2, 3>(3, &mut a2, &mut b2);
        assert_eq!(ok2, [true, true, false]);
        for k in 0..3 {
            for l in 0..2 {
                assert_eq!(b2[k][l].to_bits(), b[k][l].to_bits());
            }
            assert_eq!(b2[k][2].to_bits(), systems[2].1[k].to_bits());
        }
    }

    #[test]
    fn cholesky_rejects_indefinite_and_nan() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let mut b = DVector::from_vec(vec![1.0, 1.0]);
        assert!(!cholesky_solve_in_place(&mut a, &mut b));
        let mut a = DMatrix::from_row_slice(2, 2, &[f64::NAN, 0.0, 0.0, 1.0]);
        assert!(!cholesky_solve_in_place(&mut a, &mut b));
    }
}

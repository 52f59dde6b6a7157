//! The eigenvalues, the symmetry rule and the positive-definiteness rule of
//! the tolerance policy.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

#[test]
fn eigenvalues_are_those_of_the_symmetric_part_ascending() {
    // symmetric part [[2, 1], [1, 2]]: eigenvalues 1 and 3
    let m = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 1.5, 2.0]);
    let e = symmetric_eigenvalues(&m).unwrap();
    assert_eq!(e.values().len(), 2);
    assert!((e.values()[0] - 1.0).abs() <= e.rounding_level());
    assert!((e.values()[1] - 3.0).abs() <= e.rounding_level());
    assert_eq!(e.min(), Some(e.values()[0]));
    assert_eq!(e.max(), Some(e.values()[1]));
}

#[test]
fn empty_and_non_square_matrices_do_not_panic() {
    let e = symmetric_eigenvalues(&DMatrix::zeros(0, 0)).unwrap();
    assert!(e.values().is_empty());
    assert_eq!((e.min(), e.max()), (None, None));
    assert_eq!(
        symmetric_eigenvalues(&DMatrix::zeros(2, 3)),
        Err(EigenError::NotSquare { rows: 2, cols: 3 })
    );
}

#[test]
fn non_finite_entries_are_an_error() {
    let mut m = DMatrix::<f64>::identity(3, 3);
    m[(1, 2)] = f64::NAN;
    assert_eq!(symmetric_eigenvalues(&m), Err(EigenError::NotFinite));
    m[(1, 2)] = f64::INFINITY;
    assert_eq!(symmetric_eigenvalues(&m), Err(EigenError::NotFinite));
}

#[test]
fn rounding_level_is_factor_n_eps_frobenius_norm() {
    let s = DMatrix::<f64>::identity(3, 3) * 2.0;
    let expected = ROUNDING_LEVEL_FACTOR * 3.0 * f64::EPSILON * (12.0f64).sqrt();
    assert_eq!(rounding_level(&s), expected);
    assert_eq!(
        symmetric_eigenvalues(&s).unwrap().rounding_level(),
        expected
    );
}

#[test]
fn positive_definite_means_smallest_eigenvalue_above_the_rounding_level() {
    let pd = |m: DMatrix<f64>| symmetric_eigenvalues(&m).unwrap().is_positive_definite();
    assert!(pd(DMatrix::identity(4, 4) * 6.0));
    assert!(pd(DMatrix::from_diagonal(&nalgebra::dvector![1.0, 1e-10])));
    assert!(!pd(DMatrix::from_diagonal(&nalgebra::dvector![
        1.0, -1e-10
    ])));
    // numerically singular: the smallest eigenvalue is below tau = 4 * 2 * eps
    assert!(!pd(DMatrix::from_diagonal(&nalgebra::dvector![1.0, 1e-20])));
    // singular, whatever sign rounding gives its zero eigenvalue
    assert!(!pd(DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0])));
    assert!(!pd(DMatrix::from_row_slice(
        3,
        3,
        &[0.1, 0.2, 0.3, 0.2, 0.4, 0.6, 0.3, 0.6, 0.9]
    )));
    assert!(!pd(DMatrix::zeros(0, 0)));
}

#[test]
fn symmetry_is_judged_relative_to_the_largest_entry_and_one() {
    let m = |x: f64, y: f64| DMatrix::from_row_slice(2, 2, &[1.0, x, y, 1.0]);
    assert!(is_symmetric(&m(0.3, 0.3)));
    assert!(is_symmetric(&m(0.3, 0.3 + 5e-13)));
    assert!(!is_symmetric(&m(0.3, 0.3 + 5e-12)));
    // entries of 1e6: the allowance scales with them
    assert!(is_symmetric(&(m(0.3, 0.3 + 5e-13) * 1e6)));
    assert!(!is_symmetric(&m(1.0, 2.0)));
    assert!(!is_symmetric(&DMatrix::<f64>::zeros(2, 3)));
}

/// Random symmetric test matrices of several kinds: uniform entries,
/// graded (entry (i, j) scaled by 10^-(i+j)), squared (small eigenvalues),
/// and rank one plus a small multiple of I (clustered eigenvalues).
fn test_matrix(seed: u64) -> DMatrix<f64> {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let n = 1 + (seed % 12) as usize;
    let b = DMatrix::from_fn(n, n, |_, _| r.gen_range(-1.0..1.0));
    let a = symmetric_part(&b);
    let a = match seed % 4 {
        1 => DMatrix::from_fn(n, n, |i, j| a[(i, j)] * 10f64.powi(-((i + j) as i32))),
        2 => &a * &a,
        3 => {
            let v = DMatrix::from_fn(n, 1, |_, _| r.gen_range(-1.0..1.0));
            &v * v.transpose() * 1e3 + DMatrix::identity(n, n) * 1e-3
        }
        _ => a,
    };
    symmetric_part(&a)
}

/// Two backward-stable algorithms (nalgebra's QR, the provider's cyclic
/// Jacobi) agree eigenvalue by eigenvalue within the rounding level, which
/// is what the policy claims of each.
#[test]
fn eigenvalues_agree_with_an_independent_algorithm_within_the_rounding_level() {
    let mut worst: f64 = 0.0;
    for seed in 0..400u64 {
        let s = test_matrix(seed);
        let e = symmetric_eigenvalues(&s).unwrap();
        let (jacobi, _) = syncc_lapack::jacobi::sym_eigen(s.clone(), false).unwrap();
        for (x, y) in e.values().iter().zip(&jacobi) {
            worst = worst.max((x - y).abs() / e.rounding_level());
        }
    }
    assert!(worst <= 1.0, "worst difference {worst} rounding levels");
}

// ---- verified positive definiteness (linalg/verified.rs) ----

/// `n x n` with ones on the diagonal and `off` elsewhere: its eigenvalues
/// are exactly `1 - off` (n - 1 times) and `1 + (n - 1) off`, and `1 - off`
/// is computed exactly (Sterbenz) for `off` in `[1/2, 1]`.
fn ones_with_off_diagonal(n: usize, off: f64) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 } else { off })
}

#[test]
fn a_clearly_positive_definite_matrix_is_proved_above_its_margin() {
    let m = DMatrix::<f64>::identity(4, 4) * 2.0;
    let v = verify_lower_bound(&m, 1.0, 0.0);
    assert!(v.proved, "{v:?}");
    assert!(v.rounding_bound > 0.0 && v.rounding_bound < 1e-14, "{v:?}");
    assert!(
        !verify_lower_bound(&m, 2.0, 0.0).proved,
        "lambda_min = bound is not > bound"
    );
}

#[test]
fn an_eigenvalue_within_rounding_of_the_margin_is_not_proved() {
    for n in [2, 3, 6, 12] {
        // the margin: exactly the smallest eigenvalue of the matrix with
        // off-diagonal `at` (1 - at is exact)
        let at = 1.0 - 1e-6;
        let margin = 1.0 - at;
        // the bound the test needs for these matrices (their diagonal is all ones)
        let rounding = verify_lower_bound(&DMatrix::<f64>::identity(n, n), 0.0, 0.0).rounding_bound;
        assert!(rounding > 0.0 && rounding < 1e-13, "{rounding}");
        // exact smallest eigenvalue above the margin by less than the bound
        let off = 1.0 - (margin + rounding / 2.0);
        let exact_min = 1.0 - off;
        assert!(exact_min > margin && exact_min - margin < rounding);
        let v = verify_lower_bound(&ones_with_off_diagonal(n, off), margin, 0.0);
        assert!(!v.proved, "n = {n}: proved what it cannot: {v:?}");
        // exactly at the margin: `> margin` is false
        assert!(!verify_lower_bound(&ones_with_off_diagonal(n, at), margin, 0.0).proved);
        // one unit in the last place below the margin: false, refused
        let below = at.next_up();
        assert!(1.0 - below < margin);
        assert!(!verify_lower_bound(&ones_with_off_diagonal(n, below), margin, 0.0).proved);
        // ten bounds above the margin: proved (the bound is not loose)
        let clear = ones_with_off_diagonal(n, 1.0 - (margin + 10.0 * rounding));
        assert!(verify_lower_bound(&clear, margin, 0.0).proved, "n = {n}");
    }
}

#[test]
fn the_naive_eigenvalue_rule_accepts_what_the_verified_test_refuses() {
    // lambda_min is exactly the margin: the computed eigenvalue meets the
    // margin (the old `>=` rule said "holds"), the proof of `> margin`
    // cannot be made
    let margin = 1e-6;
    let m = DMatrix::from_row_slice(2, 2, &[margin, 0.0, 0.0, 1.0]);
    let computed = symmetric_eigenvalues(&m).unwrap().min().unwrap();
    assert!(computed >= margin);
    assert!(!verify_lower_bound(&m, margin, 0.0).proved);
}

#[test]
fn a_perturbation_radius_is_subtracted() {
    let m = DMatrix::<f64>::identity(3, 3);
    assert!(verify_lower_bound(&m, 0.5, 0.49).proved);
    assert!(!verify_lower_bound(&m, 0.5, 0.5).proved);
}

#[test]
fn refused_inputs_are_not_proved() {
    let mut m = DMatrix::<f64>::identity(3, 3);
    assert!(!verify_lower_bound(&DMatrix::zeros(0, 0), 0.0, 0.0).proved);
    assert!(!verify_lower_bound(&DMatrix::zeros(2, 3), 0.0, 0.0).proved);
    assert!(!verify_lower_bound(&m, 0.0, f64::NAN).proved);
    m[(0, 2)] = f64::NAN;
    assert!(!verify_lower_bound(&m, 0.0, 0.0).proved);
    let huge = DMatrix::<f64>::identity(2, 2) * f64::MAX;
    assert!(
        !verify_lower_bound(&huge, 0.0, 0.0).proved,
        "an overflowing trace is refused, not a panic"
    );
    let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    assert!(!verify_lower_bound(&indefinite, 0.0, 0.0).proved);
    // a negative bound: lambda_min = -1 exactly
    assert!(verify_lower_bound(&indefinite, -1.0 - 1e-9, 0.0).proved);
    assert!(!verify_lower_bound(&indefinite, -1.0, 0.0).proved);
}

#[test]
fn every_proof_agrees_with_the_eigenvalues() {
    // 400 random symmetric matrices near the edge: whenever the test
    // proves lambda_min > bound, the computed eigenvalue is above bound
    // minus its rounding level (never a proof against the eigenvalues)
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    let mut proved = 0;
    for _ in 0..400 {
        let n = rng.gen_range(1..=10);
        let b = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
        let s = &b * b.transpose();
        let e = symmetric_eigenvalues(&s).unwrap();
        let lmin = e.min().unwrap();
        // a bound just around the smallest eigenvalue
        let bound = (lmin * (1.0 + rng.gen_range(-1e-9..1e-9))).max(0.0);
        let v = verify_lower_bound(&s, bound, 0.0);
        if v.proved {
            proved += 1;
            assert!(lmin > bound - e.rounding_level(), "{lmin} vs {bound}");
        }
        // half the smallest eigenvalue is proved when it is well above the
        // rounding bound
        if lmin > 1e-6 {
            assert!(verify_lower_bound(&s, lmin / 2.0, 0.0).proved, "{lmin}");
        }
    }
    assert!(proved > 0, "some edge cases are provable");
}

#[test]
fn fixed_order_proofs_are_bit_identical_to_the_general_path() {
    // orders 1 to 8 take the fixed-size copy of the test: on random
    // non-symmetric matrices with bounds around the smallest eigenvalue
    // (proved and refused alike), a radius or none, it gives the general
    // path's verdict and bound bit for bit
    let mut rng = ChaCha8Rng::seed_from_u64(0xf1ed);
    let (mut proved, mut refused) = (0, 0);
    for _ in 0..2000 {
        let n = rng.gen_range(1..=8);
        let b = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
        let m = &b * b.transpose() + DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1e-3..1e-3));
        let lmin = symmetric_eigenvalues(&m).unwrap().min().unwrap();
        let bound = match rng.gen_range(0..3) {
            0 => 0.0,
            1 => lmin * (1.0 + rng.gen_range(-1e-9..1e-9)),
            _ => lmin - rng.gen_range(0.0..1.0),
        };
        let radius = if rng.gen_bool(0.5) {
            0.0
        } else {
            rng.gen_range(0.0..1e-3)
        };
        let fixed = verify_lower_bound(&m, bound, radius);
        let general = verified::verify_general(m.as_slice(), n, bound, radius);
        assert_eq!(fixed.proved, general.proved, "n = {n}, bound {bound}");
        assert_eq!(
            fixed.rounding_bound.to_bits(),
            general.rounding_bound.to_bits(),
            "n = {n}, bound {bound}"
        );
        if fixed.proved {
            proved += 1;
        } else {
            refused += 1;
        }
    }
    assert!(
        proved > 100 && refused > 100,
        "{proved} proved, {refused} refused"
    );
}

/// The cases of the order-two shortcut's tests: `(m, what)` with `m`
/// column-major.
fn order_two_cases() -> Vec<([f64; 4], &'static str)> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x2b2);
    let mut cases = Vec::new();
    // symmetric matrices rotated from diag(big, big * k u), k around the
    // thresholds of both tests (about 5 and 8), at scales across the
    // shortcut's range and beyond, some made slightly non-symmetric
    for _ in 0..200_000 {
        let scale = 2f64.powi(rng.gen_range(-460..=460));
        let k = match rng.gen_range(0..4) {
            0 => rng.gen_range(0.0..16.0),
            1 => rng.gen_range(-2.0..2.0),
            2 => rng.gen_range(16.0..1e6),
            _ => rng.gen_range(1e6..1e16),
        };
        let (big, small) = (scale, scale * k * UNIT_ROUNDOFF);
        let angle: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let (s, c) = angle.sin_cos();
        let a = c * c * big + s * s * small;
        let b = c * s * (big - small);
        let d = s * s * big + c * c * small;
        let skew = if rng.gen_bool(0.3) {
            b * rng.gen_range(-1e-12..1e-12)
        } else {
            0.0
        };
        cases.push(([a, b + skew, b - skew, d], "rotated"));
    }
    // diagonal and axis-aligned ones, where a rotation's rounding does not
    // blur the eigenvalues
    for _ in 0..20_000 {
        let scale = 2f64.powi(rng.gen_range(-460..=460));
        let d = scale * rng.gen_range(0.0..16.0) * UNIT_ROUNDOFF;
        let off = if rng.gen_bool(0.5) {
            0.0
        } else {
            d * rng.gen_range(-1.0..1.0)
        };
        cases.push(([scale, off, off, d], "diagonal"));
        cases.push(([d, off, off, scale], "diagonal, small first"));
    }
    // entries at the edges of the floating-point range
    let specials = [
        0.0,
        -0.0,
        ETA,
        -ETA,
        f64::MIN_POSITIVE,
        1.0,
        -1.0,
        0.5,
        1e-300,
        1e300,
        f64::MAX,
        -f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        2f64.powi(400),
        2f64.powi(-400),
        2f64.powi(511),
        2f64.powi(-520),
    ];
    for &a in &specials {
        for &b in &specials {
            for &c in &specials {
                for &d in &[1.0, 2f64.powi(400), 2f64.powi(-400), 1e-300, 0.0, f64::MAX] {
                    cases.push(([a, b, c, d], "special"));
                    cases.push(([d, b, c, a], "special"));
                }
            }
        }
    }
    cases
}

#[test]
fn the_order_two_shortcut_proves_only_what_the_general_test_proves() {
    // the shortcut's `true` implies the general test's `proved` on every
    // case, near-singular, badly scaled, non-symmetric and non-finite ones
    // included; and proves_positive_definite is exactly the general `proved`
    let (mut shortcut, mut only_general, mut refused) = (0, 0, 0);
    for (entries, what) in order_two_cases() {
        let m = DMatrix::from_column_slice(2, 2, &entries);
        let general = verify_lower_bound(&m, 0.0, 0.0).proved;
        let fast = verified::order_two_proved(&entries);
        assert!(!fast || general, "{what}: {entries:?}");
        assert_eq!(proves_positive_definite(&m), general, "{what}: {entries:?}");
        match (fast, general) {
            (true, _) => shortcut += 1,
            (false, true) => only_general += 1,
            (false, false) => refused += 1,
        }
    }
    // all three outcomes occur: the cases reach the shortcut's threshold
    // and the general test's
    assert!(
        shortcut > 10_000 && only_general > 1_000 && refused > 10_000,
        "{shortcut} by the shortcut, {only_general} by the general test only, {refused} refused"
    );
}

#[test]
fn the_order_two_shortcut_decides_well_conditioned_matrices() {
    // an inertia-like matrix (condition number up to 1e12, entries of
    // ordinary size) never needs the general test
    let mut rng = ChaCha8Rng::seed_from_u64(0x1e12);
    for _ in 0..10_000 {
        let big = rng.gen_range(1e-3..1e3);
        let small = big * 10f64.powf(-rng.gen_range(0.0..12.0));
        let (s, c) = rng.gen_range(0.0..std::f64::consts::TAU).sin_cos();
        let b = c * s * (big - small);
        let entries = [
            c * c * big + s * s * small,
            b,
            b,
            s * s * big + c * c * small,
        ];
        assert!(verified::order_two_proved(&entries), "{entries:?}");
    }
}

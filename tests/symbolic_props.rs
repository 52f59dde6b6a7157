//! Property tests of the expression layer: simplification preserves value,
//! tape evaluation equals tree evaluation, derivatives match central finite
//! differences, interval enclosures contain sampled values, outward
//! rounding encloses the exact sum, product, square, square root and
//! reciprocal of
//! floating-point ends, and the polynomial canonical form preserves value.

use proptest::prelude::*;
use syncc::symbolic::{Env, ExprId, ExprPool, Interval, IntervalEnv, Tape, Var};

/// A reference expression tree, evaluated directly in f64 (no simplification).
#[derive(Clone, Debug)]
enum T {
    C(f64),
    P(u32),
    Q(u32),
    Dq(u32),
    Add(Box<T>, Box<T>),
    Sub(Box<T>, Box<T>),
    Mul(Box<T>, Box<T>),
    /// a / (b^2 + 1): never divides by zero
    Div(Box<T>, Box<T>),
    Neg(Box<T>),
    Powi(Box<T>, i32),
    Sin(Box<T>),
    Cos(Box<T>),
    /// sqrt(a^2 + 1)
    Sqrt(Box<T>),
}

fn leaf() -> impl Strategy<Value = T> {
    prop_oneof![
        prop_oneof![Just(0.0), Just(1.0), Just(-1.0), Just(2.0), -3.0..3.0f64].prop_map(T::C),
        (0u32..2).prop_map(T::P),
        (0u32..2).prop_map(T::Q),
        (0u32..1).prop_map(T::Dq),
    ]
}

fn tree() -> impl Strategy<Value = T> {
    leaf().prop_recursive(4, 24, 2, |inner| {
        let b = |x: T| Box::new(x);
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| T::Add(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| T::Sub(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| T::Mul(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| T::Div(b(x), b(y))),
            inner.clone().prop_map(move |x| T::Neg(b(x))),
            (inner.clone(), 0i32..4).prop_map(move |(x, n)| T::Powi(b(x), n)),
            inner.clone().prop_map(move |x| T::Sin(b(x))),
            inner.clone().prop_map(move |x| T::Cos(b(x))),
            inner.prop_map(move |x| T::Sqrt(b(x))),
        ]
    })
}

fn direct(t: &T, p: &[f64], q: &[f64], dq: &[f64]) -> f64 {
    let r = |x: &T| direct(x, p, q, dq);
    match t {
        T::C(c) => *c,
        T::P(i) => p[*i as usize],
        T::Q(i) => q[*i as usize],
        T::Dq(i) => dq[*i as usize],
        T::Add(a, b) => r(a) + r(b),
        T::Sub(a, b) => r(a) - r(b),
        T::Mul(a, b) => r(a) * r(b),
        T::Div(a, b) => r(a) / (r(b) * r(b) + 1.0),
        T::Neg(a) => -r(a),
        T::Powi(a, n) => r(a).powi(*n),
        T::Sin(a) => r(a).sin(),
        T::Cos(a) => r(a).cos(),
        T::Sqrt(a) => (r(a) * r(a) + 1.0).sqrt(),
    }
}

fn build(t: &T, pool: &mut ExprPool) -> ExprId {
    match t {
        T::C(c) => pool.constant(*c),
        T::P(i) => pool.param(*i),
        T::Q(i) => pool.q(*i),
        T::Dq(i) => pool.dq(*i),
        T::Add(a, b) => {
            let (x, y) = (build(a, pool), build(b, pool));
            pool.add(x, y)
        }
        T::Sub(a, b) => {
            let (x, y) = (build(a, pool), build(b, pool));
            pool.sub(x, y)
        }
        T::Mul(a, b) => {
            let (x, y) = (build(a, pool), build(b, pool));
            pool.mul(x, y)
        }
        T::Div(a, b) => {
            let (x, y) = (build(a, pool), build(b, pool));
            let y2 = pool.powi(y, 2);
            let one = pool.one();
            let den = pool.add(y2, one);
            pool.div(x, den)
        }
        T::Neg(a) => {
            let x = build(a, pool);
            pool.neg(x)
        }
        T::Powi(a, n) => {
            let x = build(a, pool);
            pool.powi(x, *n)
        }
        T::Sin(a) => {
            let x = build(a, pool);
            pool.sin(x)
        }
        T::Cos(a) => {
            let x = build(a, pool);
            pool.cos(x)
        }
        T::Sqrt(a) => {
            let x = build(a, pool);
            let x2 = pool.powi(x, 2);
            let one = pool.one();
            let s = pool.add(x2, one);
            pool.sqrt(s)
        }
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    if !a.is_finite() || !b.is_finite() {
        return a.is_nan() && b.is_nan() || a == b;
    }
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

fn point() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-2.0..2.0f64, 2),
        prop::collection::vec(-2.0..2.0f64, 2),
        prop::collection::vec(-2.0..2.0f64, 1),
    )
}

const INPUTS: [Var; 5] = [
    Var::Param(0),
    Var::Param(1),
    Var::Q(0),
    Var::Q(1),
    Var::Dq(0),
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn simplification_preserves_value(t in tree(), (p, q, dq) in point()) {
        let mut pool = ExprPool::new();
        let e = build(&t, &mut pool);
        let env = Env { params: &p, q: &q, dq: &dq, t: 0.0 };
        let v = pool.eval(e, &env).unwrap();
        let r = direct(&t, &p, &q, &dq);
        prop_assert!(close(v, r, 1e-9), "simplified {} = {v}, direct {r}", pool.display(e));
    }

    #[test]
    fn tape_lanes_equal_scalar_runs(
        ts in prop::collection::vec(tree(), 1..4),
        points in prop::collection::vec(point(), 4),
    ) {
        let mut pool = ExprPool::new();
        let outs: Vec<ExprId> = ts.iter().map(|t| build(t, &mut pool)).collect();
        let tape = Tape::compile(&pool, &outs, &INPUTS).unwrap();
        let inputs: Vec<[f64; 5]> = points
            .iter()
            .map(|(p, q, dq)| [p[0], p[1], q[0], q[1], dq[0]])
            .collect();
        let mut lanes: Vec<[f64; 4]> = tape.registers().iter().map(|&v| [v; 4]).collect();
        for (l, x) in inputs.iter().enumerate() {
            for (k, &v) in x.iter().enumerate() {
                lanes[k][l] = v;
            }
        }
        let mut first_two = lanes.clone();
        // a file shared with other runs: whatever it held, the inputs and
        // the constants (all of them in `constant_registers`) copied in
        // give the same values
        let mut shared = vec![[7.5; 4]; tape.register_file_len()];
        let constants = tape.constant_registers();
        shared[..5].copy_from_slice(&lanes[..5]);
        shared[constants.clone()].copy_from_slice(&lanes[constants]);
        tape.run_lanes_in(&mut lanes).unwrap();
        tape.run_lanes_in(&mut shared).unwrap();
        for &r in tape.output_registers() {
            for l in 0..4 {
                let (got, want) = (shared[r as usize][l], lanes[r as usize][l]);
                prop_assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "register {r}, lane {l} of the shared file: {got} against {want}"
                );
            }
        }
        // the first two lanes alone: the same values there, the others untouched
        let untouched = first_two.clone();
        tape.run_first_lanes_in::<2, 4>(&mut first_two).unwrap();
        for (r, (two, before)) in first_two.iter().zip(&untouched).enumerate() {
            for l in 0..4 {
                let (got, want) = if l < 2 { (two[l], lanes[r][l]) } else { (two[l], before[l]) };
                prop_assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "register {r}, lane {l} of two: {got} against {want}"
                );
            }
        }
        for (l, x) in inputs.iter().enumerate() {
            let mut regs = tape.registers();
            regs[..5].copy_from_slice(x);
            tape.run_in(&mut regs).unwrap();
            for &r in tape.output_registers() {
                let (lane, alone) = (lanes[r as usize][l], regs[r as usize]);
                // bit for bit (a NaN's payload aside)
                prop_assert!(
                    lane.to_bits() == alone.to_bits() || (lane.is_nan() && alone.is_nan()),
                    "lane {l}: {lane} against {alone}"
                );
            }
        }
    }

    #[test]
    fn tape_equals_tree(ts in prop::collection::vec(tree(), 1..4), (p, q, dq) in point()) {
        let mut pool = ExprPool::new();
        let outs: Vec<ExprId> = ts.iter().map(|t| build(t, &mut pool)).collect();
        let tape = Tape::compile(&pool, &outs, &INPUTS).unwrap();
        let mut scratch = tape.scratch();
        let mut y = vec![0.0; outs.len()];
        let x = [p[0], p[1], q[0], q[1], dq[0]];
        tape.eval(&x, &mut scratch, &mut y).unwrap();
        // twice, to catch state left in reused registers
        tape.eval(&x, &mut scratch, &mut y).unwrap();
        let env = Env { params: &p, q: &q, dq: &dq, t: 0.0 };
        for (k, &o) in outs.iter().enumerate() {
            let v = pool.eval(o, &env).unwrap();
            prop_assert!(close(y[k], v, 1e-12), "tape {} vs tree {v} for {}", y[k], pool.display(o));
        }
    }

    #[test]
    fn derivative_matches_finite_differences(t in tree(), (p, q, dq) in point(), which in 0usize..3) {
        let mut pool = ExprPool::new();
        let e = build(&t, &mut pool);
        let var = [Var::Q(0), Var::Param(1), Var::Dq(0)][which];
        let de = pool.diff(e, var);
        let h = 1e-5;
        let at = |delta: f64| {
            let (mut p2, mut q2, mut dq2) = (p.clone(), q.clone(), dq.clone());
            match var {
                Var::Q(0) => q2[0] += delta,
                Var::Param(1) => p2[1] += delta,
                _ => dq2[0] += delta,
            }
            direct(&t, &p2, &q2, &dq2)
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        let env = Env { params: &p, q: &q, dq: &dq, t: 0.0 };
        let d = pool.eval(de, &env).unwrap();
        let scale = 1.0 + at(0.0).abs() + d.abs();
        prop_assume!(fd.is_finite() && scale < 1e4);
        prop_assert!((d - fd).abs() <= 1e-4 * scale, "d/d{:?} {} = {d}, fd {fd}", var, pool.display(e));
    }

    #[test]
    fn interval_encloses_samples(
        t in tree(),
        c in prop::collection::vec(-1.5..1.5f64, 5),
        w in prop::collection::vec(0.0..1.0f64, 5),
        fr in prop::collection::vec(prop::collection::vec(0.0..=1.0f64, 5), 16),
    ) {
        let mut pool = ExprPool::new();
        let e = build(&t, &mut pool);
        let iv = |k: usize| Interval::new(c[k] - w[k], c[k] + w[k]);
        let env = IntervalEnv { params: vec![iv(0), iv(1)], q: vec![iv(2), iv(3)], dq: vec![iv(4)], t: Interval::point(0.0) };
        let r = pool.eval_interval(e, &env).unwrap();
        for f in &fr {
            let x: Vec<f64> = (0..5).map(|k| iv(k).lo + f[k] * (iv(k).hi - iv(k).lo)).collect();
            let v = direct(&t, &x[0..2], &x[2..4], &x[4..5]);
            // no directed rounding: allow a few ulps of slack
            let slack = 1e-12 * (1.0 + v.abs());
            prop_assert!(r.lo - slack <= v && v <= r.hi + slack, "{} = {v} outside [{}, {}]", pool.display(e), r.lo, r.hi);
        }
    }

    /// The sum and the product of two point intervals (and the square, the
    /// square root and the reciprocal of one) enclose the exact
    /// result of the two floating-point numbers (written `s + e` exactly by
    /// TwoSum, `p + e` by a fused multiply-add: both are identities), within
    /// one ulp, and stay points when the operation is exact.
    #[test]
    fn outward_rounding_encloses_exact_sums_and_products(
        a in -1e6..1e6f64, b in -1e6..1e6f64, scale in -40i32..40,
    ) {
        let (a, b) = (a * 2f64.powi(scale), b);
        let s = a + b;
        let bb = s - a;
        let sum_err = (a - (s - bb)) + (b - bb);
        let sum = Interval::point(a).plus(Interval::point(b));
        prop_assert!(encloses(sum, s, sum_err), "{a} + {b}: [{}, {}]", sum.lo, sum.hi);
        let p = a * b;
        let product_err = a.mul_add(b, -p);
        let product = Interval::point(a).times(Interval::point(b));
        prop_assert!(encloses(product, p, product_err), "{a} * {b}: [{}, {}]", product.lo, product.hi);
        let square = Interval::point(a).powi(2).unwrap();
        prop_assert!(encloses(square, a * a, a.mul_add(a, -(a * a))), "{a}^2: [{}, {}]", square.lo, square.hi);
        let r = a.abs().sqrt();
        let root = Interval::point(a.abs()).sqrt().unwrap();
        // r^2 - |a| = r^2_exact - |a|; its sign is the side of the exact root
        let root_err = -r.mul_add(r, -a.abs());
        prop_assert!(encloses(root, r, root_err), "sqrt {}: [{}, {}]", a.abs(), root.lo, root.hi);
        prop_assume!(b != 0.0);
        let q = 1.0 / b;
        // 1/b - q = -(q b - 1) / b
        let reciprocal_err = -q.mul_add(b, -1.0) * b.signum();
        let reciprocal = Interval::point(1.0).checked_div(Interval::point(b)).unwrap();
        prop_assert!(encloses(reciprocal, q, reciprocal_err), "1/{b}: [{}, {}]", reciprocal.lo, reciprocal.hi);
    }

    #[test]
    fn polynomial_canonical_form_preserves_value(t in tree(), (p, q, dq) in point()) {
        let mut pool = ExprPool::new();
        let e = build(&t, &mut pool);
        let s = pool.simplify(e, 0.0).unwrap();
        let env = Env { params: &p, q: &q, dq: &dq, t: 0.0 };
        let (a, b) = (pool.eval(e, &env).unwrap(), pool.eval(s, &env).unwrap());
        prop_assert!(close(a, b, 1e-9), "{} = {a} but canonical {} = {b}", pool.display(e), pool.display(s));
    }
}

/// `iv` contains the exact value `v + err` (`v` the rounded result, `err` the
/// sign-carrying error), is a point exactly when `err = 0`, and is at most
/// one ulp wide.
fn encloses(iv: Interval, v: f64, err: f64) -> bool {
    let contains = match err.partial_cmp(&0.0) {
        Some(std::cmp::Ordering::Greater) => iv.lo <= v && iv.hi > v,
        Some(std::cmp::Ordering::Less) => iv.lo < v && iv.hi >= v,
        _ => iv.lo == v && iv.hi == v,
    };
    contains && iv.hi <= iv.lo.next_up()
}

//! Property tests of the polytope construction on random inertia-like
//! expressions: the multi-affine (lifted) form reproduces D exactly at real
//! points, real points map into the atom box, and the vertex matrices bound
//! `v' D v` from below (the multi-affine minimum argument).

use proptest::prelude::*;
use syncc::polytope::{build_polytope, ParamRange, PolytopeOptions, UncertaintyBox};
use syncc::symbolic::{Env, ExprId, ExprPool, Interval, SymMatrix};

#[derive(Clone, Debug)]
enum T {
    C(f64),
    P(u32),
    CosQ(u32, i32),
    SinQ(u32, i32),
    Add(Box<T>, Box<T>),
    Mul(Box<T>, Box<T>),
    Sq(Box<T>),
    /// sqrt(p^2 + 1): an opaque atom
    Root(u32),
}

fn tree() -> impl Strategy<Value = T> {
    let leaf = prop_oneof![
        (-2.0..2.0f64).prop_map(T::C),
        (0u32..3).prop_map(T::P),
        ((0u32..2), (-2i32..3)).prop_map(|(k, n)| T::CosQ(k, n)),
        ((0u32..2), (-2i32..3)).prop_map(|(k, n)| T::SinQ(k, n)),
        (0u32..3).prop_map(T::Root),
    ];
    leaf.prop_recursive(3, 16, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Add(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Mul(Box::new(a), Box::new(b))),
            inner.prop_map(|a| T::Sq(Box::new(a))),
        ]
    })
}

fn build(t: &T, pool: &mut ExprPool) -> ExprId {
    match t {
        T::C(c) => pool.constant(*c),
        T::P(i) => pool.param(*i),
        T::CosQ(k, n) | T::SinQ(k, n) => {
            // angle n q_k + q_{1-k}
            let q = pool.q(*k);
            let other = pool.q(1 - *k);
            let c = pool.constant(*n as f64);
            let nq = pool.mul(c, q);
            let ang = pool.add(nq, other);
            if matches!(t, T::CosQ(..)) {
                pool.cos(ang)
            } else {
                pool.sin(ang)
            }
        }
        T::Add(a, b) => {
            let (x, y) = (build(a, pool), build(b, pool));
            pool.add(x, y)
        }
        T::Mul(a, b) => {
            let (x, y) = (build(a, pool), build(b, pool));
            pool.mul(x, y)
        }
        T::Sq(a) => {
            let x = build(a, pool);
            pool.powi(x, 2)
        }
        T::Root(i) => {
            let p = pool.param(*i);
            let p2 = pool.powi(p, 2);
            let one = pool.one();
            let s = pool.add(p2, one);
            pool.sqrt(s)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn lifted_form_is_exact_and_vertices_bound_the_quadratic_form(
        ts in prop::collection::vec(tree(), 3),
        lim in prop::option::of((-3.0..3.0f64, 0.0..2.0f64)),
        pts in prop::collection::vec((prop::collection::vec(0.0..=1.0f64, 3), prop::collection::vec(-4.0..4.0f64, 2)), 12),
        v in prop::collection::vec(-1.0..1.0f64, 2),
    ) {
        let mut pool = ExprPool::new();
        let e: Vec<ExprId> = ts.iter().map(|t| build(t, &mut pool)).collect();
        // symmetric 2x2 D
        let d = SymMatrix::from_rows(vec![vec![e[0], e[1]], vec![e[1], e[2]]]).unwrap();
        let ranges = [Interval::new(-1.0, 0.5), Interval::new(0.2, 0.7), Interval::new(1.0, 1.0)];
        let limit = lim.map(|(c, w)| Interval::new(c - w, c + w));
        let ub = UncertaintyBox {
            params: vec![
                ParamRange::Uncertain(ranges[0]),
                ParamRange::Uncertain(ranges[1]),
                ParamRange::Certain(1.0),
            ],
            joint_limits: vec![limit, None],
        };
        let p = match build_polytope(&pool, &d, &ub, &PolytopeOptions { vertex_limit: 4096, ..PolytopeOptions::default() }) {
            Ok(p) => p,
            Err(_) => return Ok(()), // too many vertices for a random draw: not under test here
        };
        let vmin = p
            .vertices
            .iter()
            .map(|x| {
                let m = &x.matrix;
                v[0] * v[0] * m[(0, 0)] + v[0] * v[1] * (m[(0, 1)] + m[(1, 0)]) + v[1] * v[1] * m[(1, 1)]
            })
            .fold(f64::INFINITY, f64::min);
        for (f, q) in &pts {
            let params: Vec<f64> = (0..3).map(|k| ranges[k].lo + f[k] * ranges[k].width()).collect();
            let mut q = q.clone();
            if let Some(l) = limit {
                q[0] = l.lo + (q[0] + 4.0) / 8.0 * l.width();
            }
            let vals = p.atom_values_at(&pool, &params, &q).unwrap();
            for (a, x) in p.atoms.iter().zip(&vals) {
                let slack = 1e-12 * (1.0 + x.abs());
                prop_assert!(a.range.lo - slack <= *x && *x <= a.range.hi + slack, "{} = {x} outside {:?}", a.name, a.range);
            }
            let env = Env { params: &params, q: &q, dq: &[], t: 0.0 };
            let real = d.eval(&pool, &env).unwrap();
            let lifted = p.matrix_at(&vals);
            let scale = 1.0 + real.abs().max();
            prop_assert!((&real - &lifted).abs().max() <= 1e-9 * scale, "{real} vs {lifted}");
            let qf = v[0] * v[0] * real[(0, 0)] + 2.0 * v[0] * v[1] * real[(0, 1)] + v[1] * v[1] * real[(1, 1)];
            prop_assert!(qf >= vmin - 1e-9 * scale, "v'Dv = {qf} below the vertex minimum {vmin}");
        }
    }
}

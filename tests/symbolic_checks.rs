//! Model checks on the reference models (planar2 from docs/paper.md §6, a 3-link
//! Lagrangian rod arm) and on deliberately broken models, with snapshots of
//! the structured results.

#[path = "support/symbolic_arms.rs"]
mod symbolic_arms;

use symbolic_arms::{planar2, planar_rod_arm};
use syncc::polytope::{
    build_polytope, check_positive_definite, ParamRange, PdCheck, PdOptions, PolytopeOptions,
    UncertaintyBox,
};
use syncc::symbolic::{
    check_skew_symmetry, check_symmetric, christoffel_coriolis, gravity_from_potential,
    CheckOptions, Env, Evidence, ExprPool, Interval, SampleBox, SharedPrograms, SkewCheck,
    SymMatrix, SymmetryCheck, Tape, Var,
};

/// Arm 1 of the paper: m in [10, 12], l in [0.4, 0.5], lc = 0.3, g = 9.8.
fn paper_box() -> Vec<Interval> {
    vec![
        Interval::new(10.0, 12.0),
        Interval::new(10.0, 12.0),
        Interval::new(0.4, 0.5),
        Interval::new(0.4, 0.5),
        Interval::point(0.3),
        Interval::point(0.3),
        Interval::point(9.8),
    ]
}

/// The positive-definiteness check of `a` over `ub`, at the vertices of its
/// vertex set.
fn pd_check(pool: &ExprPool, a: &SymMatrix, ub: &UncertaintyBox) -> PdCheck {
    let poly = build_polytope(pool, a, ub, &PolytopeOptions::default()).unwrap();
    check_positive_definite(pool, a, ub, &poly, &PdOptions::default()).unwrap()
}

fn paper_ubox() -> UncertaintyBox {
    UncertaintyBox {
        params: paper_box()
            .into_iter()
            .map(|iv| {
                if iv.width() > 0.0 {
                    ParamRange::Uncertain(iv)
                } else {
                    ParamRange::Certain(iv.lo)
                }
            })
            .collect(),
        joint_limits: vec![None, None],
    }
}

#[test]
fn planar2_passes_all_checks() {
    let mut pool = ExprPool::new();
    let m = planar2(&mut pool).unwrap();
    let sb = SampleBox::with_params(paper_box(), 2);
    let o = CheckOptions::default();
    assert_eq!(
        check_symmetric(&mut pool, &m.a, &sb, &o).unwrap(),
        SymmetryCheck::Symmetric {
            evidence: Evidence::Symbolic
        }
    );
    assert_eq!(
        check_skew_symmetry(&mut pool, &m.a, &m.b, &sb, &o).unwrap(),
        SkewCheck::Holds {
            evidence: Evidence::Symbolic
        }
    );
    let pd = pd_check(&pool, &m.a, &paper_ubox());
    assert!(
        matches!(pd, PdCheck::PositiveDefinite { vertices: 64, .. }),
        "{pd:?}"
    );
}

#[test]
fn auto_coriolis_reproduces_the_paper_b_and_satisfies_skew_symmetry() {
    let mut pool = ExprPool::new();
    let m = planar2(&mut pool).unwrap();
    let b = christoffel_coriolis(&mut pool, &m.a, 2).unwrap();
    for (x, y) in b.entries().iter().zip(m.b.entries()) {
        assert!(
            pool.poly_equal(*x, *y, 1e-12).unwrap(),
            "{} vs {}",
            pool.display(*x),
            pool.display(*y)
        );
    }
    let sb = SampleBox::with_params(paper_box(), 2);
    assert_eq!(
        check_skew_symmetry(&mut pool, &m.a, &b, &sb, &CheckOptions::default()).unwrap(),
        SkewCheck::Holds {
            evidence: Evidence::Symbolic
        }
    );
}

#[test]
fn gravity_from_potential_matches_the_paper_c() {
    // P = (m1 lc1 + m2 l1) g sin q1 + m2 lc2 g sin(q1 + q2): dP/dq = C of docs/paper.md §6
    let mut pool = ExprPool::new();
    let m = planar2(&mut pool).unwrap();
    let [m1, m2, l1, _l2, lc1, lc2, g] =
        ["m1", "m2", "l1", "l2", "lc1", "lc2", "g"].map(|n| pool.param_named(n));
    let q1 = pool.q(0);
    let q2 = pool.q(1);
    let s1 = pool.sin(q1);
    let q12 = pool.add(q1, q2);
    let s12 = pool.sin(q12);
    let a = pool.mul(m1, lc1);
    let b = pool.mul(m2, l1);
    let ab = pool.add(a, b);
    let t1 = pool.product([ab, g, s1]);
    let t2 = pool.product([m2, lc2, g, s12]);
    let p = pool.add(t1, t2);
    let c = gravity_from_potential(&mut pool, p, 2);
    for (x, y) in c.iter().zip(&m.c) {
        assert!(pool.poly_equal(*x, *y, 1e-12).unwrap());
    }
}

#[test]
fn planar3_lagrangian_passes_all_checks() {
    let mut pool = ExprPool::new();
    let m = planar_rod_arm(&mut pool, 3).unwrap();
    // m1..m3, l1..l3, lc1..lc3, g
    let mut params = vec![Interval::new(1.0, 2.0); 3];
    params.extend(vec![Interval::new(0.3, 0.5); 3]);
    params.extend(vec![Interval::new(0.15, 0.25); 3]);
    params.push(Interval::point(9.8));
    let sb = SampleBox::with_params(params.clone(), 3);
    let o = CheckOptions::default();
    assert_eq!(
        check_symmetric(&mut pool, &m.a, &sb, &o).unwrap(),
        SymmetryCheck::Symmetric {
            evidence: Evidence::Symbolic
        }
    );
    assert_eq!(
        check_skew_symmetry(&mut pool, &m.a, &m.b, &sb, &o).unwrap(),
        SkewCheck::Holds {
            evidence: Evidence::Symbolic
        }
    );
    // the Lagrangian inertia no longer depends on q1 (canonical form)
    for &e in m.a.entries() {
        assert!(!pool.depends_on(e, Var::Q(0)), "{}", pool.display(e));
    }
    // PD over a box small enough to enumerate: masses uncertain, lengths fixed
    let mut ub = UncertaintyBox::default();
    for (k, iv) in params.iter().enumerate() {
        ub.params.push(if k < 3 {
            ParamRange::Uncertain(*iv)
        } else {
            ParamRange::Certain(iv.mid())
        });
    }
    // Without joint limits: cos(q2 + q3) is rewritten as cos q2 cos q3 -
    // sin q2 sin q3 and each (cos q_k, sin q_k) ranges over a polygon around
    // the unit circle, so the box corner cos q2 = cos q3 = cos(q2 + q3) = -1
    // (no real configuration) is not in the set and the proof goes through.
    ub.joint_limits = vec![None; 3];
    let pd = pd_check(&pool, &m.a, &ub);
    assert!(matches!(pd, PdCheck::PositiveDefinite { .. }), "{pd:?}");
    // With joint limits the atom ranges shrink and the proof goes through.
    let lim = Interval::new(0.55, 0.65);
    ub.joint_limits = vec![None, Some(lim), Some(lim)];
    let pd = pd_check(&pool, &m.a, &ub);
    assert!(matches!(pd, PdCheck::PositiveDefinite { .. }), "{pd:?}");
    // the 2-link special case of the Lagrangian arm equals the paper's closed form
    let mut pool2 = ExprPool::new();
    let lag = planar_rod_arm(&mut pool2, 2).unwrap();
    let paper = planar2(&mut pool2).unwrap();
    let vals = [11.0, 11.5, 0.45, 0.48, 0.3, 0.3, 9.8]; // planar2 order: m1 m2 l1 l2 lc1 lc2 g
    let idx = |n: &str| pool2.param_index(n).unwrap() as usize;
    let mut p = vec![0.0; pool2.n_named_params()];
    for (n, v) in ["m1", "m2", "l1", "l2", "lc1", "lc2", "g"].iter().zip(vals) {
        p[idx(n)] = v;
    }
    let env = Env {
        params: &p,
        q: &[0.7, -1.3],
        dq: &[0.4, -2.0],
        t: 0.0,
    };
    let d = lag.a.eval(&pool2, &env).unwrap() - paper.a.eval(&pool2, &env).unwrap();
    assert!(d.norm() < 1e-12, "{d}");
    let db = lag.b.eval(&pool2, &env).unwrap() - paper.b.eval(&pool2, &env).unwrap();
    // Christoffel B and the paper's B agree as matrices (both are valid; here equal)
    assert!(db.norm() < 1e-12, "{db}");
    let mut dc = 0.0;
    for (x, y) in lag.c.iter().zip(&paper.c) {
        dc += (pool2.eval(*x, &env).unwrap() - pool2.eval(*y, &env).unwrap()).abs();
    }
    // the Lagrangian arm measures angles from the x axis with gravity along -y, as the paper
    assert!(dc < 1e-12, "{dc}");
}

#[test]
fn asymmetric_inertia_is_reported_with_the_entry() {
    let mut pool = ExprPool::new();
    let m = planar2(&mut pool).unwrap();
    // A21 loses the rod inertia I2
    let mut a = m.a.clone();
    let m2 = pool.param_named("m2");
    let lc2 = pool.param_named("lc2");
    let l1 = pool.param_named("l1");
    let q2 = pool.q(1);
    let c2 = pool.cos(q2);
    let lc2sq = pool.powi(lc2, 2);
    let t = pool.product([l1, lc2, c2]);
    let inner = pool.add(lc2sq, t);
    let bad = pool.mul(m2, inner);
    a.set(1, 0, bad).unwrap();
    let sb = SampleBox::with_params(paper_box(), 2);
    let r = check_symmetric(&mut pool, &a, &sb, &CheckOptions::default()).unwrap();
    assert!(matches!(
        r,
        SymmetryCheck::Asymmetric { row: 0, col: 1, .. }
    ));
    insta::assert_json_snapshot!("asymmetric_inertia", r);
}

#[test]
fn wrong_coriolis_sign_is_reported_with_the_entry() {
    let mut pool = ExprPool::new();
    let m = planar2(&mut pool).unwrap();
    let mut b = m.b.clone();
    let b21 = b.get(1, 0).unwrap();
    let flipped = pool.neg(b21);
    b.set(1, 0, flipped).unwrap();
    let sb = SampleBox::with_params(paper_box(), 2);
    let r = check_skew_symmetry(&mut pool, &m.a, &b, &sb, &CheckOptions::default()).unwrap();
    assert!(
        matches!(r, SkewCheck::Fails { row: 0, col: 1, .. }),
        "{r:?}"
    );
    insta::assert_json_snapshot!("wrong_coriolis_sign", r);
}

#[test]
fn skew_check_falls_back_to_sampling_outside_the_canonical_form() {
    // A = [[p]] (constant), B = [[sqrt(dq1^2) - |dq1|]] written via sqrt(x^2) and
    // sqrt(x^2): the identity sqrt(x^2) = sqrt(x^2) is trivial, but sqrt(x^4) -
    // sqrt(x^2)^2 is not in the canonical form; sampling shows it holds.
    let mut pool = ExprPool::new();
    let p = pool.param(0);
    let a = SymMatrix::from_rows(vec![vec![p]]).unwrap();
    let dq = pool.dq(0);
    let x4 = pool.powi(dq, 4);
    let r4 = pool.sqrt(x4);
    let x2 = pool.powi(dq, 2);
    let r2 = pool.sqrt(x2);
    let r22 = pool.powi(r2, 2);
    let zero_in_disguise = pool.sub(r4, r22);
    let b = SymMatrix::from_rows(vec![vec![zero_in_disguise]]).unwrap();
    let sb = SampleBox::with_params(vec![Interval::new(1.0, 2.0)], 1);
    let r = check_skew_symmetry(&mut pool, &a, &b, &sb, &CheckOptions::default()).unwrap();
    match r {
        SkewCheck::Holds {
            evidence:
                Evidence::Numeric {
                    unproved,
                    points,
                    max_rel_residual,
                },
        } => {
            assert_eq!(unproved, vec![(0, 0)]);
            assert_eq!(points, 2000);
            assert!(max_rel_residual <= 1e-9);
        }
        other => panic!("expected a numeric pass, found {other:?}"),
    }
}

#[test]
fn inertia_not_pd_on_part_of_the_box_gives_a_concrete_counterexample() {
    // A = [[m1, m1 cos q2], [m1 cos q2, p]]: det = m1 (p - m1 cos^2 q2) < 0 once m1 cos^2 q2 > p
    let mut pool = ExprPool::new();
    let m1 = pool.param_named("m1");
    let p = pool.param_named("p");
    let q2 = pool.q(1);
    let c2 = pool.cos(q2);
    let off = pool.mul(m1, c2);
    let a = SymMatrix::from_rows(vec![vec![m1, off], vec![off, p]]).unwrap();
    let ub = UncertaintyBox {
        params: vec![
            ParamRange::Certain(1.0),
            ParamRange::Uncertain(Interval::new(0.5, 2.0)),
        ],
        joint_limits: vec![None, None],
    };
    let r = pd_check(&pool, &a, &ub);
    let PdCheck::NotPositiveDefinite {
        point,
        min_eigenvalue,
        ..
    } = &r
    else {
        panic!("expected a counterexample, found {r:?}");
    };
    assert!(*min_eigenvalue <= 0.0);
    // the counterexample is real: evaluate A there
    let env = Env {
        params: &point.params,
        q: &point.q,
        dq: &[],
        t: 0.0,
    };
    let m = a.eval(&pool, &env).unwrap();
    assert!(m.determinant() <= 0.0);
    insta::assert_json_snapshot!("inertia_not_pd", r);
}

#[test]
fn pd_check_is_inconclusive_when_only_the_lifting_fails() {
    // D = l^2 - 0.85 l + c on l in [0.4, 0.5]; its minimum is c - 0.180625 at
    // l = 0.425. The polygon around (l, l^2) has the vertices (0.4, 0.16),
    // (0.425, 0.18), (0.475, 0.225), (0.5, 0.25) (chord and tangents at 0.4,
    // 0.45, 0.5); at (0.425, 0.18) it lies 6.25e-4 below the parabola, where
    // D is c - 0.18125.
    let quadratic = |c: f64| {
        let mut pool = ExprPool::new();
        let l = pool.param_named("l");
        let l2 = pool.powi(l, 2);
        let k = pool.constant(-0.85);
        let kl = pool.mul(k, l);
        let c = pool.constant(c);
        let d = pool.sum([l2, kl, c]);
        let a = SymMatrix::from_rows(vec![vec![d]]).unwrap();
        (pool, a)
    };
    let ub = UncertaintyBox {
        params: vec![ParamRange::Uncertain(Interval::new(0.4, 0.5))],
        joint_limits: vec![],
    };
    // c = 0.182 (real minimum 1.4e-3): proved (vertex minimum 7.5e-4), though
    // the box with [l^2] independent of l has the corner (l = 0.5,
    // [l^2] = 0.16) at -0.083
    let (pool, a) = quadratic(0.182);
    let r = pd_check(&pool, &a, &ub);
    match r {
        PdCheck::PositiveDefinite {
            min_vertex_eigenvalue,
            ..
        } => assert!((min_vertex_eigenvalue - 7.5e-4).abs() < 1e-9, "{r:?}"),
        _ => panic!("expected a proof, found {r:?}"),
    }
    // c = 0.181 (real minimum 3.75e-4): the vertex (0.425, 0.18) gives
    // -2.5e-4 and no real point is a counterexample: inconclusive
    let (pool, a) = quadratic(0.181);
    let r = pd_check(&pool, &a, &ub);
    assert!(matches!(r, PdCheck::Inconclusive { .. }), "{r:?}");
    insta::assert_json_snapshot!("pd_inconclusive_lifting", r);
}

#[test]
fn tape_of_planar2_matches_tree_and_folds_bound_parameters() {
    let mut pool = ExprPool::new();
    let m = planar2(&mut pool).unwrap();
    let mut outs: Vec<_> = m.a.entries().to_vec();
    outs.extend(m.b.entries());
    outs.extend(&m.c);
    let vals = [11.0, 11.0, 0.45, 0.45, 0.3, 0.3, 9.8];
    let bound: Vec<_> = outs
        .iter()
        .map(|&e| pool.bind_params(e, &vals.map(Some)))
        .collect();
    let inputs = [Var::Q(0), Var::Q(1), Var::Dq(0), Var::Dq(1)];
    let tape = Tape::compile(&pool, &bound, &inputs).unwrap();
    let mut scratch = tape.scratch();
    let mut y = vec![0.0; bound.len()];
    let x = [0.3, -0.8, 1.5, -0.2];
    tape.eval(&x, &mut scratch, &mut y).unwrap();
    let env = Env {
        params: &vals,
        q: &x[0..2],
        dq: &x[2..4],
        t: 0.0,
    };
    for (k, &o) in outs.iter().enumerate() {
        let v = pool.eval(o, &env).unwrap();
        assert!((v - y[k]).abs() <= 1e-12 * (1.0 + v.abs()));
    }
    // shared subterms computed once: few instructions, one sin_cos for q2
    let sincos = tape
        .instructions()
        .iter()
        .filter(|i| matches!(i, syncc::symbolic::Instr::SinCos(..)))
        .count();
    assert_eq!(sincos, 1);
    assert!(tape.n_instructions() <= 30, "{}", tape.n_instructions());
    // shape errors are errors, not panics
    assert!(tape.eval(&x[..3], &mut scratch, &mut y).is_err());
    let missing = Tape::compile(&pool, &outs, &inputs);
    assert!(missing.is_err());
}

/// `(a b) c x` and `a (b c) x` bound to values for which the two routes to
/// the folded coefficient round to the same bits (a = 11: 1.485 both
/// ways) and to values for which they do not (a = 7.5: 1.0125 and
/// 1.0125000000000002) compile to one program: the folded constants stay
/// apart by the node they were folded from, so the program's structure
/// does not depend on the coincidence, and each output keeps the bits of
/// its tree.
#[test]
fn folds_that_round_alike_by_two_routes_leave_the_program_unchanged() {
    let mut pool = ExprPool::new();
    let (a, b, c) = (
        pool.param_named("a"),
        pool.param_named("b"),
        pool.param_named("c"),
    );
    let q = pool.q(0);
    let x = pool.sin(q);
    let ab = pool.mul(a, b);
    let ab_c = pool.mul(ab, c);
    let bc = pool.mul(b, c);
    let a_bc = pool.mul(a, bc);
    let outs = [pool.mul(ab_c, x), pool.mul(a_bc, x)];
    assert_ne!(outs[0], outs[1]);
    let coincide = [11.0, 0.45, 0.3];
    let differ = [7.5, 0.45, 0.3];
    assert_eq!((11.0 * 0.45) * 0.3, 11.0 * (0.45 * 0.3));
    assert_ne!((7.5 * 0.45) * 0.3, 7.5 * (0.45 * 0.3));
    let mut programs = SharedPrograms::default();
    let tapes: Vec<Tape> = [coincide, differ]
        .iter()
        .map(|vals| {
            let mut pool = pool.clone();
            let bound = pool.bind_params_many(&outs, &vals.map(Some));
            let mut tape = Tape::compile(&pool, &bound, &[Var::Q(0)]).unwrap();
            programs.share(&mut tape);
            let mut scratch = tape.scratch();
            let mut y = [0.0; 2];
            let q0 = 0.7;
            tape.eval(&[q0], &mut scratch, &mut y).unwrap();
            let env = Env {
                params: vals,
                q: &[q0],
                dq: &[],
                t: 0.0,
            };
            for (k, &o) in outs.iter().enumerate() {
                assert_eq!(y[k].to_bits(), pool.eval(o, &env).unwrap().to_bits());
            }
            tape
        })
        .collect();
    assert_eq!(programs.len(), 1);
    assert!(tapes[0].shares_program_with(&tapes[1]));
}

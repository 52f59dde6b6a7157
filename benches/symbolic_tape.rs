//! Tape evaluation of planar2's A, B, C for one state against a hand-written
//! Rust planar2 (docs/paper.md §6). Run: `cargo bench --bench symbolic_tape`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use syncc::symbolic::models::planar2;
use syncc::symbolic::{ExprId, ExprPool, Tape, Var};

/// Hand-written planar2 (eq. 26, rod inertias I = m l^2 / 12).
#[derive(Clone, Copy)]
struct Planar2 {
    m1: f64,
    m2: f64,
    l1: f64,
    l2: f64,
    lc1: f64,
    lc2: f64,
    g: f64,
}

impl Planar2 {
    #[inline(never)]
    fn abc(&self, q: &[f64; 2], dq: &[f64; 2], out: &mut [f64; 10]) {
        let Planar2 {
            m1,
            m2,
            l1,
            l2,
            lc1,
            lc2,
            g,
        } = *self;
        let i1 = m1 * l1 * l1 / 12.0;
        let i2 = m2 * l2 * l2 / 12.0;
        let (s2, c2) = q[1].sin_cos();
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        let a22 = i2 + m2 * lc2 * lc2;
        let a12 = a22 + m2 * l1 * lc2 * c2;
        let a11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let h = m2 * l1 * lc2 * s2;
        let g2 = m2 * lc2 * g * c12;
        out[0] = a11;
        out[1] = a12;
        out[2] = a12;
        out[3] = a22;
        out[4] = -h * dq[1];
        out[5] = -h * (dq[0] + dq[1]);
        out[6] = h * dq[0];
        out[7] = 0.0;
        out[8] = (m1 * lc1 + m2 * l1) * g * c1 + g2;
        out[9] = g2;
    }
}

fn outputs(pool: &mut ExprPool) -> Vec<ExprId> {
    let m = planar2(pool).expect("planar2 builds");
    let mut outs: Vec<ExprId> = m.a.entries().to_vec();
    outs.extend(m.b.entries());
    outs.extend(&m.c);
    outs
}

fn bench(c: &mut Criterion) {
    let vals = [11.0, 11.0, 0.45, 0.45, 0.3, 0.3, 9.8];
    let hand = Planar2 {
        m1: vals[0],
        m2: vals[1],
        l1: vals[2],
        l2: vals[3],
        lc1: vals[4],
        lc2: vals[5],
        g: vals[6],
    };
    let q = [0.3, -0.8];
    let dq = [1.5, -0.2];

    let mut pool = ExprPool::new();
    let outs = outputs(&mut pool);
    // (a) parameters folded as constants (what the simulator does for the true plant)
    let bound: Vec<ExprId> = outs
        .iter()
        .map(|&e| pool.bind_params(e, &vals.map(Some)))
        .collect();
    let state = [Var::Q(0), Var::Q(1), Var::Dq(0), Var::Dq(1)];
    let tape_bound = Tape::compile(&pool, &bound, &state).expect("compiles");
    // (b) parameters as runtime inputs (like the hand-written struct fields)
    let mut all: Vec<Var> = (0..7).map(Var::Param).collect();
    all.extend(state);
    let tape_params = Tape::compile(&pool, &outs, &all).expect("compiles");
    eprintln!(
        "tape (params folded): {} instructions, {} registers; tape (params as inputs): {} instructions, {} registers",
        tape_bound.n_instructions(),
        tape_bound.n_registers(),
        tape_params.n_instructions(),
        tape_params.n_registers()
    );

    // sanity: all three agree
    let mut h = [0.0; 10];
    hand.abc(&q, &dq, &mut h);
    let mut sb = tape_bound.scratch();
    let mut yb = vec![0.0; 10];
    let x = [q[0], q[1], dq[0], dq[1]];
    tape_bound.eval(&x, &mut sb, &mut yb).expect("eval");
    let mut sp = tape_params.scratch();
    let mut yp = vec![0.0; 10];
    let mut xp: Vec<f64> = vals.to_vec();
    xp.extend(x);
    tape_params.eval(&xp, &mut sp, &mut yp).expect("eval");
    for k in 0..10 {
        assert!((h[k] - yb[k]).abs() < 1e-12 && (h[k] - yp[k]).abs() < 1e-12);
    }

    let mut group = c.benchmark_group("planar2_abc");
    group.bench_function("hand_written", |b| {
        let mut out = [0.0; 10];
        b.iter(|| {
            hand.abc(black_box(&q), black_box(&dq), &mut out);
            black_box(&out);
        })
    });
    group.bench_function("tape_params_folded", |b| {
        let mut out = vec![0.0; 10];
        b.iter(|| {
            tape_bound
                .eval(black_box(&x), &mut sb, &mut out)
                .expect("eval");
            black_box(&out);
        })
    });
    group.bench_function("tape_params_inputs", |b| {
        let mut out = vec![0.0; 10];
        b.iter(|| {
            tape_params
                .eval(black_box(&xp), &mut sp, &mut out)
                .expect("eval");
            black_box(&out);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

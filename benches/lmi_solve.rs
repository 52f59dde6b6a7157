//! LMI build + Clarabel solve + own certificate for the paper's arms.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DMatrix;
use syncc::lmi::solve::{solve_standard, solve_standard_with, SmallBlocks};
use syncc::lmi::{
    build_stage1, certify_stage, solve_all, solve_robot, standard_form, Gamma2, Objective,
    RobotLmiInput, SolveOptions, VertexInput,
};

fn inertia(m1: f64, m2: f64, l1: f64, l2: f64, c2: f64) -> DMatrix<f64> {
    let lc = 0.3;
    let i1 = m1 * l1 * l1 / 12.0;
    let i2 = m2 * l2 * l2 / 12.0;
    let a11 = i1 + i2 + m1 * lc * lc + m2 * (l1 * l1 + lc * lc + 2.0 * l1 * lc * c2);
    let a12 = i2 + m2 * (lc * lc + l1 * lc * c2);
    let a22 = i2 + m2 * lc * lc;
    DMatrix::from_row_slice(2, 2, &[a11, a12, a12, a22])
}

fn arm(name: &str, m: [f64; 2]) -> RobotLmiInput {
    let (l, c) = ([0.4, 0.5], [-1.0, 1.0]);
    let vertices = (0..32usize)
        .map(|idx| {
            let bit = |k: usize| (idx >> (4 - k)) & 1;
            let (m1, m2, l1, l2, c2) = (m[bit(0)], m[bit(1)], l[bit(2)], l[bit(3)], c[bit(4)]);
            VertexInput {
                index: idx,
                atom_values: vec![],
                d: inertia(m1, m2, l1, l2, c2),
            }
        })
        .collect();
    let i = DMatrix::<f64>::identity(2, 2);
    RobotLmiInput::new(
        name,
        0.75,
        &i * 6.0,
        &i * 3.0,
        &i * 3.0,
        &i * 3.0,
        2,
        vertices,
    )
}

fn bench(c: &mut Criterion) {
    let a1 = arm("arm1", [10.0, 12.0]);
    // The parts of one stage-1 solve: build, Clarabel, certificate.
    let g2 = a1.gamma * a1.gamma;
    c.bench_function("lmi_part_build_stage1", |b| {
        b.iter(|| build_stage1(&a1, Gamma2::Fixed(g2), true))
    });
    if let Ok(stage) = build_stage1(&a1, Gamma2::Fixed(g2), true) {
        let form = standard_form(&stage);
        c.bench_function("lmi_part_clarabel_stage1", |b| {
            b.iter(|| solve_standard(&form, false))
        });
        // the 2x2 instances of (20) as PSD cones instead of second-order cones
        c.bench_function("lmi_part_clarabel_stage1_psd_2x2", |b| {
            b.iter(|| solve_standard_with(&form, false, SmallBlocks::Triangle))
        });
        if let Ok(raw) = solve_standard(&form, false) {
            c.bench_function("lmi_part_certify_stage1", |b| {
                b.iter(|| certify_stage(&stage, &raw.x))
            });
        }
    }
    c.bench_function("lmi_solve_one_arm_feasible", |b| {
        b.iter(|| solve_robot(&a1, SolveOptions::default()))
    });
    let mut g = a1.clone();
    g.objective = Objective::MinGamma;
    c.bench_function("lmi_solve_one_arm_min_gamma", |b| {
        b.iter(|| solve_robot(&g, SolveOptions::default()))
    });
    let mut s = a1.clone();
    s.objective = Objective::MaxSyncGain;
    c.bench_function("lmi_solve_one_arm_max_sync_gain", |b| {
        b.iter(|| solve_robot(&s, SolveOptions::default()))
    });
    let arms = vec![a1, arm("arm2", [7.0, 9.0]), arm("arm3", [7.0, 8.5])];
    c.bench_function("lmi_solve_all_three_arms", |b| {
        b.iter(|| solve_all(&arms, SolveOptions::default()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

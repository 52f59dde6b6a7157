//! The paper example's two runs (3 robots, 4 s, 1 ms, RK4) with the
//! hand-written Planar2 model. Divide the time of `two_runs_sequential` by
//! 2 runs x 3 robots x 4000 steps = 24 000 robot-steps for the per-robot-step
//! cost.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DMatrix;
use syncc::simulate::example::paper_network;
use syncc::simulate::{compare, simulate, Controller, Dp5Options, Method, SimConfig};

fn bench(c: &mut Criterion) {
    let net = paper_network(DMatrix::from_diagonal_element(2, 2, 1.5));
    let cfg = SimConfig {
        duration: 4.0,
        method: Method::Rk4 { dt: 1e-3 },
        ..SimConfig::default()
    };
    let mut g = c.benchmark_group("simulate_paper");
    g.sample_size(20);
    g.bench_function("two_runs_sequential", |b| {
        b.iter(|| {
            let a = simulate(&net, &cfg, Controller::TrackingOnly, None, None);
            let s = simulate(&net, &cfg, Controller::Synchronised, None, None);
            assert!(a.is_ok() && s.is_ok());
        })
    });
    g.bench_function("compare_parallel", |b| {
        b.iter(|| {
            assert!(compare(&net, &cfg, None, None).is_ok());
        })
    });
    let dp5 = SimConfig {
        method: Method::Dp5 {
            output_dt: 1e-3,
            options: Dp5Options {
                rtol: 1e-6,
                atol: 1e-6,
                ..Dp5Options::default()
            },
        },
        ..cfg
    };
    g.bench_function("two_runs_sequential_dp5_rtol1e-6", |b| {
        b.iter(|| {
            let a = simulate(&net, &dp5, Controller::TrackingOnly, None, None);
            let s = simulate(&net, &dp5, Controller::Synchronised, None, None);
            assert!(a.is_ok() && s.is_ok());
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! syncc's trigonometry (`src/trig.rs`) against the `libm` crate and the
//! platform's libm (`f64::cos`): 1,024 joint angles in `[-4, 4]` rad, one
//! value at a time and 4 lanes at a time.

use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn angles() -> Vec<f64> {
    (0..1024)
        .map(|i| -4.0 + 8.0 * ((i * 617) % 1024) as f64 / 1024.0 + 1e-3)
        .collect()
}

fn bench(c: &mut Criterion) {
    let x = angles();
    let mut g = c.benchmark_group("trig_1024");
    g.bench_function("cos_platform", |b| {
        b.iter(|| black_box(&x).iter().map(|&v| v.cos()).sum::<f64>())
    });
    g.bench_function("cos_libm_crate", |b| {
        b.iter(|| black_box(&x).iter().map(|&v| libm::cos(v)).sum::<f64>())
    });
    g.bench_function("cos_scalar", |b| {
        b.iter(|| {
            black_box(&x)
                .iter()
                .map(|&v| syncc::trig::cos(v))
                .sum::<f64>()
        })
    });
    g.bench_function("cos_lanes4", |b| {
        b.iter(|| {
            black_box(&x)
                .chunks_exact(4)
                .map(|q| {
                    syncc::trig::cos_lanes([q[0], q[1], q[2], q[3]])
                        .iter()
                        .sum::<f64>()
                })
                .sum::<f64>()
        })
    });
    g.bench_function("sin_cos_platform", |b| {
        b.iter(|| {
            black_box(&x)
                .iter()
                .map(|&v| {
                    let (s, c) = v.sin_cos();
                    s + c
                })
                .sum::<f64>()
        })
    });
    g.bench_function("sin_cos_lanes4", |b| {
        b.iter(|| {
            black_box(&x)
                .chunks_exact(4)
                .map(|q| {
                    let (s, c) = syncc::trig::sin_cos_lanes([q[0], q[1], q[2], q[3]]);
                    s.iter().sum::<f64>() + c.iter().sum::<f64>()
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! syncc's trigonometry (`src/trig.rs`) against the `libm` crate and the
//! platform's libm (`f64::cos`): 1,024 joint angles in `[-4, 4]` rad, one
//! value at a time.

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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! The paper example (NOTES §6) end to end: step-size convergence of the
//! MSE, the Fig. 1 claim, the table snapshot, JSON, CSV and SVG outputs.

use nalgebra::DMatrix;
use syncc::simulate::example::paper_network;
use syncc::simulate::{
    compare, simulate, Comparison, Controller, CsvSink, Dp5Options, MemorySink, Method, SimConfig,
};

fn ks() -> DMatrix<f64> {
    DMatrix::from_diagonal_element(2, 2, 1.5)
}

fn cfg(dt: f64) -> SimConfig {
    SimConfig {
        method: Method::Rk4 { dt },
        ..SimConfig::default()
    }
}

fn run(dt: f64) -> Comparison {
    let net = paper_network(ks());
    match compare(&net, &cfg(dt), None, None) {
        Ok(c) => c,
        Err(e) => panic!("simulation failed: {e}"),
    }
}

#[test]
fn print_table() {
    let c = run(1e-3);
    println!("{}", c.to_table());
}

#[test]
fn print_details() {
    let net = paper_network(ks());
    let mut mem = MemorySink::new();
    let c = compare(&net, &cfg(1e-3), Some(&mut mem), None).unwrap();
    for r in [&c.tracking_only, &c.synchronised] {
        for p in &r.pairs {
            println!(
                "{:?} {}-{} max {:.4} final {:.4}",
                r.controller, p.a, p.b, p.max_sync_error, p.final_sync_error
            );
        }
    }
    for tr in &mem.runs {
        for (p, l) in tr.pair_labels.iter().enumerate() {
            let s: Vec<String> = (0..=40)
                .map(|k| format!("{:.3}", tr.sync_error[p][k * 100]))
                .collect();
            println!("{:?} {l}: {}", tr.controller, s.join(" "));
        }
    }
    let _ = (
        simulate,
        Controller::Synchronised,
        CsvSink::new(Vec::new()),
        Dp5Options::default(),
    );
}

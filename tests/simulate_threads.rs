//! The simulation's results do not depend on the number of threads: the
//! 120-arm ring of `examples/fleet-ring.sync` (above
//! `PARALLEL_MIN_ROBOTS`, so its closed loop is evaluated in parallel)
//! simulated in rayon pools of 1, 2 and 3 threads gives the same bytes of
//! `Comparison` JSON (both loops, every pair and robot metric), and the same
//! trajectory CSV; and a 512-arm ring, whose blocks (the unit of parallel
//! work, within which lanes form) hold 128, 64 and 42 robots on 1, 2 and 3
//! threads, gives the same bytes too.

use nalgebra::DMatrix;
use syncc::simulate::{compare, CsvSink, Network, SimConfig, PARALLEL_MIN_ROBOTS};

/// The fleet-ring example's network with `members` arms (the example has
/// 120) and a fixed synchronising gain.
fn fleet_ring(members: usize) -> Network {
    let source = include_str!("../examples/fleet-ring.sync");
    assert!(source.contains("fleet arm[120]"));
    let source = source.replace("fleet arm[120]", &format!("fleet arm[{members}]"));
    let (_, checked) = syncc::check::check_text(
        "fleet-ring.sync",
        &source,
        &syncc::source::MemoryFiles::default(),
    );
    let scenario = match checked.map(|c| c.scenario) {
        Ok(Some(s)) => s,
        _ => panic!("the fleet-ring example does not check"),
    };
    let prepared =
        match syncc::pipeline::prepare(scenario, &syncc::polytope::PolytopeOptions::default()) {
            Ok(p) => p,
            Err(e) => panic!("{e:?}"),
        };
    let ks = vec![DMatrix::from_diagonal_element(2, 2, 1.5); prepared.scenario.robots.len()];
    match syncc::models::network(&prepared.scenario, &prepared.symbolic, &ks) {
        Ok(n) => n,
        Err(e) => panic!("{e:?}"),
    }
}

/// Both loops in a pool of `threads` threads: the comparison's JSON, and the
/// CSV of every 5th sample when `csv` (the sequential path with a sink).
fn run(net: &Network, cfg: &SimConfig, threads: usize, csv: bool) -> (String, Vec<u8>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    pool.install(|| {
        let mut bytes = Vec::new();
        let comparison = if csv {
            let mut sink = CsvSink::new(&mut bytes);
            compare(net, cfg, Some(&mut sink), None)
        } else {
            compare(net, cfg, None, None)
        };
        let comparison = comparison.expect("the ring simulates");
        (
            serde_json::to_string(&comparison).expect("serialises"),
            bytes,
        )
    })
}

#[test]
fn results_are_identical_for_any_thread_count() {
    let net = fleet_ring(120);
    assert!(net.robots.len() >= PARALLEL_MIN_ROBOTS);
    let cfg = SimConfig {
        duration: 0.05,
        every: 5,
        ..SimConfig::default()
    };
    let (one, one_csv) = run(&net, &cfg, 1, true);
    assert!(one.contains("\"mse\"") && one_csv.len() > 10_000 && one.contains("arm[119]"));
    for threads in [2, 3] {
        let (many, many_csv) = run(&net, &cfg, threads, true);
        assert!(many == one, "{threads} threads: the metrics differ");
        assert!(many_csv == one_csv, "{threads} threads: the CSV differs");
        let (parallel_runs, _) = run(&net, &cfg, threads, false);
        assert!(
            parallel_runs == one,
            "{threads} threads, loops in parallel: the metrics differ"
        );
    }
}

#[test]
fn results_are_identical_for_any_block_size() {
    let net = fleet_ring(512);
    let cfg = SimConfig {
        duration: 0.02,
        every: 5,
        ..SimConfig::default()
    };
    let (one, _) = run(&net, &cfg, 1, false);
    assert!(one.contains("\"mse\"") && one.contains("arm[511]"));
    for threads in [2, 3] {
        let (many, _) = run(&net, &cfg, threads, false);
        assert!(many == one, "{threads} threads: the metrics differ");
    }
}

//! `report.json` rendered in two parts (`Report::json_frame` while the
//! simulation runs, `JsonFrame::complete` after it) is byte for byte
//! `Report::to_json` of the whole report.

use syncc::check::check_text;
use syncc::pipeline;
use syncc::polytope::PolytopeOptions;
use syncc::report::Report;
use syncc::source::MemoryFiles;

/// The whole report of `text` (checked, solved and simulated in memory) and
/// the report of the same run before its simulation.
fn reports(name: &str, text: &str) -> (Report, Report<()>) {
    let (_, checked) = check_text(name, text, &MemoryFiles::default());
    let scenario = match checked {
        Ok(c) => c
            .scenario
            .unwrap_or_else(|| panic!("{name} has no scenario")),
        Err(e) => panic!("{name} does not check: {e:?}"),
    };
    let prepared = pipeline::prepare(scenario, &PolytopeOptions::default())
        .unwrap_or_else(|e| panic!("{name} does not prepare: {e:?}"));
    let solutions = pipeline::solve(&prepared);
    let gains = pipeline::gains_or_zero(&prepared, &solutions);
    let config = pipeline::sim_config(&prepared.scenario.simulation, 10);
    let comparison = pipeline::simulate(&prepared, &gains, &config, None, None)
        .unwrap_or_else(|e| panic!("{name} does not simulate: {e:?}"));
    let before = Report::new(&prepared, name, &solutions, (), 10);
    let whole = Report::new(&prepared, name, &solutions, comparison, 10);
    (whole, before)
}

#[test]
fn the_frame_completed_is_the_whole_report_json() {
    for (name, text) in [
        ("paper.sync", include_str!("../examples/paper.sync")),
        ("ring6.sync", include_str!("../examples/ring6.sync")),
    ] {
        let (whole, before) = reports(name, text);
        let frame = before
            .json_frame()
            .unwrap_or_else(|| panic!("{name}: no frame"));
        let json = frame.complete(&whole.simulation);
        assert!(json == whole.to_json(), "{name}: the two renderings differ");
        assert_eq!(before.with_simulation(whole.simulation.clone()), whole);
    }
}

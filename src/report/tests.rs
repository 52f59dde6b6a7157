//! Unit tests of the report's renderers (the whole report of every example
//! is snapshotted in `tests/report_snapshots.rs`).

use super::*;

#[test]
fn ordinals_read_as_english() {
    let words: Vec<String> = [1, 2, 3, 4, 10, 11, 12, 13, 21, 22, 101, 111]
        .into_iter()
        .map(markdown::ordinal)
        .collect();
    assert_eq!(
        words,
        [
            "1st", "2nd", "3rd", "4th", "10th", "11th", "12th", "13th", "21st", "22nd", "101st",
            "111th"
        ]
    );
}

fn solution_with(lmis: Vec<lmi::LmiCheck>) -> RobotSolution {
    RobotSolution {
        name: "arm".to_owned(),
        degree: 1,
        status: lmi::Status::Violated,
        uncertainty: lmi::UncertaintyReport {
            method: "vertices".to_owned(),
            blocks: 4,
            reason: "vertex matrices given".to_owned(),
            cells: 1,
            cell_budget: 1,
        },
        h: None,
        ks: None,
        gamma: 0.75,
        objective: lmi::Objective::Feasible,
        margin: 1e-6,
        h_source: lmi::Source::Synthesised,
        ks_source: lmi::Source::Synthesised,
        sync_gain: None,
        iterations: 0,
        runs: Vec::new(),
        lmis,
        infeasibility: None,
        conservatism: None,
    }
}

/// A made-up outcome of the verified test.
fn syncc_proof(proved: bool) -> crate::linalg::Verification {
    crate::linalg::Verification {
        proved,
        rounding_bound: 1e-15,
    }
}

#[test]
fn a_family_reports_its_tightest_instance_and_failures() {
    use lmi::{Equation, LmiCheck, Sense};
    let check = |eq, vertex, sense, extreme: f64| {
        // the proof of a real certificate decides `holds`; here it is made up
        let proved = match sense {
            Sense::Le => extreme < -1e-6,
            Sense::Ge => extreme > 1e-6,
        };
        let proof = syncc_proof(proved);
        LmiCheck::new(eq, vertex, 1, sense, 2, extreme, 1e-6, proof)
    };
    let solution = solution_with(vec![
        check(Equation::E18, None, Sense::Le, -0.5),
        check(Equation::E20, Some(0), Sense::Ge, 3.0),
        check(Equation::E20, Some(1), Sense::Ge, -0.25),
        check(Equation::E20, Some(2), Sense::Ge, 0.5),
        check(Equation::E20, Some(3), Sense::Ge, -0.25),
    ]);
    let families = summary::families(&solution, None);
    let shape: Vec<(Equation, usize, usize, Option<usize>)> = families
        .iter()
        .map(|f| (f.eq, f.count, f.held, f.worst.vertex))
        .collect();
    assert_eq!(
        shape,
        [(Equation::E18, 1, 1, None), (Equation::E20, 4, 2, Some(1))],
        "the first of two equally tight vertices is the one shown"
    );
    assert!((families[1].slack - (-0.25 - 1e-6)).abs() < 1e-15);
    assert!((families[0].slack - (0.5 - 1e-6)).abs() < 1e-15);
    let text = summary::summary_text(&solution, None);
    assert!(
        text.contains("(20)   2 of 4   hold, 2 FAIL; tightest vertex 1"),
        "{text}"
    );
    assert!(text.contains("verdict: 3 of 5 instances hold"), "{text}");
    assert!(
        !text.contains("vertex 3  "),
        "no per-instance lines: {text}"
    );
}

//! The Clarabel encoding of the PSD blocks of order 1 and 2 (a nonnegative
//! row, a rotated second-order cone; `src/lmi/solve.rs`) against the plain
//! PSD encoding of the same programs: the same status, the same point and
//! objective to within the solver's tolerance, the same certificate, and
//! the same dual weights of the blocks of an infeasible stage.

#[path = "lmi_common.rs"]
mod common;

use nalgebra::DMatrix;
use syncc::check::check_text;
use syncc::lmi::solve::{solve_standard_with, RawSolution, RawStatus, SmallBlocks};
use syncc::lmi::*;
use syncc::pipeline;
use syncc::polytope::PolytopeOptions;
use syncc::source::MemoryFiles;

/// Largest difference of the objectives, relative to the larger (at least
/// 1): Clarabel stops at a relative gap of 1e-8 (5e-5 when it reports
/// `AlmostSolved`), so the two encodings' objectives agree to that.
const OBJECTIVE_TOLERANCE: f64 = 1e-6;

/// Largest difference of the points, relative to the larger point's
/// largest entry (at least 1). The objectives are flat in some directions
/// (H's off-diagonal, the split of the slack between H's diagonal entries):
/// there only the tie-break term `1e-5 |x|^2 / 2` picks the point, so the
/// solver's gap tolerance leaves it determined to about 1e-4 (measured:
/// at most 4e-4 apart on the programs here, 1.1e-3 on the H of the
/// 1,000-arm ring, where the objectives agree to 3e-8).
const POINT_TOLERANCE: f64 = 2e-3;

/// Both encodings of `stage`: (reduced, triangle).
fn both(stage: &StageProgram) -> (RawSolution, RawSolution) {
    let form = standard_form(stage);
    let solve = |small| solve_standard_with(&form, false, small).expect("solve");
    (solve(SmallBlocks::Reduced), solve(SmallBlocks::Triangle))
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The two solves agree: status, point, objective and, for a max-slack
/// program (whose optimum is interior), the certificate. (A min-gamma
/// optimum is on the boundary of (18), where a verdict is decided by
/// rounding: the solve backs gamma off before it certifies.)
fn assert_same_solution(what: &str, stage: &StageProgram) -> (RawSolution, RawSolution) {
    let (reduced, triangle) = both(stage);
    let solved =
        |raw: &RawSolution| matches!(raw.status, RawStatus::Solved | RawStatus::AlmostSolved);
    assert!(
        solved(&reduced) && solved(&triangle),
        "{what}: {:?} {:?}",
        reduced.status,
        triangle.status
    );
    assert_eq!(reduced.x.len(), triangle.x.len(), "{what}");
    let scale = inf_norm(&reduced.x).max(inf_norm(&triangle.x)).max(1.0);
    let dx: Vec<f64> = reduced
        .x
        .iter()
        .zip(&triangle.x)
        .map(|(a, b)| a - b)
        .collect();
    assert!(
        inf_norm(&dx) <= POINT_TOLERANCE * scale,
        "{what}: points differ by {:e} (scale {scale})",
        inf_norm(&dx)
    );
    let dobj = (reduced.objective - triangle.objective).abs();
    let objective_scale = reduced
        .objective
        .abs()
        .max(triangle.objective.abs())
        .max(1.0);
    assert!(
        dobj <= OBJECTIVE_TOLERANCE * objective_scale,
        "{what}: objectives {} and {}",
        reduced.objective,
        triangle.objective
    );
    let verdicts = |raw: &RawSolution| -> Vec<bool> {
        certify_stage(stage, &raw.x)
            .expect("certify")
            .iter()
            .map(|c| c.holds)
            .collect()
    };
    if matches!(stage.goal, StageGoal::MaxSlack { .. }) {
        assert_eq!(verdicts(&reduced), verdicts(&triangle), "{what}");
        assert!(verdicts(&reduced).iter().all(|&holds| holds), "{what}");
    }
    (reduced, triangle)
}

/// The blocks' shares of the dual weight (`block_weights` over their sum).
fn shares(raw: &RawSolution) -> Vec<f64> {
    let total: f64 = raw.block_weights.iter().map(|w| w.max(0.0)).sum();
    raw.block_weights
        .iter()
        .map(|w| w.max(0.0) / total)
        .collect()
}

/// Stage 1 and, from its H, stage 2 of `input` in both encodings.
fn assert_both_stages(name: &str, input: &RobotLmiInput) {
    let one = stage1_program(input).expect("stage 1");
    let (raw, _) = assert_same_solution(&format!("{name} stage 1"), &one);
    let mut h = DMatrix::zeros(input.n, input.n);
    for (u, v) in one.unknowns.iter().zip(&raw.x) {
        match u.kind {
            UnknownKind::H(i, j) => {
                h[(i, j)] = *v;
                h[(j, i)] = *v;
            }
            UnknownKind::HScalar => h.fill_diagonal(*v),
            _ => {}
        }
    }
    for gain in [GainBound::Absent, GainBound::Unknown] {
        let two = build_stage2_in(input, &h, gain, true, E19Form::Small).expect("stage 2");
        assert_same_solution(&format!("{name} stage 2 {gain:?}"), &two);
    }
}

#[test]
fn the_paper_arms_solve_alike_in_both_encodings() {
    for arm in common::paper_arms() {
        assert_both_stages(&arm.name, &arm);
        let g = arm.gamma * arm.gamma;
        let min_gamma = build_stage1(&arm, Gamma2::Unknown, false).expect("build");
        assert_same_solution(&format!("{} min gamma", arm.name), &min_gamma);
        let fixed = build_stage1(&arm, Gamma2::Fixed(g), true).expect("build");
        assert_same_solution(&format!("{} slack", arm.name), &fixed);
    }
}

#[test]
fn a_ring_arm_solves_alike_in_both_encodings() {
    let path = "tests/scenarios/ring-1000.sync";
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    // the first three arms of the ring are enough: cut the fleet to them
    let text = text.replace("fleet arm[1000]", "fleet arm[3]");
    let (_, checked) = check_text("ring-3.sync", &text, &MemoryFiles::default());
    let scenario = checked
        .ok()
        .and_then(|c| c.scenario)
        .unwrap_or_else(|| panic!("{path} does not check"));
    let prepared =
        pipeline::prepare(scenario, &PolytopeOptions::default()).expect("prepare the ring");
    for input in &prepared.inputs {
        let one = stage1_program(input).expect("stage 1");
        // (18) of order 6 and the vertex instances of (20), all of order 2
        assert!(one.lmis.iter().skip(1).all(|l| l.size() == 2));
        assert!(one.lmis.len() > 32, "{}", one.lmis.len());
        assert_both_stages(&input.name, input);
    }
}

#[test]
fn an_infeasible_stage_has_the_same_block_weights_in_both_encodings() {
    let mut tiny_gamma = common::paper_arms().remove(0);
    tiny_gamma.gamma = 0.01;
    let mut indefinite = common::paper_arms().remove(2);
    indefinite.vertices[5].d = -&indefinite.vertices[5].d;
    for (what, arm) in [
        ("tiny gamma", tiny_gamma),
        ("indefinite vertex 5", indefinite),
    ] {
        let g = arm.gamma * arm.gamma;
        let stage = build_stage1(&arm, Gamma2::Fixed(g), true).expect("build");
        let (reduced, triangle) = both(&stage);
        assert_eq!(reduced.status, triangle.status, "{what}");
        let (a, b) = (shares(&reduced), shares(&triangle));
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-6, "{what}: shares differ by {worst:e}");
    }
}

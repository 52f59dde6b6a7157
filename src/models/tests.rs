//! The stdlib models pass the model checks, the checks catch broken
//! models, and the compiled reference has exact derivatives.

use super::*;
use crate::check::check_text;
use crate::source::MemoryFiles;
use std::collections::HashSet;

fn paper() -> ir::Scenario {
    let (_, result) = check_text(
        "paper.sync",
        include_str!("../../examples/paper.sync"),
        &MemoryFiles::default(),
    );
    match result {
        Ok(checked) => checked.scenario.expect("the example has a scenario"),
        Err(e) => panic!("paper example does not check: {e:?}"),
    }
}

#[test]
fn stdlib_models_pass_the_model_checks_for_the_examples() {
    let scenario = paper();
    let sym = SymbolicModel::lower(&scenario.models[0]).expect("planar2 lowers");
    for robot in &scenario.robots {
        assert_eq!(check_skew_symmetry(&sym, &scenario.models[0], robot), None);
        let polytope = robot_polytope(
            &sym,
            &scenario.models[0],
            robot,
            &PolytopeOptions::default(),
        )
        .expect("vertices");
        assert_eq!(check_robot(&sym, &scenario.models[0], robot, &polytope), []);
    }
}

#[test]
fn wrong_coriolis_sign_breaks_skew_symmetry() {
    let source = include_str!("../../examples/paper.sync").replace(
        "use std::planar2::Planar2",
        &include_str!("../../stdlib/planar2.sync")
            .replace("[h * q1',  0 kg m^2/s]", "[-h * q1', 0 kg m^2/s]"),
    );
    let (_, result) = check_text("paper.sync", &source, &MemoryFiles::default());
    let scenario = result.ok().and_then(|c| c.scenario).expect("checks");
    let sym = SymbolicModel::lower(&scenario.models[0]).expect("lowers");
    let problem = check_skew_symmetry(&sym, &scenario.models[0], &scenario.robots[0]);
    assert!(
        matches!(problem, Some(ModelError::SkewSymmetry { i: 1, j: 2, .. })),
        "{problem:?}"
    );
}

#[test]
fn reference_derivatives_are_exact() {
    let scenario = paper();
    let r = CompiledReference::new(&scenario.reference).expect("compiles");
    let (mut x, mut dx, mut ddx) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let t = 0.3;
    r.eval(t, &mut x, &mut dx, &mut ddx);
    let w = 2.0 * std::f64::consts::PI;
    let amp = 40f64.to_radians();
    assert!((x[0] - amp * (w * t).sin()).abs() < 1e-12);
    assert!((dx[0] - amp * w * (w * t).cos()).abs() < 1e-12);
    assert!((ddx[0] + amp * w * w * (w * t).sin()).abs() < 1e-10);
}

/// The arms of the paper have other masses, so other constants, but one
/// program (whether two routes to a folded product round to the same bits,
/// as they do for some of the masses and not for others, does not change
/// it): shared, each tape evaluates to the bits of its own compiled alone;
/// the network's pairs are such tapes, and the output table gives A and B
/// column-major, as the symbolic dynamics.
#[test]
fn pair_tapes_share_one_program_and_keep_their_values() {
    let scenario = paper();
    let model = &scenario.models[0];
    let sym = SymbolicModel::lower(model).expect("planar2 lowers");
    let compile = |robot: &ir::Robot| {
        sym.compile_pair(
            &param_values(robot, true),
            &param_values(robot, false),
            model,
        )
        .expect("compiles")
    };
    let mut shared: Vec<CompiledPair> = scenario.robots.iter().map(compile).collect();
    let mut programs = SharedPrograms::default();
    for pair in &mut shared {
        programs.share(&mut pair.tape);
    }
    // the three arms compile to one program, so they run in one lane class
    assert_eq!(programs.len(), 1);
    assert!(shared
        .iter()
        .all(|pair| pair.tape.shares_program_with(&shared[0].tape)));
    let lane_classes: HashSet<Option<usize>> = shared
        .iter()
        .map(simulate::ManipulatorPair::lane_class)
        .collect();
    assert_eq!(lane_classes.len(), 1);
    let (q, dq) = ([0.7, -0.4], [1.3, 2.1]);
    let eval = |p: &dyn simulate::ManipulatorPair| {
        let mut ws = p.workspace();
        let (mut plant, mut model) = ([0.0; 10], [0.0; 10]);
        let ((pa, pr), (ma, mr)) = (plant.split_at_mut(4), model.split_at_mut(4));
        let ((pb, pc), (mb, mc)) = (pr.split_at_mut(4), mr.split_at_mut(4));
        p.eval_pair_with(
            &mut ws,
            &q,
            &dq,
            AbcMut {
                a: pa,
                b: pb,
                c: pc,
            },
            AbcMut {
                a: ma,
                b: mb,
                c: mc,
            },
        );
        (plant.map(f64::to_bits), model.map(f64::to_bits))
    };
    let ks = vec![DMatrix::from_diagonal_element(2, 2, 1.5); scenario.robots.len()];
    let net = network(&scenario, std::slice::from_ref(&sym), &ks).expect("network");
    for ((pair, robot), spec) in shared.iter().zip(&scenario.robots).zip(&net.robots) {
        let alone = compile(robot);
        assert_eq!(eval(pair), eval(&alone));
        assert_eq!(eval(&**spec.pair.as_ref().expect("a pair")), eval(&alone));
        let (mut a, mut b, mut c) = (
            DMatrix::zeros(2, 2),
            DMatrix::zeros(2, 2),
            DVector::zeros(2),
        );
        spec.plant.eval(&q, &dq, &mut a, &mut b, &mut c);
        let direct = sym
            .dynamics_at(&param_values(robot, true), &q, &dq, model)
            .expect("dynamics");
        assert_eq!((a, b, c), (direct.inertia, direct.coriolis, direct.gravity));
    }
}

//! The stages after the check, joined for the CLI's subcommands, in two
//! steps:
//!
//! 1. [`check_models`], the model checks `syncc check` runs too: every model
//!    lowered to its symbolic form, the skew symmetry of each model, and each
//!    robot's checks (its vertex set, the inertia positive definite, finite
//!    and of a magnitude the LMI solve can take over the robot's box);
//! 2. [`prepare`]: the model checks, then every robot's LMI input.
//!
//! Then [`solve`] (each distinct LMI problem once), [`verdicts`] and
//! [`simulate()`] (both closed loops). Pure functions on data; the CLI does
//! the I/O.

use crate::diag::Located;
use crate::ir;
use crate::lmi::{self, Equation, RobotLmiInput, SolveOptions, Solved};
use crate::models::{self, ModelError, SymbolicModel};
use crate::polytope::{self, Polytope, PolytopeError, PolytopeOptions};
use crate::simulate::{self, Comparison, Dp5Options, SimConfig, TrajectorySink};
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::collections::HashMap;

mod refine;
mod structure;

/// Every model of a scenario lowered and checked, with each robot's vertex
/// set (the positive-definiteness proof is made at its vertices).
#[derive(Debug)]
pub struct CheckedModels {
    /// One symbolic model per entry of [`ir::Scenario::models`].
    pub symbolic: Vec<SymbolicModel>,
    /// The vertex set of each robot, in robot order.
    pub polytopes: Vec<Polytope>,
    /// Warnings of the model checks.
    pub warnings: Vec<ModelError>,
    /// The vertex sets that are too large to build, of chain robots whose
    /// inertia is positive definite by structure: `check` reports each as
    /// a [`ModelError::CannotCertify`] warning, [`prepare`] as this error.
    /// When this is not empty, `polytopes` lacks those robots.
    pub unbuilt: Vec<ModelError>,
}

/// Runs the model checks of a checked scenario (no LMI is built or solved):
/// lowers every model, checks the skew symmetry of each model used (over
/// its first robot's box) and, per robot, builds the vertex set and checks
/// the inertia over the robot's box. Returns every problem found.
pub fn check_models(
    scenario: &ir::Scenario,
    options: &PolytopeOptions,
) -> Result<CheckedModels, Vec<ModelError>> {
    let symbolic = lower_models(scenario)?;
    let mut problems = Vec::new();
    for (index, (sym, model)) in symbolic.iter().zip(&scenario.models).enumerate() {
        if let Some(first_user) = scenario.robots.iter().find(|r| r.model == index) {
            problems.extend(models::check_skew_symmetry(sym, model, first_user));
        }
    }
    // The reference's and disturbances' samples (one thread) beside the
    // vertex sets and inertia checks (the others).
    let (signals, shared) = rayon::join(
        || models::check_signals(scenario),
        || shared_inertia_checks(scenario, &symbolic, options),
    );
    problems.extend(signals);
    let mut polytopes = Vec::with_capacity(scenario.robots.len());
    let mut unbuilt = Vec::new();
    for (robot, class) in scenario.robots.iter().zip(&shared.class_of) {
        let model = &scenario.models[robot.model];
        match &shared.classes[*class] {
            Ok((polytope, checked)) => {
                problems.extend(models::inertia_problems(model, robot, polytope, checked));
                polytopes.push(polytope.clone());
            }
            Err(error) => {
                let e = ModelError::Polytope {
                    span: robot.span,
                    robot: robot.name.clone(),
                    error: error.clone(),
                };
                match error {
                    PolytopeError::TooManyVertices { atoms, count, .. }
                        if models::proved_by_structure(model, robot) =>
                    {
                        problems.push(ModelError::CannotCertify {
                            span: robot.span,
                            robot: robot.name.clone(),
                            count: count.clone(),
                            atoms: *atoms,
                        });
                        unbuilt.push(e);
                    }
                    _ => problems.push(e),
                }
            }
        }
    }
    if problems.iter().any(|p| !p.is_warning()) {
        return Err(problems);
    }
    Ok(CheckedModels {
        symbolic,
        polytopes,
        warnings: problems,
        unbuilt,
    })
}

/// The vertex sets and inertia checks of a scenario, one per distinct
/// problem: robots with the same model and the same uncertainty box (bit
/// for bit) share one.
struct SharedChecks {
    /// Per distinct problem, in order of its first robot: the vertex set
    /// (or why it cannot be built) and the inertia's check over the box.
    classes: Vec<Result<(Polytope, models::InertiaCheck), PolytopeError>>,
    /// The problem of each robot, in robot order.
    class_of: Vec<usize>,
}

/// Builds each distinct problem's vertex set and inertia check once, the
/// distinct ones in parallel (each is a pure function of its model and
/// box, so the results do not depend on the thread count).
fn shared_inertia_checks(
    scenario: &ir::Scenario,
    symbolic: &[SymbolicModel],
    options: &PolytopeOptions,
) -> SharedChecks {
    let mut index: HashMap<(usize, Vec<u64>), usize> = HashMap::new();
    let mut firsts = Vec::new();
    let class_of = scenario
        .robots
        .iter()
        .enumerate()
        .map(|(i, robot)| {
            let mut key = (robot.model, box_key(&models::uncertainty_box(robot)));
            key.1.push(robot.controller.uncertainty as u64);
            *index.entry(key).or_insert_with(|| {
                firsts.push(i);
                firsts.len() - 1
            })
        })
        .collect();
    let classes = firsts
        .par_iter()
        .map(|&i| {
            let robot = &scenario.robots[i];
            let (sym, model) = (&symbolic[robot.model], &scenario.models[robot.model]);
            let ubox = models::uncertainty_box(robot);
            let method = robot.controller.uncertainty;
            models::polytope_for(sym, model, &ubox, method, options).map(|polytope| {
                let checked = models::check_inertia(sym, model, &ubox, &polytope);
                (polytope, checked)
            })
        })
        .collect();
    SharedChecks { classes, class_of }
}

/// An uncertainty box as exact bits, for grouping equal boxes.
fn box_key(ubox: &polytope::UncertaintyBox) -> Vec<u64> {
    let mut key = Vec::with_capacity(3 * (ubox.params.len() + ubox.joint_limits.len()));
    for p in &ubox.params {
        match p {
            polytope::ParamRange::Certain(v) => key.extend([0, v.to_bits()]),
            polytope::ParamRange::Uncertain(iv) => {
                key.extend([1, iv.lo.to_bits(), iv.hi.to_bits()])
            }
        }
    }
    for l in &ubox.joint_limits {
        match l {
            None => key.push(2),
            Some(iv) => key.extend([3, iv.lo.to_bits(), iv.hi.to_bits()]),
        }
    }
    key
}

/// Every model of the scenario in its symbolic form, or every lowering
/// failure.
fn lower_models(scenario: &ir::Scenario) -> Result<Vec<SymbolicModel>, Vec<ModelError>> {
    let mut problems = Vec::new();
    let mut symbolic = Vec::with_capacity(scenario.models.len());
    for model in &scenario.models {
        match SymbolicModel::lower(model) {
            Ok(sym) => symbolic.push(sym),
            Err(e) => problems.push(e),
        }
    }
    if problems.is_empty() {
        Ok(symbolic)
    } else {
        Err(problems)
    }
}

/// A scenario with every robot's models, vertex set and LMI input built.
#[derive(Debug)]
pub struct Prepared {
    /// The checked scenario.
    pub scenario: ir::Scenario,
    /// One symbolic model per entry of [`ir::Scenario::models`].
    pub symbolic: Vec<SymbolicModel>,
    /// The vertex set of each robot, in robot order.
    pub polytopes: Vec<Polytope>,
    /// The LMI input of each robot, in robot order.
    pub inputs: Vec<RobotLmiInput>,
    /// Warnings of the model stage.
    pub warnings: Vec<ModelError>,
    /// The options the vertex sets were built with (angle cells are built
    /// with them too).
    pub polytope_options: PolytopeOptions,
}

/// Runs the model checks ([`check_models`]) and builds every robot's LMI
/// input; on failure returns every problem found.
pub fn prepare(
    scenario: ir::Scenario,
    options: &PolytopeOptions,
) -> Result<Prepared, Vec<ModelError>> {
    let mut checked = check_models(&scenario, options)?;
    if !checked.unbuilt.is_empty() {
        checked
            .warnings
            .retain(|w| !matches!(w, ModelError::CannotCertify { .. }));
        checked.unbuilt.extend(checked.warnings);
        return Err(checked.unbuilt);
    }
    // Each robot's input is a pure function of the robot, its degree and
    // its vertex set: built in parallel, gathered in robot order.
    let built: Vec<Result<RobotLmiInput, ModelError>> = scenario
        .robots
        .par_iter()
        .zip(&checked.polytopes)
        .enumerate()
        .map(|(i, (robot, polytope))| {
            let degree = scenario.graph.degree(i);
            if robot.controller.uncertainty != ir::Uncertainty::Structure {
                return Ok(models::lmi_input(robot, degree, polytope));
            }
            models::structural_floor(&scenario.models[robot.model], robot)
                .map(|floor| {
                    models::structure_input(
                        robot,
                        degree,
                        &floor,
                        "`uncertainty = structure`".to_owned(),
                    )
                })
                .map_err(|why| ModelError::NoStructuralFloor {
                    span: robot.span,
                    robot: robot.name.clone(),
                    why,
                })
        })
        .collect();
    let mut inputs = Vec::with_capacity(scenario.robots.len());
    let mut problems = Vec::new();
    for input in built {
        match input {
            Ok(input) => inputs.push(input),
            Err(problem) => problems.push(problem),
        }
    }
    if !problems.is_empty() {
        problems.extend(checked.warnings);
        return Err(problems);
    }
    Ok(Prepared {
        scenario,
        symbolic: checked.symbolic,
        polytopes: checked.polytopes,
        inputs,
        warnings: checked.warnings,
        polytope_options: options.clone(),
    })
}

/// One robot's LMI result: its programs and solution, or why none.
pub type SolveResult = Result<Solved, lmi::LmiError>;

/// Solves (or verifies) every robot's LMIs; each distinct problem is solved
/// once (identical robots share it) and distinct ones in parallel. Each
/// result carries the programs the solve built, and the conservatism figure
/// of (20) ([`sample_conservatism`]).
pub fn solve(prepared: &Prepared) -> Vec<SolveResult> {
    let mut solutions = solve_lmis(prepared);
    sample_conservatism(prepared, &mut solutions);
    solutions
}

/// [`solve`] without the conservatism sampling: the LMI stage alone. An
/// `auto` robot whose matrix cube fails (20) is solved again with its
/// structural floor when it has one (docs/lmi-format.md §1e); a robot whose
/// (20) still fails and whose `cells` budget is above 1 is solved again on
/// angle cells (§1d).
pub fn solve_lmis(prepared: &Prepared) -> Vec<SolveResult> {
    let mut solutions = lmi::solve_all(&prepared.inputs, SolveOptions::default());
    structure::fall_back_to_structure(prepared, &mut solutions);
    refine::refine_failed(prepared, &mut solutions);
    solutions
}

/// One sampling's result: the sampled margin, the points evaluated and
/// the worst point's varied parameters and joints by name.
type Sampled = (f64, usize, Vec<(String, f64)>);

/// Completes each solution's conservatism figure (docs/lmi-format.md,
/// "Conservatism"): beside the certified margin of (20), the smallest
/// `lambda_min(H D(x) + D(x)' H)` over deterministic real points `x` of the
/// robot's box ([`polytope::sampled::sampled_margin`]) with the robot's H.
/// Robots with the same model, box, uncertainty setting and H share one
/// sampling; the distinct ones run in parallel. A robot without H, or whose
/// inertia cannot be evaluated, keeps the certified margin alone.
pub fn sample_conservatism(prepared: &Prepared, solutions: &mut [SolveResult]) {
    let robots = &prepared.scenario.robots;
    let mut index: HashMap<(usize, Vec<u64>), usize> = HashMap::new();
    let mut firsts: Vec<(usize, DMatrix<f64>, polytope::UncertaintyBox)> = Vec::new();
    let mut class_of: Vec<Option<usize>> = vec![None; solutions.len()];
    for (i, (robot, solved)) in robots.iter().zip(solutions.iter()).enumerate() {
        let Ok(solved) = solved else { continue };
        let (Some(h), Some(_)) = (&solved.solution.h, &solved.solution.conservatism) else {
            continue;
        };
        let ubox = models::uncertainty_box(robot);
        let mut key = box_key(&ubox);
        key.push(robot.controller.uncertainty as u64);
        key.extend(h.iter().map(|v| v.to_bits()));
        let next = firsts.len();
        let class = *index.entry((robot.model, key)).or_insert(next);
        if class == next {
            firsts.push((i, h.clone(), ubox));
        }
        class_of[i] = Some(class);
    }
    let options = polytope::sampled::SampleOptions::default();
    let sampled: Vec<Option<Sampled>> = firsts
        .par_iter()
        .map(|(i, h, ubox)| {
            let robot = &robots[*i];
            let (sym, model) = (
                prepared.symbolic.get(robot.model)?,
                prepared.scenario.models.get(robot.model)?,
            );
            let poly = prepared.polytopes.get(*i)?;
            let found =
                polytope::sampled::sampled_margin(&sym.pool, &sym.inertia, ubox, poly, h, &options)
                    .ok()?;
            let (params, joints) = &found.varied;
            let mut worst: Vec<(String, f64)> = params
                .iter()
                .filter_map(|&p| {
                    Some((
                        model.params.get(p)?.name.clone(),
                        *found.point.params.get(p)?,
                    ))
                })
                .collect();
            worst.extend(
                joints
                    .iter()
                    .filter_map(|&k| Some((model.joints.get(k)?.clone(), *found.point.q.get(k)?))),
            );
            Some((found.value, found.samples, worst))
        })
        .collect();
    for (solved, class) in solutions.iter_mut().zip(class_of) {
        let (Ok(solved), Some(class)) = (solved, class) else {
            continue;
        };
        if let (Some(c), Some(Some((value, samples, worst)))) =
            (&mut solved.solution.conservatism, sampled.get(class))
        {
            c.sampled(*value, *samples, worst.clone());
        }
    }
}

/// The distinct LMI problems of the scenario, each with the robots that
/// share it (what [`solve`] solves once per problem).
pub fn problem_classes(prepared: &Prepared) -> Vec<lmi::ProblemClass> {
    let names: Vec<&str> = prepared
        .scenario
        .robots
        .iter()
        .map(|r| r.name.as_str())
        .collect();
    lmi::named_classes(&lmi::problem_classes(&prepared.inputs), &names)
}

/// The synchronising gains to simulate with: each robot's solved or fixed
/// Ks, or `None` for a robot that has none (infeasible, solver failure).
pub fn gains(solutions: &[SolveResult]) -> Vec<Option<DMatrix<f64>>> {
    solutions
        .iter()
        .map(|s| s.as_ref().ok().and_then(|s| s.solution.ks.clone()))
        .collect()
}

/// The synchronising gains `syncc run` simulates with: each robot's solved
/// or fixed Ks, and `Ks = 0` (no synchronising term: the tracking-only
/// controller) for a robot whose LMIs gave none. [`without_gains`] names
/// those robots; the report flags them.
pub fn gains_or_zero(prepared: &Prepared, solutions: &[SolveResult]) -> Vec<DMatrix<f64>> {
    gains(solutions)
        .into_iter()
        .zip(&prepared.scenario.robots)
        .map(|(ks, robot)| {
            let n = robot.controller.k.nrows();
            ks.unwrap_or_else(|| DMatrix::zeros(n, n))
        })
        .collect()
}

/// The robots whose solve returned no gains (in robot order): what
/// [`gains_or_zero`] simulates with `Ks = 0`.
pub fn without_gains<'a>(prepared: &'a Prepared, solutions: &[SolveResult]) -> Vec<&'a str> {
    gains(solutions)
        .iter()
        .zip(&prepared.scenario.robots)
        .filter(|(ks, _)| ks.is_none())
        .map(|(_, robot)| robot.name.as_str())
        .collect()
}

/// The simulator's settings for a scenario.
pub fn sim_config(simulation: &ir::Simulation, every: usize) -> SimConfig {
    let method = match simulation.method {
        ir::Method::Rk4 => simulate::Method::Rk4 {
            dt: simulation.step,
        },
        ir::Method::Dopri5 => simulate::Method::Dp5 {
            output_dt: simulation.step,
            options: Dp5Options {
                rtol: simulation.rtol,
                atol: simulation.atol,
                ..Dp5Options::default()
            }
            .bounded_for_grid(simulation.duration, simulation.step),
        },
    };
    SimConfig {
        duration: simulation.duration,
        method,
        all_pairs: simulation.pairs == ir::PairSet::All,
        every: every.max(1),
        ..SimConfig::default()
    }
}

/// Both closed loops (tracking only, and with the synchronising gains `ks`)
/// with the same plant, reference, disturbances and integrator.
pub fn simulate(
    prepared: &Prepared,
    ks: &[DMatrix<f64>],
    config: &SimConfig,
    sink: Option<&mut dyn TrajectorySink>,
    progress: Option<&(dyn Fn(f64) + Sync)>,
) -> Result<Comparison, PipelineError> {
    let network = models::network(&prepared.scenario, &prepared.symbolic, ks)
        .map_err(PipelineError::Model)?;
    simulate::compare(&network, config, sink, progress).map_err(PipelineError::Simulate)
}

/// [`simulate()`] with a sink per closed loop (tracking-only, then
/// synchronised), the two loops run in parallel
/// ([`simulate::compare_each`]); the same results.
pub fn simulate_each(
    prepared: &Prepared,
    ks: &[DMatrix<f64>],
    config: &SimConfig,
    sinks: [Option<&mut (dyn TrajectorySink + Send)>; 2],
    progress: Option<&(dyn Fn(f64) + Sync)>,
) -> Result<Comparison, PipelineError> {
    let network = models::network(&prepared.scenario, &prepared.symbolic, ks)
        .map_err(PipelineError::Model)?;
    simulate::compare_each(&network, config, sinks, progress).map_err(PipelineError::Simulate)
}

/// A failure of the simulation step.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum PipelineError {
    /// The models could not be compiled.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Model(ModelError),
    /// The simulation failed.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Simulate(simulate::SimulateError),
}

impl Located for PipelineError {
    fn location(&self) -> Option<crate::span::Span> {
        match self {
            PipelineError::Model(e) => e.location(),
            PipelineError::Simulate(e) => e.location(),
        }
    }
}

/// The LMI stage's verdict on a robot that is not certified, as a
/// diagnostic pointing at the scenario: which LMI fails or carries the
/// infeasibility, by how much, and the setting to change.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum Verdict {
    /// Given gains violate some LMI instances.
    #[error("the gains of robot `{robot}` violate LMI ({eq}){vertex}: extreme eigenvalue {value:.4e} against margin {margin:.1e}")]
    #[diagnostic(
        code(sync::lmi::violated),
        help("remove the fixed `Ks`/`H` to let syncc synthesise gains, or change them until every instance holds (see `syncc solve`)")
    )]
    Violated {
        /// The robot.
        #[label("robot `{robot}`")]
        robot_span: crate::span::Span,
        /// The fixed gain that fails, when one was given.
        #[label("this gain fails ({eq})")]
        gain: Option<crate::span::Span>,
        /// The robot's name.
        robot: String,
        /// The equation.
        eq: Equation,
        /// ` at vertex k`, or empty.
        vertex: String,
        /// The extreme eigenvalue.
        value: f64,
        /// The margin.
        margin: f64,
    },
    /// A stage is infeasible.
    #[error("the LMIs of robot `{robot}` are infeasible in stage {stage}{cells}: {advice}")]
    #[diagnostic(code(sync::lmi::infeasible), help("{advice}"))]
    Infeasible {
        /// The robot.
        #[label("robot `{robot}`")]
        robot_span: crate::span::Span,
        /// The setting to relax.
        #[label("{what}")]
        setting: Option<crate::span::Span>,
        /// The robot's name.
        robot: String,
        /// The stage.
        stage: u8,
        /// ` on 8 angle cells (the budget, `cells = 8`)` when the robot's
        /// budget allows more than one cell, else empty.
        cells: String,
        /// What to change there.
        what: String,
        /// The advice.
        advice: String,
    },
}

impl Located for Verdict {
    fn location(&self) -> Option<crate::span::Span> {
        match self {
            Verdict::Violated { robot_span, .. } | Verdict::Infeasible { robot_span, .. } => {
                Some(*robot_span)
            }
        }
    }
}

/// ` on 8 angle cells (the budget, `cells = 8`)`, or ` on 3 angle cells
/// (no cell failed to split... )`: how many cells a robot with a cell
/// budget above 1 tried; empty for a budget of 1.
fn cells_tried(u: &lmi::UncertaintyReport) -> String {
    if u.cell_budget <= 1 {
        return String::new();
    }
    let why = if u.cells >= u.cell_budget {
        format!("the budget, `cells = {}`", u.cell_budget)
    } else {
        format!(
            "of a budget of {}: no split improved the certificate",
            u.cell_budget
        )
    };
    format!(
        " on {} angle cell{} ({why})",
        u.cells,
        if u.cells == 1 { "" } else { "s" }
    )
}

/// A [`Verdict`] for every robot whose LMIs are violated or infeasible.
pub fn verdicts(prepared: &Prepared, solutions: &[SolveResult]) -> Vec<Verdict> {
    let mut out = Vec::new();
    for (robot, solved) in prepared.scenario.robots.iter().zip(solutions) {
        let Ok(Solved { solution, .. }) = solved else {
            continue;
        };
        let spans = &robot.controller.spans;
        match solution.status {
            lmi::Status::Violated => {
                let Some(worst) = solution
                    .lmis
                    .iter()
                    .filter(|c| !c.holds)
                    .max_by(|a, b| a.violation.total_cmp(&b.violation))
                else {
                    continue;
                };
                let gain = if worst.eq == Equation::E19 {
                    spans.ks
                } else {
                    spans.h
                };
                out.push(Verdict::Violated {
                    robot_span: robot.span,
                    gain,
                    robot: robot.name.clone(),
                    eq: worst.eq,
                    vertex: worst
                        .vertex
                        .map_or_else(String::new, |v| format!(" at vertex {v}")),
                    value: worst.extreme_eigenvalue,
                    margin: worst.margin,
                });
            }
            lmi::Status::Infeasible => {
                let Some(infeasibility) = &solution.infeasibility else {
                    continue;
                };
                let (setting, what) = match &infeasibility.suggestion {
                    lmi::Suggestion::RaiseGamma { .. } => {
                        (Some(spans.gamma), "raise gamma here".to_owned())
                    }
                    lmi::Suggestion::LowerMargin { .. } => {
                        (Some(spans.margin), "lower the margin here".to_owned())
                    }
                    lmi::Suggestion::NarrowIntervals { .. } => (None, String::new()),
                    lmi::Suggestion::ChangeWeights { .. } => {
                        (Some(spans.block), "change H1, H2 or J here".to_owned())
                    }
                };
                out.push(Verdict::Infeasible {
                    robot_span: robot.span,
                    setting,
                    robot: robot.name.clone(),
                    stage: infeasibility.stage,
                    cells: cells_tried(&solution.uncertainty),
                    what,
                    advice: infeasibility.suggestion.advice(),
                });
            }
            lmi::Status::Certified | lmi::Status::SolverFailed => {}
        }
    }
    out
}

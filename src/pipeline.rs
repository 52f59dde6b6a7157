//! The stages after the check, joined for the CLI's subcommands: models and
//! their checks per robot, vertex sets, LMI inputs, the solve, and the two
//! closed-loop simulations. Pure functions on data; the CLI does the I/O.

use crate::check::ir;
use crate::lmi::{self, RobotLmiInput, RobotSolution, SolveOptions};
use crate::models::{self, ModelError, SymbolicModel};
use crate::polytope::{Polytope, PolytopeOptions};
use crate::simulate::{self, Comparison, Dp5Options, SimConfig, TrajectorySink};
use nalgebra::DMatrix;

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
}

/// Builds models, runs the model checks and builds every vertex set and
/// LMI input; on failure returns every problem found.
pub fn prepare(
    scenario: ir::Scenario,
    options: &PolytopeOptions,
) -> Result<Prepared, Vec<ModelError>> {
    let mut problems = Vec::new();
    let mut symbolic = Vec::with_capacity(scenario.models.len());
    for model in &scenario.models {
        match SymbolicModel::lower(model) {
            Ok(sym) => symbolic.push(sym),
            Err(e) => problems.push(e),
        }
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    let mut polytopes = Vec::with_capacity(scenario.robots.len());
    let mut inputs = Vec::with_capacity(scenario.robots.len());
    for (index, (sym, model)) in symbolic.iter().zip(&scenario.models).enumerate() {
        if let Some(first_user) = scenario.robots.iter().find(|r| r.model == index) {
            problems.extend(models::check_skew_symmetry(sym, model, first_user));
        }
    }
    for (i, robot) in scenario.robots.iter().enumerate() {
        let (sym, model) = (&symbolic[robot.model], &scenario.models[robot.model]);
        problems.extend(models::check_robot(sym, model, robot));
        match models::robot_polytope(sym, robot, options) {
            Ok(p) => {
                inputs.push(models::lmi_input(robot, scenario.graph.degree(i), &p));
                polytopes.push(p);
            }
            Err(e) => problems.push(e),
        }
    }
    if problems.iter().any(|p| !p.is_warning()) {
        return Err(problems);
    }
    Ok(Prepared {
        scenario,
        symbolic,
        polytopes,
        inputs,
        warnings: problems,
    })
}

/// Solves (or verifies) every robot's LMIs; identical robots are solved
/// once and distinct ones in parallel.
pub fn solve(prepared: &Prepared) -> Vec<Result<RobotSolution, lmi::LmiError>> {
    lmi::solve_all(&prepared.inputs, SolveOptions::default())
}

/// The synchronising gains to simulate with: each robot's solved or fixed
/// Ks, or `None` for a robot that has none (infeasible, solver failure).
pub fn gains(solutions: &[Result<RobotSolution, lmi::LmiError>]) -> Vec<Option<DMatrix<f64>>> {
    solutions
        .iter()
        .map(|s| s.as_ref().ok().and_then(|s| s.ks.clone()))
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
            },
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

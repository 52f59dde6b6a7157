//! The two-stage solve of one robot, the certificate, and `solve_all`.
//!
//! Building a program ([`stage1_program`], [`stage2_program`]) never solves;
//! solving returns the programs it was given ([`Solved`]): stage 2 is built
//! from the H stage 1 returns, inside the solve.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use nalgebra::DMatrix;
use rayon::prelude::*;

use super::error::LmiError;
use super::input::{Objective, RobotLmiInput, GAIN_BACKOFF, GAMMA_BACKOFF};
use super::program::{
    build_stage1, build_stage2_in, h_from, ks_from, stage1_program, stage2_program_in, x_from_h,
    x_from_h_cube, x_from_ks, E19Form, Equation, GainBound, Gamma2, LmiProgram, StageProgram,
    UnknownKind,
};
use super::redundant;
use super::solution::{
    Conservatism, Infeasibility, InstanceWeight, LmiCheck, RobotSolution, SolverRun, Source,
    Status, Suggestion, UncertaintyReport,
};
use super::solve::{solve_standard, RawSolution, RawStatus};
use super::standard::{standard_form, BlockKind};

/// Options of a solve that are not part of the problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SolveOptions {
    /// Let Clarabel print its iteration log (off by default).
    pub verbose: bool,
}

/// Eigenvalues of the symmetric part of `m`, ascending
/// ([`crate::linalg::symmetric_eigenvalues`]).
pub(crate) fn eigenvalues(
    robot: &str,
    label: &str,
    m: &DMatrix<f64>,
) -> Result<Vec<f64>, LmiError> {
    crate::linalg::symmetric_eigenvalues(m)
        .map(crate::linalg::SymmetricEigenvalues::into_values)
        .map_err(|_| LmiError::Eigen {
            robot: robot.to_string(),
            label: label.to_string(),
        })
}

/// Certificate of every Theorem-2 instance of a stage at `x` (slack dropped;
/// the auxiliary gain LMI is not part of the certificate). In the
/// matrix-cube relaxation the bounds `X_j >= +-F_j(H)` are not listed: each
/// contributes a proved lower bound `L_j` of the smallest eigenvalue of
/// `blockdiag(X_j - F_j, X_j + F_j)`, and the nominal (20) is proved with
/// the margin raised by `sum_j max(0, -L_j)` (docs/lmi-format.md, "The
/// matrix-cube relaxation").
pub fn certify_stage(stage: &StageProgram, x: &[f64]) -> Result<Vec<LmiCheck>, LmiError> {
    certify(stage, x).map(|(checks, _)| checks)
}

/// [`certify_stage`] and the matrix-cube bounds' shortfall
/// `sum_j max(0, -L_j)` (0 without cube bounds).
fn certify(stage: &StageProgram, x: &[f64]) -> Result<(Vec<LmiCheck>, f64), LmiError> {
    let zeroed: Vec<usize> = stage
        .unknown_index(UnknownKind::Slack)
        .into_iter()
        .collect();
    let mut cube_shortfall = 0.0;
    for lmi in stage.lmis.iter().filter(|l| l.eq == Equation::CubeBound) {
        let (f, radius) = lmi.evaluate_with_radius(x, &zeroed);
        let lower = crate::linalg::verified_lower_eigenvalue(&f, radius);
        cube_shortfall = (cube_shortfall + (-lower).max(0.0)).next_up();
    }
    let mut out = Vec::new();
    for lmi in stage
        .lmis
        .iter()
        .filter(|l| l.eq != Equation::Gain && l.eq != Equation::CubeBound)
    {
        let (f, radius) = lmi.evaluate_with_radius(x, &zeroed);
        let ev = eigenvalues(&stage.robot, &lmi.label(), &f)?;
        // `<=`: lambda_max(F) < -eps is lambda_min(-F) > eps
        let (extreme, oriented) = match lmi.sense {
            super::program::Sense::Le => (ev.last().copied().unwrap_or(f64::NAN), -f),
            super::program::Sense::Ge => (ev.first().copied().unwrap_or(f64::NAN), f),
        };
        // the nominal (20) of the cube carries the bounds' shortfall
        let extra = if lmi.eq == Equation::E20 && lmi.vertex.is_none() {
            cube_shortfall
        } else {
            0.0
        };
        let mut proof = crate::linalg::verify_lower_bound(&oriented, lmi.margin + extra, radius);
        proof.rounding_bound += extra;
        out.push(LmiCheck::new(
            lmi.eq,
            lmi.vertex,
            stage.stage,
            lmi.sense,
            lmi.size(),
            extreme,
            lmi.margin,
            proof,
        ));
    }
    Ok((out, cube_shortfall))
}

/// The certified margin of (20) (docs/lmi-format.md, "Conservatism"): a
/// lower bound of `lambda_min(H D + D' H)` over the uncertainty set as the
/// certificate computes it — the smallest eigenvalue over the vertex
/// instances, or the nominal instance's less the cube bounds' `shortfall`.
fn certified_margin(checks: &[LmiCheck], shortfall: f64) -> Option<f64> {
    checks
        .iter()
        .filter(|c| c.eq == Equation::E20)
        .map(|c| match c.vertex {
            Some(_) => c.extreme_eigenvalue,
            None => c.extreme_eigenvalue - shortfall,
        })
        .reduce(f64::min)
}

/// Clarabel runs started by [`solve_robot`] in this process, per stage.
static CLARABEL_RUNS: [AtomicU64; 2] = [AtomicU64::new(0), AtomicU64::new(0)];

/// How many Clarabel runs [`solve_robot`] (and so [`solve_all`]) has started
/// in this process: `[stage 1, stage 2]`. A measurement for tests and run
/// statistics: it shows that each distinct problem is solved once.
pub fn clarabel_runs() -> [u64; 2] {
    [
        CLARABEL_RUNS[0].load(Ordering::Relaxed),
        CLARABEL_RUNS[1].load(Ordering::Relaxed),
    ]
}

fn run(stage: &StageProgram, opts: SolveOptions) -> Result<RawSolution, LmiError> {
    let counter = if stage.stage == 1 { 0 } else { 1 };
    CLARABEL_RUNS[counter].fetch_add(1, Ordering::Relaxed);
    let setup = |failure| LmiError::SolverSetup {
        robot: stage.robot.clone(),
        stage: stage.stage,
        failure,
    };
    let form = standard_form(stage);
    // The blocks implied by others are left out of the solve; the point is
    // kept when they hold there as well as the kept ones do (an infeasible
    // reduced form is an infeasible whole form: its dual, with zeros for
    // them, is a certificate), otherwise the whole form is solved
    // (lmi::redundant, docs/lmi-format.md "Implied vertex blocks").
    let implied = redundant::implied_blocks(&form);
    if implied.contains(&true) {
        let raw =
            solve_standard(&redundant::without(&form, &implied), opts.verbose).map_err(setup)?;
        let kept = match raw.status {
            RawStatus::PrimalInfeasible => true,
            RawStatus::Solved | RawStatus::AlmostSolved => {
                redundant::implied_hold(&form, &implied, &raw.x)
            }
            RawStatus::Failed => false,
        };
        if kept {
            return Ok(redundant::widen(raw, &implied));
        }
    }
    solve_standard(&form, opts.verbose).map_err(setup)
}

fn phase_name(stage: &StageProgram) -> &'static str {
    match stage.goal {
        super::program::StageGoal::MaxSlack { .. } => "max_slack",
        super::program::StageGoal::MinGamma2 => "min_gamma2",
        super::program::StageGoal::MaxGain { .. } => "max_gain",
        super::program::StageGoal::None => "check",
    }
}

fn record(runs: &mut Vec<SolverRun>, stage: &StageProgram, raw: &RawSolution, value: f64) {
    runs.push(SolverRun {
        stage: stage.stage,
        phase: phase_name(stage),
        status: raw.status_name.clone(),
        iterations: raw.iterations,
        value,
    });
}

/// Rank the LMI blocks of `stage` by their dual weight in `raw`.
fn explain(
    input: &RobotLmiInput,
    stage: &StageProgram,
    raw: &RawSolution,
    best_margin: Option<f64>,
) -> Infeasibility {
    let form_blocks = standard_form(stage).blocks;
    let mut weights: Vec<(usize, f64)> = Vec::new();
    for (l, (blk, w)) in form_blocks.iter().zip(&raw.block_weights).enumerate() {
        if blk.kind == BlockKind::Psd && l < stage.lmis.len() {
            weights.push((l, w.max(0.0)));
        }
    }
    let total: f64 = weights.iter().map(|(_, w)| w).sum();
    let mut ranked: Vec<(usize, f64)> = weights
        .into_iter()
        .map(|(l, w)| (l, if total > 0.0 { w / total } else { 0.0 }))
        .collect();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let ranked: Vec<InstanceWeight> = ranked
        .into_iter()
        .map(|(l, share)| {
            let lmi = &stage.lmis[l];
            InstanceWeight {
                eq: lmi.eq,
                vertex: lmi.vertex,
                atom_values: lmi.atom_values.clone(),
                share,
            }
        })
        .collect();
    // Heuristic (documented in docs/lmi-format.md): a margin problem when the
    // strict LMIs hold with a smaller margin; else in stage 1 the vertices when
    // (20) carries at least a quarter of the dual weight, else gamma; in
    // stage 2 the weights of (19).
    let share20: f64 = ranked
        .iter()
        .filter(|w| w.eq == Equation::E20 || w.eq == Equation::CubeBound)
        .map(|w| w.share)
        .sum();
    let suggestion = match best_margin {
        Some(b) if b > 0.0 => Suggestion::LowerMargin { best_margin: b },
        _ if stage.stage == 1 && share20 >= 0.25 => Suggestion::NarrowIntervals {
            vertices: ranked
                .iter()
                .filter(|w| w.eq == Equation::E20 && w.share >= 1e-3)
                .filter_map(|w| w.vertex)
                .collect(),
        },
        _ if stage.stage == 1 => Suggestion::RaiseGamma { gamma: input.gamma },
        _ => Suggestion::ChangeWeights {
            degree: input.degree,
        },
    };
    Infeasibility {
        stage: stage.stage,
        best_margin,
        ranked,
        suggestion,
    }
}

/// The Clarabel runs of one robot's solve, in order, and their iterations.
#[derive(Clone, Default)]
struct RunLog {
    runs: Vec<SolverRun>,
    iterations: u32,
}

impl RunLog {
    /// Solves `stage` with Clarabel and records the run with the value the
    /// phase reports (the unknown of `value`, NaN when absent).
    fn solve(
        &mut self,
        stage: &StageProgram,
        value: UnknownKind,
        opts: SolveOptions,
    ) -> Result<(RawSolution, f64), LmiError> {
        let raw = run(stage, opts)?;
        self.iterations += raw.iterations;
        let v = stage
            .unknown_index(value)
            .and_then(|i| raw.x.get(i).copied())
            .unwrap_or(f64::NAN);
        record(&mut self.runs, stage, &raw, v);
        Ok((raw, v))
    }
}

/// Outcome of one synthesis stage.
struct StageOutcome<'a> {
    /// Final stage program (the one whose point is certified): the stage's
    /// first program, borrowed, or the one built after the first phase.
    program: Cow<'a, StageProgram>,
    /// Its point.
    x: Vec<f64>,
    /// Infeasibility, if proven.
    infeasible: Option<Infeasibility>,
    /// The solver neither solved nor proved infeasibility.
    failed: bool,
}

impl<'a> StageOutcome<'a> {
    /// The outcome of a first phase (`min_gamma2`, `max_gain`) that ended
    /// the stage: proven infeasible, or failed.
    fn stopped(input: &RobotLmiInput, program: &'a StageProgram, raw: RawSolution) -> Self {
        let infeasible = (raw.status == RawStatus::PrimalInfeasible)
            .then(|| explain(input, program, &raw, None));
        StageOutcome {
            failed: infeasible.is_none(),
            x: raw.x,
            program: Cow::Borrowed(program),
            infeasible,
        }
    }
}

/// Solve a max-slack program and classify it.
fn slack_solve<'a>(
    input: &RobotLmiInput,
    program: Cow<'a, StageProgram>,
    opts: SolveOptions,
    log: &mut RunLog,
) -> Result<StageOutcome<'a>, LmiError> {
    let (raw, t) = log.solve(&program, UnknownKind::Slack, opts)?;
    let (infeasible, failed) = match raw.status {
        RawStatus::Solved | RawStatus::AlmostSolved if t < 0.0 => (
            Some(explain(input, &program, &raw, Some(input.margin + t))),
            false,
        ),
        RawStatus::Solved | RawStatus::AlmostSolved => (None, false),
        RawStatus::PrimalInfeasible => (Some(explain(input, &program, &raw, None)), false),
        RawStatus::Failed => (None, true),
    };
    Ok(StageOutcome {
        x: raw.x,
        program,
        infeasible,
        failed,
    })
}

/// Stage 1 synthesised from `first` (the program [`stage1_program`] builds):
/// the outcome and the gamma^2 used.
fn stage1<'a>(
    input: &RobotLmiInput,
    first: &'a StageProgram,
    opts: SolveOptions,
    log: &mut RunLog,
) -> Result<(StageOutcome<'a>, f64), LmiError> {
    let mut g2 = input.gamma * input.gamma;
    if input.objective == Objective::MinGamma {
        let (raw, g) = log.solve(first, UnknownKind::Gamma2, opts)?;
        match raw.status {
            RawStatus::Solved | RawStatus::AlmostSolved if g.is_finite() => {
                g2 = g * (1.0 + GAMMA_BACKOFF);
            }
            _ => return Ok((StageOutcome::stopped(input, first, raw), g2)),
        }
        let prog = build_stage1(input, Gamma2::Fixed(g2), true)?;
        return Ok((slack_solve(input, Cow::Owned(prog), opts, log)?, g2));
    }
    Ok((slack_solve(input, Cow::Borrowed(first), opts, log)?, g2))
}

/// Stage 2 with H fixed, synthesised from `first` (the program
/// [`stage2_program`] builds).
fn stage2<'a>(
    input: &RobotLmiInput,
    h: &DMatrix<f64>,
    first: &'a StageProgram,
    opts: SolveOptions,
    log: &mut RunLog,
) -> Result<StageOutcome<'a>, LmiError> {
    if input.objective == Objective::MaxSyncGain {
        let (raw, s) = log.solve(first, UnknownKind::Gain, opts)?;
        let gain = match raw.status {
            RawStatus::Solved | RawStatus::AlmostSolved if s.is_finite() => {
                GainBound::Fixed(s - GAIN_BACKOFF * s.abs().max(1.0))
            }
            _ => return Ok(StageOutcome::stopped(input, first, raw)),
        };
        let prog = build_stage2_in(input, h, gain, true, E19Form::Small)?;
        return slack_solve(input, Cow::Owned(prog), opts, log);
    }
    slack_solve(input, Cow::Borrowed(first), opts, log)
}

/// Smallest eigenvalue of the symmetric part of Ks.
fn sync_gain(robot: &str, ks: &DMatrix<f64>) -> Result<f64, LmiError> {
    let sym = (ks + ks.transpose()) * 0.5;
    Ok(eigenvalues(robot, "(Ks+Ks')/2", &sym)?
        .first()
        .copied()
        .unwrap_or(f64::NAN))
}

/// One robot's solve: the programs the solver was given and its result.
#[derive(Debug, Clone, PartialEq)]
pub struct Solved {
    /// The programs as the solve built them: stage 1 as the objective starts
    /// it; stage 2 with the fixed H or the H stage 1 returned, `None` when
    /// stage 1 found no H to fix.
    pub program: LmiProgram,
    /// The gains, the certificate and the verdict.
    pub solution: RobotSolution,
}

impl Solved {
    /// The same result under another robot's name (for identical inputs).
    pub fn renamed(mut self, name: &str) -> Solved {
        name.clone_into(&mut self.solution.name);
        name.clone_into(&mut self.program.robot);
        name.clone_into(&mut self.program.stage1.robot);
        if let Some(stage2) = &mut self.program.stage2 {
            name.clone_into(&mut stage2.robot);
        }
        self
    }
}

/// What stage 1 leaves for stage 2. Every robot whose input has the same
/// [`RobotLmiInput::stage1_key`] shares it.
#[derive(Clone)]
struct Stage1Result {
    /// The first program of the stage (the one emitted).
    program: StageProgram,
    /// H (fixed or returned; possibly non-finite after a failure).
    h: DMatrix<f64>,
    /// gamma^2 used in (18).
    gamma2: f64,
    /// The certificate of stage 1.
    checks: Vec<LmiCheck>,
    /// The certified margin of (20) ([`certified_margin`]).
    margin20: Option<f64>,
    /// Proven infeasibility, when the certificate fails.
    infeasibility: Option<Infeasibility>,
    /// The solver failed and the certificate fails.
    failed: bool,
    /// The Clarabel runs of stage 1.
    log: RunLog,
}

/// Stage 1 of one robot: verified at the fixed H, or synthesised.
fn solve_stage1(input: &RobotLmiInput, opts: SolveOptions) -> Result<Stage1Result, LmiError> {
    let program = stage1_program(input)?;
    let gamma2 = input.gamma * input.gamma;
    if let Some(h) = &input.fixed_h {
        let x = match &input.cube {
            Some(_) => x_from_h_cube(&program, h, gamma2, &input.cubes().collect::<Vec<_>>()),
            None => x_from_h(&program, h, gamma2),
        };
        let (checks, shortfall) = certify(&program, &x)?;
        return Ok(Stage1Result {
            program,
            h: h.clone(),
            gamma2,
            margin20: certified_margin(&checks, shortfall),
            checks,
            infeasibility: None,
            failed: false,
            log: RunLog::default(),
        });
    }
    let mut log = RunLog::default();
    let (out, gamma2) = stage1(input, &program, opts, &mut log)?;
    let (checks, shortfall) = certify(&out.program, &out.x)?;
    let all_hold = checks.iter().all(|c| c.holds);
    let h = h_from(&out.program, &out.x, input.n);
    let (infeasibility, failed) = (out.infeasible, out.failed);
    Ok(Stage1Result {
        program,
        h,
        gamma2,
        margin20: certified_margin(&checks, shortfall),
        checks,
        infeasibility: if all_hold { None } else { infeasibility },
        failed: !all_hold && failed,
        log,
    })
}

/// What stage 2 returns.
struct Stage2Result {
    /// The first program of the stage (the one emitted).
    program: StageProgram,
    /// Ks (fixed or returned).
    ks: DMatrix<f64>,
    /// The certificate of stage 2.
    checks: Vec<LmiCheck>,
    /// Proven infeasibility, when the certificate fails.
    infeasibility: Option<Infeasibility>,
    /// The solver failed and the certificate fails.
    failed: bool,
}

/// Stage 2 of one robot with H fixed: verified at the fixed Ks, or
/// synthesised.
fn solve_stage2(
    input: &RobotLmiInput,
    h: &DMatrix<f64>,
    opts: SolveOptions,
    log: &mut RunLog,
) -> Result<Stage2Result, LmiError> {
    let program = stage2_program_in(input, h, E19Form::Small)?;
    if let Some(ks) = &input.fixed_ks {
        let checks = certify_stage(&program, &x_from_ks(&program, ks))?;
        return Ok(Stage2Result {
            program,
            ks: ks.clone(),
            checks,
            infeasibility: None,
            failed: false,
        });
    }
    let out = stage2(input, h, &program, opts, log)?;
    let checks = certify_stage(&out.program, &out.x)?;
    let all_hold = checks.iter().all(|c| c.holds);
    let ks = ks_from(&out.program, &out.x, input.n);
    let (infeasibility, failed) = (out.infeasible, out.failed);
    Ok(Stage2Result {
        program,
        ks,
        checks,
        infeasibility: if all_hold { None } else { infeasibility },
        failed: !all_hold && failed,
    })
}

/// Solve (or verify) one robot: both stages, the certificate and the
/// verdict, with the programs the solver was given.
pub fn solve_robot(input: &RobotLmiInput, opts: SolveOptions) -> Result<Solved, LmiError> {
    admit(input)?;
    let one = solve_stage1(input, opts)?;
    finish(input, one, opts)
}

/// The checks before a solve: the input is valid and its problem is not
/// larger than the solver may attempt ([`super::size::check_size`]).
fn admit(input: &RobotLmiInput) -> Result<(), LmiError> {
    input.validate()?;
    super::size::check_size(input)
}

/// The rest of one robot's solve after stage 1 (`one`, possibly solved for
/// another robot with the same stage-1 problem): stage 2, the certificate
/// and the verdict.
fn finish(
    input: &RobotLmiInput,
    mut one: Stage1Result,
    opts: SolveOptions,
) -> Result<Solved, LmiError> {
    one.program.robot = input.name.clone();
    let mut log = one.log;
    let source = |fixed: bool| {
        if fixed {
            Source::Fixed
        } else {
            Source::Synthesised
        }
    };
    let mut solution = RobotSolution {
        name: input.name.clone(),
        degree: input.degree,
        status: Status::Certified,
        uncertainty: UncertaintyReport {
            method: input.uncertainty.method.clone(),
            blocks: input.lmi20_blocks(),
            reason: input.uncertainty.reason.clone(),
            cells: input.uncertainty.cells,
            cell_budget: input.uncertainty.cell_budget,
        },
        h: None,
        ks: None,
        gamma: one.gamma2.sqrt(),
        objective: input.objective,
        margin: input.margin,
        h_source: source(input.fixed_h.is_some()),
        ks_source: source(input.fixed_ks.is_some()),
        sync_gain: None,
        iterations: 0,
        runs: Vec::new(),
        lmis: one.checks,
        infeasibility: one.infeasibility,
        conservatism: one
            .margin20
            .filter(|_| one.h.iter().all(|v| v.is_finite()))
            .map(Conservatism::certified),
    };
    if solution.infeasibility.is_some() || one.failed {
        // No H to fix: stage 2 is not attempted.
        solution.status = if one.failed {
            Status::SolverFailed
        } else {
            Status::Infeasible
        };
        solution.h = one.h.iter().all(|v| v.is_finite()).then_some(one.h);
        solution.iterations = log.iterations;
        solution.runs = log.runs;
        let program = LmiProgram {
            robot: input.name.clone(),
            stage1: one.program,
            stage2: None,
        };
        return Ok(Solved { program, solution });
    }
    let two = solve_stage2(input, &one.h, opts, &mut log)?;
    solution.lmis.extend(two.checks);
    if two.infeasibility.is_some() {
        solution.infeasibility = two.infeasibility;
    }
    solution.status = if solution.lmis.iter().all(|c| c.holds) {
        Status::Certified
    } else if solution.infeasibility.is_some() {
        Status::Infeasible
    } else if two.failed {
        Status::SolverFailed
    } else {
        Status::Violated
    };
    if two.ks.iter().all(|v| v.is_finite()) {
        solution.sync_gain = Some(sync_gain(&input.name, &two.ks)?);
    }
    solution.h = Some(one.h);
    solution.ks = Some(two.ks);
    solution.iterations = log.iterations;
    solution.runs = log.runs;
    let program = LmiProgram {
        robot: input.name.clone(),
        stage1: one.program,
        stage2: Some(two.program),
    };
    Ok(Solved { program, solution })
}

/// For each input, the index of the first input with the same
/// [`RobotLmiInput::cache_key`]: the one whose solve it reuses in [`solve_all`].
pub fn dedup_plan(inputs: &[RobotLmiInput]) -> Vec<usize> {
    let (first, slots) = distinct(inputs.iter().map(RobotLmiInput::cache_key));
    slots.into_iter().map(|slot| first[slot]).collect()
}

/// The index of the first key of each distinct value (ascending), and for
/// every key the position of its value in that list.
fn distinct(keys: impl Iterator<Item = String>) -> (Vec<usize>, Vec<usize>) {
    let mut slot_of: BTreeMap<String, usize> = BTreeMap::new();
    let mut first = Vec::new();
    let slots = keys
        .enumerate()
        .map(|(i, key)| {
            let next = first.len();
            let slot = *slot_of.entry(key).or_insert(next);
            if slot == next {
                first.push(i);
            }
            slot
        })
        .collect();
    (first, slots)
}

/// The key of input `i` under `key`, or a key of its own when the input
/// is refused (`valid[i]` an error): a refused input shares nothing.
fn shared_key(valid: &[Result<(), LmiError>], i: usize, key: String) -> String {
    match valid[i] {
        Ok(()) => key,
        Err(_) => format!("invalid input {i}"),
    }
}

/// The distinct LMI problems among `inputs`, as [`solve_all`] solves them:
/// for each problem (in order of its first robot) the indices of the robots
/// that have it, ascending. Robots of one class have the same model data,
/// uncertainty box, controller settings and degree (the same
/// [`RobotLmiInput::cache_key`]), and get the same solution.
pub fn problem_classes(inputs: &[RobotLmiInput]) -> Vec<Vec<usize>> {
    // admission and keys in parallel, the classes in robot order (as in
    // `solve_all`)
    let valid: Vec<Result<(), LmiError>> = inputs.par_iter().map(admit).collect();
    let keys: Vec<String> = inputs
        .par_iter()
        .enumerate()
        .map(|(i, input)| shared_key(&valid, i, input.cache_key()))
        .collect();
    let (first, slots) = distinct(keys.into_iter());
    let mut classes = vec![Vec::new(); first.len()];
    for (i, slot) in slots.into_iter().enumerate() {
        classes[slot].push(i);
    }
    classes
}

/// Solve every robot. Each distinct stage-1 problem (by
/// [`RobotLmiInput::stage1_key`]) is solved once, and each distinct whole
/// problem (by [`RobotLmiInput::cache_key`]) once: robots that differ only
/// in their degree, H2, J or fixed Ks share stage 1. Distinct problems run
/// in parallel. Results in input order, each with its own name (in the
/// solution and in the programs).
pub fn solve_all(inputs: &[RobotLmiInput], opts: SolveOptions) -> Vec<Result<Solved, LmiError>> {
    // Admission and both keys of every robot in parallel (pure functions
    // of each input, collected in robot order), the classes in robot order.
    let valid: Vec<Result<(), LmiError>> = inputs.par_iter().map(admit).collect();
    let key = |i: usize, key: String| shared_key(&valid, i, key);
    let (stage1_keys, cache_keys): (Vec<String>, Vec<String>) = inputs
        .par_iter()
        .enumerate()
        .map(|(i, input)| {
            let stage1 = input.stage1_key();
            let whole = input.cache_key_from(stage1.clone());
            (key(i, stage1), key(i, whole))
        })
        .unzip();
    let (first1, slots1) = distinct(stage1_keys.into_iter());
    let stage1: Vec<Arc<Result<Stage1Result, LmiError>>> = first1
        .par_iter()
        .map(|&i| {
            Arc::new(match &valid[i] {
                Ok(()) => solve_stage1(&inputs[i], opts),
                Err(e) => Err(e.clone()),
            })
        })
        .collect();
    let (first, slots) = distinct(cache_keys.into_iter());
    // Each result is moved to its last user and cloned for the others
    // (`Arc::try_unwrap`), so that a fleet of distinct problems holds one
    // copy of each program, not three.
    let jobs: Vec<(usize, Arc<Result<Stage1Result, LmiError>>)> = first
        .iter()
        .map(|&i| (i, Arc::clone(&stage1[slots1[i]])))
        .collect();
    drop(stage1);
    let solved: Vec<Arc<Result<Solved, LmiError>>> = jobs
        .into_par_iter()
        .map(|(i, one)| {
            Arc::new(match owned(one) {
                Ok(one) => finish(&inputs[i], one, opts),
                Err(e) => Err(rename_err(e, &inputs[i].name)),
            })
        })
        .collect();
    let shared: Vec<Arc<Result<Solved, LmiError>>> = slots
        .iter()
        .map(|&slot| Arc::clone(&solved[slot]))
        .collect();
    drop(solved);
    inputs
        .iter()
        .zip(shared)
        .map(|(input, solved)| match owned(solved) {
            Ok(s) => Ok(s.renamed(&input.name)),
            Err(e) => Err(rename_err(e, &input.name)),
        })
        .collect()
}

/// The value of `shared`: moved out when this is its last reference,
/// cloned otherwise.
fn owned<T: Clone>(shared: Arc<T>) -> T {
    Arc::try_unwrap(shared).unwrap_or_else(|shared| (*shared).clone())
}

fn rename_err(e: LmiError, name: &str) -> LmiError {
    let name = name.to_string();
    match e {
        LmiError::ShapeMismatch {
            what,
            expected,
            found,
            ..
        } => LmiError::ShapeMismatch {
            robot: name,
            what,
            expected,
            found,
        },
        LmiError::NonFinite { what, value, .. } => LmiError::NonFinite {
            robot: name,
            what,
            value,
        },
        LmiError::OutOfRange {
            what,
            expected,
            found,
            ..
        } => LmiError::OutOfRange {
            robot: name,
            what,
            expected,
            found,
        },
        LmiError::NoVertices { .. } => LmiError::NoVertices { robot: name },
        LmiError::SolverSetup { stage, failure, .. } => LmiError::SolverSetup {
            robot: name,
            stage,
            failure,
        },
        LmiError::Eigen { label, .. } => LmiError::Eigen { robot: name, label },
        LmiError::TooLarge {
            stage,
            eq,
            order,
            degree,
            joints,
            variables,
            rows,
            estimated,
            ..
        } => LmiError::TooLarge {
            robot: name,
            stage,
            eq,
            order,
            degree,
            joints,
            variables,
            rows,
            estimated,
        },
        other => other,
    }
}

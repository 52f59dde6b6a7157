//! The model stage: from the checked IR to the symbolic and numeric models
//! every later stage uses.
//!
//! - [`SymbolicModel::lower`]: a checked [`ir::Model`] into an [`ExprPool`],
//!   with `coriolis = auto` derived by Christoffel symbols and `gravity =
//!   auto` from the potential;
//! - [`check_skew_symmetry`] (once per model) and [`check_robot`] (the
//!   inertia's positive definiteness over each robot's box): the model checks
//!   that need algebra, as diagnostics pointing at the model's source;
//! - [`robot_polytope`] and [`lmi_input`]: the vertex set of eq. 20 and the
//!   plain-number input of the LMI stage;
//! - [`network`]: the simulator's network, with the plant and the controller's
//!   model compiled to evaluation tapes ([`CompiledManipulator`]), the
//!   reference and its exact derivatives ([`CompiledReference`]) and the
//!   disturbances ([`ExprDisturbance`]);
//! - [`check_signals`]: the reference and the disturbances are finite on
//!   the simulation's grid.

pub mod chain;
mod error;
mod signals;
#[cfg(test)]
mod tests;

pub use error::ModelError;
pub use signals::{check_signals, MAX_SIGNAL_SAMPLES};

use crate::ir::{self, ExprNode, Func};
use crate::lmi::{RobotLmiInput, VertexInput};
use crate::polytope::{self, ParamRange, Polytope, PolytopeOptions, UncertaintyBox};
use crate::simulate::{
    self, AbcMut, Disturbance, Lane, LaneWorkspace, Manipulator, Network, Reference, RobotSpec,
    LANES,
};
use crate::symbolic::{self, ExprId, ExprPool, Interval, SharedPrograms, SymMatrix, Tape, Var};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::Arc;

/// A model's symbolic matrices in their own expression pool.
#[derive(Clone, Debug)]
pub struct SymbolicModel {
    /// The pool holding every expression.
    pub pool: ExprPool,
    /// Joint count n.
    pub joints: usize,
    /// Number of parameters (indexed like [`ir::Model::params`]).
    pub params: usize,
    /// The inertia matrix A(x).
    pub inertia: SymMatrix,
    /// The Coriolis matrix B(x, x'), written or derived.
    pub coriolis: SymMatrix,
    /// The gravity torque C(x), written or derived.
    pub gravity: Vec<ExprId>,
}

impl SymbolicModel {
    /// Lowers a checked model.
    pub fn lower(model: &ir::Model) -> Result<SymbolicModel, ModelError> {
        let n = model.joints.len();
        let mut pool = ExprPool::new();
        // Registered in declaration order, so that name i is parameter i.
        for param in &model.params {
            pool.param_named(&param.name);
        }
        let explicit = match &model.body {
            ir::ModelBody::Explicit(explicit) => explicit,
            ir::ModelBody::Chain(chain) => {
                let derived = chain::derive(&mut pool, &mut Lowering::default(), chain, model)?;
                return Ok(SymbolicModel {
                    pool,
                    joints: n,
                    params: model.params.len(),
                    inertia: derived.inertia,
                    coriolis: derived.coriolis,
                    gravity: derived.gravity,
                });
            }
        };
        let mut lowering = Lowering::default();
        let mut matrix =
            |pool: &mut ExprPool, rows: &[Vec<ir::Expr>]| -> Result<SymMatrix, ModelError> {
                let rows = rows
                    .iter()
                    .map(|r| {
                        r.iter()
                            .map(|e| lowering.lower(pool, e))
                            .collect::<Result<Vec<_>, _>>()
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                SymMatrix::from_rows(rows).map_err(|e| symbolic_error(model, e))
            };
        let inertia = matrix(&mut pool, &explicit.inertia)?;
        let coriolis = match &explicit.coriolis {
            ir::Coriolis::Explicit { entries, .. } => matrix(&mut pool, entries)?,
            ir::Coriolis::Auto(_) => symbolic::christoffel_coriolis(&mut pool, &inertia, n)
                .map_err(|e| symbolic_error(model, e))?,
        };
        let mut lowering = Lowering::default();
        let gravity = match &explicit.gravity {
            ir::Gravity::Explicit(entries) => entries
                .iter()
                .map(|e| lowering.lower(&mut pool, e))
                .collect::<Result<Vec<_>, _>>()?,
            ir::Gravity::FromPotential(p) => {
                let p = lowering.lower(&mut pool, p)?;
                symbolic::gravity_from_potential(&mut pool, p, n)
            }
            ir::Gravity::None => vec![pool.zero(); n],
        };
        Ok(SymbolicModel {
            pool,
            joints: n,
            params: model.params.len(),
            inertia,
            coriolis,
            gravity,
        })
    }

    /// Compiles A, B and C of `model` (the model this one was lowered
    /// from) with the parameters fixed to `values` into a manipulator the
    /// simulator can evaluate.
    pub fn compile(
        &self,
        values: &[f64],
        model: &ir::Model,
    ) -> Result<CompiledManipulator, ModelError> {
        let mut pool = self.pool.clone();
        let bound: Vec<Option<f64>> = values.iter().map(|v| Some(*v)).collect();
        let mut outputs: Vec<ExprId> =
            Vec::with_capacity(2 * self.joints * self.joints + self.joints);
        outputs.extend_from_slice(self.inertia.entries());
        outputs.extend_from_slice(self.coriolis.entries());
        outputs.extend_from_slice(&self.gravity);
        let outputs = pool.bind_params_many(&outputs, &bound);
        let n = self.joints as u32;
        let inputs: Vec<Var> = (0..n).map(Var::Q).chain((0..n).map(Var::Dq)).collect();
        let tape = Tape::compile(&pool, &outputs, &inputs).map_err(|e| symbolic_error(model, e))?;
        Ok(CompiledManipulator::new(tape, self.joints))
    }
}

impl SymbolicModel {
    /// Compiles A, B and C of `model` twice into one tape, with the
    /// parameters fixed to `plant` (a robot's true values) and to
    /// `estimate` (its identified values): what does not depend on the
    /// parameters (the trigonometry of the joint angles, ...) is one node
    /// of the shared pool, so it is computed once for both. Each output is
    /// the same expression as in [`SymbolicModel::compile`], so the values
    /// are bit-identical to two separate tapes.
    pub fn compile_pair(
        &self,
        plant: &[f64],
        estimate: &[f64],
        model: &ir::Model,
    ) -> Result<CompiledPair, ModelError> {
        let mut pool = self.pool.clone();
        let mut entries: Vec<ExprId> =
            Vec::with_capacity(2 * self.joints * self.joints + self.joints);
        entries.extend_from_slice(self.inertia.entries());
        entries.extend_from_slice(self.coriolis.entries());
        entries.extend_from_slice(&self.gravity);
        let bound = |values: &[f64]| values.iter().map(|v| Some(*v)).collect::<Vec<_>>();
        let mut outputs = pool.bind_params_many(&entries, &bound(plant));
        outputs.extend(pool.bind_params_many(&entries, &bound(estimate)));
        let n = self.joints as u32;
        let inputs: Vec<Var> = (0..n).map(Var::Q).chain((0..n).map(Var::Dq)).collect();
        let tape = Tape::compile(&pool, &outputs, &inputs).map_err(|e| symbolic_error(model, e))?;
        Ok(CompiledPair::new(tape, self.joints))
    }
}

/// A model's M(q), C(q, q') and G(q) at one state, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Dynamics {
    /// The inertia matrix, kg m^2.
    pub inertia: DMatrix<f64>,
    /// The Coriolis matrix, kg m^2/s.
    pub coriolis: DMatrix<f64>,
    /// The gravity torque, N m.
    pub gravity: DVector<f64>,
}

impl SymbolicModel {
    /// M, C and G with the parameters `values` at angles `q` (rad) and
    /// velocities `dq` (rad/s), one entry per joint each.
    pub fn dynamics_at(
        &self,
        values: &[f64],
        q: &[f64],
        dq: &[f64],
        model: &ir::Model,
    ) -> Result<Dynamics, ModelError> {
        let n = self.joints;
        if q.len() != n || dq.len() != n {
            return Err(symbolic_error(
                model,
                symbolic::SymbolicError::Shape {
                    expected: format!("{n} angles and {n} velocities"),
                    found: format!("{} and {}", q.len(), dq.len()),
                },
            ));
        }
        let compiled = self.compile(values, model)?;
        let mut dynamics = Dynamics {
            inertia: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
        };
        compiled.eval(
            q,
            dq,
            &mut dynamics.inertia,
            &mut dynamics.coriolis,
            &mut dynamics.gravity,
        );
        Ok(dynamics)
    }
}

/// Lowers IR expressions into a pool, sharing common subtrees (`let`s).
#[derive(Default)]
struct Lowering {
    memo: HashMap<*const ExprNode, ExprId>,
}

impl Lowering {
    fn lower(&mut self, pool: &mut ExprPool, expr: &ir::Expr) -> Result<ExprId, ModelError> {
        crate::stack::guarded(|| self.lower_unguarded(pool, expr))
    }

    fn lower_unguarded(
        &mut self,
        pool: &mut ExprPool,
        expr: &ir::Expr,
    ) -> Result<ExprId, ModelError> {
        let key = Arc::as_ptr(expr);
        if let Some(id) = self.memo.get(&key) {
            return Ok(*id);
        }
        let id = match &**expr {
            ExprNode::Const(c) => pool.constant(*c),
            ExprNode::Param(i) => pool.param(index(*i)),
            ExprNode::Joint(k) => pool.q(index(*k)),
            ExprNode::JointRate(k) => pool.dq(index(*k)),
            ExprNode::Time => pool.time(),
            ExprNode::Neg(a) => {
                let a = self.lower(pool, a)?;
                pool.neg(a)
            }
            ExprNode::Add(a, b)
            | ExprNode::Sub(a, b)
            | ExprNode::Mul(a, b)
            | ExprNode::Div(a, b) => {
                let (x, y) = (self.lower(pool, a)?, self.lower(pool, b)?);
                match &**expr {
                    ExprNode::Add(..) => pool.add(x, y),
                    ExprNode::Sub(..) => pool.sub(x, y),
                    ExprNode::Mul(..) => pool.mul(x, y),
                    _ => pool.div(x, y),
                }
            }
            ExprNode::Pow(a, b) => {
                let base = self.lower(pool, a)?;
                match **b {
                    ExprNode::Const(e) if e.fract() == 0.0 && e.abs() <= 64.0 => {
                        pool.powi(base, e as i32)
                    }
                    _ => {
                        let exponent = self.lower(pool, b)?;
                        pool.powf(base, exponent)
                    }
                }
            }
            ExprNode::Call(f, a) => {
                let a = self.lower(pool, a)?;
                match f {
                    Func::Sin => pool.sin(a),
                    Func::Cos => pool.cos(a),
                    Func::Sqrt => pool.sqrt(a),
                    Func::Exp => pool.exp(a),
                    Func::Tan => {
                        let (s, c) = (pool.sin(a), pool.cos(a));
                        pool.div(s, c)
                    }
                    Func::Abs => pool.abs(a),
                }
            }
            ExprNode::Noise { .. } => return Err(ModelError::NoiseInModel),
        };
        self.memo.insert(key, id);
        Ok(id)
    }
}

/// A symbolic failure while lowering or compiling `model`.
fn symbolic_error(model: &ir::Model, error: symbolic::SymbolicError) -> ModelError {
    ModelError::Symbolic {
        span: Some(model.span),
        what: format!("model `{}`", model.name),
        error,
    }
}

fn index(i: usize) -> u32 {
    u32::try_from(i).unwrap_or(u32::MAX)
}

/// The parameter values of a robot: true (`plant`) or identified.
pub fn param_values(robot: &ir::Robot, plant: bool) -> Vec<f64> {
    robot
        .params
        .iter()
        .map(|p| if plant { p.value } else { p.estimate })
        .collect()
}

/// The uncertainty box of a robot: intervals where given, the identified
/// value where the parameter is known exactly, joint limits where declared.
pub fn uncertainty_box(robot: &ir::Robot) -> UncertaintyBox {
    UncertaintyBox {
        params: robot
            .params
            .iter()
            .map(|p| match p.interval {
                Some((lo, hi)) => ParamRange::Uncertain(Interval::new(lo, hi)),
                None => ParamRange::Certain(p.estimate),
            })
            .collect(),
        joint_limits: robot
            .limits
            .iter()
            .map(|l| l.map(|(lo, hi)| Interval::new(lo, hi)))
            .collect(),
    }
}

/// The skew symmetry of `A'/2 - B` (docs/paper.md §1): an identity in the joint
/// variables that must hold for every parameter value; it is checked once per
/// model, sampling parameters over `robot`'s box.
pub fn check_skew_symmetry(
    sym: &SymbolicModel,
    model: &ir::Model,
    robot: &ir::Robot,
) -> Option<ModelError> {
    let mut pool = sym.pool.clone();
    let sbox = uncertainty_box(robot).sample_box(2.0);
    match symbolic::check_skew_symmetry(
        &mut pool,
        &sym.inertia,
        &sym.coriolis,
        &sbox,
        &symbolic::CheckOptions::default(),
    ) {
        Ok(symbolic::SkewCheck::Holds { .. }) => None,
        Ok(symbolic::SkewCheck::Fails {
            row,
            col,
            residual,
            witness,
        }) => {
            let entry = |i: usize, j: usize| match &model.body {
                ir::ModelBody::Explicit(ir::ExplicitModel {
                    coriolis: ir::Coriolis::Explicit { spans, .. },
                    ..
                }) => spans.get(i).and_then(|r| r.get(j)).copied(),
                ir::ModelBody::Explicit(ir::ExplicitModel {
                    coriolis: ir::Coriolis::Auto(span),
                    ..
                }) => Some(*span),
                ir::ModelBody::Chain(chain) => Some(chain.span),
            };
            let span = entry(row, col).unwrap_or(model.span);
            Some(ModelError::SkewSymmetry {
                span,
                other: entry(col, row).unwrap_or(span),
                model: model.name.clone(),
                i: row + 1,
                j: col + 1,
                residual,
                value: witness.residual,
            })
        }
        Err(e) => Some(symbolic_error(model, e)),
    }
}

/// The checks of one robot's inertia over its uncertainty box and every
/// joint angle (within its limits), given the robot's vertex set
/// `polytope`: positive definite (proved at the vertices, refuted by a
/// sampled real point), finite, and of a magnitude the LMI solve can take
/// beside the controller's weights (a warning). The same as
/// [`inertia_problems`] of [`check_inertia`].
pub fn check_robot(
    sym: &SymbolicModel,
    model: &ir::Model,
    robot: &ir::Robot,
    polytope: &Polytope,
) -> Vec<ModelError> {
    let checked = check_inertia(sym, model, &uncertainty_box(robot), polytope);
    inertia_problems(model, robot, polytope, &checked)
}

/// The positive-definiteness check of a model's inertia over one
/// uncertainty box: what every robot with that model and box shares.
#[derive(Clone, Debug)]
pub enum InertiaCheck {
    /// Positive definite by the chain's structure ([`proved_by_structure`]).
    ByStructure,
    /// Checked at the vertices of the box's vertex set.
    Checked(Result<polytope::PdCheck, polytope::PolytopeError>),
}

/// Checks the inertia of `model` over `ubox`, given its vertex set
/// `polytope` (a pure function of the model and the box).
pub fn check_inertia(
    sym: &SymbolicModel,
    model: &ir::Model,
    ubox: &UncertaintyBox,
    polytope: &Polytope,
) -> InertiaCheck {
    if positive_definite_by_structure(model, ubox) {
        return InertiaCheck::ByStructure;
    }
    InertiaCheck::Checked(polytope::check_positive_definite(
        &sym.pool,
        &sym.inertia,
        ubox,
        polytope,
        &polytope::PdOptions::default(),
    ))
}

/// A robot's diagnostics from the check of its model's inertia over its
/// box ([`check_inertia`]) and its vertex set `polytope`.
pub fn inertia_problems(
    model: &ir::Model,
    robot: &ir::Robot,
    polytope: &Polytope,
    checked: &InertiaCheck,
) -> Vec<ModelError> {
    let checked = match checked {
        InertiaCheck::ByStructure => {
            return check_scale(robot, polytope).into_iter().collect();
        }
        InertiaCheck::Checked(checked) => checked.clone(),
    };
    let mut problems = Vec::new();
    match checked {
        Ok(polytope::PdCheck::PositiveDefinite { .. }) => {
            problems.extend(check_scale(robot, polytope));
        }
        Ok(polytope::PdCheck::NotPositiveDefinite {
            point,
            min_eigenvalue,
            rounding_level,
        }) => {
            let at = describe_point(model, &point.params, &point.q);
            problems.push(if min_eigenvalue.is_finite() && min_eigenvalue > 0.0 {
                ModelError::InertiaIllConditioned {
                    span: robot.span,
                    robot: robot.name.clone(),
                    model: model.name.clone(),
                    at,
                    min_eigenvalue,
                    rounding_level,
                }
            } else if min_eigenvalue.is_finite() {
                ModelError::NotPositiveDefinite {
                    span: robot.span,
                    robot: robot.name.clone(),
                    model: model.name.clone(),
                    at,
                    min_eigenvalue,
                }
            } else {
                ModelError::InertiaNotFinite {
                    span: robot.span,
                    robot: robot.name.clone(),
                    model: model.name.clone(),
                    at,
                }
            });
        }
        Ok(polytope::PdCheck::Inconclusive {
            vertex,
            min_eigenvalue,
            ..
        }) => problems.push(ModelError::PositiveDefiniteUnproved {
            span: robot.span,
            robot: robot.name.clone(),
            vertex,
            min_eigenvalue,
        }),
        Err(error) => problems.push(ModelError::Polytope {
            span: robot.span,
            robot: robot.name.clone(),
            error,
        }),
    }
    problems
}

/// Largest ratio of the inertia's magnitude over the vertex set to the
/// controller's largest weight that [`check_robot`] accepts without a
/// warning. Measured on the paper's example (weights 3 to 6): the solve
/// certifies arm 1 with its masses in [1e13, 2e13] kg (ratio 4e11) and
/// fails numerically from [1e14, 2e14] kg (ratio 4e12); the warning starts
/// two decades below that.
pub const MAX_INERTIA_WEIGHT_RATIO: f64 = 1e10;

/// A warning when the inertia dwarfs the controller's weights: the LMIs
/// (20) then carry entries many orders of magnitude above those of (18) and
/// (19), which an interior-point solve in double precision cannot balance.
fn check_scale(robot: &ir::Robot, polytope: &Polytope) -> Option<ModelError> {
    let inertia = polytope
        .vertices
        .iter()
        .map(|v| v.matrix.amax())
        .fold(0.0, f64::max);
    let c = &robot.controller;
    let weights = [&c.k, &c.h1, &c.h2, &c.j]
        .iter()
        .map(|m| m.amax())
        .fold(0.0, f64::max);
    let ratio = inertia / weights;
    (ratio > MAX_INERTIA_WEIGHT_RATIO).then(|| ModelError::BadlyScaled {
        span: robot.span,
        robot: robot.name.clone(),
        inertia,
        weights,
    })
}

/// True when the inertia of a URDF chain is positive definite over the
/// whole box by its structure (see [`chain::axis_inertia_bounds`]): the
/// check stage keeps its masses and payload non-negative, so every link's
/// spatial inertia is positive semi-definite (a URDF tensor is checked at
/// load, scaled by a non-negative mass and shifted to a point), and each
/// link has positive inertia about its own axis.
/// True when the inertia of `robot`'s model is positive definite over its
/// box by the chain's structure (no vertex set needed).
pub fn proved_by_structure(model: &ir::Model, robot: &ir::Robot) -> bool {
    positive_definite_by_structure(model, &uncertainty_box(robot))
}

/// A proved floor of a URDF chain's inertia over a robot's whole box:
/// `M(q, θ) ⪰ mu I` for every joint angle and every parameter value
/// (docs/symbolic.md §7b). With `H = h I`, LMI (20) then holds at every
/// real plant when `2 h mu >= eps`.
#[derive(Clone, Debug, PartialEq)]
pub struct StructuralFloor {
    /// The floor `mu` (> 0), rounded down.
    pub mu: f64,
    /// Per link, base to tip: the proved lower bound `ι_k` of its
    /// rotational inertia's smallest eigenvalue about its centre of mass,
    /// at the box's lightest corner.
    pub link_floors: Vec<f64>,
}

/// Why a robot has no [`StructuralFloor`], in words (the reason of a
/// `uncertainty = structure` that cannot be used).
pub type NoStructuralFloor = String;

/// The structural floor of `robot`'s inertia (docs/symbolic.md §7b): for
/// a URDF chain of `n` revolute joints whose masses are non-negative over
/// the box, with `ι_k` the proved floor of link k's rotational inertia
/// about its centre of mass at the box's lightest corner (every mass
/// parameter at its lower end; a heavier link or a payload only adds
/// inertia), `mu = 1 / Σ_k c_k / ι_k` with `c_k = 1 + (4^(n-1-k) - 1) / 3`
/// (0-based k), rounded down.
pub fn structural_floor(
    model: &ir::Model,
    robot: &ir::Robot,
) -> Result<StructuralFloor, NoStructuralFloor> {
    let ir::ModelBody::Chain(chain) = &model.body else {
        return Err(format!("model `{}` is not a chain", model.name));
    };
    if !matches!(chain.source, ir::ChainSource::Urdf { .. }) {
        return Err(format!(
            "model `{}` is not a URDF chain (its inertia is written in the language)",
            model.name
        ));
    }
    let ubox = uncertainty_box(robot);
    let mut lightest = Vec::with_capacity(model.params.len());
    for (param, range) in model.params.iter().zip(&ubox.params) {
        let iv = range.interval();
        if param.dim == crate::units::Dim::MASS && iv.lo < 0.0 {
            return Err(format!("the mass `{}` can be negative", param.name));
        }
        lightest.push(Interval::point(iv.lo));
    }
    let floors = chain::rotational_floors(model, chain, &lightest)
        .map_err(|e| format!("its link inertias cannot be evaluated ({e})"))?;
    let n = floors.len();
    let mut sum = Interval::point(0.0);
    for (k, &floor) in floors.iter().enumerate() {
        if floor <= 0.0 {
            return Err(format!(
                "the link of joint `{}` has no proved rotational inertia about its centre of mass",
                model.joints.get(k).map_or("?", String::as_str)
            ));
        }
        // c_k = sum over the rows j >= k of column k of |W^-1|^2 (exact
        // in f64 for n < 26)
        let weight = 1.0 + (4f64.powi((n - 1 - k) as i32) - 1.0) / 3.0;
        let term = Interval::point(weight)
            .checked_div(Interval::point(floor))
            .map_err(|e| e.to_string())?;
        sum = sum.plus(term);
    }
    let mu = Interval::point(1.0)
        .checked_div(sum)
        .map_err(|e| e.to_string())?
        .lo;
    if !(mu > 0.0 && mu.is_finite()) {
        return Err("its floor is not a positive number".to_owned());
    }
    Ok(StructuralFloor {
        mu,
        link_floors: floors,
    })
}

fn positive_definite_by_structure(model: &ir::Model, ubox: &UncertaintyBox) -> bool {
    let ir::ModelBody::Chain(chain) = &model.body else {
        return false;
    };
    if !matches!(chain.source, ir::ChainSource::Urdf { .. }) {
        return false;
    }
    let params: Vec<Interval> = ubox.params.iter().map(ParamRange::interval).collect();
    let masses_nonnegative = model
        .params
        .iter()
        .zip(&params)
        .all(|(p, range)| p.dim != crate::units::Dim::MASS || range.lo >= 0.0);
    masses_nonnegative
        && chain::axis_inertia_bounds(model, chain, &params)
            .is_ok_and(|bounds| bounds.iter().all(|&b| b > 0.0))
}

fn describe_point(model: &ir::Model, params: &[f64], q: &[f64]) -> String {
    let mut parts: Vec<String> = model
        .params
        .iter()
        .zip(params)
        .map(|(p, v)| format!("{} = {}", p.name, crate::number::fixed(*v, 4)))
        .collect();
    parts.extend(
        model
            .joints
            .iter()
            .zip(q)
            .map(|(j, v)| format!("{j} = {:.2} deg", v.to_degrees())),
    );
    parts.join(", ")
}

/// The sound vertex set of eq. 20 for one robot of `model`, its atoms'
/// units filled in from the parameters' dimensions (angles in `rad`).
///
/// The robot's `uncertainty` setting chooses the form: `vertices` the vertex
/// set; `cube` the multi-affine form without vertices (for the matrix-cube
/// relaxation); `auto` the vertex set while the box has at most
/// [`polytope::cube::AUTO_VERTEX_LIMIT`] corners, the form otherwise (and
/// `structure` as `auto`: its LMI needs no set, the model checks and the
/// conservatism sampling use this one).
pub fn robot_polytope(
    sym: &SymbolicModel,
    model: &ir::Model,
    robot: &ir::Robot,
    options: &PolytopeOptions,
) -> Result<Polytope, ModelError> {
    polytope_for(
        sym,
        model,
        &uncertainty_box(robot),
        robot.controller.uncertainty,
        options,
    )
    .map_err(|error| ModelError::Polytope {
        span: robot.span,
        robot: robot.name.clone(),
        error,
    })
}

/// [`robot_polytope`] for a box and an `uncertainty` setting.
pub fn polytope_for(
    sym: &SymbolicModel,
    model: &ir::Model,
    ubox: &UncertaintyBox,
    method: ir::Uncertainty,
    options: &PolytopeOptions,
) -> Result<Polytope, polytope::PolytopeError> {
    let mut polytope = match method {
        ir::Uncertainty::Vertices => {
            polytope::build_polytope(&sym.pool, &sym.inertia, ubox, options)
        }
        ir::Uncertainty::Cube => polytope::build_form(&sym.pool, &sym.inertia, ubox, options),
        // the structural form needs no set: `auto`'s serves the model checks
        // and the conservatism sampling
        ir::Uncertainty::Auto | ir::Uncertainty::Structure => {
            let within = PolytopeOptions {
                vertex_limit: options
                    .vertex_limit
                    .min(polytope::cube::AUTO_VERTEX_LIMIT as usize),
                ..options.clone()
            };
            match polytope::build_polytope(&sym.pool, &sym.inertia, ubox, &within) {
                Err(polytope::PolytopeError::TooManyVertices { .. }) => {
                    polytope::build_form(&sym.pool, &sym.inertia, ubox, options)
                }
                other => other,
            }
        }
    }?;
    for atom in &mut polytope.atoms {
        atom.unit = match atom.kind {
            polytope::AtomKind::Parameter(i) => model
                .params
                .get(i as usize)
                .filter(|p| !p.dim.is_none())
                .map_or_else(String::new, |p| p.dim.suggested_unit()),
            polytope::AtomKind::Angle(_) => "rad".to_owned(),
            _ => String::new(),
        };
    }
    Ok(polytope)
}

/// The LMI stage's input for one robot (Theorem 2 with its degree N_i).
pub fn lmi_input(robot: &ir::Robot, degree: usize, polytope: &Polytope) -> RobotLmiInput {
    let c = &robot.controller;
    let vertices = polytope
        .vertices
        .iter()
        .enumerate()
        .map(|(index, v)| VertexInput {
            index,
            atom_values: polytope
                .atoms
                .iter()
                .map(|a| a.name.clone())
                .zip(v.atom_values.iter().copied())
                .collect(),
            d: v.matrix.clone(),
        })
        .collect();
    let mut input = controller_input(robot, degree, vertices);
    input.uncertainty = polytope::cube::choice(c.uncertainty, polytope);
    input.uncertainty.cell_budget = c.cells;
    if polytope.vertices.is_empty() {
        let cube = polytope::cube::affine_cube(polytope);
        input.cube = Some(crate::lmi::CubeInput {
            d0: cube.d0,
            variables: cube.variables.into_iter().map(|v| (v.name, v.d)).collect(),
        });
    }
    input
}

/// The LMI stage's input for one robot with (20) in its structural form
/// (docs/lmi-format.md §1e): `H = h I` and the one matrix `mu I` of the
/// robot's [`StructuralFloor`]; `reason` says why the method was taken.
pub fn structure_input(
    robot: &ir::Robot,
    degree: usize,
    floor: &StructuralFloor,
    reason: String,
) -> RobotLmiInput {
    let n = robot.controller.k.nrows();
    let floor_matrix = VertexInput {
        index: 0,
        atom_values: vec![("mu".to_owned(), floor.mu)],
        d: DMatrix::from_diagonal_element(n, n, floor.mu),
    };
    let mut input = controller_input(robot, degree, vec![floor_matrix]);
    input.scalar_h = true;
    input.uncertainty = crate::lmi::UncertaintyChoice {
        method: "structure".to_owned(),
        reason,
        cells: 1,
        cell_budget: 1,
    };
    input
}

/// A robot's controller settings as an LMI input over the given (20)
/// matrices.
fn controller_input(robot: &ir::Robot, degree: usize, vertices: Vec<VertexInput>) -> RobotLmiInput {
    let c = &robot.controller;
    let mut input = RobotLmiInput::new(
        robot.name.clone(),
        c.gamma,
        c.k.clone(),
        c.h1.clone(),
        c.h2.clone(),
        c.j.clone(),
        degree,
        vertices,
    );
    input.margin = c.margin;
    input.objective = match c.objective {
        ir::Objective::Feasible => crate::lmi::Objective::Feasible,
        ir::Objective::MinGamma => crate::lmi::Objective::MinGamma,
        ir::Objective::MaxSyncGain => crate::lmi::Objective::MaxSyncGain,
    };
    input.fixed_h = c.fixed_h.clone();
    input.fixed_ks = c.fixed_ks.clone();
    input
}

/// The simulator's network for a checked scenario, with synchronising
/// gains `ks` (one per robot). Each distinct (model, parameter values) is
/// compiled once and shared by the robots that have it (identical arms of
/// a fleet share their plant and their model), the distinct ones in
/// parallel; the first failure in robot order is returned.
pub fn network(
    scenario: &ir::Scenario,
    symbolic: &[SymbolicModel],
    ks: &[DMatrix<f64>],
) -> Result<Network, ModelError> {
    // The distinct (model, true values, identified values) to compile, in
    // order of first use.
    type Key = (usize, Vec<u64>, Vec<u64>);
    let mut first_use: HashMap<Key, usize> = HashMap::new();
    let mut distinct: Vec<(usize, Vec<f64>, Vec<f64>)> = Vec::new();
    let mut uses = Vec::with_capacity(scenario.robots.len());
    for robot in &scenario.robots {
        if robot.model >= symbolic.len() || robot.model >= scenario.models.len() {
            return Err(ModelError::NoiseInModel);
        }
        let (plant, estimate) = (param_values(robot, true), param_values(robot, false));
        let bits = |values: &[f64]| values.iter().map(|v| v.to_bits()).collect();
        let key = (robot.model, bits(&plant), bits(&estimate));
        uses.push(*first_use.entry(key).or_insert_with(|| {
            distinct.push((robot.model, plant, estimate));
            distinct.len() - 1
        }));
    }
    let mut compiled: Vec<CompiledPair> = distinct
        .par_iter()
        .map(|(model, plant, estimate)| {
            symbolic[*model].compile_pair(plant, estimate, &scenario.models[*model])
        })
        .collect::<Vec<_>>()
        .into_iter()
        .collect::<Result<_, _>>()?;
    // Robots of one model with other parameter values run one program with
    // their own constants, and copy their outputs by one table: one copy of
    // each in memory and in the caches.
    let mut programs = SharedPrograms::default();
    let mut orders: HashMap<Vec<u32>, Arc<[AbcOrder; 2]>> = HashMap::new();
    for pair in &mut compiled {
        programs.share(&mut pair.tape);
        let outputs = pair.tape.output_registers().to_vec();
        let shared = orders
            .entry(outputs)
            .or_insert_with(|| Arc::clone(&pair.orders));
        pair.orders = Arc::clone(shared);
    }
    let compiled: Vec<Arc<CompiledPair>> = compiled.into_iter().map(Arc::new).collect();
    let mut robots = Vec::with_capacity(scenario.robots.len());
    for (i, (robot, &pair)) in scenario.robots.iter().zip(&uses).enumerate() {
        let c = &robot.controller;
        let disturbance: Option<Arc<dyn Disturbance>> = if robot.disturbance.is_empty() {
            None
        } else {
            Some(Arc::new(ExprDisturbance {
                entries: robot.disturbance.clone(),
                robot: index(i),
            }))
        };
        robots.push(RobotSpec {
            name: robot.name.clone(),
            plant: Arc::new(PairHalf {
                pair: Arc::clone(&compiled[pair]),
                estimate: false,
            }),
            model: Arc::new(PairHalf {
                pair: Arc::clone(&compiled[pair]),
                estimate: true,
            }),
            k: c.k.clone(),
            beta: c.beta.clone(),
            ks: ks
                .get(i)
                .cloned()
                .unwrap_or_else(|| DMatrix::zeros(scenario.joints, scenario.joints)),
            h1: c.h1.clone(),
            h2: c.h2.clone(),
            j: c.j.clone(),
            gamma: c.gamma,
            x0: robot.x0.clone(),
            dx0: robot.dx0.clone(),
            disturbance,
            pair: Some(Arc::clone(&compiled[pair]) as Arc<dyn simulate::ManipulatorPair>),
        });
    }
    Ok(Network {
        robots,
        neighbours: scenario.graph.neighbours.clone(),
        reference: Arc::new(CompiledReference::new(&scenario.reference)?),
    })
}

/// A manipulator model compiled to an evaluation tape with its parameters
/// fixed: the production model path of the simulator. It holds no buffer:
/// each evaluator (one per robot and closed loop) owns its register file, a
/// [`simulate::Workspace`] from [`Manipulator::workspace`], so robots
/// stepped on several threads share nothing and take no lock.
#[derive(Debug)]
pub struct CompiledManipulator {
    tape: Tape,
    joints: usize,
    /// The output registers in the order of A, B, C.
    order: AbcOrder,
}

impl CompiledManipulator {
    fn new(tape: Tape, joints: usize) -> Self {
        let order = AbcOrder::new(tape.output_registers(), joints);
        CompiledManipulator {
            tape,
            joints,
            order,
        }
    }
}

/// Runs `tape` in `workspace` (a register file from [`Tape::registers`])
/// with the inputs written by `fill`; on failure (a workspace of another
/// tape) the whole file is NaN, and outputs beyond it read NaN, which the
/// simulator reports as a divergence.
fn run_tape(tape: &Tape, workspace: &mut simulate::Workspace, fill: impl FnOnce(&mut [f64])) {
    let regs = &mut workspace.values;
    let ran = regs.len() >= tape.n_inputs() && {
        fill(&mut regs[..tape.n_inputs()]);
        tape.run_in(regs).is_ok()
    };
    if !ran {
        regs.fill(f64::NAN);
    }
}

/// [`run_tape`] of a manipulator's tape (inputs `q`, then `dq`, of
/// `joints` each) at the state `(q, dq)`.
fn run_at_state(
    tape: &Tape,
    joints: usize,
    workspace: &mut simulate::Workspace,
    q: &[f64],
    dq: &[f64],
) {
    run_tape(tape, workspace, |inputs| {
        inputs[..joints].copy_from_slice(&q[..joints]);
        inputs[joints..2 * joints].copy_from_slice(&dq[..joints]);
    });
}

impl Manipulator for CompiledManipulator {
    fn joints(&self) -> usize {
        self.joints
    }

    /// Allocates a register file per call; the simulator uses
    /// [`Manipulator::eval_with`].
    fn eval(
        &self,
        q: &[f64],
        dq: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    ) {
        let mut workspace = self.workspace();
        self.eval_with(&mut workspace, q, dq, a, b, c);
    }

    fn workspace(&self) -> simulate::Workspace {
        simulate::Workspace {
            values: self.tape.registers(),
        }
    }

    fn eval_with(
        &self,
        workspace: &mut simulate::Workspace,
        q: &[f64],
        dq: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    ) {
        run_at_state(&self.tape, self.joints, workspace, q, dq);
        self.order.write_matrices(&workspace.values, a, b, c);
    }
}

/// The registers of one manipulator's outputs in the order of the
/// simulator's buffers: A and B column-major, then C (the tape's outputs
/// are A and B row-major, then C). Computed once per compiled model, so an
/// evaluation copies its outputs by one table instead of transposing them.
#[derive(Debug)]
struct AbcOrder {
    /// The registers; empty when the outputs have another shape than
    /// `2 n^2 + n`.
    registers: Vec<u32>,
    /// One past the highest register (a register file must be this long).
    end: usize,
}

impl AbcOrder {
    /// The order of `outputs` (A and B row-major, then C) for `n` joints.
    fn new(outputs: &[u32], n: usize) -> AbcOrder {
        let nn = n * n;
        let mut registers = Vec::with_capacity(outputs.len());
        if outputs.len() == 2 * nn + n {
            for matrix in [&outputs[..nn], &outputs[nn..2 * nn]] {
                // entry (i, j), row-major at i n + j, goes to j n + i
                registers.extend((0..nn).map(|k| matrix[(k % n) * n + k / n]));
            }
            registers.extend_from_slice(&outputs[2 * nn..]);
        }
        let end = registers.iter().map(|&r| r as usize + 1).max().unwrap_or(0);
        AbcOrder { registers, end }
    }

    /// [`AbcOrder::write`] into a [`Manipulator`]'s matrices.
    fn write_matrices(
        &self,
        regs: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    ) {
        let out = AbcMut {
            a: a.as_mut_slice(),
            b: b.as_mut_slice(),
            c: c.as_mut_slice(),
        };
        self.write(regs, out);
    }

    /// [`AbcOrder::write`] from a lane register file into a lane slab
    /// `out` of A, B (column-major), C: the same copy per lane, NaN in the
    /// same cases.
    fn write_lanes(&self, regs: &[Lane], out: &mut [Lane]) {
        if regs.len() >= self.end && out.len() == self.registers.len() && !out.is_empty() {
            for (v, &r) in out.iter_mut().zip(&self.registers) {
                *v = regs[r as usize];
            }
        } else {
            out.fill([f64::NAN; LANES]);
        }
    }

    /// Copies the outputs from `regs` into `out`; with outputs of another
    /// shape, buffers of another shape or a register file too short for
    /// them, the values are NaN (which the simulator reports as a
    /// divergence).
    #[inline]
    fn write(&self, regs: &[f64], out: AbcMut<'_>) {
        let AbcMut { a, b, c } = out;
        let (n, nn) = (c.len(), c.len() * c.len());
        let order = &self.registers;
        if regs.len() >= self.end && order.len() == 2 * nn + n && a.len() == nn && b.len() == nn {
            let (order_a, rest) = order.split_at(nn);
            let (order_b, order_c) = rest.split_at(nn);
            // the common joint counts with the lengths known (unrolled)
            macro_rules! known {
                ($n:literal) => {{
                    gather::<{ $n * $n }>(regs, order_a, a);
                    gather::<{ $n * $n }>(regs, order_b, b);
                    gather::<$n>(regs, order_c, c);
                }};
            }
            match n {
                1 => known!(1),
                2 => known!(2),
                3 => known!(3),
                6 => known!(6),
                7 => known!(7),
                _ => {
                    for (out, order) in [(a, order_a), (b, order_b), (c, order_c)] {
                        for (v, &r) in out.iter_mut().zip(order) {
                            *v = regs[r as usize];
                        }
                    }
                }
            }
        } else {
            a.fill(f64::NAN);
            b.fill(f64::NAN);
            c.fill(f64::NAN);
        }
    }
}

/// `out[i] = regs[order[i]]` for the first `LEN` entries, with the length
/// known at compile time (so the loop unrolls); `order` and `out` are at
/// least `LEN` long ([`AbcOrder::write`] checks it).
#[inline(always)]
fn gather<const LEN: usize>(regs: &[f64], order: &[u32], out: &mut [f64]) {
    let (order, out) = (&order[..LEN], &mut out[..LEN]);
    for k in 0..LEN {
        out[k] = regs[order[k] as usize];
    }
}

/// A robot's plant and identified model compiled to one tape
/// ([`SymbolicModel::compile_pair`]): the simulator's production path,
/// which evaluates the parameter-free subexpressions (the trigonometry of
/// the joint angles) once for both. Like [`CompiledManipulator`] it holds
/// no buffer.
#[derive(Debug)]
pub struct CompiledPair {
    tape: Tape,
    joints: usize,
    /// The plant's and the identified model's output registers in the
    /// order of A, B, C (shared, like the program, by the pairs whose
    /// outputs sit in the same registers).
    orders: Arc<[AbcOrder; 2]>,
}

impl CompiledPair {
    fn new(tape: Tape, joints: usize) -> Self {
        let outputs = tape.output_registers();
        let (plant, estimate) = outputs.split_at(outputs.len() / 2);
        let orders = Arc::new([
            AbcOrder::new(plant, joints),
            AbcOrder::new(estimate, joints),
        ]);
        CompiledPair {
            tape,
            joints,
            orders,
        }
    }

    /// Runs the tape in `workspace` at `(q, dq)`.
    fn run(&self, workspace: &mut simulate::Workspace, q: &[f64], dq: &[f64]) {
        run_at_state(&self.tape, self.joints, workspace, q, dq);
    }

    /// The output registers of the plant (`estimate = false`) or of the
    /// identified model, in the order of A, B, C.
    fn order(&self, estimate: bool) -> &AbcOrder {
        &self.orders[usize::from(estimate)]
    }
}

impl simulate::ManipulatorPair for CompiledPair {
    fn workspace(&self) -> simulate::Workspace {
        simulate::Workspace {
            values: self.tape.registers(),
        }
    }

    fn eval_pair_with(
        &self,
        workspace: &mut simulate::Workspace,
        q: &[f64],
        dq: &[f64],
        plant: AbcMut<'_>,
        model: AbcMut<'_>,
    ) {
        self.run(workspace, q, dq);
        self.order(false).write(&workspace.values, plant);
        self.order(true).write(&workspace.values, model);
    }

    /// The identity of the shared program: pairs running one program
    /// ([`SharedPrograms`]) have their outputs in the same registers, so
    /// also one [`AbcOrder`] each for the plant and the model.
    fn lane_class(&self) -> Option<usize> {
        Some(self.tape.program_identity())
    }

    /// The members' constants interleaved (constant register `r` of lane
    /// `l` is `members[l]`'s register `r`, [`Tape::constant_registers`]):
    /// the inputs and temporaries live in the caller's shared register
    /// file ([`CompiledPair::lane_registers`]), not here.
    fn lane_workspace(&self, members: [&simulate::Workspace; LANES]) -> LaneWorkspace {
        let constants = self.tape.constant_registers();
        let complete = members.iter().all(|m| m.values.len() >= constants.end);
        LaneWorkspace {
            values: if complete {
                constants
                    .map(|r| std::array::from_fn(|l| members[l].values[r]))
                    .collect()
            } else {
                Vec::new()
            },
        }
    }

    /// The tape's register file ([`Tape::register_file_len`]).
    fn lane_registers(&self) -> usize {
        self.tape.register_file_len()
    }

    /// The tape run once over the first `lanes` lanes
    /// ([`Tape::run_first_lanes_in`]; all of them from [`LANES`] on) in
    /// the first [`CompiledPair::lane_registers`] of `registers`, after
    /// the inputs and the lanes' constants are copied in, the outputs
    /// copied per lane as [`AbcOrder::write`] does; on failure (a work
    /// area of another program, or a register file too short) every
    /// output is NaN.
    fn eval_lanes_with(
        &self,
        workspace: &[Lane],
        registers: &mut [Lane],
        lanes: usize,
        inputs: &[Lane],
        out: &mut [Lane],
    ) {
        let n = 2 * self.joints;
        let constants = self.tape.constant_registers();
        let file = self.tape.register_file_len();
        let file_end = file.min(registers.len());
        let regs = &mut registers[..file_end];
        let ran = regs.len() == file
            && inputs.len() >= n
            && n <= constants.start
            && workspace.len() == constants.len()
            && {
                regs[..n].copy_from_slice(&inputs[..n]);
                regs[constants].copy_from_slice(workspace);
                match lanes {
                    ..=2 => self.tape.run_first_lanes_in::<2, LANES>(regs),
                    3 => self.tape.run_first_lanes_in::<3, LANES>(regs),
                    _ => self.tape.run_lanes_in(regs),
                }
                .is_ok()
            };
        if !ran {
            regs.fill([f64::NAN; LANES]);
        }
        let (plant, model) = out.split_at_mut(out.len() / 2);
        self.order(false).write_lanes(regs, plant);
        self.order(true).write_lanes(regs, model);
    }
}

/// The plant or the identified model of a [`CompiledPair`] on its own (for
/// the uses of a robot's plant or model outside the closed loop's joint
/// evaluation); it runs the whole tape and keeps its half.
#[derive(Debug)]
struct PairHalf {
    pair: Arc<CompiledPair>,
    estimate: bool,
}

impl Manipulator for PairHalf {
    fn joints(&self) -> usize {
        self.pair.joints
    }

    /// Allocates a register file per call; the simulator uses
    /// [`Manipulator::eval_with`].
    fn eval(
        &self,
        q: &[f64],
        dq: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    ) {
        let mut workspace = self.workspace();
        self.eval_with(&mut workspace, q, dq, a, b, c);
    }

    fn workspace(&self) -> simulate::Workspace {
        simulate::ManipulatorPair::workspace(&*self.pair)
    }

    fn eval_with(
        &self,
        workspace: &mut simulate::Workspace,
        q: &[f64],
        dq: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    ) {
        self.pair.run(workspace, q, dq);
        self.pair
            .order(self.estimate)
            .write_matrices(&workspace.values, a, b, c);
    }
}

/// The reference x_r(t) with its exact first and second derivatives,
/// compiled to one tape (register files owned by the caller, as for
/// [`CompiledManipulator`]).
#[derive(Debug)]
pub struct CompiledReference {
    tape: Tape,
    joints: usize,
}

impl CompiledReference {
    /// Compiles the per-joint reference expressions of `t`.
    pub fn new(reference: &[ir::Expr]) -> Result<Self, ModelError> {
        let mut pool = ExprPool::new();
        let mut lowering = Lowering::default();
        let r: Vec<ExprId> = reference
            .iter()
            .map(|e| lowering.lower(&mut pool, e))
            .collect::<Result<_, _>>()?;
        let dr: Vec<ExprId> = r.iter().map(|&e| pool.diff(e, Var::Time)).collect();
        let ddr: Vec<ExprId> = dr.iter().map(|&e| pool.diff(e, Var::Time)).collect();
        let outputs: Vec<ExprId> = r.iter().chain(&dr).chain(&ddr).copied().collect();
        let tape =
            Tape::compile(&pool, &outputs, &[Var::Time]).map_err(|error| ModelError::Symbolic {
                span: None,
                what: "the reference".to_owned(),
                error,
            })?;
        Ok(CompiledReference {
            tape,
            joints: reference.len(),
        })
    }
}

impl Reference for CompiledReference {
    fn joints(&self) -> usize {
        self.joints
    }

    /// Allocates a register file per call; the simulator uses
    /// [`Reference::eval_with`].
    fn eval(&self, t: f64, r: &mut [f64], dr: &mut [f64], ddr: &mut [f64]) {
        let mut workspace = self.workspace();
        self.eval_with(&mut workspace, t, r, dr, ddr);
    }

    fn workspace(&self) -> simulate::Workspace {
        simulate::Workspace {
            values: self.tape.registers(),
        }
    }

    fn eval_with(
        &self,
        workspace: &mut simulate::Workspace,
        t: f64,
        r: &mut [f64],
        dr: &mut [f64],
        ddr: &mut [f64],
    ) {
        let n = self.joints;
        run_tape(&self.tape, workspace, |inputs| inputs[0] = t);
        let regs = &workspace.values;
        let outputs = self.tape.output_registers();
        // the outputs are x_r, x_r', x_r'', n each
        for (block, values) in [r, dr, ddr].into_iter().enumerate() {
            let registers = outputs.get(block * n..).unwrap_or(&[]);
            for (v, &reg) in values.iter_mut().take(n).zip(registers) {
                *v = regs.get(reg as usize).copied().unwrap_or(f64::NAN);
            }
        }
    }
}

/// A disturbance given by expressions of `t`, with `noise(...)` terms drawn
/// from seeded zero-order-held Gaussian streams (reproducible from the seed).
#[derive(Clone, Debug)]
pub struct ExprDisturbance {
    entries: Vec<ir::Expr>,
    robot: u32,
}

impl Disturbance for ExprDisturbance {
    fn eval(&self, t: f64, w: &mut [f64]) {
        for (joint, (out, expr)) in w.iter_mut().zip(&self.entries).enumerate() {
            let sample = |sigma: f64, hold: f64, seed: u64| {
                let k = simulate::hold_interval(t, hold);
                sigma * simulate::standard_normal(seed, self.robot, joint, k)
            };
            let env = ir::Env {
                params: &[],
                joints: &[],
                rates: &[],
                time: t,
                noise: ir::Noise::Sampled(&sample),
            };
            // A scenario has no `let`s: its expressions are trees.
            *out = ir::eval(expr, &env, None);
        }
    }
}

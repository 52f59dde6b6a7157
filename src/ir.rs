//! The checked intermediate representation: every name resolved, every
//! quantity in SI units, every shape matching the model's joint count.
//!
//! This is the boundary type the later stages (symbolic models, polytope,
//! LMIs, simulation) consume. Model expressions stay symbolic ([`Expr`]);
//! everything a scenario states is a number or a matrix.

use crate::span::Span;
use crate::units::Dim;
use nalgebra::DMatrix;
use serde::Serialize;
use std::sync::Arc;

/// A checked scenario.
#[derive(Clone, Debug, Serialize)]
pub struct Scenario {
    /// Its name.
    pub name: String,
    /// Where it was declared.
    pub span: Span,
    /// The models its robots instantiate, in order of first use.
    pub models: Vec<Model>,
    /// The robots in declaration order.
    pub robots: Vec<Robot>,
    /// The communication graph over robot indices.
    pub graph: Graph,
    /// The joint count shared by every robot.
    pub joints: usize,
    /// The reference trajectory x_r(t), one expression of `t` per joint (rad).
    pub reference: Vec<Expr>,
    /// Where the reference's value was written.
    pub reference_span: Span,
    /// The simulation settings.
    pub simulation: Simulation,
    /// The campaign of `montecarlo` and `sweep` blocks, when there is one
    /// (docs/campaigns.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub campaign: Option<Campaign>,
}

/// A manipulator model (eq. 1), symbolic in its parameters and joints.
#[derive(Clone, Debug, Serialize)]
pub struct Model {
    /// Its name.
    pub name: String,
    /// Where it was declared.
    pub span: Span,
    /// Joint names, in order.
    pub joints: Vec<String>,
    /// Parameters each robot gives a value, in declaration order.
    pub params: Vec<ModelParam>,
    /// How the dynamics are given.
    pub body: ModelBody,
}

impl Model {
    /// The joint limits every robot of the model starts from (a URDF's
    /// `<limit>`s; `None` everywhere for a model written in the language).
    pub fn default_limits(&self) -> Vec<Option<(f64, f64)>> {
        match &self.body {
            ModelBody::Chain(chain) => chain.links.iter().map(|l| l.limit).collect(),
            ModelBody::Explicit(_) => vec![None; self.joints.len()],
        }
    }
}

/// The two ways a model gives its dynamics.
#[derive(Clone, Debug, Serialize)]
pub enum ModelBody {
    /// `model Name { ... }`: the matrices written out.
    Explicit(ExplicitModel),
    /// A serial chain (a `chain { }` DH table or a URDF file): the models
    /// stage derives the matrices from its links.
    Chain(Chain),
}

/// A model whose inertia, Coriolis and gravity terms are written out.
#[derive(Clone, Debug, Serialize)]
pub struct ExplicitModel {
    /// The inertia matrix A(x), `joints × joints`, entries in kg m^2.
    pub inertia: Vec<Vec<Expr>>,
    /// Where each inertia entry was written (row-major like `inertia`).
    pub inertia_spans: Vec<Vec<Span>>,
    /// The Coriolis matrix B(x, x').
    pub coriolis: Coriolis,
    /// The gravity torque C(x).
    pub gravity: Gravity,
}

/// A model parameter.
#[derive(Clone, Debug, Serialize)]
pub struct ModelParam {
    /// Its name (`payload_at.x` for a component of a vector parameter).
    pub name: String,
    /// Its dimension.
    pub dim: Dim,
    /// Where it was declared (for a URDF model: the `urdf(...)` call).
    pub span: Span,
    /// The value a robot that does not set the parameter gets (a URDF's
    /// masses, `payload = 0 kg`); `None`: every robot must set it.
    pub default: Option<f64>,
    /// True for a mass that may be zero (a payload, a massless link); other
    /// masses and lengths must be positive.
    pub zero_allowed: bool,
    /// For a component of a vector parameter (`payload_at = [x, y, z] m`):
    /// the vector's name and this component's index.
    pub component: Option<(String, usize)>,
}

/// A serial chain of revolute joints from a fixed base to a tip, the one
/// description DH tables and URDF files both become. Frames follow each
/// other base → joint 1 → link 1 → joint 2 → ...: joint `k` turns about
/// `axis` through the origin of the frame `pre` places in link `k - 1`'s
/// frame (the base for `k = 1`), by the angle `q_k + offset`; `post` then
/// places link `k`'s body frame in the turned joint frame.
#[derive(Clone, Debug, Serialize)]
pub struct Chain {
    /// One entry per joint, base to tip.
    pub links: Vec<ChainLink>,
    /// The gravitational acceleration in the base frame, m/s^2
    /// (`[0, 0, -9.81]` by default).
    pub gravity: [Expr; 3],
    /// Where the chain came from.
    pub source: ChainSource,
    /// The `urdf(...)` call or the `chain { }` block.
    pub span: Span,
}

/// The origin of a chain, for messages and `syncc dynamics`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChainSource {
    /// A DH table in the language.
    Dh(DhConvention),
    /// A URDF file.
    Urdf {
        /// The file, as resolved.
        path: String,
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
}

/// The two Denavit–Hartenberg conventions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DhConvention {
    /// Standard (distal) DH: `Rz(θ) Tz(d) Tx(a) Rx(α)`.
    Standard,
    /// Modified (proximal, Craig's) DH: `Rx(α) Tx(a) Rz(θ) Tz(d)`.
    Modified,
}

impl DhConvention {
    /// The word used in `.sync` files.
    pub fn keyword(self) -> &'static str {
        match self {
            DhConvention::Standard => "standard",
            DhConvention::Modified => "modified",
        }
    }
}

/// One joint of a chain and the link it moves.
#[derive(Clone, Debug, Serialize)]
pub struct ChainLink {
    /// The joint's name (the model's joint name).
    pub joint: String,
    /// The joint frame in the previous link's body frame, before turning.
    pub pre: Frame,
    /// The unit rotation axis in the joint frame.
    pub axis: [f64; 3],
    /// The angle added to the joint variable, rad.
    pub offset: Expr,
    /// The link's body frame in the turned joint frame.
    pub post: Frame,
    /// The link's inertia (with every body rigidly attached to it) in its
    /// body frame, about the frame's origin.
    pub inertia: SpatialInertia,
    /// The joint's limits in rad, when the source gives them.
    pub limit: Option<(f64, f64)>,
    /// The URDF joint's line, for messages.
    pub line: Option<u32>,
}

/// A rigid transform: `x_parent = rotation x_child + translation`.
#[derive(Clone, Debug, Serialize)]
pub struct Frame {
    /// The rotation matrix, row-major.
    pub rotation: [[Expr; 3]; 3],
    /// The translation, m.
    pub translation: [Expr; 3],
}

/// The mass distribution of a rigid body about a frame's origin, linear in
/// the masses: `m`, the first moment `h = m c` (c the centre of mass) and
/// the rotational inertia about the origin `I_O = I_c + m (|c|^2 1 - c c')`.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialInertia {
    /// Mass, kg.
    pub mass: Expr,
    /// First moment of mass, kg m.
    pub first_moment: [Expr; 3],
    /// Rotational inertia about the origin, kg m^2, row-major.
    pub rotational: [[Expr; 3]; 3],
}

/// How a model gives its Coriolis matrix.
#[derive(Clone, Debug, Serialize)]
pub enum Coriolis {
    /// Written out; entries in kg m^2/s, with their spans.
    Explicit {
        /// The entries, row-major.
        entries: Vec<Vec<Expr>>,
        /// Where each entry was written.
        spans: Vec<Vec<Span>>,
    },
    /// `coriolis = auto`: derived from the inertia by Christoffel symbols.
    Auto(Span),
}

/// How a model gives its gravity vector.
#[derive(Clone, Debug, Serialize)]
pub enum Gravity {
    /// Written out; entries in N m.
    Explicit(Vec<Expr>),
    /// Derived from the potential energy P(x) (J) as C_k = dP/dx_k.
    FromPotential(Expr),
    /// The model has no gravity (for example a horizontal arm).
    None,
}

/// A checked robot.
#[derive(Clone, Debug, Serialize)]
pub struct Robot {
    /// Its name.
    pub name: String,
    /// Where it was declared.
    pub span: Span,
    /// Index into [`Scenario::models`].
    pub model: usize,
    /// One entry per model parameter, in the model's order.
    pub params: Vec<RobotParam>,
    /// Joint limits in rad, one per joint (`None`: unlimited).
    pub limits: Vec<Option<(f64, f64)>>,
    /// Initial joint angles, rad.
    pub x0: Vec<f64>,
    /// Initial joint velocities, rad/s.
    pub dx0: Vec<f64>,
    /// The controller weights after per-robot overrides.
    pub controller: Controller,
    /// The external disturbance torque w_i(t), one expression per joint;
    /// empty when none is given.
    pub disturbance: Vec<Expr>,
    /// Where the disturbance's value was written, when one is given.
    pub disturbance_span: Option<Span>,
}

/// One parameter's values for one robot, in SI units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotParam {
    /// The true value (the simulated plant).
    pub value: f64,
    /// The identified value (the controller); the true value when no `est`.
    pub estimate: f64,
    /// The uncertainty interval covered by the LMIs; `None` means known exactly.
    pub interval: Option<(f64, f64)>,
}

/// Controller weights and LMI settings for one robot (Theorem 2).
#[derive(Clone, Debug, Serialize)]
pub struct Controller {
    /// The disturbance attenuation gamma_i > 0.
    pub gamma: f64,
    /// Tracking gain K_i (eq. 2), symmetric positive definite.
    pub k: DMatrix<f64>,
    /// Error weight beta (eq. 3), symmetric positive definite.
    pub beta: DMatrix<f64>,
    /// Output weight H_{i,1} (eq. 7).
    pub h1: DMatrix<f64>,
    /// Output weight H_{i,2} (eq. 7).
    pub h2: DMatrix<f64>,
    /// Output weight J_i (eq. 7).
    pub j: DMatrix<f64>,
    /// The margin eps every LMI is held to.
    pub margin: f64,
    /// What the LMI solve optimises.
    pub objective: Objective,
    /// How (20) covers the uncertainty box.
    pub uncertainty: Uncertainty,
    /// The most angle cells stage 1 may split the joint ranges into when
    /// (20) fails on fewer (`docs/lmi-format.md` §1d; 1: the box alone).
    pub cells: usize,
    /// A fixed synchronising gain to verify instead of synthesising.
    pub fixed_ks: Option<DMatrix<f64>>,
    /// A fixed storage matrix H to verify instead of synthesising.
    pub fixed_h: Option<DMatrix<f64>>,
    /// Where the settings were written, for diagnostics of later stages.
    pub spans: ControllerSpans,
}

/// Where a robot's controller settings were written (the block when a
/// setting took its default).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ControllerSpans {
    /// The `controller` block.
    pub block: Span,
    /// `gamma`'s value.
    pub gamma: Span,
    /// `margin`'s value.
    pub margin: Span,
    /// `Ks`'s value, when fixed.
    pub ks: Option<Span>,
    /// `H`'s value, when fixed.
    pub h: Option<Span>,
}

/// How LMI (20) covers the uncertainty box (docs/lmi-format.md, "Method
/// choice").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Uncertainty {
    /// Exact vertices while their count is at most
    /// `polytope::AUTO_VERTEX_LIMIT`, the matrix cube otherwise.
    #[default]
    Auto,
    /// Always the vertex set (refused above the vertex limit).
    Vertices,
    /// Always the matrix-cube relaxation.
    Cube,
    /// `H = h I` and the structural floor of a URDF chain's inertia
    /// (`models::structural_floor`; docs/lmi-format.md §1e).
    Structure,
}

/// The objective of the LMI solve (docs/paper.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Any feasible point.
    Feasible,
    /// The smallest gamma for which (18) and (20) hold.
    MinGamma,
    /// The largest synchronising gain (19) allows.
    MaxSyncGain,
}

impl Objective {
    /// The word used in `.sync` files.
    pub fn keyword(self) -> &'static str {
        match self {
            Objective::Feasible => "feasible",
            Objective::MinGamma => "min_gamma",
            Objective::MaxSyncGain => "max_sync_gain",
        }
    }
}

/// The undirected communication graph.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Graph {
    /// Edges `(a, b)` with `a < b`, sorted.
    pub edges: Vec<(usize, usize)>,
    /// Neighbours of each robot, sorted.
    pub neighbours: Vec<Vec<usize>>,
}

impl Graph {
    /// The degree |N_i| of robot `i`.
    pub fn degree(&self, i: usize) -> usize {
        self.neighbours.get(i).map_or(0, Vec::len)
    }
}

/// Simulation settings.
#[derive(Clone, Debug, Serialize)]
pub struct Simulation {
    /// Simulated time, s.
    pub duration: f64,
    /// Integration step (RK4) or output grid (Dormand–Prince), s.
    pub step: f64,
    /// The integrator.
    pub method: Method,
    /// Relative tolerance (Dormand–Prince).
    pub rtol: f64,
    /// Absolute tolerance (Dormand–Prince).
    pub atol: f64,
    /// Which pairs the metrics cover.
    pub pairs: PairSet,
}

/// Integrators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Classical fixed-step Runge–Kutta of order 4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with dense output.
    Dopri5,
}

/// Which robot pairs the synchronisation metrics cover.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PairSet {
    /// Pairs joined by an edge.
    Neighbours,
    /// Every pair.
    All,
}

/// A resolved expression in SI units, shared by reference.
pub type Expr = Arc<ExprNode>;

/// The nodes of a resolved expression.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum ExprNode {
    /// A number.
    Const(f64),
    /// The model parameter with this index.
    Param(usize),
    /// The joint angle x_k.
    Joint(usize),
    /// The joint velocity x'_k.
    JointRate(usize),
    /// Time, s.
    Time,
    /// `-a`.
    Neg(Expr),
    /// `a + b`.
    Add(Expr, Expr),
    /// `a - b`.
    Sub(Expr, Expr),
    /// `a * b`.
    Mul(Expr, Expr),
    /// `a / b`.
    Div(Expr, Expr),
    /// `a ^ b`.
    Pow(Expr, Expr),
    /// A function of one argument.
    Call(Func, Expr),
    /// Zero-order-held Gaussian noise (disturbances only).
    Noise {
        /// Standard deviation, in the signal's unit (SI).
        sigma: f64,
        /// Hold time, s.
        hold: f64,
        /// Seed of the generator.
        seed: u64,
    },
}

/// Functions of one argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Square root.
    Sqrt,
    /// Exponential.
    Exp,
    /// Absolute value.
    Abs,
}

impl Func {
    /// The function's name in `.sync` files.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Sqrt => "sqrt",
            Func::Exp => "exp",
            Func::Abs => "abs",
        }
    }

    /// Applies the function to a number.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => crate::trig::sin(x),
            Func::Cos => crate::trig::cos(x),
            Func::Tan => x.tan(),
            Func::Sqrt => x.sqrt(),
            Func::Exp => x.exp(),
            Func::Abs => x.abs(),
        }
    }
}

/// Values for evaluating an [`Expr`] numerically.
#[derive(Clone, Copy, Debug)]
pub struct Env<'a> {
    /// Parameter values, indexed like the model's parameters.
    pub params: &'a [f64],
    /// Joint angles.
    pub joints: &'a [f64],
    /// Joint velocities.
    pub rates: &'a [f64],
    /// Time.
    pub time: f64,
    /// How `noise(...)` terms evaluate.
    pub noise: Noise<'a>,
}

impl Env<'static> {
    /// No parameters, joints or rates (they evaluate to NaN), time 0 and
    /// noise at its mean: the environment of constant folding.
    pub const CONSTANT: Env<'static> = Env {
        params: &[],
        joints: &[],
        rates: &[],
        time: 0.0,
        noise: Noise::Mean,
    };
}

/// How `noise(sigma, hold, seed)` terms evaluate.
#[derive(Clone, Copy)]
pub enum Noise<'a> {
    /// As their mean, 0.
    Mean,
    /// As `sample(sigma, hold, seed)` at the environment's time.
    Sampled(&'a dyn Fn(f64, f64, u64) -> f64),
}

impl std::fmt::Debug for Noise<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Noise::Mean => "Mean",
            Noise::Sampled(_) => "Sampled",
        })
    }
}

/// Evaluates an expression: the one numeric evaluator of the IR (constant
/// folding, the check's sampled symmetry test and the simulator's
/// disturbances use it; the models are compiled to tapes instead). A
/// missing parameter or joint evaluates to NaN. With `memo`, each node of
/// the shared DAG is computed once (`let` bindings share subexpressions, so
/// a tree walk could take exponential time); without, the expression is
/// walked as a tree, allocation-free (for expressions without sharing, such
/// as a disturbance's). Deep expressions grow the stack on demand.
pub fn eval(expr: &ExprNode, env: &Env<'_>, memo: Option<&mut Memo<f64>>) -> f64 {
    crate::stack::guarded(|| eval_unguarded(expr, env, memo))
}

fn eval_unguarded(expr: &ExprNode, env: &Env<'_>, mut memo: Option<&mut Memo<f64>>) -> f64 {
    let key: *const ExprNode = expr;
    if let Some(v) = memo.as_deref().and_then(|m| m.seen.get(&key)) {
        return *v;
    }
    let get = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
    let mut go = |e: &ExprNode| eval(e, env, memo.as_deref_mut());
    let value = match expr {
        ExprNode::Const(c) => *c,
        ExprNode::Param(i) => get(env.params, *i),
        ExprNode::Joint(i) => get(env.joints, *i),
        ExprNode::JointRate(i) => get(env.rates, *i),
        ExprNode::Time => env.time,
        ExprNode::Neg(a) => -go(a),
        ExprNode::Add(a, b) => go(a) + go(b),
        ExprNode::Sub(a, b) => go(a) - go(b),
        ExprNode::Mul(a, b) => go(a) * go(b),
        ExprNode::Div(a, b) => go(a) / go(b),
        ExprNode::Pow(a, b) => go(a).powf(go(b)),
        ExprNode::Call(f, a) => f.apply(go(a)),
        ExprNode::Noise { sigma, hold, seed } => match env.noise {
            Noise::Mean => 0.0,
            Noise::Sampled(sample) => sample(*sigma, *hold, *seed),
        },
    };
    if let Some(m) = memo {
        m.seen.insert(key, value);
    }
    value
}

/// Memoised walks over the shared DAG of an expression: `let` bindings
/// share subexpressions, so a walk that treats the DAG as a tree could take
/// exponential time. Keys are node addresses, valid while the expressions
/// are alive.
#[derive(Debug, Default)]
pub struct Memo<T> {
    seen: std::collections::HashMap<*const ExprNode, T>,
}

impl<T: Copy> Memo<T> {
    /// An empty memo.
    pub fn new() -> Self {
        Memo {
            seen: std::collections::HashMap::new(),
        }
    }

    fn get_or(&mut self, expr: &Expr, compute: impl FnOnce(&mut Self) -> T) -> T {
        let key = Arc::as_ptr(expr);
        if let Some(v) = self.seen.get(&key) {
            return *v;
        }
        let v = compute(self);
        self.seen.insert(key, v);
        v
    }
}

fn children(expr: &ExprNode) -> [Option<&Expr>; 2] {
    match expr {
        ExprNode::Const(_)
        | ExprNode::Param(_)
        | ExprNode::Joint(_)
        | ExprNode::JointRate(_)
        | ExprNode::Time
        | ExprNode::Noise { .. } => [None, None],
        ExprNode::Neg(a) | ExprNode::Call(_, a) => [Some(a), None],
        ExprNode::Add(a, b)
        | ExprNode::Sub(a, b)
        | ExprNode::Mul(a, b)
        | ExprNode::Div(a, b)
        | ExprNode::Pow(a, b) => [Some(a), Some(b)],
    }
}

/// The depth of an expression's DAG (a leaf has depth 1).
pub fn depth(expr: &Expr, memo: &mut Memo<usize>) -> usize {
    crate::stack::guarded(|| depth_unguarded(expr, memo))
}

fn depth_unguarded(expr: &Expr, memo: &mut Memo<usize>) -> usize {
    memo.get_or(expr, |memo| {
        1 + children(expr)
            .into_iter()
            .flatten()
            .map(|c| depth(c, memo))
            .max()
            .unwrap_or(0)
    })
}

/// True when `expr` mentions a joint velocity anywhere.
pub fn mentions_rate(expr: &Expr, memo: &mut Memo<bool>) -> bool {
    crate::stack::guarded(|| mentions_rate_unguarded(expr, memo))
}

fn mentions_rate_unguarded(expr: &Expr, memo: &mut Memo<bool>) -> bool {
    memo.get_or(expr, |memo| {
        matches!(**expr, ExprNode::JointRate(_))
            || children(expr)
                .into_iter()
                .flatten()
                .any(|c| mentions_rate(c, memo))
    })
}

/// A campaign (docs/campaigns.md): the cartesian grid of `axes` (one point
/// when there is none) times the plants of `montecarlo` (the scenario's own
/// true plant when there is none).
#[derive(Clone, Debug, Serialize)]
pub struct Campaign {
    /// The Monte-Carlo draws.
    pub montecarlo: Option<MonteCarlo>,
    /// The sweep axes, in source order; the last varies fastest.
    pub axes: Vec<Axis>,
    /// Whether certified cases are simulated (`simulation = off` in the
    /// `sweep` block: solved only).
    pub simulate: bool,
    /// The first campaign block.
    pub span: Span,
}

impl Campaign {
    /// Its size ([`CampaignSize::of`]).
    pub fn size(&self) -> CampaignSize {
        CampaignSize::of(
            self.axes.iter().map(|a| a.values.len()),
            self.montecarlo.as_ref().map(|m| m.plants),
        )
    }
}

/// The size of a campaign: the one rule of how many grid points and cases
/// a sweep and a Monte-Carlo block make (the check stage bounds `cases`,
/// `syncc check` prints both, the campaign runner enumerates them). Exact
/// in `u128`, so a grid too large for `u64` is measured, not wrapped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CampaignSize {
    /// Grid points: the product of the axes' lengths (1 without axes).
    pub grid_points: u128,
    /// Cases: grid points times plants per point (1 without Monte-Carlo).
    pub cases: u128,
}

impl CampaignSize {
    /// The size of a grid with axes of `axis_lengths` and `plants` per
    /// point (`None`: the scenario's own plant).
    pub fn of(axis_lengths: impl Iterator<Item = usize>, plants: Option<u64>) -> CampaignSize {
        let grid_points = axis_lengths.fold(1u128, |acc, len| acc.saturating_mul(len as u128));
        CampaignSize {
            grid_points,
            cases: grid_points.saturating_mul(u128::from(plants.unwrap_or(1))),
        }
    }
}

/// `montecarlo { plants = N  seed = S  noise = sigma  hold = h  start = on_reference }`.
#[derive(Clone, Debug, Serialize)]
pub struct MonteCarlo {
    /// How many true plants to draw per grid point.
    pub plants: u64,
    /// The seed of every draw.
    pub seed: u64,
    /// Standard deviation (N m) of a zero-order-held Gaussian torque added
    /// on every joint of every robot, drawn per plant; `None`: no draw.
    pub disturbance: Option<f64>,
    /// Hold time of that torque, s.
    pub hold: f64,
    /// `start = on_reference`: every robot starts on the reference
    /// (x(0) = x_r(0), x'(0) = x_r'(0), so e(0) = 0 and the storage starts at
    /// zero, as the bound of γ assumes); `false`: the scenario's x0, dx0.
    pub from_reference: bool,
    /// The block.
    pub span: Span,
}

/// One sweep axis: the setting and its values, in order.
#[derive(Clone, Debug, Serialize)]
pub struct Axis {
    /// The setting varied.
    pub setting: AxisSetting,
    /// Its values (SI; a width as a fraction).
    pub values: Vec<AxisValue>,
    /// The axis.
    pub span: Span,
}

/// What a sweep axis varies (for every robot, replacing its own value).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisSetting {
    /// `gamma`.
    Gamma,
    /// `K`.
    K,
    /// `beta`.
    Beta,
    /// `H1`.
    H1,
    /// `H2`.
    H2,
    /// `J`.
    J,
    /// `margin`.
    Margin,
    /// `width`: every interval becomes `estimate ± width · |estimate|`.
    Width,
}

impl AxisSetting {
    /// Every axis, in the order the docs list them.
    pub const ALL: [AxisSetting; 8] = [
        AxisSetting::Gamma,
        AxisSetting::K,
        AxisSetting::Beta,
        AxisSetting::H1,
        AxisSetting::H2,
        AxisSetting::J,
        AxisSetting::Margin,
        AxisSetting::Width,
    ];

    /// The name written in `.sync` files.
    pub fn keyword(self) -> &'static str {
        match self {
            AxisSetting::Gamma => "gamma",
            AxisSetting::K => "K",
            AxisSetting::Beta => "beta",
            AxisSetting::H1 => "H1",
            AxisSetting::H2 => "H2",
            AxisSetting::J => "J",
            AxisSetting::Margin => "margin",
            AxisSetting::Width => "width",
        }
    }

    /// True for the axes whose values are n × n matrices.
    pub fn is_matrix(self) -> bool {
        matches!(
            self,
            AxisSetting::K | AxisSetting::Beta | AxisSetting::H1 | AxisSetting::H2 | AxisSetting::J
        )
    }
}

/// One value of an axis.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum AxisValue {
    /// A number (`gamma`, `margin`; `width` as a fraction).
    Scalar(f64),
    /// An n × n matrix.
    Matrix(DMatrix<f64>),
}

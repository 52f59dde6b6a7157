//! The plant interface the simulator integrates ([`Manipulator`], eq. 1;
//! production runs implement it with the compiled models of the model
//! stage), the caller-owned [`Workspace`] of its evaluation (so that robots
//! evaluated on several threads share no buffer and take no lock), and
//! [`FreePlant`], the unforced plant as an [`OdeSystem`] (its kinetic
//! energy is conserved without gravity: a check of integrators and models).

use nalgebra::{DMatrix, DVector};

use super::linalg::{cholesky_solve_in_place, gemv};
use super::ode::OdeSystem;
use super::SimulateError;

/// The work area of one evaluator of a [`Manipulator`] or a
/// [`super::Reference`] (e.g. a compiled model's register file): made once
/// by the model's `workspace()`, owned by the caller (one per robot and
/// closed loop in the simulator), reused for every evaluation. A model that
/// needs none leaves it empty.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    /// The model's scratch values; their meaning is the model's.
    pub values: Vec<f64>,
}

/// A manipulator model `A(x) x'' + B(x, x') x' + C(x) = tau + w` (eq. 1).
///
/// `eval` writes the inertia `A` (n x n, symmetric positive definite), the
/// Coriolis/centripetal matrix `B` (n x n) and the gravity torque `C` (n) at
/// joint angles `q` and velocities `dq`. The buffers are preallocated by the
/// caller with the right shapes; `eval` must overwrite every entry.
///
/// The simulator's hot path calls [`Manipulator::eval_with`] with a
/// [`Workspace`] it owns (from [`Manipulator::workspace`]), which must not
/// allocate; a model whose evaluation needs scratch memory keeps it there,
/// never behind a lock. The defaults suit a model that needs none.
pub trait Manipulator: Send + Sync {
    /// Number of joints `n`.
    fn joints(&self) -> usize;
    /// Evaluates `A(q)`, `B(q, dq)` and `C(q)` into the given buffers.
    fn eval(
        &self,
        q: &[f64],
        dq: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    );
    /// A fresh work area for [`Manipulator::eval_with`].
    fn workspace(&self) -> Workspace {
        Workspace::default()
    }
    /// [`Manipulator::eval`] with the caller's work area (from
    /// [`Manipulator::workspace`] of this model); must not allocate.
    fn eval_with(
        &self,
        workspace: &mut Workspace,
        q: &[f64],
        dq: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    ) {
        let _ = workspace;
        self.eval(q, dq, a, b, c)
    }
}

/// The buffers one evaluation of a manipulator writes: `A` and `B`
/// column-major (n x n each, `a[j n + i]` is entry (i, j)) and `C` (n).
pub struct AbcMut<'a> {
    /// The inertia matrix A, column-major.
    pub a: &'a mut [f64],
    /// The Coriolis matrix B, column-major.
    pub b: &'a mut [f64],
    /// The gravity torque C.
    pub c: &'a mut [f64],
}

/// How many robots of one lane class the closed loop evaluates at once
/// ([`ManipulatorPair::eval_lanes_with`]).
pub const LANES: usize = 4;

/// One value per lane.
pub type Lane = [f64; LANES];

/// What one lane evaluation ([`ManipulatorPair::eval_lanes_with`]) of
/// [`LANES`] pairs keeps of its own (e.g. the lanes' constants): made once
/// by [`ManipulatorPair::lane_workspace`], owned by the caller, read-only
/// while evaluating; its meaning is the model's. What an evaluation writes
/// lives in a register file the caller shares among its lane evaluations
/// ([`ManipulatorPair::lane_registers`]), so that each lane of robots
/// brings only its constants into the caches, not a file of temporaries.
#[derive(Debug, Clone, Default)]
pub struct LaneWorkspace {
    /// The model's values, one per lane.
    pub values: Vec<Lane>,
}

/// A robot's true plant and identified model evaluated together at the
/// same state, so that what does not depend on the parameters (the
/// trigonometry of the joint angles, and any other parameter-free
/// subexpression) is computed once per evaluation instead of twice.
///
/// It must write exactly the values that separate evaluations of the
/// robot's `plant` and `model` would (bit for bit): the closed loop uses it
/// instead of them when a robot has one ([`super::RobotSpec::pair`]).
pub trait ManipulatorPair: Send + Sync {
    /// A fresh work area for [`ManipulatorPair::eval_pair_with`].
    fn workspace(&self) -> Workspace;
    /// Evaluates the plant's A, B, C into `plant` and the model's into
    /// `model` at angles `q` and velocities `dq`; must not allocate.
    fn eval_pair_with(
        &self,
        workspace: &mut Workspace,
        q: &[f64],
        dq: &[f64],
        plant: AbcMut<'_>,
        model: AbcMut<'_>,
    );
    /// Pairs of one lane class (`Some`, equal) can be evaluated
    /// [`LANES`] at a time by [`ManipulatorPair::eval_lanes_with`] of any
    /// of them; `None` (the default): no lane evaluation.
    fn lane_class(&self) -> Option<usize> {
        None
    }
    /// A work area for [`ManipulatorPair::eval_lanes_with`] of the pairs
    /// whose work areas ([`ManipulatorPair::workspace`]) are `members`,
    /// lane `l` being `members[l]`'s pair (all of this pair's lane class).
    fn lane_workspace(&self, members: [&Workspace; LANES]) -> LaneWorkspace {
        let _ = members;
        LaneWorkspace::default()
    }
    /// The length of the register file [`ManipulatorPair::eval_lanes_with`]
    /// evaluates in (0, the default, for pairs without a lane class); a
    /// caller may share one file, of the longest length, among the lane
    /// evaluations of all its lane classes.
    fn lane_registers(&self) -> usize {
        0
    }
    /// Evaluates the first `lanes` pairs of a
    /// [`ManipulatorPair::lane_workspace`] (`workspace`: its values,
    /// wherever the caller keeps them) at once in the caller's
    /// `registers` (at least [`ManipulatorPair::lane_registers`] long; what
    /// they hold before is never read): `inputs` are `q` (n) then `dq`
    /// (n), a value per lane, and `out` receives per lane the plant's A, B
    /// (column-major), C, then the model's. Lane `l` below `lanes` must get
    /// exactly the values of [`ManipulatorPair::eval_pair_with`] of its
    /// pair; the values of the lanes from `lanes` on are unspecified (a
    /// lane with fewer robots than [`LANES`] need not compute its spare
    /// lanes); must not allocate. The default (for pairs without a lane
    /// class) writes NaN.
    fn eval_lanes_with(
        &self,
        workspace: &[Lane],
        registers: &mut [Lane],
        lanes: usize,
        inputs: &[Lane],
        out: &mut [Lane],
    ) {
        let _ = (workspace, registers, lanes, inputs);
        out.fill([f64::NAN; LANES]);
    }
}

/// The unforced plant `A x'' = -B x' - C` (tau = w = 0) as an [`OdeSystem`]
/// with state `[x, x']`; with `g = 0` it conserves kinetic energy.
pub struct FreePlant<'a> {
    plant: &'a dyn Manipulator,
    workspace: Workspace,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DVector<f64>,
    rhs: DVector<f64>,
    v: DVector<f64>,
}

impl<'a> FreePlant<'a> {
    /// Wraps `plant` with preallocated buffers.
    pub fn new(plant: &'a dyn Manipulator) -> Self {
        let n = plant.joints();
        FreePlant {
            plant,
            workspace: plant.workspace(),
            a: DMatrix::zeros(n, n),
            b: DMatrix::zeros(n, n),
            c: DVector::zeros(n),
            rhs: DVector::zeros(n),
            v: DVector::zeros(n),
        }
    }
}

impl OdeSystem for FreePlant<'_> {
    fn dim(&self) -> usize {
        2 * self.plant.joints()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimulateError> {
        let n = self.plant.joints();
        let (x, dx) = y.split_at(n);
        self.plant.eval_with(
            &mut self.workspace,
            x,
            dx,
            &mut self.a,
            &mut self.b,
            &mut self.c,
        );
        self.v.copy_from_slice(dx);
        // rhs = -B x' - C
        self.rhs.copy_from(&self.c);
        gemv(&mut self.rhs, -1.0, &self.b, &self.v, -1.0);
        if !cholesky_solve_in_place(&mut self.a, &mut self.rhs) {
            return Err(SimulateError::InertiaNotPositiveDefinite {
                robot: "plant".to_string(),
                time: t,
            });
        }
        dy[..n].copy_from_slice(dx);
        dy[n..].copy_from_slice(self.rhs.as_slice());
        Ok(())
    }
}

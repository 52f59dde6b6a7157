//! The network description ([`Network`], [`RobotSpec`]) and its closed loop
//! as an [`OdeSystem`] ([`ClosedLoop`]): true plants (eq. 1) driven by the
//! tracking controller with identified models (eq. 2) and, optionally, the
//! synchronising term (eq. 11). All per-robot buffers are allocated once,
//! each robot's model evaluations in its own work areas (no lock, nothing
//! shared between robots), and large networks are evaluated on all of
//! rayon's threads: every robot's arithmetic is the same whatever the
//! thread count or schedule, so the results are bit-identical.
//!
//! An evaluation is two passes over the robots (the errors e of all, then
//! each robot's coupling, models and acceleration), or, on several threads
//! and a sparse graph, one pass in which each robot recomputes its
//! neighbours' e from the state (the same operations, so the same values):
//! one fork-join and one sweep over the robots' memory per evaluation
//! instead of two. The reference is evaluated once per distinct time (the
//! two middle stages of an RK4 step share theirs).
//!
//! The robots are evaluated in blocks of consecutive ones
//! ([`robots_per_block`], the unit of parallel work). Within a block, robots of one lane
//! class ([`ManipulatorPair::lane_class`], e.g. the arms of a fleet whose
//! compiled models run one program) are evaluated [`LANES`] at a time:
//! their models in one lane evaluation and their inertia systems in one
//! lane solve, each lane with exactly its robot's operations (so the same
//! values), the interpreter's dispatch shared and the lanes' divisions
//! overlapped, and a lane of fewer robots computing only theirs; such
//! robots keep no register file of their own, and their lane only its
//! models' constants: the models run in one register file per block.
//!
//! What a pass reads of each robot lies in a few slabs in robot order
//! (docs/simulate.md, "The per-robot hot footprint"): every robot's values
//! in one ([`ClosedLoop::values`]), every lane's Ks and constants in one
//! per block ([`BlockLanes::values`]), the lanes' robots and disturbances
//! inline, and one pair per lane class runs all its lanes.

use std::ops::Range;
use std::sync::Arc;

use rayon::prelude::*;

use nalgebra::{DMatrix, DVector};

use super::linalg::{
    cholesky_solve, cholesky_solve_lanes, first_lanes, lane_mat_vec_add, mat_vec_add,
};
use super::model::{AbcMut, Lane, Manipulator, ManipulatorPair, Workspace, LANES};
use super::ode::OdeSystem;
use super::signal::{Disturbance, Reference};
use super::SimulateError;

/// One robot of the network: its true plant, the controller's identified
/// model, the gains and weights, and its initial state.
#[derive(Clone)]
pub struct RobotSpec {
    /// Display name (used in tables, CSV headers and diagnostics).
    pub name: String,
    /// The plant with its TRUE parameters (eq. 1).
    pub plant: Arc<dyn Manipulator>,
    /// The model with the IDENTIFIED parameters used by the controller
    /// (A^, B^, C^ in eq. 2).
    pub model: Arc<dyn Manipulator>,
    /// Tracking gain K (eq. 2), n x n.
    pub k: DMatrix<f64>,
    /// beta (eq. 3), n x n.
    pub beta: DMatrix<f64>,
    /// Synchronising gain Ks (eq. 11), n x n; ignored by the tracking-only run.
    pub ks: DMatrix<f64>,
    /// H1 weight of z (eq. 7), n x n.
    pub h1: DMatrix<f64>,
    /// H2 weight of z (eq. 7), n x n.
    pub h2: DMatrix<f64>,
    /// J weight of z (eq. 7), n x n.
    pub j: DMatrix<f64>,
    /// Attenuation level gamma_i (eq. 10); the report compares the observed
    /// ratio against gamma_i^2.
    pub gamma: f64,
    /// Initial joint angles (rad).
    pub x0: Vec<f64>,
    /// Initial joint velocities (rad/s).
    pub dx0: Vec<f64>,
    /// External disturbance torque w_i(t); `None` means zero.
    pub disturbance: Option<Arc<dyn Disturbance>>,
    /// The plant and the model evaluated together (sharing the
    /// trigonometry of the joint angles), giving exactly the values of
    /// `plant` and `model`; the closed loop then evaluates it once per
    /// evaluation instead of both. `None` evaluates them separately.
    pub pair: Option<Arc<dyn ManipulatorPair>>,
}

/// A network of robots following a common reference.
#[derive(Clone)]
pub struct Network {
    /// The robots, in a fixed order (their index is their identity).
    pub robots: Vec<RobotSpec>,
    /// `neighbours[i]` = N_i, the robots whose e_j robot i receives (eq. 11).
    pub neighbours: Vec<Vec<usize>>,
    /// The common reference x_r(t).
    pub reference: Arc<dyn Reference>,
}

/// Which closed loop to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Controller {
    /// Eq. 2 alone (Ks = 0).
    TrackingOnly,
    /// Eq. 2 plus the synchronising term of eq. 11.
    Synchronised,
}

impl Controller {
    /// Stable lowercase label (`tracking_only`, `synchronised`).
    pub fn label(self) -> &'static str {
        match self {
            Controller::TrackingOnly => "tracking_only",
            Controller::Synchronised => "synchronised",
        }
    }
}

impl Network {
    /// Number of joints per robot (that of the reference).
    pub fn joints(&self) -> usize {
        self.reference.joints()
    }

    /// Checks shapes, the graph and the numbers the run relies on.
    pub fn validate(&self) -> Result<(), SimulateError> {
        let n = self.joints();
        if self.robots.is_empty() {
            return Err(SimulateError::EmptyNetwork);
        }
        if n == 0 {
            return Err(SimulateError::Dimension {
                robot: "network".to_string(),
                what: "reference joints".to_string(),
                expected: 1,
                found: 0,
            });
        }
        if self.neighbours.len() != self.robots.len() {
            return Err(SimulateError::Dimension {
                robot: "network".to_string(),
                what: "neighbour lists".to_string(),
                expected: self.robots.len(),
                found: self.neighbours.len(),
            });
        }
        for (i, r) in self.robots.iter().enumerate() {
            let dim = |what: &str, expected: usize, found: usize| {
                if expected == found {
                    Ok(())
                } else {
                    Err(SimulateError::Dimension {
                        robot: r.name.clone(),
                        what: what.to_string(),
                        expected,
                        found,
                    })
                }
            };
            dim("plant joints", n, r.plant.joints())?;
            dim("model joints", n, r.model.joints())?;
            dim("initial angles", n, r.x0.len())?;
            dim("initial velocities", n, r.dx0.len())?;
            for (what, m) in [
                ("K", &r.k),
                ("beta", &r.beta),
                ("Ks", &r.ks),
                ("H1", &r.h1),
                ("H2", &r.h2),
                ("J", &r.j),
            ] {
                dim(&format!("rows of {what}"), n, m.nrows())?;
                dim(&format!("columns of {what}"), n, m.ncols())?;
                if m.iter().any(|v| !v.is_finite()) {
                    return Err(SimulateError::NonFiniteInput {
                        robot: r.name.clone(),
                        what: what.to_string(),
                    });
                }
            }
            if r.x0.iter().chain(&r.dx0).any(|v| !v.is_finite()) {
                return Err(SimulateError::NonFiniteInput {
                    robot: r.name.clone(),
                    what: "initial state".to_string(),
                });
            }
            if !r.gamma.is_finite() || r.gamma <= 0.0 {
                return Err(SimulateError::InvalidConfig {
                    what: format!("gamma of {}", r.name),
                    expected: "a positive finite number".to_string(),
                    found: r.gamma,
                });
            }
            for &j in &self.neighbours[i] {
                if j >= self.robots.len() || j == i {
                    return Err(SimulateError::Graph {
                        robot: r.name.clone(),
                        neighbour: j,
                        robots: self.robots.len(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The neighbouring pairs `(a, b)` with `a < b` (an edge in either
    /// direction), sorted; with `all` every pair of robots.
    pub fn pairs(&self, all: bool) -> Vec<(usize, usize)> {
        let n = self.robots.len();
        if all {
            return (0..n)
                .flat_map(|a| ((a + 1)..n).map(move |b| (a, b)))
                .collect();
        }
        let mut out: Vec<(usize, usize)> = self
            .neighbours
            .iter()
            .enumerate()
            .take(n)
            .flat_map(|(a, list)| {
                list.iter()
                    .filter(move |&&b| b != a && b < n)
                    .map(move |&b| (a.min(b), a.max(b)))
            })
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// The vectors (n each) and beta (n x n, column-major) of one robot's
/// values in [`ClosedLoop::values`], in their order: all that a robot
/// evaluated in a lane touches of its own (the rest of a robot evaluated
/// alone is its [`OwnParts`]).
struct Parts<'a> {
    x: &'a mut [f64],
    dx: &'a mut [f64],
    /// xbar = x - x_r (eq. 3).
    xbar: &'a mut [f64],
    dxbar: &'a mut [f64],
    /// e = xbar' + beta xbar (eq. 3).
    e: &'a mut [f64],
    /// q = x_r' - beta xbar.
    q: &'a mut [f64],
    /// q' = x_r'' - beta xbar'.
    qd: &'a mut [f64],
    /// sum_{j in N_i} (e_j - e_i).
    diff: &'a mut [f64],
    /// A neighbour's xbar and e, recomputed from the state in the one-pass
    /// evaluation.
    nb_xbar: &'a mut [f64],
    nb_e: &'a mut [f64],
    /// tau_s = Ks diff (eq. 11); zero for tracking only.
    ts: &'a mut [f64],
    /// tau (eq. 2).
    tau: &'a mut [f64],
    w: &'a mut [f64],
    /// d = w + (A^-A) q' + (B^-B) q + (C^-C) (eq. 4), only with outputs.
    d: &'a mut [f64],
    /// z = H1 e + H2 sum(e_i - e_j) + J tau_s (eq. 7), only with outputs.
    z: &'a mut [f64],
    /// A copy of the robot's beta (n x n).
    beta: &'a mut [f64],
}

/// Number of vectors in [`Parts`] (beta follows them).
const VECTORS: usize = 15;

/// Number of values of one robot in [`ClosedLoop::values`] ([`Parts`]).
#[inline(always)]
const fn robot_len(n: usize) -> usize {
    VECTORS * n + n * n
}

/// The values of block-local robot `k` among a block's `values`.
#[inline(always)]
fn robot_values(values: &mut [f64], n: usize, k: usize) -> &mut [f64] {
    &mut values[robot_len(n) * k..robot_len(n) * (k + 1)]
}

/// Where the vectors read outside the closed loop sit in a robot's values
/// (their rank among the vectors of [`Parts`]).
const X: usize = 0;
const DX: usize = 1;
const XBAR: usize = 2;
const E: usize = 4;
const Q: usize = 5;
const QD: usize = 6;
const DIFF: usize = 7;
#[cfg(test)]
const TS: usize = 10;
const TAU: usize = 11;
const W: usize = 12;
const D: usize = 13;
const Z: usize = 14;

/// Hands out the consecutive slices of `values` of the lengths asked for.
#[inline(always)]
fn slicer<'a>(values: &'a mut [f64]) -> impl FnMut(usize) -> &'a mut [f64] {
    let mut rest = values;
    move |len: usize| {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
        rest = tail;
        head
    }
}

impl<'a> Parts<'a> {
    /// Splits a robot's values ([`robot_len`] of them) into its parts;
    /// inlined, so with a literal `n` the offsets are constants.
    #[inline(always)]
    fn split(values: &'a mut [f64], n: usize) -> Parts<'a> {
        // One bounds check for the whole robot: with a literal `n` every
        // `take` below then has a constant length and needs none.
        let mut take = slicer(&mut values[..robot_len(n)]);
        Parts {
            x: take(n),
            dx: take(n),
            xbar: take(n),
            dxbar: take(n),
            e: take(n),
            q: take(n),
            qd: take(n),
            diff: take(n),
            nb_xbar: take(n),
            nb_e: take(n),
            ts: take(n),
            tau: take(n),
            w: take(n),
            d: take(n),
            z: take(n),
            beta: take(n * n),
        }
    }
}

/// The vectors (n each) and matrices (n x n, column-major) of a robot
/// evaluated alone besides its [`Parts`], in [`RobotModels::values`].
struct OwnParts<'a> {
    rhs: &'a mut [f64],
    c: &'a mut [f64],
    ch: &'a mut [f64],
    a: &'a mut [f64],
    b: &'a mut [f64],
    ah: &'a mut [f64],
    bh: &'a mut [f64],
    /// Scratch for A^ - A and B^ - B (differences first, so identical
    /// models give d = 0 exactly).
    dm: &'a mut [f64],
    /// Copies of the robot's gains K, Ks, H1, H2, J (so the hot path
    /// reads them from this block, not from six allocations of the spec).
    k: &'a mut [f64],
    ks: &'a mut [f64],
    h1: &'a mut [f64],
    h2: &'a mut [f64],
    j: &'a mut [f64],
}

/// Number of vectors and of matrices in [`OwnParts`].
const OWN_VECTORS: usize = 3;
const OWN_MATRICES: usize = 10;

impl<'a> OwnParts<'a> {
    /// Splits a robot's own values (`OWN_VECTORS n + OWN_MATRICES n^2` of
    /// them) into its parts, as [`Parts::split`].
    #[inline(always)]
    fn split(values: &'a mut [f64], n: usize) -> OwnParts<'a> {
        let mut take = slicer(values);
        let nn = n * n;
        OwnParts {
            rhs: take(n),
            c: take(n),
            ch: take(n),
            a: take(nn),
            b: take(nn),
            ah: take(nn),
            bh: take(nn),
            dm: take(nn),
            k: take(nn),
            ks: take(nn),
            h1: take(nn),
            h2: take(nn),
            j: take(nn),
        }
    }
}

/// Per-robot state besides its values: the work areas of a robot evaluated
/// alone, and its last failure (16 bytes, so the sweep over a block's
/// robots reads a few cache lines).
#[derive(Debug, Clone)]
pub(crate) struct RobotWork {
    /// The work areas of the robot's own model evaluations; `None` for a
    /// robot evaluated in a lane, whose [`LaneWork`] has them.
    models: Option<Box<RobotModels>>,
    /// Why this robot's last evaluation failed (read in robot order after
    /// the evaluation, so the first failing robot is reported).
    failure: Option<Box<SimulateError>>,
}

/// The work areas of one robot's own model evaluations.
#[derive(Debug, Clone)]
struct RobotModels {
    /// The [`OwnParts`], in their order.
    values: Vec<f64>,
    /// The plant's and the model's A, B, C for a robot without a joint
    /// evaluation ([`RobotSpec::pair`]), in the shapes of
    /// [`Manipulator::eval_with`]; copied into `values`.
    separate: Option<SeparateAbc>,
    /// The work areas of the plant's and the model's evaluations (or of
    /// their joint evaluation, [`RobotSpec::pair`]).
    plant_ws: Workspace,
    model_ws: Workspace,
    pair_ws: Workspace,
}

/// A, B, C of the plant and of the model as nalgebra buffers.
#[derive(Debug, Clone)]
struct SeparateAbc {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DVector<f64>,
    ah: DMatrix<f64>,
    bh: DMatrix<f64>,
    ch: DVector<f64>,
}

impl RobotWork {
    /// The work of `robot`; with `in_lanes` its models are evaluated by
    /// its chunk's [`LaneWork`], so it gets no work area of its own.
    fn new(n: usize, robot: &RobotSpec, in_lanes: bool) -> Self {
        let models = (!in_lanes).then(|| {
            let separate = robot.pair.is_none().then(|| {
                let v = || DVector::zeros(n);
                let m = || DMatrix::zeros(n, n);
                SeparateAbc {
                    a: m(),
                    b: m(),
                    c: v(),
                    ah: m(),
                    bh: m(),
                    ch: v(),
                }
            });
            let mut values = vec![0.0; OWN_VECTORS * n + OWN_MATRICES * n * n];
            let parts = OwnParts::split(&mut values, n);
            for (to, from) in [
                (parts.k, &robot.k),
                (parts.ks, &robot.ks),
                (parts.h1, &robot.h1),
                (parts.h2, &robot.h2),
                (parts.j, &robot.j),
            ] {
                to.copy_from_slice(from.as_slice());
            }
            Box::new(RobotModels {
                values,
                separate,
                plant_ws: match robot.pair {
                    Some(_) => Workspace::default(),
                    None => robot.plant.workspace(),
                },
                model_ws: match robot.pair {
                    Some(_) => Workspace::default(),
                    None => robot.model.workspace(),
                },
                pair_ws: robot
                    .pair
                    .as_ref()
                    .map_or_else(Workspace::default, |p| p.workspace()),
            })
        });
        RobotWork {
            models,
            failure: None,
        }
    }
}

/// One robot's values at the last evaluation, as the metrics and the
/// sinks read them ([`ClosedLoop::robot`]).
#[derive(Clone, Copy)]
pub(crate) struct RobotValues<'a> {
    values: &'a [f64],
    n: usize,
}

impl<'a> RobotValues<'a> {
    /// The vector of rank `k` among the [`Parts`].
    fn vector(&self, k: usize) -> &'a [f64] {
        &self.values[k * self.n..(k + 1) * self.n]
    }

    /// x at the last evaluation.
    pub fn x(&self) -> &'a [f64] {
        self.vector(X)
    }

    /// x' at the last evaluation.
    pub fn dx(&self) -> &'a [f64] {
        self.vector(DX)
    }

    /// xbar = x - x_r (eq. 3).
    pub fn xbar(&self) -> &'a [f64] {
        self.vector(XBAR)
    }

    /// e = xbar' + beta xbar (eq. 3).
    pub fn e(&self) -> &'a [f64] {
        self.vector(E)
    }

    /// tau_s = Ks sum_j (e_j - e_i) (eq. 11); zero for tracking only.
    #[cfg(test)]
    pub fn ts(&self) -> &'a [f64] {
        self.vector(TS)
    }

    /// tau (eq. 2).
    pub fn tau(&self) -> &'a [f64] {
        self.vector(TAU)
    }

    /// d (eq. 4), from the last evaluation with outputs.
    pub fn d(&self) -> &'a [f64] {
        self.vector(D)
    }

    /// z (eq. 7), from the last evaluation with outputs.
    pub fn z(&self) -> &'a [f64] {
        self.vector(Z)
    }
}

/// Below this many robots the closed loop is evaluated on the calling
/// thread: a fork-join costs a few microseconds, about the evaluation of
/// ten to twenty robots.
pub const PARALLEL_MIN_ROBOTS: usize = 64;

/// Whether a closed loop of `net` steps its robots in parallel: from
/// [`PARALLEL_MIN_ROBOTS`] robots on, with more than one thread.
pub(crate) fn steps_in_parallel(net: &Network) -> bool {
    net.robots.len() >= PARALLEL_MIN_ROBOTS && rayon::current_num_threads() > 1
}

/// The fewest robots per block ([`robots_per_block`]).
const MIN_ROBOTS_PER_BLOCK: usize = 32;

/// The most robots per block ([`robots_per_block`]).
const MAX_ROBOTS_PER_BLOCK: usize = 128;

/// The fewest blocks per thread a large network is cut into
/// ([`robots_per_block`]), so that rayon can balance the threads.
const BLOCKS_PER_THREAD: usize = 4;

/// Robots per block of a network of `robots` on `threads` threads: the
/// unit of parallel work (rayon splits no finer), and the robots among
/// which lanes of one class are formed. A fleet's few programs are
/// scattered over its members, so a larger block fills more of its lanes
/// (on ring-1000, blocks of 128 instead of 32 simulate in 1.23 s instead of
/// 1.35 s, docs/simulate.md), but a network must keep
/// [`BLOCKS_PER_THREAD`] blocks per thread: between
/// [`MIN_ROBOTS_PER_BLOCK`] and [`MAX_ROBOTS_PER_BLOCK`]. Each lane does
/// exactly its robot's operations, so the size changes no value.
fn robots_per_block(robots: usize, threads: usize) -> usize {
    (robots / (BLOCKS_PER_THREAD * threads.max(1)))
        .clamp(MIN_ROBOTS_PER_BLOCK, MAX_ROBOTS_PER_BLOCK)
}

/// The lanes of one block: its robots grouped by lane class, up to
/// [`LANES`] per lane, and the robots evaluated one by one (no lane class,
/// or alone in theirs).
struct BlockLanes {
    lanes: Vec<LaneWork>,
    /// The distinct weights of the block's lanes ([`LaneWeights`]): the
    /// lanes of robots with equal K, H1, H2, J (a fleet's, usually) read
    /// one copy of them.
    weights: Vec<LaneWeights>,
    /// Every lane's Ks (n x n, column-major) and models' constants
    /// ([`ManipulatorPair::lane_workspace`]), lane after lane
    /// ([`LaneWork::values`]): a pass over the block's lanes streams them.
    values: Vec<Lane>,
    /// The lanes' scratch (one lane at a time).
    scratch: LaneScratch,
    /// Block-local indices, ascending.
    single: Vec<usize>,
    /// Whether a robot of the block failed in the last evaluation (so the
    /// search for the first failure reads only such blocks' robots).
    failed: bool,
}

impl BlockLanes {
    /// The lanes of the block of robots `block`; a lane runs the pair of
    /// the first robot of its class in `programs` (one per lane class,
    /// added to on a new class), so that a pass reads a few pairs, not
    /// every lane's first robot's.
    fn new(n: usize, block: &[RobotSpec], programs: &mut Vec<ClassPair>) -> BlockLanes {
        let mut classes: Vec<(usize, Vec<usize>)> = Vec::new();
        let mut single = Vec::new();
        for (k, r) in block.iter().enumerate() {
            match r.pair.as_ref().and_then(|p| p.lane_class()) {
                Some(class) => match classes.iter_mut().find(|(c, _)| *c == class) {
                    Some((_, members)) => members.push(k),
                    None => classes.push((class, vec![k])),
                },
                None => single.push(k),
            }
        }
        let (mut lanes, mut weights, mut values) = (Vec::new(), Vec::new(), Vec::new());
        for (class, group) in classes
            .iter()
            .flat_map(|(class, members)| members.chunks(LANES).map(move |g| (*class, g)))
        {
            match (group, block[group[0]].pair.as_ref()) {
                ([_, _, ..], Some(pair)) => {
                    let pair = match programs.iter().find(|(c, _)| *c == class) {
                        Some((_, first)) => Arc::clone(first),
                        None => {
                            programs.push((class, Arc::clone(pair)));
                            Arc::clone(pair)
                        }
                    };
                    let (to, from) = (&mut weights, &mut values);
                    lanes.push(LaneWork::new(n, pair, group, block, to, from));
                }
                _ => single.extend_from_slice(group),
            }
        }
        single.sort_unstable();
        let registers = lanes
            .iter()
            .map(|lane| lane.pair.lane_registers())
            .max()
            .unwrap_or(0);
        BlockLanes {
            lanes,
            weights,
            values,
            scratch: LaneScratch::new(n, registers),
            single,
            failed: false,
        }
    }

    /// Whether block-local robot `k` is evaluated in a lane.
    fn in_lanes(&self, k: usize) -> bool {
        self.single.binary_search(&k).is_err()
    }
}

/// The joint work of up to [`LANES`] robots of one lane class in a block
/// (the spare lanes' constants and gains repeat the last robot's; they are
/// not computed).
struct LaneWork {
    /// The robots, block-local indices: the first `count` (2 to [`LANES`]).
    members: [usize; LANES],
    count: usize,
    /// The pair that runs the lane's program (of the first robot of its
    /// lane class, [`BlockLanes::new`]: every pair of the class runs it).
    pair: Arc<dyn ManipulatorPair>,
    /// The robots' disturbances (here, not read from the robots' specs).
    disturbances: [Option<Arc<dyn Disturbance>>; LANES],
    /// Where the robots' Ks (n x n) and then their pairs' lane work area
    /// ([`ManipulatorPair::lane_workspace`]: their constants; the rest of
    /// their evaluation is in the block's [`LaneScratch::registers`]) sit
    /// in the block's [`BlockLanes::values`].
    values: Range<usize>,
    /// Which of its block's [`BlockLanes::weights`] holds the robots' K,
    /// H1, H2, J.
    weights: usize,
}

/// A lane class and the pair of its first robot, which runs its lanes.
type ClassPair = (usize, Arc<dyn ManipulatorPair>);

/// The K, H1, H2, J (n x n each, column-major, in that order) of the robots
/// of a lane, a value per lane.
type LaneWeights = Vec<Lane>;

/// The values of one lane evaluation, reused by a block's lanes (so they
/// stay in the first-level cache while the lanes' own data streams past).
struct LaneScratch {
    /// The register file the lanes' models evaluate in
    /// ([`ManipulatorPair::lane_registers`], the longest of the block's).
    registers: Vec<Lane>,
    /// The models' inputs: x then x', a value per lane.
    inputs: Vec<Lane>,
    /// The models' outputs: the plant's A, B, C, then the model's.
    outputs: Vec<Lane>,
    /// The lanes' e, q, q', diff, tau_s, tau, w, d, z and the right-hand
    /// side of A x'' = ... (then the solution x''), n each, in that order.
    vectors: Vec<Lane>,
    /// The inertia A (column-major), factorised in place.
    a: Vec<Lane>,
    /// Scratch for A^ - A and B^ - B.
    dm: Vec<Lane>,
}

impl LaneScratch {
    fn new(n: usize, registers: usize) -> LaneScratch {
        let lanes = |len: usize| vec![[0.0; LANES]; len];
        LaneScratch {
            registers: lanes(registers),
            inputs: lanes(2 * n),
            outputs: lanes(2 * (2 * n * n + n)),
            vectors: lanes(LANE_VECTORS * n),
            a: lanes(n * n),
            dm: lanes(n * n),
        }
    }
}

/// Number of vectors in [`LaneWork::vectors`].
const LANE_VECTORS: usize = 10;

impl LaneWork {
    /// The lane work of the robots `members` of `block` (block-local
    /// indices, 2 to [`LANES`], with pairs of `pair`'s lane class); its
    /// weights are found in, or added to, the block's `weights`, its Ks
    /// and constants appended to the block's `values`.
    fn new(
        n: usize,
        pair: Arc<dyn ManipulatorPair>,
        members: &[usize],
        block: &[RobotSpec],
        weights: &mut Vec<LaneWeights>,
        values: &mut Vec<Lane>,
    ) -> LaneWork {
        let files: Vec<Workspace> = members
            .iter()
            .map(|&k| {
                block[k]
                    .pair
                    .as_ref()
                    .map_or_else(Workspace::default, |p| p.workspace())
            })
            .collect();
        let files = std::array::from_fn(|l| &files[l.min(files.len() - 1)]);
        let specs: [&RobotSpec; LANES] =
            std::array::from_fn(|l| &block[members[l.min(members.len() - 1)]]);
        let nn = n * n;
        let lanes_of = |gains: &[fn(&RobotSpec) -> &DMatrix<f64>]| -> Vec<Lane> {
            gains
                .iter()
                .flat_map(|gain| {
                    (0..nn).map(move |k| {
                        std::array::from_fn(|l| {
                            gain(specs[l])
                                .as_slice()
                                .get(k)
                                .copied()
                                .unwrap_or(f64::NAN)
                        })
                    })
                })
                .collect()
        };
        let own = lanes_of(&[|r| &r.k, |r| &r.h1, |r| &r.h2, |r| &r.j]);
        // equal weights: the same bits (no allocation per comparison)
        fn bits(w: &[Lane]) -> impl Iterator<Item = u64> + '_ {
            w.iter().flatten().map(|v| v.to_bits())
        }
        let index = match weights.iter().position(|w| bits(w).eq(bits(&own))) {
            Some(index) => index,
            None => {
                weights.push(own);
                weights.len() - 1
            }
        };
        let start = values.len();
        values.extend(lanes_of(&[|r| &r.ks]));
        values.extend(pair.lane_workspace(files).values);
        LaneWork {
            members: std::array::from_fn(|l| members[l.min(members.len() - 1)]),
            count: members.len(),
            disturbances: std::array::from_fn(|l| {
                members.get(l).and_then(|&k| block[k].disturbance.clone())
            }),
            pair,
            values: start..values.len(),
            weights: index,
        }
    }
}

/// Runs `$body` with `$k` bound to `$n`, as a literal for the joint counts
/// of common manipulators (1 to 3, 6, 7), so that the `#[inline(always)]`
/// kernels it calls are compiled with their loops unrolled and their bounds
/// checks removed; the arithmetic (and so every value) is the same for any
/// `n`.
macro_rules! with_joints {
    ($n:expr, |$k:ident| $body:expr) => {
        match $n {
            1 => {
                let $k = 1;
                $body
            }
            2 => {
                let $k = 2;
                $body
            }
            3 => {
                let $k = 3;
                $body
            }
            6 => {
                let $k = 6;
                $body
            }
            7 => {
                let $k = 7;
                $body
            }
            other => {
                let $k = other;
                $body
            }
        }
    };
}

/// Up to this many neighbours per robot on average, a parallel evaluation
/// is one pass in which each robot recomputes its neighbours' e (a few
/// operations per neighbour) instead of two passes with a fork-join each.
const ONE_PASS_MAX_MEAN_DEGREE: usize = 8;

/// The closed loop of a whole network as an [`OdeSystem`]; state layout:
/// robot i occupies `[x_i (n), x_i' (n)]` at offset `2 n i`.
pub struct ClosedLoop<'a> {
    net: &'a Network,
    sync: bool,
    n: usize,
    /// Every robot's [`Parts`] in one slab, robot after robot
    /// ([`robot_len`] values each): a pass over the robots streams it.
    values: Vec<f64>,
    work: Vec<RobotWork>,
    /// Robots per block ([`robots_per_block`]).
    block: usize,
    /// The lanes of each block of `block` robots.
    blocks: Vec<BlockLanes>,
    /// beta of every robot (n x n each, robot-major), read for the
    /// neighbours' e in the one-pass evaluation.
    betas: Vec<f64>,
    /// The neighbours of every robot in one list: robot i's are
    /// `neighbour_list[neighbour_start[i]..neighbour_start[i + 1]]`.
    neighbour_list: Vec<usize>,
    neighbour_start: Vec<usize>,
    /// e of every robot, robot-major: what each robot reads of its
    /// neighbours (eq. 11).
    e_all: Vec<f64>,
    xr: Vec<f64>,
    dxr: Vec<f64>,
    ddxr: Vec<f64>,
    reference_ws: Workspace,
    /// The time (bits) at which `xr`, `dxr`, `ddxr` were evaluated and
    /// found finite.
    reference_at: Option<u64>,
    parallel: bool,
    /// Parallel and one pass per evaluation (see the module comment).
    one_pass: bool,
}

impl<'a> ClosedLoop<'a> {
    /// Buffers for `net` under `controller`; call [`Network::validate`] first.
    pub fn new(net: &'a Network, controller: Controller) -> Self {
        let n = net.joints();
        let parallel = steps_in_parallel(net);
        let degrees: usize = net.neighbours.iter().map(Vec::len).sum();
        let block = robots_per_block(net.robots.len(), rayon::current_num_threads());
        let mut programs = Vec::new();
        let blocks: Vec<BlockLanes> = net
            .robots
            .chunks(block)
            .map(|block| BlockLanes::new(n, block, &mut programs))
            .collect();
        let work = net
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| RobotWork::new(n, r, blocks[i / block].in_lanes(i % block)))
            .collect();
        let mut values = vec![0.0; robot_len(n) * net.robots.len()];
        for (k, r) in net.robots.iter().enumerate() {
            let parts = Parts::split(robot_values(&mut values, n, k), n);
            parts.beta.copy_from_slice(r.beta.as_slice());
        }
        ClosedLoop {
            net,
            sync: controller == Controller::Synchronised,
            n,
            values,
            work,
            block,
            blocks,
            betas: net
                .robots
                .iter()
                .flat_map(|r| r.beta.as_slice().iter().copied())
                .collect(),
            neighbour_list: net.neighbours.iter().flatten().copied().collect(),
            neighbour_start: std::iter::once(0)
                .chain(net.neighbours.iter().scan(0, |end, list| {
                    *end += list.len();
                    Some(*end)
                }))
                .collect(),
            e_all: vec![0.0; n * net.robots.len()],
            xr: vec![0.0; n],
            dxr: vec![0.0; n],
            ddxr: vec![0.0; n],
            reference_ws: net.reference.workspace(),
            reference_at: None,
            parallel,
            one_pass: parallel && degrees <= ONE_PASS_MAX_MEAN_DEGREE * net.robots.len(),
        }
    }

    /// The values of robot `i` at the last evaluation.
    pub(crate) fn robot(&self, i: usize) -> RobotValues<'_> {
        let len = robot_len(self.n);
        RobotValues {
            values: &self.values[len * i..len * (i + 1)],
            n: self.n,
        }
    }

    /// The values of every robot at the last evaluation, in network order.
    pub(crate) fn robots(&self) -> impl Iterator<Item = RobotValues<'_>> {
        let n = self.n;
        self.values
            .chunks_exact(robot_len(n))
            .map(move |values| RobotValues { values, n })
    }

    /// The initial state `[x_1(0), x_1'(0), x_2(0), ...]`.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut y = Vec::with_capacity(2 * self.n * self.net.robots.len());
        for r in &self.net.robots {
            y.extend_from_slice(&r.x0);
            y.extend_from_slice(&r.dx0);
        }
        y
    }

    /// Evaluates the closed loop at `(t, y)`, writing `y'` into `dy`; with
    /// `outputs` also computes d_i and z_i into the work buffers.
    pub(crate) fn evaluate(
        &mut self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
        outputs: bool,
    ) -> Result<(), SimulateError> {
        let n = self.n;
        if self.reference_at != Some(t.to_bits()) {
            self.reference_at = None;
            self.net.reference.eval_with(
                &mut self.reference_ws,
                t,
                &mut self.xr,
                &mut self.dxr,
                &mut self.ddxr,
            );
            for (quantity, values) in [
                ("angle", &self.xr),
                ("velocity", &self.dxr),
                ("acceleration", &self.ddxr),
            ] {
                if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                    return Err(SimulateError::ReferenceNotFinite {
                        time: t,
                        joint: k + 1,
                        quantity,
                        value: values[k],
                    });
                }
            }
            self.reference_at = Some(t.to_bits());
        }
        let reference = (&self.xr[..], &self.dxr[..], &self.ddxr[..]);
        let robots = &self.net.robots;
        let (list, start) = (&self.neighbour_list[..], &self.neighbour_start[..]);
        let neighbours = |i: usize| &list[start[i]..start[i + 1]];
        let betas = &self.betas[..];
        let sync = self.sync;
        let block = self.block;
        let len = robot_len(n);
        // Pass 2 of the block whose first robot is `first`.
        let dynamics_of = |first: usize,
                           values: &mut [f64],
                           work: &mut [RobotWork],
                           lanes: &mut BlockLanes,
                           dy: &mut [f64]| {
            block_dynamics(
                n,
                values,
                work,
                lanes,
                &robots[first..],
                sync,
                t,
                outputs,
                dy,
            );
        };
        if self.one_pass {
            // Errors, the neighbours' errors recomputed, the rest.
            let step = |(c, (((values, work), lanes), dy)): (usize, Block<'_>)| {
                let first = c * block;
                for (k, v) in values.chunks_exact_mut(len).enumerate() {
                    let o = 2 * n * (first + k);
                    robot_errors(v, reference, &y[o..o + 2 * n], &mut []);
                    coupling_recomputed(n, v, betas, neighbours(first + k), reference, y);
                }
                dynamics_of(first, values, work, lanes, dy);
            };
            par_blocks(
                &mut self.values,
                &mut self.work,
                &mut self.blocks,
                dy,
                n,
                block,
            )
            .for_each(step);
        } else if self.parallel {
            // Pass 1: errors (eq. 3) and the auxiliary q, q'.
            let errors = |(i, (v, e)): (usize, (&mut [f64], &mut [f64]))| {
                let o = 2 * n * i;
                robot_errors(v, reference, &y[o..o + 2 * n], e);
            };
            self.values
                .par_chunks_exact_mut(len)
                .zip(self.e_all.par_chunks_mut(n))
                .enumerate()
                .with_min_len(block)
                .for_each(errors);
            // Pass 2: coupling, torques and accelerations.
            let e_all = &self.e_all[..];
            let dynamics = |(c, (((values, work), lanes), dy)): (usize, Block<'_>)| {
                let first = c * block;
                for (k, v) in values.chunks_exact_mut(len).enumerate() {
                    coupling(n, v, neighbours(first + k), e_all);
                }
                dynamics_of(first, values, work, lanes, dy);
            };
            par_blocks(
                &mut self.values,
                &mut self.work,
                &mut self.blocks,
                dy,
                n,
                block,
            )
            .for_each(dynamics);
        } else {
            // The two passes on this thread, the joint count a literal
            // for both (one dispatch per evaluation, not one per robot).
            let (values, e_all) = (&mut self.values[..], &mut self.e_all[..]);
            with_joints!(n, |n| serial_errors_and_coupling_n(
                n, values, e_all, reference, y, neighbours
            ));
            for (c, (((values, work), lanes), dy)) in self
                .values
                .chunks_mut(len * block)
                .zip(self.work.chunks_mut(block))
                .zip(self.blocks.iter_mut())
                .zip(dy.chunks_mut(2 * n * block))
                .enumerate()
            {
                dynamics_of(c * block, values, work, lanes, dy);
            }
        }
        let failed = self.blocks.iter().position(|b| b.failed);
        let first = failed.map_or(self.work.len(), |b| b * block);
        match self.work[first..].iter_mut().find_map(|w| w.failure.take()) {
            Some(failure) => Err(*failure),
            None => Ok(()),
        }
    }

    /// Fails with `diverged` if any robot's state is non-finite or beyond
    /// `bound` in absolute value.
    pub fn check_state(&self, t: f64, y: &[f64], bound: f64) -> Result<(), SimulateError> {
        let n = self.n;
        let robots = &self.net.robots;
        let state = &y[..(2 * n * robots.len()).min(y.len())];
        // One pass over the state; which robot and joint only on failure.
        let Some(at) = state.iter().position(|v| !v.is_finite() || v.abs() > bound) else {
            return Ok(());
        };
        let (robot, k) = (at / (2 * n), at % (2 * n));
        let what = if k < n { "angle" } else { "velocity" };
        Err(SimulateError::Diverged {
            robot: robots[robot].name.clone(),
            time: t,
            quantity: format!("{what} of joint {}", k % n + 1),
            value: state[at],
            bound,
        })
    }
}

/// Pass 1 for one robot: x, x' from its block `y` of the state, xbar,
/// e (eq. 3), q and q'; e also into `e_out` unless it is empty.
fn robot_errors(
    values: &mut [f64],
    reference: (&[f64], &[f64], &[f64]),
    y: &[f64],
    e_out: &mut [f64],
) {
    with_joints!(reference.0.len(), |n| robot_errors_n(
        n, values, reference, y, e_out
    ))
}

/// xbar = x - x_r and e = (x' - x_r') + beta xbar (eq. 3) of the robot
/// whose block of the state is `y`: the operations of [`robot_errors`],
/// in its order, so a neighbour's e recomputed here is its e bit for bit.
#[inline(always)]
fn tracking_error(
    n: usize,
    beta: &[f64],
    (xr, dxr): (&[f64], &[f64]),
    y: &[f64],
    xbar: &mut [f64],
    e: &mut [f64],
) {
    let (xr, dxr, y) = (&xr[..n], &dxr[..n], &y[..2 * n]);
    let (xbar, e) = (&mut xbar[..n], &mut e[..n]);
    for k in 0..n {
        xbar[k] = y[k] - xr[k];
        e[k] = y[n + k] - dxr[k];
    }
    mat_vec_add(n, e, 1.0, beta, xbar);
}

#[inline(always)]
fn robot_errors_n(
    n: usize,
    values: &mut [f64],
    (xr, dxr, ddxr): (&[f64], &[f64], &[f64]),
    y: &[f64],
    e_out: &mut [f64],
) {
    let (xr, dxr, ddxr) = (&xr[..n], &dxr[..n], &ddxr[..n]);
    let Parts {
        x,
        dx,
        xbar,
        dxbar,
        e,
        q,
        qd,
        beta,
        ..
    } = Parts::split(values, n);
    let beta = &*beta;
    x.copy_from_slice(&y[..n]);
    dx.copy_from_slice(&y[n..2 * n]);
    for k in 0..n {
        dxbar[k] = dx[k] - dxr[k];
        q[k] = dxr[k];
        qd[k] = ddxr[k];
    }
    tracking_error(n, beta, (xr, dxr), y, xbar, e);
    mat_vec_add(n, q, -1.0, beta, xbar);
    mat_vec_add(n, qd, -1.0, beta, dxbar);
    if !e_out.is_empty() {
        e_out[..n].copy_from_slice(e);
    }
}

/// sum_{j in N_i} (e_j - e_i) (eq. 11) into `w.diff`, the e_j read from
/// `e_all` (robot-major), for the robot of `values`.
fn coupling(n: usize, values: &mut [f64], neighbours: &[usize], e_all: &[f64]) {
    with_joints!(n, |n| coupling_n(n, values, neighbours, e_all))
}

#[inline(always)]
fn coupling_n(n: usize, values: &mut [f64], neighbours: &[usize], e_all: &[f64]) {
    let Parts { e, diff, .. } = Parts::split(values, n);
    diff.fill(0.0);
    for &j in neighbours {
        let ej = &e_all[j * n..(j + 1) * n];
        for k in 0..n {
            diff[k] += ej[k] - e[k];
        }
    }
}

/// The two passes' robot-by-robot part on the calling thread: every
/// robot's errors ([`robot_errors`], e into `e_all`), then every robot's
/// [`coupling`]; the same operations in the same order as the parallel
/// evaluation's. `values` are every robot's, in robot order.
#[inline(always)]
fn serial_errors_and_coupling_n<'n>(
    n: usize,
    values: &mut [f64],
    e_all: &mut [f64],
    reference: (&[f64], &[f64], &[f64]),
    y: &[f64],
    neighbours: impl Fn(usize) -> &'n [usize],
) {
    let len = robot_len(n);
    for (i, (v, e)) in values
        .chunks_exact_mut(len)
        .zip(e_all.chunks_exact_mut(n))
        .enumerate()
    {
        let o = 2 * n * i;
        robot_errors_n(n, v, reference, &y[o..o + 2 * n], e);
    }
    let e_all = &*e_all;
    for (i, v) in values.chunks_exact_mut(len).enumerate() {
        coupling_n(n, v, neighbours(i), e_all);
    }
}

/// [`coupling`] with each e_j recomputed from robot j's block of the state
/// `y` and its beta in `betas` ([`tracking_error`]): the same values,
/// without a pass that stores every robot's e first.
fn coupling_recomputed(
    n: usize,
    values: &mut [f64],
    betas: &[f64],
    neighbours: &[usize],
    (xr, dxr, _): (&[f64], &[f64], &[f64]),
    y: &[f64],
) {
    with_joints!(n, |n| {
        let Parts {
            e,
            diff,
            nb_xbar: xbar,
            nb_e: ej,
            ..
        } = Parts::split(values, n);
        diff.fill(0.0);
        for &j in neighbours {
            let o = 2 * n * j;
            let beta = &betas[n * n * j..n * n * (j + 1)];
            tracking_error(n, beta, (xr, dxr), &y[o..o + 2 * n], xbar, ej);
            for k in 0..n {
                diff[k] += ej[k] - e[k];
            }
        }
    })
}

/// The blocks of `block` robots (`n` joints) in parallel, numbered: their
/// values, work, lanes and blocks of the derivative `dy`.
fn par_blocks<'a>(
    values: &'a mut [f64],
    work: &'a mut [RobotWork],
    blocks: &'a mut [BlockLanes],
    dy: &'a mut [f64],
    n: usize,
    block: usize,
) -> impl IndexedParallelIterator<Item = (usize, Block<'a>)> {
    values
        .par_chunks_mut(robot_len(n) * block)
        .zip(work.par_chunks_mut(block))
        .zip(blocks.par_iter_mut())
        .zip(dy.par_chunks_mut(2 * n * block))
        .enumerate()
}

/// A block of robots as the evaluation's loops hand it over: their values
/// and work, the block's lanes, and their blocks of the derivative.
type Block<'a> = (
    ((&'a mut [f64], &'a mut [RobotWork]), &'a mut BlockLanes),
    &'a mut [f64],
);

/// Pass 2 for a block of robots (`robots` from the block's first on),
/// after [`coupling`]: the robots alone one by one ([`robot_dynamics`]),
/// then each lane ([`lane_dynamics_n`]); each robot's failure into its
/// work. The joint count is dispatched once here, so that each literal
/// `n` gets its own loop over the lanes (a loop shared by all of them
/// would compute the offsets of a variable `n` on every call).
#[allow(clippy::too_many_arguments)]
fn block_dynamics(
    n: usize,
    values: &mut [f64],
    work: &mut [RobotWork],
    lanes: &mut BlockLanes,
    robots: &[RobotSpec],
    sync: bool,
    t: f64,
    outputs: bool,
    dy: &mut [f64],
) {
    with_joints!(n, |n| block_dynamics_n(
        n, values, work, lanes, robots, sync, t, outputs, dy
    ))
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn block_dynamics_n(
    n: usize,
    values: &mut [f64],
    work: &mut [RobotWork],
    lanes: &mut BlockLanes,
    robots: &[RobotSpec],
    sync: bool,
    t: f64,
    outputs: bool,
    dy: &mut [f64],
) {
    for &k in &lanes.single {
        let (v, w) = (robot_values(values, n, k), &mut work[k]);
        let block = &mut dy[2 * n * k..2 * n * (k + 1)];
        w.failure = robot_dynamics(n, v, w, &robots[k], sync, t, outputs, block)
            .err()
            .map(Box::new);
    }
    let BlockLanes {
        lanes: list,
        weights,
        values: lane_values,
        scratch,
        ..
    } = lanes;
    for lane in list.iter() {
        let weights = &weights[lane.weights][..];
        // only as many lanes as the lane has robots are computed
        macro_rules! lane_with {
            ($active:expr) => {
                lane_dynamics_n::<$active>(
                    n,
                    values,
                    work,
                    lane,
                    weights,
                    lane_values,
                    scratch,
                    robots,
                    sync,
                    t,
                    outputs,
                    dy,
                )
            };
        }
        match lane.count {
            ..=2 => lane_with!(2),
            3 => lane_with!(3),
            _ => lane_with!(LANES),
        }
    }
    lanes.failed = work.iter().any(|w| w.failure.is_some());
}

/// Pass 2 for one robot, after [`coupling`]: its models, the torque
/// (eq. 2, + eq. 11 when `sync`), with `outputs` d and z (eqs. 4 and 7),
/// and its block `dy` of the derivative (eq. 1); `values` are its
/// [`Parts`].
#[allow(clippy::too_many_arguments)]
fn robot_dynamics(
    n: usize,
    values: &mut [f64],
    w: &mut RobotWork,
    r: &RobotSpec,
    sync: bool,
    t: f64,
    outputs: bool,
    dy: &mut [f64],
) -> Result<(), SimulateError> {
    // `RobotWork::new` gives every robot evaluated alone its work areas.
    let Some(own) = w.models.as_deref_mut() else {
        return Ok(());
    };
    with_joints!(n, |n| robot_dynamics_n(
        n, values, own, r, sync, t, outputs, dy
    ))
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn robot_dynamics_n(
    n: usize,
    values: &mut [f64],
    own: &mut RobotModels,
    r: &RobotSpec,
    sync: bool,
    t: f64,
    outputs: bool,
    dy: &mut [f64],
) -> Result<(), SimulateError> {
    robot_models(n, values, own, r);
    robot_forces_n(n, values, &mut own.values, r, sync, t, outputs)?;
    let Parts { x, dx, .. } = Parts::split(values, n);
    let OwnParts { a, rhs, .. } = OwnParts::split(&mut own.values, n);
    if !cholesky_solve(n, a, rhs) {
        return Err(solve_failure(r, t, x, dx));
    }
    dy[..n].copy_from_slice(dx);
    dy[n..2 * n].copy_from_slice(rhs);
    Ok(())
}

/// The plant's and the model's A, B, C of one robot at its x, x' into its
/// work `own` (its pair's joint evaluation, or the two separately).
#[inline(always)]
fn robot_models(n: usize, values: &mut [f64], own: &mut RobotModels, r: &RobotSpec) {
    let Parts { x: xs, dx: dxs, .. } = Parts::split(values, n);
    let (xs, dxs) = (&*xs, &*dxs);
    let RobotModels {
        values: own_values,
        separate,
        plant_ws,
        model_ws,
        pair_ws,
    } = own;
    let OwnParts {
        a,
        b,
        c,
        ah,
        bh,
        ch,
        ..
    } = OwnParts::split(own_values, n);
    match (&r.pair, separate.as_mut()) {
        (Some(pair), _) => pair.eval_pair_with(
            pair_ws,
            xs,
            dxs,
            AbcMut { a, b, c },
            AbcMut {
                a: ah,
                b: bh,
                c: ch,
            },
        ),
        (None, Some(m)) => {
            r.model
                .eval_with(model_ws, xs, dxs, &mut m.ah, &mut m.bh, &mut m.ch);
            r.plant
                .eval_with(plant_ws, xs, dxs, &mut m.a, &mut m.b, &mut m.c);
            for (to, from) in [
                (a, m.a.as_slice()),
                (b, m.b.as_slice()),
                (c, m.c.as_slice()),
                (ah, m.ah.as_slice()),
                (bh, m.bh.as_slice()),
                (ch, m.ch.as_slice()),
            ] {
                to.copy_from_slice(from);
            }
        }
        // `RobotWork::new` keeps the buffers of a robot without a pair.
        (None, None) => {}
    }
}

/// One robot's torques after its models and [`coupling`]: tau_s (eq. 11
/// when `sync`), tau (eq. 2), its disturbance, with `outputs` d and z
/// (eqs. 4 and 7), and the right-hand side `rhs` of A x'' = tau + w - B x'
/// - C (eq. 1); `values` are its [`Parts`], `own` its [`OwnParts`].
#[inline(always)]
fn robot_forces_n(
    n: usize,
    values: &mut [f64],
    own: &mut [f64],
    r: &RobotSpec,
    sync: bool,
    t: f64,
    outputs: bool,
) -> Result<(), SimulateError> {
    let Parts {
        dx: dxs,
        e,
        q,
        qd,
        diff,
        ts,
        tau,
        w: dist,
        d,
        z,
        ..
    } = Parts::split(values, n);
    let OwnParts {
        rhs,
        a,
        b,
        c,
        ah,
        bh,
        ch,
        dm,
        k: gain,
        ks,
        h1,
        h2,
        j: jw,
    } = OwnParts::split(own, n);
    let (gain, ks, h1, h2, jw) = (&*gain, &*ks, &*h1, &*h2, &*jw);
    let (dxs, e, q, qd, diff) = (&*dxs, &*e, &*q, &*qd, &*diff);
    let (a, b, c, ah, bh, ch) = (&*a, &*b, &*c, &*ah, &*bh, &*ch);
    ts.fill(0.0);
    if sync {
        mat_vec_add(n, ts, 1.0, ks, diff);
    }
    // tau = A^ q' + B^ q + C^ - K e + tau_s (eq. 2)
    for k in 0..n {
        tau[k] = ch[k] + ts[k];
    }
    mat_vec_add(n, tau, 1.0, ah, qd);
    mat_vec_add(n, tau, 1.0, bh, q);
    mat_vec_add(n, tau, -1.0, gain, e);
    disturbance_at(r.disturbance.as_ref(), r, t, dist)?;
    if outputs {
        // d = w + (A^ - A) q' + (B^ - B) q + (C^ - C) (eq. 4)
        for k in 0..n {
            d[k] = dist[k] + (ch[k] - c[k]);
        }
        let nn = n * n;
        for k in 0..nn {
            dm[k] = ah[k] - a[k];
        }
        mat_vec_add(n, d, 1.0, dm, qd);
        for k in 0..nn {
            dm[k] = bh[k] - b[k];
        }
        mat_vec_add(n, d, 1.0, dm, q);
        // z = H1 e + H2 sum_j (e_i - e_j) + J u, u = tau_s (eq. 7);
        // note sum_j (e_i - e_j) = -diff.
        z.fill(0.0);
        mat_vec_add(n, z, 1.0, h1, e);
        mat_vec_add(n, z, -1.0, h2, diff);
        mat_vec_add(n, z, 1.0, jw, ts);
    }
    // A x'' = tau + w - B x' - C (eq. 1)
    for k in 0..n {
        rhs[k] = tau[k] + dist[k] - c[k];
    }
    mat_vec_add(n, rhs, -1.0, b, dxs);
    Ok(())
}

/// The disturbance w of robot `robot` at `t` into `dist` (zero without
/// one), or why it cannot drive the plant: a value that is not finite
/// (only then is the robot's spec read, for its name).
fn disturbance_at(
    disturbance: Option<&Arc<dyn Disturbance>>,
    robot: &RobotSpec,
    t: f64,
    dist: &mut [f64],
) -> Result<(), SimulateError> {
    match disturbance {
        Some(d) => d.eval(t, dist),
        None => dist.fill(0.0),
    }
    match dist.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(SimulateError::DisturbanceNotFinite {
            robot: robot.name.clone(),
            time: t,
            joint: k + 1,
            value: dist[k],
        }),
        None => Ok(()),
    }
}

/// Why the inertia system of a robot at `(x, x')` has no solution: a
/// stage state that already blew up is a divergence, not a modelling
/// error.
fn solve_failure(r: &RobotSpec, t: f64, xs: &[f64], dxs: &[f64]) -> SimulateError {
    match xs.iter().chain(dxs).find(|v| !v.is_finite()) {
        Some(&value) => SimulateError::Diverged {
            robot: r.name.clone(),
            time: t,
            quantity: "state within a step".to_string(),
            value,
            bound: f64::INFINITY,
        },
        None => SimulateError::InertiaNotPositiveDefinite {
            robot: r.name.clone(),
            time: t,
        },
    }
}

/// [`robot_dynamics_n`] for the robots of a lane (`work`, `robots` and
/// `dy` those of its block): their disturbances robot by robot, then
/// their models in one lane evaluation, their torques lane by lane and
/// their inertia systems in one lane solve, then each robot's tau_s, tau
/// (with `outputs` d and z) and block of `dy`, or its failure. Each robot
/// gets exactly the operations of [`robot_dynamics_n`], so the same
/// values. Only the first `ACTIVE` lanes are computed (at least the lane's
/// robots, [`block_dynamics`] picks it): a lane of two robots does the
/// arithmetic and trigonometry of two, not of [`LANES`]. Every lane
/// vector is built whole from the robots' values (not
/// lane by lane into memory), so that reading it back is not stalled by
/// narrower stores still in flight.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn lane_dynamics_n<const ACTIVE: usize>(
    n: usize,
    values: &mut [f64],
    work: &mut [RobotWork],
    lane: &LaneWork,
    weights: &[Lane],
    lane_values: &[Lane],
    scratch: &mut LaneScratch,
    robots: &[RobotSpec],
    sync: bool,
    t: f64,
    outputs: bool,
    dy: &mut [f64],
) {
    let (nn, m) = (n * n, 2 * n * n + n);
    let LaneWork {
        members,
        count,
        pair,
        disturbances,
        values: at,
        ..
    } = lane;
    let LaneScratch {
        registers,
        inputs,
        outputs: abc,
        vectors,
        a,
        dm,
    } = scratch;
    let members = &members[..(*count).min(ACTIVE)];
    let Some(&last) = members.last() else {
        return;
    };
    for (&k, disturbance) in members.iter().zip(disturbances) {
        let Parts { w: dist, .. } = Parts::split(robot_values(values, n, k), n);
        work[k].failure = disturbance_at(disturbance.as_ref(), &robots[k], t, dist)
            .err()
            .map(Box::new);
    }
    let (inputs, abc) = (&mut inputs[..2 * n], &mut abc[..2 * m]);
    let (vectors, a, dm) = (
        &mut vectors[..LANE_VECTORS * n],
        &mut a[..nn],
        &mut dm[..nn],
    );
    let (e, rest) = vectors.split_at_mut(n);
    let (q, rest) = rest.split_at_mut(n);
    let (qd, rest) = rest.split_at_mut(n);
    let (diff, rest) = rest.split_at_mut(n);
    let (ts, rest) = rest.split_at_mut(n);
    let (tau, rest) = rest.split_at_mut(n);
    let (dist, rest) = rest.split_at_mut(n);
    let (d, rest) = rest.split_at_mut(n);
    let (z, rhs) = rest.split_at_mut(n);
    {
        // spare lanes (not computed) read the last robot
        let len = robot_len(n);
        let rows: [&[f64]; LANES] = std::array::from_fn(|l| {
            let k = members.get(l).copied().unwrap_or(last);
            &values[len * k..len * (k + 1)]
        });
        let lane_of = |rank: usize, j: usize| -> Lane {
            first_lanes::<ACTIVE, LANES>(|l| rows[l][rank * n + j])
        };
        for j in 0..n {
            inputs[j] = lane_of(X, j);
            inputs[n + j] = lane_of(DX, j);
            e[j] = lane_of(E, j);
            q[j] = lane_of(Q, j);
            qd[j] = lane_of(QD, j);
            diff[j] = lane_of(DIFF, j);
            dist[j] = lane_of(W, j);
        }
    }
    let (ks, constants) = lane_values[at.clone()].split_at(nn);
    pair.eval_lanes_with(constants, registers, ACTIVE, inputs, abc);
    let (e, q, qd, diff, dist) = (&*e, &*q, &*qd, &*diff, &*dist);
    let (plant, model) = abc.split_at(m);
    let (pa, rest) = plant.split_at(nn);
    let (pb, pc) = rest.split_at(nn);
    let (ah, rest) = model.split_at(nn);
    let (bh, ch) = rest.split_at(nn);
    let (gain, rest) = weights[..4 * nn].split_at(nn);
    let (h1, rest) = rest.split_at(nn);
    let (h2, jw) = rest.split_at(nn);
    ts.fill([0.0; LANES]);
    if sync {
        lane_mat_vec_add::<ACTIVE, LANES>(n, ts, 1.0, ks, diff);
    }
    // tau = A^ q' + B^ q + C^ - K e + tau_s (eq. 2)
    for k in 0..n {
        tau[k] = first_lanes::<ACTIVE, LANES>(|l| ch[k][l] + ts[k][l]);
    }
    lane_mat_vec_add::<ACTIVE, LANES>(n, tau, 1.0, ah, qd);
    lane_mat_vec_add::<ACTIVE, LANES>(n, tau, 1.0, bh, q);
    lane_mat_vec_add::<ACTIVE, LANES>(n, tau, -1.0, gain, e);
    if outputs {
        // d = w + (A^ - A) q' + (B^ - B) q + (C^ - C) (eq. 4)
        for k in 0..n {
            d[k] = first_lanes::<ACTIVE, LANES>(|l| dist[k][l] + (ch[k][l] - pc[k][l]));
        }
        for k in 0..nn {
            dm[k] = first_lanes::<ACTIVE, LANES>(|l| ah[k][l] - pa[k][l]);
        }
        lane_mat_vec_add::<ACTIVE, LANES>(n, d, 1.0, dm, qd);
        for k in 0..nn {
            dm[k] = first_lanes::<ACTIVE, LANES>(|l| bh[k][l] - pb[k][l]);
        }
        lane_mat_vec_add::<ACTIVE, LANES>(n, d, 1.0, dm, q);
        // z = H1 e + H2 sum_j (e_i - e_j) + J u, u = tau_s (eq. 7)
        z.fill([0.0; LANES]);
        lane_mat_vec_add::<ACTIVE, LANES>(n, z, 1.0, h1, e);
        lane_mat_vec_add::<ACTIVE, LANES>(n, z, -1.0, h2, diff);
        lane_mat_vec_add::<ACTIVE, LANES>(n, z, 1.0, jw, ts);
    }
    // A x'' = tau + w - B x' - C (eq. 1)
    for k in 0..n {
        rhs[k] = first_lanes::<ACTIVE, LANES>(|l| tau[k][l] + dist[k][l] - pc[k][l]);
    }
    lane_mat_vec_add::<ACTIVE, LANES>(n, rhs, -1.0, pb, &inputs[n..]);
    a.copy_from_slice(pa);
    let solved = cholesky_solve_lanes::<ACTIVE, LANES>(n, a, rhs);
    for (l, &k) in members.iter().enumerate() {
        let w = &mut work[k];
        let Parts {
            x,
            dx,
            ts: robot_ts,
            tau: robot_tau,
            d: robot_d,
            z: robot_z,
            ..
        } = Parts::split(robot_values(values, n, k), n);
        for j in 0..n {
            robot_ts[j] = ts[j][l];
            robot_tau[j] = tau[j][l];
        }
        if outputs {
            for j in 0..n {
                robot_d[j] = d[j][l];
                robot_z[j] = z[j][l];
            }
        }
        if w.failure.is_some() {
            continue;
        }
        if !solved[l] {
            w.failure = Some(Box::new(solve_failure(&robots[k], t, x, dx)));
            continue;
        }
        let block = &mut dy[2 * n * k..2 * n * (k + 1)];
        block[..n].copy_from_slice(dx);
        for j in 0..n {
            block[n + j] = rhs[j][l];
        }
    }
}

impl OdeSystem for ClosedLoop<'_> {
    fn dim(&self) -> usize {
        2 * self.n * self.net.robots.len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimulateError> {
        self.evaluate(t, y, dy, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `examples/paper.sync` through the front end and the model stage,
    /// with the synchronising gain `ks` for every arm.
    fn paper_network(ks: DMatrix<f64>) -> Network {
        let (_, checked) = crate::check::check_text(
            "paper.sync",
            include_str!("../../examples/paper.sync"),
            &crate::source::MemoryFiles::default(),
        );
        let scenario = match checked.map(|c| c.scenario) {
            Ok(Some(s)) => s,
            _ => panic!("the paper example does not check"),
        };
        let prepared = match crate::pipeline::prepare(
            scenario,
            &crate::polytope::PolytopeOptions::default(),
        ) {
            Ok(p) => p,
            Err(e) => panic!("{e:?}"),
        };
        match crate::models::network(
            &prepared.scenario,
            &prepared.symbolic,
            &[ks.clone(), ks.clone(), ks],
        ) {
            Ok(n) => n,
            Err(e) => panic!("{e:?}"),
        }
    }

    /// The implemented eq. 2 + eq. 1 must reproduce the closed loop of eq. 4
    /// with the computed d: A e' = -(B + K) e + d + tau_s, and z must equal
    /// eq. 12's form H1 e + (H2 - J Ks) sum_j (e_i - e_j).
    #[test]
    fn closed_loop_matches_eq4_and_eq12() {
        let mut net = paper_network(DMatrix::from_row_slice(2, 2, &[1.2, -0.3, 0.4, 1.7]));
        net.robots[1].disturbance = Some(Arc::new(crate::simulate::FnDisturbance(
            |t: f64, w: &mut [f64]| {
                w[0] = 3.0 * t.sin();
                w[1] = -1.5;
            },
        )));
        let mut cl = ClosedLoop::new(&net, Controller::Synchronised);
        let y: Vec<f64> = (0..cl.dim())
            .map(|k| 0.3 * (k as f64 + 1.0).sin())
            .collect();
        let mut dy = vec![0.0; y.len()];
        let t = 0.37;
        assert!(cl.evaluate(t, &y, &mut dy, true).is_ok());
        let n = 2;
        let (mut xr, mut dxr, mut ddxr) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        net.reference.eval(t, &mut xr, &mut dxr, &mut ddxr);
        for (i, r) in net.robots.iter().enumerate() {
            let w = cl.robot(i);
            let o = 2 * n * i;
            let xdd = DVector::from_column_slice(&dy[o + n..o + 2 * n]);
            let v = DVector::from_column_slice;
            let (wx, wdx, we, wd, wts, wz) =
                (v(w.x()), v(w.dx()), v(w.e()), v(w.d()), v(w.ts()), v(w.z()));
            let dxbar = &wdx - v(&dxr);
            let edot = &xdd - DVector::from_column_slice(&ddxr) + &r.beta * &dxbar;
            let (mut a, mut b, mut c) = (
                DMatrix::zeros(n, n),
                DMatrix::zeros(n, n),
                DVector::zeros(n),
            );
            r.plant
                .eval(wx.as_slice(), wdx.as_slice(), &mut a, &mut b, &mut c);
            let resid = &a * &edot + (&b + &r.k) * &we - &wd - &wts;
            assert!(
                resid.norm() < 1e-9,
                "robot {i}: eq. 4 residual {}",
                resid.norm()
            );
            let mut sum = DVector::zeros(n);
            for &j in &net.neighbours[i] {
                sum += &we - v(cl.robot(j).e());
            }
            let z12 = &r.h1 * &we + (&r.h2 - &r.j * &r.ks) * &sum;
            assert!((&wz - z12).norm() < 1e-9, "robot {i}: z");
            assert!((&wts - &r.ks * (-&sum)).norm() < 1e-12, "robot {i}: eq. 11");
        }
    }

    #[test]
    fn blocks_grow_with_the_network_but_keep_every_thread_busy() {
        // Small networks keep the smallest block.
        assert_eq!(robots_per_block(100, 2), MIN_ROBOTS_PER_BLOCK);
        // Ring-1000 on two threads: 8 blocks of 125.
        assert_eq!(robots_per_block(1000, 2), 125);
        // Fleets of thousands stop at the largest block.
        assert_eq!(robots_per_block(10_000, 2), MAX_ROBOTS_PER_BLOCK);
        // More threads, smaller blocks (4 per thread), never below the
        // smallest: 1,000 / 32 would be 31.
        assert_eq!(robots_per_block(1000, 8), MIN_ROBOTS_PER_BLOCK);
        assert_eq!(robots_per_block(2048, 8), 64);
        // A thread count of 0 (never reported by rayon) counts as one.
        assert_eq!(robots_per_block(1000, 0), MAX_ROBOTS_PER_BLOCK);
    }
}

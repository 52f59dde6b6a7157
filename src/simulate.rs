//! Stage `simulate`: closed-loop simulation of a network of manipulators,
//! the paper's metrics, and the Fig. 1 / Table 2 style outputs.
//!
//! This module owns:
//! - the plant interface [`Manipulator`] (eq. 1), the reference
//!   [`Reference`] and disturbances [`Disturbance`] (deterministic closures,
//!   seeded zero-order-held Gaussian noise [`GaussianZoh`]);
//! - the closed loop of eq. 1 + eq. 2 (+ eq. 11) over a [`Network`]
//!   ([`ClosedLoop`]), with e, q, q' per docs/paper.md §2-3;
//! - the integrators ([`ode`]: fixed-step RK4, adaptive Dormand–Prince 5(4)
//!   with dense output), generic over [`OdeSystem`];
//! - the metrics ([`RunMetrics`]: pairwise MSE, transient time, tracking
//!   errors, effort, observed ratio |z|^2/|d|^2 vs gamma^2), both runs
//!   (tracking-only and synchronised) side by side ([`Comparison`]);
//! - trajectory sinks ([`TrajectorySink`], [`CsvSink`], [`MemorySink`]), the
//!   text table and JSON ([`Comparison::to_table`], serde), and the SVG
//!   figure ([`plot_svg`]).
//!
//! It does no I/O: writers, progress callbacks and timing belong to the
//! caller. Conventions are documented in `docs/simulate.md`. Production
//! runs simulate the models of the scenario compiled to evaluation tapes
//! (`crate::models`), through [`Manipulator`].

mod error;
mod linalg;
mod metrics;
mod model;
mod network;
pub mod ode;
mod plot;
mod report;
mod signal;
mod sink;

use std::sync::atomic::{AtomicU64, Ordering};

pub use metrics::{
    NetworkMetrics, PairMetrics, RobotMetrics, RunMetrics, MAX_DISAGREEMENT_SAMPLES,
};
pub use model::{
    AbcMut, FreePlant, Lane, LaneWorkspace, Manipulator, ManipulatorPair, Workspace, LANES,
};
pub use network::{ClosedLoop, Controller, Network, RobotSpec, PARALLEL_MIN_ROBOTS};
pub use ode::{Dp5, Dp5Options, OdeSystem, Rk4};
pub use plot::plot_svg;
pub use report::{Comparison, NetworkComparison, PairComparison};
pub use signal::{
    hold_interval, standard_normal, Disturbance, FnDisturbance, FnReference, GaussianZoh,
    Reference, SineReference,
};
pub use sink::{CsvSink, MemorySink, Sample, Tee, Trajectory, TrajectorySink};

pub use error::SimulateError;
use metrics::Accumulator;

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Method {
    /// Fixed-step RK4 with step `dt` (s); metrics on the integration grid.
    Rk4 {
        /// Step (s).
        dt: f64,
    },
    /// Adaptive Dormand–Prince 5(4); metrics on the fixed grid `output_dt`
    /// from dense output.
    Dp5 {
        /// Output grid spacing (s).
        output_dt: f64,
        /// Tolerances and limits.
        options: Dp5Options,
    },
}

impl Method {
    /// `rk4` or `dp5`.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Rk4 { .. } => "rk4",
            Method::Dp5 { .. } => "dp5",
        }
    }

    /// The metric grid spacing (step for RK4, output grid for DP5).
    pub fn grid_dt(&self) -> f64 {
        match *self {
            Method::Rk4 { dt } => dt,
            Method::Dp5 { output_dt, .. } => output_dt,
        }
    }
}

/// The band that ends a pair's transient: |e_i - e_j| <= max(relative *
/// |e_i(0) - e_j(0)|, absolute). The initial synchronisation error does not
/// depend on the controller, so both runs use the same band.
///
/// Default: 10% of the initial error, at least 0.01 rad/s. `relative = 0`
/// gives a plain absolute threshold.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TransientBand {
    /// Fraction of the pair's initial |e_i - e_j|.
    pub relative: f64,
    /// Floor of the band (rad/s).
    pub absolute: f64,
}

impl Default for TransientBand {
    fn default() -> Self {
        TransientBand {
            relative: 0.1,
            absolute: 0.01,
        }
    }
}

impl TransientBand {
    /// The band for a pair whose initial |e_i - e_j| is `initial`.
    pub fn threshold(&self, initial: f64) -> f64 {
        (self.relative * initial).max(self.absolute)
    }
}

/// Settings of a simulation run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimConfig {
    /// Simulated time T (s); the run covers [0, T].
    pub duration: f64,
    /// Integrator.
    pub method: Method,
    /// A state component with |value| above this (or non-finite) stops the
    /// run with `diverged`.
    pub divergence_bound: f64,
    /// Report every pair of robots, not only neighbouring ones.
    pub all_pairs: bool,
    /// Band that ends the transient of a pair.
    pub transient: TransientBand,
    /// Keep every `every`-th grid sample for the trajectory sink (the final
    /// sample is always kept); 0 is treated as 1.
    pub every: usize,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            duration: 4.0,
            method: Method::Rk4 { dt: 1e-3 },
            divergence_bound: 1e6,
            all_pairs: false,
            transient: TransientBand::default(),
            every: 1,
        }
    }
}

impl SimConfig {
    fn validate(&self) -> Result<(), SimulateError> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimulateError::InvalidConfig {
                    what: what.to_string(),
                    expected: "a positive finite number".to_string(),
                    found: v,
                })
            }
        };
        positive("duration", self.duration)?;
        positive("step", self.method.grid_dt())?;
        if self.divergence_bound.is_nan() || self.divergence_bound <= 0.0 {
            return Err(SimulateError::InvalidConfig {
                what: "divergence bound".to_string(),
                expected: "a positive number".to_string(),
                found: self.divergence_bound,
            });
        }
        for (what, v) in [
            ("relative transient band", self.transient.relative),
            ("absolute transient band", self.transient.absolute),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(SimulateError::InvalidConfig {
                    what: what.to_string(),
                    expected: "a non-negative finite number".to_string(),
                    found: v,
                });
            }
        }
        if let Method::Dp5 { options, .. } = self.method {
            positive("rtol", options.rtol)?;
            positive("atol", options.atol)?;
            positive("minimum step", options.h_min)?;
        }
        Ok(())
    }
}

/// Flattened sample buffers handed to the sink.
struct SampleBuf {
    x: Vec<f64>,
    dx: Vec<f64>,
    xbar: Vec<f64>,
    e: Vec<f64>,
    tau: Vec<f64>,
    sync: Vec<f64>,
}

impl SampleBuf {
    fn new(robots: usize, n: usize, pairs: usize) -> Self {
        let v = || vec![0.0; robots * n];
        SampleBuf {
            x: v(),
            dx: v(),
            xbar: v(),
            e: v(),
            tau: v(),
            sync: vec![0.0; pairs],
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn emit(
        &mut self,
        sink: &mut dyn TrajectorySink,
        controller: Controller,
        t: f64,
        cl: &ClosedLoop<'_>,
        n: usize,
        names: &[String],
        pairs: &[(usize, usize)],
    ) -> Result<(), SimulateError> {
        for (i, w) in cl.robots().enumerate() {
            let r = i * n..(i + 1) * n;
            self.x[r.clone()].copy_from_slice(w.x());
            self.dx[r.clone()].copy_from_slice(w.dx());
            self.xbar[r.clone()].copy_from_slice(w.xbar());
            self.e[r.clone()].copy_from_slice(w.e());
            self.tau[r].copy_from_slice(w.tau());
        }
        for (s, &(a, b)) in self.sync.iter_mut().zip(pairs) {
            let (ea, eb) = (cl.robot(a).e(), cl.robot(b).e());
            *s = ea
                .iter()
                .zip(eb)
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt();
        }
        sink.sample(&Sample {
            controller,
            t,
            joints: n,
            names,
            x: &self.x,
            dx: &self.dx,
            xbar: &self.xbar,
            e: &self.e,
            tau: &self.tau,
            pairs,
            sync_error: &self.sync,
        })
        .map_err(|message| SimulateError::Sink { message })
    }
}

/// Calls `progress` at most ~200 times per run, with the fraction of
/// simulated time done.
struct Progress<'p> {
    f: Option<&'p mut dyn FnMut(f64)>,
    next: f64,
}

impl Progress<'_> {
    fn report(&mut self, frac: f64) {
        if let Some(f) = self.f.as_mut() {
            if frac >= self.next || frac >= 1.0 {
                f(frac.min(1.0));
                self.next = frac + 0.005;
            }
        }
    }
}

/// Simulates one closed loop of `net` over `[0, cfg.duration]`.
///
/// `sink` receives every `cfg.every`-th grid sample; `progress` receives the
/// fraction of simulated time done (from 0 to 1).
pub fn simulate(
    net: &Network,
    cfg: &SimConfig,
    controller: Controller,
    mut sink: Option<&mut dyn TrajectorySink>,
    progress: Option<&mut dyn FnMut(f64)>,
) -> Result<RunMetrics, SimulateError> {
    net.validate()?;
    cfg.validate()?;
    let n = net.joints();
    let names: Vec<String> = net.robots.iter().map(|r| r.name.clone()).collect();
    let gammas: Vec<f64> = net.robots.iter().map(|r| r.gamma).collect();
    let pairs = net.pairs(cfg.all_pairs);
    let mut acc = Accumulator::new(pairs.clone(), net.robots.len(), cfg.transient);
    let mut buf = SampleBuf::new(net.robots.len(), n, pairs.len());
    let mut cl = ClosedLoop::new(net, controller);
    let mut y = cl.initial_state();
    let mut scratch = vec![0.0; y.len()];
    let every = cfg.every.max(1);
    let mut progress = Progress {
        f: progress,
        next: 0.0,
    };
    let t_end = cfg.duration;
    let grid_dt = cfg.method.grid_dt();
    let samples = ode::step_count(t_end, grid_dt);
    let grid = |k: usize| {
        if k >= samples {
            t_end
        } else {
            k as f64 * grid_dt
        }
    };
    cl.check_state(0.0, &y, cfg.divergence_bound)?;

    // Observes grid sample k at time t with state `ys`, dy into `dy`.
    let mut observe = |cl: &mut ClosedLoop<'_>,
                       k: usize,
                       t: f64,
                       ys: &[f64],
                       dy: &mut [f64]|
     -> Result<(), SimulateError> {
        cl.check_state(t, ys, cfg.divergence_bound)?;
        cl.evaluate(t, ys, dy, true)?;
        acc.record(t, cl);
        if let Some(s) = sink.as_deref_mut() {
            if k % every == 0 || k == samples {
                buf.emit(s, controller, t, cl, n, &names, &pairs)?;
            }
        }
        progress.report(t / t_end);
        Ok(())
    };

    let (steps, rejected) = match cfg.method {
        Method::Rk4 { .. } => {
            let mut rk = Rk4::new(y.len());
            for k in 0..=samples {
                let t = grid(k);
                // The observation's derivative is the next step's first stage.
                observe(&mut cl, k, t, &y, rk.k1_mut())?;
                if k == samples {
                    break;
                }
                rk.step_with_k1(&mut cl, t, &mut y, grid(k + 1) - t)?;
            }
            (samples, 0)
        }
        Method::Dp5 { options, .. } => {
            let mut dp = Dp5::new(y.len(), options);
            observe(&mut cl, 0, 0.0, &y, &mut scratch)?;
            let mut interp = vec![0.0; y.len()];
            let mut t = 0.0;
            let mut next = 1;
            dp.start(&mut cl, 0.0, &y, t_end)?;
            while next <= samples {
                dp.advance(&mut cl, &mut t, &mut y, t_end)?;
                cl.check_state(t, &y, cfg.divergence_bound)?;
                while next <= samples && grid(next) <= t {
                    let tg = grid(next);
                    if tg == t {
                        observe(&mut cl, next, tg, &y, &mut scratch)?;
                    } else {
                        dp.dense(tg, &mut interp);
                        observe(&mut cl, next, tg, &interp, &mut scratch)?;
                    }
                    next += 1;
                }
            }
            (dp.accepted_steps(), dp.rejected_steps())
        }
    };
    Ok(acc.finish(controller, &names, &gammas, steps, rejected))
}

/// Runs both closed loops (tracking-only, then synchronised) with the same
/// network and settings and puts their metrics side by side.
///
/// Without a sink the two runs execute in parallel (rayon); with one they run
/// one after the other so the sink sees the tracking-only run first. Results
/// are identical either way. `progress` receives the combined fraction.
pub fn compare(
    net: &Network,
    cfg: &SimConfig,
    sink: Option<&mut dyn TrajectorySink>,
    progress: Option<&(dyn Fn(f64) + Sync)>,
) -> Result<Comparison, SimulateError> {
    let (tracking, synced) = match sink {
        Some(sink) => {
            let mut p1 = |f: f64| {
                if let Some(p) = progress {
                    p(0.5 * f)
                }
            };
            let tracking = simulate(
                net,
                cfg,
                Controller::TrackingOnly,
                Some(&mut *sink),
                Some(&mut p1),
            )?;
            let mut p2 = |f: f64| {
                if let Some(p) = progress {
                    p(0.5 + 0.5 * f)
                }
            };
            let synced = simulate(
                net,
                cfg,
                Controller::Synchronised,
                Some(sink),
                Some(&mut p2),
            )?;
            (tracking, synced)
        }
        None => return compare_each(net, cfg, [None, None], progress),
    };
    Ok(Comparison::new(cfg, tracking, synced))
}

/// From this many robots [`compare_each`] runs the two closed loops one
/// after the other (each stepping its robots in parallel) instead of side
/// by side. Measured on 2 cores with a 32 MB L3 (`scripts/fleet-scale`,
/// ring-1000's fleet, `--trajectories none`; docs/simulate.md): side by
/// side is faster at 1,000 arms (simulate 3.86 s against 4.54 s), the two
/// are level at 4,000 (16.00 s against 15.25 s), and one after the other
/// is faster at 8,000 (33.50 s against 48.20 s), where both loops' robots
/// no longer fit in the cache together. Results are the same either way.
pub const SEQUENTIAL_LOOPS_MIN_ROBOTS: usize = 4096;

/// [`compare`] with a sink per closed loop (`sinks[0]` sees the
/// tracking-only run, `sinks[1]` the synchronised one): the two runs
/// execute in parallel (rayon), or one after the other from
/// [`SEQUENTIAL_LOOPS_MIN_ROBOTS`] robots on, and a failure of the tracking-only run is
/// reported before one of the synchronised run, as in [`compare`]. Results
/// are identical to [`compare`]'s.
pub fn compare_each(
    net: &Network,
    cfg: &SimConfig,
    sinks: [Option<&mut (dyn TrajectorySink + Send)>; 2],
    progress: Option<&(dyn Fn(f64) + Sync)>,
) -> Result<Comparison, SimulateError> {
    let done = [AtomicU64::new(0), AtomicU64::new(0)];
    let report = |which: usize, f: f64| {
        done[which].store(f.to_bits(), Ordering::Relaxed);
        if let Some(p) = progress {
            let a = f64::from_bits(done[0].load(Ordering::Relaxed));
            let b = f64::from_bits(done[1].load(Ordering::Relaxed));
            p(0.5 * (a + b));
        }
    };
    let [tracking_sink, synced_sink] = sinks;
    let tracking = || {
        let mut p = |f| report(0, f);
        let sink = tracking_sink.map(|s| s as &mut dyn TrajectorySink);
        simulate(net, cfg, Controller::TrackingOnly, sink, Some(&mut p))
    };
    let synced = || {
        let mut p = |f| report(1, f);
        let sink = synced_sink.map(|s| s as &mut dyn TrajectorySink);
        simulate(net, cfg, Controller::Synchronised, sink, Some(&mut p))
    };
    // A large network that steps its robots in parallel keeps every core
    // busy alone: its loops run one after the other, so that only one
    // loop's robots are in the caches at a time.
    let (a, b) =
        if net.robots.len() >= SEQUENTIAL_LOOPS_MIN_ROBOTS && network::steps_in_parallel(net) {
            let a = tracking();
            (a, synced())
        } else {
            rayon::join(tracking, synced)
        };
    Ok(Comparison::new(cfg, a?, b?))
}

//! Running metrics of one closed-loop run, integrated with the trapezoid rule
//! over the samples they are given (the RK4 grid or the DP5 output grid):
//! per pair, per robot, and for the network as a whole ([`NetworkMetrics`]:
//! the disagreement D(t) = sum over the reported pairs of |e_a - e_b|^2, its
//! mean, peak and final value and a bounded series of it for the figures).
//! The [`Accumulator`] is fed one sample at a time by the stepping loop;
//! memory is proportional to robots + pairs, never to the number of steps.

use nalgebra::DVectorView;

use super::network::{ClosedLoop, Controller};

/// Metrics of one pair of robots `(a, b)` in one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairMetrics {
    /// Name of the first robot.
    pub a: String,
    /// Name of the second robot.
    pub b: String,
    /// Index of the first robot.
    pub ia: usize,
    /// Index of the second robot.
    pub ib: usize,
    /// MSE_ab = (1/T) * integral_0^T |e_a - e_b|^2 dt ((rad/s)^2, docs/paper.md §6).
    pub mse: f64,
    /// max_t |e_a - e_b| (rad/s).
    pub max_sync_error: f64,
    /// |e_a - e_b| at the final time (rad/s).
    pub final_sync_error: f64,
    /// Time after which |e_a - e_b| stays within the threshold band (the
    /// last exit from the band, linearly interpolated between samples);
    /// `None` if it is outside the band at the final time.
    pub transient_time: Option<f64>,
    /// The band used for `transient_time` (rad/s), see [`super::TransientBand`].
    pub transient_band: f64,
}

/// Metrics of one robot in one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobotMetrics {
    /// Robot name.
    pub name: String,
    /// max_t |xbar| (Euclidean norm over joints, rad).
    pub max_tracking_error: f64,
    /// |xbar| at the final time (rad).
    pub final_tracking_error: f64,
    /// integral_0^T |tau|^2 dt ((N m)^2 s).
    pub effort: f64,
    /// integral_0^T |z|^2 dt, z from eq. 7.
    pub z_energy: f64,
    /// integral_0^T |d|^2 dt, d from eq. 4.
    pub d_energy: f64,
    /// z_energy / d_energy; `None` when d_energy is zero.
    pub ratio: Option<f64>,
    /// gamma_i^2, the bound eq. 10 asserts for the ratio (from zero initial
    /// storage; a nonzero initial error adds V_i(e_i(0)) to the budget).
    pub gamma_sq: f64,
    /// (1/T) * integral_0^T |xbar|^2 dt (rad^2), the robot's tracking MSE.
    #[serde(default)]
    pub tracking_mse: f64,
}

/// The most samples of the disagreement series a run keeps (evenly spaced:
/// past this many, every other one is dropped and the spacing doubles).
pub const MAX_DISAGREEMENT_SAMPLES: usize = 1024;

/// Network-level metrics of one run over its reported pairs (the graph's
/// edges, or every pair with `pairs = all`).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NetworkMetrics {
    /// How many pairs D(t) sums over.
    pub pairs: usize,
    /// (1/T) * integral_0^T D(t) dt with D(t) = sum_pairs |e_a - e_b|^2
    /// ((rad/s)^2): the sum of the pairs' MSE.
    pub mean_disagreement: f64,
    /// max_t D(t) ((rad/s)^2).
    pub max_disagreement: f64,
    /// D at the final time ((rad/s)^2).
    pub final_disagreement: f64,
    /// Times (s) of the kept samples of D: evenly spaced grid samples, at
    /// most [`MAX_DISAGREEMENT_SAMPLES`], and the final time.
    pub series_t: Vec<f64>,
    /// D at those times ((rad/s)^2).
    pub series: Vec<f64>,
}

/// All metrics of one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunMetrics {
    /// Which closed loop.
    pub controller: Controller,
    /// Pairs in the order of [`super::Network::pairs`].
    pub pairs: Vec<PairMetrics>,
    /// Robots in network order.
    pub robots: Vec<RobotMetrics>,
    /// The network as a whole.
    #[serde(default)]
    pub network: NetworkMetrics,
    /// Accepted integration steps.
    pub steps: usize,
    /// Rejected step attempts (DP5 only; 0 for RK4).
    pub rejected_steps: usize,
    /// Samples the metrics were integrated over.
    pub samples: usize,
}

#[derive(Debug, Clone, Default)]
struct PairAcc {
    prev_sq: f64,
    prev_norm: f64,
    integral: f64,
    max: f64,
    above: bool,
    settle: f64,
    threshold: f64,
}

#[derive(Debug, Clone, Default)]
struct RobotAcc {
    /// |tau|^2, |z|^2, |d|^2, |xbar|^2 at the previous sample.
    prev: [f64; 4],
    integral: [f64; 4],
    max_xbar: f64,
    last_xbar: f64,
}

/// Accumulates metrics sample by sample.
#[derive(Debug, Clone)]
pub(crate) struct Accumulator {
    pairs: Vec<(usize, usize)>,
    band: super::TransientBand,
    t_prev: Option<f64>,
    t0: f64,
    pair: Vec<PairAcc>,
    robot: Vec<RobotAcc>,
    samples: usize,
    network: NetworkAcc,
}

/// The running disagreement D(t) of a run.
#[derive(Debug, Clone)]
struct NetworkAcc {
    prev: f64,
    integral: f64,
    max: f64,
    /// Keep every `stride`-th sample in the series.
    stride: usize,
    series_t: Vec<f64>,
    series: Vec<f64>,
}

impl NetworkAcc {
    fn new() -> Self {
        NetworkAcc {
            prev: 0.0,
            integral: 0.0,
            max: 0.0,
            stride: 1,
            series_t: Vec::new(),
            series: Vec::new(),
        }
    }

    /// Records D at sample number `k` (from 0) at time `t`.
    fn record(&mut self, k: usize, t: f64, dt: Option<f64>, value: f64) {
        if let Some(dt) = dt {
            self.integral += 0.5 * dt * (self.prev + value);
        }
        self.prev = value;
        self.max = self.max.max(value);
        if k % self.stride == 0 {
            self.series_t.push(t);
            self.series.push(value);
            if self.series.len() >= MAX_DISAGREEMENT_SAMPLES {
                let keep_even = |v: &mut Vec<f64>| {
                    let mut i = 0;
                    v.retain(|_| {
                        i += 1;
                        i % 2 == 1
                    });
                };
                keep_even(&mut self.series_t);
                keep_even(&mut self.series);
                self.stride *= 2;
            }
        }
    }
}

impl Accumulator {
    pub fn new(pairs: Vec<(usize, usize)>, robots: usize, band: super::TransientBand) -> Self {
        Accumulator {
            pair: vec![PairAcc::default(); pairs.len()],
            pairs,
            band,
            t_prev: None,
            t0: 0.0,
            robot: vec![RobotAcc::default(); robots],
            samples: 0,
            network: NetworkAcc::new(),
        }
    }

    /// Records the sample at `t`; `cl` must have been evaluated at `t` with
    /// outputs on.
    pub fn record(&mut self, t: f64, cl: &ClosedLoop<'_>) {
        let dt = self.t_prev.map(|tp| t - tp);
        if self.t_prev.is_none() {
            self.t0 = t;
        }
        let mut disagreement = 0.0;
        for (p, &(a, b)) in self.pair.iter_mut().zip(&self.pairs) {
            let (ea, eb) = (cl.robot(a).e(), cl.robot(b).e());
            let mut sq = 0.0;
            for k in 0..ea.len() {
                let d = ea[k] - eb[k];
                sq += d * d;
            }
            disagreement += sq;
            let norm = sq.sqrt();
            match dt {
                Some(dt) => {
                    p.integral += 0.5 * dt * (p.prev_sq + sq);
                    if norm > p.threshold {
                        p.above = true;
                    } else if p.above {
                        // Last exit from the band: interpolate the crossing.
                        let tp = t - dt;
                        let frac = if p.prev_norm > norm {
                            (p.prev_norm - p.threshold) / (p.prev_norm - norm)
                        } else {
                            1.0
                        };
                        p.settle = tp + frac.clamp(0.0, 1.0) * dt;
                        p.above = false;
                    }
                }
                None => {
                    p.threshold = self.band.threshold(norm);
                    p.above = norm > p.threshold;
                    p.settle = t;
                }
            }
            p.max = p.max.max(norm);
            p.prev_sq = sq;
            p.prev_norm = norm;
        }
        // nalgebra's norms of the work vectors, as when they were DVectors
        let norm_squared = |v: &[f64]| DVectorView::from_slice(v, v.len()).norm_squared();
        for (r, w) in self.robot.iter_mut().zip(cl.robots()) {
            let vals = [
                norm_squared(w.tau()),
                norm_squared(w.z()),
                norm_squared(w.d()),
                norm_squared(w.xbar()),
            ];
            if let Some(dt) = dt {
                for ((acc, prev), v) in r.integral.iter_mut().zip(&r.prev).zip(&vals) {
                    *acc += 0.5 * dt * (prev + v);
                }
            }
            r.prev = vals;
            let xbar = w.xbar();
            let xb = DVectorView::from_slice(xbar, xbar.len()).norm();
            r.max_xbar = r.max_xbar.max(xb);
            r.last_xbar = xb;
        }
        self.network.record(self.samples, t, dt, disagreement);
        self.t_prev = Some(t);
        self.samples += 1;
    }

    pub fn finish(
        &self,
        controller: Controller,
        names: &[String],
        gammas: &[f64],
        steps: usize,
        rejected_steps: usize,
    ) -> RunMetrics {
        let span = self.t_prev.map_or(0.0, |t| t - self.t0);
        let pairs = self
            .pairs
            .iter()
            .zip(&self.pair)
            .map(|(&(a, b), p)| PairMetrics {
                a: names[a].clone(),
                b: names[b].clone(),
                ia: a,
                ib: b,
                mse: if span > 0.0 { p.integral / span } else { 0.0 },
                max_sync_error: p.max,
                final_sync_error: p.prev_norm,
                transient_time: if p.above { None } else { Some(p.settle) },
                transient_band: p.threshold,
            })
            .collect();
        let robots = self
            .robot
            .iter()
            .enumerate()
            .map(|(i, r)| RobotMetrics {
                name: names[i].clone(),
                max_tracking_error: r.max_xbar,
                final_tracking_error: r.last_xbar,
                effort: r.integral[0],
                z_energy: r.integral[1],
                d_energy: r.integral[2],
                ratio: if r.integral[2] > 0.0 {
                    Some(r.integral[1] / r.integral[2])
                } else {
                    None
                },
                gamma_sq: gammas[i] * gammas[i],
                tracking_mse: if span > 0.0 {
                    r.integral[3] / span
                } else {
                    0.0
                },
            })
            .collect();
        let net = &self.network;
        let (mut series_t, mut series) = (net.series_t.clone(), net.series.clone());
        if let Some(t) = self.t_prev {
            if series_t.last().is_some_and(|&last| last < t) {
                series_t.push(t);
                series.push(net.prev);
            }
        }
        let network = NetworkMetrics {
            pairs: self.pairs.len(),
            mean_disagreement: if span > 0.0 { net.integral / span } else { 0.0 },
            max_disagreement: net.max,
            final_disagreement: net.prev,
            series_t,
            series,
        };
        RunMetrics {
            controller,
            pairs,
            robots,
            network,
            steps,
            rejected_steps,
            samples: self.samples,
        }
    }
}

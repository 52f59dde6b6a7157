//! Trajectory output: the [`TrajectorySink`] callback receives decimated
//! samples; [`CsvSink`] streams them to any `std::io::Write` the caller
//! provides (the library opens no files), and [`MemorySink`] keeps the
//! synchronisation and tracking errors for plotting.

use std::io::Write;

use super::network::Controller;
use crate::number::push_exponent;

/// One decimated sample of a run. Per-robot arrays are flattened robot-major
/// (`value[i * joints + k]` = joint k of robot i).
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Which closed loop produced the sample.
    pub controller: Controller,
    /// Time (s).
    pub t: f64,
    /// Joints per robot.
    pub joints: usize,
    /// Robot names.
    pub names: &'a [String],
    /// Joint angles x (rad).
    pub x: &'a [f64],
    /// Joint velocities x' (rad/s).
    pub dx: &'a [f64],
    /// Tracking errors xbar = x - x_r (rad).
    pub xbar: &'a [f64],
    /// Synchronisation states e = xbar' + beta xbar (rad/s, eq. 3).
    pub e: &'a [f64],
    /// Control torques tau (N m, eq. 2).
    pub tau: &'a [f64],
    /// Pairs `(a, b)` reported.
    pub pairs: &'a [(usize, usize)],
    /// |e_a - e_b| per pair (rad/s).
    pub sync_error: &'a [f64],
}

/// Receives decimated samples of a run; an `Err` stops the run with
/// `sync::simulate::sink`.
pub trait TrajectorySink {
    /// Called for every kept sample, in time order, one run after the other.
    fn sample(&mut self, s: &Sample<'_>) -> Result<(), String>;
}

/// Writes samples as CSV to a caller-given writer: a header line, then one
/// row per sample, floats as `{:.9e}`. Columns: `controller,t`, then per
/// robot and joint `NAME.x{k}`, `NAME.dx{k}`, `NAME.xbar{k}`, `NAME.e{k}`,
/// `NAME.tau{k}` (k from 1), then per pair `A-B.sync_error`.
pub struct CsvSink<W: Write> {
    out: W,
    header_written: bool,
    /// The row being formatted (one write per row).
    row: Vec<u8>,
}

impl<W: Write> CsvSink<W> {
    /// Wraps `out`.
    pub fn new(out: W) -> Self {
        CsvSink {
            out,
            header_written: false,
            row: Vec::new(),
        }
    }

    /// Wraps `out` for rows that follow another sink's (the header is not
    /// written again): the second run of a CSV formatted apart.
    pub fn without_header(out: W) -> Self {
        CsvSink {
            out,
            header_written: true,
            row: Vec::new(),
        }
    }

    /// The writer, to append to (rows of another [`CsvSink::without_header`]).
    pub fn get_mut(&mut self) -> &mut W {
        &mut self.out
    }

    /// Returns the writer (flush it yourself if it buffers).
    pub fn into_inner(self) -> W {
        self.out
    }

    fn write(&mut self, s: &Sample<'_>) -> std::io::Result<()> {
        let n = s.joints;
        if !self.header_written {
            let mut h = String::from("controller,t");
            for name in s.names {
                for q in ["x", "dx", "xbar", "e", "tau"] {
                    for k in 1..=n {
                        h.push_str(&format!(",{name}.{q}{k}"));
                    }
                }
            }
            for &(a, b) in s.pairs {
                h.push_str(&format!(",{}-{}.sync_error", s.names[a], s.names[b]));
            }
            writeln!(self.out, "{h}")?;
            self.header_written = true;
        }
        let row = &mut self.row;
        row.clear();
        row.extend_from_slice(s.controller.label().as_bytes());
        row.push(b',');
        push_exponent(row, s.t, 9);
        for i in 0..s.names.len() {
            for v in [s.x, s.dx, s.xbar, s.e, s.tau] {
                for &val in &v[i * n..(i + 1) * n] {
                    row.push(b',');
                    push_exponent(row, val, 9);
                }
            }
        }
        for &v in s.sync_error {
            row.push(b',');
            push_exponent(row, v, 9);
        }
        row.push(b'\n');
        self.out.write_all(row)
    }
}

impl<W: Write> TrajectorySink for CsvSink<W> {
    fn sample(&mut self, s: &Sample<'_>) -> Result<(), String> {
        self.write(s).map_err(|e| e.to_string())
    }
}

/// The kept samples of one run, for plotting.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trajectory {
    /// Which closed loop.
    pub controller: Controller,
    /// Pair labels `A-B`.
    pub pair_labels: Vec<String>,
    /// Robot names.
    pub names: Vec<String>,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// `sync_error[p][s]` = |e_a - e_b| of pair p at sample s (rad/s).
    pub sync_error: Vec<Vec<f64>>,
    /// `tracking_error[i][s]` = |xbar_i| at sample s (rad).
    pub tracking_error: Vec<Vec<f64>>,
    /// `control_effort[i][s]` = |tau_i| at sample s (N m), the Euclidean
    /// norm of robot i's joint torques.
    #[serde(default)]
    pub control_effort: Vec<Vec<f64>>,
}

/// Collects [`Trajectory`]s in memory (one per run, in run order).
#[derive(Debug, Clone, Default)]
pub struct MemorySink {
    /// One trajectory per run seen.
    pub runs: Vec<Trajectory>,
}

impl MemorySink {
    /// An empty collector.
    pub fn new() -> Self {
        Self::default()
    }

    /// The trajectory of `controller`, if one was collected.
    pub fn get(&self, controller: Controller) -> Option<&Trajectory> {
        self.runs.iter().find(|r| r.controller == controller)
    }
}

impl TrajectorySink for MemorySink {
    fn sample(&mut self, s: &Sample<'_>) -> Result<(), String> {
        let n = s.joints;
        let fresh = !matches!(self.runs.last(), Some(r) if r.controller == s.controller);
        if fresh {
            self.runs.push(Trajectory {
                controller: s.controller,
                pair_labels: s
                    .pairs
                    .iter()
                    .map(|&(a, b)| format!("{}-{}", s.names[a], s.names[b]))
                    .collect(),
                names: s.names.to_vec(),
                t: Vec::new(),
                sync_error: vec![Vec::new(); s.pairs.len()],
                tracking_error: vec![Vec::new(); s.names.len()],
                control_effort: vec![Vec::new(); s.names.len()],
            });
        }
        let Some(run) = self.runs.last_mut() else {
            return Err("internal: no trajectory to append to".to_string());
        };
        run.t.push(s.t);
        for (p, v) in run.sync_error.iter_mut().zip(s.sync_error) {
            p.push(*v);
        }
        for (i, r) in run.tracking_error.iter_mut().enumerate() {
            let xb = &s.xbar[i * n..(i + 1) * n];
            r.push(xb.iter().map(|v| v * v).sum::<f64>().sqrt());
        }
        for (i, r) in run.control_effort.iter_mut().enumerate() {
            let tau = &s.tau[i * n..(i + 1) * n];
            r.push(tau.iter().map(|v| v * v).sum::<f64>().sqrt());
        }
        Ok(())
    }
}

/// Sends every sample to two sinks (e.g. a [`CsvSink`] and a [`MemorySink`]
/// for the plot); stops at the first error.
pub struct Tee<'a>(
    pub &'a mut dyn TrajectorySink,
    pub &'a mut dyn TrajectorySink,
);

impl TrajectorySink for Tee<'_> {
    fn sample(&mut self, s: &Sample<'_>) -> Result<(), String> {
        self.0.sample(s)?;
        self.1.sample(s)
    }
}

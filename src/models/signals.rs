//! The model-stage check of the scenario's time signals: the reference with
//! its exact derivatives, and each robot's disturbance, must be finite at
//! the times the simulation samples (and the reference's angle and velocity
//! within what a robot can follow), so that a reference with a pole or an
//! undefined derivative is reported on the reference (with its span) rather
//! than later as a robot's divergence.
//!
//! The check samples the simulation's output grid (`k * step`, then the
//! duration), at most [`MAX_SIGNAL_SAMPLES`] evaluations per signal, evenly
//! strided over the grid when it is longer; the simulator checks every time
//! it evaluates as well.

use super::{index, CompiledReference, ExprDisturbance, ModelError};
use crate::check::limits::MAX_ANGLE;
use crate::ir;
use crate::number::{short, trimmed};
use crate::simulate::{ode::step_count, Disturbance, Reference, SimConfig};

/// The most grid times checked per signal (a few tens of milliseconds of
/// work for a reference; the simulator itself checks every time it uses).
pub const MAX_SIGNAL_SAMPLES: usize = 1_000_000;

/// The grid times checked: `k * step` for every `stride`-th `k` below the
/// sample count, then the duration.
fn sample_times(simulation: &ir::Simulation, budget: usize) -> impl Iterator<Item = f64> {
    let (duration, step) = (simulation.duration, simulation.step);
    let samples = step_count(duration, step);
    let stride = samples.div_ceil(budget.max(1)).max(1);
    (0..samples)
        .step_by(stride)
        .map(move |k| k as f64 * step)
        .chain(std::iter::once(duration))
}

/// Every signal of `scenario` that is NaN or infinite at a sampled time, as
/// a diagnostic on the signal's value (the first such time of each).
pub fn check_signals(scenario: &ir::Scenario) -> Vec<ModelError> {
    let mut problems = Vec::new();
    let n = scenario.joints;
    match CompiledReference::new(&scenario.reference) {
        Ok(reference) => {
            let (mut r, mut dr, mut ddr) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            // one register file for every sampled time, as in the simulator
            let mut workspace = reference.workspace();
            // A robot's angle beyond the check's plausible range, or its
            // velocity beyond the simulator's divergence bound, is a
            // divergence: a reference that demands one is refused.
            let velocity_bound = SimConfig::default().divergence_bound;
            let bounds = [
                ("angle", MAX_ANGLE, "rad"),
                ("velocity", velocity_bound, "rad/s"),
                ("acceleration", f64::INFINITY, "rad/s^2"),
            ];
            'times: for t in sample_times(&scenario.simulation, MAX_SIGNAL_SAMPLES) {
                reference.eval_with(&mut workspace, t, &mut r, &mut dr, &mut ddr);
                for ((quantity, bound, unit), values) in bounds.into_iter().zip([&r, &dr, &ddr]) {
                    let bad = |v: &f64| !v.is_finite() || v.abs() > bound;
                    if let Some(k) = values.iter().position(bad) {
                        let expected = if bound.is_finite() {
                            format!(
                                "a finite {quantity} of at most {} {unit} in magnitude",
                                short(bound)
                            )
                        } else {
                            format!("a finite {quantity}")
                        };
                        problems.push(ModelError::ReferenceOutOfRange {
                            span: scenario.reference_span,
                            time: trimmed(t, 6),
                            joint: k + 1,
                            quantity,
                            expected,
                            found: format!("{} {unit}", short(values[k])),
                        });
                        break 'times;
                    }
                }
            }
        }
        Err(e) => problems.push(e),
    }
    let disturbed = scenario
        .robots
        .iter()
        .filter(|r| !r.disturbance.is_empty())
        .count();
    let per_robot = (MAX_SIGNAL_SAMPLES / disturbed.max(1)).max(1_000);
    for (i, robot) in scenario.robots.iter().enumerate() {
        let Some(span) = robot.disturbance_span else {
            continue;
        };
        let disturbance = ExprDisturbance {
            entries: robot.disturbance.clone(),
            robot: index(i),
        };
        let mut w = vec![0.0; robot.disturbance.len()];
        for t in sample_times(&scenario.simulation, per_robot) {
            disturbance.eval(t, &mut w);
            if let Some(k) = w.iter().position(|v| !v.is_finite()) {
                problems.push(ModelError::DisturbanceNotFinite {
                    span,
                    robot: robot.name.clone(),
                    time: trimmed(t, 6),
                    joint: k + 1,
                    value: w[k],
                });
                break;
            }
        }
    }
    problems
}

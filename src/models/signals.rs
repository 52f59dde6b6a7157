//! The model-stage check of the scenario's time signals: the reference with
//! its exact derivatives, and each robot's disturbance, must be finite at
//! the times the simulation samples, so that a reference with a pole or an
//! undefined derivative is reported on the reference (with its span) rather
//! than later as a robot's divergence.
//!
//! The check samples the simulation's output grid (`k * step`, then the
//! duration), at most [`MAX_SIGNAL_SAMPLES`] evaluations per signal, evenly
//! strided over the grid when it is longer; the simulator checks every time
//! it evaluates as well.

use super::{index, CompiledReference, ExprDisturbance, ModelError};
use crate::ir;
use crate::simulate::{ode::step_count, Disturbance, Reference};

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
            'times: for t in sample_times(&scenario.simulation, MAX_SIGNAL_SAMPLES) {
                reference.eval(t, &mut r, &mut dr, &mut ddr);
                for (quantity, values) in [("angle", &r), ("velocity", &dr), ("acceleration", &ddr)]
                {
                    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                        problems.push(ModelError::ReferenceNotFinite {
                            span: scenario.reference_span,
                            time: t,
                            joint: k + 1,
                            quantity,
                            value: values[k],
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
                    time: t,
                    joint: k + 1,
                    value: w[k],
                });
                break;
            }
        }
    }
    problems
}

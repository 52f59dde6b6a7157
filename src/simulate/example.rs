//! The paper's illustrative example (docs/paper.md §6) built from the hand-written
//! [`Planar2`] reference model: three two-link arms, complete graph, true and
//! identified parameters of Table 1, gamma 0.75, K = 6 I, beta = 40 I,
//! H1 = H2 = J = 3 I, reference `[40 deg, 20 deg] sin(2 pi t)`, initial angles
//! `[80, 10]`, `[100, 8]`, `[105, 8]` deg, zero initial velocities, no
//! disturbance. For tests, benches and cross-checks of compiled models; the
//! synchronising gain `Ks` is the caller's (docs/paper.md §7: the paper's own gains do
//! not satisfy (19), syncc computes its own).

use std::sync::Arc;

use nalgebra::DMatrix;

use super::model::Planar2;
use super::network::{Network, RobotSpec};
use super::signal::SineReference;

/// Gravitational acceleration of the example (m/s^2).
pub const G: f64 = 9.8;

/// `(true mass, identified mass)` per arm (both links), Table 1.
pub const MASSES: [(f64, f64); 3] = [(11.0, 11.5), (8.0, 8.5), (7.5, 8.0)];

/// `(true, identified)` link length of every arm (both links), Table 1.
pub const LENGTH: (f64, f64) = (0.45, 0.48);

/// Centre-of-mass distance of both links (m), true and identified.
pub const LC: f64 = 0.3;

/// Initial angles in degrees per arm.
pub const X0_DEG: [[f64; 2]; 3] = [[80.0, 10.0], [100.0, 8.0], [105.0, 8.0]];

/// The arm of the example with mass `m` and link length `l`.
pub fn arm(m: f64, l: f64) -> Planar2 {
    Planar2::new(m, m, l, l, LC, LC, G)
}

/// The example network with synchronising gain `ks` (2 x 2) for every arm.
pub fn paper_network(ks: DMatrix<f64>) -> Network {
    let deg = std::f64::consts::PI / 180.0;
    let eye = |s: f64| DMatrix::from_diagonal_element(2, 2, s);
    let robots = (0..3)
        .map(|i| RobotSpec {
            name: format!("arm{}", i + 1),
            plant: Arc::new(arm(MASSES[i].0, LENGTH.0)),
            model: Arc::new(arm(MASSES[i].1, LENGTH.1)),
            k: eye(6.0),
            beta: eye(40.0),
            ks: ks.clone(),
            h1: eye(3.0),
            h2: eye(3.0),
            j: eye(3.0),
            gamma: 0.75,
            x0: vec![X0_DEG[i][0] * deg, X0_DEG[i][1] * deg],
            dx0: vec![0.0, 0.0],
            disturbance: None,
        })
        .collect();
    Network {
        robots,
        neighbours: vec![vec![1, 2], vec![0, 2], vec![0, 1]],
        reference: Arc::new(SineReference::new(
            vec![40.0 * deg, 20.0 * deg],
            2.0 * std::f64::consts::PI,
        )),
    }
}

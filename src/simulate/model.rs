//! The plant interface the simulator integrates ([`Manipulator`], eq. 1), a
//! hand-written two-link planar arm ([`Planar2`], docs/paper.md §6) that is the
//! **reference implementation for tests and benches only** — production runs
//! use the compiled models of the symbolic stage through the same trait —
//! and [`FreePlant`], the unforced plant as an [`OdeSystem`] (for energy
//! conservation tests).

use nalgebra::{DMatrix, DVector};

use super::linalg::{cholesky_solve_in_place, gemv};
use super::ode::OdeSystem;
use super::SimulateError;

/// A manipulator model `A(x) x'' + B(x, x') x' + C(x) = tau + w` (eq. 1).
///
/// `eval` writes the inertia `A` (n x n, symmetric positive definite), the
/// Coriolis/centripetal matrix `B` (n x n) and the gravity torque `C` (n) at
/// joint angles `q` and velocities `dq`. The buffers are preallocated by the
/// caller with the right shapes; `eval` must overwrite every entry and must
/// not allocate.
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
}

/// Two-link planar arm of docs/paper.md §6 (eq. 26 with the typo in `C1` fixed):
/// rods with inertia about the centre of mass `I_k = m_k l_k^2 / 12`.
///
/// Reference implementation for tests and benches, not the production model
/// path (which compiles the scenario's model expressions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Planar2 {
    /// Mass of link 1 (kg).
    pub m1: f64,
    /// Mass of link 2 (kg).
    pub m2: f64,
    /// Length of link 1 (m).
    pub l1: f64,
    /// Length of link 2 (m).
    pub l2: f64,
    /// Distance from joint 1 to the centre of mass of link 1 (m).
    pub lc1: f64,
    /// Distance from joint 2 to the centre of mass of link 2 (m).
    pub lc2: f64,
    /// Inertia of link 1 about its centre of mass (kg m^2).
    pub i1: f64,
    /// Inertia of link 2 about its centre of mass (kg m^2).
    pub i2: f64,
    /// Gravitational acceleration (m/s^2); 0 gives the unforced, gravity-free arm.
    pub g: f64,
}

impl Planar2 {
    /// Arm with rod inertias `I_k = m_k l_k^2 / 12` (docs/paper.md §6).
    pub fn new(m1: f64, m2: f64, l1: f64, l2: f64, lc1: f64, lc2: f64, g: f64) -> Self {
        Planar2 {
            m1,
            m2,
            l1,
            l2,
            lc1,
            lc2,
            i1: m1 * l1 * l1 / 12.0,
            i2: m2 * l2 * l2 / 12.0,
            g,
        }
    }

    /// Kinetic energy `x'^T A(x) x' / 2` plus potential energy (zero when `g = 0`).
    pub fn energy(&self, q: &[f64], dq: &[f64]) -> f64 {
        let mut a = DMatrix::zeros(2, 2);
        let mut b = DMatrix::zeros(2, 2);
        let mut c = DVector::zeros(2);
        self.eval(q, dq, &mut a, &mut b, &mut c);
        let v = DVector::from_column_slice(dq);
        let kinetic = 0.5 * v.dot(&(&a * &v));
        let potential = self.g
            * ((self.m1 * self.lc1 + self.m2 * self.l1) * q[0].sin()
                + self.m2 * self.lc2 * (q[0] + q[1]).sin());
        kinetic + potential
    }
}

impl Manipulator for Planar2 {
    fn joints(&self) -> usize {
        2
    }

    fn eval(
        &self,
        q: &[f64],
        dq: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    ) {
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let a22 = self.i2 + self.m2 * self.lc2 * self.lc2;
        let a12 = a22 + self.m2 * self.l1 * self.lc2 * c2;
        let a11 = self.i1
            + self.i2
            + self.m1 * self.lc1 * self.lc1
            + self.m2 * (self.l1 * self.l1 + self.lc2 * self.lc2 + 2.0 * self.l1 * self.lc2 * c2);
        a[(0, 0)] = a11;
        a[(0, 1)] = a12;
        a[(1, 0)] = a12;
        a[(1, 1)] = a22;
        let h = self.m2 * self.l1 * self.lc2 * s2;
        b[(0, 0)] = -h * dq[1];
        b[(0, 1)] = -h * (dq[0] + dq[1]);
        b[(1, 0)] = h * dq[0];
        b[(1, 1)] = 0.0;
        let c12 = (q[0] + q[1]).cos();
        c[0] = (self.m1 * self.lc1 + self.m2 * self.l1) * self.g * q[0].cos()
            + self.m2 * self.lc2 * self.g * c12;
        c[1] = self.m2 * self.lc2 * self.g * c12;
    }
}

/// The unforced plant `A x'' = -B x' - C` (tau = w = 0) as an [`OdeSystem`]
/// with state `[x, x']`; with `g = 0` it conserves kinetic energy.
pub struct FreePlant<'a> {
    plant: &'a dyn Manipulator,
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
        self.plant
            .eval(x, dx, &mut self.a, &mut self.b, &mut self.c);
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

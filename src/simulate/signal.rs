//! Time signals: the common reference `x_r(t)` with exact derivatives
//! ([`Reference`]) and external disturbances `w_i(t)` ([`Disturbance`]):
//! deterministic closures and seeded zero-order-held Gaussian noise that is a
//! pure function of `(seed, robot, joint, t)`, hence reproducible and
//! independent of the integrator's step sequence.

use super::model::Workspace;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The reference trajectory shared by all robots: `x_r(t)`, `x_r'(t)`,
/// `x_r''(t)` (exact derivatives are the caller's responsibility).
///
/// As for [`super::Manipulator`], the simulator calls
/// [`Reference::eval_with`] with a [`Workspace`] it owns, so that a compiled
/// reference takes no lock; the defaults suit one that needs no scratch.
pub trait Reference: Send + Sync {
    /// Number of joints.
    fn joints(&self) -> usize;
    /// Writes `x_r(t)`, `x_r'(t)` and `x_r''(t)`.
    fn eval(&self, t: f64, r: &mut [f64], dr: &mut [f64], ddr: &mut [f64]);
    /// A fresh work area for [`Reference::eval_with`].
    fn workspace(&self) -> Workspace {
        Workspace::default()
    }
    /// [`Reference::eval`] with the caller's work area (from
    /// [`Reference::workspace`] of this reference); must not allocate.
    fn eval_with(
        &self,
        workspace: &mut Workspace,
        t: f64,
        r: &mut [f64],
        dr: &mut [f64],
        ddr: &mut [f64],
    ) {
        let _ = workspace;
        self.eval(t, r, dr, ddr)
    }
}

/// `x_r,k(t) = amplitude_k * sin(omega t + phase_k) + offset_k`, per joint.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SineReference {
    /// Amplitude per joint (rad).
    pub amplitude: Vec<f64>,
    /// Angular frequency (rad/s), common to all joints.
    pub omega: f64,
    /// Phase per joint (rad).
    pub phase: Vec<f64>,
    /// Offset per joint (rad).
    pub offset: Vec<f64>,
}

impl SineReference {
    /// Zero phase and offset.
    pub fn new(amplitude: Vec<f64>, omega: f64) -> Self {
        let n = amplitude.len();
        SineReference {
            amplitude,
            omega,
            phase: vec![0.0; n],
            offset: vec![0.0; n],
        }
    }
}

impl Reference for SineReference {
    fn joints(&self) -> usize {
        self.amplitude.len()
    }

    fn eval(&self, t: f64, r: &mut [f64], dr: &mut [f64], ddr: &mut [f64]) {
        let w = self.omega;
        for k in 0..self.amplitude.len() {
            let (s, c) = crate::trig::sin_cos(w * t + self.phase[k]);
            let a = self.amplitude[k];
            r[k] = a * s + self.offset[k];
            dr[k] = a * w * c;
            ddr[k] = -a * w * w * s;
        }
    }
}

/// A reference given by a closure `f(t, r, dr, ddr)`.
pub struct FnReference<F> {
    joints: usize,
    f: F,
}

impl<F: Fn(f64, &mut [f64], &mut [f64], &mut [f64]) + Send + Sync> FnReference<F> {
    /// Wraps `f` for `joints` joints.
    pub fn new(joints: usize, f: F) -> Self {
        FnReference { joints, f }
    }
}

impl<F: Fn(f64, &mut [f64], &mut [f64], &mut [f64]) + Send + Sync> Reference for FnReference<F> {
    fn joints(&self) -> usize {
        self.joints
    }
    fn eval(&self, t: f64, r: &mut [f64], dr: &mut [f64], ddr: &mut [f64]) {
        (self.f)(t, r, dr, ddr)
    }
}

/// External disturbance torque `w_i(t)` of one robot (eq. 1).
pub trait Disturbance: Send + Sync {
    /// Writes `w(t)` (one entry per joint) into `w`.
    fn eval(&self, t: f64, w: &mut [f64]);
}

/// A deterministic disturbance given by a closure `f(t, w)`.
pub struct FnDisturbance<F>(pub F);

impl<F: Fn(f64, &mut [f64]) + Send + Sync> Disturbance for FnDisturbance<F> {
    fn eval(&self, t: f64, w: &mut [f64]) {
        (self.0)(t, w)
    }
}

/// Zero-order-held Gaussian noise: on each hold interval
/// `[k * hold, (k + 1) * hold)` joint `j` of robot `robot` takes the value
/// `std_dev[j] * N(0, 1)`, drawn from a ChaCha8 stream keyed by
/// `(seed, robot, j)` at a position fixed by `k`. The value is a pure
/// function of `t`, so runs are reproducible from the seed and independent
/// of the step sequence (and of the controller being simulated).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaussianZoh {
    /// Seed of the random stream.
    pub seed: u64,
    /// Robot index, part of the stream key.
    pub robot: u32,
    /// Standard deviation per joint (N m).
    pub std_dev: Vec<f64>,
    /// Hold time (s), positive.
    pub hold: f64,
}

/// Words of the ChaCha stream reserved per hold interval (the normal sampler
/// uses two words per attempt; rejections beyond 32 attempts are
/// vanishingly rare and would only reuse the next interval's words).
const WORDS_PER_HOLD: u128 = 64;

impl GaussianZoh {
    /// Noise for robot `robot` with the given per-joint standard deviations.
    pub fn new(seed: u64, robot: u32, std_dev: Vec<f64>, hold: f64) -> Self {
        GaussianZoh {
            seed,
            robot,
            std_dev,
            hold,
        }
    }

    /// The standard normal sample of `joint` on hold interval `k`.
    pub fn sample(&self, joint: usize, k: u64) -> f64 {
        standard_normal(self.seed, self.robot, joint, k)
    }
}

/// The standard normal sample on hold interval `k` of the stream keyed by
/// `(seed, robot, joint)`: a pure function of its arguments (the stream is
/// positioned at `k`, so samples need no state and no order).
pub fn standard_normal(seed: u64, robot: u32, joint: usize, k: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((robot as u64) << 32) | joint as u64);
    rng.set_word_pos(k as u128 * WORDS_PER_HOLD);
    StandardNormal.sample(&mut rng)
}

/// The index `k` of the hold interval `[k hold, (k + 1) hold)` holding `t`
/// (0 for `t <= 0` and for a hold that is not positive).
pub fn hold_interval(t: f64, hold: f64) -> u64 {
    if t <= 0.0 || hold.is_nan() || hold <= 0.0 {
        0
    } else {
        (t / hold).floor() as u64
    }
}

impl Disturbance for GaussianZoh {
    fn eval(&self, t: f64, w: &mut [f64]) {
        let k = hold_interval(t, self.hold);
        for (j, v) in w.iter_mut().enumerate() {
            let sd = self.std_dev.get(j).copied().unwrap_or(0.0);
            *v = if sd == 0.0 {
                0.0
            } else {
                sd * self.sample(j, k)
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_is_reproducible_and_held() {
        let d = GaussianZoh::new(7, 1, vec![1.0, 2.0], 0.01);
        let (mut a, mut b, mut c) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        d.eval(0.0123, &mut a);
        d.eval(0.0199, &mut b);
        d.eval(0.0201, &mut c);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let d2 = GaussianZoh::new(7, 1, vec![1.0, 2.0], 0.01);
        let mut a2 = [0.0; 2];
        d2.eval(0.0123, &mut a2);
        assert_eq!(a, a2);
        let d3 = GaussianZoh::new(8, 1, vec![1.0, 2.0], 0.01);
        d3.eval(0.0123, &mut a2);
        assert_ne!(a, a2);
    }

    #[test]
    fn zoh_has_requested_moments() {
        let d = GaussianZoh::new(42, 0, vec![2.0], 1.0);
        let n = 20_000;
        let (mut s, mut s2) = (0.0, 0.0);
        let mut w = [0.0];
        for k in 0..n {
            d.eval(k as f64 + 0.5, &mut w);
            s += w[0];
            s2 += w[0] * w[0];
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // 4-sigma bounds for the sample mean and variance of N(0, 4).
        assert!(mean.abs() < 4.0 * 2.0 / (n as f64).sqrt(), "mean {mean}");
        assert!(
            (var - 4.0).abs() < 4.0 * 4.0 * (2.0 / n as f64).sqrt(),
            "var {var}"
        );
    }

    #[test]
    fn sine_reference_derivatives_match_finite_differences() {
        let r = SineReference::new(vec![0.7, 0.35], 2.0 * std::f64::consts::PI);
        let (mut x, mut dx, mut ddx) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let (mut xp, mut dxp, mut xm, mut dxm) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
        let mut scratch = [0.0; 2];
        let (t, h) = (0.3, 1e-5);
        r.eval(t, &mut x, &mut dx, &mut ddx);
        r.eval(t + h, &mut xp, &mut dxp, &mut scratch);
        r.eval(t - h, &mut xm, &mut dxm, &mut scratch);
        for k in 0..2 {
            assert!(((xp[k] - xm[k]) / (2.0 * h) - dx[k]).abs() < 1e-8);
            assert!(((dxp[k] - dxm[k]) / (2.0 * h) - ddx[k]).abs() < 1e-7);
        }
    }
}

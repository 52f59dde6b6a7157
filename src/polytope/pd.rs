//! Positive definiteness of the inertia over the whole uncertainty box and
//! all joint angles: sound via the lifted vertex set (for fixed `v`,
//! `v' D v` is multi-affine in the atoms, so `D_v > 0` at every vertex
//! implies `D > 0` everywhere), plus random sampling of the real box to
//! produce a concrete counterexample (parameter values and angles) when it
//! fails. Every vertex is proved positive definite by the verified test of
//! [`crate::linalg::verify_lower_bound`], with the rounding of the vertex
//! matrix's evaluation bounded.

use nalgebra::DMatrix;
use rand::distributions::{Distribution, Uniform};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{ParamRange, Polytope, PolytopeError, UncertaintyBox};
use crate::symbolic::{ExprPool, SymMatrix, Tape, Var};

/// Options of [`check_positive_definite`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PdOptions {
    /// Random points of the real box to sample.
    pub samples: usize,
    /// RNG seed (results are deterministic).
    pub seed: u64,
}

impl Default for PdOptions {
    fn default() -> Self {
        PdOptions {
            samples: 4096,
            seed: 0xd00d,
        }
    }
}

/// A point of the real parameter box and joint space.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RealPoint {
    /// Parameter values (certain ones at their value).
    pub params: Vec<f64>,
    /// Joint angles.
    pub q: Vec<f64>,
}

/// Result of [`check_positive_definite`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum PdCheck {
    /// Proved: every vertex matrix is positive definite.
    PositiveDefinite {
        /// Number of (merged) vertices checked.
        vertices: usize,
        /// Smallest eigenvalue over the vertices.
        min_vertex_eigenvalue: f64,
    },
    /// Refuted by a concrete point of the real box.
    NotPositiveDefinite {
        /// Where `D` is not positive definite.
        point: RealPoint,
        /// The smallest eigenvalue of `D` there (at most its rounding level,
        /// see [`crate::linalg`]).
        min_eigenvalue: f64,
        /// The rounding level `tau(D)` of [`crate::linalg`] there: a
        /// positive `min_eigenvalue` below it means `D` is too badly
        /// conditioned to be shown positive definite, not that it is not.
        rounding_level: f64,
    },
    /// A vertex matrix is not positive definite, but no sampled real point
    /// is a counterexample: the lifting's conservatism may be the cause.
    Inconclusive {
        /// The failing vertex (0-based, merged order).
        vertex: usize,
        /// Its atom values, by atom name.
        atom_values: Vec<(String, f64)>,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
        /// Real points sampled without finding a counterexample.
        samples: usize,
    },
}

/// The smallest eigenvalue of the symmetric part of a matrix (reported),
/// and whether the matrix is proved positive definite by
/// [`crate::linalg::verify_lower_bound`] (the decision).
struct LowestEigenvalue {
    /// The smallest eigenvalue (`-inf` when none can be computed).
    value: f64,
    /// Proved positive definite, every rounding error bounded.
    positive_definite: bool,
    /// The rounding level `tau` of [`crate::linalg`] (`inf` when the
    /// eigenvalues cannot be computed): how far the reported eigenvalue may
    /// be from an exact one.
    rounding_level: f64,
}

/// `m`'s smallest eigenvalue and the verified test of `m > 0`, `m` known
/// up to a perturbation of 2-norm `radius`.
fn lowest_eigenvalue(m: &DMatrix<f64>, radius: f64) -> LowestEigenvalue {
    let proved = crate::linalg::verify_lower_bound(m, 0.0, radius).proved;
    match crate::linalg::symmetric_eigenvalues(m) {
        Ok(e) => LowestEigenvalue {
            value: e.min().unwrap_or(f64::NEG_INFINITY),
            positive_definite: proved,
            rounding_level: e.rounding_level(),
        },
        Err(_) => LowestEigenvalue {
            value: f64::NEG_INFINITY,
            positive_definite: false,
            rounding_level: f64::INFINITY,
        },
    }
}

/// A bound on the 2-norm of the rounding error of a vertex matrix
/// evaluated from the multi-affine form at `atom_values`
/// ([`Polytope::matrix_at`]): per entry `sum_t |coef_t| prod |a|`, with
/// one rounding per product and per sum.
fn vertex_radius(poly: &Polytope, atom_values: &[f64]) -> f64 {
    let n = poly.dim;
    let mut magnitude = DMatrix::zeros(n, n);
    let mut roundings = 0;
    for (k, terms) in poly.entries.iter().enumerate() {
        let mut sum = 0.0;
        let mut ops = 0;
        for t in terms {
            let product: f64 = t
                .atoms
                .iter()
                .map(|&a| atom_values.get(a).copied().unwrap_or(f64::INFINITY).abs())
                .product();
            sum += t.coef.abs() * product;
            ops += t.atoms.len() + 2;
        }
        if k < n * n {
            magnitude[(k / n, k % n)] = sum;
        }
        roundings = roundings.max(ops);
    }
    crate::linalg::evaluation_radius(&magnitude, roundings)
}

/// Is the inertia `d` positive definite for every parameter in `ubox` and
/// every joint angle (within the joint limits)? `poly` is the vertex set of
/// `d` over `ubox` ([`super::build_polytope`]): the proof checks its vertices.
pub fn check_positive_definite(
    pool: &ExprPool,
    d: &SymMatrix,
    ubox: &UncertaintyBox,
    poly: &Polytope,
    opts: &PdOptions,
) -> Result<PdCheck, PolytopeError> {
    if let Some(counterexample) = sampled_counterexample(pool, d, ubox, opts)? {
        return Ok(counterexample);
    }
    if poly.vertices.is_empty() {
        return Ok(cube_proof(poly, opts));
    }
    let mut min_v = f64::INFINITY;
    for (k, v) in poly.vertices.iter().enumerate() {
        let LowestEigenvalue {
            value: lam,
            positive_definite,
            ..
        } = lowest_eigenvalue(&v.matrix, vertex_radius(poly, &v.atom_values));
        if !positive_definite {
            return Ok(PdCheck::Inconclusive {
                vertex: k,
                atom_values: poly
                    .atoms
                    .iter()
                    .zip(&v.atom_values)
                    .map(|(a, &x)| (a.name.clone(), x))
                    .collect(),
                min_eigenvalue: lam,
                samples: opts.samples,
            });
        }
        min_v = min_v.min(lam);
    }
    Ok(PdCheck::PositiveDefinite {
        vertices: poly.vertices.len(),
        min_vertex_eigenvalue: min_v,
    })
}

/// Evaluations of the inertia's tape per run ([`Tape::run_lanes_in`]):
/// the sampled points are drawn one after the other from the stream, as
/// in a scalar loop, and evaluated four at a time.
const LANES: usize = 4;

/// How one coordinate of a sampled point is drawn.
enum Draw {
    /// Always this value (a certain parameter, a joint range of zero
    /// width).
    Fixed(f64),
    /// An uncertain parameter: its low end, its high end, or a uniform
    /// point of its interval, each of the four choices `0..4` of the
    /// stream equally likely (`2` and `3` the uniform point; the low end,
    /// nothing more drawn, when the interval has no width).
    Parameter {
        lo: f64,
        hi: f64,
        uniform: Option<Uniform<f64>>,
    },
    /// A joint angle, uniform in its range.
    Joint(Uniform<f64>),
}

impl Draw {
    /// The next value from `rng`. The uniform distributions are built once:
    /// `Uniform::new_inclusive(lo, hi).sample(rng)` is exactly what rand's
    /// `rng.gen_range(lo..=hi)` computes for a float on every call (the same
    /// words read, the same value), without deriving the scale each time.
    fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            Draw::Fixed(v) => *v,
            Draw::Parameter { lo, hi, uniform } => match rng.gen_range(0..4) {
                0 => *lo,
                1 => *hi,
                _ => uniform.as_ref().map_or(*lo, |u| u.sample(rng)),
            },
            Draw::Joint(uniform) => uniform.sample(rng),
        }
    }
}

/// The sampling half of [`check_positive_definite`]: `opts.samples` seeded
/// points of the real box (parameters, then joint angles within their
/// limits or over a full turn) at which the inertia `d` is evaluated by its
/// tape; the first point where it is not proved positive definite is the
/// counterexample (or `None` when every point is).
fn sampled_counterexample(
    pool: &ExprPool,
    d: &SymMatrix,
    ubox: &UncertaintyBox,
    opts: &PdOptions,
) -> Result<Option<PdCheck>, PolytopeError> {
    let n = d.rows();
    let np = ubox.params.len();
    let mut inputs: Vec<Var> = (0..np as u32).map(Var::Param).collect();
    inputs.extend((0..n as u32).map(Var::Q));
    let tape = Tape::compile(pool, d.entries(), &inputs)?;
    let pi = std::f64::consts::PI;
    let mut draws: Vec<Draw> = ubox
        .params
        .iter()
        .map(|p| match *p {
            ParamRange::Certain(v) => Draw::Fixed(v),
            ParamRange::Uncertain(iv) => Draw::Parameter {
                lo: iv.lo,
                hi: iv.hi,
                uniform: (iv.width() > 0.0).then(|| Uniform::new_inclusive(iv.lo, iv.hi)),
            },
        })
        .collect();
    draws.extend((0..n).map(|k| {
        let range = ubox
            .joint_limits
            .get(k)
            .copied()
            .flatten()
            .filter(|l| l.is_bounded())
            .unwrap_or(crate::symbolic::Interval::new(-pi, pi));
        if range.width() > 0.0 {
            Draw::Joint(Uniform::new_inclusive(range.lo, range.hi))
        } else {
            Draw::Fixed(range.lo)
        }
    }));
    // register `r` of lane `l` is register `r` of the scalar register file
    let mut regs: Vec<[f64; LANES]> = tape.registers().into_iter().map(|r| [r; LANES]).collect();
    // where output `k` (row-major) goes in the column-major `m`
    let column_major: Vec<usize> = (0..n * n).map(|k| k / n + (k % n) * n).collect();
    let outputs = tape.output_registers();
    let mut m = DMatrix::zeros(n, n);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut drawn = 0;
    while drawn < opts.samples {
        let count = (opts.samples - drawn).min(LANES);
        for lane in 0..count {
            for (reg, draw) in regs.iter_mut().zip(&draws) {
                reg[lane] = draw.sample(&mut rng);
            }
        }
        drawn += count;
        tape.run_lanes_in(&mut regs)?;
        for lane in 0..count {
            let entries = m.as_mut_slice();
            for (&at, &reg) in column_major.iter().zip(outputs) {
                entries[at] = regs[reg as usize][lane];
            }
            // a sampled point is evaluated by its tape: not proved positive
            // definite there (radius 0, the matrix as computed) is a
            // counterexample or an ill-conditioned point (the eigenvalues
            // are computed for the report only then)
            if crate::linalg::proves_positive_definite(&m) {
                continue;
            }
            let lowest = lowest_eigenvalue(&m, 0.0);
            if !lowest.positive_definite {
                let x: Vec<f64> = regs[..np + n].iter().map(|r| r[lane]).collect();
                return Ok(Some(PdCheck::NotPositiveDefinite {
                    point: RealPoint {
                        params: x[..np].to_vec(),
                        q: x[np..].to_vec(),
                    },
                    min_eigenvalue: lowest.value,
                    rounding_level: lowest.rounding_level,
                }));
            }
        }
    }
    Ok(None)
}

/// The proof for a polytope without vertices (the matrix-cube form): with
/// `D = D0 + sum_j delta_j D_j` ([`super::cube::affine_cube`]) and
/// `X_j = |D_j|` (the matrix absolute value), `X_j +- D_j >= L_j I` proved,
/// then `D0 - sum_j X_j > sum_j max(0, -L_j)` proved gives `D > 0` on the
/// whole unit box: `delta_j D_j >= -X_j - max(0, -L_j) I` for `|delta_j| <= 1`
/// (docs/lmi-format.md, "The matrix-cube relaxation", with `H = I/2`).
/// Sound, and exact when every `D_j` has rank one; a failure is
/// inconclusive, reported at the box's centre.
fn cube_proof(poly: &Polytope, opts: &PdOptions) -> PdCheck {
    let cube = super::cube::affine_cube(poly);
    let n = poly.dim;
    let mut nominal = cube.d0.clone();
    let mut magnitude = cube.d0.abs();
    let mut shortfall = 0.0f64;
    for v in &cube.variables {
        let x = matrix_absolute_value(&v.d);
        let mut bounds = DMatrix::zeros(2 * n, 2 * n);
        bounds.view_mut((0, 0), (n, n)).copy_from(&(&x - &v.d));
        bounds.view_mut((n, n), (n, n)).copy_from(&(&x + &v.d));
        let lower = crate::linalg::verified_lower_eigenvalue(&bounds, 0.0);
        shortfall = (shortfall + (-lower).max(0.0)).next_up();
        magnitude += x.abs();
        nominal -= &x;
    }
    let radius = crate::linalg::evaluation_radius(&magnitude, cube.variables.len() + 1);
    let proved = crate::linalg::verify_lower_bound(&nominal, shortfall, radius).proved;
    let lowest = crate::linalg::symmetric_eigenvalues(&nominal)
        .ok()
        .and_then(|e| e.min())
        .unwrap_or(f64::NEG_INFINITY);
    if proved {
        PdCheck::PositiveDefinite {
            vertices: 0,
            min_vertex_eigenvalue: lowest,
        }
    } else {
        PdCheck::Inconclusive {
            vertex: 0,
            atom_values: poly
                .atoms
                .iter()
                .map(|a| (a.name.clone(), a.range.mid()))
                .collect(),
            min_eigenvalue: lowest,
            samples: opts.samples,
        }
    }
}

/// `|S|` of the symmetric part `S` of `m`: the same eigenvectors, the
/// absolute values of the eigenvalues (`|S| >= +-S`, up to rounding, which
/// the proof bounds).
fn matrix_absolute_value(m: &DMatrix<f64>) -> DMatrix<f64> {
    let s = crate::linalg::symmetric_part(m);
    let eig = nalgebra::SymmetricEigen::new(s);
    let abs = eig.eigenvalues.map(f64::abs);
    let x = &eig.eigenvectors * DMatrix::from_diagonal(&abs) * eig.eigenvectors.transpose();
    crate::linalg::symmetric_part(&x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`Draw`]'s premise: a float distribution built once reads the same
    /// words and gives the same values as `gen_range` on every call, for
    /// wide, narrow, negative, subnormal-width and one-point ranges.
    #[test]
    fn a_uniform_built_once_gives_gen_range_values() {
        let ranges = [
            (-std::f64::consts::PI, std::f64::consts::PI),
            (6.3, 7.7),
            (0.4, 0.5),
            (-1e300, 1e300),
            (1.0, 1.0f64.next_up()),
            (0.0, 5e-324),
            (-3.0, -2.5),
            (2.0, 2.0),
        ];
        for (k, &(lo, hi)) in ranges.iter().enumerate() {
            let uniform = Uniform::new_inclusive(lo, hi);
            let mut a = ChaCha8Rng::seed_from_u64(k as u64);
            let mut b = ChaCha8Rng::seed_from_u64(k as u64);
            for _ in 0..10_000 {
                let (x, y) = (uniform.sample(&mut a), b.gen_range(lo..=hi));
                assert_eq!(x.to_bits(), y.to_bits(), "[{lo}, {hi}]");
            }
            assert_eq!(a.get_word_pos(), b.get_word_pos());
        }
    }
}

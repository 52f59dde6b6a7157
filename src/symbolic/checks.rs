//! Model checks with structured results (the front end attaches spans):
//! symbolic symmetry of the inertia, and the skew-symmetry property
//! `v'(A'/2 - B)v = 0` (docs/paper.md §1). Each check first tries a symbolic proof
//! (canonical polynomial expansion, [`ExprPool::poly_equal`]); entries it
//! cannot prove are tested numerically at many random points with a tight
//! relative tolerance, and the result says which evidence it rests on.
//! Positive definiteness over the box lives in [`crate::polytope`], which
//! owns the vertex machinery it needs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::error::SymbolicError;
use super::expr::{ExprId, ExprPool, Var};
use super::interval::Interval;
use super::matrix::SymMatrix;
use super::tape::Tape;

/// Ranges to sample for numeric checks (a certain parameter is a point).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SampleBox {
    /// Parameter ranges, by parameter index.
    pub params: Vec<Interval>,
    /// Joint angle ranges.
    pub q: Vec<Interval>,
    /// Joint velocity ranges.
    pub dq: Vec<Interval>,
}

impl SampleBox {
    /// A box with the given parameter ranges, angles in `[-pi, pi]` and
    /// velocities in `[-2, 2]` rad/s for `n_q` joints.
    pub fn with_params(params: Vec<Interval>, n_q: usize) -> Self {
        let pi = std::f64::consts::PI;
        SampleBox {
            params,
            q: vec![Interval::new(-pi, pi); n_q],
            dq: vec![Interval::new(-2.0, 2.0); n_q],
        }
    }

    fn sample(&self, rng: &mut ChaCha8Rng) -> Point {
        let draw = |iv: &Interval, rng: &mut ChaCha8Rng| {
            if iv.width() > 0.0 && iv.is_bounded() {
                rng.gen_range(iv.lo..=iv.hi)
            } else {
                iv.lo
            }
        };
        Point {
            params: self.params.iter().map(|iv| draw(iv, rng)).collect(),
            q: self.q.iter().map(|iv| draw(iv, rng)).collect(),
            dq: self.dq.iter().map(|iv| draw(iv, rng)).collect(),
        }
    }
}

/// Options of the numeric fallback.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckOptions {
    /// Number of random points.
    pub samples: usize,
    /// RNG seed (results are deterministic).
    pub seed: u64,
    /// Relative tolerance of the numeric test: `|sum of terms| <= rel_tol * sum of |terms|`.
    pub rel_tol: f64,
    /// Relative tolerance on polynomial coefficients in the symbolic proof.
    pub symbolic_rel_tol: f64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            samples: 2000,
            seed: 0x5eed,
            rel_tol: 1e-9,
            symbolic_rel_tol: 1e-10,
        }
    }
}

/// A point of the sample box.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Point {
    /// Parameter values.
    pub params: Vec<f64>,
    /// Joint angles.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub dq: Vec<f64>,
}

/// What a passing check rests on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Evidence {
    /// Every entry proved by canonical polynomial expansion (up to
    /// floating-point rounding of the constant coefficients).
    Symbolic,
    /// Some entries were not provable symbolically; they held at every
    /// sampled point.
    Numeric {
        /// The entries `(row, col)` (0-based) that needed sampling.
        unproved: Vec<(usize, usize)>,
        /// Number of points sampled.
        points: usize,
        /// Largest relative residual seen.
        max_rel_residual: f64,
    },
}

/// A numeric counterexample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Witness {
    /// Where the property fails.
    pub point: Point,
    /// The residual (should be 0).
    pub residual: f64,
    /// Sum of the magnitudes of the terms (the residual's scale).
    pub scale: f64,
}

/// Result of [`check_symmetric`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum SymmetryCheck {
    /// `A = A'`.
    Symmetric {
        /// What the verdict rests on.
        evidence: Evidence,
    },
    /// `A_ij != A_ji` (0-based, `row < col`).
    Asymmetric {
        /// Row of the upper entry.
        row: usize,
        /// Column of the upper entry.
        col: usize,
        /// `A_ij` rendered.
        upper: String,
        /// `A_ji` rendered.
        lower: String,
        /// Where they differ: residual `A_ij - A_ji`.
        witness: Witness,
    },
}

/// Result of [`check_skew_symmetry`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum SkewCheck {
    /// `N = A'/2 - B` is skew: `N + N' = 0`.
    Holds {
        /// What the verdict rests on.
        evidence: Evidence,
    },
    /// `N_ij + N_ji != 0` (0-based, `row <= col`).
    Fails {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// `N_ij + N_ji` rendered (simplified).
        residual: String,
        /// Where it is nonzero.
        witness: Witness,
    },
}

/// For entries each given as terms that must sum to zero: the first entry
/// (in the given order) failing at some sample, with its worst point, or
/// the largest relative residual when all hold.
fn numeric_search(
    pool: &ExprPool,
    entries: &[Vec<ExprId>],
    sbox: &SampleBox,
    opts: &CheckOptions,
) -> Result<Result<f64, (usize, Witness)>, SymbolicError> {
    let mut inputs: Vec<Var> = Vec::new();
    inputs.extend((0..sbox.params.len() as u32).map(Var::Param));
    inputs.extend((0..sbox.q.len() as u32).map(Var::Q));
    inputs.extend((0..sbox.dq.len() as u32).map(Var::Dq));
    let flat: Vec<ExprId> = entries.iter().flatten().copied().collect();
    let tape = Tape::compile(pool, &flat, &inputs)?;
    let mut scratch = tape.scratch();
    let mut out = vec![0.0; flat.len()];
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut worst: Vec<Option<(f64, Witness)>> = vec![None; entries.len()];
    let mut max_rel: f64 = 0.0;
    let mut x = Vec::with_capacity(inputs.len());
    for _ in 0..opts.samples {
        let p = sbox.sample(&mut rng);
        x.clear();
        x.extend(&p.params);
        x.extend(&p.q);
        x.extend(&p.dq);
        tape.eval(&x, &mut scratch, &mut out)?;
        let mut k = 0;
        for (ei, terms) in entries.iter().enumerate() {
            let vals = &out[k..k + terms.len()];
            k += terms.len();
            let residual: f64 = vals.iter().sum();
            let scale: f64 = vals.iter().map(|v| v.abs()).sum();
            let rel = if scale > 0.0 {
                residual.abs() / scale
            } else if residual == 0.0 {
                0.0
            } else {
                f64::INFINITY
            };
            let bad = residual.is_nan() || residual.abs() > opts.rel_tol * scale;
            if bad {
                let better = worst[ei].as_ref().map(|(r, _)| rel > *r).unwrap_or(true);
                if better {
                    worst[ei] = Some((
                        rel,
                        Witness {
                            point: p.clone(),
                            residual,
                            scale,
                        },
                    ));
                }
            } else {
                max_rel = max_rel.max(rel);
            }
        }
    }
    for (ei, w) in worst.into_iter().enumerate() {
        if let Some((_, w)) = w {
            return Ok(Err((ei, w)));
        }
    }
    Ok(Ok(max_rel))
}

fn square(a: &SymMatrix, what: &str) -> Result<usize, SymbolicError> {
    if !a.is_square() {
        return Err(SymbolicError::Shape {
            expected: format!("a square {what}"),
            found: format!("{}x{}", a.rows(), a.cols()),
        });
    }
    Ok(a.rows())
}

/// Is the inertia `a` symmetric? Symbolic proof per entry pair, numeric
/// fallback on `sbox` for the pairs it cannot prove.
pub fn check_symmetric(
    pool: &mut ExprPool,
    a: &SymMatrix,
    sbox: &SampleBox,
    opts: &CheckOptions,
) -> Result<SymmetryCheck, SymbolicError> {
    let n = square(a, "inertia matrix")?;
    let mut unproved = Vec::new();
    let mut terms = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let (u, l) = (a.get(i, j), a.get(j, i));
            let (Some(u), Some(l)) = (u, l) else { continue };
            // an expansion that grows too large is "not proved": sample instead
            if !pool
                .poly_equal(u, l, opts.symbolic_rel_tol)
                .unwrap_or(false)
            {
                unproved.push((i, j));
                let nl = pool.neg(l);
                terms.push(vec![u, nl]);
            }
        }
    }
    if unproved.is_empty() {
        return Ok(SymmetryCheck::Symmetric {
            evidence: Evidence::Symbolic,
        });
    }
    match numeric_search(pool, &terms, sbox, opts)? {
        Ok(max_rel) => Ok(SymmetryCheck::Symmetric {
            evidence: Evidence::Numeric {
                unproved,
                points: opts.samples,
                max_rel_residual: max_rel,
            },
        }),
        Err((k, witness)) => {
            let (row, col) = unproved[k];
            let upper = a.get(row, col).map(|e| pool.display(e)).unwrap_or_default();
            let lower = a.get(col, row).map(|e| pool.display(e)).unwrap_or_default();
            Ok(SymmetryCheck::Asymmetric {
                row,
                col,
                upper,
                lower,
                witness,
            })
        }
    }
}

/// Does `N = A'/2 - B` satisfy `N + N' = 0` (so that `v'(A'/2 - B)v = 0`
/// for all `v`; docs/paper.md §1)? `A' = sum_k dA/dq_k dq_k` over `n_q` joints.
pub fn check_skew_symmetry(
    pool: &mut ExprPool,
    a: &SymMatrix,
    b: &SymMatrix,
    sbox: &SampleBox,
    opts: &CheckOptions,
) -> Result<SkewCheck, SymbolicError> {
    let n = square(a, "inertia matrix")?;
    if b.rows() != n || b.cols() != n {
        return Err(SymbolicError::Shape {
            expected: format!("a {n}x{n} Coriolis matrix"),
            found: format!("{}x{}", b.rows(), b.cols()),
        });
    }
    let ad = a.time_derivative(pool, n);
    let half = pool.constant(0.5);
    let mut unproved = Vec::new();
    let mut terms = Vec::new();
    let mut residuals = Vec::new();
    for i in 0..n {
        for j in i..n {
            let (Some(adij), Some(adji), Some(bij), Some(bji)) =
                (ad.get(i, j), ad.get(j, i), b.get(i, j), b.get(j, i))
            else {
                continue;
            };
            let s = pool.add(adij, adji);
            let lhs = pool.mul(half, s);
            let rhs = pool.add(bij, bji);
            if !pool
                .poly_equal(lhs, rhs, opts.symbolic_rel_tol)
                .unwrap_or(false)
            {
                unproved.push((i, j));
                let h1 = pool.mul(half, adij);
                let h2 = pool.mul(half, adji);
                let n1 = pool.neg(bij);
                let n2 = pool.neg(bji);
                terms.push(vec![h1, n1, h2, n2]);
                let r = pool.sub(lhs, rhs);
                let r = pool.simplify(r, 1e-12).unwrap_or(r);
                residuals.push(pool.display(r));
            }
        }
    }
    if unproved.is_empty() {
        return Ok(SkewCheck::Holds {
            evidence: Evidence::Symbolic,
        });
    }
    match numeric_search(pool, &terms, sbox, opts)? {
        Ok(max_rel) => Ok(SkewCheck::Holds {
            evidence: Evidence::Numeric {
                unproved,
                points: opts.samples,
                max_rel_residual: max_rel,
            },
        }),
        Err((k, witness)) => {
            let (row, col) = unproved[k];
            Ok(SkewCheck::Fails {
                row,
                col,
                residual: residuals[k].clone(),
                witness,
            })
        }
    }
}

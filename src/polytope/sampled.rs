//! The conservatism figure of LMI (20): for a given `H`, the smallest
//! `lambda_min(H D(x) + D(x)' H)` found over real points `x` (parameters in
//! their intervals, joint angles within their limits or over a full turn)
//! of a robot's uncertainty box (docs/lmi-format.md, "Conservatism").
//!
//! Every sampled `x` is a real plant, so the sampled minimum is an upper
//! bound on the smallest eigenvalue over the box: no exact method can
//! certify (20) with this `H` at a larger margin. The certified margin (the
//! vertex set's or the matrix cube's lower bound) is at most this figure;
//! their ratio is the price of the relaxation.
//!
//! The points are deterministic: every corner of the uncertain parameters
//! (or a seeded selection of them) paired with the points of a grid over the
//! joints that `D` depends on, then seeded uniform points of the box
//! ([`crate::random`], domain [`crate::random::Domain::Conservatism`]), then
//! a coordinate descent from the worst of them. The count is fixed by
//! [`SampleOptions`], so the cost is bounded and the result reproducible.

use nalgebra::DMatrix;
use serde::Serialize;

use super::{ParamRange, Polytope, PolytopeError, RealPoint, UncertaintyBox};
use crate::random::{Domain, Stream};
use crate::symbolic::{ExprPool, Sym, SymMatrix, Tape, Var};

/// How many real points [`sampled_margin`] evaluates, and where.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampleOptions {
    /// At most this many corners of the uncertain parameters (all of them
    /// when there are no more; else the two extreme corners and seeded
    /// ones).
    pub corners: usize,
    /// Points of the angle grid at most (per joint the largest count `g >=
    /// 2` with `g^J` within it; a joint limit's grid includes its ends, a
    /// free joint's is `-pi + 2 pi k / g`).
    pub grid: usize,
    /// Pairs of a corner and a grid point at most (all pairs when there are
    /// no more).
    pub structured: usize,
    /// Seeded uniform points of the box.
    pub random: usize,
    /// Coordinate descents, each from one of the worst points so far.
    pub descents: usize,
    /// Evaluations per descent at most.
    pub descent_evaluations: usize,
    /// The seed of the stream.
    pub seed: u64,
}

impl Default for SampleOptions {
    fn default() -> Self {
        SampleOptions {
            corners: 256,
            grid: 256,
            structured: 1024,
            random: 256,
            descents: 3,
            descent_evaluations: 160,
            seed: 0x5eed_c0de,
        }
    }
}

/// The smallest `lambda_min(H D(x) + D(x)' H)` over the sampled real points.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampledMargin {
    /// The minimum (`inf` when no point could be evaluated).
    pub value: f64,
    /// Where it was found.
    pub point: RealPoint,
    /// How many points were evaluated.
    pub samples: usize,
    /// The parameters and joints varied (indices into `point.params`, then
    /// into `point.q`): uncertain parameters of nonzero width and the
    /// joints the inertia depends on.
    #[serde(skip)]
    pub varied: (Vec<usize>, Vec<usize>),
}

/// One coordinate of the real box: a parameter or a joint.
#[derive(Clone, Copy, Debug)]
struct Coordinate {
    /// Its index in the point vector (parameters, then joints).
    slot: usize,
    lo: f64,
    hi: f64,
    /// A joint without limit (its angle wraps around).
    free: bool,
    /// Grid points along it (joints only).
    grid: usize,
}

impl Coordinate {
    /// `x` moved into the coordinate's range (wrapped for a free joint).
    fn clamp(&self, x: f64) -> f64 {
        if self.free {
            let tau = std::f64::consts::TAU;
            x - tau * ((x - self.lo) / tau).floor()
        } else {
            x.clamp(self.lo, self.hi)
        }
    }

    /// Grid point `k` of `self.grid`.
    fn grid_point(&self, k: usize) -> f64 {
        if self.free {
            self.lo + (self.hi - self.lo) * k as f64 / self.grid as f64
        } else if self.grid < 2 {
            self.lo
        } else {
            self.lo + (self.hi - self.lo) * k as f64 / (self.grid - 1) as f64
        }
    }
}

/// The joints `poly`'s atoms depend on (every joint when an opaque subterm
/// is among them), ascending.
fn joints_of(poly: &Polytope, joints: usize) -> Vec<usize> {
    let mut used = vec![false; joints];
    for atom in &poly.atoms {
        match atom.sym {
            Sym::Cos(f) | Sym::Sin(f) => {
                for (k, _) in f.terms() {
                    if let Some(u) = used.get_mut(k as usize) {
                        *u = true;
                    }
                }
            }
            Sym::Q(k) => {
                if let Some(u) = used.get_mut(k as usize) {
                    *u = true;
                }
            }
            Sym::Opaque(_) => used.iter_mut().for_each(|u| *u = true),
            Sym::Param(_) | Sym::Dq(_) | Sym::Time => {}
        }
    }
    (0..joints).filter(|&k| used[k]).collect()
}

/// The largest `g >= 2` with `g^joints <= limit` (2 when even `2^joints`
/// exceeds it; 1 without joints).
fn grid_per_joint(joints: usize, limit: usize) -> usize {
    if joints == 0 {
        return 1;
    }
    let mut g = 2usize;
    while (g + 1)
        .checked_pow(joints as u32)
        .is_some_and(|total| total <= limit)
    {
        g += 1;
    }
    g
}

/// The smallest eigenvalue of the symmetric `f` (`inf` when it is not
/// finite): in closed form up to order 2, by nalgebra's symmetric
/// eigenvalues above.
fn lowest_eigenvalue(f: &DMatrix<f64>) -> f64 {
    if f.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    match f.nrows() {
        0 => f64::INFINITY,
        1 => f[(0, 0)],
        2 => {
            let (a, b, d) = (f[(0, 0)], f[(0, 1)], f[(1, 1)]);
            0.5 * (a + d) - (0.5 * (a - d)).hypot(b)
        }
        _ => f
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
    }
}

/// The smallest `lambda_min(H D(x) + D(x)' H)` over deterministic real
/// points `x` of `ubox` (module docs): `d` is the inertia, `poly` its set
/// (for the joints it depends on), `h` the solved or given `H`.
pub fn sampled_margin(
    pool: &ExprPool,
    d: &SymMatrix,
    ubox: &UncertaintyBox,
    poly: &Polytope,
    h: &DMatrix<f64>,
    opts: &SampleOptions,
) -> Result<SampledMargin, PolytopeError> {
    let n = d.rows();
    if h.shape() != (n, n) {
        return Err(PolytopeError::Internal {
            what: format!(
                "H of the conservatism sampling is {}x{}, the inertia {n}x{n}",
                h.nrows(),
                h.ncols()
            ),
        });
    }
    let np = ubox.params.len();
    let mut inputs: Vec<Var> = (0..np as u32).map(Var::Param).collect();
    inputs.extend((0..n as u32).map(Var::Q));
    let tape = Tape::compile(pool, d.entries(), &inputs)?;
    let mut scratch = tape.scratch();
    // the tape writes D row-major, so the column-major `dt` holds D'; then
    // `D' H + (D' H)' = H D + D' H`
    let mut dt = DMatrix::<f64>::zeros(n, n);
    let mut f = DMatrix::<f64>::zeros(n, n);
    let mut evaluate = |x: &[f64]| -> Result<f64, PolytopeError> {
        tape.eval(x, &mut scratch, dt.as_mut_slice())?;
        dt.mul_to(h, &mut f);
        for i in 0..n {
            for j in 0..i {
                let s = f[(i, j)] + f[(j, i)];
                f[(i, j)] = s;
                f[(j, i)] = s;
            }
            f[(i, i)] *= 2.0;
        }
        Ok(lowest_eigenvalue(&f))
    };

    // the base point: certain parameters at their value, uncertain ones at
    // the centre, joints at 0
    let mut base = vec![0.0; np + n];
    let mut params = Vec::new();
    for (i, p) in ubox.params.iter().enumerate() {
        match *p {
            ParamRange::Certain(v) => base[i] = v,
            ParamRange::Uncertain(iv) => {
                base[i] = iv.mid();
                if iv.width() > 0.0 {
                    params.push(Coordinate {
                        slot: i,
                        lo: iv.lo,
                        hi: iv.hi,
                        free: false,
                        grid: 0,
                    });
                }
            }
        }
    }
    let joints = joints_of(poly, n);
    let g = grid_per_joint(joints.len(), opts.grid);
    let pi = std::f64::consts::PI;
    let angles: Vec<Coordinate> = joints
        .iter()
        .map(|&k| {
            let limit = ubox
                .joint_limits
                .get(k)
                .copied()
                .flatten()
                .filter(|l| l.is_bounded());
            match limit {
                Some(l) => Coordinate {
                    slot: np + k,
                    lo: l.lo,
                    hi: l.hi,
                    free: false,
                    grid: if l.width() > 0.0 { g } else { 1 },
                },
                None => Coordinate {
                    slot: np + k,
                    lo: -pi,
                    hi: pi,
                    free: true,
                    grid: g,
                },
            }
        })
        .collect();
    for a in &angles {
        base[a.slot] = a.grid_point(0);
    }

    let mut stream = Stream::new(opts.seed, Domain::Conservatism, 0);
    // corners of the uncertain parameters, as bit masks
    let all_corners = u32::try_from(params.len())
        .ok()
        .and_then(|p| 1usize.checked_shl(p))
        .filter(|&c| c <= opts.corners.max(2));
    let corners: Vec<Vec<bool>> = match all_corners {
        Some(count) => (0..count)
            .map(|c| (0..params.len()).map(|b| (c >> b) & 1 == 1).collect())
            .collect(),
        None => {
            let mut list = vec![vec![false; params.len()], vec![true; params.len()]];
            while list.len() < opts.corners.max(2) {
                list.push(params.iter().map(|_| stream.word() & 1 == 1).collect());
            }
            list
        }
    };
    let grid_size: usize = angles.iter().map(|a| a.grid).product();
    let grid_point = |index: usize, x: &mut [f64]| {
        let mut rest = index;
        for a in &angles {
            x[a.slot] = a.grid_point(rest % a.grid);
            rest /= a.grid;
        }
    };
    let set_corner = |corner: &[bool], x: &mut [f64]| {
        for (c, &high) in params.iter().zip(corner) {
            x[c.slot] = if high { c.hi } else { c.lo };
        }
    };

    let mut best: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut samples = 0usize;
    let consider = |value: f64, x: &[f64], best: &mut Vec<(f64, Vec<f64>)>| {
        // keep the `descents` lowest distinct points, lowest first
        let keep = opts.descents.max(1);
        if best.len() < keep || value < best[best.len() - 1].0 {
            if best.iter().any(|(_, y)| y == x) {
                return;
            }
            let at = best.partition_point(|(v, _)| *v <= value);
            // a full list drops its last point (above `value`, so `at` is
            // before it): its buffer takes the new one
            let mut point = if best.len() < keep {
                Vec::with_capacity(x.len())
            } else {
                best.pop().map(|(_, y)| y).unwrap_or_default()
            };
            point.clear();
            point.extend_from_slice(x);
            best.insert(at, (value, point));
        }
    };
    let pairs = corners.len().saturating_mul(grid_size);
    let structured = pairs.min(opts.structured.max(1));
    let mut x = base.clone();
    for i in 0..structured {
        let (corner, grid) = if pairs <= opts.structured {
            (i / grid_size, i % grid_size)
        } else {
            (i % corners.len(), (i + i / corners.len()) % grid_size)
        };
        set_corner(&corners[corner], &mut x);
        grid_point(grid, &mut x);
        let v = evaluate(&x)?;
        samples += 1;
        consider(v, &x, &mut best);
    }
    // a box of one point (nothing uncertain, every joint fixed) has nothing
    // to draw: the structured pass evaluated it
    let varying = params.iter().chain(&angles).any(|c| c.hi > c.lo);
    for _ in 0..if varying { opts.random } else { 0 } {
        for c in params.iter().chain(&angles) {
            x[c.slot] = c.clamp(stream.uniform(c.lo, c.hi));
        }
        let v = evaluate(&x)?;
        samples += 1;
        consider(v, &x, &mut best);
    }

    // coordinate descent from each of the worst points
    let coords: Vec<Coordinate> = params.iter().chain(&angles).copied().collect();
    let starts = best.clone();
    for (start_value, start) in starts {
        let mut x = start;
        let mut value = start_value;
        let mut steps: Vec<f64> = coords
            .iter()
            .map(|c| {
                let w = c.hi - c.lo;
                if c.grid > 1 {
                    w / (2 * c.grid) as f64
                } else {
                    w / 4.0
                }
            })
            .collect();
        let mut evaluations = 0usize;
        'descent: while evaluations < opts.descent_evaluations {
            let mut improved = false;
            for (c, step) in coords.iter().zip(&steps) {
                for sign in [1.0, -1.0] {
                    if evaluations >= opts.descent_evaluations {
                        break 'descent;
                    }
                    // the step tried in place, undone unless it improves
                    let from = x[c.slot];
                    let to = c.clamp(from + sign * step);
                    if to == from {
                        continue;
                    }
                    x[c.slot] = to;
                    let v = evaluate(&x)?;
                    evaluations += 1;
                    if v < value {
                        value = v;
                        improved = true;
                        break;
                    }
                    x[c.slot] = from;
                }
            }
            if !improved {
                let mut moving = false;
                for (c, step) in coords.iter().zip(&mut steps) {
                    *step *= 0.5;
                    moving |= *step > 1e-9 * (c.hi - c.lo);
                }
                if !moving {
                    break;
                }
            }
        }
        samples += evaluations;
        consider(value, &x, &mut best);
    }

    let (value, point) = best
        .into_iter()
        .next()
        .unwrap_or((f64::INFINITY, base.clone()));
    Ok(SampledMargin {
        value,
        point: RealPoint {
            params: point[..np].to_vec(),
            q: point[np..].to_vec(),
        },
        samples,
        varied: (
            params.iter().map(|c| c.slot).collect(),
            angles.iter().map(|c| c.slot - np).collect(),
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_per_joint_stays_within_its_limit() {
        assert_eq!(grid_per_joint(0, 256), 1);
        assert_eq!(grid_per_joint(1, 256), 256);
        assert_eq!(grid_per_joint(2, 256), 16);
        assert_eq!(grid_per_joint(5, 256), 3);
        assert_eq!(grid_per_joint(9, 256), 2, "2^9 > 256: two points a joint");
    }

    #[test]
    fn a_free_joint_wraps_and_a_limited_one_is_clamped() {
        let pi = std::f64::consts::PI;
        let free = Coordinate {
            slot: 0,
            lo: -pi,
            hi: pi,
            free: true,
            grid: 4,
        };
        assert!((free.clamp(pi + 0.5) - (-pi + 0.5)).abs() < 1e-12);
        assert_eq!(free.grid_point(2), 0.0);
        let limited = Coordinate {
            slot: 0,
            lo: -1.0,
            hi: 1.0,
            free: false,
            grid: 3,
        };
        assert_eq!(limited.clamp(1.5), 1.0);
        assert_eq!(
            (0..3).map(|k| limited.grid_point(k)).collect::<Vec<_>>(),
            vec![-1.0, 0.0, 1.0]
        );
    }

    #[test]
    fn the_closed_form_agrees_with_the_eigenvalue_routine() {
        let f = DMatrix::from_row_slice(2, 2, &[2.0, -0.7, -0.7, 0.5]);
        let e = crate::linalg::symmetric_eigenvalues(&f)
            .ok()
            .and_then(|e| e.min())
            .unwrap_or(f64::NAN);
        assert!((lowest_eigenvalue(&f) - e).abs() < 1e-14);
        let g = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.2, 0.0, 0.2, 3.0]);
        let e = crate::linalg::symmetric_eigenvalues(&g)
            .ok()
            .and_then(|e| e.min())
            .unwrap_or(f64::NAN);
        assert!((lowest_eigenvalue(&g) - e).abs() < 1e-14);
    }
}

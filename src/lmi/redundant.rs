//! Implied blocks of a standard form, left out of the solve
//! (docs/lmi-format.md, "Implied vertex blocks").
//!
//! A PSD block `M_v(x) = sum_i x_i F_i^v - F_0^v` whose coefficients
//! `(F_0^v, F_1^v, ..., F_m^v)` are a convex combination `sum_w lambda_w
//! (F_0^w, ..., F_m^w)` of those of other blocks of its order is implied by
//! them: `M_v(x) = sum_w lambda_w M_w(x)`, a sum of PSD matrices with
//! nonnegative weights, is PSD wherever they are, and the smallest
//! eigenvalue being concave, `lambda_min(M_v(x)) >= min_w lambda_min(M_w(x))`.
//! The vertex instances of (20) are such a family: the inertia's vertex
//! matrices of the paper's arms are 64 points of a 3-dimensional affine
//! space, of which 32 are extreme.
//!
//! [`implied_blocks`] finds, among the PSD blocks of each order (families
//! of at least [`MIN_FAMILY`]), those in the convex hull of the others: in
//! block order, each block is tested against the blocks not yet left out
//! (so of two equal blocks one stays, and the hull of the kept blocks is
//! the hull of all) by phase 1 of the simplex method in the family's affine
//! hull. The test is floating point; what makes it safe is
//! [`implied_hold`]: after the reduced solve, every block left out must be
//! at least as positive at the returned point as the least positive kept
//! block of its order, or the run solves the whole form instead
//! (`lmi::run`). The certificate is computed on every LMI of the program
//! either way.

use nalgebra::DMatrix;

use super::solve::RawSolution;
use super::standard::{BlockKind, StandardForm, StdBlock};

/// The fewest PSD blocks of one order worth testing.
pub const MIN_FAMILY: usize = 8;

/// The largest affine dimension of a family tested (beyond it, no block
/// is left out).
const MAX_RANK: usize = 24;

/// The most work, in `blocks^2 * (rank + 1)`, spent testing one family.
const MAX_WORK: usize = 1 << 26;

/// A direction of the affine hull is kept when its component is above this
/// fraction of the family's spread.
const RANK_TOLERANCE: f64 = 1e-9;

/// A block is in the hull of the others when phase 1 ends with at most this
/// residual (coordinates scaled to a spread of 1).
const HULL_TOLERANCE: f64 = 1e-10;

/// Pivots by Dantzig's rule before the simplex turns to Bland's.
const DANTZIG_PIVOTS: usize = 64;

/// The smallest pivot the simplex accepts.
const PIVOT_TOLERANCE: f64 = 1e-12;

/// How far below the least positive kept block (relative to the blocks'
/// largest entry) a block left out may be before the whole form is solved.
const HOLD_TOLERANCE: f64 = 1e-9;

/// Per block of `form`, whether it is implied by the other blocks of its
/// order that are not left out (only PSD blocks, families of at least
/// [`MIN_FAMILY`] blocks).
pub fn implied_blocks(form: &StandardForm) -> Vec<bool> {
    let mut implied = vec![false; form.blocks.len()];
    for family in psd_families(form) {
        if family.len() < MIN_FAMILY {
            continue;
        }
        let points: Vec<Vec<f64>> = family
            .iter()
            .map(|&b| coefficients(&form.blocks[b]))
            .collect();
        let Some(coords) = affine_coordinates(&points) else {
            continue;
        };
        let rank = coords.first().map_or(0, Vec::len);
        if family.len() * family.len() * (rank + 1) > MAX_WORK {
            continue;
        }
        let mut kept: Vec<bool> = vec![true; family.len()];
        for v in 0..family.len() {
            let others: Vec<&[f64]> = (0..family.len())
                .filter(|&w| w != v && kept[w])
                .map(|w| coords[w].as_slice())
                .collect();
            if in_convex_hull(&others, &coords[v]) {
                kept[v] = false;
                implied[family[v]] = true;
            }
        }
    }
    implied
}

/// The PSD blocks of `form` by order, ascending: each family's block
/// indices in block order.
fn psd_families(form: &StandardForm) -> Vec<Vec<usize>> {
    let mut families: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (b, block) in form.blocks.iter().enumerate() {
        if block.kind == BlockKind::Psd {
            families.entry(block.size()).or_default().push(b);
        }
    }
    families.into_values().collect()
}

/// `form` without the blocks marked in `implied`.
pub fn without(form: &StandardForm, implied: &[bool]) -> StandardForm {
    StandardForm {
        c: form.c.clone(),
        blocks: form
            .blocks
            .iter()
            .zip(implied)
            .filter(|(_, &left_out)| !left_out)
            .map(|(b, _)| b.clone())
            .collect(),
    }
}

/// Whether, at `x`, every block left out (`implied`) is at least as
/// positive as the least positive kept block of its order, to within
/// [`HOLD_TOLERANCE`]: then the reduced solve's point is one of the whole
/// form's, up to the test's rounding.
pub fn implied_hold(form: &StandardForm, implied: &[bool], x: &[f64]) -> bool {
    let least = |block: &StdBlock| {
        let m = block_at(block, x);
        let scale = m.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        crate::linalg::symmetric_eigenvalues(&m)
            .ok()
            .and_then(|e| e.min())
            .map(|e| (e, scale))
    };
    psd_families(form)
        .into_iter()
        .filter(|family| family.iter().any(|&b| implied[b]))
        .all(|family| {
            let of_kind = |left_out: bool| {
                family
                    .iter()
                    .filter(move |&&b| implied[b] == left_out)
                    .map(|&b| least(&form.blocks[b]))
            };
            let Some(floor) = of_kind(false)
                .map(|e| e.map(|(e, _)| e))
                .try_fold(f64::INFINITY, |m, e| e.map(|e| m.min(e)))
            else {
                return false;
            };
            of_kind(true).all(|e| match e {
                Some((e, scale)) => e >= floor - HOLD_TOLERANCE * scale.max(1.0),
                None => false,
            })
        })
}

/// `raw` of the reduced form as a result of the whole form: the blocks left
/// out get dual weight 0 (the reduced dual, extended by zeros, is a dual of
/// the whole form).
pub fn widen(mut raw: RawSolution, implied: &[bool]) -> RawSolution {
    let mut weights = raw.block_weights.into_iter();
    raw.block_weights = implied
        .iter()
        .map(|&left_out| {
            if left_out {
                0.0
            } else {
                weights.next().unwrap_or(0.0)
            }
        })
        .collect();
    raw
}

/// `sum_i x_i F_i - F_0` of one block.
fn block_at(block: &StdBlock, x: &[f64]) -> DMatrix<f64> {
    let mut m = -&block.f0;
    for (fi, &xi) in block.fi.iter().zip(x) {
        m += fi * xi;
    }
    m
}

/// The upper triangles of `F_0, F_1, ..., F_m` of a block, one after the
/// other.
fn coefficients(block: &StdBlock) -> Vec<f64> {
    let n = block.size();
    std::iter::once(&block.f0)
        .chain(&block.fi)
        .flat_map(|f| (0..n).flat_map(move |j| (0..=j).map(move |i| f[(i, j)])))
        .collect()
}

/// The points' coordinates in an orthonormal basis of their affine hull
/// (origin at the first point, scaled so that the largest difference from it
/// is 1), by modified Gram-Schmidt with reorthogonalisation; `None` beyond
/// [`MAX_RANK`] dimensions or for non-finite coefficients.
fn affine_coordinates(points: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let base = points.first()?;
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return None;
    }
    let spread = points
        .iter()
        .flat_map(|p| p.iter().zip(base).map(|(a, b)| (a - b).abs()))
        .fold(0.0f64, f64::max);
    let offset = |p: &Vec<f64>| -> Vec<f64> {
        if spread > 0.0 {
            p.iter().zip(base).map(|(a, b)| (a - b) / spread).collect()
        } else {
            vec![0.0; p.len()]
        }
    };
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for p in points {
        let mut v = offset(p);
        for _ in 0..2 {
            for u in &basis {
                let c = dot(&v, u);
                v.iter_mut().zip(u).for_each(|(a, b)| *a -= c * b);
            }
        }
        let norm = dot(&v, &v).sqrt();
        if norm > RANK_TOLERANCE {
            if basis.len() == MAX_RANK {
                return None;
            }
            basis.push(v.into_iter().map(|a| a / norm).collect());
        }
    }
    Some(
        points
            .iter()
            .map(|p| {
                let v = offset(p);
                basis.iter().map(|u| dot(&v, u)).collect()
            })
            .collect(),
    )
}

/// Whether `target` is, to within [`HULL_TOLERANCE`], a convex combination
/// of `points`: phase 1 of the simplex method (Dantzig's rule, then
/// Bland's; artificial variables never re-enter) on `sum_w lambda_w y_w = target`,
/// `sum_w lambda_w = 1`, `lambda >= 0`. An unfinished run says no.
fn in_convex_hull(points: &[&[f64]], target: &[f64]) -> bool {
    let (m, rows) = (points.len(), target.len() + 1);
    if m == 0 {
        return false;
    }
    // Tableau rows: [structural m | artificial rows | right-hand side],
    // each row's sign chosen so that its right-hand side is >= 0.
    let width = m + rows + 1;
    let rhs = width - 1;
    let mut t = vec![0.0; rows * width];
    for i in 0..rows {
        let b = target.get(i).copied().unwrap_or(1.0);
        let sign = if b < 0.0 { -1.0 } else { 1.0 };
        let row = &mut t[i * width..(i + 1) * width];
        for (j, p) in points.iter().enumerate() {
            row[j] = sign * p.get(i).copied().unwrap_or(1.0);
        }
        row[m + i] = 1.0;
        row[rhs] = sign * b;
    }
    // Reduced costs of `minimise sum of artificials`; -cost[rhs] is its value.
    let mut cost = vec![0.0; width];
    for i in 0..rows {
        for j in (0..m).chain([rhs]) {
            cost[j] -= t[i * width + j];
        }
    }
    let mut basis: Vec<usize> = (m..m + rows).collect();
    let limit = 10 * (m + rows);
    for pivots in 0..limit {
        if -cost[rhs] <= HULL_TOLERANCE {
            return true;
        }
        // Dantzig's rule (the most negative reduced cost), then Bland's
        // (the first negative one), which cannot cycle.
        let entering = if pivots < DANTZIG_PIVOTS {
            (0..m)
                .filter(|&j| cost[j] < -PIVOT_TOLERANCE)
                .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
        } else {
            (0..m).find(|&j| cost[j] < -PIVOT_TOLERANCE)
        };
        let Some(q) = entering else {
            return false;
        };
        let mut leave: Option<(usize, f64)> = None;
        for i in 0..rows {
            let a = t[i * width + q];
            if a > PIVOT_TOLERANCE {
                let ratio = t[i * width + rhs] / a;
                let better = match leave {
                    None => true,
                    Some((l, r)) => ratio < r || (ratio == r && basis[i] < basis[l]),
                };
                if better {
                    leave = Some((i, ratio));
                }
            }
        }
        let Some((p, _)) = leave else {
            return false;
        };
        let (before, rest) = t.split_at_mut(p * width);
        let (pivot_row, after) = rest.split_at_mut(width);
        let pivot = pivot_row[q];
        pivot_row.iter_mut().for_each(|a| *a /= pivot);
        for row in before
            .chunks_exact_mut(width)
            .chain(after.chunks_exact_mut(width))
            .chain(std::iter::once(&mut cost[..]))
        {
            let f = row[q];
            if f != 0.0 {
                row.iter_mut()
                    .zip(pivot_row.iter())
                    .for_each(|(a, b)| *a -= f * b);
            }
        }
        basis[p] = q;
    }
    -cost[rhs] <= HULL_TOLERANCE
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2x2 PSD block `x1 [a b; b c] - [0 0; 0 0]` (one unknown).
    fn block(a: f64, b: f64, c: f64) -> StdBlock {
        StdBlock {
            kind: BlockKind::Psd,
            f0: DMatrix::zeros(2, 2),
            fi: vec![DMatrix::from_row_slice(2, 2, &[a, b, b, c])],
        }
    }

    fn form(blocks: Vec<StdBlock>) -> StandardForm {
        StandardForm {
            c: vec![1.0],
            blocks,
        }
    }

    #[test]
    fn a_square_keeps_its_corners_and_drops_its_centre_and_edge_midpoints() {
        // points (a, c) of a square with b = 0: corners, centre, midpoints
        let pts = [
            (1.0, 1.0),
            (2.0, 2.0),
            (1.5, 1.5),
            (1.0, 2.0),
            (2.0, 1.0),
            (1.5, 1.0),
            (1.0, 1.5),
            (2.0, 1.5),
        ];
        let f = form(pts.iter().map(|&(a, c)| block(a, 0.0, c)).collect());
        let implied = implied_blocks(&f);
        assert_eq!(
            implied,
            vec![false, false, true, false, false, true, true, true]
        );
    }

    #[test]
    fn of_equal_blocks_exactly_one_is_kept() {
        let f = form(vec![block(1.0, 0.5, 2.0); MIN_FAMILY]);
        let implied = implied_blocks(&f);
        assert_eq!(implied.iter().filter(|&&l| !l).count(), 1);
    }

    #[test]
    fn small_families_and_other_orders_are_left_alone() {
        let mut blocks = vec![block(1.0, 0.0, 1.0); MIN_FAMILY - 1];
        blocks.push(StdBlock {
            kind: BlockKind::Psd,
            f0: DMatrix::zeros(1, 1),
            fi: vec![DMatrix::from_element(1, 1, 1.0)],
        });
        assert!(implied_blocks(&form(blocks)).iter().all(|&l| !l));
    }

    #[test]
    fn points_in_general_position_are_all_kept() {
        // on the moment curve (t, t^2, t^3): every point is extreme
        let f = form(
            (0..10)
                .map(|k| {
                    let t = f64::from(k) / 3.0;
                    block(t, t * t, t * t * t)
                })
                .collect(),
        );
        assert!(implied_blocks(&f).iter().all(|&l| !l));
    }

    #[test]
    fn a_block_left_out_holds_where_the_kept_ones_do() {
        let pts = [(1.0, 1.0), (3.0, 1.0), (1.0, 3.0), (3.0, 3.0)];
        let mut blocks: Vec<StdBlock> = pts.iter().map(|&(a, c)| block(a, 0.0, c)).collect();
        // inside the square
        blocks.extend((0..MIN_FAMILY - 4).map(|k| block(2.0, 0.0, 1.5 + 0.25 * k as f64)));
        let f = form(blocks);
        let implied = implied_blocks(&f);
        assert!(implied[4..].iter().all(|&l| l));
        assert!(implied_hold(&f, &implied, &[1.0]));
        // a block marked as implied that is not: found at the point
        let mut wrong = vec![false; f.blocks.len()];
        wrong[0] = true;
        let mut f2 = f.clone();
        f2.blocks[0] = block(-5.0, 0.0, 1.0);
        assert!(!implied_hold(&f2, &wrong, &[1.0]));
    }

    #[test]
    fn widening_gives_the_blocks_left_out_zero_weight() {
        let raw = RawSolution {
            status: super::super::solve::RawStatus::Solved,
            status_name: "Solved".to_owned(),
            x: vec![0.0],
            block_weights: vec![1.0, 2.0],
            iterations: 1,
            objective: 0.0,
        };
        let wide = widen(raw, &[false, true, false, true]);
        assert_eq!(wide.block_weights, vec![1.0, 0.0, 2.0, 0.0]);
    }
}

//! Clarabel encoding of a [`StandardForm`] and the raw solver result.
//!
//! With `s = b - A x` the slack, `A[:, i] = -rows(F_i)` and
//! `b = -rows(F_0)`, so `s = rows(sum_i x_i F_i - F_0)`, where `rows` is,
//! per block:
//!
//! - a PSD block of order n >= 3: `svec`, the upper triangle column by
//!   column with the off-diagonals scaled by sqrt 2, in a
//!   `PSDTriangleConeT(n)`;
//! - a PSD block of order 2, `[a b; b c]`: [`lorentz_rows`]
//!   `(t, u, v) = ((a + c)/sqrt 2, (a - c)/sqrt 2, sqrt 2 b)` in a
//!   `SecondOrderConeT(3)` (`t >= |(u, v)|`);
//! - a PSD block of order 1 and a diagonal block (the bounds): the diagonal,
//!   in a `NonnegativeConeT`.
//!
//! **Why order 2 is a second-order cone.** The map from the svec
//! `(a, sqrt 2 b, c)` to `(t, u, v)` is orthogonal (a rotation by 45 degrees
//! of the `(a, c)` plane, the middle row kept), so inner products and norms
//! are kept, and `t^2 - u^2 - v^2 = 2 (ac - b^2) = 2 det`. A 2x2 symmetric
//! matrix is PSD exactly when its trace and determinant are >= 0, i.e. when
//! `t >= 0` and `t^2 >= u^2 + v^2`: the map sends the PSD cone onto the
//! Lorentz cone. Both cones are self-dual and the map is orthogonal, so
//! Clarabel's dual rows `z = (z0, z1, z2)` of the block are the same map
//! applied to `svec(Z)` of the block's dual matrix: `Z = [(z0 + z1)/sqrt 2,
//! z2/sqrt 2; z2/sqrt 2, (z0 - z1)/sqrt 2]` (`<z, s> = <Z, S>`), whose trace
//! is `sqrt 2 z0` ([`RawSolution::block_weights`]). The two encodings have
//! the same feasible set, the same dual feasible set and, with the tie-break
//! regularisation, the same unique optimum; what a solve returns differs
//! within Clarabel's tolerances, not more. It is not the same run: Clarabel
//! counts a second-order cone as degree 1 and a PSD cone of order 2 as
//! degree 2 and centres each at `s o z = mu e`, which for the image of a 2x2
//! block is half the complementarity the PSD cone is centred at, so the
//! central paths differ (and so do the equilibration's row norms and the
//! initial point). What it buys: a 3-row cone with a closed-form scaling
//! instead of the PSD cone's per-iteration factorisations, eigenvalues and
//! dense products (docs/lmi-format.md §8, measured there). An order-1 PSD
//! block is a nonnegative row either way (same degree, same centring).
//! [`SmallBlocks::Triangle`] keeps the plain PSD encoding for comparison.
//!
//! Chordal decomposition is switched off so that `z` is the exact dual
//! matrix of each block (needed to explain infeasibility).

use clarabel::algebra::CscMatrix;

/// Weight of the `|x|^2 / 2` tie-break term in every solve's objective.
pub const REGULARISATION: f64 = 1e-5;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::error::SolverFailure;
use super::standard::{BlockKind, StandardForm};

/// Outcome class of one Clarabel run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RawStatus {
    /// `Solved`.
    Solved,
    /// `AlmostSolved` (reduced accuracy).
    AlmostSolved,
    /// `PrimalInfeasible` or `AlmostPrimalInfeasible`: `z` is a certificate.
    PrimalInfeasible,
    /// Anything else (dual infeasible, iteration limit, numerical error, ...).
    Failed,
}

/// What one Clarabel run returned.
#[derive(Debug, Clone, PartialEq)]
pub struct RawSolution {
    /// Status class.
    pub status: RawStatus,
    /// Clarabel's status name, e.g. `Solved`.
    pub status_name: String,
    /// Primal point, one value per variable.
    pub x: Vec<f64>,
    /// Weight of each block in the dual: trace of `Z` (sum of entries for a
    /// diagonal block), in block order.
    pub block_weights: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Primal objective value `c'x`.
    pub objective: f64,
}

/// Row of entry (i, j), i <= j, in the column-wise upper-triangle svec.
fn svec_row(i: usize, j: usize) -> usize {
    j * (j + 1) / 2 + i
}

/// How the PSD blocks of order 1 and 2 are given to Clarabel (larger PSD
/// blocks are always `PSDTriangleConeT`, diagonal blocks `NonnegativeConeT`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SmallBlocks {
    /// Order 1 as a `NonnegativeConeT(1)`, order 2 as a
    /// `SecondOrderConeT(3)` through [`lorentz_rows`]: what every solve uses.
    #[default]
    Reduced,
    /// Every PSD block as a `PSDTriangleConeT`, the reference the tests and
    /// the benchmark compare the reduced encoding with.
    Triangle,
}

/// How one block of the standard form sits in Clarabel's rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoded {
    /// `PSDTriangleConeT(n)`: svec of the block, `n(n+1)/2` rows.
    Triangle(usize),
    /// `SecondOrderConeT(3)`: [`lorentz_rows`] of the svec of a 2x2 block.
    Lorentz,
    /// `NonnegativeConeT(n)`: the diagonal of the block (a diagonal block,
    /// or a PSD block of order 1).
    Orthant(usize),
}

impl Encoded {
    /// The encoding of a block of `kind` and order `n`.
    fn of(kind: BlockKind, n: usize, small: SmallBlocks) -> Encoded {
        match (kind, n, small) {
            (BlockKind::Diag, _, _) | (BlockKind::Psd, 1, SmallBlocks::Reduced) => {
                Encoded::Orthant(n)
            }
            (BlockKind::Psd, 2, SmallBlocks::Reduced) => Encoded::Lorentz,
            (BlockKind::Psd, _, _) => Encoded::Triangle(n),
        }
    }

    /// Number of Clarabel rows.
    fn dim(self) -> usize {
        match self {
            Encoded::Triangle(n) => n * (n + 1) / 2,
            Encoded::Lorentz => 3,
            Encoded::Orthant(n) => n,
        }
    }

    /// Clarabel's cone.
    fn cone(self) -> SupportedConeT<f64> {
        match self {
            Encoded::Triangle(n) => SupportedConeT::PSDTriangleConeT(n),
            Encoded::Lorentz => SupportedConeT::SecondOrderConeT(3),
            Encoded::Orthant(n) => SupportedConeT::NonnegativeConeT(n),
        }
    }

    /// The block's rows for the block matrix `M` read by `entry(i, j)`
    /// (i <= j): `svec(M)`, [`lorentz_rows`] of `M`, or `diag(M)`.
    fn rows(self, entry: impl Fn(usize, usize) -> f64) -> Vec<f64> {
        let sqrt2 = std::f64::consts::SQRT_2;
        match self {
            Encoded::Triangle(n) => {
                let mut out = Vec::with_capacity(n * (n + 1) / 2);
                for j in 0..n {
                    for i in 0..=j {
                        let scale = if i == j { 1.0 } else { sqrt2 };
                        out.push(entry(i, j) * scale);
                    }
                }
                out
            }
            Encoded::Lorentz => lorentz_rows(entry(0, 0), entry(0, 1), entry(1, 1)).to_vec(),
            Encoded::Orthant(n) => (0..n).map(|r| entry(r, r)).collect(),
        }
    }

    /// The trace of the block's dual matrix `Z` (the sum of its entries for
    /// a diagonal block) from the block's rows `z` of Clarabel's dual.
    fn dual_trace(self, z: &[f64]) -> f64 {
        match self {
            Encoded::Triangle(n) => (0..n).map(|k| z[svec_row(k, k)]).sum(),
            Encoded::Lorentz => std::f64::consts::SQRT_2 * z[0],
            Encoded::Orthant(_) => z.iter().sum(),
        }
    }
}

/// The rows `(t, u, v)` of the 2x2 symmetric block `[a b; b c]` in the
/// second-order cone `t >= |(u, v)|`: `t = (a + c)/sqrt 2`,
/// `u = (a - c)/sqrt 2`, `v = sqrt 2 b`. This is the orthogonal image of the
/// svec `(a, sqrt 2 b, c)`, and `t^2 - u^2 - v^2 = 2 (ac - b^2)`, so the block
/// is PSD exactly when its rows are in the cone (module header).
pub fn lorentz_rows(a: f64, b: f64, c: f64) -> [f64; 3] {
    let inv_sqrt2 = std::f64::consts::FRAC_1_SQRT_2;
    [
        (a + c) * inv_sqrt2,
        (a - c) * inv_sqrt2,
        b * std::f64::consts::SQRT_2,
    ]
}

/// Solve with Clarabel; `Err` when it returns no solution at all.
pub fn solve_standard(form: &StandardForm, verbose: bool) -> Result<RawSolution, SolverFailure> {
    solve_standard_with(form, verbose, SmallBlocks::Reduced)
}

/// Clarabel's `A`, `b` and cones of a standard form, and where each block
/// sits in the rows.
struct ConicForm {
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// Per block: its encoding and its first row.
    blocks: Vec<(Encoded, usize)>,
}

impl ConicForm {
    /// `s = b - A x` is, block by block, the rows of `sum_i x_i F_i - F_0`.
    fn new(form: &StandardForm, small: SmallBlocks) -> ConicForm {
        let mut rows = Vec::new();
        let mut cols = Vec::new();
        let mut vals = Vec::new();
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let mut blocks = Vec::new();
        let mut row0 = 0usize;
        for blk in &form.blocks {
            let enc = Encoded::of(blk.kind, blk.size(), small);
            b.extend(enc.rows(|i, j| blk.f0[(i, j)]).into_iter().map(|v| -v));
            for (k, fk) in blk.fi.iter().enumerate() {
                for (r, v) in enc.rows(|i, j| fk[(i, j)]).into_iter().enumerate() {
                    if v != 0.0 {
                        rows.push(row0 + r);
                        cols.push(k);
                        vals.push(-v);
                    }
                }
            }
            cones.push(enc.cone());
            blocks.push((enc, row0));
            row0 += enc.dim();
        }
        ConicForm {
            a: CscMatrix::new_from_triplets(row0, form.nvars(), rows, cols, vals),
            b,
            cones,
            blocks,
        }
    }

    /// The trace of each block's dual matrix from Clarabel's dual `z`.
    fn block_weights(&self, z: &[f64]) -> Vec<f64> {
        self.blocks
            .iter()
            .map(|&(enc, off)| {
                z.get(off..off + enc.dim())
                    .map_or(0.0, |z| enc.dual_trace(z))
            })
            .collect()
    }
}

/// [`solve_standard`] with the small PSD blocks encoded as `small` says.
pub fn solve_standard_with(
    form: &StandardForm,
    verbose: bool,
    small: SmallBlocks,
) -> Result<RawSolution, SolverFailure> {
    crate::lmi::link_lapack();
    let nv = form.nvars();
    let conic = ConicForm::new(form, small);
    // A tiny strictly convex term picks one point among the optima: the
    // objectives leave some directions flat (H[1,2] in stage 1, for one),
    // and without it the point returned there would depend on the solver's
    // and the LAPACK provider's last digits, which reports and snapshots
    // must not. It moves the objective by O(REGULARISATION |x|^2).
    let p = CscMatrix::new_from_triplets(
        nv,
        nv,
        (0..nv).collect(),
        (0..nv).collect(),
        vec![REGULARISATION; nv],
    );
    let settings = DefaultSettings::<f64> {
        verbose,
        chordal_decomposition_enable: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &form.c, &conic.a, &conic.b, &conic.cones, settings)
        .map_err(|e| SolverFailure::Refused {
            reason: e.to_string(),
        })?;
    // Clarabel panics on some numerical failures (an `expect` on a
    // factorisation); a panic there is a solver failure, not a crash.
    if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| solver.solve())).is_err() {
        return Err(SolverFailure::Panicked);
    }
    let sol = &solver.solution;
    let status = match sol.status {
        SolverStatus::Solved => RawStatus::Solved,
        SolverStatus::AlmostSolved => RawStatus::AlmostSolved,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            RawStatus::PrimalInfeasible
        }
        _ => RawStatus::Failed,
    };
    let block_weights = conic.block_weights(&sol.z);
    Ok(RawSolution {
        status,
        status_name: format!("{:?}", sol.status),
        x: sol.x.clone(),
        block_weights,
        iterations: sol.iterations,
        objective: sol.obj_val,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lmi::standard::StdBlock;
    use nalgebra::DMatrix;

    fn sym(a: f64, b: f64, c: f64) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &[a, b, b, c])
    }

    /// One PSD block `x1 F1 + x2 F2 - F0` of order 2 (and one of order 1).
    fn form() -> StandardForm {
        StandardForm {
            c: vec![1.0, -2.0],
            blocks: vec![
                StdBlock {
                    kind: BlockKind::Psd,
                    f0: sym(1.0, 2.0, 5.0),
                    fi: vec![sym(3.0, 0.0, -1.0), sym(0.0, 1.0, 0.0)],
                },
                StdBlock {
                    kind: BlockKind::Psd,
                    f0: DMatrix::from_element(1, 1, -4.0),
                    fi: vec![DMatrix::zeros(1, 1), DMatrix::from_element(1, 1, 2.0)],
                },
            ],
        }
    }

    /// Column `k` of `A` as a dense vector of `rows` entries.
    fn column(a: &CscMatrix<f64>, k: usize) -> Vec<f64> {
        let mut out = vec![0.0; a.m];
        for p in a.colptr[k]..a.colptr[k + 1] {
            out[a.rowval[p]] = a.nzval[p];
        }
        out
    }

    #[test]
    fn an_order_two_block_is_a_rotated_second_order_cone() {
        let conic = ConicForm::new(&form(), SmallBlocks::Reduced);
        assert_eq!(
            conic.cones,
            vec![
                SupportedConeT::SecondOrderConeT(3),
                SupportedConeT::NonnegativeConeT(1)
            ]
        );
        assert_eq!(
            conic.blocks,
            vec![(Encoded::Lorentz, 0), (Encoded::Orthant(1), 3)]
        );
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let s2 = std::f64::consts::SQRT_2;
        // b = -rows(F0), A[:, k] = -rows(F_k)
        assert_eq!(conic.b, vec![-6.0 * r, 4.0 * r, -2.0 * s2, 4.0]);
        assert_eq!(column(&conic.a, 0), vec![-2.0 * r, -4.0 * r, 0.0, 0.0]);
        assert_eq!(column(&conic.a, 1), vec![0.0, 0.0, -s2, -2.0]);
        // the plain encoding: svec rows (a, sqrt 2 b, c) and a 1x1 PSD cone
        let plain = ConicForm::new(&form(), SmallBlocks::Triangle);
        assert_eq!(
            plain.cones,
            vec![
                SupportedConeT::PSDTriangleConeT(2),
                SupportedConeT::PSDTriangleConeT(1)
            ]
        );
        assert_eq!(plain.b, vec![-1.0, -2.0 * s2, -5.0, 4.0]);
    }

    #[test]
    fn lorentz_rows_keep_the_norm_and_measure_the_determinant() {
        for (a, b, c) in [(1.0, 2.0, 5.0), (3.0, -1.0, 0.75), (-2.0, 0.0, 1.0)] {
            let [t, u, v] = lorentz_rows(a, b, c);
            let svec_norm2 = a * a + 2.0 * b * b + c * c;
            assert!((t * t + u * u + v * v - svec_norm2).abs() <= 1e-12 * svec_norm2);
            assert!((t * t - u * u - v * v - 2.0 * (a * c - b * b)).abs() <= 1e-12 * svec_norm2);
            // in the cone exactly when PSD (trace and determinant >= 0)
            let psd = a + c >= 0.0 && a * c - b * b >= 0.0;
            assert_eq!(t >= (u * u + v * v).sqrt(), psd, "{a} {b} {c}");
        }
    }

    #[test]
    fn the_dual_trace_of_an_order_two_block_is_that_of_its_matrix() {
        // z = rows(Z) for Z = [p q; q r]: <z, s> = <Z, S> and tr Z = sqrt 2 z0
        let (p, q, r) = (2.0, -0.5, 0.25);
        let z = lorentz_rows(p, q, r);
        let s = lorentz_rows(1.0, 2.0, 5.0);
        let inner: f64 = z.iter().zip(&s).map(|(a, b)| a * b).sum();
        assert!((inner - (p + 2.0 * q * 2.0 + r * 5.0)).abs() < 1e-12);
        assert!((Encoded::Lorentz.dual_trace(&z) - (p + r)).abs() < 1e-15);
        let svec = [p, std::f64::consts::SQRT_2 * q, r];
        assert_eq!(Encoded::Triangle(2).dual_trace(&svec), p + r);
    }
}

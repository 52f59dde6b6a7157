//! Dense symmetric eigenvalues and the one tolerance policy that turns them
//! into verdicts: every stage that asks "is this matrix symmetric?", "what
//! are its extreme eigenvalues?" or "is it positive definite?" asks here
//! (the check of the controller weights, the inertia's positive
//! definiteness, the LMI certificate). Pure functions, no I/O.
//!
//! # Tolerance policy
//!
//! - **Symmetric part.** Eigenvalues are those of `S = (M + M')/2`, so a
//!   matrix that is symmetric up to rounding gives real eigenvalues that do
//!   not depend on which triangle an algorithm reads.
//! - **Symmetry** ([`is_symmetric`]): `max_ij |m_ij - m_ji|` against
//!   [`SYMMETRY_TOLERANCE`] `* max(1, max_ij |m_ij|)` (entrywise max norm,
//!   absolute below 1). It separates a typing error from rounding in an
//!   evaluated expression; it is used only where the user writes a matrix
//!   that must be symmetric.
//! - **Accuracy** ([`symmetric_eigenvalues`]): nalgebra's symmetric QR
//!   (Householder tridiagonalisation, implicit shifted QR, convergence
//!   threshold `eps`, at most [`MAX_QR_ITERATIONS`]) is backward stable:
//!   each computed eigenvalue lies within a small multiple of
//!   `n eps ||S||_2` of an exact one (Weyl's inequality). The policy states
//!   that error as the **rounding level**
//!   `tau(S) =` [`ROUNDING_LEVEL_FACTOR`] `* n * eps * ||S||_F`
//!   (`eps = f64::EPSILON`, Frobenius norm: an upper bound of `||S||_2`
//!   that costs one pass).
//! - **Positive definiteness** ([`SymmetricEigenvalues::is_positive_definite`]):
//!   `lambda_min(S) > tau(S)`. A computed smallest eigenvalue inside
//!   `[-tau, tau]` cannot tell a positive definite matrix from a singular
//!   one, and a numerically singular inertia or weight is as unusable as an
//!   indefinite one, so it counts as not positive definite.
//! - **The LMI certificate** compares the extreme eigenvalue of each
//!   `F(x*)` with that LMI's margin (`docs/lmi-format.md`, section 4): the
//!   margin, not `tau`, is the threshold there; a margin above `tau(F)` is
//!   what makes the verdict independent of rounding.
//!
//! - **Verified "holds"** ([`verify_lower_bound`], `linalg/verified.rs`):
//!   every claim that a matrix *is* positive definite, or that an LMI
//!   holds with its margin, is proved by Rump's floating-point Cholesky
//!   test with every rounding error bounded; the eigenvalues are reported
//!   beside it but decide nothing there.
//!
//! The same policy is written out in `docs/linalg.md`.

use nalgebra::{DMatrix, SymmetricEigen};

mod verified;

pub use verified::{
    evaluation_radius, proves_positive_definite, verified_lower_eigenvalue, verify_lower_bound,
    Verification, ETA, MAX_VERIFIED_ORDER, UNIT_ROUNDOFF,
};

/// Relative asymmetry accepted by [`is_symmetric`]: `|m_ij - m_ji|` up to
/// this times `max(1, max |m_ij|)`.
pub const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// `c` in the rounding level `c * n * eps * ||S||_F` (see the module
/// documentation): room for the few multiples of `n eps ||S||_2` a
/// backward-stable method may be off by. `linalg/tests.rs` checks
/// nalgebra's eigenvalues against an independent algorithm (the provider's
/// Jacobi method) within it.
pub const ROUNDING_LEVEL_FACTOR: f64 = 4.0;

/// Most QR iterations before [`EigenError::NoConvergence`].
pub const MAX_QR_ITERATIONS: usize = 10_000;

/// Why [`symmetric_eigenvalues`] gave no eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error, miette::Diagnostic)]
pub enum EigenError {
    /// The matrix is not square.
    #[error("expected a square matrix, found {rows}x{cols}")]
    #[diagnostic(
        code(sync::linalg::not_square),
        help("report this as a bug in syncc: every matrix it checks is square")
    )]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("expected a matrix of finite numbers, found a NaN or infinite entry")]
    #[diagnostic(
        code(sync::linalg::not_finite),
        help("check the values the matrix is computed from")
    )]
    NotFinite,
    /// The QR iteration did not converge within [`MAX_QR_ITERATIONS`].
    #[error("expected the eigenvalue iteration to converge, found no convergence after {iterations} iterations")]
    #[diagnostic(
        code(sync::linalg::no_convergence),
        help("report this matrix as a bug in syncc")
    )]
    NoConvergence {
        /// The iteration limit.
        iterations: usize,
    },
}

/// `(M + M')/2`.
pub fn symmetric_part(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Whether `m` is square and symmetric by the policy: `max |m_ij - m_ji|
/// <= SYMMETRY_TOLERANCE * max(1, max |m_ij|)`.
pub fn is_symmetric(m: &DMatrix<f64>) -> bool {
    if !m.is_square() {
        return false;
    }
    let asymmetry = (m - m.transpose()).abs().max();
    asymmetry <= SYMMETRY_TOLERANCE * m.abs().max().max(1.0)
}

/// The rounding level `tau(S) = ROUNDING_LEVEL_FACTOR * n * eps * ||S||_F`
/// of a symmetric matrix `s` (n x n).
pub fn rounding_level(s: &DMatrix<f64>) -> f64 {
    ROUNDING_LEVEL_FACTOR * s.nrows() as f64 * f64::EPSILON * s.norm()
}

/// The eigenvalues of the symmetric part of a matrix, ascending, with the
/// rounding level they are accurate to.
#[derive(Debug, Clone, PartialEq)]
pub struct SymmetricEigenvalues {
    values: Vec<f64>,
    rounding_level: f64,
}

impl SymmetricEigenvalues {
    /// All eigenvalues, ascending.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// All eigenvalues, ascending, by value.
    pub fn into_values(self) -> Vec<f64> {
        self.values
    }

    /// The smallest eigenvalue (`None` for a 0 x 0 matrix).
    pub fn min(&self) -> Option<f64> {
        self.values.first().copied()
    }

    /// The largest eigenvalue (`None` for a 0 x 0 matrix).
    pub fn max(&self) -> Option<f64> {
        self.values.last().copied()
    }

    /// `tau(S)`: how far each computed eigenvalue may be from an exact one.
    pub fn rounding_level(&self) -> f64 {
        self.rounding_level
    }

    /// Positive definite by the policy: `lambda_min > tau` (false for a
    /// 0 x 0 matrix, which has no eigenvalue to show it).
    pub fn is_positive_definite(&self) -> bool {
        self.min().is_some_and(|l| l > self.rounding_level)
    }
}

/// The eigenvalues of `(m + m')/2`, ascending, and their rounding level
/// (none for a 0 x 0 matrix).
pub fn symmetric_eigenvalues(m: &DMatrix<f64>) -> Result<SymmetricEigenvalues, EigenError> {
    if !m.is_square() {
        return Err(EigenError::NotSquare {
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    if m.iter().any(|x| !x.is_finite()) {
        return Err(EigenError::NotFinite);
    }
    let s = symmetric_part(m);
    let rounding_level = rounding_level(&s);
    if s.is_empty() {
        // nalgebra's tridiagonalisation rejects a 0 x 0 matrix
        return Ok(SymmetricEigenvalues {
            values: Vec::new(),
            rounding_level,
        });
    }
    let eig = SymmetricEigen::try_new(s, f64::EPSILON, MAX_QR_ITERATIONS).ok_or(
        EigenError::NoConvergence {
            iterations: MAX_QR_ITERATIONS,
        },
    )?;
    let mut values: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    values.sort_by(f64::total_cmp);
    Ok(SymmetricEigenvalues {
        values,
        rounding_level,
    })
}

#[cfg(test)]
mod tests;

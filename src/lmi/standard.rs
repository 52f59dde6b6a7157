//! SDPA standard form of a stage program, shared by the SDPA emitter, the
//! SDPA reader and the Clarabel encoding.
//!
//! SDPA's primal: minimise `c'x` subject to `X = sum_i F_i x_i - F_0 >= 0`
//! (block diagonal, PSD blocks and diagonal "LP" blocks). A `<=` LMI
//! `G(x) <= -eps I` becomes `F_i = -G_i`, `F_0 = G_0 + eps I`; a `>=` LMI
//! `G(x) >= eps I` becomes `F_i = G_i`, `F_0 = -G_0 + eps I`. Upper bounds
//! `x_k <= cap` of the goal go to one trailing diagonal block as
//! `-x_k - (-cap) >= 0`.

use nalgebra::DMatrix;

use super::program::{Sense, StageProgram};

/// Kind of an SDPA block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockKind {
    /// Symmetric positive semidefinite block.
    Psd,
    /// Diagonal block (nonnegative orthant); SDPA writes its size negated.
    Diag,
}

/// One block of the standard form.
#[derive(Debug, Clone, PartialEq)]
pub struct StdBlock {
    /// Kind.
    pub kind: BlockKind,
    /// `F_0` restricted to this block (dense, symmetric; diagonal for `Diag`).
    pub f0: DMatrix<f64>,
    /// `F_i` restricted to this block, one per variable (dense; zero if unused).
    pub fi: Vec<DMatrix<f64>>,
}

impl StdBlock {
    /// Block size.
    pub fn size(&self) -> usize {
        self.f0.nrows()
    }
}

/// `minimise c'x s.t. sum_i F_i x_i - F_0 >= 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct StandardForm {
    /// Objective `c`, one per variable.
    pub c: Vec<f64>,
    /// Blocks in order: one per LMI of the stage, then the bounds block if any.
    pub blocks: Vec<StdBlock>,
}

impl StandardForm {
    /// Number of variables.
    pub fn nvars(&self) -> usize {
        self.c.len()
    }
}

/// The standard form of a stage program (margins folded into `F_0`).
pub fn standard_form(stage: &StageProgram) -> StandardForm {
    let m = stage.unknowns.len();
    let mut blocks = Vec::new();
    for lmi in &stage.lmis {
        let n = lmi.size();
        let eye = DMatrix::<f64>::identity(n, n) * lmi.margin;
        let (f0, sign) = match lmi.sense {
            Sense::Le => (&lmi.f0 + &eye, -1.0),
            Sense::Ge => (-&lmi.f0 + &eye, 1.0),
        };
        let mut fi = vec![DMatrix::zeros(n, n); m];
        for (k, fk) in &lmi.coeffs {
            if let Some(slot) = fi.get_mut(*k) {
                *slot = fk * sign;
            }
        }
        blocks.push(StdBlock {
            kind: BlockKind::Psd,
            f0,
            fi,
        });
    }
    let bounds = stage.upper_bounds();
    if !bounds.is_empty() {
        let b = bounds.len();
        let mut f0 = DMatrix::zeros(b, b);
        let mut fi = vec![DMatrix::zeros(b, b); m];
        for (r, (k, cap)) in bounds.iter().enumerate() {
            f0[(r, r)] = -cap;
            if let Some(slot) = fi.get_mut(*k) {
                slot[(r, r)] = -1.0;
            }
        }
        blocks.push(StdBlock {
            kind: BlockKind::Diag,
            f0,
            fi,
        });
    }
    // Normalise negative zeros so that the form equals, bit for bit, what the
    // SDPA text (which omits zeros) reads back as.
    for blk in &mut blocks {
        blk.f0.iter_mut().for_each(|v| *v += 0.0);
        for fi in &mut blk.fi {
            fi.iter_mut().for_each(|v| *v += 0.0);
        }
    }
    StandardForm {
        c: stage
            .objective_vector()
            .into_iter()
            .map(|v| v + 0.0)
            .collect(),
        blocks,
    }
}

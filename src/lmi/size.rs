//! The size of a robot's LMI problem as the solver will see it, estimated
//! from the input before anything is built or solved, and the limit above
//! which the solve is refused (`sync::lmi::too_large`).
//!
//! Clarabel solves each stage as a conic program whose positive
//! semidefinite cones are the LMIs: an LMI of order `m` is a cone of
//! `d = m (m + 1) / 2` scalar rows, and its scaling block in the KKT system
//! is dense `d x d`. The KKT matrix, its permuted copy and its LDL factor
//! each hold that block's lower triangle (8-byte value and 8-byte index per
//! entry), so the solve needs about `24 d^2` bytes per cone and `d^3 / 3`
//! floating-point operations per interior-point iteration. (19) has order
//! `(degree + 1) n`, so a dense graph makes it the largest by far. See
//! docs/lmi-format.md, "Problem size".

use super::error::LmiError;
use super::input::RobotLmiInput;
use super::program::{e18_order, e19_order};

/// The largest estimated solver memory of one stage that syncc attempts,
/// in bytes (1 GiB). With one joint this admits (19) up to order 115
/// (degree 114); with two joints, degree 56; with six, degree 18.
pub const MAX_SOLVE_BYTES: f64 = 1024.0 * 1024.0 * 1024.0;

/// Bytes per entry of a dense KKT block the solve keeps: three copies of
/// the lower triangle, 16 bytes per stored entry.
const BYTES_PER_BLOCK_ENTRY: f64 = 24.0;

/// One stage's problem as the solver sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct StageSize {
    /// 1 or 2.
    pub stage: u8,
    /// Scalar unknowns (at most; the objective may drop one).
    pub variables: usize,
    /// The LMIs as cones: `(equation, order, count)`.
    pub cones: Vec<(&'static str, usize, usize)>,
}

impl StageSize {
    /// Scalar rows of the cones: `sum d`, `d = m (m + 1) / 2`.
    pub fn rows(&self) -> usize {
        self.cones
            .iter()
            .map(|&(_, m, count)| triangle(m).saturating_mul(count))
            .fold(0, usize::saturating_add)
    }

    /// Estimated memory of the solve, in bytes.
    pub fn bytes(&self) -> f64 {
        self.cones
            .iter()
            .map(|&(_, m, count)| {
                let d = triangle(m) as f64;
                BYTES_PER_BLOCK_ENTRY * d * d * count as f64
            })
            .sum()
    }

    /// Estimated floating-point operations of one factorisation.
    pub fn flops(&self) -> f64 {
        self.cones
            .iter()
            .map(|&(_, m, count)| {
                let d = triangle(m) as f64;
                d * d * d / 3.0 * count as f64
            })
            .sum()
    }

    /// The largest cone: `(equation, order)`.
    pub fn largest(&self) -> (&'static str, usize) {
        self.cones
            .iter()
            .max_by_key(|&&(_, m, _)| m)
            .map_or(("19", 0), |&(eq, m, _)| (eq, m))
    }
}

/// `m (m + 1) / 2`, saturating.
fn triangle(m: usize) -> usize {
    m.saturating_mul(m.saturating_add(1)) / 2
}

/// Both stages' sizes for `input` (with `n` joints, its degree and its
/// vertices), without building them.
pub fn estimate(input: &RobotLmiInput) -> [StageSize; 2] {
    let n = input.n;
    [
        StageSize {
            stage: 1,
            // H's upper triangle, gamma^2 and the slack.
            variables: triangle(n) + 2,
            cones: vec![("18", e18_order(n), 1), ("20", n, input.vertices.len())],
        },
        StageSize {
            stage: 2,
            // Ks, the gain bound and the slack.
            variables: n * n + 2,
            cones: vec![("19", e19_order(n, input.degree), 1), ("gain", n, 1)],
        },
    ]
}

/// Refuses a robot whose stages would need more than [`MAX_SOLVE_BYTES`].
pub fn check_size(input: &RobotLmiInput) -> Result<(), LmiError> {
    for size in estimate(input) {
        let bytes = size.bytes();
        if bytes > MAX_SOLVE_BYTES {
            let (eq, order) = size.largest();
            return Err(LmiError::TooLarge {
                robot: input.name.clone(),
                stage: size.stage,
                eq,
                order,
                degree: input.degree,
                joints: input.n,
                variables: size.variables,
                rows: size.rows(),
                estimated: format_bytes(bytes),
                limit: format_bytes(MAX_SOLVE_BYTES),
            });
        }
    }
    Ok(())
}

/// `1.5 GiB`, `300.0 MiB`, `12.0 KiB`.
fn format_bytes(bytes: f64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

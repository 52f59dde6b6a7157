//! Test data shared by the `lmi_*` tests: the paper's example arms (docs/paper.md §6)
//! with vertex matrices from corner evaluation of the inertia.
#![allow(dead_code)]

use nalgebra::DMatrix;
use syncc::lmi::{RobotLmiInput, VertexInput};

/// Two-link inertia of docs/paper.md §6 (eq. 26), I_k = m_k l_k^2 / 12, lc = 0.3 m.
pub fn inertia(m1: f64, m2: f64, l1: f64, l2: f64, c2: f64) -> DMatrix<f64> {
    let lc = 0.3;
    let i1 = m1 * l1 * l1 / 12.0;
    let i2 = m2 * l2 * l2 / 12.0;
    let a11 = i1 + i2 + m1 * lc * lc + m2 * (l1 * l1 + lc * lc + 2.0 * l1 * lc * c2);
    let a12 = i2 + m2 * (lc * lc + l1 * lc * c2);
    let a22 = i2 + m2 * lc * lc;
    DMatrix::from_row_slice(2, 2, &[a11, a12, a12, a22])
}

/// The 32 corners of (m1, m2, l1, l2, cos q2) in binary order (m1 slowest).
pub fn corners(m: [f64; 2]) -> Vec<VertexInput> {
    let l = [0.4, 0.5];
    let c = [-1.0, 1.0];
    let mut out = Vec::new();
    for idx in 0..32usize {
        let bit = |k: usize| (idx >> (4 - k)) & 1;
        let (m1, m2, l1, l2, c2) = (m[bit(0)], m[bit(1)], l[bit(2)], l[bit(3)], c[bit(4)]);
        out.push(VertexInput {
            index: idx,
            atom_values: vec![
                ("m1".into(), m1),
                ("m2".into(), m2),
                ("l1".into(), l1),
                ("l2".into(), l2),
                ("cos_q2".into(), c2),
            ],
            d: inertia(m1, m2, l1, l2, c2),
        });
    }
    out
}

/// One paper arm: gamma 0.75, K = 6 I, H1 = H2 = J = 3 I, degree 2.
pub fn paper_arm(name: &str, m: [f64; 2]) -> RobotLmiInput {
    let i = DMatrix::<f64>::identity(2, 2);
    RobotLmiInput::new(
        name,
        0.75,
        &i * 6.0,
        &i * 3.0,
        &i * 3.0,
        &i * 3.0,
        2,
        corners(m),
    )
}

/// The three arms of Table 1.
pub fn paper_arms() -> Vec<RobotLmiInput> {
    vec![
        paper_arm("arm1", [10.0, 12.0]),
        paper_arm("arm2", [7.0, 9.0]),
        paper_arm("arm3", [7.0, 8.5]),
    ]
}

/// The paper's printed gains (docs/paper.md §7).
pub fn paper_gains() -> (DMatrix<f64>, DMatrix<f64>) {
    (
        DMatrix::from_row_slice(2, 2, &[4.314, -0.0441, -0.0441, 4.523]),
        DMatrix::from_row_slice(2, 2, &[5.5, -0.001, 0.0025, 6.0]),
    )
}

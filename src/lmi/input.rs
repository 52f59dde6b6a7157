//! Plain-number inputs of the LMI stage: one [`RobotLmiInput`] per robot.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::error::LmiError;

/// What the solver is asked to optimise (docs/paper.md §4: the paper gives none).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Plain feasibility. Both stages maximise a common slack `t` (capped at
    /// [`RobotLmiInput::slack_cap`]) so the returned point is well inside the
    /// feasible set rather than an arbitrary boundary point.
    #[default]
    Feasible,
    /// Stage 1 minimises `gamma2 = gamma^2` in (18), then re-solves at
    /// `gamma2 * (1 + GAMMA_BACKOFF)` for an interior H. Stage 2 as `Feasible`.
    MinGamma,
    /// Stage 2 maximises `s` with `(Ks + Ks')/2 - s I >= 0` and (19), `s` capped
    /// at [`RobotLmiInput::gain_cap`]; then re-solves at `s* - GAIN_BACKOFF * max(1, |s*|)`
    /// maximising the slack. Stage 1 as `Feasible`.
    MaxSyncGain,
}

impl Objective {
    /// Stable lower-case name (`feasible`, `min_gamma`, `max_sync_gain`).
    pub fn name(self) -> &'static str {
        match self {
            Objective::Feasible => "feasible",
            Objective::MinGamma => "min_gamma",
            Objective::MaxSyncGain => "max_sync_gain",
        }
    }
}

/// One vertex of the inertia polytope: the matrix `D_v` of (20) and the values
/// of the uncertain quantities ("atoms") at that corner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VertexInput {
    /// Vertex index as numbered by the polytope stage (reported back verbatim).
    pub index: usize,
    /// Values of the atoms at this vertex, in the polytope stage's order.
    pub atom_values: Vec<(String, f64)>,
    /// The vertex matrix `D_v` (n x n).
    pub d: DMatrix<f64>,
}

/// The inertia as an affine function of unit-box variables,
/// `D = D0 + sum_j delta_j D_j`, `|delta_j| <= 1`: (20) is then imposed by
/// the matrix-cube relaxation (`docs/lmi-format.md`), one LMI per variable
/// instead of one per vertex.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CubeInput {
    /// `D0` (n x n).
    pub d0: DMatrix<f64>,
    /// Each variable's name and `D_j` (n x n).
    pub variables: Vec<(String, DMatrix<f64>)>,
}

/// How (20) covers the uncertainty box, and why (reported with the
/// solution; not part of the problem's key).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct UncertaintyChoice {
    /// `vertices` or `cube`.
    pub method: String,
    /// Why, in words (the setting, the vertex count and the limit).
    pub reason: String,
    /// The angle cells (20) is imposed on, with one common H (1: the box
    /// itself; `docs/lmi-format.md` §1d).
    #[serde(default = "one_cell")]
    pub cells: usize,
    /// The most cells the refinement may use (the `cells` setting).
    #[serde(default = "one_cell")]
    pub cell_budget: usize,
}

fn one_cell() -> usize {
    1
}

impl UncertaintyChoice {
    /// `, on 1 cell of at most 8 (split when (20) fails)` when the budget
    /// allows more than one cell, else empty (the text forms of `syncc
    /// vertices` and `syncc lmi`, which show the box's program).
    pub fn cells_text(&self) -> String {
        if self.cell_budget <= 1 && self.cells <= 1 {
            return String::new();
        }
        format!(
            ", on {} cell{} of at most {} (split when (20) fails)",
            self.cells,
            if self.cells == 1 { "" } else { "s" },
            self.cell_budget
        )
    }
}

impl Default for UncertaintyChoice {
    fn default() -> Self {
        UncertaintyChoice {
            method: "vertices".into(),
            reason: "vertex matrices given".into(),
            cells: 1,
            cell_budget: 1,
        }
    }
}

/// Everything Theorem 2 needs for one robot, as plain numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotLmiInput {
    /// Robot name (used in labels and reports only; not part of the cache key).
    pub name: String,
    /// Number of joints.
    pub n: usize,
    /// Attenuation level gamma of (18) (ignored as a value under `MinGamma`).
    pub gamma: f64,
    /// Tracking gain K (n x n).
    pub k: DMatrix<f64>,
    /// Weight H1 (n x n).
    pub h1: DMatrix<f64>,
    /// Weight H2 (n x n).
    pub h2: DMatrix<f64>,
    /// Weight J (n x n).
    pub j: DMatrix<f64>,
    /// Number of neighbours N_i in the communication graph (>= 1).
    pub degree: usize,
    /// Polytope vertices for (20).
    pub vertices: Vec<VertexInput>,
    /// Margin eps >= 0: every LMI is imposed as `<= -eps I` or `>= eps I`.
    pub margin: f64,
    /// Objective.
    pub objective: Objective,
    /// Upper bound on the slack `t` maximised under `Feasible` (> 0).
    pub slack_cap: f64,
    /// Upper bound on `s` under `MaxSyncGain` (> 0).
    pub gain_cap: f64,
    /// Given H to verify instead of synthesising (verification mode).
    pub fixed_h: Option<DMatrix<f64>>,
    /// Given Ks to verify instead of synthesising (verification mode).
    pub fixed_ks: Option<DMatrix<f64>>,
    /// When set, (20) is the matrix-cube relaxation over this affine form
    /// and `vertices` may be empty.
    #[serde(default)]
    pub cube: Option<CubeInput>,
    /// Further angle cells' affine forms, when (20) is the matrix cube on
    /// several cells with one common H (`cube` is the first cell;
    /// `docs/lmi-format.md` §1d). Each cell has its own multipliers and its
    /// own nominal (20).
    #[serde(default)]
    pub cube_cells: Vec<CubeInput>,
    /// Which method covers the box and why (reported only).
    #[serde(default)]
    pub uncertainty: UncertaintyChoice,
    /// `H = h I`, one unknown `h` (the structural form of (20): `vertices`
    /// holds the one matrix `mu I` of a proved floor `D ⪰ mu I`, and
    /// `H D + D H = 2 h D ⪰ 2 h mu I` at every real plant;
    /// docs/lmi-format.md §1e). A fixed H must then be a multiple of I.
    #[serde(default)]
    pub scalar_h: bool,
}

/// Default margin eps of every LMI (docs/paper.md §4): the margin of a
/// scenario that sets none, and of [`RobotLmiInput::new`].
pub const DEFAULT_MARGIN: f64 = 1e-6;
/// Default cap on the slack `t`.
pub const DEFAULT_SLACK_CAP: f64 = 1.0;
/// Default cap on `s` (smallest eigenvalue of the symmetric part of Ks).
pub const DEFAULT_GAIN_CAP: f64 = 1e3;
/// Relative back-off of gamma^2 after its minimisation.
pub const GAMMA_BACKOFF: f64 = 1e-3;
/// Back-off of `s` after its maximisation (scaled by `max(1, |s*|)`).
pub const GAIN_BACKOFF: f64 = 1e-3;

impl RobotLmiInput {
    /// An input with the default margin, caps and objective and no fixed gains.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: impl Into<String>,
        gamma: f64,
        k: DMatrix<f64>,
        h1: DMatrix<f64>,
        h2: DMatrix<f64>,
        j: DMatrix<f64>,
        degree: usize,
        vertices: Vec<VertexInput>,
    ) -> Self {
        RobotLmiInput {
            name: name.into(),
            n: k.nrows(),
            gamma,
            k,
            h1,
            h2,
            j,
            degree,
            vertices,
            margin: DEFAULT_MARGIN,
            objective: Objective::Feasible,
            slack_cap: DEFAULT_SLACK_CAP,
            gain_cap: DEFAULT_GAIN_CAP,
            fixed_h: None,
            fixed_ks: None,
            cube: None,
            cube_cells: Vec::new(),
            uncertainty: UncertaintyChoice::default(),
            scalar_h: false,
        }
    }

    /// Check shapes, finiteness and ranges.
    pub fn validate(&self) -> Result<(), LmiError> {
        let robot = || self.name.clone();
        if self.n == 0 {
            return Err(LmiError::OutOfRange {
                robot: robot(),
                what: "n".into(),
                expected: ">= 1".into(),
                found: "0".into(),
            });
        }
        if self.degree == 0 {
            return Err(LmiError::OutOfRange {
                robot: robot(),
                what: "degree".into(),
                expected: ">= 1 (a robot needs a neighbour for (19))".into(),
                found: "0".into(),
            });
        }
        let scalar = |what: &str, v: f64, ok: bool, expected: &str| -> Result<(), LmiError> {
            if !v.is_finite() {
                return Err(LmiError::NonFinite {
                    robot: robot(),
                    what: what.into(),
                    value: format!("{v}"),
                });
            }
            if !ok {
                return Err(LmiError::OutOfRange {
                    robot: robot(),
                    what: what.into(),
                    expected: expected.into(),
                    found: format!("{v}"),
                });
            }
            Ok(())
        };
        scalar("gamma", self.gamma, self.gamma > 0.0, "> 0")?;
        scalar("margin", self.margin, self.margin >= 0.0, ">= 0")?;
        scalar("slack_cap", self.slack_cap, self.slack_cap > 0.0, "> 0")?;
        scalar("gain_cap", self.gain_cap, self.gain_cap > 0.0, "> 0")?;
        let n = self.n;
        // The matrices to check, each with its label; a label is only
        // written out for an error (this runs for every robot of a fleet).
        let mut mats: Vec<(MatrixLabel, &DMatrix<f64>)> = vec![
            (MatrixLabel::Named("K"), &self.k),
            (MatrixLabel::Named("H1"), &self.h1),
            (MatrixLabel::Named("H2"), &self.h2),
            (MatrixLabel::Named("J"), &self.j),
        ];
        if let Some(h) = &self.fixed_h {
            mats.push((MatrixLabel::Named("fixed H"), h));
        }
        if let Some(ks) = &self.fixed_ks {
            mats.push((MatrixLabel::Named("fixed Ks"), ks));
        }
        for v in &self.vertices {
            mats.push((MatrixLabel::Vertex(v.index), &v.d));
        }
        for cube in self.cubes() {
            mats.push((MatrixLabel::Named("cube D0"), &cube.d0));
            for (name, d) in &cube.variables {
                mats.push((MatrixLabel::CubeVariable(name), d));
            }
        }
        for (what, m) in mats {
            if m.nrows() != n || m.ncols() != n {
                return Err(LmiError::ShapeMismatch {
                    robot: robot(),
                    what: what.text(),
                    expected: format!("{n}x{n}"),
                    found: format!("{}x{}", m.nrows(), m.ncols()),
                });
            }
            if let Some(v) = m.iter().find(|v| !v.is_finite()) {
                return Err(LmiError::NonFinite {
                    robot: robot(),
                    what: what.text(),
                    value: format!("{v}"),
                });
            }
        }
        if self.vertices.is_empty() && self.cube.is_none() {
            return Err(LmiError::NoVertices { robot: robot() });
        }
        for v in &self.vertices {
            for (atom, val) in &v.atom_values {
                // `scalar` with `ok = true` refuses only a non-finite value.
                if !val.is_finite() {
                    scalar(&format!("vertex {} atom {atom}", v.index), *val, true, "")?;
                }
            }
        }
        if let Some(h) = self.fixed_h.as_ref().filter(|_| self.scalar_h) {
            let scalar = DMatrix::from_diagonal_element(self.n, self.n, h[(0, 0)]);
            if h != &scalar {
                return Err(LmiError::ShapeMismatch {
                    robot: robot(),
                    what: "fixed H".into(),
                    expected:
                        "a multiple of the identity (the structural form of (20) has H = h I)"
                            .into(),
                    found: "another matrix".into(),
                });
            }
        }
        if let Some(h) = &self.fixed_h {
            let asym = (h - h.transpose()).amax();
            if asym > 0.0 {
                return Err(LmiError::ShapeMismatch {
                    robot: robot(),
                    what: "fixed H".into(),
                    expected: "a symmetric matrix".into(),
                    found: format!("asymmetry {asym:.3e}"),
                });
            }
        }
        Ok(())
    }

    /// Canonical key of everything that determines the solution (the name is
    /// excluded): robots with equal keys are solved once. It extends
    /// [`RobotLmiInput::stage1_key`] with the data of stage 2.
    pub fn cache_key(&self) -> String {
        self.cache_key_from(self.stage1_key())
    }

    /// [`RobotLmiInput::cache_key`] from this input's
    /// [`RobotLmiInput::stage1_key`] `s` (for a caller that needs both and
    /// builds the stage-1 key once).
    pub fn cache_key_from(&self, mut s: String) -> String {
        use std::fmt::Write;
        let _ = write!(
            s,
            "obj={};deg={};gc={:016x};",
            self.objective.name(),
            self.degree,
            self.gain_cap.to_bits()
        );
        for m in [&self.h2, &self.j] {
            key_matrix(&mut s, m);
        }
        s.push_str("fk:");
        if let Some(k) = &self.fixed_ks {
            key_matrix(&mut s, k);
        }
        s
    }

    /// Canonical key of everything that determines stage 1 — (18) and (20):
    /// n, gamma, the margin, whether gamma is minimised, the slack cap, K,
    /// H1, the vertices and a fixed H (not the name, the degree, H2, J, a
    /// fixed Ks or the stage-2 objective). Robots with equal keys share
    /// their stage-1 solve.
    pub fn stage1_key(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = write!(
            s,
            "n={};g={:016x};eps={:016x};min_gamma={};tc={:016x};",
            self.n,
            self.gamma.to_bits(),
            self.margin.to_bits(),
            self.objective == Objective::MinGamma,
            self.slack_cap.to_bits(),
        );
        for m in [&self.k, &self.h1] {
            key_matrix(&mut s, m);
        }
        for v in &self.vertices {
            let _ = write!(s, "v{}[", v.index);
            for (a, x) in &v.atom_values {
                s.push_str(a);
                s.push('=');
                push_hex16(&mut s, x.to_bits());
                s.push(',');
            }
            s.push(']');
            key_matrix(&mut s, &v.d);
        }
        s.push_str("fh:");
        if let Some(h) = &self.fixed_h {
            key_matrix(&mut s, h);
        }
        if self.scalar_h {
            s.push_str("h=hI;");
        }
        for cube in self.cubes() {
            s.push_str("cube:");
            key_matrix(&mut s, &cube.d0);
            for (name, d) in &cube.variables {
                let _ = write!(s, "{name}=");
                key_matrix(&mut s, d);
            }
        }
        s
    }

    /// The number of (20) LMIs of stage 1: one per vertex, or one per cube
    /// variable plus the nominal one.
    pub fn lmi20_blocks(&self) -> usize {
        match &self.cube {
            Some(_) => self.cubes().map(|c| c.variables.len() + 1).sum(),
            None => self.vertices.len(),
        }
    }

    /// The matrix-cube forms of (20), one per angle cell: `cube`, then
    /// `cube_cells` (none without `cube`).
    pub fn cubes(&self) -> impl Iterator<Item = &CubeInput> {
        self.cube
            .iter()
            .chain(self.cube.as_ref().map_or(&[][..], |_| &self.cube_cells[..]))
    }

    /// The number of cube variables over all cells (each has its own
    /// multiplier `X_j`).
    pub fn cube_variables(&self) -> usize {
        self.cubes().map(|c| c.variables.len()).sum()
    }
}

/// Appends a matrix's shape and exact bits to a key.
fn key_matrix(s: &mut String, m: &DMatrix<f64>) {
    use std::fmt::Write;
    let _ = write!(s, "{}x{}:", m.nrows(), m.ncols());
    s.reserve(17 * m.len() + 1);
    for v in m.iter() {
        push_hex16(s, v.to_bits());
        s.push(',');
    }
    s.push(';');
}

/// Appends `x` as 16 lower-case hexadecimal digits, what `{:016x}` writes,
/// without the formatting machinery (the keys of a fleet hold every vertex
/// matrix entry of every robot).
fn push_hex16(s: &mut String, x: u64) {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    for shift in (0..16).rev() {
        s.push(char::from(DIGITS[((x >> (4 * shift)) & 0xf) as usize]));
    }
}

/// The label of a matrix [`RobotLmiInput::validate`] checks, written out
/// only when it reports an error.
enum MatrixLabel<'a> {
    /// A fixed name (`K`, `H1`, `fixed H`, `cube D0`, ...).
    Named(&'static str),
    /// The matrix D of the vertex with this index.
    Vertex(usize),
    /// The matrix of the cube variable with this name.
    CubeVariable(&'a str),
}

impl MatrixLabel<'_> {
    /// The label as error messages show it.
    fn text(&self) -> String {
        match self {
            MatrixLabel::Named(name) => (*name).to_string(),
            MatrixLabel::Vertex(index) => format!("vertex {index} matrix D"),
            MatrixLabel::CubeVariable(name) => format!("cube variable {name}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::push_hex16;

    /// The keys' hexadecimal writer gives exactly what `{:016x}` gives, so
    /// the keys (and which robots share a solve) are unchanged.
    #[test]
    fn push_hex16_writes_what_format_writes() {
        let mut values = vec![0, 1, 0xf, 0x10, u64::MAX, 1 << 63, 0x0123_4567_89ab_cdef];
        for x in [
            0.0f64,
            -0.0,
            1.0,
            -2.5e-300,
            7.25e300,
            f64::NAN,
            f64::INFINITY,
        ] {
            values.push(x.to_bits());
        }
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..1000 {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            values.push(x);
        }
        for v in values {
            let mut s = String::from("prefix;");
            push_hex16(&mut s, v);
            assert_eq!(s, format!("prefix;{v:016x}"));
        }
    }
}

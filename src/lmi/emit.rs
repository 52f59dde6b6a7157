//! Emission of the program: stable text, JSON (schema in `docs/lmi-format.md`)
//! and SDPA sparse format (`.dat-s`), plus a reader for the SDPA text.

use std::borrow::Borrow;
use std::fmt::Write;

use nalgebra::DMatrix;
use serde::ser::{SerializeStruct, Serializer};
use serde::Serialize;
use serde_json::Value;

use super::error::LmiError;
use super::program::{LmiProgram, StageGoal, StageProgram};
use super::standard::{standard_form, BlockKind, StandardForm, StdBlock};
use crate::number::{push_exponent_aligned, push_unsigned};

/// Each row of `m` on a line of its own: `indent[`, every entry as
/// `{:>14.6e}` (negative zeros as zeros), ` ]`.
fn write_matrix(o: &mut String, indent: &str, m: &DMatrix<f64>) {
    for i in 0..m.nrows() {
        o.push_str(indent);
        o.push('[');
        for j in 0..m.ncols() {
            push_exponent_aligned(o, m[(i, j)] + 0.0, 6, 14);
        }
        o.push_str(" ]\n");
    }
}

fn stage_title(stage: &StageProgram) -> &'static str {
    if stage.stage == 1 {
        "stage 1 (unknown H)"
    } else {
        "stage 2 (unknown Ks, H fixed)"
    }
}

/// Appends each of `items` with `write`, `separator` between them.
fn push_separated<T>(
    o: &mut String,
    items: impl IntoIterator<Item = T>,
    separator: &str,
    mut write: impl FnMut(&mut String, T),
) {
    for (n, item) in items.into_iter().enumerate() {
        if n > 0 {
            o.push_str(separator);
        }
        write(o, item);
    }
}

/// Appends the unknowns' names separated by `separator`.
fn push_names(o: &mut String, stage: &StageProgram, separator: &str) {
    push_separated(o, &stage.unknowns, separator, |o, u| o.push_str(&u.name));
}

/// Appends the text of one stage ([`stage_text`]).
fn write_stage(o: &mut String, stage: &StageProgram) {
    let _ = writeln!(o, "robot {}, {}", stage.robot, stage_title(stage));
    let _ = writeln!(o, "goal: {}", stage.goal.describe());
    let _ = write!(o, "unknowns ({}): ", stage.unknowns.len());
    push_names(o, stage, " ");
    o.push('\n');
    for (name, m) in &stage.fixed {
        let _ = writeln!(o, "fixed {name}:");
        write_matrix(o, "  ", m);
    }
    for (l, lmi) in stage.lmis.iter().enumerate() {
        let _ = write!(o, "lmi {}: eq {}", l + 1, lmi.label());
        for (n, (atom, value)) in lmi.atom_values.iter().enumerate() {
            o.push_str(if n == 0 { " at " } else { " " });
            o.push_str(atom);
            o.push('=');
            push_exponent_aligned(o, value + 0.0, 6, 0);
        }
        if let Some(degree) = lmi.small_form_of {
            let _ = write!(o, " small form for degree {degree}");
        }
        let _ = write!(
            o,
            "; {}x{} = {}x{} blocks of {}x{}; F(x) ",
            lmi.size(),
            lmi.size(),
            lmi.blocks,
            lmi.blocks,
            lmi.block_size,
            lmi.block_size
        );
        o.push_str(match lmi.sense {
            super::program::Sense::Le => "<= -",
            super::program::Sense::Ge => ">= ",
        });
        push_exponent_aligned(o, lmi.margin, 6, 0);
        o.push_str(" I\n  F0:\n");
        write_matrix(o, "    ", &lmi.f0);
        for (k, fk) in &lmi.coeffs {
            let name = stage
                .unknowns
                .get(*k)
                .map(|u| u.name.as_str())
                .unwrap_or("?");
            let _ = writeln!(o, "  F[{name}]:");
            write_matrix(o, "    ", fk);
        }
    }
}

/// Stable, readable text of one stage.
pub fn stage_text(stage: &StageProgram) -> String {
    let mut o = String::new();
    write_stage(&mut o, stage);
    o
}

/// Appends the text of a robot's program ([`program_text`]).
fn write_program(o: &mut String, p: &LmiProgram) {
    let _ = writeln!(o, "# syncc LMI program, robot {}", p.robot);
    write_stage(o, &p.stage1);
    match &p.stage2 {
        Some(s) => write_stage(o, s),
        None => {
            let _ = writeln!(
                o,
                "robot {}, stage 2: not built (stage 1 found no certified H)",
                p.robot
            );
        }
    }
}

/// Stable, readable text of a robot's program (both stages).
pub fn program_text(p: &LmiProgram) -> String {
    let mut o = String::new();
    write_program(&mut o, p);
    o
}

/// A matrix as JSON rows, negative zeros written as `0`.
struct Rows<'a>(&'a DMatrix<f64>);

impl Serialize for Rows<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        struct Row<'a>(&'a DMatrix<f64>, usize);
        impl Serialize for Row<'_> {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                let Row(m, i) = *self;
                serializer.collect_seq((0..m.ncols()).map(|j| m[(i, j)] + 0.0))
            }
        }
        let m = self.0;
        serializer.collect_seq((0..m.nrows()).map(|i| Row(m, i)))
    }
}

/// A slice written as a JSON array of its items' views.
struct Each<'a, T, V>(&'a [T], fn(&'a T) -> V);

impl<'a, T, V: Serialize> Serialize for Each<'a, T, V> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.0.iter().map(self.1))
    }
}

// The JSON views below borrow the program and serialise it directly, with
// no `Value` tree in between. Their fields are declared in the sorted order
// of their keys, which is the order a `serde_json::Value` object (a sorted
// map) prints them in: `*_json` (the tree) and `*_json_text` (the direct
// text) give the same document (tested in `tests/lmi_emit.rs`).

#[derive(Serialize)]
struct GoalJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    cap: Option<f64>,
    kind: &'static str,
}

impl GoalJson {
    fn of(goal: StageGoal) -> GoalJson {
        let (kind, cap) = match goal {
            StageGoal::MaxSlack { cap } => ("max_slack", Some(cap)),
            StageGoal::MinGamma2 => ("min_gamma2", None),
            StageGoal::MaxGain { cap } => ("max_gain", Some(cap)),
            StageGoal::None => ("none", None),
        };
        GoalJson { cap, kind }
    }
}

#[derive(Serialize)]
struct NamedJson<'a, V> {
    name: &'a str,
    value: V,
}

#[derive(Serialize)]
struct CoeffJson<'a> {
    index: usize,
    matrix: Rows<'a>,
    unknown: Option<&'a str>,
}

#[derive(Serialize)]
struct LmiJson<'a> {
    #[serde(rename = "F")]
    coeffs: Vec<CoeffJson<'a>>,
    #[serde(rename = "F0")]
    f0: Rows<'a>,
    atom_values: Each<'a, (String, f64), NamedJson<'a, f64>>,
    block_size: usize,
    blocks: usize,
    eq: &'static str,
    margin: f64,
    sense: &'static str,
    size: usize,
    small_form_of: Option<usize>,
    vertex: Option<usize>,
}

#[derive(Serialize)]
struct StageJson<'a> {
    fixed: Each<'a, (String, DMatrix<f64>), NamedJson<'a, Rows<'a>>>,
    goal: GoalJson,
    lmis: Vec<LmiJson<'a>>,
    robot: &'a str,
    stage: u8,
    unknowns: Each<'a, super::program::Unknown, &'a str>,
}

impl<'a> StageJson<'a> {
    fn of(stage: &'a StageProgram) -> StageJson<'a> {
        let lmis = stage
            .lmis
            .iter()
            .map(|l| LmiJson {
                coeffs: l
                    .coeffs
                    .iter()
                    .map(|(k, fk)| CoeffJson {
                        index: *k,
                        matrix: Rows(fk),
                        unknown: stage.unknowns.get(*k).map(|u| u.name.as_str()),
                    })
                    .collect(),
                f0: Rows(&l.f0),
                atom_values: Each(&l.atom_values, |(name, value)| NamedJson {
                    name,
                    value: *value,
                }),
                block_size: l.block_size,
                blocks: l.blocks,
                eq: l.eq.label(),
                margin: l.margin,
                sense: l.sense.symbol(),
                size: l.size(),
                small_form_of: l.small_form_of,
                vertex: l.vertex,
            })
            .collect();
        StageJson {
            fixed: Each(&stage.fixed, |(name, m)| NamedJson {
                name,
                value: Rows(m),
            }),
            goal: GoalJson::of(stage.goal),
            lmis,
            robot: &stage.robot,
            stage: stage.stage,
            unknowns: Each(&stage.unknowns, |u| u.name.as_str()),
        }
    }
}

#[derive(Serialize)]
struct ProgramJson<'a> {
    format: &'static str,
    robot: &'a str,
    stages: Vec<StageJson<'a>>,
    version: u32,
}

impl<'a> ProgramJson<'a> {
    fn of(p: &'a LmiProgram) -> ProgramJson<'a> {
        ProgramJson {
            format: "syncc-lmi",
            robot: &p.robot,
            stages: std::iter::once(&p.stage1)
                .chain(&p.stage2)
                .map(StageJson::of)
                .collect(),
            version: 1,
        }
    }
}

/// `{"robots": [...]}`, one robot's view at a time.
struct ProgramsJson<'a, P>(&'a [P]);

impl<P: Borrow<LmiProgram>> Serialize for ProgramsJson<'_, P> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        struct Robots<'a, P>(&'a [P]);
        impl<P: Borrow<LmiProgram>> Serialize for Robots<'_, P> {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                serializer.collect_seq(self.0.iter().map(|p| ProgramJson::of(p.borrow())))
            }
        }
        let mut map = serializer.serialize_struct("Programs", 1)?;
        map.serialize_field("robots", &Robots(self.0))?;
        map.end()
    }
}

/// A view as a JSON value (a view always converts: its keys are strings).
fn tree(view: impl Serialize) -> Value {
    serde_json::to_value(view).unwrap_or(Value::Null)
}

/// A view as pretty-printed JSON with a final newline, the text of
/// `crate::report::pretty_json` of its tree.
fn pretty_text(view: impl Serialize) -> String {
    crate::json::pretty_text(&view)
}

/// JSON value of one stage (schema: `docs/lmi-format.md`).
pub fn stage_json(stage: &StageProgram) -> Value {
    tree(StageJson::of(stage))
}

/// JSON value of a robot's program.
pub fn program_json(p: &LmiProgram) -> Value {
    tree(ProgramJson::of(p))
}

/// SDPA sparse (`.dat-s`) text of one stage: `minimise c'x` subject to
/// `sum_i F_i x_i - F_0 >= 0`, margins folded into `F_0`.
pub fn stage_sdpa(stage: &StageProgram) -> String {
    let form = standard_form(stage);
    let mut o = String::new();
    let _ = write!(
        o,
        "\"syncc robot {} stage {}: x = (",
        stage.robot, stage.stage
    );
    push_names(&mut o, stage, ", ");
    let _ = writeln!(o, "); {}", stage.goal.describe());
    for (b, lmi) in stage.lmis.iter().enumerate() {
        let _ = writeln!(o, "* block {}: eq {}", b + 1, lmi.label());
    }
    if form.blocks.len() > stage.lmis.len() {
        let _ = writeln!(o, "* block {}: upper bounds of the goal", form.blocks.len());
    }
    let _ = writeln!(o, "{}", form.nvars());
    let _ = writeln!(o, "{}", form.blocks.len());
    push_separated(&mut o, &form.blocks, " ", |o, b| {
        if b.kind == BlockKind::Diag {
            o.push('-');
        }
        push_unsigned(o, b.size());
    });
    o.push('\n');
    push_separated(&mut o, &form.c, " ", |o, &v| {
        push_exponent_aligned(o, v, 16, 0)
    });
    o.push('\n');
    for mat in 0..=form.nvars() {
        for (b, blk) in form.blocks.iter().enumerate() {
            let m = if mat == 0 { &blk.f0 } else { &blk.fi[mat - 1] };
            let n = blk.size();
            for i in 0..n {
                for j in i..n {
                    if blk.kind == BlockKind::Diag && i != j {
                        continue;
                    }
                    let v = m[(i, j)];
                    if v != 0.0 {
                        for index in [mat, b + 1, i + 1, j + 1] {
                            push_unsigned(&mut o, index);
                            o.push(' ');
                        }
                        push_exponent_aligned(&mut o, v, 16, 0);
                        o.push('\n');
                    }
                }
            }
        }
    }
    o
}

/// SDPA text for every stage of a program: `(stage number, text)`.
pub fn program_sdpa(p: &LmiProgram) -> Vec<(u8, String)> {
    let mut v = vec![(1, stage_sdpa(&p.stage1))];
    if let Some(s) = &p.stage2 {
        v.push((2, stage_sdpa(s)));
    }
    v
}

/// The text of several robots' programs (`lmi.txt`, `syncc lmi`), in the
/// given order, separated by blank lines.
pub fn programs_text<P: Borrow<LmiProgram>>(programs: &[P]) -> String {
    let mut o = String::new();
    push_separated(&mut o, programs, "\n", |o, p| write_program(o, p.borrow()));
    o
}

/// `{"robots": [...]}` of several robots' programs (`syncc lmi --format
/// json`'s document as a value), in the given order.
pub fn programs_json<P: Borrow<LmiProgram>>(programs: &[P]) -> Value {
    tree(ProgramsJson(programs))
}

/// The text of `lmi.json` and `syncc lmi --format json`: [`programs_json`]
/// pretty-printed with a final newline, written straight from the programs
/// (no JSON tree in memory).
pub fn programs_json_text<P: Borrow<LmiProgram>>(programs: &[P]) -> String {
    pretty_text(ProgramsJson(programs))
}

/// One SDPA file per robot and stage, `(<robot>.stage<k>.dat-s, text)`, in
/// the given order.
pub fn programs_sdpa<P: Borrow<LmiProgram>>(programs: &[P]) -> Vec<(String, String)> {
    programs
        .iter()
        .map(Borrow::borrow)
        .flat_map(|p: &LmiProgram| {
            program_sdpa(p)
                .into_iter()
                .map(|(stage, text)| (format!("{}.stage{stage}.dat-s", p.robot), text))
        })
        .collect()
}

/// One distinct problem of a summarised report: its number (from 1), the
/// robots sharing it and, when the report folder holds it, the program of
/// its first robot (the same for every robot of the problem).
#[derive(Clone, Copy, Debug)]
pub struct ProblemPrograms<'a> {
    /// The problem's number, from 1.
    pub number: usize,
    /// The robots sharing it, in robot order.
    pub robots: &'a [String],
    /// Its program, when written.
    pub program: Option<&'a LmiProgram>,
}

/// The command that prints the program of `problem` (`syncc lmi`).
fn program_command(problem: &ProblemPrograms<'_>, source: &str) -> String {
    format!(
        "syncc lmi {source} --robot '{}'",
        problem.robots.first().map_or("", String::as_str)
    )
}

/// `lmi.txt` of a summarised report: per distinct problem the robots
/// sharing it, then its program, or the command that prints it.
pub fn problems_text(problems: &[ProblemPrograms<'_>], source: &str) -> String {
    let mut o = String::new();
    for p in problems {
        let _ = writeln!(
            o,
            "# problem {} of {}, shared by {} robots: {}",
            p.number,
            problems.len(),
            p.robots.len(),
            p.robots.join(", ")
        );
        match p.program {
            Some(program) => {
                write_program(&mut o, program);
                o.push('\n');
            }
            None => {
                let _ = writeln!(
                    o,
                    "# program not written here: {}\n",
                    program_command(p, source)
                );
            }
        }
    }
    o
}

#[derive(Serialize)]
struct ProblemJson<'a> {
    command: String,
    problem: usize,
    program: Option<ProgramJson<'a>>,
    robots: &'a [String],
}

#[derive(Serialize)]
struct ProblemsJson<'a> {
    distinct_problems: usize,
    format: &'static str,
    problems: Vec<ProblemJson<'a>>,
    version: u32,
}

impl<'a> ProblemsJson<'a> {
    fn of(problems: &[ProblemPrograms<'a>], source: &str) -> ProblemsJson<'a> {
        ProblemsJson {
            distinct_problems: problems.len(),
            format: "syncc-lmi-problems",
            problems: problems
                .iter()
                .map(|p| ProblemJson {
                    command: program_command(p, source),
                    problem: p.number,
                    program: p.program.map(ProgramJson::of),
                    robots: p.robots,
                })
                .collect(),
            version: 1,
        }
    }
}

/// `lmi.json` of a summarised report: `{"format": "syncc-lmi-problems",
/// "version": 1, "distinct_problems": K, "problems": [{"problem", "robots",
/// "program" (null when not written), "command"}]}`.
pub fn problems_json(problems: &[ProblemPrograms<'_>], source: &str) -> Value {
    tree(ProblemsJson::of(problems, source))
}

/// [`problems_json`] pretty-printed with a final newline, written straight
/// from the programs.
pub fn problems_json_text(problems: &[ProblemPrograms<'_>], source: &str) -> String {
    pretty_text(ProblemsJson::of(problems, source))
}

/// The SDPA files of a summarised report's written problems,
/// `(lmi/problem<k>.stage<s>.dat-s, text)`.
pub fn problems_sdpa(problems: &[ProblemPrograms<'_>]) -> Vec<(String, String)> {
    problems
        .iter()
        .filter_map(|p| p.program.map(|program| (p.number, program)))
        .flat_map(|(number, program)| {
            program_sdpa(program)
                .into_iter()
                .map(move |(stage, text)| (format!("lmi/problem{number}.stage{stage}.dat-s"), text))
        })
        .collect()
}

fn perr(line: usize, expected: &str, found: &str) -> LmiError {
    LmiError::SdpaParse {
        line,
        expected: expected.to_string(),
        found: found.to_string(),
    }
}

/// Largest `(m + 1) * sum(block size^2)` that [`parse_sdpa`] accepts (it
/// stores blocks densely).
pub const MAX_DENSE_ENTRIES: u128 = 50_000_000;

/// Read SDPA sparse text back into a [`StandardForm`].
pub fn parse_sdpa(text: &str) -> Result<StandardForm, LmiError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('"') && !l.starts_with('*'));
    let split = |l: &str| -> Vec<String> {
        l.split(|c: char| c.is_whitespace() || ",{}()".contains(c))
            .filter(|t| !t.is_empty())
            .map(str::to_string)
            .collect()
    };
    let (ln, l) = lines
        .next()
        .ok_or_else(|| perr(0, "the number of variables", "end of text"))?;
    let m: usize = split(l)
        .first()
        .and_then(|t| t.parse().ok())
        .ok_or_else(|| perr(ln, "the number of variables", l))?;
    let (ln, l) = lines
        .next()
        .ok_or_else(|| perr(ln, "the number of blocks", "end of text"))?;
    let nb: usize = split(l)
        .first()
        .and_then(|t| t.parse().ok())
        .ok_or_else(|| perr(ln, "the number of blocks", l))?;
    let (ln, l) = lines
        .next()
        .ok_or_else(|| perr(ln, "the block structure", "end of text"))?;
    let sizes: Vec<i64> = split(l)
        .iter()
        .take(nb)
        .map(|t| t.parse::<i64>())
        .collect::<Result<_, _>>()
        .map_err(|_| perr(ln, "integer block sizes", l))?;
    if sizes.len() != nb || sizes.contains(&0) {
        return Err(perr(ln, &format!("{nb} nonzero block sizes"), l));
    }
    let dense = (m as u128 + 1)
        * sizes
            .iter()
            .map(|&s| u128::from(s.unsigned_abs()).pow(2))
            .sum::<u128>();
    if dense > MAX_DENSE_ENTRIES {
        return Err(perr(
            ln,
            &format!(
                "blocks of at most {MAX_DENSE_ENTRIES} entries over the m + 1 = {} matrices",
                m as u128 + 1
            ),
            l,
        ));
    }
    let (ln, l) = lines
        .next()
        .ok_or_else(|| perr(ln, "the objective vector", "end of text"))?;
    let c: Vec<f64> = split(l)
        .iter()
        .take(m)
        .map(|t| t.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| perr(ln, "numbers", l))?;
    if c.len() != m {
        return Err(perr(ln, &format!("{m} objective coefficients"), l));
    }
    let mut blocks: Vec<StdBlock> = sizes
        .iter()
        .map(|&s| {
            let n = s.unsigned_abs() as usize;
            StdBlock {
                kind: if s > 0 {
                    BlockKind::Psd
                } else {
                    BlockKind::Diag
                },
                f0: DMatrix::zeros(n, n),
                fi: vec![DMatrix::zeros(n, n); m],
            }
        })
        .collect();
    for (ln, l) in lines {
        let t = split(l);
        let bad = || perr(ln, "`matno block i j value`", l);
        if t.len() < 5 {
            return Err(bad());
        }
        let mat: usize = t[0].parse().map_err(|_| bad())?;
        let b: usize = t[1].parse().map_err(|_| bad())?;
        let i: usize = t[2].parse().map_err(|_| bad())?;
        let j: usize = t[3].parse().map_err(|_| bad())?;
        let v: f64 = t[4].parse().map_err(|_| bad())?;
        let blk = blocks
            .get_mut(b.wrapping_sub(1))
            .ok_or_else(|| perr(ln, &format!("a block number in 1..={nb}"), l))?;
        let n = blk.f0.nrows();
        if i == 0 || j == 0 || i > n || j > n || mat > m {
            return Err(perr(
                ln,
                "indices inside the block and matrix number <= m",
                l,
            ));
        }
        let target = if mat == 0 {
            &mut blk.f0
        } else {
            &mut blk.fi[mat - 1]
        };
        target[(i - 1, j - 1)] = v;
        target[(j - 1, i - 1)] = v;
    }
    Ok(StandardForm { c, blocks })
}

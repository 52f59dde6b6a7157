//! The report stage: the whole run of a scenario as data ([`Report`]) and
//! its renderers: JSON ([`Report::to_json`], `report.json`, schema
//! [`SCHEMA`], documented in `docs/report-format.md`) and Markdown
//! ([`markdown`], `report.md`) and HTML ([`html()`], `report.html`, one
//! self-contained page with inline SVG figures). [`summary`] condenses a
//! robot's certificate per LMI family for them. [`text_files`] lists the
//! text files of the report folder `syncc run` writes, in two halves that
//! need different inputs ([`page_files`]: the whole report;
//! [`program_files`]: the programs alone, so they can render while the
//! simulation runs); the CLI only writes them.
//!
//! A new output format is a renderer of [`Report`] beside [`markdown`]; a
//! new fact in the report is a field of [`Report`] (or of a type it holds),
//! which `report.json` then carries too: additions keep the schema, a
//! change of an existing key's meaning bumps it.

pub mod explain;
pub mod fleet;
mod html;
mod markdown;
pub mod summary;
#[cfg(test)]
mod tests;

pub use html::{escape, html};
pub use markdown::markdown;

use crate::lmi::{self, LmiProgram, RobotSolution};
use crate::pipeline::{Prepared, SolveResult};
use crate::polytope::Polytope;
use crate::simulate::{Comparison, Trajectory};
use crate::source::SourceMap;
use serde::Serialize;
use std::borrow::Borrow;

/// The schema name and version of `report.json` of up to [`LARGE_FLEET`]
/// robots.
pub const SCHEMA: &str = "syncc-report/1";

/// The schema of a summarised `report.json` (more than [`LARGE_FLEET`]
/// robots): each distinct LMI problem once with its certificate per LMI
/// family, no per-robot vertex sets or certificates (docs/report-format.md).
pub const SUMMARISED_SCHEMA: &str = "syncc-report/2";

/// Above this many robots the report folder is summarised ([`fleet`]):
/// `report.md` and `report.html` show the distinct LMI problems, the
/// distribution of the pairs' MSE changes, the worst pairs, the pairs that
/// got worse and the network disagreement over time instead of per-robot
/// and per-pair tables; `lmi.*` hold at most
/// [`fleet::MAX_REPORT_PROGRAMS`] distinct problems' programs (SDPA files
/// under `lmi/`); `report.json` has schema [`SUMMARISED_SCHEMA`]; and
/// `syncc run` decimates `trajectories.csv` with the fleet's size.
pub const LARGE_FLEET: usize = 50;

/// Everything a run found, in the form `report.json` serialises (keys in
/// alphabetical order at every level). `S` is the simulation's part: a
/// [`Comparison`]; `()` while the simulation still runs, so that the rest
/// can be rendered beside it ([`Report::json_frame`], then
/// [`Report::with_simulation`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report<S = Comparison> {
    /// [`SCHEMA`], or [`SUMMARISED_SCHEMA`] above [`LARGE_FLEET`] robots.
    pub schema: &'static str,
    /// The scenario's name.
    pub scenario: String,
    /// The source file as the user named it.
    pub source: String,
    /// The robots' names, in declaration order.
    pub robots: Vec<String>,
    /// The communication graph's edges `(a, b)`, `a < b`, by robot index.
    pub edges: Vec<(usize, usize)>,
    /// Each robot's model and neighbourhood, in robot order.
    pub network: Vec<RobotNode>,
    /// Each robot's vertex set (eq. 20), in robot order.
    pub vertices: Vec<RobotVertices>,
    /// The LMI results of every robot the solve returned a result for.
    pub lmi: LmiResults,
    /// True when every robot's LMIs are certified.
    pub certified: bool,
    /// The robots whose LMIs gave no gains, simulated with `Ks = 0` (the
    /// tracking-only controller) in the synchronised loop, in robot order.
    pub simulated_without_gains: Vec<String>,
    /// Both closed loops' metrics.
    pub simulation: S,
    /// Every how many samples the trajectory file and the figure keep one.
    pub trajectory_every: usize,
    /// Whether the report folder has `trajectories.csv` (`syncc run
    /// --trajectories none` leaves it out).
    pub trajectories_written: bool,
    /// Why each robot that is not certified is not, with the source it
    /// points at ([`Report::explain`]); left out of `report.json` when
    /// empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub explanations: Vec<explain::Explanation>,
}

/// One robot of the network.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotNode {
    /// The robot's name.
    pub name: String,
    /// Its model's name.
    pub model: String,
    /// Its degree N_i in the graph.
    pub degree: usize,
    /// Its neighbours' names, sorted by robot index.
    pub neighbours: Vec<String>,
}

/// One robot's vertex set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotVertices {
    /// The robot's name.
    pub name: String,
    /// Its vertex set.
    pub polytope: Polytope,
}

/// The LMI section: the document of `syncc solve --format json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LmiResults {
    /// The number of distinct LMI problems (each solved once).
    pub distinct_problems: usize,
    /// Each distinct problem with the robots that share it, in order of
    /// its first robot.
    pub problems: Vec<lmi::ProblemClass>,
    /// Each robot's solution and certificate, in robot order (robots whose
    /// solve failed with an error are absent).
    pub robots: Vec<RobotSolution>,
}

impl<S> Report<S> {
    /// The report of a prepared scenario, its LMI results and its
    /// simulation (`()` for one still running); `source` is the file name
    /// as the user gave it.
    pub fn new(
        prepared: &Prepared,
        source: &str,
        solutions: &[SolveResult],
        simulation: S,
        trajectory_every: usize,
    ) -> Report<S> {
        let s = &prepared.scenario;
        let problems = crate::pipeline::problem_classes(prepared);
        let network = s
            .robots
            .iter()
            .enumerate()
            .map(|(i, robot)| RobotNode {
                name: robot.name.clone(),
                model: s
                    .models
                    .get(robot.model)
                    .map_or_else(String::new, |m| m.name.clone()),
                degree: s.graph.degree(i),
                neighbours: s.graph.neighbours[i]
                    .iter()
                    .filter_map(|&j| s.robots.get(j).map(|r| r.name.clone()))
                    .collect(),
            })
            .collect();
        let vertices = s
            .robots
            .iter()
            .zip(&prepared.polytopes)
            .map(|(robot, polytope)| RobotVertices {
                name: robot.name.clone(),
                polytope: polytope.clone(),
            })
            .collect();
        Report {
            schema: if s.robots.len() > LARGE_FLEET {
                SUMMARISED_SCHEMA
            } else {
                SCHEMA
            },
            scenario: s.name.clone(),
            source: source.to_owned(),
            robots: s.robots.iter().map(|r| r.name.clone()).collect(),
            edges: s.graph.edges.clone(),
            network,
            vertices,
            lmi: LmiResults {
                distinct_problems: problems.len(),
                problems,
                robots: solutions
                    .iter()
                    .filter_map(|r| r.as_ref().ok().map(|s| s.solution.clone()))
                    .collect(),
            },
            certified: solutions
                .iter()
                .all(|r| matches!(r, Ok(s) if !s.solution.status.is_failure())),
            simulated_without_gains: crate::pipeline::without_gains(prepared, solutions)
                .into_iter()
                .map(str::to_owned)
                .collect(),
            simulation,
            trajectory_every,
            trajectories_written: true,
            explanations: Vec::new(),
        }
    }

    /// Whether the report is summarised (more than [`LARGE_FLEET`] robots).
    pub fn summarised(&self) -> bool {
        self.robots.len() > LARGE_FLEET
    }

    /// Adds the explanation of each verdict ([`crate::pipeline::verdicts`]),
    /// with its source excerpts cut from `sources` (the files the check
    /// read).
    pub fn explain(&mut self, verdicts: &[crate::pipeline::Verdict], sources: &SourceMap) {
        self.explanations = explain::explanations(verdicts, sources);
    }

    /// The same report with `simulation` as its simulation's part. The
    /// destructuring names every field, so a new field of [`Report`] must
    /// be placed here too.
    pub fn with_simulation<T>(self, simulation: T) -> Report<T> {
        let Report {
            schema,
            scenario,
            source,
            robots,
            edges,
            network,
            vertices,
            lmi,
            certified,
            simulated_without_gains,
            simulation: _,
            trajectory_every,
            trajectories_written,
            explanations,
        } = self;
        Report {
            schema,
            scenario,
            source,
            robots,
            edges,
            network,
            vertices,
            lmi,
            certified,
            simulated_without_gains,
            simulation,
            trajectory_every,
            trajectories_written,
            explanations,
        }
    }
}

impl Report<()> {
    /// `report.json` of a report of up to [`LARGE_FLEET`] robots whose
    /// simulation still runs: everything but the simulation's part,
    /// rendered now; [`JsonFrame::complete`] adds it. `None` for a
    /// summarised report, whose `report.json` is built differently
    /// ([`Report::to_json`]).
    pub fn json_frame(&self) -> Option<JsonFrame> {
        if self.summarised() {
            return None;
        }
        // `()` is JSON's `null`: the key's place among the sorted keys is
        // known, its value is cut out. A top-level key is the only line
        // indented by exactly two spaces that starts with a quote (a string
        // holds no raw newline).
        let mut text = pretty_json(&serde_json::to_value(self).ok()?);
        let key = "\n  \"simulation\": ";
        let at = text.find(&format!("{key}null"))? + key.len();
        text.replace_range(at..at + "null".len(), "");
        Some(JsonFrame { text, at })
    }
}

/// `report.json` without the simulation's part ([`Report::json_frame`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JsonFrame {
    /// The pretty-printed report with the simulation's value left out.
    text: String,
    /// Where the simulation's value goes in `text`.
    at: usize,
}

impl JsonFrame {
    /// The whole `report.json`: byte for byte [`Report::to_json`] of the
    /// report with `simulation` as its simulation's part.
    pub fn complete(self, simulation: &Comparison) -> String {
        let value = serde_json::to_value(simulation).unwrap_or_default();
        let mut json = self.text;
        let after = json.split_off(self.at);
        // Pretty-printed one level down, as a top-level key's value.
        crate::json::push_pretty(&mut json, &value, 1);
        json.push_str(&after);
        json
    }
}

impl Report {
    /// `report.json`: the report as pretty-printed JSON with sorted keys and
    /// a final newline; summarised ([`fleet::summarise_json`]) above
    /// [`LARGE_FLEET`] robots.
    pub fn to_json(&self) -> String {
        if !self.summarised() {
            return pretty_json(&serde_json::to_value(self).unwrap_or_default());
        }
        let mut value = serde_json::to_value(self.summarised_view()).unwrap_or_default();
        fleet::summarise_json(&mut value, self);
        pretty_json(&value)
    }

    /// The fields a summarised `report.json` keeps as they are, borrowed:
    /// serialising the whole report first (every robot's vertex set and
    /// certificate, which [`fleet::summarise_json`] replaces) would hold a
    /// JSON tree of them all in memory. The destructuring names every
    /// field, so a new field of [`Report`] must be placed here too.
    fn summarised_view(&self) -> SummarisedView<'_> {
        let Report {
            schema,
            scenario,
            source,
            robots,
            edges,
            network,
            vertices: _,
            lmi,
            certified,
            simulated_without_gains,
            simulation,
            trajectory_every,
            trajectories_written,
            explanations,
        } = self;
        SummarisedView {
            schema,
            scenario,
            source,
            robots,
            edges,
            network,
            lmi: SummarisedLmi {
                distinct_problems: lmi.distinct_problems,
            },
            certified: *certified,
            simulated_without_gains,
            simulation,
            trajectory_every: *trajectory_every,
            trajectories_written: *trajectories_written,
            explanations,
        }
    }
}

/// [`Report`] without its per-robot vertex sets and LMI results, the
/// starting point of a summarised `report.json` ([`Report::to_json`]); the
/// same keys and values as serialising the whole report.
#[derive(Serialize)]
struct SummarisedView<'a> {
    schema: &'a str,
    scenario: &'a str,
    source: &'a str,
    robots: &'a [String],
    edges: &'a [(usize, usize)],
    network: &'a [RobotNode],
    lmi: SummarisedLmi,
    certified: bool,
    simulated_without_gains: &'a [String],
    simulation: &'a Comparison,
    trajectory_every: usize,
    trajectories_written: bool,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    explanations: &'a [explain::Explanation],
}

/// The part of [`LmiResults`] a summarised `report.json` keeps as it is
/// ([`fleet::summarise_json`] adds `problems` and `robots`).
#[derive(Serialize)]
struct SummarisedLmi {
    distinct_problems: usize,
}

/// Pretty-printed JSON with a final newline (a JSON value always prints).
pub fn pretty_json(value: &serde_json::Value) -> String {
    crate::json::pretty_text(value)
}

/// A file of the report folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReportFile {
    /// The file's name inside the folder.
    pub name: String,
    /// Its contents.
    pub contents: Vec<u8>,
}

/// The text files of the report folder: `report.md`, `report.html`,
/// `report.json`, `lmi.txt`, `lmi.json` and one SDPA file per robot and
/// stage (`<robot>.stage<k>.dat-s`), from the report, every robot's
/// programs (in robot order) and the figure's samples `runs` (for
/// `report.html`). A summarised report ([`LARGE_FLEET`]) has the programs
/// per distinct problem instead ([`fleet::MAX_REPORT_PROGRAMS`] of them,
/// SDPA files `lmi/problem<k>.stage<s>.dat-s`) and `disagreement.svg`.
/// The same files, in the same order, as [`page_files`] then (up to
/// [`LARGE_FLEET`] robots) [`program_files`] or (above) the summarised
/// programs; the two halves are rendered in parallel.
pub fn text_files<P: Borrow<LmiProgram> + Sync>(
    report: &Report,
    programs: &[P],
    runs: &[&Trajectory],
) -> Vec<ReportFile> {
    let (mut files, lmi) = rayon::join(
        || page_files(report, runs),
        || {
            if report.summarised() {
                problem_files(report, programs)
            } else {
                program_files(programs)
            }
        },
    );
    files.extend(lmi);
    files
}

/// A file of the folder from its name and text.
fn file(name: &str, contents: String) -> ReportFile {
    ReportFile {
        name: name.to_owned(),
        contents: contents.into_bytes(),
    }
}

/// The files of the folder that show the whole run: `report.md`,
/// `report.html`, `report.json` and, summarised ([`LARGE_FLEET`]),
/// `disagreement.svg`, in that order. The page (the largest, its figures)
/// renders in parallel with the others.
pub fn page_files(report: &Report, runs: &[&Trajectory]) -> Vec<ReportFile> {
    let (page, (markdown_file, json_file, disagreement)) = rayon::join(
        || file("report.html", html(report, runs)),
        || {
            let markdown_file = if report.summarised() {
                file("report.md", fleet::markdown(report))
            } else {
                file("report.md", markdown(report))
            };
            let json_file = file("report.json", report.to_json());
            let disagreement = report
                .summarised()
                .then(|| file("disagreement.svg", fleet::disagreement_svg(report)));
            (markdown_file, json_file, disagreement)
        },
    );
    let mut files = vec![markdown_file, page, json_file];
    files.extend(disagreement);
    files
}

/// The LMI files of a report of up to [`LARGE_FLEET`] robots, from every
/// robot's programs (in robot order) alone: `lmi.txt`, `lmi.json` and one
/// SDPA file per robot and stage. They need neither the simulation nor
/// the rest of the report, so `syncc run` renders them while the
/// simulation runs.
pub fn program_files<P: Borrow<LmiProgram>>(programs: &[P]) -> Vec<ReportFile> {
    let mut files = vec![
        file("lmi.txt", lmi::programs_text(programs)),
        file("lmi.json", lmi::programs_json_text(programs)),
    ];
    files.extend(
        lmi::programs_sdpa(programs)
            .into_iter()
            .map(|(name, contents)| file(&name, contents)),
    );
    files
}

/// The LMI files of a summarised report: each distinct problem's programs
/// (at most [`fleet::MAX_REPORT_PROGRAMS`]) in `lmi.txt`, `lmi.json` and
/// `lmi/problem<k>.stage<s>.dat-s`.
fn problem_files<P: Borrow<LmiProgram>>(report: &Report, programs: &[P]) -> Vec<ReportFile> {
    let classes = fleet::classes(report);
    let index: std::collections::HashMap<&str, usize> = report
        .robots
        .iter()
        .enumerate()
        .map(|(i, r)| (r.as_str(), i))
        .collect();
    let problems: Vec<lmi::ProblemPrograms<'_>> = classes
        .iter()
        .map(|c| lmi::ProblemPrograms {
            number: c.number,
            robots: c.robots,
            program: c
                .program_written
                .then(|| c.robots.first())
                .flatten()
                .and_then(|r| index.get(r.as_str()))
                .and_then(|&i| programs.get(i))
                .map(Borrow::borrow),
        })
        .collect();
    let mut files = vec![
        file("lmi.txt", lmi::problems_text(&problems, &report.source)),
        file(
            "lmi.json",
            lmi::problems_json_text(&problems, &report.source),
        ),
    ];
    files.extend(
        lmi::problems_sdpa(&problems)
            .into_iter()
            .map(|(name, contents)| file(&name, contents)),
    );
    files
}

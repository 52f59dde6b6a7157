//! syncc: a compiler from `.sync` scenarios to robust synchronising H-infinity
//! controllers for networks of robot manipulators.
//!
//! The pipeline reads top-down; each stage is a module (`stage.rs` plus a
//! `stage/` folder for its types, errors and tests) and hands the next one a
//! named boundary type (`docs/architecture.md` draws the data flow):
//!
//! | stage | module | input | output |
//! |---|---|---|---|
//! | parse | [`syntax`] | source text | pest pairs, lowered to [`syntax::ast::File`]; [`syntax::Parsed`] adds its [`syntax::trivia::Trivia`] |
//! | urdf | [`urdf`] | a URDF file's text | [`urdf::SerialChain`] (read by the check stage) |
//! | check | [`check`] | [`syntax::ast::File`]s + stdlib | [`ir::Scenario`] (resolved, unit-checked) |
//! | models | [`models`] | [`ir::Model`] (written out, or a chain), [`ir::Robot`] | [`models::SymbolicModel`] (chain dynamics derived), the model checks ([`models::ModelError`]), [`lmi::RobotLmiInput`], the simulator's [`simulate::Network`] of compiled tapes |
//! | symbolic | [`symbolic`] | expressions | hash-consed DAG, derivatives, intervals, evaluation tapes |
//! | polytope | [`polytope`] | inertia matrix + uncertainty box | [`polytope::Polytope`]: the sound vertex set of eq. 20 |
//! | lmi | [`lmi`] | [`lmi::RobotLmiInput`] | [`lmi::Solved`]: the [`lmi::LmiProgram`] solved and the [`lmi::RobotSolution`] with its certificate |
//! | simulate | [`simulate`] | [`simulate::Network`] | [`simulate::Comparison`]: both closed loops' metrics |
//! | report | [`report`] | all of the above | [`report::Report`], rendered as `report.json` and `report.md` |
//! | snapshot | [`snapshot`] | stored snapshot + the artefact's text now | [`snapshot::Outcome`]: match within tolerance, or a diff (`syncc test`) |
//!
//! [`ir`] is the checked intermediate representation every stage after the
//! check consumes; [`units`] owns physical dimensions and the unit table;
//! [`linalg`] owns symmetric eigenvalues and their tolerance policy.
//! [`pipeline`] joins the stages after the check for the CLI's subcommands:
//! [`pipeline::check_models`] (what `syncc check` runs after the front end),
//! [`pipeline::prepare`] (the model checks and every robot's LMI input),
//! [`pipeline::solve`] (each distinct LMI problem once) and
//! [`pipeline::simulate`]. [`diag`] renders every stage's diagnostics;
//! [`blas_backend`] selects the BLAS/LAPACK Clarabel's SDP solver calls (by
//! default the pure-Rust `syncc-lapack` crate); [`stack`] grows the stack on
//! demand for the recursive walks; [`number`] formats numbers for every text output;
//! [`json`] pretty-prints the JSON outputs;
//! [`random`] turns seeds into reproducible streams (fleet draws, random
//! graphs, campaign plants). [`campaign`] runs a scenario's `sweep` and
//! `montecarlo` cases, each a pure function of (scenario, case index), and
//! aggregates them (`syncc sweep`, docs/campaigns.md).
//!
//! Every stage's error is a miette `Diagnostic` with a code
//! (`sync::stage::name`) and implements [`diag::Located`] (its main span, or
//! none); a later stage nests an earlier stage's error with its type and
//! code intact (for example [`models::ModelError::Polytope`] holds the
//! [`polytope::PolytopeError`]), and [`diag::render_all`] renders any set of
//! them.
//!
//! The library does no I/O: files reach it through [`source::SourceLoader`],
//! and only the binary's CLI module touches the file system, the terminal and
//! the clock.
//!
//! [`format`] prints a parsed file back in canonical form, from its AST and
//! the trivia the parse recorded beside it.
//!
//! [`analysis`] is the façade for editors (`syncc lsp`): it parses a
//! document past its syntax errors and checks it — never solving — and
//! answers diagnostics, hover, definitions, references, symbols and
//! completions from the checker's record of names ([`check::Names`]).
#![forbid(unsafe_code)]

pub mod analysis;
pub mod blas_backend;
pub mod campaign;
pub mod check;
pub mod diag;
pub mod format;
pub mod ir;
pub mod json;
pub mod linalg;
pub mod lmi;
pub mod models;
pub mod number;
pub mod pipeline;
pub mod polytope;
pub mod random;
pub mod report;
pub mod simulate;
pub mod snapshot;
pub mod source;
pub mod span;
pub mod stack;
pub mod symbolic;
pub mod syntax;
pub mod trig;
pub mod units;
pub mod urdf;

//! syncc: a compiler from `.sync` scenarios to robust synchronising H-infinity
//! controllers for networks of robot manipulators.
//!
//! The pipeline reads top-down; each stage is a module (`stage.rs` plus a
//! `stage/` folder for its types, errors and tests) and hands the next one a
//! named boundary type:
//!
//! | stage | module | input | output |
//! |---|---|---|---|
//! | parse | [`syntax`] | source text | pest pairs, lowered to [`syntax::ast::File`] |
//! | check | [`check`] | [`syntax::ast::File`]s + stdlib | [`check::ir::Scenario`] (resolved, unit-checked) |
//! | symbolic | [`symbolic`] | model expressions | hash-consed DAG and evaluation tapes |
//! | polytope | [`polytope`] | inertia matrix + parameter box | vertex matrices `D_v` |
//! | lmi | [`lmi`] | weights, degree, vertices | [`lmi::LmiProgram`], solution and certificate |
//! | simulate | [`simulate`] | compiled models, gains, graph | trajectories and metrics |
//!
//! The library does no I/O: files reach it through [`source::SourceLoader`],
//! and only the binary's CLI module touches the file system, the terminal and
//! the clock.
#![deny(unsafe_code)]

pub mod check;
pub mod diag;
pub mod format;
#[allow(unsafe_code)]
pub mod lapack_provider;
pub mod lmi;
pub mod models;
pub mod pipeline;
pub mod polytope;
pub mod simulate;
pub mod source;
pub mod span;
pub mod symbolic;
pub mod syntax;

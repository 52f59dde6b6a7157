//! The binary's own failures (`sync::cli::*`): files that cannot be read or
//! written, a model library where a scenario is needed, a `--robot` that
//! does not exist, a simulation without gains. Data-only variants, rendered
//! by the library's one renderer like every other diagnostic ([`Report`]);
//! each knows its exit code.

use super::{EXIT_INPUT, EXIT_LMI};
use miette::Diagnostic;
use syncc::diag::{self, Located, RenderOptions};
use syncc::source::SourceMap;
use syncc::span::Span;
use thiserror::Error;

/// A failure of the command line itself (not of the scenario).
#[derive(Debug, Error, Diagnostic)]
pub enum CliError {
    /// A file given on the command line cannot be read.
    #[error("cannot read `{path}`: {reason}")]
    #[diagnostic(
        code(sync::cli::unreadable),
        help("check the path and its permissions")
    )]
    Unreadable {
        /// The path as given.
        path: String,
        /// Why (lowercase).
        reason: String,
    },
    /// A file or folder could not be written (full disk, read-only, ...).
    #[error("cannot write `{path}`: {reason}")]
    #[diagnostic(
        code(sync::cli::write),
        help("nothing was replaced: any previous output at that path is unchanged")
    )]
    Write {
        /// The path.
        path: String,
        /// Why (lowercase).
        reason: String,
    },
    /// The subcommand needs a scenario, and the file declares models only.
    #[error("`{path}` is a model library: it declares no scenario")]
    #[diagnostic(
        code(sync::cli::no_scenario),
        help("give a file with a `scenario name {{ ... }}`; `syncc check` checks a model library")
    )]
    NoScenario {
        /// The path as given.
        path: String,
    },
    /// `--robot` names no robot of the scenario.
    #[error("no robot `{name}` in the scenario")]
    #[diagnostic(code(sync::cli::unknown_robot))]
    UnknownRobot {
        /// The name given.
        name: String,
        /// A suggestion, or the robots there are.
        #[help]
        help: String,
    },
    /// The synchronised loop cannot be simulated: some robots have no gain.
    #[error("cannot simulate the synchronised loop: no synchronising gain for {robots}")]
    #[diagnostic(
        code(sync::cli::no_gains),
        help("run `syncc solve` to see why the LMIs fail, or fix `Ks` in the controller")
    )]
    NoGains {
        /// The robots without one, listed.
        robots: String,
    },
}

impl CliError {
    /// The process exit code for this failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::NoGains { .. } => EXIT_LMI,
            _ => EXIT_INPUT,
        }
    }

    /// A failure to write (or create) `path`.
    pub fn write(path: &std::path::Path, error: &std::io::Error) -> Self {
        CliError::Write {
            path: path.display().to_string(),
            reason: super::io_reason(error),
        }
    }
}

/// The binary's failures have no place in the sources.
impl Located for CliError {
    fn location(&self) -> Option<Span> {
        None
    }
}

/// Where a subcommand's diagnostics go: rendered against the run's sources
/// under a summary naming the file, on standard error.
#[derive(Clone, Copy)]
pub struct Report<'a> {
    /// Every file the run read.
    pub sources: &'a SourceMap,
    /// The file the summary line names.
    pub subject: &'a str,
    /// Width and colour.
    pub options: RenderOptions,
}

impl Report<'_> {
    /// Prints `diagnostics` on standard error (nothing when there are none).
    pub fn print<'d, D>(&self, diagnostics: impl IntoIterator<Item = &'d D>)
    where
        D: Located + ?Sized + 'd,
    {
        let diagnostics: Vec<&D> = diagnostics.into_iter().collect();
        if !diagnostics.is_empty() {
            eprint!(
                "{}",
                diag::render_all(diagnostics, self.sources, self.subject, self.options)
            );
        }
    }

    /// Prints `error` and returns its exit code.
    pub fn fail(&self, error: &CliError) -> u8 {
        self.print([error]);
        error.exit_code()
    }
}

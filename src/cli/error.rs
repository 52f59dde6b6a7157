//! The binary's own failures (`sync::cli::*`): output targets that are
//! refused, files and streams that cannot be written, a panic. Data-only
//! variants, rendered like every other diagnostic; each knows its exit code.

use super::{EXIT_INPUT, EXIT_INTERNAL, EXIT_PIPE};
use miette::Diagnostic;
use std::fmt::Write as _;
use syncc::diag::RenderOptions;
use thiserror::Error;

/// At most this many entries of a refused folder are named.
pub const MAX_NAMED_ENTRIES: usize = 5;

/// A failure of the command line itself (not of the scenario).
#[derive(Debug, Error, Diagnostic)]
pub enum CliError {
    /// `-o DIR` names a folder that holds files syncc did not write.
    #[error("`{path}` is not empty and not a syncc report: it holds {}", entries(.found, *.more))]
    #[diagnostic(
        code(sync::cli::target_occupied),
        help("give a new or empty folder (nothing in `{path}` was changed)")
    )]
    TargetOccupied {
        /// The target as given.
        path: String,
        /// The first entries found (folders end in `/`).
        found: Vec<String>,
        /// How many more entries there are.
        more: usize,
    },
    /// `-o DIR` names a syncc report to which someone added files.
    #[error("`{path}` is a syncc report, but it also holds {}, which syncc did not write", entries(.extra, *.more))]
    #[diagnostic(
        code(sync::cli::target_modified),
        help("move those files out of `{path}`, or give another folder")
    )]
    TargetModified {
        /// The target as given.
        path: String,
        /// The first entries not in the report's manifest.
        extra: Vec<String>,
        /// How many more there are.
        more: usize,
    },
    /// The target exists but is not what the option writes.
    #[error("`{path}` is {found}, expected {expected}")]
    #[diagnostic(
        code(sync::cli::target_kind),
        help("give a path that does not exist yet, or {expected} syncc wrote")
    )]
    TargetKind {
        /// The target as given.
        path: String,
        /// What is there ("a file", "a folder", "a broken symbolic link").
        found: &'static str,
        /// What the option writes ("a report folder", "a file").
        expected: &'static str,
    },
    /// The target is a file the run reads, or a scenario source.
    #[error("`{path}` is {what}; syncc does not write over it")]
    #[diagnostic(
        code(sync::cli::target_is_source),
        help("give another output path (nothing was changed)")
    )]
    TargetIsSource {
        /// The target as given.
        path: String,
        /// "an input of this run" or "a `.sync` source file".
        what: &'static str,
    },
    /// Replacing the target would remove the current folder from under the
    /// shell.
    #[error("`{path}` is or contains the current folder; replacing it would leave the shell in a deleted folder")]
    #[diagnostic(
        code(sync::cli::target_contains_cwd),
        help("give a folder that does not contain the current one, e.g. `-o ../report`")
    )]
    TargetContainsCwd {
        /// The target as given.
        path: String,
    },
    /// The target has no name to replace (`/`).
    #[error("`{path}` cannot be an output: it names no file or folder")]
    #[diagnostic(
        code(sync::cli::target_unnamed),
        help("give a path such as `out/report`")
    )]
    TargetUnnamed {
        /// The target as given.
        path: String,
    },
    /// Two outputs of one command name the same path.
    #[error("`{first}` and `{second}` both write `{path}`")]
    #[diagnostic(code(sync::cli::same_output), help("give each output its own path"))]
    SameOutput {
        /// The path.
        path: String,
        /// The first option.
        first: &'static str,
        /// The second option.
        second: &'static str,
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
    /// The reader of a pipe went away (`--csv /dev/stdout | head`): the
    /// command ends quietly, like a closed standard output.
    #[error("the reader of `{path}` went away")]
    #[diagnostic(code(sync::cli::closed))]
    Closed {
        /// The path.
        path: String,
    },
    /// Standard output could not be written (not a closed pipe: that ends
    /// the program quietly).
    #[error("cannot write to standard output: {reason}")]
    #[diagnostic(code(sync::cli::stdout))]
    Stdout {
        /// Why (lowercase).
        reason: String,
    },
    /// A panic: a bug.
    #[error("this is a bug in syncc, please report it: {message}")]
    #[diagnostic(
        code(sync::cli::internal),
        help("report it with the command and the input that led to it")
    )]
    Internal {
        /// The panic's message and location.
        message: String,
    },
}

impl CliError {
    /// The process exit code for this failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Internal { .. } => EXIT_INTERNAL,
            CliError::Closed { .. } => EXIT_PIPE,
            _ => EXIT_INPUT,
        }
    }

    /// A write failure of `path` (a closed pipe is [`CliError::Closed`]).
    pub fn write(path: &std::path::Path, error: &std::io::Error) -> Self {
        let path = path.display().to_string();
        match error.kind() {
            std::io::ErrorKind::BrokenPipe => CliError::Closed { path },
            _ => CliError::Write {
                path,
                reason: super::io_reason(error),
            },
        }
    }
}

/// `` `a`, `b` and 3 more `` (or `` `a` `` alone).
fn entries(names: &[String], more: usize) -> String {
    let mut out = String::new();
    for (i, name) in names.iter().enumerate() {
        if i > 0 {
            out.push_str(if i + 1 == names.len() && more == 0 {
                " and "
            } else {
                ", "
            });
        }
        let _ = write!(out, "`{name}`");
    }
    if more > 0 {
        let _ = write!(out, " and {more} more");
    }
    out
}

/// Renders a CLI error as a diagnostic without source code.
pub fn render(error: &CliError, options: RenderOptions) -> String {
    let theme = if options.color {
        miette::GraphicalTheme::unicode()
    } else {
        miette::GraphicalTheme::unicode_nocolor()
    };
    let handler = miette::GraphicalReportHandler::new_themed(theme).with_width(options.width);
    let mut out = String::new();
    if handler.render_report(&mut out, error).is_err() {
        out = format!("error: {error}\n");
    }
    out
}

/// Prints `error` on standard error (nothing for a closed pipe) and
/// returns its exit code.
pub fn report(error: &CliError, options: RenderOptions) -> u8 {
    if !matches!(error, CliError::Closed { .. }) {
        super::stdout::eprint(&render(error, options));
    }
    error.exit_code()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain(error: &CliError) -> String {
        render(
            error,
            RenderOptions {
                width: 80,
                color: false,
            },
        )
    }

    #[test]
    fn occupied_folder_names_what_is_there() {
        let error = CliError::TargetOccupied {
            path: "thesis".to_owned(),
            found: vec!["src/".to_owned(), "thesis.tex".to_owned()],
            more: 0,
        };
        let text = plain(&error);
        assert!(text.contains("sync::cli::target_occupied"), "{text}");
        assert_eq!(
            error.to_string(),
            "`thesis` is not empty and not a syncc report: it holds `src/` and `thesis.tex`"
        );
    }

    #[test]
    fn long_entry_lists_are_cut() {
        let names: Vec<String> = (0..MAX_NAMED_ENTRIES).map(|i| format!("f{i}")).collect();
        assert_eq!(
            entries(&names, 7),
            "`f0`, `f1`, `f2`, `f3`, `f4` and 7 more"
        );
    }

    #[test]
    fn only_a_panic_exits_101() {
        let bug = CliError::Internal {
            message: "boom".to_owned(),
        };
        assert_eq!(bug.exit_code(), 101);
        assert!(plain(&bug).contains("sync::cli::internal"));
        assert_eq!(
            bug.to_string(),
            "this is a bug in syncc, please report it: boom"
        );
        let write = CliError::Write {
            path: "x".to_owned(),
            reason: "no space left on device".to_owned(),
        };
        assert_eq!(write.exit_code(), 1);
    }
}

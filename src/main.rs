//! The `syncc` command line: the only module that touches files, the
//! terminal and the clock. Exit codes: 0 success, 1 input error
//! (diagnostics printed), 2 LMIs infeasible or violated, 3 simulation
//! failed; 101 (a panic) is always a bug.

use clap::{Parser, Subcommand, ValueEnum};
use std::io::{IsTerminal, Write};
use std::process::ExitCode;
use syncc::check::{self, FrontendError};
use syncc::diag::{self, RenderOptions};
use syncc::source::{SourceLoader, SourceMap};

/// Exit code: the input has errors (diagnostics printed).
const EXIT_INPUT: u8 = 1;

#[derive(Parser)]
#[command(
    name = "syncc",
    version,
    about = "Robust synchronising H-infinity controllers for networks of manipulators"
)]
struct Cli {
    /// When to colour diagnostics.
    #[arg(long, value_enum, default_value_t = Color::Auto, global = true)]
    color: Color,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Color {
    Auto,
    Always,
    Never,
}

#[derive(Subcommand)]
enum Command {
    /// Parse, resolve and check scenarios; print a summary of each.
    Check {
        /// The `.sync` files to check.
        #[arg(required = true)]
        files: Vec<String>,
        /// Treat warnings as errors.
        #[arg(long)]
        deny_warnings: bool,
    },
}

/// Reads imported files from disk.
struct FileLoader;

impl SourceLoader for FileLoader {
    fn load(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(path).map_err(|e| io_reason(&e))
    }
}

fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_owned(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_owned(),
        std::io::ErrorKind::InvalidData => "the file is not valid UTF-8".to_owned(),
        _ => e.to_string().to_lowercase(),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let color = match cli.color {
        Color::Always => true,
        Color::Never => false,
        Color::Auto => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    };
    let width = terminal_width();
    let options = RenderOptions { width, color };
    // The front end recurses over expressions (bounded by the parser's
    // nesting limits); a generous stack keeps that far from any overflow.
    let worker = std::thread::Builder::new()
        .stack_size(64 * 1024 * 1024)
        .spawn(move || run(cli.command, options));
    match worker.map(|w| w.join()) {
        Ok(Ok(code)) => ExitCode::from(code),
        _ => ExitCode::from(101),
    }
}

fn terminal_width() -> usize {
    std::env::var("COLUMNS")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(100)
}

fn run(command: Command, options: RenderOptions) -> u8 {
    match command {
        Command::Check {
            files,
            deny_warnings,
        } => {
            let mut code = 0;
            for file in files {
                code = code.max(check_file(&file, deny_warnings, options));
            }
            code
        }
    }
}

/// Checks one file, printing its summary or its diagnostics.
fn check_file(path: &str, deny_warnings: bool, options: RenderOptions) -> u8 {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!(
                "error[sync::cli::unreadable]: cannot read `{path}`: {}",
                io_reason(&e)
            );
            return EXIT_INPUT;
        }
    };
    let (sources, result) = check::check_text(path, &text, &FileLoader);
    match result {
        Ok(checked) => {
            if !checked.warnings.is_empty() {
                eprint!("{}", render(&checked.warnings, &sources, path, options));
            }
            let mut stdout = std::io::stdout().lock();
            let _ = stdout.write_all(check::summary(&checked, path).as_bytes());
            if deny_warnings && !checked.warnings.is_empty() {
                EXIT_INPUT
            } else {
                0
            }
        }
        Err(problems) => {
            eprint!("{}", render(&problems, &sources, path, options));
            EXIT_INPUT
        }
    }
}

fn render(
    problems: &[FrontendError],
    sources: &SourceMap,
    path: &str,
    options: RenderOptions,
) -> String {
    let items: Vec<(&dyn miette::Diagnostic, syncc::span::Span)> = problems
        .iter()
        .map(|p| (p as &dyn miette::Diagnostic, p.span()))
        .collect();
    diag::render(&items, sources, path, options)
}

//! Argument parsing, file and terminal I/O, progress, and exit codes for
//! every subcommand. Everything else is in the library.
//!
//! Nothing here prints with `print!`/`eprint!` (they panic when a stream
//! fails): all output goes through [`stdout`]; files through [`target`] and
//! [`rewrite`].
#![deny(clippy::print_stdout, clippy::print_stderr)]

mod campaign;
mod dynamics;
mod error;
mod figure;
mod loader;
mod lsp;
mod output;
mod panic;
mod rewrite;
mod run;
mod stdout;
mod target;
mod test;

use clap::{Parser, Subcommand, ValueEnum};
use std::io::IsTerminal;
use std::process::ExitCode;
use stdout::eprint;
use syncc::check::{self, Checked, FrontendError};
use syncc::diag::RenderOptions;
use syncc::pipeline::{self, Prepared, SolveResult};
use syncc::polytope::PolytopeOptions;
use syncc::source::SourceMap;

pub use error::{CliError, Report};

/// Exit code: the input has errors (diagnostics printed), or an output
/// cannot be written.
pub const EXIT_INPUT: u8 = 1;
/// Exit code: the LMIs are infeasible, or given gains violate them.
pub const EXIT_LMI: u8 = 2;
/// Exit code: the simulation failed.
pub const EXIT_SIMULATION: u8 = 3;
/// Exit code: the command line is wrong (`EX_USAGE` of sysexits.h).
pub const EXIT_USAGE: u8 = 64;
/// Exit code: a panic, always a bug in syncc.
pub const EXIT_INTERNAL: u8 = 101;
/// Exit code: standard output was closed before syncc finished writing
/// (128 + `SIGPIPE`, as a shell reports a program killed by it).
pub const EXIT_PIPE: u8 = 141;

/// The stack of the thread that runs a subcommand. The front end grows its
/// own; the later stages recurse only as deep as the parser's nesting limit.
const WORKER_STACK: usize = 64 * 1024 * 1024;

#[derive(Parser)]
#[command(
    name = "syncc",
    version,
    about = "Robust synchronising H-infinity controllers for networks of manipulators",
    after_help = "Exit codes: 0 success, 1 input or output error (also a refused campaign folder or merge), 2 LMIs infeasible or violated, 3 simulation failed, 64 usage error (also a bad `--shard`), 101 a bug in syncc, 141 standard output closed."
)]
struct Cli {
    /// When to colour diagnostics.
    #[arg(long, value_enum, default_value_t = Color::Auto, global = true)]
    color: Color,
    /// The project root: imports may read files inside it only (default:
    /// the folder of the file given).
    #[arg(long, value_name = "DIR", global = true)]
    root: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Color {
    Auto,
    Always,
    Never,
}

/// Text or JSON output.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Readable, stable text.
    Text,
    /// JSON (see docs/).
    Json,
}

/// Job scripts `syncc sweep --emit` prints.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Emit {
    /// A Slurm job array and its merge job.
    Slurm,
}

/// Output formats of `syncc lmi`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LmiFormat {
    Text,
    Json,
    Sdpa,
}

#[derive(Subcommand)]
enum Command {
    /// Parse, resolve and check files; print a summary of each.
    Check {
        /// The `.sync` files to check.
        #[arg(required = true)]
        files: Vec<String>,
        /// Treat warnings as errors.
        #[arg(long)]
        deny_warnings: bool,
        /// Output format of the summary (JSON: one object per file and line).
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Show each robot's uncertain quantities, liftings and vertex matrices.
    Vertices {
        /// The scenario.
        file: String,
        /// Only this robot.
        #[arg(long)]
        robot: Option<String>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        /// Refuse vertex sets larger than this.
        #[arg(long, default_value_t = syncc::polytope::DEFAULT_VERTEX_LIMIT)]
        vertex_limit: usize,
    },
    /// Emit the LMI program of Theorem 2 for each robot.
    Lmi {
        /// The scenario.
        file: String,
        /// Only this robot.
        #[arg(long)]
        robot: Option<String>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = LmiFormat::Text)]
        format: LmiFormat,
        /// Write to this file (a folder for `--format sdpa`) instead of stdout.
        #[arg(short = 'o', long)]
        output: Option<String>,
    },
    /// Solve (or verify given gains against) the LMIs and certify the result.
    Solve {
        /// The scenario.
        file: String,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        /// List every LMI instance of the certificate, not one line per
        /// family (JSON always lists every instance).
        #[arg(long)]
        verbose: bool,
    },
    /// Simulate both closed loops (tracking only, and synchronised).
    Simulate {
        /// The scenario.
        file: String,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        /// Write the trajectories as CSV to this file.
        #[arg(long)]
        csv: Option<String>,
        /// Write the synchronisation-error figure (SVG) to this file.
        #[arg(long)]
        plot: Option<String>,
        /// Keep every K-th sample in the CSV and the figure (K >= 1).
        #[arg(long, default_value_t = output::DEFAULT_EVERY, value_parser = parse_every)]
        every: usize,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Check, solve, certify and simulate; write the whole report.
    Run {
        /// The scenario.
        file: String,
        /// The report folder (default `out/<scenario>/`).
        #[arg(short = 'o', long)]
        output: Option<String>,
        /// `trajectories.csv`: `all` samples, `none` (no file), or every K-th
        /// sample (default: every 10th, above 50 robots every 10 × ⌈robots /
        /// 50⌉-th).
        #[arg(long, value_parser = parse_trajectories)]
        trajectories: Option<run::Trajectories>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Open `report.html` in the desktop's browser once it is written
        /// (`$SYNCC_OPENER` names another program); without one the run
        /// still succeeds and says so.
        #[arg(long)]
        open: bool,
    },
    /// Run the scenario's campaign (`sweep` and `montecarlo` blocks): every
    /// case checked, solved and simulated, written to a campaign folder
    /// (docs/campaigns.md); or print a Slurm job array for it.
    Sweep {
        /// The scenario.
        file: String,
        /// The campaign folder (default `out/<scenario>-sweep`); with
        /// `--emit slurm`, the folder of the shards and the merged result.
        #[arg(short = 'o', long)]
        output: Option<String>,
        /// Run only shard I of N (`--shard 0/4` .. `--shard 3/4`).
        #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
        shard: Option<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Print a job script instead of running (`slurm`).
        #[arg(long, value_enum)]
        emit: Option<Emit>,
        /// Slurm partition of the jobs (`--emit slurm`).
        #[arg(long)]
        partition: Option<String>,
        /// Slurm time limit per task, e.g. `01:00:00` (`--emit slurm`).
        #[arg(long)]
        time: Option<String>,
        /// CPUs per task (`--emit slurm`).
        #[arg(long, default_value_t = 2)]
        cpus: u32,
        /// Number of shards, one array task each (`--emit slurm`).
        #[arg(long, default_value_t = 4)]
        shards: u64,
    },
    /// Merge the folders of every shard of a campaign into one campaign
    /// folder, byte for byte what the unsharded run writes.
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        dirs: Vec<String>,
        /// The merged campaign folder.
        #[arg(short = 'o', long, required = true)]
        output: String,
    },
    /// Print a robot's M(q), C(q, q') and G(q) at one state (SI units).
    Dynamics {
        /// The scenario.
        file: String,
        /// The robot.
        #[arg(long)]
        robot: String,
        /// Joint angles in rad, comma-separated: `--q 0,-1.57,1.2,0,0,0`.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Joint velocities in rad/s, comma-separated (default zeros).
        #[arg(long, allow_hyphen_values = true)]
        dq: Option<String>,
        /// Which parameter values.
        #[arg(long, value_enum, default_value_t = dynamics::ParamSet::True)]
        params: dynamics::ParamSet,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Format files canonically, in place (comments are kept).
    Fmt {
        /// The `.sync` files to format; a directory stands for every `.sync`
        /// file under it.
        #[arg(required = true)]
        files: Vec<String>,
        /// Change nothing: print the files that would change, exit 1 if any.
        #[arg(long)]
        check: bool,
    },
    /// Serve the Language Server Protocol over standard input and output
    /// (diagnostics, hover, definitions, formatting, completion: see
    /// docs/editors.md).
    Lsp,
    /// Snapshot-test scenarios: compare what syncc generates with the
    /// snapshots stored beside them (numbers within tolerances).
    #[command(
        after_help = "Exit codes: 0 every artefact matches its snapshot; 1 something failed, is new, is no longer produced, or cannot be read or written; 64 usage error. See docs/testing.md."
    )]
    Test(test::TestArgs),
}

/// Reads a source file: a regular file of at most the parser's size limit.
pub fn read_source(path: &str) -> Result<String, String> {
    read_limited(path, syncc::syntax::MAX_SOURCE_BYTES)
}

/// Reads a regular file of at most `limit` bytes.
pub fn read_limited(path: &str, limit: usize) -> Result<String, String> {
    let metadata = std::fs::metadata(path).map_err(|e| io_reason(&e))?;
    if !metadata.is_file() {
        return Err("not a regular file".to_owned());
    }
    let limit = limit as u64;
    if metadata.len() > limit {
        return Err(format!(
            "the file has {} bytes; the limit is {limit}",
            metadata.len()
        ));
    }
    std::fs::read_to_string(path).map_err(|e| io_reason(&e))
}

/// A lowercase reason for an I/O error.
pub fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_owned(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_owned(),
        std::io::ErrorKind::InvalidData => "the file is not valid UTF-8".to_owned(),
        // The system's message ("No space left on device (os error 28)")
        // without the number, lowercase; a message syncc wrote as it is.
        _ if e.raw_os_error().is_some() => {
            let text = e.to_string();
            let text = text.split(" (os error").next().unwrap_or_default();
            let mut chars = text.chars();
            chars
                .next()
                .map(|first| first.to_lowercase().chain(chars).collect())
                .unwrap_or_default()
        }
        _ => e.to_string(),
    }
}

/// `--trajectories all|none|K`.
fn parse_trajectories(text: &str) -> Result<run::Trajectories, String> {
    match text {
        "all" => Ok(run::Trajectories::Every(1)),
        "none" => Ok(run::Trajectories::None),
        _ => parse_every(text)
            .map(run::Trajectories::Every)
            .map_err(|e| format!("{e} (or `all`, `none`)")),
    }
}

/// `--every K`: a whole number of at least 1.
fn parse_every(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(0) => Err("expected a whole number of at least 1, found 0".to_owned()),
        Ok(k) => Ok(k),
        Err(_) => Err(format!(
            "expected a whole number of at least 1, found `{text}`"
        )),
    }
}

/// Whether the environment allows colour: `NO_COLOR` unset (or empty) and
/// `TERM` not `dumb`.
fn environment_allows_colour() -> bool {
    std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
        && !matches!(std::env::var_os("TERM"), Some(t) if t == "dumb")
}

/// Whether to colour a stream that `is_terminal` or not, by `--color`.
fn colour(choice: Color, is_terminal: bool) -> bool {
    match choice {
        Color::Always => true,
        Color::Never => false,
        Color::Auto => is_terminal && environment_allows_colour(),
    }
}

/// `--color` as written on a command line that clap refused.
fn colour_flag() -> Color {
    let args: Vec<String> = std::env::args().collect();
    let value = args.iter().enumerate().find_map(|(i, a)| {
        a.strip_prefix("--color=")
            .map(str::to_owned)
            .or_else(|| (a == "--color").then(|| args.get(i + 1).cloned().unwrap_or_default()))
    });
    match value.as_deref() {
        Some("always") => Color::Always,
        Some("never") => Color::Never,
        _ => Color::Auto,
    }
}

/// Prints clap's message: help and version on stdout (exit 0), a usage
/// error on stderr (exit [`EXIT_USAGE`]).
fn usage(error: &clap::Error) -> u8 {
    let on_stderr = error.use_stderr();
    let is_terminal = if on_stderr {
        std::io::stderr().is_terminal()
    } else {
        std::io::stdout().is_terminal()
    };
    let rendered = error.render();
    let text = if colour(colour_flag(), is_terminal) {
        rendered.ansi().to_string()
    } else {
        rendered.to_string()
    };
    if on_stderr {
        eprint(&text);
        EXIT_USAGE
    } else {
        stdout::finish(&text, 0, RenderOptions::default())
    }
}

/// The entry point.
pub fn main() -> ExitCode {
    panic::install();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return ExitCode::from(usage(&e)),
    };
    loader::set_root(cli.root.clone());
    let color = colour(cli.color, std::io::stderr().is_terminal());
    let width = std::env::var("COLUMNS")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(100);
    let options = RenderOptions { width, color };
    // `run` uses the thread pool from its model checks on: this thread,
    // idle while the job runs, starts it beside the load and the check.
    let warm_pool = matches!(cli.command, Command::Run { .. });
    ExitCode::from(guarded(
        move || dispatch(cli.command, options),
        options,
        warm_pool,
    ))
}

/// Runs `job` on a thread with [`WORKER_STACK`] — or on this thread where
/// none can be had (a tight address-space limit) — and turns a panic into
/// `sync::cli::internal`, exit [`EXIT_INTERNAL`]. With `warm_pool`, this
/// thread starts rayon's global pool while the job begins.
fn guarded<F: FnOnce() -> u8 + Send + 'static>(
    job: F,
    options: RenderOptions,
    warm_pool: bool,
) -> u8 {
    let slot = std::sync::Arc::new(std::sync::Mutex::new(Some(job)));
    let for_worker = std::sync::Arc::clone(&slot);
    let worker = std::thread::Builder::new()
        .name("syncc".to_owned())
        .stack_size(WORKER_STACK)
        .spawn(move || take(&for_worker).map(|job| job()));
    if warm_pool && worker.is_ok() {
        // The global pool starts on first use; the count is not needed.
        let _ = rayon::current_num_threads();
    }
    match worker {
        Ok(handle) => match handle.join() {
            Ok(Some(code)) => code,
            Ok(None) | Err(_) => panic::report(options),
        },
        Err(_) => match take(&slot) {
            Some(job) => std::panic::catch_unwind(std::panic::AssertUnwindSafe(job))
                .unwrap_or_else(|_| panic::report(options)),
            None => panic::report(options),
        },
    }
}

/// Takes the job out of its slot (once).
fn take<F>(slot: &std::sync::Mutex<Option<F>>) -> Option<F> {
    slot.lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
        .take()
}

fn dispatch(command: Command, options: RenderOptions) -> u8 {
    match command {
        Command::Check {
            files,
            deny_warnings,
            format,
        } => files
            .iter()
            .map(|file| check_only(file, deny_warnings, format, options))
            .max()
            .unwrap_or(0),
        Command::Vertices {
            file,
            robot,
            format,
            vertex_limit,
        } => {
            let polytope = PolytopeOptions {
                vertex_limit,
                ..PolytopeOptions::default()
            };
            with_prepared(&file, options, &polytope, |prepared, report| {
                output::vertices(prepared, robot.as_deref(), format, report)
            })
        }
        Command::Lmi {
            file,
            robot,
            format,
            output,
        } => with_prepared(
            &file,
            options,
            &PolytopeOptions::default(),
            |prepared, report| {
                let request = output::LmiRequest {
                    robot: robot.as_deref(),
                    format,
                    output: output.as_deref(),
                    inputs: &inputs(report.sources),
                };
                output::lmi(prepared, &request, report)
            },
        ),
        Command::Solve {
            file,
            format,
            verbose,
        } => with_prepared(
            &file,
            options,
            &PolytopeOptions::default(),
            |prepared, report| {
                let solutions = pipeline::solve(prepared);
                print_verdicts(prepared, &solutions, report);
                let format = match (format, verbose) {
                    (Format::Text, false) => output::SolveFormat::Summary(prepared),
                    (Format::Text, true) => output::SolveFormat::Verbose,
                    (Format::Json, _) => output::SolveFormat::Json,
                };
                let problems = pipeline::problem_classes(prepared);
                output::solutions(&solutions, &problems, format, report)
            },
        ),
        Command::Simulate {
            file,
            format,
            csv,
            plot,
            every,
            quiet,
        } => with_prepared(
            &file,
            options,
            &PolytopeOptions::default(),
            |prepared, report| {
                let request = output::SimulateRequest {
                    format,
                    csv: csv.as_deref(),
                    plot: plot.as_deref(),
                    every,
                    quiet,
                    inputs: &inputs(report.sources),
                };
                let verdicts =
                    |solutions: &[SolveResult]| print_verdicts(prepared, solutions, report);
                output::simulate(prepared, &request, report, &verdicts)
            },
        ),
        Command::Run {
            file,
            output,
            trajectories,
            quiet,
            open,
        } => with_prepared_timed(
            &file,
            options,
            &PolytopeOptions::default(),
            |prepared, report, front| {
                let verdicts =
                    |solutions: &[SolveResult]| print_verdicts(prepared, solutions, report);
                let request = run::RunRequest {
                    file: &file,
                    output: output.as_deref(),
                    trajectories,
                    quiet,
                    open,
                    front,
                };
                run::run(prepared, &request, report, &verdicts)
            },
        ),
        Command::Dynamics {
            file,
            robot,
            q,
            dq,
            params,
            format,
        } => dynamics::run(
            &dynamics::Request {
                file: &file,
                robot: &robot,
                q: &q,
                dq: dq.as_deref(),
                params,
                format,
            },
            options,
        ),
        Command::Sweep {
            file,
            output,
            shard,
            quiet,
            emit,
            partition,
            time,
            cpus,
            shards,
        } => {
            let (sources, checked) = match load_checked(&file, options) {
                Ok(loaded) => loaded,
                Err(code) => return code,
            };
            let report = report(&sources, &file, options);
            let Some(scenario) = checked.scenario else {
                return report.fail(&CliError::NoScenario { path: file.clone() });
            };
            if emit == Some(Emit::Slurm) {
                let request = campaign::SlurmRequest {
                    file: &file,
                    output: output.as_deref(),
                    partition: partition.as_deref(),
                    time: time.as_deref(),
                    cpus,
                    shards,
                };
                return campaign::emit_slurm(&scenario, &request, &report);
            }
            let root_text = sources
                .files()
                .next()
                .map(|(_, f)| f.text.clone())
                .unwrap_or_default();
            let identity = campaign::identity(&scenario, &sources);
            let request = campaign::SweepRequest {
                output: output.as_deref(),
                shard: shard.as_deref(),
                quiet,
            };
            campaign::sweep(&scenario, &root_text, identity, &request, &report)
        }
        Command::Merge { dirs, output } => campaign::merge(&dirs, &output, options),
        Command::Test(args) => test::run(args, options),
        Command::Fmt { files, check } => {
            let (files, status) = fmt_targets(&files, options);
            files
                .iter()
                .map(|file| fmt_file(file, check, options))
                .fold(status, u8::max)
        }
        Command::Lsp => lsp::serve(),
    }
}

/// The files `syncc fmt` formats: each argument that is not a directory, and
/// every `.sync` file under each argument that is (recursively, in sorted
/// order; hidden entries are skipped and symbolic links to directories are
/// not followed). The status is [`EXIT_INPUT`] when a directory could not be
/// read (the error is printed), 0 otherwise.
fn fmt_targets(paths: &[String], options: RenderOptions) -> (Vec<String>, u8) {
    fn walk(dir: &std::path::Path, files: &mut Vec<String>, options: RenderOptions) -> u8 {
        let unreadable = |e: &std::io::Error| {
            let path = dir.display().to_string();
            report(&SourceMap::new(), &path, options).fail(&CliError::Unreadable {
                path: path.clone(),
                reason: io_reason(e),
            })
        };
        let mut entries = Vec::new();
        match std::fs::read_dir(dir) {
            Ok(listing) => {
                for entry in listing {
                    match entry {
                        Ok(entry) => entries.push(entry),
                        Err(e) => return unreadable(&e),
                    }
                }
            }
            Err(e) => return unreadable(&e),
        }
        entries.sort_by_key(std::fs::DirEntry::file_name);
        let mut status = 0;
        for entry in entries {
            let path = entry.path();
            if entry.file_name().to_string_lossy().starts_with('.') {
                continue;
            }
            match entry.file_type() {
                Ok(kind) if kind.is_dir() => status = status.max(walk(&path, files, options)),
                Ok(_) if path.extension().is_some_and(|x| x == "sync") => {
                    files.push(path.to_string_lossy().into_owned())
                }
                Ok(_) => {}
                Err(e) => status = status.max(unreadable(&e)),
            }
        }
        status
    }
    let mut files = Vec::new();
    let mut status = 0;
    for path in paths {
        if std::path::Path::new(path).is_dir() {
            status = status.max(walk(std::path::Path::new(path), &mut files, options));
        } else {
            files.push(path.clone());
        }
    }
    (files, status)
}

/// Formats one file (in place, or only reports it with `check`).
fn fmt_file(path: &str, check: bool, options: RenderOptions) -> u8 {
    let mut sources = SourceMap::new();
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            return report(&sources, path, options).fail(&CliError::Unreadable {
                path: path.to_owned(),
                reason: io_reason(&e),
            })
        }
    };
    match syncc::format::format_source(&text) {
        Ok(formatted) if formatted == text => 0,
        Ok(_) if check => stdout::finish(&format!("{path}\n"), EXIT_INPUT, options),
        Ok(formatted) => {
            let path = std::path::Path::new(path);
            match rewrite::rewrite(path, text.as_bytes(), formatted.as_bytes()) {
                Ok(()) => 0,
                Err(e) => report(&sources, &path.display().to_string(), options).fail(&e),
            }
        }
        Err(error) => {
            sources.add(path, text, syncc::source::Origin::User);
            report(&sources, path, options).print([&FrontendError::from(error)]);
            EXIT_INPUT
        }
    }
}

/// The user files a run reads (the scenario and its imports).
fn inputs(sources: &SourceMap) -> Vec<String> {
    sources
        .files()
        .filter(|(_, f)| matches!(f.origin, syncc::source::Origin::User))
        .map(|(_, f)| f.name.clone())
        .collect()
}

/// Reads and checks a file, printing diagnostics; `None` on input errors.
fn load_checked(path: &str, options: RenderOptions) -> Result<(SourceMap, Checked), u8> {
    let text = match read_source(path) {
        Ok(t) => t,
        Err(reason) => {
            let error = CliError::Unreadable {
                path: path.to_owned(),
                reason,
            };
            return Err(report(&SourceMap::new(), path, options).fail(&error));
        }
    };
    let loader = match loader::FileLoader::for_root_file(path) {
        Ok(loader) => loader,
        Err(message) => {
            let error = CliError::Root { message };
            return Err(report(&SourceMap::new(), path, options).fail(&error));
        }
    };
    let panics = panic::count();
    let (sources, result) = check::check_text(path, &text, &loader);
    // Nothing in the front end panics on purpose: a panic there (caught by
    // its thread) is a bug, not an input error.
    if panic::count() > panics {
        return Err(panic::report(options));
    }
    match result {
        Ok(checked) => {
            report(&sources, path, options).print(&checked.warnings);
            Ok((sources, checked))
        }
        Err(problems) => {
            report(&sources, path, options).print(&problems);
            Err(EXIT_INPUT)
        }
    }
}

/// `syncc check`: the front end, then the model checks of the scenario
/// (everything but building and solving the LMIs), so that a file that
/// checks is one `solve` accepts; the summary as text or JSON.
fn check_only(path: &str, deny_warnings: bool, format: Format, options: RenderOptions) -> u8 {
    let (sources, checked) = match load_checked(path, options) {
        Ok(loaded) => loaded,
        Err(code) => return code,
    };
    let mut warnings = checked.warnings.len();
    if let Some(scenario) = &checked.scenario {
        let report = report(&sources, path, options);
        match pipeline::check_models(scenario, &PolytopeOptions::default()) {
            Ok(models) => {
                report.print(&models.warnings);
                warnings += models.warnings.len();
            }
            Err(problems) => {
                report.print(&problems);
                return EXIT_INPUT;
            }
        }
    }
    let code = if deny_warnings && warnings > 0 {
        EXIT_INPUT
    } else {
        0
    };
    let text = match format {
        Format::Text => check::summary(&checked, path, warnings),
        Format::Json => {
            let json = check::summary::json(&checked, path, warnings);
            serde_json::to_string(&json).unwrap_or_else(|_| "null".to_owned()) + "\n"
        }
    };
    stdout::finish(&text, code, options)
}

/// Checks `path`, builds every robot's models and vertex sets, and hands
/// the result to `then`; model-stage problems are printed as diagnostics.
fn with_prepared(
    path: &str,
    options: RenderOptions,
    polytope: &PolytopeOptions,
    then: impl FnOnce(&Prepared, &Report) -> u8,
) -> u8 {
    with_prepared_timed(path, options, polytope, |prepared, report, _| {
        then(prepared, report)
    })
}

/// [`with_prepared`], handing `then` the wall-clock time of the front end
/// (load and check) and of the model stage (`pipeline::prepare`), for
/// `timings.txt`.
fn with_prepared_timed(
    path: &str,
    options: RenderOptions,
    polytope: &PolytopeOptions,
    then: impl FnOnce(&Prepared, &Report, run::FrontTimings) -> u8,
) -> u8 {
    let started = std::time::Instant::now();
    let (sources, checked) = match load_checked(path, options) {
        Ok(loaded) => loaded,
        Err(code) => return code,
    };
    let check = started.elapsed();
    let report = report(&sources, path, options);
    let Some(scenario) = checked.scenario else {
        return report.fail(&CliError::NoScenario {
            path: path.to_owned(),
        });
    };
    let started = std::time::Instant::now();
    let prepared = pipeline::prepare(scenario, polytope);
    let front = run::FrontTimings {
        check,
        models: started.elapsed(),
    };
    match prepared {
        Ok(prepared) => {
            report.print(&prepared.warnings);
            let code = then(&prepared, &report, front);
            leave_to_exit(prepared);
            code
        }
        Err(problems) => {
            report.print(&problems);
            EXIT_INPUT
        }
    }
}

/// Ends the life of a finished command's in-memory results without freeing
/// them: the process exits right after the command and the operating
/// system takes its memory back at once, where freeing a large network's
/// programs and vertex sets allocation by allocation costs about 0.1 s of
/// one core at 1,000 arms (perf of `syncc run tests/scenarios/ring-1000.sync`:
/// the run's last tenth of a second was `free`). Only plain data goes here,
/// never a file, a staged folder or anything whose drop does something.
fn leave_to_exit<T>(results: T) {
    std::mem::forget(results);
}

/// Diagnostics of the run on `path` that read `sources`.
fn report<'a>(sources: &'a SourceMap, path: &'a str, options: RenderOptions) -> Report<'a> {
    Report {
        sources,
        subject: path,
        options,
    }
}

/// Prints, as diagnostics pointing at the scenario, why robots' LMIs are
/// violated or infeasible.
fn print_verdicts(prepared: &Prepared, solutions: &[SolveResult], report: &Report) {
    report.print(&pipeline::verdicts(prepared, solutions));
}

#[cfg(test)]
mod tests;

//! `syncc run`: the whole pipeline, written as one report folder.
//!
//! The target is checked before any work ([`super::target`]: a folder that
//! is not empty and not a syncc report is refused); every file is written
//! into a staging folder beside it — the trajectory CSV streamed there as
//! the simulation runs — and only a complete folder replaces the previous
//! report, atomically. A failing or killed run never leaves a partial
//! report and never damages a previous good one. Timings go to
//! `timings.txt`, the one file that differs between runs of the same input.

use super::error::CliError;
use super::output::{self, Figures};
use super::stdout;
use super::target::{Completions, FolderKind, FolderStaging, StagedWriter, Target};
use super::{Report, EXIT_LMI, EXIT_SIMULATION};
use std::fmt::Write as _;
use std::thread::ScopedJoinHandle;
use std::time::{Duration, Instant};
use syncc::lmi;
use syncc::pipeline::{self, Prepared, SolveResult};
use syncc::report;

/// The schema of `report.json`, also the first line of the report's marker.
pub const REPORT_SCHEMA: &str = report::SCHEMA;

/// Every how many samples `trajectories.csv` and the figure keep one, by
/// default, for up to [`report::LARGE_FLEET`] robots; above, the default
/// decimation grows with the network: every `TRAJECTORY_EVERY *
/// ceil(robots / LARGE_FLEET)`-th sample, so that `trajectories.csv` stays
/// about the size of a 50-robot one.
const TRAJECTORY_EVERY: usize = 10;

/// What `syncc run --trajectories` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trajectories {
    /// Every k-th sample (`all` is 1).
    Every(usize),
    /// No `trajectories.csv`.
    None,
}

/// What `syncc run` is asked to do.
pub struct RunRequest<'a> {
    /// The scenario file as the user named it.
    pub file: &'a str,
    /// The report folder (default `out/<scenario>/`).
    pub output: Option<&'a str>,
    /// `--trajectories`, or the default.
    pub trajectories: Option<Trajectories>,
    /// No progress bar.
    pub quiet: bool,
    /// Open `report.html` in the desktop's browser afterwards.
    pub open: bool,
    /// How long the stages before this one took.
    pub front: FrontTimings,
}

/// The wall-clock time of the stages before `run` proper, for
/// `timings.txt`.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrontTimings {
    /// Loading and checking the scenario.
    pub check: std::time::Duration,
    /// The model stage: lowering, model checks, vertex sets, LMI inputs.
    pub models: std::time::Duration,
}

/// The decimation of the trajectories and the figure, and whether
/// `trajectories.csv` is written, for `robots` robots.
fn trajectory_plan(requested: Option<Trajectories>, robots: usize) -> (usize, bool) {
    let default = TRAJECTORY_EVERY * robots.div_ceil(report::LARGE_FLEET).max(1);
    match requested {
        Some(Trajectories::Every(k)) => (k.max(1), true),
        Some(Trajectories::None) => (default, false),
        None => (default, true),
    }
}

/// The LMI solve ([`pipeline::solve_lmis`]) and its wall-clock time.
type TimedSolve = (Vec<SolveResult>, Duration);

/// How [`run`] goes about a scenario, decided before any work.
#[derive(Clone, Copy)]
struct Plan {
    /// Every how many samples the CSV and the figure keep one.
    every: usize,
    /// Whether `trajectories.csv` is written.
    write_csv: bool,
    /// A summarised report (more than [`report::LARGE_FLEET`] robots).
    summarised: bool,
    /// The two loops run side by side, the tracking-only one beside the
    /// solve.
    beside: bool,
}

/// Runs everything and writes the report; returns the exit code.
pub fn run(
    prepared: &Prepared,
    request: &RunRequest<'_>,
    report: &Report,
    verdicts: &dyn Fn(&[SolveResult]),
) -> u8 {
    let (every, write_csv) = trajectory_plan(request.trajectories, prepared.scenario.robots.len());
    // Up to report::LARGE_FLEET robots, the LMI files (lmi.txt, lmi.json,
    // the SDPA files) depend on the programs alone: a second thread renders
    // and writes them while the simulation runs. Its loops then run side by
    // side when the CSV allows (output::loops_side_by_side): the
    // tracking-only loop, which needs no gains, starts beside the solve.
    let summarised = prepared.scenario.robots.len() > report::LARGE_FLEET;
    let plan = Plan {
        every,
        write_csv,
        summarised,
        beside: !summarised && output::loops_side_by_side(prepared, every, write_csv),
    };
    std::thread::scope(|scope| {
        // With the loops side by side, the solve, the longest stage before
        // the synchronised loop, starts at once on its own thread, beside
        // the staging of the report folder and the compile of the loops; it
        // prints nothing: its errors and verdicts are printed when it is
        // joined, after the staging's.
        let solving = plan.beside.then(|| {
            scope.spawn(|| {
                let started = Instant::now();
                let solutions = pipeline::solve_lmis(prepared);
                (solutions, started.elapsed())
            })
        });
        run_staged(prepared, request, report, verdicts, plan, solving)
    })
}

/// [`run`] by `plan`, once the solve is started (`solving`, when the loops
/// run side by side) or not (`None`: it runs when the gains are needed).
fn run_staged(
    prepared: &Prepared,
    request: &RunRequest<'_>,
    report: &Report,
    verdicts: &dyn Fn(&[SolveResult]),
    plan: Plan,
    solving: Option<ScopedJoinHandle<'_, TimedSolve>>,
) -> u8 {
    let (file, output, quiet) = (request.file, request.output, request.quiet);
    let Plan {
        every,
        write_csv,
        summarised,
        beside,
    } = plan;
    let name = &prepared.scenario.name;
    let shown = output.map_or_else(|| format!("out/{name}"), str::to_owned);
    let target = match Target::folder(&shown, FolderKind::Report) {
        Ok(t) => t,
        Err(e) => return report.fail(&e),
    };
    let mut timings = vec![
        ("check", request.front.check),
        ("model checks", request.front.models),
    ];

    let mut staging = match target.stage_folder() {
        Ok(s) => s,
        Err(e) => return report.fail(&e),
    };
    let mut csv = if write_csv {
        match staging.create("trajectories.csv") {
            Ok(f) => Some(f),
            Err(e) => return report.fail(&e),
        }
    } else {
        None
    };
    // The solve (joined when it was started, else run here), timed, and
    // with `sample_here` the conservatism figure; then the verdicts. An LMI
    // error is printed and is the exit code.
    let solving = std::cell::Cell::new(solving);
    let solve_stage = |timings: &mut Vec<(&str, Duration)>, sample_here: bool| {
        let (mut solutions, elapsed) = match solving.take() {
            Some(handle) => handle
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p)),
            None => {
                let started = Instant::now();
                (pipeline::solve_lmis(prepared), started.elapsed())
            }
        };
        timings.push(("solve and certify", elapsed));
        if sample_here {
            let started = Instant::now();
            pipeline::sample_conservatism(prepared, &mut solutions);
            timings.push(("conservatism sampling", started.elapsed()));
        }
        if let Some(Err(e)) = solutions.iter().find(|s| s.is_err()) {
            report.print([e]);
            return Err(EXIT_LMI);
        }
        verdicts(&solutions);
        Ok(solutions)
    };
    // The LMI files rendered and written into the staged folder, timed;
    // then, on the same thread, with `sample` the conservatism figure (the
    // report's alone: the loops need only the gains), and the pages
    // prepared ([`Pages`]).
    let beside_simulation = |staged: &mut FolderStaging,
                             programs: &[&lmi::LmiProgram],
                             solutions: &[SolveResult],
                             sample: bool| {
        let rendering = Instant::now();
        let files: Vec<(String, Vec<u8>)> = report::program_files(programs)
            .into_iter()
            .map(|f| (f.name, f.contents))
            .collect();
        // Their fsyncs go on beside the rest; they are waited for before
        // the swap.
        let written = (staged.write_beside(&files, Vec::new()), rendering.elapsed());
        let sampled = sample.then(|| {
            let started = Instant::now();
            let mut sampled = solutions.to_vec();
            pipeline::sample_conservatism(prepared, &mut sampled);
            (sampled, started.elapsed())
        });
        let reported = sampled.as_ref().map_or(solutions, |(s, _)| s.as_slice());
        let pages = Pages::prepare(
            staged, prepared, request, report, reported, every, write_csv,
        );
        (written, pages, sampled.map(|(_, elapsed)| elapsed))
    };
    let solved = std::sync::OnceLock::new();
    let (simulated, early) = if beside {
        let staged = &mut staging;
        let beside = std::thread::scope(|scope| {
            let simulated = output::run_simulation_beside(
                prepared,
                every,
                csv.as_mut().map(|f| f as &mut (dyn std::io::Write + Send)),
                quiet,
                || {
                    let solutions = solved.get_or_init(|| solve_stage(&mut timings, false));
                    let solutions = solutions.as_ref().map_err(|code| *code)?;
                    let programs = programs_of(solutions);
                    let early =
                        scope.spawn(move || beside_simulation(staged, &programs, solutions, true));
                    let gains = pipeline::gains_or_zero(prepared, solutions);
                    Ok((gains, (early, Instant::now())))
                },
            );
            // A panic of that thread is the process's internal error, as it
            // would be on this thread.
            simulated.map(|(simulated, (early, started))| {
                let early = early
                    .join()
                    .unwrap_or_else(|p| std::panic::resume_unwind(p));
                (simulated, early, started)
            })
        });
        match beside {
            Ok((simulated, (written, pages, sampled_in), started)) => {
                // From the gains on (the tracking-only loop began beside the
                // solve).
                timings.push(("simulate", started.elapsed()));
                // on the thread beside, inside the simulation's wall time
                if let Some(sampled_in) = sampled_in {
                    timings.push(("conservatism sampling", sampled_in));
                }
                (simulated, Some((written, pages)))
            }
            Err(code) => return code,
        }
    } else {
        let solutions = match solved.get_or_init(|| solve_stage(&mut timings, true)) {
            Ok(s) => s,
            Err(code) => return *code,
        };
        let programs = programs_of(solutions);
        // A robot whose LMIs gave no gains (infeasible, solver failure) is
        // simulated without the synchronising term (Ks = 0) and flagged in
        // every output; the run still exits with EXIT_LMI.
        let gains = pipeline::gains_or_zero(prepared, solutions);
        let started = Instant::now();
        let (staged, programs_ref) = (&mut staging, &programs);
        let (simulated, early) = std::thread::scope(|scope| {
            let early = (!summarised).then(|| {
                scope.spawn(move || beside_simulation(staged, programs_ref, solutions, false))
            });
            let simulated = output::run_simulation(
                prepared,
                &gains,
                every,
                csv.as_mut().map(|f| f as &mut (dyn std::io::Write + Send)),
                true,
                quiet,
            );
            // A panic of the renderer is the process's internal error, as it
            // would be on this thread.
            let early = early.map(|h| {
                // sampled with the solve on this path
                let (written, pages, _) = h.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
                (written, pages)
            });
            (simulated, early)
        });
        timings.push(("simulate", started.elapsed()));
        (simulated, early)
    };
    let Some(Ok(solutions)) = solved.get() else {
        return report.fail(&super::error::CliError::Internal {
            message: "the solve did not run".to_owned(),
        });
    };
    let (comparison, figures) = match simulated {
        Ok((c, figures)) => (c, figures),
        Err(error) => {
            if let Some(failure) = csv.as_ref().and_then(|f| f.failure()) {
                return report.fail(&failure);
            }
            report.print([&error]);
            return EXIT_SIMULATION;
        }
    };
    // The figure cannot be drawn: a simulation error, as the simulation's
    // own (the CSV's write error first).
    let csv_failure = csv.as_ref().and_then(StagedWriter::failure);
    let figure_failed = |error: &pipeline::PipelineError| match &csv_failure {
        Some(failure) => report.fail(failure),
        None => {
            report.print([error]);
            EXIT_SIMULATION
        }
    };
    let run_report = match early {
        Some(((lmi_written, elapsed), pages)) => {
            // on its own thread, inside the simulation's wall time above
            timings.push(("lmi files (beside)", elapsed));
            let (run_report, svg, written) =
                pages.write(comparison, figures.as_ref(), csv, &mut timings);
            if let Err(error) = svg {
                return figure_failed(&error);
            }
            if let Err(e) = lmi_written.and_then(Completions::wait) {
                return report.fail(&e);
            }
            if let Err(e) = written {
                return report.fail(&e);
            }
            run_report
        }
        None => {
            let svg = match figures.as_ref().map(Figures::svg).transpose() {
                Ok(svg) => svg.unwrap_or_default(),
                Err(error) => return figure_failed(&error),
            };
            let started = Instant::now();
            let mut run_report = report::Report::new(prepared, file, solutions, comparison, every);
            run_report.trajectories_written = write_csv;
            run_report.explain(&pipeline::verdicts(prepared, solutions), report.sources);
            let runs: Vec<&syncc::simulate::Trajectory> =
                figures.iter().flat_map(|f| &f.runs).collect();
            let rendered = report::text_files(&run_report, &programs_of(solutions), &runs);
            let mut files: Vec<(String, Vec<u8>)> =
                rendered.into_iter().map(|f| (f.name, f.contents)).collect();
            files.push(("sync-error.svg".to_owned(), svg.into_bytes()));
            timings.push(("report render", started.elapsed()));
            files.push((
                "timings.txt".to_owned(),
                timings_text(&timings).into_bytes(),
            ));
            staging.set_schema(report::SUMMARISED_SCHEMA);
            // The CSV is completed (flushed, fsynced) with the other files.
            if let Err(e) = staging.write_all(&files, csv.into_iter().collect()) {
                return report.fail(&e);
            }
            run_report
        }
    };
    if let Err(e) = staging.commit() {
        return report.fail(&e);
    }
    let certified = run_report.certified;
    let mut summary = format!(
        "scenario `{name}`: {} robots, {}\n",
        prepared.scenario.robots.len(),
        if certified {
            "LMIs certified"
        } else {
            "LMIs NOT certified"
        }
    );
    for robot in &run_report.simulated_without_gains {
        let _ = writeln!(
            summary,
            "  {robot}: no certified gains, simulated with Ks = 0 (tracking only)"
        );
    }
    if run_report.summarised() {
        pairs_summary(&mut summary, &run_report);
    } else {
        for pair in &run_report.simulation.pairs {
            pair_line(&mut summary, pair);
        }
    }
    let _ = writeln!(
        summary,
        "report written to {}/ (report.html, report.md, report.json, lmi.*, {}sync-error.svg{})",
        target.shown().trim_end_matches('/'),
        if run_report.summarised() {
            "lmi/, disagreement.svg, "
        } else {
            "*.dat-s, "
        },
        if write_csv { ", trajectories.csv" } else { "" }
    );
    if request.open {
        let page = std::path::Path::new(target.shown()).join("report.html");
        if let Err(why) = open_in_browser(&page) {
            let _ = writeln!(
                summary,
                "could not open {} ({why}): open it in a browser yourself",
                page.display()
            );
        }
    }
    let code = stdout::finish(
        &summary,
        if certified { 0 } else { EXIT_LMI },
        report.options,
    );
    super::leave_to_exit(run_report);
    super::leave_to_exit(solved);
    code
}

/// The pages of a report of up to [`report::LARGE_FLEET`] robots, prepared
/// on the thread beside the simulation once the LMI files are written: the
/// report but its simulation, `report.json` but the simulation's part, and
/// the files, created in the staging folder, that the simulation's end
/// fills ([`Pages::write`]).
struct Pages {
    report: report::Report<()>,
    json: Option<report::JsonFrame>,
    files: Result<PageFiles, CliError>,
}

/// The files [`Pages::write`] fills, created empty beforehand.
struct PageFiles {
    markdown: StagedWriter,
    html: StagedWriter,
    json: StagedWriter,
    svg: StagedWriter,
    timings: StagedWriter,
}

impl Pages {
    /// The report of the run but its simulation, its `report.json` frame,
    /// and the page files created in `staged`.
    fn prepare(
        staged: &mut FolderStaging,
        prepared: &Prepared,
        request: &RunRequest<'_>,
        report: &Report,
        solutions: &[SolveResult],
        every: usize,
        write_csv: bool,
    ) -> Pages {
        let mut draft = report::Report::new(prepared, request.file, solutions, (), every);
        draft.trajectories_written = write_csv;
        draft.explain(&pipeline::verdicts(prepared, solutions), report.sources);
        // Every file of the folder is created now: the marker is written
        // beside the simulation too.
        let files = (|| {
            let files = PageFiles {
                markdown: staged.create("report.md")?,
                html: staged.create("report.html")?,
                json: staged.create("report.json")?,
                svg: staged.create("sync-error.svg")?,
                timings: staged.create("timings.txt")?,
            };
            staged.seal()?;
            Ok(files)
        })();
        Pages {
            json: draft.json_frame(),
            report: draft,
            files,
        }
    }

    /// Renders the pages once the simulation is done and writes each file
    /// as soon as it is rendered: `report.html` and `report.md` on one core
    /// beside `sync-error.svg` and `report.json` (its frame completed) on
    /// the other (about 8.6 M and 9.8 M instructions on the paper), each file written and `fsync`ed on a thread of its own
    /// so that the disk's waits overlap the rendering, the streamed CSV's
    /// `fsync` from the start, `timings.txt` (with `report render`) last.
    /// Returns the whole report, the figure's outcome (an error is the
    /// simulation's) and the files' (the first error in the order CSV,
    /// `report.md`, `report.html`, `report.json`, `sync-error.svg`,
    /// `timings.txt`; the error of creating the files before them).
    fn write(
        self,
        comparison: syncc::simulate::Comparison,
        figures: Option<&Figures>,
        csv: Option<StagedWriter>,
        timings: &mut Vec<(&str, std::time::Duration)>,
    ) -> (
        report::Report,
        Result<(), pipeline::PipelineError>,
        Result<(), CliError>,
    ) {
        let Pages {
            report: draft,
            json: frame,
            files,
        } = self;
        let (files, created) = match files {
            Ok(f) => (Some(f), Ok(())),
            Err(e) => (None, Err(e)),
        };
        let [markdown, html, json, svg, timings_file] = match files {
            Some(f) => [f.markdown, f.html, f.json, f.svg, f.timings].map(Some),
            None => [None, None, None, None, None],
        };
        let runs: Vec<&syncc::simulate::Trajectory> =
            figures.iter().flat_map(|f| &f.runs).collect();
        // Writes a rendered file and completes it on a thread of its own.
        let write = |file: Option<StagedWriter>, contents: String| {
            file.map(|file| file.write_beside(contents.into_bytes()))
        };
        let csv = csv.map(|csv| csv.write_beside(Vec::new()));
        let started = Instant::now();
        let run_report = draft.with_simulation(comparison);
        let ((html, markdown), (drawn, (svg, json))) = rayon::join(
            || {
                let html = write(html, report::html(&run_report, &runs));
                (html, write(markdown, report::markdown(&run_report)))
            },
            || {
                let drawn = figures.map(Figures::svg).transpose();
                let (drawn, svg) = match drawn {
                    Ok(drawn) => (Ok(()), write(svg, drawn.unwrap_or_default())),
                    Err(e) => (Err(e), None),
                };
                let text = match frame {
                    Some(frame) => frame.complete(&run_report.simulation),
                    None => run_report.to_json(),
                };
                (drawn, (svg, write(json, text)))
            },
        );
        timings.push(("report render", started.elapsed()));
        let timings_file = write(timings_file, timings_text(timings));
        let written = [csv, markdown, html, json, svg, timings_file]
            .into_iter()
            .flatten()
            .map(Completions::wait)
            .fold(created, Result::and);
        (run_report, drawn, written)
    }
}

/// The programs of the robots whose LMIs were built, in robot order.
fn programs_of(solutions: &[SolveResult]) -> Vec<&lmi::LmiProgram> {
    solutions.iter().flatten().map(|s| &s.program).collect()
}

/// One pair's line of the summary: both MSEs and the change.
fn pair_line(summary: &mut String, pair: &syncc::simulate::PairComparison) {
    let change = pair
        .improvement
        .map_or_else(|| "n/a".to_owned(), |i| format!("{:+.2} %", -100.0 * i));
    let _ = writeln!(
        summary,
        "  {}-{}  MSE tracking-only {:.4}  synchronised {:.4}  ({change})",
        pair.a, pair.b, pair.mse_tracking_only, pair.mse_sync
    );
}

/// The pairs in the summary of a summarised report (more than
/// [`report::LARGE_FLEET`] robots), as report.md condenses them: the
/// counts, the quantiles of the MSE changes, the network disagreement, the
/// pairs with the highest synchronised MSE and the first pairs made worse.
fn pairs_summary(summary: &mut String, run_report: &report::Report) {
    const SHOWN: usize = 10;
    let sim = &run_report.simulation;
    let net = &sim.network;
    let _ = writeln!(
        summary,
        "  {} pairs ({}): the synchronising controller lowers the MSE of {} and raises it for {}",
        net.pair_count, net.pairs, net.improved, net.worse
    );
    if let Some([min, p10, median, p90, max]) = report::fleet::change_quantiles(&sim.pairs) {
        let _ = writeln!(
            summary,
            "  MSE change: min {min:+.2} %, 10th percentile {p10:+.2} %, median {median:+.2} %, \
             90th percentile {p90:+.2} %, max {max:+.2} %"
        );
    }
    let _ = writeln!(
        summary,
        "  network disagreement, mean over time: tracking-only {:.4}, synchronised {:.4} ((rad/s)^2)",
        sim.tracking_only.network.mean_disagreement, sim.synchronised.network.mean_disagreement
    );
    let _ = writeln!(summary, "  highest synchronised MSE:");
    for pair in report::fleet::worst_pairs(&sim.pairs) {
        pair_line(summary, pair);
    }
    let worse = report::fleet::worse_pairs(&sim.pairs);
    if !worse.is_empty() {
        let _ = writeln!(summary, "  made worse, largest increase first:");
        for pair in worse.iter().take(SHOWN) {
            pair_line(summary, pair);
        }
        if worse.len() > SHOWN {
            let _ = writeln!(
                summary,
                "  ... and {} more pairs made worse (report.md)",
                worse.len() - SHOWN
            );
        }
    }
}

/// `timings.txt`: each stage's wall-clock time, and the Clarabel runs of
/// this process per stage (each distinct LMI problem is solved once).
fn timings_text(timings: &[(&str, std::time::Duration)]) -> String {
    let mut text = String::from(
        "# Wall-clock timings of this run (the only file that differs between runs)\n",
    );
    for (stage, elapsed) in timings {
        let _ = writeln!(text, "{stage:<20} {:>10.3} ms", elapsed.as_secs_f64() * 1e3);
    }
    let [stage1, stage2] = lmi::clarabel_runs();
    let _ = writeln!(
        text,
        "# Clarabel runs: stage 1: {stage1}, stage 2: {stage2}"
    );
    text
}

/// The environment variable naming the program `syncc run --open` hands
/// the page to instead of the desktop's opener (docs/report-format.md).
const OPENER_VARIABLE: &str = "SYNCC_OPENER";

/// Hands `page` to the desktop's opener (`$SYNCC_OPENER` when set, else
/// `xdg-open`, `open` on macOS, `start` on Windows) without waiting for the
/// browser.
fn open_in_browser(page: &std::path::Path) -> Result<(), String> {
    use std::process::{Command, Stdio};
    let chosen = std::env::var_os(OPENER_VARIABLE).filter(|v| !v.is_empty());
    let mut command = if let Some(program) = chosen {
        Command::new(program)
    } else if cfg!(target_os = "macos") {
        Command::new("open")
    } else if cfg!(windows) {
        let mut c = Command::new("cmd");
        c.args(["/C", "start", ""]);
        c
    } else {
        Command::new("xdg-open")
    };
    command
        .arg(page)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map(drop)
        .map_err(|e| format!("no browser opener: {e}"))
}

//! The `vertices`, `lmi`, `solve` and `simulate` subcommands' output. Files
//! are written through [`super::target`], text through [`super::stdout`].

use super::error::CliError;
use super::stdout::{self, eprint};
use super::target::{FolderKind, Target};
use super::{Format, LmiFormat, Report, EXIT_LMI, EXIT_SIMULATION};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use syncc::lmi::{self, SolveOptions, Solved};
use syncc::models;
use syncc::pipeline::{self, Prepared, SolveResult};
use syncc::simulate::{self, Comparison, Controller, CsvSink, SimConfig, Tee, TrajectorySink};

/// The robots selected by `--robot` (all when `None`), or an error.
fn selected(prepared: &Prepared, robot: Option<&str>) -> Result<Vec<usize>, CliError> {
    let robots = &prepared.scenario.robots;
    match robot {
        None => Ok((0..robots.len()).collect()),
        Some(name) => match robots.iter().position(|r| r.name == name) {
            Some(i) => Ok(vec![i]),
            None => Err(CliError::UnknownRobot {
                name: name.to_owned(),
                help: syncc::check::error::suggest(
                    name,
                    robots.iter().map(|r| r.name.as_str()),
                    "",
                ),
            }),
        },
    }
}

/// `syncc vertices`.
pub fn vertices(prepared: &Prepared, robot: Option<&str>, format: Format, report: &Report) -> u8 {
    let chosen = match selected(prepared, robot) {
        Ok(c) => c,
        Err(e) => return report.fail(&e),
    };
    let text = match format {
        Format::Text => vertices_text(prepared, &chosen),
        Format::Json => {
            let robots: Vec<serde_json::Value> = chosen
                .iter()
                .map(|&i| {
                    serde_json::json!({
                        "name": prepared.scenario.robots[i].name,
                        "polytope": prepared.polytopes[i],
                    })
                })
                .collect();
            pretty(&serde_json::json!({ "robots": robots })) + "\n"
        }
    };
    stdout::finish(&text, 0, report.options)
}

/// The text of `syncc vertices` for the given robots.
pub fn vertices_text(prepared: &Prepared, chosen: &[usize]) -> String {
    let mut out = String::new();
    for &i in chosen {
        let robot = &prepared.scenario.robots[i];
        let model = &prepared.scenario.models[robot.model].name;
        out.push_str(&format!("robot {} ({model})\n", robot.name));
        let input = &prepared.inputs[i];
        out.push_str(&format!(
            "uncertainty: {}, {} LMIs of (20) ({}){}\n",
            input.uncertainty.method,
            input.lmi20_blocks(),
            input.uncertainty.reason,
            input.uncertainty.cells_text()
        ));
        out.push_str(&prepared.polytopes[i].render_text());
        out.push('\n');
    }
    out
}

/// JSON with a trailing newline-free pretty form.
pub fn pretty(value: &serde_json::Value) -> String {
    let mut text = String::new();
    syncc::json::push_pretty(&mut text, value, 0);
    text
}

/// What `syncc lmi` was asked for.
pub struct LmiRequest<'a> {
    /// Only this robot.
    pub robot: Option<&'a str>,
    /// Output format.
    pub format: LmiFormat,
    /// The file (a folder for SDPA) to write instead of stdout.
    pub output: Option<&'a str>,
    /// The files the run reads, which `output` may not replace.
    pub inputs: &'a [String],
}

/// `syncc lmi`.
pub fn lmi(prepared: &Prepared, request: &LmiRequest<'_>, report: &Report) -> u8 {
    let target = match request.output {
        None => Ok(None),
        Some(path) if request.format == LmiFormat::Sdpa => {
            Target::folder(path, FolderKind::Sdpa).map(Some)
        }
        Some(path) => Target::file(path, request.inputs.iter().map(String::as_str)).map(Some),
    };
    let target = match target {
        Ok(t) => t,
        Err(e) => return report.fail(&e),
    };
    let chosen = match selected(prepared, request.robot) {
        Ok(c) => c,
        Err(e) => return report.fail(&e),
    };
    let inputs: Vec<lmi::RobotLmiInput> =
        chosen.iter().map(|&i| prepared.inputs[i].clone()).collect();
    // Stage 2 is built with the H stage 1 returns: emitting it solves. The
    // solve solves (19) in its small form; the export is the full form.
    let mut programs = Vec::with_capacity(chosen.len());
    for (solved, input) in lmi::solve_all(&inputs, SolveOptions::default())
        .into_iter()
        .zip(&inputs)
    {
        match solved {
            Ok(mut s) => {
                s.program.stage2 = s
                    .program
                    .stage2
                    .map(|stage| lmi::with_full_19(&stage, input));
                programs.push(s.program)
            }
            Err(e) => {
                report.print([&e]);
                return EXIT_LMI;
            }
        }
    }
    let text = match request.format {
        LmiFormat::Text => programs
            .iter()
            .zip(&inputs)
            .map(|(program, input)| {
                format!(
                    "# robot {}: uncertainty {}, {} LMIs of (20) ({}){}\n{}",
                    input.name,
                    input.uncertainty.method,
                    input.lmi20_blocks(),
                    input.uncertainty.reason,
                    input.uncertainty.cells_text(),
                    lmi::program_text(program)
                )
            })
            .collect::<Vec<_>>()
            .join("\n"),
        LmiFormat::Json => lmi::programs_json_text(&programs),
        LmiFormat::Sdpa => {
            let files = lmi::programs_sdpa(&programs);
            if let Some(folder) = &target {
                let written = folder.stage_folder().and_then(|mut staging| {
                    for (name, contents) in &files {
                        staging.write(name, contents.as_bytes())?;
                    }
                    staging.commit()
                });
                return match written {
                    Ok(()) => 0,
                    Err(e) => report.fail(&e),
                };
            }
            files
                .iter()
                .map(|(name, contents)| format!("\"{name}\n{contents}"))
                .collect::<Vec<_>>()
                .join("\n")
        }
    };
    match target {
        Some(file) => match file
            .stage_file()
            .and_then(|staging| staging.write_all_and_commit(text.as_bytes()))
        {
            Ok(()) => 0,
            Err(e) => report.fail(&e),
        },
        None => stdout::finish(&text, 0, report.options),
    }
}

/// How `syncc solve` prints the solutions.
pub enum SolveFormat<'a> {
    /// One line per LMI family (vertices in physical terms, from the
    /// prepared scenario's vertex sets).
    Summary(&'a Prepared),
    /// Every instance (`--verbose`).
    Verbose,
    /// The JSON document, every instance.
    Json,
}

/// `syncc solve`: the solutions, and in JSON the distinct `problems`
/// they came from.
pub fn solutions(
    solutions: &[SolveResult],
    problems: &[lmi::ProblemClass],
    format: SolveFormat<'_>,
    report: &Report,
) -> u8 {
    let mut ok = Vec::with_capacity(solutions.len());
    let mut failed = Vec::new();
    let mut code = 0;
    for s in solutions {
        match s {
            Ok(Solved { solution: s, .. }) => {
                if s.status.is_failure() {
                    code = EXIT_LMI;
                }
                ok.push(s.clone());
            }
            Err(e) => {
                failed.push(e);
                code = EXIT_LMI;
            }
        }
    }
    report.print(failed);
    let text = match format {
        SolveFormat::Summary(prepared) => {
            let polytope_of = |name: &str| {
                let robots = &prepared.scenario.robots;
                robots
                    .iter()
                    .position(|r| r.name == name)
                    .and_then(|i| prepared.polytopes.get(i))
            };
            syncc::report::summary::summaries_text(&ok, polytope_of)
        }
        SolveFormat::Verbose => lmi::solutions_text(&ok),
        SolveFormat::Json => pretty(&lmi::solutions_json(&ok, problems)) + "\n",
    };
    stdout::finish(&text, code, report.options)
}

/// Whether every robot's LMIs are certified (solved, or fixed gains that
/// satisfy them).
pub fn all_certified(solutions: &[SolveResult]) -> bool {
    solutions
        .iter()
        .all(|s| matches!(s, Ok(s) if !s.solution.status.is_failure()))
}

/// `syncc simulate --every`'s default: every 10th sample in the CSV and the
/// figure (the metrics use every sample).
pub const DEFAULT_EVERY: usize = 10;

/// What `syncc simulate` was asked for.
pub struct SimulateRequest<'a> {
    /// Output format.
    pub format: Format,
    /// CSV path.
    pub csv: Option<&'a str>,
    /// SVG path.
    pub plot: Option<&'a str>,
    /// Decimation of the CSV and the figure.
    pub every: usize,
    /// No progress bar.
    pub quiet: bool,
    /// The files the run reads, which the outputs may not replace.
    pub inputs: &'a [String],
}

/// The synchronising gains of every robot, or the exit code when some
/// robot has none (its LMIs were infeasible and no gain was given).
pub fn gains_or_exit(
    solutions: &[SolveResult],
    prepared: &Prepared,
    report: &Report,
) -> Result<Vec<nalgebra::DMatrix<f64>>, u8> {
    let gains = pipeline::gains(solutions);
    let mut missing = Vec::new();
    let mut failed = Vec::new();
    for (i, g) in gains.iter().enumerate() {
        if g.is_none() {
            missing.push(prepared.scenario.robots[i].name.as_str());
            match &solutions[i] {
                Err(e) => failed.push(e),
                Ok(s) => eprint(&s.solution.to_text()),
            }
        }
    }
    if !missing.is_empty() {
        report.print(failed);
        return Err(report.fail(&CliError::NoGains {
            robots: syncc::diag::bounded_list(missing),
        }));
    }
    Ok(gains.into_iter().flatten().collect())
}

/// A progress bar on stderr, when it is a terminal and not `quiet`.
pub fn progress_bar(quiet: bool) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::new(1000);
    if let Ok(style) =
        ProgressStyle::with_template("simulating {bar:40} {percent:>3}% {elapsed_precise}")
    {
        bar.set_style(style);
    }
    Some(bar)
}

/// The figures of a simulation: the samples behind them (for
/// `report.html`), and the SVG of the synchronisation error, rendered when
/// asked ([`Figures::svg`]: `syncc run` renders it beside the report).
pub struct Figures {
    /// The SVG's title.
    title: String,
    /// The kept samples, tracking-only run first.
    pub runs: Vec<simulate::Trajectory>,
}

impl Figures {
    /// `sync-error.svg`, or why it cannot be drawn (a simulation error).
    pub fn svg(&self) -> Result<String, pipeline::PipelineError> {
        let runs: Vec<&simulate::Trajectory> = self.runs.iter().collect();
        simulate::plot_svg(&runs, &self.title, 900, 600).map_err(pipeline::PipelineError::Simulate)
    }
}

/// The most bytes of CSV text (32 MB) [`run_simulation`] keeps in memory
/// to run the synchronised loop beside the tracking-only one while the CSV
/// streams the tracking-only run: the synchronised loop formats its rows
/// on its own thread and they are written after the tracking-only run's. A
/// longer trajectory file runs the loops one after the other (the same
/// results and file either way).
const REPLAY_BUDGET: usize = 32 << 20;

/// The most samples per run [`run_simulation`] keeps in memory for the
/// same purpose (a fleet's decimated CSV has a few dozen, the paper's 4 s
/// at the default decimation 402): beyond them the loops run one after the
/// other, so memory does not grow with the duration.
const REPLAY_SAMPLES: usize = 512;

/// The widest CSV field: a comma and `{:.9e}` of a negative number with a
/// three-digit negative exponent (`,-1.234567890e-308`).
const CSV_FIELD_BYTES: usize = 18;

/// Up to two sinks fed the same samples (a `Send` [`Tee`] whose halves are
/// optional).
struct Both<'a>(
    Option<&'a mut (dyn TrajectorySink + Send)>,
    Option<&'a mut (dyn TrajectorySink + Send)>,
);

impl Both<'_> {
    /// Itself as a sink, or `None` when it has neither half.
    fn sink(&mut self) -> Option<&mut (dyn TrajectorySink + Send)> {
        if self.0.is_none() && self.1.is_none() {
            None
        } else {
            Some(self)
        }
    }
}

impl TrajectorySink for Both<'_> {
    fn sample(&mut self, s: &simulate::Sample<'_>) -> Result<(), String> {
        for sink in [&mut self.0, &mut self.1].into_iter().flatten() {
            sink.sample(s)?;
        }
        Ok(())
    }
}

/// Whether the synchronised run's CSV rows fit [`REPLAY_SAMPLES`] and
/// [`REPLAY_BUDGET`].
fn replay_fits(prepared: &Prepared, config: &SimConfig) -> bool {
    let robots = prepared.scenario.robots.len();
    let pairs = if config.all_pairs {
        robots.saturating_mul(robots.saturating_sub(1)) / 2
    } else {
        prepared.scenario.graph.edges.len()
    };
    let row_bytes = prepared
        .scenario
        .robots
        .iter()
        .map(|r| 5 * r.controller.k.nrows())
        .sum::<usize>()
        .saturating_add(pairs)
        .saturating_add(1)
        .saturating_mul(CSV_FIELD_BYTES);
    let grid = (config.duration / config.method.grid_dt()).ceil();
    let samples = if grid.is_finite() && grid < 1e15 {
        grid as usize / config.every.max(1) + 2
    } else {
        usize::MAX
    };
    samples <= REPLAY_SAMPLES && row_bytes.saturating_mul(samples) <= REPLAY_BUDGET
}

/// Runs both closed loops, streaming trajectories to the CSV writer and
/// collecting the figures' samples when asked. The two loops run in
/// parallel unless a CSV is asked and the synchronised run's rows, which
/// then wait in memory for the tracking-only run's to be written first,
/// exceed [`REPLAY_SAMPLES`] or [`REPLAY_BUDGET`].
pub fn run_simulation(
    prepared: &Prepared,
    gains: &[nalgebra::DMatrix<f64>],
    every: usize,
    csv: Option<&mut (dyn Write + Send)>,
    figure: bool,
    quiet: bool,
) -> Result<(Comparison, Option<Figures>), pipeline::PipelineError> {
    let config = pipeline::sim_config(&prepared.scenario.simulation, every);
    let bar = progress_bar(quiet);
    let report = |f: f64| {
        if let Some(b) = &bar {
            b.set_position((f * 1000.0) as u64);
        }
    };
    let mut figures = [
        super::figure::FigureSink::new(),
        super::figure::FigureSink::new(),
    ];
    let mut csv_sink = csv.map(CsvSink::new);
    let result = if csv_sink.is_none() || replay_fits(prepared, &config) {
        // The synchronised run's rows, formatted on its loop's thread.
        let mut synced_rows = CsvSink::without_header(Vec::new());
        let simulated = {
            let [tracking_figure, synced_figure] = &mut figures;
            let has_csv = csv_sink.is_some();
            let mut tracking = Both(
                csv_sink
                    .as_mut()
                    .map(|c| c as &mut (dyn TrajectorySink + Send)),
                figure.then_some(tracking_figure as &mut (dyn TrajectorySink + Send)),
            );
            let mut synced = Both(
                has_csv.then_some(&mut synced_rows as &mut (dyn TrajectorySink + Send)),
                figure.then_some(synced_figure as &mut (dyn TrajectorySink + Send)),
            );
            pipeline::simulate_each(
                prepared,
                gains,
                &config,
                [tracking.sink(), synced.sink()],
                Some(&report),
            )
        };
        simulated.and_then(|comparison| {
            append_rows(csv_sink.as_mut(), synced_rows)?;
            Ok(comparison)
        })
    } else {
        let [memory, _] = &mut figures;
        let mut tee;
        let sink: Option<&mut dyn TrajectorySink> = match (&mut csv_sink, figure) {
            (Some(c), true) => {
                tee = Tee(c, memory);
                Some(&mut tee)
            }
            (Some(c), false) => Some(c),
            (None, true) => Some(memory),
            (None, false) => None,
        };
        pipeline::simulate(prepared, gains, &config, sink, Some(&report))
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let comparison = result?;
    Ok((comparison, figures_of(prepared, &figures, figure)))
}

/// Appends the synchronised run's rows, formatted apart, to the CSV.
fn append_rows(
    csv: Option<&mut CsvSink<&mut (dyn Write + Send)>>,
    rows: CsvSink<Vec<u8>>,
) -> Result<(), pipeline::PipelineError> {
    let Some(csv) = csv else { return Ok(()) };
    csv.get_mut().write_all(&rows.into_inner()).map_err(|e| {
        pipeline::PipelineError::Simulate(simulate::SimulateError::Sink {
            message: e.to_string(),
        })
    })
}

/// The figures of both runs from their samples, when asked.
fn figures_of(
    prepared: &Prepared,
    figures: &[super::figure::FigureSink; 2],
    figure: bool,
) -> Option<Figures> {
    if !figure {
        return None;
    }
    let runs = [Controller::TrackingOnly, Controller::Synchronised]
        .iter()
        .filter_map(|c| figures.iter().find_map(|f| f.samples().get(*c)))
        .cloned()
        .collect();
    let title = format!(
        "{}: synchronisation error |e_i - e_j|",
        prepared.scenario.name
    );
    Some(Figures { title, runs })
}

/// Whether [`run_simulation`] runs the two loops side by side for a CSV
/// (when `csv`) decimated by `every`, and so whether
/// [`run_simulation_beside`] may run them.
pub fn loops_side_by_side(prepared: &Prepared, every: usize, csv: bool) -> bool {
    !csv || replay_fits(
        prepared,
        &pipeline::sim_config(&prepared.scenario.simulation, every),
    )
}

/// What [`run_simulation_beside`] returns: `first`'s exit code, or the
/// simulation's outcome and `first`'s result.
pub type Beside<T> = Result<
    (
        Result<(Comparison, Option<Figures>), pipeline::PipelineError>,
        T,
    ),
    u8,
>;

/// [`run_simulation`] with the figure, for a network whose loops run side
/// by side ([`loops_side_by_side`]) and do not step their robots in
/// parallel (a small one): the tracking-only loop, which needs no
/// synchronising gains, starts at once on a thread of its own, beside
/// `first` on this thread, which returns the gains (the solve) or an exit
/// code; the synchronised loop then runs here. The same results and files
/// as [`run_simulation`].
pub fn run_simulation_beside<T>(
    prepared: &Prepared,
    every: usize,
    csv: Option<&mut (dyn Write + Send)>,
    quiet: bool,
    first: impl FnOnce() -> Result<(Vec<nalgebra::DMatrix<f64>>, T), u8>,
) -> Beside<T> {
    let config = pipeline::sim_config(&prepared.scenario.simulation, every);
    let bar = progress_bar(quiet);
    let done = [AtomicU64::new(0), AtomicU64::new(0)];
    let report = |which: usize, f: f64| {
        done[which].store(f.to_bits(), Ordering::Relaxed);
        if let Some(b) = &bar {
            let a = f64::from_bits(done[0].load(Ordering::Relaxed));
            let c = f64::from_bits(done[1].load(Ordering::Relaxed));
            b.set_position((0.5 * (a + c) * 1000.0) as u64);
        }
    };
    let mut figures = [
        super::figure::FigureSink::new(),
        super::figure::FigureSink::new(),
    ];
    let mut csv_sink = csv.map(CsvSink::new);
    let mut synced_rows = CsvSink::without_header(Vec::new());
    let has_csv = csv_sink.is_some();
    // No gains yet: the tracking-only loop ignores Ks.
    let network = match models::network(&prepared.scenario, &prepared.symbolic, &[]) {
        Ok(network) => network,
        Err(e) => return first().map(|(_, then)| (Err(pipeline::PipelineError::Model(e)), then)),
    };
    let [tracking_figure, synced_figure] = &mut figures;
    let outcome = std::thread::scope(|scope| {
        let report = &report;
        let tracking = {
            let mut sink = Both(
                csv_sink
                    .as_mut()
                    .map(|c| c as &mut (dyn TrajectorySink + Send)),
                Some(tracking_figure as &mut (dyn TrajectorySink + Send)),
            );
            let (network, config) = (&network, &config);
            scope.spawn(move || {
                let mut progress = |f| report(0, f);
                let sink = sink.sink().map(|s| s as &mut dyn TrajectorySink);
                simulate::simulate(
                    network,
                    config,
                    Controller::TrackingOnly,
                    sink,
                    Some(&mut progress),
                )
            })
        };
        // A panic of the tracking-only loop is the process's internal
        // error, as it would be on this thread.
        let join = |h: std::thread::ScopedJoinHandle<'_, _>| {
            h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
        };
        let (gains, then) = match first() {
            Ok(first) => first,
            Err(code) => {
                // The run stops: the loop's outcome is not needed.
                let _ = join(tracking);
                return Err(code);
            }
        };
        let mut synced_network = network.clone();
        for (robot, ks) in synced_network.robots.iter_mut().zip(gains) {
            robot.ks = ks;
        }
        let mut sink = Both(
            has_csv.then_some(&mut synced_rows as &mut (dyn TrajectorySink + Send)),
            Some(synced_figure as &mut (dyn TrajectorySink + Send)),
        );
        let mut progress = |f| report(1, f);
        let synced = simulate::simulate(
            &synced_network,
            &config,
            Controller::Synchronised,
            sink.sink().map(|s| s as &mut dyn TrajectorySink),
            Some(&mut progress),
        );
        Ok(((join(tracking), synced), then))
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let ((tracking, synced), then) = outcome?;
    let simulated = (|| {
        let tracking = tracking.map_err(pipeline::PipelineError::Simulate)?;
        let synced = synced.map_err(pipeline::PipelineError::Simulate)?;
        append_rows(csv_sink.as_mut(), synced_rows)?;
        let comparison = Comparison::new(&config, tracking, synced);
        Ok((comparison, figures_of(prepared, &figures, true)))
    })();
    Ok((simulated, then))
}

/// `syncc simulate`.
pub fn simulate(
    prepared: &Prepared,
    request: &SimulateRequest<'_>,
    report: &Report,
    verdicts: &dyn Fn(&[SolveResult]),
) -> u8 {
    let inputs = || request.inputs.iter().map(String::as_str);
    let targets = request
        .csv
        .map(|path| Target::file(path, inputs()))
        .transpose()
        .and_then(|csv| {
            Ok((
                csv,
                request
                    .plot
                    .map(|p| Target::file(p, inputs()))
                    .transpose()?,
            ))
        });
    let (csv, plot) = match targets {
        Ok(pair) => pair,
        Err(e) => return report.fail(&e),
    };
    if let (Some(c), Some(p)) = (&csv, &plot) {
        if c.same_path(p) {
            let same = CliError::SameOutput {
                path: p.shown().to_owned(),
                first: "--csv",
                second: "--plot",
            };
            return report.fail(&same);
        }
    }
    let solutions = pipeline::solve(prepared);
    verdicts(&solutions);
    let gains = match gains_or_exit(&solutions, prepared, report) {
        Ok(g) => g,
        Err(code) => return code,
    };
    let mut csv_file = match csv.as_ref().map(Target::stage_file).transpose() {
        Ok(f) => f,
        Err(e) => return report.fail(&e),
    };
    let result = run_simulation(
        prepared,
        &gains,
        request.every,
        csv_file
            .as_mut()
            .map(|f| f.writer() as &mut (dyn Write + Send)),
        request.plot.is_some(),
        request.quiet,
    );
    let drawn = result.and_then(|(comparison, figures)| {
        let svg = figures.as_ref().map(Figures::svg).transpose()?;
        Ok((comparison, svg))
    });
    let (comparison, svg) = match drawn {
        Ok(r) => r,
        Err(error) => {
            if let Some(failure) = csv_file.as_mut().and_then(|f| f.writer().failure()) {
                return report.fail(&failure);
            }
            report.print([&error]);
            return EXIT_SIMULATION;
        }
    };
    if let Some(file) = csv_file {
        if let Err(e) = file.commit() {
            return report.fail(&e);
        }
    }
    if let (Some(svg), Some(target)) = (svg, &plot) {
        let written = target
            .stage_file()
            .and_then(|staging| staging.write_all_and_commit(svg.as_bytes()));
        if let Err(e) = written {
            return report.fail(&e);
        }
    }
    let text = match request.format {
        Format::Text => comparison.to_table(),
        Format::Json => pretty(&serde_json::to_value(&comparison).unwrap_or_default()) + "\n",
    };
    // Fixed gains that violate the LMIs were simulated (the diagnostic is
    // printed): the verdict is still "violated", as for `run`.
    let code = if all_certified(&solutions) {
        0
    } else {
        EXIT_LMI
    };
    stdout::finish(&text, code, report.options)
}

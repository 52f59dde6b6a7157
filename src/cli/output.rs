//! The `vertices`, `lmi`, `solve` and `simulate` subcommands' output, and
//! atomic file writing (temporary name, then rename).

use super::{CliError, Format, LmiFormat, Report, EXIT_LMI, EXIT_SIMULATION};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use syncc::lmi::{self, RobotSolution, SolveOptions};
use syncc::pipeline::{self, Prepared};
use syncc::simulate::{self, Comparison, Controller, CsvSink, MemorySink, Tee, TrajectorySink};

/// Writes `contents` to `path` through a temporary file in the same folder
/// and a rename, so that `path` is never left half-written.
pub fn write_atomic(path: &std::path::Path, contents: &[u8]) -> Result<(), CliError> {
    let tmp = temporary_name(path);
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(contents).and_then(|()| f.sync_all()))
        .and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(CliError::write(path, &e));
    }
    Ok(())
}

/// `folder/.name.tmp-PID`.
pub fn temporary_name(path: &std::path::Path) -> std::path::PathBuf {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("syncc");
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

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
    match format {
        Format::Text => print!("{}", vertices_text(prepared, &chosen)),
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
            println!("{}", pretty(&serde_json::json!({ "robots": robots })));
        }
    }
    0
}

/// The text of `syncc vertices` for the given robots.
pub fn vertices_text(prepared: &Prepared, chosen: &[usize]) -> String {
    let mut out = String::new();
    for &i in chosen {
        let robot = &prepared.scenario.robots[i];
        let model = &prepared.scenario.models[robot.model].name;
        out.push_str(&format!("robot {} ({model})\n", robot.name));
        out.push_str(&prepared.polytopes[i].render_text());
        out.push('\n');
    }
    out
}

/// JSON with a trailing newline-free pretty form.
pub fn pretty(value: &serde_json::Value) -> String {
    serde_json::to_string_pretty(value).unwrap_or_else(|_| "null".to_owned())
}

/// `syncc lmi`.
pub fn lmi(
    prepared: &Prepared,
    robot: Option<&str>,
    format: LmiFormat,
    output: Option<&str>,
    report: &Report,
) -> u8 {
    let chosen = match selected(prepared, robot) {
        Ok(c) => c,
        Err(e) => return report.fail(&e),
    };
    let mut programs = Vec::with_capacity(chosen.len());
    for &i in &chosen {
        match lmi::build_program(&prepared.inputs[i], SolveOptions::default()) {
            Ok(p) => programs.push((i, p)),
            Err(e) => {
                report.print([&e]);
                return EXIT_LMI;
            }
        }
    }
    let text = match format {
        LmiFormat::Text => programs
            .iter()
            .map(|(_, p)| lmi::program_text(p))
            .collect::<Vec<_>>()
            .join("\n"),
        LmiFormat::Json => {
            let all: Vec<serde_json::Value> =
                programs.iter().map(|(_, p)| lmi::program_json(p)).collect();
            pretty(&serde_json::json!({ "robots": all })) + "\n"
        }
        LmiFormat::Sdpa => {
            let files = sdpa_files(prepared, &programs);
            if let Some(folder) = output {
                let folder = std::path::Path::new(folder);
                if let Err(e) = std::fs::create_dir_all(folder) {
                    return report.fail(&CliError::write(folder, &e));
                }
                for (name, contents) in &files {
                    if let Err(e) = write_atomic(&folder.join(name), contents.as_bytes()) {
                        return report.fail(&e);
                    }
                }
                return 0;
            }
            files
                .iter()
                .map(|(name, contents)| format!("\"{name}\n{contents}"))
                .collect::<Vec<_>>()
                .join("\n")
        }
    };
    match output {
        Some(path) => match write_atomic(std::path::Path::new(path), text.as_bytes()) {
            Ok(()) => 0,
            Err(e) => report.fail(&e),
        },
        None => {
            print!("{text}");
            0
        }
    }
}

/// One SDPA file per robot and stage: `(file name, contents)`.
pub fn sdpa_files(
    prepared: &Prepared,
    programs: &[(usize, lmi::LmiProgram)],
) -> Vec<(String, String)> {
    let mut files = Vec::new();
    for (i, program) in programs {
        for (stage, contents) in lmi::program_sdpa(program) {
            files.push((
                format!("{}.stage{stage}.dat-s", prepared.scenario.robots[*i].name),
                contents,
            ));
        }
    }
    files
}

/// `syncc solve`.
pub fn solutions(
    solutions: &[Result<RobotSolution, lmi::LmiError>],
    format: Format,
    report: &Report,
) -> u8 {
    let mut ok = Vec::with_capacity(solutions.len());
    let mut failed = Vec::new();
    let mut code = 0;
    for s in solutions {
        match s {
            Ok(s) => {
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
    match format {
        Format::Text => print!("{}", lmi::solutions_text(&ok)),
        Format::Json => println!("{}", pretty(&lmi::solutions_json(&ok))),
    }
    code
}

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
}

/// The synchronising gains of every robot, or the exit code when some
/// robot has none (its LMIs were infeasible and no gain was given).
pub fn gains_or_exit(
    solutions: &[Result<RobotSolution, lmi::LmiError>],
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
                Ok(s) => eprint!("{}", s.to_text()),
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

/// Runs both closed loops, streaming trajectories to the CSV writer and
/// collecting the figure's samples when asked.
pub fn run_simulation(
    prepared: &Prepared,
    gains: &[nalgebra::DMatrix<f64>],
    every: usize,
    csv: Option<&mut dyn Write>,
    figure: bool,
    quiet: bool,
) -> Result<(Comparison, Option<String>), pipeline::PipelineError> {
    let config = pipeline::sim_config(&prepared.scenario.simulation, every);
    let bar = progress_bar(quiet);
    let report = |f: f64| {
        if let Some(b) = &bar {
            b.set_position((f * 1000.0) as u64);
        }
    };
    let mut memory = MemorySink::new();
    let mut csv_sink = csv.map(CsvSink::new);
    let result = {
        let mut tee;
        let sink: Option<&mut dyn TrajectorySink> = match (&mut csv_sink, figure) {
            (Some(c), true) => {
                tee = Tee(c, &mut memory);
                Some(&mut tee)
            }
            (Some(c), false) => Some(c),
            (None, true) => Some(&mut memory),
            (None, false) => None,
        };
        pipeline::simulate(prepared, gains, &config, sink, Some(&report))
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let comparison = result?;
    let svg = if figure {
        let runs: Vec<&simulate::Trajectory> = [Controller::TrackingOnly, Controller::Synchronised]
            .iter()
            .filter_map(|c| memory.get(*c))
            .collect();
        let title = format!(
            "{}: synchronisation error |e_i - e_j|",
            prepared.scenario.name
        );
        Some(
            simulate::plot_svg(&runs, &title, 900, 600)
                .map_err(pipeline::PipelineError::Simulate)?,
        )
    } else {
        None
    };
    Ok((comparison, svg))
}

/// `syncc simulate`.
pub fn simulate(
    prepared: &Prepared,
    request: &SimulateRequest<'_>,
    report: &Report,
    verdicts: &dyn Fn(&[super::SolveResult]),
) -> u8 {
    let solutions = pipeline::solve(prepared);
    verdicts(&solutions);
    let gains = match gains_or_exit(&solutions, prepared, report) {
        Ok(g) => g,
        Err(code) => return code,
    };
    let mut csv_file = None;
    if let Some(path) = request.csv {
        let path = std::path::Path::new(path);
        let tmp = temporary_name(path);
        match std::fs::File::create(&tmp) {
            Ok(f) => csv_file = Some((std::io::BufWriter::new(f), tmp)),
            Err(e) => return report.fail(&CliError::write(path, &e)),
        }
    }
    let result = run_simulation(
        prepared,
        &gains,
        request.every,
        csv_file.as_mut().map(|(w, _)| w as &mut dyn Write),
        request.plot.is_some(),
        request.quiet,
    );
    let (comparison, svg) = match result {
        Ok(r) => r,
        Err(error) => {
            if let Some((_, tmp)) = csv_file {
                let _ = std::fs::remove_file(tmp);
            }
            report.print([&error]);
            return EXIT_SIMULATION;
        }
    };
    if let (Some((mut writer, tmp)), Some(path)) = (csv_file, request.csv) {
        let finished = writer.flush().and_then(|()| std::fs::rename(&tmp, path));
        if let Err(e) = finished {
            let _ = std::fs::remove_file(&tmp);
            return report.fail(&CliError::write(std::path::Path::new(path), &e));
        }
    }
    if let (Some(svg), Some(path)) = (svg, request.plot) {
        if let Err(e) = write_atomic(std::path::Path::new(path), svg.as_bytes()) {
            return report.fail(&e);
        }
    }
    match request.format {
        Format::Text => print!("{}", comparison.to_table()),
        Format::Json => println!(
            "{}",
            pretty(&serde_json::to_value(&comparison).unwrap_or_default())
        ),
    }
    0
}

//! `syncc run`: the whole pipeline, written as one report folder.
//!
//! Every file is written into a fresh temporary folder beside the target;
//! only when all of them are complete does the folder replace the previous
//! report (rename), so a failing or killed run never leaves a partial report
//! and never damages a previous good one. Timings go to `timings.txt`, the
//! one file that differs between runs of the same input.

use super::output::{self, pretty};
use super::{CliError, Report, EXIT_LMI, EXIT_SIMULATION};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use syncc::lmi::{self, SolveOptions};
use syncc::pipeline::{self, Prepared};

/// Runs everything and writes the report; returns the exit code.
pub fn run(
    prepared: &Prepared,
    file: &str,
    output: Option<&str>,
    quiet: bool,
    report: &Report,
    verdicts: &dyn Fn(&[super::SolveResult]),
) -> u8 {
    let name = &prepared.scenario.name;
    let target = output.map_or_else(|| Path::new("out").join(name), PathBuf::from);
    let mut timings = Vec::new();

    let started = Instant::now();
    let mut programs = Vec::with_capacity(prepared.inputs.len());
    for (i, input) in prepared.inputs.iter().enumerate() {
        match lmi::build_program(input, SolveOptions::default()) {
            Ok(p) => programs.push((i, p)),
            Err(e) => {
                report.print([&e]);
                return EXIT_LMI;
            }
        }
    }
    timings.push(("lmi build", started.elapsed()));

    let started = Instant::now();
    let solutions = pipeline::solve(prepared);
    timings.push(("solve and certify", started.elapsed()));
    verdicts(&solutions);
    let certified = solutions
        .iter()
        .all(|s| matches!(s, Ok(s) if !s.status.is_failure()));
    let gains = match output::gains_or_exit(&solutions, prepared, report) {
        Ok(g) => g,
        Err(code) => return code,
    };

    let started = Instant::now();
    let mut csv = Vec::new();
    let (comparison, svg) =
        match output::run_simulation(prepared, &gains, 10, Some(&mut csv), true, quiet) {
            Ok((c, svg)) => (c, svg.unwrap_or_default()),
            Err(error) => {
                report.print([&error]);
                return EXIT_SIMULATION;
            }
        };
    timings.push(("simulate", started.elapsed()));

    let ok_solutions: Vec<lmi::RobotSolution> = solutions
        .iter()
        .filter_map(|s| s.as_ref().ok().cloned())
        .collect();
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    let lmi_text = programs
        .iter()
        .map(|(_, p)| lmi::program_text(p))
        .collect::<Vec<_>>()
        .join("\n");
    let lmi_json = pretty(&serde_json::json!({
        "robots": programs.iter().map(|(_, p)| lmi::program_json(p)).collect::<Vec<_>>()
    })) + "\n";
    let vertices_json: Vec<serde_json::Value> = prepared
        .scenario
        .robots
        .iter()
        .zip(&prepared.polytopes)
        .map(|(r, p)| serde_json::json!({ "name": r.name, "polytope": p }))
        .collect();
    let report_json = pretty(&serde_json::json!({
        "schema": "syncc-report/1",
        "scenario": prepared.scenario.name,
        "source": file,
        "robots": prepared.scenario.robots.iter().map(|r| &r.name).collect::<Vec<_>>(),
        "edges": prepared.scenario.graph.edges,
        "vertices": vertices_json,
        "lmi": lmi::solutions_json(&ok_solutions),
        "certified": certified,
        "simulation": comparison,
    })) + "\n";
    files.push((
        "report.md".to_owned(),
        report_markdown(prepared, file, &ok_solutions, certified, &comparison).into_bytes(),
    ));
    files.push(("report.json".to_owned(), report_json.into_bytes()));
    files.push(("lmi.txt".to_owned(), lmi_text.into_bytes()));
    files.push(("lmi.json".to_owned(), lmi_json.into_bytes()));
    for (name, contents) in output::sdpa_files(prepared, &programs) {
        files.push((name, contents.into_bytes()));
    }
    files.push(("sync-error.svg".to_owned(), svg.into_bytes()));
    files.push(("trajectories.csv".to_owned(), csv));
    let mut timing_text = String::from(
        "# Wall-clock timings of this run (the only file that differs between runs)\n",
    );
    for (stage, elapsed) in &timings {
        let _ = writeln!(
            timing_text,
            "{stage:<20} {:>10.3} ms",
            elapsed.as_secs_f64() * 1e3
        );
    }
    files.push(("timings.txt".to_owned(), timing_text.into_bytes()));

    if let Err(error) = replace_folder(&target, &files) {
        return report.fail(&error);
    }
    println!(
        "scenario `{name}`: {} robots, {}",
        prepared.scenario.robots.len(),
        if certified {
            "LMIs certified"
        } else {
            "LMIs NOT certified"
        }
    );
    for pair in &comparison.pairs {
        let change = pair
            .improvement
            .map_or_else(|| "n/a".to_owned(), |i| format!("{:+.2} %", -100.0 * i));
        println!(
            "  {}-{}  MSE tracking-only {:.4}  synchronised {:.4}  ({change})",
            pair.a, pair.b, pair.mse_tracking_only, pair.mse_sync
        );
    }
    println!("report written to {}/ (report.md, report.json, lmi.*, *.dat-s, sync-error.svg, trajectories.csv)", target.display());
    if certified {
        0
    } else {
        EXIT_LMI
    }
}

/// Writes `files` into a temporary folder beside `target`, then swaps it
/// in place of `target`.
fn replace_folder(target: &Path, files: &[(String, Vec<u8>)]) -> Result<(), CliError> {
    let parent = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| CliError::write(parent, &e))?;
    let staging = output::temporary_name(target);
    let _ = std::fs::remove_dir_all(&staging);
    let write_all = || -> Result<(), CliError> {
        std::fs::create_dir(&staging).map_err(|e| CliError::write(&staging, &e))?;
        for (name, contents) in files {
            let path = staging.join(name);
            std::fs::write(&path, contents).map_err(|e| CliError::write(&path, &e))?;
        }
        Ok(())
    };
    if let Err(e) = write_all() {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    let old = target.with_file_name(format!(
        ".{}.old-{}",
        target
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("report"),
        std::process::id()
    ));
    let had_old = target.exists();
    if had_old {
        std::fs::rename(target, &old).map_err(|e| CliError::write(target, &e))?;
    }
    if let Err(e) = std::fs::rename(&staging, target) {
        if had_old {
            let _ = std::fs::rename(&old, target);
        }
        let _ = std::fs::remove_dir_all(&staging);
        return Err(CliError::write(target, &e));
    }
    if had_old {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(())
}

/// The human-readable report.
fn report_markdown(
    prepared: &Prepared,
    file: &str,
    solutions: &[lmi::RobotSolution],
    certified: bool,
    comparison: &syncc::simulate::Comparison,
) -> String {
    let s = &prepared.scenario;
    let mut out = String::new();
    let _ = writeln!(out, "# syncc report: scenario `{}`\n", s.name);
    let _ = writeln!(
        out,
        "Source: `{file}`. Verdict: **{}**.\n",
        if certified {
            "every robot's LMIs certified"
        } else {
            "LMIs NOT certified for every robot"
        }
    );
    let _ = writeln!(out, "## Scenario\n");
    let _ = writeln!(out, "| robot | model | degree | neighbours |");
    let _ = writeln!(out, "|---|---|---|---|");
    for (i, r) in s.robots.iter().enumerate() {
        let neighbours: Vec<&str> = s.graph.neighbours[i]
            .iter()
            .map(|&j| s.robots[j].name.as_str())
            .collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            r.name,
            s.models[r.model].name,
            s.graph.degree(i),
            neighbours.join(", ")
        );
    }
    let _ = writeln!(out, "\n## Vertex sets (eq. 20)\n");
    let _ = writeln!(
        out,
        "| robot | atoms | liftings | vertices (before merging) | vertices |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    for (r, p) in s.robots.iter().zip(&prepared.polytopes) {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            r.name,
            p.atoms.len(),
            p.liftings.len(),
            p.count_before_merge,
            p.vertices.len()
        );
    }
    let _ = writeln!(
        out,
        "\nThe full vertex sets are in `report.json` and `syncc vertices {file}`.\n"
    );
    let _ = writeln!(out, "## LMIs, gains and certificate (Theorem 2)\n");
    let _ = writeln!(
        out,
        "The programs are in `lmi.txt`, `lmi.json` and the SDPA files `*.dat-s`.\n"
    );
    let _ = writeln!(out, "```text\n{}```\n", lmi::solutions_text(solutions));
    let _ = writeln!(
        out,
        "## Simulation: tracking only against tracking + synchronising control\n"
    );
    let _ = writeln!(out, "```text\n{}```\n", comparison.to_table());
    let _ = writeln!(out, "![synchronisation error](sync-error.svg)\n");
    let _ = writeln!(out, "Trajectories (every 10th sample): `trajectories.csv`.");
    out
}

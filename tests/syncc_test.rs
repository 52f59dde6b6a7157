//! `syncc test` end to end, as a user runs it: scenarios copied into a
//! fresh folder, the binary run there (so every path it prints is
//! relative), its output, exit code and the snapshot files checked. The
//! issue's "done when" scenario, every bad input of the issue, the review
//! on a pseudo-terminal and from standard input, the settings, JSON and
//! JUnit output, and the same output for any thread count.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_syncc");

/// A scratch folder, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("syncc-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {dir:?}: {e}"));
        Scratch(dir)
    }

    fn path(&self, relative: &str) -> PathBuf {
        self.0.join(relative)
    }

    fn write(&self, relative: &str, text: &str) {
        let path = self.path(relative);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap_or_else(|e| panic!("{parent:?}: {e}"));
        }
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("cannot write {path:?}: {e}"));
    }

    fn read(&self, relative: &str) -> String {
        let path = self.path(relative);
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path:?}: {e}"))
    }

    fn exists(&self, relative: &str) -> bool {
        self.path(relative).exists()
    }

    /// The names in `folder`, sorted.
    fn list(&self, folder: &str) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.path(folder))
            .map(|l| {
                l.filter_map(Result::ok)
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        names
    }

    fn command(&self, args: &[&str]) -> Command {
        let mut command = Command::new(BIN);
        command
            .arg("test")
            .args(args)
            .current_dir(&self.0)
            .env("NO_COLOR", "1")
            .env("COLUMNS", "80")
            .stdin(Stdio::null());
        command
    }

    fn syncc(&self, args: &[&str]) -> Run {
        Run::of(
            self.command(args)
                .output()
                .unwrap_or_else(|e| panic!("cannot run syncc: {e}")),
        )
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A finished run.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

impl Run {
    fn of(out: Output) -> Run {
        Run {
            code: out.status.code(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }

    /// Exit code, stdout and stderr, for snapshots.
    fn shown(&self) -> String {
        format!(
            "----- exit {:?}\n----- stdout\n{}----- stderr\n{}",
            self.code, self.stdout, self.stderr
        )
    }

    fn assert_code(&self, code: i32) {
        assert_eq!(self.code, Some(code), "{}", self.shown());
    }
}

fn example(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path:?}: {e}"))
}

/// `text` with its one occurrence of `from` replaced by `to`.
fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "`{from}` is not in the text once"
    );
    text.replacen(from, to, 1)
}

/// A small scenario that checks in an instant.
fn pendulum_pair(name: &str, duration: &str) -> String {
    format!(
        r#"use "./pendulum.sync"

scenario {name} {{
  robot a: Pendulum {{ m = 1 kg  l = 0.5 m }}
  robot b: Pendulum {{ m = 1.2 kg  est 1.1 kg  in [1, 1.3] kg  l = 0.5 m }}
  graph a -- b
  controller {{ gamma = 0.75  K = 6 I  beta = 40 I  H1 = 3 I  H2 = 3 I  J = 3 I }}
  reference = [20 deg * sin(2 * pi * t / 1 s)]
  simulate {{ duration = {duration} }}
}}
"#
    )
}

const PENDULUM: &str = r#"// A pendulum: one joint.
model Pendulum {
  joints q
  param m: kg
  param l: m
  const g = 9.8 m/s^2
  inertia  = [[m * l^2]]
  coriolis = [[0 kg m^2/s]]
  gravity  = [m * g * l * cos(q)]
}
"#;

#[test]
fn new_user_workflow_of_the_issue() {
    let dir = Scratch::new("workflow");
    dir.write("paper.sync", &example("paper.sync"));

    // A first run fails and writes the pending snapshots.
    let first = dir.syncc(&["-j", "2"]);
    first.assert_code(1);
    insta::assert_snapshot!("first_run", first.shown());
    assert_eq!(
        dir.list("snapshots"),
        [
            "paper.check.snap.new",
            "paper.lmi.snap.new",
            "paper.sim.snap.new",
            "paper.solve.snap.new",
            "paper.vertices.snap.new"
        ]
    );

    // `--accept` stores them, and the next run passes.
    let accept = dir.syncc(&["--accept"]);
    accept.assert_code(0);
    assert!(
        accept
            .stdout
            .contains("5 snapshots accepted\n5 passed, 0 failed\n"),
        "{}",
        accept.shown()
    );
    assert_eq!(
        dir.list("snapshots"),
        [
            "paper.check.snap",
            "paper.lmi.snap",
            "paper.sim.snap",
            "paper.solve.snap",
            "paper.vertices.snap"
        ]
    );
    let stored = dir.read("snapshots/paper.solve.snap");
    assert!(
        stored.starts_with("---\nsyncc-snapshot: 1\nsource: paper.sync\nartefact: solve\nsyncc: ")
    );
    dir.syncc(&[]).assert_code(0);

    // A stored number (arm1's H[1,1]) perturbed by 1e-12 relative still
    // passes ...
    let h_row = stored
        .lines()
        .skip_while(|l| l.trim() != "H:")
        .nth(1)
        .expect("arm1's H in the stored solve");
    let h11 = h_row
        .split_whitespace()
        .nth(1)
        .expect("H[1,1] in its first row");
    let value: f64 = h11.parse().expect("H[1,1] is a number");
    let perturbed_row = |by: f64, text: &dyn Fn(f64) -> String| {
        h_row.replacen(
            h11,
            &format!("{:>width$}", text(value * (1.0 + by)), width = h11.len()),
            1,
        )
    };
    dir.write(
        "snapshots/paper.solve.snap",
        &replace_once(&stored, h_row, &perturbed_row(1e-12, &|v| format!("{v:e}"))),
    );
    let noise = dir.syncc(&["--artefacts", "solve"]);
    noise.assert_code(0);
    assert!(
        noise
            .stdout
            .contains("solve        ok (1 number within tolerance)"),
        "{}",
        noise.shown()
    );

    // ... by 1e-3 it fails, with the number's change.
    dir.write(
        "snapshots/paper.solve.snap",
        &replace_once(
            &stored,
            h_row,
            &perturbed_row(1e-3, &|v| format!("{v:.4e}")),
        ),
    );
    let perturbed = dir.syncc(&["--artefacts", "solve"]);
    perturbed.assert_code(1);
    insta::assert_snapshot!("perturbed_by_1e-3", perturbed.shown());
    dir.write("snapshots/paper.solve.snap", &stored);

    // Changing gamma in the scenario fails with a diff showing the change,
    // and `--junit` writes XML a CI server reads.
    dir.write(
        "paper.sync",
        &replace_once(&example("paper.sync"), "gamma = 0.75", "gamma = 0.8"),
    );
    let changed = dir.syncc(&["--junit", "results.xml"]);
    changed.assert_code(1);
    for line in [
        "  lmi          CHANGED  ",
        "-  [   5.625000e-1 ]\n+  [   6.400000e-1 ]\n~ line 13: 5.625000e-1 -> 6.400000e-1: change +7.750e-2, relative 1.211e-1,",
        "-  objective: feasible   margin: 1.000e-6   degree: 2   gamma: 0.750000\n+  objective: feasible   margin: 1.000e-6   degree: 2   gamma: 0.800000\n~ line 9: 0.750000 -> 0.800000: change +5.000e-2, relative 6.250e-2, allowed 8.010e-7",
        "\n2 passed, 3 failed\n",
    ] {
        assert!(changed.stdout.contains(line), "no `{line}` in\n{}", changed.stdout);
    }
    let xml = dir.read("results.xml");
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"syncc test\" tests=\"5\""), "{xml}");
    assert_eq!(xml.matches("<testcase ").count(), 5, "{xml}");
    assert_eq!(xml.matches("<failure ").count(), 3, "{xml}");
    assert!(
        xml.contains("<testcase name=\"lmi\" classname=\"paper.sync\">"),
        "{xml}"
    );
    junit_consumer(&dir.path("results.xml"), 3);
}

/// Reads the JUnit file with `scripts/junit-consumer.sh` (xml.etree and
/// junitparser), which checks the structure and the failing count.
fn junit_consumer(file: &Path, failures: usize) {
    if Command::new("python3").arg("--version").output().is_err() {
        eprintln!("syncc_test: SKIPPED the JUnit consumer check: no python3 on this machine");
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/junit-consumer.sh");
    let out = Command::new("bash")
        .arg(script)
        .arg(file)
        .arg(failures.to_string())
        .output()
        .unwrap_or_else(|e| panic!("cannot run the JUnit consumer: {e}"));
    let run = Run::of(out);
    run.assert_code(0);
    assert!(
        run.stdout
            .contains(&format!("xml.etree: 1 suites, 5 cases, {failures} failing")),
        "{}",
        run.shown()
    );
    if run.stderr.contains("SKIPPED") {
        eprintln!("{}", run.stderr);
    } else {
        assert!(
            run.stdout.contains(&format!(
                "junitparser: 1 suites, 5 cases, {failures} failing"
            )),
            "{}",
            run.shown()
        );
    }
}

/// A folder with the pendulum pair accepted (check artefact only).
fn accepted_pair(name: &str) -> Scratch {
    let dir = Scratch::new(name);
    dir.write("pendulum.sync", PENDULUM);
    dir.write("pair.sync", &pendulum_pair("pair", "2 s"));
    dir.syncc(&["--artefacts", "check", "--accept"])
        .assert_code(0);
    dir
}

#[test]
fn model_library_is_only_checked_and_imports_do_not_depend_on_the_folder() {
    let dir = accepted_pair("library");
    assert_eq!(
        dir.list("snapshots"),
        ["pair.check.snap", "pendulum.check.snap"]
    );
    let run = dir.syncc(&["--artefacts", "check"]);
    run.assert_code(0);
    insta::assert_snapshot!(run.shown());
    // From the parent folder the same snapshots match.
    let parent = Command::new(BIN)
        .args(["test", "--artefacts", "check"])
        .arg(&dir.0)
        .env("NO_COLOR", "1")
        .output()
        .map(Run::of)
        .unwrap_or_else(|e| panic!("{e}"));
    parent.assert_code(0);
    assert!(
        parent.stdout.ends_with("2 passed, 0 failed\n"),
        "{}",
        parent.shown()
    );
}

#[test]
fn snapshot_edited_into_nonsense_is_invalid_and_accept_replaces_it() {
    let dir = accepted_pair("nonsense");
    let nonsense = "---\nsyncc-snapshot: 1\nsource pair.sync\n---\nrobots 2\n";
    dir.write("snapshots/pair.check.snap", nonsense);
    let run = dir.syncc(&["--artefacts", "check"]);
    run.assert_code(1);
    insta::assert_snapshot!(run.shown());
    assert_eq!(
        dir.read("snapshots/pair.check.snap"),
        nonsense,
        "nothing lost"
    );
    assert!(dir.exists("snapshots/pair.check.snap.new"));
    dir.syncc(&["--artefacts", "check", "--accept"])
        .assert_code(0);
    dir.syncc(&["--artefacts", "check"]).assert_code(0);
    assert!(!dir.exists("snapshots/pair.check.snap.new"));
}

#[test]
fn truncated_snapshot_says_so() {
    let dir = accepted_pair("truncated");
    let stored = dir.read("snapshots/pair.check.snap");
    let cut: String = stored.lines().take(10).map(|l| format!("{l}\n")).collect();
    dir.write("snapshots/pair.check.snap", &cut);
    let run = dir.syncc(&["--artefacts", "check"]);
    run.assert_code(1);
    insta::assert_snapshot!(run.shown());
    let header_cut = &stored[..stored.find("artefact").unwrap_or(0) + 4];
    dir.write("snapshots/pair.check.snap", header_cut);
    let run = dir.syncc(&["--artefacts", "check"]);
    run.assert_code(1);
    assert!(
        run.stdout.contains("sync::test::snapshot_truncated"),
        "{}",
        run.shown()
    );
}

#[test]
fn snapshot_of_a_removed_scenario_is_obsolete_until_pruned() {
    let dir = accepted_pair("obsolete");
    dir.write("other.sync", &pendulum_pair("other", "2 s"));
    dir.syncc(&["--artefacts", "check", "--accept"])
        .assert_code(0);
    std::fs::remove_file(dir.path("other.sync")).unwrap_or_else(|e| panic!("{e}"));
    let run = dir.syncc(&["--artefacts", "check"]);
    run.assert_code(1);
    insta::assert_snapshot!(run.shown());
    assert!(
        dir.exists("snapshots/other.check.snap"),
        "a plain run removes nothing"
    );
    let prune = dir.syncc(&["--artefacts", "check", "--prune"]);
    prune.assert_code(0);
    assert!(
        prune
            .stdout
            .contains("1 snapshot removed\n2 passed, 0 failed\n"),
        "{}",
        prune.shown()
    );
    assert_eq!(
        dir.list("snapshots"),
        ["pair.check.snap", "pendulum.check.snap"]
    );
}

#[test]
fn scenario_that_starts_failing_has_new_diagnostics_and_gone_artefacts() {
    let dir = accepted_pair("gone");
    dir.write(
        "pair.sync",
        &replace_once(
            &pendulum_pair("pair", "2 s"),
            "graph a -- b",
            "graph a -- c",
        ),
    );
    let run = dir.syncc(&["--artefacts", "diagnostics,check"]);
    run.assert_code(1);
    insta::assert_snapshot!(run.shown());
    let fixed = dir.syncc(&["--artefacts", "diagnostics,check", "--accept", "--prune"]);
    fixed.assert_code(0);
    assert_eq!(
        dir.list("snapshots"),
        ["pair.diagnostics.snap", "pendulum.check.snap"]
    );
    let body = dir.read("snapshots/pair.diagnostics.snap");
    assert!(body.contains("sync::check::unknown_robot"), "{body}");
}

#[test]
fn two_scenarios_whose_names_differ_only_in_case() {
    let dir = Scratch::new("duplicate");
    dir.write("pendulum.sync", PENDULUM);
    dir.write("pair.sync", &pendulum_pair("pair", "2 s"));
    dir.write("Pair.sync", &pendulum_pair("pair", "2 s"));
    let run = dir.syncc(&["--artefacts", "check"]);
    run.assert_code(1);
    insta::assert_snapshot!(run.shown());
    assert_eq!(
        dir.list("snapshots"),
        ["pendulum.check.snap.new"],
        "neither duplicate is written"
    );
}

#[test]
fn negative_tolerance_is_a_usage_error() {
    let dir = Scratch::new("rtol");
    let run = dir.syncc(&["--rtol", "-1e-6"]);
    run.assert_code(64);
    insta::assert_snapshot!(run.shown());
    let run = dir.syncc(&["--atol", "NaN"]);
    run.assert_code(64);
    assert!(
        run.stderr
            .contains("expected a finite tolerance, found `NaN`"),
        "{}",
        run.shown()
    );
    let run = dir.syncc(&["--artefacts", "check,plots"]);
    run.assert_code(64);
    assert!(
        run.stderr.contains(
            "expected one of diagnostics, check, vertices, lmi, solve, sim, found `plots`"
        ),
        "{}",
        run.shown()
    );
}

#[test]
fn paths_that_hold_nothing_to_test() {
    let dir = Scratch::new("nothing");
    dir.write("notes.txt", "not a scenario\n");
    let run = dir.syncc(&[]);
    run.assert_code(1);
    assert!(
        run.stderr.contains("sync::test::nothing_found"),
        "{}",
        run.shown()
    );
    let run = dir.syncc(&["missing", "notes.txt"]);
    run.assert_code(1);
    insta::assert_snapshot!(run.shown());
}

/// A folder with the pendulum pair's solve accepted and one number of it
/// moved by 1e-3 relative.
fn perturbed_solve(name: &str, directive: &str) -> Scratch {
    let dir = Scratch::new(name);
    dir.write("pendulum.sync", PENDULUM);
    dir.write(
        "pair.sync",
        &format!("{directive}{}", pendulum_pair("pair", "2 s")),
    );
    dir.syncc(&["--artefacts", "solve", "--accept"])
        .assert_code(0);
    let stored = dir.read("snapshots/pair.solve.snap");
    // Robot a's gamma (robot b's comes later).
    dir.write(
        "snapshots/pair.solve.snap",
        &stored.replacen("gamma: 0.750000", "gamma: 0.750750", 1),
    );
    dir
}

#[test]
fn comment_at_the_top_overrides_the_tolerance_of_its_scenario() {
    let strict = perturbed_solve("strict", "");
    strict.syncc(&["--artefacts", "solve"]).assert_code(1);
    let loose = perturbed_solve("loose", "// A looser test.\n// syncc-test: rtol = 1e-2\n");
    let run = loose.syncc(&["--artefacts", "solve", "--format", "json"]);
    run.assert_code(0);
    let json: serde_json::Value =
        serde_json::from_str(&run.stdout).unwrap_or_else(|e| panic!("{e}: {}", run.stdout));
    let pair = &json["files"][0]["artefacts"][0];
    assert_eq!(pair["tolerance"]["rtol"], 1e-2);
    assert_eq!(pair["numbers_within_tolerance"], 1);
    // The command line's tolerance is the default the comment overrides.
    strict
        .syncc(&["--artefacts", "solve", "--rtol", "1e-2"])
        .assert_code(0);
}

#[test]
fn settings_file_sets_tolerances_per_file_and_artefact() {
    let dir = perturbed_solve("config", "");
    dir.write(
        "syncc-test.toml",
        "[files.\"pair.sync\".solve]\nrtol = 1e-2\n",
    );
    dir.syncc(&["--artefacts", "solve"]).assert_code(0);
    dir.write("syncc-test.toml", "[files.\"pair.sync\"]\nartefacts = [\"check\"]\n[files.\"pair.sync\".solve]\nrtol = 1e-2\n");
    let run = dir.syncc(&["--artefacts", "solve"]);
    run.assert_code(1);
    assert!(
        run.stdout
            .contains("  solve        GONE     no longer produced"),
        "{}",
        run.shown()
    );
    assert!(
        run.stdout
            .contains("no longer produces `solve`: its test settings leave it out"),
        "{}",
        run.shown()
    );
}

#[test]
fn bad_settings_file_fails_the_files_it_governs() {
    let dir = accepted_pair("badconfig");
    dir.write(
        "syncc-test.toml",
        "rtol = 1e-4\n[files.\"gone.sync\"]\natol = 0\n[sim]\nrtoll = 1\n",
    );
    let run = dir.syncc(&["--artefacts", "check"]);
    run.assert_code(1);
    insta::assert_snapshot!(run.shown());
    dir.write("syncc-test.toml", "[files.\"gone.sync\"]\natol = 0\n");
    let run = dir.syncc(&["--artefacts", "check"]);
    run.assert_code(1);
    assert!(
        run.stdout.contains("sync::test::settings_unknown_file"),
        "{}",
        run.shown()
    );
}

#[cfg(unix)]
fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Makes `folder` read-only: a read-only tmpfs as root (root writes through
/// permission bits), permission bits otherwise. `None` when neither works.
#[cfg(target_os = "linux")]
struct ReadOnly {
    mount: Option<PathBuf>,
    folder: PathBuf,
}

#[cfg(target_os = "linux")]
impl ReadOnly {
    fn make(folder: &Path) -> Option<ReadOnly> {
        use std::os::unix::fs::PermissionsExt;
        if !is_root() {
            std::fs::set_permissions(folder, std::fs::Permissions::from_mode(0o555)).ok()?;
            return Some(ReadOnly {
                mount: None,
                folder: folder.to_path_buf(),
            });
        }
        // Move the contents aside, mount a tmpfs over the folder, copy them
        // back, and remount it read-only.
        let aside = folder.with_extension("aside");
        std::fs::rename(folder, &aside).ok()?;
        std::fs::create_dir(folder).ok()?;
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=4m", "tmpfs"])
            .arg(folder)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !mounted {
            let _ = std::fs::remove_dir(folder);
            let _ = std::fs::rename(&aside, folder);
            return None;
        }
        for entry in std::fs::read_dir(&aside).ok()?.filter_map(Result::ok) {
            std::fs::copy(entry.path(), folder.join(entry.file_name())).ok()?;
        }
        let _ = std::fs::remove_dir_all(&aside);
        let remounted = Command::new("mount")
            .args(["-o", "remount,ro"])
            .arg(folder)
            .status()
            .is_ok_and(|s| s.success());
        assert!(remounted, "cannot remount the tmpfs read-only");
        Some(ReadOnly {
            mount: Some(folder.to_path_buf()),
            folder: folder.to_path_buf(),
        })
    }
}

#[cfg(target_os = "linux")]
impl Drop for ReadOnly {
    fn drop(&mut self) {
        use std::os::unix::fs::PermissionsExt;
        match &self.mount {
            Some(m) => {
                let _ = Command::new("umount").arg(m).status();
            }
            None => {
                let _ =
                    std::fs::set_permissions(&self.folder, std::fs::Permissions::from_mode(0o755));
            }
        }
    }
}

/// The text of every file in `folder`, by name.
fn contents(dir: &Scratch, folder: &str) -> Vec<(String, String)> {
    dir.list(folder)
        .into_iter()
        .map(|name| {
            let text = dir.read(&format!("{folder}/{name}"));
            (name, text)
        })
        .collect()
}

#[cfg(target_os = "linux")]
#[test]
fn accept_into_a_read_only_snapshots_folder_changes_nothing_anywhere() {
    let dir = Scratch::new("readonly");
    for folder in ["a", "b"] {
        dir.write(&format!("{folder}/pendulum.sync"), PENDULUM);
        dir.write(
            &format!("{folder}/pair.sync"),
            &pendulum_pair("pair", "2 s"),
        );
    }
    dir.syncc(&["--artefacts", "check", "--accept"])
        .assert_code(0);
    for folder in ["a", "b"] {
        dir.write(
            &format!("{folder}/pair.sync"),
            &pendulum_pair("pair", "3 s"),
        );
    }
    let before_a = contents(&dir, "a/snapshots");
    let before_b = contents(&dir, "b/snapshots");
    let Some(read_only) = ReadOnly::make(&dir.path("b/snapshots")) else {
        eprintln!(
            "syncc_test: SKIPPED the read-only snapshots test: cannot make a read-only folder here"
        );
        return;
    };
    let run = dir.syncc(&["--artefacts", "check", "--accept"]);
    run.assert_code(1);
    assert!(
        run.stdout.contains("nothing was accepted: 1 of 2 snapshots cannot be written, and every stored snapshot is unchanged"),
        "{}",
        run.shown()
    );
    assert!(
        run.stdout
            .contains("cannot write `b/snapshots/pair.check.snap`"),
        "{}",
        run.shown()
    );
    assert!(
        run.stdout.ends_with("2 passed, 2 failed\n"),
        "{}",
        run.shown()
    );
    assert_eq!(
        contents(&dir, "a/snapshots"),
        before_a,
        "the writable folder is unchanged too"
    );
    assert_eq!(contents(&dir, "b/snapshots"), before_b);
    drop(read_only);
}

/// Two scenarios whose check summary changed, for the reviews.
fn two_changes(name: &str) -> Scratch {
    let dir = Scratch::new(name);
    dir.write("pendulum.sync", PENDULUM);
    for scenario in ["one", "two", "three"] {
        dir.write(&format!("{scenario}.sync"), &pendulum_pair(scenario, "2 s"));
    }
    dir.syncc(&["--artefacts", "check", "--accept"])
        .assert_code(0);
    for scenario in ["one", "two", "three"] {
        dir.write(&format!("{scenario}.sync"), &pendulum_pair(scenario, "3 s"));
    }
    dir
}

#[test]
fn review_reads_answers_from_standard_input() {
    let dir = two_changes("review-stdin");
    let old_three = dir.read("snapshots/three.check.snap");
    let old_two = dir.read("snapshots/two.check.snap");
    let mut child = dir
        .command(&["--artefacts", "check", "--review"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    if let Some(mut stdin) = child.stdin.take() {
        use std::io::Write as _;
        // `x` is no answer: the question stays; then accept, skip, reject.
        let _ = stdin.write_all(b"x\na\ns\nr\n");
    }
    let run = Run::of(child.wait_with_output().unwrap_or_else(|e| panic!("{e}")));
    run.assert_code(1);
    insta::assert_snapshot!(run.shown());
    assert!(
        dir.read("snapshots/one.check.snap")
            .contains("simulate    3 s"),
        "accepted"
    );
    assert!(!dir.exists("snapshots/one.check.snap.new"));
    assert_eq!(
        dir.read("snapshots/three.check.snap"),
        old_three,
        "skipped: unchanged"
    );
    assert!(
        dir.exists("snapshots/three.check.snap.new"),
        "skipped: pending"
    );
    assert_eq!(
        dir.read("snapshots/two.check.snap"),
        old_two,
        "rejected: unchanged"
    );
    assert!(
        !dir.exists("snapshots/two.check.snap.new"),
        "rejected: no pending file"
    );
}

#[test]
fn review_without_answers_skips_everything() {
    let dir = two_changes("review-eof");
    let run = dir.syncc(&["--artefacts", "check", "--review"]);
    run.assert_code(1);
    assert!(
        run.stdout.contains("skipped (and the rest)"),
        "{}",
        run.shown()
    );
    assert!(run.stdout.ends_with("3 snapshots pending (`.snap.new`): review with `syncc test --review`, or accept all with `syncc test --accept`\n1 passed, 3 failed\n"), "{}", run.shown());
}

#[cfg(unix)]
#[test]
fn review_on_a_terminal_takes_single_keys() {
    let dir = two_changes("review-pty");
    let mut command = Command::new(BIN);
    command
        .args(["test", "--artefacts", "check", "--review"])
        .current_dir(&dir.0)
        .env("NO_COLOR", "1")
        .env("TERM", "xterm");
    let mut session = rexpect::session::spawn_command(command, Some(60_000))
        .unwrap_or_else(|e| panic!("cannot start a pseudo-terminal: {e}"));
    let prompt = "accept (a), reject (r), skip (s), skip the rest (q)? ";
    for (key, echo) in [
        ("a", "accepted"),
        ("r", "rejected"),
        ("q", "skipped (and the rest)"),
    ] {
        session
            .exp_string(prompt)
            .unwrap_or_else(|e| panic!("no prompt: {e}"));
        session.send(key).unwrap_or_else(|e| panic!("{e}"));
        session.flush().unwrap_or_else(|e| panic!("{e}"));
        session
            .exp_string(echo)
            .unwrap_or_else(|e| panic!("no `{echo}`: {e}"));
    }
    let rest = session.exp_eof().unwrap_or_else(|e| panic!("{e}"));
    assert!(rest.contains("2 passed, 2 failed"), "{rest}");
    let status = session.process.wait().unwrap_or_else(|e| panic!("{e}"));
    assert!(
        matches!(status, rexpect::process::wait::WaitStatus::Exited(_, 1)),
        "{status:?}"
    );
    // In path order: one accepted, three rejected, two skipped.
    let has_new_duration = |name: &str| dir.read(name).contains("simulate    3 s");
    assert!(has_new_duration("snapshots/one.check.snap"));
    assert!(!has_new_duration("snapshots/three.check.snap"));
    assert!(!dir.exists("snapshots/three.check.snap.new"));
    assert!(dir.exists("snapshots/two.check.snap.new"));
}

#[test]
fn same_output_for_any_thread_count() {
    let dir = two_changes("threads");
    dir.write("broken.sync", "scenario broken {\n  robot a: Nowhere {}\n");
    let runs: Vec<Run> = ["1", "2", "5"]
        .iter()
        .map(|jobs| dir.syncc(&["--artefacts", "diagnostics,check,solve", "-j", jobs]))
        .collect();
    for run in &runs {
        run.assert_code(1);
        assert_eq!(run.stdout, runs[0].stdout);
    }
    let json: Vec<String> = ["1", "3"]
        .iter()
        .map(|jobs| dir.syncc(&["--format", "json", "-j", jobs]).stdout)
        .collect();
    assert_eq!(json[0], json[1]);
}

#[test]
fn json_output_describes_each_artefact() {
    let dir = two_changes("json");
    let run = dir.syncc(&["--artefacts", "check", "--format", "json"]);
    run.assert_code(1);
    let json: serde_json::Value =
        serde_json::from_str(&run.stdout).unwrap_or_else(|e| panic!("{e}: {}", run.stdout));
    assert_eq!(json["schema"], "syncc-test/1");
    assert_eq!(json["passed"], 1);
    assert_eq!(json["failed"], 3);
    let one = &json["files"][0];
    assert_eq!(one["path"], "one.sync");
    assert_eq!(one["kind"], "scenario");
    let check = &one["artefacts"][0];
    assert_eq!(check["status"], "changed");
    assert_eq!(check["action"], "pending");
    assert_eq!(check["snapshot"], "snapshots/one.check.snap");
    let hunk = &check["mismatch"]["hunks"][0];
    let delta = hunk["lines"]
        .as_array()
        .and_then(|l| l.iter().find(|l| l["kind"] == "delta"))
        .cloned()
        .unwrap_or_default();
    assert_eq!(delta["expected"], "2");
    assert_eq!(delta["actual"], "3");
    assert_eq!(check["mismatch"]["numbers_beyond"], 1);
    assert!(check["details"]
        .as_str()
        .is_some_and(|d| d.contains("-  simulate    2 s")));
}

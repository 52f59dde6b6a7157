//! Fault injection against the binary: `kill -9` at random points of
//! `syncc run`, concurrent runs on one target, full and read-only targets
//! (a small tmpfs where this machine lets us mount one, as root in CI;
//! `/dev/full` always), closed and full standard output for every
//! subcommand, the address-space limit, memory against the duration, and
//! `syncc fmt` on linked files.
//!
//! The kill trials use a fixed seed (override: `SYNCC_FAULT_SEED`) and
//! print it when they fail. Linux only (`/dev/full`, `/proc`, tmpfs).
#![cfg(target_os = "linux")]

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

#[path = "support/cli.rs"]
mod cli;
use cli::{example, path, scratch, text};

const BIN: &str = env!("CARGO_BIN_EXE_syncc");

fn command(args: &[&str]) -> Command {
    let mut command = Command::new(BIN);
    command.args(args).env("NO_COLOR", "1");
    command
}

fn syncc(args: &[&str]) -> Output {
    command(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run syncc: {e}"))
}

fn spawn(args: &[&str]) -> Child {
    command(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run syncc: {e}"))
}

/// Says something on the real standard error, past the test harness's
/// capture (for SKIPPED and measured figures).
fn say(message: &str) {
    let _ = writeln!(std::io::stderr(), "{message}");
}

fn assert_code(out: &Output, code: i32) {
    assert_eq!(
        out.status.code(),
        Some(code),
        "stdout: {}\nstderr: {}",
        text(&out.stdout),
        text(&out.stderr)
    );
}

/// The paper example simulated for `duration`.
fn scenario(dir: &Path, name: &str, duration: &str) -> String {
    let source = std::fs::read_to_string(example("paper.sync"))
        .unwrap_or_default()
        .replace("duration = 4 s", &format!("duration = {duration}"));
    assert!(source.contains(&format!("duration = {duration}")));
    let file = dir.join(format!("{name}.sync"));
    std::fs::write(&file, source).unwrap_or_else(|e| panic!("{e}"));
    path(&file)
}

/// A report's files and contents (`timings.txt` by name only: it is the
/// one file that differs between runs).
type Report = BTreeMap<String, Vec<u8>>;

fn read_report(dir: &Path) -> Option<Report> {
    let mut report = Report::new();
    for entry in std::fs::read_dir(dir).ok()? {
        let entry = entry.ok()?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type().ok()?.is_dir() {
            report.insert(format!("{name}/"), Vec::new());
            continue;
        }
        let contents = if name == "timings.txt" {
            Vec::new()
        } else {
            std::fs::read(entry.path()).ok()?
        };
        report.insert(name, contents);
    }
    Some(report)
}

/// Entries beside `target` left by syncc (staging, old trees).
fn leftovers(target: &Path) -> Vec<String> {
    let prefix = format!(
        ".{}.syncc-",
        target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    );
    let parent = target.parent().unwrap_or(Path::new("."));
    std::fs::read_dir(parent)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&prefix))
        .collect()
}

#[path = "support/splitmix.rs"]
mod splitmix;
/// The reproducible generator of the draws below.
use splitmix::SplitMix64 as Rng;

/// Two complete reference reports (different durations, so different
/// contents).
struct References {
    dir: PathBuf,
    sources: [String; 2],
    reports: [Report; 2],
}

fn references(name: &str) -> References {
    let dir = scratch("faults", name);
    let sources = [
        scenario(&dir, "old", "0.2 s"),
        scenario(&dir, "new", "0.3 s"),
    ];
    let mut reports = Vec::new();
    for (i, source) in sources.iter().enumerate() {
        let target = dir.join(format!("reference{i}"));
        assert_code(&syncc(&["run", source, "-o", &path(&target), "--quiet"]), 0);
        reports.push(read_report(&target).unwrap_or_default());
    }
    assert_ne!(reports[0], reports[1]);
    let reports: [Report; 2] = [reports.remove(0), reports.remove(0)];
    References {
        dir,
        sources,
        reports,
    }
}

/// The staging folder of process `pid` beside `target`, if it exists.
fn staging_of(target: &Path, pid: u32) -> Option<PathBuf> {
    let name = target.file_name()?.to_string_lossy().into_owned();
    let prefix = format!(".{name}.syncc-staging-{pid}-");
    std::fs::read_dir(target.parent()?)
        .ok()?
        .flatten()
        .find(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .map(|e| e.path())
}

/// Polls every millisecond until `ready` holds, the child exits or
/// `timeout` passes; whether the child is still running.
fn wait_for(child: &mut Child, timeout: Duration, mut ready: impl FnMut() -> bool) -> bool {
    let started = Instant::now();
    loop {
        if matches!(child.try_wait(), Ok(Some(_))) {
            return false;
        }
        if ready() || started.elapsed() >= timeout {
            return true;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Where a trial kills the run.
#[derive(Clone, Copy, Debug)]
enum KillPoint {
    /// After a random delay from the start.
    Anywhere,
    /// At a random moment after the staging folder appears (simulating,
    /// streaming the CSV, writing the files).
    WhileWriting,
    /// Within a few milliseconds of the marker being written, which comes
    /// right before the swap and the removal of the old tree.
    AtTheSwap,
}

#[test]
fn kill_nine_at_random_points_leaves_the_old_or_the_new_report() {
    const TRIALS: usize = 24;
    let seed = std::env::var("SYNCC_FAULT_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(17);
    let mut rng = Rng(seed);
    let refs = references("kill");
    let target = refs.dir.join("report");
    // A calibration run: how long a run takes, and when it starts writing.
    let started = Instant::now();
    let mut child = spawn(&["run", &refs.sources[0], "-o", &path(&target), "--quiet"]);
    let pid = child.id();
    wait_for(&mut child, Duration::from_secs(600), || {
        staging_of(&target, pid).is_some()
    });
    let staged_after = started.elapsed();
    let code = child.wait().ok().and_then(|s| s.code());
    assert_eq!(code, Some(0));
    let run = started.elapsed();
    let writing = run.saturating_sub(staged_after);
    let mut current = 0;
    // Outcomes: old report kept, new report in place though killed, run
    // finished before the kill.
    let mut outcomes = [0usize; 3];
    for trial in 0..TRIALS {
        let next = 1 - current;
        let point = [
            KillPoint::Anywhere,
            KillPoint::WhileWriting,
            KillPoint::AtTheSwap,
        ][trial % 3];
        let mut child = spawn(&["run", &refs.sources[next], "-o", &path(&target), "--quiet"]);
        let pid = child.id();
        let forever = Duration::from_secs(600);
        let running = match point {
            KillPoint::Anywhere => {
                let delay = Duration::from_secs_f64(rng.between(0.0, 1.1) * run.as_secs_f64());
                wait_for(&mut child, delay, || false)
            }
            KillPoint::WhileWriting => {
                wait_for(&mut child, forever, || staging_of(&target, pid).is_some())
                    && wait_for(
                        &mut child,
                        Duration::from_secs_f64(rng.between(0.0, 1.1) * writing.as_secs_f64()),
                        || false,
                    )
            }
            KillPoint::AtTheSwap => {
                let marker_written = || {
                    staging_of(&target, pid)
                        .and_then(|s| std::fs::metadata(s.join(".syncc-report")).ok())
                        .is_some_and(|m| m.len() > 0)
                };
                wait_for(&mut child, forever, marker_written)
                    && wait_for(
                        &mut child,
                        Duration::from_micros(rng.between(0.0, 5000.0) as u64),
                        || false,
                    )
            }
        };
        let _ = child.kill();
        let status = child.wait().ok().and_then(|s| s.code());
        let found = read_report(&target);
        let Some(which) = refs.reports.iter().position(|r| Some(r) == found.as_ref()) else {
            panic!(
                "trial {trial} (seed {seed}, {point:?}): the target is neither the old nor the new report: {:?}",
                found.map(|r| r.keys().cloned().collect::<Vec<_>>())
            );
        };
        let outcome = if which == current {
            0
        } else if running && status != Some(0) {
            1
        } else {
            2
        };
        outcomes[outcome] += 1;
        current = which;
    }
    // A run to the end removes every leftover of the killed ones.
    assert_code(
        &syncc(&["run", &refs.sources[0], "-o", &path(&target), "--quiet"]),
        0,
    );
    assert_eq!(leftovers(&target), Vec::<String>::new());
    say(&format!(
        "faults: {TRIALS} kill -9 trials (seed {seed}; a run {:.2} s, writing from {:.2} s): old report kept {}, new report in place though killed {}, run finished first {}",
        run.as_secs_f64(),
        staged_after.as_secs_f64(),
        outcomes[0],
        outcomes[1],
        outcomes[2]
    ));
    let _ = std::fs::remove_dir_all(&refs.dir);
}

#[test]
fn concurrent_runs_on_one_target_end_with_one_complete_report() {
    let refs = references("concurrent");
    let target = refs.dir.join("report");
    let children: Vec<Child> = (0..4)
        .map(|i| spawn(&["run", &refs.sources[i % 2], "-o", &path(&target), "--quiet"]))
        .collect();
    for mut child in children {
        let status = child.wait().ok().and_then(|s| s.code());
        assert_eq!(status, Some(0));
    }
    let found = read_report(&target);
    assert!(refs.reports.iter().any(|r| Some(r) == found.as_ref()));
    assert_eq!(leftovers(&target), Vec::<String>::new());
    let _ = std::fs::remove_dir_all(&refs.dir);
}

/// A tmpfs mounted for a test, unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, bytes: u64) -> Option<Tmpfs> {
        std::fs::create_dir_all(dir).ok()?;
        let ok = Command::new("mount")
            .args([
                "-t",
                "tmpfs",
                "-o",
                &format!("size={bytes}"),
                "tmpfs",
                &path(dir),
            ])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }

    fn remount_read_only(&self) {
        let ok = Command::new("mount")
            .args(["-o", "remount,ro", &path(&self.0)])
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "cannot remount the tmpfs read-only");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// The space a report takes on a tmpfs (whole pages).
fn pages(report: &Report) -> u64 {
    report
        .values()
        .map(|c| (c.len() as u64).div_ceil(4096).max(1) * 4096)
        .sum()
}

#[test]
fn full_and_read_only_targets_fail_cleanly_and_keep_the_old_report() {
    let refs = references("tmpfs");
    let size = pages(&refs.reports[1]);
    // Room for one report and half of another.
    let Some(mount) = Tmpfs::mount(&refs.dir.join("mnt"), size * 3 / 2) else {
        say("faults: SKIPPED the tmpfs tests (cannot mount a tmpfs here: not root?); the /dev/full tests still run");
        return;
    };
    let target = mount.0.join("report");
    assert_code(
        &syncc(&["run", &refs.sources[0], "-o", &path(&target), "--quiet"]),
        0,
    );
    let old = read_report(&target);
    assert_eq!(old.as_ref(), Some(&refs.reports[0]));

    let out = syncc(&["run", &refs.sources[1], "-o", &path(&target), "--quiet"]);
    assert_code(&out, 1);
    let stderr = text(&out.stderr);
    assert!(stderr.contains("sync::cli::write"), "{stderr}");
    assert!(stderr.contains("no space left on device"), "{stderr}");
    assert_eq!(
        read_report(&target),
        old,
        "a full disk changed the old report"
    );
    assert_eq!(leftovers(&target), Vec::<String>::new());

    // Fill what is left, then a CSV cannot be written either.
    let filler = mount.0.join("filler");
    if let Ok(mut f) = std::fs::File::create(&filler) {
        let block = vec![0u8; 4096];
        while f.write_all(&block).is_ok() {}
    }
    let csv = mount.0.join("big.csv");
    let out = syncc(&[
        "simulate",
        &refs.sources[1],
        "--quiet",
        "--csv",
        &path(&csv),
    ]);
    assert_code(&out, 1);
    assert!(text(&out.stderr).contains("no space left on device"));
    assert!(!csv.exists());
    assert_eq!(leftovers(&csv), Vec::<String>::new());

    std::fs::remove_file(&filler).unwrap_or_else(|e| panic!("{e}"));
    mount.remount_read_only();
    let out = syncc(&["run", &refs.sources[1], "-o", &path(&target), "--quiet"]);
    assert_code(&out, 1);
    let stderr = text(&out.stderr);
    assert!(stderr.contains("read-only file system"), "{stderr}");
    assert_eq!(read_report(&target), old);
    drop(mount);
    let _ = std::fs::remove_dir_all(&refs.dir);
}

#[test]
fn outputs_to_dev_full_are_write_errors() {
    let paper = example("paper.sync");
    for args in [
        &["lmi", &paper, "-o", "/dev/full"][..],
        &["simulate", &paper, "--quiet", "--csv", "/dev/full"],
        &["simulate", &paper, "--quiet", "--plot", "/dev/full"],
    ] {
        let out = syncc(args);
        assert_code(&out, 1);
        let stderr = text(&out.stderr);
        assert!(stderr.contains("sync::cli::write"), "{args:?}: {stderr}");
        assert!(
            stderr.contains("no space left on device"),
            "{args:?}: {stderr}"
        );
    }
}

/// Every subcommand, with arguments that print something on stdout.
fn every_subcommand(dir: &Path) -> Vec<Vec<String>> {
    let paper = example("paper.sync");
    let unformatted = dir.join("unformatted.sync");
    std::fs::write(&unformatted, "scenario   s {\n}\n").unwrap_or_else(|e| panic!("{e}"));
    let short = scenario(dir, "short", "0.2 s");
    let report = path(&dir.join("report"));
    [
        vec!["check", &paper],
        vec!["vertices", &paper],
        vec!["vertices", &paper, "--format", "json"],
        vec!["lmi", &paper],
        vec!["lmi", &paper, "--format", "json"],
        vec!["lmi", &paper, "--format", "sdpa"],
        vec!["solve", &paper],
        vec!["simulate", &short, "--quiet"],
        vec!["simulate", &short, "--quiet", "--format", "json"],
        vec!["run", &short, "-o", &report, "--quiet"],
        vec!["fmt", "--check", &path(&unformatted)],
        vec!["--help"],
        vec!["--version"],
    ]
    .into_iter()
    .map(|args| args.into_iter().map(str::to_owned).collect())
    .collect()
}

#[test]
fn a_closed_stdout_ends_every_subcommand_quietly_with_141() {
    let dir = scratch("faults", "pipe");
    for args in every_subcommand(&dir) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        // A pipe whose reader is gone before syncc starts.
        let (reader, writer) = rustix::pipe::pipe().unwrap_or_else(|e| panic!("pipe: {e}"));
        drop(reader);
        let out = command(&args)
            .stdout(Stdio::from(writer))
            .output()
            .unwrap_or_else(|e| panic!("cannot run syncc: {e}"));
        assert_code(&out, 141);
        assert_eq!(text(&out.stderr), "", "{args:?}");
    }
    // A CSV written to standard output, closed: quiet too.
    let short = scenario(&dir, "short", "0.2 s");
    let (reader, writer) = rustix::pipe::pipe().unwrap_or_else(|e| panic!("pipe: {e}"));
    drop(reader);
    let out = command(&["simulate", &short, "--quiet", "--csv", "/dev/stdout"])
        .stdout(Stdio::from(writer))
        .output()
        .unwrap_or_else(|e| panic!("cannot run syncc: {e}"));
    assert_code(&out, 141);
    assert_eq!(text(&out.stderr), "");
    // `run` had written its report before it printed the summary.
    assert!(dir.join("report/report.json").is_file());
    // The shell pipeline of the issue.
    let out = Command::new("bash")
        .args([
            "-c",
            "\"$0\" lmi \"$1\" | head -1 >/dev/null; echo \"${PIPESTATUS[0]}\"",
            BIN,
            &example("paper.sync"),
        ])
        .output()
        .unwrap_or_else(|e| panic!("cannot run bash: {e}"));
    assert_eq!(text(&out.stdout).trim(), "141");
    assert_eq!(text(&out.stderr), "");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_full_stdout_is_a_coded_error_for_every_subcommand() {
    let dir = scratch("faults", "stdout-full");
    for args in every_subcommand(&dir) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap_or_else(|e| panic!("cannot open /dev/full: {e}"));
        let out = command(&args)
            .stdout(full)
            .output()
            .unwrap_or_else(|e| panic!("cannot run syncc: {e}"));
        assert_code(&out, 1);
        let stderr = text(&out.stderr);
        assert!(stderr.contains("sync::cli::stdout"), "{args:?}: {stderr}");
        assert!(
            stderr.contains("no space left on device"),
            "{args:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn every_subcommand_runs_under_a_400_mb_address_space_limit() {
    let dir = scratch("faults", "ulimit");
    let short = scenario(&dir, "short", "0.2 s");
    let report = path(&dir.join("report"));
    let paper = example("paper.sync");
    let formatted = path(&dir.join("formatted.sync"));
    std::fs::write(&formatted, "scenario   s {\n}\n").unwrap_or_else(|e| panic!("{e}"));
    for args in [
        vec!["fmt", formatted.as_str()],
        vec!["fmt", "--check", &formatted],
        vec!["check", &paper],
        vec!["vertices", &paper],
        vec!["lmi", &paper],
        vec!["solve", &paper],
        vec!["simulate", &short, "--quiet"],
        vec!["run", &short, "-o", &report, "--quiet"],
    ] {
        let mut limited = Command::new("sh");
        limited
            .args(["-c", "ulimit -v 400000 && exec \"$0\" \"$@\"", BIN])
            .args(&args)
            .env("NO_COLOR", "1");
        let out = limited
            .output()
            .unwrap_or_else(|e| panic!("cannot run sh: {e}"));
        assert_code(&out, 0);
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// The largest resident set of a running child (kB), polled from
/// `/proc/PID/status` until it exits.
#[cfg(target_os = "linux")]
fn peak_memory(mut child: Child) -> (u64, Option<i32>) {
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Ok(status) = std::fs::read_to_string(&status_file) {
            let hwm = status
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok());
            peak = peak.max(hwm.unwrap_or(0));
        }
        if let Ok(Some(status)) = child.try_wait() {
            return (peak, status.code());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The trajectory CSV streams to the staging folder: a run 25 times as long
/// (a 25 times larger CSV: 3 MB against 120 kB) needs no more memory.
#[cfg(target_os = "linux")]
#[test]
fn run_memory_does_not_grow_with_the_duration() {
    let dir = scratch("faults", "memory");
    let mut peaks = Vec::new();
    // Both runs are well past the figure's sample cap (`MAX_FIGURE_SAMPLES`
    // in src/cli/figure.rs: 8,192 samples, 8.2 s at the example's 1 ms step),
    // where the peak has settled (measured with the debug binary: 24.6 MB at
    // 10 s, 25.4 MB at 40 s, 26.4 MB at 160 s, while the CSV grows 16-fold),
    // so the only memory a longer run could add is a kept trajectory.
    for (name, duration) in [("short", "40 s"), ("long", "160 s")] {
        let source = scenario(&dir, name, duration);
        let target = dir.join(name);
        let child = spawn(&["run", &source, "-o", &path(&target), "--quiet"]);
        let (peak, code) = peak_memory(child);
        assert_eq!(code, Some(0));
        let csv = std::fs::metadata(target.join("trajectories.csv"))
            .map(|m| m.len())
            .unwrap_or(0);
        peaks.push((peak, csv));
    }
    let ((short, short_csv), (long, long_csv)) = (peaks[0], peaks[1]);
    say(&format!(
        "faults: peak RSS {short} kB with a {short_csv}-byte CSV, {long} kB with a {long_csv}-byte CSV"
    ));
    assert!(long_csv > 3 * short_csv);
    // Far less than the CSV's growth: it is not kept in memory.
    let growth = long.saturating_sub(short) * 1024;
    assert!(
        growth < (long_csv - short_csv) / 4,
        "memory grew by {growth} bytes for {} more bytes of CSV",
        long_csv - short_csv
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[cfg(unix)]
#[test]
fn fmt_writes_through_a_symlink_and_keeps_mode_and_hard_links() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let dir = scratch("faults", "fmt-links");
    let unformatted = "scenario   s {\n}\n";
    let formatted = "scenario s {}\n";
    let real = dir.join("real.sync");
    std::fs::write(&real, unformatted).unwrap_or_else(|e| panic!("{e}"));
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640))
        .unwrap_or_else(|e| panic!("{e}"));
    let link = dir.join("link.sync");
    std::os::unix::fs::symlink("real.sync", &link).unwrap_or_else(|e| panic!("{e}"));
    assert_code(&syncc(&["fmt", &path(&link)]), 0);
    assert!(std::fs::symlink_metadata(&link).is_ok_and(|m| m.file_type().is_symlink()));
    assert_eq!(
        std::fs::read_to_string(&real).unwrap_or_default(),
        formatted
    );
    let mode = std::fs::metadata(&real).map(|m| m.permissions().mode() & 0o777);
    assert!(matches!(mode, Ok(0o640)), "{mode:?}");

    let (a, b) = (dir.join("a.sync"), dir.join("b.sync"));
    std::fs::write(&a, unformatted).unwrap_or_else(|e| panic!("{e}"));
    std::fs::hard_link(&a, &b).unwrap_or_else(|e| panic!("{e}"));
    let inode = std::fs::metadata(&a).map(|m| m.ino()).unwrap_or_default();
    assert_code(&syncc(&["fmt", &path(&a)]), 0);
    for name in [&a, &b] {
        assert_eq!(std::fs::read_to_string(name).unwrap_or_default(), formatted);
        let meta = std::fs::metadata(name).map(|m| (m.ino(), m.nlink())).ok();
        assert_eq!(meta, Some((inode, 2)));
    }
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["a.sync", "b.sync", "link.sync", "real.sync"]);
    let _ = std::fs::remove_dir_all(dir);
}

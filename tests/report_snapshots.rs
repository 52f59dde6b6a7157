//! Snapshots of the text parts of the whole report for every example, so
//! that any change in a generated problem, a gain, a certificate or a
//! metric shows up in review.

use std::process::Command;

fn run_report(example: &str) -> String {
    let stem = std::path::Path::new(example)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("x");
    let dir = std::env::temp_dir().join(format!("syncc-report-{stem}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_syncc"))
        .args([
            "run",
            example,
            "-o",
            dir.to_str().unwrap_or_default(),
            "--quiet",
        ])
        .output()
        .unwrap_or_else(|e| panic!("cannot run syncc: {e}"));
    assert!(
        matches!(out.status.code(), Some(0 | 2)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = std::fs::read_to_string(dir.join("report.md"))
        .unwrap_or_else(|e| panic!("no report.md: {e}"));
    let _ = std::fs::remove_dir_all(&dir);
    let stdout =
        String::from_utf8_lossy(&out.stdout).replace(dir.to_str().unwrap_or_default(), "<DIR>");
    format!("$ syncc run {example} -o <DIR>\n{stdout}\n----- report.md\n{report}")
}

#[test]
fn report_of_the_paper_example() {
    insta::assert_snapshot!(run_report("examples/paper.sync"));
}

#[test]
fn report_of_the_printed_paper_gains() {
    insta::assert_snapshot!(run_report("examples/paper-printed-gains.sync"));
}

#[test]
fn report_of_the_ring_of_six() {
    insta::assert_snapshot!(run_report("examples/ring6.sync"));
}

#[test]
fn report_of_the_planar3_star() {
    insta::assert_snapshot!(run_report("examples/planar3-star.sync"));
}

#[test]
fn vertices_of_the_paper_arm() {
    let out = Command::new(env!("CARGO_BIN_EXE_syncc"))
        .args(["vertices", "examples/paper.sync", "--robot", "arm1"])
        .output()
        .unwrap_or_else(|e| panic!("cannot run syncc: {e}"));
    insta::assert_snapshot!(String::from_utf8_lossy(&out.stdout));
}

//! Whole-file cases of the stages after the check: every
//! `tests/cases/solve/*.sync` goes through `syncc solve`, and its exit code,
//! stdout and stderr (no colour, width 80) are snapshotted with the source.

use std::process::Command;

#[test]
fn solve_cases() {
    insta::glob!("cases/solve/*.sync", |path| {
        let source = std::fs::read_to_string(path).unwrap_or_default();
        let relative = path
            .strip_prefix(env!("CARGO_MANIFEST_DIR"))
            .unwrap_or(path);
        let out = Command::new(env!("CARGO_BIN_EXE_syncc"))
            .arg("solve")
            .arg(relative)
            .env("NO_COLOR", "1")
            .env("COLUMNS", "80")
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap_or_else(|e| panic!("cannot run syncc: {e}"));
        let stderr = String::from_utf8_lossy(&out.stderr);
        insta::assert_snapshot!(format!(
            "{source}\n----- exit {:?}\n----- stdout\n{}\n----- stderr\n{stderr}",
            out.status.code(),
            String::from_utf8_lossy(&out.stdout),
        ));
    });
}

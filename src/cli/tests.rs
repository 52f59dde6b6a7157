//! Unit tests of the command line's own logic: argument checks, the
//! worker's panic handling. (The binary end to end: `tests/cli_outputs.rs`
//! and `tests/faults.rs`.)

use super::*;

const PLAIN: RenderOptions = RenderOptions {
    width: 80,
    color: false,
};

fn usage_code(args: &[&str]) -> Option<u8> {
    Cli::try_parse_from(args).err().map(|e| usage(&e))
}

#[test]
fn usage_errors_exit_64_never_2() {
    for args in [
        &["syncc", "bogus"][..],
        &["syncc", "check"],
        &["syncc", "lmi", "f.sync", "--format", "xml"],
        &["syncc", "simulate", "f.sync", "--every", "-1"],
        &["syncc", "simulate", "f.sync", "--every", "0"],
        &["syncc"],
    ] {
        assert_eq!(usage_code(args), Some(EXIT_USAGE), "{args:?}");
    }
}

#[test]
fn every_must_be_at_least_one() {
    assert_eq!(parse_every("1"), Ok(1));
    assert_eq!(parse_every("10"), Ok(10));
    assert!(parse_every("0").is_err_and(|m| m.contains("at least 1, found 0")));
    assert!(parse_every("-1").is_err());
}

#[test]
fn auto_colour_needs_a_terminal() {
    assert!(!colour(Color::Auto, false));
    assert!(colour(Color::Always, false));
    assert!(!colour(Color::Never, true));
}

#[test]
fn the_worker_returns_its_exit_code() {
    assert_eq!(guarded(|| 3, PLAIN, false), 3);
}

#[test]
fn a_panic_in_the_worker_or_its_threads_is_an_internal_error() {
    panic::install();
    let before = panic::count();
    assert_eq!(
        guarded(|| panic!("boom in the worker"), PLAIN, false),
        EXIT_INTERNAL
    );
    let nested = || {
        let inner = std::thread::spawn(|| -> u8 { panic!("boom in a thread") });
        inner
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e))
    };
    assert_eq!(guarded(nested, PLAIN, false), EXIT_INTERNAL);
    assert!(panic::count() >= before + 2);
    let text = error::render(&panic::internal_error(), PLAIN);
    assert!(text.contains("sync::cli::internal"), "{text}");
    // Back to the default hook, which the test harness reports through.
    drop(std::panic::take_hook());
    assert!(
        text.contains("this is a bug in syncc, please report it: boom in a thread"),
        "{text}"
    );
}

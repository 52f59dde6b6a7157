//! The `syncc` command line: the only module that touches files, the
//! terminal and the clock.
//!
//! Exit codes, for every subcommand: 0 success, 1 input error (diagnostics
//! printed), 2 LMIs infeasible or violated, 3 simulation failed; 101 (a
//! panic) is always a bug.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}

//! The LMI stage: Theorem 2's linear matrix inequalities for each robot, as
//! data ([`LmiProgram`]), their emission (text, JSON, SDPA sparse), their solve
//! with Clarabel, syncc's own certificate (extreme eigenvalues with nalgebra),
//! verification of given gains, and infeasibility explanations.
//!
//! Owns: `src/lmi.rs`, `src/lmi/**`. Inputs are plain numbers
//! ([`RobotLmiInput`]); the front end and the polytope stage produce them.
//!
//! Two stages per robot (docs/paper.md §4): stage 1 in H with (18) and (20) at every
//! vertex; stage 2 in Ks with (19) for the robot's degree, H fixed from stage
//! 1 (or given). Every LMI carries the margin eps (`<= -eps I` / `>= eps I`).
//! See `docs/lmi-format.md` for the objectives, the margin semantics and the
//! emitted formats.

pub mod emit;
pub mod error;
pub mod input;
pub mod program;
pub mod redundant;
pub mod run;
pub mod size;
pub mod solution;
pub mod solve;
pub mod standard;

pub use emit::{
    parse_sdpa, problems_json, problems_json_text, problems_sdpa, problems_text, program_json,
    program_sdpa, program_text, programs_json, programs_json_text, programs_sdpa, programs_text,
    stage_json, stage_sdpa, stage_text, ProblemPrograms,
};
pub use error::{LmiError, SolverFailure};
pub use input::{
    CubeInput, Objective, RobotLmiInput, UncertaintyChoice, VertexInput, DEFAULT_GAIN_CAP,
    DEFAULT_MARGIN, DEFAULT_SLACK_CAP, GAIN_BACKOFF, GAMMA_BACKOFF,
};
pub use program::{
    build_stage1, build_stage2, build_stage2_in, stage1_program, stage2_program, stage2_program_in,
    with_full_19, E19Form, Equation, GainBound, Gamma2, Lmi, LmiProgram, Sense, StageGoal,
    StageProgram, Unknown, UnknownKind,
};
pub use run::{
    certify_stage, clarabel_runs, dedup_plan, problem_classes, solve_all, solve_robot,
    SolveOptions, Solved,
};
pub use size::{check_size, estimate, StageSize, MAX_SOLVE_BYTES};
pub use solution::{
    named_classes, solutions_json, solutions_text, Conservatism, Infeasibility, InstanceWeight,
    LmiCheck, ProblemClass, RobotSolution, SolverRun, Source, Status, Suggestion,
    UncertaintyReport,
};
pub use standard::{standard_form, BlockKind, StandardForm, StdBlock};

/// Make sure the selected BLAS/LAPACK ([`crate::blas_backend`]) is linked
/// before Clarabel's SDP code (cones larger than 3) runs.
pub(crate) fn link_lapack() {
    crate::blas_backend::ensure_linked();
}

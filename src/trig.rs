//! syncc's sine and cosine: the one owner of `sin`/`cos` for every
//! evaluation of a compiled model (the tape of `src/symbolic/tape.rs`, its
//! scalar and lane runs), of the symbolic evaluator and of the simulated
//! reference signals and disturbances.
//!
//! Every function here returns, bit for bit, what the pure-Rust `libm`
//! crate (a port of musl, itself FreeBSD's msun) returns for `libm::sin` and
//! `libm::cos`, so the numbers of a simulation are the same on every
//! platform and every build (the platform's libm may differ in the last
//! bit). musl documents these as "nearly rounded": below one ulp of error
//! (docs/simulate.md, "Trigonometry").
//!
//! A lane evaluation (the tape's `run_lanes_in`) calls these once per lane:
//! measured on the default x86-64 target (SSE2, 2 doubles per vector), that
//! is faster than a branch-free port of musl's kernels over the lanes, which
//! computes both kernels for every lane (docs/simulate.md has the figures;
//! the port is in the history of this file, commit 6eff1f5). A scalar and a
//! lane evaluation of one value agree because both are these functions.

/// `sin x`, bit for bit `libm::sin(x)`.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// `cos x`, bit for bit `libm::cos(x)`.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(sin x, cos x)`, bit for bit `(libm::sin(x), libm::cos(x))`: `libm`'s
/// `sincos` reduces the argument once and gives the same two values
/// (`tests/trig.rs` checks it).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

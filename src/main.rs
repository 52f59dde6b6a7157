//! The `syncc` command line.
fn main() {}

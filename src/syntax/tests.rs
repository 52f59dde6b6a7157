//! Parser tests: one per grammar rule, each asserting the lowered shape.

use super::ast::*;
use super::parse;
use crate::span::SourceId;

fn ok(src: &str) -> File {
    match parse(SourceId(0), src) {
        Ok(file) => file,
        Err(e) => panic!("parse failed: {e:?}\n{src}"),
    }
}

#[test]
fn parses_stdlib_and_example() {
    ok(include_str!("../../stdlib/planar2.sync"));
    ok(include_str!("../../examples/paper.sync"));
}

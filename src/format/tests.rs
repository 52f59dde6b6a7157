use super::*;

fn fmt(text: &str) -> String {
    match format_source(text) {
        Ok(t) => t,
        Err(e) => panic!("formatting failed: {e}"),
    }
}

/// Formats the expression `e` as the value of a `let`.
fn fmt_expr(e: &str) -> String {
    let out = fmt(&format!("model M {{ let x = {e} }}"));
    out.lines()
        .find_map(|l| l.trim().strip_prefix("let x = "))
        .unwrap_or_default()
        .to_owned()
}

#[test]
fn empty_file_stays_empty() {
    assert_eq!(fmt(""), "");
    assert_eq!(fmt("  \n\n"), "");
}

#[test]
fn comment_only_file_keeps_its_comments() {
    assert_eq!(fmt("// a\n\n\n/* b */  \n"), "// a\n\n/* b */\n");
}

#[test]
fn syntax_errors_are_returned() {
    assert!(format_source("scenario {").is_err());
    assert!(format_source("model M { let x = }").is_err());
}

#[test]
fn minimal_parentheses_follow_the_operator_table() {
    assert_eq!(fmt_expr("((a + b)) * c"), "(a + b) * c");
    assert_eq!(fmt_expr("a + (b * c)"), "a + b * c");
    assert_eq!(fmt_expr("a - (b - c)"), "a - (b - c)");
    assert_eq!(fmt_expr("(a - b) - c"), "a - b - c");
    assert_eq!(fmt_expr("a / (b * c)"), "a / (b * c)");
    assert_eq!(fmt_expr("(a ^ b) ^ c"), "(a^b)^c");
    assert_eq!(fmt_expr("a ^ (b ^ c)"), "a^b^c");
    assert_eq!(fmt_expr("-(a ^ 2)"), "-a^2");
    assert_eq!(fmt_expr("(-a) ^ 2"), "(-a)^2");
    assert_eq!(fmt_expr("-(a * b)"), "-(a * b)");
    assert_eq!(fmt_expr("(-a) * b"), "-a * b");
    assert_eq!(fmt_expr("a * (-b)"), "a * -b");
    assert_eq!(fmt_expr("-(-a)"), "-(-a)");
    assert_eq!(fmt_expr("a - (-b)"), "a - -b");
    assert_eq!(fmt_expr("a ^ (-b)"), "a^(-b)");
    assert_eq!(fmt_expr("(q1 + q2)'"), "(q1 + q2)'");
    assert_eq!(fmt_expr("(q1')"), "q1'");
    assert_eq!(fmt_expr("q1' ^ 2"), "q1'^2");
}

#[test]
fn units_stay_attached_to_their_numbers() {
    assert_eq!(fmt_expr("(2 m) ^ 2"), "(2 m)^2");
    assert_eq!(fmt_expr("2 m^2"), "2 m^2");
    assert_eq!(fmt_expr("(2 m) / s"), "(2 m) / s");
    assert_eq!(fmt_expr("a * (2 m) / s"), "(a * 2 m) / s");
    assert_eq!(fmt_expr("9.8 m / s^2"), "9.8 m/s^2");
    assert_eq!(fmt_expr("1 kg  m^2 / s"), "1 kg m^2/s");
    assert_eq!(fmt_expr("3 s^-1"), "3 s^-1");
    assert_eq!(fmt_expr("6  I"), "6 I");
}

#[test]
fn numbers_keep_their_written_form() {
    assert_eq!(fmt_expr("0.45"), "0.45");
    assert_eq!(fmt_expr("1e-6"), "1e-6");
    assert_eq!(fmt_expr("7E+2"), "7E+2");
    assert_eq!(fmt_expr(".5"), ".5");
    assert_eq!(fmt_expr("3."), "3.");
    assert_eq!(fmt_expr("12.50 kg"), "12.50 kg");
    assert_eq!(fmt_expr("((  /* x */ 2))"), "2");
}

#[test]
fn comments_inside_a_line_move_before_it() {
    let out = fmt("model M { let x = a + /* inner */ b }");
    assert_eq!(out, "model M {\n  /* inner */\n  let x = a + b\n}\n");
}

#[test]
fn trailing_comments_stay_on_their_line() {
    let out = fmt("model M {\n  param m: kg // mass\n  param length: m /* l */\n}\n");
    assert_eq!(
        out,
        "model M {\n  param m: kg      // mass\n  param length: m  /* l */\n}\n"
    );
}

#[test]
fn long_lists_break_one_element_per_line() {
    let row = (0..30)
        .map(|i| format!("a{i}"))
        .collect::<Vec<_>>()
        .join(", ");
    let out = fmt(&format!("model M {{ let x = [{row}] }}"));
    assert!(out.lines().all(|l| l.len() <= MAX_WIDTH), "{out}");
    assert!(out.contains("    a29,\n  ]\n"), "{out}");
}

#[test]
fn snapshot_messy_scenario() {
    let src = r#"use std::planar2::Planar2 scenario s{robot a:Planar2{m1=11 kg est 11.5 kg in[10,12]kg x0=[80 deg,10 deg] lc1=0.3 m} robot bb:Planar2{m1=8 kg +- 5%   controller{K=8 I}}
graph complete(a,bb) controller{gamma=0.75 K=6 I beta=40 I} reference=[40 deg*sin(2*pi*t/1 s),20 deg*sin(2*pi*t/1 s)] simulate{duration=4 s step=1 ms method=rk4}}"#;
    insta::assert_snapshot!(fmt(src));
}

#[test]
fn snapshot_messy_model_with_comments() {
    let src = r#"// A model header comment.
model  Arm{joints q1,q2 // the joints
param m1:kg
param l1 : m   /* length */


// Derived quantities.
const g=9.8 m/s^2
let h=m1*l1*((sin(q2)))
inertia=[[m1*l1^2+h,h],// first row
[h,m1*l1^2]]
coriolis=[[-h*q2',-h*(q1'+q2')],[h*q1',0 kg m^2/s]]
gravity=auto}
// trailing file comment
"#;
    insta::assert_snapshot!(fmt(src));
}

#[test]
fn snapshot_graph_forms() {
    let src = "scenario g { graph { a -- b -- c  ring(a, b, c) } graph complete(a,b) graph a--b graph {} }";
    insta::assert_snapshot!(fmt(src));
}

#[test]
fn snapshot_disturbance_and_fleet() {
    let src = "scenario d { fleet arm[6]: Planar2 { m1 = 1 kg } disturbance arm = [0.2 N m * sin(2 * pi * t / 0.5 s), 0 N m, noise(sigma: 0.05 N m, hold: 10 ms, seed: 3)] robot e: Planar2 {} }";
    insta::assert_snapshot!(fmt(src));
}

#[test]
fn empty_blocks_print_as_braces() {
    assert_eq!(fmt("model M{ }"), "model M {}\n");
    assert_eq!(fmt("scenario s{}"), "scenario s {}\n");
    assert_eq!(fmt("model M{ // c\n}"), "model M {  // c\n}\n");
    assert_eq!(
        fmt("scenario s { controller {} simulate { } }"),
        "scenario s {\n  controller {}\n  simulate {}\n}\n"
    );
}

#[test]
fn crlf_input_formats_to_lf() {
    assert_eq!(
        fmt("model M {\r\n  param m: kg // mass\r\n}\r\n"),
        "model M {\n  param m: kg  // mass\n}\n"
    );
}

#[test]
fn plus_minus_keeps_its_spelling() {
    let out = fmt("scenario s { robot a: P {\n m = 1 kg ± 10%  l = 2 m +- 0.1 m } }");
    assert!(out.contains("m = 1 kg  ± 10%\n"), "{out}");
    assert!(out.contains("l = 2 m   +- 0.1 m\n"), "{out}");
    let out = fmt("scenario s { robot a: P { m = 1 kg ± 10%  l = 2 m +- 0.1 m } }");
    assert!(
        out.contains("{ m = 1 kg  ± 10%  l = 2 m  +- 0.1 m }\n"),
        "{out}"
    );
}

#[test]
fn trailing_comments_align_only_at_one_indentation() {
    let out = fmt("scenario s { robot a: P { x0 = [1, // one\n 2] // list\n } // robot\n }");
    assert!(out.contains("  ]  // list\n  }  // robot\n"), "{out}");
}

#[test]
fn strings_are_not_comments() {
    assert_eq!(fmt("use   \"./a//b.sync\"\n"), "use \"./a//b.sync\"\n");
}

#[test]
fn snapshot_long_sums_and_matrices() {
    let src = "model Planar3 { joints q1, q2, q3 param m1: kg param m2: kg param m3: kg param l1: m param l2: m param lc2: m param lc3: m
let c2 = cos(q2) let c3 = cos(q3) let c23 = cos(q2 + q3)
let a11 = m1 * lc2^2 + m2 * (l1^2 + lc2^2 + 2 * l1 * lc2 * c2) + m3 * (l1^2 + l2^2 + lc3^2 + 2 * l1 * l2 * c2 + 2 * l1 * lc3 * c23 + 2 * l2 * lc3 * c3) - m1 * l1
inertia = [[a11, m2 * l1 * lc2 * c2 + m3 * l1 * l2 * c2, m3 * l1 * lc3 * c23], [m2 * l1 * lc2 * c2 + m3 * l1 * l2 * c2, m2 * lc2^2 + m3 * l2^2, m3 * l2 * lc3 * c3], [m3 * l1 * lc3 * c23, m3 * l2 * lc3 * c3, m3 * lc3^2]]
gravity = auto }";
    insta::assert_snapshot!(fmt(src));
}

#[test]
fn scaled_sums_break_inside_their_parentheses() {
    let terms = (0..12)
        .map(|i| format!("m{i} * sin(q{i})"))
        .collect::<Vec<_>>()
        .join(" + ");
    let out = fmt(&format!("model M {{ potential = g * ({terms}) }}"));
    assert!(out.lines().all(|l| l.len() <= MAX_WIDTH), "{out}");
    assert!(out.contains("  potential = g * (m0 * sin(q0)"), "{out}");
    assert!(out.contains("      + m11 * sin(q11))\n"), "{out}");
}

//! Robustness of the front end (`syncc::check::check_text`): no input makes
//! it panic or overflow the stack, and every failure is a clean diagnostic —
//! a `sync::` code, a span inside the file it names, labels inside that file,
//! and a report that renders.
//!
//! Property tests feed it random bytes, token soup, mutations of the paper
//! example and the standard library, and structurally generated scenarios;
//! deterministic tests cover the extremes (deep nesting, long chains, size
//! limits, odd encodings) on a thread with a 2 MiB stack, the default for
//! test threads, so that the library itself is shown safe without the
//! binary's large worker stack. The last tests run the built binary.
//!
//! Tests whose comment starts with `BUG:` document a defect found here: they
//! assert what holds today at a size that passes, and the comment gives the
//! input that fails.

use miette::Diagnostic;
use proptest::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::process::Command;
use syncc::check::{check_text, summary, FrontendError};
use syncc::diag::{render_all, Located, RenderOptions};
use syncc::source::{MemoryFiles, SourceMap};
use syncc::span::{SourceId, Span};
use syncc::syntax::{SyntaxError, MAX_SOURCE_BYTES};

const PAPER: &str = include_str!("../examples/paper.sync");
const PLANAR2: &str = include_str!("../stdlib/planar2.sync");

/// The stack size of a default test thread; the library must be safe on it.
const SMALL_STACK: usize = 2 * 1024 * 1024;

// ------------------------------------------------------------ harness --

/// What a check produced, once every robustness invariant held.
#[derive(Debug)]
enum Outcome {
    /// The file checked; the summary `syncc check` prints, and the codes of
    /// the warnings.
    Checked {
        summary: String,
        warnings: Vec<String>,
    },
    /// The file has errors: every code, in report order.
    Failed { codes: Vec<String> },
}

impl Outcome {
    fn codes(&self) -> &[String] {
        match self {
            Outcome::Checked { warnings, .. } => warnings,
            Outcome::Failed { codes } => codes,
        }
    }

    fn has(&self, code: &str) -> bool {
        self.codes().iter().any(|c| c == code)
    }
}

/// A short, printable excerpt of an input for failure messages.
fn excerpt(text: &str) -> String {
    let mut end = text.len().min(2000);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let more = if end < text.len() {
        " ...(truncated)"
    } else {
        ""
    };
    format!("{:?}{more} ({} bytes)", &text[..end], text.len())
}

/// Checks that `span` lies inside its file and on character boundaries.
fn span_in_file(span: Span, sources: &SourceMap, what: &str) -> Result<(), String> {
    let file = sources
        .get(span.source)
        .ok_or_else(|| format!("{what} points into unknown file {:?}", span.source))?;
    let (start, end) = (span.start as usize, span.end as usize);
    if start > end || end > file.text.len() {
        return Err(format!(
            "{what} {start}..{end} is outside `{}` ({} bytes)",
            file.name,
            file.text.len()
        ));
    }
    if !file.text.is_char_boundary(start) || !file.text.is_char_boundary(end) {
        return Err(format!(
            "{what} {start}..{end} splits a character of `{}`",
            file.name
        ));
    }
    Ok(())
}

/// Codes known to hold spans of two files (see
/// `model_declared_again_after_an_import_is_a_clean_error`); every other
/// problem's spans lie in one file.
const KNOWN_CROSS_FILE: &[&str] = &["sync::check::duplicate"];

/// Every `Span { source: SourceId(s), start: a, end: b }` in a `Debug` text:
/// the spans a problem carries, whatever its variant.
fn spans_in(debug: &str) -> Vec<Span> {
    let marker = "Span { source: SourceId(";
    let mut out = Vec::new();
    let mut rest = debug;
    while let Some(at) = rest.find(marker) {
        rest = &rest[at + marker.len()..];
        let numbers: Vec<u32> = rest
            .split(|c: char| !c.is_ascii_digit())
            .filter(|p| !p.is_empty())
            .take(3)
            .filter_map(|p| p.parse().ok())
            .collect();
        if let [source, start, end] = numbers[..] {
            out.push(Span {
                source: SourceId(source),
                start,
                end,
            });
        }
    }
    out
}

/// Checks that the token a syntax error says it found is the text its span
/// covers: "name `x`" covers `x`, "the end of the file" is empty at the end.
fn found_matches_span(found: &str, span: Span, sources: &SourceMap) -> Result<(), String> {
    let text = sources.get(span.source).map_or("", |f| f.text.as_str());
    let covered = text
        .get(span.start as usize..span.end as usize)
        .unwrap_or("<not a char range>");
    let ok = match found {
        "the end of the file" => covered.is_empty() && span.end as usize == text.len(),
        "the end of the line" => covered == "\n" || covered == "\r",
        // An invisible character is named: `the character U+00A0 NO-BREAK SPACE`.
        _ if found.starts_with("the character U+") => found
            .get("the character U+".len()..)
            .and_then(|rest| rest.split(' ').next())
            .and_then(|hex| u32::from_str_radix(hex, 16).ok())
            .and_then(char::from_u32)
            .is_some_and(|c| covered.chars().eq([c])),
        _ => match (found.find('`'), found.rfind('`')) {
            (Some(a), Some(b)) if a < b => &found[a + 1..b] == covered,
            _ => false,
        },
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "a syntax error says it found {found} but its span covers {covered:?}"
        ))
    }
}

/// Checks one problem's code, main span and labels; returns its code.
fn verify_problem(
    problem: &FrontendError,
    sources: &SourceMap,
    root_len: usize,
) -> Result<String, String> {
    let code = problem
        .code()
        .map(|c| c.to_string())
        .ok_or_else(|| format!("problem without a code: {problem:?}"))?;
    if !code.starts_with("sync::") {
        return Err(format!(
            "code `{code}` does not start with `sync::`: {problem:?}"
        ));
    }
    if code == "sync::syntax::internal" {
        return Err(format!(
            "the lowering met a parse tree it did not expect: {problem:?}"
        ));
    }
    let span = problem.span();
    span_in_file(span, sources, &format!("span of `{code}`"))?;
    if span.source == SourceId(0) && span.end as usize > root_len {
        return Err(format!(
            "span of `{code}` ends at {} past the root's {root_len} bytes",
            span.end
        ));
    }
    if let FrontendError::Syntax(SyntaxError::Unexpected { found, .. }) = problem {
        found_matches_span(found, span, sources)?;
    }
    // Labels carry no file of their own: miette shows them in the file of
    // the main span, so every span of the problem must be in that file.
    for other in spans_in(&format!("{problem:?}")) {
        if other.source != span.source && !KNOWN_CROSS_FILE.contains(&code.as_str()) {
            return Err(format!("`{code}` holds spans in two files: {problem:?}"));
        }
        if other.source == span.source {
            span_in_file(other, sources, &format!("a span of `{code}`"))?;
        }
    }
    let file_len = sources.get(span.source).map_or(0, |f| f.text.len());
    for label in problem.labels().into_iter().flatten() {
        let end = label.offset() + label.len();
        if end > file_len {
            return Err(format!(
                "label {:?} of `{code}` at {}..{end} is outside its file ({file_len} bytes): {problem:?}",
                label.label(),
                label.offset()
            ));
        }
    }
    Ok(code)
}

/// Renders `problems` as `syncc check` does and checks the report.
fn verify_render(
    problems: &[FrontendError],
    sources: &SourceMap,
    codes: &[String],
) -> Result<(), String> {
    let rendered = catch_unwind(AssertUnwindSafe(|| {
        render_all(problems, sources, "case.sync", RenderOptions::default())
    }))
    .map_err(|_| "rendering the diagnostics panicked".to_owned())?;
    if !rendered.contains("case.sync") {
        return Err(format!("the report does not name the file:\n{rendered}"));
    }
    for code in codes {
        if !rendered.contains(code.as_str()) {
            return Err(format!("the report lacks `{code}`:\n{rendered}"));
        }
    }
    if rendered.contains("Failed to read contents") {
        return Err(format!("miette could not show a label:\n{rendered}"));
    }
    Ok(())
}

/// Checks `text` as `case.sync` and verifies every robustness invariant;
/// `Err` says which one failed.
fn examine(text: &str) -> Result<Outcome, String> {
    examine_with(text, &MemoryFiles::default())
}

/// [`examine`] with `files` importable.
fn examine_with(text: &str, files: &MemoryFiles) -> Result<Outcome, String> {
    let run = catch_unwind(AssertUnwindSafe(|| check_text("case.sync", text, files)));
    let (sources, result) = match run {
        Ok(r) => r,
        Err(payload) => {
            let message = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_default();
            return Err(format!("check_text panicked: {message}"));
        }
    };
    if sources.get(SourceId(0)).map(|f| f.text.as_str()) != Some(text) {
        return Err("the root file is not SourceId(0) with the given text".to_owned());
    }
    match result {
        Ok(checked) => {
            let warnings = checked
                .warnings
                .iter()
                .map(|w| {
                    if !w.is_warning() {
                        return Err(format!("an error among the warnings: {w:?}"));
                    }
                    verify_problem(w, &sources, text.len())
                })
                .collect::<Result<Vec<_>, _>>()?;
            if !checked.warnings.is_empty() {
                verify_render(&checked.warnings, &sources, &warnings)?;
            }
            let summary = catch_unwind(AssertUnwindSafe(|| {
                summary(&checked, "case.sync", checked.warnings.len())
            }))
            .map_err(|_| "rendering the summary panicked".to_owned())?;
            if !summary.starts_with("checked ") || !summary.contains("case.sync") {
                return Err(format!("odd summary:\n{summary}"));
            }
            Ok(Outcome::Checked { summary, warnings })
        }
        Err(problems) => {
            if problems.is_empty() {
                return Err("an error result without problems".to_owned());
            }
            if problems.iter().all(FrontendError::is_warning) {
                return Err(format!("an error result with warnings only: {problems:?}"));
            }
            let codes = problems
                .iter()
                .map(|p| verify_problem(p, &sources, text.len()))
                .collect::<Result<Vec<_>, _>>()?;
            verify_render(&problems, &sources, &codes)?;
            Ok(Outcome::Failed { codes })
        }
    }
}

/// [`examine`], failing the test with the input on any violation.
fn must_examine(text: &str) -> Outcome {
    match examine(text) {
        Ok(outcome) => outcome,
        Err(why) => panic!("{why}\ninput: {}", excerpt(text)),
    }
}

/// Runs `f` on a fresh thread with a [`SMALL_STACK`] stack.
fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let handle = std::thread::Builder::new()
        .stack_size(SMALL_STACK)
        .spawn(f)
        .expect("spawning the test thread");
    match handle.join() {
        Ok(value) => value,
        Err(payload) => std::panic::resume_unwind(payload),
    }
}

/// [`must_examine`] on a 2 MiB stack.
fn examine_on_small_stack(text: String) -> Outcome {
    on_small_stack(move || must_examine(&text))
}

// ------------------------------------------------------------- inputs --

/// The language's tokens, and some that are not: the alphabet of the
/// token-soup and insertion strategies.
const TOKENS: &[&str] = &[
    // keywords
    "use",
    "model",
    "scenario",
    "robot",
    "joints",
    "param",
    "const",
    "let",
    "inertia",
    "coriolis",
    "gravity",
    "potential",
    "graph",
    "controller",
    "reference",
    "disturbance",
    "simulate",
    "est",
    "in",
    "limit",
    "auto",
    "fleet",
    // names the checker knows, and others
    "a",
    "b",
    "arm1",
    "arm2",
    "arm3",
    "q1",
    "q2",
    "q",
    "m1",
    "m2",
    "l1",
    "lc1",
    "x0",
    "dx0",
    "Planar2",
    "Planar3",
    "Pendulum",
    "std",
    "planar2",
    "planar9",
    "complete",
    "ring",
    "path",
    "star",
    "sin",
    "cos",
    "sqrt",
    "abs",
    "exp",
    "diag",
    "noise",
    "sigma",
    "hold",
    "seed",
    "t",
    "pi",
    "gamma",
    "K",
    "beta",
    "H1",
    "H2",
    "J",
    "Ks",
    "H",
    "I",
    "duration",
    "step",
    "method",
    "rk4",
    "dopri5",
    "pairs",
    "margin",
    "objective",
    "min_gamma",
    "_x",
    "std::planar2",
    "std::planar2::Planar2",
    // numbers
    "0",
    "1",
    "2.5",
    ".5",
    "3.",
    "1e3",
    "1E-2",
    "007",
    "1e309",
    "1e-400",
    "99999999999999999999",
    // units
    "kg",
    "g",
    "m",
    "km",
    "cm",
    "mm",
    "s",
    "ms",
    "us",
    "min",
    "rad",
    "deg",
    "Hz",
    "N",
    "m^2",
    "s^-1",
    "m/s^2",
    "N m",
    "^2",
    "^-1",
    "^99",
    // operators and punctuation
    "+",
    "-",
    "*",
    "/",
    "^",
    "'",
    "=",
    "==",
    ":",
    "::",
    ",",
    ";",
    ".",
    "±",
    "+-",
    "%",
    "--",
    "->",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    "\"./arm.sync\"",
    "\"\"",
    "\"unterminated",
    "\"",
    // comments and layout
    "// comment\n",
    "/* block */",
    "/*",
    "*/",
    "\n",
    "\r\n",
    "\t",
    " ",
    // bytes and characters that are not part of the language
    "\u{feff}",
    "\0",
    "é",
    "ärm",
    "λ",
    "\u{202e}",
    "\r",
    "\u{b}",
    "@",
    "#",
    "$",
    "\\",
];

/// Separators between soup tokens.
const SEPARATORS: &[&str] = &[" ", " ", " ", "", "\n", "  "];

/// Bytes over-represented in the random-bytes strategy.
const INTERESTING_BYTES: &[u8] =
    b" \n\r\t(){}[]=+-*/^'\",:;.%0123456789eEgmskNIqtuslrdbo_/\0\xef\xbb\xbf\xc2\xb1\xff";

/// Numbers a mutation writes in place of a number.
const ODD_NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1e309",
    "-1e309",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e-400",
    "0.0",
    "-0",
    "1e308",
    "4.9e-324",
    "99999999999999999999999",
    "1e9999999999",
    "0x10",
    "1_000",
    "1.2.3",
    "",
];

/// Holes in the paper example that the in-context soup fills.
const PAPER_HOLES: &[&str] = &[
    "[40 deg * sin(2 * pi * t / 1 s), 20 deg * sin(2 * pi * t / 1 s)]",
    "[80 deg, 10 deg]",
    "6 I",
    "complete(arm1, arm2, arm3)",
    "4 s",
    "11 kg    est 11.5 kg   in [10, 12] kg",
    "Planar2 {",
];

/// Holes in the standard library's `Planar2` that the in-context soup fills.
const PLANAR2_HOLES: &[&str] = &[
    "m2 * l1 * lc2 * sin(q2)",
    "(m1 * lc1 + m2 * l1) * g * cos(q1)",
    "9.8 m/s^2",
    "param m1: kg",
    "[h * q1', 0 kg m^2/s]",
];

/// First lines for an imported library: cycles, self-imports, missing files.
const LIBRARY_IMPORTS: &[&str] = &[
    "",
    "use \"../case.sync\"\n",
    "use \"./planar2.sync\"\n",
    "use \"planar2.sync\"\n",
    "use \"./missing.sync\"\n",
    "use std::planar2\n",
    "use std::planar2::Planar2\n",
    "scenario inner {}\n",
];

/// Splits `text` into tokens that concatenate back to it: runs of word
/// characters, runs of whitespace, and single other characters.
fn tokens_of(text: &str) -> Vec<String> {
    #[derive(PartialEq, Clone, Copy)]
    enum Class {
        Word,
        Space,
        Other,
    }
    let class = |c: char| {
        if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
            Class::Word
        } else if c.is_whitespace() {
            Class::Space
        } else {
            Class::Other
        }
    };
    let mut out: Vec<String> = Vec::new();
    let mut previous: Option<Class> = None;
    for c in text.chars() {
        let k = class(c);
        match out.last_mut() {
            Some(last) if previous == Some(k) && k != Class::Other => last.push(c),
            _ => out.push(c.to_string()),
        }
        previous = Some(k);
    }
    out
}

fn is_number(token: &str) -> bool {
    token.chars().next().is_some_and(|c| c.is_ascii_digit())
}

/// One edit of a source text.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteToken(prop::sample::Index),
    DuplicateToken(prop::sample::Index),
    SwapTokens(prop::sample::Index, prop::sample::Index),
    InsertToken(prop::sample::Index, &'static str),
    ReplaceNumber(prop::sample::Index, &'static str),
    DeleteBytes(prop::sample::Index, usize),
    DuplicateBytes(prop::sample::Index, usize),
    MoveBytes(prop::sample::Index, usize, prop::sample::Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    use prop::sample::{select, Index};
    prop_oneof![
        any::<Index>().prop_map(Mutation::DeleteToken),
        any::<Index>().prop_map(Mutation::DuplicateToken),
        (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapTokens(a, b)),
        (any::<Index>(), select(TOKENS)).prop_map(|(a, t)| Mutation::InsertToken(a, t)),
        (any::<Index>(), select(ODD_NUMBERS)).prop_map(|(a, n)| Mutation::ReplaceNumber(a, n)),
        (any::<Index>(), 1usize..80).prop_map(|(a, n)| Mutation::DeleteBytes(a, n)),
        (any::<Index>(), 1usize..80).prop_map(|(a, n)| Mutation::DuplicateBytes(a, n)),
        (any::<Index>(), 1usize..80, any::<Index>())
            .prop_map(|(a, n, b)| Mutation::MoveBytes(a, n, b)),
    ]
}

/// Applies `mutation` to `text`. Byte edits may split characters; the result
/// is decoded lossily, as the CLI's reader would refuse it otherwise.
fn apply(text: &str, mutation: &Mutation) -> String {
    let mut tokens = tokens_of(text);
    let byte_range = |start: &prop::sample::Index, len: usize| {
        let start = start.index(text.len().max(1)).min(text.len());
        (start, (start + len).min(text.len()))
    };
    match mutation {
        Mutation::DeleteToken(i) if !tokens.is_empty() => {
            tokens.remove(i.index(tokens.len()));
        }
        Mutation::DuplicateToken(i) if !tokens.is_empty() => {
            let k = i.index(tokens.len());
            let copy = tokens[k].clone();
            tokens.insert(k, copy);
        }
        Mutation::SwapTokens(a, b) if !tokens.is_empty() => {
            let (a, b) = (a.index(tokens.len()), b.index(tokens.len()));
            tokens.swap(a, b);
        }
        Mutation::InsertToken(i, token) => {
            let k = i.index(tokens.len() + 1);
            tokens.insert(k, (*token).to_owned());
        }
        Mutation::ReplaceNumber(i, number) => {
            let numbers: Vec<usize> = (0..tokens.len())
                .filter(|k| is_number(&tokens[*k]))
                .collect();
            if !numbers.is_empty() {
                tokens[numbers[i.index(numbers.len())]] = (*number).to_owned();
            }
        }
        Mutation::DeleteBytes(start, len) => {
            let (s, e) = byte_range(start, *len);
            let mut bytes = text.as_bytes().to_vec();
            bytes.drain(s..e);
            return String::from_utf8_lossy(&bytes).into_owned();
        }
        Mutation::DuplicateBytes(start, len) => {
            let (s, e) = byte_range(start, *len);
            let mut bytes = text.as_bytes().to_vec();
            let copy = bytes[s..e].to_vec();
            bytes.splice(e..e, copy);
            return String::from_utf8_lossy(&bytes).into_owned();
        }
        Mutation::MoveBytes(start, len, to) => {
            let (s, e) = byte_range(start, *len);
            let mut bytes = text.as_bytes().to_vec();
            let moved: Vec<u8> = bytes.drain(s..e).collect();
            let at = to.index(bytes.len() + 1);
            bytes.splice(at..at, moved);
            return String::from_utf8_lossy(&bytes).into_owned();
        }
        _ => {}
    }
    tokens.concat()
}

fn mutated(seed: &'static str) -> impl Strategy<Value = String> {
    prop::collection::vec(mutation(), 1..6)
        .prop_map(move |ms| ms.iter().fold(seed.to_owned(), |t, m| apply(&t, m)))
}

fn soup() -> impl Strategy<Value = String> {
    use prop::sample::select;
    prop::collection::vec((select(TOKENS), select(SEPARATORS)), 0..120).prop_map(|parts| {
        parts
            .into_iter()
            .flat_map(|(t, s)| [t, s])
            .collect::<String>()
    })
}

/// Token soup placed in a hole of the paper example or of `Planar2`.
fn soup_in_context() -> impl Strategy<Value = String> {
    use prop::sample::select;
    let holes: Vec<(&'static str, &'static str)> = PAPER_HOLES
        .iter()
        .map(|h| (PAPER, *h))
        .chain(PLANAR2_HOLES.iter().map(|h| (PLANAR2, *h)))
        .collect();
    (
        select(holes),
        prop::collection::vec((select(TOKENS), select(SEPARATORS)), 0..30),
    )
        .prop_map(|((text, hole), parts)| {
            let filling: String = parts.into_iter().flat_map(|(t, s)| [t, s]).collect();
            text.replacen(hole, &filling, 1)
        })
}

fn random_bytes() -> impl Strategy<Value = String> {
    prop::collection::vec(
        prop_oneof![any::<u8>(), prop::sample::select(INTERESTING_BYTES)],
        0..600,
    )
    .prop_map(|bytes| String::from_utf8_lossy(&bytes).into_owned())
}

// ---------------------------------------------------- valid scenarios --

/// A one-joint pendulum, written inline.
const PENDULUM: &str = "model Pendulum {
  joints q
  param m: kg
  param l: m
  inertia = [[m * l^2]]
  coriolis = [[0]]
  gravity = [m * 9.8 m/s^2 * l * cos(q)]
}
";

#[path = "support/splitmix.rs"]
mod splitmix;

/// SplitMix64 (`support/splitmix.rs`) with the draws of the structural
/// scenarios (proptest draws the seed; the failing input is printed in full).
struct Rng(splitmix::SplitMix64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next()
    }
    /// Uniform in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// Uniform in `[lo, hi)`.
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0.between(lo, hi)
    }
    fn chance(&mut self, p: f64) -> bool {
        self.range(0.0, 1.0) < p
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// A number as the generator writes it: fixed or (for one in five values)
/// scientific notation.
fn num(v: f64) -> String {
    if v.to_bits() % 5 == 0 {
        format!("{v:e}")
    } else {
        format!("{v:.4}")
    }
}

/// A positive quantity of a mass or length parameter, its value `base` (SI)
/// written in a unit of that kind, with an estimate and an interval that
/// contain it.
fn param_value(rng: &mut Rng, name: &str, mass: bool, base: f64) -> String {
    let (unit, scale) = if mass {
        *rng.pick(&[("kg", 1.0), ("g", 1000.0)])
    } else {
        *rng.pick(&[("m", 1.0), ("cm", 100.0), ("mm", 1000.0)])
    };
    let truth = base * scale;
    let estimate = truth * rng.range(0.9, 1.1);
    let mut out = format!("{name} = {} {unit}", num(truth));
    let has_estimate = rng.chance(0.6);
    if has_estimate {
        out += &format!(" est {} {unit}", num(estimate));
    }
    let pm = *rng.pick(&["±", "+-"]);
    match rng.below(4) {
        0 => out += &format!(" in [{}, {}] {unit}", num(truth * 0.7), num(truth * 1.3)),
        1 => out += &format!(" {pm} {} %", num(rng.range(15.0, 40.0))),
        2 => out += &format!(" {pm} {} {unit}", num(truth * 0.3)),
        _ => {}
    }
    out
}

/// An `n × n` weight: `k I`, `diag(...)` or a symmetric, diagonally
/// dominant full matrix (so positive definite).
fn weight(rng: &mut Rng, n: usize) -> String {
    match rng.below(3) {
        0 => format!("{} I", num(rng.range(0.5, 50.0))),
        1 => {
            let entries: Vec<String> = (0..n).map(|_| num(rng.range(0.5, 50.0))).collect();
            format!("diag({})", entries.join(", "))
        }
        _ => {
            let mut off_diagonal = std::collections::BTreeMap::new();
            for i in 0..n {
                for j in i + 1..n {
                    off_diagonal.insert((i, j), (rng.range(-1.0, 1.0) * 100.0).round() / 100.0);
                }
            }
            let diagonal: Vec<f64> = (0..n)
                .map(|_| (n as f64) * 2.0 + (rng.range(0.0, 10.0) * 100.0).round() / 100.0)
                .collect();
            let entry = |i: usize, j: usize| {
                if i == j {
                    diagonal[i]
                } else {
                    off_diagonal[&(i.min(j), i.max(j))]
                }
            };
            let rows: Vec<String> = (0..n)
                .map(|i| {
                    let cells: Vec<String> = (0..n).map(|j| format!("{}", entry(i, j))).collect();
                    format!("[{}]", cells.join(", "))
                })
                .collect();
            format!("[{}]", rows.join(", "))
        }
    }
}

/// A model the generated scenarios use, and its parameters by kind.
#[derive(Clone, Copy)]
struct ModelChoice {
    /// The model's declaration, or the `use` that imports it.
    header: &'static str,
    name: &'static str,
    joints: &'static [&'static str],
    masses: &'static [&'static str],
    lengths: &'static [&'static str],
}

/// A valid scenario built from `seed`: its text, robot count, joint count
/// and edge count.
fn valid_scenario(seed: u64) -> (String, usize, usize, usize) {
    let rng = &mut Rng(splitmix::SplitMix64(seed));
    let models = [
        ModelChoice {
            header: PENDULUM,
            name: "Pendulum",
            joints: &["q"],
            masses: &["m"],
            lengths: &["l"],
        },
        ModelChoice {
            header: "use std::planar2::Planar2\n",
            name: "Planar2",
            joints: &["q1", "q2"],
            masses: &["m1", "m2"],
            lengths: &["l1", "l2", "lc1", "lc2"],
        },
        ModelChoice {
            header: "use std::planar2\n",
            name: "Planar2",
            joints: &["q1", "q2"],
            masses: &["m1", "m2"],
            lengths: &["l1", "l2", "lc1", "lc2"],
        },
        ModelChoice {
            header: "use std::planar3::Planar3\n",
            name: "Planar3",
            joints: &["q1", "q2", "q3"],
            masses: &["m1", "m2", "m3"],
            lengths: &["l1", "l2", "l3", "lc1", "lc2", "lc3"],
        },
    ];
    let ModelChoice {
        header,
        name: model,
        joints,
        masses,
        lengths,
    } = *rng.pick(&models);
    let n = joints.len();
    let robots = 2 + rng.below(7);
    let prefix = *rng.pick(&["arm", "r", "robot_", "Arm", "unit_"]);
    let names: Vec<String> = (0..robots).map(|i| format!("{prefix}{}", i + 1)).collect();
    let sep = |rng: &mut Rng| {
        (*rng.pick(&["\n  ", " ", "\n\n  ", " /* note */ ", " // note\n  "])).to_owned()
    };

    let mut items: Vec<String> = Vec::new();
    for name in &names {
        let mut body: Vec<String> = Vec::new();
        for m in masses {
            let base = rng.range(0.5, 20.0);
            body.push(param_value(rng, m, true, base));
        }
        for l in lengths {
            let base = rng.range(0.1, 1.5);
            body.push(param_value(rng, l, false, base));
        }
        if rng.chance(0.8) {
            let x0: Vec<String> = (0..n)
                .map(|_| {
                    if rng.chance(0.5) {
                        format!("{} deg", num(rng.range(-170.0, 170.0)))
                    } else {
                        format!("{} rad", num(rng.range(-3.0, 3.0)))
                    }
                })
                .collect();
            body.push(format!("x0 = [{}]", x0.join(", ")));
        }
        if rng.chance(0.3) {
            let dx0: Vec<String> = (0..n)
                .map(|_| format!("{} rad/s", num(rng.range(-1.0, 1.0))))
                .collect();
            body.push(format!("dx0 = [{}]", dx0.join(", ")));
        }
        if rng.chance(0.3) {
            body.push(format!("limit {} in [-180, 180] deg", rng.pick(joints)));
        }
        if rng.chance(0.2) {
            body.push(format!(
                "controller {{ gamma = {} }}",
                num(rng.range(0.2, 2.0))
            ));
        }
        let mut text = format!("robot {name}: {model} {{");
        for b in body {
            text += &sep(rng);
            text += &b;
        }
        text += &sep(rng);
        text += "}";
        items.push(text);
    }

    // The graph: a generator, or a random spanning tree plus extra edges.
    let mut order: Vec<usize> = (0..robots).collect();
    for i in (1..robots).rev() {
        order.swap(i, rng.below(i + 1));
    }
    let listed = |order: &[usize]| {
        order
            .iter()
            .map(|&i| names[i].as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let edges = match rng.below(5) {
        0 => {
            items.push(format!("graph complete({})", listed(&order)));
            robots * (robots - 1) / 2
        }
        1 if robots >= 3 => {
            items.push(format!("graph ring({})", listed(&order)));
            robots
        }
        2 => {
            items.push(format!("graph path({})", listed(&order)));
            robots - 1
        }
        3 => {
            items.push(format!("graph star({})", listed(&order)));
            robots - 1
        }
        _ => {
            let mut set = std::collections::BTreeSet::new();
            for i in 1..robots {
                let j = rng.below(i);
                set.insert((order[j].min(order[i]), order[j].max(order[i])));
            }
            for _ in 0..rng.below(robots) {
                let (a, b) = (rng.below(robots), rng.below(robots));
                if a != b {
                    set.insert((a.min(b), a.max(b)));
                }
            }
            let chains: Vec<String> = set
                .iter()
                .map(|(a, b)| format!("{} -- {}", names[*a], names[*b]))
                .collect();
            if rng.chance(0.5) {
                items.push(format!("graph {{ {} }}", chains.join(&sep(rng))));
            } else {
                items.extend(chains.iter().map(|c| format!("graph {c}")));
            }
            set.len()
        }
    };

    let mut controller = vec![
        format!("gamma = {}", num(rng.range(0.1, 3.0))),
        format!("K = {}", weight(rng, n)),
        format!("beta = {}", weight(rng, n)),
        format!("H1 = {}", weight(rng, n)),
        format!("H2 = {}", weight(rng, n)),
        format!("J = {}", weight(rng, n)),
    ];
    if rng.chance(0.3) {
        controller.push("margin = 1e-6".to_owned());
    }
    if rng.chance(0.3) {
        controller.push(format!(
            "objective = {}",
            rng.pick(&["feasible", "min_gamma", "max_sync_gain"])
        ));
    }
    let mut text = "controller {".to_owned();
    for c in controller {
        text += &sep(rng);
        text += &c;
    }
    items.push(text + "\n  }");

    let reference: Vec<String> = (0..n)
        .map(|_| match rng.below(4) {
            0 => format!(
                "{} deg * sin(2 * pi * t / {} s)",
                num(rng.range(1.0, 60.0)),
                num(rng.range(0.5, 5.0))
            ),
            1 => format!(
                "{} rad * cos({} rad/s * t)",
                num(rng.range(0.1, 1.0)),
                num(rng.range(0.5, 5.0))
            ),
            2 => "0 deg".to_owned(),
            _ => format!("{} deg", num(rng.range(-90.0, 90.0))),
        })
        .collect();
    items.push(format!("reference = [{}]", reference.join(", ")));

    for name in &names {
        if rng.chance(0.2) {
            let torques: Vec<String> = (0..n)
                .map(|k| match rng.below(3) {
                    0 => format!(
                        "noise(sigma: {} N m, hold: {} ms, seed: {})",
                        num(rng.range(0.01, 1.0)),
                        1 + rng.below(50),
                        k + rng.below(1000)
                    ),
                    1 => format!("{} N m * sin(t / 1 s)", num(rng.range(0.01, 1.0))),
                    _ => "0 N m".to_owned(),
                })
                .collect();
            items.push(format!("disturbance {name} = [{}]", torques.join(", ")));
        }
    }

    let duration = 1 + rng.below(10);
    let mut simulate = vec![
        format!("duration = {duration} s"),
        format!("step = {} ms", num(rng.range(0.1, 5.0))),
    ];
    if rng.chance(0.5) {
        simulate.push(format!("method = {}", rng.pick(&["rk4", "dopri5"])));
    }
    if rng.chance(0.3) {
        simulate.push("rtol = 1e-6  atol = 1e-9".to_owned());
    }
    if rng.chance(0.3) {
        simulate.push(format!("pairs = {}", rng.pick(&["neighbours", "all"])));
    }
    items.push(format!("simulate {{ {} }}", simulate.join(" ")));

    for i in (1..items.len()).rev() {
        items.swap(i, rng.below(i + 1));
    }
    let mut text = format!("{header}\nscenario generated {{");
    for item in items {
        text += "\n  ";
        text += &item;
    }
    text += "\n}\n";
    (text, robots, n, edges)
}

// --------------------------------------------------------- properties --

/// The configuration of a property: `default_cases` cases from a fixed
/// seed, so that the suite is deterministic. `SYNCC_ROBUSTNESS_CASES` and
/// `SYNCC_ROBUSTNESS_SEED` change them for a longer or different run, e.g.
/// `SYNCC_ROBUSTNESS_CASES=200000 cargo test --release --test
/// frontend_robustness`. Failures are not persisted: the message holds the
/// input.
fn config(default_cases: u32) -> ProptestConfig {
    let var = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<u64>().ok());
    ProptestConfig {
        cases: var("SYNCC_ROBUSTNESS_CASES")
            .map_or(default_cases, |c| u32::try_from(c).unwrap_or(u32::MAX)),
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            var("SYNCC_ROBUSTNESS_SEED").unwrap_or(0x5eed_5ca1e),
        ),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(512))]

    /// Random bytes, decoded lossily.
    #[test]
    fn random_bytes_give_clean_diagnostics(text in random_bytes()) {
        must_examine(&text);
    }

    /// Random sequences of the language's tokens (and some foreign ones).
    #[test]
    fn token_soup_gives_clean_diagnostics(text in soup()) {
        must_examine(&text);
    }

    /// Token soup in place of a value, a block or a header of a valid file,
    /// so that the checker, not only the parser, sees it.
    #[test]
    fn soup_in_a_valid_file_gives_clean_diagnostics(text in soup_in_context()) {
        must_examine(&text);
    }
}

proptest! {
    #![proptest_config(config(384))]

    /// Token and byte edits of the paper example.
    #[test]
    fn mutated_paper_example_gives_clean_diagnostics(text in mutated(PAPER)) {
        must_examine(&text);
    }

    /// Token and byte edits of the standard library's `Planar2`.
    #[test]
    fn mutated_planar2_gives_clean_diagnostics(text in mutated(PLANAR2)) {
        must_examine(&text);
    }

    /// The paper example importing a mutated copy of `Planar2` from a user
    /// file, which may itself import the root, itself or a missing file:
    /// diagnostics in imported files must point into them.
    #[test]
    fn mutated_imported_file_gives_clean_diagnostics(
        library in mutated(PLANAR2),
        import in prop::sample::select(LIBRARY_IMPORTS),
    ) {
        let root = PAPER.replacen("use std::planar2::Planar2", "use \"./lib/planar2.sync\"", 1);
        let files = MemoryFiles(vec![("lib/planar2.sync".to_owned(), format!("{import}{library}"))]);
        if let Err(why) = examine_with(&root, &files) {
            prop_assert!(false, "{why}\nimported file: {}", excerpt(&format!("{import}{library}")));
        }
    }

    /// Valid scenarios built structurally (random robot counts, graphs,
    /// values and units) check, without warnings, and summarise.
    #[test]
    fn generated_scenarios_check(seed in any::<u64>()) {
        let (text, robots, joints, edges) = valid_scenario(seed);
        match must_examine(&text) {
            Outcome::Checked { summary, warnings } => {
                prop_assert!(warnings.is_empty(), "warnings {warnings:?} for\n{text}");
                let robots_line = format!("robots      {robots} with {joints} joints each");
                prop_assert!(summary.contains(&robots_line), "summary lacks `{robots_line}`:\n{summary}\nfor\n{text}");
                let graph_line = format!("graph       {edges} edges");
                prop_assert!(summary.contains(&graph_line), "summary lacks `{graph_line}`:\n{summary}\nfor\n{text}");
            }
            Outcome::Failed { codes } => prop_assert!(false, "a valid scenario failed with {codes:?}:\n{text}"),
        }
    }
}

// ----------------------------------------------------------- extremes --

/// The paper example with its reference replaced by `reference`.
fn paper_with_reference(reference: &str) -> String {
    let original = "[40 deg * sin(2 * pi * t / 1 s), 20 deg * sin(2 * pi * t / 1 s)]";
    assert!(PAPER.contains(original));
    PAPER.replacen(original, reference, 1)
}

fn assert_code(outcome: &Outcome, code: &str, input: &str) {
    assert!(
        outcome.has(code),
        "expected `{code}`, got {outcome:?} for {}",
        excerpt(input)
    );
}

#[test]
fn ten_thousand_open_brackets_are_too_deep() {
    for open in ["(", "[", "{", "([{"] {
        let brackets = open.repeat(10_000);
        for text in [
            brackets.clone(),
            paper_with_reference(&brackets),
            format!("model M {brackets}"),
        ] {
            let outcome = examine_on_small_stack(text.clone());
            assert_code(&outcome, "sync::syntax::too_deep", &text);
        }
    }
}

#[test]
fn ten_thousand_balanced_brackets_are_too_deep() {
    let parens = format!("[{}1 deg{}, 0 deg]", "(".repeat(10_000), ")".repeat(10_000));
    let lists = format!("{}1 deg{}", "[".repeat(10_000), "]".repeat(10_000));
    for reference in [parens, lists] {
        let text = paper_with_reference(&reference);
        let outcome = examine_on_small_stack(text.clone());
        assert_code(&outcome, "sync::syntax::too_deep", &text);
    }
}

#[test]
fn brackets_just_inside_the_nesting_limit_are_accepted() {
    let depth = syncc::syntax::MAX_NESTING - 3; // `scenario {`, the list, the call
    let reference = format!(
        "[{}40 deg{} * sin(t / 1 s), 0 deg]",
        "(".repeat(depth),
        ")".repeat(depth)
    );
    let text = paper_with_reference(&reference);
    let outcome = examine_on_small_stack(text.clone());
    assert!(matches!(outcome, Outcome::Checked { .. }), "{outcome:?}");
}

#[test]
fn hundred_thousand_term_sum_is_clean_on_a_small_stack() {
    for (term, op) in [
        ("1", " + "),
        ("1 deg", " + "),
        ("1 deg", " - "),
        ("1", "*"),
        ("1 deg", " / "),
    ] {
        let terms = vec![term; 100_000].join(op);
        let text = paper_with_reference(&format!("[{terms}, 0 deg]"));
        let outcome = examine_on_small_stack(text.clone());
        // Left-associative chains make a tree as deep as the chain is long;
        // the lowering refuses trees deeper than its limit.
        match &outcome {
            Outcome::Checked { .. } => {}
            Outcome::Failed { .. } => assert_code(&outcome, "sync::syntax::too_deep", &text),
        }
    }
}

#[test]
fn hundred_thousand_element_list_is_clean() {
    let elements = vec!["1 deg"; 100_000].join(", ");
    let text = paper_with_reference(&format!("[{elements}]"));
    let outcome = examine_on_small_stack(text.clone());
    assert_code(&outcome, "sync::check::shape_mismatch", &text);
}

#[test]
fn ten_thousand_operator_chains_are_too_deep() {
    let power = format!("[1 deg * {}2, 0 deg]", "2^".repeat(10_000));
    let negation = format!("[{}1 deg, 0 deg]", "- ".repeat(10_000));
    let tight_negation = format!("[{}1 deg, 0 deg]", "-".repeat(10_000));
    let primes = format!("[t{}, 0 deg]", "'".repeat(10_000));
    for reference in [power, negation, tight_negation, primes] {
        let text = paper_with_reference(&reference);
        let outcome = examine_on_small_stack(text.clone());
        assert_code(&outcome, "sync::syntax::too_deep", &text);
    }
}

/// Every level of bracket nesting may hold up to `MAX_NESTING` operators
/// that make the lowering recurse, so the Pratt recursion can reach
/// `MAX_NESTING²` frames; the front end grows its stack on demand, so this
/// is clean even when the caller's thread is small. (Found here: 60 levels of
/// 12 `2^` used to overflow a 2 MiB stack.)
#[test]
fn operators_inside_deep_brackets_are_clean_on_a_small_stack() {
    for (per_level, levels) in [(20, 20), (12, 60), (40, 40)] {
        let negations = format!(
            "[{}1 deg{}, 0 deg]",
            format!("{}(", "- ".repeat(per_level)).repeat(levels),
            ")".repeat(levels)
        );
        let powers = format!(
            "[1 deg * {}1{}, 0 deg]",
            format!("{}(", "2^".repeat(per_level)).repeat(levels),
            ")".repeat(levels)
        );
        for reference in [negations, powers] {
            let text = paper_with_reference(&reference);
            let outcome = examine_on_small_stack(text.clone());
            assert!(
                matches!(outcome, Outcome::Checked { .. })
                    || outcome.has("sync::syntax::too_deep")
                    || outcome.has("sync::check::not_finite"),
                "{per_level} x {levels}: {outcome:?}"
            );
        }
    }
}

#[test]
fn file_over_the_size_limit_is_too_large() {
    let mut text = PAPER.to_owned();
    text.push_str(&" ".repeat(MAX_SOURCE_BYTES + 1 - text.len()));
    let outcome = must_examine(&text);
    assert_eq!(outcome.codes(), ["sync::syntax::too_large"]);
    // At the limit, the size is accepted.
    text.pop();
    assert!(matches!(must_examine(&text), Outcome::Checked { .. }));
}

/// About 2 MB: 20,000 robots on a path graph. It must finish and check;
/// its time is measured outside the test suite.
#[test]
fn twenty_thousand_robots_check() {
    let text = many_robots(20_000);
    assert!(text.len() > 1_900_000, "{} bytes", text.len());
    match must_examine(&text) {
        Outcome::Checked { summary, .. } => {
            assert!(summary.contains("robots      20000 with 1 joints each"))
        }
        other => panic!("{other:?}"),
    }
}

/// A scenario of `n` pendulums on a path graph, about 100 bytes per robot.
fn many_robots(n: usize) -> String {
    let mut text = PENDULUM.to_owned();
    text += "scenario big {\n";
    for i in 0..n {
        text += &format!(
            "  robot r{i}: Pendulum {{ m = {} kg est {} kg in [0.5, 30] kg  l = 0.{} m  x0 = [{} deg] }}\n",
            1 + i % 20,
            1 + i % 20,
            1 + i % 9,
            i % 90
        );
    }
    let names: Vec<String> = (0..n).map(|i| format!("r{i}")).collect();
    text += &format!("  graph path({})\n", names.join(", "));
    text += "  controller { gamma = 0.75  K = 6 I  beta = 40 I  H1 = 3 I  H2 = 3 I  J = 3 I }\n";
    text += "  reference = [20 deg * sin(2 * pi * t / 1 s)]\n";
    text += "  simulate { duration = 1 s  step = 1 ms }\n}\n";
    text
}

// ---------------------------------------------------------- encodings --

#[test]
fn unterminated_comments_and_strings_are_clean() {
    let cases = [
        "/* never closed".to_owned(),
        format!("{PAPER}/* trailing comment"),
        PAPER.replacen("scenario paper {", "scenario paper { /* open", 1),
        "use \"./arm.sync".to_owned(),
        "use \"./arm.sync\nscenario s {}".to_owned(),
        PAPER.replacen("use std::planar2::Planar2", "use \"./planar2.sync", 1),
        "\"".to_owned(),
        "/*/".to_owned(),
        "/".to_owned(),
    ];
    for text in cases {
        let outcome = examine_on_small_stack(text.clone());
        assert!(
            matches!(outcome, Outcome::Failed { .. }),
            "{outcome:?} for {}",
            excerpt(&text)
        );
    }
    // A line comment needs no newline at the end of the file.
    let outcome = must_examine(&format!("{PAPER}// last line"));
    assert!(matches!(outcome, Outcome::Checked { .. }), "{outcome:?}");
}

#[test]
fn nul_bytes_are_clean_errors() {
    let cases = [
        "\0".to_owned(),
        "\0".repeat(10_000),
        format!("\0{PAPER}"),
        format!("{PAPER}\0"),
        PAPER.replacen("arm2", "arm\u{0}2", 1),
        PAPER.replacen("0.45", "0.4\u{0}5", 1),
    ];
    for text in cases {
        let outcome = must_examine(&text);
        assert_code(&outcome, "sync::syntax::unexpected", &text);
    }
    // Inside a comment a NUL is just a character.
    let outcome = must_examine(&format!("// \0\n{PAPER}"));
    assert!(matches!(outcome, Outcome::Checked { .. }), "{outcome:?}");
}

#[test]
fn byte_order_mark_is_whitespace() {
    let outcome = must_examine(&format!("\u{feff}{PAPER}"));
    assert!(matches!(outcome, Outcome::Checked { .. }), "{outcome:?}");
    let outcome = must_examine(&PAPER.replacen("scenario", "\u{feff}scenario", 1));
    assert!(matches!(outcome, Outcome::Checked { .. }), "{outcome:?}");
    // Inside a name it separates two words: a clean syntax error.
    let text = PAPER.replacen("arm2:", "ar\u{feff}m2:", 1);
    assert_code(&must_examine(&text), "sync::syntax::unexpected", &text);
}

#[test]
fn crlf_line_endings_check_like_lf() {
    let crlf = PAPER.replace('\n', "\r\n");
    let (
        Outcome::Checked {
            summary: with_crlf, ..
        },
        Outcome::Checked {
            summary: with_lf, ..
        },
    ) = (must_examine(&crlf), must_examine(PAPER))
    else {
        panic!("the paper example with CRLF line endings does not check");
    };
    assert_eq!(with_crlf, with_lf);
    let planar2 = PLANAR2.replace('\n', "\r\n");
    assert!(matches!(must_examine(&planar2), Outcome::Checked { .. }));
    // Old Mac line endings (a lone CR) end line comments too, so the paper
    // example checks with the same summary. (Found here: the first comment
    // used to swallow the whole file.)
    let cr = PAPER.replace('\n', "\r");
    match must_examine(&cr) {
        Outcome::Checked { summary, .. } => assert_eq!(summary, with_lf),
        other => panic!("CR line endings: {other:?}"),
    }
    // A CRLF error points at a span that does not split the line ending.
    let broken = crlf.replacen("lc1 = 0.3 m", "lc1 = 0.3 m m", 1);
    assert!(matches!(must_examine(&broken), Outcome::Failed { .. }));
}

#[test]
fn non_ascii_names_are_clean_syntax_errors() {
    for name in ["ärm1", "arm\u{301}1", "λ", "臂1", "arm😀", "\u{202e}arm1"] {
        let text = PAPER.replace("arm1", name);
        let outcome = must_examine(&text);
        assert_code(&outcome, "sync::syntax::unexpected", &text);
    }
    for (from, to) in [
        ("kg", "㎏"),
        ("deg", "°"),
        ("*", "×"),
        ("= 11 kg", "= −11 kg"),
        ("0.45", "０.45"),
    ] {
        let text = PAPER.replacen(from, to, 1);
        let outcome = must_examine(&text);
        assert!(
            matches!(outcome, Outcome::Failed { .. }),
            "{outcome:?} for {from} -> {to}"
        );
    }
    // Non-ASCII text in comments is fine, and `±` is part of the language.
    let text = format!(
        "// Größe ± λ 😀\n{}",
        PAPER.replacen("in [10, 12] kg", "± 1 kg", 1)
    );
    assert!(matches!(must_examine(&text), Outcome::Checked { .. }));
}

#[test]
fn empty_and_blank_files_are_empty_libraries() {
    for text in ["", " ", "\n\n", "// only a comment", "/* */", "\u{feff}"] {
        match must_examine(text) {
            Outcome::Checked { summary, .. } => {
                assert!(summary.starts_with("checked model library"))
            }
            other => panic!("{other:?} for {text:?}"),
        }
    }
}

#[test]
fn odd_numbers_are_clean() {
    for (number, code) in [
        ("1e309", Some("sync::syntax::number_out_of_range")),
        ("99999999999999999999999999999999", None),
        ("1e-400", None),
        ("0.0000000000000000000000000000000000000000000001", None),
        (
            "1e99999999999999999999",
            Some("sync::syntax::number_out_of_range"),
        ),
    ] {
        assert!(PAPER.contains("0.45 m  est"));
        let text = PAPER.replacen("0.45 m  est", &format!("{number} m  est"), 1);
        let outcome = must_examine(&text);
        if let Some(code) = code {
            assert_code(&outcome, code, &text);
        }
    }
    // Huge but finite values overflow to infinity while folding.
    let text = paper_with_reference("[1e308 deg * 1e308 * t / 1 s, 0 deg]");
    must_examine(&text);
    let text = PAPER.replacen("gamma = 0.75", "gamma = 1e308 * 10", 1);
    assert_code(&must_examine(&text), "sync::check::not_finite", &text);
    let text = PAPER.replacen("gamma = 0.75", "gamma = 0 / 0", 1);
    must_examine(&text);
    let text = PAPER.replacen("m^2", "m^99999999999", 1);
    must_examine(&text);
}

// -------------------------------------------------------- known bugs --

/// A two-joint model whose inertia uses `let` number `lets` of a chain in
/// which each `let` refers to the previous one `uses` times.
fn let_chain_model(joints: &[&str], lets: usize, uses: usize) -> String {
    let mut text = format!(
        "model M {{\n  joints {}\n  param m: kg\n  let a0 = {}\n",
        joints.join(", "),
        joints[0]
    );
    for i in 1..=lets {
        let terms = vec![format!("a{}", i - 1); uses].join(" + ");
        text += &format!("  let a{i} = {terms} + {}\n", joints[joints.len() - 1]);
    }
    let entry = format!("m * a{lets} * 1 m^2");
    let n = joints.len();
    let rows: Vec<String> = (0..n)
        .map(|i| {
            let cells: Vec<String> = (0..n)
                .map(|j| {
                    if i == j {
                        "m * 1 m^2".to_owned()
                    } else {
                        entry.clone()
                    }
                })
                .collect();
            format!("[{}]", cells.join(", "))
        })
        .collect();
    let zeros = vec!["0"; n].join(", ");
    let coriolis: Vec<String> = (0..n).map(|_| format!("[{zeros}]")).collect();
    let gravity = vec!["0 N m"; n].join(", ");
    if n == 1 {
        text += &format!("  inertia = [[{entry}]]\n");
    } else {
        text += &format!("  inertia = [{}]\n", rows.join(", "));
    }
    text += &format!(
        "  coriolis = [{}]\n  gravity = [{gravity}]\n}}\n",
        coriolis.join(", ")
    );
    text
}

/// `let` bindings share their IR (an `Arc` DAG); every walk over it is
/// memoised, so a chain of `let`s that each use the previous one twice is
/// linear, not 2^k. (Found here: 24 such `let`s took 6 s, 40 would take days.)
#[test]
fn let_chain_that_doubles_checks() {
    let text = let_chain_model(&["q1", "q2"], 60, 2);
    assert!(matches!(must_examine(&text), Outcome::Checked { .. }));
}

/// The IR of a `let` chain is as deep as the chain is long; chains deeper
/// than the checker's limit are refused with `sync::check::too_deep`, so no
/// later walk (evaluation, lowering, drop) can overflow a small stack.
/// (Found here: 10,000 such `let`s overflowed 2 MiB, 190,000 the debug CLI.)
#[test]
fn long_let_chain_checks_on_a_small_stack() {
    let text = let_chain_model(&["q1", "q2"], 2_000, 1);
    assert!(matches!(
        examine_on_small_stack(text),
        Outcome::Checked { .. }
    ));
    for (joints, lets) in [(&["q1", "q2"][..], 10_000), (&["q"][..], 100_000)] {
        let text = let_chain_model(joints, lets, 1);
        assert_code(
            &examine_on_small_stack(text.clone()),
            "sync::check::too_deep",
            &text,
        );
    }
}

/// `diag(...)` builds a dense square matrix, so it is limited to 64 entries.
/// (Found here: 3,000 entries took 1.2 GB and 7 s.)
#[test]
fn long_diag_is_a_clean_error() {
    for count in [200, 10_000] {
        let ones = vec!["1"; count].join(", ");
        let text = paper_with_reference(&format!("diag({ones})"));
        assert_code(&must_examine(&text), "sync::check::shape_mismatch", &text);
    }
}

/// A robot named twice in a generator is reported once per repetition and the
/// generator is built over the distinct names, so the report stays linear.
/// (Found here: 2,000 names gave about two million diagnostics.)
#[test]
fn generator_with_repeated_names_is_a_clean_error() {
    for repeats in [10, 1_000] {
        let names = ["arm1", "arm2"].repeat(repeats).join(", ");
        let text = PAPER.replacen(
            "complete(arm1, arm2, arm3)",
            &format!("complete({names})"),
            1,
        );
        let outcome = must_examine(&text);
        assert_code(&outcome, "sync::check::duplicate", &text);
        assert!(
            outcome.codes().len() <= 2 * repeats,
            "{} diagnostics",
            outcome.codes().len()
        );
    }
}

/// A derivative of a name that is in scope but not a joint (`pi'`, `t'`) is
/// `sync::check::bad_derivative`. (Found here after 195,059 mutations: it used
/// to fail without any diagnostic.)
#[test]
fn derivative_of_pi_or_time_does_not_check() {
    for reference in [
        "[40 deg * sin(2 * pi' * t / 1 s), 0 deg]",
        "[40 deg * sin(2 * pi * t' / 1 s), 0 deg]",
    ] {
        let text = paper_with_reference(reference);
        assert_code(&must_examine(&text), "sync::check::bad_derivative", &text);
    }
    let library = "model M {\n joints q\n param m: kg\n inertia = [[m * 1 m^2 * pi']]\n coriolis = [[0]]\n gravity = [0 N m]\n}\n";
    assert_code(
        &must_examine(library),
        "sync::check::bad_derivative",
        library,
    );
}

/// A model declared in the root with the name of an imported one is
/// `sync::check::duplicate_model`, with its label in the file it points into
/// (labels cannot span files; the message names the other file). (Found
/// here: the "first defined here" label used to point into the wrong file.)
#[test]
fn model_declared_again_after_an_import_is_a_clean_error() {
    for text in [
        "use std::planar2::Planar2\nmodel Planar2 { joints q }\n",
        "model Planar2 { joints q }\nuse std::planar2::Planar2\n",
    ] {
        let (sources, result) = check_text("case.sync", text, &MemoryFiles::default());
        let Err(problems) = result else {
            panic!("a duplicate model checked")
        };
        let duplicate = problems
            .iter()
            .find(|p| {
                p.code()
                    .is_some_and(|c| c.to_string() == "sync::check::duplicate_model")
            })
            .unwrap_or_else(|| panic!("no duplicate_model in {problems:?}"));
        let rendered = render_all(&problems, &sources, "case.sync", RenderOptions::default());
        assert!(
            rendered.contains("sync::check::duplicate_model"),
            "{rendered}"
        );
        assert!(!rendered.contains("Failed to read"), "{rendered}");
        assert!(
            rendered.contains("std/planar2.sync") || duplicate.span().source != SourceId(0),
            "{rendered}"
        );
    }
}

// ------------------------------------------------------------- binary --

/// A file of `tests/cases/robustness` or of the crate, by its path from the
/// crate root.
fn case_path(relative: &str) -> String {
    format!("{}/{relative}", env!("CARGO_MANIFEST_DIR"))
}

/// Runs the built `syncc` with `args`, without `NO_COLOR` and `COLUMNS`
/// unless `env` sets them; stdout and stderr are pipes, not terminals.
fn syncc(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_syncc"));
    command
        .args(args)
        .env_remove("NO_COLOR")
        .env_remove("COLUMNS");
    for (k, v) in env {
        command.env(k, v);
    }
    command.output().expect("running syncc")
}

fn text_of(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

const ESCAPE: &str = "\u{1b}[";

#[test]
fn binary_reports_a_malformed_file_with_exit_code_1() {
    let path = case_path("tests/cases/robustness/malformed.sync");
    let out = syncc(&["check", &path], &[]);
    let stderr = text_of(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("sync::syntax::unexpected"), "{stderr}");
    assert!(stderr.contains("malformed.sync:6:16"), "{stderr}");
    assert!(!stderr.contains(ESCAPE), "colour on a pipe: {stderr:?}");
    assert!(out.stdout.is_empty(), "{}", text_of(&out.stdout));
}

#[test]
fn binary_checks_the_paper_example_with_exit_code_0() {
    let out = syncc(&["check", &case_path("examples/paper.sync")], &[]);
    let stdout = text_of(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text_of(&out.stderr));
    assert!(stdout.contains("checked scenario `paper`"), "{stdout}");
    assert!(
        stdout.contains("robots      3 with 2 joints each"),
        "{stdout}"
    );
    assert!(out.stderr.is_empty(), "{}", text_of(&out.stderr));
}

#[test]
fn binary_reports_unreadable_files_with_exit_code_1() {
    let missing = case_path("tests/cases/robustness/no-such-file.sync");
    let latin1 = case_path("tests/cases/robustness/latin1.sync");
    let directory = case_path("tests/cases/robustness");
    for (path, reason) in [
        (missing.as_str(), "no such file"),
        (latin1.as_str(), "not valid UTF-8"),
        (directory.as_str(), "not a regular file"),
        // A device never ends: it is refused before reading (found here:
        // `syncc check /dev/zero` used to allocate until memory ran out).
        ("/dev/zero", "not a regular file"),
    ] {
        // Wide enough that the reason is not wrapped, whatever the length
        // of the checkout's path.
        let out = syncc(&["check", path], &[("COLUMNS", "1000")]);
        let stderr = text_of(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{path}: {stderr}");
        assert!(stderr.contains("sync::cli::unreadable"), "{stderr}");
        assert!(stderr.contains(reason), "{stderr}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn binary_exit_code_is_the_worst_of_its_files() {
    let paper = case_path("examples/paper.sync");
    let malformed = case_path("tests/cases/robustness/malformed.sync");
    let out = syncc(&["check", &paper, &malformed, &paper], &[]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text_of(&out.stdout)
            .matches("checked scenario `paper`")
            .count(),
        2
    );
}

#[test]
fn binary_warnings_fail_only_with_deny_warnings() {
    let path = case_path("tests/cases/robustness/warning.sync");
    let out = syncc(&["check", &path], &[]);
    let stderr = text_of(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("sync::check::true_value_outside_interval"),
        "{stderr}"
    );
    assert!(text_of(&out.stdout).contains("warnings    1"));
    let out = syncc(&["check", "--deny-warnings", &path], &[]);
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn binary_colours_only_when_asked_or_on_a_terminal() {
    let path = case_path("tests/cases/robustness/malformed.sync");
    // On a pipe: no colour, with or without NO_COLOR.
    for env in [&[][..], &[("NO_COLOR", "1")][..]] {
        let out = syncc(&["check", &path], env);
        assert!(!text_of(&out.stderr).contains(ESCAPE));
    }
    // `--color always` colours a pipe; `--color never` does not.
    let out = syncc(&["--color", "always", "check", &path], &[]);
    assert!(text_of(&out.stderr).contains(ESCAPE));
    let out = syncc(&["--color", "never", "check", &path], &[]);
    assert!(!text_of(&out.stderr).contains(ESCAPE));
}

/// On a terminal `--color auto` colours, unless `NO_COLOR` is set. The
/// terminal is util-linux `script`'s pseudo-terminal.
#[test]
fn binary_honours_no_color_on_a_terminal() {
    let has_script = Command::new("script")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        has_script,
        "this test needs util-linux `script` for a pseudo-terminal"
    );
    // `script` runs the command through a shell: quote the paths.
    let command = format!(
        "'{}' check '{}'",
        env!("CARGO_BIN_EXE_syncc"),
        case_path("tests/cases/robustness/malformed.sync")
    );
    let on_terminal = |no_color: Option<&str>| {
        let mut script = Command::new("script");
        script
            .args(["-qec", &command, "/dev/null"])
            .env_remove("NO_COLOR");
        if let Some(v) = no_color {
            script.env("NO_COLOR", v);
        }
        let out = script.output().expect("running script");
        assert_eq!(out.status.code(), Some(1), "{}", text_of(&out.stdout));
        text_of(&out.stdout)
    };
    let coloured = on_terminal(None);
    assert!(
        coloured.contains(ESCAPE),
        "no colour on a terminal: {coloured:?}"
    );
    assert!(coloured.contains("sync::syntax::unexpected"));
    let plain = on_terminal(Some("1"));
    assert!(
        !plain.contains(ESCAPE),
        "colour despite NO_COLOR: {plain:?}"
    );
    assert!(plain.contains("sync::syntax::unexpected"));
}

/// The CLI passes `COLUMNS` through as the width; any width renders.
#[test]
fn any_render_width_renders() {
    let text = std::fs::read_to_string(case_path("tests/cases/robustness/malformed.sync"))
        .expect("reading the case");
    let (sources, result) = check_text("case.sync", &text, &MemoryFiles::default());
    let problems = result.expect_err("the case is malformed");
    for width in [0, 1, 2, 10, 80, 100_000, usize::MAX] {
        for color in [false, true] {
            let rendered = render_all(
                &problems,
                &sources,
                "case.sync",
                RenderOptions { width, color },
            );
            assert!(!rendered.is_empty(), "width {width}");
            if width >= 40 {
                assert!(
                    rendered.contains("sync::syntax::unexpected"),
                    "width {width}:\n{rendered}"
                );
            }
        }
    }
}

/// The deepest expression trees the lowering accepts (512 levels) are safe
/// for the checker when the caller's stack is small: the front end runs on
/// a stack that grows on demand. (Found here: 500 terms overflowed a 2 MiB
/// stack.)
#[test]
fn deepest_accepted_sums_check_on_a_small_stack() {
    for terms in [100, 400, 500, 511] {
        let sum = vec!["1 deg"; terms].join(" + ");
        let text = paper_with_reference(&format!("[{sum}, 0 deg]"));
        let outcome = examine_on_small_stack(text);
        assert!(
            matches!(outcome, Outcome::Checked { .. }),
            "{terms} terms: {outcome:?}"
        );
    }
    let sum = vec!["1 deg"; 513].join(" + ");
    let text = paper_with_reference(&format!("[{sum}, 0 deg]"));
    assert_code(
        &examine_on_small_stack(text.clone()),
        "sync::syntax::too_deep",
        &text,
    );
}

/// Rendering shares one copy of each file among its diagnostics and shows
/// the first `MAX_RENDERED`, so many errors in a large file stay cheap.
/// (Found here: 20,000 errors in a 330 KB file took 35 s and 5.9 GB.)
#[test]
fn thousand_errors_render() {
    for count in [1_000, 20_000] {
        let mut text = "model M {\n  joints q\n  param m: kg\n".to_owned();
        for i in 0..count {
            text += &format!("  let a{i} = zz\n");
        }
        text += "  inertia = [[m * 1 m^2]]\n  coriolis = [[0]]\n  gravity = [0 N m]\n}\n";
        let outcome = must_examine(&text);
        assert_eq!(
            outcome
                .codes()
                .iter()
                .filter(|c| *c == "sync::check::unknown_name")
                .count(),
            count
        );
    }
}

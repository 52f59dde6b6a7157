//! The canonical formatter behind `syncc fmt`: parses a file, prints its AST
//! in one fixed style, and keeps every comment.
//!
//! Style: 2-space indentation; one item, setting or robot value per line;
//! robot values `name = value  est e  in [lo, hi] unit` with the `=` column
//! aligned within a robot (settings likewise within a block); minimal
//! parentheses from the operator table of the parser; numbers and units as
//! written; lists that do not fit in [`MAX_WIDTH`] columns (or that hold a
//! comment) one element per line with a trailing comma; blank lines between
//! top-level items and around multi-line items; a final newline.
//!
//! Comments are found by scanning the source text (string literals
//! skipped). Each is emitted before the first line that starts after it;
//! a comment that followed code on the same source line stays at the end of
//! that line. A comment inside an expression printed on one line moves to
//! its own line just before that line, so that no comment is ever lost and
//! comments keep their order.

use crate::span::SourceId;
use crate::syntax::ast::*;
use crate::syntax::{self, SyntaxError};

#[cfg(test)]
mod tests;

/// Lines longer than this break their lists one element per line.
pub const MAX_WIDTH: usize = 100;

/// Formats one `.sync` file canonically, keeping every comment.
///
/// Returns the syntax error that stops the parse, if any; the output
/// always ends with a newline (an empty file stays empty).
pub fn format_source(text: &str) -> Result<String, SyntaxError> {
    let file = syntax::parse(SourceId(0), text)?;
    let mut printer = Printer::new(text);
    printer.file(&file);
    Ok(printer.finish())
}

/// One comment of the source: its byte range and text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Comment {
    /// Byte offset of `//` or `/*`.
    pub start: usize,
    /// Byte offset just past the comment (the newline is not included).
    pub end: usize,
    /// The comment as written (trailing whitespace of line comments removed).
    pub text: String,
}

/// Every comment of `text` in order, skipping string literals.
pub fn comments(text: &str) -> Vec<Comment> {
    crate::syntax::trivia::pieces(text)
        .filter(|(_, piece)| *piece == crate::syntax::trivia::Piece::Comment)
        .map(|(range, _)| {
            let body = &text[range.clone()];
            let text = if body.starts_with("//") {
                body.trim_end()
            } else {
                body
            };
            Comment {
                start: range.start,
                end: range.end,
                text: text.to_owned(),
            }
        })
        .collect()
}

/// One output line before rendering.
#[derive(Debug, Default)]
struct Line {
    indent: usize,
    text: String,
    trailing: Vec<String>,
    blank_before: bool,
    opens: bool,
    closes: bool,
    comment: bool,
}

struct Printer<'s> {
    src: &'s str,
    comments: Vec<Comment>,
    next: usize,
    lines: Vec<Line>,
    indent: usize,
    cur: Option<Line>,
    last_end: usize,
}

fn start(span: crate::span::Span) -> usize {
    span.start as usize
}

fn end(span: crate::span::Span) -> usize {
    span.end as usize
}

/// Operator precedence levels (higher binds tighter), as in the parser's
/// Pratt table.
const PREC_ADD: u8 = 1;
const PREC_MUL: u8 = 2;
const PREC_NEG: u8 = 3;
const PREC_POW: u8 = 4;
const PREC_POSTFIX: u8 = 5;
const PREC_ATOM: u8 = 6;

fn prec(e: &Expr) -> u8 {
    match &e.kind {
        ExprKind::Binary { op, .. } => match op {
            BinaryOp::Add | BinaryOp::Sub => PREC_ADD,
            BinaryOp::Mul | BinaryOp::Div => PREC_MUL,
            BinaryOp::Pow => PREC_POW,
        },
        ExprKind::Neg(_) => PREC_NEG,
        ExprKind::Derivative(_) => PREC_POSTFIX,
        _ => PREC_ATOM,
    }
}

fn op_prec(op: BinaryOp) -> u8 {
    match op {
        BinaryOp::Add | BinaryOp::Sub => PREC_ADD,
        BinaryOp::Mul | BinaryOp::Div => PREC_MUL,
        BinaryOp::Pow => PREC_POW,
    }
}

fn lhs_needs_parens(op: BinaryOp, lhs: &Expr) -> bool {
    match op {
        // Right-associative: `(a^b)^c` and `(-a)^b` keep their parentheses,
        // and so does `(2 m)^2`, which would otherwise read as `2 m^2`.
        BinaryOp::Pow => prec(lhs) <= PREC_POW || ends_with_unit(lhs),
        // `(2 m) / s` would otherwise read as the unit `m/s`.
        BinaryOp::Div => prec(lhs) < op_prec(op) || ends_with_unit(lhs),
        _ => prec(lhs) < op_prec(op),
    }
}

fn rhs_needs_parens(op: BinaryOp, rhs: &Expr) -> bool {
    match op {
        BinaryOp::Pow => prec(rhs) < PREC_POW,
        _ => prec(rhs) <= op_prec(op),
    }
}

/// True when `e`, printed, ends with a unit that an operator written after
/// it could extend.
fn ends_with_unit(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number {
            unit: Some(_),
            identity: false,
            ..
        } => true,
        ExprKind::Binary { op, rhs, .. } => !rhs_needs_parens(*op, rhs) && ends_with_unit(rhs),
        ExprKind::Neg(x) => prec(x) > PREC_NEG && ends_with_unit(x),
        _ => false,
    }
}

/// Pads `text` with spaces to `width` characters.
fn pad(text: &mut String, width: usize) {
    let len = text.chars().count();
    for _ in len..width {
        text.push(' ');
    }
}

/// True when `text` holds a blank line (two newlines with only whitespace
/// between them).
fn has_blank_line(text: &str) -> bool {
    let mut newlines = 0;
    for c in text.chars() {
        match c {
            '\n' => {
                newlines += 1;
                if newlines >= 2 {
                    return true;
                }
            }
            ' ' | '\t' | '\r' => {}
            _ => newlines = 0,
        }
    }
    false
}

impl<'s> Printer<'s> {
    fn new(src: &'s str) -> Self {
        Printer {
            src,
            comments: comments(src),
            next: 0,
            lines: Vec::new(),
            indent: 0,
            cur: None,
            last_end: 0,
        }
    }

    fn slice(&self, from: usize, to: usize) -> &'s str {
        self.src.get(from..to.max(from)).unwrap_or("")
    }

    // ------------------------------------------------------------ lines --

    /// Emits every pending comment that starts before `pos` on its own line.
    fn comments_before(&mut self, pos: usize) {
        while let Some(c) = self.comments.get(self.next) {
            if c.start >= pos {
                break;
            }
            let c = c.clone();
            self.next += 1;
            let blank = has_blank_line(self.slice(self.last_end, c.start));
            self.lines.push(Line {
                indent: self.indent,
                text: c.text,
                blank_before: blank,
                comment: true,
                ..Line::default()
            });
            self.last_end = self.last_end.max(c.end);
        }
    }

    /// True when a pending comment starts inside `[from, to)`.
    fn has_comment_in(&self, from: usize, to: usize) -> bool {
        self.comments[self.next..]
            .iter()
            .take_while(|c| c.start < to)
            .any(|c| c.start >= from)
    }

    /// Starts a line for source text beginning at `pos`.
    fn begin(&mut self, pos: usize) {
        self.comments_before(pos);
        let blank = has_blank_line(self.slice(self.last_end, pos));
        self.cur = Some(Line {
            indent: self.indent,
            blank_before: blank,
            ..Line::default()
        });
    }

    fn push(&mut self, text: &str) {
        if let Some(line) = &mut self.cur {
            line.text.push_str(text);
        }
    }

    fn width(&self) -> usize {
        self.cur
            .as_ref()
            .map_or(0, |l| 2 * l.indent + l.text.chars().count())
    }

    /// Ends the current line, whose source text ends at `pos`: comments
    /// inside it go just before it, comments after it on the same source
    /// line stay at its end.
    fn end(&mut self, pos: usize) {
        let Some(mut line) = self.cur.take() else {
            return;
        };
        // Interior comments.
        while let Some(c) = self.comments.get(self.next) {
            if c.start >= pos {
                break;
            }
            self.lines.push(Line {
                indent: line.indent,
                text: c.text.clone(),
                comment: true,
                ..Line::default()
            });
            self.next += 1;
        }
        // Trailing comments.
        let mut p = pos;
        while let Some(c) = self.comments.get(self.next) {
            let between = self.slice(p, c.start);
            if c.start >= p
                && between
                    .chars()
                    .all(|ch| matches!(ch, ' ' | '\t' | '\r' | ','))
            {
                line.trailing.push(c.text.clone());
                p = c.end;
                self.next += 1;
            } else {
                break;
            }
        }
        self.last_end = self.last_end.max(p);
        self.lines.push(line);
    }

    /// A whole line of text covering source `[from, to)`.
    fn line(&mut self, from: usize, text: &str, to: usize) {
        self.begin(from);
        self.push(text);
        self.end(to);
    }

    /// The position of the first `want` at or after `from`, skipping
    /// whitespace and comments; `from` if something else comes first.
    fn find(&self, from: usize, want: u8) -> usize {
        let i = self.skip_trivia(from);
        if self.src.as_bytes().get(i) == Some(&want) {
            i
        } else {
            from
        }
    }

    /// The position of the first byte at or after `from` that is neither
    /// whitespace nor inside a comment.
    fn skip_trivia(&self, from: usize) -> usize {
        let bytes = self.src.as_bytes();
        let mut i = from;
        while i < bytes.len() {
            match bytes[i] {
                b' ' | b'\t' | b'\r' | b'\n' => i += 1,
                b'/' if bytes.get(i + 1) == Some(&b'/') => {
                    while i < bytes.len() && bytes[i] != b'\n' {
                        i += 1;
                    }
                }
                b'/' if bytes.get(i + 1) == Some(&b'*') => {
                    i += 2;
                    while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/'))
                    {
                        i += 1;
                    }
                    i += 2;
                }
                _ => return i,
            }
        }
        bytes.len()
    }

    /// The position after any `(`, whitespace and comments at `from`.
    fn skip_parens(&self, from: usize) -> usize {
        let mut i = self.skip_trivia(from);
        while self.src.as_bytes().get(i) == Some(&b'(') {
            i = self.skip_trivia(i + 1);
        }
        i
    }

    /// Opens a block: the current line ends with ` {` at source `brace`.
    fn open_block(&mut self, brace: usize) {
        self.push(" {");
        if let Some(line) = &mut self.cur {
            line.opens = true;
        }
        self.end(brace + 1);
        self.indent += 1;
    }

    /// Closes a block whose `}` is at source `brace`.
    fn close_block(&mut self, brace: usize) {
        self.comments_before(brace);
        self.indent = self.indent.saturating_sub(1);
        self.begin(brace);
        if let Some(line) = &mut self.cur {
            line.closes = true;
        }
        self.push("}");
        self.end(brace + 1);
    }

    /// Marks a forced blank line before the lines from `index` on.
    fn blank_at(&mut self, index: usize) {
        if let Some(line) = self.lines.get_mut(index) {
            line.blank_before = true;
        }
    }

    /// True when the lines `[from, to)` open a block or a broken list.
    fn opens_block(&self, from: usize, to: usize) -> bool {
        self.lines[from..to].iter().any(|l| l.opens)
    }

    /// The column of each line's trailing comments: consecutive code lines
    /// at one indentation with trailing comments (no blank line between)
    /// align them.
    fn comment_columns(&self) -> Vec<usize> {
        let mut columns = vec![0; self.lines.len()];
        let mut i = 0;
        while i < self.lines.len() {
            let aligned = |l: &Line| !l.comment && !l.trailing.is_empty() && !l.text.is_empty();
            if !aligned(&self.lines[i]) {
                i += 1;
                continue;
            }
            let mut j = i + 1;
            while j < self.lines.len()
                && aligned(&self.lines[j])
                && !self.lines[j].blank_before
                && self.lines[j].indent == self.lines[i].indent
            {
                j += 1;
            }
            let column = self.lines[i..j]
                .iter()
                .map(|l| 2 * l.indent + l.text.chars().count() + 2)
                .max()
                .unwrap_or(0);
            for c in &mut columns[i..j] {
                *c = column;
            }
            i = j;
        }
        columns
    }

    fn finish(mut self) -> String {
        self.comments_before(usize::MAX);
        let columns = self.comment_columns();
        let mut out = String::new();
        let mut prev: Option<&Line> = None;
        for (index, line) in self.lines.iter().enumerate() {
            if let Some(p) = prev {
                if line.blank_before && !p.opens && !line.closes {
                    out.push('\n');
                }
            }
            for _ in 0..line.indent {
                out.push_str("  ");
            }
            out.push_str(&line.text);
            let mut width = 2 * line.indent + line.text.chars().count();
            for comment in &line.trailing {
                if !line.text.is_empty() {
                    let column = columns.get(index).copied().unwrap_or(0).max(width + 2);
                    for _ in width..column {
                        out.push(' ');
                    }
                    width = column;
                }
                out.push_str(comment);
            }
            let trimmed = out.trim_end_matches([' ', '\t']).len();
            out.truncate(trimmed);
            out.push('\n');
            prev = Some(line);
        }
        out
    }

    // ------------------------------------------------------------ items --

    fn file(&mut self, file: &File) {
        let mut prev_use = false;
        for (i, item) in file.items.iter().enumerate() {
            let first = self.lines.len();
            let is_use = matches!(item, Item::Use(_));
            match item {
                Item::Use(u) => self.use_decl(u),
                Item::Model(m) => self.model(m),
                Item::Scenario(s) => self.scenario(s),
            }
            if i > 0 && !(is_use && prev_use) {
                self.blank_at(first);
            }
            prev_use = is_use;
        }
    }

    fn use_decl(&mut self, u: &UseDecl) {
        let text = match &u.target {
            UseTarget::Std { segments } => {
                let names: Vec<&str> = segments.iter().map(|s| s.name.as_str()).collect();
                format!("use {}", names.join("::"))
            }
            UseTarget::File { path, .. } => format!("use \"{path}\""),
        };
        self.line(start(u.span), &text, end(u.span));
    }

    fn model(&mut self, m: &ModelDecl) {
        self.begin(start(m.span));
        self.push(&format!("model {}", m.name.name));
        let brace = self.find(end(m.name.span), b'{');
        let close = end(m.span).saturating_sub(1);
        if m.items.is_empty() && !self.has_comment_in(brace, close) {
            self.push(" {}");
            self.end(end(m.span));
            return;
        }
        self.open_block(brace);
        let mut prev: Option<(usize, usize)> = None;
        for item in &m.items {
            let first = self.lines.len();
            self.model_item(item);
            let range = (first, self.lines.len());
            self.separate(prev, range, false);
            prev = Some(range);
        }
        self.close_block(end(m.span).saturating_sub(1));
    }

    /// Forces a blank line between two consecutive children when either
    /// opens a block or a broken list (or `always`).
    fn separate(&mut self, prev: Option<(usize, usize)>, this: (usize, usize), always: bool) {
        if let Some((a, b)) = prev {
            if always || self.opens_block(a, b) || self.opens_block(this.0, this.1) {
                self.blank_at(this.0);
            }
        }
    }

    fn model_item(&mut self, item: &ModelItem) {
        match item {
            ModelItem::Joints { names, span } => {
                let names: Vec<&str> = names.iter().map(|n| n.name.as_str()).collect();
                self.line(
                    start(*span),
                    &format!("joints {}", names.join(", ")),
                    end(*span),
                );
            }
            ModelItem::Param { name, unit, span } => {
                let mut text = format!("param {}", name.name);
                if let Some(u) = unit {
                    text.push_str(": ");
                    text.push_str(&self.unit(u));
                }
                self.line(start(*span), &text, end(*span));
            }
            ModelItem::Const { name, value, span } | ModelItem::Let { name, value, span } => {
                let keyword = if matches!(item, ModelItem::Const { .. }) {
                    "const"
                } else {
                    "let"
                };
                self.begin(start(*span));
                self.push(&format!("{keyword} {} = ", name.name));
                self.tail(value, "");
                self.end(end(*span));
            }
            ModelItem::Definition {
                kind, value, span, ..
            } => {
                self.begin(start(*span));
                self.push(&format!("{} = ", kind.keyword()));
                match value {
                    DefinitionValue::Auto(_) => self.push("auto"),
                    DefinitionValue::Expr(e) => self.tail(e, ""),
                }
                self.end(end(*span));
            }
        }
    }

    fn scenario(&mut self, s: &ScenarioDecl) {
        self.begin(start(s.span));
        self.push(&format!("scenario {}", s.name.name));
        let brace = self.find(end(s.name.span), b'{');
        let close = end(s.span).saturating_sub(1);
        if s.items.is_empty() && !self.has_comment_in(brace, close) {
            self.push(" {}");
            self.end(end(s.span));
            return;
        }
        self.open_block(brace);
        let mut prev: Option<((usize, usize), bool)> = None;
        for item in &s.items {
            let first = self.lines.len();
            let robot = matches!(item, ScenarioItem::Robot(_) | ScenarioItem::Fleet(_));
            self.scenario_item(item);
            let range = (first, self.lines.len());
            let always = robot || prev.is_some_and(|(_, r)| r);
            self.separate(prev.map(|(r, _)| r), range, always);
            prev = Some((range, robot));
        }
        self.close_block(end(s.span).saturating_sub(1));
    }

    fn scenario_item(&mut self, item: &ScenarioItem) {
        match item {
            ScenarioItem::Robot(r) => {
                self.begin(start(r.span));
                self.push(&format!("robot {}: {}", r.name.name, r.model.name));
                let brace = self.find(end(r.model.span), b'{');
                self.robot_body(&r.items, brace, end(r.span));
            }
            ScenarioItem::Fleet(f) => {
                self.begin(start(f.span));
                let count = self.expr(&f.count);
                self.push(&format!("fleet {}[{count}]: {}", f.name.name, f.model.name));
                let brace = self.find(end(f.model.span), b'{');
                self.robot_body(&f.items, brace, end(f.span));
            }
            ScenarioItem::Graph(g) => self.graph(g),
            ScenarioItem::Controller(b) => self.settings_block("controller", b),
            ScenarioItem::Simulate(b) => self.settings_block("simulate", b),
            ScenarioItem::Reference { value, span } => {
                self.begin(start(*span));
                self.push("reference = ");
                self.tail(value, "");
                self.end(end(*span));
            }
            ScenarioItem::Disturbance { robot, value, span } => {
                self.begin(start(*span));
                self.push(&format!("disturbance {} = ", robot.name));
                self.tail(value, "");
                self.end(end(*span));
            }
        }
    }

    /// A robot's (or fleet's) braces and items; the header line is open.
    fn robot_body(&mut self, items: &[RobotItem], brace: usize, span_end: usize) {
        let close = span_end.saturating_sub(1);
        if items.is_empty() && !self.has_comment_in(brace, close) {
            self.push(" {}");
            self.end(span_end);
            return;
        }
        self.open_block(brace);
        let width = items
            .iter()
            .filter_map(|i| match i {
                RobotItem::Value(v) => Some(v.name.name.chars().count()),
                _ => None,
            })
            .max()
            .unwrap_or(0);
        let columns: Vec<(String, String, String)> = items
            .iter()
            .filter_map(|i| match i {
                RobotItem::Value(v) => self.value_columns(v),
                _ => None,
            })
            .collect();
        let value_w = columns
            .iter()
            .map(|c| c.0.chars().count())
            .max()
            .unwrap_or(0);
        let est_w = columns
            .iter()
            .filter(|c| !c.1.is_empty())
            .map(|c| c.1.chars().count())
            .max()
            .unwrap_or(0);
        let widths = (width, value_w, est_w);
        let mut prev: Option<(usize, usize)> = None;
        for item in items {
            let first = self.lines.len();
            match item {
                RobotItem::Value(v) => self.param_value(v, widths),
                RobotItem::Limit(l) => {
                    let text = format!("limit {} in {}", l.joint.name, self.bounds(&l.bounds));
                    self.line(start(l.span), &text, end(l.span));
                }
                RobotItem::Controller(b) => self.settings_block("controller", b),
            }
            let range = (first, self.lines.len());
            self.separate(prev, range, false);
            prev = Some(range);
        }
        self.close_block(close);
    }

    /// The columns of a robot value: value, `est e`, interval (empty when
    /// absent); `None` when it has neither estimate nor interval.
    fn value_columns(&self, v: &ParamValue) -> Option<(String, String, String)> {
        if v.estimate.is_none() && v.interval.is_none() {
            return None;
        }
        let value = self.expr(&v.value);
        let estimate = v
            .estimate
            .as_ref()
            .map_or_else(String::new, |e| format!("est {}", self.expr(e)));
        let interval = match &v.interval {
            None => String::new(),
            Some(i) => match &i.kind {
                IntervalKind::Bounds(b) => format!("in {}", self.bounds(b)),
                IntervalKind::PlusMinus { delta, percent } => {
                    let ascii = self.slice(start(i.span), end(i.span)).starts_with("+-");
                    format!(
                        "{} {}{}",
                        if ascii { "+-" } else { "±" },
                        self.expr(delta),
                        if *percent { "%" } else { "" }
                    )
                }
            },
        };
        Some((value, estimate, interval))
    }

    /// One robot value; `widths` are the name, value and estimate columns.
    fn param_value(&mut self, v: &ParamValue, widths: (usize, usize, usize)) {
        let (name_w, value_w, est_w) = widths;
        self.begin(start(v.span));
        self.push(&format!("{:<name_w$} = ", v.name.name));
        match self.value_columns(v) {
            None => self.tail(&v.value, ""),
            Some((value, estimate, interval)) => {
                let mut text = value;
                if !estimate.is_empty() {
                    pad(&mut text, value_w);
                    text.push_str("  ");
                    text.push_str(&estimate);
                }
                if !interval.is_empty() {
                    if estimate.is_empty() {
                        pad(&mut text, value_w);
                    } else {
                        let col = value_w + 2 + est_w;
                        pad(&mut text, col);
                    }
                    text.push_str("  ");
                    text.push_str(&interval);
                }
                self.push(&text);
            }
        }
        self.end(end(v.span));
    }

    fn bounds(&self, b: &Bounds) -> String {
        let mut text = format!("[{}, {}]", self.expr(&b.lo), self.expr(&b.hi));
        if let Some(u) = &b.unit {
            text.push(' ');
            text.push_str(&self.unit(u));
        }
        text
    }

    fn graph_item_text(item: &GraphItem) -> (String, usize, usize) {
        match item {
            GraphItem::Chain { nodes, span } => {
                let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
                (names.join(" -- "), start(*span), end(*span))
            }
            GraphItem::Generator { kind, nodes, span } => {
                let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
                (
                    format!("{}({})", kind.name, names.join(", ")),
                    start(*span),
                    end(*span),
                )
            }
        }
    }

    fn graph(&mut self, g: &GraphDecl) {
        self.begin(start(g.span));
        self.push("graph");
        if let [item @ GraphItem::Generator { .. }] = g.items.as_slice() {
            let (text, _, to) = Self::graph_item_text(item);
            self.push(" ");
            self.push(&text);
            self.end(to.max(end(g.span)));
            return;
        }
        let brace = self.find(start(g.span) + "graph".len(), b'{');
        let close = end(g.span).saturating_sub(1);
        if g.items.is_empty() && !self.has_comment_in(brace, close) {
            self.push(" {}");
            self.end(end(g.span));
            return;
        }
        self.open_block(brace);
        for item in &g.items {
            let (text, from, to) = Self::graph_item_text(item);
            self.line(from, &text, to);
        }
        self.close_block(close);
    }

    fn settings_block(&mut self, keyword: &str, b: &SettingsBlock) {
        self.begin(start(b.span));
        self.push(keyword);
        let brace = self.find(start(b.span) + keyword.len(), b'{');
        let close = end(b.span).saturating_sub(1);
        if b.settings.is_empty() && !self.has_comment_in(brace, close) {
            self.push(" {}");
            self.end(end(b.span));
            return;
        }
        self.open_block(brace);
        let width = b
            .settings
            .iter()
            .map(|s| s.key.name.chars().count())
            .max()
            .unwrap_or(0);
        for s in &b.settings {
            self.begin(start(s.span));
            self.push(&format!("{:<width$} = ", s.key.name));
            self.tail(&s.value, "");
            self.end(end(s.span));
        }
        self.close_block(close);
    }

    // ------------------------------------------------------ expressions --

    /// Prints `e` then `suffix` at the end of the open line, breaking a list
    /// one element per line when it does not fit or holds a comment.
    fn tail(&mut self, e: &Expr, suffix: &str) {
        let flat = self.expr(e);
        let fits = self.width() + flat.chars().count() + suffix.chars().count() <= MAX_WIDTH;
        let ExprKind::List(elements) = &e.kind else {
            if fits || !(self.sum_chain(e, suffix) || self.scaled_sum(e, suffix)) {
                self.push(&flat);
                self.push(suffix);
            }
            return;
        };
        let Some(last) = elements.last() else {
            self.push(&flat);
            self.push(suffix);
            return;
        };
        // The brackets themselves, inside any parentheses around the list.
        let open = self.find(self.skip_parens(start(e.span)), b'[');
        let mut close = self.skip_trivia(end(last.span));
        if self.src.as_bytes().get(close) == Some(&b',') {
            close = self.skip_trivia(close + 1);
        }
        if fits && !self.has_comment_in(open, close + 1) {
            self.push(&flat);
            self.push(suffix);
            return;
        }
        self.push("[");
        if let Some(line) = &mut self.cur {
            line.opens = true;
        }
        self.end(open + 1);
        self.indent += 1;
        for element in elements {
            self.begin(start(element.span));
            if let Some(line) = &mut self.cur {
                line.blank_before = false;
            }
            self.tail(element, ",");
            self.end(end(element.span));
        }
        self.indent = self.indent.saturating_sub(1);
        self.comments_before(close);
        self.begin(close);
        if let Some(line) = &mut self.cur {
            line.closes = true;
            line.blank_before = false;
        }
        self.push("]");
        self.push(suffix);
    }

    /// Prints a too-long sum `t0 + t1 - t2 ...` over several lines, breaking
    /// before an operator when the next term would pass [`MAX_WIDTH`];
    /// continuation lines are indented two levels. False (nothing printed)
    /// when `e` is not a sum.
    fn sum_chain(&mut self, e: &Expr, suffix: &str) -> bool {
        let mut terms: Vec<(Option<BinaryOp>, &Expr)> = Vec::new();
        let mut cur = e;
        while let ExprKind::Binary { op, lhs, rhs } = &cur.kind {
            if !matches!(op, BinaryOp::Add | BinaryOp::Sub) {
                break;
            }
            terms.push((Some(*op), rhs));
            cur = lhs;
        }
        if terms.is_empty() {
            return false;
        }
        terms.push((None, cur));
        terms.reverse();
        let base = self.indent;
        let mut prev_end = 0usize;
        for (k, (op, term)) in terms.iter().enumerate() {
            // The right operand of `+` or `-` is parenthesised when it is itself
            // a sum (`a - (b - c)`).
            let mut text = self.expr(term);
            if let Some(op) = op {
                if rhs_needs_parens(*op, term) {
                    text = format!("({text})");
                }
                text = format!("{} {text}", op.symbol());
            }
            let last = k + 1 == terms.len();
            let extra = if last { suffix.chars().count() } else { 0 };
            let width = self.width() + 1 + text.chars().count() + extra;
            if k > 0 && width > MAX_WIDTH && self.width() > 2 * (base + 2) {
                self.end(prev_end);
                self.indent = base + 2;
                self.begin(start(term.span));
                if let Some(line) = &mut self.cur {
                    line.blank_before = false;
                }
            } else if k > 0 {
                self.push(" ");
            }
            self.push(&text);
            prev_end = end(term.span);
        }
        self.push(suffix);
        self.indent = base;
        true
    }

    /// Prints a too-long `a * (t0 + t1 ...)` (or `/`) with the parenthesised
    /// sum broken as in [`Printer::sum_chain`]. False (nothing printed) when
    /// `e` is not of that shape.
    fn scaled_sum(&mut self, e: &Expr, suffix: &str) -> bool {
        let ExprKind::Binary { op, lhs, rhs } = &e.kind else {
            return false;
        };
        let is_sum = matches!(
            &rhs.kind,
            ExprKind::Binary {
                op: BinaryOp::Add | BinaryOp::Sub,
                ..
            }
        );
        if !matches!(op, BinaryOp::Mul | BinaryOp::Div) || !is_sum {
            return false;
        }
        let mut l = self.expr(lhs);
        if lhs_needs_parens(*op, lhs) {
            l = format!("({l})");
        }
        self.push(&format!("{l} {} (", op.symbol()));
        self.sum_chain(rhs, &format!("){suffix}"))
    }

    /// `e` on one line with minimal parentheses.
    fn expr(&self, e: &Expr) -> String {
        crate::stack::guarded(|| self.expr_unguarded(e))
    }

    fn expr_unguarded(&self, e: &Expr) -> String {
        match &e.kind {
            ExprKind::Number {
                value,
                unit,
                identity,
            } => {
                let mut text = self.number(e, *value);
                if let Some(u) = unit {
                    text.push(' ');
                    text.push_str(&self.unit(u));
                }
                if *identity {
                    text.push_str(" I");
                }
                text
            }
            ExprKind::Name(name) => name.clone(),
            ExprKind::Derivative(x) => {
                let inner = self.expr(x);
                if prec(x) < PREC_POSTFIX {
                    format!("({inner})'")
                } else {
                    format!("{inner}'")
                }
            }
            ExprKind::Neg(x) => {
                let inner = self.expr(x);
                // `-(-a)` rather than `--a`, which reads like a graph edge.
                if prec(x) <= PREC_NEG {
                    format!("-({inner})")
                } else {
                    format!("-{inner}")
                }
            }
            ExprKind::Binary { op, lhs, rhs } => {
                let mut l = self.expr(lhs);
                if lhs_needs_parens(*op, lhs) {
                    l = format!("({l})");
                }
                let mut r = self.expr(rhs);
                if rhs_needs_parens(*op, rhs) {
                    r = format!("({r})");
                }
                match op {
                    BinaryOp::Pow => format!("{l}^{r}"),
                    _ => format!("{l} {} {r}", op.symbol()),
                }
            }
            ExprKind::Call { func, args } => {
                let args: Vec<String> = args
                    .iter()
                    .map(|a| match &a.name {
                        Some(n) => format!("{}: {}", n.name, self.expr(&a.value)),
                        None => self.expr(&a.value),
                    })
                    .collect();
                format!("{}({})", func.name, args.join(", "))
            }
            ExprKind::List(elements) => {
                let parts: Vec<String> = elements.iter().map(|x| self.expr(x)).collect();
                format!("[{}]", parts.join(", "))
            }
        }
    }

    /// The number literal as written at the start of `e`'s span (after any
    /// parentheses), or `value` printed if that text is not found.
    fn number(&self, e: &Expr, value: f64) -> String {
        let bytes = self.src.as_bytes();
        let stop = end(e.span).min(bytes.len());
        let mut i = self.skip_parens(start(e.span));
        let from = i;
        while i < stop && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
            i += 1;
        }
        if i < stop && (bytes[i] == b'e' || bytes[i] == b'E') {
            let mut k = i + 1;
            if k < stop && (bytes[k] == b'+' || bytes[k] == b'-') {
                k += 1;
            }
            if k < stop && bytes[k].is_ascii_digit() {
                while k < stop && bytes[k].is_ascii_digit() {
                    k += 1;
                }
                i = k;
            }
        }
        let text = self.slice(from, i);
        match text.parse::<f64>() {
            Ok(v) if v == value => text.to_owned(),
            _ => format!("{value:?}"),
        }
    }

    /// A unit as written: factors separated by spaces, `/` kept.
    fn unit(&self, u: &Unit) -> String {
        let mut text = String::new();
        let mut prev_end: Option<usize> = None;
        for f in &u.factors {
            if let Some(p) = prev_end {
                if self.skip_trivia(p) < start(f.span) {
                    text.push('/');
                } else {
                    text.push(' ');
                }
            }
            // A factor is atomic in the grammar: its text is `name^exp`.
            text.push_str(self.slice(start(f.span), end(f.span)));
            prev_end = Some(end(f.span));
        }
        text
    }
}

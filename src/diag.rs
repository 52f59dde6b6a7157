//! Rendering diagnostics: attaches each stage error to the source file its
//! span points into and renders the whole set, sorted by position, as one
//! miette report whose entries are `#[related]`.
//!
//! Stage errors carry crate [`Span`]s (file id + byte range); this module is
//! the edge where they meet miette's `SourceCode`.

use crate::source::SourceMap;
use crate::span::Span;
use miette::{
    Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, Severity,
    SourceCode,
};
use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

/// At most this many diagnostics are rendered; the summary counts them all.
pub const MAX_RENDERED: usize = 100;

/// How to render.
#[derive(Clone, Copy, Debug)]
pub struct RenderOptions {
    /// Terminal width to wrap at.
    pub width: usize,
    /// Whether to use colour.
    pub color: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 100,
            color: false,
        }
    }
}

/// One diagnostic with the file its span points into.
struct Located<'a> {
    inner: &'a dyn Diagnostic,
    source: Option<NamedSource<Arc<str>>>,
}

impl fmt::Debug for Located<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.inner.to_string())
    }
}

impl fmt::Display for Located<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self.inner, f)
    }
}

impl std::error::Error for Located<'_> {}

impl Diagnostic for Located<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.inner.code()
    }
    fn severity(&self) -> Option<Severity> {
        self.inner.severity()
    }
    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.inner.help()
    }
    fn url<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.inner.url()
    }
    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.source.as_ref().map(|s| s as &dyn SourceCode)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        self.source.as_ref()?;
        self.inner.labels()
    }
}

/// The report: a summary line with every diagnostic related to it.
struct Report<'a> {
    summary: String,
    related: Vec<Located<'a>>,
}

impl fmt::Debug for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.summary)
    }
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.summary)
    }
}

impl std::error::Error for Report<'_> {}

impl Diagnostic for Report<'_> {
    fn severity(&self) -> Option<Severity> {
        let all_warnings = self
            .related
            .iter()
            .all(|d| d.severity() == Some(Severity::Warning));
        Some(if all_warnings {
            Severity::Warning
        } else {
            Severity::Error
        })
    }
    fn related<'b>(&'b self) -> Option<Box<dyn Iterator<Item = &'b dyn Diagnostic> + 'b>> {
        Some(Box::new(self.related.iter().map(|d| d as &dyn Diagnostic)))
    }
}

/// Renders `items` (each a diagnostic and its main span), sorted by file and
/// position, under a summary line naming `subject`.
pub fn render(
    items: &[(&dyn Diagnostic, Span)],
    sources: &SourceMap,
    subject: &str,
    options: RenderOptions,
) -> String {
    let mut sorted: Vec<&(&dyn Diagnostic, Span)> = items.iter().collect();
    sorted.sort_by_key(|(_, span)| (span.source, span.start, span.end));
    let errors = sorted
        .iter()
        .filter(|(d, _)| d.severity() != Some(Severity::Warning))
        .count();
    let warnings = sorted.len() - errors;
    let mut summary = summary_line(subject, errors, warnings);
    if sorted.len() > MAX_RENDERED {
        summary = format!("{summary} (the first {MAX_RENDERED} are shown)");
        sorted.truncate(MAX_RENDERED);
    }
    // One shared copy of each file's text, however many diagnostics point
    // into it.
    let mut shared: BTreeMap<crate::span::SourceId, Arc<str>> = BTreeMap::new();
    let related = sorted
        .into_iter()
        .map(|(d, span)| Located {
            inner: *d,
            source: sources.get(span.source).map(|f| {
                let text = shared
                    .entry(span.source)
                    .or_insert_with(|| Arc::from(f.text.as_str()))
                    .clone();
                NamedSource::new(f.name.clone(), text).with_language("sync")
            }),
        })
        .collect();
    let report = Report { summary, related };
    let theme = if options.color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_width(options.width)
        .with_links(false);
    let mut out = String::new();
    if handler.render_report(&mut out, &report).is_err() {
        out = report.summary.clone();
    }
    out
}

/// "`x`: 2 errors, 1 warning".
fn summary_line(subject: &str, errors: usize, warnings: usize) -> String {
    let plural = |n: usize, word: &str| format!("{n} {word}{}", if n == 1 { "" } else { "s" });
    match (errors, warnings) {
        (0, w) => format!("`{subject}`: {}", plural(w, "warning")),
        (e, 0) => format!("`{subject}`: {}", plural(e, "error")),
        (e, w) => format!(
            "`{subject}`: {}, {}",
            plural(e, "error"),
            plural(w, "warning")
        ),
    }
}

//! Diagnostics: errors and warnings with source spans, labels and hints, rendered like rustc
//! (via ariadne) for humans and as JSON for tools.

use std::fmt::Write as _;

use ariadne::{CharSet, Config, IndexType, Label, Report, ReportKind, Source};
use petri::Span;
use serde::Serialize;

/// How bad a diagnostic is.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// The mission cannot be compiled.
    Error,
    /// The mission compiles but probably does not do what was meant.
    Warning,
}

/// A message about a place in the source.
#[derive(Clone, Debug, Serialize)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Stable short code, e.g. `E0101`.
    pub code: &'static str,
    /// One-line message.
    pub message: String,
    /// The primary location and what to say there.
    pub primary: (Span, String),
    /// Further locations.
    pub secondary: Vec<(Span, String)>,
    /// What to do about it.
    pub help: Option<String>,
    /// Extra facts.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// An error at `span`.
    pub fn error(
        code: &'static str,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Self {
        Self {
            severity: Severity::Error,
            code,
            message: message.into(),
            primary: (span, label.into()),
            secondary: Vec::new(),
            help: None,
            notes: Vec::new(),
        }
    }
    /// A warning at `span`.
    pub fn warning(
        code: &'static str,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Self {
        Self {
            severity: Severity::Warning,
            ..Self::error(code, message, span, label)
        }
    }
    /// Adds a secondary label.
    pub fn with_label(mut self, span: Span, label: impl Into<String>) -> Self {
        self.secondary.push((span, label.into()));
        self
    }
    /// Sets the help text.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
    /// Adds a note.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }
    /// Whether it is an error.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// Line starts of a source, for many line/column lookups (each a binary search).
#[derive(Clone, Debug)]
pub struct LineIndex {
    starts: Vec<u32>,
}

impl LineIndex {
    /// Indexes `src`.
    pub fn new(src: &str) -> Self {
        let mut starts = vec![0u32];
        starts.extend(
            src.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i as u32 + 1),
        );
        Self { starts }
    }
    /// 1-based line and column (in bytes) of a byte offset.
    pub fn line_col(&self, offset: u32) -> (usize, usize) {
        let line = self.starts.partition_point(|&s| s <= offset).max(1);
        (line, (offset - self.starts[line - 1]) as usize + 1)
    }
}

/// 1-based line and column of a byte offset.
pub fn line_col(src: &str, offset: u32) -> (usize, usize) {
    let off = (offset as usize).min(src.len());
    let before = &src[..off];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

/// Renders diagnostics for a terminal (`color`) or for files and snapshots (plain).
pub fn render(diags: &[Diagnostic], file: &str, src: &str, color: bool) -> String {
    let mut out = Vec::new();
    let config = Config::default()
        .with_color(color)
        .with_index_type(IndexType::Byte)
        .with_char_set(if color {
            CharSet::Unicode
        } else {
            CharSet::Ascii
        });
    let range = |s: Span| {
        let a = (s.start as usize).min(src.len());
        let b = (s.end as usize).clamp(a, src.len());
        (file, a..b)
    };
    let source = Source::from(src);
    let mut plain = String::new();
    // Errors first: a cap must not hide them behind warnings.
    let shown = diags
        .iter()
        .filter(|d| d.is_error())
        .chain(diags.iter().filter(|d| !d.is_error()));
    for d in shown.take(MAX_RENDERED) {
        // A line too long to echo (a generated mission on one line) is cut around the
        // span, without ariadne's snippet.
        let spans = std::iter::once(d.primary.0).chain(d.secondary.iter().map(|(s, _)| *s));
        if spans
            .into_iter()
            .any(|s| line_of(src, s).1.len() > MAX_ECHOED)
        {
            plain += &render_cut(d, file, src);
            continue;
        }
        let kind = match d.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning => ReportKind::Warning,
        };
        let mut r = Report::build(kind, range(d.primary.0))
            .with_config(config)
            .with_code(d.code)
            .with_message(&d.message)
            .with_label(Label::new(range(d.primary.0)).with_message(&d.primary.1));
        for (s, l) in &d.secondary {
            r = r.with_label(Label::new(range(*s)).with_message(l));
        }
        if let Some(h) = &d.help {
            r = r.with_help(h);
        }
        for n in &d.notes {
            r = r.with_note(n);
        }
        if r.finish().write((file, &source), &mut out).is_err() {
            let _ = writeln!(String::new(), "could not render");
        }
    }
    let mut text = String::from_utf8_lossy(&out).into_owned() + &plain;
    if diags.len() > MAX_RENDERED {
        let errors = diags.iter().filter(|d| d.is_error()).count();
        let _ = writeln!(
            text,
            "... and {} more diagnostics ({errors} errors in all; the first {MAX_RENDERED} are shown)",
            diags.len() - MAX_RENDERED
        );
    }
    text
}

/// At most this many diagnostics are rendered, errors first (the rest are counted).
pub const MAX_RENDERED: usize = 20;

/// Source lines longer than this (bytes) are cut around the span when echoed.
pub const MAX_ECHOED: usize = 400;

/// The 1-based line number of `s`'s start and the text of that line.
fn line_of(src: &str, s: Span) -> (usize, &str) {
    let at = (s.start as usize).min(src.len());
    let start = src[..at].rfind('\n').map_or(0, |i| i + 1);
    let end = src[at..].find('\n').map_or(src.len(), |i| at + i);
    (src[..start].matches('\n').count() + 1, &src[start..end])
}

/// One diagnostic as plain text, its line cut to 80 bytes around the span.
fn render_cut(d: &Diagnostic, file: &str, src: &str) -> String {
    let (line, text) = line_of(src, d.primary.0);
    let line_start = text.as_ptr() as usize - src.as_ptr() as usize;
    let col = (d.primary.0.start as usize).saturating_sub(line_start);
    let floor = |mut i: usize| {
        while i > 0 && !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let a = floor(col.saturating_sub(40));
    let b = floor((col + 40).min(text.len()));
    let kind = if d.is_error() { "error" } else { "warning" };
    let cut = if text.len() > MAX_ECHOED {
        format!(" (a line of {} bytes, cut)", text.len())
    } else {
        String::new()
    };
    let mut out = format!(
        "[{}] {kind}: {}\n  --> {file}:{line}:{}{cut}\n   | ...{}...\n   |    {}^ {}\n",
        d.code,
        d.message,
        col + 1,
        &text[a..b],
        " ".repeat(text[a..floor(col.min(text.len()))].chars().count()),
        d.primary.1
    );
    for (span, label) in &d.secondary {
        let (l, t) = line_of(src, *span);
        let start = t.as_ptr() as usize - src.as_ptr() as usize;
        let c = (span.start as usize).saturating_sub(start) + 1;
        out += &format!("   = {label} (at {file}:{l}:{c})\n");
    }
    if let Some(h) = &d.help {
        out += &format!("   = help: {h}\n");
    }
    for n in &d.notes {
        out += &format!("   = note: {n}\n");
    }
    out
}

//! The parsing context: the source text, its line index and the errors found so far.

use std::ops::Range;

use crate::diag::Diagnostic;

/// At most this many errors are kept; the rest are counted.
const MAX_DIAGNOSTICS: usize = 100;
/// Source lines longer than this are shown as a window around the error.
const SNIPPET_WIDTH: usize = 120;

/// Shared state of one parse.
pub(crate) struct Cx<'s> {
    /// The spec text.
    pub src: &'s str,
    /// File label for diagnostics.
    pub file: &'s str,
    /// Byte offset of the start of every line.
    line_starts: Vec<usize>,
    /// Errors collected so far.
    pub diags: Vec<Diagnostic>,
    /// Errors dropped because of the cap.
    pub dropped: usize,
    /// Spans of TOML syntax errors: later errors there are consequences, not news.
    syntax_spans: Vec<Range<usize>>,
}

impl<'s> Cx<'s> {
    /// A context over `src`, reporting against `file`.
    pub fn new(src: &'s str, file: &'s str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(src.match_indices('\n').map(|(i, _)| i + 1));
        Cx {
            src,
            file,
            line_starts,
            diags: Vec::new(),
            dropped: 0,
            syntax_spans: Vec::new(),
        }
    }

    /// A diagnostic located at byte range `span` (clamped to the source).
    pub fn at(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> Diagnostic {
        let start = floor_boundary(self.src, span.start);
        let end = floor_boundary(self.src, span.end.max(start));
        let line_idx = self.line_starts.partition_point(|&s| s <= start) - 1;
        let line_start = self.line_starts[line_idx];
        let line_end = self.src[line_start..]
            .find('\n')
            .map_or(self.src.len(), |i| line_start + i);
        let line_text = self.src[line_start..line_end].trim_end_matches('\r');
        let column = self.src[line_start..start].chars().count() + 1;
        let caret_end = end.min(line_start + line_text.len()).max(start);
        let caret_len = self.src[start..caret_end].chars().count().max(1);
        let (snippet, caret_offset) = window(line_text, column - 1);
        let mut d = Diagnostic::at_file_start(self.file, key, message);
        d.line = line_idx + 1;
        d.column = column;
        d.span = start..end;
        d.snippet = snippet;
        d.caret_offset = caret_offset;
        d.caret_len = caret_len.min(SNIPPET_WIDTH);
        d
    }

    /// The line and column where byte range `span` starts.
    pub fn position(&self, span: Range<usize>) -> crate::model::Position {
        let d = self.at(span, "", "");
        crate::model::Position {
            line: d.line,
            column: d.column,
        }
    }

    /// Records a TOML syntax error.
    pub fn syntax(&mut self, d: Diagnostic) {
        let span = d.span.clone();
        self.emit(d);
        self.syntax_spans.push(span);
    }

    /// Records an error (beyond the cap it is only counted); an error inside
    /// a syntax error's span is dropped, being a consequence of it.
    pub fn emit(&mut self, d: Diagnostic) {
        if self.syntax_spans.iter().any(|s| overlap(s, &d.span)) {
            return;
        }
        if self.diags.len() < MAX_DIAGNOSTICS {
            self.diags.push(d);
        } else {
            self.dropped += 1;
        }
    }

    /// Records a plain error at `span`.
    pub fn error(&mut self, span: Range<usize>, key: &str, message: impl Into<String>) {
        let d = self.at(span, key, message);
        self.emit(d);
    }
}

/// Whether two spans share a byte (an empty span counts as its position).
fn overlap(a: &Range<usize>, b: &Range<usize>) -> bool {
    let (a_end, b_end) = (a.end.max(a.start + 1), b.end.max(b.start + 1));
    a.start < b_end && b.start < a_end
}

/// The largest char boundary ≤ `i` (and ≤ the length).
fn floor_boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// At most `SNIPPET_WIDTH` characters of `line` around character `col`,
/// and the caret's offset inside that window.
fn window(line: &str, col: usize) -> (String, usize) {
    let total = line.chars().count();
    if total <= SNIPPET_WIDTH {
        return (line.to_string(), col);
    }
    let first = col
        .saturating_sub(SNIPPET_WIDTH / 4)
        .min(total - SNIPPET_WIDTH);
    let text: String = line.chars().skip(first).take(SNIPPET_WIDTH).collect();
    (text, col - first)
}

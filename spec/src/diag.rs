//! Located spec errors, rendered like rustc's.
//!
//! ```text
//! error[plant.mb]: `mb` must be positive, got -390
//!   --> spec/vehicle.toml:7:6
//!    |
//!  7 | mb = -390.0
//!    |      ^^^^^^
//!    = expected: a finite number > 0 (kg)
//! ```

use std::fmt;
use std::ops::Range;

use crate::text::escape;

/// One spec error: where it is, which key, what is wrong, what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file as the user named it (or the label given to `parse_str`).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// Dotted path of the offending key, e.g. `plant.mb` or
    /// `simulation.scenario[1].height`; empty for file-level errors.
    pub key: String,
    /// What is wrong.
    pub message: String,
    /// What would have been accepted.
    pub expected: Option<String>,
    /// How to fix it (e.g. "did you mean `mb`?").
    pub hint: Option<String>,
    /// Byte range in the source (empty for I/O errors), for reporters such as miette.
    pub span: Range<usize>,
    /// The source line (a window of it when the line is long), for rendering.
    pub snippet: String,
    /// Character offset of the caret inside `snippet`.
    pub caret_offset: usize,
    /// Number of carets (≥ 1 when there is a snippet).
    pub caret_len: usize,
}

/// Every error found in one spec, sorted by position.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostic {
    /// An error without a source snippet (I/O problems, whole-file checks).
    pub fn at_file_start(file: &str, key: &str, message: impl Into<String>) -> Self {
        Diagnostic {
            file: file.to_string(),
            line: 1,
            column: 1,
            key: key.to_string(),
            message: message.into(),
            expected: None,
            hint: None,
            span: 0..0,
            snippet: String::new(),
            caret_offset: 0,
            caret_len: 0,
        }
    }

    /// Adds what would have been accepted.
    pub fn expected(mut self, text: impl Into<String>) -> Self {
        self.expected = Some(text.into());
        self
    }

    /// Adds a hint on how to fix it.
    pub fn hint(mut self, text: impl Into<String>) -> Self {
        self.hint = Some(text.into());
        self
    }
}

impl Diagnostics {
    /// Number of errors.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Iterates over the errors.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.0.iter()
    }
}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics(vec![d])
    }
}

/// Rendered like rustc's; every field is untrusted (a refused name, a key, a path, a line of
/// the spec) and shown [`escape`]d, so no control or bidirectional character reaches the
/// terminal; tabs in the snippet become 4 spaces, and the carets stay under the escaped text.
impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let message = escape(&self.message);
        if self.key.is_empty() {
            writeln!(f, "error: {message}")?;
        } else {
            writeln!(f, "error[{}]: {message}", escape(&self.key))?;
        }
        let number = self.line.to_string();
        let pad = " ".repeat(number.len());
        write!(
            f,
            "{pad}--> {}:{}:{}",
            escape(&self.file),
            self.line,
            self.column
        )?;
        if !self.snippet.is_empty() || self.caret_len > 0 {
            let shown: Vec<String> = self.snippet.chars().map(snippet_char).collect();
            let width = |range: std::ops::Range<usize>| -> usize {
                range
                    .map(|i| shown.get(i).map_or(1, |s| s.chars().count()))
                    .sum()
            };
            let lead = " ".repeat(width(0..self.caret_offset));
            let carets = width(self.caret_offset..self.caret_offset + self.caret_len).max(1);
            write!(f, "\n{pad} |\n{number} | {}", shown.concat())?;
            write!(f, "\n{pad} | {lead}{}", "^".repeat(carets))?;
        }
        if let Some(expected) = &self.expected {
            write!(f, "\n{pad} = expected: {}", escape(expected))?;
        }
        if let Some(hint) = &self.hint {
            write!(f, "\n{pad} = hint: {}", escape(hint))?;
        }
        Ok(())
    }
}

/// How one character of a snippet is shown: a tab as 4 spaces, an unsafe character escaped.
fn snippet_char(c: char) -> String {
    match c {
        '\t' => "    ".to_string(),
        c => escape(c.encode_utf8(&mut [0; 4])).into_owned(),
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for d in &self.0 {
            writeln!(f, "{d}\n")?;
        }
        match self.0.len() {
            1 => write!(f, "error: the spec has 1 error"),
            n => write!(f, "error: the spec has {n} errors"),
        }
    }
}

impl std::error::Error for Diagnostic {}

impl std::error::Error for Diagnostics {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rendering_escapes_every_field_and_keeps_the_carets_under_the_text() {
        let mut d = Diagnostic::at_file_start("f\u{202e}.toml", "k\u{1b}", "bad `\u{7}`")
            .expected("x\u{0}")
            .hint("y\u{2028}");
        d.snippet = "\tname = \"a\u{1b}[2Jb\" # \u{1b}".to_string();
        // the carets under `"a…b"`: 8 characters in, 8 long
        (d.caret_offset, d.caret_len) = (8, 8);
        let text = d.to_string();
        assert!(
            text.chars()
                .all(|c| c == '\n' || !crate::text::is_unsafe(c)),
            "{text:?}"
        );
        for shown in [
            "error[k\\u{1b}]: bad `\\u{7}`",
            "--> f\\u{202e}.toml:1:1",
            "= expected: x\\u{0}",
            "= hint: y\\u{2028}",
        ] {
            assert!(text.contains(shown), "`{shown}` not in\n{text}");
        }
        let lines: Vec<&str> = text.lines().collect();
        let source = lines.iter().find(|l| l.starts_with("1 | ")).unwrap();
        let carets = lines.iter().find(|l| l.contains('^')).unwrap();
        assert_eq!(*source, "1 |     name = \"a\\u{1b}[2Jb\" # \\u{1b}");
        let at = carets.find('^').unwrap();
        assert_eq!(&source[at..at + carets.len() - at], "\"a\\u{1b}[2Jb\"");
    }
}

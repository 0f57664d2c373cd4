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

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            writeln!(f, "error: {}", self.message)?;
        } else {
            writeln!(f, "error[{}]: {}", self.key, self.message)?;
        }
        let number = self.line.to_string();
        let pad = " ".repeat(number.len());
        write!(f, "{pad}--> {}:{}:{}", self.file, self.line, self.column)?;
        if !self.snippet.is_empty() || self.caret_len > 0 {
            let lead: String = self
                .snippet
                .chars()
                .take(self.caret_offset)
                .map(|c| if c == '\t' { '\t' } else { ' ' })
                .collect();
            write!(f, "\n{pad} |\n{number} | {}", self.snippet)?;
            write!(f, "\n{pad} | {lead}{}", "^".repeat(self.caret_len.max(1)))?;
        }
        if let Some(expected) = &self.expected {
            write!(f, "\n{pad} = expected: {expected}")?;
        }
        if let Some(hint) = &self.hint {
            write!(f, "\n{pad} = hint: {hint}")?;
        }
        Ok(())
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

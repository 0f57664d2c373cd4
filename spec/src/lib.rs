//! The controller-spec language.
//!
//! A spec is a TOML file (see `spec/README.md` for every key); [`parse_str`]
//! and [`load`] turn it into a validated [`model::Spec`] or a list of located
//! [`Diagnostic`]s — all of them, not just the first.

#![warn(missing_docs)]

pub mod diag;
pub mod model;
pub mod parameters;
mod parse;
pub mod source;
pub mod text;
pub mod vehicle;

use std::path::Path;

pub use diag::{Diagnostic, Diagnostics};
pub use model::*;
pub use parse::{
    MAX_CSV_BYTES, MAX_DESCRIPTION, MAX_MODULE_NAME, MAX_OUTPUTS, MAX_SPEC_BYTES, MAX_STATES,
};
pub use source::source_name;

/// Parses and validates spec text.
///
/// `file` labels the diagnostics; `base_dir` resolves relative CSV road paths
/// (with `None`, a relative CSV path is an error). Never panics: any input
/// gives a [`Spec`] or every error found, each located at line:column.
pub fn parse_str(src: &str, file: &str, base_dir: Option<&Path>) -> Result<Spec, Diagnostics> {
    parse::parse_document(src, file, base_dir)
}

/// Reads, parses and validates the spec at `path`; CSV roads are resolved
/// relative to its directory. I/O errors, a path that is not a regular file
/// (a FIFO, a device), non-UTF-8 text and files over 1 MiB
/// ([`MAX_SPEC_BYTES`]) are reported as diagnostics at 1:1. Diagnostics name
/// the file by [`source_name`].
pub fn load(path: &Path) -> Result<Spec, Diagnostics> {
    SourceFile::read(path)?.parse()
}

/// A diagnostic about the dotted `key` (e.g. `controllers.lqr.q`) of the spec text `src`
/// labelled `file`, for problems found after parsing (synthesis refusals): located at the
/// key's value when the spec writes it, else at the deepest enclosing table that it writes,
/// else at 1:1.
pub fn locate(src: &str, file: &str, key: &str, message: impl Into<String>) -> Diagnostic {
    parse::locate(src, file, key, message.into())
}

/// A spec file read into memory: its [`source_name`], text and directory.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The normalized name ([`source_name`]) diagnostics use.
    pub name: String,
    /// The whole text.
    pub text: String,
    /// The directory CSV road paths are relative to.
    pub base_dir: std::path::PathBuf,
}

impl SourceFile {
    /// Reads the spec at `path` with the checks of [`load`].
    pub fn read(path: &Path) -> Result<SourceFile, Diagnostics> {
        let name = source_name(path);
        let bytes = match source::read_regular_file(path, MAX_SPEC_BYTES as u64) {
            Ok(bytes) => bytes,
            Err(source::ReadError::TooLarge(size)) => {
                return Err(parse::too_large(&name, size as usize).into());
            }
            Err(e) => {
                let d = Diagnostic::at_file_start(&name, "", format!("cannot read the spec: {e}"));
                return Err(d.hint("a spec is a regular TOML file").into());
            }
        };
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(e) => return Err(not_utf8(&name, e).into()),
        };
        let base_dir = match path.parent() {
            Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
            _ => std::path::PathBuf::from("."),
        };
        Ok(SourceFile {
            name,
            text,
            base_dir,
        })
    }

    /// Parses and validates the text.
    pub fn parse(&self) -> Result<Spec, Diagnostics> {
        parse_str(&self.text, &self.name, Some(&self.base_dir))
    }

    /// A diagnostic at `key` of this spec (see [`locate`]).
    pub fn locate(&self, key: &str, message: impl Into<String>) -> Diagnostic {
        locate(&self.text, &self.name, key, message)
    }
}

/// A non-UTF-8 spec, located at the first bad byte.
fn not_utf8(file: &str, e: std::string::FromUtf8Error) -> Diagnostic {
    let bytes = e.as_bytes();
    let valid = &bytes[..e.utf8_error().valid_up_to()];
    let text = std::str::from_utf8(valid).unwrap_or_default();
    let mut d = Diagnostic::at_file_start(file, "", "the spec is not UTF-8 text");
    d.line = text.matches('\n').count() + 1;
    d.column = text.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    d.span = valid.len()..valid.len() + 1;
    d.hint("save the file as UTF-8")
}

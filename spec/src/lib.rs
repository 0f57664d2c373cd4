//! The controller-spec language.
//!
//! A spec is a TOML file (see `spec/README.md` for every key); [`parse_str`]
//! and [`load`] turn it into a validated [`model::Spec`] or a list of located
//! [`Diagnostic`]s — all of them, not just the first.

#![warn(missing_docs)]

pub mod diag;
pub mod model;
mod parse;

use std::io::Read;
use std::path::Path;

pub use diag::{Diagnostic, Diagnostics};
pub use model::*;
pub use parse::MAX_SPEC_BYTES;

/// Parses and validates spec text.
///
/// `file` labels the diagnostics; `base_dir` resolves relative CSV road paths
/// (with `None`, a relative CSV path is an error). Never panics: any input
/// gives a [`Spec`] or every error found, each located at line:column.
pub fn parse_str(src: &str, file: &str, base_dir: Option<&Path>) -> Result<Spec, Diagnostics> {
    parse::parse_document(src, file, base_dir)
}

/// Reads, parses and validates the spec at `path`; CSV roads are resolved
/// relative to its directory. I/O errors, non-UTF-8 text and files over
/// 1 MiB ([`MAX_SPEC_BYTES`]) are reported as diagnostics at 1:1.
pub fn load(path: &Path) -> Result<Spec, Diagnostics> {
    let file = path.display().to_string();
    let io_error = |e: std::io::Error| {
        Diagnostic::at_file_start(&file, "", format!("cannot read the spec: {e}"))
    };
    let handle = std::fs::File::open(path).map_err(io_error)?;
    let mut bytes = Vec::new();
    handle
        .take(MAX_SPEC_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(io_error)?;
    if bytes.len() > MAX_SPEC_BYTES {
        let size = std::fs::metadata(path).map_or(bytes.len(), |m| m.len() as usize);
        return Err(parse::too_large(&file, size).into());
    }
    let src = match String::from_utf8(bytes) {
        Ok(src) => src,
        Err(e) => return Err(not_utf8(&file, e).into()),
    };
    let base_dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    parse_str(&src, &file, Some(base_dir))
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

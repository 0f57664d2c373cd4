//! Diagnostics for problems found after parsing (by synthesis): located at a key of the
//! spec text.

use toml::de::{DeTable, DeValue};

use super::cx::Cx;
use crate::diag::Diagnostic;

/// A diagnostic for the dotted `key` of the spec `src` (labelled `file`): located at the
/// key's value, or, when the key is not written (a default), at the deepest table of its
/// path that is, or at 1:1.
pub(crate) fn locate(src: &str, file: &str, key: &str, message: String) -> Diagnostic {
    let cx = Cx::new(src, file);
    let (doc, _) = DeTable::parse_recoverable(src);
    let mut span = 0..0;
    let mut table: &DeTable = doc.get_ref();
    for part in key.split('.') {
        let Some(value) = table.get(part) else { break };
        span = value.span();
        match value.get_ref() {
            DeValue::Table(inner) => table = inner,
            _ => break,
        }
    }
    cx.at(span, key, message)
}

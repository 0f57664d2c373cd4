//! Diagnostics for problems found after parsing (by synthesis): located at a key of the
//! spec text.

use toml::de::{DeTable, DeValue};

use super::cx::Cx;
use crate::diag::Diagnostic;

/// A diagnostic for the dotted `key` of the spec `src` (labelled `file`): located at the
/// key's value, or, when the key is not written (a default), at the deepest table of its
/// path that is, or at 1:1. A part may index an array (of tables): `name[i]`, as in
/// `simulation.scenario[1].gq`.
pub(crate) fn locate(src: &str, file: &str, key: &str, message: String) -> Diagnostic {
    let cx = Cx::new(src, file);
    let (doc, _) = DeTable::parse_recoverable(src);
    let mut span = 0..0;
    let mut table: &DeTable = doc.get_ref();
    'parts: for part in key.split('.') {
        let (name, index) = match part.strip_suffix(']').and_then(|p| p.split_once('[')) {
            Some((name, i)) => (name, i.parse::<usize>().ok()),
            None => (part, None),
        };
        let Some(mut value) = table.get(name) else {
            break;
        };
        span = value.span();
        if let Some(i) = index {
            let Some(element) = value.get_ref().as_array().and_then(|a| a.get(i)) else {
                break;
            };
            value = element;
            span = value.span();
        }
        match value.get_ref() {
            DeValue::Table(inner) => table = inner,
            _ => break 'parts,
        }
    }
    cx.at(span, key, message)
}

//! `[codegen]`: options of the emitted code (`precision`).

use super::cx::Cx;
use super::value::Table;
use crate::model::{Codegen, Precision};

/// Reads `[codegen]` (optional; every key has a default).
pub(crate) fn parse(cx: &mut Cx, root: &Table) -> Option<Codegen> {
    let Some(item) = root.get("codegen") else {
        return Some(Codegen::default());
    };
    let table = item.table(cx)?;
    table.check_keys(cx, &["precision"]);
    let precision = match table.get("precision") {
        None => Some(Precision::F64),
        Some(item) => item.choice(cx, &[("f64", Precision::F64), ("f32", Precision::F32)]),
    };
    Some(Codegen {
        precision: precision?,
    })
}

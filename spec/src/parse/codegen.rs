//! `[codegen]`: options of the emitted code (`precision`, `runtime`).

use super::cx::Cx;
use super::value::Table;
use crate::model::{Codegen, Precision, RuntimeForm};

/// Reads `[codegen]` (optional; every key has a default).
pub(crate) fn parse(cx: &mut Cx, root: &Table) -> Option<Codegen> {
    let Some(item) = root.get("codegen") else {
        return Some(Codegen::default());
    };
    let table = item.table(cx)?;
    table.check_keys(cx, &["precision", "runtime"]);
    let precision = match table.get("precision") {
        None => Some(Precision::F64),
        Some(item) => item.choice(cx, &[("f64", Precision::F64), ("f32", Precision::F32)]),
    };
    let runtime = match table.get("runtime") {
        None => Some(RuntimeForm::Crate),
        Some(item) => item.choice(
            cx,
            &[
                ("crate", RuntimeForm::Crate),
                ("inline", RuntimeForm::Inline),
            ],
        ),
    };
    Some(Codegen {
        precision: precision?,
        runtime: runtime?,
    })
}

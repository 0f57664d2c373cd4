//! `[sampling]`: controller period and discretization (§2).

use super::cx::Cx;
use super::value::Table;
use crate::model::{Discretization, Sampling};

/// Reads `[sampling]`.
pub(crate) fn parse(cx: &mut Cx, root: &Table) -> Option<Sampling> {
    let table = root.require_sub(cx, "sampling")?;
    table.check_keys(cx, &["period", "discretization"]);
    let t = table
        .require(cx, "period", "the sampling time in seconds (> 0)")
        .and_then(|item| item.positive(cx));
    let discretization = match table.get("discretization") {
        None => Some(Discretization::Euler),
        Some(item) => item.choice(
            cx,
            &[
                ("euler", Discretization::Euler),
                ("zoh", Discretization::Zoh),
            ],
        ),
    };
    Some(Sampling {
        t: t?,
        discretization: discretization?,
    })
}

//! `[fuzzy]`: the T–S weight scheduler (§6, Tables 2–5).

use super::cx::Cx;
use super::names::{reference, weight};
use super::value::{Item, Rule, Table};
use crate::model::{Fuzzy, FuzzyInput, FuzzyTable, Membership};

/// Most membership sets per input (a 32 × 32 rule table).
pub(crate) const MAX_SETS: u64 = 32;

/// Reads `[fuzzy]` if present: `Some(None)` when absent, `None` when invalid.
/// `outputs` are the plant outputs, `n_cost` the number of cost outputs.
pub(crate) fn parse(
    cx: &mut Cx,
    root: &Table,
    outputs: Option<&[String]>,
    n_cost: Option<usize>,
) -> Option<Option<Fuzzy>> {
    let Some(table) = root.sub(cx, "fuzzy") else {
        return match root.get("fuzzy") {
            None => Some(None),
            Some(_) => None,
        };
    };
    table.check_keys(cx, &["rows", "columns", "table"]);
    let rows = table
        .require_sub(cx, "rows")
        .and_then(|t| input(cx, &t, outputs));
    let columns = table
        .require_sub(cx, "columns")
        .and_then(|t| input(cx, &t, outputs));
    let shape = (
        rows.as_ref().map(|r| r.sets),
        columns.as_ref().map(|c| c.sets),
    );
    let tables = table
        .require(cx, "table", "one or more `[[fuzzy.table]]` entries")
        .and_then(|item| tables(cx, &item, shape, n_cost));
    Some(Some(Fuzzy {
        rows: rows?,
        columns: columns?,
        tables: tables?,
    }))
}

/// One fuzzy input: `{ signal, min, max, sets, membership }`.
fn input(cx: &mut Cx, table: &Table, outputs: Option<&[String]>) -> Option<FuzzyInput> {
    table.check_keys(cx, &["signal", "min", "max", "sets", "membership"]);
    let output = table
        .require(cx, "signal", "the name of a plant output")
        .and_then(|item| reference(cx, &item, outputs?, "output"));
    let min = table
        .require(cx, "min", "the lower end of the domain")
        .and_then(|item| item.f64(cx));
    let max_item = table.require(cx, "max", "the upper end of the domain (> min)");
    let max = max_item.as_ref().and_then(|item| item.f64(cx));
    if let (Some(lo), Some(hi), Some(item)) = (min, max, &max_item)
        && lo >= hi
    {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!("empty domain: max = {hi} must be greater than min = {lo}"),
            )
            .expected(format!("a number > {lo}"));
        cx.emit(d);
        return None;
    }
    let sets = table
        .require(cx, "sets", "the number of membership sets (≥ 2)")
        .and_then(|item| item.integer(cx, 2, MAX_SETS));
    let membership = match table.get("membership") {
        None => Some(Membership::Triangular),
        Some(item) => item.choice(cx, &[("triangular", Membership::Triangular)]),
    };
    Some(FuzzyInput {
        output: output?,
        min: min?,
        max: max?,
        sets: sets? as usize,
        membership: membership?,
    })
}

/// `[[fuzzy.table]]`: unique weights, `rows.sets × columns.sets` values in [0, 1].
fn tables(
    cx: &mut Cx,
    item: &Item,
    shape: (Option<usize>, Option<usize>),
    n_cost: Option<usize>,
) -> Option<Vec<FuzzyTable>> {
    let elements = item.array(cx)?;
    if elements.is_empty() {
        cx.error(
            item.span(),
            &item.key,
            "[fuzzy] needs at least one `[[fuzzy.table]]`",
        );
        return None;
    }
    let mut out: Vec<FuzzyTable> = Vec::new();
    let mut ok = true;
    for element in &elements {
        let Some(table) = element.table(cx) else {
            ok = false;
            continue;
        };
        table.check_keys(cx, &["weight", "gain", "values"]);
        let weight_item = table.require(cx, "weight", "a weight name (`q1`…, `qu`, `qdu`)");
        let weight = match (&weight_item, n_cost) {
            (Some(w), Some(n)) => weight(cx, w, n),
            _ => None,
        };
        let duplicate = matches!(weight, Some(w) if out.iter().any(|t| t.weight == w));
        if let (true, Some(w), Some(it)) = (duplicate, weight, &weight_item) {
            let d = cx
                .at(
                    it.span(),
                    &it.key,
                    format!("weight `{}` already has a table", w.name()),
                )
                .hint("each weight is scheduled by at most one table");
            cx.emit(d);
        }
        let gain = table
            .require(cx, "gain", "the factor applied to the table output (> 0)")
            .and_then(|g| g.positive(cx));
        let (rows, cols) = shape;
        let values = table
            .require(
                cx,
                "values",
                "a rows.sets × columns.sets array of consequents in [0, 1]",
            )
            .and_then(|v| consequents(cx, &v, rows, cols));
        match (weight, gain, values) {
            (Some(weight), Some(gain), Some(values)) if !duplicate => out.push(FuzzyTable {
                weight,
                gain,
                values,
            }),
            _ => ok = false,
        }
    }
    ok.then_some(out)
}

/// The rule consequents: `rows × cols`, each in [0, 1].
fn consequents(
    cx: &mut Cx,
    item: &Item,
    rows: Option<usize>,
    cols: Option<usize>,
) -> Option<Vec<Vec<f64>>> {
    let row_items = item.array(cx)?;
    let mut ok = true;
    if let Some(rows) = rows
        && row_items.len() != rows
    {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!("the table has {} rows, expected {rows}", row_items.len()),
            )
            .expected(format!(
                "{rows} rows, one per set of the row input (rows.sets)"
            ));
        cx.emit(d);
        ok = false;
    }
    let mut out = Vec::with_capacity(row_items.len());
    for row in &row_items {
        match row.f64_vec(
            cx,
            Rule::Unit,
            cols,
            "one per set of the column input (columns.sets)",
        ) {
            Some(r) => out.push(r),
            None => ok = false,
        }
    }
    ok.then_some(out)
}

//! `[fuzzy]`: the T–S weight scheduler (§6, Tables 2–5).

use super::cx::Cx;
use super::names::{WeightSet, reference};
use super::value::{Item, Rule, Table, num};
use crate::model::{Fuzzy, FuzzyInput, FuzzyTable, Membership, Precision};

/// Most membership sets per input (a 32 × 32 rule table).
pub(crate) const MAX_SETS: u64 = 32;

/// Reads `[fuzzy]` if present: `Some(None)` when absent, `None` when invalid.
/// `outputs` are the plant outputs, `weights` the cost's weights, `precision` the
/// emitted code's (`[codegen] precision`, when valid), in which the sets must be
/// representable.
pub(crate) fn parse(
    cx: &mut Cx,
    root: &Table,
    outputs: Option<&[String]>,
    weights: Option<WeightSet>,
    precision: Option<Precision>,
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
        .and_then(|t| input(cx, &t, outputs, precision));
    let columns = table
        .require_sub(cx, "columns")
        .and_then(|t| input(cx, &t, outputs, precision));
    let shape = (
        rows.as_ref().map(|r| r.sets),
        columns.as_ref().map(|c| c.sets),
    );
    let tables = table
        .require(cx, "table", "one or more `[[fuzzy.table]]` entries")
        .and_then(|item| tables(cx, &item, shape, weights));
    Some(Some(Fuzzy {
        rows: rows?,
        columns: columns?,
        tables: tables?,
    }))
}

/// One fuzzy input: `{ signal, min, max, sets, membership }`, its sets representable in
/// `precision` ([`peaks_representable`]).
fn input(
    cx: &mut Cx,
    table: &Table,
    outputs: Option<&[String]>,
    precision: Option<Precision>,
) -> Option<FuzzyInput> {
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
    if let (Some(lo), Some(hi), Some(n), Some(p), Some(item)) =
        (min, max, sets, precision, &max_item)
        && let Err((message, expected)) = peaks_representable(lo, hi, n as usize, p)
    {
        let d = cx
            .at(item.span(), &item.key, message)
            .expected(expected)
            .hint("the controller evaluates the triangles in its own precision: widen the domain (or use fewer sets), or move it nearer zero");
        cx.emit(d);
        return None;
    }
    Some(FuzzyInput {
        output: output?,
        min: min?,
        max: max?,
        sets: sets? as usize,
        membership: membership?,
    })
}

/// Whether the `sets` triangles over `[lo, hi]` (`lo < hi`, both finite) can be represented
/// in `precision`, as the emitted module holds and evaluates them: the peaks
/// `lo + a·(hi − lo)/(sets − 1)` (the last `hi` itself) and the width, rounded to the
/// precision, finite; the width's reciprocal finite (the run time multiplies by it); the
/// peaks increasing and evenly spaced to their rounding ([`crate::fuzzy_spacing_tolerance`])
/// — the test the lowering applies (`lower/src/checks.rs`, `fuzzy_input`), so that a domain
/// accepted here builds. On refusal: the message and the expected range, a sufficient one
/// (`max − min ≥ (sets − 1)·max(16·ε·max(|min|, |max|), the smallest normal number)`).
pub(crate) fn peaks_representable(
    lo: f64,
    hi: f64,
    sets: usize,
    precision: Precision,
) -> Result<(), (String, String)> {
    let (name, eps, largest, smallest) = match precision {
        Precision::F64 => ("f64", f64::EPSILON, f64::MAX, f64::MIN_POSITIVE),
        Precision::F32 => (
            "f32",
            f64::from(f32::EPSILON),
            f64::from(f32::MAX),
            f64::from(f32::MIN_POSITIVE),
        ),
    };
    let emitted = |x: f64| match precision {
        Precision::F64 => x,
        Precision::F32 => f64::from(x as f32),
    };
    let gaps = sets.saturating_sub(1).max(1) as f64;
    let magnitude = lo.abs().max(hi.abs());
    let least = gaps * (16.0 * eps * magnitude).max(smallest);
    let expected =
        || format!("max − min ≥ {least:.3e} for {sets} sets at this magnitude in {name}");
    if !(emitted(lo).is_finite() && emitted(hi).is_finite()) {
        return Err((
            format!(
                "the domain [{}, {}] is past the range of {name} (±{largest:.3e})",
                num(lo),
                num(hi)
            ),
            format!("min and max within ±{largest:.3e}"),
        ));
    }
    let span = hi - lo;
    let width = span / gaps;
    if !(span.is_finite() && emitted(span).is_finite()) {
        return Err((
            format!(
                "the domain [{}, {}] is wider than {name} holds: max − min overflows",
                num(lo),
                num(hi)
            ),
            format!("max − min ≤ {largest:.3e}"),
        ));
    }
    let w = emitted(width);
    let per_width = match precision {
        Precision::F64 => 1.0 / w,
        Precision::F32 => f64::from(1.0 / (w as f32)),
    };
    if !(w > 0.0 && per_width.is_finite()) {
        return Err((
            format!(
                "the domain [{}, {}] is too narrow for {sets} sets: their spacing \
                 (max − min)/(sets − 1) = {} has no finite reciprocal in {name}",
                num(lo),
                num(hi),
                num(width)
            ),
            expected(),
        ));
    }
    let mut peaks: Vec<f64> = (0..sets).map(|a| lo + a as f64 * width).collect();
    if let Some(last) = peaks.last_mut() {
        *last = hi;
    }
    for pair in peaks.windows(2) {
        let (p, q) = (emitted(pair[0]), emitted(pair[1]));
        let tol = crate::fuzzy_spacing_tolerance(w, p, q, eps);
        if !(q - p > 0.0 && (q - p - w).abs() <= tol) {
            return Err((
                format!(
                    "the domain [{}, {}] is too narrow for {sets} sets at its magnitude: \
                     peaks {} apart round to {} and {} in {name}, which resolves \
                     about {:.1e} there",
                    num(lo),
                    num(hi),
                    num(width),
                    num(p),
                    num(q),
                    eps * magnitude
                ),
                expected(),
            ));
        }
    }
    Ok(())
}

/// `[[fuzzy.table]]`: unique weights, `rows.sets × columns.sets` values in [0, 1].
fn tables(
    cx: &mut Cx,
    item: &Item,
    shape: (Option<usize>, Option<usize>),
    weights: Option<WeightSet>,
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
        let weight = match (&weight_item, weights) {
            (Some(w), Some(set)) => set.resolve(cx, w),
            _ => None,
        };
        let duplicate = matches!(weight, Some(w) if out.iter().any(|t| t.weight == w));
        if let (true, Some(w), Some(it)) = (duplicate, weight, &weight_item) {
            let d = cx
                .at(
                    it.span(),
                    &it.key,
                    format!(
                        "weight `{}` already has a table",
                        w.name(weights.map_or(&[], |s| s.inputs))
                    ),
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

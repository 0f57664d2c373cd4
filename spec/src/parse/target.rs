//! `[target]`: the processor a controller step runs on, the time it may take and the memory
//! it may use (`synth check` reports every controller against them).

use super::cx::Cx;
use super::names::check_text;
use super::value::{Item, Rule, Table};
use crate::model::{CostOverride, Located, Target};

/// Fastest clock accepted, in MHz (100 GHz): a larger value is a clock written in Hz or kHz.
pub(crate) const MAX_CLOCK_MHZ: f64 = 1e5;
/// Largest cycles-per-instruction figure accepted.
pub(crate) const MAX_CYCLES_PER_INSTRUCTION: f64 = 1e3;
/// Largest memory budget accepted, in bytes (1 TiB).
pub(crate) const MAX_BUDGET_BYTES: u64 = 1 << 40;
/// Longest `name` accepted, in characters.
const MAX_NAME: usize = 200;

const KEYS: &[&str] = &[
    "name",
    "clock_mhz",
    "period",
    "cycles_per_instruction",
    "step_share",
    "stack_bytes",
    "ram_bytes",
    "flash_bytes",
    "cost",
];

/// Reads `[target]` (optional): `Some(None)` without one, `None` after an error.
/// `sampling_period` is the default of `period` (and its upper bound).
pub(crate) fn parse(
    cx: &mut Cx,
    root: &Table,
    sampling_period: Option<f64>,
) -> Option<Option<Target>> {
    let Some(item) = root.get("target") else {
        return Some(None);
    };
    let table = item.table(cx)?;
    table.check_keys(cx, KEYS);
    let at = cx.position(table.span.clone());
    let name = match table.get("name") {
        None => Some(String::new()),
        Some(item) => item.str(cx).and_then(|s| {
            check_text(cx, s, item.span(), &item.key, MAX_NAME).then(|| s.to_string())
        }),
    };
    let clock = table
        .require(cx, "clock_mhz", "the core clock in MHz, e.g. 168 (> 0)")
        .and_then(|item| clock(cx, &item));
    let period = match table.get("period") {
        None => sampling_period.map(|value| Located { value, at }),
        Some(item) => period(cx, &item, sampling_period),
    };
    let cycles = match table.get("cycles_per_instruction") {
        None => Some(Located { value: 1.0, at }),
        Some(item) => bounded(cx, &item, MAX_CYCLES_PER_INSTRUCTION, "cycles"),
    };
    let share = match table.get("step_share") {
        None => Some(Located { value: 1.0, at }),
        Some(item) => item
            .f64_where(cx, Rule::UnitOpenClosed)
            .map(|value| Located {
                value,
                at: cx.position(item.span()),
            }),
    };
    let bytes = |cx: &mut Cx, key: &str| -> Option<Option<Located<u64>>> {
        match table.get(key) {
            None => Some(None),
            Some(item) => item.integer(cx, 1, MAX_BUDGET_BYTES).map(|value| {
                Some(Located {
                    value,
                    at: cx.position(item.span()),
                })
            }),
        }
    };
    let stack = bytes(cx, "stack_bytes");
    let ram = bytes(cx, "ram_bytes");
    let flash = bytes(cx, "flash_bytes");
    let cost = match table.get("cost") {
        None => Some(None),
        Some(item) => item.table(cx).and_then(|t| cost(cx, &t)).map(Some),
    };
    Some(Some(Target {
        name: name?,
        at,
        clock_hz: clock?,
        period: period?,
        cycles_per_instruction: cycles?,
        step_share: share?,
        stack_bytes: stack?,
        ram_bytes: ram?,
        flash_bytes: flash?,
        cost: cost?,
    }))
}

/// `clock_mhz`: positive, at most [`MAX_CLOCK_MHZ`]; kept in Hz.
fn clock(cx: &mut Cx, item: &Item) -> Option<Located<f64>> {
    let mhz = bounded(cx, item, MAX_CLOCK_MHZ, "MHz")?;
    Some(Located {
        value: mhz.value * 1e6,
        at: mhz.at,
    })
}

/// A positive number at most `max` (`unit` names it in the message).
fn bounded(cx: &mut Cx, item: &Item, max: f64, unit: &str) -> Option<Located<f64>> {
    let value = item.positive(cx)?;
    if value > max {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!("`{}` = {value} {unit} is not plausible", item.short_key()),
            )
            .expected(format!("a number > 0 and ≤ {max} ({unit})"));
        let d = if unit == "MHz" {
            d.hint("the clock is written in MHz: `clock_mhz = 168` for 168 MHz")
        } else {
            d
        };
        cx.emit(d);
        return None;
    }
    Some(Located {
        value,
        at: cx.position(item.span()),
    })
}

/// `period`: positive, no longer than the sampling period (a step cannot have more time
/// than the controller's period).
fn period(cx: &mut Cx, item: &Item, sampling_period: Option<f64>) -> Option<Located<f64>> {
    let value = item.positive(cx)?;
    if let Some(t) = sampling_period
        && value > t
    {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!("`period` = {value} s is longer than the sampling period {t} s"),
            )
            .expected(format!("a time in seconds, > 0 and ≤ sampling.period = {t}"))
            .hint("leave `period` out to use the sampling period; state a shorter one when the step gets only a slot of it");
        cx.emit(d);
        return None;
    }
    Some(Located {
        value,
        at: cx.position(item.span()),
    })
}

/// `[target.cost]`: the cost model's constants (instructions per unit of work).
fn cost(cx: &mut Cx, table: &Table) -> Option<CostOverride> {
    table.check_keys(cx, &["setup_per_op", "iteration_per_op", "fixed"]);
    let setup = table
        .require(
            cx,
            "setup_per_op",
            "instructions per unit of setup work (> 0)",
        )
        .and_then(|item| item.positive(cx));
    let iteration = table
        .require(
            cx,
            "iteration_per_op",
            "instructions per unit of iteration work (> 0)",
        )
        .and_then(|item| item.positive(cx));
    let fixed = match table.get("fixed") {
        None => Some(0.0),
        Some(item) => item.non_negative(cx),
    };
    Some(CostOverride {
        setup_per_op: setup?,
        iteration_per_op: iteration?,
        fixed: fixed?,
    })
}

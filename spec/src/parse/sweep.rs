//! `[simulation.sweep]`: Table 1's one-at-a-time weight sweep.

use super::cx::Cx;
use super::names::WeightSet;
use super::suggest::{did_you_mean, one_of};
use super::value::{Item, Rule, Table};
use crate::model::{Sweep, SweepRange, SweptController};

/// Most points in one swept range.
const MAX_POINTS: f64 = 10_000.0;

/// Which MPC controllers a spec declares, read before they are validated.
#[derive(Clone, Copy)]
pub(crate) struct Declared {
    /// `[controllers.mpc]` is present.
    pub mpc: bool,
    /// `[controllers.tsfo_mpc]` is present.
    pub tsfo_mpc: bool,
}

/// Reads the sweep: `scenario`, `controller`, then `weight = [start, step, end]`.
pub(crate) fn parse(
    cx: &mut Cx,
    table: &Table,
    scenarios: &[String],
    declared: Declared,
    weights: Option<WeightSet>,
) -> Option<Sweep> {
    let scenario = table
        .require(cx, "scenario", "the name of a `[[simulation.scenario]]`")
        .and_then(|item| scenario(cx, &item, scenarios));
    let controller = table
        .require(cx, "controller", "`\"mpc\"` or `\"tsfo_mpc\"`")
        .and_then(|item| controller(cx, &item, declared));
    let ranges = weights.and_then(|w| ranges(cx, table, w));
    Some(Sweep {
        scenario: scenario?,
        controller: controller?,
        ranges: ranges?,
    })
}

/// Index of the named scenario.
fn scenario(cx: &mut Cx, item: &Item, scenarios: &[String]) -> Option<usize> {
    let name = item.str(cx)?;
    if let Some(i) = scenarios.iter().position(|s| s == name) {
        return Some(i);
    }
    let names: Vec<&str> = scenarios.iter().map(String::as_str).collect();
    let mut d = cx
        .at(item.span(), &item.key, format!("unknown scenario `{name}`"))
        .expected(one_of(&names));
    d = match did_you_mean(name, &names) {
        Some(hint) => d.hint(hint),
        None => d.hint(format!("available scenarios: {}", names.join(", "))),
    };
    cx.emit(d);
    None
}

/// The swept MPC controller, which the spec must emit.
fn controller(cx: &mut Cx, item: &Item, declared: Declared) -> Option<SweptController> {
    let which = item.choice(
        cx,
        &[
            ("mpc", SweptController::Mpc),
            ("tsfo_mpc", SweptController::TsfoMpc),
        ],
    )?;
    let emitted = match which {
        SweptController::Mpc => declared.mpc,
        SweptController::TsfoMpc => declared.tsfo_mpc,
    };
    if emitted {
        return Some(which);
    }
    let name = item.str(cx)?;
    let d = cx
        .at(
            item.span(),
            &item.key,
            format!("the sweep uses `{name}`, which the spec does not emit"),
        )
        .hint(format!(
            "add a [controllers.{name}] section or sweep another controller"
        ));
    cx.emit(d);
    None
}

/// Every other key names a weight: `q1 = [start, step, end]`.
fn ranges(cx: &mut Cx, table: &Table, weights: WeightSet) -> Option<Vec<SweepRange>> {
    let names = weights.names();
    let mut allowed: Vec<&str> = vec!["scenario", "controller"];
    allowed.extend(names.iter().map(String::as_str));
    table.check_keys(cx, &allowed);
    let mut out = Vec::new();
    let mut ok = true;
    for name in &names {
        let Some(item) = table.get(name) else {
            continue;
        };
        let Some(weight) = weights.named(name) else {
            continue;
        };
        match range(cx, &item) {
            Some((start, step, end)) => out.push(SweepRange {
                weight,
                start,
                step,
                end,
            }),
            None => ok = false,
        }
    }
    if ok && out.is_empty() {
        let d = cx
            .at(
                table.span.clone(),
                &table.path,
                "the sweep varies no weight",
            )
            .expected(format!(
                "at least one of {} = [start, step, end]",
                names.join(", ")
            ));
        cx.emit(d);
        return None;
    }
    ok.then_some(out)
}

/// `[start, step, end]` with `0 ≤ start ≤ end`, `step > 0`, MATLAB-style.
fn range(cx: &mut Cx, item: &Item) -> Option<(f64, f64, f64)> {
    let values = item.f64_vec(cx, Rule::NonNegative, Some(3), "start, step, end")?;
    let (start, step, end) = (values[0], values[1], values[2]);
    let problem = if step <= 0.0 {
        Some(format!("the step must be positive, got {step}"))
    } else if end < start {
        Some(format!("the end {end} is below the start {start}"))
    } else if (end - start) / step + 1.0 > MAX_POINTS {
        Some(format!("the range has more than {MAX_POINTS} points"))
    } else {
        None
    };
    match problem {
        None => Some((start, step, end)),
        Some(problem) => {
            let d = cx.at(item.span(), &item.key, problem).expected(
                "[start, step, end] with 0 ≤ start ≤ end and step > 0 (MATLAB start:step:end)",
            );
            cx.emit(d);
            None
        }
    }
}

//! `[mpc]`, `[mpc.cost]`, `[mpc.constraints]`: horizons, cost and bounds (§3–5).

use super::cx::Cx;
use super::names::{check_identifier, reference};
use super::value::{Item, Rule, Table, join};
use crate::model::{
    Constraints, Cost, MpcSetup, OutputConstraint, OutputIndexing, PreviewSource, Softness,
};

/// Largest accepted prediction horizon (keeps the QP a sane size).
pub(crate) const MAX_HORIZON: u64 = 1000;
/// Default bound on the dual active-set iterations.
pub(crate) const DEFAULT_MAX_ITERATIONS: u64 = 50;

/// Reads `[mpc]`; `outputs` (the plant's output names) resolve signal names, `inputs` (its
/// input names) key the per-input values.
/// Also returns the number of cost outputs N (it names the weights `q1 … qN`)
/// whenever the cost's output list is valid, even if the rest is not.
pub(crate) fn parse(
    cx: &mut Cx,
    root: &Table,
    outputs: Option<&[String]>,
    inputs: Option<&[String]>,
) -> (Option<MpcSetup>, Option<usize>) {
    let Some(table) = root.require_sub(cx, "mpc") else {
        return (None, None);
    };
    table.check_keys(
        cx,
        &[
            "prediction_horizon",
            "control_horizon",
            "output_indexing",
            "road_preview",
            "preview",
            "max_iterations",
            "cost",
            "constraints",
        ],
    );
    let np = table
        .require(cx, "prediction_horizon", "an integer Np ≥ 1")
        .and_then(|item| item.integer(cx, 1, MAX_HORIZON));
    let nc = control_horizon(cx, &table, np);
    let output_indexing = match table.get("output_indexing") {
        None => Some(OutputIndexing::Next),
        Some(item) => item.choice(
            cx,
            &[
                ("next", OutputIndexing::Next),
                ("current", OutputIndexing::Current),
            ],
        ),
    };
    let preview = preview(cx, &table);
    let max_iterations_stated = table.get("max_iterations").is_some();
    let max_iterations = table
        .get("max_iterations")
        .map_or(Some(DEFAULT_MAX_ITERATIONS), |i| {
            i.integer(cx, 1, u64::from(u32::MAX))
        });
    let constraints = table
        .require_sub(cx, "constraints")
        .and_then(|t| constraints(cx, &t, outputs, inputs));
    let cost_table = table.require_sub(cx, "cost");
    let cost_outputs = cost_table.as_ref().and_then(|t| {
        t.require(cx, "outputs", "an array of plant output names")
            .and_then(|item| cost_outputs(cx, &item, outputs))
    });
    let n_cost = cost_outputs.as_ref().map(Vec::len);
    let input_max = constraints.as_ref().map(|c| c.input_max.clone());
    let cost = cost_table.and_then(|t| cost(cx, &t, cost_outputs, input_max, inputs, outputs));
    let setup = (|| {
        Some(MpcSetup {
            np: np? as usize,
            nc: nc? as usize,
            output_indexing: output_indexing?,
            road_preview: preview? != PreviewSource::None,
            preview: preview?,
            cost: cost?,
            constraints: constraints?,
            max_iterations: max_iterations? as usize,
            max_iterations_stated,
        })
    })();
    if let (Some(setup), Some(names)) = (&setup, outputs) {
        ranges_within_bounds(cx, &table, setup, names);
    }
    (setup, n_cost)
}

/// `preview = "none" | "look_ahead" | "wheelbase"`, or its older spelling `road_preview =
/// true | false` (look-ahead or none); not both. Whether the plant can have the wheelbase
/// preview (a car) is checked once the plant is known (`parse::preview_fits_the_plant`).
fn preview(cx: &mut Cx, table: &Table) -> Option<PreviewSource> {
    match (table.get("preview"), table.get("road_preview")) {
        (Some(_), Some(old)) => {
            let d = cx
                .at(
                    old.span(),
                    &old.key,
                    "`road_preview` and `preview` are both given",
                )
                .expected("one of them: `preview = \"none\" | \"look_ahead\" | \"wheelbase\"`")
                .hint("`road_preview = true` is the older spelling of `preview = \"look_ahead\"`");
            cx.emit(d);
            None
        }
        (Some(item), None) => item.choice(
            cx,
            &[
                ("none", PreviewSource::None),
                ("look_ahead", PreviewSource::LookAhead),
                ("wheelbase", PreviewSource::Wheelbase),
            ],
        ),
        (None, Some(item)) => item.bool(cx).map(|on| {
            if on {
                PreviewSource::LookAhead
            } else {
                PreviewSource::None
            }
        }),
        (None, None) => Some(PreviewSource::None),
    }
}

/// Nc with `0 ≤ Nc < Np`.
fn control_horizon(cx: &mut Cx, table: &Table, np: Option<u64>) -> Option<u64> {
    let item = table.require(cx, "control_horizon", "an integer Nc with 0 ≤ Nc < Np")?;
    let nc = item.integer(cx, 0, MAX_HORIZON)?;
    match np {
        Some(np) if nc >= np => {
            let d = cx
                .at(
                    item.span(),
                    &item.key,
                    format!("control horizon Nc = {nc} must be smaller than the prediction horizon Np = {np}"),
                )
                .expected(format!("an integer in 0..={}", np - 1))
                .hint("Nc + 1 moves are optimized, the last one held until Np");
            cx.emit(d);
            None
        }
        _ => Some(nc),
    }
}

/// What a per-input value may be written as.
pub(crate) const PER_INPUT: &str =
    "a number (every input), an array with one per input, or a table by input name";

/// `[mpc.cost]` given its (already read) outputs; `input_max` is the default input scale.
fn cost(
    cx: &mut Cx,
    table: &Table,
    outputs: Option<Vec<usize>>,
    input_max: Option<Vec<f64>>,
    inputs: Option<&[String]>,
    plant_outputs: Option<&[String]>,
) -> Option<Cost> {
    table.check_keys(
        cx,
        &[
            "outputs",
            "q",
            "qu",
            "qdu",
            "output_scale",
            "input_scale",
            "reference",
            "reference_preview",
            "reference_range",
        ],
    );
    let n = outputs.as_ref().map(Vec::len);
    let q = table
        .require(cx, "q", "an array of weights ≥ 0, one per cost output")
        .and_then(|item| item.f64_vec(cx, Rule::NonNegative, n, "one per cost output"));
    let qu = table
        .require(cx, "qu", &format!("the input weight (≥ 0): {PER_INPUT}"))
        .and_then(|item| item.per_input(cx, Rule::NonNegative, inputs));
    let qdu = table
        .require(
            cx,
            "qdu",
            &format!("the input-rate weight (≥ 0): {PER_INPUT}"),
        )
        .and_then(|item| item.per_input(cx, Rule::NonNegative, inputs));
    let output_scale = match table.get("output_scale") {
        None => n.map(|n| vec![1.0; n]),
        Some(item) => item.f64_vec(cx, Rule::Positive, n, "one per cost output"),
    };
    let input_scale = match table.get("input_scale") {
        None => input_max,
        Some(item) => item.per_input(cx, Rule::Positive, inputs),
    };
    let reference = match table.get("reference") {
        None => Some(Vec::new()),
        Some(item) => tracked(cx, &item, outputs.as_deref(), plant_outputs, inputs),
    };
    let n_referenced = reference.as_ref().map(Vec::len);
    let reference_preview = match table.get("reference_preview") {
        None => Some(false),
        Some(item) => item
            .bool(cx)
            .and_then(|on| needs_references(cx, &item, n_referenced, on).then_some(on)),
    };
    let reference_range = match table.get("reference_range") {
        None => Some(Vec::new()),
        Some(item) => ranges(cx, &item, n_referenced),
    };
    Some(Cost {
        reference_preview: reference_preview?,
        reference_range: reference_range?,
        reference: reference?,
        outputs: outputs?,
        q: q?,
        qu: qu?,
        qdu: qdu?,
        output_scale: output_scale?,
        input_scale: input_scale?,
    })
}

/// Whether a key that is about references (`reference_preview = true`) can hold: refused, at
/// the key, when no output follows a reference (`n_referenced = Some(0)`).
fn needs_references(cx: &mut Cx, item: &Item, n_referenced: Option<usize>, on: bool) -> bool {
    if !on || n_referenced != Some(0) {
        return true;
    }
    let d = cx
        .at(
            item.span(),
            &item.key,
            format!("`{}` is about references, but no output follows one", item.short_key()),
        )
        .expected("`reference = [...]` in the same table, naming the cost outputs that follow a reference")
        .hint("without `reference` the controllers regulate their outputs to zero: drop the key, or add `reference`");
    cx.emit(d);
    false
}

/// `reference_range = [[min, max], …]`: one finite pair `min ≤ max` per referenced output, in
/// the order of `reference`.
fn ranges(cx: &mut Cx, item: &Item, n_referenced: Option<usize>) -> Option<Vec<[f64; 2]>> {
    let elements = item.array(cx)?;
    if !needs_references(cx, item, n_referenced, true) {
        return None;
    }
    let mut out = Vec::new();
    let mut ok = true;
    for element in &elements {
        let Some(pair) = element.f64_vec(cx, Rule::Any, Some(2), "min and max") else {
            ok = false;
            continue;
        };
        if pair[0] > pair[1] {
            let d = cx
                .at(
                    element.span(),
                    &element.key,
                    format!("the range's min {} is above its max {}", pair[0], pair[1]),
                )
                .expected("[min, max] with min ≤ max");
            cx.emit(d);
            ok = false;
            continue;
        }
        out.push([pair[0], pair[1]]);
    }
    if let Some(n) = n_referenced
        && ok
        && out.len() != n
    {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!(
                    "`reference_range` has {} range{}, expected {n}",
                    out.len(),
                    if out.len() == 1 { "" } else { "s" }
                ),
            )
            .expected(format!(
                "{n} [min, max] pairs, one per referenced output, in the order of `reference`"
            ));
        cx.emit(d);
        return None;
    }
    ok.then_some(out)
}

/// A reference range beyond the bound of an output constraint on the same output would ask
/// the controller to hold the output where the constraint forbids it: refused at the range,
/// naming the constraint.
fn ranges_within_bounds(cx: &mut Cx, table: &Table, setup: &MpcSetup, names: &[String]) {
    // the cost parsed, so `cost` is a table and `reference_range` an array
    let Some(cost_table) = table.get("cost").and_then(|c| c.table(cx)) else {
        return;
    };
    let Some(elements) = cost_table
        .get("reference_range")
        .and_then(|item| item.array(cx))
    else {
        return;
    };
    let cost = &setup.cost;
    for (k, range) in cost.reference_range.iter().enumerate() {
        let Some(&output) = cost.reference.get(k).and_then(|&c| cost.outputs.get(c)) else {
            continue;
        };
        let far = range[0].abs().max(range[1].abs());
        for (i, c) in setup.constraints.outputs.iter().enumerate() {
            if c.output != output || c.gain.abs() * far <= c.max {
                continue;
            }
            let (Some(element), Some(name)) = (elements.get(k), names.get(output)) else {
                continue;
            };
            let d = cx
                .at(
                    element.span(),
                    &element.key,
                    format!(
                        "the reference of `{name}` reaches {far}, beyond the bound |{}·{name}| ≤ {} of `mpc.constraints.output[{i}]` (`{}`)",
                        c.gain, c.max, c.name
                    ),
                )
                .expected(format!("a range within ±{}", c.max / c.gain.abs()))
                .hint("the controller would be asked to hold the output where its bound forbids it: narrow the range or widen the bound");
            cx.emit(d);
        }
    }
}

/// `reference = [...]`: cost outputs (each once) that follow a reference, no more than the
/// plant has inputs (a steady state holds at most one output per input at a chosen value).
fn tracked(
    cx: &mut Cx,
    item: &Item,
    cost_outputs: Option<&[usize]>,
    plant_outputs: Option<&[String]>,
    inputs: Option<&[String]>,
) -> Option<Vec<usize>> {
    let elements = item.array(cx)?;
    let (Some(cost_outputs), Some(names)) = (cost_outputs, plant_outputs) else {
        for e in &elements {
            e.str(cx);
        }
        return None;
    };
    let mut tracked: Vec<usize> = Vec::new();
    let mut ok = true;
    for element in &elements {
        let Some(name) = element.str(cx) else {
            ok = false;
            continue;
        };
        let Some(o) = names.iter().position(|n| n == name) else {
            ok &= reference(cx, element, names, "output").is_some();
            continue;
        };
        match cost_outputs.iter().position(|&c| c == o) {
            None => {
                let costed: Vec<&str> = cost_outputs.iter().map(|&c| names[c].as_str()).collect();
                let d = cx
                    .at(
                        element.span(),
                        &element.key,
                        format!("`{name}` is not a cost output: a reference is followed through the cost's weight on it"),
                    )
                    .expected(format!("one of the cost outputs: {}", costed.join(", ")))
                    .hint(format!("add `{name}` to `outputs` (with its weight in `q`)"));
                cx.emit(d);
                ok = false;
            }
            Some(k) if tracked.contains(&k) => {
                cx.error(
                    element.span(),
                    &element.key,
                    format!("`{name}` appears twice"),
                );
                ok = false;
            }
            Some(k) => tracked.push(k),
        }
    }
    if let Some(inputs) = inputs
        && tracked.len() > inputs.len()
    {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!(
                    "{} outputs follow a reference but the plant has {} input{}",
                    tracked.len(),
                    inputs.len(),
                    if inputs.len() == 1 { "" } else { "s" }
                ),
            )
            .expected(format!("at most {} referenced outputs", inputs.len()))
            .hint("a steady state can hold at most one output per input at a chosen value");
        cx.emit(d);
        ok = false;
    }
    ok.then_some(tracked)
}

/// The penalized outputs: existing, unique, at least one.
fn cost_outputs(cx: &mut Cx, item: &Item, outputs: Option<&[String]>) -> Option<Vec<usize>> {
    let elements = item.array(cx)?;
    if elements.is_empty() {
        let d = cx
            .at(item.span(), &item.key, "the cost needs at least one output")
            .expected("an array of plant output names");
        cx.emit(d);
        return None;
    }
    let mut indices = Vec::new();
    let mut ok = true;
    for element in &elements {
        let Some(names) = outputs else {
            ok &= element.str(cx).is_some();
            continue;
        };
        match reference(cx, element, names, "output") {
            Some(i) if indices.contains(&i) => {
                let name = &names[i];
                cx.error(
                    element.span(),
                    &element.key,
                    format!("`{name}` appears twice"),
                );
                ok = false;
            }
            Some(i) => indices.push(i),
            None => ok = false,
        }
    }
    (ok && outputs.is_some()).then_some(indices)
}

/// `[mpc.constraints]`.
fn constraints(
    cx: &mut Cx,
    table: &Table,
    outputs: Option<&[String]>,
    inputs: Option<&[String]>,
) -> Option<Constraints> {
    table.check_keys(cx, &["input_max", "input_rate_max", "output"]);
    let input_max = table
        .require(
            cx,
            "input_max",
            &format!("the actuator limit (> 0, in the input's unit): {PER_INPUT}"),
        )
        .and_then(|item| item.per_input(cx, Rule::Positive, inputs));
    let input_rate_max = match table.get("input_rate_max") {
        None => Some(None),
        Some(item) => item.per_input(cx, Rule::Positive, inputs).map(Some),
    };
    let outputs = match table.get("output") {
        None => Some(Vec::new()),
        Some(item) => output_constraints(cx, &item, outputs),
    };
    Some(Constraints {
        input_max: input_max?,
        input_rate_max: input_rate_max?,
        outputs: outputs?,
    })
}

/// `[[mpc.constraints.output]]`: names unique.
fn output_constraints(
    cx: &mut Cx,
    item: &Item,
    outputs: Option<&[String]>,
) -> Option<Vec<OutputConstraint>> {
    let elements = item.array(cx)?;
    let mut out = Vec::new();
    let mut ok = true;
    for element in &elements {
        let Some(table) = element.table(cx) else {
            ok = false;
            continue;
        };
        match output_constraint(cx, &table, outputs) {
            Some(c) if out.iter().any(|o: &OutputConstraint| o.name == c.name) => {
                let (span, key) = table
                    .get("name")
                    .or_else(|| table.get("signal"))
                    .map_or((table.span.clone(), join(&table.path, "name")), |i| {
                        (i.span(), i.key)
                    });
                let d = cx
                    .at(
                        span,
                        &key,
                        format!("two output constraints are named `{}`", c.name),
                    )
                    .hint("give each constraint its own `name`");
                cx.emit(d);
                ok = false;
            }
            Some(c) => out.push(c),
            None => ok = false,
        }
    }
    ok.then_some(out)
}

/// One `|gain · y_signal| ≤ max` constraint.
fn output_constraint(
    cx: &mut Cx,
    table: &Table,
    outputs: Option<&[String]>,
) -> Option<OutputConstraint> {
    table.check_keys(cx, &["name", "signal", "gain", "max", "soft"]);
    let signal = table
        .require(cx, "signal", "the name of a plant output")
        .and_then(|item| match outputs {
            Some(names) => reference(cx, &item, names, "output"),
            None => None,
        });
    let name = match table.get("name") {
        Some(item) => item
            .str(cx)
            .filter(|n| check_identifier(cx, n, item.span(), &item.key))
            .map(str::to_string),
        None => signal.and_then(|i| outputs.map(|p| p[i].clone())),
    };
    let gain = table
        .get("gain")
        .map_or(Some(1.0), |i| i.f64_where(cx, Rule::NonZero));
    let max = table
        .require(cx, "max", "the bound (> 0), in units of gain · signal")
        .and_then(|item| item.positive(cx));
    let softness = match table.get("soft") {
        None => Some(Softness::Hard),
        Some(item) => item.table(cx).and_then(|t| soft(cx, &t)),
    };
    Some(OutputConstraint {
        name: name?,
        output: signal?,
        gain: gain?,
        max: max?,
        softness: softness?,
    })
}

/// `soft = { linear = ρ1 ≥ 0, quadratic = ρ2 > 0 }`.
fn soft(cx: &mut Cx, table: &Table) -> Option<Softness> {
    table.check_keys(cx, &["linear", "quadratic"]);
    let linear = table
        .get("linear")
        .map_or(Some(0.0), |i| i.non_negative(cx));
    let quadratic = table
        .require(cx, "quadratic", "the L2 slack weight (> 0)")
        .and_then(|item| item.positive(cx));
    Some(Softness::Soft {
        linear: linear?,
        quadratic: quadratic?,
    })
}

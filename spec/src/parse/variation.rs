//! `[[simulation.variation]]`: simulated plants that differ from the model (spec/README.md,
//! "Plant variations").

use super::cx::Cx;
use super::names::check_identifier;
use super::suggest::{did_you_mean, one_of};
use super::value::{Item, Table, num};
use crate::model::{
    Amount, MAX_ACTUATOR_DELAY, MAX_VARIATION_PLANTS, Plant, Quantity, Scenario, Variation,
    VariationSampling, Varied,
};
use crate::parameters::ParameterRule;

/// The keys of one variation.
const KEYS: &[&str] = &[
    "name",
    "scenarios",
    "plant",
    "speed_kmh",
    "actuator_lag",
    "actuator_delay",
    "grid",
    "samples",
    "seed",
];

/// What the variations need from the rest of the spec (each `None` when invalid: the checks
/// that need it are skipped).
pub(crate) struct Context<'a> {
    /// The plant, for its parameters.
    pub plant: Option<&'a Plant>,
    /// The scenarios, for the names a variation runs on and their speeds.
    pub scenarios: Option<&'a [Scenario]>,
}

/// Reads the array `item` of `[[simulation.variation]]` tables.
pub(crate) fn parse(cx: &mut Cx, item: &Item, ctx: &Context) -> Option<Vec<Variation>> {
    let elements = item.array(cx)?;
    let mut out: Vec<Variation> = Vec::new();
    let mut ok = true;
    for element in &elements {
        let Some(table) = element.table(cx) else {
            ok = false;
            continue;
        };
        match variation(cx, &table, ctx) {
            Some(v) if out.iter().any(|o| o.name == v.name) => {
                if let Some(name) = table.get("name") {
                    cx.error(
                        name.span(),
                        &name.key,
                        format!("two variations are named `{}`", v.name),
                    );
                }
                ok = false;
            }
            Some(v) => out.push(v),
            None => ok = false,
        }
    }
    ok.then_some(out)
}

/// One variation.
fn variation(cx: &mut Cx, table: &Table, ctx: &Context) -> Option<Variation> {
    table.check_keys(cx, KEYS);
    let name = table
        .require(cx, "name", "a snake_case name (used for tables and files)")
        .and_then(|item| {
            let s = item.str(cx)?;
            check_identifier(cx, s, item.span(), &item.key).then(|| s.to_string())
        });
    let scenarios = scenarios(cx, table, ctx.scenarios);
    let mut quantities: Vec<Varied> = Vec::new();
    let mut ok = true;
    match table.get("plant") {
        None => {}
        Some(item) => match item.table(cx) {
            Some(plant) => ok &= parameters(cx, &plant, "", ctx.plant, &mut quantities),
            None => ok = false,
        },
    }
    if let Some(item) = table.get("speed_kmh") {
        match amount(cx, &item, ParameterRule::Positive, false, false) {
            Some(a) => {
                let to_ms = |v: f64| v / 3.6;
                let amount = match a {
                    Amount::Value(v) => Amount::Value(to_ms(v)),
                    Amount::Range { min, max } => Amount::Range {
                        min: to_ms(min),
                        max: to_ms(max),
                    },
                    other => other,
                };
                if let (Some(all), Some(chosen)) = (ctx.scenarios, &scenarios) {
                    ok &= speeds_apply(cx, &item, all, chosen);
                }
                quantities.push(Varied {
                    quantity: Quantity::Speed,
                    amount,
                    key: item.key.clone(),
                });
            }
            None => ok = false,
        }
    }
    if let Some(item) = table.get("actuator_lag") {
        match amount(cx, &item, ParameterRule::NonNegative, false, false) {
            Some(amount) => quantities.push(Varied {
                quantity: Quantity::ActuatorLag,
                amount,
                key: item.key.clone(),
            }),
            None => ok = false,
        }
    }
    if let Some(item) = table.get("actuator_delay") {
        match amount(cx, &item, ParameterRule::NonNegative, false, true) {
            Some(amount) => quantities.push(Varied {
                quantity: Quantity::ActuatorDelay,
                amount,
                key: item.key.clone(),
            }),
            None => ok = false,
        }
    }
    let something = table.get("plant").is_some()
        || ["speed_kmh", "actuator_lag", "actuator_delay"]
            .iter()
            .any(|k| table.get(k).is_some());
    if !something {
        let d = cx
            .at(
                table.span.clone(),
                &table.path,
                "the variation changes nothing",
            )
            .expected(
                "one or more of `plant = { … }`, `speed_kmh`, `actuator_lag`, `actuator_delay`",
            )
            .hint("e.g. `plant = { mb = { factor = 1.2 } }` for a car 20 % heavier than the model");
        cx.emit(d);
        return None;
    }
    let sampling = if ok {
        sampling(cx, table, &quantities)
    } else {
        None
    };
    Some(Variation {
        name: name?,
        key: table.path.clone(),
        scenarios: scenarios?,
        quantities: ok.then_some(quantities)?,
        sampling: sampling?,
    })
}

/// `scenarios = ["bump", …]`: names of the spec's scenarios, each once (default: all).
fn scenarios(cx: &mut Cx, table: &Table, all: Option<&[Scenario]>) -> Option<Vec<usize>> {
    let Some(item) = table.get("scenarios") else {
        return Some(all.map_or_else(Vec::new, |all| (0..all.len()).collect()));
    };
    let names = item.str_array(cx)?;
    if names.is_empty() {
        let d = cx
            .at(item.span(), &item.key, "`scenarios` is empty")
            .hint("leave `scenarios` out to run the variation on every scenario");
        cx.emit(d);
        return None;
    }
    let Some(all) = all else {
        return Some(Vec::new());
    };
    let known: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
    let mut out: Vec<usize> = Vec::new();
    let mut ok = true;
    for (name, span) in names {
        match known.iter().position(|k| *k == name) {
            Some(i) if out.contains(&i) => {
                cx.error(
                    span,
                    &item.key,
                    format!("scenario `{name}` is listed twice"),
                );
                ok = false;
            }
            Some(i) => out.push(i),
            None => {
                let mut d = cx
                    .at(span, &item.key, format!("unknown scenario `{name}`"))
                    .expected(one_of(&known));
                if let Some(hint) = did_you_mean(name, &known) {
                    d = d.hint(hint);
                }
                cx.emit(d);
                ok = false;
            }
        }
    }
    ok.then_some(out)
}

/// Whether every scenario the variation runs on has a speed to override (a bump, a random
/// road, a car's road — not a CSV profile of time or a disturbance signal); an error at
/// `speed_kmh` when one has not.
fn speeds_apply(cx: &mut Cx, item: &Item, all: &[Scenario], chosen: &[usize]) -> bool {
    let Some(sc) = chosen
        .iter()
        .filter_map(|&i| all.get(i))
        .find(|s| s.road.speed().is_none())
    else {
        return true;
    };
    let d = cx
        .at(
            item.span(),
            &item.key,
            format!(
                "scenario `{}` has no speed to change: its road is a function of time",
                sc.name
            ),
        )
        .expected("`scenarios = [...]` naming bump, random or car-road scenarios only")
        .hint("a CSV profile or a disturbance signal is given against time, not distance");
    cx.emit(d);
    false
}

/// Every entry of `[simulation.variation.plant]` (a car's `front`, `rear` sub-tables with
/// their keys prefixed `front.`, `rear.`), each a parameter of `plant`.
fn parameters(
    cx: &mut Cx,
    table: &Table,
    prefix: &str,
    plant: Option<&Plant>,
    out: &mut Vec<Varied>,
) -> bool {
    let mut ok = true;
    if prefix.is_empty() && table.map.is_empty() {
        let d = cx
            .at(table.span.clone(), &table.path, "`plant` overrides nothing")
            .expected(
                "a parameter of `[plant]` and its value, e.g. `plant = { mb = { factor = 1.2 } }`",
            );
        cx.emit(d);
        return false;
    }
    // in the order written (the TOML tree's own order is its keys')
    let mut keys: Vec<_> = table.map.iter().map(|(k, _)| k).collect();
    keys.sort_by_key(|k| k.span().start);
    for k in keys {
        let name: &str = k.get_ref();
        let Some(item) = table.get(name) else {
            continue;
        };
        let key = format!("{prefix}{name}");
        let Some(plant) = plant else {
            // the plant is invalid (reported there): nothing to check its parameters against
            continue;
        };
        if let Some((nominal, rule)) = plant.parameter(&key) {
            match amount(cx, &item, rule, true, false) {
                Some(a) => {
                    if check_factor(cx, &item, a, nominal, rule) {
                        out.push(Varied {
                            quantity: Quantity::Parameter(key),
                            amount: a,
                            key: item.key.clone(),
                        });
                    } else {
                        ok = false;
                    }
                }
                None => ok = false,
            }
            continue;
        }
        // a car's axle: `front = { spring = … }` (or `front.spring = …`)
        let axle = prefix.is_empty() && plant.is_car() && matches!(name, "front" | "rear");
        if axle && let Some(sub) = item.table(cx) {
            ok &= parameters(cx, &sub, &format!("{name}."), Some(plant), out);
            continue;
        }
        if axle {
            ok = false;
            continue;
        }
        let keys = plant.parameter_keys();
        let names: Vec<&str> = keys.iter().map(String::as_str).collect();
        let mut d = cx
            .at(
                k.span(),
                &item.key,
                format!("the plant has no parameter `{key}`"),
            )
            .expected(one_of(&names));
        if let Some(hint) = did_you_mean(&key, &names) {
            d = d.hint(hint);
        } else if matches!(plant.kind, crate::model::PlantKind::StateSpace) {
            d = d.hint("a state-space plant's entries are quoted keys, rows and columns from 0: `\"a[1][0]\" = { factor = 1.1 }`");
        }
        cx.emit(d);
        ok = false;
    }
    ok
}

/// A varied quantity's value: a number, or a table `{ factor = f }` (when `factors`),
/// `{ min = a, max = b }` or `{ factor_min = a, factor_max = b }` (when `factors`); a stated
/// value or range end checked by `rule`, an integer when `integer`.
fn amount(
    cx: &mut Cx,
    item: &Item,
    rule: ParameterRule,
    factors: bool,
    integer: bool,
) -> Option<Amount> {
    let what = |rule: ParameterRule| {
        if integer {
            "a whole number of controller periods ≥ 0".to_string()
        } else {
            rule.text().to_string()
        }
    };
    let number = |cx: &mut Cx, item: &Item, rule: ParameterRule| -> Option<f64> {
        let v = if integer {
            item.integer(cx, 0, MAX_ACTUATOR_DELAY as u64)? as f64
        } else {
            item.f64(cx)?
        };
        if rule.holds(v) {
            return Some(v);
        }
        let mut d = cx
            .at(
                item.span(),
                &item.key,
                format!("`{}` = {} is not allowed", item.short_key(), num(v)),
            )
            .expected(what(rule));
        if item.key.contains("actuator_lag") {
            d = d.hint("the lag's time constant τ is in seconds, 0 for none");
        }
        cx.emit(d);
        None
    };
    let Some(table) = item.value().as_table().map(|_| item.table(cx)) else {
        return number(cx, item, rule).map(Amount::Value);
    };
    let table = table?;
    let forms: &[&str] = if factors {
        &["factor", "min", "max", "factor_min", "factor_max"]
    } else {
        &["min", "max"]
    };
    table.check_keys(cx, forms);
    let has = |k: &str| table.get(k).is_some();
    let expected = if factors {
        "a number, `{ factor = f }`, `{ min = a, max = b }` or `{ factor_min = a, factor_max = b }`"
    } else {
        "a number or `{ min = a, max = b }`"
    };
    let pair = |cx: &mut Cx, lo: &str, hi: &str, rule: ParameterRule| -> Option<(f64, f64)> {
        let a = table
            .require(cx, lo, &what(rule))
            .and_then(|i| number(cx, &i, rule));
        let b = table
            .require(cx, hi, &what(rule))
            .and_then(|i| number(cx, &i, rule));
        let (a, b) = (a?, b?);
        if a > b {
            let at = table.get(lo)?;
            let d = cx
                .at(
                    at.span(),
                    &at.key,
                    format!("`{lo}` = {} is greater than `{hi}` = {}", num(a), num(b)),
                )
                .expected(format!("{lo} ≤ {hi}"));
            cx.emit(d);
            return None;
        }
        Some((a, b))
    };
    let forms_given = [
        has("factor"),
        has("min") || has("max"),
        has("factor_min") || has("factor_max"),
    ];
    if forms_given.iter().filter(|g| **g).count() != 1 {
        let d = cx
            .at(
                table.span.clone(),
                &table.path,
                format!("`{}` must take one form", item.short_key()),
            )
            .expected(expected);
        cx.emit(d);
        return None;
    }
    if has("factor") {
        let f = table.get("factor")?.f64(cx)?;
        return Some(Amount::Factor(f));
    }
    if has("min") || has("max") {
        let (min, max) = pair(cx, "min", "max", rule)?;
        return Some(Amount::Range { min, max });
    }
    let (min, max) = pair(cx, "factor_min", "factor_max", ParameterRule::Any)?;
    Some(Amount::FactorRange { min, max })
}

/// A factor (or a factor range's ends) times the spec's `nominal` value must satisfy `rule`.
fn check_factor(cx: &mut Cx, item: &Item, a: Amount, nominal: f64, rule: ParameterRule) -> bool {
    let ends = match a {
        Amount::Factor(f) => vec![f],
        Amount::FactorRange { min, max } => vec![min, max],
        Amount::Value(_) | Amount::Range { .. } => return true,
    };
    for f in ends {
        let v = nominal * f;
        if !rule.holds(v) {
            let d = cx
                .at(
                    item.span(),
                    &item.key,
                    format!(
                        "factor {} makes `{}` = {} (the spec's {} × {})",
                        num(f),
                        item.short_key(),
                        num(v),
                        num(nominal),
                        num(f)
                    ),
                )
                .expected(format!("a factor that keeps it {}", rule.text()));
            cx.emit(d);
            return false;
        }
    }
    true
}

/// `grid = N` or `samples = N` (with `seed`) when a quantity is a range, neither otherwise;
/// at most [`MAX_VARIATION_PLANTS`] plants.
fn sampling(cx: &mut Cx, table: &Table, quantities: &[Varied]) -> Option<VariationSampling> {
    let ranged: Vec<&Varied> = quantities.iter().filter(|q| q.amount.is_range()).collect();
    let (grid, samples, seed) = (table.get("grid"), table.get("samples"), table.get("seed"));
    if let (Some(_), Some(s)) = (&grid, &samples) {
        let d = cx
            .at(s.span(), &s.key, "a variation has either `grid` or `samples`, not both")
            .hint("`grid = N`: N values per range, every combination; `samples = N`: N plants drawn at random");
        cx.emit(d);
        return None;
    }
    if let (Some(s), None) = (&seed, &samples) {
        cx.error(
            s.span(),
            &s.key,
            "`seed` seeds a Monte-Carlo draw: it needs `samples = N`",
        );
        return None;
    }
    if ranged.is_empty() {
        if let Some(item) = grid.as_ref().or(samples.as_ref()) {
            let d = cx
                .at(
                    item.span(),
                    &item.key,
                    format!("`{}` samples ranges, and the variation has none", item.short_key()),
                )
                .expected("a range, e.g. `mb = { factor_min = 0.8, factor_max = 1.2 }`, or no `grid` / `samples`");
            cx.emit(d);
            return None;
        }
        return Some(VariationSampling::Single);
    }
    let limit = MAX_VARIATION_PLANTS as u64;
    if let Some(item) = grid {
        let points = item.integer(cx, 2, limit)?;
        // a delay range takes every whole value in it, whatever the grid
        let mut count: u64 = 1;
        for q in &ranged {
            let values = match (&q.quantity, q.amount) {
                (Quantity::ActuatorDelay, Amount::Range { min, max }) => (max - min) as u64 + 1,
                _ => points,
            };
            count = count.saturating_mul(values);
        }
        if count > limit {
            let d = cx
                .at(
                    item.span(),
                    &item.key,
                    format!(
                        "the grid has {count} plants ({} ranges), more than {MAX_VARIATION_PLANTS}",
                        ranged.len()
                    ),
                )
                .expected(format!("at most {MAX_VARIATION_PLANTS} plants: fewer points per range, or `samples = N` for a Monte-Carlo draw"))
                .hint("every plant runs every controller on every scenario of the variation");
            cx.emit(d);
            return None;
        }
        return Some(VariationSampling::Grid {
            points: points as usize,
        });
    }
    if let Some(item) = samples {
        let n = item.integer(cx, 1, limit)?;
        let seed = match seed {
            Some(s) => s.integer(cx, 0, u64::MAX)?,
            None => 0,
        };
        return Some(VariationSampling::MonteCarlo {
            samples: n as usize,
            seed,
        });
    }
    let first = ranged[0];
    let d = cx
        .at(
            table.span.clone(),
            &table.path,
            format!("`{}` is a range, and the variation does not say how to sample it", first.key.rsplit('.').next().unwrap_or(&first.key)),
        )
        .expected("`grid = N` (N values per range, every combination) or `samples = N` (N plants drawn uniformly, `seed = S`)");
    cx.emit(d);
    None
}

//! `[plant]`: the quarter car of Table 6, or a general state-space model (§1).

use super::cx::Cx;
use super::names::{check_identifier, identifier_list};
use super::value::{Item, Rule, Table};
use crate::model::{Plant, PlantKind, QuarterCar, Signals};

/// The ways a plant can be written.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    QuarterCar,
    StateSpace,
}

/// Labels and units of the input and the disturbance, allowed for every plant.
const SIGNAL_KEYS: [&str; 4] = [
    "input_label",
    "input_unit",
    "disturbance_label",
    "disturbance_unit",
];
const QUARTER_CAR_KEYS: &[&str] = &[
    "kind",
    "mb",
    "mw",
    "ks",
    "cs",
    "kt",
    SIGNAL_KEYS[0],
    SIGNAL_KEYS[1],
    SIGNAL_KEYS[2],
    SIGNAL_KEYS[3],
];
const STATE_SPACE_KEYS: &[&str] = &[
    "kind",
    SIGNAL_KEYS[0],
    SIGNAL_KEYS[1],
    SIGNAL_KEYS[2],
    SIGNAL_KEYS[3],
    "states",
    "input",
    "disturbance",
    "outputs",
    "a",
    "b",
    "f",
    "c",
    "d",
];

/// Reads `[plant]`: the plant when valid, and its output names whenever
/// they are known (so references to outputs are checked even when, say, a
/// mass is negative).
pub(crate) fn parse(cx: &mut Cx, root: &Table) -> (Option<Plant>, Option<Vec<String>>) {
    let Some(table) = root.require_sub(cx, "plant") else {
        return (None, None);
    };
    let kind = table
        .require(cx, "kind", "`\"quarter_car\"` or `\"state_space\"`")
        .and_then(|item| {
            item.choice(
                cx,
                &[
                    ("quarter_car", Kind::QuarterCar),
                    ("state_space", Kind::StateSpace),
                ],
            )
        });
    match kind {
        Some(Kind::QuarterCar) => {
            table.check_keys(cx, QUARTER_CAR_KEYS);
            let outputs = QuarterCar::OUTPUT_NAMES.map(String::from).to_vec();
            let signals = signals(cx, &table, Signals::quarter_car());
            let plant = quarter_car(cx, &table).map(|q| q.plant());
            let plant = plant
                .zip(signals)
                .map(|(plant, signals)| Plant { signals, ..plant });
            (plant, Some(outputs))
        }
        Some(Kind::StateSpace) => {
            table.check_keys(cx, STATE_SPACE_KEYS);
            state_space(cx, &table)
        }
        None => {
            let mut all = STATE_SPACE_KEYS.to_vec();
            all.extend_from_slice(&QUARTER_CAR_KEYS[1..6]);
            table.check_keys(cx, &all);
            (None, None)
        }
    }
}

/// The five Table 6 parameters, each finite and positive.
fn quarter_car(cx: &mut Cx, table: &Table) -> Option<QuarterCar> {
    let mut param = |key: &str, unit: &str| {
        table
            .require(cx, key, &format!("a positive number ({unit})"))
            .and_then(|item| item.positive(cx))
    };
    let mb = param("mb", "sprung mass, kg");
    let mw = param("mw", "unsprung mass, kg");
    let ks = param("ks", "suspension stiffness, N/m");
    let cs = param("cs", "suspension damping, N·s/m");
    let kt = param("kt", "tire stiffness, N/m");
    Some(QuarterCar {
        mb: mb?,
        mw: mw?,
        ks: ks?,
        cs: cs?,
        kt: kt?,
    })
}

/// The most states a state-space plant may have: synthesis and `synth check`'s design checks
/// (eigenvalues, controllability, the DARE, the horizon's prediction and cost) take `O(n³)` and
/// more; at this size `synth check` takes about a second, at 500 states minutes.
pub const MAX_STATES: usize = 100;

/// The most outputs a state-space plant may have (each is a row of the prediction at every
/// step of the horizon).
pub const MAX_OUTPUTS: usize = 100;

/// `list` of the array `item`, refused when it has more than `max` names.
fn at_most(
    cx: &mut Cx,
    item: &Item,
    list: Option<Vec<String>>,
    max: usize,
    what: &str,
) -> Option<Vec<String>> {
    let list = list?;
    if list.len() <= max {
        return Some(list);
    }
    let d = cx
        .at(
            item.span(),
            &item.key,
            format!("`{}` has {} names", item.short_key(), list.len()),
        )
        .expected(format!("at most {max} {what}"))
        .hint("synthesis and its checks grow as the cube of the size: reduce the model (a balanced truncation keeps what the outputs see)");
    cx.emit(d);
    None
}

/// `ẋ = A x + B u + F w`, `y = C x + D u` with consistent dimensions,
/// and the output names when they are valid.
fn state_space(cx: &mut Cx, table: &Table) -> (Option<Plant>, Option<Vec<String>>) {
    let states = table
        .require(cx, "states", "an array of state names")
        .and_then(|item| {
            let list = identifier_list(cx, &item);
            at_most(cx, &item, list, MAX_STATES, "states")
        });
    let outputs = table
        .require(cx, "outputs", "an array of output names")
        .and_then(|item| {
            let list = identifier_list(cx, &item);
            at_most(cx, &item, list, MAX_OUTPUTS, "outputs")
        });
    let input = signal_name(cx, table, "input", "u");
    let disturbance = signal_name(cx, table, "disturbance", "w");
    let n = states.as_ref().map(Vec::len);
    let p = outputs.as_ref().map(Vec::len);
    let a = table
        .require(cx, "a", "an n×n matrix (array of rows)")
        .and_then(|item| item.matrix(cx, n, n, "n × n, n = number of states"));
    let b = table.require(cx, "b", "an array, one entry per state");
    let b = column(cx, b, n, "states");
    let c = table
        .require(cx, "c", "a p×n matrix (array of rows)")
        .and_then(|item| item.matrix(cx, p, n, "p × n, p = number of outputs"));
    let f = optional_column(cx, table.get("f"), n, "states");
    let d = optional_column(cx, table.get("d"), p, "outputs");
    let names = outputs.clone();
    let defaults = Signals {
        input_label: input.clone().unwrap_or_default(),
        input_unit: String::new(),
        disturbance_label: disturbance.clone().unwrap_or_default(),
        disturbance_unit: String::new(),
    };
    let signals = signals(cx, table, defaults);
    let plant = (|| {
        let (states, outputs) = (states?, outputs?);
        let zeros = |len: usize| vec![0.0; len];
        Some(Plant {
            kind: PlantKind::StateSpace,
            f: f?.unwrap_or_else(|| zeros(states.len())),
            d: d?.unwrap_or_else(|| zeros(outputs.len())),
            states,
            input: input?,
            disturbance: disturbance?,
            outputs,
            a: a?,
            b: b?,
            c: c?,
            signals: signals?,
        })
    })();
    (plant, names)
}

/// The name of the input or the disturbance (default `default`).
fn signal_name(cx: &mut Cx, table: &Table, key: &str, default: &str) -> Option<String> {
    let Some(item) = table.get(key) else {
        return Some(default.to_string());
    };
    let name = item.str(cx)?;
    check_identifier(cx, name, item.span(), &item.key).then(|| name.to_string())
}

/// Longest accepted label or unit, in characters.
const MAX_LABEL_CHARS: usize = 40;

/// `[plant]` `input_label`, `input_unit`, `disturbance_label`, `disturbance_unit`,
/// each defaulting to the matching entry of `defaults`.
fn signals(cx: &mut Cx, table: &Table, defaults: Signals) -> Option<Signals> {
    let mut text = |key: &str, default: String| match table.get(key) {
        None => Some(default),
        Some(item) => label(cx, &item),
    };
    let input_label = text(SIGNAL_KEYS[0], defaults.input_label);
    let input_unit = text(SIGNAL_KEYS[1], defaults.input_unit);
    let disturbance_label = text(SIGNAL_KEYS[2], defaults.disturbance_label);
    let disturbance_unit = text(SIGNAL_KEYS[3], defaults.disturbance_unit);
    Some(Signals {
        input_label: input_label?,
        input_unit: input_unit?,
        disturbance_label: disturbance_label?,
        disturbance_unit: disturbance_unit?,
    })
}

/// A short printable label for tables and plots: no control characters and none
/// of the characters that would break a Markdown table or an SVG text (`|<>&` and
/// the backtick).
fn label(cx: &mut Cx, item: &Item) -> Option<String> {
    let s = item.str(cx)?;
    let bad = s
        .chars()
        .find(|c| c.is_control() || matches!(c, '|' | '<' | '>' | '&' | '`'));
    let problem = if let Some(c) = bad {
        Some(format!("contains {c:?}"))
    } else if s.chars().count() > MAX_LABEL_CHARS {
        Some(format!("is longer than {MAX_LABEL_CHARS} characters"))
    } else {
        None
    };
    match problem {
        None => Some(s.to_string()),
        Some(problem) => {
            let d = cx
                .at(item.span(), &item.key, format!("`{}` {problem}", item.short_key()))
                .expected(format!(
                    "a short label (at most {MAX_LABEL_CHARS} characters, no control characters, none of | < > & `), e.g. \"N·m\""
                ));
            cx.emit(d);
            None
        }
    }
}

/// A required vector of `len` entries.
fn column(cx: &mut Cx, item: Option<Item>, len: Option<usize>, what: &str) -> Option<Vec<f64>> {
    item?.f64_vec(cx, Rule::Any, len, &format!("one per {what}"))
}

/// An optional vector: `Some(None)` when absent, `None` when invalid.
fn optional_column(
    cx: &mut Cx,
    item: Option<Item>,
    len: Option<usize>,
    what: &str,
) -> Option<Option<Vec<f64>>> {
    match item {
        None => Some(None),
        Some(item) => item
            .f64_vec(cx, Rule::Any, len, &format!("one per {what}"))
            .map(Some),
    }
}

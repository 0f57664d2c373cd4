//! `[plant]`: the quarter car of Table 6, or a general state-space model (§1).

use super::cx::Cx;
use super::names::{check_identifier, identifier_list};
use super::value::{Item, Rule, Table};
use crate::model::{Channel, Plant, PlantKind, QuarterCar};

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
    "e",
    "output_units",
];

/// What `[plant]` gives the rest of the spec: the plant when valid, and its output and input
/// names whenever they are known (so references to them are checked even when, say, a mass
/// is negative).
type Parsed = (Option<Plant>, Option<Vec<String>>, Option<Vec<String>>);

/// Reads `[plant]` (see [`Parsed`]).
pub(crate) fn parse(cx: &mut Cx, root: &Table) -> Parsed {
    let Some(table) = root.require_sub(cx, "plant") else {
        return (None, None, None);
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
            let plant = quarter_car(cx, &table).map(|q| q.plant());
            let plant = plant.and_then(|plant| {
                let inputs = described(cx, &table, plant.inputs.clone(), INPUT_LABEL_KEYS, "input");
                let disturbances = described(
                    cx,
                    &table,
                    plant.disturbances.clone(),
                    DISTURBANCE_LABEL_KEYS,
                    "disturbance",
                );
                Some(Plant {
                    inputs: inputs?,
                    disturbances: disturbances?,
                    ..plant
                })
            });
            (plant, Some(outputs), Some(vec!["u".to_string()]))
        }
        Some(Kind::StateSpace) => {
            table.check_keys(cx, STATE_SPACE_KEYS);
            state_space(cx, &table)
        }
        None => {
            let mut all = STATE_SPACE_KEYS.to_vec();
            all.extend_from_slice(&QUARTER_CAR_KEYS[1..6]);
            table.check_keys(cx, &all);
            (None, None, None)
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

/// `ẋ = A x + B u + F w`, `y = C x + D u + E w` with consistent dimensions,
/// and the output names when they are valid.
fn state_space(cx: &mut Cx, table: &Table) -> Parsed {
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
    let inputs = channel_names(cx, table, "input", "u", MAX_INPUTS, "inputs");
    let disturbances = channel_names(
        cx,
        table,
        "disturbance",
        "w",
        MAX_DISTURBANCES,
        "disturbances",
    );
    let n = states.as_ref().map(Vec::len);
    let p = outputs.as_ref().map(Vec::len);
    let m = inputs.as_ref().map(Vec::len);
    let nd = disturbances.as_ref().map(Vec::len);
    let a = table
        .require(cx, "a", "an n×n matrix (array of rows)")
        .and_then(|item| item.matrix(cx, n, n, "n × n, n = number of states"));
    let b = table
        .require(
            cx,
            "b",
            "one entry per state (one input), or an n × m matrix",
        )
        .and_then(|item| {
            columns(
                cx,
                &item,
                n,
                m,
                "n × m: a row per state, a column per input",
            )
        });
    let c = table
        .require(cx, "c", "a p×n matrix (array of rows)")
        .and_then(|item| item.matrix(cx, p, n, "p × n, p = number of outputs"));
    let mut optional =
        |key: &str, rows: Option<usize>, cols: Option<usize>, what: &str| match table.get(key) {
            None => Some(None),
            Some(item) => columns(cx, &item, rows, cols, what).map(Some),
        };
    let f = optional(
        "f",
        n,
        nd,
        "n × d: a row per state, a column per disturbance",
    );
    let d = optional("d", p, m, "p × m: a row per output, a column per input");
    let e = optional(
        "e",
        p,
        nd,
        "p × d: a row per output, a column per disturbance",
    );
    let output_units = match table.get("output_units") {
        None => p.map(|p| vec![String::new(); p]),
        Some(item) => labels(cx, &item, p, "one unit per output"),
    };
    let names = outputs.clone();
    let input_names = inputs.clone();
    let inputs = inputs
        .and_then(|names| described(cx, table, unlabelled(&names), INPUT_LABEL_KEYS, "input"));
    let disturbances = disturbances.and_then(|names| {
        described(
            cx,
            table,
            unlabelled(&names),
            DISTURBANCE_LABEL_KEYS,
            "disturbance",
        )
    });
    let plant = (|| {
        let (states, outputs, inputs, disturbances) = (states?, outputs?, inputs?, disturbances?);
        let zeros = |rows: usize, cols: usize| vec![vec![0.0; cols]; rows];
        let (n, p, m, nd) = (
            states.len(),
            outputs.len(),
            inputs.len(),
            disturbances.len(),
        );
        Some(Plant {
            kind: PlantKind::StateSpace,
            f: f?.unwrap_or_else(|| zeros(n, nd)),
            d: d?.unwrap_or_else(|| zeros(p, m)),
            e: e?.unwrap_or_else(|| zeros(p, nd)),
            states,
            inputs,
            disturbances,
            outputs,
            output_units: output_units?,
            a: a?,
            b: b?,
            c: c?,
        })
    })();
    (plant, names, input_names)
}

/// The most control inputs a plant may have.
pub const MAX_INPUTS: usize = 16;

/// The most disturbances a plant may have.
pub const MAX_DISTURBANCES: usize = 16;

/// `input_label`, `input_unit`: what the inputs are and their units.
const INPUT_LABEL_KEYS: [&str; 2] = ["input_label", "input_unit"];
/// `disturbance_label`, `disturbance_unit`.
const DISTURBANCE_LABEL_KEYS: [&str; 2] = ["disturbance_label", "disturbance_unit"];

/// The names of the inputs or the disturbances: one name (a string) or an array of them
/// (default: one channel called `default`).
fn channel_names(
    cx: &mut Cx,
    table: &Table,
    key: &str,
    default: &str,
    max: usize,
    what: &str,
) -> Option<Vec<String>> {
    let Some(item) = table.get(key) else {
        return Some(vec![default.to_string()]);
    };
    if item.value().as_array().is_some() {
        let list = identifier_list(cx, &item);
        return at_most(cx, &item, list, max, what);
    }
    let name = item.str(cx)?;
    check_identifier(cx, name, item.span(), &item.key).then(|| vec![name.to_string()])
}

/// The channels `defaults` with their labels and units from the keys `keys` (`*_label`,
/// `*_unit`: a string for every channel, or an array with one per channel; default: those of
/// `defaults`).
fn described(
    cx: &mut Cx,
    table: &Table,
    defaults: Vec<Channel>,
    keys: [&str; 2],
    what: &str,
) -> Option<Vec<Channel>> {
    let count = defaults.len();
    let mut read = |key: &str, defaults: Vec<String>| match table.get(key) {
        None => Some(defaults),
        Some(item) if item.value().as_array().is_some() => {
            labels(cx, &item, Some(count), &format!("one per {what}"))
        }
        Some(item) => label(cx, &item).map(|l| vec![l; count]),
    };
    let label_list = read(keys[0], defaults.iter().map(|c| c.label.clone()).collect());
    let unit_list = read(keys[1], defaults.iter().map(|c| c.unit.clone()).collect());
    let (label_list, unit_list) = (label_list?, unit_list?);
    Some(
        defaults
            .into_iter()
            .zip(label_list)
            .zip(unit_list)
            .map(|((channel, label), unit)| Channel {
                label,
                unit,
                ..channel
            })
            .collect(),
    )
}

/// Channels called `names`, each labelled with its name and without a unit.
fn unlabelled(names: &[String]) -> Vec<Channel> {
    names.iter().map(|n| Channel::new(n, n, "")).collect()
}

/// An array of `count` labels.
fn labels(cx: &mut Cx, item: &Item, count: Option<usize>, what: &str) -> Option<Vec<String>> {
    let elements = item.array(cx)?;
    if let Some(count) = count
        && elements.len() != count
    {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!(
                    "`{}` has {} entries, expected {count}",
                    item.short_key(),
                    elements.len()
                ),
            )
            .expected(format!("{count} strings ({what})"));
        cx.emit(d);
        return None;
    }
    let list: Vec<Option<String>> = elements.iter().map(|e| label(cx, e)).collect();
    list.into_iter().collect()
}

/// A `rows × cols` matrix written as an array of rows; when it has one column, also as a
/// plain array of `rows` entries.
fn columns(
    cx: &mut Cx,
    item: &Item,
    rows: Option<usize>,
    cols: Option<usize>,
    what: &str,
) -> Option<Vec<Vec<f64>>> {
    let nested = item
        .value()
        .as_array()
        .and_then(|a| a.iter().next())
        .is_some_and(|first| first.get_ref().as_array().is_some());
    if nested || cols.is_some_and(|c| c != 1) {
        return item.matrix(cx, rows, cols, what);
    }
    let entries = item.f64_vec(cx, Rule::Any, rows, what)?;
    Some(entries.into_iter().map(|v| vec![v]).collect())
}

/// Longest accepted label or unit, in characters.
const MAX_LABEL_CHARS: usize = 40;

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

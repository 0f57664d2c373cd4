//! `[plant]`: the quarter car of Table 6, or a general state-space model (§1).

use super::cx::Cx;
use super::names::{check_identifier, identifier_list};
use super::value::{Item, Rule, Table};
use crate::model::{Channel, Plant, PlantKind, QuarterCar};

/// The ways a plant can be written.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    QuarterCar,
    HalfCar,
    FullCar,
    StateSpace,
}

/// The body keys of `kind = "half_car"`.
const HALF_CAR_KEYS: &[&str] = &[
    "kind",
    "sprung_mass",
    "pitch_inertia",
    "cg_to_front",
    "cg_to_rear",
    "front",
    "rear",
];
/// The body keys of `kind = "full_car"`.
const FULL_CAR_KEYS: &[&str] = &[
    "kind",
    "sprung_mass",
    "pitch_inertia",
    "roll_inertia",
    "cg_to_front",
    "cg_to_rear",
    "front_track",
    "rear_track",
    "front",
    "rear",
];
/// The keys of `[plant.front]`, `[plant.rear]` (`anti_roll`: the full car only).
const AXLE_KEYS: &[&str] = &[
    "spring",
    "damper",
    "unsprung_mass",
    "tire_stiffness",
    "anti_roll",
];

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

/// Keys a user may look for in `[plant]` that live elsewhere, with where.
const MOVED: &[(&str, &str)] = &[
    ("measured", super::estimator::WHERE),
    ("sensors", super::estimator::WHERE),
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
        .require(
            cx,
            "kind",
            "`\"quarter_car\"`, `\"half_car\"`, `\"full_car\"` or `\"state_space\"`",
        )
        .and_then(|item| {
            item.choice(
                cx,
                &[
                    ("quarter_car", Kind::QuarterCar),
                    ("half_car", Kind::HalfCar),
                    ("full_car", Kind::FullCar),
                    ("state_space", Kind::StateSpace),
                ],
            )
        });
    match kind {
        Some(Kind::QuarterCar) => {
            table.check_keys_with(cx, QUARTER_CAR_KEYS, MOVED);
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
            table.check_keys_with(cx, STATE_SPACE_KEYS, MOVED);
            state_space(cx, &table)
        }
        Some(kind @ (Kind::HalfCar | Kind::FullCar)) => vehicle(cx, &table, kind == Kind::FullCar),
        None => {
            let mut all = STATE_SPACE_KEYS.to_vec();
            all.extend_from_slice(&QUARTER_CAR_KEYS[1..6]);
            all.extend_from_slice(&FULL_CAR_KEYS[1..]);
            table.check_keys_with(cx, &all, MOVED);
            (None, None, None)
        }
    }
}

/// `kind = "half_car"` or `"full_car"`: the body, `[plant.front]` and `[plant.rear]`, each
/// parameter finite and positive at its key (the dampers and anti-roll bars may be 0), the
/// model built by `crate::vehicle` (synth/MATH.md, "Vehicle plants").
fn vehicle(cx: &mut Cx, table: &Table, full: bool) -> Parsed {
    use crate::vehicle::{Axle, FullCar, HalfCar};
    table.check_keys_with(cx, if full { FULL_CAR_KEYS } else { HALF_CAR_KEYS }, MOVED);
    let sprung_mass = param(cx, table, "sprung_mass", "kg, > 0", true);
    let pitch_inertia = param(
        cx,
        table,
        "pitch_inertia",
        "about the centre of gravity, kg·m², > 0",
        true,
    );
    let roll_inertia = full.then(|| {
        param(
            cx,
            table,
            "roll_inertia",
            "about the centre of gravity, kg·m², > 0",
            true,
        )
    });
    let cg_to_front = param(
        cx,
        table,
        "cg_to_front",
        "m from the centre of gravity, > 0: it lies between the axles",
        true,
    );
    let cg_to_rear = param(
        cx,
        table,
        "cg_to_rear",
        "m from the centre of gravity, > 0: it lies between the axles",
        true,
    );
    let tracks = full.then(|| {
        (
            param(
                cx,
                table,
                "front_track",
                "m between the front wheels, > 0",
                true,
            ),
            param(
                cx,
                table,
                "rear_track",
                "m between the rear wheels, > 0",
                true,
            ),
        )
    });
    let axle = |cx: &mut Cx, key: &str| -> Option<(Axle, f64)> {
        let t = table.require_sub(cx, key)?;
        let allowed = if full { AXLE_KEYS } else { &AXLE_KEYS[..4] };
        t.check_keys(cx, allowed);
        let spring = param(cx, &t, "spring", "suspension stiffness, N/m, > 0", true);
        let damper = param(cx, &t, "damper", "suspension damping, N·s/m, ≥ 0", false);
        let unsprung_mass = param(cx, &t, "unsprung_mass", "each wheel's, kg, > 0", true);
        let tire_stiffness = param(cx, &t, "tire_stiffness", "N/m, > 0", true);
        let anti_roll = match t.get("anti_roll") {
            Some(item) if full => item.non_negative(cx),
            _ => Some(0.0),
        };
        Some((
            Axle {
                spring: spring?,
                damper: damper?,
                unsprung_mass: unsprung_mass?,
                tire_stiffness: tire_stiffness?,
            },
            anti_roll?,
        ))
    };
    let (front, rear) = (axle(cx, "front"), axle(cx, "rear"));
    let model = (|| {
        let ((front, front_anti_roll), (rear, rear_anti_roll)) = (front?, rear?);
        let (sprung_mass, pitch_inertia) = (sprung_mass?, pitch_inertia?);
        let (cg_to_front, cg_to_rear) = (cg_to_front?, cg_to_rear?);
        Some(match (roll_inertia, tracks) {
            (Some(roll_inertia), Some((front_track, rear_track))) => {
                let car = FullCar {
                    sprung_mass,
                    pitch_inertia,
                    roll_inertia: roll_inertia?,
                    cg_to_front,
                    cg_to_rear,
                    front_track: front_track?,
                    rear_track: rear_track?,
                    front,
                    rear,
                    front_anti_roll,
                    rear_anti_roll,
                };
                (car.model(), PlantKind::FullCar(car))
            }
            _ => {
                let car = HalfCar {
                    sprung_mass,
                    pitch_inertia,
                    cg_to_front,
                    cg_to_rear,
                    front,
                    rear,
                };
                (car.model(), PlantKind::HalfCar(car))
            }
        })
    })();
    let (linear, kind) = match model {
        Some((Ok(linear), kind)) => (linear, kind),
        Some((Err(e), _)) => {
            // every parameter was checked above; the model's own check is the last line
            cx.error(
                table.span.clone(),
                &format!("plant.{}", e.key),
                e.to_string(),
            );
            return (None, None, None);
        }
        None => return (None, None, None),
    };
    let plant = crate::parameters::car_plant(kind, linear);
    let (outputs, inputs) = (plant.outputs.clone(), plant.input_names());
    (Some(plant), Some(outputs), Some(inputs))
}

/// A required number at `key` of `t`: `> 0` when `positive`, else `≥ 0`.
fn param(cx: &mut Cx, t: &Table, key: &str, what: &str, positive: bool) -> Option<f64> {
    let item = t.require(cx, key, &format!("a number ({what})"))?;
    if positive {
        item.positive(cx)
    } else {
        item.non_negative(cx)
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

//! `[simulation]`: plant step, road scenarios and the Table 1 sweep (§7).

use std::path::Path;

use super::cx::Cx;
use super::names::{WeightSet, check_identifier};
use super::road_csv;
use super::sweep;
use super::value::{Item, Rule, Table, num};
use crate::model::{PaperTable, Road, Scenario, ScenarioOptions, Setpoint, Signal, Simulation};

pub(crate) use super::sweep::Declared;

/// Longest accepted simulation, in plant steps.
const MAX_PLANT_STEPS: f64 = 1e8;
/// Tolerance on the integer ratio `period / plant_step`.
const RATIO_TOLERANCE: f64 = 1e-9;
/// Most realizations of one random road.
const MAX_SEEDS: u64 = 1000;

/// What `[simulation]` needs from the rest of the spec.
pub(crate) struct Context<'a> {
    /// Controller sampling period T, when valid.
    pub period: Option<f64>,
    /// The cost's weights, when the cost and the plant are valid.
    pub weights: Option<WeightSet<'a>>,
    /// Which MPC controllers the spec declares (`[controllers.mpc]`, `[controllers.tsfo_mpc]`).
    pub declared: Declared,
    /// Directory relative CSV road paths are resolved against.
    pub base_dir: Option<&'a Path>,
    /// Number of plant states, when the plant is valid (for `x0`).
    pub n_states: Option<usize>,
    /// Whether the plant is a quarter car, when its kind is valid (for `compare`).
    pub quarter_car: Option<bool>,
    /// Whether the plant is a half or full car, when its kind is valid: its disturbances are
    /// the road under each wheel, driven by a road per track.
    pub vehicle: Option<Vehicle>,
    /// The plant, when valid (for the parameters a variation overrides).
    pub plant: Option<&'a crate::model::Plant>,
    /// The outputs that follow a reference (`[mpc.cost] reference`), by name, when the cost
    /// is valid: a scenario's `setpoint` gives one signal per entry.
    pub references: Option<Vec<String>>,
}

/// Which car, if any, the scenarios drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Vehicle {
    /// Not a car (its scenarios keep their syntax).
    None,
    /// A half car: one track.
    HalfCar,
    /// A full car: a left and a right track.
    FullCar,
}

impl Vehicle {
    /// Whether this is a car.
    pub fn is_car(self) -> bool {
        self != Vehicle::None
    }

    /// Its number of tracks.
    pub fn tracks(self) -> usize {
        match self {
            Vehicle::FullCar => 2,
            _ => 1,
        }
    }
}

/// Reads `[simulation]`.
pub(crate) fn parse(cx: &mut Cx, root: &Table, ctx: &Context) -> Option<Simulation> {
    let table = root.require_sub(cx, "simulation")?;
    table.check_keys(cx, &["plant_step", "scenario", "sweep", "variation"]);
    let plant_step = table
        .require(cx, "plant_step", "the plant integration step in s (> 0)")
        .and_then(|item| plant_step(cx, &item, ctx.period));
    let names = table
        .get("scenario")
        .map_or_else(Vec::new, |item| scenario_names(&item));
    let scenarios = table
        .require(
            cx,
            "scenario",
            "one or more `[[simulation.scenario]]` entries",
        )
        .and_then(|item| scenarios(cx, &item, plant_step, ctx));
    let sweep = match table.sub(cx, "sweep") {
        Some(t) => sweep::parse(cx, &t, &names, ctx.declared, ctx.weights).map(Some),
        None if table.get("sweep").is_some() => None,
        None => Some(None),
    };
    let variations = match table.get("variation") {
        None => Some(Vec::new()),
        Some(item) => {
            let vctx = super::variation::Context {
                plant: ctx.plant,
                scenarios: scenarios.as_deref(),
            };
            super::variation::parse(cx, &item, &vctx)
        }
    };
    Some(Simulation {
        plant_step: plant_step?,
        scenarios: scenarios?,
        sweep: sweep?,
        variations: variations?,
    })
}

/// The scenario names as written (valid or not), for the sweep's reference.
fn scenario_names(item: &Item) -> Vec<String> {
    let Some(elements) = item.v.get_ref().as_array() else {
        return Vec::new();
    };
    elements
        .iter()
        .filter_map(|e| e.get_ref().get("name")?.get_ref().as_str())
        .map(str::to_string)
        .collect()
}

/// `plant_step > 0` dividing the sampling period into an integer number of steps.
fn plant_step(cx: &mut Cx, item: &Item, period: Option<f64>) -> Option<f64> {
    let h = item.positive(cx)?;
    let Some(t) = period else {
        return Some(h);
    };
    let ratio = t / h;
    if ratio.round() >= 1.0 && (ratio - ratio.round()).abs() <= RATIO_TOLERANCE {
        return Some(h);
    }
    let d = cx
        .at(
            item.span(),
            &item.key,
            format!("plant_step = {h} s does not divide the sampling period {t} s (ratio {ratio})"),
        )
        .expected(format!(
            "{t} s divided by a whole number, e.g. {}",
            t / 10.0
        ))
        .hint("the plant is integrated a whole number of steps per controller sample");
    cx.emit(d);
    None
}

/// `[[simulation.scenario]]`: unique names, at least one.
fn scenarios(
    cx: &mut Cx,
    item: &Item,
    plant_step: Option<f64>,
    ctx: &Context,
) -> Option<Vec<Scenario>> {
    let elements = item.array(cx)?;
    if elements.is_empty() {
        cx.error(
            item.span(),
            &item.key,
            "the simulation needs at least one scenario",
        );
        return None;
    }
    let mut out: Vec<Scenario> = Vec::new();
    let mut ok = true;
    for element in &elements {
        let Some(table) = element.table(cx) else {
            ok = false;
            continue;
        };
        match scenario(cx, &table, plant_step, ctx) {
            Some(s) if out.iter().any(|o| o.name == s.name) => {
                if let Some(name) = table.get("name") {
                    cx.error(
                        name.span(),
                        &name.key,
                        format!("two scenarios are named `{}`", s.name),
                    );
                }
                ok = false;
            }
            Some(s) => out.push(s),
            None => ok = false,
        }
    }
    ok.then_some(out)
}

/// Road kinds and the keys each allows besides the common ones.
pub(crate) const BUMP_KEYS: &[&str] = &["height", "length", "speed_kmh", "start"];
pub(crate) const RANDOM_KEYS: &[&str] = &[
    "gq",
    "n0",
    "n00",
    "speed_kmh",
    "noise_step",
    "noise_power",
    "seed",
    "seeds",
];
pub(crate) const CSV_KEYS: &[&str] = &["file"];
/// Disturbance-signal kinds and their keys.
const NONE_KEYS: &[&str] = &[];
const STEP_KEYS: &[&str] = &["amplitude", "start"];
const PULSE_KEYS: &[&str] = &["amplitude", "start", "width"];
/// Keys of every scenario (plus `road` or `disturbance`).
pub(crate) const COMMON_KEYS: &[&str] = &["name", "duration", "x0", "compare", "setpoint"];

/// What drives a scenario: `road = …` or `disturbance = …`.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Kind {
    Bump,
    Random,
    RoadCsv,
    NoSignal,
    Step,
    Pulse,
    SignalCsv,
}

impl Kind {
    fn keys(self) -> &'static [&'static str] {
        match self {
            Kind::Bump => BUMP_KEYS,
            Kind::Random => RANDOM_KEYS,
            Kind::RoadCsv | Kind::SignalCsv => CSV_KEYS,
            Kind::NoSignal => NONE_KEYS,
            Kind::Step => STEP_KEYS,
            Kind::Pulse => PULSE_KEYS,
        }
    }
}

/// The `road` or `disturbance` key of a scenario, parsed.
fn kind(cx: &mut Cx, table: &Table) -> Option<(Kind, &'static str)> {
    match (table.get("road"), table.get("disturbance")) {
        (Some(_), Some(d)) => {
            let e = cx
                .at(
                    d.span(),
                    &d.key,
                    "a scenario has either `road` or `disturbance`, not both",
                )
                .hint("`road` drives a quarter car (or a plant whose disturbance is a road velocity); `disturbance` gives w(t) itself");
            cx.emit(e);
            None
        }
        (Some(item), None) => item
            .choice(
                cx,
                &[
                    ("bump", Kind::Bump),
                    ("random", Kind::Random),
                    ("csv", Kind::RoadCsv),
                ],
            )
            .map(|k| (k, "road")),
        (None, Some(item)) => item
            .choice(
                cx,
                &[
                    ("none", Kind::NoSignal),
                    ("step", Kind::Step),
                    ("pulse", Kind::Pulse),
                    ("csv", Kind::SignalCsv),
                ],
            )
            .map(|k| (k, "disturbance")),
        (None, None) => {
            table.require(
                cx,
                "road",
                "`road = \"bump\" | \"random\" | \"csv\"`, or `disturbance = \"none\" | \"step\" | \"pulse\" | \"csv\"`",
            );
            None
        }
    }
}

/// One scenario: name, duration, road or disturbance, initial state, seeds, comparison.
fn scenario(
    cx: &mut Cx,
    table: &Table,
    plant_step: Option<f64>,
    ctx: &Context,
) -> Option<Scenario> {
    let name = table
        .require(cx, "name", "a snake_case name (used for files and tables)")
        .and_then(|item| {
            let s = item.str(cx)?;
            check_identifier(cx, s, item.span(), &item.key).then(|| s.to_string())
        });
    let duration = table
        .require(cx, "duration", "the simulated time in s (> 0)")
        .and_then(|item| duration(cx, &item, plant_step));
    let vehicle = ctx.vehicle.unwrap_or(Vehicle::None);
    if vehicle.is_car() && (table.get("left").is_some() || table.get("right").is_some()) {
        return super::car_road::per_track(cx, table, vehicle, name, duration, ctx);
    }
    let kind = kind(cx, table);
    if let Some((kind, driver)) = kind {
        let mut allowed: Vec<&str> = COMMON_KEYS.to_vec();
        allowed.push(driver);
        allowed.extend_from_slice(kind.keys());
        if vehicle.is_car() {
            allowed.extend_from_slice(super::car_road::extra_keys(kind, vehicle));
        }
        table.check_keys(cx, &allowed);
    }
    let x0 = x0(cx, table, ctx.n_states, kind.map(|k| k.0));
    let (kind, driver) = kind?;
    if vehicle.is_car()
        && !matches!(
            kind,
            Kind::NoSignal | Kind::Bump | Kind::Random | Kind::RoadCsv
        )
    {
        let item = table.get(driver)?;
        let d = cx
            .at(
                item.span(),
                &item.key,
                "a half or full car is driven by the road under its wheels, not by a disturbance signal",
            )
            .expected("`road = \"bump\" | \"random\" | \"csv\"` (both tracks alike), `left` and `right` road tables, or `disturbance = \"none\"` with `x0`")
            .hint("the car's disturbances are the road heights under its wheels: give the road, and each wheel meets it in turn");
        cx.emit(d);
        return None;
    }
    let road = match kind {
        Kind::Bump => bump(cx, table),
        Kind::Random => random(cx, table, duration),
        Kind::RoadCsv => road_csv::parse(cx, table, ctx.base_dir),
        Kind::NoSignal => Some(Road::Signal(Signal::None)),
        Kind::Step => step(cx, table),
        Kind::Pulse => pulse(cx, table),
        Kind::SignalCsv => road_csv::parse_samples(cx, table, ctx.base_dir, &road_csv::SIGNAL)
            .map(|(path, samples)| Road::Signal(Signal::Csv { path, samples })),
    };
    let road = if vehicle.is_car() && kind != Kind::NoSignal {
        super::car_road::both_tracks(cx, table, vehicle, road)
    } else {
        road
    };
    let mut road = road;
    let seeds = match &road {
        Some(Road::Random { seed, .. }) => seeds(cx, table, *seed),
        Some(Road::Car(car)) if car.is_random() => seeds(cx, table, car.seed),
        _ => Some(Vec::new()),
    };
    // a list of seeds names the first realization's seed too
    if let (Some(road), Some([first, ..])) = (&mut road, seeds.as_deref()) {
        *road = road.with_seed(*first);
    }
    let compare = compare(cx, table, kind, ctx.quarter_car);
    let setpoints = setpoints(cx, table, ctx);
    Some(Scenario {
        name: name?,
        duration: duration?,
        road: road?,
        options: ScenarioOptions {
            x0: x0?,
            seeds: seeds?,
            compare: compare?,
            setpoints: setpoints?,
        },
    })
}

/// Set-point kinds and their keys.
const SETPOINT_STEP_KEYS: &[&str] = &["kind", "time", "value", "initial"];
const SETPOINT_RAMP_KEYS: &[&str] = &["kind", "start", "end", "value", "initial"];
const SETPOINT_CSV_KEYS: &[&str] = &["kind", "file"];

/// `setpoint = [...]`: one reference signal per referenced output (`[mpc.cost] reference`),
/// in its order — a number (constant), `{ kind = "step", time, value, initial = 0 }`,
/// `{ kind = "ramp", start, end, value, initial = 0 }` or `{ kind = "csv", file }` (columns
/// `time, r`). Refused where no output follows a reference. Default: every reference 0.
pub(crate) fn setpoints(cx: &mut Cx, table: &Table, ctx: &Context) -> Option<Vec<Setpoint>> {
    let Some(item) = table.get("setpoint") else {
        return Some(Vec::new());
    };
    let elements = item.array(cx)?;
    let mut out = Vec::new();
    let mut ok = true;
    for element in &elements {
        match setpoint(cx, element, ctx.base_dir) {
            Some(s) => out.push(s),
            None => ok = false,
        }
    }
    let Some(references) = &ctx.references else {
        return None;
    };
    if ok && out.len() != references.len() {
        let (message, hint) = if references.is_empty() {
            (
                "a set-point, but no output follows a reference".to_string(),
                "name the outputs that follow a reference in `[mpc.cost] reference = [...]`, or drop `setpoint`".to_string(),
            )
        } else {
            (
                format!(
                    "{} set-point{} for {} referenced output{} ({})",
                    out.len(),
                    if out.len() == 1 { "" } else { "s" },
                    references.len(),
                    if references.len() == 1 { "" } else { "s" },
                    references.join(", ")
                ),
                "one signal per entry of `[mpc.cost] reference`, in its order".to_string(),
            )
        };
        let d = cx
            .at(item.span(), &item.key, message)
            .expected(format!(
                "{} entries: a number, or a table with `kind = \"step\" | \"ramp\" | \"csv\"`",
                references.len()
            ))
            .hint(hint);
        cx.emit(d);
        return None;
    }
    ok.then_some(out)
}

/// One set-point signal.
fn setpoint(cx: &mut Cx, item: &Item, base_dir: Option<&Path>) -> Option<Setpoint> {
    if item.value().as_table().is_none() {
        return item.f64(cx).map(Setpoint::Constant);
    }
    let table = item.table(cx)?;
    let kind = table
        .require(cx, "kind", "`\"step\"`, `\"ramp\"` or `\"csv\"`")
        .and_then(|k| k.choice(cx, &[("step", 0u8), ("ramp", 1), ("csv", 2)]))?;
    table.check_keys(
        cx,
        match kind {
            0 => SETPOINT_STEP_KEYS,
            1 => SETPOINT_RAMP_KEYS,
            _ => SETPOINT_CSV_KEYS,
        },
    );
    let number = |cx: &mut Cx, key: &str, what: &str| {
        table
            .require(cx, key, what)
            .and_then(|i| i.f64_where(cx, Rule::Any))
    };
    let initial = match table.get("initial") {
        None => Some(0.0),
        Some(i) => i.f64(cx),
    };
    match kind {
        0 => {
            let time = table
                .require(cx, "time", "the step time in s (≥ 0)")
                .and_then(|i| i.f64_where(cx, Rule::NonNegative));
            let value = number(cx, "value", "the value after the step");
            Some(Setpoint::Step {
                time: time?,
                value: value?,
                initial: initial?,
            })
        }
        1 => {
            let start = table
                .require(cx, "start", "the start of the ramp in s (≥ 0)")
                .and_then(|i| i.f64_where(cx, Rule::NonNegative));
            let end = table
                .require(cx, "end", "the end of the ramp in s (after `start`)")
                .and_then(|i| i.f64_where(cx, Rule::NonNegative));
            let value = number(cx, "value", "the value at the end of the ramp");
            if let (Some(s), Some(e)) = (start, end)
                && e <= s
            {
                let at = table.get("end")?;
                let d = cx
                    .at(
                        at.span(),
                        &at.key,
                        format!("the ramp ends at {e} s, not after its start {s} s"),
                    )
                    .expected(format!("a time after {s} s"));
                cx.emit(d);
                return None;
            }
            Some(Setpoint::Ramp {
                start: start?,
                end: end?,
                value: value?,
                initial: initial?,
            })
        }
        _ => road_csv::parse_samples(cx, &table, base_dir, &road_csv::SETPOINT)
            .map(|(path, samples)| Setpoint::Csv { path, samples }),
    }
}

/// `x0`: the initial state, one finite number per state (default zero); required
/// for `disturbance = "none"`, which is nothing but an initial-state response.
pub(crate) fn x0(
    cx: &mut Cx,
    table: &Table,
    n: Option<usize>,
    kind: Option<Kind>,
) -> Option<Vec<f64>> {
    let Some(item) = table.get("x0") else {
        if kind == Some(Kind::NoSignal) {
            table.require(
                cx,
                "x0",
                "the initial state (one number per state): `disturbance = \"none\"` is an initial-state response",
            );
            return None;
        }
        return Some(Vec::new());
    };
    item.f64_vec(cx, super::value::Rule::Any, n, "one per state")
}

/// `seeds`: how many realizations of the random road (`seeds = 10`: `seed`,
/// `seed + 1`, …) or which (`seeds = [3, 7, 11]`, distinct); default `[seed]`.
pub(crate) fn seeds(cx: &mut Cx, table: &Table, seed: u64) -> Option<Vec<u64>> {
    let Some(item) = table.get("seeds") else {
        return Some(vec![seed]);
    };
    if item.value().as_array().is_some() {
        if let Some(s) = table.get("seed") {
            let d = cx
                .at(s.span(), &s.key, "`seed` and a list of `seeds` are both given")
                .hint("the first entry of `seeds` is the seed of the single-run tables and the sweep: drop `seed`");
            cx.emit(d);
            return None;
        }
        let mut out: Vec<u64> = Vec::new();
        let mut ok = true;
        for element in item.array(cx)? {
            match element.integer(cx, 0, u64::MAX) {
                Some(v) if out.contains(&v) => {
                    cx.error(
                        element.span(),
                        &element.key,
                        format!("seed {v} is listed twice"),
                    );
                    ok = false;
                }
                Some(v) => out.push(v),
                None => ok = false,
            }
        }
        if ok && out.is_empty() {
            cx.error(item.span(), &item.key, "`seeds` is empty");
            return None;
        }
        if ok && out.len() as u64 > MAX_SEEDS {
            cx.error(
                item.span(),
                &item.key,
                format!("more than {MAX_SEEDS} seeds"),
            );
            return None;
        }
        return ok.then_some(out);
    }
    let count = item.integer(cx, 1, MAX_SEEDS)?;
    (0..count)
        .map(|i| seed.checked_add(i))
        .collect::<Option<Vec<u64>>>()
        .or_else(|| {
            cx.error(
                item.span(),
                &item.key,
                format!("seed {seed} + {count} overflows u64"),
            );
            None
        })
}

/// `compare = "liu2024.table8" | "liu2024.table9"`: the paper's values beside a
/// quarter car's on a random road (Table 8) or a bump (Table 9).
pub(crate) fn compare(
    cx: &mut Cx,
    table: &Table,
    kind: Kind,
    quarter_car: Option<bool>,
) -> Option<Option<PaperTable>> {
    let Some(item) = table.get("compare") else {
        return Some(None);
    };
    let paper = item.choice(
        cx,
        &[
            (PaperTable::Liu2024Table8.key(), PaperTable::Liu2024Table8),
            (PaperTable::Liu2024Table9.key(), PaperTable::Liu2024Table9),
        ],
    )?;
    let fits = match paper {
        PaperTable::Liu2024Table8 => kind == Kind::Random,
        PaperTable::Liu2024Table9 => kind == Kind::Bump,
    };
    let road = match paper {
        PaperTable::Liu2024Table8 => "random",
        PaperTable::Liu2024Table9 => "bump",
    };
    if quarter_car == Some(false) || !fits {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!(
                    "`{}` compares with the paper's quarter car on its {road} road",
                    paper.key()
                ),
            )
            .expected(format!("a `road = \"{road}\"` scenario of a `kind = \"quarter_car\"` plant"))
            .hint("the paper's numbers mean nothing beside another kind of plant or road: drop `compare`");
        cx.emit(d);
        return None;
    }
    Some(Some(paper))
}

/// `disturbance = "step"`: `amplitude` from `start` (default 0 s) on.
fn step(cx: &mut Cx, table: &Table) -> Option<Road> {
    let amplitude = amplitude(cx, table);
    let start = table.get("start").map_or(Some(0.0), |i| i.non_negative(cx));
    Some(Road::Signal(Signal::Step {
        amplitude: amplitude?,
        start: start?,
    }))
}

/// `disturbance = "pulse"`: `amplitude` over `[start, start + width)`.
fn pulse(cx: &mut Cx, table: &Table) -> Option<Road> {
    let amplitude = amplitude(cx, table);
    let start = table.get("start").map_or(Some(0.0), |i| i.non_negative(cx));
    let width = positive(cx, table, "width", "the pulse width in s");
    Some(Road::Signal(Signal::Pulse {
        amplitude: amplitude?,
        start: start?,
        width: width?,
    }))
}

/// A finite `amplitude`, in the plant's disturbance unit.
fn amplitude(cx: &mut Cx, table: &Table) -> Option<f64> {
    table
        .require(
            cx,
            "amplitude",
            "the disturbance value, in the plant's `disturbance_unit`",
        )
        .and_then(|item| item.f64(cx))
}

/// `duration > 0`, and not absurdly many plant steps.
pub(crate) fn duration(cx: &mut Cx, item: &Item, plant_step: Option<f64>) -> Option<f64> {
    let d = item.positive(cx)?;
    if let Some(h) = plant_step
        && d / h > MAX_PLANT_STEPS
    {
        cx.error(
            item.span(),
            &item.key,
            format!("duration {d} s is more than {MAX_PLANT_STEPS:e} plant steps of {h} s"),
        );
        return None;
    }
    Some(d)
}

/// A positive number under `key`, with a unit for the message.
pub(crate) fn positive(cx: &mut Cx, table: &Table, key: &str, what: &str) -> Option<f64> {
    table
        .require(cx, key, &format!("{what} (> 0)"))
        .and_then(|item| item.positive(cx))
}

/// Converts a speed in km/h (the spec's unit) to m/s (the model's).
pub(crate) fn speed(cx: &mut Cx, table: &Table) -> Option<f64> {
    positive(cx, table, "speed_kmh", "the vehicle speed in km/h").map(|v| v / 3.6)
}

/// The (1 − cos) bump of §7.
fn bump(cx: &mut Cx, table: &Table) -> Option<Road> {
    let shape = bump_shape(cx, table);
    let speed = speed(cx, table);
    let (height, length, start) = shape?;
    Some(Road::Bump {
        height,
        length,
        speed: speed?,
        start,
    })
}

/// The bump's `height`, `length` and `start` (default 0 s).
pub(crate) fn bump_shape(cx: &mut Cx, table: &Table) -> Option<(f64, f64, f64)> {
    let height = positive(cx, table, "height", "the bump height H in m");
    let length = positive(cx, table, "length", "the bump length L in m");
    let start = table.get("start").map_or(Some(0.0), |i| i.non_negative(cx));
    Some((height?, length?, start?))
}

/// The filtered-white-noise random road of §7. Its white noise is drawn once per
/// `noise_step`, so a run of `duration` draws `duration / noise_step` samples: at most
/// [`MAX_PLANT_STEPS`], as for the plant steps; and the samples' standard deviation
/// `√(noise_power / noise_step)` must be finite.
fn random(cx: &mut Cx, table: &Table, duration: Option<f64>) -> Option<Road> {
    let filter = random_filter(cx, table, duration);
    let speed = speed(cx, table);
    let seed = table
        .get("seed")
        .map_or(Some(0), |i| i.integer(cx, 0, u64::MAX));
    let RandomFilter {
        gq,
        n0,
        n00,
        noise_step,
        noise_power,
    } = filter?;
    Some(Road::Random {
        gq,
        n0,
        n00,
        speed: speed?,
        noise_step,
        noise_power,
        seed: seed?,
    })
}

/// The random road's filter and noise (everything but its speed and seed).
pub(crate) struct RandomFilter {
    pub gq: f64,
    pub n0: f64,
    pub n00: f64,
    pub noise_step: f64,
    pub noise_power: f64,
}

/// [`RandomFilter`] of `table`, each key checked as for [`random`].
pub(crate) fn random_filter(
    cx: &mut Cx,
    table: &Table,
    duration: Option<f64>,
) -> Option<RandomFilter> {
    let gq = positive(cx, table, "gq", "the roughness coefficient Gq(n0) in m³");
    let n0 = positive(cx, table, "n0", "the reference spatial frequency in 1/m");
    let n00 = positive(
        cx,
        table,
        "n00",
        "the lower cut-off spatial frequency in 1/m",
    );
    let noise_step = positive(cx, table, "noise_step", "the white-noise sample time in s");
    let noise_power = positive(cx, table, "noise_power", "the white-noise power");
    if let (Some(d), Some(step), Some(item)) = (duration, noise_step, table.get("noise_step"))
        && d / step > MAX_PLANT_STEPS
    {
        let e = cx
            .at(
                item.span(),
                &item.key,
                format!(
                    "noise_step = {} s draws more than {MAX_PLANT_STEPS:e} noise samples over the {} s scenario",
                    num(step),
                    num(d)
                ),
            )
            .expected(format!("noise_step ≥ duration / {MAX_PLANT_STEPS:e} = {:e} s", d / MAX_PLANT_STEPS));
        cx.emit(e);
        return None;
    }
    if let (Some(step), Some(power), Some(item)) =
        (noise_step, noise_power, table.get("noise_power"))
        && !(power / step).is_finite()
    {
        let e = cx
            .at(
                item.span(),
                &item.key,
                format!(
                    "noise_power = {} over noise_step = {} s: the noise variance noise_power / noise_step overflows",
                    num(power),
                    num(step)
                ),
            )
            .expected(format!("noise_power ≤ {:e} (noise_step · the largest f64)", step * f64::MAX));
        cx.emit(e);
        return None;
    }
    Some(RandomFilter {
        gq: gq?,
        n0: n0?,
        n00: n00?,
        noise_step: noise_step?,
        noise_power: noise_power?,
    })
}

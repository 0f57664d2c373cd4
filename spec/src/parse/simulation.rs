//! `[simulation]`: plant step, road scenarios and the Table 1 sweep (§7).

use std::path::Path;

use super::cx::Cx;
use super::names::check_identifier;
use super::road_csv;
use super::sweep;
use super::value::{Item, Table};
use crate::model::{Road, Scenario, Simulation};

pub(crate) use super::sweep::Declared;

/// Longest accepted simulation, in plant steps.
const MAX_PLANT_STEPS: f64 = 1e8;
/// Tolerance on the integer ratio `period / plant_step`.
const RATIO_TOLERANCE: f64 = 1e-9;

/// What `[simulation]` needs from the rest of the spec.
pub(crate) struct Context<'a> {
    /// Controller sampling period T, when valid.
    pub period: Option<f64>,
    /// Number of cost outputs N, when the cost is valid.
    pub n_cost: Option<usize>,
    /// Which MPC controllers the spec declares (`[controllers.mpc]`, `[controllers.tsfo_mpc]`).
    pub declared: Declared,
    /// Directory relative CSV road paths are resolved against.
    pub base_dir: Option<&'a Path>,
}

/// Reads `[simulation]`.
pub(crate) fn parse(cx: &mut Cx, root: &Table, ctx: &Context) -> Option<Simulation> {
    let table = root.require_sub(cx, "simulation")?;
    table.check_keys(cx, &["plant_step", "scenario", "sweep"]);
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
        .and_then(|item| scenarios(cx, &item, plant_step, ctx.base_dir));
    let sweep = match table.sub(cx, "sweep") {
        Some(t) => sweep::parse(cx, &t, &names, ctx.declared, ctx.n_cost).map(Some),
        None if table.get("sweep").is_some() => None,
        None => Some(None),
    };
    Some(Simulation {
        plant_step: plant_step?,
        scenarios: scenarios?,
        sweep: sweep?,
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
    base_dir: Option<&Path>,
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
        match scenario(cx, &table, plant_step, base_dir) {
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

/// Road kinds and the keys each allows besides `name`, `duration`, `road`.
const BUMP_KEYS: &[&str] = &["height", "length", "speed_kmh", "start"];
const RANDOM_KEYS: &[&str] = &[
    "gq",
    "n0",
    "n00",
    "speed_kmh",
    "noise_step",
    "noise_power",
    "seed",
];
const CSV_KEYS: &[&str] = &["file"];
const COMMON_KEYS: &[&str] = &["name", "duration", "road"];

#[derive(Clone, Copy)]
enum RoadKind {
    Bump,
    Random,
    Csv,
}

/// One scenario: name, duration, road.
fn scenario(
    cx: &mut Cx,
    table: &Table,
    plant_step: Option<f64>,
    base_dir: Option<&Path>,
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
    let kind = table
        .require(cx, "road", "`\"bump\"`, `\"random\"` or `\"csv\"`")
        .and_then(|item| {
            item.choice(
                cx,
                &[
                    ("bump", RoadKind::Bump),
                    ("random", RoadKind::Random),
                    ("csv", RoadKind::Csv),
                ],
            )
        });
    let specific: &[&str] = match kind {
        Some(RoadKind::Bump) => BUMP_KEYS,
        Some(RoadKind::Random) => RANDOM_KEYS,
        Some(RoadKind::Csv) => CSV_KEYS,
        None => &[],
    };
    let allowed: Vec<&str> = COMMON_KEYS.iter().chain(specific).copied().collect();
    if kind.is_some() {
        table.check_keys(cx, &allowed);
    }
    let road = match kind? {
        RoadKind::Bump => bump(cx, table),
        RoadKind::Random => random(cx, table),
        RoadKind::Csv => road_csv::parse(cx, table, base_dir),
    };
    Some(Scenario {
        name: name?,
        duration: duration?,
        road: road?,
    })
}

/// `duration > 0`, and not absurdly many plant steps.
fn duration(cx: &mut Cx, item: &Item, plant_step: Option<f64>) -> Option<f64> {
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
fn positive(cx: &mut Cx, table: &Table, key: &str, what: &str) -> Option<f64> {
    table
        .require(cx, key, &format!("{what} (> 0)"))
        .and_then(|item| item.positive(cx))
}

/// Converts a speed in km/h (the spec's unit) to m/s (the model's).
fn speed(cx: &mut Cx, table: &Table) -> Option<f64> {
    positive(cx, table, "speed_kmh", "the vehicle speed in km/h").map(|v| v / 3.6)
}

/// The (1 − cos) bump of §7.
fn bump(cx: &mut Cx, table: &Table) -> Option<Road> {
    let height = positive(cx, table, "height", "the bump height H in m");
    let length = positive(cx, table, "length", "the bump length L in m");
    let speed = speed(cx, table);
    let start = table.get("start").map_or(Some(0.0), |i| i.non_negative(cx));
    Some(Road::Bump {
        height: height?,
        length: length?,
        speed: speed?,
        start: start?,
    })
}

/// The filtered-white-noise random road of §7.
fn random(cx: &mut Cx, table: &Table) -> Option<Road> {
    let gq = positive(cx, table, "gq", "the roughness coefficient Gq(n0) in m³");
    let n0 = positive(cx, table, "n0", "the reference spatial frequency in 1/m");
    let n00 = positive(
        cx,
        table,
        "n00",
        "the lower cut-off spatial frequency in 1/m",
    );
    let speed = speed(cx, table);
    let noise_step = positive(cx, table, "noise_step", "the white-noise sample time in s");
    let noise_power = positive(cx, table, "noise_power", "the white-noise power");
    let seed = table
        .get("seed")
        .map_or(Some(0), |i| i.integer(cx, 0, u64::MAX));
    Some(Road::Random {
        gq: gq?,
        n0: n0?,
        n00: n00?,
        speed: speed?,
        noise_step: noise_step?,
        noise_power: noise_power?,
        seed: seed?,
    })
}

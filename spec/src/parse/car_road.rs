//! The roads of a half or full car (synth/MATH.md §7, "Two tracks, one per wheel"): one road
//! for every track at once, written as a quarter car's (`road = "bump" | "random" | "csv"` and
//! its keys, `speed_kmh` the car's speed), or one road table per track (`left`, `right`: a
//! full car's tracks may differ), the car's `speed_kmh` at the scenario.
//!
//! ```toml
//! [[simulation.scenario]]
//! name = "one_sided"
//! duration = 3.0
//! speed_kmh = 30.0
//! left = { road = "bump", height = 0.05, length = 0.8, start = 0.2 }
//! right = { road = "flat" }
//! ```

use super::cx::Cx;
use super::road_csv;
use super::simulation::{
    COMMON_KEYS, Context, Kind, Vehicle, bump_shape, compare, random_filter, seeds, speed, x0,
};
use super::value::{Item, Table};
use crate::model::{CarRoad, Road, Scenario, ScenarioOptions, TrackRoad};

/// The keys a car's scenario takes besides a quarter car's of the same road kind: the
/// correlation of a full car's two random tracks, a CSV road's speed (the rear wheels meet
/// the profile a wheelbase later, at that speed).
pub(crate) fn extra_keys(kind: Kind, vehicle: Vehicle) -> &'static [&'static str] {
    match kind {
        Kind::Random if vehicle == Vehicle::FullCar => &["correlation"],
        Kind::RoadCsv => &["speed_kmh"],
        _ => &[],
    }
}

/// A quarter car's road (already read) as a car's road on every track alike.
pub(crate) fn both_tracks(
    cx: &mut Cx,
    table: &Table,
    vehicle: Vehicle,
    road: Option<Road>,
) -> Option<Road> {
    let n = vehicle.tracks();
    let csv_speed = match table.get("road").map(|i| i.value().as_str()) {
        Some(Some("csv")) => Some(speed(cx, table)),
        _ => None,
    };
    let correlation = match table.get("correlation") {
        None => Some(0.0),
        Some(item) => correlation(cx, &item),
    };
    let car = match road? {
        Road::Bump {
            height,
            length,
            speed,
            start,
        } => CarRoad {
            speed,
            tracks: vec![
                TrackRoad::Bump {
                    height,
                    length,
                    start
                };
                n
            ],
            correlation: 0.0,
            seed: 0,
        },
        Road::Random {
            gq,
            n0,
            n00,
            speed,
            noise_step,
            noise_power,
            seed,
        } => CarRoad {
            speed,
            tracks: vec![
                TrackRoad::Random {
                    gq,
                    n0,
                    n00,
                    noise_step,
                    noise_power
                };
                n
            ],
            correlation: correlation?,
            seed,
        },
        Road::Csv { path, samples } => CarRoad {
            speed: csv_speed.flatten()?,
            tracks: vec![TrackRoad::Csv { path, samples }; n],
            correlation: 0.0,
            seed: 0,
        },
        Road::Signal(_) | Road::Car(_) => return None,
    };
    Some(Road::Car(car))
}

/// `correlation`: a number in [0, 1].
fn correlation(cx: &mut Cx, item: &Item) -> Option<f64> {
    let rho = item.f64(cx)?;
    if (0.0..=1.0).contains(&rho) {
        return Some(rho);
    }
    let d = cx
        .at(
            item.span(),
            &item.key,
            format!("correlation {rho} of the two tracks is outside [0, 1]"),
        )
        .expected("a number in [0, 1]: 0 independent tracks, 1 the same track twice")
        .hint("the right track is ρ·left + √(1 − ρ²)·(an independent realization)");
    cx.emit(d);
    None
}

/// The track tables of a scenario: `left` and `right` for a full car.
const TRACKS: [&str; 2] = ["left", "right"];

/// A scenario written with a road table per track (`left`, `right`).
pub(crate) fn per_track(
    cx: &mut Cx,
    table: &Table,
    vehicle: Vehicle,
    name: Option<String>,
    duration: Option<f64>,
    ctx: &Context,
) -> Option<Scenario> {
    let mut allowed: Vec<&str> = COMMON_KEYS.to_vec();
    // `road` and `disturbance` are refused below, with why
    allowed.extend_from_slice(&[
        "speed_kmh",
        "left",
        "right",
        "seed",
        "seeds",
        "road",
        "disturbance",
    ]);
    table.check_keys(cx, &allowed);
    let x0 = x0(cx, table, ctx.n_states, Some(Kind::Bump));
    if let Some(road) = table.get("road").or_else(|| table.get("disturbance")) {
        let d = cx
            .at(
                road.span(),
                &road.key,
                format!(
                    "`{}` beside road tables per track: the scenario gives the road once for every track, or one table per track, not both",
                    road.short_key()
                ),
            )
            .expected("either `road = …` with its keys (every track alike), or `left = { road = … }` and `right = { road = … }`")
            .hint("drop one of them");
        cx.emit(d);
        return None;
    }
    if vehicle == Vehicle::HalfCar {
        let item = table.get("left").or_else(|| table.get("right"))?;
        let d = cx
            .at(
                item.span(),
                &item.key,
                "a half car runs on one track: it has no left and right roads",
            )
            .expected("the road at the scenario itself: `road = \"bump\" | \"random\" | \"csv\"` with its keys")
            .hint("the front wheel meets the road first, the rear one a wheelbase later");
        cx.emit(d);
        return None;
    }
    let speed = speed(cx, table);
    let mut tracks = Vec::new();
    for key in TRACKS {
        let track = table
            .require(
                cx,
                key,
                "a road table for this track, e.g. `{ road = \"bump\", height = 0.05, length = 0.8 }` or `{ road = \"flat\" }`",
            )
            .and_then(|item| track(cx, &item, duration, ctx));
        tracks.push(track);
    }
    let tracks: Option<Vec<TrackRoad>> = tracks.into_iter().collect();
    let random = tracks
        .as_ref()
        .is_some_and(|t| t.iter().any(|t| matches!(t, TrackRoad::Random { .. })));
    let seed = table
        .get("seed")
        .map_or(Some(0), |i| i.integer(cx, 0, u64::MAX));
    let seeds = if random {
        seed.and_then(|seed| seeds(cx, table, seed))
    } else {
        for key in ["seed", "seeds"] {
            if let Some(item) = table.get(key) {
                let d = cx
                    .at(
                        item.span(),
                        &item.key,
                        format!("`{key}` but no track is random"),
                    )
                    .hint("seeds choose the realizations of `road = \"random\"` tracks: drop it");
                cx.emit(d);
                return None;
            }
        }
        Some(Vec::new())
    };
    let compare = compare(cx, table, Kind::Bump, ctx.quarter_car);
    let setpoints = super::simulation::setpoints(cx, table, ctx);
    let seeds = seeds?;
    let road = Road::Car(CarRoad {
        speed: speed?,
        tracks: tracks?,
        correlation: 0.0,
        seed: seeds.first().copied().unwrap_or(seed?),
    });
    Some(Scenario {
        name: name?,
        duration: duration?,
        road,
        options: ScenarioOptions {
            x0: x0?,
            seeds,
            compare: compare?,
            setpoints: setpoints?,
        },
    })
}

/// The keys of a track table besides `road`, by kind.
const FLAT_KEYS: &[&str] = &["road"];
const BUMP_KEYS: &[&str] = &["road", "height", "length", "start"];
const RANDOM_KEYS: &[&str] = &["road", "gq", "n0", "n00", "noise_step", "noise_power"];
const CSV_KEYS: &[&str] = &["road", "file"];

/// What a track table may not hold, and where it goes instead.
const AT_THE_SCENARIO: [(&str, &str); 4] = [
    (
        "speed_kmh",
        "the car has one speed: `speed_kmh` goes at the scenario",
    ),
    (
        "seed",
        "the random tracks' seed goes at the scenario (the second track's realization is drawn from another seed derived from it)",
    ),
    ("seeds", "`seeds` goes at the scenario"),
    (
        "correlation",
        "a correlation of two tracks is given with one random road for both (`road = \"random\"` at the scenario)",
    ),
];

/// One track's road table: `{ road = "flat" | "bump" | "random" | "csv", … }`.
fn track(cx: &mut Cx, item: &Item, duration: Option<f64>, ctx: &Context) -> Option<TrackRoad> {
    let table = item.table(cx)?;
    let mut misplaced = false;
    for (key, hint) in AT_THE_SCENARIO {
        if let Some(item) = table.get(key) {
            let d = cx
                .at(
                    item.span(),
                    &item.key,
                    format!("`{key}` in a track's road table"),
                )
                .expected("the track's road: its kind and shape")
                .hint(hint);
            cx.emit(d);
            misplaced = true;
        }
    }
    #[derive(Clone, Copy)]
    enum Track {
        Flat,
        Bump,
        Random,
        Csv,
    }
    let kind = table
        .require(
            cx,
            "road",
            "`\"flat\"`, `\"bump\"`, `\"random\"` or `\"csv\"`",
        )
        .and_then(|item| {
            item.choice(
                cx,
                &[
                    ("flat", Track::Flat),
                    ("bump", Track::Bump),
                    ("random", Track::Random),
                    ("csv", Track::Csv),
                ],
            )
        });
    let Some(kind) = kind else {
        let mut all = RANDOM_KEYS.to_vec();
        all.extend_from_slice(&BUMP_KEYS[1..]);
        all.extend_from_slice(&CSV_KEYS[1..]);
        all.extend(AT_THE_SCENARIO.map(|(k, _)| k));
        table.check_keys(cx, &all);
        return None;
    };
    let mut allowed = match kind {
        Track::Flat => FLAT_KEYS,
        Track::Bump => BUMP_KEYS,
        Track::Random => RANDOM_KEYS,
        Track::Csv => CSV_KEYS,
    }
    .to_vec();
    allowed.extend(AT_THE_SCENARIO.map(|(k, _)| k));
    table.check_keys(cx, &allowed);
    let road = match kind {
        Track::Flat => Some(TrackRoad::Flat),
        Track::Bump => bump_shape(cx, &table).map(|(height, length, start)| TrackRoad::Bump {
            height,
            length,
            start,
        }),
        Track::Random => random_filter(cx, &table, duration).map(|f| TrackRoad::Random {
            gq: f.gq,
            n0: f.n0,
            n00: f.n00,
            noise_step: f.noise_step,
            noise_power: f.noise_power,
        }),
        Track::Csv => road_csv::parse_samples(cx, &table, ctx.base_dir, &road_csv::ROAD)
            .map(|(path, samples)| TrackRoad::Csv { path, samples }),
    };
    if misplaced { None } else { road }
}

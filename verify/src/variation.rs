//! Plant variations (`[[simulation.variation]]`, spec/README.md "Plant variations"): the
//! controllers, designed on the spec's model, run against simulated plants that differ from
//! it — parameters overridden, the force lagged or delayed on its way, another speed.
//!
//! Each variation stands for one plant, a grid over its ranges or a seeded Monte-Carlo draw
//! ([`plants`]). A varied plant is rebuilt from its parameters by the builder the spec's own
//! plant came from ([`spec::Plant::with_parameters`]: the quarter car's, the half or full
//! car's model, or the state-space matrices with entries replaced), so the model math stays in
//! one place; the controllers are the nominal ones (the generated modules, or the reference
//! built from the spec), and the passive car runs on the same varied plant as the baseline
//! ([`run`]). A varied plant that is unstable on its own has no passive baseline and is
//! refused at its key ([`VerifyError::Located`]).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use spec::{Amount, Quantity, Scenario, Spec, Variation, VariationSampling};

use crate::controllers::{Controller, ControllerKind, Passive};
use crate::error::{Result, VerifyError};
use crate::metrics::{RunMetrics, percent_change};
use crate::report::sig4;
use crate::sim::{self, Actuator};
use crate::statistics::{Interval, mean_ci95};

/// One simulated plant of a variation.
#[derive(Debug, Clone)]
pub struct VariedPlant {
    /// Its quantities' values, one per [`Variation::quantities`] (SI: a speed in m/s, a lag in
    /// s, a delay in periods).
    pub values: Vec<f64>,
    /// The values in words (`mb = 468 (×1.2), lag 5 ms`).
    pub label: String,
    /// The plant's model (its parameters overridden).
    pub plant: spec::Plant,
    /// Its actuator.
    pub actuator: Actuator,
    /// The speed every scenario is driven at, m/s (`None`: each scenario's own).
    pub speed: Option<f64>,
}

impl VariedPlant {
    /// `scenario` as this plant drives it (its speed overridden when the variation sets one).
    pub fn scenario(&self, scenario: &Scenario) -> Scenario {
        match self.speed {
            Some(v) => Scenario {
                road: scenario.road.with_speed(v),
                ..scenario.clone()
            },
            None => scenario.clone(),
        }
    }

    /// Run `controller` on `scenario` against this plant (at most `cap` seconds).
    pub fn simulate(
        &self,
        spec: &Spec,
        scenario: &Scenario,
        controller: &mut dyn Controller,
        cap: Option<f64>,
    ) -> Result<sim::Run> {
        sim::simulate_on(
            spec,
            &self.plant,
            self.actuator,
            &self.scenario(scenario),
            controller,
            cap,
        )
    }
}

/// The quantity's name in tables and figures (`mb`, `speed`, `actuator lag`, …) and its unit.
pub fn quantity_name(q: &Quantity) -> (String, &'static str) {
    match q {
        Quantity::Parameter(key) => (key.clone(), parameter_unit(key)),
        Quantity::Speed => ("speed".into(), "km/h"),
        Quantity::ActuatorLag => ("actuator lag".into(), "ms"),
        Quantity::ActuatorDelay => ("actuator delay".into(), "periods"),
    }
}

/// The unit of a plant parameter by its key (empty for a matrix entry).
fn parameter_unit(key: &str) -> &'static str {
    let name = key.rsplit('.').next().unwrap_or(key);
    match name {
        "mb" | "mw" | "sprung_mass" | "unsprung_mass" => "kg",
        "ks" | "kt" | "spring" | "tire_stiffness" | "anti_roll" => "N/m",
        "cs" | "damper" => "N·s/m",
        "pitch_inertia" | "roll_inertia" => "kg·m²",
        "cg_to_front" | "cg_to_rear" | "front_track" | "rear_track" => "m",
        _ => "",
    }
}

/// A value of `q` in the unit [`quantity_name`] gives it (km/h, ms).
pub fn shown(q: &Quantity, value: f64) -> f64 {
    match q {
        Quantity::Speed => value * 3.6,
        Quantity::ActuatorLag => value * 1000.0,
        _ => value,
    }
}

/// The spec's value of `q` (a parameter's; 0 for the actuator's lag and delay; a speed has
/// none: it is the scenario's, and a variation states it).
fn nominal(spec: &Spec, q: &Quantity) -> f64 {
    match q {
        Quantity::Parameter(key) => spec.plant.parameter(key).map_or(f64::NAN, |(v, _)| v),
        Quantity::Speed => f64::NAN,
        Quantity::ActuatorLag | Quantity::ActuatorDelay => 0.0,
    }
}

/// The values of every quantity at every plant of `variation`, in its sampling's order: a
/// grid's last quantity varies fastest.
pub fn values(spec: &Spec, variation: &Variation) -> Vec<Vec<f64>> {
    let qs = &variation.quantities;
    let nominal: Vec<f64> = qs.iter().map(|q| nominal(spec, &q.quantity)).collect();
    let fixed = |i: usize| qs[i].amount.at(nominal[i], 0.0);
    match variation.sampling {
        VariationSampling::Single => vec![(0..qs.len()).map(fixed).collect()],
        VariationSampling::Grid { points } => {
            let axes: Vec<Vec<f64>> = qs
                .iter()
                .enumerate()
                .map(|(i, q)| match (&q.quantity, q.amount) {
                    (Quantity::ActuatorDelay, Amount::Range { min, max }) => {
                        (min as usize..=max as usize).map(|d| d as f64).collect()
                    }
                    (_, a) if a.is_range() => (0..points)
                        .map(|k| a.at(nominal[i], k as f64 / (points - 1).max(1) as f64))
                        .collect(),
                    _ => vec![fixed(i)],
                })
                .collect();
            let mut out = vec![Vec::new()];
            for axis in &axes {
                out = out
                    .iter()
                    .flat_map(|prefix| {
                        axis.iter().map(move |&v| {
                            let mut p = prefix.clone();
                            p.push(v);
                            p
                        })
                    })
                    .collect();
            }
            out
        }
        VariationSampling::MonteCarlo { samples, seed } => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..samples)
                .map(|_| {
                    qs.iter()
                        .enumerate()
                        .map(|(i, q)| match (&q.quantity, q.amount) {
                            (Quantity::ActuatorDelay, Amount::Range { min, max }) => {
                                rng.random_range(min as u64..=max as u64) as f64
                            }
                            (_, a) if a.is_range() => a.at(nominal[i], rng.random::<f64>()),
                            _ => fixed(i),
                        })
                        .collect()
                })
                .collect()
        }
    }
}

/// The plants of `variation`, each checked: its parameters allowed by its builder, and stable
/// on its own (passive is its baseline); a refusal is a [`VerifyError::Located`] at the key to
/// blame.
pub fn plants(spec: &Spec, variation: &Variation) -> Result<Vec<VariedPlant>> {
    values(spec, variation)
        .into_iter()
        .map(|values| plant_of(spec, variation, values))
        .collect()
}

/// The plant of `variation` with these quantity values.
fn plant_of(spec: &Spec, variation: &Variation, values: Vec<f64>) -> Result<VariedPlant> {
    let mut overrides: Vec<(String, f64)> = Vec::new();
    let mut actuator = Actuator::default();
    let mut speed = None;
    let mut words: Vec<String> = Vec::new();
    for (q, &v) in variation.quantities.iter().zip(&values) {
        match &q.quantity {
            Quantity::Parameter(key) => {
                overrides.push((key.clone(), v));
                let factor = match q.amount {
                    Amount::Factor(_) | Amount::FactorRange { .. } => {
                        let n = nominal(spec, &q.quantity);
                        format!(
                            " (×{})",
                            sig4(v / n).trim_end_matches('0').trim_end_matches('.')
                        )
                    }
                    _ => String::new(),
                };
                words.push(format!("{key} = {}{factor}", sig4(v)));
            }
            Quantity::Speed => {
                speed = Some(v);
                words.push(format!("{} km/h", sig4(v * 3.6)));
            }
            Quantity::ActuatorLag => {
                actuator.lag = v;
                words.push(format!("lag {} ms", sig4(v * 1000.0)));
            }
            Quantity::ActuatorDelay => {
                actuator.delay = v as usize;
                words.push(format!("delay {} T", v as usize));
            }
        }
    }
    let parameter_key = |key: &str| {
        variation
            .quantities
            .iter()
            .find(|q| q.quantity == Quantity::Parameter(key.to_string()))
            .map_or_else(|| variation.key.clone(), |q| q.key.clone())
    };
    let plant = spec
        .plant
        .with_parameters(&overrides)
        .map_err(|e| VerifyError::Located {
            key: parameter_key(&e.key),
            message: format!("variation `{}`: {e}", variation.name),
            hint: None,
        })?;
    let label = words.join(", ");
    if let Some(growth) = growth(&plant)
        && growth > 1e-9 * norm(&plant).max(1.0)
    {
        let parameters: Vec<&Quantity> = variation
            .quantities
            .iter()
            .map(|q| &q.quantity)
            .filter(|q| matches!(q, Quantity::Parameter(_)))
            .collect();
        let key = match parameters.as_slice() {
            [Quantity::Parameter(key)] => parameter_key(key),
            _ => variation.key.clone(),
        };
        return Err(VerifyError::Located {
            key,
            message: format!(
                "variation `{}`: the plant with {label} is unstable on its own (an eigenvalue of A has real part {growth:.4}/s), so passive, the baseline every controller is compared with, diverges",
                variation.name
            ),
            hint: Some(
                "keep the varied parameters where the car alone is stable (e.g. a smaller range)"
                    .into(),
            ),
        });
    }
    Ok(VariedPlant {
        values,
        label,
        plant,
        actuator,
        speed,
    })
}

/// The largest real part of the eigenvalues of the plant's `A` (`None` when they cannot be
/// computed).
fn growth(plant: &spec::Plant) -> Option<f64> {
    let a = synth::discretize::Continuous::from_plant(plant).ok()?.a;
    let lambda = synth::linalg::eigenvalues(&a)?;
    Some(
        lambda
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max),
    )
}

/// The Frobenius norm of `A`.
fn norm(plant: &spec::Plant) -> f64 {
    plant.a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

/// Every plant of every variation of `spec`, checked ([`plants`]): the first refusal.
pub fn check(spec: &Spec) -> Result<()> {
    for v in &spec.simulation.variations {
        plants(spec, v)?;
    }
    Ok(())
}

/// A varied quantity, for a report.
#[derive(Debug, Clone, Serialize)]
pub struct QuantityInfo {
    /// Its name (`mb`, `speed`, `actuator lag`, `actuator delay`).
    pub name: String,
    /// The unit of its values in [`PointResult::values`].
    pub unit: String,
    /// Whether the variation ranges over it.
    pub ranged: bool,
}

/// One output of one controller on one varied plant.
#[derive(Debug, Clone, Serialize)]
pub struct VariedOutput {
    /// Output name.
    pub output: String,
    /// RMS (over the seeds of a random road: mean and 95 % interval).
    pub rms: Interval,
    /// `100 (rms − rms_passive)/rms_passive`, passive on the same plant and seed (mean and
    /// interval over the seeds).
    pub vs_passive: Interval,
    /// Whether the controller is worse than passive (the mean change is above 0).
    pub worse: bool,
}

/// One controller on one varied plant.
#[derive(Debug, Clone, Serialize)]
pub struct VariationRow {
    /// Controller.
    pub controller: ControllerKind,
    /// The row's name when it is not the controller's kind.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// One per plant output.
    pub outputs: Vec<VariedOutput>,
}

impl VariationRow {
    /// The row's name.
    pub fn name(&self) -> String {
        self.label
            .clone()
            .unwrap_or_else(|| self.controller.to_string())
    }

    /// The output called `name`.
    pub fn output(&self, name: &str) -> Option<&VariedOutput> {
        self.outputs.iter().find(|o| o.output == name)
    }
}

/// Every controller on one varied plant.
#[derive(Debug, Clone, Serialize)]
pub struct PointResult {
    /// The plant in words.
    pub label: String,
    /// Its quantities' values, in their [`QuantityInfo::unit`].
    pub values: Vec<f64>,
    /// One per controller, passive first.
    pub rows: Vec<VariationRow>,
}

/// A controller's worst change vs passive on one output over a variation's plants.
#[derive(Debug, Clone, Serialize)]
pub struct WorstOutput {
    /// Output name.
    pub output: String,
    /// The largest mean change vs passive over the plants, %.
    pub vs_passive: f64,
    /// The plant it occurs on ([`PointResult::label`]).
    pub at: String,
    /// Whether it is worse than passive (above 0).
    pub worse: bool,
}

/// A controller's worst case over a variation's plants.
#[derive(Debug, Clone, Serialize)]
pub struct WorstRow {
    /// Controller.
    pub controller: ControllerKind,
    /// The row's name when it is not the controller's kind.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// One per plant output.
    pub outputs: Vec<WorstOutput>,
}

impl WorstRow {
    /// The row's name.
    pub fn name(&self) -> String {
        self.label
            .clone()
            .unwrap_or_else(|| self.controller.to_string())
    }

    /// The output called `name`.
    pub fn output(&self, name: &str) -> Option<&WorstOutput> {
        self.outputs.iter().find(|o| o.output == name)
    }
}

/// A variation's runs on one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct VariationScenario {
    /// Scenario name.
    pub scenario: String,
    /// The seeds of a random road (empty for a deterministic scenario).
    pub seeds: Vec<u64>,
    /// One per plant.
    pub points: Vec<PointResult>,
    /// Every controller but passive: its worst case over the plants.
    pub worst: Vec<WorstRow>,
}

/// Everything one variation ran.
#[derive(Debug, Clone, Serialize)]
pub struct VariationResult {
    /// Variation name.
    pub variation: String,
    /// What it varies, in words.
    pub description: String,
    /// How its ranges are sampled.
    pub sampling: VariationSampling,
    /// Its quantities.
    pub quantities: Vec<QuantityInfo>,
    /// One per scenario it runs on.
    pub scenarios: Vec<VariationScenario>,
}

/// The worst case of every controller but passive over `points`: for each output, the
/// largest mean change vs passive and the plant it occurs on.
pub fn worst(points: &[PointResult]) -> Vec<WorstRow> {
    let Some(first) = points.first() else {
        return Vec::new();
    };
    (0..first.rows.len())
        .filter(|&c| first.rows[c].controller != ControllerKind::Passive)
        .map(|c| {
            let outputs = first.rows[c]
                .outputs
                .iter()
                .enumerate()
                .map(|(o, out)| {
                    let (mut value, mut at) = (f64::NEG_INFINITY, String::new());
                    for p in points {
                        let v = p.rows[c].outputs[o].vs_passive.mean;
                        if v > value || at.is_empty() {
                            (value, at) = (v, p.label.clone());
                        }
                    }
                    WorstOutput {
                        output: out.output.clone(),
                        vs_passive: value,
                        at,
                        worse: value > 0.0,
                    }
                })
                .collect();
            WorstRow {
                controller: first.rows[c].controller,
                label: first.rows[c].label.clone(),
                outputs,
            }
        })
        .collect()
}

/// What `variation` varies, in words: each quantity's value or range, and the sampling.
pub fn describe(spec: &Spec, variation: &Variation) -> String {
    let parts: Vec<String> = variation
        .quantities
        .iter()
        .map(|q| {
            let (name, unit) = quantity_name(&q.quantity);
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            let v = |x: f64| sig4(shown(&q.quantity, x));
            let delay = matches!(q.quantity, Quantity::ActuatorDelay);
            let int = |x: f64| format!("{}", x as usize);
            match q.amount {
                Amount::Value(x) if delay => format!("{name} {}{unit}", int(x)),
                Amount::Value(x) => format!("{name} {}{unit}", v(x)),
                Amount::Factor(f) => format!(
                    "{name} ×{} ({}{unit})",
                    f,
                    v(f * nominal(spec, &q.quantity))
                ),
                Amount::Range { min, max } if delay => {
                    format!("{name} {}…{}{unit}", int(min), int(max))
                }
                Amount::Range { min, max } => format!("{name} {}…{}{unit}", v(min), v(max)),
                Amount::FactorRange { min, max } => {
                    let n = nominal(spec, &q.quantity);
                    format!("{name} ×{min}…×{max} ({}…{}{unit})", v(min * n), v(max * n))
                }
            }
        })
        .collect();
    let sampling = match variation.sampling {
        VariationSampling::Single => String::new(),
        VariationSampling::Grid { points } => format!("; a grid of {points} per range"),
        VariationSampling::MonteCarlo { samples, seed } => {
            format!("; {samples} plants drawn uniformly (seed {seed})")
        }
    };
    format!("{}{sampling}", parts.join(", "))
}

/// Run `controllers` (designed on the spec's model) on every plant of every variation of
/// `spec`, on each scenario the variation names (a random road over its seeds), passive on
/// the same plant first as the baseline (added when the list has none). Every plant is
/// checked before anything runs ([`check`]).
pub fn run(
    spec: &Spec,
    controllers: &mut Vec<Box<dyn Controller>>,
    cap: Option<f64>,
) -> Result<Vec<VariationResult>> {
    check(spec)?;
    if !controllers
        .iter()
        .any(|c| c.kind() == ControllerKind::Passive)
    {
        controllers.insert(0, Box::new(Passive { m: spec.plant.m() }));
    }
    let passive = controllers
        .iter()
        .position(|c| c.kind() == ControllerKind::Passive)
        .unwrap_or(0);
    let mut out = Vec::new();
    for variation in &spec.simulation.variations {
        let plants = plants(spec, variation)?;
        let mut scenarios = Vec::new();
        for &s in &variation.scenarios {
            let Some(scenario) = spec.simulation.scenarios.get(s) else {
                continue;
            };
            let mut points = Vec::new();
            for plant in &plants {
                // per_seed[seed][controller]
                let mut per_seed: Vec<Vec<RunMetrics>> = Vec::new();
                for realization in sim::realizations(scenario) {
                    let mut metrics = Vec::new();
                    for c in controllers.iter_mut() {
                        let run = plant.simulate(spec, &realization, c.as_mut(), cap)?;
                        metrics.push(RunMetrics::of(spec, &run));
                    }
                    per_seed.push(metrics);
                }
                points.push(point(spec, variation, plant, &per_seed, passive));
            }
            scenarios.push(VariationScenario {
                scenario: scenario.name.clone(),
                seeds: scenario.options.seeds.clone(),
                worst: worst(&points),
                points,
            });
        }
        out.push(VariationResult {
            variation: variation.name.clone(),
            description: describe(spec, variation),
            sampling: variation.sampling,
            quantities: variation
                .quantities
                .iter()
                .map(|q| {
                    let (name, unit) = quantity_name(&q.quantity);
                    QuantityInfo {
                        name,
                        unit: unit.into(),
                        ranged: q.amount.is_range(),
                    }
                })
                .collect(),
            scenarios,
        });
    }
    Ok(out)
}

/// The rows of one plant from its runs (`per_seed[seed][controller]`).
fn point(
    spec: &Spec,
    variation: &Variation,
    plant: &VariedPlant,
    per_seed: &[Vec<RunMetrics>],
    passive: usize,
) -> PointResult {
    let rms = |seed: &[RunMetrics], c: usize, output: &str| {
        seed.get(c)
            .and_then(|r| r.output(output))
            .map_or(f64::NAN, |o| o.rms)
    };
    let first = &per_seed[0];
    let rows = (0..first.len())
        .map(|c| VariationRow {
            controller: first[c].controller,
            label: first[c].label.clone(),
            outputs: spec
                .plant
                .outputs
                .iter()
                .map(|output| {
                    let values: Vec<f64> = per_seed.iter().map(|s| rms(s, c, output)).collect();
                    let changes: Vec<f64> = per_seed
                        .iter()
                        .map(|s| percent_change(rms(s, c, output), rms(s, passive, output)))
                        .collect();
                    let vs_passive = mean_ci95(&changes);
                    VariedOutput {
                        output: output.clone(),
                        rms: mean_ci95(&values),
                        worse: vs_passive.mean > 0.0,
                        vs_passive,
                    }
                })
                .collect(),
        })
        .collect();
    PointResult {
        label: plant.label.clone(),
        values: variation
            .quantities
            .iter()
            .zip(&plant.values)
            .map(|(q, v)| shown(&q.quantity, *v))
            .collect(),
        rows,
    }
}

/// A percentage with one decimal and a sign, bold when `worse` (`—` when undefined).
fn marked(v: f64, worse: bool) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    let text = format!("{v:+.1}%");
    if worse { format!("**{text}**") } else { text }
}

/// The variations' tables as Markdown, in the report's `columns`: for each variation and
/// scenario every plant's rows (passive's RMS, every other controller's change vs passive on
/// the same plant), then each controller's worst case over the plants.
pub fn tables(columns: &[crate::report::Column], results: &[VariationResult], s: &mut String) {
    use std::fmt::Write;
    if results.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "## On a plant that is not the model (`[[simulation.variation]]`)\n\nEvery controller is the one designed on the spec's model; the simulated plant differs. Passive runs on the same varied plant (its row: RMS), every other row is the RMS change vs that passive run (a random road: mean ± 95 % CI half-width over its seeds, each seed against passive on the same seed). **Bold**: worse than passive.\n"
    );
    let labels: Vec<&str> = columns.iter().map(|c| c.label.as_str()).collect();
    for v in results {
        for sc in &v.scenarios {
            let seeds = match sc.seeds.len() {
                0 | 1 => String::new(),
                n => format!(", {n} seeds"),
            };
            let _ = writeln!(
                s,
                "### Variation `{}` on `{}` ({}{seeds})\n",
                v.variation, sc.scenario, v.description
            );
            let _ = writeln!(s, "| plant | controller | {} |", labels.join(" | "));
            let _ = writeln!(s, "|---|---|{}", "---:|".repeat(labels.len()));
            for p in &sc.points {
                for (i, row) in p.rows.iter().enumerate() {
                    let plant = if i == 0 { p.label.as_str() } else { "" };
                    let cells: Vec<String> = columns
                        .iter()
                        .map(|c| match row.output(&c.output) {
                            None => "—".into(),
                            Some(o) if row.controller == ControllerKind::Passive => {
                                sig4(o.rms.mean)
                            }
                            Some(o) => {
                                let mean = marked(o.vs_passive.mean, o.worse);
                                if o.vs_passive.half_width.is_finite() {
                                    format!("{mean} ± {:.1}%", o.vs_passive.half_width)
                                } else {
                                    mean
                                }
                            }
                        })
                        .collect();
                    let _ = writeln!(s, "| {plant} | {} | {} |", row.name(), cells.join(" | "));
                }
            }
            if sc.points.len() < 2 {
                // one plant: its rows are the worst case
                s.push('\n');
                continue;
            }
            let _ = writeln!(
                s,
                "\nWorst over the {} plants (the largest change vs passive, and where):\n",
                sc.points.len()
            );
            let _ = writeln!(s, "| controller | {} |", labels.join(" | "));
            let _ = writeln!(s, "|---|{}", "---:|".repeat(labels.len()));
            for row in &sc.worst {
                let cells: Vec<String> = columns
                    .iter()
                    .map(|c| match row.output(&c.output) {
                        None => "—".into(),
                        Some(o) => format!("{} ({})", marked(o.vs_passive, o.worse), o.at),
                    })
                    .collect();
                let _ = writeln!(s, "| {} | {} |", row.name(), cells.join(" | "));
            }
            s.push('\n');
        }
    }
}

/// The figures of the variations that range over something: for each scenario and ranged
/// quantity, `variation_<name>_<scenario>[_<quantity>].svg` — a panel per column, the change
/// vs passive of every controller against the quantity (lines over a one-range grid, points
/// otherwise).
pub fn figures(
    dir: &std::path::Path,
    columns: &[crate::report::Column],
    results: &[VariationResult],
) -> Result<()> {
    use crate::plots::{Panel, draw_points};
    for v in results {
        let ranged: Vec<usize> = (0..v.quantities.len())
            .filter(|&i| v.quantities[i].ranged)
            .collect();
        // one range over a grid: its plants are ordered along it, and lines join them
        let lines = ranged.len() == 1 && matches!(v.sampling, VariationSampling::Grid { .. });
        for sc in &v.scenarios {
            let Some(first) = sc.points.first() else {
                continue;
            };
            for &q in &ranged {
                let info = &v.quantities[q];
                let x_label = if info.unit.is_empty() {
                    info.name.clone()
                } else {
                    format!("{} ({})", info.name, info.unit)
                };
                let panels: Vec<Panel> = columns
                    .iter()
                    .map(|c| Panel {
                        title: format!(
                            "RMS {} vs passive on the same plant — variation \u{201c}{}\u{201d}, {}",
                            c.label, v.variation, sc.scenario
                        ),
                        x_label: x_label.clone(),
                        y_label: "change vs passive (%)".into(),
                        curves: (0..first.rows.len())
                            .filter(|&r| first.rows[r].controller != ControllerKind::Passive)
                            .map(|r| {
                                let mut pts: Vec<(f64, f64)> = sc
                                    .points
                                    .iter()
                                    .map(|p| {
                                        let y = p.rows[r]
                                            .output(&c.output)
                                            .map_or(f64::NAN, |o| o.vs_passive.mean);
                                        (p.values[q], y)
                                    })
                                    .collect();
                                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                                (first.rows[r].name(), pts)
                            })
                            .collect(),
                    })
                    .collect();
                let suffix = if ranged.len() > 1 {
                    let mut name = String::from("_");
                    for ch in info.name.chars() {
                        name.push(if ch.is_ascii_alphanumeric() { ch } else { '_' });
                    }
                    name
                } else {
                    String::new()
                };
                let path = dir.join(format!(
                    "variation_{}_{}{suffix}.svg",
                    v.variation, sc.scenario
                ));
                draw_points(&path, &panels, !lines)?;
            }
        }
    }
    Ok(())
}

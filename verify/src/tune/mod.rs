//! `verify tune`: search a spec's weights by closed-loop simulation.
//!
//! The knobs (output weights, `qu`, `qΔu`, the fuzzy tables' gains, optionally α1, α2 and
//! Np) are searched by Nelder–Mead (argmin) over log-weights; every candidate design is
//! checked by synthesis first (a design synth refuses — e.g. a Hessian that can lose
//! definiteness — is skipped and counted), then run with the reference controller of
//! [`crate::reference_controllers`] (the QP rebuilt from the candidate spec, solved by
//! clarabel) on every scenario of the spec, random roads over several seeds, in parallel
//! (rayon). The score of a design is the mean ratio to passive of the minimized metric
//! plus a penalty on every held metric whose ratio exceeds 1 in any scenario. Deterministic
//! for a given spec and settings; Ctrl-C ends the search with the best design so far.
//!
//! **Robust tuning** ([`Settings::robust`]): the scenarios are also run on the plants of the
//! spec's `[[simulation.variation]]`s the settings list ([`crate::variation`]: the candidate
//! controller, designed on the model, against each varied plant, passive on the same plant as
//! its baseline); each scenario's ratio is then the worst (largest) or the mean over the model
//! and the varied plants that scenario runs on, metric by metric, and the score is formed from
//! those ratios as above.
//!
//! **Zero weights** ([`weight_at`]): a weight that is 0 in the spec is searched like one whose
//! value were [`Settings::zero_floor`] (default: the smallest positive weight of the spec's
//! cost), and the bottom of its range is 0 itself, so the search can start from `qu = 0` and
//! keep it.
//! [`tune_with`] tells a [`Progress`] of every design evaluated (the `verify` command draws its
//! progress bar with it).

use std::sync::Mutex;

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use serde::Serialize;
use spec::{Road, Scenario, Spec};

use crate::controllers::{Controller, ControllerKind, Passive};
use crate::error::{Result, VerifyError};
use crate::metrics::RunMetrics;
use crate::reference_controllers::ReferenceMpc;
use crate::sim;

mod plot;
mod write;

pub use plot::tradeoff_svg;
pub use write::{provenance_line, tuned_spec};

/// Penalty per unit of excess ratio of a held metric.
const PENALTY: f64 = 10.0;

/// One tunable quantity of the spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Knob {
    /// A weight of `[mpc.cost]`: `q{k+1}`, or an input's `qu` or `qΔu` (each input its own
    /// knob).
    Weight(spec::Weight),
    /// The gain of `[[fuzzy.table]]` number k.
    Gain(usize),
    /// `alpha1` of the tuned controller.
    Alpha1,
    /// `alpha2` of the tuned controller.
    Alpha2,
    /// `[mpc] prediction_horizon`.
    Np,
}

impl Knob {
    /// The knob's name with the spec: a weight as the spec names it (`q1`, `qu`, or
    /// `qu_<input>` with several inputs), a fuzzy table's gain after the weight it schedules
    /// (`gain(q1)`; `gain[k]`, the gain of `[[fuzzy.table]]` number `k`, when there is no such
    /// table).
    pub fn name(self, spec: &Spec) -> String {
        match self {
            Knob::Weight(w) => spec.plant.weight_name(w),
            Knob::Gain(k) => match spec.fuzzy.as_ref().and_then(|f| f.tables.get(k)) {
                Some(table) => format!("gain({})", spec.plant.weight_name(table.weight)),
                None => format!("gain[{k}]"),
            },
            Knob::Alpha1 => "alpha1".into(),
            Knob::Alpha2 => "alpha2".into(),
            Knob::Np => "np".into(),
        }
    }
}

/// What to search and what to ask of the result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// The controller tuned (`mpc` or `tsfo_mpc`).
    pub controller: ControllerKind,
    /// The plant output whose RMS is minimized (relative to passive).
    pub minimize: String,
    /// Plant outputs whose RMS must not exceed passive on any scenario.
    pub hold: Vec<String>,
    /// The ratio to passive a held metric must not exceed (1 = passive; 0.98 asks for a
    /// 2 % margin).
    pub hold_ratio: f64,
    /// Seeds per random-road scenario (`seed, seed + 1, …`).
    pub seeds: usize,
    /// First random-road seed.
    pub seed: u64,
    /// Closed-loop evaluation budget (Nelder–Mead iterations stop before it is exceeded).
    pub evaluations: usize,
    /// The knobs searched.
    pub knobs: Vec<Knob>,
    /// Range of α1, α2 when searched.
    pub alpha_range: (f64, f64),
    /// Range of Np when searched.
    pub np_range: (usize, usize),
    /// Decades each weight may move from its value in the spec.
    pub decades: f64,
    /// Optimize over the plant variations too: the worst or the mean over the model and the
    /// varied plants (`None`: the model alone).
    pub robust: Option<Robust>,
    /// The spec's variations to tune over, by name (empty: all of them), when `robust`.
    pub variations: Vec<String>,
    /// The value a weight that is 0 in the spec is searched around ([`weight_at`]; `None`: the
    /// smallest positive weight of the spec's cost).
    pub zero_floor: Option<f64>,
}

/// How the ratios over the model and its varied plants make one per scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Robust {
    /// The largest ratio over the plants (a design judged by its worst plant).
    Worst,
    /// The mean ratio over the plants.
    Mean,
}

impl Robust {
    /// Its spelling on the command line: `worst`, `mean`.
    pub fn key(self) -> &'static str {
        match self {
            Robust::Worst => "worst",
            Robust::Mean => "mean",
        }
    }
}

/// The value of a searched weight at the search coordinate `theta` (decades): `start ·
/// 10^θ`, θ held within `±decades`, rounded as the tuned spec holds it ([`round4`]). A weight
/// that is 0 in the spec (`start = 0`) is searched around `floor` instead, `floor · 10^θ`, and
/// θ at the bottom of its range, `−decades`, is 0 itself: the search starts from θ = 0 (the
/// weight at `floor`) and can come back to 0.
pub fn weight_at(theta: f64, start: f64, floor: f64, decades: f64) -> f64 {
    let t = theta.clamp(-decades, decades);
    if start == 0.0 {
        if theta <= -decades {
            return 0.0;
        }
        return round4(floor * 10f64.powf(t));
    }
    round4(start * 10f64.powf(t))
}

/// The smallest positive weight of the spec's cost (q, every input's qu and qdu), the default
/// [`Settings::zero_floor`].
pub fn default_zero_floor(spec: &Spec) -> Option<f64> {
    let c = &spec.mpc.cost;
    c.q.iter()
        .chain(&c.qu)
        .chain(&c.qdu)
        .copied()
        .filter(|v| *v > 0.0 && v.is_finite())
        .min_by(f64::total_cmp)
}

impl Settings {
    /// Every weight the controller uses: q, and each input's qu and qdu — for a fuzzy
    /// `tsfo_mpc` those its tables do not schedule, and the tables' gains.
    pub fn default_knobs(spec: &Spec, controller: ControllerKind) -> Vec<Knob> {
        let scheduled: Vec<spec::Weight> = match &spec.fuzzy {
            Some(f) if controller == ControllerKind::TsfoMpc && fuzzy_on(spec) => {
                f.tables.iter().map(|t| t.weight).collect()
            }
            _ => Vec::new(),
        };
        let mut knobs: Vec<Knob> = spec::Weight::all(spec.mpc.cost.q.len(), spec.plant.m())
            .into_iter()
            .filter(|w| !scheduled.contains(w))
            .map(Knob::Weight)
            .collect();
        knobs.extend((0..scheduled.len()).map(Knob::Gain));
        knobs
    }
}

/// Whether the spec's `tsfo_mpc` is fuzzy-scheduled.
fn fuzzy_on(spec: &Spec) -> bool {
    spec.controllers.tsfo_mpc.is_some_and(|c| c.fuzzy) && spec.fuzzy.is_some()
}

/// The value of `knob` in `spec`.
pub fn get(spec: &Spec, controller: ControllerKind, knob: Knob) -> Option<f64> {
    let c = controller_of(spec, controller);
    match knob {
        Knob::Weight(w) => Some(spec.mpc.cost.weight(w)).filter(|v| !v.is_nan()),
        Knob::Gain(k) => spec.fuzzy.as_ref()?.tables.get(k).map(|t| t.gain),
        Knob::Alpha1 => c.map(|c| c.alpha1),
        Knob::Alpha2 => c.map(|c| c.alpha2),
        Knob::Np => Some(spec.mpc.np as f64),
    }
}

fn controller_of(spec: &Spec, kind: ControllerKind) -> Option<spec::MpcController> {
    match kind {
        ControllerKind::Mpc => spec.controllers.mpc,
        ControllerKind::TsfoMpc => spec.controllers.tsfo_mpc,
        _ => None,
    }
}

/// `spec` with `knob` set to `value` (Np keeps the fuzzy-free parts consistent: the
/// control horizon is capped below it).
pub fn set(spec: &mut Spec, controller: ControllerKind, knob: Knob, value: f64) {
    let slot = match controller {
        ControllerKind::Mpc => spec.controllers.mpc.as_mut(),
        ControllerKind::TsfoMpc => spec.controllers.tsfo_mpc.as_mut(),
        _ => None,
    };
    match knob {
        Knob::Weight(w) => {
            if let Some(q) = spec.mpc.cost.weight_mut(w) {
                *q = value;
            }
        }
        Knob::Gain(k) => {
            if let Some(t) = spec.fuzzy.as_mut().and_then(|f| f.tables.get_mut(k)) {
                t.gain = value;
            }
        }
        Knob::Alpha1 => {
            if let Some(c) = slot {
                c.alpha1 = value;
            }
        }
        Knob::Alpha2 => {
            if let Some(c) = slot {
                c.alpha2 = value;
            }
        }
        Knob::Np => {
            spec.mpc.np = value as usize;
            spec.mpc.nc = spec.mpc.nc.min(spec.mpc.np.saturating_sub(1));
        }
    }
}

/// The nominal weights (`[mpc.cost]`) of the weights `controller`'s fuzzy tables schedule,
/// set to what the fuzzy layer chooses at rest (`x = 0`, `u_prev = 0`) in the design with
/// these knob values, rounded as the tuned spec holds them: then plain `mpc`, the
/// unscheduled ablation and `tsfo_mpc` share their weights at rest, and the report's
/// ablation rows differ by one ingredient each. Empty when the controller is not fuzzy.
pub fn nominal_at_rest(
    spec: &Spec,
    controller: ControllerKind,
    knobs: &[Knob],
    values: &[f64],
) -> Vec<(Knob, f64)> {
    let mut spec = spec.clone();
    for (knob, v) in knobs.iter().zip(values) {
        set(&mut spec, controller, *knob, *v);
    }
    let fuzzy = match &spec.fuzzy {
        Some(f) if controller == ControllerKind::TsfoMpc && fuzzy_on(&spec) => f,
        _ => return Vec::new(),
    };
    let Some(scheduler) = crate::fuzzy::Scheduler::new(&spec) else {
        return Vec::new();
    };
    let rest = scheduler.weights(
        &vec![0.0; spec.plant.states.len()],
        &vec![0.0; spec.plant.m()],
    );
    let (nq, m) = (spec.mpc.cost.q.len(), spec.plant.m());
    fuzzy
        .tables
        .iter()
        .map(|t| (Knob::Weight(t.weight), round4(rest[t.weight.index(nq, m)])))
        .collect()
}

/// One scenario run of the search: a spec scenario, random roads once per seed, on the model
/// or a varied plant.
#[derive(Debug, Clone)]
struct Case {
    /// The spec scenario it comes from (its group).
    group: usize,
    /// The plant among its group's ([`Problem::slots`]): 0 the model.
    slot: usize,
    /// The varied plant it runs on (an index into [`Problem::plants`]; `None`: the model).
    plant: Option<usize>,
    scenario: Scenario,
}

/// The closed-loop result of one candidate design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Knob values, in [`Settings::knobs`] order.
    pub values: Vec<f64>,
    /// Per scenario group: RMS ratio to passive of every metric (minimized first, then the
    /// held ones), mean over seeds; when robust, the worst or the mean of `plants`.
    pub ratios: Vec<Vec<f64>>,
    /// When robust, per scenario group and plant (the model first, then the varied plants the
    /// group runs on, [`Outcome::plants`]): the ratios of every metric, mean over seeds.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub plants: Vec<Vec<Vec<f64>>>,
    /// Mean over groups of the minimized metric's ratio.
    pub objective: f64,
    /// The objective plus the penalties.
    pub score: f64,
    /// Whether every held metric is at most passive on every group.
    pub feasible: bool,
}

/// What a search found.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// The settings it ran with.
    pub settings: Settings,
    /// Scenario group names (spec scenarios).
    pub groups: Vec<String>,
    /// Metric names: the minimized one, then the held ones.
    pub metrics: Vec<String>,
    /// The spec's own design, evaluated first.
    pub start: Evaluation,
    /// The best design (feasible if any was; else the one with the least penalty).
    pub best: Evaluation,
    /// Every design evaluated, in order.
    pub history: Vec<Evaluation>,
    /// Candidates synth refused (e.g. a Hessian that can lose definiteness), not run.
    pub refused: usize,
    /// Whether the search was stopped by Ctrl-C.
    pub interrupted: bool,
    /// The knobs' names in the settings' order ([`Knob::name`]).
    pub knob_names: Vec<String>,
    /// When robust, per scenario group: the plants its ratios are taken over (`model`, then
    /// each varied plant as `<variation>: <values>`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub plants: Vec<Vec<String>>,
}

impl Outcome {
    /// The constraints the best design does not meet, as `metric on scenario (ratio)`.
    pub fn unmet(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (g, ratios) in self.best.ratios.iter().enumerate() {
            for (m, r) in ratios.iter().enumerate().skip(1) {
                if *r > self.settings.hold_ratio {
                    out.push(format!(
                        "RMS {} on `{}` is {:+.1}% vs passive (asked: at most {:+.1}%)",
                        self.metrics[m],
                        self.groups[g],
                        100.0 * (r - 1.0),
                        100.0 * (self.settings.hold_ratio - 1.0)
                    ));
                }
            }
        }
        out
    }
}

/// The search problem: the spec, its cases and the passive RMS of every case.
struct Problem<'a> {
    spec: &'a Spec,
    settings: &'a Settings,
    cases: Vec<Case>,
    /// Passive RMS of each metric per case.
    passive: Vec<Vec<f64>>,
    /// Output index of each metric.
    metric_rows: Vec<usize>,
    groups: usize,
    /// The varied plants the cases run on.
    plants: Vec<crate::variation::VariedPlant>,
    /// Plants per group (the model and the varied plants its scenario runs on).
    slots: Vec<usize>,
    /// The value a weight that is 0 in the spec is searched around.
    floor: f64,
    history: Mutex<Vec<Evaluation>>,
    refused: Mutex<usize>,
    progress: &'a dyn Progress,
}

impl Problem<'_> {
    /// Knob values from the search parameters: weights as `value₀ · 10^θ` within
    /// ±decades ([`weight_at`]: a zero weight around the floor), α and Np clamped to their
    /// ranges.
    fn values(&self, theta: &[f64], start: &[f64]) -> Vec<f64> {
        let s = self.settings;
        self.settings
            .knobs
            .iter()
            .zip(theta.iter().zip(start))
            .map(|(knob, (&t, &v0))| match knob {
                Knob::Alpha1 | Knob::Alpha2 => t.clamp(s.alpha_range.0, s.alpha_range.1),
                Knob::Np => t.round().clamp(s.np_range.0 as f64, s.np_range.1 as f64),
                _ => weight_at(t, v0, self.floor, s.decades),
            })
            .collect()
    }

    /// Run the design with these knob values; `None` when synth refuses it.
    fn evaluate(&self, values: &[f64]) -> Result<Option<Evaluation>> {
        let mut spec = self.spec.clone();
        for (knob, v) in self.settings.knobs.iter().zip(values) {
            set(&mut spec, self.settings.controller, *knob, *v);
        }
        if synth::synthesize(&spec, "tune").is_err() {
            *self.refused.lock().expect("refusal counter") += 1;
            return Ok(None);
        }
        let kind = self.settings.controller;
        let rms: Vec<Vec<f64>> = self
            .cases
            .par_iter()
            .map(|case| {
                let mut c = ReferenceMpc::new(&spec, kind)?;
                let run = run_case(&spec, &self.plants, case, &mut c)?;
                let m = RunMetrics::of(&spec, &run);
                Ok(self.metric_rows.iter().map(|&r| m.outputs[r].rms).collect())
            })
            .collect::<Result<_>>()?;
        Ok(Some(self.score(values, &rms)))
    }

    /// Ratios, objective and penalties from the RMS values of every case.
    fn score(&self, values: &[f64], rms: &[Vec<f64>]) -> Evaluation {
        let nm = self.metric_rows.len();
        let mut sums: Vec<Vec<Vec<f64>>> =
            self.slots.iter().map(|&n| vec![vec![0.0; nm]; n]).collect();
        let mut counts: Vec<Vec<usize>> = self.slots.iter().map(|&n| vec![0; n]).collect();
        for ((case, r), p) in self.cases.iter().zip(rms).zip(&self.passive) {
            counts[case.group][case.slot] += 1;
            for m in 0..nm {
                sums[case.group][case.slot][m] += if p[m] > 0.0 { r[m] / p[m] } else { 1.0 };
            }
        }
        // per group and plant: the mean over seeds
        let per_plant: Vec<Vec<Vec<f64>>> = sums
            .iter()
            .zip(&counts)
            .map(|(slots, counts)| {
                slots
                    .iter()
                    .zip(counts)
                    .map(|(s, &c)| s.iter().map(|v| v / c.max(1) as f64).collect())
                    .collect()
            })
            .collect();
        let ratios: Vec<Vec<f64>> = per_plant
            .iter()
            .map(|plants| match (plants.as_slice(), self.settings.robust) {
                ([one], _) | ([one, ..], None) => one.clone(),
                (all, Some(Robust::Worst)) => (0..nm)
                    .map(|m| all.iter().map(|p| p[m]).fold(f64::NEG_INFINITY, f64::max))
                    .collect(),
                (all, Some(Robust::Mean)) => (0..nm)
                    .map(|m| all.iter().map(|p| p[m]).sum::<f64>() / all.len() as f64)
                    .collect(),
                ([], _) => vec![f64::NAN; nm],
            })
            .collect();
        let objective = ratios.iter().map(|r| r[0]).sum::<f64>() / self.groups as f64;
        let excess: f64 = ratios
            .iter()
            .flat_map(|r| r.iter().skip(1))
            .map(|r| (r - self.settings.hold_ratio).max(0.0))
            .sum();
        let score = if objective.is_finite() {
            objective + PENALTY * excess
        } else {
            f64::INFINITY
        };
        Evaluation {
            values: values.to_vec(),
            ratios,
            plants: if self.settings.robust.is_some() {
                per_plant
            } else {
                Vec::new()
            },
            objective,
            score,
            feasible: excess == 0.0,
        }
    }
}

/// `x` rounded to 4 significant digits (what the tuned spec will hold, so the design
/// evaluated is the design written).
pub fn round4(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32 - 3;
    let s = 10f64.powi(e.abs());
    if e >= 0 {
        (x / s).round() * s
    } else {
        (x * s).round() / s
    }
}

/// argmin's view: the parameters are the search coordinates θ.
struct Search<'a> {
    problem: &'a Problem<'a>,
    start: Vec<f64>,
}

impl CostFunction for Search<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, theta: &Self::Param) -> std::result::Result<f64, ArgminError> {
        let values = self.problem.values(theta, &self.start);
        let evaluation = self
            .problem
            .evaluate(&values)
            .map_err(|e| ArgminError::msg(e.to_string()))?;
        self.problem.progress.evaluated();
        Ok(match evaluation {
            Some(e) => {
                let score = e.score;
                self.problem.history.lock().expect("history").push(e);
                score
            }
            None => f64::INFINITY,
        })
    }
}

/// The metrics' output rows, minimized first.
fn metric_rows(spec: &Spec, settings: &Settings) -> Result<Vec<usize>> {
    std::iter::once(&settings.minimize)
        .chain(&settings.hold)
        .map(|name| {
            spec.plant
                .outputs
                .iter()
                .position(|o| o == name)
                .ok_or_else(|| {
                    VerifyError::Spec(format!(
                        "no plant output `{name}` to tune for (outputs: {})",
                        spec.plant.outputs.join(", ")
                    ))
                })
        })
        .collect()
}

/// Run `controller` on `case`: on the model, or on its varied plant (whose scenario the case
/// already holds at the plant's speed).
fn run_case(
    spec: &Spec,
    plants: &[crate::variation::VariedPlant],
    case: &Case,
    controller: &mut dyn Controller,
) -> Result<sim::Run> {
    match case.plant.and_then(|p| plants.get(p)) {
        None => sim::simulate(spec, &case.scenario, controller, None),
        Some(p) => sim::simulate_on(spec, &p.plant, p.actuator, &case.scenario, controller, None),
    }
}

/// The varied plants of the variations `settings` names (all the spec's when it names none),
/// each with its variation's index: none unless robust.
fn varied_plants(
    spec: &Spec,
    settings: &Settings,
) -> Result<Vec<(usize, crate::variation::VariedPlant)>> {
    if settings.robust.is_none() {
        return Ok(Vec::new());
    }
    let all = &spec.simulation.variations;
    if all.is_empty() {
        return Err(VerifyError::Spec(
            "robust tuning runs the plant variations of the spec, and it has none: add \
             `[[simulation.variation]]` tables (spec/README.md, \"Plant variations\")"
                .into(),
        ));
    }
    let chosen: Vec<usize> = if settings.variations.is_empty() {
        (0..all.len()).collect()
    } else {
        settings
            .variations
            .iter()
            .map(|name| {
                all.iter().position(|v| &v.name == name).ok_or_else(|| {
                    let names: Vec<&str> = all.iter().map(|v| v.name.as_str()).collect();
                    VerifyError::Spec(format!(
                        "no plant variation `{name}` in the spec (it has: {})",
                        names.join(", ")
                    ))
                })
            })
            .collect::<Result<_>>()?
    };
    let mut out = Vec::new();
    for v in chosen {
        for p in crate::variation::plants(spec, &all[v])? {
            out.push((v, p));
        }
    }
    Ok(out)
}

/// The cases: every spec scenario, random roads (a car's too: a road with a random track)
/// once per seed; on the model, then on every varied plant whose variation runs that scenario.
/// Also the plants of each group, in slot order (`model` first).
fn cases(
    spec: &Spec,
    settings: &Settings,
    plants: &[(usize, crate::variation::VariedPlant)],
) -> (Vec<Case>, Vec<Vec<String>>) {
    let mut out = Vec::new();
    let mut labels = Vec::new();
    for (group, sc) in spec.simulation.scenarios.iter().enumerate() {
        let random = match &sc.road {
            Road::Random { .. } => true,
            Road::Car(car) => car.is_random(),
            _ => false,
        };
        let mut on = vec![(None, "model".to_string(), sc.clone())];
        for (p, (v, plant)) in plants.iter().enumerate() {
            let variation = &spec.simulation.variations[*v];
            if variation.scenarios.contains(&group) {
                let label = format!("{}: {}", variation.name, plant.label);
                on.push((Some(p), label, plant.scenario(sc)));
            }
        }
        let mut group_labels = Vec::new();
        for (slot, (plant, label, sc)) in on.into_iter().enumerate() {
            group_labels.push(label);
            if random {
                for s in 0..settings.seeds.max(1) as u64 {
                    let scenario = Scenario {
                        road: sc.road.with_seed(settings.seed + s),
                        ..sc.clone()
                    };
                    out.push(Case {
                        group,
                        slot,
                        plant,
                        scenario,
                    });
                }
            } else {
                out.push(Case {
                    group,
                    slot,
                    plant,
                    scenario: sc,
                });
            }
        }
        labels.push(group_labels);
    }
    (out, labels)
}

/// What a search tells while it runs, for a progress display (the `verify` command's bar);
/// every method does nothing unless implemented, and `()` observes nothing.
pub trait Progress: Sync {
    /// The search begins, the passive runs done: at most `evaluations` designs follow.
    fn start(&self, evaluations: usize) {
        let _ = evaluations;
    }
    /// One more candidate design evaluated (run, or refused by synth).
    fn evaluated(&self) {}
    /// The search ended (its budget spent, converged or interrupted).
    fn finish(&self) {}
}

impl Progress for () {}

/// Run the search.
pub fn tune(spec: &Spec, settings: &Settings) -> Result<Outcome> {
    tune_with(spec, settings, &())
}

/// [`tune`], telling `progress` of every design evaluated.
pub fn tune_with(spec: &Spec, settings: &Settings, progress: &dyn Progress) -> Result<Outcome> {
    if !matches!(
        settings.controller,
        ControllerKind::Mpc | ControllerKind::TsfoMpc
    ) || controller_of(spec, settings.controller).is_none()
    {
        return Err(VerifyError::Spec(format!(
            "the spec has no `{}` controller to tune",
            settings.controller.name()
        )));
    }
    if settings.knobs.is_empty() {
        return Err(VerifyError::Spec("nothing to tune: no knobs".into()));
    }
    let start: Vec<f64> = settings
        .knobs
        .iter()
        .map(|&k| {
            get(spec, settings.controller, k).ok_or_else(|| {
                VerifyError::Spec(format!("the spec has no `{}` to tune", k.name(spec)))
            })
        })
        .collect::<Result<_>>()?;
    let weight = |k: &Knob| !matches!(k, Knob::Alpha1 | Knob::Alpha2 | Knob::Np);
    if let Some((k, v)) = settings
        .knobs
        .iter()
        .zip(&start)
        .find(|(k, v)| weight(k) && !(**v >= 0.0 && v.is_finite()))
    {
        return Err(VerifyError::Spec(format!(
            "`{}` is {v} in the spec: a weight is ≥ 0",
            k.name(spec)
        )));
    }
    let zero = settings
        .knobs
        .iter()
        .zip(&start)
        .any(|(k, v)| weight(k) && *v == 0.0);
    let floor = match settings.zero_floor.or_else(|| default_zero_floor(spec)) {
        Some(f) if f > 0.0 && f.is_finite() => f,
        Some(f) if zero => {
            return Err(VerifyError::Spec(format!(
                "the zero floor must be a positive number, got {f}"
            )));
        }
        None if zero => {
            return Err(VerifyError::Spec(
                "a weight is 0 in the spec and no weight of its cost is positive: give the \
                 value to search a zero weight around (`--zero-floor`)"
                    .into(),
            ));
        }
        _ => 1.0,
    };
    let metric_rows = metric_rows(spec, settings)?;
    let indexed = varied_plants(spec, settings)?;
    let (cases, plant_labels) = cases(spec, settings, &indexed);
    let plants: Vec<crate::variation::VariedPlant> = indexed.into_iter().map(|(_, p)| p).collect();
    let slots: Vec<usize> = plant_labels.iter().map(Vec::len).collect();
    let passive: Vec<Vec<f64>> = cases
        .par_iter()
        .map(|case| {
            let run = run_case(
                spec,
                &plants,
                case,
                &mut Passive { m: spec.plant.m() } as &mut dyn Controller,
            )?;
            let m = RunMetrics::of(spec, &run);
            Ok(metric_rows.iter().map(|&r| m.outputs[r].rms).collect())
        })
        .collect::<Result<_>>()?;
    progress.start(settings.evaluations);
    let problem = Problem {
        spec,
        settings,
        cases,
        passive,
        metric_rows,
        groups: spec.simulation.scenarios.len(),
        plants,
        slots,
        floor,
        history: Mutex::new(Vec::new()),
        refused: Mutex::new(0),
        progress,
    };
    // θ: weights in decades from the spec's values; α, Np as themselves.
    let theta0: Vec<f64> = settings
        .knobs
        .iter()
        .zip(&start)
        .map(|(k, v)| match k {
            Knob::Alpha1 | Knob::Alpha2 | Knob::Np => *v,
            _ => 0.0,
        })
        .collect();
    let step = |k: &Knob| match k {
        Knob::Alpha1 | Knob::Alpha2 => -0.1,
        Knob::Np => 5.0,
        _ => 0.5,
    };
    let mut simplex = vec![theta0.clone()];
    for (i, k) in settings.knobs.iter().enumerate() {
        let mut v = theta0.clone();
        v[i] += step(k);
        simplex.push(v);
    }
    let start_eval = problem
        .evaluate(&start)?
        .ok_or_else(|| VerifyError::Spec("synth refuses the spec's own design".into()))?;
    let n = settings.knobs.len();
    // Nelder–Mead spends n + 1 evaluations on the simplex, then one to n + 2 per iteration.
    let iterations = settings.evaluations.saturating_sub(n + 2) / 2;
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-5)
        .map_err(|e| VerifyError::Spec(e.to_string()))?;
    let search = Search {
        problem: &problem,
        start: start.clone(),
    };
    let result = Executor::new(search, solver)
        .configure(|s| s.max_iters(iterations as u64))
        .run()
        .map_err(|e| VerifyError::Spec(format!("tuning stopped: {e}")))?;
    let interrupted = result
        .state()
        .get_termination_reason()
        .is_some_and(|r| format!("{r:?}").contains("Interrupt"));
    problem.progress.finish();
    let history = problem.history.into_inner().expect("history");
    let refused = problem.refused.into_inner().expect("refusal counter");
    let best = best_of(std::iter::once(&start_eval).chain(&history)).clone();
    Ok(Outcome {
        settings: settings.clone(),
        groups: spec
            .simulation
            .scenarios
            .iter()
            .map(|s| s.name.clone())
            .collect(),
        metrics: std::iter::once(settings.minimize.clone())
            .chain(settings.hold.iter().cloned())
            .collect(),
        start: start_eval,
        best,
        history,
        refused,
        interrupted,
        knob_names: settings.knobs.iter().map(|k| k.name(spec)).collect(),
        plants: if settings.robust.is_some() {
            plant_labels
        } else {
            Vec::new()
        },
    })
}

/// The best feasible design by objective, or else the one with the lowest score.
fn best_of<'a>(all: impl Iterator<Item = &'a Evaluation> + Clone) -> &'a Evaluation {
    let by = |key: fn(&Evaluation) -> f64| {
        move |a: &&Evaluation, b: &&Evaluation| key(a).total_cmp(&key(b))
    };
    all.clone()
        .filter(|e| e.feasible)
        .min_by(by(|e| e.objective))
        .or_else(|| all.min_by(by(|e| e.score)))
        .expect("the start design is always there")
}

/// Whether `a` is dominated by `b` (no ratio worse, one better), over every group × metric.
pub fn dominated(a: &Evaluation, b: &Evaluation) -> bool {
    let pairs = || a.ratios.iter().flatten().zip(b.ratios.iter().flatten());
    pairs().all(|(x, y)| y <= x) && pairs().any(|(x, y)| y < x)
}

/// The non-dominated designs of `all` (the Pareto front), by index.
pub fn pareto(all: &[Evaluation]) -> Vec<usize> {
    (0..all.len())
        .filter(|&i| !all.iter().any(|b| dominated(&all[i], b)))
        .collect()
}

/// The search's result as text: start vs best, per scenario, and what was not met.
pub fn summary(o: &Outcome) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "tuned `{}`: {} designs run, {} refused by synth{}",
        o.settings.controller.name(),
        o.history.len() + 1,
        o.refused,
        if o.interrupted {
            ", interrupted (best so far)"
        } else {
            ""
        }
    );
    let _ = writeln!(s, "\n| knob | spec | tuned |\n| --- | ---: | ---: |");
    for ((k, a), b) in o.knob_names.iter().zip(&o.start.values).zip(&o.best.values) {
        let _ = writeln!(s, "| {k} | {a} | {b} |");
    }
    let _ = write!(s, "\n| scenario | design |");
    for m in &o.metrics {
        let _ = write!(s, " RMS {m} vs passive |");
    }
    let _ = writeln!(s, "\n| --- | --- |{}", " ---: |".repeat(o.metrics.len()));
    for (g, name) in o.groups.iter().enumerate() {
        for (label, e) in [("spec", &o.start), ("tuned", &o.best)] {
            let _ = write!(s, "| {name} | {label} |");
            for r in &e.ratios[g] {
                let _ = write!(s, " {:+.1}% |", 100.0 * (r - 1.0));
            }
            let _ = writeln!(s);
        }
    }
    if let Some(robust) = o.settings.robust {
        let _ = writeln!(
            s,
            "\nrobust ({}): each scenario's ratio is the {} over its plants; the tuned design on each:",
            robust.key(),
            match robust {
                Robust::Worst => "largest",
                Robust::Mean => "mean",
            }
        );
        let _ = write!(s, "\n| scenario | plant |");
        for m in &o.metrics {
            let _ = write!(s, " RMS {m} vs passive |");
        }
        let _ = writeln!(s, "\n| --- | --- |{}", " ---: |".repeat(o.metrics.len()));
        for (g, name) in o.groups.iter().enumerate() {
            let (Some(labels), Some(ratios)) = (o.plants.get(g), o.best.plants.get(g)) else {
                continue;
            };
            for (label, r) in labels.iter().zip(ratios) {
                let _ = write!(s, "| {name} | {label} |");
                for v in r {
                    let _ = write!(s, " {:+.1}% |", 100.0 * (v - 1.0));
                }
                let _ = writeln!(s);
            }
        }
    }
    let unmet = o.unmet();
    if unmet.is_empty() {
        let _ = writeln!(
            s,
            "\nevery held metric is at most passive on every scenario"
        );
    } else {
        let _ = writeln!(s, "\nnot met by the best design found:");
        for u in unmet {
            let _ = writeln!(s, "- {u}");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(seeds: usize, seed: u64) -> Settings {
        Settings {
            controller: ControllerKind::TsfoMpc,
            minimize: "heave_acc".into(),
            hold: vec!["pitch_acc".into()],
            hold_ratio: 1.0,
            seeds,
            seed,
            evaluations: 1,
            knobs: Vec::new(),
            alpha_range: (0.5, 1.0),
            np_range: (5, 20),
            decades: 1.0,
            robust: None,
            variations: Vec::new(),
            zero_floor: None,
        }
    }

    /// A car's random road is searched over the seeds asked for, as a quarter car's is: one
    /// case per seed, each the scenario's road drawn from that seed (the bump once).
    #[test]
    fn a_car_s_random_road_runs_once_per_seed() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec/half_car.toml");
        let spec = spec::load(&path).unwrap_or_else(|d| panic!("{d}"));
        let random = spec
            .simulation
            .scenarios
            .iter()
            .position(|s| matches!(&s.road, Road::Car(c) if c.is_random()))
            .expect("a random road");
        let (all, _) = cases(&spec, &settings(4, 7), &[]);
        let seeds: Vec<u64> = all
            .iter()
            .filter(|c| c.group == random)
            .map(|c| match &c.scenario.road {
                Road::Car(car) => car.seed,
                other => panic!("a car's road, not {other:?}"),
            })
            .collect();
        assert_eq!(seeds, vec![7, 8, 9, 10]);
        assert_eq!(all.len(), 4 + spec.simulation.scenarios.len() - 1);
        // the other tracks' keys are the scenario's
        for c in all.iter().filter(|c| c.group == random) {
            let Road::Car(car) = &c.scenario.road else {
                unreachable!()
            };
            let Road::Car(original) = &spec.simulation.scenarios[random].road else {
                unreachable!()
            };
            assert_eq!(car.tracks, original.tracks);
            assert_eq!(car.speed, original.speed);
        }
    }
}

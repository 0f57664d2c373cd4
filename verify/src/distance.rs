//! The achievable bounds of a random road ([`crate::bound`]) and every controller beside
//! the one that matches its information, as `verify bound` and `verify report` print them.
//!
//! Three frontiers per random road, each metric alone with the other two at most passive:
//! the textbook one (continuous white noise, continuous control), and two of the experiment
//! verify runs — the road as simulated, the force chosen every `T` and held, the metrics
//! averaged over the plant steps — without preview and with the preview the spec's MPC
//! controllers receive (`mpc.road_preview`, `Np` periods).
//!
//! Each controller (passive excepted) is compared with the as-simulated frontier of its own
//! information (LQR: no preview; the MPCs: their preview, when the spec gives one): for each
//! metric `m`, the best RMS of `m` any controller with that information reaches while the
//! other two are at most the controller's own values (mean over the seeds of the per-seed
//! ratio to passive, applied to the model's passive RMS), and the gap, the controller's
//! change vs passive minus that best change, in percentage points of the passive RMS. A gap
//! is negative only by the scatter of finitely many finite simulations (their start from
//! rest included); levels no controller with that information reaches are `infeasible`.

use std::fmt::Write;

use serde::Serialize;
use spec::{PlantKind, Road, Scenario, Spec};

use crate::bound::{self, FrontierPoint, METRICS, RoadNoiseModel, SampledModel, spec_preview};
use crate::controllers::ControllerKind;
use crate::error::{Result, VerifyError};
use crate::metrics::percent_change;
use crate::report::{ScenarioResult, sig4};

/// Which experiment a frontier bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Experiment {
    /// Ideal white noise, continuous-time control, state and road height now.
    Continuous,
    /// The road as simulated, control sampled at `T`, preview of this many periods
    /// (0: none).
    Sampled(usize),
}

/// One frontier: each metric alone with the other two at most passive.
#[derive(Debug, Clone, Serialize)]
pub struct Frontier {
    /// What it bounds.
    pub experiment: Experiment,
    /// Its short name, e.g. `as simulated, preview 20 × T`.
    pub label: String,
    /// The road, the sampling and the information, in words.
    pub definition: String,
    /// One per metric ([`METRICS`] order), or why this frontier is not computed.
    pub points: std::result::Result<Vec<FrontierPoint>, String>,
}

/// The frontiers of one random road and every controller beside its own.
#[derive(Debug, Clone, Serialize)]
pub struct BoundDistance {
    /// The scenario.
    pub scenario: String,
    /// The metrics, in [`METRICS`] order.
    pub metrics: Vec<String>,
    /// Continuous white noise; as simulated, no preview; as simulated with the spec's
    /// preview (when its MPCs have one).
    pub frontiers: Vec<Frontier>,
    /// One per controller except passive, run order.
    pub rows: Vec<DistanceRow>,
}

/// One controller beside the frontier of its information.
#[derive(Debug, Clone, Serialize)]
pub struct DistanceRow {
    /// The controller.
    pub controller: ControllerKind,
    /// The label of the frontier it is compared with.
    pub bound: String,
    /// Its RMS of each metric as a % change vs passive (mean over the seeds).
    pub percent: Vec<f64>,
    /// The best % change of each metric with the other two at the controller's values;
    /// `None` when those values are out of reach for its information (or the frontier
    /// could not be computed).
    pub best: Vec<Option<f64>>,
    /// `percent − best`, percentage points of the passive RMS.
    pub gap: Vec<Option<f64>>,
    /// Why the frontier of the controller's information could not be computed (then every
    /// `best` is `None`).
    pub not_computed: Option<String>,
}

/// A spec input as its author wrote it: six significant decimals, trailing zeros dropped
/// (`0.005`, `72`, not `0.005000`, `72.00000000000001`).
fn short(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-3 {
        return format!("{x:e}");
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" || s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The frontiers of the random road of `scenario` (continuous; sampled without preview;
/// sampled with the spec's preview, when it has one).
pub fn frontiers(spec: &Spec, scenario: &Scenario) -> Result<Vec<Frontier>> {
    let Road::Random {
        speed,
        noise_step,
        noise_power,
        ..
    } = scenario.road
    else {
        return Err(VerifyError::Spec(format!(
            "scenario `{}` is not a random road: no bound",
            scenario.name
        )));
    };
    let continuous = RoadNoiseModel::new(&spec.plant, &scenario.road, &METRICS)?;
    let (t, h) = (spec.sampling.t, spec.simulation.plant_step);
    let kmh = speed * 3.6;
    let mut out = vec![Frontier {
        experiment: Experiment::Continuous,
        label: "continuous white noise, no preview".into(),
        definition: format!(
            "road: ideal white noise of intensity P = {} through the road filter at {} km/h \
             (not the simulated road); control: continuous time; information: the state x \
             and the road height zr now",
            short(noise_power),
            short(kmh)
        ),
        points: Ok(bound::frontier(&continuous)?),
    }];
    let road = format!(
        "road: noise of variance P/Δ held over each noise step Δ = {} s through the road \
         filter at {} km/h, as verify simulates it; control: the force chosen every T = {} s \
         and held, the metrics averaged over the plant steps h = {} s, as verify measures them",
        short(noise_step),
        short(kmh),
        short(t),
        short(h)
    );
    let mut previews = vec![0];
    let np = spec_preview(spec);
    if np > 0 {
        previews.push(np);
    }
    for l in previews {
        let (label, information) = if l == 0 {
            (
                "as simulated, no preview".to_string(),
                "information: x(kT) and zr(kT), no preview".to_string(),
            )
        } else {
            (
                format!("as simulated, preview {l} × T"),
                format!(
                    "information: x(kT), zr(kT) and the road ahead zr((k+1)T) … zr((k+{l})T), \
                     {} s (the preview of the spec's MPC controllers, `mpc.road_preview`)",
                    short(l as f64 * t)
                ),
            )
        };
        let points = SampledModel::new(spec, &scenario.road, l, &METRICS)
            .and_then(|model| bound::frontier(&model))
            .map_err(|e| e.to_string());
        out.push(Frontier {
            experiment: Experiment::Sampled(l),
            label,
            definition: format!("{road}; {information}"),
            points,
        });
    }
    Ok(out)
}

/// The frontiers and the distance table of `result` when its scenario is a random road of
/// a quarter car (`None` otherwise, or when the run has no passive row to compare with).
pub fn of(spec: &Spec, result: &ScenarioResult) -> Result<Option<BoundDistance>> {
    let Some(scenario) = spec
        .simulation
        .scenarios
        .iter()
        .find(|s| s.name == result.scenario)
    else {
        return Ok(None);
    };
    if !matches!(spec.plant.kind, PlantKind::QuarterCar(_))
        || !matches!(scenario.road, Road::Random { .. })
    {
        return Ok(None);
    }
    let Some(passive) = result
        .runs
        .iter()
        .find(|r| r.controller == ControllerKind::Passive)
    else {
        return Ok(None);
    };
    let frontiers = frontiers(spec, scenario)?;
    let np = spec_preview(spec);
    // the as-simulated models, built once: no preview, and the MPCs' preview
    let model =
        |l: usize| SampledModel::new(spec, &scenario.road, l, &METRICS).map_err(|e| e.to_string());
    let models = [model(0), model(np)];
    let mut rows = Vec::new();
    for run in result
        .runs
        .iter()
        .filter(|r| r.controller != ControllerKind::Passive)
    {
        let percent: Vec<f64> = METRICS
            .iter()
            .map(|m| {
                match result
                    .output_statistics(run.controller, m)
                    .and_then(|o| o.vs_passive)
                {
                    Some(iv) => iv.mean,
                    None => percent_change(
                        run.output(m).map_or(f64::NAN, |o| o.rms),
                        passive.output(m).map_or(f64::NAN, |o| o.rms),
                    ),
                }
            })
            .collect();
        let previews = run.controller.is_mpc() && np > 0;
        let (model, bound) = if previews {
            (&models[1], format!("as simulated, preview {np} × T"))
        } else {
            (&models[0], "as simulated, no preview".to_string())
        };
        let ratio: Vec<f64> = percent.iter().map(|p| 1.0 + p / 100.0).collect();
        let mut best = Vec::new();
        for i in 0..METRICS.len() {
            let point = match model {
                Ok(model) if ratio.iter().all(|r| r.is_finite() && *r > 0.0) => {
                    bound::best_holding(model, i, &ratio)?
                }
                _ => None,
            };
            best.push(point.map(|p| p.percent_vs_passive()));
        }
        let not_computed = model.as_ref().err().cloned();
        let gap = percent
            .iter()
            .zip(&best)
            .map(|(p, b)| b.map(|b| p - b))
            .collect();
        rows.push(DistanceRow {
            controller: run.controller,
            bound,
            percent,
            best,
            gap,
            not_computed,
        });
    }
    Ok(Some(BoundDistance {
        scenario: result.scenario.clone(),
        metrics: METRICS.iter().map(|m| m.to_string()).collect(),
        frontiers,
        rows,
    }))
}

/// The frontiers, one row each, Markdown (each labelled with the experiment it bounds).
pub fn frontier_table(scenario: &str, frontiers: &[Frontier], s: &mut String) {
    let _ = writeln!(
        s,
        "Achievable bounds on `{scenario}`: each metric's best RMS change vs passive with the \
         other two at most passive, any controller with the information stated, unlimited \
         force (linear-Gaussian: no causal controller with that information does better):\n"
    );
    let _ = writeln!(s, "| bound | {} |", METRICS.join(" | "));
    let _ = writeln!(s, "|---|{}", "---:|".repeat(METRICS.len()));
    for f in frontiers {
        let cells: Vec<String> = match &f.points {
            Ok(points) => points
                .iter()
                .map(|p| {
                    format!(
                        "{:+.1}% (RMS {})",
                        p.percent_vs_passive(),
                        sig4(p.rms[p.index])
                    )
                })
                .collect(),
            Err(_) => vec!["not computed".into(); METRICS.len()],
        };
        let _ = writeln!(s, "| {} | {} |", f.label, cells.join(" | "));
    }
    s.push('\n');
    for f in frontiers {
        let passive = match &f.points {
            Ok(points) => points.first().map_or(String::new(), |p| {
                let v: Vec<String> = p.passive_rms.iter().map(|v| sig4(*v)).collect();
                format!("; passive RMS {}", v.join(" / "))
            }),
            Err(e) => format!("; not computed: {e}"),
        };
        let _ = writeln!(s, "- {}: {}{passive}.", f.label, f.definition);
    }
    s.push('\n');
}

/// The controllers beside the frontier of their information, Markdown.
pub fn controller_table(d: &BoundDistance, s: &mut String) {
    let _ = writeln!(
        s,
        "Each controller beside the best its information allows on `{}`. Each cell: the \
         controller's mean RMS change vs passive / the best change any controller with the \
         same information (the frontier named under `bound`) reaches with the other two \
         metrics at this controller's own values, and the gap in percentage points of the \
         passive RMS (negative only by the seeds' scatter); `infeasible`: no controller with \
         that information reaches those two values:\n",
        d.scenario
    );
    let _ = writeln!(s, "| controller | bound | {} |", d.metrics.join(" | "));
    let _ = writeln!(s, "|---|---|{}", "---:|".repeat(d.metrics.len()));
    for row in &d.rows {
        let cells: Vec<String> = (0..d.metrics.len())
            .map(|i| match (row.best[i], row.gap[i], &row.not_computed) {
                (_, _, Some(_)) => format!("{:+.1}% / not computed", row.percent[i]),
                (Some(b), Some(g), None) => {
                    format!("{:+.1}% / {b:+.1}% ({g:+.1} pp)", row.percent[i])
                }
                _ => format!("{:+.1}% / infeasible", row.percent[i]),
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            row.controller,
            row.bound,
            cells.join(" | ")
        );
    }
    s.push('\n');
}

/// Both tables (what `verify report` prints for a random road).
pub fn table(d: &BoundDistance, s: &mut String) {
    frontier_table(&d.scenario, &d.frontiers, s);
    controller_table(d, s);
}

/// Every point of every frontier in full (every metric's RMS at the optimum, the force),
/// Markdown: what `verify bound` prints before the controllers.
pub fn detail_tables(scenario: &str, frontiers: &[Frontier], s: &mut String) {
    for f in frontiers {
        let Ok(points) = &f.points else {
            continue;
        };
        let _ = writeln!(
            s,
            "`{scenario}`, {} — every RMS at each optimum:\n",
            f.label
        );
        let _ = writeln!(
            s,
            "| minimized | {} | RMS force (N) |",
            METRICS.map(|m| format!("RMS {m}")).join(" | ")
        );
        let _ = writeln!(s, "| --- |{} ---: |", " ---: |".repeat(METRICS.len()));
        let passive = points
            .first()
            .map(|p| p.passive_rms.clone())
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "| passive | {} | 0 |",
            passive
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        for p in points {
            let cells: Vec<String> = p
                .rms
                .iter()
                .zip(&p.passive_rms)
                .map(|(v, q)| format!("{v:.4} ({:+.1}%)", 100.0 * (v / q - 1.0)))
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} | {:.1} |",
                p.metric,
                cells.join(" | "),
                p.rms_force
            );
        }
        s.push('\n');
    }
}

/// What `verify bound SPEC` prints: for every random road, the frontiers (summary and in
/// full), then, when `results` holds the road's closed-loop runs, every controller beside
/// the frontier of its information.
pub fn bound_report(spec: &Spec, results: &[ScenarioResult]) -> Result<String> {
    let randoms: Vec<&Scenario> = spec
        .simulation
        .scenarios
        .iter()
        .filter(|sc| matches!(sc.road, Road::Random { .. }))
        .collect();
    if randoms.is_empty() {
        return Err(VerifyError::Spec(
            "the spec has no random-road scenario to bound".into(),
        ));
    }
    let mut s = String::new();
    for sc in randoms {
        let distance = results
            .iter()
            .find(|r| r.scenario == sc.name)
            .and_then(|r| r.bound.clone());
        let frontiers = match &distance {
            Some(d) => d.frontiers.clone(),
            None => frontiers(spec, sc)?,
        };
        frontier_table(&sc.name, &frontiers, &mut s);
        detail_tables(&sc.name, &frontiers, &mut s);
        if let Some(d) = &distance {
            controller_table(d, &mut s);
        }
    }
    Ok(s)
}

//! Each controller's distance to the achievable bound ([`crate::bound`]) on a random road,
//! as `verify report` prints it.
//!
//! What is compared, per metric m (body acceleration, suspension deflection, tire load):
//! the controller's RMS of m relative to passive (mean over the seeds of the per-seed ratio,
//! as a % change) against the bound's best RMS of m with the other two at most passive,
//! relative to the passive RMS of the same stochastic model (the Lyapunov variances). The
//! distance is the difference in percentage points of the passive RMS. The bound is a
//! statement about controllers whose other two metrics are at most passive, so a metric's
//! distance *applies* only when the controller's other two are at most passive. A controller
//! without road preview whose distance applies cannot be below the bound, except by the
//! scatter of finitely many finite simulations; one with preview can (the bound has none).

use std::fmt::Write;

use serde::Serialize;
use spec::{PlantKind, Road, Spec};

use crate::bound::{self, METRICS, RoadNoiseModel};
use crate::controllers::ControllerKind;
use crate::error::Result;
use crate::metrics::percent_change;
use crate::report::ScenarioResult;

/// The bound beside every controller of one random-road scenario.
#[derive(Debug, Clone, Serialize)]
pub struct BoundDistance {
    /// The scenario.
    pub scenario: String,
    /// The metrics, in [`METRICS`] order.
    pub metrics: Vec<String>,
    /// The bound's best RMS of each metric (the other two at most passive).
    pub bound_rms: Vec<f64>,
    /// The same, as a % change vs the model's passive RMS.
    pub bound_percent: Vec<f64>,
    /// One per controller except passive, run order.
    pub rows: Vec<DistanceRow>,
}

/// One controller against the bound.
#[derive(Debug, Clone, Serialize)]
pub struct DistanceRow {
    /// The controller.
    pub controller: ControllerKind,
    /// Its RMS of each metric as a % change vs passive (mean over the seeds).
    pub percent: Vec<f64>,
    /// `percent − bound_percent`, percentage points of the passive RMS.
    pub distance: Vec<f64>,
    /// Whether the bound applies to the metric: the controller's other two metrics are at
    /// most passive.
    pub applies: Vec<bool>,
}

/// The distance table of `result` when its scenario is a random road of a quarter car
/// (`None` otherwise, or when the run has no passive row to compare with).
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
    let model = RoadNoiseModel::new(&spec.plant, &scenario.road, &METRICS)?;
    let points = bound::frontier(&model)?;
    let bound_rms: Vec<f64> = points.iter().enumerate().map(|(i, p)| p.rms[i]).collect();
    let bound_percent: Vec<f64> = points.iter().map(|p| p.percent_vs_passive()).collect();
    let rows = result
        .runs
        .iter()
        .filter(|r| r.controller != ControllerKind::Passive)
        .map(|run| {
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
            let distance = percent
                .iter()
                .zip(&bound_percent)
                .map(|(c, b)| c - b)
                .collect();
            let applies = (0..METRICS.len())
                .map(|i| percent.iter().enumerate().all(|(j, p)| j == i || *p <= 0.0))
                .collect();
            DistanceRow {
                controller: run.controller,
                percent,
                distance,
                applies,
            }
        })
        .collect();
    Ok(Some(BoundDistance {
        scenario: result.scenario.clone(),
        metrics: METRICS.iter().map(|m| m.to_string()).collect(),
        bound_rms,
        bound_percent,
        rows,
    }))
}

/// The table, Markdown.
pub fn table(d: &BoundDistance, s: &mut String) {
    let _ = writeln!(
        s,
        "Distance to the achievable bound on `{}` (`verify bound`: the best RMS of each metric \
         that any controller with full state, no road preview and unlimited force reaches with \
         the other two at most passive). Each cell: the controller's mean RMS change vs \
         passive, then its distance to the bound in percentage points of the passive RMS \
         (negative: below the bound — possible with road preview, or within the seeds' \
         scatter); `n/a` when the controller's other two metrics are not both at most passive, \
         so the bound says nothing about it:\n",
        d.scenario
    );
    let _ = writeln!(s, "| controller | {} |", d.metrics.join(" | "));
    let _ = writeln!(s, "|---|{}", "---:|".repeat(d.metrics.len()));
    let bound: Vec<String> = d
        .bound_rms
        .iter()
        .zip(&d.bound_percent)
        .map(|(r, p)| format!("{p:+.1}% (RMS {})", crate::report::sig4(*r)))
        .collect();
    let _ = writeln!(s, "| bound | {} |", bound.join(" | "));
    for row in &d.rows {
        let cells: Vec<String> = (0..d.metrics.len())
            .map(|i| {
                if row.applies[i] {
                    format!("{:+.1}% ({:+.1} pp)", row.percent[i], row.distance[i])
                } else {
                    format!("{:+.1}% (n/a)", row.percent[i])
                }
            })
            .collect();
        let _ = writeln!(s, "| {} | {} |", row.controller, cells.join(" | "));
    }
    s.push('\n');
}

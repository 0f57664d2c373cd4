//! The Table 1 one-at-a-time weight sweep (Figs 3–5): RMS values against each
//! swept weight, the other weights nominal, no fuzzy scheduling.
//!
//! It runs the *reference* controller (the spec's QP rebuilt here, solved with
//! clarabel) with the weights fixed at each sweep point. Reason: the sweep may
//! name either MPC controller, and the generated `mpc` module has its weights
//! compiled in (only `tsfo_mpc` has `step_with_weights`), so only the reference
//! can sweep both; one path for both keeps the figures comparable, and the
//! closed-loop cross-check (`tests/closed_loop_crosscheck.rs`) shows the
//! reference and the generated modules agree to 1e-6 at every step.

use serde::Serialize;
use spec::{Spec, SweptController};

use crate::controllers::ControllerKind;
use crate::error::{Result, VerifyError};
use crate::metrics::RunMetrics;
use crate::reference_controllers::ReferenceMpc;
use crate::sim;

/// One sweep point: the weight's value and the run's metrics.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Value of the swept weight.
    pub value: f64,
    /// Metrics of the run at that value.
    pub metrics: RunMetrics,
}

/// One swept weight.
#[derive(Debug, Clone, Serialize)]
pub struct SweepSeries {
    /// Weight name (`q1`, …, `qu`, `qdu`).
    pub weight: String,
    /// The points, in sweep order.
    pub points: Vec<SweepPoint>,
}

/// The whole sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepResult {
    /// Scenario it ran on.
    pub scenario: String,
    /// Controller whose fractional settings it used.
    pub controller: ControllerKind,
    /// One per swept weight.
    pub series: Vec<SweepSeries>,
}

/// Run the spec's sweep (`None` when it has none); `progress` is told
/// `(done, total, weight name, value)` after each run.
pub fn run(
    spec: &Spec,
    cap: Option<f64>,
    mut progress: impl FnMut(usize, usize, &str, f64),
) -> Result<Option<SweepResult>> {
    let Some(sweep) = &spec.simulation.sweep else {
        return Ok(None);
    };
    let scenario = spec
        .simulation
        .scenarios
        .get(sweep.scenario)
        .ok_or_else(|| {
            VerifyError::Spec(format!("sweep scenario {} does not exist", sweep.scenario))
        })?;
    let kind = match sweep.controller {
        SweptController::Mpc => ControllerKind::Mpc,
        SweptController::TsfoMpc => ControllerKind::TsfoMpc,
    };
    let nominal = spec.mpc.cost.weight_vector();
    let n_q = spec.mpc.cost.q.len();
    let total: usize = sweep.ranges.iter().map(|r| r.points().len()).sum();
    let mut done = 0;
    let mut series = Vec::new();
    for range in &sweep.ranges {
        let index = range.weight.index(n_q, spec.plant.m());
        let name = spec.plant.weight_name(range.weight);
        let mut points = Vec::new();
        for value in range.points() {
            let mut weights = nominal.clone();
            if let Some(slot) = weights.get_mut(index) {
                *slot = value;
            }
            let mut controller = ReferenceMpc::fixed(spec, kind, weights)?;
            let run = sim::simulate(spec, scenario, &mut controller, cap)?;
            points.push(SweepPoint {
                value,
                metrics: RunMetrics::of(spec, &run),
            });
            done += 1;
            progress(done, total, &name, value);
        }
        series.push(SweepSeries {
            weight: name,
            points,
        });
    }
    Ok(Some(SweepResult {
        scenario: scenario.name.clone(),
        controller: kind,
        series,
    }))
}

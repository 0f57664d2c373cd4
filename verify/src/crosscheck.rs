//! The step-by-step cross-check of a generated MPC controller against the
//! independent reference: at every step of a closed-loop run, the fuzzy weights
//! the controller reports are compared with an independent evaluation of the
//! spec's tables (or the nominal weights), the QP is rebuilt from the spec with
//! the reported weights and solved with clarabel, and the moves and statuses
//! must agree.

use std::fmt;

use serde::Serialize;
use spec::{Scenario, Spec};

use crate::controllers::{Controller, ControllerKind, Decision, Measurement, Status};
use crate::error::{Result, VerifyError};
use crate::fuzzy::Scheduler;
use crate::qp::Params;
use crate::reference::{RefDecision, Reference, SLACK_ACTIVE};
use crate::sim::{self, Run};

/// Relative tolerance on the applied move: `|u_gen − u_ref| ≤ U_REL · max(1, |u_ref|)`.
pub const U_REL: f64 = 1e-6;
/// Relative tolerance on each reported weight.
pub const WEIGHT_REL: f64 = 1e-9;

/// Tolerance on the move of an `f32` controller: `|u_gen − u_ref| ≤ U_REL_F32 · U_MAX`.
/// The `f32` module runs the `f64` design with constants rounded to `f32` (relative error
/// 6e-8) and `f32` arithmetic; the largest difference measured on the shipped specs is
/// 2.5e-5·U_MAX (vehicle_zoh_f32, bump_stress; printed by
/// `cargo test -p verify --test closed_loop_crosscheck f32 -- --nocapture`), 1e-4 the
/// bound the issue states.
pub const U_REL_F32: f64 = 1e-4;
/// Relative tolerance on each weight an `f32` controller reports (its fuzzy tables are
/// evaluated in `f32`: ≈ 10 roundings of ε₃₂ = 1.2e-7).
pub const WEIGHT_REL_F32: f64 = 1e-5;
/// The slack above which an `f32` controller reports `SoftConstraintsActive` (its
/// `SLACK_TOL`, see `codegen/src/precision.rs`).
pub const SLACK_ACTIVE_F32: f64 = 1e-5;

/// The agreement a generated module must reach, by its `[codegen] precision`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// Largest move error, relative to `max(1, |u_ref|)` (`f64`) or to `U_MAX` (`f32`).
    pub u: f64,
    /// Whether `u` is relative to `U_MAX` rather than to `max(1, |u_ref|)`.
    pub u_relative_to_bound: bool,
    /// Largest relative weight error.
    pub weight: f64,
    /// The generated module's soft-constraint slack threshold.
    pub slack_active: f64,
    /// How far beyond a rate bound `Δ` a returned input may move, relative to the input's
    /// bound `U_MAX`: the rounding of the module's `p ± Δ` (one operation on numbers up to
    /// `2·U_MAX`, at most `ε·U_MAX`), twice over.
    pub rate: f64,
}

impl Tolerances {
    /// The tolerances for a module emitted in `precision`.
    pub fn for_precision(precision: spec::Precision) -> Self {
        match precision {
            spec::Precision::F64 => Tolerances {
                u: U_REL,
                u_relative_to_bound: false,
                weight: WEIGHT_REL,
                slack_active: SLACK_ACTIVE,
                rate: 2.0 * f64::EPSILON,
            },
            spec::Precision::F32 => Tolerances {
                u: U_REL_F32,
                u_relative_to_bound: true,
                weight: WEIGHT_REL_F32,
                slack_active: SLACK_ACTIVE_F32,
                rate: 2.0 * f64::from(f32::EPSILON),
            },
        }
    }
}

/// The first step at which the generated controller and the reference disagree.
#[derive(Debug, Clone, Serialize)]
pub struct Disagreement {
    /// Spec name.
    pub spec: String,
    /// Scenario name.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// Controller step k (t = k·T).
    pub step: usize,
    /// What differs.
    pub what: String,
    /// Measured state.
    pub x: Vec<f64>,
    /// u(k−1).
    pub u_prev: Vec<f64>,
    /// Preview given to the controller.
    pub preview: Vec<f64>,
    /// The set-points given to the controller (its reference; empty without references).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub setpoints: Vec<f64>,
    /// Weights the reference expected (fuzzy tables or nominal).
    pub expected_weights: Vec<f64>,
    /// The generated controller's answer.
    pub generated: Decision,
    /// The reference's answer: u, status, moves, slacks.
    pub reference: Option<ReferenceAnswer>,
    /// KKT residuals of the generated and the reference answer against the QP rebuilt from
    /// the spec, when it was built: which side is off.
    pub kkt: Option<(Kkt, Kkt)>,
}

/// How far an answer `z` (moves over `input_scale`, then slacks) is from the KKT conditions
/// of `min ½zᵀHz + fᵀz s.t. Az ≤ b`, on the rows scaled to a largest entry of 1: the
/// multipliers are the least-squares fit of the stationarity on the rows within 1e-7 of
/// their bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Kkt {
    /// `‖Hz + f + Aₛᵀλ‖∞ / (1 + ‖Hz + f‖∞)`.
    pub stationarity: f64,
    /// The largest row violation (scaled rows).
    pub violation: f64,
    /// The smallest fitted multiplier (negative: not optimal; +∞ with no active row).
    pub min_multiplier: f64,
    /// The cost `J(z) = ½zᵀHz + fᵀz + J(0)`.
    pub objective: f64,
}

impl fmt::Display for Kkt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "stationarity {:.2e}, violation {:.2e}, min multiplier {:.3e}, objective {:.15e}",
            self.stationarity, self.violation, self.min_multiplier, self.objective
        )
    }
}

/// The KKT residuals of `z` for `qp` ([`Kkt`]).
pub fn kkt_residuals(qp: &crate::qp::Qp, z: &[f64]) -> Kkt {
    use nalgebra::{DMatrix, DVector};
    let z = DVector::from_column_slice(z);
    let g = &qp.h * &z + &qp.f;
    let slack = &qp.b - &qp.a * &z;
    let norm: Vec<f64> = (0..qp.a.nrows())
        .map(|i| qp.a.row(i).amax().max(f64::MIN_POSITIVE))
        .collect();
    let violation = (0..slack.len())
        .map(|i| (-slack[i] / norm[i]).max(0.0))
        .fold(0.0, f64::max);
    let active: Vec<usize> = (0..slack.len())
        .filter(|&i| (slack[i] / norm[i]).abs() <= 1e-7)
        .collect();
    let mut at = DMatrix::zeros(z.len(), active.len());
    for (c, &i) in active.iter().enumerate() {
        for k in 0..z.len() {
            at[(k, c)] = qp.a[(i, k)];
        }
    }
    let lambda = if active.is_empty() {
        DVector::zeros(0)
    } else {
        at.clone()
            .svd(true, true)
            .solve(&(-&g), 1e-14)
            .unwrap_or_else(|_| DVector::zeros(active.len()))
    };
    let r = &g + &at * &lambda;
    Kkt {
        stationarity: r.amax() / (1.0 + g.amax()),
        violation,
        min_multiplier: lambda.iter().fold(f64::INFINITY, |m, v| m.min(*v)),
        objective: qp.objective(&z),
    }
}

impl fmt::Display for Disagreement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} / {} / {} at step {}: {}",
            self.spec, self.scenario, self.controller, self.step, self.what
        )?;
        match self.u_prev.as_slice() {
            [u] => writeln!(f, "  x = {:?}, u(k-1) = {u}", self.x)?,
            all => writeln!(f, "  x = {:?}, u(k-1) = {all:?}", self.x)?,
        }
        writeln!(f, "  preview = {:?}", self.preview)?;
        if !self.setpoints.is_empty() {
            writeln!(f, "  set-points = {:?}", self.setpoints)?;
        }
        writeln!(
            f,
            "  weights: generated {:?}, expected {:?}",
            self.generated.weights, self.expected_weights
        )?;
        let g = &self.generated;
        writeln!(
            f,
            "  generated: u = {}, {:?}, moves {:?}, slack {:?}",
            inputs(&g.u),
            g.status,
            g.moves,
            g.slack
        )?;
        match &self.reference {
            Some(r) => write!(
                f,
                "  reference: u = {}, {:?}, moves {:?}, slack {:?}",
                inputs(&r.u),
                r.status,
                r.moves,
                r.slack
            )?,
            None => write!(f, "  reference: not computed")?,
        }
        if let Some((g, r)) = &self.kkt {
            write!(
                f,
                "\n  KKT of the rebuilt QP: generated {g}\n                        reference {r}"
            )?;
        }
        Ok(())
    }
}

/// What the reference answered at a disagreement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceAnswer {
    /// The inputs to apply.
    pub u: Vec<f64>,
    /// Why.
    pub status: Status,
    /// The optimal moves, move by move.
    pub moves: Vec<f64>,
    /// The slacks.
    pub slack: Vec<f64>,
}

/// Inputs for a message: the number alone for one input.
fn inputs(u: &[f64]) -> String {
    match u {
        [one] => one.to_string(),
        all => format!("{all:?}"),
    }
}

/// What a cross-checked run found.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    /// Steps compared.
    pub steps: usize,
    /// Largest move error in the unit of [`Tolerances::u`]: `|u_gen − u_ref| / max(1, |u_ref|)`
    /// (`f64`) or `|u_gen − u_ref| / U_MAX` (`f32`).
    pub worst_u_error: f64,
    /// Largest relative weight error.
    pub worst_weight_error: f64,
    /// Steps whose statuses differed only by a slack within a factor 10 of the
    /// threshold (Optimal vs SoftConstraintsActive), accepted as agreement.
    pub borderline: usize,
    /// Agreed steps per status, in [`Status::ALL`] order.
    pub statuses: [usize; 5],
}

/// The checker for one MPC controller of one spec.
#[derive(Debug, Clone)]
pub struct CrossCheck {
    spec: String,
    kind: ControllerKind,
    reference: Reference,
    scheduler: Option<Scheduler>,
    nominal: Vec<f64>,
    /// The agreement required (by the module's precision).
    pub tolerances: Tolerances,
    /// Running summary.
    pub summary: Summary,
}

impl CrossCheck {
    /// The checker of the `mpc` or `tsfo_mpc` controller of `spec`.
    pub fn new(spec: &Spec, kind: ControllerKind) -> Result<Self> {
        let fuzzy = crate::reference::mpc_controller(spec, kind)?.fuzzy;
        Ok(CrossCheck {
            spec: spec.name.clone(),
            kind,
            reference: Reference::new(spec, kind)?,
            scheduler: if fuzzy { Scheduler::new(spec) } else { None },
            nominal: spec.mpc.cost.weight_vector(),
            tolerances: Tolerances::for_precision(spec.codegen.precision),
            summary: Summary::default(),
        })
    }

    /// The weights the controller should have used at `m`.
    pub fn expected_weights(&self, m: &Measurement<'_>) -> Vec<f64> {
        match &self.scheduler {
            Some(s) => s.weights(m.x, m.u_prev),
            None => self.nominal.clone(),
        }
    }

    /// Compare one step; `scenario` and `k` only label the report.
    pub fn check(
        &mut self,
        scenario: &str,
        k: usize,
        m: &Measurement<'_>,
        d: &Decision,
    ) -> Result<()> {
        let expected = self.expected_weights(m);
        let fail = |what: String, reference: Option<&RefDecision>| {
            VerifyError::Disagreement(Box::new(Disagreement {
                spec: self.spec.clone(),
                scenario: scenario.to_string(),
                controller: self.kind,
                step: k,
                what,
                x: m.x.to_vec(),
                u_prev: m.u_prev.to_vec(),
                preview: m.preview.to_vec(),
                setpoints: m.reference.to_vec(),
                expected_weights: expected.clone(),
                generated: d.clone(),
                reference: reference.map(|r| ReferenceAnswer {
                    u: r.u.clone(),
                    status: r.status,
                    moves: r.moves.clone(),
                    slack: r.slack.clone(),
                }),
                kkt: reference.and_then(|r| {
                    let qp = r.qp.as_ref()?;
                    // the moves applied first (`u`), then the rest of the sequence
                    let scale = &self.reference.setup.input_scale;
                    let z = |u: &[f64], moves: &[f64], slack: &[f64]| -> Vec<f64> {
                        let first = u.len().min(moves.len());
                        (u[..first].iter().chain(&moves[first..]))
                            .enumerate()
                            .map(|(v, m)| m / scale[v % scale.len().max(1)])
                            .chain(slack.iter().copied())
                            .collect()
                    };
                    let zg = z(&d.u, &d.moves, &d.slack);
                    let zr = z(&r.moves, &r.moves, &r.slack);
                    (zg.len() == qp.h.nrows() && zr.len() == qp.h.nrows())
                        .then(|| (kkt_residuals(qp, &zg), kkt_residuals(qp, &zr)))
                }),
            }))
        };
        let finite_input =
            m.x.iter()
                .chain(m.preview)
                .chain(m.u_prev)
                .chain(m.reference)
                .all(|v| v.is_finite());
        if finite_input {
            if d.weights.len() != expected.len() {
                return Err(fail(
                    format!(
                        "{} weights reported, {} expected",
                        d.weights.len(),
                        expected.len()
                    ),
                    None,
                ));
            }
            let mut worst = 0.0f64;
            for (g, e) in d.weights.iter().zip(&expected) {
                let err = (g - e).abs() / e.abs().max(1.0);
                worst = worst.max(if err.is_nan() { f64::INFINITY } else { err });
            }
            if worst > self.tolerances.weight {
                return Err(fail(
                    format!("fuzzy weights differ (relative error {worst:.3e})"),
                    None,
                ));
            }
            self.summary.worst_weight_error = self.summary.worst_weight_error.max(worst);
        }
        let u_max = self.reference.setup.input_max.clone();
        if d.u.len() != u_max.len() {
            return Err(fail(
                format!("{} inputs answered for {}", d.u.len(), u_max.len()),
                None,
            ));
        }
        for (r, (u, max)) in d.u.iter().zip(&u_max).enumerate() {
            if u.is_nan() || u.abs() > *max {
                let which = if u_max.len() == 1 {
                    String::new()
                } else {
                    format!(" of input {r}")
                };
                return Err(fail(
                    format!("|u| = {}{which} exceeds the bound {max}", u.abs()),
                    None,
                ));
            }
        }
        // the rate bounds, from the previous input clamped to its bound
        if let Some(delta) = &self.reference.setup.rate_max
            && m.u_prev.iter().all(|u| !u.is_nan())
        {
            let start = self.reference.setup.rate_start(m.u_prev);
            for (r, ((u, p), max)) in d.u.iter().zip(&start).zip(&u_max).enumerate() {
                let allowed = delta[r] + self.tolerances.rate * max;
                if (u - p).abs() > allowed {
                    return Err(fail(
                        format!(
                            "|u − u_prev| = {} of input {r} exceeds the rate bound {}",
                            (u - p).abs(),
                            delta[r]
                        ),
                        None,
                    ));
                }
            }
        }
        let weights = if finite_input {
            d.weights.as_slice()
        } else {
            expected.as_slice()
        };
        let p = Params {
            x: m.x,
            u_prev: m.u_prev,
            preview: m.preview,
            weights,
            reference: m.reference,
        };
        let r = self.reference.step(&p)?;
        let err =
            d.u.iter()
                .zip(&r.u)
                .zip(&u_max)
                .map(|((g, e), max)| {
                    let scale = if self.tolerances.u_relative_to_bound {
                        *max
                    } else {
                        e.abs().max(1.0)
                    };
                    let err = (g - e).abs() / scale;
                    if err.is_nan() { f64::INFINITY } else { err }
                })
                .fold(0.0f64, f64::max);
        if err.is_nan() || err > self.tolerances.u {
            return Err(fail(
                format!("moves differ (relative error {err:.3e})"),
                Some(&r),
            ));
        }
        // the reachability flag, where the steady state is not on a bound to the rounding of
        // the module's `|U r| ≤ U_MAX`
        if let Some(t) = &self.reference.setup.target {
            let n = self.reference.setup.reference_len().min(m.reference.len());
            let margin = t.margin(&m.reference[..n], &u_max);
            let clear = margin.is_nan() || margin.abs() > self.tolerances.weight;
            if clear && d.reachable != r.reachable {
                return Err(fail(
                    format!(
                        "reachable {} vs reference {} (margin {margin:.3e})",
                        d.reachable, r.reachable
                    ),
                    Some(&r),
                ));
            }
        }
        if d.status != r.status {
            if !borderline(d, &r, self.tolerances.slack_active) {
                return Err(fail(
                    format!("status {:?} vs reference {:?}", d.status, r.status),
                    Some(&r),
                ));
            }
            self.summary.borderline += 1;
        }
        self.summary.worst_u_error = self.summary.worst_u_error.max(err);
        self.summary.steps += 1;
        if let Some(i) = Status::ALL.iter().position(|s| *s == d.status) {
            self.summary.statuses[i] += 1;
        }
        Ok(())
    }
}

/// Optimal vs SoftConstraintsActive decided by a slack within a factor 10 of the larger of
/// the two sides' thresholds (the reference's `SLACK_ACTIVE`, the module's `slack_active`).
fn borderline(d: &Decision, r: &RefDecision, slack_active: f64) -> bool {
    let soft = [Status::Optimal, Status::SoftConstraintsActive];
    let max = |s: &[f64]| s.iter().fold(0.0f64, |m, v| m.max(*v));
    let limit = 10.0 * slack_active.max(SLACK_ACTIVE);
    soft.contains(&d.status)
        && soft.contains(&r.status)
        && max(&d.slack) <= limit
        && max(&r.slack) <= limit
}

/// Run `controller` (an MPC) on `scenario`, cross-checking every step; stops at
/// the first disagreement (returned as [`VerifyError::Disagreement`]).
pub fn run(
    spec: &Spec,
    scenario: &Scenario,
    controller: &mut dyn Controller,
    cap: Option<f64>,
) -> Result<(Run, Summary)> {
    let mut check = CrossCheck::new(spec, controller.kind())?;
    let run = sim::simulate_with(spec, scenario, controller, cap, |k, m, d| {
        check.check(&scenario.name, k, m, d)
    })?;
    Ok((run, check.summary))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::paper_vehicle;
    use crate::reference_controllers::ReferenceMpc;

    /// A controller that adds `bias` N to the reference move, or reports one weight wrong.
    struct Tampered {
        inner: ReferenceMpc,
        bias: f64,
        weight_bias: f64,
        from_step: usize,
        k: usize,
    }

    impl Controller for Tampered {
        fn kind(&self) -> ControllerKind {
            self.inner.kind()
        }
        fn weight_names(&self) -> Vec<String> {
            self.inner.weight_names()
        }
        fn reset(&mut self) {
            self.k = 0;
        }
        fn step(&mut self, m: &Measurement<'_>) -> Decision {
            let mut d = self.inner.step(m);
            if self.k >= self.from_step {
                d.u[0] += self.bias;
                d.weights[0] += self.weight_bias;
            }
            self.k += 1;
            d
        }
    }

    fn tampered(kind: ControllerKind, bias: f64, weight_bias: f64) -> Tampered {
        let inner = ReferenceMpc::new(&paper_vehicle(), kind).unwrap();
        Tampered {
            inner,
            bias,
            weight_bias,
            from_step: 60,
            k: 0,
        }
    }

    /// The reference agrees with itself (the plumbing works end to end) …
    #[test]
    fn untampered_reference_passes() {
        let spec = paper_vehicle();
        for kind in [ControllerKind::Mpc, ControllerKind::TsfoMpc] {
            let mut c = tampered(kind, 0.0, 0.0);
            let (run, summary) =
                run(&spec, &spec.simulation.scenarios[0], &mut c, Some(1.5)).unwrap();
            assert_eq!(summary.steps, run.decisions.len());
            assert_eq!(summary.worst_u_error, 0.0);
        }
    }

    /// … and a controller that is off by 0.01 N, or uses a wrong weight, is caught
    /// at the first tampered step.
    #[test]
    fn tampered_moves_and_weights_are_caught() {
        let spec = paper_vehicle();
        let sc = &spec.simulation.scenarios[0];
        for (bias, wbias) in [(0.01, 0.0), (0.0, 1e-6)] {
            let mut c = tampered(ControllerKind::TsfoMpc, bias, wbias);
            match run(&spec, sc, &mut c, Some(1.5)) {
                Err(VerifyError::Disagreement(d)) => {
                    assert_eq!(d.step, 60, "{d}");
                    assert!(d.to_string().contains("step 60"));
                    // a move disagreement shows both answers' KKT residuals: the tampered
                    // side is the one off stationarity
                    if bias != 0.0 {
                        let (g, r) = d.kkt.expect("KKT residuals of a move disagreement");
                        assert!(g.stationarity > 1e3 * r.stationarity, "{d}");
                        assert!(d.to_string().contains("KKT of the rebuilt QP"), "{d}");
                    }
                }
                other => panic!("not caught: {:?}", other.map(|r| r.1)),
            }
        }
    }
}

//! Controllers built from the spec alone (no generated code): the reference MPC
//! (clarabel on the rebuilt QP, fuzzy weights from [`crate::fuzzy`]) and the
//! reference LQR ([`crate::lqr`]). The sweep runs these; `verify report
//! --reference` runs a spec that has no generated module.

use nalgebra::{DMatrix, DVector};
use spec::Spec;

use crate::controllers::{Controller, ControllerKind, Decision, Measurement, Status};
use crate::error::{Result, VerifyError};
use crate::fuzzy::Scheduler;
use crate::qp::Params;
use crate::reference::Reference;

/// Reference MPC: fixed weights, or the fuzzy scheduler's when it has one.
#[derive(Debug, Clone)]
pub struct ReferenceMpc {
    /// The kind it reports (the QP is that of `reference`'s controller).
    kind: ControllerKind,
    reference: Reference,
    weights: Vec<f64>,
    scheduler: Option<Scheduler>,
    names: Vec<String>,
}

impl ReferenceMpc {
    /// The spec's `mpc` / `tsfo_mpc` controller (scheduled when it is fuzzy).
    pub fn new(spec: &Spec, kind: ControllerKind) -> Result<Self> {
        let reference = Reference::new(spec, kind)?;
        let fuzzy = crate::reference::mpc_controller(spec, kind)?.fuzzy;
        Ok(ReferenceMpc {
            kind,
            reference,
            weights: spec.mpc.cost.weight_vector(),
            scheduler: if fuzzy { Scheduler::new(spec) } else { None },
            names: weight_names(spec),
        })
    }

    /// The same controller with the weights held at `weights` (no scheduling).
    pub fn fixed(spec: &Spec, kind: ControllerKind, weights: Vec<f64>) -> Result<Self> {
        let mut c = Self::new(spec, kind)?;
        c.weights = weights;
        c.scheduler = None;
        Ok(c)
    }

    /// The ablation of the fuzzy layer ([`ControllerKind::TsfoFixed`]): the spec's
    /// `tsfo_mpc` with its weights held at the fuzzy layer's choice at rest (`x = 0`,
    /// `u_prev = 0`); `None` when `tsfo_mpc` is absent or not fuzzy.
    pub fn unscheduled(spec: &Spec) -> Result<Option<Self>> {
        let fuzzy = spec.controllers.tsfo_mpc.is_some_and(|c| c.fuzzy);
        let Some(scheduler) = Scheduler::new(spec).filter(|_| fuzzy) else {
            return Ok(None);
        };
        let rest = scheduler.weights(
            &vec![0.0; spec.plant.states.len()],
            &vec![0.0; spec.plant.m()],
        );
        let mut c = Self::fixed(spec, ControllerKind::TsfoMpc, rest)?;
        c.kind = ControllerKind::TsfoFixed;
        Ok(Some(c))
    }
}

/// `q1 … qN`, then `qu`, `qdu` of each input (`qu_<input>` with several), as the spec names
/// them.
pub fn weight_names(spec: &Spec) -> Vec<String> {
    spec::Weight::all(spec.mpc.cost.q.len(), spec.plant.m())
        .into_iter()
        .map(|w| spec.plant.weight_name(w))
        .collect()
}

impl Controller for ReferenceMpc {
    fn kind(&self) -> ControllerKind {
        self.kind
    }
    fn weight_names(&self) -> Vec<String> {
        self.names.clone()
    }
    fn reset(&mut self) {}
    /// A solver failure (not infeasibility) is reported as `IterationLimit`, u = 0.
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let weights = match &self.scheduler {
            Some(s) if m.x.iter().all(|v| v.is_finite()) => s.weights(m.x, m.u_prev),
            _ => self.weights.clone(),
        };
        let p = Params {
            x: m.x,
            u_prev: m.u_prev,
            preview: m.preview,
            weights: &weights,
            reference: m.reference,
        };
        match self.reference.step(&p) {
            Ok(d) => Decision {
                u: d.u,
                status: d.status,
                iterations: d.iterations,
                weights,
                moves: d.moves,
                slack: d.slack,
                estimate: Vec::new(),
                reachable: d.reachable,
            },
            Err(_) => Decision {
                weights,
                ..Decision::force(vec![0.0; m.u_prev.len()], Status::IterationLimit)
            },
        }
    }
}

/// Reference LQR: `u = clamp(−K x, ±u_max)` with K from [`crate::lqr::gain`], every input
/// clamped to its own bound — and, with `input_rate_max`, to within `Δ = input_rate_max · T`
/// of `u_prev` (a `u_prev` outside its bound: `InvalidInput`, the reachable input nearest 0).
/// With references, `u = ū − K (x − x̄)` at the steady state of the measurement's first `nr`
/// reference numbers ([`verify_reference::target`]).
#[derive(Debug, Clone)]
pub struct ReferenceLqr {
    k: DMatrix<f64>,
    u_max: Vec<f64>,
    rate_max: Option<Vec<f64>>,
    target: Option<verify_reference::target::Target>,
}

impl ReferenceLqr {
    /// The spec's LQR.
    pub fn new(spec: &Spec) -> Result<Self> {
        let k = crate::lqr::gain(spec)?;
        let u_max = spec.mpc.constraints.input_max.clone();
        if u_max.len() != k.nrows() {
            return Err(VerifyError::Spec(format!(
                "{} input bounds for an LQR of {} inputs",
                u_max.len(),
                k.nrows()
            )));
        }
        let rate_max = spec
            .mpc
            .constraints
            .input_rate_max
            .as_ref()
            .map(|r| r.iter().map(|v| v * spec.sampling.t).collect());
        let model = verify_reference::discrete::Lti::continuous(&spec.plant)?
            .discretize(spec.sampling.t, spec.sampling.discretization);
        let target = verify_reference::target::Target::new(spec, &model)?;
        Ok(ReferenceLqr {
            k,
            u_max,
            rate_max,
            target,
        })
    }
}

impl Controller for ReferenceLqr {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Lqr
    }
    fn weight_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn reset(&mut self) {}
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let inputs = self.u_max.len();
        let prev_bad = self.rate_max.is_some()
            && (m.u_prev.len() != inputs
                || m.u_prev
                    .iter()
                    .zip(&self.u_max)
                    .any(|(u, max)| u.is_nan() || u.abs() > *max));
        // the first `nr` numbers of the reference (0 without references)
        let nr = self.target.as_ref().map_or(0, |t| t.nr());
        let reference = m.reference.get(..nr);
        let reference_bad = reference.is_none_or(|r| r.iter().any(|v| !v.is_finite()));
        let bad = m.x.len() != self.k.ncols()
            || m.x.iter().any(|v| !v.is_finite())
            || prev_bad
            || reference_bad;
        // as the module: from the reference alone, whatever the state
        let reachable = match (&self.target, reference) {
            (None, _) => true,
            (Some(t), Some(r)) => !reference_bad && t.reachable(r, &self.u_max),
            (Some(_), None) => false,
        };
        let u: Vec<f64> = match (&self.target, reference) {
            _ if bad => vec![0.0; inputs],
            (Some(t), Some(r)) => {
                let r = DVector::from_column_slice(r);
                let (x_ss, u_ss) = (&t.x * &r, &t.u * &r);
                let u = &u_ss - &self.k * (DVector::from_column_slice(m.x) - x_ss);
                u.iter().copied().collect()
            }
            _ => {
                let u = -(&self.k * DVector::from_column_slice(m.x));
                u.iter().copied().collect()
            }
        };
        // an overflow (a reference too large for the gain) is invalid, as in the module
        let bad = bad || u.iter().any(|v| !v.is_finite());
        let u = if bad { vec![0.0; inputs] } else { u };
        let u = (0..inputs)
            .map(|r| {
                let max = self.u_max[r];
                let mut v = u[r].clamp(-max, max);
                if let (Some(delta), Some(&prev)) = (&self.rate_max, m.u_prev.get(r))
                    && !prev.is_nan()
                {
                    let p = prev.clamp(-max, max);
                    v = v.clamp((p - delta[r]).max(-max), (p + delta[r]).min(max));
                }
                v
            })
            .collect();
        let status = if bad {
            Status::InvalidInput
        } else {
            Status::Optimal
        };
        Decision {
            reachable,
            ..Decision::force(u, status)
        }
    }
}

/// Every controller of `spec`, built from the spec alone, in table order.
pub fn reference_controllers(spec: &Spec) -> Result<Vec<Box<dyn Controller>>> {
    let mut list: Vec<Box<dyn Controller>> = Vec::new();
    if spec.controllers.lqr.is_some() {
        list.push(Box::new(ReferenceLqr::new(spec)?));
    }
    for (kind, present) in [
        (ControllerKind::Mpc, spec.controllers.mpc.is_some()),
        (ControllerKind::TsfoMpc, spec.controllers.tsfo_mpc.is_some()),
    ] {
        if present {
            list.push(Box::new(ReferenceMpc::new(spec, kind)?));
        }
    }
    Ok(list)
}

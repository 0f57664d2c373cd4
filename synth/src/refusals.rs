//! Every reason synthesis refuses a spec, each tied to the spec key it comes from.
//!
//! [`crate::synthesize`] stops at the first refusal. To report them all, each
//! controller the spec asks for is synthesized on its own (the others and the sweep
//! removed); every distinct refusal is kept, with the key of the spec that decides it.

use crate::error::SynthError;
use spec::{PlantKind, Spec};

/// One refusal and where in the spec it belongs.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// The dotted spec key to point at (e.g. `controllers.lqr`).
    pub key: String,
    /// The refusal.
    pub error: SynthError,
    /// What to change.
    pub hint: String,
}

/// Every refusal of `spec`, `first` (what [`crate::synthesize`] returned) included.
pub fn refusals(spec: &Spec, first: SynthError) -> Vec<Refusal> {
    let mut found: Vec<Refusal> = Vec::new();
    let mut add = |controller: Option<&str>, error: SynthError| {
        if !found.iter().any(|r| r.error == error) {
            found.push(locate(spec, controller, error));
        }
    };
    for (name, alone) in single_controller_specs(spec) {
        if let Err(e) = crate::synthesize(&alone, "") {
            add(Some(name), e);
        }
    }
    add(None, first);
    found
}

/// The spec with only one of its controllers (and no sweep), for each controller.
fn single_controller_specs(spec: &Spec) -> Vec<(&'static str, Spec)> {
    let only = |lqr: bool, mpc: bool, tsfo: bool| {
        let mut s = spec.clone();
        s.controllers.passive = false;
        s.simulation.sweep = None;
        if !lqr {
            s.controllers.lqr = None;
        }
        if !mpc {
            s.controllers.mpc = None;
        }
        if !tsfo {
            s.controllers.tsfo_mpc = None;
        }
        s
    };
    let mut out = Vec::new();
    if spec.controllers.lqr.is_some() {
        out.push(("lqr", only(true, false, false)));
    }
    if spec.controllers.mpc.is_some() {
        out.push(("mpc", only(false, true, false)));
    }
    if spec.controllers.tsfo_mpc.is_some() {
        out.push(("tsfo_mpc", only(false, false, true)));
    }
    out
}

/// The key and hint of `error`, found while synthesizing `controller` alone (`None`: the
/// whole spec).
fn locate(spec: &Spec, controller: Option<&str>, error: SynthError) -> Refusal {
    let plant_key = match spec.plant.kind {
        PlantKind::StateSpace => "plant.b",
        PlantKind::QuarterCar(_) | PlantKind::HalfCar(_) | PlantKind::FullCar(_) => "plant",
    };
    let (key, hint) = match &error {
        SynthError::IndefiniteHessian { controller, .. } => (
            format!("controllers.{controller}.scheme"),
            format!(
                "the step weights of [controllers.{controller}] (`scheme`, `alpha1`, `alpha2`) \
                 and the weights of [mpc.cost] and [fuzzy] decide the Hessian; `scheme = \"window\"` \
                 keeps every step weight positive"
            ),
        ),
        SynthError::LqrNotConverged { .. } | SynthError::LqrUnstable { .. } => (
            "controllers.lqr".to_string(),
            "check the weights `q`, `r` of [controllers.lqr] and the plant's parameters \
             (masses, stiffnesses): the Riccati equation needs a stabilizable, well-scaled model"
                .to_string(),
        ),
        SynthError::PrecisionUnsafe { .. } => (
            "codegen.precision".to_string(),
            "keep `precision = \"f64\"`, or rescale the outputs (`output_scale`) or the input \
             (`input_scale`) so that H is better conditioned"
                .to_string(),
        ),
        SynthError::MissingFuzzy { controller } => (
            format!("controllers.{controller}.fuzzy"),
            "add a [fuzzy] section or set `fuzzy = false`".to_string(),
        ),
        SynthError::Unstabilizable { .. } => (
            plant_key.to_string(),
            "the input column of the plant (`b` of a state-space plant) must reach every mode \
             that does not decay"
                .to_string(),
        ),
        SynthError::Unobservable { .. } => (
            "estimator.measured".to_string(),
            "measure an output that depends on the modes named (a position or deflection for a \
             mode a velocity or acceleration sensor cannot tell from rest)"
                .to_string(),
        ),
        SynthError::Target { .. } => (
            "mpc.cost.reference".to_string(),
            "reference outputs the inputs can hold at any value in steady state (a position or a \
             deflection, not a velocity of a plant with a spring)"
                .to_string(),
        ),
        SynthError::ReferenceRange { index, .. } => (
            match index {
                Some(k) => format!("mpc.cost.reference_range[{k}]"),
                None => "mpc.cost.reference_range".to_string(),
            },
            "narrow the range to references whose steady state the inputs can hold, or raise \
             `mpc.constraints.input_max`"
                .to_string(),
        ),
        SynthError::Estimator { .. } => (
            "estimator".to_string(),
            "give process noise (`disturbance_std`, `state_noise_std`) on every mode that does \
             not decay, and measure outputs that see them"
                .to_string(),
        ),
        SynthError::OutputBound { index, high, .. } => (
            format!("mpc.constraints.output[{index}].max"),
            if high.is_finite() {
                "the constraint's rows are gain/max times the predicted output: a bound this \
                 small overflows them, and a hard bound this large makes their row scales \
                 overflow"
                    .to_string()
            } else {
                "the constraint's rows are gain/max times the predicted output: a bound this \
                 small overflows them"
                    .to_string()
            },
        ),
        SynthError::ScenarioRange { index, key, .. } => (
            format!("simulation.scenario[{index}].{key}"),
            "the passive response is linear in the scenario's size (its disturbance, road and \
             initial state): scale it down to the usable value, or shorten `duration` if the \
             passive plant is unstable"
                .to_string(),
        ),
        SynthError::Dimension { what, .. }
        | SynthError::NotFinite { what }
        | SynthError::Singular { what } => {
            let lower = what.to_lowercase();
            let key = if lower.contains("fuzzy") {
                "fuzzy".to_string()
            } else if lower.contains("lqr") || controller == Some("lqr") {
                "controllers.lqr".to_string()
            } else if let Some(c) = controller {
                format!("controllers.{c}")
            } else {
                "plant".to_string()
            };
            (
                key,
                "the plant's parameters, the sampling period and the weights decide these \
                 numbers: look for extreme values"
                    .to_string(),
            )
        }
    };
    Refusal { key, error, hint }
}

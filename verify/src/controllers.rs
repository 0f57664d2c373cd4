//! The controllers a closed-loop run can drive: passive, the reference MPC
//! (clarabel), and the generated modules — any controller of any module, through
//! the interface every emitted controller implements (`synth_runtime::Controller`,
//! `codegen/API.md`) — behind one object-safe [`Controller`] trait: [`generated()`],
//! and [`tsfo_fixed`] for the ablation of the fuzzy layer.

use serde::Serialize;
use synth_runtime::{Kind, Real, Scheduled};

pub use verify_reference::kind::{ControllerKind, Status};

/// What a controller sees at a sampling instant.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// Measured state x(k).
    pub x: &'a [f64],
    /// Inputs applied over the last sample, u(k−1), one per plant input.
    pub u_prev: &'a [f64],
    /// Disturbance preview `w(k … k+Np−1)`, step by step (`preview[j·d + q]`: disturbance
    /// `q` at step `k + j`; always filled, from the controller's preview source; read by the
    /// controllers whose QP has a preview).
    pub preview: &'a [f64],
    /// The plant's outputs at the sampling instant, `C x + D u(k−1) + E w`, noise-free: what
    /// its sensors read before the new input is applied (`estimation::Sensors` adds their
    /// noise; empty where a caller does not simulate a plant).
    pub outputs: &'a [f64],
    /// The reference of each referenced output (`[mpc.cost] reference`) now, or with a
    /// reference preview `r(k) … r(k+Np−1)` step by step (`reference[j·nr + i]`: output `i`
    /// at step `k + j`); empty for a spec without references (a controller without them
    /// ignores it; the LQR reads the first `nr`).
    pub reference: &'a [f64],
}

/// What a controller answered.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decision {
    /// Inputs to apply now, one per plant input.
    pub u: Vec<f64>,
    /// Why.
    pub status: Status,
    /// QP iterations (0 for passive and LQR).
    pub iterations: u32,
    /// Weights used, `[q1 … qN, qu…, qdu…]` (empty for passive and LQR).
    pub weights: Vec<f64>,
    /// Whole move sequence, move by move (empty for passive and LQR).
    pub moves: Vec<f64>,
    /// Slacks (empty for passive and LQR).
    pub slack: Vec<f64>,
    /// The state estimate the controller acted on, when it measures outputs through an
    /// estimator (`crate::estimation::OutputFeedback`; empty when it measures the state).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub estimate: Vec<f64>,
    /// Whether the steady state of the reference is within the input bounds (always true
    /// without references).
    #[serde(skip_serializing_if = "is_true")]
    pub reachable: bool,
}

fn is_true(b: &bool) -> bool {
    *b
}

impl Decision {
    /// Plain inputs with no QP behind them.
    pub fn force(u: Vec<f64>, status: Status) -> Self {
        Decision {
            u,
            status,
            iterations: 0,
            weights: Vec::new(),
            moves: Vec::new(),
            slack: Vec::new(),
            estimate: Vec::new(),
            reachable: true,
        }
    }
}

/// A controller driven by the closed-loop simulator.
pub trait Controller {
    /// Which controller this is.
    fn kind(&self) -> ControllerKind;
    /// Names of the weights it reports (`q1 …, qu, qdu`; empty without a QP).
    fn weight_names(&self) -> Vec<String>;
    /// Forget all history (warm start, previous working set).
    fn reset(&mut self);
    /// One sampling instant.
    fn step(&mut self, m: &Measurement<'_>) -> Decision;
    /// The preview source the simulator builds `W` from for it, when it is not the spec's
    /// (`mpc.preview`): a row that compares preview sources.
    fn preview_source(&self) -> Option<spec::PreviewSource> {
        None
    }
    /// What its rows are called when it is not the spec's controller itself (a comparison
    /// row: `mpc, preview none`); `None`: its kind's name.
    fn label(&self) -> Option<String> {
        None
    }
}

/// A controller run with another preview source than the spec's (`verify report`'s rows that
/// compare what a car's MPC gains from the wheelbase preview against none and a look-ahead
/// sensor): the same controller, fed the `W` of `source`.
pub struct WithPreview {
    inner: Box<dyn Controller>,
    source: spec::PreviewSource,
    label: String,
}

impl WithPreview {
    /// `inner`, fed the preview of `source`; its rows are labelled `<kind>, preview
    /// <source>`, followed by ` (reference)` when `reference` (the controller is the
    /// independent reference, not a generated module).
    pub fn new(inner: Box<dyn Controller>, source: spec::PreviewSource, reference: bool) -> Self {
        let label = format!(
            "{}, preview {}{}",
            inner.kind(),
            source.key(),
            if reference { " (reference)" } else { "" }
        );
        WithPreview {
            inner,
            source,
            label,
        }
    }
}

impl Controller for WithPreview {
    fn kind(&self) -> ControllerKind {
        self.inner.kind()
    }
    fn weight_names(&self) -> Vec<String> {
        self.inner.weight_names()
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        self.inner.step(m)
    }
    fn preview_source(&self) -> Option<spec::PreviewSource> {
        Some(self.source)
    }
    fn label(&self) -> Option<String> {
        Some(self.label.clone())
    }
}

/// The passive suspension: u = 0, every one of its `m` inputs.
#[derive(Debug, Clone, Copy)]
pub struct Passive {
    /// Number of plant inputs.
    pub m: usize,
}

impl Default for Passive {
    fn default() -> Self {
        Passive { m: 1 }
    }
}

impl Controller for Passive {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Passive
    }
    fn weight_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn reset(&mut self) {}
    fn step(&mut self, _: &Measurement<'_>) -> Decision {
        Decision::force(vec![0.0; self.m], Status::Optimal)
    }
}

/// The report's [`Status`] of a generated controller's `synth_runtime::Status` (the same
/// variants: the reference, which defines [`Status`], depends on nothing under test).
pub fn status(s: synth_runtime::Status) -> Status {
    match s {
        synth_runtime::Status::Optimal => Status::Optimal,
        synth_runtime::Status::SoftConstraintsActive => Status::SoftConstraintsActive,
        synth_runtime::Status::Infeasible => Status::Infeasible,
        synth_runtime::Status::IterationLimit => Status::IterationLimit,
        synth_runtime::Status::InvalidInput => Status::InvalidInput,
    }
}

/// The [`ControllerKind`] of a generated controller's law.
pub fn kind(k: Kind) -> ControllerKind {
    match k {
        Kind::Lqr => ControllerKind::Lqr,
        Kind::Mpc => ControllerKind::Mpc,
        Kind::TsfoMpc => ControllerKind::TsfoMpc,
    }
}

/// A generated controller `C` (any module's `lqr`, `mpc` or `tsfo_mpc`) as a [`Controller`],
/// called as an embedding crate calls it: the measurement rounded to `C::Real`
/// (`Real::from_f64`), the input from [`synth_runtime::Controller::tracking_input`] (the first
/// `C::N_PREVIEW` samples of the preview, the first `C::N_REFERENCE` of the reference), the answer read through
/// [`synth_runtime::Decision`]. A measurement that does not fit the module (a state of
/// another length, a preview too short) gives `u = 0`, [`Status::InvalidInput`].
pub struct Generated<C: synth_runtime::Controller> {
    controller: C,
    /// The measurement in `C::Real` (reused from step to step).
    x: Vec<C::Real>,
    u_prev: Vec<C::Real>,
    preview: Vec<C::Real>,
    reference: Vec<C::Real>,
}

impl<C: synth_runtime::Controller> Generated<C> {
    /// `controller` (e.g. `suv::mpc::Controller::new()`) as a [`Controller`].
    pub fn new(controller: C) -> Self {
        Generated {
            controller,
            x: Vec::new(),
            u_prev: Vec::new(),
            preview: Vec::new(),
            reference: Vec::new(),
        }
    }

    /// The module's input of `m`, or `None` when `m` does not fit it.
    fn input(&mut self, m: &Measurement<'_>) -> Option<C::Input> {
        let from_f64 = |v: &f64| C::Real::from_f64(*v);
        self.x.clear();
        self.x.extend(m.x.iter().map(from_f64));
        self.u_prev.clear();
        self.u_prev.extend(m.u_prev.iter().map(from_f64));
        self.preview.clear();
        self.preview
            .extend(m.preview.iter().take(C::N_PREVIEW).map(from_f64));
        self.reference.clear();
        self.reference
            .extend(m.reference.iter().take(C::N_REFERENCE).map(from_f64));
        C::tracking_input(&self.x, &self.u_prev, &self.reference, &self.preview)
    }
}

/// What a generated controller answered, in the simulator's terms.
fn decision<T: Real>(out: &impl synth_runtime::Decision<T>) -> Decision {
    Decision {
        u: to_f64s(out.u()),
        status: status(out.status()),
        iterations: out.iterations(),
        weights: to_f64s(out.weights()),
        moves: to_f64s(out.moves()),
        slack: to_f64s(out.slack()),
        estimate: Vec::new(),
        reachable: out.reachable(),
    }
}

/// A module's values as `f64`.
fn to_f64s<T: Real>(v: &[T]) -> Vec<f64> {
    v.iter().map(|x| x.to_f64()).collect()
}

fn weight_names<C: synth_runtime::Controller>() -> Vec<String> {
    C::WEIGHT_NAMES.iter().map(|s| s.to_string()).collect()
}

impl<C: synth_runtime::Controller> Controller for Generated<C> {
    fn kind(&self) -> ControllerKind {
        kind(C::KIND)
    }
    fn weight_names(&self) -> Vec<String> {
        weight_names::<C>()
    }
    fn reset(&mut self) {
        self.controller.reset();
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let Some(input) = self.input(m) else {
            return Decision::force(vec![0.0; m.u_prev.len()], Status::InvalidInput);
        };
        decision(&self.controller.step(&input))
    }
}

/// `controller` (e.g. `suv::mpc::Controller::new()`) as a boxed [`Controller`]: one entry
/// of the list `verify::embedded::Suite::new` and the simulator take.
pub fn generated<C: synth_runtime::Controller + 'static>(controller: C) -> Box<dyn Controller> {
    Box::new(Generated::new(controller))
}

/// The ablation of the fuzzy layer ([`ControllerKind::TsfoFixed`]): a scheduled controller
/// `C` run by `step_with_weights` at the weights its `schedule` gives at rest (`x = 0`,
/// `u_prev = 0`, a zero preview); otherwise as [`Generated`].
pub struct TsfoFixed<C: Scheduled> {
    inner: Generated<C>,
    weights: C::Weights,
}

impl<C: Scheduled> Controller for TsfoFixed<C> {
    fn kind(&self) -> ControllerKind {
        ControllerKind::TsfoFixed
    }
    fn weight_names(&self) -> Vec<String> {
        weight_names::<C>()
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let Some(input) = self.inner.input(m) else {
            return Decision::force(vec![0.0; m.u_prev.len()], Status::InvalidInput);
        };
        decision(
            &self
                .inner
                .controller
                .step_with_weights(&input, &self.weights),
        )
    }
}

/// `controller` of `m` inputs as the ablation of its fuzzy layer ([`TsfoFixed`]), boxed;
/// `None` when the module takes no input of `m` inputs at rest.
pub fn tsfo_fixed_of<C: Scheduled + 'static>(
    controller: C,
    m: usize,
) -> Option<Box<dyn Controller>> {
    let zero = C::Real::from_f64(0.0);
    let rest = C::input(
        &vec![zero; C::NX],
        &vec![zero; m],
        &vec![zero; C::N_PREVIEW],
    )?;
    Some(Box::new(TsfoFixed {
        weights: C::schedule(&rest),
        inner: Generated::new(controller),
    }))
}

/// [`tsfo_fixed_of`] a one-input controller.
pub fn tsfo_fixed<C: Scheduled + 'static>(controller: C) -> Option<Box<dyn Controller>> {
    tsfo_fixed_of(controller, 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use generated::{vehicle, vehicle_zoh_f32};

    fn measure<'a>(x: &'a [f64], preview: &'a [f64]) -> Measurement<'a> {
        Measurement {
            x,
            u_prev: &[0.0],
            preview,
            outputs: &[],
            reference: &[],
        }
    }

    /// Each controller says what it is, and a measurement that does not fit its module
    /// gives `u = 0`, `InvalidInput` (no panic); one that fits is solved.
    #[test]
    fn a_measurement_that_does_not_fit_is_invalid_input() {
        let mut list = vec![
            generated(vehicle_zoh_f32::lqr::Controller::new()),
            generated(vehicle_zoh_f32::mpc::Controller::new()),
            generated(vehicle_zoh_f32::tsfo_mpc::Controller::new()),
            tsfo_fixed(vehicle_zoh_f32::tsfo_mpc::Controller::new()).unwrap(),
        ];
        let kinds: Vec<ControllerKind> = list.iter().map(|c| c.kind()).collect();
        use ControllerKind::*;
        assert_eq!(kinds, [Lqr, Mpc, TsfoMpc, TsfoFixed]);
        assert!(list[0].weight_names().is_empty());
        assert_eq!(list[3].weight_names(), list[2].weight_names());
        let names = &vehicle_zoh_f32::tsfo_mpc::WEIGHT_NAMES;
        assert_eq!(list[2].weight_names(), names.map(String::from));
        let x = [0.01, -0.02, 0.003, 0.001];
        let preview = [0.1; 10];
        for c in &mut list {
            let ok = c.step(&measure(&x, &preview));
            assert_ne!(ok.status, Status::InvalidInput, "{}", c.kind());
            assert_eq!(ok.weights.len(), c.weight_names().len());
            for (x, w) in [(&x[..3], &preview[..]), (&[0.0; 5][..], &preview[..])] {
                let d = c.step(&measure(x, w));
                assert_eq!(
                    d,
                    Decision::force(vec![0.0], Status::InvalidInput),
                    "{}",
                    c.kind()
                );
            }
            // the preview is read by the MPCs only
            let short = c.step(&measure(&x, &preview[..9]));
            let want = if c.kind() == Lqr {
                ok.status
            } else {
                Status::InvalidInput
            };
            assert_eq!(short.status, want, "{}", c.kind());
        }
    }

    /// The ablation runs at the weights `schedule` gives at rest, whatever the state.
    #[test]
    fn the_ablation_holds_the_weights_at_rest() {
        use synth_runtime::Scheduled as _;
        let rest = vehicle::tsfo_mpc::Controller::schedule(&vehicle::tsfo_mpc::Input {
            x: [0.0; 4],
            u_prev: 0.0,
        });
        let mut fixed = tsfo_fixed(vehicle::tsfo_mpc::Controller::new()).unwrap();
        let mut scheduled = generated(vehicle::tsfo_mpc::Controller::new());
        let x = [0.3, -0.2, 0.05, 0.01];
        let d = fixed.step(&measure(&x, &[0.0; 10]));
        assert_eq!(d.weights, rest);
        assert_ne!(scheduled.step(&measure(&x, &[0.0; 10])).weights, rest);
    }
}

//! Output feedback in the closed loop: the spec's sensors measure the simulated plant with
//! seeded noise, an estimator (the generated module's, or the reference crate's independent
//! filter) turns the measurements into a state estimate, and a controller acts on it.
//!
//! The sensors sample at the controller's instants, before the new input is applied: the
//! measured outputs of the simulated plant, `C_m x + D_m u(k−1) + E_m w` (the simulator's
//! [`Measurement::outputs`]), plus `v` white Gaussian with the spec's `noise_std`, drawn from a
//! ChaCha8 generator seeded per run; with a delay of `d` periods the estimator gets the reading
//! of `d` periods ago (before the start: the plant at rest, the sensors' noise alone).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use spec::Spec;
use synth_runtime::Real;

use crate::controllers::{Controller, ControllerKind, Decision, Measurement};
use crate::error::{Result, VerifyError};

/// One period of an estimator.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateStep {
    /// The estimate of the state now.
    pub x: Vec<f64>,
    /// Whether the measurement was used (else rejected as a fault).
    pub used: bool,
    /// Whether the estimate had stopped being finite and the filter restarted from zero
    /// (the generated estimator's `Measurement::Restarted`; never for the reference).
    pub restarted: bool,
}

/// A state estimator driven by the closed loop.
pub trait StateEstimator {
    /// One period: the measurement arriving now and the inputs of the last period.
    fn update(&mut self, y: &[f64], u_prev: &[f64]) -> EstimateStep;
    /// Start again from `x̂ = 0`.
    fn reset(&mut self);
}

/// A generated module's estimator (`name::estimator::new()`) as a [`StateEstimator`], called
/// as an embedding crate calls it: the measurement rounded to the module's float type.
pub struct Generated<T: Real, const NX: usize, const NU: usize, const NY: usize, const NB: usize>(
    pub synth_runtime::estimator::Estimator<T, NX, NU, NY, NB>,
);

impl<T: Real, const NX: usize, const NU: usize, const NY: usize, const NB: usize> StateEstimator
    for Generated<T, NX, NU, NY, NB>
{
    fn update(&mut self, y: &[f64], u_prev: &[f64]) -> EstimateStep {
        let y: [T; NY] =
            core::array::from_fn(|i| T::from_f64(y.get(i).copied().unwrap_or(f64::NAN)));
        let u: [T; NU] =
            core::array::from_fn(|i| T::from_f64(u_prev.get(i).copied().unwrap_or(0.0)));
        let e = self.0.update(&y, &u);
        EstimateStep {
            x: e.x.iter().map(|v| v.to_f64()).collect(),
            used: e.measurement == synth_runtime::estimator::Measurement::Used,
            restarted: e.measurement == synth_runtime::estimator::Measurement::Restarted,
        }
    }

    fn reset(&mut self) {
        self.0.reset();
    }
}

/// `estimator` (e.g. `suv::estimator::new()`) as a boxed [`StateEstimator`].
pub fn generated<T: Real, const NX: usize, const NU: usize, const NY: usize, const NB: usize>(
    estimator: synth_runtime::estimator::Estimator<T, NX, NU, NY, NB>,
) -> Box<dyn StateEstimator> {
    Box::new(Generated(estimator))
}

/// The reference crate's independent filter as a [`StateEstimator`].
pub struct Reference(verify_reference::kalman::Kalman);

impl Reference {
    /// The spec's estimator, rebuilt by the reference crate.
    pub fn new(spec: &Spec) -> Result<Self> {
        verify_reference::kalman::Kalman::new(spec)
            .map(Reference)
            .map_err(|e| VerifyError::Spec(e.to_string()))
    }
}

impl StateEstimator for Reference {
    fn update(&mut self, y: &[f64], u_prev: &[f64]) -> EstimateStep {
        let e = self.0.update(y, u_prev);
        EstimateStep {
            x: e.x,
            used: e.used,
            restarted: false,
        }
    }

    fn reset(&mut self) {
        self.0.reset();
    }
}

/// The spec's sensors on the simulated plant.
#[derive(Debug, Clone)]
pub struct Sensors {
    /// The plant output each sensor reads.
    measured: Vec<usize>,
    noise: Vec<f64>,
    delay: usize,
    seed: u64,
    rng: ChaCha8Rng,
    /// Readings not yet delivered, oldest first.
    queue: std::collections::VecDeque<Vec<f64>>,
}

impl Sensors {
    /// The sensors of the spec's `[estimator]`, their noise drawn from `seed`.
    pub fn new(spec: &Spec, seed: u64) -> Result<Self> {
        let est = spec
            .estimator
            .as_ref()
            .ok_or_else(|| VerifyError::Spec(format!("`{}` has no [estimator]", spec.name)))?;
        let mut sensors = Sensors {
            measured: est.measured.clone(),
            noise: est.noise_std.clone(),
            delay: est.delay,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            queue: Default::default(),
        };
        sensors.reset();
        Ok(sensors)
    }

    /// Back to the start: the generator reseeded, the delay line holding readings of the
    /// plant at rest.
    pub fn reset(&mut self) {
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.queue.clear();
        for _ in 0..self.delay {
            let v = self.noise_sample();
            self.queue.push_back(v);
        }
    }

    fn noise_sample(&mut self) -> Vec<f64> {
        let rng = &mut self.rng;
        self.noise
            .iter()
            .map(|s| {
                let z: f64 = StandardNormal.sample(rng);
                s * z
            })
            .collect()
    }

    /// The reading that arrives now, of a plant whose outputs are `outputs` (noise-free; a
    /// missing output reads NaN).
    pub fn measure(&mut self, outputs: &[f64]) -> Vec<f64> {
        let mut y = self.noise_sample();
        for (v, &o) in y.iter_mut().zip(&self.measured) {
            *v += outputs.get(o).copied().unwrap_or(f64::NAN);
        }
        self.queue.push_back(y);
        self.queue.pop_front().unwrap_or_default()
    }
}

/// A controller that measures the plant's outputs through the spec's sensors and acts on an
/// estimator's state estimate (the estimate is reported in [`Decision::estimate`]).
pub struct OutputFeedback {
    sensors: Sensors,
    estimator: Box<dyn StateEstimator>,
    controller: Box<dyn Controller>,
}

impl OutputFeedback {
    /// `controller` fed by `estimator` through the spec's sensors (noise from `seed`).
    pub fn new(
        spec: &Spec,
        seed: u64,
        estimator: Box<dyn StateEstimator>,
        controller: Box<dyn Controller>,
    ) -> Result<Self> {
        Ok(OutputFeedback {
            sensors: Sensors::new(spec, seed)?,
            estimator,
            controller,
        })
    }
}

impl Controller for OutputFeedback {
    fn kind(&self) -> ControllerKind {
        self.controller.kind()
    }
    fn weight_names(&self) -> Vec<String> {
        self.controller.weight_names()
    }
    fn reset(&mut self) {
        self.sensors.reset();
        self.estimator.reset();
        self.controller.reset();
    }
    fn preview_source(&self) -> Option<spec::PreviewSource> {
        self.controller.preview_source()
    }
    fn label(&self) -> Option<String> {
        let inner = self
            .controller
            .label()
            .unwrap_or_else(|| self.kind().to_string());
        Some(format!("{inner}, measured"))
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let y = self.sensors.measure(m.outputs);
        let estimate = self.estimator.update(&y, m.u_prev);
        let decision = self.controller.step(&Measurement {
            x: &estimate.x,
            ..*m
        });
        Decision {
            estimate: estimate.x,
            ..decision
        }
    }
}

/// How far the estimates of an output-feedback run strayed from the reference filter's:
/// the largest `|x̂_gen − x̂_ref| / (|x̂_ref| + σ)` over steps and states, `σ` the state's
/// filtered error standard deviation (`√P_f`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct EstimateAgreement {
    /// Steps compared.
    pub steps: usize,
    /// The largest relative difference.
    pub worst: f64,
    /// Steps whose measurement was rejected (by both).
    pub rejected: usize,
}

/// Run `controller` (an MPC fed by the generated estimator, as [`OutputFeedback`] wires it with
/// `seed`) on `scenario`, checking every step: the estimate against the reference filter fed
/// the same readings (`tolerance` relative, see [`EstimateAgreement`]), and the move against the
/// reference controller at the estimate the controller acted on (`crosscheck::CrossCheck`).
/// Stops at the first disagreement.
pub fn crosscheck(
    spec: &Spec,
    scenario: &spec::Scenario,
    controller: &mut OutputFeedback,
    seed: u64,
    tolerance: f64,
    cap: Option<f64>,
) -> Result<(
    crate::sim::Run,
    crate::crosscheck::Summary,
    EstimateAgreement,
)> {
    let mut check = crate::crosscheck::CrossCheck::new(spec, controller.kind())?;
    let mut sensors = Sensors::new(spec, seed)?;
    let reference = verify_reference::kalman::Kalman::new(spec)
        .map_err(|e| VerifyError::Spec(e.to_string()))?;
    let sigma: Vec<f64> = reference
        .filtered_covariance()
        .diagonal()
        .iter()
        .map(|v| v.max(0.0).sqrt())
        .collect();
    let mut filter = Reference(reference);
    let mut agreement = EstimateAgreement::default();
    let run = crate::sim::simulate_with(spec, scenario, controller, cap, |k, m, d| {
        let y = sensors.measure(m.outputs);
        let expected = filter.update(&y, m.u_prev);
        agreement.steps += 1;
        agreement.rejected += usize::from(!expected.used);
        for (i, (g, r)) in d.estimate.iter().zip(&expected.x).enumerate() {
            let e = (g - r).abs() / (r.abs() + sigma[i]);
            agreement.worst = agreement.worst.max(e);
            let agrees = e <= tolerance; // NaN does not
            if !agrees {
                return Err(VerifyError::Spec(format!(
                    "`{}` on `{}` step {k}: the estimate of state {i} is {g:e}, the reference \
                     filter's {r:e} (relative difference {e:.3e} > {tolerance:e})",
                    spec.name, scenario.name
                )));
            }
        }
        if d.estimate.len() != expected.x.len() {
            return Err(VerifyError::Spec(format!(
                "step {k}: an estimate of {} states, the reference's has {}",
                d.estimate.len(),
                expected.x.len()
            )));
        }
        let acted_on = Measurement {
            x: &d.estimate,
            ..*m
        };
        check.check(&scenario.name, k, &acted_on, d)
    })?;
    Ok((run, check.summary, agreement))
}

//! Closed-loop runs: the plant simulator, a road and one controller.
//!
//! The controller runs every `T = sampling.t` on the exact state; its force is
//! held over the `T/h` plant steps of the period. What drives the plant is
//! `synth::road::drive`: a quarter car's road velocity or another plant's signal into its
//! first disturbance (the mean over each plant step), a car's road height under every wheel
//! (linear between the plant steps, the plant advanced by its exact first-order hold). The
//! preview `W` every controller receives is built from the simulated road for the
//! controller's preview source ([`crate::preview`]); only the controllers whose QP has a
//! preview read it. [`simulate_on`] runs the same loop against a plant that is not the spec's
//! model (a plant variation's, [`crate::variation`]), its force through an [`Actuator`] that may
//! lag or delay it.

use nalgebra::DVector;
use serde::Serialize;
use spec::{Scenario, Spec};

use crate::controllers::{Controller, ControllerKind, Decision, Measurement};
use crate::error::{Result, VerifyError};
use crate::plant::PlantSim;
use crate::preview::Preview;
use crate::road::{self, Form};

/// The state of the loop at one plant step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Road height, m (for a disturbance signal: `∫₀ᵗ w`; for a car, under its first wheel).
    pub zr: f64,
    /// Disturbance over this plant step (mean road velocity, or mean of `w`; for a car, the
    /// road height under its first wheel at `t`).
    pub w: f64,
    /// A car's road height under every wheel at `t`, in the order of its disturbances
    /// (empty for any other plant).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub roads: Vec<f64>,
    /// Plant state.
    pub x: Vec<f64>,
    /// True outputs `C x + D u` of the continuous model.
    pub y: Vec<f64>,
    /// The inputs the plant feels from this step on, one per plant input: the controller's
    /// decision, or what reaches the plant through a variation's [`Actuator`] (delayed, or the
    /// lag's state).
    pub u: Vec<f64>,
    /// The reference of each referenced output at `t` (`[mpc.cost] reference`; empty for a
    /// spec without references).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub reference: Vec<f64>,
}

/// A whole closed-loop run.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// Scenario name.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// The preview source it was run with when it is not the spec's (a comparison row).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preview: Option<spec::PreviewSource>,
    /// The row's name when it is not the controller's kind (a comparison row).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Names of the reported weights.
    pub weight_names: Vec<String>,
    /// Plant step h, s.
    pub plant_step: f64,
    /// Controller period T, s.
    pub period: f64,
    /// One per plant step, `t = i·h`, `i = 0 … N−1`.
    pub samples: Vec<Sample>,
    /// One per controller step, `t = k·T`.
    pub decisions: Vec<Decision>,
}

/// The sampling grid of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Plant step, s.
    pub h: f64,
    /// Controller period, s.
    pub period: f64,
    /// Plant steps per controller period.
    pub per_period: usize,
    /// Controller steps in the run.
    pub periods: usize,
}

impl Timing {
    /// The grid for `duration` seconds: T must be a whole number of plant steps.
    pub fn new(spec: &Spec, duration: f64) -> Result<Self> {
        let (h, period) = (spec.simulation.plant_step, spec.sampling.t);
        let ratio = period / h;
        let per_period = ratio.round();
        if !(h > 0.0
            && period > 0.0
            && per_period >= 1.0
            && (ratio - per_period).abs() < 1e-6 * ratio)
        {
            return Err(VerifyError::Spec(format!(
                "sampling time {period} s is not a whole number of plant steps of {h} s"
            )));
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(VerifyError::Spec(format!(
                "duration must be positive, got {duration}"
            )));
        }
        let periods = (duration / period + 1e-9).floor() as usize;
        Ok(Timing {
            h,
            period,
            per_period: per_period as usize,
            periods,
        })
    }
}

/// The actuator between the controller's force and the plant's: ideal (the spec's model) by
/// default; a plant variation's ([`crate::variation`]) may lag or delay the force.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Actuator {
    /// Time constant τ of a first-order lag, s (0: none): the plant feels `u_a`,
    /// `τ u̇_a = u − u_a`, `u_a(0) = 0`, integrated exactly with the plant (its state
    /// augmented by `u_a`).
    pub lag: f64,
    /// A pure delay, whole controller periods: the force decided at period `k` reaches the
    /// plant (or the lag) at period `k + delay`; zero before.
    pub delay: usize,
}

impl Actuator {
    /// Whether the force reaches the plant as decided.
    pub fn is_ideal(&self) -> bool {
        self.lag == 0.0 && self.delay == 0
    }
}

/// Run `controller` on `scenario` (at most `cap` seconds when given).
pub fn simulate(
    spec: &Spec,
    scenario: &Scenario,
    controller: &mut dyn Controller,
    cap: Option<f64>,
) -> Result<Run> {
    simulate_with(spec, scenario, controller, cap, |_, _, _| Ok(()))
}

/// [`simulate`] against a simulated plant that is not the spec's model: `plant` (the same
/// states, inputs, disturbances and outputs; its road and preview from its own wheels) behind
/// `actuator`. The controller is whatever it is (designed on the spec's model).
pub fn simulate_on(
    spec: &Spec,
    plant: &spec::Plant,
    actuator: Actuator,
    scenario: &Scenario,
    controller: &mut dyn Controller,
    cap: Option<f64>,
) -> Result<Run> {
    run_loop(
        spec,
        plant,
        actuator,
        scenario,
        controller,
        cap,
        |_, _, _| Ok(()),
    )
}

/// [`simulate`], calling `hook(k, measurement, decision)` at every controller step;
/// an error from the hook stops the run.
pub fn simulate_with(
    spec: &Spec,
    scenario: &Scenario,
    controller: &mut dyn Controller,
    cap: Option<f64>,
    hook: impl FnMut(usize, &Measurement<'_>, &Decision) -> Result<()>,
) -> Result<Run> {
    run_loop(
        spec,
        &spec.plant,
        Actuator::default(),
        scenario,
        controller,
        cap,
        hook,
    )
}

/// `plant` with its inputs through a first-order lag of time constant `tau` (> 0): the state
/// `[x; u_a]`, `ẋ = A x + B u_a + F w`, `u̇_a = (u − u_a)/τ`, outputs `C x + D u_a + E w`
/// (the lag's states named `actuator_<input>`; the kind kept, so a car's road is still held
/// to first order).
pub fn with_lag(plant: &spec::Plant, tau: f64) -> spec::Plant {
    let (n, m) = (plant.n(), plant.m());
    let mut a = vec![vec![0.0; n + m]; n + m];
    let mut b = vec![vec![0.0; m]; n + m];
    let mut f = vec![vec![0.0; plant.n_disturbances()]; n + m];
    for i in 0..n {
        a[i][..n].copy_from_slice(&plant.a[i]);
        a[i][n..].copy_from_slice(&plant.b[i]);
        f[i].copy_from_slice(&plant.f[i]);
    }
    for j in 0..m {
        a[n + j][n + j] = -1.0 / tau;
        b[n + j][j] = 1.0 / tau;
    }
    let c = plant
        .c
        .iter()
        .zip(&plant.d)
        .map(|(c, d)| c.iter().chain(d).copied().collect())
        .collect();
    let mut states = plant.states.clone();
    states.extend(plant.inputs.iter().map(|i| format!("actuator_{}", i.name)));
    spec::Plant {
        states,
        a,
        b,
        f,
        c,
        d: vec![vec![0.0; m]; plant.c.len()],
        ..plant.clone()
    }
}

/// The loop of [`simulate_on`] and [`simulate_with`].
fn run_loop(
    spec: &Spec,
    plant: &spec::Plant,
    actuator: Actuator,
    scenario: &Scenario,
    controller: &mut dyn Controller,
    cap: Option<f64>,
    mut hook: impl FnMut(usize, &Measurement<'_>, &Decision) -> Result<()>,
) -> Result<Run> {
    if !(actuator.lag.is_finite() && actuator.lag >= 0.0) {
        return Err(VerifyError::Spec(format!(
            "the actuator's lag must be a finite time constant ≥ 0 s, got {}",
            actuator.lag
        )));
    }
    let same = plant.n() == spec.plant.n()
        && plant.m() == spec.plant.m()
        && plant.n_disturbances() == spec.plant.n_disturbances()
        && plant.outputs == spec.plant.outputs;
    if !same {
        return Err(VerifyError::Spec(
            "the simulated plant must have the model's states, inputs, disturbances and outputs"
                .into(),
        ));
    }
    // the road and the preview follow the simulated plant's wheels
    let varied;
    let spec = if std::ptr::eq(plant, &spec.plant) {
        spec
    } else {
        varied = Spec {
            plant: plant.clone(),
            ..spec.clone()
        };
        &varied
    };
    let duration = cap.map_or(scenario.duration, |c| c.min(scenario.duration));
    let timing = Timing::new(spec, duration)?;
    let Timing {
        h,
        period,
        per_period: m,
        periods,
    } = timing;
    let lagged = actuator.lag > 0.0;
    let n = spec.plant.n();
    let plant = if lagged {
        PlantSim::new(&with_lag(&spec.plant, actuator.lag), h)?
    } else {
        PlantSim::new(&spec.plant, h)?
    };
    let np = spec.mpc.np;
    let drive = road::drive(&spec.plant, &scenario.road, h, (periods + np + 1) * m)?;
    let source = controller.preview_source().unwrap_or(spec.mpc.preview);
    let window = Preview::new(spec, scenario, source, m);
    controller.reset();

    let d = spec.plant.n_disturbances();
    let mut x = initial_state(spec, scenario)?;
    if lagged {
        // the actuator starts at rest, as u_prev does
        x = x.resize_vertically(n + spec.plant.m(), 0.0);
    }
    let mut u_prev = vec![0.0; spec.plant.m()];
    // the forces on their way to the plant (a delay), oldest first, and the last one applied
    let mut queue: std::collections::VecDeque<Vec<f64>> =
        std::iter::repeat_n(vec![0.0; spec.plant.m()], actuator.delay).collect();
    let mut applied_prev = u_prev.clone();
    let mut samples = Vec::with_capacity(periods * m);
    let mut decisions = Vec::with_capacity(periods);
    let mut preview = vec![0.0; window.len()];
    let references = References::new(spec, scenario);
    let mut reference = Vec::new();
    for k in 0..periods {
        window.fill(&drive, k, &mut preview);
        references.fill(k, period, &mut reference);
        let i = k * m;
        let w_now: Vec<f64> = match drive.form {
            Form::Rate => {
                let zr = &drive.profiles[0];
                let mut ws = vec![0.0; d];
                if let Some(first) = ws.first_mut() {
                    *first = (zr[i + 1] - zr[i]) / h;
                }
                ws
            }
            Form::Level => (0..d).map(|r| drive.at(r, i)).collect(),
        };
        let outputs: Vec<f64> = plant
            .outputs(&x, &applied_prev, &w_now)
            .iter()
            .copied()
            .collect();
        let measurement = Measurement {
            x: &x.as_slice()[..n],
            u_prev: &u_prev,
            preview: &preview,
            outputs: &outputs,
            reference: &reference,
        };
        let decision = controller.step(&measurement);
        hook(k, &measurement, &decision)?;
        if decision.u.len() != u_prev.len() {
            return Err(VerifyError::Spec(format!(
                "{} answered {} inputs for a plant of {}",
                controller.kind(),
                decision.u.len(),
                u_prev.len()
            )));
        }
        let delayed;
        let u = if actuator.delay == 0 {
            &decision.u
        } else {
            queue.push_back(decision.u.clone());
            delayed = queue.pop_front().unwrap_or_else(|| decision.u.clone());
            &delayed
        };
        // what the plant feels at the start of a plant step: the force, or the lag's state
        let felt = |x: &DVector<f64>| -> Vec<f64> {
            if lagged {
                x.as_slice()[n..].to_vec()
            } else {
                u.clone()
            }
        };
        for i in k * m..(k + 1) * m {
            let t = i as f64 * h;
            match drive.form {
                Form::Rate => {
                    let zr = &drive.profiles[0];
                    let w = (zr[i + 1] - zr[i]) / h;
                    let mut ws = vec![0.0; d];
                    if let Some(first) = ws.first_mut() {
                        *first = w;
                    }
                    samples.push(Sample {
                        t,
                        zr: zr[i],
                        w,
                        roads: Vec::new(),
                        x: x.iter().take(n).copied().collect(),
                        y: plant.outputs(&x, u, &ws).iter().copied().collect(),
                        u: felt(&x),
                        reference: references.at(t),
                    });
                    x = plant.advance(&x, u, zr[i], zr[i + 1]);
                }
                Form::Level => {
                    let w0: Vec<f64> = (0..d).map(|r| drive.at(r, i)).collect();
                    let w1: Vec<f64> = (0..d).map(|r| drive.at(r, i + 1)).collect();
                    let first = w0.first().copied().unwrap_or(0.0);
                    samples.push(Sample {
                        t,
                        zr: first,
                        w: first,
                        x: x.iter().take(n).copied().collect(),
                        y: plant.outputs(&x, u, &w0).iter().copied().collect(),
                        roads: w0.clone(),
                        u: felt(&x),
                        reference: references.at(t),
                    });
                    x = plant.advance_levels(&x, u, &w0, &w1);
                }
            }
        }
        applied_prev = if lagged { felt(&x) } else { u.clone() };
        u_prev.clone_from(&decision.u);
        decisions.push(decision);
    }
    Ok(Run {
        scenario: scenario.name.clone(),
        controller: controller.kind(),
        preview: controller.preview_source(),
        label: controller.label(),
        weight_names: controller.weight_names(),
        plant_step: h,
        period,
        samples,
        decisions,
    })
}

impl Run {
    /// The row's name: its label, or its controller's kind.
    pub fn name(&self) -> String {
        self.label
            .clone()
            .unwrap_or_else(|| self.controller.to_string())
    }
}

/// The references a run gives its controllers: the scenario's set-points (0 where it gives
/// none) of each referenced output, sampled at the controller's instants — now, or with a
/// reference preview over the horizon.
#[derive(Debug, Clone)]
pub struct References<'a> {
    /// One signal per referenced output (`None`: 0).
    signals: Vec<Option<&'a spec::Setpoint>>,
    /// Samples per step: `Np` with a reference preview, else 1.
    steps: usize,
}

/// The numbers of reference `spec`'s controllers take at a step (`Measurement::reference`):
/// `nr`, or `Np·nr` with a reference preview; 0 without references.
pub fn reference_len(spec: &Spec) -> usize {
    let nr = spec.mpc.cost.reference.len();
    if spec.mpc.cost.reference_preview {
        nr * spec.mpc.np
    } else {
        nr
    }
}

impl<'a> References<'a> {
    /// The references of `scenario` for `spec`'s controllers.
    pub fn new(spec: &Spec, scenario: &'a Scenario) -> Self {
        let nr = spec.mpc.cost.reference.len();
        let given = &scenario.options.setpoints;
        References {
            signals: (0..nr).map(|i| given.get(i)).collect(),
            steps: if spec.mpc.cost.reference_preview {
                spec.mpc.np
            } else {
                1
            },
        }
    }

    /// Every referenced output's reference at `t`.
    pub fn at(&self, t: f64) -> Vec<f64> {
        self.signals
            .iter()
            .map(|s| s.map_or(0.0, |s| s.at(t)))
            .collect()
    }

    /// The controller's reference at step `k` of period `period`: `r(t_{k+j})` for each
    /// sample `j`, step by step (empty without references).
    pub fn fill(&self, k: usize, period: f64, out: &mut Vec<f64>) {
        out.clear();
        if self.signals.is_empty() {
            return;
        }
        for j in 0..self.steps {
            out.extend(self.at((k + j) as f64 * period));
        }
    }
}

/// `x(0)`: the scenario's `x0`, zero when it gives none.
pub fn initial_state(spec: &Spec, scenario: &Scenario) -> Result<DVector<f64>> {
    let n = spec.plant.n();
    match scenario.options.x0.as_slice() {
        [] => Ok(DVector::zeros(n)),
        x0 if x0.len() == n && x0.iter().all(|v| v.is_finite()) => {
            Ok(DVector::from_column_slice(x0))
        }
        x0 => Err(VerifyError::Spec(format!(
            "scenario `{}`: x0 {x0:?} is not {n} finite numbers",
            scenario.name
        ))),
    }
}

/// The runs a scenario stands for: one per seed of a random road (the first is
/// the scenario itself), or the scenario alone.
pub fn realizations(scenario: &Scenario) -> Vec<Scenario> {
    if scenario.options.seeds.len() <= 1 {
        return vec![scenario.clone()];
    }
    scenario
        .options
        .seeds
        .iter()
        .map(|&seed| Scenario {
            road: scenario.road.with_seed(seed),
            ..scenario.clone()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::{Passive, Status};
    use crate::fixture::paper_vehicle;

    /// The preview the controller receives is the road's mean velocity per period.
    #[test]
    fn preview_is_the_mean_road_velocity() {
        let spec = paper_vehicle();
        let sc = &spec.simulation.scenarios[0];
        let mut seen = Vec::new();
        let run = simulate_with(&spec, sc, &mut Passive::default(), Some(1.0), |k, m, _| {
            seen.push((k, m.preview.to_vec()));
            Ok(())
        })
        .unwrap();
        assert_eq!(run.decisions.len(), 100);
        assert_eq!(run.samples.len(), 1000);
        let spec::Road::Bump {
            height,
            length,
            speed,
            start,
        } = sc.road
        else {
            unreachable!()
        };
        for (k, w) in seen {
            for (j, wj) in w.iter().enumerate() {
                let t0 = (k + j) as f64 * 0.01;
                let exact = (road::bump(t0 + 0.01, height, length, speed, start)
                    - road::bump(t0, height, length, speed, start))
                    / 0.01;
                assert!((wj - exact).abs() < 1e-12);
            }
        }
    }

    /// Passive on the bump: the wheel follows the road, the tire deflection at the
    /// plant steps is x₄ = zw − zr, and the car is back at rest at the end.
    #[test]
    fn passive_bump_run_is_consistent() {
        let spec = paper_vehicle();
        let run = simulate(
            &spec,
            &spec.simulation.scenarios[0],
            &mut Passive::default(),
            None,
        )
        .unwrap();
        assert!(
            run.decisions
                .iter()
                .all(|d| d.u == [0.0] && d.status == Status::Optimal)
        );
        let peak_load = run.samples.iter().map(|s| s.y[3].abs()).fold(0.0, f64::max);
        // §5: a passive suspension exceeds 4300 N of tire load on the bump (≈ 5000 N)
        assert!(
            peak_load > 4300.0 && peak_load < 6500.0,
            "peak tire load {peak_load}"
        );
        let last = run.samples.last().unwrap();
        assert!(last.x.iter().all(|v| v.abs() < 1e-3), "{:?}", last.x);
    }

    #[test]
    fn rejects_a_period_that_is_not_a_multiple_of_the_plant_step() {
        let mut spec = paper_vehicle();
        spec.simulation.plant_step = 0.003;
        assert!(Timing::new(&spec, 1.0).is_err());
    }
}

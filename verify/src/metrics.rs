//! Per-run figures of merit (§7): RMS and peak of every output, the force,
//! constraint violations, QP statistics and the weights the controller used.

use serde::Serialize;
use spec::Spec;

use crate::controllers::{ControllerKind, Status};
use crate::sim::Run;

/// RMS and peak of one signal over a run (at the plant steps).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalStats {
    /// Signal name (a plant output, or `u`).
    pub name: String,
    /// √(mean of squares).
    pub rms: f64,
    /// max |·|.
    pub peak: f64,
}

impl SignalStats {
    /// Stats of `values` (0 for an empty run).
    pub fn of(name: &str, values: impl Iterator<Item = f64>) -> Self {
        let (mut n, mut sum, mut peak) = (0usize, 0.0, 0.0f64);
        for v in values {
            n += 1;
            sum += v * v;
            peak = peak.max(v.abs());
        }
        let rms = if n == 0 { 0.0 } else { (sum / n as f64).sqrt() };
        SignalStats {
            name: name.to_string(),
            rms,
            peak,
        }
    }
}

/// How often one output constraint `|gain · y| ≤ max` of the spec was violated by the true plant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintStats {
    /// Constraint name.
    pub name: String,
    /// The bound.
    pub bound: f64,
    /// Plant steps with `|gain · y| > bound`.
    pub violations: usize,
    /// The largest `|gain · y|` over the run.
    pub worst: f64,
}

/// What the QP did over a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QpStats {
    /// Steps per status, in [`Status::ALL`] order.
    pub status_counts: Vec<(Status, usize)>,
    /// Mean solver iterations per step.
    pub iterations_mean: f64,
    /// Most solver iterations in one step.
    pub iterations_max: u32,
}

/// The range of one weight over a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeightStats {
    /// Weight name.
    pub name: String,
    /// Smallest value.
    pub min: f64,
    /// Mean over the controller steps.
    pub mean: f64,
    /// Largest value.
    pub max: f64,
}

/// How one referenced output followed its reference over a run (at the plant steps; MATH.md
/// "References"): with `e = y − r`, its RMS; and about the last change of the reference —
/// from `r_before` to the final `r_final`, starting at `t_c` (a step, or the start of a
/// ramp) — the overshoot `max_{t ≥ t_c} (y − r_final)/(r_final − r_before)` in percent (0
/// when the output never passes the reference), the settling time (2 %) from `t_c` after
/// which `|y − r_final| ≤ 0.02 |r_final − r_before|` holds to the end of the run, and the
/// steady-state error `y − r` at the end of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackingStats {
    /// The referenced output.
    pub output: String,
    /// RMS of `y − r` over the run.
    pub rms_error: f64,
    /// Overshoot past the last change of the reference, percent of its size (`None`: the
    /// reference never changes).
    pub overshoot: Option<f64>,
    /// Time from the last change to settling within 2 % of its size, s (`None`: no change,
    /// or the output has not settled by the end of the run).
    pub settling_time: Option<f64>,
    /// `y − r` at the end of the run.
    pub steady_state_error: f64,
}

impl TrackingStats {
    /// The figures of output `name` over the samples `(t, y, r)`.
    pub fn of(name: &str, samples: &[(f64, f64, f64)]) -> Self {
        let e = SignalStats::of(name, samples.iter().map(|&(_, y, r)| y - r));
        let steady_state_error = samples.last().map_or(f64::NAN, |&(_, y, r)| y - r);
        // the last change of the reference: the last sample where it moves, back to the
        // start of the movement it belongs to
        let changed = |i: usize| samples[i].2 != samples[i - 1].2;
        let last = (1..samples.len()).rev().find(|&i| changed(i));
        let (overshoot, settling_time) = match last {
            None => (None, None),
            Some(mut i) => {
                while i > 1 && changed(i - 1) {
                    i -= 1;
                }
                let (t_c, before) = (samples[i].0, samples[i - 1].2);
                let last_r = samples.last().map_or(f64::NAN, |s| s.2);
                let size = last_r - before;
                let over = samples[i..]
                    .iter()
                    .map(|&(_, y, _)| (y - last_r) / size)
                    .fold(0.0f64, f64::max);
                let band = 0.02 * size.abs();
                let outside = samples[i..]
                    .iter()
                    .rposition(|&(_, y, _)| (y - last_r).abs() > band);
                let settled = match outside {
                    None => Some(0.0),
                    Some(j) if i + j + 1 < samples.len() => Some(samples[i + j + 1].0 - t_c),
                    Some(_) => None,
                };
                (Some(100.0 * over), settled)
            }
        };
        TrackingStats {
            output: name.to_string(),
            rms_error: e.rms,
            overshoot,
            settling_time,
            steady_state_error,
        }
    }
}

/// Everything measured on one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Scenario name.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// The row's name when it is not the controller's kind (a comparison row).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// One per plant output.
    pub outputs: Vec<SignalStats>,
    /// Each plant input (named `u` when it is the only one, else by its name).
    pub inputs: Vec<SignalStats>,
    /// Each plant input's peak rate `max_k |u(k) − u(k−1)|/T` over the controller steps
    /// (`u(−1) = 0`, the simulator's first `u_prev`), in the input's unit per second: what
    /// `input_rate_max` bounds.
    pub input_rates: Vec<f64>,
    /// One per spec output constraint.
    pub constraints: Vec<ConstraintStats>,
    /// MPC controllers only.
    pub qp: Option<QpStats>,
    /// MPC controllers only: the weights used (scheduled ones vary).
    pub weights: Vec<WeightStats>,
    /// The trajectories of the weights that vary (tsfo_mpc), one value per controller step.
    pub weight_trajectories: Vec<(String, Vec<f64>)>,
    /// How each referenced output followed its reference (empty without references).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tracking: Vec<TrackingStats>,
    /// Controller steps whose reference no bounded input holds (`reachable = false`).
    #[serde(skip_serializing_if = "is_zero")]
    pub unreachable_steps: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl RunMetrics {
    /// The metrics of `run` of a controller of `spec`.
    pub fn of(spec: &Spec, run: &Run) -> Self {
        let outputs = spec
            .plant
            .outputs
            .iter()
            .enumerate()
            .map(|(l, name)| SignalStats::of(name, run.samples.iter().map(|s| s.y[l])))
            .collect();
        let constraints = spec
            .mpc
            .constraints
            .outputs
            .iter()
            .map(|c| {
                let values = run.samples.iter().map(|s| (c.gain * s.y[c.output]).abs());
                let (mut violations, mut worst) = (0, 0.0f64);
                for v in values {
                    violations += usize::from(v > c.max);
                    worst = worst.max(v);
                }
                ConstraintStats {
                    name: c.name.clone(),
                    bound: c.max,
                    violations,
                    worst,
                }
            })
            .collect();
        let is_mpc = run.controller.is_mpc();
        RunMetrics {
            scenario: run.scenario.clone(),
            controller: run.controller,
            label: run.label.clone(),
            outputs,
            inputs: spec
                .plant
                .inputs
                .iter()
                .enumerate()
                .map(|(r, channel)| {
                    let name = if spec.plant.m() == 1 {
                        "u"
                    } else {
                        &channel.name
                    };
                    let values = run
                        .samples
                        .iter()
                        .map(|s| s.u.get(r).copied().unwrap_or(f64::NAN));
                    SignalStats::of(name, values)
                })
                .collect(),
            input_rates: (0..spec.plant.m()).map(|r| peak_rate(run, r)).collect(),
            constraints,
            qp: is_mpc.then(|| qp_stats(run)),
            weights: if is_mpc {
                weight_stats(run)
            } else {
                Vec::new()
            },
            weight_trajectories: weight_trajectories(run),
            tracking: tracking(spec, run),
            unreachable_steps: run.decisions.iter().filter(|d| !d.reachable).count(),
        }
    }

    /// The row's name: its label, or its controller's kind.
    pub fn name(&self) -> String {
        self.label
            .clone()
            .unwrap_or_else(|| self.controller.to_string())
    }

    /// The stats of the output called `name`.
    pub fn output(&self, name: &str) -> Option<&SignalStats> {
        self.outputs.iter().find(|s| s.name == name)
    }
}

/// The tracking figures of every referenced output of `spec` over `run`.
fn tracking(spec: &Spec, run: &Run) -> Vec<TrackingStats> {
    let cost = &spec.mpc.cost;
    cost.reference
        .iter()
        .enumerate()
        .filter_map(|(k, &c)| {
            let o = *cost.outputs.get(c)?;
            let samples: Vec<(f64, f64, f64)> = run
                .samples
                .iter()
                .map(|s| {
                    let y = s.y.get(o).copied().unwrap_or(f64::NAN);
                    (s.t, y, s.reference.get(k).copied().unwrap_or(0.0))
                })
                .collect();
            Some(TrackingStats::of(spec.plant.outputs.get(o)?, &samples))
        })
        .collect()
}

/// `max_k |u_r(k) − u_r(k−1)|/T` over the decisions of `run`, `u_r(−1) = 0`.
fn peak_rate(run: &Run, r: usize) -> f64 {
    let mut prev = 0.0;
    let mut peak = 0.0f64;
    for d in &run.decisions {
        let u = d.u.get(r).copied().unwrap_or(f64::NAN);
        peak = peak.max((u - prev).abs() / run.period);
        prev = u;
    }
    peak
}

fn qp_stats(run: &Run) -> QpStats {
    let status_counts = Status::ALL
        .iter()
        .map(|s| (*s, run.decisions.iter().filter(|d| d.status == *s).count()))
        .collect();
    let n = run.decisions.len().max(1) as f64;
    QpStats {
        status_counts,
        iterations_mean: run
            .decisions
            .iter()
            .map(|d| f64::from(d.iterations))
            .sum::<f64>()
            / n,
        iterations_max: run
            .decisions
            .iter()
            .map(|d| d.iterations)
            .max()
            .unwrap_or(0),
    }
}

fn weight_stats(run: &Run) -> Vec<WeightStats> {
    run.weight_names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let values: Vec<f64> = run
                .decisions
                .iter()
                .filter_map(|d| d.weights.get(i).copied())
                .collect();
            let n = values.len().max(1) as f64;
            WeightStats {
                name: name.clone(),
                min: values.iter().copied().fold(f64::INFINITY, f64::min),
                mean: values.iter().sum::<f64>() / n,
                max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect()
}

fn weight_trajectories(run: &Run) -> Vec<(String, Vec<f64>)> {
    run.weight_names
        .iter()
        .enumerate()
        .filter_map(|(i, name)| {
            let values: Vec<f64> = run
                .decisions
                .iter()
                .map(|d| d.weights.get(i).copied().unwrap_or(f64::NAN))
                .collect();
            let varies = values.iter().any(|v| *v != values[0]);
            varies.then(|| (name.clone(), values))
        })
        .collect()
}

/// `100 · (value − passive) / passive` (NaN when the passive value is 0).
pub fn percent_change(value: f64, passive: f64) -> f64 {
    if passive == 0.0 {
        f64::NAN
    } else {
        100.0 * (value - passive) / passive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_and_peak_of_a_sine() {
        let n = 100_000;
        let s = SignalStats::of(
            "s",
            (0..n).map(|i| 3.0 * (std::f64::consts::TAU * i as f64 / n as f64).sin()),
        );
        assert!((s.rms - 3.0 / 2f64.sqrt()).abs() < 1e-9);
        assert!((s.peak - 3.0).abs() < 1e-6);
        assert_eq!(SignalStats::of("e", std::iter::empty()).rms, 0.0);
    }

    #[test]
    fn peak_rate_is_the_largest_change_per_second_from_rest() {
        let decision = |u: f64| crate::controllers::Decision::force(vec![u, -u], Status::Optimal);
        let run = Run {
            scenario: "s".into(),
            controller: ControllerKind::Lqr,
            weight_names: Vec::new(),
            plant_step: 0.001,
            period: 0.01,
            samples: Vec::new(),
            decisions: [5.0, 10.0, -20.0, -15.0].map(decision).to_vec(),
            preview: None,
            label: None,
        };
        // |0 → 5| = 5, then 5, 30, 5: 30 per 10 ms
        assert!((peak_rate(&run, 0) - 3000.0).abs() < 1e-9);
        assert!((peak_rate(&run, 1) - 3000.0).abs() < 1e-9);
        assert!(peak_rate(&run, 2).is_nan() || peak_rate(&run, 2) == 0.0);
    }

    /// A first-order-like response to a step from 0 to 1 at t = 1: overshoot, settling into
    /// the 2 % band, the error at the end; a constant reference has neither.
    #[test]
    fn tracking_figures_of_a_known_response() {
        let h = 0.001;
        let response = |t: f64| {
            if t < 1.0 {
                0.0
            } else {
                // overshoots to 1.1 at t = 1.1, then back to 1 with a small offset
                let s = t - 1.0;
                1.0 - 0.001 + 0.1 * (-(s - 0.1).powi(2) / 0.002).exp()
                    - (1.0 - 0.001) * (-s / 0.02).exp()
            }
        };
        let samples: Vec<(f64, f64, f64)> = (0..3000)
            .map(|i| {
                let t = i as f64 * h;
                (t, response(t), if t >= 1.0 { 1.0 } else { 0.0 })
            })
            .collect();
        let st = TrackingStats::of("y", &samples);
        let peak = samples[1000..].iter().map(|s| s.1).fold(0.0f64, f64::max);
        assert!(
            (st.overshoot.unwrap() - 100.0 * (peak - 1.0)).abs() < 1e-9,
            "{st:?}"
        );
        // the last sample outside |y − 1| ≤ 0.02, found by brute force
        let last_out = samples
            .iter()
            .rposition(|s| s.0 >= 1.0 && (s.1 - 1.0).abs() > 0.02)
            .unwrap();
        let settle = samples[last_out + 1].0 - 1.0;
        assert!((st.settling_time.unwrap() - settle).abs() < 1e-12, "{st:?}");
        assert!((st.steady_state_error - (response(2.999) - 1.0)).abs() < 1e-12);
        let rms = (samples.iter().map(|s| (s.1 - s.2).powi(2)).sum::<f64>() / 3000.0).sqrt();
        assert!((st.rms_error - rms).abs() < 1e-12);
        // a constant reference: no change to overshoot or settle after
        let flat: Vec<(f64, f64, f64)> = samples.iter().map(|s| (s.0, s.1, 0.5)).collect();
        let st = TrackingStats::of("y", &flat);
        assert_eq!((st.overshoot, st.settling_time), (None, None));
        // never settling: None
        let wild: Vec<(f64, f64, f64)> = samples
            .iter()
            .map(|s| (s.0, if s.0 > 2.9 { 5.0 } else { s.1 }, s.2))
            .collect();
        assert_eq!(TrackingStats::of("y", &wild).settling_time, None);
    }

    #[test]
    fn percent() {
        assert!((percent_change(0.1699, 0.2739) + 37.97).abs() < 0.01); // Table 8, T–SFO MPC
        assert!(percent_change(1.0, 0.0).is_nan());
    }
}

//! Hard-constraint infeasibility risk (§5): the passive quarter car (u = 0)
//! driven by each scenario's road, integrated with fixed-step RK4 at
//! `simulation.plant_step`, against the output bounds.

use super::diagnostic;
use crate::discretize::Continuous;
use crate::ir::{Diagnostic, Severity};
use crate::road;
use nalgebra::DVector;
use spec::{OutputConstraint, Scenario, Softness};

/// At most this many RK4 steps per scenario.
const MAX_STEPS: usize = 2_000_000;

/// Peak of `|gain · y|` of one constraint over a passive run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// The peak value.
    pub value: f64,
    /// When it occurred, s.
    pub time: f64,
}

/// Runs the passive plant on `scenario` and returns the peak of each
/// constraint's `|gain · y|`; `None` if the run is not finite or empty.
pub fn passive_peaks(
    plant: &Continuous,
    step: f64,
    scenario: &Scenario,
    constraints: &[OutputConstraint],
) -> Option<Vec<Peak>> {
    let steps = (scenario.duration / step).ceil();
    if !(steps.is_finite() && steps >= 1.0 && step > 0.0) {
        return None;
    }
    let steps = (steps as usize).min(MAX_STEPS);
    // the road as verify's simulator sees it: its mean velocity over each step
    let zr = road::profile(&scenario.road, step, steps).ok()?;
    let w = road::mean_velocities(&zr, step);
    let n = plant.n();
    // ẋ = A x + F w (u = 0), w held over the step, into the first disturbance (the one a
    // scenario drives)
    let (f, e) = (plant.f.column(0), plant.e.column(0));
    let deriv = |w: f64, x: &DVector<f64>| &plant.a * x + f * w;
    let mut s = DVector::<f64>::zeros(n);
    let mut peaks = vec![
        Peak {
            value: 0.0,
            time: 0.0
        };
        constraints.len()
    ];
    for (k, &wk) in w.iter().enumerate() {
        let t = k as f64 * step;
        let k1 = deriv(wk, &s);
        let k2 = deriv(wk, &(&s + &k1 * (step / 2.0)));
        let k3 = deriv(wk, &(&s + &k2 * (step / 2.0)));
        let k4 = deriv(wk, &(&s + &k3 * step));
        s += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (step / 6.0);
        let y = &plant.c * &s + e * wk;
        for (c, p) in constraints.iter().zip(peaks.iter_mut()) {
            let v = (c.gain * y[c.output]).abs();
            if v > p.value {
                *p = Peak {
                    value: v,
                    time: t + step,
                };
            }
        }
    }
    s.iter().all(|v| v.is_finite()).then_some(peaks)
}

/// What drives the passive plant, for the messages: a car's road, or another plant's
/// disturbance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Excitation {
    /// A vehicle on its road.
    Road,
    /// Any other plant's disturbance input.
    Disturbance,
}

impl Excitation {
    /// The excitation with the input held at zero, as a message says it.
    pub fn alone(self) -> &'static str {
        match self {
            Excitation::Road => "the road",
            Excitation::Disturbance => "the disturbance (u = 0)",
        }
    }
}

/// Warns when the passive response already exceeds a hard output bound (the
/// hard-constrained QP is then likely infeasible at some steps); notes it for
/// soft bounds.
pub fn feasibility(
    plant: &Continuous,
    step: f64,
    scenarios: &[Scenario],
    constraints: &[OutputConstraint],
    excitation: Excitation,
) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    if constraints.iter().any(|c| c.output >= plant.c.nrows()) {
        return out;
    }
    for sc in scenarios {
        let Some(peaks) = passive_peaks(plant, step, sc, constraints) else {
            out.push(diagnostic(
                Severity::Warning,
                "passive-run-failed",
                format!(
                    "scenario {}: the passive run could not be simulated",
                    sc.name
                ),
                None,
            ));
            continue;
        };
        for (index, (c, p)) in constraints.iter().zip(peaks).enumerate() {
            if p.value <= c.max {
                continue;
            }
            let key = format!("mpc.constraints.output[{index}].max");
            let msg = format!(
                "passive {} peaks at {:.4} (t = {:.3} s) on scenario {} > bound {}",
                c.name, p.value, p.time, sc.name, c.max
            );
            out.push(super::at(key, match c.softness {
                Softness::Hard => diagnostic(
                    Severity::Warning,
                    "passive-exceeds-hard-bound",
                    format!(
                        "{msg}: {} alone exceeds the bound, so the hard-constrained QP can \
                         become infeasible (the controller then falls back to the \
                         input-constrained optimum, flagged Infeasible)",
                        excitation.alone()
                    ),
                    Some(format!(
                        "soften constraint {} (`soft = {{ linear = …, quadratic = … }}`) or raise its bound",
                        c.name
                    )),
                ),
                Softness::Soft { .. } => diagnostic(
                    Severity::Info,
                    "passive-exceeds-soft-bound",
                    format!("{msg}: the soft constraint will be active"),
                    None,
                ),
            }));
        }
    }
    out
}

/// The largest magnitude a simulated signal may reach: verify's statistics sum squares over
/// a run of up to `1e8` plant steps (`spec`'s limit on a scenario), so every signal must
/// stay within `√(f64::MAX / 1e8) ≈ 1.3e150`; this is that, rounded down.
pub const SIGNAL_LIMIT: f64 = 1e150;

/// The largest magnitude of one signal over a passive run, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct Extreme {
    /// `zr` (the road, or the disturbance's integral), `w`, a state or an output: its name.
    pub signal: String,
    /// Its largest magnitude (`inf` when the run overflows, NaN never: a NaN counts as
    /// `inf`).
    pub peak: f64,
    /// When, s.
    pub time: f64,
}

/// The passive plant (`u = 0`) on `road` from `x0` (zero when empty), integrated as
/// [`passive_peaks`] does, for at most `MAX_STEPS` plant steps: the largest magnitude of
/// the road `zr`, its mean velocity `w`, every state and every output (`names`: the
/// states', then the outputs'). `None` when the road cannot be built.
pub fn passive_extreme(
    plant: &Continuous,
    step: f64,
    duration: f64,
    road: &spec::Road,
    x0: &[f64],
    names: &[String],
) -> Option<Extreme> {
    let steps = (duration / step).ceil();
    if !(steps.is_finite() && steps >= 1.0 && step > 0.0) {
        return None;
    }
    let steps = (steps as usize).min(MAX_STEPS);
    let zr = road::profile(road, step, steps).ok()?;
    let w = road::mean_velocities(&zr, step);
    let n = plant.n();
    // into the first disturbance, the one a scenario drives
    let (f, e) = (plant.f.column(0), plant.e.column(0));
    let deriv = |w: f64, x: &DVector<f64>| &plant.a * x + f * w;
    let mut s = DVector::<f64>::from_fn(n, |i, _| x0.get(i).copied().unwrap_or(0.0));
    let mut best = Extreme {
        signal: String::new(),
        peak: -1.0,
        time: 0.0,
    };
    let see = |best: &mut Extreme, name: &str, v: f64, t: f64| {
        let m = if v.is_nan() { f64::INFINITY } else { v.abs() };
        if m > best.peak {
            *best = Extreme {
                signal: name.to_string(),
                peak: m,
                time: t,
            };
        }
    };
    let name = |i: usize| names.get(i).map_or("?", String::as_str);
    for (i, v) in s.iter().enumerate() {
        see(&mut best, name(i), *v, 0.0);
    }
    for (k, &wk) in w.iter().enumerate() {
        let t = (k + 1) as f64 * step;
        let k1 = deriv(wk, &s);
        let k2 = deriv(wk, &(&s + &k1 * (step / 2.0)));
        let k3 = deriv(wk, &(&s + &k2 * (step / 2.0)));
        let k4 = deriv(wk, &(&s + &k3 * step));
        s += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (step / 6.0);
        see(&mut best, "zr", zr[k + 1], t);
        see(&mut best, "w", wk, t);
        for (i, v) in s.iter().enumerate() {
            see(&mut best, name(i), *v, t);
        }
        let y = &plant.c * &s + e * wk;
        for (l, v) in y.iter().enumerate() {
            see(&mut best, name(n + l), *v, t);
        }
        if best.peak.is_infinite() {
            break;
        }
    }
    Some(best)
}

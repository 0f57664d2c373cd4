//! The steady-state Kalman filter an emitted `estimator` module runs (synth/MATH.md, "The
//! estimator"), and the loop that wires it to a controller: sensors in, inputs out.
//!
//! Each period `k` the sensors give `y(k−d)` (`d` = `NB − 1` periods of delay) and the
//! inputs `u(k−1)` of the last period are known. With the inputs buffered as
//! `u(k−d−1) … u(k−1)`:
//! 1. time update of the last measurement's estimate: `x̂⁻ = Ã x̂ + B̃ u(k−d−1) + G e`;
//! 2. measurement update: `e = y − C x̂⁻ − D u(k−d−1)`, `x̂ = x̂⁻ + M e`;
//! 3. the estimate of `x(k)`: `x̂` carried over the delay with `u(k−d) … u(k−1)` (the first
//!    step adds `G e`).
//!
//! A measurement with a NaN, an infinity or a value beyond its sensor's range is rejected
//! (`x̂ = x̂⁻`, the model alone), and the next valid one corrects the estimate again; a
//! non-finite input is taken as 0 for the model. Should the estimate itself stop being finite
//! (data so large that it overflows), the filter restarts from zero. No allocation, every
//! loop bounded by the sizes.

// Index loops mirror the math.
#![allow(clippy::needless_range_loop)]

use super::controller::{Controller, Decision};
use super::real::Real;
use super::status::Status;

/// The filter of one design: the model `Ã`, `B̃`, the measured rows `C`, `D`, the gains `M`
/// and `G`, the sensor ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tables<T, const NX: usize, const NU: usize, const NY: usize> {
    /// `Ã` (NX × NX).
    pub a: [[T; NX]; NX],
    /// `B̃` (NX × NU).
    pub b: [[T; NU]; NX],
    /// `C_m` (NY × NX): the measured outputs' rows of `C`.
    pub c: [[T; NX]; NY],
    /// `D_m` (NY × NU).
    pub d: [[T; NU]; NY],
    /// Filter gain `M` (NX × NY).
    pub m: [[T; NY]; NX],
    /// `G = L − Ã M` (NX × NY).
    pub g: [[T; NY]; NX],
    /// Each sensor's range: `|y_i| > range_i` is a fault (`∞`: none).
    pub range: [T; NY],
}

/// What the filter did with a measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Measurement {
    /// Used: the estimate is corrected by it.
    Used,
    /// Rejected (NaN, an infinity, or beyond its sensor's range): the estimate is the model's
    /// prediction alone; the next valid measurement corrects it.
    Rejected,
    /// The estimate stopped being finite (data too large): the filter restarted from zero.
    Restarted,
}

/// The filter's memory: the last measurement's estimate and correction, the inputs of the
/// delay.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimator<T: Real, const NX: usize, const NU: usize, const NY: usize, const NB: usize> {
    tables: &'static Tables<T, NX, NU, NY>,
    /// `x̂` of the last measurement.
    posterior: [T; NX],
    /// `G e` of the last measurement.
    correction: [T; NX],
    /// `u(k−d−1) … u(k−1)`, oldest first.
    inputs: [[T; NU]; NB],
    /// Whether a measurement has been taken since the start.
    started: bool,
}

/// One period's estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<T, const NX: usize> {
    /// The estimate of the state now, `x̂(k)`.
    pub x: [T; NX],
    /// What the filter did with the measurement.
    pub measurement: Measurement,
}

impl<T: Real, const NX: usize, const NU: usize, const NY: usize, const NB: usize>
    Estimator<T, NX, NU, NY, NB>
{
    /// A filter of `tables` that starts from `x̂ = 0`.
    pub const fn new(tables: &'static Tables<T, NX, NU, NY>) -> Self {
        Self {
            tables,
            posterior: [T::ZERO; NX],
            correction: [T::ZERO; NX],
            inputs: [[T::ZERO; NU]; NB],
            started: false,
        }
    }

    /// Forget everything: start again from `x̂ = 0`.
    pub fn reset(&mut self) {
        *self = Self::new(self.tables);
    }

    /// Start from the estimate `x` of the state at the next measurement's time instead of 0.
    pub fn start_at(&mut self, x: &[T; NX]) {
        self.reset();
        self.posterior = *x;
    }

    /// One period: `y` the measurement that arrives now (of `NB − 1` periods ago), `u_prev`
    /// the inputs applied over the last period. Never panics.
    pub fn update(&mut self, y: &[T; NY], u_prev: &[T; NU]) -> Estimate<T, NX> {
        let t = self.tables;
        let mut u = [T::ZERO; NU];
        for r in 0..NU {
            if u_prev[r].is_finite() {
                u[r] = u_prev[r];
            }
        }
        for i in 1..NB {
            self.inputs[i - 1] = self.inputs[i];
        }
        if let Some(newest) = self.inputs.last_mut() {
            *newest = u;
        }
        // the inputs over the period that ends at the measurement's time (the model's
        // `u(k−d−1)`): the oldest buffered
        let before = self.inputs.first().copied().unwrap_or(u);
        // 1. the time update of the last measurement's estimate
        let mut prior = self.posterior;
        if self.started {
            prior = propagate(t, &self.posterior, &before, &self.correction);
        }
        // 2. the measurement update
        let mut valid = true;
        for i in 0..NY {
            valid &= y[i].is_finite() && y[i].abs() <= t.range[i];
        }
        let measurement = if valid {
            let mut e = [T::ZERO; NY];
            for i in 0..NY {
                let mut predicted = T::ZERO;
                for j in 0..NX {
                    predicted += t.c[i][j] * prior[j];
                }
                for r in 0..NU {
                    predicted += t.d[i][r] * before[r];
                }
                e[i] = y[i] - predicted;
            }
            for j in 0..NX {
                let (mut fix, mut through_w) = (T::ZERO, T::ZERO);
                for i in 0..NY {
                    fix += t.m[j][i] * e[i];
                    through_w += t.g[j][i] * e[i];
                }
                self.posterior[j] = prior[j] + fix;
                self.correction[j] = through_w;
            }
            Measurement::Used
        } else {
            self.posterior = prior;
            self.correction = [T::ZERO; NX];
            Measurement::Rejected
        };
        self.started = true;
        // 3. the estimate now: carried over the delay
        let mut x = self.posterior;
        for i in 1..NB {
            let correction = if i == 1 {
                self.correction
            } else {
                [T::ZERO; NX]
            };
            x = propagate(t, &x, &self.inputs[i], &correction);
        }
        if !(super::support::all_finite(&x) && super::support::all_finite(&self.posterior)) {
            self.reset();
            return Estimate {
                x: [T::ZERO; NX],
                measurement: Measurement::Restarted,
            };
        }
        Estimate { x, measurement }
    }
}

/// `Ã x + B̃ u + c`.
fn propagate<T: Real, const NX: usize, const NU: usize, const NY: usize>(
    t: &Tables<T, NX, NU, NY>,
    x: &[T; NX],
    u: &[T; NU],
    c: &[T; NX],
) -> [T; NX] {
    let mut next = [T::ZERO; NX];
    for i in 0..NX {
        let mut v = c[i];
        for j in 0..NX {
            v += t.a[i][j] * x[j];
        }
        for r in 0..NU {
            v += t.b[i][r] * u[r];
        }
        next[i] = v;
    }
    next
}

/// An estimator and one controller of the same module, wired: each period the
/// measurements in, the inputs to apply out (the controller sees the estimate and the inputs
/// it returned the period before).
#[derive(Clone, Copy, Debug)]
pub struct Feedback<C, T: Real, const NX: usize, const NU: usize, const NY: usize, const NB: usize>
{
    /// The estimator.
    pub estimator: Estimator<T, NX, NU, NY, NB>,
    /// The controller.
    pub controller: C,
    /// The inputs returned last period (0 at the start).
    u_prev: [T; NU],
}

/// What one period of [`Feedback`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedbackOutput<O, T, const NX: usize, const NU: usize> {
    /// The inputs to apply now (0 when the controller could not run).
    pub u: [T; NU],
    /// The controller's answer (`None` when the preview or the reference given was shorter
    /// than the controller's: then `u = 0` and `status` is `InvalidInput`).
    pub controller: Option<O>,
    /// The controller's status.
    pub status: Status,
    /// The state estimate the controller saw.
    pub x: [T; NX],
    /// What the estimator did with the measurement.
    pub measurement: Measurement,
}

impl<C, T, const NX: usize, const NU: usize, const NY: usize, const NB: usize>
    Feedback<C, T, NX, NU, NY, NB>
where
    C: Controller<Real = T>,
    T: Real,
{
    /// `controller` fed by `estimator`, both at their start.
    pub const fn new(estimator: Estimator<T, NX, NU, NY, NB>, controller: C) -> Self {
        Self {
            estimator,
            controller,
            u_prev: [T::ZERO; NU],
        }
    }

    /// Forget everything (the estimate, the controller's warm start, the last inputs).
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.controller.reset();
        self.u_prev = [T::ZERO; NU];
    }

    /// One period: the measurements `y` in, the inputs to apply out; `preview` is the
    /// controller's disturbance preview (ignored by a controller without one). A controller
    /// that follows references gets the reference 0 ([`Feedback::step_tracking`] gives it
    /// one). Never panics.
    pub fn step(&mut self, y: &[T; NY], preview: &[T]) -> FeedbackOutput<C::Output, T, NX, NU> {
        self.period(y, |x, u_prev| C::input(x, u_prev, preview))
    }

    /// [`Feedback::step`] with the controller's reference (`Controller::N_REFERENCE` numbers,
    /// [`Controller::tracking_input`]; ignored by a controller without references): too short
    /// a reference gives `u = 0` and `InvalidInput`, as too short a preview does.
    pub fn step_tracking(
        &mut self,
        y: &[T; NY],
        reference: &[T],
        preview: &[T],
    ) -> FeedbackOutput<C::Output, T, NX, NU> {
        self.period(y, |x, u_prev| {
            C::tracking_input(x, u_prev, reference, preview)
        })
    }

    /// One period with the controller's input built by `input` from the estimate and the
    /// last inputs.
    fn period(
        &mut self,
        y: &[T; NY],
        input: impl FnOnce(&[T; NX], &[T; NU]) -> Option<C::Input>,
    ) -> FeedbackOutput<C::Output, T, NX, NU> {
        let estimate = self.estimator.update(y, &self.u_prev);
        let Some(input) = input(&estimate.x, &self.u_prev) else {
            self.u_prev = [T::ZERO; NU];
            return FeedbackOutput {
                u: [T::ZERO; NU],
                controller: None,
                status: Status::InvalidInput,
                x: estimate.x,
                measurement: estimate.measurement,
            };
        };
        let out = self.controller.step(&input);
        let mut u = [T::ZERO; NU];
        for (slot, v) in u.iter_mut().zip(out.u()) {
            *slot = *v;
        }
        self.u_prev = u;
        FeedbackOutput {
            u,
            controller: Some(out),
            status: out.status(),
            x: estimate.x,
            measurement: estimate.measurement,
        }
    }
}

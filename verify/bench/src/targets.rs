//! A generated controller loaded with the inputs of one recorded run, ready
//! to be timed: [`step_target`] for any controller (through its
//! `synth_runtime::Controller`), [`mpc_target`] for an MPC whose module's QP
//! tables the benchmark also reads ([`Mpc`]). Both are generic, so the timed
//! loops call the controller's `step`, the module's `schedule`, `qp_data` and
//! `qp::solve` directly.

use std::hint::black_box;
use std::time::{Duration, Instant};

use synth_runtime::{Controller, Kind, QpData, Real, qp};

use super::floor::{self, Floor, Known, Shape};
use super::record::Recorded;
use super::solvers::{Answer, DenseQp, Outcome};

/// One controller and the recorded inputs it replays, in order, with one
/// controller instance (its warm start carried from step to step, and from the
/// last step of the run back to the first when a pass starts over).
pub trait StepTarget {
    /// Number of recorded steps.
    fn len(&self) -> usize;
    /// Whether there are no recorded steps.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Forget the warm start.
    fn reset(&mut self);
    /// `iters` steps, cycling through the recorded inputs; the total time
    /// (for criterion's `iter_custom`).
    fn run(&mut self, iters: u64) -> Duration;
    /// One pass over the recorded inputs, each `step` timed alone; appends ns.
    fn latencies(&mut self, out: &mut Vec<f64>);
    /// The QP side, for the MPC controllers.
    fn qp(&mut self) -> Option<&mut dyn QpTarget>;
}

/// The QP of each recorded step, and its parts.
pub trait QpTarget {
    /// The QPs `(H, f, A, b)` of every recorded step, from the module's
    /// `qp_data` (T–S fuzzy MPC: at the weights of its `schedule`).
    fn problems(&self) -> Vec<DenseQp>;
    /// The generated solver's answers to [`QpTarget::problems`], solved in
    /// order with one warm-started workspace and the module's iteration bound.
    fn solve_all(&mut self) -> Vec<Answer>;
    /// `iters` QP solves alone (data prepared beforehand), cycling; total time.
    fn run_qp(&mut self, iters: u64) -> Duration;
    /// One pass of each part of a step, timed alone per step: `fuzzy`
    /// (`schedule`, T–S fuzzy MPC only), `assembly` (`qp_data`), `qp`
    /// (`qp::solve`, warm-started), and `floor`: the step's unavoidable arithmetic
    /// ([`crate::floor`]) with the working set of that step's answer (and, T–S fuzzy MPC,
    /// the module's `schedule`). Appends ns per part.
    fn stage_latencies(&mut self, out: &mut Vec<(&'static str, Vec<f64>)>);
}

/// A controller and the recorded inputs it replays: the step side of every target.
struct Replay<C: Controller> {
    inputs: Vec<C::Input>,
    ctrl: C,
    next: usize,
}

impl<C: Controller> Replay<C> {
    /// `ctrl` with the module's input of each recorded step (the measurement rounded to
    /// `C::Real`), or `None` when there is none or one does not fit the module (a state of
    /// another length, a preview too short).
    fn new(ctrl: C, steps: &[Recorded]) -> Option<Self> {
        let real =
            |v: &[f64]| -> Vec<C::Real> { v.iter().map(|&x| C::Real::from_f64(x)).collect() };
        let inputs: Option<Vec<C::Input>> = steps
            .iter()
            .map(|r| C::input(&real(&r.x), &real(&r.u_prev), &real(&r.preview)))
            .collect();
        inputs.filter(|i| !i.is_empty()).map(|inputs| Replay {
            inputs,
            ctrl,
            next: 0,
        })
    }

    fn reset(&mut self) {
        self.ctrl.reset();
        self.next = 0;
    }

    fn run(&mut self, iters: u64) -> Duration {
        let n = self.inputs.len();
        let start = Instant::now();
        for _ in 0..iters {
            black_box(self.ctrl.step(black_box(&self.inputs[self.next])));
            self.next = if self.next + 1 == n { 0 } else { self.next + 1 };
        }
        start.elapsed()
    }

    fn latencies(&mut self, out: &mut Vec<f64>) {
        for input in &self.inputs {
            let start = Instant::now();
            black_box(self.ctrl.step(black_box(input)));
            out.push(start.elapsed().as_nanos() as f64);
        }
    }
}

impl<C: Controller> StepTarget for Replay<C> {
    fn len(&self) -> usize {
        self.inputs.len()
    }
    fn reset(&mut self) {
        Replay::reset(self);
    }
    fn run(&mut self, iters: u64) -> Duration {
        Replay::run(self, iters)
    }
    fn latencies(&mut self, out: &mut Vec<f64>) {
        Replay::latencies(self, out);
    }
    fn qp(&mut self) -> Option<&mut dyn QpTarget> {
        None
    }
}

/// `ctrl` (any generated controller) loaded with the recorded inputs, its step timed; no
/// QP side. `None` when there are no inputs or one does not fit the module (wrong state or
/// preview length).
pub fn step_target<C: Controller + 'static>(
    ctrl: C,
    steps: &[Recorded],
) -> Option<Box<dyn StepTarget>> {
    Some(Box::new(Replay::new(ctrl, steps)?))
}

/// The preview bases a step started from the nominal weights adds: the nominal cost's and
/// those of the scheduled weights (`table_weights`) whose preview basis is stored
/// (`fw_of_weight`).
pub const fn nominal_preview_bases<const NT: usize, const NW: usize>(
    table_weights: &[usize; NT],
    fw_of_weight: &[Option<usize>; NW],
) -> usize {
    let mut n = 1;
    let mut t = 0;
    while t < NT {
        if fw_of_weight[table_weights[t]].is_some() {
            n += 1;
        }
        t += 1;
    }
    n
}

/// What the QP side of the benchmarks reads of a generated MPC controller beyond its
/// `synth_runtime::Controller`: its module's constraint tables, iteration bound and QP data,
/// of `NV` variables (`NM` moves, `NS` slacks), `NC` rows (`ND` pairs), `NX` states, horizon
/// `NP` and `NW` weights. Implemented for each controller a benchmark times this way
/// (`suite.rs`), each item the module's own.
pub trait Mpc<
    const NV: usize,
    const NC: usize,
    const NX: usize,
    const NP: usize,
    const NM: usize,
    const NS: usize,
    const ND: usize,
    const NW: usize,
>: Controller<Real = f64>
{
    /// `A`.
    const A: &'static [[f64; NV]; NC];
    /// `ROW_SCALE`.
    const ROW_SCALE: &'static [f64; NC];
    /// `MAX_ITERATIONS`.
    const MAX_ITERATIONS: u32;
    /// `N_BOUNDED`.
    const N_BOUNDED: usize;
    /// `shared::PAIR_BLOCK_NORMS`.
    const PAIR_BLOCK_NORMS: &'static [[f64; 2]];
    /// The preview's gradient bases ([`Shape::preview_bases`]): `N_FW` of a scheduled
    /// module with preview, 1 for a fixed one with preview, 0 without.
    const PREVIEW_BASES: usize;
    /// The Hessian and gradient bases a scheduled step adds ([`Shape::scheduled_weights`]):
    /// `N_WEIGHTS`, or, started from the nominal weights (`H_NOMINAL`), the scheduled
    /// weights' and the nominal cost; 0 for fixed weights.
    const COST_BASES: usize;
    /// The weights of a step: `schedule`'s (T–S fuzzy MPC), else `NOMINAL_WEIGHTS`.
    fn weights(input: &Self::Input) -> [f64; NW];
    /// `qp_data` at these weights (a fixed-weight MPC: its own).
    fn qp_data(input: &Self::Input, weights: &[f64; NW]) -> QpData<f64, NV, NC>;
}

/// `(H, f, b)` of one step (`A` is the module's constant).
type Prepared<const NV: usize, const NC: usize> = ([[f64; NV]; NV], [f64; NV], [f64; NC]);

/// What the floor reads of a step's input.
struct FloorInput<const NX: usize, const NP: usize> {
    x: [f64; NX],
    u_prev: f64,
    /// The recorded preview, or zeros for a module without one.
    preview: [f64; NP],
}

/// An MPC controller with its recorded inputs and the QP side of each step.
struct MpcTarget<
    C: Mpc<NV, NC, NX, NP, NM, NS, ND, NW>,
    const NV: usize,
    const NC: usize,
    const NX: usize,
    const NP: usize,
    const NM: usize,
    const NS: usize,
    const ND: usize,
    const NW: usize,
> {
    replay: Replay<C>,
    /// The floor of the step's arithmetic, what it reads of each input, and what it is
    /// told of each step's answer (its active rows, the blocks its slack check screens);
    /// `None` for a plant of several inputs, which the floor's loops do not model.
    floor: Option<Box<Floor<NV, NC, NX, NP, NM, NS, ND>>>,
    floor_inputs: Vec<FloorInput<NX, NP>>,
    active: Vec<Known>,
    weights: Vec<[f64; NW]>,
    prepared: Vec<Prepared<NV, NC>>,
    ws: Box<qp::Workspace<f64, NV, NC>>,
    next_qp: usize,
}

impl<
    C: Mpc<NV, NC, NX, NP, NM, NS, ND, NW>,
    const NV: usize,
    const NC: usize,
    const NX: usize,
    const NP: usize,
    const NM: usize,
    const NS: usize,
    const ND: usize,
    const NW: usize,
> StepTarget for MpcTarget<C, NV, NC, NX, NP, NM, NS, ND, NW>
{
    fn len(&self) -> usize {
        self.replay.inputs.len()
    }
    fn reset(&mut self) {
        self.replay.reset();
        self.ws.clear();
        self.next_qp = 0;
    }
    fn run(&mut self, iters: u64) -> Duration {
        self.replay.run(iters)
    }
    fn latencies(&mut self, out: &mut Vec<f64>) {
        self.replay.latencies(out);
    }
    fn qp(&mut self) -> Option<&mut dyn QpTarget> {
        Some(self)
    }
}

impl<
    C: Mpc<NV, NC, NX, NP, NM, NS, ND, NW>,
    const NV: usize,
    const NC: usize,
    const NX: usize,
    const NP: usize,
    const NM: usize,
    const NS: usize,
    const ND: usize,
    const NW: usize,
> QpTarget for MpcTarget<C, NV, NC, NX, NP, NM, NS, ND, NW>
{
    fn problems(&self) -> Vec<DenseQp> {
        self.replay
            .inputs
            .iter()
            .zip(&self.weights)
            .map(|(input, w)| {
                let QpData { h, f, a, b } = C::qp_data(input, w);
                DenseQp::from_arrays(&h, &f, &a, &b)
            })
            .collect()
    }
    fn solve_all(&mut self) -> Vec<Answer> {
        let mut ws: Box<qp::Workspace<f64, NV, NC>> = Box::new(qp::Workspace::new());
        self.prepared
            .iter()
            .map(|(h, f, b)| {
                let r = qp::solve(h, f, C::A, b, C::MAX_ITERATIONS, &mut ws);
                let outcome = match r.status {
                    qp::QpStatus::Optimal => Outcome::Solved(r.z.to_vec()),
                    qp::QpStatus::Infeasible => Outcome::Infeasible,
                    other => Outcome::Failed(format!("{other:?}")),
                };
                Answer {
                    outcome,
                    iterations: r.iterations,
                }
            })
            .collect()
    }
    fn run_qp(&mut self, iters: u64) -> Duration {
        let n = self.prepared.len();
        let start = Instant::now();
        for _ in 0..iters {
            let (h, f, b) = &self.prepared[self.next_qp];
            black_box(qp::solve(
                black_box(h),
                black_box(f),
                C::A,
                black_box(b),
                C::MAX_ITERATIONS,
                &mut self.ws,
            ));
            self.next_qp = if self.next_qp + 1 == n {
                0
            } else {
                self.next_qp + 1
            };
        }
        start.elapsed()
    }
    fn stage_latencies(&mut self, out: &mut Vec<(&'static str, Vec<f64>)>) {
        let inputs = &self.replay.inputs;
        if C::KIND == Kind::TsfoMpc {
            let mut t = Vec::with_capacity(inputs.len());
            for input in inputs {
                let start = Instant::now();
                black_box(C::weights(black_box(input)));
                t.push(start.elapsed().as_nanos() as f64);
            }
            out.push(("fuzzy", t));
        }
        let mut t = Vec::with_capacity(inputs.len());
        for (input, w) in inputs.iter().zip(&self.weights) {
            let start = Instant::now();
            black_box(C::qp_data(black_box(input), black_box(w)));
            t.push(start.elapsed().as_nanos() as f64);
        }
        out.push(("assembly", t));
        let mut t = Vec::with_capacity(inputs.len());
        for (h, f, b) in &self.prepared {
            let start = Instant::now();
            black_box(qp::solve(
                black_box(h),
                black_box(f),
                C::A,
                black_box(b),
                C::MAX_ITERATIONS,
                &mut self.ws,
            ));
            t.push(start.elapsed().as_nanos() as f64);
        }
        out.push(("qp", t));
        let Some(floor) = self.floor.as_mut() else {
            return;
        };
        let mut t = Vec::with_capacity(inputs.len());
        for ((input, f), known) in inputs.iter().zip(&self.floor_inputs).zip(&self.active) {
            let start = Instant::now();
            let (input, f) = black_box((input, f));
            let w = C::weights(input);
            let preview = f.preview;
            black_box(floor.step(&f.x, f.u_prev, &preview, &w, *known));
            t.push(start.elapsed().as_nanos() as f64);
        }
        out.push(("floor", t));
    }
}

/// `ctrl` (an MPC of a module the benchmark reads, [`Mpc`]) loaded with the recorded
/// inputs: its step timed, and the QP side of each step — the QP at the step's weights,
/// solved once to learn the floor's [`Known`]. `None` as [`step_target`].
pub fn mpc_target<
    C: Mpc<NV, NC, NX, NP, NM, NS, ND, NW> + 'static,
    const NV: usize,
    const NC: usize,
    const NX: usize,
    const NP: usize,
    const NM: usize,
    const NS: usize,
    const ND: usize,
    const NW: usize,
>(
    ctrl: C,
    steps: &[Recorded],
) -> Option<Box<dyn StepTarget>> {
    let replay = Replay::new(ctrl, steps)?;
    let has_preview = C::N_PREVIEW > 0;
    // the floor models the loops of a module of one input
    let one_input = steps.iter().all(|r| r.u_prev.len() == 1);
    let floor_inputs = steps
        .iter()
        .filter(|_| one_input)
        .map(|r| {
            Some(FloorInput {
                x: r.x.as_slice().try_into().ok()?,
                u_prev: r.u_prev[0],
                preview: if has_preview {
                    r.preview.get(..NP)?.try_into().ok()?
                } else {
                    [0.0; NP]
                },
            })
        })
        .collect::<Option<Vec<_>>>()?;
    let weights: Vec<[f64; NW]> = replay.inputs.iter().map(C::weights).collect();
    let prepared: Vec<Prepared<NV, NC>> = replay
        .inputs
        .iter()
        .zip(&weights)
        .map(|(input, w)| {
            let QpData { h, f, b, .. } = C::qp_data(input, w);
            (h, f, b)
        })
        .collect();
    let mut ws: Box<qp::Workspace<f64, NV, NC>> = Box::new(qp::Workspace::new());
    let active = prepared
        .iter()
        .map(|(h, f, b)| {
            let r = qp::solve(h, f, C::A, b, C::MAX_ITERATIONS, &mut ws);
            let b_hat: Vec<f64> = b.iter().zip(C::ROW_SCALE).map(|(b, s)| b * s).collect();
            Known {
                n_active: ws.active().iter().filter(|&&a| a).count(),
                screened_blocks: floor::screened_blocks(
                    C::PAIR_BLOCK_NORMS,
                    f64::SCREEN_MARGIN,
                    &b_hat,
                    &r.z,
                    NM,
                ),
            }
        })
        .collect();
    let floor = one_input.then(|| {
        Floor::new(Shape {
            n_bounded: C::N_BOUNDED,
            scheduled_weights: if C::KIND == Kind::TsfoMpc {
                C::COST_BASES
            } else {
                0
            },
            preview_bases: C::PREVIEW_BASES,
            preview: has_preview,
        })
    });
    Some(Box::new(MpcTarget {
        replay,
        floor,
        floor_inputs,
        active,
        weights,
        prepared,
        ws: Box::new(qp::Workspace::new()),
        next_qp: 0,
    }))
}

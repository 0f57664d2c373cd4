//! A generated controller loaded with the inputs of one recorded run, ready
//! to be timed: [`bench_target!`](crate::bench_target) builds one from a
//! generated module, monomorphic, so that the timed loops call the module's
//! `step`, `schedule`, `qp_data` and `qp::solve` directly.

use std::time::Duration;

use super::solvers::{Answer, DenseQp};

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

/// `Box<dyn StepTarget>` for one controller of a generated module, loaded with
/// recorded inputs (`&[Recorded]`), or `None` when a recorded input does not
/// fit the module (wrong state or preview length).
///
/// `bench_target!(tsfo_mpc [generated::vehicle_zoh] steps, preview)`: the
/// controller (`lqr`, `mpc`, `tsfo_mpc`), the module, the inputs, and
/// `preview` when the module's MPC `Input` has the road preview.
#[macro_export]
macro_rules! bench_target {
    (lqr [$($m:ident)::+] $steps:expr) => {{
        use $($m)::+::lqr as module;
        use ::std::hint::black_box;
        use ::std::time::Instant;
        struct Target {
            inputs: ::std::vec::Vec<module::Input>,
            ctrl: module::Controller,
            next: usize,
        }
        impl $crate::targets::StepTarget for Target {
            fn len(&self) -> usize {
                self.inputs.len()
            }
            fn reset(&mut self) {
                self.ctrl = module::Controller::new();
                self.next = 0;
            }
            fn run(&mut self, iters: u64) -> ::std::time::Duration {
                let n = self.inputs.len();
                let start = Instant::now();
                for _ in 0..iters {
                    black_box(self.ctrl.step(black_box(&self.inputs[self.next])));
                    self.next = if self.next + 1 == n { 0 } else { self.next + 1 };
                }
                start.elapsed()
            }
            fn latencies(&mut self, out: &mut ::std::vec::Vec<f64>) {
                for input in &self.inputs {
                    let start = Instant::now();
                    black_box(self.ctrl.step(black_box(input)));
                    out.push(start.elapsed().as_nanos() as f64);
                }
            }
            fn qp(&mut self) -> ::std::option::Option<&mut dyn $crate::targets::QpTarget> {
                None
            }
        }
        let steps: &[$crate::record::Recorded] = $steps;
        let inputs: ::std::option::Option<::std::vec::Vec<module::Input>> = steps
            .iter()
            .map(|r| Some(module::Input { x: $crate::verify::controllers::to_array(&r.x)? }))
            .collect();
        inputs.filter(|i| !i.is_empty()).map(|inputs| {
            ::std::boxed::Box::new(Target { inputs, ctrl: module::Controller::new(), next: 0 })
                as ::std::boxed::Box<dyn $crate::targets::StepTarget>
        })
    }};
    (@input [$($m:ident)::+] $sub:ident $r:ident) => {
        $($m)::+::$sub::Input { x: $crate::verify::controllers::to_array(&$r.x)?, u_prev: $r.u_prev }
    };
    (@input [$($m:ident)::+] $sub:ident $r:ident preview) => {
        $($m)::+::$sub::Input {
            x: $crate::verify::controllers::to_array(&$r.x)?,
            u_prev: $r.u_prev,
            preview: $crate::verify::controllers::to_array($r.preview.get(..$($m)::+::$sub::NP)?)?,
        }
    };
    (@weights mpc $module:ident $input:expr) => {{ let _ = $input; $module::NOMINAL_WEIGHTS }};
    (@weights tsfo_mpc $module:ident $input:expr) => { $module::schedule($input) };
    (@data mpc $module:ident $input:expr, $w:expr) => {{ let _ = $w; $module::qp_data($input) }};
    (@data tsfo_mpc $module:ident $input:expr, $w:expr) => { $module::qp_data($input, $w) };
    (@fuzzy mpc) => { false };
    (@fuzzy tsfo_mpc) => { true };
    (@scheduled mpc $module:ident) => { 0 };
    (@scheduled tsfo_mpc $module:ident) => { $module::N_WEIGHTS };
    (@preview_bases mpc $module:ident preview) => { 1 };
    (@preview_bases tsfo_mpc $module:ident preview) => { $module::N_FW };
    (@preview_bases $sub:ident $module:ident) => { 0 };
    (@has_preview preview) => { true };
    (@has_preview) => { false };
    (@preview $module:ident $input:ident preview) => { $input.preview };
    (@preview $module:ident $input:ident) => { [0.0; $module::NP] };
    ($sub:ident [$($m:ident)::+] $steps:expr $(, $flag:ident)?) => {{
        use $($m)::+::$sub as module;
        use ::synth_runtime::qp;
        use ::std::hint::black_box;
        use ::std::time::Instant;
        type Ws = qp::Workspace<f64, { module::N_VAR }, { module::N_CON }>;
        // `(H, f, b)` of one step (`A` is the module's constant).
        type Prepared = ([[f64; module::N_VAR]; module::N_VAR], [f64; module::N_VAR], [f64; module::N_CON]);
        type Floor = $crate::floor::Floor<
            { module::N_VAR },
            { module::N_CON },
            { module::NX },
            { module::NP },
            { module::N_MOVES },
            { module::N_SLACK },
            { $($m)::+::shared::N_PAIRS },
        >;
        struct Target {
            /// The floor of the step's arithmetic, and what it is told of each step's answer
            /// (its active rows, the blocks its slack check screens).
            floor: ::std::boxed::Box<Floor>,
            active: ::std::vec::Vec<$crate::floor::Known>,
            inputs: ::std::vec::Vec<module::Input>,
            weights: ::std::vec::Vec<[f64; module::N_WEIGHTS]>,
            prepared: ::std::vec::Vec<Prepared>,
            ctrl: module::Controller,
            ws: ::std::boxed::Box<Ws>,
            next: usize,
            next_qp: usize,
        }
        impl $crate::targets::StepTarget for Target {
            fn len(&self) -> usize {
                self.inputs.len()
            }
            fn reset(&mut self) {
                self.ctrl.reset();
                self.ws.clear();
                self.next = 0;
                self.next_qp = 0;
            }
            fn run(&mut self, iters: u64) -> ::std::time::Duration {
                let n = self.inputs.len();
                let start = Instant::now();
                for _ in 0..iters {
                    black_box(self.ctrl.step(black_box(&self.inputs[self.next])));
                    self.next = if self.next + 1 == n { 0 } else { self.next + 1 };
                }
                start.elapsed()
            }
            fn latencies(&mut self, out: &mut ::std::vec::Vec<f64>) {
                for input in &self.inputs {
                    let start = Instant::now();
                    black_box(self.ctrl.step(black_box(input)));
                    out.push(start.elapsed().as_nanos() as f64);
                }
            }
            fn qp(&mut self) -> ::std::option::Option<&mut dyn $crate::targets::QpTarget> {
                Some(self)
            }
        }
        impl $crate::targets::QpTarget for Target {
            fn problems(&self) -> ::std::vec::Vec<$crate::solvers::DenseQp> {
                self.inputs
                    .iter()
                    .zip(&self.weights)
                    .map(|(input, w)| {
                        let ::synth_runtime::QpData { h, f, a, b } =
                            $crate::bench_target!(@data $sub module input, w);
                        $crate::solvers::DenseQp::from_arrays(&h, &f, &a, &b)
                    })
                    .collect()
            }
            fn solve_all(&mut self) -> ::std::vec::Vec<$crate::solvers::Answer> {
                use $crate::solvers::{Answer, Outcome};
                let mut ws: ::std::boxed::Box<Ws> = ::std::boxed::Box::new(qp::Workspace::new());
                self.prepared
                    .iter()
                    .map(|(h, f, b)| {
                        let r = qp::solve(h, f, &module::A, b, module::MAX_ITERATIONS, &mut ws);
                        let outcome = match r.status {
                            qp::QpStatus::Optimal => Outcome::Solved(r.z.to_vec()),
                            qp::QpStatus::Infeasible => Outcome::Infeasible,
                            other => Outcome::Failed(format!("{other:?}")),
                        };
                        Answer { outcome, iterations: r.iterations }
                    })
                    .collect()
            }
            fn run_qp(&mut self, iters: u64) -> ::std::time::Duration {
                let n = self.prepared.len();
                let start = Instant::now();
                for _ in 0..iters {
                    let (h, f, b) = &self.prepared[self.next_qp];
                    black_box(qp::solve(
                        black_box(h),
                        black_box(f),
                        &module::A,
                        black_box(b),
                        module::MAX_ITERATIONS,
                        &mut self.ws,
                    ));
                    self.next_qp = if self.next_qp + 1 == n { 0 } else { self.next_qp + 1 };
                }
                start.elapsed()
            }
            fn stage_latencies(&mut self, out: &mut ::std::vec::Vec<(&'static str, ::std::vec::Vec<f64>)>) {
                if $crate::bench_target!(@fuzzy $sub) {
                    let mut t = ::std::vec::Vec::with_capacity(self.inputs.len());
                    for input in &self.inputs {
                        let start = Instant::now();
                        black_box($crate::bench_target!(@weights $sub module black_box(input)));
                        t.push(start.elapsed().as_nanos() as f64);
                    }
                    out.push(("fuzzy", t));
                }
                let mut t = ::std::vec::Vec::with_capacity(self.inputs.len());
                for (input, w) in self.inputs.iter().zip(&self.weights) {
                    let start = Instant::now();
                    black_box($crate::bench_target!(@data $sub module black_box(input), black_box(w)));
                    t.push(start.elapsed().as_nanos() as f64);
                }
                out.push(("assembly", t));
                let mut t = ::std::vec::Vec::with_capacity(self.inputs.len());
                for (h, f, b) in &self.prepared {
                    let start = Instant::now();
                    black_box(qp::solve(
                        black_box(h),
                        black_box(f),
                        &module::A,
                        black_box(b),
                        module::MAX_ITERATIONS,
                        &mut self.ws,
                    ));
                    t.push(start.elapsed().as_nanos() as f64);
                }
                out.push(("qp", t));
                let mut t = ::std::vec::Vec::with_capacity(self.inputs.len());
                for (input, known) in self.inputs.iter().zip(&self.active) {
                    let start = Instant::now();
                    let input = black_box(input);
                    let w = $crate::bench_target!(@weights $sub module input);
                    let preview = $crate::bench_target!(@preview module input $($flag)?);
                    black_box(self.floor.step(&input.x, input.u_prev, &preview, &w, *known));
                    t.push(start.elapsed().as_nanos() as f64);
                }
                out.push(("floor", t));
            }
        }
        let steps: &[$crate::record::Recorded] = $steps;
        let inputs: ::std::option::Option<::std::vec::Vec<module::Input>> = steps
            .iter()
            .map(|r| Some($crate::bench_target!(@input [$($m)::+] $sub r $($flag)?)))
            .collect();
        inputs.filter(|i| !i.is_empty()).map(|inputs| {
            let weights: ::std::vec::Vec<[f64; module::N_WEIGHTS]> = inputs
                .iter()
                .map(|input| $crate::bench_target!(@weights $sub module input))
                .collect();
            let prepared: ::std::vec::Vec<Prepared> = inputs
                .iter()
                .zip(&weights)
                .map(|(input, w)| {
                    let ::synth_runtime::QpData { h, f, b, .. } =
                        $crate::bench_target!(@data $sub module input, w);
                    (h, f, b)
                })
                .collect();
            let mut ws: ::std::boxed::Box<Ws> = ::std::boxed::Box::new(qp::Workspace::new());
            let active = prepared
                .iter()
                .map(|(h, f, b)| {
                    let r = qp::solve(h, f, &module::A, b, module::MAX_ITERATIONS, &mut ws);
                    let b_hat: ::std::vec::Vec<f64> =
                        b.iter().zip(&module::ROW_SCALE).map(|(b, s)| b * s).collect();
                    $crate::floor::Known {
                        n_active: ws.active().iter().filter(|&&a| a).count(),
                        screened_blocks: $crate::floor::screened_blocks(
                            &$($m)::+::shared::PAIR_BLOCK_NORMS,
                            <f64 as ::synth_runtime::Real>::SCREEN_MARGIN,
                            &b_hat,
                            &r.z,
                            module::N_MOVES,
                        ),
                    }
                })
                .collect::<::std::vec::Vec<$crate::floor::Known>>();
            let floor = Floor::new($crate::floor::Shape {
                n_bounded: module::N_BOUNDED,
                scheduled_weights: $crate::bench_target!(@scheduled $sub module),
                preview_bases: $crate::bench_target!(@preview_bases $sub module $($flag)?),
                preview: $crate::bench_target!(@has_preview $($flag)?),
            });
            ::std::boxed::Box::new(Target {
                floor,
                active,
                inputs,
                weights,
                prepared,
                ctrl: module::Controller::new(),
                ws: ::std::boxed::Box::new(qp::Workspace::new()),
                next: 0,
                next_qp: 0,
            }) as ::std::boxed::Box<dyn $crate::targets::StepTarget>
        })
    }};
}

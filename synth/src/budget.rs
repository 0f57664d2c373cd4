//! The time and memory budget of every emitted controller on the spec's `[target]`.
//!
//! # Step cost model
//!
//! A step's instruction count is modelled as
//!
//! ```text
//! instructions ≈ fixed + setup_per_op · setup_work + iteration_per_op · iteration_work · iterations
//! ```
//!
//! with the work counted in multiply–adds from the dimensions (`NV` QP variables, `NC`
//! constraint rows, `NX` states, `NPW` preview samples, `NW` scheduled weights):
//!
//! - `setup_work`: the cost (fixed weights: `f = F_CONST + FX·x + FU·u_prev + FW·W` over the
//!   `NM = N_MOVES` move rows, `NM·(NX + NU + NPW)`, `NPW = NP·ND` preview samples of `ND`
//!   disturbances, `NU` inputs; scheduled: `H(q)` from `NW` bases and
//!   `f(q)`, `NW·(NV² + NM·(NX + NU + NPW))` — started from the nominal weights
//!   ([`lower::nominal`]), `NW` is the scheduled weights plus one, the nominal cost), the bounds `b = B_CONST + BX·x (+ BW·W)` along
//!   the free response (in the emitted form, [`lower::free_response`]: `NP·(NX² + NB·NX)`
//!   by the recursion, `NB·NP·NX` from tables, plus the preview's part; `NB` output
//!   constraints) and the solver's setup
//!   over its `rows` (`NV³ + NV² + 2·rows`: the `LDLᵀ` factor of `H(q)` — not for fixed
//!   weights, whose factor is offline —, the warm start, the finiteness check and `b̂`);
//! - `iteration_work` of one dual active-set iteration over `rows` rows: the slacks of every
//!   row and the scan, `ND·NM + rows·(NS + 2)` with the rows in pairs (`ND = NM + NB·NP`
//!   pairs, `NS = N_SLACK`; the input-bounds fallback's rows are dense, `rows·NV + rows`),
//!   and the working-set factor update, `NV³`. Where the module screens its slack checks
//!   ([`lower::slack_screen`]), a check skips the products of the blocks of constraints
//!   whose slacks are provably positive — a share that depends on the data; the model counts
//!   every product (the check's worst case), so it is looser for those modules.
//!
//! The constants ([`CostModel`]) are fitted per precision to the instruction counts of
//! every step of every shipped controller on the emulated Cortex-M4F ([`CALIBRATED_F64`],
//! [`CALIBRATED_F32`]), then scaled up so that the model is at or above every measured step:
//! a bound calibrated on measurements, not a proof. A `[target.cost]` table replaces them
//! for another processor or compiler.
//!
//! The worst case of a step with iteration bound `I` is the main solve running to its
//! bound, the input-bounds fallback solve (its own setup over `NF = 2·N_MOVES + N_SLACK`
//! rows) to its bound and the coordinate-descent last resort (`NV²` per sweep) to its bound:
//! `fixed + setup_per_op·(setup_work + solver setup over NF) + iteration_per_op·I·(
//! iteration_work(NC) + iteration_work(NF) + NV²)`. Instructions become time through the
//! target's clock and its `cycles_per_instruction`.
//!
//! # The estimator
//!
//! An emitted estimator's `update` is modelled as `estimator_fixed + estimator_per_op ·
//! work`, `work` its multiply–adds with the measurement used (the costlier path; a rejected
//! one skips the correction): [`crate::footprint::EstimatorDimensions::work`]. It has no
//! iterations, so its worst case is that step. Its constants are fitted, as the
//! controllers', to the estimator steps measured on the emulated Cortex-M4F (the estimator
//! records of `verify/scripts/on_target.sh`), scaled to cover every one of them. The
//! output-feedback loop of a period runs the estimator and then a controller: `synth check`
//! reports the estimator on a line of its own.

use crate::diagnostics::{diagnostic, num};
use crate::footprint::{self, Dimensions, EstimatorDimensions, Footprint, bytes};
use crate::ir::{Diagnostic, Precision, Severity};
use spec::{Located, Spec, Target};

/// Constants of the step cost model (instructions; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostModel {
    /// Instructions of every step whatever the dimensions (call, input checks, output).
    pub fixed: f64,
    /// Instructions per multiply–add of setup work.
    pub setup_per_op: f64,
    /// Instructions per multiply–add of iteration work.
    pub iteration_per_op: f64,
    /// Instructions of every LQR step whatever its size (the call, the clamp's setup).
    pub lqr_fixed: f64,
    /// Instructions of an LQR step per entry of its gain `K` (`NU × NX`: `u = −K·x` and the
    /// clamp; the name is from when every plant had one input).
    pub lqr_per_state: f64,
    /// Instructions of every estimator `update` whatever its dimensions (call, checks).
    pub estimator_fixed: f64,
    /// Instructions per multiply–add of an estimator `update`.
    pub estimator_per_op: f64,
}

/// The model fitted to the `f64` controllers (software floating point on the M4F).
///
/// Measured by `OUT=out/target verify/scripts/on_target.sh` (2026-12-22, the generated
/// modules of branch `h24-fold`, the T–S controllers started from the nominal weights: 11 600 steps of every shipped controller and estimator, QEMU
/// `-icount`, one SysTick tick = 40 instructions, `verify/TARGET.md`) and fitted by
/// `cargo run -p synth --example fit_cost_model -- out/target/target.txt
/// synth/data/m4f_steps.csv spec/*.toml spec/examples/*.toml`: least squares, relative to
/// each point, on the largest step of every (controller, iteration count), scaled by 1.554 to
/// cover all of them (the model is 1.00–2.44 × the measured maxima), rounded up; the LQR's
/// `lqr_fixed + lqr_per_state · NX·NU` fitted to the six LQRs' largest steps (1.00–1.05 ×)
/// and the estimator's to the three `f64` estimators (1.00–1.04 ×), each a line scaled to
/// cover them. `synth/data/m4f_steps.csv` holds those maxima; `synth/tests/budget.rs` checks
/// the model against every one.
pub const CALIBRATED_F64: CostModel = CostModel {
    fixed: 46_288.0,
    setup_per_op: 173.1,
    iteration_per_op: 99.0,
    lqr_fixed: 71.0,
    lqr_per_state: 212.4,
    estimator_fixed: 496.0,
    estimator_per_op: 183.2,
};

/// The model fitted to the `f32` controllers (the M4F's single-precision FPU); measured and
/// fitted as [`CALIBRATED_F64`] (scaled by 1.387; 1.00–1.93 × the measured maxima; the LQR's
/// line through its three). The one `f32` estimator measured (the full car's) gives
/// `estimator_per_op` alone (its ratio, `estimator_fixed` 0).
pub const CALIBRATED_F32: CostModel = CostModel {
    fixed: 1_330.0,
    setup_per_op: 3.30,
    iteration_per_op: 4.63,
    lqr_fixed: 62.0,
    lqr_per_state: 4.62,
    estimator_fixed: 0.0,
    estimator_per_op: 3.84,
};

impl CostModel {
    /// The calibrated model of `precision`.
    pub fn calibrated(precision: Precision) -> CostModel {
        match precision {
            Precision::F64 => CALIBRATED_F64,
            Precision::F32 => CALIBRATED_F32,
        }
    }

    /// The model for `target`: its `[target.cost]` when given (the LQR's and the estimator's
    /// constants then scaled by the same ratio as the setup's), else the calibrated one.
    pub fn for_target(target: &Target, precision: Precision) -> CostModel {
        let calibrated = Self::calibrated(precision);
        match target.cost {
            Some(c) => {
                let ratio = c.setup_per_op / calibrated.setup_per_op.max(f64::MIN_POSITIVE);
                CostModel {
                    fixed: c.fixed,
                    setup_per_op: c.setup_per_op,
                    iteration_per_op: c.iteration_per_op,
                    lqr_fixed: calibrated.lqr_fixed * ratio,
                    lqr_per_state: calibrated.lqr_per_state * ratio,
                    estimator_fixed: calibrated.estimator_fixed * ratio,
                    estimator_per_op: calibrated.estimator_per_op * ratio,
                }
            }
            None => calibrated,
        }
    }
}

/// The work counts (multiply–adds) of one MPC controller (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Work {
    /// Everything of a step but the iterations, main solve.
    pub setup: f64,
    /// One iteration of the main solve (`NC` rows).
    pub iteration: f64,
    /// The fallback solve's setup (`NF` rows).
    pub fallback_setup: f64,
    /// One iteration of the fallback solve.
    pub fallback_iteration: f64,
    /// One coordinate-descent sweep of the last resort.
    pub box_sweep: f64,
}

impl Work {
    /// The work counts of a controller of dimensions `d`.
    pub fn of(d: &Dimensions) -> Work {
        let f = |n: u64| n as f64;
        let (nv, nc, nx) = (f(d.n_var), f(d.n_con), f(d.nx));
        let (nm, ns) = (f(d.n_moves), f(d.n_slack));
        let bounds = f(d.free_response_sizes().multiply_adds());
        let nf = f(2 * d.n_moves + d.n_slack);
        // the preview's NP·ND samples, and each input's u_prev
        let npw = if d.preview { f(d.np * d.nd) } else { 0.0 };
        let nu = f(d.n_inputs.max(1));
        let gradient = nm * (nx + nu + npw);
        let cost = if d.scheduled {
            f(d.bases_per_step()) * (nv * nv + gradient)
        } else {
            gradient
        };
        // the factor of `H(q)`: a fixed-weight controller's is computed offline (and its
        // working set's factor kept from step to step)
        let factor = if d.scheduled { nv * nv * nv } else { 0.0 };
        let solver_setup = |rows: f64| factor + nv * nv + 2.0 * rows;
        let pairs = nm + f(d.n_bounded * d.np);
        Work {
            setup: cost + bounds + solver_setup(nc),
            iteration: pairs * nm + nc * (ns + 2.0) + nv * nv * nv,
            fallback_setup: solver_setup(nf),
            fallback_iteration: nf * (nv + 1.0) + nv * nv * nv,
            box_sweep: nv * nv,
        }
    }
}

impl CostModel {
    /// The model's instructions for a step whose main solve ends after `iterations`
    /// iterations (the quantity fitted to the measured steps).
    pub fn step(&self, work: &Work, iterations: f64) -> f64 {
        self.fixed
            + self.setup_per_op * work.setup
            + self.iteration_per_op * work.iteration * iterations
    }

    /// The worst case with iteration bound `max_iterations`: main solve, fallback solve and
    /// last resort each to the bound (module docs).
    pub fn worst_case(&self, work: &Work, max_iterations: usize) -> f64 {
        let i = max_iterations as f64;
        self.fixed
            + self.setup_per_op * (work.setup + work.fallback_setup)
            + self.iteration_per_op
                * i
                * (work.iteration + work.fallback_iteration + work.box_sweep)
    }

    /// An LQR step with `nx` states, `nu` inputs and `nr` references (`lqr_fixed +
    /// lqr_per_state · entries`, the LQR has no solver setup): the gain's `NX·NU` entries, and
    /// with references the steady state `x̄ = X r`, `ū = U r` (`NR·(NX + NU)`) and `x − x̄`
    /// (`NX`), each counted as one entry.
    pub fn lqr(&self, nx: u64, nu: u64, nr: u64) -> f64 {
        let tracking = if nr > 0 {
            nr * (nx + nu.max(1)) + nx
        } else {
            0
        };
        self.lqr_fixed + self.lqr_per_state * (nx * nu.max(1) + tracking) as f64
    }

    /// An estimator `update` of dimensions `e` (module docs): its worst case, it has no
    /// iterations.
    pub fn estimator(&self, e: &EstimatorDimensions) -> f64 {
        self.estimator_fixed + self.estimator_per_op * e.work()
    }

    /// The largest iteration bound whose worst case stays within `instructions` (0 if even
    /// one iteration does not fit).
    pub fn max_fitting(&self, work: &Work, instructions: f64) -> usize {
        let one = self.worst_case(work, 1) - self.worst_case(work, 0);
        let room = instructions - self.worst_case(work, 0);
        if !(room > 0.0 && one > 0.0) {
            return 0;
        }
        let n = (room / one).floor();
        if n >= u32::MAX as f64 {
            u32::MAX as usize
        } else {
            n as usize
        }
    }
}

/// Instructions one step may take on `target`: `step_share · period · clock / CPI`.
pub fn step_budget(target: &Target) -> f64 {
    target.step_share.value * target.period.value * target.clock_hz.value
        / target.cycles_per_instruction.value
}

/// Seconds that `instructions` take on `target`.
pub fn seconds(target: &Target, instructions: f64) -> f64 {
    instructions * target.cycles_per_instruction.value / target.clock_hz.value
}

/// How `max_iterations` was decided.
#[derive(Debug, Clone, PartialEq)]
pub enum IterationChoice {
    /// The spec writes it.
    Stated,
    /// No target: the default.
    Default,
    /// Chosen for the target: `fitting` is the largest bound whose worst case fits every
    /// controller's step budget (the default caps the choice).
    Chosen {
        /// The largest bound that fits (0: none fits; 1 is used).
        fitting: usize,
    },
}

/// The iteration bound the controllers of `spec` get, and how it was decided: the spec's
/// when it writes one or states no target; else the largest bound (at most the default)
/// whose worst case fits the step budget of every MPC controller, at least 1.
pub fn iteration_bound(spec: &Spec) -> (usize, IterationChoice) {
    let stated = spec.mpc.max_iterations;
    let Some(target) = &spec.target else {
        let choice = if spec.mpc.max_iterations_stated {
            IterationChoice::Stated
        } else {
            IterationChoice::Default
        };
        return (stated, choice);
    };
    if spec.mpc.max_iterations_stated {
        return (stated, IterationChoice::Stated);
    }
    let precision = precision_of(spec);
    let model = CostModel::for_target(target, precision);
    let budget = step_budget(target);
    let planned = footprint::planned(spec);
    if planned.is_empty() {
        return (stated, IterationChoice::Default);
    }
    let fitting = planned
        .iter()
        .map(|(_, d)| model.max_fitting(&Work::of(d), budget))
        .min()
        .unwrap_or(0);
    (
        fitting.clamp(1, stated.max(1)),
        IterationChoice::Chosen { fitting },
    )
}

/// The IR precision of a spec.
pub fn precision_of(spec: &Spec) -> Precision {
    match spec.codegen.precision {
        spec::Precision::F64 => Precision::F64,
        spec::Precision::F32 => Precision::F32,
    }
}

/// One controller against the target.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerBudget {
    /// Its memory ([`crate::footprint`]).
    pub footprint: Footprint,
    /// The worst-case step, instructions.
    pub worst_instructions: f64,
    /// The worst-case step, seconds on the target.
    pub worst_seconds: f64,
    /// The worst case as a share of the target's period.
    pub period_share: f64,
}

impl ControllerBudget {
    /// RAM it needs: its `Controller` value and the stack of one step.
    pub fn ram(&self) -> u64 {
        self.footprint.state + self.footprint.stack
    }
}

/// Every controller of a design against the spec's target.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The target.
    pub target: Target,
    /// The cost model used.
    pub model: CostModel,
    /// Whether it is the spec's `[target.cost]`.
    pub overridden: bool,
    /// The iteration bound of the emitted controllers.
    pub max_iterations: usize,
    /// How it was decided.
    pub choice: IterationChoice,
    /// LQR first, then the MPC controllers, then the estimator when there is one.
    pub controllers: Vec<ControllerBudget>,
}

/// The budget report of the emitted controllers (`footprints` from
/// [`crate::pipeline::footprints`]) with iteration bound `max_iterations`; `None` without a
/// target.
pub fn report(spec: &Spec, footprints: &[Footprint], max_iterations: usize) -> Option<Report> {
    let target = spec.target.clone()?;
    let precision = precision_of(spec);
    let model = CostModel::for_target(&target, precision);
    let (_, choice) = iteration_bound(spec);
    let controllers = footprints
        .iter()
        .map(|f| {
            let worst = match (&f.dimensions, &f.estimator) {
                (Some(d), _) => model.worst_case(&Work::of(d), max_iterations),
                (None, Some(e)) => model.estimator(e),
                (None, None) => model.lqr(
                    spec.plant.states.len() as u64,
                    spec.plant.m() as u64,
                    spec.mpc.cost.reference.len() as u64,
                ),
            };
            let worst_seconds = seconds(&target, worst);
            ControllerBudget {
                footprint: f.clone(),
                worst_instructions: worst,
                worst_seconds,
                period_share: worst_seconds / target.period.value,
            }
        })
        .collect();
    Some(Report {
        overridden: target.cost.is_some(),
        target,
        model,
        max_iterations,
        choice,
        controllers,
    })
}

/// `file:line:column` of a located value.
fn at<T>(spec_path: &str, v: &Located<T>) -> String {
    format!("{spec_path}:{}:{}", v.at.line, v.at.column)
}

/// A warning for every exceeded budget, each naming the spec key and where it is written.
pub fn warnings(report: &Report, spec_path: &str) -> Vec<Diagnostic> {
    let t = &report.target;
    let mut out = Vec::new();
    for c in &report.controllers {
        let name = &c.footprint.controller;
        let share = t.step_share.value;
        if c.period_share > share {
            out.push(diagnostic(
                Severity::Warning,
                "budget-time",
                format!(
                    "{name}: worst-case step {} instructions = {} = {:.1} % of the {} period, over the step budget `target.step_share` = {} % ({})",
                    count(c.worst_instructions),
                    duration(c.worst_seconds),
                    100.0 * c.period_share,
                    duration(t.period.value),
                    num(100.0 * share),
                    at(spec_path, &t.step_share)
                ),
                Some(format!(
                    "lower `mpc.max_iterations` (now {}), shorten the horizons, or choose `precision = \"f32\"` on an FPU target",
                    report.max_iterations
                )),
            ));
        }
        let memory = [
            (
                "budget-stack",
                "target.stack_bytes",
                &t.stack_bytes,
                c.footprint.stack,
                "stack per step",
            ),
            (
                "budget-ram",
                "target.ram_bytes",
                &t.ram_bytes,
                c.ram(),
                "RAM (Controller value + stack)",
            ),
            (
                "budget-flash",
                "target.flash_bytes",
                &t.flash_bytes,
                c.footprint.tables,
                "flash for constant tables",
            ),
        ];
        for (code, key, budget, need, what) in memory {
            let Some(budget) = budget else { continue };
            if need > budget.value {
                out.push(diagnostic(
                    Severity::Warning,
                    code,
                    format!(
                        "{name}: needs {} of {what}, over `{key}` = {} ({})",
                        bytes(need),
                        bytes(budget.value),
                        at(spec_path, budget)
                    ),
                    Some(
                        "shorten the horizons or use fewer soft constraints (N_VAR, N_CON)".into(),
                    ),
                ));
            }
        }
    }
    out
}

/// The info line on how `max_iterations` was chosen, when synth chose it.
pub fn choice_note(report: &Report) -> Option<Diagnostic> {
    let IterationChoice::Chosen { fitting } = report.choice else {
        return None;
    };
    let why = if fitting == 0 {
        "no bound fits the step budget, so the smallest (1) is used".to_string()
    } else if fitting > report.max_iterations {
        format!(
            "the default; up to {} would fit the step budget",
            count(fitting as f64)
        )
    } else {
        "the largest bound whose worst case fits the step budget of every MPC controller"
            .to_string()
    };
    Some(diagnostic(
        Severity::Info,
        "max-iterations",
        format!(
            "mpc.max_iterations = {} chosen for the target ({why}); the spec does not state it",
            report.max_iterations
        ),
        None,
    ))
}

/// The `target:` section of the `synth check` summary.
pub fn render(report: &Report) -> String {
    use std::fmt::Write;
    let t = &report.target;
    let mut s = String::new();
    let name = if t.name.is_empty() {
        String::new()
    } else {
        format!("{}, ", t.name)
    };
    let _ = writeln!(
        s,
        "target: {name}{} MHz, {} assumed, period {}; a step may take {} % of it = {} = {} instructions",
        num(t.clock_hz.value / 1e6),
        match t.cycles_per_instruction.value {
            1.0 => "1 cycle per instruction".to_string(),
            c => format!("{} cycles per instruction", num(c)),
        },
        duration(t.period.value),
        num(100.0 * t.step_share.value),
        duration(t.step_share.value * t.period.value),
        count(step_budget(t)),
    );
    let how = match report.choice {
        IterationChoice::Stated => "stated in the spec".to_string(),
        IterationChoice::Default => "the default".to_string(),
        IterationChoice::Chosen { fitting: 0 } => {
            "chosen: no bound fits the step budget".to_string()
        }
        IterationChoice::Chosen { fitting } if fitting > report.max_iterations => {
            format!("chosen: the default, up to {fitting} fit the step budget")
        }
        IterationChoice::Chosen { .. } => {
            "chosen: the largest bound whose worst case fits the step budget".to_string()
        }
    };
    let m = &report.model;
    let _ = writeln!(
        s,
        "  cost model ({}): {} + {}·setup_work + {}·iteration_work per iteration (instructions); max_iterations = {} ({how}); worst case = main solve, fallback solve and last resort each to the bound",
        if report.overridden {
            "[target.cost]"
        } else {
            "calibrated on the emulated Cortex-M4F"
        },
        num(m.fixed),
        num(m.setup_per_op),
        num(m.iteration_per_op),
        report.max_iterations,
    );
    for c in &report.controllers {
        let _ = writeln!(
            s,
            "  {:<8} worst-case step {} instructions = {} = {:.2} % of the period; stack ≈ {}, RAM {}, flash (constant tables) {}",
            c.footprint.controller,
            count(c.worst_instructions),
            duration(c.worst_seconds),
            100.0 * c.period_share,
            bytes(c.footprint.stack),
            bytes(c.ram()),
            bytes(c.footprint.tables),
        );
    }
    s
}

/// An instruction count with thousands separators.
pub fn count(x: f64) -> String {
    let digits = format!("{:.0}", x.max(0.0).ceil());
    let mut out = String::new();
    for (i, ch) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

/// Seconds as µs or ms (4 significant digits).
pub fn duration(s: f64) -> String {
    if s < 1e-3 {
        format!("{} µs", num((s * 1e7).round() / 10.0))
    } else {
        format!("{} ms", num((s * 1e6).round() / 1e3))
    }
}

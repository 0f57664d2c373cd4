//! Replaying one record: a controller from `Controller::new()` steps through the
//! recorded inputs; every output is printed (every input's u as exact bits, status,
//! iterations, instruction count where measured) and compared with what the host's closed
//! loop answered. Every controller is driven through the run time's interface alone
//! (`synth_runtime::Controller`: its `input` from the recorded values, `step`, and the
//! answer through `Decision`): one generic [`replay`] for all of them. An estimator record
//! drives a module's `estimator::new()` through `update` ([`replay_estimator`]), its answer
//! the estimate's bits and what it did with the measurement.

use core::fmt::{self, Debug, Write as _};

use synth_runtime::estimator::{Estimator, Measurement};
use synth_runtime::{Controller, Decision, Real};

use crate::platform::{Cost, Platform};
use crate::recording::{Record, Step};

/// Most steps one record may hold (the per-step instruction counts are kept for
/// the median).
pub const MAX_STEPS: usize = 4096;

/// The host statuses in recording order (`verify::controllers::Status::ALL`).
const STATUS_NAMES: [&str; 5] = [
    "Optimal",
    "SoftConstraintsActive",
    "Infeasible",
    "IterationLimit",
    "InvalidInput",
];

/// What the replay of one record needs besides the record.
pub struct Context<'a> {
    /// Output and clock.
    pub platform: &'a mut Platform,
    /// Index of the record, printed on every line.
    pub index: usize,
    /// Instruction counts of the record's steps (scratch, `MAX_STEPS` long).
    pub costs: &'a mut [u32],
}

/// How the replay of one record ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Every step replayed; this many differ from the host's answer.
    Replayed {
        /// Steps whose output differs from the recording.
        mismatches: usize,
    },
    /// No such controller compiled in.
    UnknownController,
    /// The recording's `nx`/`np` differ from the lengths of the module's `Input` arrays.
    Dimensions,
    /// More than [`MAX_STEPS`] steps.
    TooLong,
}

/// A fixed-size line (no allocation on the target); longer text is cut.
pub struct Line {
    bytes: [u8; 640],
    len: usize,
}

impl Line {
    /// `args` followed by a newline.
    pub fn new(args: fmt::Arguments<'_>) -> Self {
        let mut line = Line {
            bytes: [0; 640],
            len: 0,
        };
        let _ = line.write_fmt(args);
        let _ = line.write_str("\n");
        line
    }
    /// The text.
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

impl fmt::Write for Line {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.bytes.len() - self.len;
        let n = s.len().min(room);
        self.bytes[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        if n == s.len() {
            Ok(())
        } else {
            Err(fmt::Error)
        }
    }
}

/// The most states and preview samples a recorded input may hold (the buffers the slices
/// handed to `Controller::input` are cut from).
const MAX_VALUES: usize = 256;

/// The most plant inputs a record may hold.
const MAX_INPUTS: usize = 16;

/// Replay `record` with `controller` (a fresh `Controller::new()`, named by the generated
/// `dispatch`), through the run time's interface alone: each step's input from the recorded
/// `x`, `u(k−1)` (every input; the LQR's `Input` ignores it unless its inputs are
/// rate-bounded), reference and preview by `Controller::tracking_input`, then `step` (the only
/// call measured), the answer read through `Decision`. `Dimensions` when the record's `nx`,
/// `nu`, `nw`, `nr` are not the controller's `NX`, its number of inputs, `N_PREVIEW`,
/// `N_REFERENCE`.
pub fn replay<C: Controller>(
    record: &Record<'_>,
    context: &mut Context<'_>,
    mut controller: C,
) -> Outcome {
    if record.steps > MAX_STEPS || record.steps > context.costs.len() {
        return Outcome::TooLong;
    }
    if record.nx != C::NX
        || record.nw != C::N_PREVIEW
        || record.nr != C::N_REFERENCE
        || record.nx.max(record.nw).max(record.nr) > MAX_VALUES
        || record.nu > MAX_INPUTS
    {
        return Outcome::Dimensions;
    }
    let value = |v: f64| C::Real::from_f64(v);
    let mut x = [C::Real::ZERO; MAX_VALUES];
    let mut preview = [C::Real::ZERO; MAX_VALUES];
    let mut reference = [C::Real::ZERO; MAX_VALUES];
    let mut u_prev = [C::Real::ZERO; MAX_INPUTS];
    let mut tally = Tally::default();
    for k in 0..record.steps {
        let Some(recorded) = record.step(k) else {
            return Outcome::TooLong;
        };
        for (i, xi) in x.iter_mut().enumerate().take(record.nx) {
            *xi = value(recorded.x(i));
        }
        for (r, ur) in u_prev.iter_mut().enumerate().take(record.nu) {
            *ur = value(recorded.u_prev(r));
        }
        for (j, wj) in preview.iter_mut().enumerate().take(record.nw) {
            *wj = value(recorded.preview(j));
        }
        for (j, rj) in reference.iter_mut().enumerate().take(record.nr) {
            *rj = value(recorded.reference(j));
        }
        let Some(input) = C::tracking_input(
            &x[..record.nx],
            &u_prev[..record.nu],
            &reference[..record.nr],
            &preview[..record.nw],
        ) else {
            return Outcome::Dimensions;
        };
        let (out, cost) = context
            .platform
            .measure(|| controller.step(core::hint::black_box(&input)));
        let out = core::hint::black_box(&out);
        if out.u().len() != record.nu {
            return Outcome::Dimensions;
        }
        let mut bits = [0u64; MAX_VALUES];
        for (b, u) in bits.iter_mut().zip(out.u()) {
            *b = u.to_f64().to_bits();
        }
        let status = Line::new(format_args!("{:?}", out.status()));
        let status = core::str::from_utf8(status.as_bytes())
            .unwrap_or("?")
            .trim_end();
        let answer = Answer {
            bits: &bits[..record.nu],
            status,
            iterations: out.iterations(),
        };
        tally.step(context, record, k, &recorded, &answer, &STATUS_NAMES, cost);
    }
    tally.finish(context, record)
}

/// The estimator statuses in recording order (`verify::target_inputs::Measured`).
const MEASUREMENT_NAMES: [&str; 3] = ["Used", "Rejected", "Restarted"];

/// Replay an estimator record with `estimator` (a fresh `estimator::new()` of the module,
/// named by the generated `dispatch`): each step's measurement `y` and inputs `u(k−1)` into
/// `update` (the only call measured), its estimate `x̂` compared bit for bit and its
/// measurement status with the host's. `Dimensions` when the record's `nx`, `nu`, `nw` are
/// not the estimator's `NX`, `NU`, `NY`.
pub fn replay_estimator<
    T: Real,
    const NX: usize,
    const NU: usize,
    const NY: usize,
    const NB: usize,
>(
    record: &Record<'_>,
    context: &mut Context<'_>,
    mut estimator: Estimator<T, NX, NU, NY, NB>,
) -> Outcome {
    if record.steps > MAX_STEPS || record.steps > context.costs.len() {
        return Outcome::TooLong;
    }
    if record.nx != NX || record.nu != NU || record.nw != NY || NX > MAX_VALUES {
        return Outcome::Dimensions;
    }
    let mut tally = Tally::default();
    for k in 0..record.steps {
        let Some(recorded) = record.step(k) else {
            return Outcome::TooLong;
        };
        let y: [T; NY] = core::array::from_fn(|i| T::from_f64(recorded.x(i)));
        let u: [T; NU] = core::array::from_fn(|r| T::from_f64(recorded.u_prev(r)));
        let (estimate, cost) = context
            .platform
            .measure(|| estimator.update(core::hint::black_box(&y), core::hint::black_box(&u)));
        let estimate = core::hint::black_box(&estimate);
        let mut bits = [0u64; MAX_VALUES];
        for (b, v) in bits.iter_mut().zip(&estimate.x) {
            *b = v.to_f64().to_bits();
        }
        let status = match estimate.measurement {
            Measurement::Used => MEASUREMENT_NAMES[0],
            Measurement::Rejected => MEASUREMENT_NAMES[1],
            Measurement::Restarted => MEASUREMENT_NAMES[2],
        };
        let answer = Answer {
            bits: &bits[..NX],
            status,
            iterations: 0,
        };
        tally.step(
            context,
            record,
            k,
            &recorded,
            &answer,
            &MEASUREMENT_NAMES,
            cost,
        );
    }
    tally.finish(context, record)
}

/// One step's answer on this side.
struct Answer<'a> {
    bits: &'a [u64],
    status: &'a str,
    iterations: u32,
}

/// The mismatches and instruction counts of one record's replay.
#[derive(Default)]
struct Tally {
    mismatches: usize,
    overflow: bool,
}

impl Tally {
    /// Compare step `k`'s answer with the recording, print its line, keep its cost.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        context: &mut Context<'_>,
        record: &Record<'_>,
        k: usize,
        recorded: &Step<'_>,
        answer: &Answer<'_>,
        names: &[&'static str],
        cost: Cost,
    ) {
        let expected_status = names
            .get(usize::from(recorded.status))
            .copied()
            .unwrap_or("?");
        let same = answer
            .bits
            .iter()
            .enumerate()
            .all(|(i, &b)| b == recorded.answer_bits(i))
            && answer.status == expected_status
            && answer.iterations == recorded.iterations;
        if !same {
            self.mismatches += 1;
        }
        let verdict = Verdict {
            same,
            recorded,
            n: answer.bits.len(),
            expected_status,
        };
        let shown = match cost {
            Cost::Ticks(t) => {
                context.costs[k] = t;
                Shown::Ticks(t)
            }
            Cost::Overflow => {
                self.overflow = true;
                Shown::Overflow
            }
            Cost::NotMeasured => Shown::None,
        };
        let index = context.index;
        let (status, iterations) = (answer.status, answer.iterations);
        let _ = record;
        context.platform.print(&Line::new(format_args!(
            "step {index} {k} {} {status} {iterations} {verdict} {shown}",
            Bits(answer.bits)
        )));
    }

    /// The record's timing line (on the target) and its outcome.
    fn finish(self, context: &mut Context<'_>, record: &Record<'_>) -> Outcome {
        if context.platform.measures() {
            let (module, controller, scenario, n) = (
                record.module,
                record.controller,
                record.scenario,
                record.steps,
            );
            let costs = &mut context.costs[..n];
            costs.sort_unstable();
            let per = crate::platform::INSTRUCTIONS_PER_TICK;
            let line = match (self.overflow, costs.get(n / 2), costs.last()) {
                (false, Some(&median), Some(&max)) => Line::new(format_args!(
                    "timing {module}::{controller} {scenario} {n} {} {}",
                    median * per,
                    max * per
                )),
                _ => Line::new(format_args!(
                    "timing {module}::{controller} {scenario} {n} overflow overflow"
                )),
            };
            context.platform.print(&line);
        }
        Outcome::Replayed {
            mismatches: self.mismatches,
        }
    }
}

/// Bit patterns in hex, comma-separated.
struct Bits<'a>(&'a [u64]);

impl fmt::Display for Bits<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, b) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{b:016x}")?;
        }
        Ok(())
    }
}

/// `ok`, or what the host answered.
struct Verdict<'a, 'b> {
    same: bool,
    recorded: &'a Step<'b>,
    /// Answers per step.
    n: usize,
    expected_status: &'a str,
}

impl fmt::Display for Verdict<'_, '_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.same {
            return f.write_str("ok");
        }
        f.write_str("MISMATCH(host:")?;
        for i in 0..self.n {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{:016x}", self.recorded.answer_bits(i))?;
        }
        write!(f, ",{},{})", self.expected_status, self.recorded.iterations)
    }
}

/// The last field of a step line: SysTick ticks on the target, `-` on the host.
enum Shown {
    Ticks(u32),
    Overflow,
    None,
}

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Shown::Ticks(t) => write!(f, "{t}"),
            Shown::Overflow => f.write_str("overflow"),
            Shown::None => f.write_str("-"),
        }
    }
}

//! Replaying one record: a controller from `Controller::new()` steps through the
//! recorded inputs; every output is printed (u as exact bits, status, iterations,
//! instruction count where measured) and compared with what the host's closed loop
//! answered. Every controller is driven through the run time's interface alone
//! (`synth_runtime::Controller`: its `input` from the recorded values, `step`, and the
//! answer through `Decision`): one generic [`replay`] for all of them.

use core::fmt::{self, Debug, Write as _};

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
    bytes: [u8; 256],
    len: usize,
}

impl Line {
    /// `args` followed by a newline.
    pub fn new(args: fmt::Arguments<'_>) -> Self {
        let mut line = Line {
            bytes: [0; 256],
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

/// Replay `record` with `controller` (a fresh `Controller::new()`, named by the generated
/// `dispatch`), through the run time's interface alone: each step's input from the recorded
/// `x`, `u(k−1)` (QP controllers only) and preview by `Controller::input`, then `step` (the
/// only call measured), the answer read through `Decision`. `Dimensions` when the record's
/// `nx`, `np` are not the controller's `NX`, `N_PREVIEW`.
pub fn replay<C: Controller>(record: &Record<'_>, context: &mut Context<'_>, mut controller: C) -> Outcome {
    if record.steps > MAX_STEPS || record.steps > context.costs.len() {
        return Outcome::TooLong;
    }
    if record.nx != C::NX || record.np != C::N_PREVIEW || record.nx.max(record.np) > MAX_VALUES {
        return Outcome::Dimensions;
    }
    let value = |v: f64| C::Real::from_f64(v);
    let mut x = [C::Real::ZERO; MAX_VALUES];
    let mut preview = [C::Real::ZERO; MAX_VALUES];
    let mut mismatches = 0;
    let mut overflow = false;
    for k in 0..record.steps {
        let Some(recorded) = record.step(k) else {
            return Outcome::TooLong;
        };
        for (i, xi) in x.iter_mut().enumerate().take(record.nx) {
            *xi = value(recorded.x(i));
        }
        for (j, wj) in preview.iter_mut().enumerate().take(record.np) {
            *wj = value(recorded.preview(j));
        }
        let u_prev = [value(if record.qp { recorded.u_prev() } else { 0.0 })];
        let u_prev = if record.qp { &u_prev[..] } else { &[] };
        let Some(input) = C::input(&x[..record.nx], u_prev, &preview[..record.np]) else {
            return Outcome::Dimensions;
        };
        let (out, cost) = context
            .platform
            .measure(|| controller.step(core::hint::black_box(&input)));
        let out = core::hint::black_box(&out);
        let u = out.u().first().map_or(f64::NAN, |u| u.to_f64());
        let (status, iterations) = (out.status(), out.iterations());
        let u_bits = u.to_bits();
        let status = Line::new(format_args!("{status:?}"));
        let status = core::str::from_utf8(status.as_bytes())
            .unwrap_or("?")
            .trim_end();
        let expected_status = STATUS_NAMES
            .get(usize::from(recorded.status))
            .copied()
            .unwrap_or("?");
        let same = u_bits == recorded.u_bits
            && status == expected_status
            && iterations == recorded.iterations;
        if !same {
            mismatches += 1;
        }
        let verdict = Verdict {
            same,
            recorded: &recorded,
            expected_status,
        };
        let index = context.index;
        let shown = match cost {
            Cost::Ticks(t) => {
                context.costs[k] = t;
                Shown::Ticks(t)
            }
            Cost::Overflow => {
                overflow = true;
                Shown::Overflow
            }
            Cost::NotMeasured => Shown::None,
        };
        context.platform.print(&Line::new(format_args!(
            "step {index} {k} {u_bits:016x} {status} {iterations} {verdict} {shown}"
        )));
    }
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
        let line = match (overflow, costs.get(n / 2), costs.last()) {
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
    Outcome::Replayed { mismatches }
}

/// `ok`, or what the host answered.
struct Verdict<'a, 'b> {
    same: bool,
    recorded: &'a Step<'b>,
    expected_status: &'a str,
}

impl fmt::Display for Verdict<'_, '_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.same {
            f.write_str("ok")
        } else {
            write!(
                f,
                "MISMATCH(host:{:016x},{},{})",
                self.recorded.u_bits, self.expected_status, self.recorded.iterations
            )
        }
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


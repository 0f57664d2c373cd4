//! Replaying one record: a controller from `Controller::new()` steps through the
//! recorded inputs; every output is printed (u as exact bits, status, iterations,
//! instruction count where measured) and compared with what the host's closed loop
//! answered. Only the controllers' public API is used (`Controller::new`, `step`,
//! `Input`, `Output { u, status, iterations }`); the array lengths come from the
//! `Input` fields' types.

use core::fmt::{self, Debug, Write as _};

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

/// A recorded f64 as the controller's scalar type (f64, or f32 for an f32 module).
pub trait FromRecorded {
    /// Convert (f32: rounded to nearest).
    fn from_recorded(v: f64) -> Self;
}

impl FromRecorded for f64 {
    fn from_recorded(v: f64) -> Self {
        v
    }
}

impl FromRecorded for f32 {
    fn from_recorded(v: f64) -> Self {
        v as f32
    }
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

/// Replay `record`: `controller` (fresh) steps through `input(step)` for every
/// recorded step; only `step` is measured. `dims(input)` = the lengths of the
/// input's `x` and `preview` (0 without preview), which must be the recording's.
pub fn run<C, I, O, S: Debug>(
    record: &Record<'_>,
    context: &mut Context<'_>,
    mut controller: C,
    input: impl Fn(&Step<'_>) -> I,
    dims: impl Fn(&I) -> (usize, usize),
    step: impl Fn(&mut C, &I) -> O,
    answer: impl Fn(&O) -> (f64, S, u32),
) -> Outcome {
    if record.steps > MAX_STEPS || record.steps > context.costs.len() {
        return Outcome::TooLong;
    }
    let mut mismatches = 0;
    let mut overflow = false;
    for k in 0..record.steps {
        let Some(recorded) = record.step(k) else {
            return Outcome::TooLong;
        };
        let input = input(&recorded);
        if dims(&input) != (record.nx, record.np) {
            return Outcome::Dimensions;
        }
        let (out, cost) = context
            .platform
            .measure(|| step(&mut controller, core::hint::black_box(&input)));
        let (u, status, iterations) = answer(core::hint::black_box(&out));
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

/// `replay!(SHAPE path::to::controller_module, record, context)`: run the record
/// with that controller. SHAPE is `lqr` (`Input { x }`), `qp` (`Input { x, u_prev }`)
/// or `qp_preview` (`Input { x, u_prev, preview }`). Used by the generated `dispatch`.
#[macro_export]
macro_rules! replay {
    (lqr $($m:ident)::+, $record:ident, $context:ident) => {{
        use $($m)::+ as module;
        use $crate::replay::FromRecorded;
        $crate::replay::run(
            $record,
            $context,
            module::Controller::new(),
            |s: &$crate::recording::Step<'_>| module::Input {
                x: ::core::array::from_fn(|i| FromRecorded::from_recorded(s.x(i))),
            },
            |input: &module::Input| (input.x.len(), 0),
            |c: &mut module::Controller, input: &module::Input| c.step(input),
            |o: &module::Output| (o.u as f64, o.status, 0),
        )
    }};
    (qp $($m:ident)::+, $record:ident, $context:ident) => {{
        use $($m)::+ as module;
        use $crate::replay::FromRecorded;
        $crate::replay::run(
            $record,
            $context,
            module::Controller::new(),
            |s: &$crate::recording::Step<'_>| module::Input {
                x: ::core::array::from_fn(|i| FromRecorded::from_recorded(s.x(i))),
                u_prev: FromRecorded::from_recorded(s.u_prev()),
            },
            |input: &module::Input| (input.x.len(), 0),
            |c: &mut module::Controller, input: &module::Input| c.step(input),
            |o: &module::Output| (o.u as f64, o.status, o.iterations),
        )
    }};
    (qp_preview $($m:ident)::+, $record:ident, $context:ident) => {{
        use $($m)::+ as module;
        use $crate::replay::FromRecorded;
        $crate::replay::run(
            $record,
            $context,
            module::Controller::new(),
            |s: &$crate::recording::Step<'_>| module::Input {
                x: ::core::array::from_fn(|i| FromRecorded::from_recorded(s.x(i))),
                u_prev: FromRecorded::from_recorded(s.u_prev()),
                preview: ::core::array::from_fn(|j| FromRecorded::from_recorded(s.preview(j))),
            },
            |input: &module::Input| (input.x.len(), input.preview.len()),
            |c: &mut module::Controller, input: &module::Input| c.step(input),
            |o: &module::Output| (o.u as f64, o.status, o.iterations),
        )
    }};
}

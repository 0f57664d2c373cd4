//! Reader of the recording written by `verify record-inputs` (format, version 3,
//! documented in `verify/src/target_inputs.rs`): `core` only, no allocation, every
//! read bounds-checked. Shared by the firmware and by `build.rs`, which lists the
//! recorded controllers and estimators.

/// The file's first four bytes.
const MAGIC: &[u8; 4] = b"TRUN";
/// The one format version understood here.
const VERSION: u32 = 3;
/// Bytes after a step's answer bits: status (1), iterations (4).
const STEP_TAIL: usize = 1 + 4;

/// Why a recording cannot be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error {
    /// Not a recording.
    Magic,
    /// Another format version.
    Version(u32),
    /// The file ends inside a record (or a length overflows).
    Truncated,
    /// A name is not UTF-8.
    Name,
    /// Bytes after the last record.
    Trailing,
    /// A record kind other than 0 (LQR), 1 (QP controller), 2 (estimator).
    Kind(u8),
}

/// What a record replays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// The LQR (its `Input` ignores `u_prev` unless its inputs are rate-bounded).
    Lqr,
    /// A QP controller (`Input { x, u_prev [, preview] }`).
    Qp,
    /// The module's estimator (`update(&y, &u_prev)`).
    Estimator,
}

/// The records of a recording, in file order.
pub struct Records<'a> {
    rest: &'a [u8],
    remaining: u32,
}

/// One controller on one scenario.
#[derive(Clone, Copy)]
pub struct Record<'a> {
    /// Generated module, e.g. `vehicle_zoh`.
    pub module: &'a str,
    /// Module inside it: `lqr`, `mpc`, `tsfo_mpc` or `estimator`.
    pub controller: &'a str,
    /// Scenario name.
    pub scenario: &'a str,
    /// What it replays.
    pub kind: Kind,
    /// State length.
    pub nx: usize,
    /// Plant inputs.
    pub nu: usize,
    /// A controller: the preview length its `Input` takes (0: none); the estimator: the
    /// measured outputs.
    pub nw: usize,
    /// A controller: the numbers of reference its `Input` takes (0: none); the estimator: 0.
    pub nr: usize,
    /// Number of steps.
    pub steps: usize,
    body: &'a [u8],
}

/// One recorded step: the input, and the answer the host's closed loop got. A controller
/// step's values are `x[nx] u_prev[nu] reference[nr] preview[nw]` and its answer `u[nu]`; an
/// estimator step's values `y[nw] u_prev[nu]` and its answer `x̂[nx]`.
#[derive(Clone, Copy)]
pub struct Step<'a> {
    values: &'a [u8],
    answer: &'a [u8],
    /// Where `u_prev` starts among the values.
    u_prev_at: usize,
    /// Where the reference starts among the values (a controller's).
    reference_at: usize,
    /// Where the preview starts among the values (a controller's).
    preview_at: usize,
    /// A controller: index of the host's status in (Optimal, SoftConstraintsActive,
    /// Infeasible, IterationLimit, InvalidInput); the estimator: of its measurement status
    /// in (Used, Rejected, Restarted).
    pub status: u8,
    /// The host's QP iterations (0 for the estimator).
    pub iterations: u32,
}

/// Split `n` bytes off the front of `rest`.
fn take<'a>(rest: &mut &'a [u8], n: usize) -> Result<&'a [u8], Error> {
    if rest.len() < n {
        return Err(Error::Truncated);
    }
    let (head, tail) = rest.split_at(n);
    *rest = tail;
    Ok(head)
}

fn le_u32(bytes: &[u8]) -> u32 {
    let mut b = [0; 4];
    b.copy_from_slice(&bytes[..4]);
    u32::from_le_bytes(b)
}

fn le_u64(bytes: &[u8]) -> u64 {
    let mut b = [0; 8];
    b.copy_from_slice(&bytes[..8]);
    u64::from_le_bytes(b)
}

fn read_u32(rest: &mut &[u8]) -> Result<u32, Error> {
    take(rest, 4).map(le_u32)
}

fn read_usize(rest: &mut &[u8]) -> Result<usize, Error> {
    read_u32(rest).map(|v| v as usize)
}

fn read_str<'a>(rest: &mut &'a [u8]) -> Result<&'a str, Error> {
    let n = read_usize(rest)?;
    core::str::from_utf8(take(rest, n)?).map_err(|_| Error::Name)
}

impl<'a> Records<'a> {
    /// Check the header of `bytes`.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, Error> {
        let mut rest = bytes;
        if take(&mut rest, 4)? != MAGIC {
            return Err(Error::Magic);
        }
        let version = read_u32(&mut rest)?;
        if version != VERSION {
            return Err(Error::Version(version));
        }
        let remaining = read_u32(&mut rest)?;
        Ok(Records { rest, remaining })
    }

    /// The next record, `None` after the last one (an error if bytes are left).
    pub fn next_record(&mut self) -> Option<Result<Record<'a>, Error>> {
        if self.remaining == 0 {
            return (!self.rest.is_empty()).then_some(Err(Error::Trailing));
        }
        self.remaining -= 1;
        let record = self.read_record();
        if record.is_err() {
            self.remaining = 0;
            self.rest = &[];
        }
        Some(record)
    }

    fn read_record(&mut self) -> Result<Record<'a>, Error> {
        let rest = &mut self.rest;
        let module = read_str(rest)?;
        let controller = read_str(rest)?;
        let scenario = read_str(rest)?;
        let kind = match take(rest, 1)?[0] {
            0 => Kind::Lqr,
            1 => Kind::Qp,
            2 => Kind::Estimator,
            other => return Err(Error::Kind(other)),
        };
        let (nx, nu, nw) = (read_usize(rest)?, read_usize(rest)?, read_usize(rest)?);
        let nr = read_usize(rest)?;
        let steps = read_usize(rest)?;
        let record = Record {
            module,
            controller,
            scenario,
            kind,
            nx,
            nu,
            nw,
            nr,
            steps,
            body: &[],
        };
        let stride = record.stride().ok_or(Error::Truncated)?;
        let body = take(rest, stride.checked_mul(steps).ok_or(Error::Truncated)?)?;
        Ok(Record { body, ..record })
    }
}

impl<'a> Record<'a> {
    /// The f64 values of a step, and its answer's count of u64 bit patterns.
    fn sizes(&self) -> Option<(usize, usize)> {
        match self.kind {
            Kind::Lqr | Kind::Qp => Some((
                self.nx
                    .checked_add(self.nu)?
                    .checked_add(self.nr)?
                    .checked_add(self.nw)?,
                self.nu,
            )),
            Kind::Estimator => Some((self.nw.checked_add(self.nu)?, self.nx)),
        }
    }

    /// Bytes per step: the values, the answer's bits and the tail.
    fn stride(&self) -> Option<usize> {
        let (values, answer) = self.sizes()?;
        values
            .checked_add(answer)?
            .checked_mul(8)?
            .checked_add(STEP_TAIL)
    }

    /// Step `k` (`None` past the end).
    pub fn step(&self, k: usize) -> Option<Step<'a>> {
        let stride = self.stride()?;
        let (values, _) = self.sizes()?;
        let bytes = self.body.get(k.checked_mul(stride)?..)?.get(..stride)?;
        let (values, rest) = bytes.split_at(values * 8);
        let (answer, tail) = rest.split_at(rest.len() - STEP_TAIL);
        let (u_prev_at, reference_at, preview_at) = match self.kind {
            Kind::Lqr | Kind::Qp => (self.nx, self.nx + self.nu, self.nx + self.nu + self.nr),
            Kind::Estimator => (self.nw, self.nw + self.nu, self.nw + self.nu),
        };
        Some(Step {
            values,
            answer,
            u_prev_at,
            reference_at,
            preview_at,
            status: tail[0],
            iterations: le_u32(&tail[1..]),
        })
    }
}

impl Step<'_> {
    fn value(&self, i: usize) -> f64 {
        self.values
            .get(i * 8..)
            .and_then(|v| v.get(..8))
            .map_or(f64::NAN, |v| f64::from_bits(le_u64(v)))
    }
    /// A controller's `x[i]`; the estimator's `y[i]`.
    pub fn x(&self, i: usize) -> f64 {
        self.value(i)
    }
    /// `u(k−1)` of input `r`.
    pub fn u_prev(&self, r: usize) -> f64 {
        self.value(self.u_prev_at + r)
    }
    /// A controller's `preview[j]`.
    pub fn preview(&self, j: usize) -> f64 {
        self.value(self.preview_at + j)
    }
    /// A controller's `reference[j]`.
    pub fn reference(&self, j: usize) -> f64 {
        self.value(self.reference_at + j)
    }
    /// Bits of the host's answer `i`: a controller's `u[i]`, the estimator's `x̂[i]`.
    pub fn answer_bits(&self, i: usize) -> u64 {
        self.answer
            .get(i * 8..)
            .and_then(|v| v.get(..8))
            .map_or(u64::MAX, le_u64)
    }
}

//! Reader of the recording written by `verify record-inputs` (format, version 1,
//! documented in `verify/src/target_inputs.rs`): `core` only, no allocation, every
//! read bounds-checked. Shared by the firmware and by `build.rs`, which lists the
//! recorded controllers.

/// The file's first four bytes.
const MAGIC: &[u8; 4] = b"TRUN";
/// The one format version understood here.
const VERSION: u32 = 1;
/// Bytes after the f64 values of a step: `u` bits (8), status (1), iterations (4).
const STEP_TAIL: usize = 8 + 1 + 4;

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
    /// Controller module inside it: `lqr`, `mpc`, `tsfo_mpc`.
    pub controller: &'a str,
    /// Scenario name.
    pub scenario: &'a str,
    /// Whether it is a QP controller (`Input { x, u_prev [, preview] }`) rather than LQR.
    pub qp: bool,
    /// State length.
    pub nx: usize,
    /// Preview length its `Input` takes (0: none).
    pub np: usize,
    /// Number of steps.
    pub steps: usize,
    body: &'a [u8],
}

/// One recorded step: the input, and the output the host's closed loop got.
#[derive(Clone, Copy)]
pub struct Step<'a> {
    values: &'a [u8],
    nx: usize,
    /// Bits of the host's `u`.
    pub u_bits: u64,
    /// Index of the host's status in (Optimal, SoftConstraintsActive, Infeasible,
    /// IterationLimit, InvalidInput).
    pub status: u8,
    /// The host's QP iterations.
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
        let qp = take(rest, 1)?[0] != 0;
        let (nx, np, steps) = (read_usize(rest)?, read_usize(rest)?, read_usize(rest)?);
        let stride = stride(nx, np).ok_or(Error::Truncated)?;
        let body = take(rest, stride.checked_mul(steps).ok_or(Error::Truncated)?)?;
        Ok(Record {
            module,
            controller,
            scenario,
            qp,
            nx,
            np,
            steps,
            body,
        })
    }
}

/// Bytes per step: `nx + 1 + np` f64 values and the output tail.
fn stride(nx: usize, np: usize) -> Option<usize> {
    nx.checked_add(1)?
        .checked_add(np)?
        .checked_mul(8)?
        .checked_add(STEP_TAIL)
}

impl<'a> Record<'a> {
    /// Step `k` (`None` past the end).
    pub fn step(&self, k: usize) -> Option<Step<'a>> {
        let stride = stride(self.nx, self.np)?;
        let bytes = self.body.get(k.checked_mul(stride)?..)?.get(..stride)?;
        let (values, tail) = bytes.split_at(stride - STEP_TAIL);
        Some(Step {
            values,
            nx: self.nx,
            u_bits: le_u64(tail),
            status: tail[8],
            iterations: le_u32(&tail[9..]),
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
    /// `x[i]`.
    pub fn x(&self, i: usize) -> f64 {
        self.value(i)
    }
    /// `u(k−1)`.
    pub fn u_prev(&self) -> f64 {
        self.value(self.nx)
    }
    /// `preview[j]`.
    pub fn preview(&self, j: usize) -> f64 {
        self.value(self.nx + 1 + j)
    }
}

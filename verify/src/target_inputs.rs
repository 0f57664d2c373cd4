//! Closed-loop input sequences recorded on the host for the on-target replay
//! (`verify/target-run/`, run by `verify/scripts/on_target.sh`).
//!
//! Every generated controller of a spec is run in closed loop on each of its
//! scenarios (at most `steps` controller steps each, from a reset controller);
//! what it saw at every step (`x`, `u_prev`, the preview when its `Input` takes
//! one) and what it answered (every input's `u` as exact bits, status, iterations)
//! is written to one little-endian binary file. A module with an estimator also
//! gets one estimator record per scenario: the output-feedback loop of
//! [`crate::estimation`] (the spec's sensors with seeded noise, the generated
//! estimator, the module's first QP controller acting on its estimate, or its LQR
//! when it has none), with sensor faults injected at fixed steps
//! ([`FAULTS`]), recording what the estimator got (`y`, `u_prev`) and answered
//! (`x̂` as exact bits, what it did with the measurement). The firmware replays the
//! inputs on the emulated Cortex-M4F and must reproduce the answers bit for bit.
//!
//! Format, version 3 (all integers little-endian; strings are a `u32` byte
//! length followed by UTF-8):
//!
//! ```text
//! file   := "TRUN" u32:version u32:n_records record*
//! record := str:module str:name str:scenario u8:kind u32:nx u32:nu u32:nw u32:nr u32:steps step*
//!           kind 0 = lqr, 1 = QP controller (name: its module, `mpc`, `tsfo_mpc`),
//!           2 = estimator (name `estimator`); nx states, nu inputs; nw: the preview's
//!           length a controller's Input takes (0: none), an estimator's measured outputs;
//!           nr: the numbers of reference a controller's Input takes (0: none; an estimator: 0)
//! step   := controller (kind 0, 1):
//!             f64:x[nx] f64:u_prev[nu] f64:reference[nr] f64:preview[nw] u64:u_bits[nu]
//!             u8:status u32:iterations
//!             status: index in Status::ALL (Optimal, SoftConstraintsActive, Infeasible,
//!             IterationLimit, InvalidInput)
//!           estimator (kind 2):
//!             f64:y[nw] f64:u_prev[nu] u64:x_bits[nx] u8:measurement u32:0
//!             measurement: 0 = Used, 1 = Rejected, 2 = Restarted
//! ```
//!
//! Version 1 held one input (`u_prev`, `u` one number each) and no estimator records;
//! version 2 no reference.
//! The values are the `f64` the host's loop handed the controller; a module in `f32`
//! rounds them to its type as the host's adapter did, and its answers are recorded as
//! the `f64` of its `f32` (exact).

use spec::Spec;

use crate::controllers::{Controller, ControllerKind, Decision, Measurement, Status};
use crate::error::{Result, VerifyError};
use crate::estimation::{Sensors, StateEstimator};
use crate::registry;
use crate::sim;

/// The file's first four bytes.
pub const MAGIC: &[u8; 4] = b"TRUN";
/// The format version written and read here.
pub const VERSION: u32 = 3;

/// The sensor faults injected into an estimator record: at step `k`, measurement `i` (taken
/// modulo the number of measured outputs) becomes the value: NaN, infinities and a reading
/// beyond its sensor's range (`Beyond`: twice the range, or `1e300` without one) — each
/// rejected by the estimator, which the next valid reading corrects.
pub const FAULTS: [(usize, usize, Fault); 4] = [
    (30, 0, Fault::Nan),
    (31, 1, Fault::Nan),
    (90, 1, Fault::Beyond),
    (150, 0, Fault::NegativeInfinity),
];

/// A faulty reading (see [`FAULTS`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// Not a number.
    Nan,
    /// −∞.
    NegativeInfinity,
    /// Twice the sensor's range (`1e300` when it has none).
    Beyond,
}

/// One controller step: what the controller saw and what it answered.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Measured state x(k).
    pub x: Vec<f64>,
    /// u(k−1), one per input (recorded for the LQR too; its `Input` ignores it unless
    /// its inputs are rate-bounded).
    pub u_prev: Vec<f64>,
    /// The disturbance preview, only when the controller takes one (`Np·d` numbers).
    pub preview: Vec<f64>,
    /// The reference, only when the controller follows one (its `N_REFERENCE` numbers).
    pub reference: Vec<f64>,
    /// The inputs it returned.
    pub u: Vec<f64>,
    /// Its status.
    pub status: Status,
    /// QP iterations (0 for LQR).
    pub iterations: u32,
}

/// What an estimator did with a measurement (`synth_runtime::estimator::Measurement`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measured {
    /// Used: the estimate is corrected by it.
    Used,
    /// Rejected as a fault (NaN, an infinity, beyond its range).
    Rejected,
    /// The estimate stopped being finite: the filter restarted from zero.
    Restarted,
}

impl Measured {
    /// The recorded index.
    pub fn index(self) -> u8 {
        match self {
            Measured::Used => 0,
            Measured::Rejected => 1,
            Measured::Restarted => 2,
        }
    }
}

/// One estimator step: what it got and what it answered.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorStep {
    /// The measurement that arrived, one per measured output (faults included).
    pub y: Vec<f64>,
    /// The inputs applied over the last period.
    pub u_prev: Vec<f64>,
    /// The estimate it returned, `x̂(k)`.
    pub x: Vec<f64>,
    /// What it did with the measurement.
    pub measurement: Measured,
}

/// What a record replays.
#[derive(Debug, Clone, PartialEq)]
pub enum Steps {
    /// A controller of the module, fed the full state.
    Controller {
        /// Which controller.
        controller: ControllerKind,
        /// Length of the preview its `Input` takes (0: none).
        np: usize,
        /// Numbers of reference its `Input` takes (0: none).
        nr: usize,
        /// The steps, in order.
        steps: Vec<Step>,
    },
    /// The module's estimator.
    Estimator(Vec<EstimatorStep>),
}

/// One controller (or the estimator) on one scenario, from a reset controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Generated module (= spec name), e.g. `vehicle_zoh`.
    pub module: String,
    /// Scenario name.
    pub scenario: String,
    /// Plant inputs.
    pub nu: usize,
    /// What is replayed.
    pub steps: Steps,
}

impl Record {
    /// Steps recorded.
    pub fn len(&self) -> usize {
        match &self.steps {
            Steps::Controller { steps, .. } => steps.len(),
            Steps::Estimator(steps) => steps.len(),
        }
    }

    /// Whether it holds no step.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// What the record names: the controller's module name, or `estimator`.
    pub fn name(&self) -> &'static str {
        match &self.steps {
            Steps::Controller { controller, .. } => controller.name(),
            Steps::Estimator(_) => "estimator",
        }
    }
}

/// Record every generated controller of `spec` (checked to be the module the spec
/// generates) on every scenario, at most `steps` controller steps each, and the module's
/// estimator when it has one.
pub fn record(spec: &Spec, steps: usize) -> Result<Vec<Record>> {
    let nu = spec.plant.m();
    let preview = spec.mpc.np * spec.plant.n_disturbances();
    let mut records = Vec::new();
    for scenario in &spec.simulation.scenarios {
        let cap = steps as f64 * spec.sampling.t;
        // Fresh controllers per scenario, as the firmware starts each record from `new()`.
        for mut controller in registry::generated_controllers(spec)? {
            let kind = controller.kind();
            if kind == ControllerKind::Passive {
                continue;
            }
            let np = if kind.is_mpc() && spec.mpc.road_preview {
                preview
            } else {
                0
            };
            // the LQR takes the reference now, an MPC its whole (previewed) reference
            let nr = if kind.is_mpc() {
                sim::reference_len(spec)
            } else {
                spec.mpc.cost.reference.len()
            };
            let mut recorded = Vec::new();
            sim::simulate_with(spec, scenario, controller.as_mut(), Some(cap), |_, m, d| {
                recorded.push(Step {
                    x: m.x.to_vec(),
                    u_prev: m.u_prev.to_vec(),
                    preview: m.preview[..np.min(m.preview.len())].to_vec(),
                    reference: m.reference[..nr.min(m.reference.len())].to_vec(),
                    u: d.u.clone(),
                    status: d.status,
                    iterations: d.iterations,
                });
                Ok(())
            })?;
            recorded.truncate(steps);
            records.push(Record {
                module: spec.name.clone(),
                scenario: scenario.name.clone(),
                nu,
                steps: Steps::Controller {
                    controller: kind,
                    np,
                    nr,
                    steps: recorded,
                },
            });
        }
        if spec.estimator.is_some() {
            records.push(record_estimator(spec, scenario, steps)?);
        }
    }
    Ok(records)
}

/// The estimator record of `scenario`: the output-feedback loop (module docs), sensor noise
/// seeded with 1, the faults of [`FAULTS`] injected.
fn record_estimator(spec: &Spec, scenario: &spec::Scenario, steps: usize) -> Result<Record> {
    let missing = || {
        VerifyError::Spec(format!(
            "`{}` has an [estimator] but its module has none (synth build it)",
            spec.name
        ))
    };
    let estimator = registry::estimator_for(&spec.name).ok_or_else(missing)?;
    let mut controllers: Vec<Box<dyn Controller>> = registry::generated_controllers(spec)?
        .into_iter()
        .filter(|c| c.kind() != ControllerKind::Passive)
        .collect();
    let first = controllers
        .iter()
        .position(|c| c.kind().is_mpc())
        .unwrap_or(0);
    if controllers.is_empty() {
        return Err(missing());
    }
    let controller = controllers.swap_remove(first);
    let ranges = spec
        .estimator
        .as_ref()
        .map(|e| e.range.clone())
        .unwrap_or_default();
    let mut looped = Recorder {
        sensors: Sensors::new(spec, 1)?,
        estimator,
        controller,
        ranges,
        steps: Vec::new(),
    };
    let cap = steps as f64 * spec.sampling.t;
    sim::simulate(spec, scenario, &mut looped, Some(cap))?;
    let mut recorded = looped.steps;
    recorded.truncate(steps);
    Ok(Record {
        module: spec.name.clone(),
        scenario: scenario.name.clone(),
        nu: spec.plant.m(),
        steps: Steps::Estimator(recorded),
    })
}

/// The output-feedback loop of [`crate::estimation::OutputFeedback`], with faults injected
/// and every estimator step recorded.
struct Recorder {
    sensors: Sensors,
    estimator: Box<dyn StateEstimator>,
    controller: Box<dyn Controller>,
    ranges: Vec<f64>,
    steps: Vec<EstimatorStep>,
}

impl Controller for Recorder {
    fn kind(&self) -> ControllerKind {
        self.controller.kind()
    }
    fn weight_names(&self) -> Vec<String> {
        self.controller.weight_names()
    }
    fn reset(&mut self) {
        self.sensors.reset();
        self.estimator.reset();
        self.controller.reset();
        self.steps.clear();
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let mut y = self.sensors.measure(m.outputs);
        let k = self.steps.len();
        for &(at, i, fault) in &FAULTS {
            if at != k || y.is_empty() {
                continue;
            }
            let i = i % y.len();
            y[i] = match fault {
                Fault::Nan => f64::NAN,
                Fault::NegativeInfinity => f64::NEG_INFINITY,
                Fault::Beyond => match self.ranges.get(i) {
                    Some(r) if r.is_finite() => 2.0 * r,
                    _ => 1e300,
                },
            };
        }
        let estimate = self.estimator.update(&y, m.u_prev);
        self.steps.push(EstimatorStep {
            y,
            u_prev: m.u_prev.to_vec(),
            x: estimate.x.clone(),
            measurement: if estimate.restarted {
                Measured::Restarted
            } else if estimate.used {
                Measured::Used
            } else {
                Measured::Rejected
            },
        });
        let decision = self.controller.step(&Measurement {
            x: &estimate.x,
            ..*m
        });
        Decision {
            estimate: estimate.x,
            ..decision
        }
    }
}

/// The file for `records`.
pub fn encode(records: &[Record]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    put_u32(&mut out, VERSION);
    put_u32(&mut out, records.len() as u32);
    let put_f64s = |out: &mut Vec<u8>, v: &[f64]| {
        for x in v {
            out.extend_from_slice(&x.to_le_bytes());
        }
    };
    for r in records {
        put_str(&mut out, &r.module);
        put_str(&mut out, r.name());
        put_str(&mut out, &r.scenario);
        match &r.steps {
            Steps::Controller {
                controller,
                np,
                nr,
                steps,
            } => {
                out.push(u8::from(*controller != ControllerKind::Lqr));
                let nx = steps.first().map_or(0, |s| s.x.len());
                for n in [nx, r.nu, *np, *nr, steps.len()] {
                    put_u32(&mut out, n as u32);
                }
                for s in steps {
                    put_f64s(&mut out, &s.x);
                    put_f64s(&mut out, &s.u_prev);
                    put_f64s(&mut out, &s.reference);
                    put_f64s(&mut out, &s.preview);
                    for u in &s.u {
                        out.extend_from_slice(&u.to_bits().to_le_bytes());
                    }
                    out.push(status_index(s.status));
                    put_u32(&mut out, s.iterations);
                }
            }
            Steps::Estimator(steps) => {
                out.push(2);
                let nx = steps.first().map_or(0, |s| s.x.len());
                let ny = steps.first().map_or(0, |s| s.y.len());
                for n in [nx, r.nu, ny, 0, steps.len()] {
                    put_u32(&mut out, n as u32);
                }
                for s in steps {
                    put_f64s(&mut out, &s.y);
                    put_f64s(&mut out, &s.u_prev);
                    for x in &s.x {
                        out.extend_from_slice(&x.to_bits().to_le_bytes());
                    }
                    out.push(s.measurement.index());
                    put_u32(&mut out, 0);
                }
            }
        }
    }
    out
}

/// Read a file written by [`encode`].
pub fn decode(bytes: &[u8]) -> Result<Vec<Record>> {
    let mut r = Reader { bytes, at: 0 };
    if r.take(4)? != MAGIC {
        return Err(format_error("not a recording (magic)"));
    }
    let version = r.u32()?;
    if version != VERSION {
        return Err(format_error(&format!(
            "version {version}, expected {VERSION}"
        )));
    }
    let n = r.u32()?;
    let mut records = Vec::new();
    for _ in 0..n {
        let module = r.string()?;
        let name = r.string()?;
        let scenario = r.string()?;
        let kind = r.take(1)?[0];
        let (nx, nu, nw, nr, count) = (r.len()?, r.len()?, r.len()?, r.len()?, r.u32()?);
        let controller = match (kind, name.as_str()) {
            (0, "lqr") => Some(ControllerKind::Lqr),
            (1, "mpc") => Some(ControllerKind::Mpc),
            (1, "tsfo_mpc") => Some(ControllerKind::TsfoMpc),
            (2, "estimator") => None,
            _ => {
                return Err(format_error(&format!(
                    "unknown record {name:?} of kind {kind}"
                )));
            }
        };
        let steps = match controller {
            Some(controller) => {
                let mut list = Vec::new();
                for _ in 0..count {
                    let x = r.f64s(nx)?;
                    let u_prev = r.f64s(nu)?;
                    let reference = r.f64s(nr)?;
                    let preview = r.f64s(nw)?;
                    let u = (0..nu)
                        .map(|_| r.u64().map(f64::from_bits))
                        .collect::<Result<Vec<_>>>()?;
                    let status = *Status::ALL
                        .get(usize::from(r.take(1)?[0]))
                        .ok_or_else(|| format_error("status index out of range"))?;
                    let iterations = r.u32()?;
                    list.push(Step {
                        x,
                        u_prev,
                        preview,
                        reference,
                        u,
                        status,
                        iterations,
                    });
                }
                Steps::Controller {
                    controller,
                    np: nw,
                    nr,
                    steps: list,
                }
            }
            None => {
                if nr != 0 {
                    return Err(format_error("an estimator record with a reference"));
                }
                let mut list = Vec::new();
                for _ in 0..count {
                    let y = r.f64s(nw)?;
                    let u_prev = r.f64s(nu)?;
                    let x = (0..nx)
                        .map(|_| r.u64().map(f64::from_bits))
                        .collect::<Result<Vec<_>>>()?;
                    let measurement = match r.take(1)?[0] {
                        0 => Measured::Used,
                        1 => Measured::Rejected,
                        2 => Measured::Restarted,
                        _ => return Err(format_error("measurement index out of range")),
                    };
                    if r.u32()? != 0 {
                        return Err(format_error("an estimator step with iterations"));
                    }
                    list.push(EstimatorStep {
                        y,
                        u_prev,
                        x,
                        measurement,
                    });
                }
                Steps::Estimator(list)
            }
        };
        records.push(Record {
            module,
            scenario,
            nu,
            steps,
        });
    }
    if r.at != bytes.len() {
        return Err(format_error("trailing bytes"));
    }
    Ok(records)
}

fn status_index(status: Status) -> u8 {
    Status::ALL.iter().position(|&s| s == status).unwrap_or(0) as u8
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    put_u32(out, s.len() as u32);
    out.extend_from_slice(s.as_bytes());
}

fn format_error(what: &str) -> VerifyError {
    VerifyError::Spec(format!("target input recording: {what}"))
}

/// Most values one step's vector may hold (a length beyond it is a damaged file, not an
/// allocation to attempt).
const MAX_LEN: usize = 1 << 16;

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or_else(|| format_error("truncated"))?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().unwrap_or([0; 4]),
        ))
    }
    fn len(&mut self) -> Result<usize> {
        let n = self.u32()? as usize;
        if n > MAX_LEN {
            return Err(format_error(&format!("a vector of {n} values")));
        }
        Ok(n)
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().unwrap_or([0; 8]),
        ))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn f64s(&mut self, n: usize) -> Result<Vec<f64>> {
        (0..n).map(|_| self.f64()).collect()
    }
    fn string(&mut self) -> Result<String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| format_error("name not UTF-8"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(rel: &str) -> Spec {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(rel);
        spec::load(&path).unwrap_or_else(|d| panic!("{d}"))
    }

    /// Replay every controller record of `records` through fresh generated controllers of
    /// `spec` (the adapters, not the closed loop): every recorded answer comes back bit for
    /// bit, `u_prev` is the previous answer. Returns the steps replayed.
    fn replay_controllers(spec: &Spec, records: &[Record]) -> usize {
        let mut replayed = 0;
        for r in records {
            let Steps::Controller {
                controller: kind,
                np,
                nr,
                steps,
            } = &r.steps
            else {
                continue;
            };
            let mut controller = registry::generated_controllers(spec)
                .unwrap()
                .into_iter()
                .find(|c| c.kind() == *kind)
                .unwrap();
            let d = spec.plant.n_disturbances();
            let expected_np = if kind.is_mpc() && spec.mpc.road_preview {
                spec.mpc.np * d
            } else {
                0
            };
            assert_eq!(
                *np, expected_np,
                "{kind:?}: the preview of every disturbance"
            );
            let expected_nr = if kind.is_mpc() {
                sim::reference_len(spec)
            } else {
                spec.mpc.cost.reference.len()
            };
            assert_eq!(*nr, expected_nr, "{kind:?}: the reference it takes");
            for (k, s) in steps.iter().enumerate() {
                assert_eq!(s.u_prev.len(), spec.plant.m());
                assert_eq!(s.u.len(), spec.plant.m());
                // the loop is closed: u_prev is the previous answer
                for (i, &p) in s.u_prev.iter().enumerate() {
                    let previous = if k == 0 { 0.0 } else { steps[k - 1].u[i] };
                    assert_eq!(p.to_bits(), previous.to_bits(), "{kind:?} step {k}");
                }
                let mut preview = s.preview.clone();
                preview.resize(spec.mpc.np * d, 0.0);
                let answer = controller.step(&Measurement {
                    x: &s.x,
                    u_prev: &s.u_prev,
                    preview: &preview,
                    outputs: &[],
                    reference: &s.reference,
                });
                let bits = |u: &[f64]| u.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&answer.u), bits(&s.u), "{kind:?} step {k}");
                assert_eq!((answer.status, answer.iterations), (s.status, s.iterations));
                replayed += 1;
            }
        }
        replayed
    }

    /// A spec that follows references: each controller's record carries the reference it
    /// took (the LQR the set-point now, the MPC its own), and replaying them gives back every
    /// answer; a zero reference would not (the servo's set-point moves it).
    #[test]
    fn recorded_references_reproduce_the_recorded_outputs() {
        let spec = load("spec/examples/dc_motor_servo.toml");
        let records = decode(&encode(&record(&spec, 100).unwrap())).unwrap();
        assert_eq!(records.len(), 2 * spec.simulation.scenarios.len());
        assert_eq!(
            replay_controllers(&spec, &records),
            2 * spec.simulation.scenarios.len() * 100
        );
        assert!(records.iter().all(|r| match &r.steps {
            Steps::Controller { nr, steps, .. } =>
                *nr == 1 && steps.iter().any(|s| s.reference[0] != 0.0),
            Steps::Estimator(_) => false,
        }));
    }

    /// The recording survives encode/decode, and replaying its inputs through fresh
    /// controllers (the adapters, not the closed loop) and a fresh estimator gives back every
    /// recorded answer bit for bit: the inputs are what the controller and the estimator saw.
    #[test]
    fn recorded_inputs_reproduce_the_recorded_outputs() {
        let spec = load("spec/vehicle_zoh.toml");
        let records = record(&spec, 160).unwrap();
        // lqr, mpc, tsfo_mpc and the estimator on each of the two scenarios
        assert_eq!(records.len(), 4 * spec.simulation.scenarios.len());
        assert!(records.iter().all(|r| r.len() == 160));
        // (the faults' NaN is not equal to itself: compared as the bytes it encodes to)
        let bytes = encode(&records);
        let decoded = decode(&bytes).unwrap();
        assert!(encode(&decoded) == bytes, "the recording round-trips");
        assert_eq!(decoded.len(), records.len());
        assert_eq!(
            replay_controllers(&spec, &decoded),
            3 * spec.simulation.scenarios.len() * 160
        );
        // the bump moves the car: not a recording of zeros
        assert!(records.iter().any(|r| match &r.steps {
            Steps::Controller { steps, .. } => steps.iter().any(|s| s.u[0] != 0.0),
            Steps::Estimator(_) => false,
        }));
        let mut estimators = 0;
        for r in &decoded {
            let Steps::Estimator(steps) = &r.steps else {
                continue;
            };
            estimators += 1;
            let mut estimator = registry::estimator_for(&spec.name).unwrap();
            for (k, s) in steps.iter().enumerate() {
                let e = estimator.update(&s.y, &s.u_prev);
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&e.x), bits(&s.x), "{} step {k}", r.scenario);
                // the faults, and only they, are rejected
                let faulty = FAULTS.iter().any(|&(at, _, _)| at == k);
                let expected = if faulty {
                    Measured::Rejected
                } else {
                    Measured::Used
                };
                assert_eq!(s.measurement, expected, "{} step {k}", r.scenario);
                assert_eq!(e.used, !faulty);
                assert!(!s.y.iter().all(|v| v.is_finite()) || !faulty || k == 90);
            }
            // the loop acted on the estimate: inputs move, and the estimate is not zero
            assert!(steps.iter().any(|s| s.u_prev[0] != 0.0));
            assert!(steps.iter().any(|s| s.x.iter().any(|v| *v != 0.0)));
        }
        assert_eq!(estimators, spec.simulation.scenarios.len());
    }

    /// A module of several inputs (the shipped half car: two actuators, a preview of both
    /// wheels' roads): its controllers' records hold every input and the whole preview, and
    /// replay bit for bit.
    #[test]
    fn a_car_of_two_inputs_records_every_input_and_replays() {
        let spec = load("spec/half_car.toml");
        let records = record(&spec, 30).unwrap();
        // lqr, mpc, tsfo_mpc and the estimator (two inputs, four sensors) per scenario
        let scenarios = spec.simulation.scenarios.len();
        assert_eq!(records.len(), 4 * scenarios);
        let bytes = encode(&records);
        let decoded = decode(&bytes).unwrap();
        assert!(encode(&decoded) == bytes, "the recording round-trips");
        assert_eq!(replay_controllers(&spec, &decoded), 3 * scenarios * 30);
        for r in &decoded {
            if let Steps::Estimator(steps) = &r.steps {
                assert!(steps.iter().all(|s| s.u_prev.len() == 2 && s.y.len() == 4));
            }
        }
        // both actuators act on the bump
        let acts = |input: usize| {
            records.iter().any(|r| match &r.steps {
                Steps::Controller { steps, .. } => steps.iter().any(|s| s.u[input] != 0.0),
                Steps::Estimator(_) => false,
            })
        };
        assert!(acts(0) && acts(1));
    }

    fn step(k: usize, nx: usize, nu: usize, np: usize, nr: usize) -> Step {
        let v = |n: usize, at: usize| {
            (0..n)
                .map(|i| (k * 31 + at * 7 + i) as f64 * 0.25 - 3.0)
                .collect()
        };
        Step {
            x: v(nx, 1),
            u_prev: v(nu, 2),
            preview: v(np, 3),
            reference: v(nr, 5),
            u: v(nu, 4),
            status: Status::ALL[k % Status::ALL.len()],
            iterations: k as u32 * 3,
        }
    }

    /// Records written by hand — three inputs, a preview of several disturbances, a
    /// reference of four numbers, an estimator of two measurements, a NaN and an infinity among the values — come back
    /// exactly (the answers as bits), whatever their sizes.
    #[test]
    fn records_of_several_inputs_and_estimator_records_round_trip() {
        let records = vec![
            Record {
                module: "car".into(),
                scenario: "bump".into(),
                nu: 3,
                steps: Steps::Controller {
                    controller: ControllerKind::TsfoMpc,
                    np: 8,
                    nr: 4,
                    steps: (0..5).map(|k| step(k, 6, 3, 8, 4)).collect(),
                },
            },
            Record {
                module: "car".into(),
                scenario: "bump".into(),
                nu: 3,
                steps: Steps::Controller {
                    controller: ControllerKind::Lqr,
                    np: 0,
                    nr: 0,
                    steps: (0..2).map(|k| step(k, 6, 3, 0, 0)).collect(),
                },
            },
            Record {
                module: "car".into(),
                scenario: "random".into(),
                nu: 3,
                steps: Steps::Estimator(
                    (0..4)
                        .map(|k| EstimatorStep {
                            y: vec![k as f64, if k == 2 { f64::NAN } else { 1.5 }],
                            u_prev: vec![0.5, -0.25, f64::INFINITY],
                            x: (0..6).map(|i| (i * k) as f64 / 3.0).collect(),
                            measurement: [Measured::Used, Measured::Rejected, Measured::Restarted]
                                [k % 3],
                        })
                        .collect(),
                ),
            },
        ];
        let bytes = encode(&records);
        let decoded = decode(&bytes).unwrap();
        // NaN != NaN: compare the bits of the one NaN, the rest as values
        let Steps::Estimator(steps) = &decoded[2].steps else {
            panic!("an estimator record")
        };
        assert!(steps[2].y[1].is_nan());
        let mut clean = records.clone();
        let mut clean_decoded = decoded.clone();
        for r in [&mut clean, &mut clean_decoded] {
            if let Steps::Estimator(steps) = &mut r[2].steps {
                steps[2].y[1] = 0.0;
            }
        }
        assert_eq!(clean_decoded, clean);
        assert_eq!(decoded[2].name(), "estimator");
        assert_eq!(decoded[0].len(), 5);
        // the sizes are the header's: 6 + 3 + 4 + 8 values in, 3 answers per controller step
        let header =
            |r: &Record| 4 + r.module.len() + 4 + r.name().len() + 4 + r.scenario.len() + 1 + 20;
        let expected = 12
            + header(&records[0])
            + 5 * ((6 + 3 + 4 + 8) * 8 + 3 * 8 + 5)
            + header(&records[1])
            + 2 * ((6 + 3) * 8 + 3 * 8 + 5)
            + header(&records[2])
            + 4 * ((2 + 3) * 8 + 6 * 8 + 5);
        assert_eq!(bytes.len(), expected);
        for n in 0..bytes.len() {
            assert!(decode(&bytes[..n]).is_err(), "cut at {n}");
        }
    }

    /// Every cut of a valid file, and a wrong magic or version, is an error, not a panic.
    #[test]
    fn damaged_recordings_are_refused() {
        let spec = load("spec/examples/state_space.toml");
        let bytes = encode(&record(&spec, 3).unwrap());
        assert!(decode(&bytes).is_ok());
        for n in 0..bytes.len() {
            assert!(decode(&bytes[..n]).is_err(), "cut at {n}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(
            decode(&longer)
                .unwrap_err()
                .to_string()
                .contains("trailing")
        );
        let mut magic = bytes.clone();
        magic[0] = b'X';
        assert!(decode(&magic).unwrap_err().to_string().contains("magic"));
        let mut version = bytes.clone();
        version[4] = 1;
        assert!(
            decode(&version)
                .unwrap_err()
                .to_string()
                .contains("version 1")
        );
        // a kind that does not match its name
        let mut kind = bytes;
        let at = 12
            + 4
            + spec.name.len()
            + 4
            + "lqr".len()
            + 4
            + spec.simulation.scenarios[0].name.len();
        assert_eq!(kind[at], 0, "the first record is the LQR");
        kind[at] = 2;
        assert!(
            decode(&kind)
                .unwrap_err()
                .to_string()
                .contains("unknown record")
        );
    }
}

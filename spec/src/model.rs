//! The validated, typed model of a controller spec.
//!
//! Everything here has passed validation: physical parameters are finite and
//! positive, horizons are consistent, every referenced signal exists, fuzzy
//! tables have the right shape. Downstream crates (synth, codegen, verify)
//! never see raw TOML, only these types. Section numbers (§) refer to
//! `shared/FORMULATION.md`, equation numbers to Liu et al. 2024.

use serde::Serialize;

/// A whole spec: one plant, one sampling/prediction setup, the controllers to
/// emit and the scenarios to verify them on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spec {
    /// Module name of the emitted code (a Rust identifier, e.g. `vehicle`).
    pub name: String,
    /// Free text shown in the generated module's docs.
    pub description: String,
    /// The continuous-time plant (§1).
    pub plant: Plant,
    /// Sampling time and discretization (§2).
    pub sampling: Sampling,
    /// Horizons, cost, constraints shared by every MPC controller (§3–5).
    pub mpc: MpcSetup,
    /// The controllers to emit.
    pub controllers: Controllers,
    /// The T–S fuzzy weight scheduler (§6), if the spec defines one.
    pub fuzzy: Option<Fuzzy>,
    /// Closed-loop verification setup (§7).
    pub simulation: Simulation,
}

/// The continuous-time LTI plant `ẋ = A x + B u + F w`, `y = C x + D u`,
/// single control input `u` and single disturbance `w` (road velocity).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plant {
    /// How the plant was written in the spec.
    pub kind: PlantKind,
    /// State names, in order (`n` entries).
    pub states: Vec<String>,
    /// Name of the control input.
    pub input: String,
    /// Name of the disturbance input.
    pub disturbance: String,
    /// Output names, in order (`p` entries); constraints, costs and the fuzzy
    /// layer refer to outputs by these names.
    pub outputs: Vec<String>,
    /// `n × n`, row-major rows.
    pub a: Vec<Vec<f64>>,
    /// `n` entries (the input column).
    pub b: Vec<f64>,
    /// `n` entries (the disturbance column).
    pub f: Vec<f64>,
    /// `p × n`.
    pub c: Vec<Vec<f64>>,
    /// `p` entries (input feedthrough).
    pub d: Vec<f64>,
}

/// How the plant was given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum PlantKind {
    /// The 2-DOF quarter car of eq. 1–3 with its five Table 6 parameters.
    /// States `[żb, żw, zb−zw, zw−zr]`; outputs `body_acc` (z̈b),
    /// `susp_defl` (zb−zw), `tire_defl` (zw−zr), `tire_load` (kt·(zw−zr)).
    QuarterCar(QuarterCar),
    /// A general state-space model given as matrices.
    StateSpace,
}

/// Quarter-car parameters (Table 6), SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuarterCar {
    /// Sprung (body) mass, kg.
    pub mb: f64,
    /// Unsprung (wheel) mass, kg.
    pub mw: f64,
    /// Suspension stiffness, N/m.
    pub ks: f64,
    /// Suspension damping, N·s/m.
    pub cs: f64,
    /// Tire stiffness, N/m.
    pub kt: f64,
}

/// Sampling time and discretization (§2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sampling {
    /// Controller sampling time T, s.
    pub t: f64,
    /// How the prediction model is discretized.
    pub discretization: Discretization,
}

/// Discretization of the prediction model (§2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Discretization {
    /// *paper* (eq. 4–5): `Ã = I + T·A`, `B̃ = T·B`, `F̃ = T·F`.
    Euler,
    /// Exact zero-order hold (matrix exponential).
    Zoh,
}

/// Which predicted outputs enter the cost (§3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum OutputIndexing {
    /// *paper*: `y(k+1|k) … y(k+Np|k)`.
    Next,
    /// `y(k|k) … y(k+Np−1|k)`: includes the feedthrough of the applied move.
    Current,
}

/// Everything the MPC controllers share (§3–5).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MpcSetup {
    /// Prediction horizon Np (≥ 1).
    pub np: usize,
    /// Control horizon Nc (0 ≤ Nc < Np); Nc + 1 moves are optimized.
    pub nc: usize,
    /// Which predicted outputs the cost and the constraints see.
    pub output_indexing: OutputIndexing,
    /// Whether the controller receives the road velocity over the horizon
    /// (`W`, the F̂·W term in cost and constraints); off means `W = 0`.
    pub road_preview: bool,
    /// The cost's outputs and nominal weights.
    pub cost: Cost,
    /// Input and output constraints.
    pub constraints: Constraints,
    /// Dual active-set iteration bound of the emitted solver.
    pub max_iterations: usize,
}

/// The quadratic cost (eq. 11–16): outputs, weights, normalization.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cost {
    /// Indices into `Plant::outputs` of the penalized outputs; weight `q{k+1}`
    /// belongs to `outputs[k]`.
    pub outputs: Vec<usize>,
    /// Nominal output weights `q1 … qN` (≥ 0).
    pub q: Vec<f64>,
    /// Input weight `qu` (≥ 0).
    pub qu: f64,
    /// Input-rate weight `qΔu` (≥ 0).
    pub qdu: f64,
    /// Per-output scale: the error is divided by it, so the effective weight
    /// is `q / scale²` (normalization; all 1 when not given).
    pub output_scale: Vec<f64>,
    /// Scale of the input inside the QP (the decision variable is
    /// `u / input_scale`); defaults to the input bound.
    pub input_scale: f64,
}

/// Constraints (eq. 19–21, Table 7).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Constraints {
    /// `|u(k+i)| ≤ input_max`, always hard (the actuator limit).
    pub input_max: f64,
    /// Output constraints `|gain · y_signal| ≤ max` over the prediction steps.
    pub outputs: Vec<OutputConstraint>,
}

/// One symmetric output bound, `|gain · y| ≤ max`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputConstraint {
    /// Name shown in diagnostics and the generated docs.
    pub name: String,
    /// Index into `Plant::outputs`.
    pub output: usize,
    /// Multiplies the output before bounding (e.g. kt for a tire load).
    pub gain: f64,
    /// The bound (> 0), in the units of `gain · y`.
    pub max: f64,
    /// Hard, or softened with a slack variable.
    pub softness: Softness,
}

/// Hard or soft constraint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Softness {
    /// Must hold; the QP is infeasible otherwise.
    Hard,
    /// Violation `s ≥ 0` (relative to the bound) costs `linear·s + quadratic·s²`.
    Soft {
        /// L1 weight (exact penalty when large enough).
        linear: f64,
        /// L2 weight (> 0, keeps the QP strictly convex).
        quadratic: f64,
    },
}

/// Which controllers to emit (each `None` when the spec leaves it out).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Controllers {
    /// Whether the passive baseline (u = 0) is simulated.
    pub passive: bool,
    /// LQR baseline.
    pub lqr: Option<Lqr>,
    /// Plain MPC: fixed weights from `[mpc.cost]`.
    pub mpc: Option<MpcController>,
    /// T–SFO MPC: fractional-order, fuzzy-scheduled.
    pub tsfo_mpc: Option<MpcController>,
}

/// LQR baseline: `J = Σ yᵀ Q y + r u²` on the discrete model, `y = C x + D u`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lqr {
    /// Output weights, one per `Cost::outputs` entry.
    pub q: Vec<f64>,
    /// Input weight (> 0).
    pub r: f64,
}

/// One MPC controller: fractional orders, weighting scheme and scheduling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MpcController {
    /// Fractional order of the output terms α1 ∈ (0, 1]; 1 = ordinary MPC.
    pub alpha1: f64,
    /// Fractional order of the input terms α2 ∈ (0, 1].
    pub alpha2: f64,
    /// How the Grünwald–Letnikov coefficients become step weights (§4).
    pub scheme: FractionalScheme,
    /// Whether the fuzzy layer schedules the weights at run time.
    pub fuzzy: bool,
}

/// Fractional step-weight scheme (§4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FractionalScheme {
    /// Default: `X_i = ω_i`, the GL integral over the horizon window.
    Window,
    /// The paper's literal eq. 14: `X_i = ω_i − ω_{i−S+1}`.
    Paper,
}

/// T–S fuzzy weight scheduler (§6): two inputs, zero-order rules.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fuzzy {
    /// Input that indexes the table rows (paper: suspension deflection).
    pub rows: FuzzyInput,
    /// Input that indexes the table columns (paper: body acceleration).
    pub columns: FuzzyInput,
    /// One table per scheduled weight.
    pub tables: Vec<FuzzyTable>,
}

/// One fuzzy input: a measured output, its domain and its membership sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FuzzyInput {
    /// Index into `Plant::outputs`.
    pub output: usize,
    /// Domain lower end (inputs are clamped to the domain).
    pub min: f64,
    /// Domain upper end (> min).
    pub max: f64,
    /// Number of membership sets (≥ 2), peaks evenly spaced, ends included.
    pub sets: usize,
    /// Shape of the membership functions.
    pub membership: Membership,
}

/// Membership function shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Membership {
    /// Triangles overlapping at 0.5 (a partition of unity).
    Triangular,
}

/// A weight the fuzzy layer can schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Weight {
    /// Output weight `q{k+1}` (index into `Cost::q`).
    Q(usize),
    /// Input weight `qu`.
    Qu,
    /// Input-rate weight `qΔu`.
    Qdu,
}

/// One rule table: `weight = gain · Σ wᵢ pᵢ / Σ wᵢ`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FuzzyTable {
    /// The weight it schedules.
    pub weight: Weight,
    /// Multiplies the table output (e.g. 50 for q1).
    pub gain: f64,
    /// `rows.sets × columns.sets` consequents in [0, 1].
    pub values: Vec<Vec<f64>>,
}

/// Closed-loop verification setup (§7).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Simulation {
    /// Plant integration step, s (the controller runs every `sampling.t`).
    pub plant_step: f64,
    /// Roads to run every controller on.
    pub scenarios: Vec<Scenario>,
    /// The Table 1 one-at-a-time weight sweep, if requested.
    pub sweep: Option<Sweep>,
}

/// One verification run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// Name (used for files and tables).
    pub name: String,
    /// Simulated time, s.
    pub duration: f64,
    /// The road.
    pub road: Road,
}

/// Road profiles (§7).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Road {
    /// `zr = (H/2)(1 − cos(2π v (t − t0)/L))` for `0 ≤ t − t0 ≤ L/v`.
    Bump {
        /// Height H, m.
        height: f64,
        /// Length L, m.
        length: f64,
        /// Speed v, m/s.
        speed: f64,
        /// Start time t0, s.
        start: f64,
    },
    /// Filtered white noise: `żr = −2π n00 v zr + 2π n0 √(Gq v) w(t)`.
    Random {
        /// Road roughness coefficient Gq(n0), m³.
        gq: f64,
        /// Reference spatial frequency n0, 1/m.
        n0: f64,
        /// Lower cut-off spatial frequency n00, 1/m.
        n00: f64,
        /// Speed v, m/s.
        speed: f64,
        /// Sample time of the band-limited white noise, s.
        noise_step: f64,
        /// Noise power (variance × sample time).
        noise_power: f64,
        /// RNG seed (ChaCha8), for reproducible runs.
        seed: u64,
    },
    /// A measured profile: CSV with columns `time, zr` (s, m), linearly
    /// interpolated, held at the ends.
    Csv {
        /// Path as written in the spec (relative to the spec file).
        path: String,
        /// Samples read from the file, sorted by time.
        samples: Vec<(f64, f64)>,
    },
}

/// Table 1: one weight at a time over `start:step:end`, the others nominal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep {
    /// Scenario index the sweep runs on.
    pub scenario: usize,
    /// Which MPC controller's fractional settings the sweep uses; the
    /// weights are fixed at each sweep point (no fuzzy scheduling).
    pub controller: SweptController,
    /// The swept weights.
    pub ranges: Vec<SweepRange>,
}

/// The MPC controller a sweep is run with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SweptController {
    /// `[controllers.mpc]`.
    Mpc,
    /// `[controllers.tsfo_mpc]` with its weights held fixed.
    TsfoMpc,
}

/// One swept weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepRange {
    /// The weight.
    pub weight: Weight,
    /// First value.
    pub start: f64,
    /// Increment (> 0).
    pub step: f64,
    /// Last value (inclusive, MATLAB `start:step:end`).
    pub end: f64,
}

impl Weight {
    /// The name used in specs and generated code: `q1`…, `qu`, `qdu`.
    pub fn name(self) -> String {
        match self {
            Weight::Q(k) => format!("q{}", k + 1),
            Weight::Qu => "qu".to_string(),
            Weight::Qdu => "qdu".to_string(),
        }
    }
}

impl SweepRange {
    /// The sweep points, MATLAB `start:step:end` (end included up to rounding).
    pub fn points(&self) -> Vec<f64> {
        let count = ((self.end - self.start) / self.step + 1e-9).floor() as usize + 1;
        (0..count)
            .map(|i| self.start + i as f64 * self.step)
            .collect()
    }
}

impl Cost {
    /// The nominal weight vector in basis order `[q1 … qN, qu, qdu]`.
    pub fn weight_vector(&self) -> Vec<f64> {
        let mut w = self.q.clone();
        w.push(self.qu);
        w.push(self.qdu);
        w
    }
}

impl Plant {
    /// Number of states.
    pub fn n(&self) -> usize {
        self.states.len()
    }

    /// Index of the output called `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o == name)
    }
}

impl QuarterCar {
    /// Output names of the quarter-car plant, in order (see [`QuarterCar::plant`]).
    pub const OUTPUT_NAMES: [&'static str; 4] = ["body_acc", "susp_defl", "tire_defl", "tire_load"];

    /// The quarter car written as a state-space plant (§1, eq. 1–3).
    ///
    /// States `[żb, żw, zb−zw, zw−zr]`, input u (N, pushes the body up),
    /// disturbance w = żr; outputs `body_acc`, `susp_defl`, `tire_defl`,
    /// `tire_load` (= kt·(zw−zr), N).
    pub fn plant(&self) -> Plant {
        let QuarterCar { mb, mw, ks, cs, kt } = *self;
        #[rustfmt::skip]
        let a = vec![
            vec![-cs / mb,  cs / mb, -ks / mb,  0.0     ],
            vec![ cs / mw, -cs / mw,  ks / mw, -kt / mw ],
            vec![ 1.0,     -1.0,      0.0,      0.0     ],
            vec![ 0.0,      1.0,      0.0,      0.0     ],
        ];
        let c = vec![
            a[0].clone(),
            vec![0.0, 0.0, 1.0, 0.0],
            vec![0.0, 0.0, 0.0, 1.0],
            vec![0.0, 0.0, 0.0, kt],
        ];
        Plant {
            kind: PlantKind::QuarterCar(*self),
            states: ["body_vel", "wheel_vel", "susp_defl", "tire_defl"]
                .map(String::from)
                .to_vec(),
            input: "u".into(),
            disturbance: "road_vel".into(),
            outputs: Self::OUTPUT_NAMES.map(String::from).to_vec(),
            a,
            b: vec![1.0 / mb, -1.0 / mw, 0.0, 0.0],
            f: vec![0.0, 0.0, 0.0, -1.0],
            c,
            d: vec![1.0 / mb, 0.0, 0.0, 0.0],
        }
    }
}

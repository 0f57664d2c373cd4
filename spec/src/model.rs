//! The validated, typed model of a controller spec.
//!
//! Everything here has passed validation: physical parameters are finite and
//! positive, horizons are consistent, every referenced signal exists, fuzzy
//! tables have the right shape. Downstream crates (synth, codegen, verify)
//! never see raw TOML, only these types. Section numbers (§) refer to
//! `synth/MATH.md`, equation numbers to Liu et al. 2024.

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
    /// The state estimator emitted beside the controllers (`[estimator]`), if the spec
    /// measures outputs instead of the whole state.
    pub estimator: Option<Estimator>,
    /// Closed-loop verification setup (§7).
    pub simulation: Simulation,
    /// How the controllers are emitted (`[codegen]`).
    pub codegen: Codegen,
    /// The processor the controllers run on and their budgets (`[target]`), if stated.
    pub target: Option<Target>,
}

/// Where a key's value is written in the spec (1-based line and column, in characters), so
/// that a later check (a budget `synth check` finds exceeded) can point at it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Position {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
}

/// A value of the spec and where it is written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Located<T> {
    /// The value.
    pub value: T,
    /// Where it is written (the `[target]` header for a default).
    pub at: Position,
}

/// `[target]`: the processor a controller step runs on, the time it may take and the memory
/// it may use. `synth check` reports every controller's worst-case step and memory against
/// it and warns when a budget is exceeded; with a target and no explicit
/// `mpc.max_iterations`, synth chooses the iteration bound so that the worst case fits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Target {
    /// Free text naming the processor (e.g. `"Cortex-M4F"`), for messages.
    pub name: String,
    /// Where `[target]` starts.
    pub at: Position,
    /// Core clock in Hz (the spec writes `clock_mhz`).
    pub clock_hz: Located<f64>,
    /// Time one controller step has, in seconds (default: `sampling.period`).
    pub period: Located<f64>,
    /// Cycles per instruction assumed to turn instruction counts into time (default 1).
    pub cycles_per_instruction: Located<f64>,
    /// Share of `period` one step may take, in (0, 1] (default 1: the whole period).
    pub step_share: Located<f64>,
    /// Stack available to one `step`, bytes.
    pub stack_bytes: Option<Located<u64>>,
    /// RAM available to the controller (its `Controller` value and the stack of `step`), bytes.
    pub ram_bytes: Option<Located<u64>>,
    /// Flash available to the controller's constant tables, bytes.
    pub flash_bytes: Option<Located<u64>>,
    /// Instruction-cost constants replacing synth's calibrated ones (`[target.cost]`).
    pub cost: Option<CostOverride>,
}

/// `[target.cost]`: the constants of synth's step cost model for another processor or
/// compiler (`synth::budget` documents the model; every value in instructions).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CostOverride {
    /// Instructions of a step outside the solver's iterations, per unit of setup work.
    pub setup_per_op: f64,
    /// Instructions of one solver iteration, per unit of iteration work.
    pub iteration_per_op: f64,
    /// Instructions of every step whatever the dimensions (calls, input checks).
    pub fixed: f64,
}

/// `[codegen]`: options of the emitted code that do not change the design.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Codegen {
    /// Floating-point type of the emitted controllers.
    pub precision: Precision,
    /// Where the emitted module finds its run time (the solver, `Status`, the interface).
    pub runtime: RuntimeForm,
    /// Whether the module also gets its C API (a `c_api` module of `extern "C"` functions)
    /// and `synth build` writes its C header `<name>.h` beside it.
    pub c_api: bool,
}

/// Where an emitted module finds its run time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RuntimeForm {
    /// The `synth-runtime` crate, a dependency of the crate that holds the module (the
    /// default: one solver for every module).
    #[default]
    Crate,
    /// Copied into the module (its private `runtime` module): one file that depends on
    /// nothing but `core`.
    Inline,
}

/// Floating-point type of the emitted controllers: the design is always computed in `f64`;
/// `F32` rounds its constants to `f32` and runs the controller in `f32`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// `f64` everywhere (the default).
    #[default]
    F64,
    /// `f32` run time (hardware FPU of a Cortex-M4F), constants rounded from the `f64` design.
    F32,
}

/// The continuous-time LTI plant `ẋ = A x + B u + F w`, `y = C x + D u + E w` with `m`
/// control inputs `u` and `d` disturbances `w` (the quarter car: one force, one road velocity).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plant {
    /// How the plant was written in the spec.
    pub kind: PlantKind,
    /// State names, in order (`n` entries).
    pub states: Vec<String>,
    /// The control inputs, in order (`m ≥ 1` entries): the columns of `B` and `D`.
    pub inputs: Vec<Channel>,
    /// The disturbance inputs, in order (`d ≥ 1` entries): the columns of `F` and `E`.
    pub disturbances: Vec<Channel>,
    /// Output names, in order (`p` entries); constraints, costs and the fuzzy
    /// layer refer to outputs by these names.
    pub outputs: Vec<String>,
    /// Unit of each output (`p` entries, empty when not given).
    pub output_units: Vec<String>,
    /// `n × n`, row-major rows.
    pub a: Vec<Vec<f64>>,
    /// `n × m`: the inputs' columns.
    pub b: Vec<Vec<f64>>,
    /// `n × d`: the disturbances' columns.
    pub f: Vec<Vec<f64>>,
    /// `p × n`.
    pub c: Vec<Vec<f64>>,
    /// `p × m`: the inputs' feedthrough.
    pub d: Vec<Vec<f64>>,
    /// `p × d`: the disturbances' feedthrough.
    pub e: Vec<Vec<f64>>,
}

/// One control input or disturbance of the plant: its name (an identifier the spec and the
/// emitted code use), what it is and its unit (tables, plots).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Channel {
    /// Identifier, e.g. `u`, `front_force`.
    pub name: String,
    /// What it is, e.g. `force`, `road velocity` (the name when not given).
    pub label: String,
    /// Unit, e.g. `N`, `m/s` (empty when not given).
    pub unit: String,
}

impl Channel {
    /// A channel called `name`, labelled `label`, in `unit`.
    pub fn new(name: &str, label: &str, unit: &str) -> Self {
        Channel {
            name: name.into(),
            label: label.into(),
            unit: unit.into(),
        }
    }

    /// The label with its unit, e.g. `force (N)`.
    pub fn described(&self) -> String {
        with_unit(&self.label, &self.unit)
    }
}

/// `label (unit)`, or the label alone without a unit.
pub fn with_unit(label: &str, unit: &str) -> String {
    if unit.is_empty() {
        label.to_string()
    } else {
        format!("{label} ({unit})")
    }
}

/// How the plant was given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum PlantKind {
    /// The 2-DOF quarter car of eq. 1–3 with its five Table 6 parameters.
    /// States `[żb, żw, zb−zw, zw−zr]`; outputs `body_acc` (z̈b),
    /// `susp_defl` (zb−zw), `tire_defl` (zw−zr), `tire_load` (kt·(zw−zr)).
    QuarterCar(QuarterCar),
    /// The half car of `crate::vehicle::HalfCar` from its parameters (heave and pitch, a
    /// wheel per axle; inputs `force_front`, `force_rear`; disturbances the road height under
    /// each wheel).
    HalfCar(crate::vehicle::HalfCar),
    /// The full car of `crate::vehicle::FullCar` (heave, pitch and roll, a wheel per corner).
    FullCar(crate::vehicle::FullCar),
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

/// `[estimator]`: the controller measures some of the plant's outputs, not its state; a
/// steady-state Kalman filter (MATH.md "The estimator") is emitted beside the controllers.
/// Noise figures are standard deviations in the unit of what they describe.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimator {
    /// Indices into `Plant::outputs` of the measured outputs, in the order the estimator's
    /// measurement vector takes them (each at most once).
    pub measured: Vec<usize>,
    /// Sensor noise of each measured output, white, in the output's unit (> 0).
    pub noise_std: Vec<f64>,
    /// Each sensor's range: a measurement `|y| > range` is rejected as a fault, like a NaN
    /// (`inf` when the spec states none).
    pub range: Vec<f64>,
    /// Standard deviation of each disturbance over one sampling period (≥ 0), white from
    /// period to period, in the disturbance's unit: the process noise `F̃ w`.
    pub disturbance_std: Vec<f64>,
    /// Standard deviation of a white noise added to each state every period (≥ 0, in the
    /// state's unit): what the model leaves out.
    pub state_noise_std: Vec<f64>,
    /// The measurements reach the estimator this many whole periods late (0: at once).
    pub delay: usize,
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
    /// Whether the controller receives a preview `W` of the disturbances over the horizon
    /// (the F̂·W term in cost and constraints); off means `W = 0`. True exactly when
    /// `preview` is not [`PreviewSource::None`].
    pub road_preview: bool,
    /// Where the preview comes from (`mpc.preview`): what the caller puts in `W`.
    pub preview: PreviewSource,
    /// The cost's outputs and nominal weights.
    pub cost: Cost,
    /// Input and output constraints.
    pub constraints: Constraints,
    /// Dual active-set iteration bound of the emitted solver.
    pub max_iterations: usize,
    /// Whether the spec writes `max_iterations` (else it is the default, which synth may
    /// lower or raise to fit a stated `[target]`).
    pub max_iterations_stated: bool,
}

/// Where a controller's preview `W` comes from (`mpc.preview`, synth/MATH.md §3, "Road
/// preview"). The QP is the same for both sources of a preview; they differ in what the
/// caller knows and puts in `W`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PreviewSource {
    /// No preview: the controller predicts with `W = 0` (the paper's).
    #[default]
    None,
    /// A look-ahead sensor: the disturbance at every step of the horizon
    /// (`road_preview = true`).
    LookAhead,
    /// A half or full car told the rear wheels' road from the front wheels' past: the rear
    /// channels of `W` are the front road a wheelbase earlier where that is known, held
    /// beyond; the front channels hold the road under the front wheels now.
    Wheelbase,
}

impl PreviewSource {
    /// The spelling in specs: `none`, `look_ahead`, `wheelbase`.
    pub fn key(self) -> &'static str {
        match self {
            PreviewSource::None => "none",
            PreviewSource::LookAhead => "look_ahead",
            PreviewSource::Wheelbase => "wheelbase",
        }
    }
}

/// The quadratic cost (eq. 11–16): outputs, weights, normalization.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cost {
    /// Indices into `Plant::outputs` of the penalized outputs; weight `q{k+1}`
    /// belongs to `outputs[k]`.
    pub outputs: Vec<usize>,
    /// Nominal output weights `q1 … qN` (≥ 0).
    pub q: Vec<f64>,
    /// Input weights `qu`, one per plant input (≥ 0).
    pub qu: Vec<f64>,
    /// Input-rate weights `qΔu`, one per plant input (≥ 0).
    pub qdu: Vec<f64>,
    /// Per-output scale: the error is divided by it, so the effective weight
    /// is `q / scale²` (normalization; all 1 when not given).
    pub output_scale: Vec<f64>,
    /// Scale of each input inside the QP (the decision variable is
    /// `u_i / input_scale_i`); defaults to the input's bound.
    pub input_scale: Vec<f64>,
    /// The cost outputs that follow a reference instead of regulating to zero, as positions
    /// in [`Cost::outputs`], in the order of the controller's reference vector (empty:
    /// regulation; MATH.md "References").
    pub reference: Vec<usize>,
    /// Whether the controllers know the reference over the horizon (`reference_preview`):
    /// their input then carries one reference per prediction step, `r(k) … r(k+Np−1)`;
    /// otherwise one, held over the horizon.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub reference_preview: bool,
    /// The range `[min, max]` each referenced output's reference takes (`reference_range`, in
    /// the order of [`Cost::reference`]; empty: not stated). synth refuses a range whose
    /// steady state needs an input beyond its bound.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub reference_range: Vec<[f64; 2]>,
}

/// Constraints (eq. 19–21, Table 7).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Constraints {
    /// `|u_i(k+j)| ≤ input_max_i` for every input `i`, always hard (the actuator limits).
    pub input_max: Vec<f64>,
    /// `|u_i(k+j) − u_i(k+j−1)| ≤ input_rate_max_i · T` for every input `i` and move `j`
    /// (`u_i(k−1)` the previously applied input): the actuator's slew-rate limit, in the
    /// input's unit per second, always hard; `None`: no rate bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_rate_max: Option<Vec<f64>>,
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
    /// Whether the passive baseline (u = 0) is simulated (`passive`, default `true`; when the
    /// spec does not write it, verify leaves the baseline out of a plant whose open loop is
    /// unstable: `synth::baseline`).
    pub passive: bool,
    /// Whether the spec writes `passive`.
    pub passive_stated: bool,
    /// LQR baseline.
    pub lqr: Option<Lqr>,
    /// Plain MPC: fixed weights from `[mpc.cost]`.
    pub mpc: Option<MpcController>,
    /// T–SFO MPC: fractional-order, fuzzy-scheduled.
    pub tsfo_mpc: Option<MpcController>,
}

/// LQR baseline: `J = Σ yᵀ Q y + Σ_i r_i u_i²` on the discrete model, `y = C x + D u`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lqr {
    /// Output weights, one per `Cost::outputs` entry.
    pub q: Vec<f64>,
    /// Input weights, one per plant input (> 0).
    pub r: Vec<f64>,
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

/// How far the gap of two adjacent peaks `p`, `q` of a fuzzy input may differ from the sets'
/// width `w` in a precision of machine epsilon `eps`: `1e-9·|w|` plus `8·eps·max(|p|, |q|)`.
/// Each peak `lo + a·w` carries the rounding of its product and sum and, in `f32`, of the
/// conversion — at most about `3.5·eps` of the larger peak over a gap, the last peak (`hi`
/// itself) included — so a domain's own peaks always pass, at any magnitude. The one test of
/// even spacing: the spec refuses a domain whose peaks fail it (`fuzzy.rows`/`columns`, at
/// `max`), and the lowering (`lower`) refuses a fuzzy layer that does.
pub fn fuzzy_spacing_tolerance(w: f64, p: f64, q: f64, eps: f64) -> f64 {
    1e-9 * w.abs() + 8.0 * eps * p.abs().max(q.abs())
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
    /// Input weight `qu` of plant input `i` (index into `Plant::inputs`).
    Qu(usize),
    /// Input-rate weight `qΔu` of plant input `i`.
    Qdu(usize),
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
    /// Simulated plants that differ from the model the controllers are designed on
    /// (`[[simulation.variation]]`; none by default).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub variations: Vec<Variation>,
}

/// The most plants one `[[simulation.variation]]` may stand for (its grid's points or its
/// Monte-Carlo samples): each runs every controller on every scenario it names.
pub const MAX_VARIATION_PLANTS: usize = 100;

/// The longest actuator delay a variation may state, in controller periods.
pub const MAX_ACTUATOR_DELAY: usize = 100;

/// `[[simulation.variation]]`: the controllers, designed on `[plant]`, run against simulated
/// plants that differ from it — parameters overridden, an actuator lag or delay, another
/// speed — one plant, a grid over ranges or a seeded Monte-Carlo draw. The spec only describes
/// the variation; verify builds and runs its plants (`verify::variation`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variation {
    /// Name (snake_case, unique among the variations), for tables and files.
    pub name: String,
    /// Its dotted key, e.g. `simulation.variation[1]`: where an error found later (a varied
    /// plant unstable on its own) points.
    pub key: String,
    /// The scenarios it runs on, indices into [`Simulation::scenarios`] (every one by default).
    pub scenarios: Vec<usize>,
    /// What differs from the spec's model, in the order plant parameters (as written), speed,
    /// actuator lag, actuator delay.
    pub quantities: Vec<Varied>,
    /// How the ranged quantities are sampled.
    pub sampling: VariationSampling,
}

/// One quantity a variation changes, and to what.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Varied {
    /// What changes.
    pub quantity: Quantity,
    /// Its value or range.
    pub amount: Amount,
    /// Its dotted key, e.g. `simulation.variation[0].plant.mb`.
    pub key: String,
}

/// What a variation changes.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum Quantity {
    /// A plant parameter by its spec key ([`Plant::parameter`]: `mb`, `front.spring`,
    /// `a[0][1]`).
    Parameter(String),
    /// The scenario's speed, m/s (the spec writes `speed_kmh`).
    Speed,
    /// The time constant τ of a first-order lag between the controller's force and the
    /// plant's, s (`τ u̇_plant = u − u_plant`; 0: none).
    ActuatorLag,
    /// A pure delay of the controller's force, whole controller periods.
    ActuatorDelay,
}

/// A varied quantity's value: stated, or the spec's value times a factor; or a range of either.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Amount {
    /// This value.
    Value(f64),
    /// The spec's value times this factor.
    Factor(f64),
    /// Any value in `[min, max]`.
    Range {
        /// Lower end.
        min: f64,
        /// Upper end (≥ min).
        max: f64,
    },
    /// The spec's value times any factor in `[min, max]`.
    FactorRange {
        /// Lower end.
        min: f64,
        /// Upper end (≥ min).
        max: f64,
    },
}

impl Amount {
    /// Whether it is a range (sampled by the variation's grid or draw).
    pub fn is_range(&self) -> bool {
        matches!(self, Amount::Range { .. } | Amount::FactorRange { .. })
    }

    /// The value at `t ∈ [0, 1]` of the range (`min + t (max − min)`, the ends exactly), or
    /// the stated value, for a quantity whose spec value is `nominal`.
    pub fn at(&self, nominal: f64, t: f64) -> f64 {
        let along = |min: f64, max: f64| {
            if t <= 0.0 {
                min
            } else if t >= 1.0 {
                max
            } else {
                min + t * (max - min)
            }
        };
        match *self {
            Amount::Value(v) => v,
            Amount::Factor(f) => nominal * f,
            Amount::Range { min, max } => along(min, max),
            Amount::FactorRange { min, max } => nominal * along(min, max),
        }
    }
}

/// How a variation samples its ranges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum VariationSampling {
    /// No range: one plant.
    Single,
    /// Every combination of `points` values evenly spaced over each range, its ends included
    /// (a delay range: every whole number of periods in it).
    Grid {
        /// Values per range (≥ 2).
        points: usize,
    },
    /// `samples` plants, each range drawn uniformly (a delay range: a whole number of periods),
    /// from a ChaCha8 generator seeded with `seed`.
    MonteCarlo {
        /// Plants drawn.
        samples: usize,
        /// The draw's seed.
        seed: u64,
    },
}

/// One verification run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// Name (used for files and tables).
    pub name: String,
    /// Simulated time, s.
    pub duration: f64,
    /// The disturbance input: a road (quarter car, or any plant whose disturbance
    /// is a velocity) or a named signal `w(t)`.
    pub road: Road,
    /// Initial state, seeds, comparison: what the scenario adds to its road.
    pub options: ScenarioOptions,
}

/// The optional parts of a scenario.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ScenarioOptions {
    /// Initial state `x(0)` (`n` entries); empty means zero.
    pub x0: Vec<f64>,
    /// Seeds of the random road's realizations, first = `Road::Random::seed`;
    /// empty for a deterministic road (one run).
    pub seeds: Vec<u64>,
    /// Published results to print beside the quarter car's (`compare = …`).
    pub compare: Option<PaperTable>,
    /// The reference of each referenced output over the run (`setpoint = […]`, in the order of
    /// [`Cost::reference`]); empty: every reference is 0.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub setpoints: Vec<Setpoint>,
}

/// A reference signal `r(t)` of one referenced output (`setpoint` of a scenario), in the
/// output's unit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Setpoint {
    /// `r = value` throughout.
    Constant(f64),
    /// `r = initial` before `time`, `value` from `time` on.
    Step {
        /// Step time, s.
        time: f64,
        /// Value after the step.
        value: f64,
        /// Value before the step.
        initial: f64,
    },
    /// `r = initial` before `start`, linear to `value` at `end`, held after.
    Ramp {
        /// Start of the ramp, s.
        start: f64,
        /// End of the ramp, s (> `start`).
        end: f64,
        /// Value at the end and after.
        value: f64,
        /// Value before the start.
        initial: f64,
    },
    /// A recorded reference: CSV with columns `time, r`, linearly interpolated, held at the
    /// ends.
    Csv {
        /// Path as written in the spec (relative to the spec file).
        path: String,
        /// Samples read from the file, sorted by time.
        samples: Vec<(f64, f64)>,
    },
}

impl Setpoint {
    /// `r(t)`.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Setpoint::Constant(v) => *v,
            Setpoint::Step {
                time,
                value,
                initial,
            } => {
                if t >= *time {
                    *value
                } else {
                    *initial
                }
            }
            Setpoint::Ramp {
                start,
                end,
                value,
                initial,
            } => {
                if t <= *start {
                    *initial
                } else if t >= *end {
                    *value
                } else {
                    initial + (value - initial) * (t - start) / (end - start)
                }
            }
            Setpoint::Csv { samples, .. } => interpolate(samples, t),
        }
    }

    /// The smallest and largest value `r(t)` takes (its extremes: the pieces are constant
    /// or linear).
    pub fn extremes(&self) -> (f64, f64) {
        let values: Vec<f64> = match self {
            Setpoint::Constant(v) => vec![*v],
            Setpoint::Step { value, initial, .. } | Setpoint::Ramp { value, initial, .. } => {
                vec![*value, *initial]
            }
            Setpoint::Csv { samples, .. } => samples.iter().map(|s| s.1).collect(),
        };
        values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// The last value: what `r(t)` settles at.
    pub fn last(&self) -> f64 {
        match self {
            Setpoint::Constant(v) => *v,
            Setpoint::Step { value, .. } | Setpoint::Ramp { value, .. } => *value,
            Setpoint::Csv { samples, .. } => samples.last().map_or(0.0, |s| s.1),
        }
    }
}

/// The linear interpolation of `samples` at `t`, held at the ends (0 when empty).
fn interpolate(samples: &[(f64, f64)], t: f64) -> f64 {
    let (Some(&(t_first, first)), Some(&(t_last, last))) = (samples.first(), samples.last()) else {
        return 0.0;
    };
    if t <= t_first {
        return first;
    }
    if t >= t_last {
        return last;
    }
    let i = samples.partition_point(|s| s.0 <= t);
    let ((t0, v0), (t1, v1)) = (samples[i - 1], samples[i]);
    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
}

/// Published results a report can show beside its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum PaperTable {
    /// Liu et al. 2024, Table 8 (random road).
    Liu2024Table8,
    /// Liu et al. 2024, Table 9 (bump).
    Liu2024Table9,
}

impl PaperTable {
    /// The spelling in specs: `liu2024.table8`, `liu2024.table9`.
    pub fn key(self) -> &'static str {
        match self {
            PaperTable::Liu2024Table8 => "liu2024.table8",
            PaperTable::Liu2024Table9 => "liu2024.table9",
        }
    }
}

/// A disturbance signal `w(t)` in the plant's disturbance unit (for plants that
/// are not cars: a load torque, a flow, a heat input).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Signal {
    /// `w = 0`: with `x0`, an initial-state response.
    None,
    /// `w = amplitude` for `t ≥ start`.
    Step {
        /// Value after the step.
        amplitude: f64,
        /// Step time, s.
        start: f64,
    },
    /// `w = amplitude` for `start ≤ t < start + width`.
    Pulse {
        /// Value during the pulse.
        amplitude: f64,
        /// Start time, s.
        start: f64,
        /// Width, s (> 0).
        width: f64,
    },
    /// A recorded signal: CSV with columns `time, w`, linearly interpolated,
    /// held at the ends.
    Csv {
        /// Path as written in the spec (relative to the spec file).
        path: String,
        /// Samples read from the file, sorted by time.
        samples: Vec<(f64, f64)>,
    },
}

impl Signal {
    /// `∫₀ᵗ w dτ`, exact for every kind (linear pieces of a CSV integrate to
    /// trapezoids). A road's height plays this role for a road scenario.
    pub fn integral(&self, t: f64) -> f64 {
        match self {
            Signal::None => 0.0,
            Signal::Step { amplitude, start } => amplitude * (t - start).max(0.0),
            Signal::Pulse {
                amplitude,
                start,
                width,
            } => amplitude * (t - start).clamp(0.0, *width),
            Signal::Csv { samples, .. } => csv_integral(samples, t),
        }
    }
}

impl Signal {
    /// `(t, ∫₀ᵗ w)` at the times where `w` changes shape, from 0 to `duration`:
    /// a piecewise-linear integral whose slope is `w` for steps and pulses and
    /// the mean of `w` between CSV samples (for approximate, diagnostic uses).
    pub fn integral_knots(&self, duration: f64) -> Vec<(f64, f64)> {
        let mut times = vec![0.0, duration];
        match self {
            Signal::None => {}
            Signal::Step { start, .. } => times.push(*start),
            Signal::Pulse { start, width, .. } => times.extend([*start, start + width]),
            Signal::Csv { samples, .. } => times.extend(samples.iter().map(|s| s.0)),
        }
        times.retain(|t| t.is_finite() && (0.0..=duration).contains(t));
        times.sort_by(f64::total_cmp);
        times.dedup();
        times.into_iter().map(|t| (t, self.integral(t))).collect()
    }
}

/// `∫₀ᵗ` of the linear interpolation of `samples` (held at the ends, 0 when empty).
fn csv_integral(samples: &[(f64, f64)], t: f64) -> f64 {
    let (Some(&(t_first, w_first)), Some(&(t_last, w_last))) = (samples.first(), samples.last())
    else {
        return 0.0;
    };
    let hold = |from: f64, to: f64, w: f64| if to > from { (to - from) * w } else { 0.0 };
    // before the first sample (from 0, which may itself lie before or after it)
    let mut total = hold(0.0_f64.min(t), t.min(t_first), w_first);
    for pair in samples.windows(2) {
        let ((t0, w0), (t1, w1)) = (pair[0], pair[1]);
        let (a, b) = (t0.max(0.0), t1.min(t));
        if b <= a || t1 <= t0 {
            continue;
        }
        let w = |s: f64| w0 + (w1 - w0) * (s - t0) / (t1 - t0);
        total += 0.5 * (w(a) + w(b)) * (b - a);
    }
    total + hold(t_last.max(0.0), t, w_last)
}

/// Road profiles (§7): what a spec says of its road. The spec crate only describes it;
/// `synth::road` draws it (`zr(t)` at the plant steps, the random road from its seed).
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
    /// Not a road: the disturbance input `w(t)` itself.
    Signal(Signal),
    /// A half or full car's road: a profile per track, met by each wheel of the track in
    /// turn (synth/MATH.md §7, "Two tracks, one per wheel").
    Car(CarRoad),
}

/// A half or full car's road: one profile per track as the front axle meets it (the half
/// car's one track, the full car's left and right), sampled under each wheel — the rear
/// wheels meet their track `wheelbase / speed` seconds after the front ones.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarRoad {
    /// The car's speed, m/s (> 0).
    pub speed: f64,
    /// One profile per track: `[track]` for a half car, `[left, right]` for a full car.
    pub tracks: Vec<TrackRoad>,
    /// The correlation `ρ ∈ [0, 1]` of the right track with the left when both are the one
    /// random road of the scenario (the right one is `ρ·left + √(1 − ρ²)·other`, `other` an
    /// independent realization); 0: independent tracks.
    pub correlation: f64,
    /// The seed of the random tracks (ChaCha8): the first track's realization is drawn from
    /// it, the second track's independent one from `synth::road::other_track_seed(seed)`.
    pub seed: u64,
}

/// One track's profile `zr(t)` (m) as the front axle meets it, at the car's speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum TrackRoad {
    /// `zr = 0`.
    Flat,
    /// `zr = (H/2)(1 − cos(2π v (t − t0)/L))` for `0 ≤ t − t0 ≤ L/v`, else 0.
    Bump {
        /// Height H, m.
        height: f64,
        /// Length L, m.
        length: f64,
        /// Start time t0 (when the front axle reaches it), s.
        start: f64,
    },
    /// The filtered white noise of [`Road::Random`] at the car's speed.
    Random {
        /// Road roughness coefficient Gq(n0), m³.
        gq: f64,
        /// Reference spatial frequency n0, 1/m.
        n0: f64,
        /// Lower cut-off spatial frequency n00, 1/m.
        n00: f64,
        /// Sample time of the band-limited white noise, s.
        noise_step: f64,
        /// Noise power (variance × sample time).
        noise_power: f64,
    },
    /// A measured profile `time, zr` (s, m) as the front axle meets it, linearly
    /// interpolated, held at the ends.
    Csv {
        /// Path as written in the spec (relative to the spec file).
        path: String,
        /// Samples read from the file, sorted by time.
        samples: Vec<(f64, f64)>,
    },
}

impl CarRoad {
    /// Whether some track is random (the scenario then has seeds).
    pub fn is_random(&self) -> bool {
        self.tracks
            .iter()
            .any(|t| matches!(t, TrackRoad::Random { .. }))
    }
}

impl Road {
    /// The vehicle's speed over the road, m/s (`None` for a profile of time: a CSV road, a
    /// disturbance signal).
    pub fn speed(&self) -> Option<f64> {
        match self {
            Road::Bump { speed, .. } | Road::Random { speed, .. } => Some(*speed),
            Road::Car(car) => Some(car.speed),
            Road::Csv { .. } | Road::Signal(_) => None,
        }
    }

    /// The same road driven at `speed` m/s (a road without a speed is returned unchanged).
    pub fn with_speed(&self, speed: f64) -> Road {
        let mut road = self.clone();
        match &mut road {
            Road::Bump { speed: v, .. } | Road::Random { speed: v, .. } => *v = speed,
            Road::Car(car) => car.speed = speed,
            Road::Csv { .. } | Road::Signal(_) => {}
        }
        road
    }

    /// The same road with another random seed (other kinds are returned unchanged).
    pub fn with_seed(&self, seed: u64) -> Road {
        let mut road = self.clone();
        match &mut road {
            Road::Random { seed: s, .. } => *s = seed,
            Road::Car(car) => car.seed = seed,
            _ => {}
        }
        road
    }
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
    /// The name used in specs and generated code for a plant with inputs `inputs`:
    /// `q1`…; `qu`, `qdu` with one input, `qu_<input>`, `qdu_<input>` with several.
    pub fn name(self, inputs: &[String]) -> String {
        let input = |i: usize| match inputs {
            [_] => String::new(),
            _ => inputs
                .get(i)
                .map_or_else(|| format!("_{i}"), |name| format!("_{name}")),
        };
        match self {
            Weight::Q(k) => format!("q{}", k + 1),
            Weight::Qu(i) => format!("qu{}", input(i)),
            Weight::Qdu(i) => format!("qdu{}", input(i)),
        }
    }

    /// Every weight of a cost with `n_outputs` outputs and `m` inputs, in basis order
    /// `q1 … qN, qu of each input, qΔu of each input`.
    pub fn all(n_outputs: usize, m: usize) -> Vec<Weight> {
        (0..n_outputs)
            .map(Weight::Q)
            .chain((0..m).map(Weight::Qu))
            .chain((0..m).map(Weight::Qdu))
            .collect()
    }

    /// Position in basis order (see [`Weight::all`]).
    pub fn index(self, n_outputs: usize, m: usize) -> usize {
        match self {
            Weight::Q(k) => k,
            Weight::Qu(i) => n_outputs + i,
            Weight::Qdu(i) => n_outputs + m + i,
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
    /// The nominal weight vector in basis order `[q1 … qN, qu…, qdu…]` ([`Weight::all`]).
    pub fn weight_vector(&self) -> Vec<f64> {
        let mut w = self.q.clone();
        w.extend_from_slice(&self.qu);
        w.extend_from_slice(&self.qdu);
        w
    }

    /// The nominal value of `weight`.
    pub fn weight(&self, weight: Weight) -> f64 {
        match weight {
            Weight::Q(k) => self.q.get(k),
            Weight::Qu(i) => self.qu.get(i),
            Weight::Qdu(i) => self.qdu.get(i),
        }
        .copied()
        .unwrap_or(f64::NAN)
    }

    /// Where the cost holds `weight` (`None` for a weight it does not have).
    pub fn weight_mut(&mut self, weight: Weight) -> Option<&mut f64> {
        match weight {
            Weight::Q(k) => self.q.get_mut(k),
            Weight::Qu(i) => self.qu.get_mut(i),
            Weight::Qdu(i) => self.qdu.get_mut(i),
        }
    }
}

impl Plant {
    /// Number of states.
    pub fn n(&self) -> usize {
        self.states.len()
    }

    /// Number of control inputs `m`.
    pub fn m(&self) -> usize {
        self.inputs.len()
    }

    /// Number of disturbances `d`.
    pub fn n_disturbances(&self) -> usize {
        self.disturbances.len()
    }

    /// The input names, in order.
    pub fn input_names(&self) -> Vec<String> {
        self.inputs.iter().map(|c| c.name.clone()).collect()
    }

    /// The disturbance names, in order.
    pub fn disturbance_names(&self) -> Vec<String> {
        self.disturbances.iter().map(|c| c.name.clone()).collect()
    }

    /// The name of `weight` in this plant's cost ([`Weight::name`]).
    pub fn weight_name(&self, weight: Weight) -> String {
        weight.name(&self.input_names())
    }

    /// Column `j` of `B` (the state derivative per unit of input `j`).
    pub fn b_column(&self, j: usize) -> Vec<f64> {
        self.b.iter().map(|row| row[j]).collect()
    }

    /// Column `j` of `F`.
    pub fn f_column(&self, j: usize) -> Vec<f64> {
        self.f.iter().map(|row| row[j]).collect()
    }

    /// Column `j` of `D`.
    pub fn d_column(&self, j: usize) -> Vec<f64> {
        self.d.iter().map(|row| row[j]).collect()
    }

    /// Index of the output called `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o == name)
    }

    /// Whether the plant is a half or full car: its disturbances are the road heights under
    /// its wheels, driven by a [`CarRoad`].
    pub fn is_car(&self) -> bool {
        matches!(self.kind, PlantKind::HalfCar(_) | PlantKind::FullCar(_))
    }

    /// A car's wheels in the order of its disturbances (`road_<corner>`): the track each runs
    /// in and how far behind the front axle (`None` for a plant that is not a car).
    pub fn wheels(&self) -> Option<Vec<crate::vehicle::WheelPath>> {
        match &self.kind {
            PlantKind::HalfCar(car) => Some(car.wheels().to_vec()),
            PlantKind::FullCar(car) => Some(car.wheels().to_vec()),
            PlantKind::QuarterCar(_) | PlantKind::StateSpace => None,
        }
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
            inputs: vec![Channel::new("u", "force", "N")],
            disturbances: vec![Channel::new("road_vel", "road velocity", "m/s")],
            outputs: Self::OUTPUT_NAMES.map(String::from).to_vec(),
            output_units: ["m/s²", "m", "m", "N"].map(String::from).to_vec(),
            a,
            b: column(&[1.0 / mb, -1.0 / mw, 0.0, 0.0]),
            f: column(&[0.0, 0.0, 0.0, -1.0]),
            c,
            d: column(&[1.0 / mb, 0.0, 0.0, 0.0]),
            e: column(&[0.0; 4]),
        }
    }
}

/// A one-column matrix (rows of one entry) from its entries.
pub fn column(entries: &[f64]) -> Vec<Vec<f64>> {
    entries.iter().map(|&v| vec![v]).collect()
}

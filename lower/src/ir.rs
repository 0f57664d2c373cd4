//! The intermediate representation: everything a run-time controller needs,
//! precomputed by `synth`, consumed by the emitter.
//!
//! Plain data, serializable to JSON (`synth ir SPEC`). All matrices are dense
//! and row-major. Section numbers (§) refer to the sections of `synth/MATH.md`.
//!
//! # The QP every MPC controller solves (§5)
//! Decision vector `z = [U / input_scale ; s]`: the `n_moves = Nc + 1` scaled
//! moves, then one slack per soft constraint group.
//!
//! ```text
//! min ½ zᵀ H z + fᵀ z   s.t.   A z ≤ b
//! H = h_const + Σ_k q_k · h_basis[k]
//! f = f_const + Σ_k q_k · (fx_basis[k] · x + fu_basis[k] · u(k−1) + fw_basis[k] · W)
//! b = b_const + bx · x + bw · W + bu · u(k−1)
//! ```
//! with `q` the weight vector in `weight_names` order, `W` the road
//! velocity preview (all zero when the spec has no preview) and `bu` nonzero only at the
//! rate rows of the first move (none without `input_rate_max`).

use serde::Serialize;

/// A named dense matrix, row-major.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Matrix {
    /// Identifier used in the generated code and the JSON (e.g. `H_BASIS_Q1`).
    pub name: String,
    /// What it is, citing the equation it implements.
    pub doc: String,
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// `rows · cols` entries, row-major.
    pub data: Vec<f64>,
}

impl Matrix {
    /// Entry (i, j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }

    /// Row i as a slice.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }
}

/// The whole IR of one spec: one emitted file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ir {
    /// Module name (Rust identifier), e.g. `vehicle`.
    pub name: String,
    /// Spec path as given on the command line (for the `@generated` header).
    pub spec_path: String,
    /// The spec's description.
    pub description: String,
    /// The discrete prediction model the controllers were built on.
    pub model: DiscreteModel,
    /// LQR baseline, if requested.
    pub lqr: Option<LqrIr>,
    /// The MPC controllers (`mpc`, `tsfo_mpc`), in that order when present.
    pub mpc: Vec<MpcIr>,
    /// The state estimator of the measured outputs (`[estimator]`), if the spec has one.
    pub estimator: Option<EstimatorIr>,
    /// Design diagnostics (stability, definiteness, conditioning, feasibility).
    pub diagnostics: Vec<Diagnostic>,
    /// Floating-point type of the emitted controllers (`[codegen] precision`).
    pub precision: Precision,
    /// Where the emitted module finds its run time (`[codegen] runtime`).
    pub runtime: RuntimeForm,
    /// Whether the module carries its C API and gets a C header (`[codegen] c_api`).
    #[serde(skip_serializing_if = "is_false")]
    pub c_api: bool,
    /// A car whose controllers get the wheelbase preview (`mpc.preview = "wheelbase"`): the
    /// module's `wheelbase` delay line, which builds that preview from the road under the
    /// front wheels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheelbase: Option<WheelbaseIr>,
}

/// The wheelbase preview of a car (synth/MATH.md §3, "Road preview"): the rear wheels meet
/// the road of the front wheel of their track `wheelbase / v` seconds later.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheelbaseIr {
    /// The wheelbase `L`, m.
    pub wheelbase: f64,
    /// The front wheels' disturbances (one per track), indices into `DiscreteModel::disturbances`.
    pub front: Vec<usize>,
    /// The rear wheel behind each front one, in the same order.
    pub rear: Vec<usize>,
}

/// `skip_serializing_if` of a flag that is off by default.
fn is_false(on: &bool) -> bool {
    !*on
}

/// Where an emitted module finds its run time: the `synth-runtime` crate (`use synth_runtime
/// as runtime;`), or the same source copied into the module (`mod runtime { … }`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RuntimeForm {
    /// A dependency on the `synth-runtime` crate.
    #[default]
    Crate,
    /// The run time's source inside the module: one self-contained file.
    Inline,
}

/// Floating-point type of the emitted controllers. The IR always holds the `f64` design;
/// `F32` rounds every constant to the nearest `f32` when it is emitted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// `f64` run time.
    #[default]
    F64,
    /// `f32` run time.
    F32,
}

/// How the continuous plant was turned into the prediction model (§2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Discretization {
    /// Forward Euler, `Ã = I + T·A` (the paper's eq. 4–5).
    Euler,
    /// Exact zero-order hold.
    Zoh,
}

impl std::fmt::Display for Discretization {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Discretization {
    /// The spec spelling: `euler` or `zoh`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Euler => "euler",
            Self::Zoh => "zoh",
        }
    }
}

/// A named signal of the plant (input, disturbance, state or output).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Signal {
    /// Name, as in the spec (e.g. `force`, `susp_defl`).
    pub name: String,
    /// SI unit (e.g. `N`, `m/s`), `None` when the spec does not say.
    pub unit: Option<String>,
}

impl Signal {
    /// A signal with a unit.
    pub fn new(name: &str, unit: Option<&str>) -> Self {
        Self {
            name: name.to_string(),
            unit: unit.map(str::to_string),
        }
    }

    /// `` `name` `` or `` `name`, unit `` for documentation.
    pub fn describe(&self) -> String {
        match &self.unit {
            Some(unit) => format!("`{}`, {unit}", self.name),
            None => format!("`{}`", self.name),
        }
    }

    /// [`Signal::describe`] of each of `signals`, separated by `; `.
    pub fn describe_all(signals: &[Signal]) -> String {
        let parts: Vec<String> = signals.iter().map(Signal::describe).collect();
        parts.join("; ")
    }

    /// The names of `signals`, comma-separated.
    pub fn names(signals: &[Signal]) -> String {
        let names: Vec<&str> = signals.iter().map(|s| s.name.as_str()).collect();
        names.join(", ")
    }

    /// `, unit` or nothing, to follow a quantity in documentation.
    pub fn unit_suffix(&self) -> String {
        match &self.unit {
            Some(unit) => format!(", {unit}"),
            None => String::new(),
        }
    }
}

/// `x(k+1) = a x + b u + f w`, `y = c x + d u` at sample time `t`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiscreteModel {
    /// Sample time, s.
    pub t: f64,
    /// How the model was discretized.
    pub discretization: Discretization,
    /// The control inputs `u`, in order (`m`).
    pub inputs: Vec<Signal>,
    /// The disturbances `w`, in order (`d`; the road velocity for the quarter car).
    pub disturbances: Vec<Signal>,
    /// The states, in order.
    pub states: Vec<Signal>,
    /// The outputs, in order.
    pub outputs: Vec<Signal>,
    /// Ã (n × n).
    pub a: Matrix,
    /// B̃ (n × m).
    pub b: Matrix,
    /// F̃ (n × d).
    pub f: Matrix,
    /// C̃ (p × n).
    pub c: Matrix,
    /// D̃ (p × m).
    pub d: Matrix,
    /// E (p × d): the disturbances' feedthrough to the outputs.
    pub e: Matrix,
}

impl DiscreteModel {
    /// Number of inputs `m`.
    pub fn m(&self) -> usize {
        self.inputs.len()
    }
}

/// LQR baseline: `u = clamp(−K x, ±u_max)` (and, with rate bounds, to within `Δ` of
/// `u_prev`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LqrIr {
    /// Gain K (m × n), from the discrete algebraic Riccati equation.
    pub k: Matrix,
    /// Riccati solution P (n × n), for inspection.
    pub p: Matrix,
    /// Input bounds, one per input (in the units of `DiscreteModel::inputs`).
    pub u_max: Vec<f64>,
    /// The spec's rate bounds per controller step, one per input (`MpcIr::rate_max`): the
    /// clamp then also keeps `|u − u_prev| ≤ Δ` (an actuator property); `None`: no rate bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_max: Option<Vec<f64>>,
    /// With references (`[mpc.cost] reference`): the steady state to regulate to; `None`:
    /// regulation to zero.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<LqrReference>,
}

/// The steady-state Kalman filter (synth/MATH.md, "The estimator"). Each period, from the
/// measurement `y` of `delay` periods ago and the input `u(k−1)` applied over the last period:
/// `e = y − C x̂⁻ − D u_y`, `x̂ = x̂⁻ + M e`, then `x̂⁻` of the next measurement is
/// `Ã x̂ + B̃ u + G e` (the model's `Ã`, `B̃`), and the controllers get `x̂` predicted over the
/// delay with the inputs applied since.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorIr {
    /// The measured outputs, in the order of the measurement vector.
    pub measured: Vec<Signal>,
    /// Plant output index of each measured output.
    pub outputs: Vec<usize>,
    /// `C_m` (ny × n): the measured rows of C.
    pub c: Matrix,
    /// `D_m` (ny × m).
    pub d: Matrix,
    /// Filter gain `M` (n × ny).
    pub m: Matrix,
    /// `G = L − Ã M` (n × ny), `L` the predictor gain: the innovation's share through the
    /// disturbance (zero unless a sensor reads a disturbance directly).
    pub g: Matrix,
    /// Prediction error covariance `P` (n × n), for inspection and verify.
    pub p: Matrix,
    /// Filtered error covariance `P_f = cov(x − x̂)` (n × n).
    pub p_filtered: Matrix,
    /// Each sensor's noise standard deviation.
    pub noise_std: Vec<f64>,
    /// Each sensor's range (`inf`: none): a measurement beyond it is rejected.
    pub range: Vec<f64>,
    /// Measurement delay, periods.
    pub delay: usize,
    /// ρ(Ã − L C_m).
    pub spectral_radius: f64,
}

/// A controller that follows references `r` (one per referenced cost output): the gradient
/// gains `Σ q_k Fr_k r`, the cost being on the outputs' and inputs' distance from the steady
/// state `x_ss = X r`, `u_ss = U r` (synth/MATH.md, "References").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceIr {
    /// Position in the cost outputs of each referenced output, in the order of `r`.
    pub outputs: Vec<usize>,
    /// The referenced outputs, in the order of `r`.
    pub signals: Vec<Signal>,
    /// Whether the controller takes the reference over the horizon (`reference_preview`):
    /// `r(k) … r(k+Np−1)`, `NP·NR` numbers step by step (entry `j·nr + i` is output `i` at
    /// step `k + j`); otherwise `nr`, held over the horizon.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub preview: bool,
    /// `X` (n × nr).
    pub x: Matrix,
    /// `U` (m × nr).
    pub u: Matrix,
    /// `Fr_k` per weight, in weight order: n_var × nr, or with the preview n_var × np·nr
    /// (the columns of step `j` at `j·nr …`).
    pub fr_basis: Vec<Matrix>,
}

impl ReferenceIr {
    /// Referenced outputs `nr`.
    pub fn nr(&self) -> usize {
        self.outputs.len()
    }

    /// The numbers of the reference the controller takes: `nr`, or `np·nr` with the preview.
    pub fn samples(&self, np: usize) -> usize {
        if self.preview {
            np * self.nr()
        } else {
            self.nr()
        }
    }
}

/// The steady state the LQR of a spec with references regulates to:
/// `u = ū − K (x − x̄)`, `x̄ = X r`, `ū = U r` (synth/MATH.md, "References").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LqrReference {
    /// The referenced outputs, in the order of `r`.
    pub signals: Vec<Signal>,
    /// `X` (n × nr).
    pub x: Matrix,
    /// `U` (m × nr).
    pub u: Matrix,
}

/// Which MPC module a controller is; decides how its weights are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// `mpc`: fixed weights; the Hessian and gradient maps are combined offline.
    Mpc,
    /// `tsfo_mpc`: weights chosen at run time (the T–S fuzzy layer, or the caller).
    TsfoMpc,
}

impl ControllerKind {
    /// The emitted module's name.
    pub fn module_name(self) -> &'static str {
        match self {
            Self::Mpc => "mpc",
            Self::TsfoMpc => "tsfo_mpc",
        }
    }
}

/// How a controller's weights are chosen, with the data that needs.
// One IR per spec, built once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// Fixed at the nominal weights (module `mpc`): the QP cost, combined offline.
    Fixed(Box<FixedCost>),
    /// Chosen at every step (module `tsfo_mpc`): by the fuzzy layer when there is one,
    /// else the nominal weights; `step_with_weights` takes them from the caller.
    Scheduled {
        /// The fuzzy scheduler.
        fuzzy: Option<FuzzyIr>,
    },
}

/// The cost of a fixed-weight controller at its nominal weights `q`:
/// `H = h_const + Σ q_k h_basis[k]`, `f = f_const + fx·x + fu·u(k−1) + fw·W`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedCost {
    /// `H` (n_var × n_var).
    pub h: Matrix,
    /// `H = L D Lᵀ`, the factorization the run-time solver would otherwise compute at every
    /// step (`runtime/qp.rs`, `Factor::of`); `None` when `H` is not positive definite (such a
    /// design is refused before code generation, and the lowering refuses it too).
    pub h_factor: Option<Ldl>,
    /// `Σ q_k fx_basis[k]` (n_var × nx).
    pub fx: Matrix,
    /// `Σ q_k fu_basis[k]` (n_var × 1).
    pub fu: Matrix,
    /// `Σ q_k fw_basis[k]` (n_var × np).
    pub fw: Matrix,
    /// `Σ q_k fr_basis[k]` (n_var × the reference's numbers), with references.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fr: Option<Matrix>,
}

/// `H = L D Lᵀ` without square roots.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ldl {
    /// Unit lower triangle `L` (n × n).
    pub l: Matrix,
    /// `D⁻¹` (n × 1), entry by entry.
    pub d_inv: Matrix,
}

/// One MPC controller's precomputed QP data (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MpcIr {
    /// Which module this is.
    pub kind: ControllerKind,
    /// Human-readable summary (orders, scheme, indexing) for the module docs.
    pub summary: String,
    /// Number of states.
    pub nx: usize,
    /// Prediction horizon Np (length of the preview vector W).
    pub np: usize,
    /// Number of plant inputs `m`.
    pub n_inputs: usize,
    /// Move variables: `(Nc + 1)·m`, move by move (variable `i·m + r` is input `r` of move
    /// `i`).
    pub n_moves: usize,
    /// Number of slack variables (soft constraint groups).
    pub n_slack: usize,
    /// `n_moves + n_slack`.
    pub n_var: usize,
    /// Number of inequality rows of `A`.
    pub n_con: usize,
    /// Whether `step` takes the road preview W.
    pub preview: bool,
    /// `u_r = input_scale[r] · z[r]`, one per input.
    pub input_scale: Vec<f64>,
    /// The actuator bounds, one per input (the returned input always satisfies them).
    pub input_max: Vec<f64>,
    /// The rate bound per controller step `Δ_r = input_rate_max_r · T`, one per input
    /// (`|u_r(k+i) − u_r(k+i−1)| ≤ Δ_r`, the returned input always satisfies it); `None`: no
    /// rate bound, and no rate rows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_max: Option<Vec<f64>>,
    /// Dual active-set iteration bound.
    pub max_iterations: usize,
    /// Weight names in basis order: `q1 … qN`, then `qu`, `qdu` of each input.
    pub weight_names: Vec<String>,
    /// Weights used when nothing schedules them.
    pub nominal_weights: Vec<f64>,
    /// `h_const`: the weight-independent Hessian part (slack penalties).
    pub h_const: Matrix,
    /// One `n_var × n_var` Hessian basis per weight.
    pub h_basis: Vec<Matrix>,
    /// `f_const` (n_var × 1): the slack L1 penalties.
    pub f_const: Matrix,
    /// One `n_var × nx` state-to-gradient map per weight.
    pub fx_basis: Vec<Matrix>,
    /// One `n_var × m` previous-input-to-gradient map per weight.
    pub fu_basis: Vec<Matrix>,
    /// One `n_var × np` preview-to-gradient map per weight (zero without preview).
    pub fw_basis: Vec<Matrix>,
    /// The constraints `A z ≤ b_const + bx x + bw W + bu u(k−1)`.
    pub constraints: ConstraintMap,
    /// The references the controller follows (`[mpc.cost] reference`), `None`: regulation.
    pub reference: Option<ReferenceIr>,
    /// How the weights are chosen (fixed: the combined cost; scheduled: the fuzzy layer).
    pub weighting: Weighting,
}

impl MpcIr {
    /// The emitted module's name (`mpc` or `tsfo_mpc`).
    pub fn module_name(&self) -> &'static str {
        self.kind.module_name()
    }

    /// The fuzzy scheduler, if this controller has one.
    pub fn fuzzy(&self) -> Option<&FuzzyIr> {
        match &self.weighting {
            Weighting::Fixed(_) => None,
            Weighting::Scheduled { fuzzy } => fuzzy.as_ref(),
        }
    }
}

/// Constant constraint matrix and the affine map of the right-hand side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintMap {
    /// `A` (n_con × n_var); each row is normalized by its bound.
    pub a: Matrix,
    /// `A` with every row divided by its largest absolute entry (what the solver works on).
    pub a_hat: Matrix,
    /// Reciprocal of each row's largest absolute entry, 0 for a zero row (n_con × 1):
    /// `a_hat = diag(row_scale) · a`.
    pub row_scale: Matrix,
    /// Rows the fallback QP keeps: the input bounds, the rate bounds and `s ≥ 0`, increasing.
    pub fallback_rows: Vec<usize>,
    /// `a_hat` at `fallback_rows`.
    pub fallback_a_hat: Matrix,
    /// `row_scale` at `fallback_rows`.
    pub fallback_row_scale: Matrix,
    /// `b_const` (n_con × 1).
    pub b_const: Matrix,
    /// `bx` (n_con × nx).
    pub bx: Matrix,
    /// `bw` (n_con × np).
    pub bw: Matrix,
    /// `bu` (n_con × m): the previous input's part of `b`, nonzero only at the rate rows of
    /// the first move (`±u_prev_r/Δ_r`); all zero without rate bounds.
    pub bu: Matrix,
    /// `bx·x + bw·W` in free-response form, which the emitted code evaluates instead of
    /// storing `bx` and `bw`: output constraint `c` has the row `(g/M)·C_l` here
    /// (n_out × nx); along `ξ_0 = x`, `ξ_j = Ã ξ_{j−1} + F̃ w_{j−1}` (the file's
    /// [`DiscreteModel`], `w = 0` without preview) it adds `−v`, `v = row·ξ_j`, to row
    /// `bound_first_rows[c] + 2(j−1)` (its upper bound at step `j`) and `+v` to the next
    /// (the lower one). The lowering checks this against `bx`, `bw` (`lower::lower`).
    pub bounded_outputs: Matrix,
    /// `(g/M)·E_l` of each output constraint (n_out × d): with preview, the bounded output at
    /// step `j < Np` also reads the preview sample `w_j` directly (`y = C x + D u + E w`), so
    /// `bx·x + bw·W` adds `−BOUND_E[c]·w_j` to its upper row at step `j` and `+` to the lower
    /// one. Zero for a plant whose outputs do not read the disturbances.
    pub bounded_feedthrough: Matrix,
    /// The upper-bound row at step 1 of each output constraint.
    pub bound_first_rows: Vec<usize>,
    /// What each row means, in row order.
    pub rows: Vec<ConstraintRow>,
}

/// Which side of a bound a row is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// `value ≤ max`.
    Upper,
    /// `−value ≤ max`.
    Lower,
}

/// The meaning of one constraint row.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintRow {
    /// The bound of input `input` on move `step` (0 … Nc).
    Input {
        /// Upper or lower.
        bound: Bound,
        /// Move index.
        step: usize,
        /// Which plant input (0 … m−1).
        input: usize,
    },
    /// The rate bound of input `input` between move `step` and the one before it (for
    /// `step = 0`, the previously applied input): `±(u_step − u_{step−1})/Δ ≤ 1`.
    Rate {
        /// Upper (`u_step − u_{step−1} ≤ Δ`) or lower.
        bound: Bound,
        /// Move index (0 … Nc).
        step: usize,
        /// Which plant input (0 … m−1).
        input: usize,
    },
    /// A bound on a predicted output.
    Output {
        /// The constrained output's name.
        signal: String,
        /// Upper or lower.
        bound: Bound,
        /// Prediction step.
        step: usize,
        /// The slack softening it, if any.
        slack: Option<usize>,
    },
    /// `s ≥ 0` for one slack.
    Slack {
        /// Slack index.
        slack: usize,
    },
}

impl ConstraintRow {
    /// Whether the fallback QP keeps this row (input and rate bounds, and `s ≥ 0`).
    pub fn in_fallback(&self) -> bool {
        match self {
            Self::Input { .. } | Self::Rate { .. } | Self::Slack { .. } => true,
            Self::Output { .. } => false,
        }
    }
}

/// The fuzzy layer compiled to tables (§6).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FuzzyIr {
    /// Row input.
    pub rows: FuzzyInputIr,
    /// Column input.
    pub columns: FuzzyInputIr,
    /// One table per scheduled weight.
    pub tables: Vec<FuzzyTableIr>,
}

/// One fuzzy input: `e = c·x + d·u(k−1)`, clamped to `[peaks[0], peaks[last]]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FuzzyInputIr {
    /// Output name (documentation).
    pub signal: String,
    /// Output row of C (nx entries).
    pub c: Vec<f64>,
    /// Output feedthrough D (applied to the previous input), one entry per input.
    pub d: Vec<f64>,
    /// Triangle peaks, increasing and evenly spaced; neighbours overlap at 0.5.
    pub peaks: Vec<f64>,
    /// Spacing of the peaks, `(peaks[last] − peaks[0]) / (sets − 1)`: each triangle's
    /// half-width.
    pub width: f64,
}

/// One rule table: `weights[weight] = gain · Σ wᵢⱼ pᵢⱼ / Σ wᵢⱼ`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FuzzyTableIr {
    /// Index into `MpcIr::weight_names`.
    pub weight: usize,
    /// Output gain.
    pub gain: f64,
    /// Consequents, rows × columns.
    pub values: Matrix,
}

/// A design diagnostic.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostic {
    /// How serious.
    pub severity: Severity,
    /// Short machine-readable code, e.g. `euler-unstable`.
    pub code: String,
    /// One-line message with the numbers.
    pub message: String,
    /// What to do about it, if anything.
    pub hint: Option<String>,
    /// The spec key it is about (dotted, e.g. `plant.input[1]`), when it is about one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub key: Option<String>,
}

/// Diagnostic severity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Severity {
    /// For information.
    Info,
    /// Worth a look; the design is still emitted.
    Warning,
    /// The design is refused.
    Error,
}

impl Severity {
    /// How every command labels it: `note`, `warning`, `error`.
    pub fn label(self) -> &'static str {
        match self {
            Self::Info => "note",
            Self::Warning => "warning",
            Self::Error => "error",
        }
    }
}

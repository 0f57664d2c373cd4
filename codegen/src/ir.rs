//! The intermediate representation: everything a run-time controller needs,
//! precomputed by `synth`, consumed by the emitter.
//!
//! Plain data, serializable to JSON (`synth ir SPEC`). All matrices are dense
//! and row-major. Section numbers (§) refer to `shared/FORMULATION.md`.
//!
//! # The QP every MPC controller solves (§5)
//! Decision vector `z = [U / input_scale ; s]`: the `n_moves = Nc + 1` scaled
//! moves, then one slack per soft constraint group.
//!
//! ```text
//! min ½ zᵀ H z + fᵀ z   s.t.   A z ≤ b
//! H = h_const + Σ_k q_k · h_basis[k]
//! f = f_const + Σ_k q_k · (fx_basis[k] · x + fu_basis[k] · u(k−1) + fw_basis[k] · W)
//! b = b_const + bx · x + bw · W
//! ```
//! with `q` the weight vector in `weight_names` order and `W` the road
//! velocity preview (all zero when the spec has no preview).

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
    /// Design diagnostics (stability, definiteness, conditioning, feasibility).
    pub diagnostics: Vec<Diagnostic>,
}

/// `x(k+1) = a x + b u + f w`, `y = c x + d u` at sample time `t`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiscreteModel {
    /// Sample time, s.
    pub t: f64,
    /// `"euler"` or `"zoh"`.
    pub discretization: String,
    /// State names.
    pub states: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Ã (n × n).
    pub a: Matrix,
    /// B̃ (n × 1).
    pub b: Matrix,
    /// F̃ (n × 1).
    pub f: Matrix,
    /// C̃ (p × n).
    pub c: Matrix,
    /// D̃ (p × 1).
    pub d: Matrix,
}

/// LQR baseline: `u = clamp(−K x, ±u_max)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LqrIr {
    /// Gain K (1 × n), from the discrete algebraic Riccati equation.
    pub k: Matrix,
    /// Riccati solution P (n × n), for inspection.
    pub p: Matrix,
    /// Input bound, N.
    pub u_max: f64,
}

/// One MPC controller's precomputed QP data (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MpcIr {
    /// Module name: `mpc` or `tsfo_mpc`.
    pub name: String,
    /// Human-readable summary (orders, scheme, indexing) for the module docs.
    pub summary: String,
    /// Number of states.
    pub nx: usize,
    /// Prediction horizon Np (length of the preview vector W).
    pub np: usize,
    /// Nc + 1 moves.
    pub n_moves: usize,
    /// Number of slack variables (soft constraint groups).
    pub n_slack: usize,
    /// `n_moves + n_slack`.
    pub n_var: usize,
    /// Number of inequality rows of `A`.
    pub n_con: usize,
    /// Whether `step` takes the road preview W.
    pub preview: bool,
    /// `u = input_scale · z[0]`.
    pub input_scale: f64,
    /// The actuator bound, N (the returned force always satisfies it).
    pub input_max: f64,
    /// Dual active-set iteration bound.
    pub max_iterations: usize,
    /// Weight names in basis order: `q1 … qN, qu, qdu`.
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
    /// One `n_var × 1` previous-input-to-gradient map per weight.
    pub fu_basis: Vec<Matrix>,
    /// One `n_var × np` preview-to-gradient map per weight (zero without preview).
    pub fw_basis: Vec<Matrix>,
    /// The constraints `A z ≤ b_const + bx x + bw W`.
    pub constraints: ConstraintMap,
    /// The fuzzy scheduler, for `tsfo_mpc`.
    pub fuzzy: Option<FuzzyIr>,
}

/// Constant constraint matrix and the affine map of the right-hand side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintMap {
    /// `A` (n_con × n_var); each row is normalized by its bound.
    pub a: Matrix,
    /// `b_const` (n_con × 1).
    pub b_const: Matrix,
    /// `bx` (n_con × nx).
    pub bx: Matrix,
    /// `bw` (n_con × np).
    pub bw: Matrix,
    /// What each row means, in row order.
    pub rows: Vec<ConstraintRow>,
}

/// The meaning of one constraint row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintRow {
    /// Constraint name (`input`, `susp_defl`, …, `slack`).
    pub name: String,
    /// Prediction step (move index for input rows).
    pub step: usize,
    /// +1 for an upper bound, −1 for a lower bound, 0 for `s ≥ 0`.
    pub side: i8,
    /// Slack index when softened.
    pub slack: Option<usize>,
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
    /// Output feedthrough D (applied to the previous input).
    pub d: f64,
    /// Triangle peaks, increasing; neighbours overlap at 0.5.
    pub peaks: Vec<f64>,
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

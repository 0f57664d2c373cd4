//! What an emitted controller will need in memory: estimated from the spec's dimensions
//! before anything is synthesized (the limits a design must stay within are checked on it,
//! so a huge design is refused quickly), and, once the IR is lowered, its constant tables
//! counted from the lowered module itself ([`lowered_tables`], over [`lower::step_tables`]).
//!
//! For an MPC controller with `NV` QP variables, `NC` constraint rows, `NF = 2·N_MOVES +
//! N_SLACK` fallback rows, `NX` states, horizon `NP` and `NW` weights:
//!
//! - constant tables (flash) that an image that steps holds: the rows of `A_HAT` in paired
//!   form (the raw `A` only `qp_data` reads, and `A_HAT` itself nothing): `PAIR_MOVES`, one
//!   row of `N_MOVES` per constraint (`N_MOVES + NB·NP` of them), and `SLACK_PART`
//!   (`NC·N_SLACK`), with `PAIR_BLOCK_NORMS`, two per block of four constraints (when it
//!   screens: [`lower::slack_screen`]); `ROW_SCALE`, `B_CONST` (`NC`), the free-response map
//!   of the bounds in the form the module computes it ([`lower::free_response`]: by its
//!   recursion `PRED_A`, `NX²`, `PRED_F`, `NX`, with road preview, and `BOUND_C`, `NB·NX`; or
//!   from the tables `RESPONSE_X`, `NB·NP·NX`, and `RESPONSE_W`, `NB·NP`, with preview), `NB`
//!   indices (`BOUND_FIRST_ROWS`), the fallback rows (`NF·(NV+1)` floats and `NF` indices), the
//!   weights (`NW`), and the cost: `H`, its factor `H_L`, `H_D_INV`, `F_CONST`, `FX`, `FU`,
//!   `FW` (`FU` has a column per input) — one set for a fixed-weight controller; for a
//!   fuzzy-scheduled one `H_CONST`,
//!   `F_CONST`, one basis of `H`, `FX`, `FU` per weight, one of `FW` per weight whose preview
//!   basis is not zero (with its index per weight) and the spans of the bases (`2·NV + 1`
//!   indices per weight); with several inputs `U_MAX` and `INPUT_SCALE` (`NU` each). The
//!   estimate leaves out what the dimensions do not give: the fuzzy
//!   layer's own small tables and the few indices of `ZERO_ROWS`; the lowered count has them.
//! - controller state (the `Controller` value, `size_of`): two solver workspaces, over the
//!   `NC` rows and over the `NF` fallback rows; one over `R` rows holds two `NV × NV`
//!   factors, `7·NV + 2·R` floats, `NV + 1` indices and `R + 1` flags, padded to its alignment;
//! - stack per `step` (an estimate for a release build, the `Controller` itself not
//!   counted): the assembled `H` and a working copy (`2·NV²`), `f`, `b` and the solver's
//!   temporaries (`6·NV + 2·NC` floats) and the free response of the bounds (`3·NX` by its
//!   recursion, `NB·NP` from tables).
//!
//! For the estimator of `NX` states, `NU` inputs, `NY` measured outputs and a delay of `d`
//! periods (`NB = d + 1`): its `TABLES` (`Ã`, `B̃`, `C_m`, `D_m`, `M`, `G`, the ranges:
//! `NX² + NX·NU + NY·NX + NY·NU + 2·NX·NY + NY` floats), its `Estimator` value (the last
//! estimate and correction, the inputs of the delay, `2·NX + NB·NU` floats, the tables'
//! address and a flag) and the stack of one `update` (the inputs, the prior, the innovation,
//! the carried estimate and the result: `4·NX + NY + NU` floats).
//!
//! Floats are 8 bytes (`f64`) or 4 (`f32`, `[codegen] precision`); indices are counted as
//! 8-byte `usize`s (a 64-bit host; a 32-bit target needs 4 bytes less per index), flags
//! as 1-byte `bool`s.

use lower::Lowered;
use lower::free_response::{self, FreeResponse};
use lower::ir::{Ir, MpcIr, Precision};
use spec::Spec;

/// Largest stack a controller's `step` may need: above it the module is refused (it would
/// not fit a thread's stack beside anything else; std threads get 2 MiB by default).
pub const MAX_STACK_BYTES: u64 = 1024 * 1024;
/// Stack need above which `synth check` warns: more than a typical embedded task has.
pub const WARN_STACK_BYTES: u64 = 32 * 1024;
/// Largest constant tables one module may hold (its source is about three times larger).
pub const MAX_TABLE_BYTES: u64 = 4 * 1024 * 1024;
/// Constant tables above which `synth check` warns: more than a typical MCU's flash holds.
pub const WARN_TABLE_BYTES: u64 = 512 * 1024;

const USIZE: u64 = 8;

/// Bytes of one float of `precision`.
pub fn float_bytes(precision: Precision) -> u64 {
    match precision {
        Precision::F64 => 8,
        Precision::F32 => 4,
    }
}

/// The sizes that decide an MPC controller's memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dimensions {
    /// States `NX`.
    pub nx: u64,
    /// Prediction horizon `NP`.
    pub np: u64,
    /// Move variables `N_MOVES = (Nc + 1)·NU`.
    pub n_moves: u64,
    /// Slack variables `N_SLACK`.
    pub n_slack: u64,
    /// QP variables `NV = N_MOVES + N_SLACK`.
    pub n_var: u64,
    /// Constraint rows `NC`.
    pub n_con: u64,
    /// Output constraints `NB` (each bounds one output at every step 1 … NP).
    pub n_bounded: u64,
    /// Weights `NW` (cost outputs + each input's `qu` and `qdu`).
    pub n_weights: u64,
    /// Weights whose preview-to-gradient basis is not zero (the only ones a scheduled
    /// controller stores); from a spec alone, its cost outputs.
    pub n_preview_weights: u64,
    /// Whether the controller takes a road preview.
    pub preview: bool,
    /// Disturbances per preview step `ND`.
    pub nd: u64,
    /// Whether a bounded output reads the previewed disturbance directly (`BOUND_E`).
    pub feedthrough: bool,
    /// Whether the weights are scheduled at run time (cost bases emitted).
    pub scheduled: bool,
    /// Weights the fuzzy layer moves (each once): with two or more others, a scheduled
    /// controller also holds the cost at the nominal weights (`lower::nominal`).
    pub n_scheduled_weights: u64,
    /// Whether the controller follows references (it then starts from zero weights).
    pub follows_reference: bool,
    /// Plant inputs `NU` (with several, `U_MAX` and `INPUT_SCALE` are tables).
    pub n_inputs: u64,
}

/// Memory of one controller, in bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Footprint {
    /// Controller name (`lqr`, `mpc`, `tsfo_mpc`).
    pub controller: String,
    /// Constant tables.
    pub tables: u64,
    /// The `Controller` value (solver workspace, warm start).
    pub state: u64,
    /// Estimated stack need of one `step`.
    pub stack: u64,
    /// The dimensions it was computed from (`None` for the LQR and the estimator).
    pub dimensions: Option<Dimensions>,
    /// The estimator's dimensions, when this is the estimator.
    pub estimator: Option<EstimatorDimensions>,
}

/// The sizes that decide an emitted estimator's memory and step cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EstimatorDimensions {
    /// States `NX`.
    pub nx: u64,
    /// Inputs `NU`.
    pub nu: u64,
    /// Measured outputs `NY`.
    pub ny: u64,
    /// Measurement delay `d`, periods.
    pub delay: u64,
}

impl EstimatorDimensions {
    /// The estimator of `ir`, if it has one.
    pub fn of_ir(ir: &Ir) -> Option<EstimatorDimensions> {
        let e = ir.estimator.as_ref()?;
        Some(EstimatorDimensions {
            nx: ir.model.a.rows as u64,
            nu: ir.model.b.cols as u64,
            ny: e.measured.len() as u64,
            delay: e.delay as u64,
        })
    }

    /// Multiply–adds of one `update` that uses its measurement (the costlier path): the
    /// time update `Ã x̂ + B̃ u + G e` (`NX·(NX + NU)`), the innovation `y − C_m x̂⁻ − D_m u`
    /// (`NY·(NX + NU)`), the corrections `M e` and `G e` (`2·NX·NY`), and the estimate carried
    /// over the delay (`d·NX·(NX + NU)`).
    pub fn work(&self) -> f64 {
        let (nx, nu, ny, d) = (
            self.nx as f64,
            self.nu as f64,
            self.ny as f64,
            self.delay as f64,
        );
        (1.0 + d) * nx * (nx + nu) + ny * (nx + nu) + 2.0 * nx * ny
    }

    /// The footprint of the estimator emitted in `precision` (module docs).
    pub fn footprint(&self, precision: Precision) -> Footprint {
        let float = float_bytes(precision);
        let (nx, nu, ny) = (self.nx, self.nu, self.ny);
        let nb = self.delay + 1;
        let tables = float * (nx * nx + nx * nu + ny * nx + ny * nu + 2 * nx * ny + ny);
        let raw = float * (2 * nx + nb * nu) + USIZE + 1;
        let align = float.max(USIZE);
        Footprint {
            controller: "estimator".into(),
            tables,
            state: raw.div_ceil(align) * align,
            stack: float * (4 * nx + ny + nu),
            dimensions: None,
            estimator: Some(*self),
        }
    }
}

impl Dimensions {
    /// The dimensions of the emitted controller `m`.
    pub fn of_ir(m: &MpcIr) -> Dimensions {
        Dimensions {
            nx: m.nx as u64,
            np: m.np as u64,
            n_moves: m.n_moves as u64,
            n_slack: m.n_slack as u64,
            n_var: m.n_var as u64,
            n_con: m.n_con as u64,
            n_bounded: m.constraints.bound_first_rows.len() as u64,
            n_weights: m.weight_names.len() as u64,
            n_preview_weights: m
                .fw_basis
                .iter()
                .filter(|b| b.data.iter().any(|&v| v != 0.0))
                .count() as u64,
            preview: m.preview,
            nd: m
                .fw_basis
                .first()
                .map_or(1, |fw| (fw.cols / m.np.max(1)).max(1)) as u64,
            feedthrough: m.preview
                && m.constraints
                    .bounded_feedthrough
                    .data
                    .iter()
                    .any(|&v| v != 0.0),
            scheduled: m.fuzzy().is_some(),
            n_scheduled_weights: lower::nominal::scheduled_weights(m).len() as u64,
            follows_reference: m.reference.is_some(),
            n_inputs: m.n_inputs as u64,
        }
    }

    /// Whether a scheduled controller starts its sums from the nominal weights
    /// (`lower::nominal::starts_from_nominal`: two or more weights the fuzzy layer leaves, no
    /// reference).
    pub fn starts_from_nominal(&self) -> bool {
        self.scheduled && !self.follows_reference && self.n_weights >= self.n_scheduled_weights + 2
    }

    /// The cost bases a scheduled step adds in the worst case: every weight's, or from the
    /// nominal start, the scheduled weights' and the nominal cost.
    pub fn bases_per_step(&self) -> u64 {
        if self.starts_from_nominal() {
            self.n_scheduled_weights + 1
        } else {
            self.n_weights
        }
    }

    /// Fallback rows kept for the input-box QP.
    fn n_fallback(&self) -> u64 {
        2 * self.n_moves + self.n_slack
    }

    /// `size_of` a solver workspace over `rows` rows (`qp::Workspace<NV, rows>`).
    fn workspace(&self, rows: u64, float: u64) -> u64 {
        let nv = self.n_var;
        let raw = float * (2 * nv * nv + 7 * nv + 2 * rows) + USIZE * (nv + 1) + rows + 1;
        let align = float.max(USIZE);
        raw.div_ceil(align) * align
    }

    /// The sizes that decide how the bounds' free response is computed (by its recursion or
    /// from tables, whichever has fewer multiply-adds: [`free_response::Sizes::form`]).
    pub fn free_response_sizes(&self) -> free_response::Sizes {
        free_response::Sizes {
            nx: self.nx,
            np: self.np,
            n_bounded: self.n_bounded,
            preview: self.preview,
            nd: self.nd,
            feedthrough: self.feedthrough,
        }
    }

    /// The footprint of a controller of these dimensions emitted in `precision`.
    pub fn footprint(&self, controller: &str, precision: Precision) -> Footprint {
        let float = float_bytes(precision);
        let (nv, nc, nx) = (self.n_var, self.n_con, self.nx);
        let npw = if self.preview { self.np * self.nd } else { 0 };
        // What `step` reads (the raw `A`, read by `qp_data` only, and `A_HAT`, which the
        // solver reads in paired form, are left out of an image that only steps):
        // PAIR_MOVES, SLACK_PART, PAIR_BLOCK_NORMS, ROW_SCALE, B_CONST, the fallback rows, and the
        // free-response map of the bounds in its emitted form (PRED_A, PRED_F with preview
        // and BOUND_C; or RESPONSE_X and RESPONSE_W with preview) and BOUND_FIRST_ROWS.
        let nb = self.n_bounded;
        let free_response = self.free_response_sizes();
        let free = free_response.table_floats();
        let n_pairs = self.n_moves + nb * self.np;
        let pair_moves = n_pairs * self.n_moves;
        let screen = if lower::slack_screen::screens(self.n_moves, self.n_slack) {
            2 * (n_pairs / 4)
        } else {
            0
        };
        let rows = pair_moves + nc * self.n_slack + screen;
        let constraints = rows + 2 * nc + self.n_fallback() * (nv + 1) + free;
        let indices = USIZE * (nb + self.n_fallback());
        // Fixed weights: H and its factor H_L, H_D_INV, F_CONST, FX, FU, FW_COLUMNS. Scheduled:
        // H_CONST and one H, FX, FU basis per weight, one FW basis per weight with a nonzero
        // one (its move rows: FW_BASIS_COLUMNS), one F_CONST.
        let (cost, indices) = if self.scheduled {
            let nu = self.n_inputs.max(1);
            let bases = self.n_weights * (nv * nv + nv * nx + nv * nu);
            // FW_BASIS_COLUMNS: the move rows of each stored basis, by column
            let fw = self.n_preview_weights * self.n_moves * npw;
            let fw_of_weight = if self.preview {
                USIZE * self.n_weights
            } else {
                0
            };
            // H_SPANS (two per row of each basis) and GRADIENT_SPANS (one per weight)
            let spans = USIZE * self.n_weights * (2 * nv + 1);
            // started from the nominal weights: H_NOMINAL (in H_CONST's place), FX_NOMINAL,
            // FU_NOMINAL, FW_NOMINAL_COLUMNS
            let nominal = if self.starts_from_nominal() {
                nv * nx + nv * nu + self.n_moves * npw
            } else {
                0
            };
            (
                nv * nv + nv + bases + fw + nominal,
                indices + fw_of_weight + spans,
            )
        } else {
            let (h_and_factor, h_d_inv, f_const) = (2 * nv * nv, nv, nv);
            let fu = nv * self.n_inputs.max(1);
            (
                // FW_COLUMNS: the move rows of FW, by column
                h_and_factor + h_d_inv + f_const + nv * nx + fu + self.n_moves * npw,
                indices,
            )
        };
        // U_MAX and INPUT_SCALE: arrays with several inputs, numbers folded into the code with one
        let per_input = if self.n_inputs > 1 {
            2 * self.n_inputs
        } else {
            0
        };
        let tables = float * (constraints + cost + self.n_weights + per_input) + indices;
        let state = self.workspace(nc, float) + self.workspace(self.n_fallback(), float);
        let free_stack = match free_response.form() {
            FreeResponse::Recursion => 3 * nx,
            FreeResponse::Table => nb * self.np,
        };
        let stack = float * (2 * nv * nv + 6 * nv + 2 * nc + free_stack + npw);
        Footprint {
            controller: controller.to_string(),
            tables,
            state,
            stack,
            dimensions: Some(*self),
            estimator: None,
        }
    }
}

/// The dimensions of every MPC controller the spec asks for, from the spec alone.
pub fn planned(spec: &Spec) -> Vec<(&'static str, Dimensions)> {
    let outputs = &spec.mpc.constraints.outputs;
    // every input has its Nc + 1 moves, and its own qu and qdu
    let inputs = spec.plant.m();
    let n_moves = ((spec.mpc.nc + 1) * inputs) as u64;
    let n_slack = crate::qp::constraints::slack_indices(outputs)
        .iter()
        .flatten()
        .count() as u64;
    let n_con = crate::qp::constraints::row_count(
        (spec.mpc.nc + 1) * inputs,
        spec.mpc.constraints.input_rate_max.is_some(),
        outputs,
        spec.mpc.np,
    ) as u64;
    let base = Dimensions {
        nx: spec.plant.states.len() as u64,
        np: spec.mpc.np as u64,
        n_moves,
        n_slack,
        n_var: n_moves + n_slack,
        n_con,
        n_bounded: outputs.len() as u64,
        n_weights: (spec.mpc.cost.q.len() + 2 * inputs) as u64,
        n_preview_weights: if spec.mpc.road_preview {
            spec.mpc.cost.q.len() as u64
        } else {
            0
        },
        preview: spec.mpc.road_preview,
        nd: spec.plant.n_disturbances().max(1) as u64,
        feedthrough: spec.mpc.road_preview
            && outputs.iter().any(|c| {
                spec.plant
                    .e
                    .get(c.output)
                    .is_some_and(|row| row.iter().any(|&v| v != 0.0))
            }),
        scheduled: false,
        n_scheduled_weights: 0,
        follows_reference: !spec.mpc.cost.reference.is_empty(),
        n_inputs: inputs as u64,
    };
    let mut out = Vec::new();
    if spec.controllers.mpc.is_some() {
        out.push(("mpc", base));
    }
    if let Some(t) = &spec.controllers.tsfo_mpc {
        let scheduled = t.fuzzy && spec.fuzzy.is_some();
        let mut moved: Vec<spec::Weight> = spec
            .fuzzy
            .iter()
            .flat_map(|f| f.tables.iter().map(|t| t.weight))
            .collect();
        moved.sort_unstable();
        moved.dedup();
        let n_scheduled_weights = if scheduled { moved.len() as u64 } else { 0 };
        out.push((
            "tsfo_mpc",
            Dimensions {
                scheduled,
                n_scheduled_weights,
                ..base
            },
        ));
    }
    out
}

/// Bytes of the constant tables of controller `index` (into `ir.mpc`) as lowered: every
/// table [`lower::step_tables`] lists, floats of `ir.precision` and 8-byte indices; `None`
/// when `index` is not one of `lowered`'s controllers.
pub fn lowered_tables(ir: &Ir, lowered: &Lowered, index: usize) -> Option<u64> {
    let float = float_bytes(ir.precision);
    let tables = lower::step_tables(ir, lowered, index)?;
    Some(
        tables
            .iter()
            .map(|t| float * t.floats + USIZE * t.indices)
            .sum(),
    )
}

/// The LQR's footprint: `K` (`NX`) and `P` (`NX²`) are emitted; it needs no state.
pub fn lqr_footprint(nx: u64, precision: Precision) -> Footprint {
    let float = float_bytes(precision);
    Footprint {
        controller: "lqr".into(),
        tables: float * (nx + nx * nx),
        state: 0,
        stack: float * 2 * nx,
        dimensions: None,
        estimator: None,
    }
}

/// Why a controller of this footprint cannot be emitted, if it cannot.
pub fn over_limit(f: &Footprint) -> Option<String> {
    let dims = f
        .dimensions
        .map(|d| format!(" (N_VAR = {}, N_CON = {}, NP = {})", d.n_var, d.n_con, d.np))
        .unwrap_or_default();
    if f.stack > MAX_STACK_BYTES {
        return Some(format!(
            "controller `{}` would need about {} of stack per step{dims}, over the {} limit",
            f.controller,
            bytes(f.stack),
            bytes(MAX_STACK_BYTES)
        ));
    }
    if f.tables > MAX_TABLE_BYTES {
        return Some(format!(
            "controller `{}` would need {} of constant tables{dims}, over the {} limit",
            f.controller,
            bytes(f.tables),
            bytes(MAX_TABLE_BYTES)
        ));
    }
    None
}

/// A warning for a footprint that fits the limits but not a small target, if it does not.
pub fn warning(f: &Footprint) -> Option<String> {
    let mut parts = Vec::new();
    if f.stack > WARN_STACK_BYTES {
        parts.push(format!("about {} of stack per step", bytes(f.stack)));
    }
    if f.tables > WARN_TABLE_BYTES {
        parts.push(format!("{} of constant tables", bytes(f.tables)));
    }
    (!parts.is_empty()).then(|| {
        format!(
            "controller `{}` needs {}: more than a typical microcontroller offers",
            f.controller,
            parts.join(" and ")
        )
    })
}

/// `n` bytes for a message: B, KiB or MiB.
pub fn bytes(n: u64) -> String {
    if n < 1024 {
        format!("{n} B")
    } else if n < 1024 * 1024 {
        format!("{:.1} KiB", n as f64 / 1024.0)
    } else {
        format!("{:.1} MiB", n as f64 / (1024.0 * 1024.0))
    }
}

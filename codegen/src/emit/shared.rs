//! The emitted `shared` module: what the MPC controllers of one file have in common — sizes,
//! bounds, weights, the constraint map, `Input`/`Output` and the solve-then-fall-back logic
//! of `runtime/shared.rs` — emitted once and re-exported by each controller module.

use proc_macro2::TokenStream;
use quote::quote;

use super::{doc_lines, signal_list, template};
use crate::error::CodegenError;
use crate::free_response::{FreeResponse, Sizes};
use crate::ir::{Bound, ConstraintRow, DiscreteModel, Matrix, MpcIr, Precision};
use crate::literal::{check_shape, column, float, matrix, size, vector};

/// The names every controller module re-exports from `shared`.
pub fn reexports(layout: &MpcIr) -> TokenStream {
    let pred_f = if layout.preview {
        quote! { PRED_F, }
    } else {
        TokenStream::new()
    };
    quote! {
        pub use super::shared::{
            Input, Output, QpData, A, A_HAT, BOUND_C, BOUND_FIRST_ROWS, B_CONST, FALLBACK_A_HAT,
            FALLBACK_ROWS, FALLBACK_ROW_SCALE, INPUT_SCALE, MAX_ITERATIONS, NOMINAL_WEIGHTS, NP,
            NX, N_BOUNDED, N_CON, N_FALLBACK, N_MOVES, N_SLACK, N_VAR, N_WEIGHTS, PRED_A,
            #pred_f ROW_SCALE, SLACK_TOL, U_MAX, WEIGHT_NAMES,
        };
    }
}

/// Refuse controllers that do not share one QP layout (synth builds them from one
/// `[mpc]` table, so they always do).
pub fn check_same_layout(controllers: &[MpcIr]) -> Result<(), CodegenError> {
    let Some((first, rest)) = controllers.split_first() else {
        return Ok(());
    };
    for m in rest {
        let same = m.nx == first.nx
            && m.np == first.np
            && m.n_moves == first.n_moves
            && m.n_slack == first.n_slack
            && m.n_var == first.n_var
            && m.n_con == first.n_con
            && m.preview == first.preview
            && m.input_scale.to_bits() == first.input_scale.to_bits()
            && m.input_max.to_bits() == first.input_max.to_bits()
            && m.max_iterations == first.max_iterations
            && m.weight_names == first.weight_names
            && m.nominal_weights == first.nominal_weights
            && m.constraints == first.constraints;
        if !same {
            return Err(CodegenError::Invalid(format!(
                "`{}` and `{}` differ in sizes, bounds, weights or constraints: the MPC \
                 controllers of one file share them",
                first.module_name(),
                m.module_name()
            )));
        }
    }
    Ok(())
}

/// Refuse normalized rows the solver could not trust. The run-time solver takes `A_HAT`,
/// `ROW_SCALE` (and the fallback's) as they are, without a per-step check
/// (`qp::solve_factored`), so they are checked here, once: every entry finite, every scale
/// non-negative, and a scale zero exactly at a zero row — in the emitted precision (an `f32`
/// module rounds them first, which must not turn a row or a scale into zero alone).
pub fn check_rows(m: &MpcIr, precision: Precision) -> Result<(), CodegenError> {
    let c = &m.constraints;
    let n_fallback = c.fallback_rows.len();
    let sets = [
        ("A_HAT", "ROW_SCALE", &c.a_hat, &c.row_scale, m.n_con),
        (
            "FALLBACK_A_HAT",
            "FALLBACK_ROW_SCALE",
            &c.fallback_a_hat,
            &c.fallback_row_scale,
            n_fallback,
        ),
    ];
    let emitted = |x: f64| match precision {
        Precision::F64 => x,
        Precision::F32 => f64::from(x as f32),
    };
    for (rows_name, scale_name, rows, scale, n) in sets {
        check_shape(rows, n, m.n_var, &format!("shared::{rows_name}"))?;
        check_shape(scale, n, 1, &format!("shared::{scale_name}"))?;
        for i in 0..n {
            let s = emitted(scale.get(i, 0));
            let row: Vec<f64> = rows.row(i).iter().map(|&x| emitted(x)).collect();
            if !(s.is_finite() && s >= 0.0) || row.iter().any(|x| !x.is_finite()) {
                return Err(CodegenError::NonFinite {
                    what: format!("shared::{rows_name}[{i}] or shared::{scale_name}[{i}]"),
                    value: format!("scale {s:e}"),
                });
            }
            if (s == 0.0) != row.iter().all(|&x| x == 0.0) {
                return Err(CodegenError::Invalid(format!(
                    "shared::{scale_name}[{i}] = {s:e} but row {i} of shared::{rows_name} is {}",
                    if s == 0.0 { "not zero" } else { "zero" }
                )));
            }
        }
    }
    Ok(())
}

/// `pub mod shared { … }` for the layout of `layout` (any of the file's MPC controllers).
pub fn module(layout: &MpcIr, model: &DiscreteModel) -> Result<TokenStream, CodegenError> {
    let consts = size_consts(layout)?;
    let constraints = constraint_consts(layout, model)?;
    let io = io_types(layout, model);
    let logic = template::items(template::SHARED)?;
    Ok(quote! {
        pub mod shared {
            //! What this file's MPC controllers share: sizes, bounds, weights, the constraint
            //! map `A z ≤ B_CONST + BX·x (+ BW·W)` (the last two terms evaluated along the
            //! free response, `bounds`), `Input`/`Output` and the solve-then-fall-back
            //! logic. Each controller module re-exports the public items.
            use super::{qp, Status};

            #consts
            #io
            #constraints
            #logic
        }
    })
}

/// Sizes, bounds and weight names.
fn size_consts(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let nx = size(m.nx);
    let np = size(m.np);
    let n_moves = size(m.n_moves);
    let n_slack = size(m.n_slack);
    let n_var = size(m.n_var);
    let n_con = size(m.n_con);
    let n_weights = size(m.weight_names.len());
    let max_iter = proc_macro2::Literal::u32_unsuffixed(m.max_iterations as u32);
    let u_max = float(m.input_max, "shared::U_MAX")?;
    let input_scale = float(m.input_scale, "shared::INPUT_SCALE")?;
    let names = &m.weight_names;
    let nominal = vector(&m.nominal_weights, "shared::NOMINAL_WEIGHTS")?;
    let has_input_rows = m
        .constraints
        .rows
        .iter()
        .any(|r| matches!(r, ConstraintRow::Input { .. }));
    if !has_input_rows {
        return Err(CodegenError::Invalid(
            "shared: no constraint row bounds the input".into(),
        ));
    }
    let fallback = &m.constraints.fallback_rows;
    let n_fallback = size(fallback.len());
    let fallback = fallback.iter().copied().map(size);
    Ok(quote! {
        /// Number of states.
        pub const NX: usize = #nx;
        /// Prediction horizon Np (length of the preview).
        pub const NP: usize = #np;
        /// Optimized moves, Nc + 1.
        pub const N_MOVES: usize = #n_moves;
        /// Slack variables (soft output constraints).
        pub const N_SLACK: usize = #n_slack;
        /// QP variables, `N_MOVES + N_SLACK`.
        pub const N_VAR: usize = #n_var;
        /// QP inequality rows.
        pub const N_CON: usize = #n_con;
        /// Weights, in basis order.
        pub const N_WEIGHTS: usize = #n_weights;
        /// Dual active-set iteration bound (per solve).
        pub const MAX_ITERATIONS: u32 = #max_iter;
        /// Actuator bound: every returned input satisfies `|u| ≤ U_MAX`.
        pub const U_MAX: f64 = #u_max;
        /// `u = INPUT_SCALE · z[0]`.
        pub const INPUT_SCALE: f64 = #input_scale;
        /// A slack above this marks `SoftConstraintsActive`.
        pub const SLACK_TOL: f64 = 1e-9f64;
        /// Weight names, in basis order (`q1 … qN, qu, qdu`).
        pub const WEIGHT_NAMES: [&str; N_WEIGHTS] = [#(#names),*];
        /// Weights used when nothing schedules them.
        pub const NOMINAL_WEIGHTS: [f64; N_WEIGHTS] = #nominal;
        /// Rows of `A` kept by the fallback QP: the input bounds and `s ≥ 0`.
        pub const N_FALLBACK: usize = #n_fallback;
        /// Indices of the fallback rows in `A`.
        pub const FALLBACK_ROWS: [usize; N_FALLBACK] = [#(#fallback),*];
    })
}

/// `A`, `A_HAT`, `ROW_SCALE` (and the fallback's), `B_CONST`, the free-response map
/// (`PRED_A`, `PRED_F` with preview, `BOUND_C`, `BOUND_FIRST_ROWS`) and the thin
/// `add_preview_to_state` the template's `bounds` calls.
fn constraint_consts(m: &MpcIr, model: &DiscreteModel) -> Result<TokenStream, CodegenError> {
    let c = &m.constraints;
    let what = |s: &str| format!("shared::{s}");
    let n_fallback = c.fallback_rows.len();
    check_free_response(m, model)?;
    let a = matrix(&c.a, m.n_con, m.n_var, &what("A"))?;
    let a_hat = matrix(&c.a_hat, m.n_con, m.n_var, &what("A_HAT"))?;
    let row_scale = column(&c.row_scale, m.n_con, &what("ROW_SCALE"))?;
    let rows = super::rows::consts(m)?;
    let fallback_a_hat = matrix(
        &c.fallback_a_hat,
        n_fallback,
        m.n_var,
        &what("FALLBACK_A_HAT"),
    )?;
    let fallback_scale = column(
        &c.fallback_row_scale,
        n_fallback,
        &what("FALLBACK_ROW_SCALE"),
    )?;
    let b_const = column(&c.b_const, m.n_con, &what("B_CONST"))?;
    let n_bounded = c.bound_first_rows.len();
    let pred_a = matrix(&model.a, m.nx, m.nx, &what("PRED_A"))?;
    let bound_c = matrix(&c.bounded_outputs, n_bounded, m.nx, &what("BOUND_C"))?;
    let first_rows = c.bound_first_rows.iter().copied().map(size);
    let n_bounded = size(n_bounded);
    let a_doc = doc_lines(&or_default(
        &c.a,
        "Constraint matrix (rows normalized by their bounds).",
    ));
    let b_doc = doc_lines(&or_default(&c.b_const, "Constant part of the bounds."));
    let bound_doc = doc_lines(&or_default(
        &c.bounded_outputs,
        "Bounded outputs, one row per output constraint.",
    ));
    let free_response = free_response_consts(m)?;
    let preview = if m.preview {
        let pred_f = column(&model.f, m.nx, &what("PRED_F"))?;
        quote! {
            /// `F̃` of the discrete model: the preview enters the free response as
            /// `ξ_j = PRED_A ξ_{j−1} + PRED_F w_{j−1}`.
            pub const PRED_F: [f64; NX] = #pred_f;
            /// `ξ += PRED_F · w_j`.
            fn add_preview_to_state(xi: &mut [f64; NX], j: usize, input: &Input) {
                if let Some(w) = input.preview.get(j) {
                    for r in 0..NX {
                        xi[r] += PRED_F[r] * w;
                    }
                }
            }
            /// The preview sample `w_i` (0 past the horizon).
            fn preview_at(input: &Input, i: usize) -> f64 {
                match input.preview.get(i) {
                    Some(w) => *w,
                    None => 0.0,
                }
            }
        }
    } else {
        quote! {
            /// No road preview: the free response has no preview term.
            fn add_preview_to_state(_xi: &mut [f64; NX], _j: usize, _input: &Input) {}
            /// No road preview: every preview sample is 0.
            fn preview_at(_input: &Input, _i: usize) -> f64 {
                0.0
            }
        }
    };
    Ok(quote! {
        #a_doc
        pub const A: [[f64; N_VAR]; N_CON] = #a;
        /// `A` with every row divided by its largest absolute entry (what the solver works on).
        pub const A_HAT: [[f64; N_VAR]; N_CON] = #a_hat;
        /// Reciprocal of the largest absolute entry of every row of `A`: `A_HAT = diag(ROW_SCALE) A`.
        pub const ROW_SCALE: [f64; N_CON] = #row_scale;
        #rows
        /// `A_HAT` at the rows `FALLBACK_ROWS`.
        pub const FALLBACK_A_HAT: [[f64; N_VAR]; N_FALLBACK] = #fallback_a_hat;
        /// `ROW_SCALE` at the rows `FALLBACK_ROWS`.
        pub const FALLBACK_ROW_SCALE: [f64; N_FALLBACK] = #fallback_scale;
        #b_doc
        pub const B_CONST: [f64; N_CON] = #b_const;
        /// `Ã` of the discrete model: the free response `ξ_j = PRED_A ξ_{j−1}`, `ξ_0 = x`,
        /// along which `BX·x (+ BW·W)` is evaluated (by this recursion, or from the tables
        /// `RESPONSE_X`, `RESPONSE_W` built from it: `FREE_RESPONSE_BY_TABLE`).
        pub const PRED_A: [[f64; NX]; NX] = #pred_a;
        /// Output constraints (each bounds one output at every step 1 … NP).
        pub const N_BOUNDED: usize = #n_bounded;
        #bound_doc
        pub const BOUND_C: [[f64; NX]; N_BOUNDED] = #bound_c;
        /// The row of each output constraint's upper bound at step 1; step `j`'s upper and
        /// lower rows are `BOUND_FIRST_ROWS[c] + 2(j−1)` and the one after it.
        pub const BOUND_FIRST_ROWS: [usize; N_BOUNDED] = [#(#first_rows),*];
        #free_response
        #preview
    })
}

/// `FREE_RESPONSE_BY_TABLE` and the tables of that form (empty for the recursion), the form
/// chosen by [`FreeResponse::of`]: `RESPONSE_X[c·NP + j] = −BX[upper row of c at step j + 1]`
/// and, with preview, `RESPONSE_W[c][m] = −BW[upper row of c at step m + 1][0]` — the IR's
/// own `BX`, `BW`, which [`check_free_response`] has matched to the model's propagation
/// (whose `BW` is Toeplitz: row `j`, column `i ≤ j` holds `C_c Ã^{j−i} F̃`).
fn free_response_consts(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let c = &m.constraints;
    let (nx, np, nb) = (m.nx, m.np, c.bound_first_rows.len());
    let form = FreeResponse::of(Sizes {
        nx: nx as u64,
        np: np as u64,
        n_bounded: nb as u64,
        preview: m.preview,
    });
    let by_table = form == FreeResponse::Table;
    let n_rows = if by_table { nb * np } else { 0 };
    let n_w = if by_table && m.preview { nb } else { 0 };
    let mut rx = Vec::with_capacity(n_rows * nx);
    let mut rw = Vec::with_capacity(n_w * np);
    if by_table {
        for &first in &c.bound_first_rows {
            for j in 0..np {
                let upper = first + 2 * j;
                rx.extend(c.bx.row(upper).iter().map(|v| -v));
                if m.preview {
                    rw.push(-c.bw.get(upper, 0));
                }
            }
        }
    }
    let rx = matrix(
        &super::rows::named("RESPONSE_X", n_rows, nx, rx),
        n_rows,
        nx,
        "shared::RESPONSE_X",
    )?;
    let rw = matrix(
        &super::rows::named("RESPONSE_W", n_w, np, rw),
        n_w,
        np,
        "shared::RESPONSE_W",
    )?;
    let (n_rows, n_w) = (size(n_rows), size(n_w));
    let doc = if by_table {
        "The bounds move along the free response computed from tables (`RESPONSE_X`, \
         `RESPONSE_W`): fewer multiply-adds at these sizes than its recursion."
    } else {
        "The bounds move along the free response computed by its recursion (`PRED_A`, \
         `BOUND_C`): fewer multiply-adds at these sizes than from tables."
    };
    Ok(quote! {
        #[doc = #doc]
        pub const FREE_RESPONSE_BY_TABLE: bool = #by_table;
        /// Rows of `RESPONSE_X`: `N_BOUNDED·NP` from tables, 0 by the recursion.
        pub const N_RESPONSE_ROWS: usize = #n_rows;
        /// `BOUND_C[c]·PRED_Aʲ⁺¹` at row `c·NP + j`: the bounded output `c` at step `j + 1`
        /// of the free response is this row times `x` (plus the preview's part).
        pub const RESPONSE_X: [[f64; NX]; N_RESPONSE_ROWS] = #rx;
        /// Rows of `RESPONSE_W`: `N_BOUNDED` from tables with road preview, else 0.
        pub const N_RESPONSE_W: usize = #n_w;
        /// The preview's Markov parameters `BOUND_C[c]·PRED_Aᵐ·PRED_F`: the bounded output
        /// `c` at step `j + 1` gains `Σ_{i ≤ j} RESPONSE_W[c][j − i]·w_i`.
        pub const RESPONSE_W: [[f64; NP]; N_RESPONSE_W] = #rw;
    })
}

/// Refuse a free-response map that is not the IR's `bx`, `bw`: the rows it writes must be
/// the output rows (upper, then lower, at steps 1 … NP) and nothing else, and propagating
/// the file's model must give `bx`, `bw` to rounding.
pub fn check_free_response(m: &MpcIr, model: &DiscreteModel) -> Result<(), CodegenError> {
    let c = &m.constraints;
    let (nx, np, n_con) = (m.nx, m.np, m.n_con);
    let n_out = c.bound_first_rows.len();
    check_shape(&model.a, nx, nx, "shared::PRED_A")?;
    check_shape(&model.f, nx, 1, "shared::PRED_F")?;
    check_shape(&c.bounded_outputs, n_out, nx, "shared::BOUND_C")?;
    check_shape(&c.bx, n_con, nx, "shared::BX")?;
    check_shape(&c.bw, n_con, np, "shared::BW")?;
    let bad = |why: String| Err(CodegenError::Invalid(format!("shared: {why}")));
    if c.rows.len() != n_con {
        return bad(format!("{} row meanings for {n_con} rows", c.rows.len()));
    }
    let mut written = vec![false; n_con];
    for (k, &first) in c.bound_first_rows.iter().enumerate() {
        for j in 1..=np {
            let upper = first + 2 * (j - 1);
            for (r, bound) in [(upper, Bound::Upper), (upper + 1, Bound::Lower)] {
                let fits = matches!(
                    c.rows.get(r),
                    Some(ConstraintRow::Output { bound: b, step, .. }) if *b == bound && *step == j
                );
                if !fits || written[r] {
                    return bad(format!(
                        "output constraint {k}: row {r} is not its {bound:?} bound at step {j}"
                    ));
                }
                written[r] = true;
            }
        }
    }
    if let Some(r) =
        (0..n_con).find(|&r| !written[r] && matches!(c.rows[r], ConstraintRow::Output { .. }))
    {
        return bad(format!("output row {r} belongs to no output constraint"));
    }
    // bx, bw rebuilt by propagation: ξ_j = Ã ξ_{j−1} + F̃ w_{j−1} (as maps of x and W).
    let mut bx = vec![0.0; n_con * nx];
    let mut bw = vec![0.0; n_con * np];
    let mut phi: Vec<f64> = (0..nx * nx)
        .map(|i| if i % (nx + 1) == 0 { 1.0 } else { 0.0 })
        .collect();
    let mut e = vec![0.0; nx * np];
    for j in 1..=np {
        let times_a = |m: &[f64], cols: usize| {
            let mut out = vec![0.0; nx * cols];
            for r in 0..nx {
                for k in 0..nx {
                    let a = model.a.get(r, k);
                    for q in 0..cols {
                        out[r * cols + q] += a * m[k * cols + q];
                    }
                }
            }
            out
        };
        phi = times_a(&phi, nx);
        e = times_a(&e, np);
        if m.preview {
            for r in 0..nx {
                e[r * np + j - 1] += model.f.get(r, 0);
            }
        }
        for (k, &first) in c.bound_first_rows.iter().enumerate() {
            let upper = first + 2 * (j - 1);
            for (row, sign) in [(upper, -1.0), (upper + 1, 1.0)] {
                for r in 0..nx {
                    let g = sign * c.bounded_outputs.get(k, r);
                    for q in 0..nx {
                        bx[row * nx + q] += g * phi[r * nx + q];
                    }
                    for q in 0..np {
                        bw[row * np + q] += g * e[r * np + q];
                    }
                }
            }
        }
    }
    for (name, ours, theirs, cols) in [("BX", &bx, &c.bx, nx), ("BW", &bw, &c.bw, np)] {
        let scale = theirs.data.iter().fold(1.0f64, |s, v| s.max(v.abs()));
        for (i, (a, b)) in ours.iter().zip(&theirs.data).enumerate() {
            let close = (a - b).abs() <= 1e-9 * scale;
            if !close {
                return bad(format!(
                    "{name}[{}][{}] = {b:e} but the model's free response gives {a:e}",
                    i / cols,
                    i % cols
                ));
            }
        }
    }
    Ok(())
}

/// The matrix's own doc, or `fallback` when it has none.
fn or_default(m: &Matrix, fallback: &str) -> String {
    if m.doc.trim().is_empty() {
        fallback.to_string()
    } else {
        m.doc.clone()
    }
}

/// `Input`, `Output`, `input_finite` and `input_within`, documented with the plant's signal names and units.
fn io_types(m: &MpcIr, model: &DiscreteModel) -> TokenStream {
    let u = model.input.describe();
    let unit = model.input.unit_suffix();
    let x_doc = format!(" Measured state: {}.", signal_list(&model.states));
    let u_prev_doc = format!(" Input applied over the last sample, `u(k−1)` ({u}).");
    let u_doc = format!(" Input to apply now ({u}); always `|u| ≤ U_MAX`.");
    let moves_doc = format!(" The whole move sequence `u(k) … u(k+Nc)`{unit} (clamped like `u`).");
    let (preview, preview_check, preview_within, preview_from) = if m.preview {
        let doc = format!(
            " Disturbance preview `w(k) … w(k+Np−1)` ({}).",
            model.disturbance.describe()
        );
        (
            quote! {
                #[doc = #doc]
                pub preview: [f64; NP],
            },
            quote! { && super::all_finite(&input.preview) },
            quote! { && all_within(&input.preview, limit) },
            quote! {
                let preview: [f64; NP] = preview.get(..NP)?.try_into().ok()?;
                Some(Input { x, u_prev, preview })
            },
        )
    } else {
        (
            TokenStream::new(),
            TokenStream::new(),
            TokenStream::new(),
            quote! {
                let _ = preview;
                Some(Input { x, u_prev })
            },
        )
    };
    let n_preview = if m.preview {
        quote! { NP }
    } else {
        quote! { 0 }
    };
    quote! {
        /// What the controller measures at a sampling instant.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Input {
            #[doc = #x_doc]
            pub x: [f64; NX],
            #[doc = #u_prev_doc]
            pub u_prev: f64,
            #preview
        }

        /// What one step returns.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Output {
            #[doc = #u_doc]
            pub u: f64,
            #[doc = #moves_doc]
            pub moves: [f64; N_MOVES],
            /// Soft-constraint violations, relative to their bounds.
            pub slack: [f64; N_SLACK],
            /// Why the step returned this.
            pub status: Status,
            /// Dual active-set iterations (every solve of the step, fallbacks included).
            pub iterations: u32,
            /// The weights the step used.
            pub weights: [f64; N_WEIGHTS],
        }

        /// Whether every number of the input is finite.
        pub(super) fn input_finite(input: &Input) -> bool {
            super::all_finite(&input.x) && input.u_prev.is_finite() #preview_check
        }

        /// Whether every number of the input is at most `limit` in magnitude (false for NaN):
        /// with a controller's `INPUT_LIMIT`, its `f` and `b` are then finite.
        pub(super) fn input_within(input: &Input, limit: f64) -> bool {
            all_within(&input.x, limit) && input.u_prev.abs() <= limit #preview_within
        }

        /// Samples of preview in `Input` (0: none).
        pub(super) const N_PREVIEW: usize = #n_preview;

        /// The input from slices (`runtime::Controller::input`): `x` of `NX` entries,
        /// `u_prev` of one, the first `N_PREVIEW` of `preview`.
        pub(super) fn input_from(x: &[f64], u_prev: &[f64], preview: &[f64]) -> Option<Input> {
            let x: [f64; NX] = x.try_into().ok()?;
            let &[u_prev] = u_prev else {
                return None;
            };
            #preview_from
        }
    }
}

//! The emitted `shared` module: what the MPC controllers of one file have in common — sizes,
//! bounds, weights, the constraint map, `Input`/`Output` and the solve-then-fall-back logic
//! of `runtime/shared.rs` — emitted once and re-exported by each controller module.

use proc_macro2::TokenStream;
use quote::quote;

use super::{doc_lines, signal_list, sparsity, template};
use crate::error::CodegenError;
use crate::ir::{ConstraintRow, DiscreteModel, Matrix, MpcIr, Precision};
use crate::literal::{check_shape, column, float, matrix, size, vector};

/// The names every controller module re-exports from `shared`.
pub fn reexports(layout: &MpcIr) -> TokenStream {
    let bw = if layout.preview {
        quote! { BW, }
    } else {
        TokenStream::new()
    };
    quote! {
        pub use super::shared::{
            Input, Output, QpData, A, A_HAT, B_CONST, BX, #bw FALLBACK_A_HAT, FALLBACK_ROWS,
            FALLBACK_ROW_SCALE, INPUT_SCALE, MAX_ITERATIONS, NOMINAL_WEIGHTS, NP, NX, N_CON,
            N_FALLBACK, N_MOVES, N_SLACK, N_VAR, N_WEIGHTS, ROW_SCALE, SLACK_TOL, U_MAX,
            WEIGHT_NAMES,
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
    let constraints = constraint_consts(layout)?;
    let io = io_types(layout, model);
    let logic = template::items(template::SHARED)?;
    Ok(quote! {
        pub mod shared {
            //! What this file's MPC controllers share: sizes, bounds, weights, the constraint
            //! map `A z ≤ B_CONST + BX·x (+ BW·W)`, `Input`/`Output` and the
            //! solve-then-fall-back logic. Each controller module re-exports the public items.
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

/// `A`, `A_HAT`, `ROW_SCALE` (and the fallback's), `B_CONST`, `BX` (and `BW` with preview),
/// and the thin `add_preview_to_bound` the template's `bounds` calls.
fn constraint_consts(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let c = &m.constraints;
    let what = |s: &str| format!("shared::{s}");
    let n_fallback = c.fallback_rows.len();
    let a = matrix(&c.a, m.n_con, m.n_var, &what("A"))?;
    let a_hat = matrix(&c.a_hat, m.n_con, m.n_var, &what("A_HAT"))?;
    let row_scale = column(&c.row_scale, m.n_con, &what("ROW_SCALE"))?;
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
    let bx = matrix(&c.bx, m.n_con, m.nx, &what("BX"))?;
    let bx_rows = (0..m.n_con).map(|i| c.bx.row(i).iter().any(|&x| x != 0.0));
    let a_doc = doc_lines(&or_default(
        &c.a,
        "Constraint matrix (rows normalized by their bounds).",
    ));
    let b_doc = doc_lines(&or_default(&c.b_const, "Constant part of the bounds."));
    let bx_doc = doc_lines(&or_default(&c.bx, "State-to-bound map (free response)."));
    let (bw, preview) = if m.preview {
        let bw = matrix(&c.bw, m.n_con, m.np, &what("BW"))?;
        let bw_doc = doc_lines(&or_default(&c.bw, "Preview-to-bound map."));
        let bw_spans = sparsity::spans_literal(&sparsity::row_spans(&c.bw, false));
        (
            quote! {
                #bw_doc
                pub const BW: [[f64; NP]; N_CON] = #bw;
                /// The columns `lo..hi` of each row of `BW` outside which it is zero (a
                /// predicted output depends on the preview up to its own step only).
                const BW_SPANS: [[usize; 2]; N_CON] = #bw_spans;
            },
            quote! {
                /// `b += BW[i]·W` for row `i`, over its nonzero columns `BW_SPANS[i]`.
                fn add_preview_to_bound(b: &mut f64, i: usize, input: &Input) {
                    if let (Some(row), Some(&[lo, hi])) = (BW.get(i), BW_SPANS.get(i)) {
                        for j in lo..hi {
                            if let (Some(a), Some(w)) = (row.get(j), input.preview.get(j)) {
                                *b += a * w;
                            }
                        }
                    }
                }
            },
        )
    } else {
        (
            TokenStream::new(),
            quote! {
                /// No road preview: the bounds have no preview term.
                fn add_preview_to_bound(_b: &mut f64, _i: usize, _input: &Input) {}
            },
        )
    };
    Ok(quote! {
        #a_doc
        pub const A: [[f64; N_VAR]; N_CON] = #a;
        /// `A` with every row divided by its largest absolute entry (what the solver works on).
        pub const A_HAT: [[f64; N_VAR]; N_CON] = #a_hat;
        /// Reciprocal of the largest absolute entry of every row of `A`: `A_HAT = diag(ROW_SCALE) A`.
        pub const ROW_SCALE: [f64; N_CON] = #row_scale;
        /// `A_HAT` at the rows `FALLBACK_ROWS`.
        pub const FALLBACK_A_HAT: [[f64; N_VAR]; N_FALLBACK] = #fallback_a_hat;
        /// `ROW_SCALE` at the rows `FALLBACK_ROWS`.
        pub const FALLBACK_ROW_SCALE: [f64; N_FALLBACK] = #fallback_scale;
        #b_doc
        pub const B_CONST: [f64; N_CON] = #b_const;
        #bx_doc
        pub const BX: [[f64; NX]; N_CON] = #bx;
        /// Whether row `i` of `BX` has a nonzero entry (the input and slack rows do not).
        const BX_ROWS: [bool; N_CON] = [#(#bx_rows),*];
        #bw
        #preview
    })
}

/// The matrix's own doc, or `fallback` when it has none.
fn or_default(m: &Matrix, fallback: &str) -> String {
    if m.doc.trim().is_empty() {
        fallback.to_string()
    } else {
        m.doc.clone()
    }
}

/// `Input`, `Output` and `input_finite`, documented with the plant's signal names and units.
fn io_types(m: &MpcIr, model: &DiscreteModel) -> TokenStream {
    let u = model.input.describe();
    let unit = model.input.unit_suffix();
    let x_doc = format!(" Measured state: {}.", signal_list(&model.states));
    let u_prev_doc = format!(" Input applied over the last sample, `u(k−1)` ({u}).");
    let u_doc = format!(" Input to apply now ({u}); always `|u| ≤ U_MAX`.");
    let moves_doc = format!(" The whole move sequence `u(k) … u(k+Nc)`{unit} (clamped like `u`).");
    let (preview, preview_check) = if m.preview {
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
        )
    } else {
        (TokenStream::new(), TokenStream::new())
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
    }
}

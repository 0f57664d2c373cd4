//! The emitted `shared` module: what the MPC controllers of one file have in common — sizes,
//! bounds, weights, the constraint map, `Input`/`Output` and the solve-then-fall-back logic
//! of `runtime/shared.rs` — emitted once and re-exported by each controller module.

use proc_macro2::TokenStream;
use quote::quote;

use lower::free_response::FreeResponse;
use lower::{FreeResponseTables, SharedTables};

use super::{doc_lines, signal_list, template};
use crate::error::CodegenError;
use crate::ir::{DiscreteModel, Matrix, MpcIr, Signal};
use crate::literal::{column, float, matrix, size, vector};

/// The names every controller module re-exports from `shared`: what a user of the controller
/// reads — its input and output, the QP's sizes, bounds and weights, and the constraint data
/// `qp_data` returns (`A`, `B_CONST`). The solver's own tables (`A_HAT`, `ROW_SCALE`, the
/// fallback rows, the free-response map) stay in `shared`.
/// With several inputs, their number `NU` too; with rate bounds, `RATE_MAX`; with a preview of
/// several disturbances per step, `ND`.
pub fn reexports(inputs: usize, layout: PreviewLayout, rate: bool, reference: bool) -> TokenStream {
    let nu = if inputs != 1 {
        quote! { NU, }
    } else {
        TokenStream::new()
    };
    let rate_max = if rate {
        quote! { RATE_MAX, }
    } else {
        TokenStream::new()
    };
    let nd = if layout.preview && layout.nd > 1 {
        quote! { pub use super::shared::ND; }
    } else {
        TokenStream::new()
    };
    let reference = if reference {
        quote! { pub use super::shared::{NR, N_REFERENCE, REFERENCE_NAMES, TARGET_U, TARGET_X}; }
    } else {
        TokenStream::new()
    };
    quote! {
        pub use super::shared::{
            Input, Output, QpData, A, B_CONST, INPUT_SCALE, MAX_ITERATIONS, NOMINAL_WEIGHTS, NP,
            #nu NX, N_CON, N_MOVES, N_SLACK, N_VAR, N_WEIGHTS, #rate_max SLACK_TOL, U_MAX,
            WEIGHT_NAMES,
        };
        #nd
        #reference
    }
}

/// How a module's preview is laid out: `ND` disturbances per step (`NP·ND` samples, sample
/// `i` of disturbance `q` at `i·ND + q`), and whether its bounds read the disturbance
/// directly (`BOUND_E`) — both of which take the free-response overlay
/// (`runtime/preview/shared.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PreviewLayout {
    /// Whether the module takes a preview.
    pub preview: bool,
    /// Disturbances per preview step.
    pub nd: usize,
    /// Whether a bounded output reads the previewed disturbance directly.
    pub feedthrough: bool,
}

impl PreviewLayout {
    /// The layout of controller `m` on `model`.
    pub fn of(m: &MpcIr, model: &DiscreteModel) -> Self {
        let sizes = lower::free_response::Sizes::of(m, model);
        PreviewLayout {
            preview: m.preview,
            nd: if m.preview {
                sizes.nd.max(1) as usize
            } else {
                1
            },
            feedthrough: sizes.feedthrough,
        }
    }

    /// The layout of controller `m`, its number of disturbances read from the width of its
    /// preview-to-gradient maps.
    pub fn of_controller(m: &MpcIr) -> Self {
        let width = m.fw_basis.first().map_or(m.np, |b| b.cols);
        let feedthrough = m.preview
            && m.constraints
                .bounded_feedthrough
                .data
                .iter()
                .any(|&v| v != 0.0);
        PreviewLayout {
            preview: m.preview,
            nd: if m.preview {
                (width / m.np.max(1)).max(1)
            } else {
                1
            },
            feedthrough,
        }
    }

    /// Whether the free response takes the overlay (several disturbances or a feedthrough).
    pub fn overlay(self) -> bool {
        self.preview && (self.nd > 1 || self.feedthrough)
    }

    /// The preview's length as the module spells it: `NP`, or `NP * ND`.
    pub fn len_tokens(self) -> TokenStream {
        if self.nd > 1 {
            quote! { NP * ND }
        } else {
            quote! { NP }
        }
    }
}

/// `pub mod shared { … }` for the layout of `layout` (any of the file's MPC controllers) and
/// its lowered `tables`.
pub fn module(
    layout: &MpcIr,
    model: &DiscreteModel,
    tables: &SharedTables,
) -> Result<TokenStream, CodegenError> {
    let preview = PreviewLayout::of(layout, model);
    let consts = size_consts(layout)?;
    let constraints = constraint_consts(layout, model, tables, preview)?;
    let io = io_types(layout, model, preview)?;
    let rate = rate_consts(layout, tables)?;
    let logic = template::for_design(
        template::SHARED,
        template::SHARED_INPUTS,
        model.m(),
        layout
            .rate_max
            .is_some()
            .then_some((template::SHARED_RATE, Some(template::RATE))),
    )?;
    let logic = if preview.overlay() {
        template::items_with(&logic.to_string(), template::SHARED_PREVIEW)?
    } else {
        logic
    };
    let (logic, reference) = if layout.reference.is_some() {
        (
            super::tracking::flag_outputs(logic)?,
            super::tracking::shared_items(layout, model)?,
        )
    } else {
        (logic, TokenStream::new())
    };
    Ok(quote! {
        pub mod shared {
            //! What this file's MPC controllers share: sizes, bounds, weights, the constraint
            //! map `A z ≤ B_CONST + BX·x (+ BW·W)` (the last two terms evaluated along the
            //! free response, `bounds`), `Input`/`Output` and the solve-then-fall-back
            //! logic. Each controller module re-exports the public items.
            use super::{qp, Status};

            #consts
            #io
            #reference
            #constraints
            #rate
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
    let inputs = input_consts(m)?;
    let names = &m.weight_names;
    let nominal = vector(&m.nominal_weights, "shared::NOMINAL_WEIGHTS")?;
    let fallback = &m.constraints.fallback_rows;
    let n_fallback = size(fallback.len());
    let fallback = fallback.iter().copied().map(size);
    let moves_doc = if m.n_inputs == 1 {
        " Optimized moves, Nc + 1."
    } else {
        " Optimized move variables, (Nc + 1)·NU, move by move: `z[i]` is input `i % NU` of \
         move `i / NU`."
    };
    Ok(quote! {
        /// Number of states.
        pub const NX: usize = #nx;
        /// Prediction horizon Np (length of the preview).
        pub const NP: usize = #np;
        #[doc = #moves_doc]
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
        #inputs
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

/// `U_MAX` and `INPUT_SCALE`: numbers for one input, arrays after `NU` for several.
fn input_consts(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let (Some(&u_max), Some(&input_scale), 1) =
        (m.input_max.first(), m.input_scale.first(), m.n_inputs)
    else {
        if m.input_max.len() != m.n_inputs || m.input_scale.len() != m.n_inputs {
            return Err(CodegenError::Invalid(format!(
                "shared: {} bounds and {} scales for {} inputs",
                m.input_max.len(),
                m.input_scale.len(),
                m.n_inputs
            )));
        }
        let nu = size(m.n_inputs);
        let u_max = vector(&m.input_max, "shared::U_MAX")?;
        let input_scale = vector(&m.input_scale, "shared::INPUT_SCALE")?;
        return Ok(quote! {
            /// Number of inputs.
            pub const NU: usize = #nu;
            /// Actuator bounds: every returned input satisfies `|u[r]| ≤ U_MAX[r]`.
            pub const U_MAX: [f64; NU] = #u_max;
            /// `u[r] = INPUT_SCALE[r] · z[r]` (and `z[i·NU + r]` for move `i`).
            pub const INPUT_SCALE: [f64; NU] = #input_scale;
        });
    };
    let u_max = float(u_max, "shared::U_MAX")?;
    let input_scale = float(input_scale, "shared::INPUT_SCALE")?;
    Ok(quote! {
        /// Actuator bound: every returned input satisfies `|u| ≤ U_MAX`.
        pub const U_MAX: f64 = #u_max;
        /// `u = INPUT_SCALE · z[0]`.
        pub const INPUT_SCALE: f64 = #input_scale;
    })
}

/// `A`, `A_HAT`, `ROW_SCALE` (and the fallback's), `B_CONST`, the free-response map
/// (`PRED_A`, `PRED_F` with preview, `BOUND_C`, `BOUND_FIRST_ROWS`) and the thin
/// `add_preview_to_state` the template's `bounds` calls.
fn constraint_consts(
    m: &MpcIr,
    model: &DiscreteModel,
    tables: &SharedTables,
    layout: PreviewLayout,
) -> Result<TokenStream, CodegenError> {
    let c = &m.constraints;
    let what = |s: &str| format!("shared::{s}");
    let n_fallback = c.fallback_rows.len();
    let a = matrix(&c.a, m.n_con, m.n_var, &what("A"))?;
    let a_hat = matrix(&c.a_hat, m.n_con, m.n_var, &what("A_HAT"))?;
    let row_scale = column(&c.row_scale, m.n_con, &what("ROW_SCALE"))?;
    let rows = super::rows::consts(m, &tables.rows)?;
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
    let free_response = free_response_consts(m, &tables.free_response, layout)?;
    let preview = if layout.overlay() {
        overlay_consts(m, model, layout)?
    } else if m.preview {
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

/// With rate bounds: `RATE_MAX`, `RATE_FIRST_ROW`, `RATE_BU`, `U_MAX_BY_INPUT` (and `NU` for
/// one input) and the thin `u_prev_of`, `set_inputs` the rate templates name; nothing
/// without.
fn rate_consts(m: &MpcIr, tables: &SharedTables) -> Result<TokenStream, CodegenError> {
    let (Some(delta), Some(first)) = (&m.rate_max, tables.rate_first_row) else {
        if m.rate_max.is_some() || tables.rate_first_row.is_some() {
            return Err(CodegenError::Invalid(
                "shared: rate bounds without their rows, or rows without bounds".into(),
            ));
        }
        return Ok(TokenStream::new());
    };
    let c = &m.constraints;
    let nu = m.n_inputs;
    let bu: Vec<f64> = (0..nu).map(|r| c.bu.get(first + 2 * r, r)).collect();
    let rate_max = vector(delta, "shared::RATE_MAX")?;
    let rate_bu = vector(&bu, "shared::RATE_BU")?;
    let first_row = size(first);
    let several = nu != 1;
    let (nu_const, u_max_by_input, u_prev_of, set_inputs) = if several {
        (
            TokenStream::new(),
            quote! { U_MAX },
            quote! { input.u_prev },
            quote! {
                for (slot, first) in out.u.iter_mut().zip(&out.moves) {
                    *slot = *first;
                }
            },
        )
    } else {
        (
            quote! {
                /// One input.
                pub(super) const NU: usize = 1;
            },
            quote! { [U_MAX] },
            quote! { [input.u_prev] },
            quote! {
                out.u = out.moves[0];
            },
        )
    };
    let rate_doc = if several {
        " Rate bounds per controller step, `Δ_r = input_rate_max_r · T`: every returned move          satisfies `|u[r] − u_prev[r]| ≤ RATE_MAX[r]` (the first) and `|moves[i·NU + r] −          moves[(i−1)·NU + r]| ≤ RATE_MAX[r]` (the others)."
    } else {
        " Rate bound per controller step, `Δ = input_rate_max · T`: every returned move          satisfies `|u − u_prev| ≤ RATE_MAX` (the first) and `|moves[i] − moves[i − 1]| ≤          RATE_MAX` (the others)."
    };
    Ok(quote! {
        #nu_const
        #[doc = #rate_doc]
        pub const RATE_MAX: [f64; NU] = #rate_max;
        /// Each input's bound, as an array.
        pub(super) const U_MAX_BY_INPUT: [f64; NU] = #u_max_by_input;
        /// The first move's upper rate bound of the first input; input `r`'s pair is this row
        /// `+ 2r` and the next.
        pub(super) const RATE_FIRST_ROW: usize = #first_row;
        /// `BU` at those upper rows (`1/Δ_r`): `b` gains `±RATE_BU[r]·u_prev[r]` there.
        pub(super) const RATE_BU: [f64; NU] = #rate_bu;
        /// `u(k−1)` as an array.
        fn u_prev_of(input: &Input) -> [f64; NU] {
            #u_prev_of
        }
        /// `Output::u` from the first moves.
        fn set_inputs(out: &mut Output) {
            #set_inputs
        }
    })
}

/// `FREE_RESPONSE_BY_TABLE` and the tables of that form (empty for the recursion), as
/// lowered (`lower::FreeResponseTables`).
fn free_response_consts(
    m: &MpcIr,
    tables: &FreeResponseTables,
    layout: PreviewLayout,
) -> Result<TokenStream, CodegenError> {
    let by_table = tables.form == FreeResponse::Table;
    let (rx, rw) = (&tables.response_x, &tables.response_w);
    let n_rows = rx.rows;
    let n_w = rw.rows;
    let rx = matrix(rx, n_rows, m.nx, "shared::RESPONSE_X")?;
    let rw = matrix(rw, n_w, m.np * layout.nd, "shared::RESPONSE_W")?;
    let response_w = if layout.nd > 1 {
        quote! {
            /// The preview's Markov parameters `BOUND_C[c]·PRED_Aᵐ·PRED_F` by disturbance: the
            /// bounded output `c` at step `j + 1` gains
            /// `Σ_{i ≤ j} Σ_q RESPONSE_W[c][(j − i)·ND + q]·w_{i,q}`.
            pub const RESPONSE_W: [[f64; NP * ND]; N_RESPONSE_W] = #rw;
        }
    } else {
        quote! {
            /// The preview's Markov parameters `BOUND_C[c]·PRED_Aᵐ·PRED_F`: the bounded output
            /// `c` at step `j + 1` gains `Σ_{i ≤ j} RESPONSE_W[c][j − i]·w_i`.
            pub const RESPONSE_W: [[f64; NP]; N_RESPONSE_W] = #rw;
        }
    };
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
        #response_w
    })
}

/// With the free-response overlay: `ND`, `PRED_F` (a column per disturbance when several),
/// `BOUND_E`, and the thin `add_preview_to_state`, `preview_at` it calls.
fn overlay_consts(
    m: &MpcIr,
    model: &DiscreteModel,
    layout: PreviewLayout,
) -> Result<TokenStream, CodegenError> {
    let what = |s: &str| format!("shared::{s}");
    let c = &m.constraints;
    let n_bounded = c.bound_first_rows.len();
    let nd = size(layout.nd);
    let bound_e = matrix(
        &c.bounded_feedthrough,
        n_bounded,
        layout.nd,
        &what("BOUND_E"),
    )?;
    let bound_e_doc = doc_lines(&or_default(
        &c.bounded_feedthrough,
        "The bounded outputs' disturbance feedthrough, one row per output constraint.",
    ));
    let (pred_f, add) = if layout.nd > 1 {
        (
            {
                let f = matrix(&model.f, m.nx, layout.nd, &what("PRED_F"))?;
                quote! {
                    /// `F̃` of the discrete model, a column per disturbance: the preview enters
                    /// the free response as `ξ_j = PRED_A ξ_{j−1} + PRED_F w_{j−1}`.
                    pub const PRED_F: [[f64; ND]; NX] = #f;
                }
            },
            quote! {
                /// `ξ += PRED_F · w_j`.
                fn add_preview_to_state(xi: &mut [f64; NX], j: usize, input: &Input) {
                    for q in 0..ND {
                        if let Some(w) = input.preview.get(j * ND + q) {
                            for r in 0..NX {
                                xi[r] += PRED_F[r][q] * w;
                            }
                        }
                    }
                }
            },
        )
    } else {
        (
            {
                let f = column(&model.f, m.nx, &what("PRED_F"))?;
                quote! {
                    /// `F̃` of the discrete model: the preview enters the free response as
                    /// `ξ_j = PRED_A ξ_{j−1} + PRED_F w_{j−1}`.
                    pub const PRED_F: [f64; NX] = #f;
                }
            },
            quote! {
                /// `ξ += PRED_F · w_j`.
                fn add_preview_to_state(xi: &mut [f64; NX], j: usize, input: &Input) {
                    if let Some(w) = input.preview.get(j) {
                        for r in 0..NX {
                            xi[r] += PRED_F[r] * w;
                        }
                    }
                }
            },
        )
    };
    Ok(quote! {
        /// Disturbances per preview step: `Input::preview[i·ND + q]` is disturbance `q` at
        /// step `k + i`.
        pub const ND: usize = #nd;
        #pred_f
        #bound_e_doc
        pub const BOUND_E: [[f64; ND]; N_BOUNDED] = #bound_e;
        #add
        /// The preview sample of disturbance `q` at step `k + i` (0 past the horizon).
        fn preview_at(input: &Input, i: usize, q: usize) -> f64 {
            match input.preview.get(i * ND + q) {
                Some(w) => *w,
                None => 0.0,
            }
        }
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

/// `Input`, `Output`, `input_finite` and `input_within`, documented with the plant's signal names and units.
fn io_types(
    m: &MpcIr,
    model: &DiscreteModel,
    layout: PreviewLayout,
) -> Result<TokenStream, CodegenError> {
    let u = Signal::describe_all(&model.inputs);
    let unit = match model.inputs.as_slice() {
        [one] => one.unit_suffix(),
        _ => String::new(),
    };
    let x_doc = format!(" Measured state: {}.", signal_list(&model.states));
    let several = model.m() != 1;
    let rate = m.rate_max.is_some();
    let (u_prev_doc, u_doc) = match (several, rate) {
        (true, false) => (
            format!(" Inputs applied over the last sample, `u(k−1)` ({u})."),
            format!(" Inputs to apply now ({u}); always `|u[r]| ≤ U_MAX[r]`."),
        ),
        (false, false) => (
            format!(" Input applied over the last sample, `u(k−1)` ({u})."),
            format!(" Input to apply now ({u}); always `|u| ≤ U_MAX`."),
        ),
        (true, true) => (
            format!(
                " Inputs applied over the last sample, `u(k−1)` ({u}); each within its bound                  (else the step answers `InvalidInput`)."
            ),
            format!(
                " Inputs to apply now ({u}); always `|u[r]| ≤ U_MAX[r]` and                  `|u[r] − u_prev[r]| ≤ RATE_MAX[r]`."
            ),
        ),
        (false, true) => (
            format!(
                " Input applied over the last sample, `u(k−1)` ({u}); within `±U_MAX` (else                  the step answers `InvalidInput`)."
            ),
            format!(
                " Input to apply now ({u}); always `|u| ≤ U_MAX` and `|u − u_prev| ≤ RATE_MAX`."
            ),
        ),
    };
    let moves_doc = format!(" The whole move sequence `u(k) … u(k+Nc)`{unit} (clamped like `u`).");
    let len = layout.len_tokens();
    let tracking = m.reference.is_some();
    let (reference_field, (reference_finite, reference_within), zero_reference, reachable_field) =
        if tracking {
            (
                super::tracking::input_field(m)?,
                super::tracking::input_checks(m)?,
                super::tracking::zero(m)?,
                quote! {
                    /// Whether the steady state of the reference is within the input bounds
                    /// (`|TARGET_U·r| ≤ U_MAX` for every input; at every step of a reference
                    /// preview): false when no bounded input can hold the outputs there — `u`
                    /// is still within its bounds, the outputs then settle short of the
                    /// reference.
                    pub reachable: bool,
                },
            )
        } else {
            (
                TokenStream::new(),
                (TokenStream::new(), TokenStream::new()),
                TokenStream::new(),
                TokenStream::new(),
            )
        };
    let (preview, preview_check, preview_within, preview_from) = if m.preview {
        let doc = if layout.nd > 1 {
            format!(
                " Disturbance preview `w(k) … w(k+Np−1)`, step by step: `preview[i·ND + q]` is \
                 disturbance `q` at step `k + i` ({}).",
                Signal::describe_all(&model.disturbances)
            )
        } else {
            format!(
                " Disturbance preview `w(k) … w(k+Np−1)` ({}).",
                Signal::describe_all(&model.disturbances)
            )
        };
        (
            quote! {
                #[doc = #doc]
                pub preview: [f64; #len],
            },
            quote! { && super::all_finite(&input.preview) },
            quote! { && all_within(&input.preview, limit) },
            quote! {
                let preview: [f64; #len] = preview.get(..#len)?.try_into().ok()?;
                Some(Input { x, u_prev, #zero_reference preview })
            },
        )
    } else {
        (
            TokenStream::new(),
            TokenStream::new(),
            TokenStream::new(),
            if tracking {
                quote! {
                    let _ = preview;
                    Some(Input { x, u_prev, #zero_reference })
                }
            } else {
                quote! {
                    let _ = preview;
                    Some(Input { x, u_prev })
                }
            },
        )
    };
    let n_preview = if m.preview {
        len.clone()
    } else {
        quote! { 0 }
    };
    // one input is a number, several an array
    let (u_type, u_prev_finite, u_prev_within, u_prev_from, from_doc) = if several {
        (
            quote! { [f64; NU] },
            quote! { super::all_finite(&input.u_prev) },
            quote! { all_within(&input.u_prev, limit) },
            quote! { let u_prev: [f64; NU] = u_prev.try_into().ok()?; },
            " `u_prev` of `NU`, the first `N_PREVIEW` of `preview`.",
        )
    } else {
        (
            quote! { f64 },
            quote! { input.u_prev.is_finite() },
            quote! { input.u_prev.abs() <= limit },
            quote! {
                let &[u_prev] = u_prev else {
                    return None;
                };
            },
            " `u_prev` of one, the first `N_PREVIEW` of `preview`.",
        )
    };
    Ok(quote! {
        /// What the controller measures at a sampling instant.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Input {
            #[doc = #x_doc]
            pub x: [f64; NX],
            #[doc = #u_prev_doc]
            pub u_prev: #u_type,
            #reference_field
            #preview
        }

        /// What one step returns.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Output {
            #[doc = #u_doc]
            pub u: #u_type,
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
            #reachable_field
        }

        /// Whether every number of the input is finite.
        pub(super) fn input_finite(input: &Input) -> bool {
            super::all_finite(&input.x) && #u_prev_finite #reference_finite #preview_check
        }

        /// Whether every number of the input is at most `limit` in magnitude (false for NaN):
        /// with a controller's `INPUT_LIMIT`, its `f` and `b` are then finite.
        pub(super) fn input_within(input: &Input, limit: f64) -> bool {
            all_within(&input.x, limit) && #u_prev_within #reference_within #preview_within
        }

        /// Samples of preview in `Input` (0: none).
        pub(super) const N_PREVIEW: usize = #n_preview;

        /// The input from slices (`runtime::Controller::input`): `x` of `NX` entries,
        #[doc = #from_doc]
        pub(super) fn input_from(x: &[f64], u_prev: &[f64], preview: &[f64]) -> Option<Input> {
            let x: [f64; NX] = x.try_into().ok()?;
            #u_prev_from
            #preview_from
        }
    })
}

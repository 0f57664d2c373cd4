//! The emitted MPC modules (`mpc`, `tsfo_mpc`): each controller's cost data, printed from
//! the IR, and the run-time logic of its template (`runtime/fixed.rs`,
//! `runtime/scheduled.rs`); what they share lives in `shared` (synth/MATH.md,
//! "Generated-controller behaviour").
//!
//! The fixed-weight module (`mpc`) prints the Hessian and gradient maps synth combined at
//! the nominal weights. The scheduled module (`tsfo_mpc`) keeps the bases and assembles
//! `H(q)`, `f(q, x, u(k−1), W)` at run time from the weights its fuzzy layer (or the caller,
//! `step_with_weights`) chooses. Every number comes from the IR or its lowered tables
//! (`lower::ControllerTables`: spans, preview columns, the `INPUT_LIMIT` proof); nothing is
//! computed here.

use proc_macro2::TokenStream;
use quote::quote;

use lower::input_limit::Proof;
use lower::nominal::NominalCost;
use lower::{ControllerTables, CostTables};

use super::{doc_lines, fuzzy, ident, inner_doc_lines, shared, sparsity, template};
use crate::error::CodegenError;
use crate::ir::{FixedCost, Matrix, MpcIr, Weighting};
use crate::literal::{column, float, matrix, size, stacked};

/// `pub mod <name> { … }`.
pub fn module(m: &MpcIr, tables: &ControllerTables) -> Result<TokenStream, CodegenError> {
    let name = ident(m.module_name())?;
    let docs = inner_doc_lines(&module_docs(m));
    let layout = shared::PreviewLayout::of_controller(m);
    let reexports = shared::reexports(
        m.n_inputs,
        layout,
        m.rate_max.is_some(),
        m.reference.is_some(),
    );
    let limit = input_limit(m, &tables.input_limit)?;
    let body = match (&m.weighting, &tables.cost) {
        (
            Weighting::Fixed(cost),
            CostTables::Fixed {
                gradient_span,
                fw_columns,
            },
        ) => fixed_qp(m, cost, *gradient_span, fw_columns.as_ref())?,
        (Weighting::Scheduled { .. }, cost @ CostTables::Scheduled { .. }) => {
            scheduled_qp(m, cost)?
        }
        _ => {
            return Err(CodegenError::Invalid(format!(
                "{}: the lowered cost is not this controller's",
                m.module_name()
            )));
        }
    };
    let rate_items = if m.rate_max.is_some() {
        quote! { use super::shared::{limit_rates, prev_within_bounds}; }
    } else {
        TokenStream::new()
    };
    let reference_items = if m.reference.is_some() {
        quote! { use super::shared::{reachable, reference_numbers, tracking_input_from}; }
    } else {
        TokenStream::new()
    };
    Ok(quote! {
        pub mod #name {
            #docs
            use super::{qp, Status};
            use super::shared::{
                bounds, input_finite, input_from, input_within, passive, Solver, N_PREVIEW,
            };
            #rate_items
            #reference_items
            #reexports

            #limit
            #body
        }
    })
}

/// `INPUT_LIMIT`, as `lower::input_limit` proved it for the tables this module emits.
fn input_limit(m: &MpcIr, proof: &Proof) -> Result<TokenStream, CodegenError> {
    let literal = float(proof.value, &format!("{}::INPUT_LIMIT", m.module_name()))?;
    let weights = match &m.weighting {
        Weighting::Fixed(_) => "",
        Weighting::Scheduled { .. } => {
            " at every weight `schedule` can give (`step_with_weights` always checks)"
        }
    };
    let doc = doc_lines(&format!(
        "An input whose every number is within `±INPUT_LIMIT` gives a finite `f` and `b`{weights}: \
         `step` then hands them to the solver unchecked, and checks a larger input's. Proved \
         when this module was generated: each entry of `f` and `b` is a sum of products of \
         these tables' constants and the input, at most `c + g·INPUT_LIMIT` in magnitude \
         (`c` its constant term, `g` the sum of its coefficients' magnitudes along the \
         computation this module runs), which the limit keeps {headroom} times below the largest \
         finite value, room for every rounding of those sums. 0 would mean every step checks.",
        headroom = proof.headroom,
    ));
    Ok(quote! {
        #doc
        pub const INPUT_LIMIT: f64 = #literal;
    })
}

/// The module docs: the IR summary and the run-time behaviour.
fn module_docs(m: &MpcIr) -> String {
    let weights = match &m.weighting {
        Weighting::Fixed(_) => {
            "Fixed weights: `H` and the gradient maps are combined at `NOMINAL_WEIGHTS` at \
             generation time."
        }
        Weighting::Scheduled { fuzzy: Some(_) } => {
            "Scheduled weights: `step` asks the T–S fuzzy layer ([`schedule`], §6) for the \
             weights, then assembles `H(q) = H_CONST + Σ q_k H_BASIS[k]` and `f` at run time \
             (eq. 18–26); `step_with_weights` takes them from the caller."
        }
        Weighting::Scheduled { fuzzy: None } => {
            "Weights given per step: `step` uses `NOMINAL_WEIGHTS`, `step_with_weights` the \
             caller's; `H(q) = H_CONST + Σ q_k H_BASIS[k]` and `f` are assembled at run time."
        }
    };
    let rate = if m.rate_max.is_some() {
        "\n\nRate bounds (`input_rate_max`): the QP holds `|u_i − u_{i−1}| ≤ RATE_MAX` for \
         every move (`u_{−1} = u_prev`, the first move's bounds in `b`), the fallback keeps \
         them, and every returned move is limited to them after the solve: each input is \
         always within `±U_MAX` and within `RATE_MAX` of `u_prev` (`shared::limit_rates`). A \
         `u_prev` outside `±U_MAX` gives `InvalidInput` and the reachable input nearest 0."
    } else {
        ""
    };
    format!(
        "{}\n\n\
         QP (eq. 18–26): `min ½ zᵀHz + fᵀz  s.t.  A z ≤ b`, `z = [u_0 … u_Nc] / INPUT_SCALE` \
         followed by the slacks, `b = B_CONST + BX·x{}`; the sizes, the constraints and \
         `Input`/`Output` are those of [`super::shared`], re-exported here.\n\n\
         {weights}\n\n\
         Each step: NaN or an infinity in the input gives `u = 0` (`InvalidInput`); an \
         infeasible QP or the iteration limit is answered with the optimum under the input \
         bounds alone (flagged `Infeasible` / `IterationLimit`); the input is always clamped \
         to `±U_MAX`. The solver is warm-started from the previous step's working set.{rate}",
        m.summary.trim(),
        if m.preview { " + BW·W" } else { "" },
    )
}

/// Fixed weights: `H`, `F_CONST`, `FX`, `FU` (`FW`) as synth combined them, then the
/// template `runtime/fixed.rs`.
fn fixed_qp(
    m: &MpcIr,
    cost: &FixedCost,
    gradient_span: usize,
    fw_columns: Option<&Matrix>,
) -> Result<TokenStream, CodegenError> {
    let nv = m.n_var;
    let what = |s: &str| format!("{}::{s}", m.module_name());
    let h = matrix(&cost.h, nv, nv, &what("H"))?;
    let Some(factor) = &cost.h_factor else {
        return Err(CodegenError::Invalid(format!(
            "{}: H has no L D Lᵀ factor (it is not positive definite)",
            m.module_name()
        )));
    };
    let h_l = matrix(&factor.l, nv, nv, &what("H_L"))?;
    let h_d_inv = column(&factor.d_inv, nv, &what("H_D_INV"))?;
    let fx = matrix(&cost.fx, nv, m.nx, &what("FX"))?;
    let (fu, fu_type) = if m.n_inputs == 1 {
        (column(&cost.fu, nv, &what("FU"))?, quote! { [f64; N_VAR] })
    } else {
        (
            matrix(&cost.fu, nv, m.n_inputs, &what("FU"))?,
            quote! { [[f64; NU]; N_VAR] },
        )
    };
    let f_const = column(&m.f_const, nv, &what("F_CONST"))?;
    let gradient_span = size(gradient_span);
    let preview = if let Some(fw) = fw_columns {
        let layout = shared::PreviewLayout::of_controller(m);
        let len = layout.len_tokens();
        let fw = matrix(fw, m.np * layout.nd, m.n_moves, &what("FW_COLUMNS"))?;
        quote! {
            /// Preview-to-gradient map `Fw = Σ q_k Fw_k` at the nominal weights, stored by
            /// column: `FW_COLUMNS[c][i]` is `Fw[i][c]`, for the move rows `i < N_MOVES` (its
            /// slack rows are zero).
            pub const FW_COLUMNS: [[f64; N_MOVES]; #len] = #fw;

            /// `f += Fw·W`, over the move rows.
            fn add_preview_to_gradient(f: &mut [f64; N_VAR], input: &Input) {
                qp::add_columns_times(&FW_COLUMNS, &input.preview, f);
            }
        }
    } else {
        quote! {
            /// No road preview: the gradient has no preview term.
            fn add_preview_to_gradient(_f: &mut [f64; N_VAR], _input: &Input) {}
        }
    };
    let logic = template::for_design(
        template::FIXED,
        template::FIXED_INPUTS,
        m.n_inputs,
        m.rate_max.is_some().then_some((template::FIXED_RATE, None)),
    )?;
    let (logic, reference) = if m.reference.is_some() {
        (
            super::tracking::controller_logic(
                logic,
                "gradient",
                quote! { add_reference_to_gradient(&mut f, input); },
            )?,
            super::tracking::fixed_items(m, cost)?,
        )
    } else {
        (logic, TokenStream::new())
    };
    Ok(quote! {
        /// Hessian `H = h_const + Σ q_k H_k` at the nominal weights (eq. 18–26).
        pub const H: [[f64; N_VAR]; N_VAR] = #h;
        /// Unit lower triangle `L` of `H = L D Lᵀ` (computed at generation time).
        pub const H_L: [[f64; N_VAR]; N_VAR] = #h_l;
        /// `D⁻¹` of `H = L D Lᵀ`, entry by entry.
        pub const H_D_INV: [f64; N_VAR] = #h_d_inv;
        /// `H = L D Lᵀ`, factored once, offline: the solver never factors `H` at run time.
        pub const H_FACTOR: qp::Factor<f64, N_VAR> = qp::Factor { l: H_L, d_inv: H_D_INV };
        /// Weight-independent gradient part (slack L1 penalties).
        pub const F_CONST: [f64; N_VAR] = #f_const;
        /// State-to-gradient map `Σ q_k Fx_k` at the nominal weights.
        pub const FX: [[f64; NX]; N_VAR] = #fx;
        /// Previous-input-to-gradient map `Σ q_k Fu_k` at the nominal weights.
        pub const FU: #fu_type = #fu;
        /// Rows `0..GRADIENT_SPAN` hold every nonzero entry of `FX`, `FU` (and `FW`).
        const GRADIENT_SPAN: usize = #gradient_span;
        #preview
        #reference

        #logic
    })
}

/// Scheduled weights: the bases, the fuzzy layer's `schedule`, then the template
/// `runtime/scheduled.rs`.
fn scheduled_qp(m: &MpcIr, cost: &CostTables) -> Result<TokenStream, CodegenError> {
    let CostTables::Scheduled {
        h_spans,
        gradient_spans,
        fw_basis_columns,
        fw_of_weight,
        nominal,
    } = cost
    else {
        return Err(CodegenError::Invalid(format!(
            "{}: the lowered cost is not a scheduled one",
            m.module_name()
        )));
    };
    let nv = m.n_var;
    let what = |s: &str| format!("{}::{s}", m.module_name());
    let h_const = matrix(&m.h_const, nv, nv, &what("H_CONST"))?;
    let f_const = column(&m.f_const, nv, &what("F_CONST"))?;
    let mut h = Vec::new();
    let mut fx = Vec::new();
    let mut fu = Vec::new();
    let mut fu_stack = Vec::new();
    for (k, name) in m.weight_names.iter().enumerate() {
        let (Some(hk), Some(fxk), Some(fuk)) =
            (m.h_basis.get(k), m.fx_basis.get(k), m.fu_basis.get(k))
        else {
            return Err(CodegenError::Invalid(format!(
                "{}: no cost basis for weight `{name}`",
                m.module_name()
            )));
        };
        h.push((hk, what(&format!("H_BASIS[{name}]"))));
        fx.push((fxk, what(&format!("FX_BASIS[{name}]"))));
        if m.n_inputs == 1 {
            fu.push(column(fuk, nv, &what(&format!("FU_BASIS[{name}]")))?);
        }
        fu_stack.push((fuk, what(&format!("FU_BASIS[{name}]"))));
    }
    let h = stacked(&h, nv, nv)?;
    let fu_basis = if m.n_inputs == 1 {
        quote! {
            /// Previous-input-to-gradient bases `Fu_k`, in weight order.
            pub const FU_BASIS: [[f64; N_VAR]; N_WEIGHTS] = [#(#fu),*];
        }
    } else {
        let fu = stacked(&fu_stack, nv, m.n_inputs)?;
        quote! {
            /// Previous-input-to-gradient bases `Fu_k` (N_VAR × NU each), in weight order.
            pub const FU_BASIS: [[[f64; NU]; N_VAR]; N_WEIGHTS] = #fu;
        }
    };
    let fx = stacked(&fx, nv, m.nx)?;
    let n_fw_weights = fw_basis_columns.len();
    let fw_labels: Vec<(&Matrix, String)> = fw_of_weight
        .iter()
        .zip(&m.weight_names)
        .filter_map(|(j, name)| {
            let basis = fw_basis_columns.get((*j)?)?;
            Some((basis, what(&format!("FW_BASIS_COLUMNS[{name}]"))))
        })
        .collect();
    if fw_labels.len() != n_fw_weights {
        return Err(CodegenError::Invalid(format!(
            "{}: FW_OF_WEIGHT does not index every FW_BASIS_COLUMNS entry once",
            m.module_name()
        )));
    }
    let layout = shared::PreviewLayout::of_controller(m);
    let fw_len = layout.len_tokens();
    let fw = stacked(&fw_labels, m.np * layout.nd, m.n_moves)?;
    let names = m.weight_names.join(", ");
    let h_doc = doc_lines(&format!(
        "Hessian bases `H_k` in weight order ({names}): `H(q) = H_CONST + Σ q_k H_k`."
    ));
    let preview = if m.preview {
        let n_fw = size(n_fw_weights);
        let of_weight = fw_of_weight.iter().map(|j| match j {
            Some(j) => {
                let j = size(*j);
                quote! { Some(#j) }
            }
            None => quote! { None },
        });
        let used: Vec<&str> = fw_of_weight
            .iter()
            .zip(&m.weight_names)
            .filter(|(j, _)| j.is_some())
            .map(|(_, name)| name.as_str())
            .collect();
        let fw_doc = doc_lines(&format!(
            "Preview-to-gradient bases `Fw_k` of the weights whose basis is not zero ({}), \
             in weight order (`FW_OF_WEIGHT`), each stored by column: \
             `FW_BASIS_COLUMNS[j][c][i]` is `Fw_k[i][c]`, for the move rows `i < N_MOVES` \
             (the slack rows are zero).",
            used.join(", ")
        ));
        quote! {
            /// Weights with a nonzero preview-to-gradient basis.
            pub const N_FW: usize = #n_fw;
            #fw_doc
            pub const FW_BASIS_COLUMNS: [[[f64; N_MOVES]; #fw_len]; N_FW] = #fw;
            /// The `FW_BASIS_COLUMNS` entry of each weight (`None`: its basis is zero, not
            /// stored).
            pub const FW_OF_WEIGHT: [Option<usize>; N_WEIGHTS] = [#(#of_weight),*];

            /// `g += Fw_k·W` for weight `k`, over the move rows.
            fn add_preview_to_gradient(g: &mut [f64; N_VAR], k: usize, input: &Input) {
                if let Some(basis) = FW_OF_WEIGHT.get(k).copied().flatten().and_then(|j| FW_BASIS_COLUMNS.get(j)) {
                    qp::add_columns_times(basis, &input.preview, g);
                }
            }
        }
    } else {
        quote! {
            /// No road preview: the gradient has no preview term.
            fn add_preview_to_gradient(_g: &mut [f64; N_VAR], _k: usize, _input: &Input) {}
        }
    };
    let start = start(m, nominal.as_deref())?;
    let h_spans = h_spans.iter().map(|spans| sparsity::spans_literal(spans));
    let gradient_spans = gradient_spans.iter().copied().map(size);
    let schedule = fuzzy::layer(m)?;
    let logic = template::for_design(
        template::SCHEDULED,
        template::SCHEDULED_INPUTS,
        m.n_inputs,
        m.rate_max
            .is_some()
            .then_some((template::SCHEDULED_RATE, None)),
    )?;
    let (logic, reference) = if m.reference.is_some() {
        (
            super::tracking::controller_logic(
                logic,
                "gradient_basis",
                quote! { add_reference_to_gradient(&mut g, k, input); },
            )?,
            super::tracking::scheduled_items(m)?,
        )
    } else {
        (logic, TokenStream::new())
    };
    Ok(quote! {
        /// Weight-independent Hessian part (slack quadratic penalties).
        pub const H_CONST: [[f64; N_VAR]; N_VAR] = #h_const;
        #h_doc
        pub const H_BASIS: [[[f64; N_VAR]; N_VAR]; N_WEIGHTS] = #h;
        /// The columns `lo..hi` of the lower triangle of each row of each `H_BASIS[k]`
        /// outside which it is zero.
        const H_SPANS: [[[usize; 2]; N_VAR]; N_WEIGHTS] = [#(#h_spans),*];
        /// One past the last row where a gradient basis of weight `k` (`FX_BASIS`,
        /// `FU_BASIS`, `FW_BASIS`) is nonzero: they are all zero below it.
        const GRADIENT_SPANS: [usize; N_WEIGHTS] = [#(#gradient_spans),*];
        /// Weight-independent gradient part (slack L1 penalties).
        pub const F_CONST: [f64; N_VAR] = #f_const;
        /// State-to-gradient bases `Fx_k`, in weight order.
        pub const FX_BASIS: [[[f64; NX]; N_VAR]; N_WEIGHTS] = #fx;
        #fu_basis
        #preview
        #start
        #reference

        #schedule
        #logic
    })
}

/// Where the step's sums start (`lower::nominal`): `H_START`, `add_start_gradient` and
/// `weight_step` — the nominal weights' cost and each weight's difference from them, or
/// `H_CONST` and every weight as it is.
fn start(m: &MpcIr, nominal: Option<&NominalCost>) -> Result<TokenStream, CodegenError> {
    let Some(n) = nominal else {
        return Ok(quote! {
            /// The step's sums start from zero weights: `H_CONST`, `F_CONST`, and every
            /// weight's bases added ([`weight_step`]).
            const H_START: [[f64; N_VAR]; N_VAR] = H_CONST;
            /// Weight `k` as it is: from the zero start every weight's bases are added.
            fn weight_step(weights: &[f64; N_WEIGHTS], k: usize) -> Option<f64> {
                weights.get(k).copied()
            }
            /// No nominal start: the gradient's sum starts at `F_CONST`.
            fn add_start_gradient(_f: &mut [f64; N_VAR], _input: &Input) {}
        });
    };
    let nv = m.n_var;
    let what = |s: &str| format!("{}::{s}", m.module_name());
    let h = matrix(&n.h, nv, nv, &what("H_NOMINAL"))?;
    let fx = matrix(&n.fx, nv, m.nx, &what("FX_NOMINAL"))?;
    let (fu, fu_type, fu_product) = if m.n_inputs == 1 {
        (
            column(&n.fu, nv, &what("FU_NOMINAL"))?,
            quote! { [f64; N_VAR] },
            quote! {
                for i in 0..NOMINAL_GRADIENT_SPAN.min(N_VAR) {
                    g[i] = FU_NOMINAL[i] * input.u_prev;
                }
            },
        )
    } else {
        (
            matrix(&n.fu, nv, m.n_inputs, &what("FU_NOMINAL"))?,
            quote! { [[f64; NU]; N_VAR] },
            quote! {
                qp::add_leading_rows_times(&FU_NOMINAL, &input.u_prev, &mut g, NOMINAL_GRADIENT_SPAN);
            },
        )
    };
    let (fw_item, fw_product) = match &n.fw_columns {
        Some(columns) => {
            let layout = shared::PreviewLayout::of_controller(m);
            let len = layout.len_tokens();
            let fw = matrix(
                columns,
                m.np * layout.nd,
                m.n_moves,
                &what("FW_NOMINAL_COLUMNS"),
            )?;
            (
                quote! {
                    /// Preview-to-gradient map `Σ q̄_k Fw_k` at `NOMINAL_WEIGHTS`, stored by
                    /// column like `FW_BASIS_COLUMNS`.
                    pub const FW_NOMINAL_COLUMNS: [[f64; N_MOVES]; #len] = #fw;
                },
                quote! {
                    qp::add_columns_times(&FW_NOMINAL_COLUMNS, &input.preview, &mut g);
                },
            )
        }
        None => (TokenStream::new(), TokenStream::new()),
    };
    let span = size(n.gradient_span);
    let unscheduled: Vec<&str> = {
        let scheduled = lower::nominal::scheduled_weights(m);
        m.weight_names
            .iter()
            .enumerate()
            .filter(|(k, _)| !scheduled.contains(k))
            .map(|(_, name)| name.as_str())
            .collect()
    };
    let doc = doc_lines(&format!(
        "The step's sums start from the nominal weights: `H = H_NOMINAL + Σ (q_k − q̄_k) H_k` \
         and the gradient likewise, each weight equal to its nominal value skipped — those \
         `schedule` never moves ({}) always are.",
        unscheduled.join(", ")
    ));
    Ok(quote! {
        #doc
        fn weight_step(weights: &[f64; N_WEIGHTS], k: usize) -> Option<f64> {
            let q = weights.get(k)? - NOMINAL_WEIGHTS.get(k)?;
            if q == 0.0 { None } else { Some(q) }
        }
        /// Hessian at `NOMINAL_WEIGHTS`: `H_CONST + Σ q̄_k H_BASIS[k]`, summed offline.
        pub const H_NOMINAL: [[f64; N_VAR]; N_VAR] = #h;
        /// Where the Hessian's sum starts ([`weight_step`]).
        const H_START: [[f64; N_VAR]; N_VAR] = H_NOMINAL;
        /// State-to-gradient map `Σ q̄_k Fx_k` at `NOMINAL_WEIGHTS`.
        pub const FX_NOMINAL: [[f64; NX]; N_VAR] = #fx;
        /// Previous-input-to-gradient map `Σ q̄_k Fu_k` at `NOMINAL_WEIGHTS`.
        pub const FU_NOMINAL: #fu_type = #fu;
        #fw_item
        /// Rows `0..NOMINAL_GRADIENT_SPAN` hold every nonzero entry of the nominal maps.
        const NOMINAL_GRADIENT_SPAN: usize = #span;

        /// `f += FU_NOMINAL·u(k−1) + FX_NOMINAL·x (+ FW_NOMINAL·W)`, each entry summed in that
        /// order, over the rows `0..NOMINAL_GRADIENT_SPAN`.
        fn add_start_gradient(f: &mut [f64; N_VAR], input: &Input) {
            let mut g = [0.0; N_VAR];
            #fu_product
            qp::add_leading_rows_times(&FX_NOMINAL, &input.x, &mut g, NOMINAL_GRADIENT_SPAN);
            #fw_product
            for i in 0..NOMINAL_GRADIENT_SPAN.min(N_VAR) {
                f[i] += g[i];
            }
        }
    })
}

//! The emitted MPC modules (`mpc`, `tsfo_mpc`): sizes, QP data, the fallback logic of
//! synth/MATH.md ("Generated-controller behaviour").
//!
//! The module named `mpc` has fixed weights: its Hessian and gradient maps are combined at
//! the nominal weights here, at generation time. Every other MPC module keeps the bases and
//! assembles `H(q)`, `f(q, x, u(k−1), W)` at run time from the weights its fuzzy layer (or
//! the caller, `step_with_weights`) chooses.

use proc_macro2::TokenStream;
use quote::quote;

use super::{doc_lines, fuzzy, ident, inner_doc_lines};
use crate::error::CodegenError;
use crate::ir::{Matrix, MpcIr};
use crate::literal::{check_shape, column, float, matrix, size, vector};

/// `pub mod <name> { … }`.
pub fn module(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    check_sizes(m)?;
    let name = ident(&m.name)?;
    let fixed = m.name == "mpc";
    if fixed && m.fuzzy.is_some() {
        return Err(CodegenError::Invalid(
            "the fixed-weight `mpc` module cannot carry a fuzzy scheduler".into(),
        ));
    }
    let docs = inner_doc_lines(&module_docs(m, fixed));
    let consts = size_consts(m)?;
    let constraints = constraint_consts(m)?;
    let io = io_types(m);
    let controller = controller();
    let (data, steps) = if fixed {
        fixed_qp(m)?
    } else {
        scheduled_qp(m)?
    };
    Ok(quote! {
        pub mod #name {
            #docs
            use super::{qp, Status};

            #consts
            #io
            #constraints
            #data
            #controller
            #steps
        }
    })
}

/// The module docs: the IR summary and the run-time behaviour.
fn module_docs(m: &MpcIr, fixed: bool) -> String {
    let weights = if fixed {
        "Fixed weights: `H` and the gradient maps are combined at `NOMINAL_WEIGHTS` at \
         generation time."
    } else if m.fuzzy.is_some() {
        "Scheduled weights: `step` asks the T–S fuzzy layer ([`schedule`], §6) for the \
         weights, then assembles `H(q) = H_CONST + Σ q_k H_BASIS[k]` and `f` at run time \
         (eq. 18–26); `step_with_weights` takes them from the caller."
    } else {
        "Weights given per step: `step` uses `NOMINAL_WEIGHTS`, `step_with_weights` the \
         caller's; `H(q) = H_CONST + Σ q_k H_BASIS[k]` and `f` are assembled at run time."
    };
    format!(
        "{}\n\n\
         QP (eq. 18–26): `min ½ zᵀHz + fᵀz  s.t.  A z ≤ b`, `z = [u_0 … u_Nc] / INPUT_SCALE` \
         followed by the slacks, `b = B_CONST + BX·x{}`.\n\n\
         {weights}\n\n\
         Each step: NaN or an infinity in the input gives `u = 0` (`InvalidInput`); an \
         infeasible QP or the iteration limit is answered with the optimum under the input \
         bounds alone (flagged `Infeasible` / `IterationLimit`); the force is always clamped \
         to `±U_MAX`. The solver is warm-started from the previous step's working set.",
        m.summary.trim(),
        if m.preview { " + BW·W" } else { "" },
    )
}

/// Refuse an IR whose declared sizes disagree with each other.
fn check_sizes(m: &MpcIr) -> Result<(), CodegenError> {
    let bad = |msg: String| Err(CodegenError::Invalid(format!("{}: {msg}", m.name)));
    if m.n_moves == 0 {
        return bad("no moves to optimize".into());
    }
    if m.n_var != m.n_moves + m.n_slack {
        return bad(format!(
            "n_var = {} but n_moves + n_slack = {}",
            m.n_var,
            m.n_moves + m.n_slack
        ));
    }
    let nw = m.weight_names.len();
    if m.nominal_weights.len() != nw
        || m.h_basis.len() != nw
        || m.fx_basis.len() != nw
        || m.fu_basis.len() != nw
        || m.fw_basis.len() != nw
    {
        return bad(format!(
            "{nw} weight names but {} nominal weights and {}/{}/{}/{} bases",
            m.nominal_weights.len(),
            m.h_basis.len(),
            m.fx_basis.len(),
            m.fu_basis.len(),
            m.fw_basis.len()
        ));
    }
    if m.constraints.rows.len() != m.n_con {
        return bad(format!(
            "{} constraint row labels for {} rows",
            m.constraints.rows.len(),
            m.n_con
        ));
    }
    if [m.input_max, m.input_scale]
        .iter()
        .any(|v| v.is_nan() || *v <= 0.0)
    {
        return bad(format!(
            "input bound {:?} and input scale {:?} must be positive",
            m.input_max, m.input_scale
        ));
    }
    if u32::try_from(m.max_iterations).is_err() {
        return bad(format!("max_iterations {} exceeds u32", m.max_iterations));
    }
    Ok(())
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
    let u_max = float(m.input_max, &format!("{}::U_MAX", m.name))?;
    let input_scale = float(m.input_scale, &format!("{}::INPUT_SCALE", m.name))?;
    let names = &m.weight_names;
    let nominal = vector(&m.nominal_weights, &format!("{}::NOMINAL_WEIGHTS", m.name))?;
    let fallback = fallback_rows(m);
    let n_input_rows = (0..m.n_con)
        .filter(|&i| m.constraints.rows[i].name == "input")
        .count();
    if n_input_rows == 0 {
        return Err(CodegenError::Invalid(format!(
            "{}: no constraint row is labelled `input`",
            m.name
        )));
    }
    let n_fallback = size(fallback.len());
    let fallback = fallback.into_iter().map(size);
    Ok(quote! {
        /// Number of states.
        pub const NX: usize = #nx;
        /// Prediction horizon Np (length of the road preview).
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
        /// Actuator bound, N: every returned force satisfies `|u| ≤ U_MAX`.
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

/// Indices of the rows the fallback QP keeps: the input bounds and `s ≥ 0`.
fn fallback_rows(m: &MpcIr) -> Vec<usize> {
    (0..m.n_con)
        .filter(|&i| {
            let row = &m.constraints.rows[i];
            row.name == "input" || row.side == 0
        })
        .collect()
}

/// The rows of `a` (row-major, `cols` wide) listed in `rows`, each divided by its largest
/// absolute entry, and the reciprocals of those entries (0 for a zero row) — the
/// normalization `qp::solve` would do at every solve.
fn normalized_rows(a: &Matrix, cols: usize, rows: &[usize]) -> (Vec<f64>, Vec<f64>) {
    let mut a_hat = Vec::with_capacity(rows.len() * cols);
    let mut inv = Vec::with_capacity(rows.len());
    for &i in rows {
        let row = &a.data[i * cols..(i + 1) * cols];
        let nrm = row.iter().fold(0.0f64, |n, e| n.max(e.abs()));
        if nrm > 0.0 {
            a_hat.extend(row.iter().map(|e| e / nrm));
            inv.push(1.0 / nrm);
        } else {
            a_hat.extend(row.iter().map(|_| 0.0));
            inv.push(0.0);
        }
    }
    (a_hat, inv)
}

/// `A`, its normalized rows `A_HAT`, `ROW_SCALE` (and the fallback's), `B_CONST`, `BX` (and
/// `BW` with preview), plus `bounds(input)`.
fn constraint_consts(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let c = &m.constraints;
    let what = |s: &str| format!("{}::{s}", m.name);
    let a = matrix(&c.a, m.n_con, m.n_var, &what("A"))?;
    let normalized = |rows: &[usize], name: &str| {
        let (a_hat, inv) = normalized_rows(&c.a, m.n_var, rows);
        let a_hat = Matrix {
            name: name.to_string(),
            doc: String::new(),
            rows: rows.len(),
            cols: m.n_var,
            data: a_hat,
        };
        let a_hat = matrix(&a_hat, rows.len(), m.n_var, &what(name))?;
        let inv = vector(&inv, &what(&format!("{name} row scale")))?;
        Ok::<_, CodegenError>((a_hat, inv))
    };
    let all: Vec<usize> = (0..m.n_con).collect();
    let (a_hat, row_scale) = normalized(&all, "A_HAT")?;
    let (fallback_a_hat, fallback_scale) = normalized(&fallback_rows(m), "FALLBACK_A_HAT")?;
    let b_const = column(&c.b_const, m.n_con, &what("B_CONST"))?;
    let bx = matrix(&c.bx, m.n_con, m.nx, &what("BX"))?;
    let a_doc = doc_lines(&or_default(
        &c.a,
        "Constraint matrix (rows normalized by their bounds).",
    ));
    let b_doc = doc_lines(&or_default(&c.b_const, "Constant part of the bounds."));
    let bx_doc = doc_lines(&or_default(&c.bx, "State-to-bound map (free response)."));
    let (bw, bw_loop) = if m.preview {
        let bw = matrix(&c.bw, m.n_con, m.np, &what("BW"))?;
        let bw_doc = doc_lines(&or_default(&c.bw, "Preview-to-bound map."));
        (
            quote! {
                #bw_doc
                pub const BW: [[f64; NP]; N_CON] = #bw;
            },
            quote! {
                for j in 0..NP {
                    b[i] += BW[i][j] * input.preview[j];
                }
            },
        )
    } else {
        (TokenStream::new(), TokenStream::new())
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
        #bw

        /// `b = B_CONST + BX·x (+ BW·W)`.
        fn bounds(input: &Input) -> [f64; N_CON] {
            let mut b = B_CONST;
            for i in 0..N_CON {
                for j in 0..NX {
                    b[i] += BX[i][j] * input.x[j];
                }
                #bw_loop
            }
            b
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

/// `Input`, `Output`, `QpData`.
fn io_types(m: &MpcIr) -> TokenStream {
    let preview = if m.preview {
        quote! {
            /// Road velocity preview `w(k) … w(k+Np−1)`, m/s.
            pub preview: [f64; NP],
        }
    } else {
        TokenStream::new()
    };
    let preview_check = if m.preview {
        quote! { && super::all_finite(&input.preview) }
    } else {
        TokenStream::new()
    };
    quote! {
        /// What the controller measures at a sampling instant.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Input {
            /// Measured state.
            pub x: [f64; NX],
            /// Force applied over the last sample, `u(k−1)`, N.
            pub u_prev: f64,
            #preview
        }

        /// What one step returns.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Output {
            /// Force to apply now, N; always `|u| ≤ U_MAX`.
            pub u: f64,
            /// The whole move sequence `u(k) … u(k+Nc)`, N (clamped like `u`).
            pub moves: [f64; N_MOVES],
            /// Soft-constraint violations, relative to their bounds.
            pub slack: [f64; N_SLACK],
            /// Why the step returned this.
            pub status: Status,
            /// Dual active-set iterations (both solves when the fallback ran).
            pub iterations: u32,
            /// The weights the step used.
            pub weights: [f64; N_WEIGHTS],
        }

        /// `(H, f, A, b)` of `min ½ zᵀHz + fᵀz  s.t.  A z ≤ b`.
        pub type QpData = (
            [[f64; N_VAR]; N_VAR],
            [f64; N_VAR],
            [[f64; N_VAR]; N_CON],
            [f64; N_CON],
        );

        /// `(H, f, b)`: the parts of [`QpData`] that change from step to step.
        type QpParts = ([[f64; N_VAR]; N_VAR], [f64; N_VAR], [f64; N_CON]);

        /// Whether every number of the input is finite.
        fn input_finite(input: &Input) -> bool {
            super::all_finite(&input.x) && input.u_prev.is_finite() #preview_check
        }

        /// The output for a solved QP: moves clamped, slacks read, soft violations flagged.
        fn finish(
            z: &[f64; N_VAR],
            status: Status,
            iterations: u32,
            weights: &[f64; N_WEIGHTS],
        ) -> Output {
            let mut moves = [0.0; N_MOVES];
            for i in 0..N_MOVES {
                moves[i] = super::clamp_force(INPUT_SCALE * z[i], U_MAX);
            }
            let mut slack = [0.0; N_SLACK];
            let mut softened = false;
            for c in 0..N_SLACK {
                slack[c] = z[N_MOVES + c];
                softened |= slack[c] > SLACK_TOL;
            }
            let status = if status == Status::Optimal && softened {
                Status::SoftConstraintsActive
            } else {
                status
            };
            Output {
                u: moves[0],
                moves,
                slack,
                status,
                iterations,
                weights: *weights,
            }
        }

        /// The passive output `u = 0`.
        fn passive(status: Status, iterations: u32, weights: &[f64; N_WEIGHTS]) -> Output {
            Output {
                u: 0.0,
                moves: [0.0; N_MOVES],
                slack: [0.0; N_SLACK],
                status,
                iterations,
                weights: *weights,
            }
        }
    }
}

/// `Controller`: the solver workspaces and the solve-then-fall-back logic.
fn controller() -> TokenStream {
    quote! {
        /// The controller: solver workspaces, warm-started step to step.
        #[derive(Clone, Debug)]
        pub struct Controller {
            ws: qp::Workspace<N_VAR, N_CON>,
            fallback_ws: qp::Workspace<N_VAR, N_FALLBACK>,
        }

        impl Default for Controller {
            fn default() -> Self {
                Self::new()
            }
        }

        impl Controller {
            /// A controller with cold solver workspaces.
            pub const fn new() -> Self {
                Self {
                    ws: qp::Workspace::new(),
                    fallback_ws: qp::Workspace::new(),
                }
            }

            /// Forget the warm-start working sets.
            pub fn reset(&mut self) {
                self.ws.clear();
                self.fallback_ws.clear();
            }

            /// Solve the QP (its `A` is the constant `A`, given to the solver normalized as
            /// `A_HAT`, `ROW_SCALE`); when it is infeasible or out of iterations, solve it again
            /// with the fallback rows only (input bounds, `s ≥ 0`) and flag the answer.
            fn solve(&mut self, parts: &QpParts, weights: &[f64; N_WEIGHTS]) -> Output {
                let (h, f, b) = parts;
                let main = qp::solve_normalized(
                    h,
                    f,
                    &A_HAT,
                    &ROW_SCALE,
                    b,
                    MAX_ITERATIONS,
                    &mut self.ws,
                );
                let flag = match main.status {
                    qp::QpStatus::Optimal => {
                        return finish(&main.z, Status::Optimal, main.iterations, weights);
                    }
                    qp::QpStatus::Infeasible => Status::Infeasible,
                    qp::QpStatus::IterationLimit => Status::IterationLimit,
                    qp::QpStatus::NotConvex | qp::QpStatus::NonFinite => {
                        self.reset();
                        return passive(Status::InvalidInput, main.iterations, weights);
                    }
                };
                self.ws.clear();
                let mut fb = [0.0; N_FALLBACK];
                for r in 0..N_FALLBACK {
                    if let Some(x) = b.get(FALLBACK_ROWS[r]) {
                        fb[r] = *x;
                    }
                }
                let backup = qp::solve_normalized(
                    h,
                    f,
                    &FALLBACK_A_HAT,
                    &FALLBACK_ROW_SCALE,
                    &fb,
                    MAX_ITERATIONS,
                    &mut self.fallback_ws,
                );
                let iterations = main.iterations.saturating_add(backup.iterations);
                if backup.status == qp::QpStatus::Optimal {
                    finish(&backup.z, flag, iterations, weights)
                } else {
                    self.fallback_ws.clear();
                    passive(flag, iterations, weights)
                }
            }
        }
    }
}

/// Dense accumulation `out += q · m` over row-major data.
fn add_scaled(out: &mut [f64], q: f64, m: &Matrix) {
    for (o, v) in out.iter_mut().zip(&m.data) {
        *o += q * v;
    }
}

/// Fixed weights: `H`, `F_CONST`, `FX`, `FU` (`FW`) combined at the nominal weights and
/// `qp_data(input)`; then `step`.
fn fixed_qp(m: &MpcIr) -> Result<(TokenStream, TokenStream), CodegenError> {
    let nv = m.n_var;
    let what = |s: &str| format!("{}::{s}", m.name);
    check_shape(&m.h_const, nv, nv, &what("H_CONST"))?;
    check_shape(&m.f_const, nv, 1, &what("F_CONST"))?;
    let mut h = m.h_const.data.clone();
    let mut fx = vec![0.0; nv * m.nx];
    let mut fu = vec![0.0; nv];
    let mut fw = vec![0.0; nv * m.np];
    for (k, &q) in m.nominal_weights.iter().enumerate() {
        let name = &m.weight_names[k];
        check_shape(&m.h_basis[k], nv, nv, &what(&format!("H_BASIS[{name}]")))?;
        check_shape(
            &m.fx_basis[k],
            nv,
            m.nx,
            &what(&format!("FX_BASIS[{name}]")),
        )?;
        check_shape(&m.fu_basis[k], nv, 1, &what(&format!("FU_BASIS[{name}]")))?;
        add_scaled(&mut h, q, &m.h_basis[k]);
        add_scaled(&mut fx, q, &m.fx_basis[k]);
        add_scaled(&mut fu, q, &m.fu_basis[k]);
        if m.preview {
            check_shape(
                &m.fw_basis[k],
                nv,
                m.np,
                &what(&format!("FW_BASIS[{name}]")),
            )?;
            add_scaled(&mut fw, q, &m.fw_basis[k]);
        }
    }
    let dense = |data: Vec<f64>, rows, cols, name: &str| {
        matrix(
            &Matrix {
                name: name.to_string(),
                doc: String::new(),
                rows,
                cols,
                data,
            },
            rows,
            cols,
            &what(name),
        )
    };
    let h = dense(h, nv, nv, "H")?;
    let fx = dense(fx, nv, m.nx, "FX")?;
    let fu = vector(&fu, &what("FU"))?;
    let f_const = column(&m.f_const, nv, &what("F_CONST"))?;
    let (fw, fw_term) = if m.preview {
        let fw = dense(fw, nv, m.np, "FW")?;
        (
            quote! {
                /// Preview-to-gradient map `Σ q_k Fw_k` at the nominal weights.
                pub const FW: [[f64; NP]; N_VAR] = #fw;
            },
            quote! {
                for j in 0..NP {
                    f[i] += FW[i][j] * input.preview[j];
                }
            },
        )
    } else {
        (TokenStream::new(), TokenStream::new())
    };
    let data = quote! {
        /// Hessian `H = h_const + Σ q_k H_k` at the nominal weights (eq. 18–26).
        pub const H: [[f64; N_VAR]; N_VAR] = #h;
        /// Weight-independent gradient part (slack L1 penalties).
        pub const F_CONST: [f64; N_VAR] = #f_const;
        /// State-to-gradient map `Σ q_k Fx_k` at the nominal weights.
        pub const FX: [[f64; NX]; N_VAR] = #fx;
        /// Previous-input-to-gradient map `Σ q_k Fu_k` at the nominal weights.
        pub const FU: [f64; N_VAR] = #fu;
        #fw

        /// The QP of this step: `(H, f, A, b)` with
        /// `f = F_CONST + FX·x + FU·u(k−1) (+ FW·W)`, `b = B_CONST + BX·x (+ BW·W)`.
        pub fn qp_data(input: &Input) -> QpData {
            let (h, f, b) = qp_parts(input);
            (h, f, A, b)
        }

        /// [`qp_data`] without the constant `A`.
        fn qp_parts(input: &Input) -> QpParts {
            let mut f = F_CONST;
            for i in 0..N_VAR {
                f[i] += FU[i] * input.u_prev;
                for j in 0..NX {
                    f[i] += FX[i][j] * input.x[j];
                }
                #fw_term
            }
            (H, f, bounds(input))
        }
    };
    let steps = quote! {
        impl Controller {
            /// One sampling instant: solve the QP at the nominal weights, return the first
            /// move (see the module docs for the failure behaviour).
            pub fn step(&mut self, input: &Input) -> Output {
                if !input_finite(input) {
                    return passive(Status::InvalidInput, 0, &NOMINAL_WEIGHTS);
                }
                self.solve(&qp_parts(input), &NOMINAL_WEIGHTS)
            }
        }
    };
    Ok((data, steps))
}

/// Scheduled weights: the bases, `qp_data(input, weights)` and the fuzzy layer's
/// `schedule`; then `step_with_weights`, `step`.
fn scheduled_qp(m: &MpcIr) -> Result<(TokenStream, TokenStream), CodegenError> {
    let nv = m.n_var;
    let what = |s: &str| format!("{}::{s}", m.name);
    let h_const = matrix(&m.h_const, nv, nv, &what("H_CONST"))?;
    let f_const = column(&m.f_const, nv, &what("F_CONST"))?;
    let mut h = Vec::new();
    let mut fx = Vec::new();
    let mut fu = Vec::new();
    let mut fw = Vec::new();
    for (k, name) in m.weight_names.iter().enumerate() {
        h.push(matrix(
            &m.h_basis[k],
            nv,
            nv,
            &what(&format!("H_BASIS[{name}]")),
        )?);
        fx.push(matrix(
            &m.fx_basis[k],
            nv,
            m.nx,
            &what(&format!("FX_BASIS[{name}]")),
        )?);
        fu.push(column(
            &m.fu_basis[k],
            nv,
            &what(&format!("FU_BASIS[{name}]")),
        )?);
        if m.preview {
            fw.push(matrix(
                &m.fw_basis[k],
                nv,
                m.np,
                &what(&format!("FW_BASIS[{name}]")),
            )?);
        }
    }
    let names = m.weight_names.join(", ");
    let h_doc = doc_lines(&format!(
        "Hessian bases `H_k` in weight order ({names}): `H(q) = H_CONST + Σ q_k H_k`."
    ));
    let (fw, fw_term) = if m.preview {
        (
            quote! {
                /// Preview-to-gradient bases `Fw_k`, in weight order.
                pub const FW_BASIS: [[[f64; NP]; N_VAR]; N_WEIGHTS] = [#(#fw),*];
            },
            quote! {
                for j in 0..NP {
                    g += FW_BASIS[k][i][j] * input.preview[j];
                }
            },
        )
    } else {
        (TokenStream::new(), TokenStream::new())
    };
    let schedule = fuzzy::layer(m)?;
    let data = quote! {
        /// Weight-independent Hessian part (slack quadratic penalties).
        pub const H_CONST: [[f64; N_VAR]; N_VAR] = #h_const;
        #h_doc
        pub const H_BASIS: [[[f64; N_VAR]; N_VAR]; N_WEIGHTS] = [#(#h),*];
        /// Weight-independent gradient part (slack L1 penalties).
        pub const F_CONST: [f64; N_VAR] = #f_const;
        /// State-to-gradient bases `Fx_k`, in weight order.
        pub const FX_BASIS: [[[f64; NX]; N_VAR]; N_WEIGHTS] = [#(#fx),*];
        /// Previous-input-to-gradient bases `Fu_k`, in weight order.
        pub const FU_BASIS: [[f64; N_VAR]; N_WEIGHTS] = [#(#fu),*];
        #fw

        /// The QP of this step at weights `q`: `H = H_CONST + Σ q_k H_BASIS[k]`,
        /// `f = F_CONST + Σ q_k (FX_BASIS[k]·x + FU_BASIS[k]·u(k−1) (+ FW_BASIS[k]·W))`,
        /// `b = B_CONST + BX·x (+ BW·W)`.
        pub fn qp_data(input: &Input, weights: &[f64; N_WEIGHTS]) -> QpData {
            let (h, f, b) = qp_parts(input, weights);
            (h, f, A, b)
        }

        /// [`qp_data`] without the constant `A`.
        fn qp_parts(input: &Input, weights: &[f64; N_WEIGHTS]) -> QpParts {
            let mut h = H_CONST;
            let mut f = F_CONST;
            for k in 0..N_WEIGHTS {
                let q = weights[k];
                for i in 0..N_VAR {
                    for j in 0..N_VAR {
                        h[i][j] += q * H_BASIS[k][i][j];
                    }
                    let mut g = FU_BASIS[k][i] * input.u_prev;
                    for j in 0..NX {
                        g += FX_BASIS[k][i][j] * input.x[j];
                    }
                    #fw_term
                    f[i] += q * g;
                }
            }
            (h, f, bounds(input))
        }

        #schedule
    };
    let steps = quote! {
        impl Controller {
            /// One sampling instant with the weights of [`schedule`].
            pub fn step(&mut self, input: &Input) -> Output {
                let weights = schedule(input);
                self.step_with_weights(input, &weights)
            }

            /// One sampling instant with the caller's weights (NaN or an infinity among
            /// them, or weights that make `H` indefinite, give `InvalidInput`, `u = 0`).
            pub fn step_with_weights(&mut self, input: &Input, weights: &[f64; N_WEIGHTS]) -> Output {
                if !input_finite(input) || !super::all_finite(weights) {
                    return passive(Status::InvalidInput, 0, weights);
                }
                self.solve(&qp_parts(input, weights), weights)
            }
        }
    };
    Ok((data, steps))
}

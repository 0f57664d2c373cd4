//! The controller IR and its lowering: the stage between synthesis and printing.
//!
//! `synth` computes the design and writes it as an [`ir::Ir`]; [`lower`] turns it into every
//! table the emitted module holds beyond the IR's own matrices — the order the solver reads
//! them in, the spans of their structural zeros, the pairs of constraint rows and their norms,
//! the free-response tables, the `INPUT_LIMIT` proof — as plain data ([`Lowered`]), checking
//! the IR on the way (sizes, the factor of `H`, the free-response map against the model, the
//! rows the solver trusts). `codegen` then only prints the IR and the lowered tables;
//! `synth ir` shows both, and `synth`'s footprint counts the tables from here
//! ([`step_tables`]).
//!
//! ```text
//! spec ──synth──▶ Ir ──lower──▶ Lowered ──codegen──▶ module source
//! ```

mod checks;
mod error;
pub mod free_response;
pub mod input_limit;
pub mod ir;
pub mod nominal;
pub mod pairing;
pub mod slack_screen;
pub mod sparsity;
mod tables;

pub use checks::shape as check_shape;
pub use error::LowerError;
pub use tables::{
    ControllerTables, CostTables, FreeResponseTables, Lowered, PairedRows, RowForm, SharedTables,
    named,
};

use free_response::{FreeResponse, Sizes};
use input_limit::Proof;
use ir::{ControllerKind, DiscreteModel, Ir, Matrix, MpcIr, Weighting};
use nominal::NominalCost;

/// Every table of the module `ir` describes, after checking the IR (the first problem is
/// the error, its item named). The same IR always gives the same tables.
pub fn lower(ir: &Ir) -> Result<Lowered, LowerError> {
    if let Some(lqr) = &ir.lqr {
        checks::lqr(lqr, &ir.model)?;
    }
    checks::same_layout(&ir.mpc)?;
    let shared = match ir.mpc.first() {
        Some(layout) => {
            checks::rows(layout, ir.precision)?;
            Some(shared(layout, &ir.model)?)
        }
        None => None,
    };
    let mut kinds: Vec<ControllerKind> = Vec::new();
    let mut controllers = Vec::new();
    for m in &ir.mpc {
        if kinds.contains(&m.kind) {
            return Err(LowerError::Invalid(format!(
                "two generated modules are named `{}`",
                m.module_name()
            )));
        }
        kinds.push(m.kind);
        controllers.push(controller(m, &ir.model, ir.precision)?);
    }
    Ok(Lowered {
        shared,
        controllers,
    })
}

/// Refuse `lowered` unless it is what [`lower`] gives for `ir` — tables of other sizes,
/// spans that miss a nonzero, pairs that do not rebuild `A_HAT`, an `INPUT_LIMIT` its proof
/// does not give — naming the first item that differs.
pub fn check(ir: &Ir, lowered: &Lowered) -> Result<(), LowerError> {
    for c in &lowered.controllers {
        c.input_limit.holds().map_err(|why| {
            LowerError::Invalid(format!("{}::INPUT_LIMIT: {why}", c.kind.module_name()))
        })?;
    }
    let fresh = lower(ir)?;
    match difference(&fresh, lowered) {
        None => Ok(()),
        Some(item) => Err(LowerError::Invalid(format!(
            "{item}: the lowered table disagrees with the IR `{}` (lower the IR again)",
            ir.name
        ))),
    }
}

/// The first item where `b` differs from `a`, by the name the module gives it.
fn difference(a: &Lowered, b: &Lowered) -> Option<String> {
    let named = |what: &str, same: bool| (!same).then(|| what.to_string());
    match (&a.shared, &b.shared) {
        (None, None) => {}
        (Some(x), Some(y)) => {
            let rows = match (&x.rows, &y.rows) {
                (RowForm::Paired(p), RowForm::Paired(q)) => {
                    named("shared::PAIR_MOVES", p.pair_moves == q.pair_moves)
                        .or_else(|| named("shared::SLACK_PART", p.slack_part == q.slack_part))
                        .or_else(|| named("shared::ZERO_ROWS", p.zero_rows == q.zero_rows))
                        .or_else(|| {
                            named("shared::PAIR_BLOCK_NORMS", p.block_norms == q.block_norms)
                        })
                }
                (RowForm::Dense, RowForm::Dense) => None,
                _ => Some("shared::ROWS".to_string()),
            };
            let (f, g) = (&x.free_response, &y.free_response);
            let response = named("shared::FREE_RESPONSE_BY_TABLE", f.form == g.form)
                .or_else(|| named("shared::RESPONSE_X", f.response_x == g.response_x))
                .or_else(|| named("shared::RESPONSE_W", f.response_w == g.response_w));
            let rate = named(
                "shared::RATE_FIRST_ROW",
                x.rate_first_row == y.rate_first_row,
            );
            if let Some(item) = rows.or(response).or(rate) {
                return Some(item);
            }
        }
        _ => return Some("shared".into()),
    }
    if a.controllers.len() != b.controllers.len() {
        return Some("the controller modules".into());
    }
    for (x, y) in a.controllers.iter().zip(&b.controllers) {
        let module = x.kind.module_name();
        let item = |name: &str| format!("{module}::{name}");
        if x.kind != y.kind {
            return Some(item("kind"));
        }
        if x.input_limit != y.input_limit {
            return Some(item("INPUT_LIMIT"));
        }
        let cost = match (&x.cost, &y.cost) {
            (
                CostTables::Fixed {
                    gradient_span: s,
                    fw_columns: w,
                },
                CostTables::Fixed {
                    gradient_span: t,
                    fw_columns: v,
                },
            ) => {
                named(&item("GRADIENT_SPAN"), s == t).or_else(|| named(&item("FW_COLUMNS"), w == v))
            }
            (
                CostTables::Scheduled {
                    h_spans: h,
                    gradient_spans: s,
                    fw_basis_columns: w,
                    fw_of_weight: o,
                    nominal: n,
                },
                CostTables::Scheduled {
                    h_spans: i,
                    gradient_spans: t,
                    fw_basis_columns: v,
                    fw_of_weight: p,
                    nominal: r,
                },
            ) => named(&item("H_SPANS"), h == i)
                .or_else(|| named(&item("GRADIENT_SPANS"), s == t))
                .or_else(|| named(&item("FW_BASIS_COLUMNS"), w == v))
                .or_else(|| named(&item("FW_OF_WEIGHT"), o == p))
                .or_else(|| named(&item("H_NOMINAL"), n == r)),
            _ => Some(item("cost")),
        };
        if cost.is_some() {
            return cost;
        }
    }
    None
}

/// The tables of `shared`, for the layout every controller of the file shares.
fn shared(m: &MpcIr, model: &DiscreteModel) -> Result<SharedTables, LowerError> {
    checks::free_response(m, model)?;
    let rate_first_row = checks::rates(m)?;
    Ok(SharedTables {
        rows: pairing::row_form(m),
        free_response: free_response_tables(m, model),
        rate_first_row,
    })
}

/// The free response in the form [`FreeResponse::of`] chooses: from tables,
/// `RESPONSE_X[c·NP + j] = −BX[upper row of c at step j + 1]` and, with preview,
/// `RESPONSE_W[c][m·ND + q] = −BW[upper row of c at step m + 1][q]` — the IR's own `BX`,
/// `BW`, which [`checks::free_response`] has matched to the model's propagation (whose `BW`
/// is block Toeplitz: row `j`, the columns of sample `i ≤ j` hold `C_c Ã^{j−i} F̃`, plus the
/// feedthrough `BOUND_E` at `i = j + 1`); by the recursion, no tables.
fn free_response_tables(m: &MpcIr, model: &DiscreteModel) -> FreeResponseTables {
    let c = &m.constraints;
    let sizes = Sizes::of(m, model);
    let (nx, np, nb) = (m.nx, m.np, c.bound_first_rows.len());
    let nd = if m.preview { sizes.nd as usize } else { 1 };
    let form = FreeResponse::of(sizes);
    let by_table = form == FreeResponse::Table;
    let n_rows = if by_table { nb * np } else { 0 };
    let n_w = if by_table && m.preview { nb } else { 0 };
    let mut rx = Vec::with_capacity(n_rows * nx);
    let mut rw = Vec::with_capacity(n_w * np * nd);
    if by_table {
        for &first in &c.bound_first_rows {
            for j in 0..np {
                let upper = first + 2 * j;
                rx.extend(c.bx.row(upper).iter().map(|v| -v));
                if m.preview {
                    rw.extend((0..nd).map(|q| -c.bw.get(upper, q)));
                }
            }
        }
    }
    FreeResponseTables {
        form,
        response_x: named("RESPONSE_X", n_rows, nx, rx),
        response_w: named("RESPONSE_W", n_w, np * nd, rw),
    }
}

/// The tables of one controller module.
fn controller(
    m: &MpcIr,
    model: &DiscreteModel,
    precision: ir::Precision,
) -> Result<ControllerTables, LowerError> {
    checks::sizes(m)?;
    checks::reference(m)?;
    let input_limit = Proof::of(m, model, precision);
    let cost = match &m.weighting {
        Weighting::Fixed(cost) => {
            checks::factor(m, cost)?;
            let fw_columns = if m.preview {
                Some(by_column(
                    m,
                    model,
                    &cost.fw,
                    &format!("{}::FW_COLUMNS", m.module_name()),
                )?)
            } else {
                None
            };
            CostTables::Fixed {
                gradient_span: gradient_span(m, &cost.fx, &cost.fu, &cost.fw, cost.fr.as_ref()),
                fw_columns,
            }
        }
        Weighting::Scheduled { .. } => scheduled(m, model, precision)?,
    };
    Ok(ControllerTables {
        kind: m.kind,
        input_limit,
        cost,
    })
}

/// The spans and preview columns of a scheduled controller's cost bases.
fn scheduled(
    m: &MpcIr,
    model: &DiscreteModel,
    precision: ir::Precision,
) -> Result<CostTables, LowerError> {
    let mut fw_basis_columns = Vec::new();
    let mut fw_of_weight = Vec::new();
    for (k, name) in m.weight_names.iter().enumerate() {
        let (Some(_), Some(_), Some(fwk)) =
            (m.h_basis.get(k), m.fx_basis.get(k), m.fw_basis.get(k))
        else {
            return Err(LowerError::Invalid(format!(
                "{}: no cost basis for weight `{name}`",
                m.module_name()
            )));
        };
        if m.preview {
            let label = format!("{}::FW_BASIS_COLUMNS[{name}]", m.module_name());
            checks::shape(fwk, m.n_var, preview_width(m, model), &label)?;
            if fwk.data.iter().any(|&v| v != 0.0) {
                fw_of_weight.push(Some(fw_basis_columns.len()));
                fw_basis_columns.push(by_column(m, model, fwk, &label)?);
            } else {
                fw_of_weight.push(None);
            }
        }
    }
    checks::fuzzy(m, precision)?;
    let h_spans = m
        .h_basis
        .iter()
        .map(|basis| sparsity::row_spans(basis, true))
        .collect();
    let fr = |k: usize| m.reference.as_ref().and_then(|r| r.fr_basis.get(k));
    let gradient_spans = (0..m.weight_names.len())
        .map(|k| gradient_span(m, &m.fx_basis[k], &m.fu_basis[k], &m.fw_basis[k], fr(k)))
        .collect();
    let nominal = if nominal::starts_from_nominal(m) {
        Some(Box::new(nominal_cost(m, model)?))
    } else {
        None
    };
    Ok(CostTables::Scheduled {
        h_spans,
        gradient_spans,
        fw_basis_columns,
        fw_of_weight,
        nominal,
    })
}

/// The cost of a scheduled controller at its nominal weights ([`nominal`]), each map summed
/// over the bases in weight order.
fn nominal_cost(m: &MpcIr, model: &DiscreteModel) -> Result<NominalCost, LowerError> {
    let (nv, q) = (m.n_var, &m.nominal_weights);
    let sizes = || {
        LowerError::Invalid(format!(
            "{}: the cost bases do not have the sizes of the layout",
            m.module_name()
        ))
    };
    let sum = |start, bases: &[Matrix], name, cols| {
        nominal::weighted_sum(start, bases, q, name, nv, cols).ok_or_else(sizes)
    };
    let h = sum(Some(&m.h_const), &m.h_basis, "H_NOMINAL", nv)?;
    let fx = sum(None, &m.fx_basis, "FX_NOMINAL", m.nx)?;
    let fu = sum(None, &m.fu_basis, "FU_NOMINAL", m.n_inputs)?;
    let (fw, fw_columns) = if m.preview {
        let fw = sum(None, &m.fw_basis, "FW_NOMINAL", preview_width(m, model))?;
        let label = format!("{}::FW_NOMINAL_COLUMNS", m.module_name());
        let columns = by_column(m, model, &fw, &label)?;
        (fw, Some(columns))
    } else {
        (named("FW_NOMINAL", nv, 0, Vec::new()), None)
    };
    Ok(NominalCost {
        // a controller that follows references never starts from the nominal weights
        gradient_span: gradient_span(m, &fx, &fu, &fw, None),
        h,
        fx,
        fu,
        fw,
        fw_columns,
    })
}

/// The preview's length: `NP` samples of each of the model's `ND` disturbances.
pub fn preview_width(m: &MpcIr, model: &DiscreteModel) -> usize {
    m.np * model.disturbances.len().max(1)
}

/// The move rows of a preview-to-gradient map `fw` (`N_VAR × NP·ND`), by column (`NP·ND ×
/// N_MOVES`: row `c` is column `c` of `fw`), the order the gradient's product reads them
/// (`qp::add_columns_times`); refused unless its slack rows are zero (they are: the slacks
/// do not enter the prediction).
fn by_column(
    m: &MpcIr,
    model: &DiscreteModel,
    fw: &Matrix,
    what: &str,
) -> Result<Matrix, LowerError> {
    let width = preview_width(m, model);
    checks::shape(fw, m.n_var, width, what)?;
    if let Some(i) = (m.n_moves..m.n_var).find(|&i| fw.row(i).iter().any(|&v| v != 0.0)) {
        return Err(LowerError::Invalid(format!(
            "{what}: slack row {i} of the preview-to-gradient map is not zero"
        )));
    }
    let mut data = Vec::with_capacity(width * m.n_moves);
    for c in 0..width {
        data.extend((0..m.n_moves).map(|i| fw.get(i, c)));
    }
    Ok(Matrix {
        name: what.rsplit("::").next().unwrap_or(what).to_string(),
        doc: fw.doc.clone(),
        rows: width,
        cols: m.n_moves,
        data,
    })
}

/// One past the last row where the gradient maps `fx`, `fu` (and `fw`, with preview; `fr`,
/// with a reference) have a nonzero entry (0 when they are all zero): the slack rows below it
/// are skipped at run time.
fn gradient_span(m: &MpcIr, fx: &Matrix, fu: &Matrix, fw: &Matrix, fr: Option<&Matrix>) -> usize {
    let nonzero = |row: &[f64]| row.iter().any(|&x| x != 0.0);
    let rows = fx.rows.min(fu.rows).min(m.n_var);
    (0..rows)
        .rposition(|i| {
            nonzero(fx.row(i))
                || nonzero(fu.row(i))
                || (m.preview && i < fw.rows && nonzero(fw.row(i)))
                || fr.is_some_and(|fr| i < fr.rows && nonzero(fr.row(i)))
        })
        .map_or(0, |i| i + 1)
}

/// The size of one table a controller's `step` reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TableSize {
    /// Its name in the module (`shared::PAIR_MOVES`, `mpc::H_L`, …).
    pub name: String,
    /// Floats it holds.
    pub floats: u64,
    /// Indices it holds.
    pub indices: u64,
}

/// The tables an image that steps controller `index` (into `ir.mpc`) holds, each with its
/// size: the constraint rows in the form the solver reads them, `ROW_SCALE`, `B_CONST`, the
/// fallback rows, the free-response map in its form, `BOUND_FIRST_ROWS`, the weights, the cost
/// in its form with its spans, and the fuzzy layer's tables (the raw `A` and `A_HAT`, which only
/// `qp_data` reads, and the recursion's tables of a free response computed from tables are
/// left out; scalars are not counted). `None` when `index` is not a controller of `lowered`.
pub fn step_tables(ir: &Ir, lowered: &Lowered, index: usize) -> Option<Vec<TableSize>> {
    let (m, tables) = (ir.mpc.get(index)?, lowered.controllers.get(index)?);
    let shared = lowered.shared.as_ref()?;
    let c = &m.constraints;
    let mut out = Vec::new();
    let mut add = |name: &str, floats: usize, indices: usize| {
        out.push(TableSize {
            name: name.to_string(),
            floats: floats as u64,
            indices: indices as u64,
        })
    };
    let count = |x: &Matrix| x.data.len();
    match &shared.rows {
        RowForm::Dense => add("shared::A_HAT", count(&c.a_hat), 0),
        RowForm::Paired(p) => {
            add("shared::PAIR_MOVES", count(&p.pair_moves), 0);
            add("shared::SLACK_PART", count(&p.slack_part), 0);
            add("shared::PAIR_BLOCK_NORMS", count(&p.block_norms), 0);
            add("shared::ZERO_ROWS", 0, p.zero_rows.len());
        }
    }
    add("shared::ROW_SCALE", count(&c.row_scale), 0);
    add("shared::B_CONST", count(&c.b_const), 0);
    add("shared::FALLBACK_A_HAT", count(&c.fallback_a_hat), 0);
    add(
        "shared::FALLBACK_ROW_SCALE",
        count(&c.fallback_row_scale),
        0,
    );
    add("shared::FALLBACK_ROWS", 0, c.fallback_rows.len());
    match shared.free_response.form {
        FreeResponse::Recursion => {
            add("shared::PRED_A", count(&ir.model.a), 0);
            if m.preview {
                add("shared::PRED_F", count(&ir.model.f), 0);
            }
            add("shared::BOUND_C", count(&c.bounded_outputs), 0);
            if Sizes::of(m, &ir.model).reads_bound_e() {
                add("shared::BOUND_E", count(&c.bounded_feedthrough), 0);
            }
        }
        FreeResponse::Table => {
            add(
                "shared::RESPONSE_X",
                count(&shared.free_response.response_x),
                0,
            );
            add(
                "shared::RESPONSE_W",
                count(&shared.free_response.response_w),
                0,
            );
            if Sizes::of(m, &ir.model).reads_bound_e() {
                add("shared::BOUND_E", count(&c.bounded_feedthrough), 0);
            }
        }
    }
    add("shared::BOUND_FIRST_ROWS", 0, c.bound_first_rows.len());
    if m.n_inputs > 1 {
        // arrays with several inputs (numbers, folded into the code, with one)
        add("shared::U_MAX", m.n_inputs, 0);
        add("shared::INPUT_SCALE", m.n_inputs, 0);
    }
    add("shared::NOMINAL_WEIGHTS", m.nominal_weights.len(), 0);
    if let Some(r) = &m.reference {
        // the reachability check reads `U`
        add("shared::TARGET_U", count(&r.u), 0);
    }
    let module = m.module_name();
    let item = |name: &str| format!("{module}::{name}");
    match (&m.weighting, &tables.cost) {
        (Weighting::Fixed(cost), CostTables::Fixed { fw_columns, .. }) => {
            let factor = cost.h_factor.as_ref();
            add(&item("H"), count(&cost.h), 0);
            add(&item("H_L"), factor.map_or(0, |f| count(&f.l)), 0);
            add(&item("H_D_INV"), factor.map_or(0, |f| count(&f.d_inv)), 0);
            add(&item("F_CONST"), count(&m.f_const), 0);
            add(&item("FX"), count(&cost.fx), 0);
            add(&item("FU"), count(&cost.fu), 0);
            add(&item("FW_COLUMNS"), fw_columns.as_ref().map_or(0, count), 0);
            if let Some(fr) = &cost.fr {
                add(&item("FR"), count(fr), 0);
            }
        }
        (
            Weighting::Scheduled { fuzzy },
            CostTables::Scheduled {
                h_spans,
                gradient_spans,
                fw_basis_columns,
                fw_of_weight,
                nominal,
            },
        ) => {
            match nominal {
                // the step starts from H_NOMINAL (H_CONST is not read) and the nominal maps
                Some(n) => {
                    add(&item("H_NOMINAL"), count(&n.h), 0);
                    add(&item("FX_NOMINAL"), count(&n.fx), 0);
                    add(&item("FU_NOMINAL"), count(&n.fu), 0);
                    add(
                        &item("FW_NOMINAL_COLUMNS"),
                        n.fw_columns.as_ref().map_or(0, count),
                        0,
                    );
                }
                None => add(&item("H_CONST"), count(&m.h_const), 0),
            }
            add(&item("H_BASIS"), m.h_basis.iter().map(count).sum(), 0);
            add(
                &item("H_SPANS"),
                0,
                2 * h_spans.iter().map(Vec::len).sum::<usize>(),
            );
            add(&item("GRADIENT_SPANS"), 0, gradient_spans.len());
            add(&item("F_CONST"), count(&m.f_const), 0);
            add(&item("FX_BASIS"), m.fx_basis.iter().map(count).sum(), 0);
            add(&item("FU_BASIS"), m.fu_basis.iter().map(count).sum(), 0);
            add(
                &item("FW_BASIS_COLUMNS"),
                fw_basis_columns.iter().map(count).sum(),
                0,
            );
            add(&item("FW_OF_WEIGHT"), 0, fw_of_weight.len());
            if let Some(r) = &m.reference {
                add(&item("FR_BASIS"), r.fr_basis.iter().map(count).sum(), 0);
            }
            if let Some(fz) = fuzzy {
                for (prefix, input) in [("ROW", &fz.rows), ("COL", &fz.columns)] {
                    add(&item(&format!("{prefix}_C")), input.c.len(), 0);
                    add(&item(&format!("{prefix}_PEAKS")), input.peaks.len(), 0);
                    if input.d.len() > 1 {
                        // an array with several inputs (a number, folded into the code, with one)
                        add(&item(&format!("{prefix}_D")), input.d.len(), 0);
                    }
                }
                add(&item("TABLE_WEIGHTS"), 0, fz.tables.len());
                add(&item("TABLE_GAINS"), fz.tables.len(), 0);
                let values = fz.tables.iter().map(|t| count(&t.values)).sum();
                add(&item("TABLES"), values, 0);
            }
        }
        _ => return None,
    }
    Some(out)
}

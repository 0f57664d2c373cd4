//! The IR's consistency, checked before anything is built from it: sizes, shapes, the
//! factor of `H`, the free-response map against the model, the rows the solver trusts, the
//! fuzzy tables. Each refusal names the item (`shared::BX[3][1]`, `mpc::H_L`, …).

use crate::error::LowerError;
use crate::ir::{
    Bound, ConstraintRow, DiscreteModel, FixedCost, FuzzyInputIr, Ldl, LqrIr, Matrix, MpcIr,
    Precision,
};

/// Refuse `m` unless it is `rows × cols` with `rows · cols` entries.
pub fn shape(m: &Matrix, rows: usize, cols: usize, what: &str) -> Result<(), LowerError> {
    if m.rows == rows && m.cols == cols && m.data.len() == rows * cols {
        Ok(())
    } else {
        Err(LowerError::Shape {
            what: what.to_string(),
            rows: m.rows,
            cols: m.cols,
            len: m.data.len(),
            expected_rows: rows,
            expected_cols: cols,
        })
    }
}

fn invalid<T>(why: String) -> Result<T, LowerError> {
    Err(LowerError::Invalid(why))
}

/// The LQR: `K` is `NU × NX` and every input bound positive.
pub fn lqr(lqr: &LqrIr, model: &DiscreteModel) -> Result<(), LowerError> {
    shape(&lqr.k, model.m(), model.a.rows, "lqr::K")?;
    if lqr.u_max.len() != model.m() || lqr.u_max.iter().any(|u| u.is_nan() || *u <= 0.0) {
        return invalid(format!(
            "lqr input bounds {:?} are not one positive bound per input",
            lqr.u_max
        ));
    }
    if let Some(delta) = &lqr.rate_max
        && (delta.len() != model.m() || delta.iter().any(|d| !(d.is_finite() && *d > 0.0)))
    {
        return invalid(format!(
            "lqr rate bounds {delta:?} are not one positive bound per input"
        ));
    }
    if let Some(r) = &lqr.reference {
        let nr = r.signals.len();
        if nr == 0 {
            return invalid("lqr: a reference of no output".into());
        }
        shape(&r.x, model.a.rows, nr, "lqr::TARGET_X")?;
        shape(&r.u, model.m(), nr, "lqr::TARGET_U")?;
        finite(&r.x, "lqr::TARGET_X")?;
        finite(&r.u, "lqr::TARGET_U")?;
    }
    Ok(())
}

/// Refuse a table with a NaN or an infinity.
fn finite(x: &Matrix, what: &str) -> Result<(), LowerError> {
    match x.data.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(LowerError::NonFinite {
            what: what.to_string(),
            value: format!("{v:e}"),
        }),
        None => Ok(()),
    }
}

/// The reference of controller `m` (`None`: it regulates): the steady-state maps `X`
/// (`NX × NR`), `U` (`NU × NR`), one gradient basis per weight of `NR` columns (`NP·NR` with
/// the preview) whose slack rows are zero (the slacks do not see the reference), and for a
/// fixed-weight controller the combined `FR`; every entry finite.
pub fn reference(m: &MpcIr) -> Result<(), LowerError> {
    let name = m.module_name();
    let fixed = match &m.weighting {
        crate::ir::Weighting::Fixed(cost) => cost.fr.as_ref(),
        crate::ir::Weighting::Scheduled { .. } => None,
    };
    let Some(r) = &m.reference else {
        if fixed.is_some() {
            return invalid(format!("{name}: FR without a reference"));
        }
        return Ok(());
    };
    let nr = r.nr();
    if nr == 0 || r.signals.len() != nr || nr > m.n_inputs {
        return invalid(format!(
            "{name}: {nr} referenced outputs, {} named, for {} inputs",
            r.signals.len(),
            m.n_inputs
        ));
    }
    shape(&r.x, m.nx, nr, "shared::TARGET_X")?;
    shape(&r.u, m.n_inputs, nr, "shared::TARGET_U")?;
    finite(&r.x, "shared::TARGET_X")?;
    finite(&r.u, "shared::TARGET_U")?;
    if r.fr_basis.len() != m.weight_names.len() {
        return invalid(format!(
            "{name}: {} reference bases for {} weights",
            r.fr_basis.len(),
            m.weight_names.len()
        ));
    }
    let cols = r.samples(m.np);
    let mut all: Vec<(&Matrix, String)> = r
        .fr_basis
        .iter()
        .zip(&m.weight_names)
        .map(|(b, w)| (b, format!("{name}::FR_BASIS[{w}]")))
        .collect();
    match (&m.weighting, fixed) {
        (crate::ir::Weighting::Fixed(_), Some(fr)) => all.push((fr, format!("{name}::FR"))),
        (crate::ir::Weighting::Fixed(_), None) => {
            return invalid(format!("{name}: a reference without FR"));
        }
        _ => {}
    }
    for (b, what) in all {
        shape(b, m.n_var, cols, &what)?;
        finite(b, &what)?;
        if let Some(i) = (m.n_moves..m.n_var).find(|&i| b.row(i).iter().any(|&v| v != 0.0)) {
            return invalid(format!("{what}: slack row {i} is not zero"));
        }
    }
    Ok(())
}

/// The bits of every entry (NaN equal to itself).
fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Refuse controllers that do not share one QP layout (synth builds them from one
/// `[mpc]` table, so they always do).
pub fn same_layout(controllers: &[MpcIr]) -> Result<(), LowerError> {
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
            && m.n_inputs == first.n_inputs
            && bits(&m.input_scale) == bits(&first.input_scale)
            && bits(&m.input_max) == bits(&first.input_max)
            && m.rate_max.as_deref().map(bits) == first.rate_max.as_deref().map(bits)
            && m.max_iterations == first.max_iterations
            && m.weight_names == first.weight_names
            && m.nominal_weights == first.nominal_weights
            && m.constraints == first.constraints
            && m.reference
                .as_ref()
                .map(|r| (&r.outputs, &r.signals, r.preview, &r.x, &r.u))
                == first
                    .reference
                    .as_ref()
                    .map(|r| (&r.outputs, &r.signals, r.preview, &r.x, &r.u));
        if !same {
            // NaN compares unequal to itself: name it rather than a difference
            let c = &first.constraints;
            let tables = [
                &c.a,
                &c.a_hat,
                &c.row_scale,
                &c.b_const,
                &c.bx,
                &c.bw,
                &c.bu,
                &c.bounded_outputs,
            ];
            if tables.iter().any(|t| t.data.iter().any(|v| v.is_nan())) {
                return invalid(format!(
                    "`{}`: the constraint map holds NaN (a constraint row that overflowed)",
                    first.module_name()
                ));
            }
            return invalid(format!(
                "`{}` and `{}` differ in sizes, bounds, weights or constraints: the MPC \
                 controllers of one file share them",
                first.module_name(),
                m.module_name()
            ));
        }
    }
    Ok(())
}

/// Refuse normalized rows the solver could not trust. The run-time solver takes `A_HAT`,
/// `ROW_SCALE` (and the fallback's) as they are, without a per-step check
/// (`qp::solve_factored`), so they are checked here, once: every entry finite, every scale
/// non-negative, and a scale zero exactly at a zero row — in the emitted precision (an `f32`
/// module rounds them first, which must not turn a row or a scale into zero alone).
pub fn rows(m: &MpcIr, precision: Precision) -> Result<(), LowerError> {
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
        shape(rows, n, m.n_var, &format!("shared::{rows_name}"))?;
        shape(scale, n, 1, &format!("shared::{scale_name}"))?;
        for i in 0..n {
            let s = emitted(scale.get(i, 0));
            let row: Vec<f64> = rows.row(i).iter().map(|&x| emitted(x)).collect();
            if !(s.is_finite() && s >= 0.0) || row.iter().any(|x| !x.is_finite()) {
                return Err(LowerError::NonFinite {
                    what: format!("shared::{rows_name}[{i}] or shared::{scale_name}[{i}]"),
                    value: format!("scale {s:e}"),
                });
            }
            if (s == 0.0) != row.iter().all(|&x| x == 0.0) {
                return invalid(format!(
                    "shared::{scale_name}[{i}] = {s:e} but row {i} of shared::{rows_name} is {}",
                    if s == 0.0 { "not zero" } else { "zero" }
                ));
            }
        }
    }
    if !c
        .rows
        .iter()
        .any(|r| matches!(r, ConstraintRow::Input { .. }))
    {
        return invalid("shared: no constraint row bounds the input".into());
    }
    Ok(())
}

/// Refuse an IR whose declared sizes disagree with each other.
pub fn sizes(m: &MpcIr) -> Result<(), LowerError> {
    let bad = |msg: String| invalid(format!("{}: {msg}", m.module_name()));
    if m.n_moves == 0 || m.n_inputs == 0 || !m.n_moves.is_multiple_of(m.n_inputs) {
        return bad(format!(
            "{} move variables for {} inputs",
            m.n_moves, m.n_inputs
        ));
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
    let per_input = m.input_max.len() == m.n_inputs && m.input_scale.len() == m.n_inputs;
    if !per_input
        || m.input_max
            .iter()
            .chain(&m.input_scale)
            .any(|v| v.is_nan() || *v <= 0.0)
    {
        return bad(format!(
            "input bounds {:?} and input scales {:?} must be positive, one per input",
            m.input_max, m.input_scale
        ));
    }
    let c = &m.constraints;
    let fallback: Vec<usize> = (0..c.rows.len())
        .filter(|&i| c.rows[i].in_fallback())
        .collect();
    if c.fallback_rows != fallback {
        return bad(format!(
            "fallback rows {:?} are not the input, rate and slack rows {fallback:?}",
            c.fallback_rows
        ));
    }
    if u32::try_from(m.max_iterations).is_err() {
        return bad(format!("max_iterations {} exceeds u32", m.max_iterations));
    }
    Ok(())
}

/// The rate rows of `m` as the emitted code evaluates them, checked against the IR: with
/// `rate_max` (one positive finite `Δ_r` per input), the rows `Rate { bound, step, input }`
/// are the `2·N_MOVES` rows after the input rows, move by move, input by input, upper then
/// lower; `A` holds `±σ_r/Δ_r` at the move and (from the second move on) `∓σ_r/Δ_r` at the
/// same input's previous move, nothing else; `b_const` is 1 there; and `bu` (`N_CON × NU`)
/// is `±1/Δ_r` at the first move's pair of input `r` and zero everywhere else — the emitted
/// `bounds` adds `±u_prev,r/Δ_r` to exactly those rows (to the rounding of the division).
/// Without `rate_max`: no rate row and `bu` zero. Returns the first rate row
/// (`RATE_FIRST_ROW`).
pub fn rates(m: &MpcIr) -> Result<Option<usize>, LowerError> {
    let c = &m.constraints;
    let (nu, nm, nc) = (m.n_inputs, m.n_moves, m.n_con);
    let bad = |why: String| invalid(format!("shared: {why}"));
    shape(&c.bu, nc, nu, "shared::BU")?;
    shape(&c.a, nc, m.n_var, "shared::A")?;
    shape(&c.b_const, nc, 1, "shared::B_CONST")?;
    let rate_rows: Vec<usize> = (0..c.rows.len())
        .filter(|&i| matches!(c.rows[i], ConstraintRow::Rate { .. }))
        .collect();
    let Some(delta) = &m.rate_max else {
        if let Some(&i) = rate_rows.first() {
            return bad(format!("row {i} is a rate bound but the design has none"));
        }
        if let Some(v) = c.bu.data.iter().find(|v| **v != 0.0) {
            return bad(format!("BU holds {v:e} but the design has no rate bound"));
        }
        return Ok(None);
    };
    if delta.len() != nu || delta.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
        return bad(format!(
            "rate bounds {delta:?} are not one positive bound per input"
        ));
    }
    let first = 2 * nm;
    if rate_rows != (first..first + 2 * nm).collect::<Vec<_>>() {
        return bad(format!(
            "the rate rows {rate_rows:?} are not the {} rows after the input rows",
            2 * nm
        ));
    }
    for v in 0..nm {
        let (step, input) = (v / nu, v % nu);
        let coefficient = m.input_scale[input] / delta[input];
        for (k, bound) in [(0, Bound::Upper), (1, Bound::Lower)] {
            let i = first + 2 * v + k;
            let want = ConstraintRow::Rate { bound, step, input };
            if c.rows[i] != want {
                return bad(format!("row {i} is {:?}, expected {want:?}", c.rows[i]));
            }
            let s = if k == 0 { 1.0 } else { -1.0 };
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs();
            for j in 0..m.n_var {
                let expected = if j == v {
                    s * coefficient
                } else if step > 0 && j + nu == v {
                    -s * coefficient
                } else {
                    0.0
                };
                let got = c.a.get(i, j);
                if !close(got, expected) {
                    return bad(format!(
                        "A[{i}][{j}] = {got:e} but the rate row gives {expected:e}"
                    ));
                }
            }
            if c.b_const.get(i, 0) != 1.0 {
                return bad(format!("B_CONST[{i}] of a rate row is not 1"));
            }
            for r in 0..nu {
                let expected = if step == 0 && r == input {
                    s / delta[input]
                } else {
                    0.0
                };
                if !close(c.bu.get(i, r), expected) {
                    return bad(format!(
                        "BU[{i}][{r}] = {:e} but the rate row gives {expected:e}",
                        c.bu.get(i, r)
                    ));
                }
            }
        }
    }
    for i in (0..nc).filter(|i| !rate_rows.contains(i)) {
        if let Some(r) = (0..nu).find(|&r| c.bu.get(i, r) != 0.0) {
            return bad(format!(
                "BU[{i}][{r}] is not zero but row {i} is no rate row"
            ));
        }
    }
    Ok(Some(first))
}

/// Refuse a fixed cost whose `H_L`, `H_D_INV` are not an `L D Lᵀ` factor of `H`: `L` unit
/// lower triangular, every `D⁻¹` entry positive, and `L D Lᵀ` equal to `H` to 1e-12 of its
/// largest entry (the solver trusts the factor and never looks at `H` again). A non-finite
/// `H` is left to the printer, which names the entry.
pub fn factor<'a>(m: &MpcIr, cost: &'a FixedCost) -> Result<&'a Ldl, LowerError> {
    let nv = m.n_var;
    let bad = |msg: String| invalid(format!("{}: {msg}", m.module_name()));
    let Some(factor) = &cost.h_factor else {
        return bad("H has no L D Lᵀ factor (it is not positive definite)".into());
    };
    let shapes = [
        (&cost.h, nv, nv),
        (&factor.l, nv, nv),
        (&factor.d_inv, nv, 1),
    ];
    if shapes
        .iter()
        .any(|(x, r, c)| x.rows != *r || x.cols != *c || x.data.len() != r * c)
    {
        return bad("H, H_L and H_D_INV must be N_VAR × N_VAR, N_VAR × N_VAR and N_VAR".into());
    }
    if cost.h.data.iter().any(|v| !v.is_finite()) {
        return Ok(factor);
    }
    let scale = cost.h.data.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    for i in 0..nv {
        let d = factor.d_inv.get(i, 0);
        if !(d.is_finite() && d > 0.0) {
            return bad(format!(
                "H_D_INV[{i}] = {d:e} is not a positive pivot reciprocal"
            ));
        }
        for j in i..nv {
            let want = if i == j { 1.0 } else { 0.0 };
            if factor.l.get(i, j) != want {
                return bad(format!("H_L is not unit lower triangular at [{i}][{j}]"));
            }
        }
        for j in 0..=i {
            let ldl: f64 = (0..=j)
                .map(|p| factor.l.get(i, p) * factor.l.get(j, p) / factor.d_inv.get(p, 0))
                .sum();
            let residual = (ldl - cost.h.get(i, j)).abs();
            if residual.is_nan() || residual > 1e-12 * scale {
                return bad(format!(
                    "H_L D H_Lᵀ differs from H at [{i}][{j}] by {residual:e} (|H| ≤ {scale:e})"
                ));
            }
        }
    }
    Ok(factor)
}

/// Refuse a free-response map that is not the IR's `bx`, `bw`: the rows it writes must be
/// the output rows (upper, then lower, at steps 1 … NP) and nothing else, and propagating
/// the file's model must give `bx`, `bw` to rounding.
pub fn free_response(m: &MpcIr, model: &DiscreteModel) -> Result<(), LowerError> {
    let c = &m.constraints;
    let (nx, np, n_con) = (m.nx, m.np, m.n_con);
    let n_out = c.bound_first_rows.len();
    let nd = model.disturbances.len();
    shape(&model.a, nx, nx, "shared::PRED_A")?;
    shape(&model.f, nx, nd, "shared::PRED_F")?;
    shape(&c.bounded_outputs, n_out, nx, "shared::BOUND_C")?;
    shape(&c.bounded_feedthrough, n_out, nd, "shared::BOUND_E")?;
    shape(&c.bx, n_con, nx, "shared::BX")?;
    // the preview's columns: one per step and disturbance (zero without preview)
    let nw = np * nd;
    shape(&c.bw, n_con, nw, "shared::BW")?;
    shape(&c.b_const, n_con, 1, "shared::B_CONST")?;
    let bad = |why: String| invalid(format!("shared: {why}"));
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
    // bx, bw rebuilt by propagation: ξ_j = Ã ξ_{j−1} + F̃ w_{j−1} (as maps of x and W), the
    // bounded output `BOUND_C·ξ_j` plus, with preview, its feedthrough `BOUND_E·w_j` (j < Np)
    let mut bx = vec![0.0; n_con * nx];
    let mut bw = vec![0.0; n_con * nw];
    let mut phi: Vec<f64> = (0..nx * nx)
        .map(|i| if i % (nx + 1) == 0 { 1.0 } else { 0.0 })
        .collect();
    let mut e = vec![0.0; nx * nw];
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
        e = times_a(&e, nw);
        if m.preview {
            for r in 0..nx {
                for q in 0..nd {
                    e[r * nw + (j - 1) * nd + q] += model.f.get(r, q);
                }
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
                    for q in 0..nw {
                        bw[row * nw + q] += g * e[r * nw + q];
                    }
                }
                if m.preview && j < np {
                    for q in 0..nd {
                        bw[row * nw + j * nd + q] += sign * c.bounded_feedthrough.get(k, q);
                    }
                }
            }
        }
    }
    for (name, ours, theirs, cols) in [("BX", &bx, &c.bx, nx), ("BW", &bw, &c.bw, nw)] {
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

/// One fuzzy input: at least two sets, an output row of `NX` entries, and sets the emitted
/// precision can represent: the peaks and the width (rounded to it, as the module holds
/// them) finite, the width's reciprocal finite (the run time multiplies by it), the peaks
/// increasing and evenly spaced — to the rounding of `lo + a·width` and of the rounding to
/// the precision, which is relative to the peaks' magnitude, not the width's (a narrow
/// domain away from zero, `[10, 10.000000001]`, rounds each peak by ~1e-15 for a width of
/// 2.5e-10): [`spec::fuzzy_spacing_tolerance`]. The spec parser refuses the same domains
/// first, located (`spec/src/parse/fuzzy.rs`, `peaks_representable`: the same test, the same
/// function).
pub fn fuzzy_input(
    input: &FuzzyInputIr,
    nx: usize,
    what: &str,
    precision: Precision,
) -> Result<(), LowerError> {
    if input.peaks.len() < 2 {
        return invalid(format!("{what}: fewer than two fuzzy sets"));
    }
    if input.c.len() != nx {
        return invalid(format!(
            "{what}: output row has {} entries for {nx} states",
            input.c.len()
        ));
    }
    let (emitted, eps): (fn(f64) -> f64, f64) = match precision {
        Precision::F64 => (|x| x, f64::EPSILON),
        Precision::F32 => (|x| f64::from(x as f32), f64::from(f32::EPSILON)),
    };
    let width = emitted(input.width);
    let per_width = match precision {
        Precision::F64 => 1.0 / width,
        Precision::F32 => f64::from(1.0 / (width as f32)),
    };
    if !(width.is_finite() && width > 0.0 && per_width.is_finite()) {
        return invalid(format!(
            "{what}: the sets' width {:?} is not a positive number with a finite reciprocal \
             in the module's precision",
            input.width
        ));
    }
    let peaks: Vec<f64> = input.peaks.iter().map(|&p| emitted(p)).collect();
    for (a, pair) in peaks.windows(2).enumerate() {
        let gap = pair[1] - pair[0];
        let tol = spec::fuzzy_spacing_tolerance(width, pair[0], pair[1], eps);
        if !(pair[0].is_finite() && pair[1].is_finite())
            || gap.is_nan()
            || gap <= 0.0
            || (gap - width).abs() > tol
        {
            return invalid(format!(
                "{what}: peaks {a} and {} are not evenly spaced (gap {gap:?}, expected \
                 {width:?} to {tol:e})",
                a + 1
            ));
        }
    }
    Ok(())
}

/// The fuzzy layer of `m`: every table schedules a weight of its own, and both inputs are
/// well formed in the emitted `precision`.
pub fn fuzzy(m: &MpcIr, precision: Precision) -> Result<(), LowerError> {
    let Some(fz) = m.fuzzy() else {
        return Ok(());
    };
    let module = m.module_name();
    fuzzy_input(&fz.rows, m.nx, &format!("{module}::ROW"), precision)?;
    fuzzy_input(&fz.columns, m.nx, &format!("{module}::COL"), precision)?;
    let mut targets = Vec::new();
    for (t, table) in fz.tables.iter().enumerate() {
        if table.weight >= m.weight_names.len() {
            return invalid(format!(
                "{module}: fuzzy table {t} schedules weight {} of {}",
                table.weight,
                m.weight_names.len()
            ));
        }
        if targets.contains(&table.weight) {
            return invalid(format!(
                "{module}: two fuzzy tables schedule `{}`",
                m.weight_names[table.weight]
            ));
        }
        targets.push(table.weight);
    }
    Ok(())
}

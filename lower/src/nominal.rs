//! The nominal start of a scheduled controller's cost: when the fuzzy layer moves only a few
//! of many weights, `step` starts from the cost at the nominal weights, summed offline, and
//! adds only the bases of the weights that moved.
//!
//! `H(q) = H_CONST + Σ q_k H_k` is the same sum as `H_NOMINAL + Σ (q_k − q̄_k) H_k` with
//! `H_NOMINAL = H_CONST + Σ q̄_k H_k` (`q̄` the nominal weights), and the gradient likewise.
//! A weight `schedule` does not move is `q̄_k` exactly, so its term is skipped (`q_k − q̄_k`
//! is an exact 0). A module keeps every basis either way (`step_with_weights` takes any
//! weights). The nominal tables cost one basis more of memory and save, per step, the bases
//! of every unscheduled weight, so the lowering starts from them when at least two weights are
//! unscheduled ([`starts_from_nominal`]), and from `H_CONST` with no weight subtracted
//! otherwise (the sums then those of the plain formula, term for term).

use serde::Serialize;

use crate::ir::{Matrix, MpcIr, Weighting};
use crate::tables::named;

/// The cost at the nominal weights, the start of every step's sum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NominalCost {
    /// `H_NOMINAL = H_CONST + Σ q̄_k H_BASIS[k]` (`N_VAR × N_VAR`).
    pub h: Matrix,
    /// `FX_NOMINAL = Σ q̄_k FX_BASIS[k]` (`N_VAR × NX`).
    pub fx: Matrix,
    /// `FU_NOMINAL = Σ q̄_k FU_BASIS[k]` (`N_VAR × NU`).
    pub fu: Matrix,
    /// `Σ q̄_k FW_BASIS[k]` (`N_VAR × NP·ND`; no columns without preview): the map the
    /// `INPUT_LIMIT` proof reads.
    pub fw: Matrix,
    /// `FW_NOMINAL_COLUMNS` (with road preview): the move rows of `fw`, by column.
    pub fw_columns: Option<Matrix>,
    /// `NOMINAL_GRADIENT_SPAN`: rows `0..span` hold every nonzero entry of `FX_NOMINAL`,
    /// `FU_NOMINAL` (and `FW_NOMINAL_COLUMNS`).
    pub gradient_span: usize,
}

/// The weights the fuzzy layer schedules (indices, each once, ascending); none without one.
pub fn scheduled_weights(m: &MpcIr) -> Vec<usize> {
    let mut w: Vec<usize> = m
        .fuzzy()
        .map(|fz| fz.tables.iter().map(|t| t.weight).collect())
        .unwrap_or_default();
    w.sort_unstable();
    w.dedup();
    w
}

/// Whether a scheduled controller starts its cost from the nominal weights: at least two of
/// its weights stay nominal under `schedule` (one basis more of memory, at least two fewer
/// per step), and it follows no reference (its reference map `FR_BASIS` has no nominal sum
/// yet: such a controller starts from zero).
pub fn starts_from_nominal(m: &MpcIr) -> bool {
    matches!(m.weighting, Weighting::Scheduled { .. })
        && m.reference.is_none()
        && m.weight_names.len() >= scheduled_weights(m).len() + 2
}

/// `start + Σ q̄_k basis[k]` (`q̄` the nominal weights), summed in weight order; `None` when
/// a basis is not `rows × cols`.
pub(crate) fn weighted_sum(
    start: Option<&Matrix>,
    bases: &[Matrix],
    weights: &[f64],
    name: &str,
    rows: usize,
    cols: usize,
) -> Option<Matrix> {
    let mut data = match start {
        Some(s) if s.rows == rows && s.cols == cols => s.data.clone(),
        Some(_) => return None,
        None => vec![0.0; rows * cols],
    };
    if bases.len() != weights.len() {
        return None;
    }
    for (basis, &q) in bases.iter().zip(weights) {
        if basis.rows != rows || basis.cols != cols || basis.data.len() != data.len() {
            return None;
        }
        for (d, &b) in data.iter_mut().zip(&basis.data) {
            *d += q * b;
        }
    }
    Some(named(name, rows, cols, data))
}

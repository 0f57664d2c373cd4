//! The lowered module: every table an emitted module holds that is not one of the IR's own
//! matrices — the storage orders, spans, pairings, norms, the input-limit proof and the
//! free-response tables — as plain data ([`crate::lower`] builds it, the emitter prints it,
//! `synth ir` shows it under `lowered`).

use serde::Serialize;

use crate::free_response::FreeResponse;
use crate::input_limit::Proof;
use crate::ir::{ControllerKind, Matrix};
use crate::nominal::NominalCost;

/// What one emitted file holds beyond its IR.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lowered {
    /// The tables of the `shared` module (`None` without an MPC controller).
    pub shared: Option<SharedTables>,
    /// The tables of each MPC controller module, in IR order.
    pub controllers: Vec<ControllerTables>,
}

/// The tables of `shared`: how the solver reads the constraint rows and how the bounds move
/// along the free response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SharedTables {
    /// `A_HAT` in the form the solver multiplies (`ROWS`).
    pub rows: RowForm,
    /// The free response of the bounds (`FREE_RESPONSE_BY_TABLE`, `RESPONSE_X`, `RESPONSE_W`).
    pub free_response: FreeResponseTables,
    /// With rate bounds, the row of the first move's upper rate bound of the first input
    /// (`RATE_FIRST_ROW`): input `r`'s pair is that row `+ 2r` and the next, whose `b` gains
    /// `±u_prev,r/Δ_r` (the IR's `bu`, checked by the lowering); `None` without rate bounds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_first_row: Option<usize>,
}

/// How the solver reads `A_HAT`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowForm {
    /// Row by row (its rows are not upper/lower pairs): `ROWS = A_HAT`.
    Dense,
    /// Upper/lower pairs whose move entries are stored once ([`crate::pairing`]).
    Paired(Box<PairedRows>),
}

/// `A_HAT` as pairs: row `2k` is `[PAIR_MOVES[k], SLACK_PART[2k]]`, row `2k + 1` is
/// `[−PAIR_MOVES[k], SLACK_PART[2k + 1]]`, the rows after the pairs `[0, SLACK_PART[i]]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedRows {
    /// `PAIR_MOVES` (`N_PAIRS × N_MOVES`): the move entries of each pair's upper row.
    pub pair_moves: Matrix,
    /// `SLACK_PART` (`N_CON × N_SLACK`): the slack entries of every row.
    pub slack_part: Matrix,
    /// `ZERO_ROWS`: the zero rows of `A_HAT` (those whose `ROW_SCALE` is 0).
    pub zero_rows: Vec<usize>,
    /// `PAIR_BLOCK_NORMS` (`N_PAIR_BLOCKS × 2`; no rows when the module does not screen:
    /// [`crate::slack_screen`]).
    pub block_norms: Matrix,
}

/// The free response of the output bounds in the form the module computes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeResponseTables {
    /// By its recursion or from tables ([`FreeResponse::of`]).
    pub form: FreeResponse,
    /// `RESPONSE_X` (`N_BOUNDED·NP × NX` from tables, no rows by the recursion): row
    /// `c·NP + j` is `−BX` at the upper row of output constraint `c` at step `j + 1`.
    pub response_x: Matrix,
    /// `RESPONSE_W` (`N_BOUNDED × NP` from tables with road preview, else no rows): row `c`
    /// holds `−BW[upper row of c at step m + 1][0]` at column `m`.
    pub response_w: Matrix,
}

/// The tables of one MPC controller module.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerTables {
    /// Which module (`mpc`, `tsfo_mpc`).
    pub kind: ControllerKind,
    /// `INPUT_LIMIT` and the bounds that prove it ([`crate::input_limit`]).
    pub input_limit: Proof,
    /// The cost's storage order and spans.
    pub cost: CostTables,
}

/// The cost tables a controller holds beyond the IR's matrices.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CostTables {
    /// Fixed weights (`mpc`).
    Fixed {
        /// `GRADIENT_SPAN`: rows `0..span` hold every nonzero entry of `FX`, `FU` (and `FW`).
        gradient_span: usize,
        /// `FW_COLUMNS` (`NP × N_MOVES`, with road preview): the move rows of `FW`, by column.
        fw_columns: Option<Matrix>,
    },
    /// Weights chosen at run time (`tsfo_mpc`).
    Scheduled {
        /// `H_SPANS[k][i]`: the columns `lo..hi` of the lower triangle of row `i` of
        /// `H_BASIS[k]` outside which it is zero.
        h_spans: Vec<Vec<[usize; 2]>>,
        /// `GRADIENT_SPANS[k]`: one past the last row where a gradient basis of weight `k` is
        /// nonzero.
        gradient_spans: Vec<usize>,
        /// `FW_BASIS_COLUMNS` (with road preview): the move rows of each nonzero
        /// preview-to-gradient basis, by column (`NP × N_MOVES` each), in weight order.
        fw_basis_columns: Vec<Matrix>,
        /// `FW_OF_WEIGHT` (with road preview, else empty): the `fw_basis_columns` entry of
        /// each weight, `None` where its basis is zero.
        fw_of_weight: Vec<Option<usize>>,
        /// The cost at the nominal weights each step starts from (`H_NOMINAL`,
        /// `FX_NOMINAL`, …; [`crate::nominal`]), when at least two weights stay nominal
        /// under `schedule`; `None`: the step starts from `H_CONST`.
        #[serde(skip_serializing_if = "Option::is_none")]
        nominal: Option<Box<NominalCost>>,
    },
}

/// A matrix built by the lowering (no doc of its own).
pub fn named(name: &str, rows: usize, cols: usize, data: Vec<f64>) -> Matrix {
    Matrix {
        name: name.to_string(),
        doc: String::new(),
        rows,
        cols,
        data,
    }
}

//! `ROWS`: `A_HAT` in the form the solver multiplies, as lowered (`lower::pairing`): dense, or
//! upper/lower pairs whose move entries are stored once (`PAIR_MOVES`, `SLACK_PART`,
//! `ZERO_ROWS`, `PAIR_BLOCK_NORMS`, read through `qp::PairedRows`).

use lower::RowForm;
use proc_macro2::TokenStream;
use quote::quote;

use crate::error::CodegenError;
use crate::ir::MpcIr;
use crate::literal::{matrix, size};

/// `ROWS` (and the tables of its paired form) for the template's solver.
pub fn consts(m: &MpcIr, form: &RowForm) -> Result<TokenStream, CodegenError> {
    let RowForm::Paired(form) = form else {
        return Ok(quote! {
            /// `A_HAT` as the solver reads it: row by row (its rows are not upper/lower pairs).
            pub(super) const ROWS: [[f64; N_VAR]; N_CON] = A_HAT;
        });
    };
    let n_pairs = form.pair_moves.rows;
    let heads = matrix(&form.pair_moves, n_pairs, m.n_moves, "shared::PAIR_MOVES")?;
    let tails = if m.n_slack == 0 {
        quote! { [[]; N_CON] }
    } else {
        matrix(&form.slack_part, m.n_con, m.n_slack, "shared::SLACK_PART")?
    };
    let norms = &form.block_norms;
    let n_blocks = size(norms.rows);
    let norms = matrix(norms, norms.rows, 2, "shared::PAIR_BLOCK_NORMS")?;
    let n_pairs = size(n_pairs);
    let zero_rows = form.zero_rows.iter().copied().map(size);
    Ok(quote! {
        /// Constraints whose upper and lower rows come as a pair, first in `A_HAT`.
        pub const N_PAIRS: usize = #n_pairs;
        /// The move entries (the first `N_MOVES` columns) of each pair's upper row; the lower
        /// row's are their negatives.
        pub const PAIR_MOVES: [[f64; N_MOVES]; N_PAIRS] = #heads;
        /// The slack entries (the last `N_SLACK` columns) of each row of `A_HAT`.
        pub const SLACK_PART: [[f64; N_SLACK]; N_CON] = #tails;
        /// The zero rows of `A_HAT` (those whose `ROW_SCALE` is 0): bounds the moves cannot
        /// change, whose `0 ≤ bᵢ` the solver checks before it starts.
        pub const ZERO_ROWS: &[usize] = &[#(#zero_rows),*];
        /// Blocks of four pairs (rows `8b..8b + 8`) the solver screens (none when a block's
        /// products are too cheap to pay for the screen: `lower::slack_screen`).
        pub const N_PAIR_BLOCKS: usize = #n_blocks;
        /// For each block, the largest 1-norm of its `PAIR_MOVES` rows and of its
        /// `SLACK_PART` rows: a block whose every bound exceeds
        /// `qp::SCREEN_MARGIN·(norms·(‖y_moves‖∞, ‖y_slacks‖∞))` is slack at `y`, unchecked.
        pub const PAIR_BLOCK_NORMS: [[f64; 2]; N_PAIR_BLOCKS] = #norms;
        /// `A_HAT` as the solver reads it: row `2k` is `[PAIR_MOVES[k], SLACK_PART[2k]]`, row
        /// `2k + 1` is `[−PAIR_MOVES[k], SLACK_PART[2k + 1]]`, and the rows after the pairs
        /// are `[0, SLACK_PART[i]]` (checked against `A_HAT` when this module was generated).
        pub(super) const ROWS: qp::PairedRows<'static, f64, N_MOVES, N_SLACK, N_PAIRS, N_CON> =
            qp::PairedRows {
                heads: &PAIR_MOVES,
                tails: &SLACK_PART,
                zero_rows: ZERO_ROWS,
                block_norms: &PAIR_BLOCK_NORMS,
            };
    })
}

//! `A_HAT` in the form the solver multiplies, `ROWS`. A constraint's upper and lower row have
//! the same move entries up to sign (their slack entries are their own), and synth writes
//! them one after the other, so the move entries can be stored and multiplied once per
//! constraint (`qp::PairedRows`): `N_PAIRS·N_MOVES + N_CON·N_SLACK` multiply-adds per product
//! instead of `N_CON·N_VAR`. The pairs are found from the IR's row meanings and checked
//! against `A_HAT` entry by entry before anything is emitted; rows that are not such pairs
//! (no synth output) are read as `A_HAT` itself.
//!
//! It pays at every size measured (callgrind instruction counts of the benchmarks'
//! `profile_step` on the shipped specs, 46–48 rows of 3–5 entries, and the step time of the
//! ZOH spec at Np = 80, 356 rows of 19), so it is used wherever it applies.

use proc_macro2::TokenStream;
use quote::quote;

use crate::error::CodegenError;
use crate::ir::{Bound, ConstraintRow, Matrix, MpcIr};
use crate::literal::{matrix, size};

/// `A_HAT` as pairs: `heads` (`n_pairs × n_moves`), the move entries of each pair's upper
/// row, and `tails` (`n_con × n_slack`), every row's slack entries.
#[derive(Debug, Clone, PartialEq)]
pub struct Paired {
    /// The move entries of each pair's first (upper-bound) row.
    pub heads: Matrix,
    /// The slack entries of every row.
    pub tails: Matrix,
}

/// Whether `lower` is the lower bound of the constraint whose upper bound is `upper`.
fn pair(upper: &ConstraintRow, lower: &ConstraintRow) -> bool {
    match (upper, lower) {
        (
            ConstraintRow::Input {
                bound: Bound::Upper,
                step: a,
            },
            ConstraintRow::Input {
                bound: Bound::Lower,
                step: b,
            },
        ) => a == b,
        (
            ConstraintRow::Output {
                signal: s,
                bound: Bound::Upper,
                step: a,
                ..
            },
            ConstraintRow::Output {
                signal: t,
                bound: Bound::Lower,
                step: b,
                ..
            },
        ) => s == t && a == b,
        _ => false,
    }
}

/// The paired form of `m`'s `A_HAT`, or `None` when its rows are not upper/lower pairs
/// followed by rows without move entries.
pub fn paired(m: &MpcIr) -> Option<Paired> {
    let c = &m.constraints;
    let (nm, ns, nc) = (m.n_moves, m.n_slack, m.n_con);
    let a_hat = &c.a_hat;
    if a_hat.rows != nc || a_hat.cols != nm + ns || c.rows.len() != nc {
        return None;
    }
    let mut n_pairs = 0;
    while 2 * n_pairs + 1 < nc && pair(&c.rows[2 * n_pairs], &c.rows[2 * n_pairs + 1]) {
        n_pairs += 1;
    }
    let mut heads = Vec::with_capacity(n_pairs * nm);
    for k in 0..n_pairs {
        let (upper, lower) = (&a_hat.row(2 * k)[..nm], &a_hat.row(2 * k + 1)[..nm]);
        if upper.iter().zip(lower).any(|(&u, &l)| l != -u) {
            return None;
        }
        heads.extend_from_slice(upper);
    }
    if (2 * n_pairs..nc).any(|i| a_hat.row(i)[..nm].iter().any(|&x| x != 0.0)) {
        return None;
    }
    let tails = (0..nc).flat_map(|i| a_hat.row(i)[nm..].to_vec()).collect();
    let form = Paired {
        heads: named("PAIR_MOVES", n_pairs, nm, heads),
        tails: named("SLACK_PART", nc, ns, tails),
    };
    (0..nc).all(|i| form.row(i) == a_hat.row(i)).then_some(form)
}

/// A matrix of the emitted module, built here (no doc of its own).
pub(super) fn named(name: &str, rows: usize, cols: usize, data: Vec<f64>) -> Matrix {
    Matrix {
        name: name.to_string(),
        doc: String::new(),
        rows,
        cols,
        data,
    }
}

impl Paired {
    /// `PAIR_BLOCK_NORMS` of these rows ([`crate::slack_screen::block_norms`]).
    pub fn block_norms(&self) -> Matrix {
        let heads: Vec<&[f64]> = (0..self.heads.rows).map(|k| self.heads.row(k)).collect();
        let tails: Vec<&[f64]> = (0..self.tails.rows).map(|i| self.tails.row(i)).collect();
        let norms = crate::slack_screen::block_norms(&heads, &tails);
        named("PAIR_BLOCK_NORMS", norms.len(), 2, norms.concat())
    }

    /// Row `i` rebuilt as the solver forms it: `[±heads[i / 2], tails[i]]`, or `[0, tails[i]]`
    /// past the pairs.
    pub fn row(&self, i: usize) -> Vec<f64> {
        let mut row: Vec<f64> = if i / 2 < self.heads.rows {
            let sign = if i.is_multiple_of(2) { 1.0 } else { -1.0 };
            self.heads.row(i / 2).iter().map(|&h| sign * h).collect()
        } else {
            vec![0.0; self.heads.cols]
        };
        row.extend_from_slice(self.tails.row(i));
        row
    }
}

/// `ROWS` (and the tables of its paired form) for the template's solver.
pub fn consts(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let Some(form) = paired(m) else {
        return Ok(quote! {
            /// `A_HAT` as the solver reads it: row by row (its rows are not upper/lower pairs).
            pub(super) const ROWS: [[f64; N_VAR]; N_CON] = A_HAT;
        });
    };
    let n_pairs = form.heads.rows;
    let heads = matrix(&form.heads, n_pairs, m.n_moves, "shared::PAIR_MOVES")?;
    let tails = if m.n_slack == 0 {
        quote! { [[]; N_CON] }
    } else {
        matrix(&form.tails, m.n_con, m.n_slack, "shared::SLACK_PART")?
    };
    let norms = if crate::slack_screen::screens(m.n_moves as u64, m.n_slack as u64) {
        form.block_norms()
    } else {
        named("PAIR_BLOCK_NORMS", 0, 2, Vec::new())
    };
    let n_blocks = size(norms.rows);
    let norms = matrix(&norms, norms.rows, 2, "shared::PAIR_BLOCK_NORMS")?;
    let n_pairs = size(n_pairs);
    // `check_rows` has made `ROW_SCALE` zero exactly at the zero rows of `A_HAT`
    let zero_rows = (0..m.n_con)
        .filter(|&i| m.constraints.row_scale.get(i, 0) == 0.0)
        .map(size);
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
        /// products are too cheap to pay for the screen: `codegen::slack_screen`).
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

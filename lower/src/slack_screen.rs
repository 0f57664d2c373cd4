//! Whether an emitted module screens its slack checks (`qp::PairedRows`, `PAIR_BLOCK_NORMS`)
//! — decided from its sizes when it is generated, and read by `synth`'s footprint so that it
//! counts what is emitted.
//!
//! A check forms the slacks of every row; with the screen, each block of four constraints
//! (eight rows) is first compared with a Hölder bound of its products (eight compares and two
//! multiply-adds), and its `4·N_MOVES + 8·N_SLACK` multiply-adds are skipped when it passes.
//! The screen is emitted when a block's products cost at least [`MIN_BLOCK_PRODUCT`]
//! multiply-adds: measured (callgrind on the host, QEMU `-icount` on the Cortex-M4F), the
//! paper spec's hard-constrained layout (3 moves, no slack: 12 per block) ran 1–6 % more
//! instructions with it, the ZOH spec's (3 moves, 2 slacks: 28) 5–25 % fewer, and the
//! Np = 80 scaling spec's (17 moves, 2 slacks: 84) about 15 % less time on the host.

/// The least multiply-adds per block of four constraints for which the screen is emitted.
pub const MIN_BLOCK_PRODUCT: u64 = 16;

/// The screen's margin, the emitted solver's `qp::SCREEN_MARGIN` (a test keeps them equal).
pub const MARGIN: f64 = 1.0001;

/// `PAIR_BLOCK_NORMS` over the pairs' move rows `heads` and every row's slack entries
/// `tails`: for each full block of four pairs (rows `8b..8b + 8`), the largest 1-norm of its
/// heads and of its eight rows' tails. The emitter writes these; the solver's tests and the
/// benchmark's floor build theirs with it too.
pub fn block_norms<H: AsRef<[f64]>, T: AsRef<[f64]>>(heads: &[H], tails: &[T]) -> Vec<[f64; 2]> {
    let norm = |row: &[f64]| row.iter().map(|x| x.abs()).sum::<f64>();
    let largest = |rows: &[&[f64]]| rows.iter().map(|r| norm(r)).fold(0.0, f64::max);
    (0..heads.len().min(tails.len() / 2) / 4)
        .map(|b| {
            let h: Vec<&[f64]> = heads[4 * b..4 * b + 4].iter().map(AsRef::as_ref).collect();
            let t: Vec<&[f64]> = tails[8 * b..8 * b + 8].iter().map(AsRef::as_ref).collect();
            [largest(&h), largest(&t)]
        })
        .collect()
}

/// Whether a module with `n_moves` move and `n_slack` slack variables screens its slack
/// checks.
pub fn screens(n_moves: u64, n_slack: u64) -> bool {
    4 * n_moves + 8 * n_slack >= MIN_BLOCK_PRODUCT
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_layouts_are_on_the_measured_sides() {
        assert!(!screens(3, 0), "paper spec: 12 per block");
        assert!(screens(3, 2), "ZOH spec: 28 per block");
        assert!(screens(17, 2), "Np = 80: 84 per block");
        assert!(screens(4, 0));
    }

    #[test]
    fn the_margin_is_the_emitted_solvers() {
        assert_eq!(MARGIN, <f64 as synth_runtime::Real>::SCREEN_MARGIN);
    }

    #[test]
    fn block_norms_are_the_largest_row_sums_of_full_blocks() {
        let heads: Vec<[f64; 2]> = (0..9).map(|k| [k as f64, -1.0]).collect();
        let tails: Vec<[f64; 1]> = (0..18).map(|i| [-(i as f64) / 2.0]).collect();
        // two full blocks (pairs 0..4, 4..8); pair 8 is left over
        assert_eq!(block_norms(&heads, &tails), vec![[4.0, 3.5], [8.0, 7.5]]);
    }
}

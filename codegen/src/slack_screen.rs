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
}

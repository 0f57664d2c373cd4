//! The run-time templates (`status.rs`, `support.rs`, `shared.rs`, `fixed.rs`,
//! `scheduled.rs`, `fuzzy.rs`) compiled the way the emitter lays them out — a file with
//! `Status`, the helpers, `qp`, `shared`, `mpc` and `tsfo_mpc` — around a small hand-made
//! design, and unit-tested: every answer is checked against a brute-force grid search of
//! the same QP, a closed form, or the other controller.
//!
//! The design: one state, a 2-move horizon, input box `|u| ≤ 1`, a hard output bound
//! `|2x + 2z₀ (+ 2z₁)| ≤ 1` (feasible for small `x` only), a road preview of 2.

use synth_runtime as runtime;
pub use synth_runtime::Status;
use synth_runtime::qp;
use synth_runtime::support::{all_finite, clamp_input};

pub mod shared {
    use super::{Status, qp};

    pub const NX: usize = 1;
    pub const NP: usize = 2;
    pub const N_MOVES: usize = 2;
    pub const N_SLACK: usize = 0;
    pub const N_VAR: usize = 2;
    pub const N_CON: usize = 8;
    pub const N_WEIGHTS: usize = 2;
    pub const MAX_ITERATIONS: u32 = 50;
    pub const U_MAX: f64 = 1.0;
    pub const INPUT_SCALE: f64 = 1.0;
    pub const SLACK_TOL: f64 = 1e-9;
    pub const WEIGHT_NAMES: [&str; N_WEIGHTS] = ["q1", "qu"];
    pub const NOMINAL_WEIGHTS: [f64; N_WEIGHTS] = [1.0, 1.0];
    pub const N_FALLBACK: usize = 4;
    pub const FALLBACK_ROWS: [usize; N_FALLBACK] = [0, 1, 2, 3];
    pub const A: [[f64; N_VAR]; N_CON] = [
        [1.0, 0.0],
        [-1.0, 0.0],
        [0.0, 1.0],
        [0.0, -1.0],
        [2.0, 0.0],
        [-2.0, 0.0],
        [2.0, 2.0],
        [-2.0, -2.0],
    ];
    pub const A_HAT: [[f64; N_VAR]; N_CON] = [
        [1.0, 0.0],
        [-1.0, 0.0],
        [0.0, 1.0],
        [0.0, -1.0],
        [1.0, 0.0],
        [-1.0, 0.0],
        [1.0, 1.0],
        [-1.0, -1.0],
    ];
    pub const N_PAIRS: usize = 4;
    pub const PAIR_MOVES: [[f64; N_MOVES]; N_PAIRS] =
        [[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]];
    pub const SLACK_PART: [[f64; N_SLACK]; N_CON] = [[]; N_CON];
    pub const ZERO_ROWS: &[usize] = &[];
    pub const N_PAIR_BLOCKS: usize = 1;
    pub const PAIR_BLOCK_NORMS: [[f64; 2]; N_PAIR_BLOCKS] = [[2.0, 0.0]];
    pub(super) const ROWS: qp::PairedRows<'static, f64, N_MOVES, N_SLACK, N_PAIRS, N_CON> =
        qp::PairedRows {
            heads: &PAIR_MOVES,
            tails: &SLACK_PART,
            zero_rows: ZERO_ROWS,
            block_norms: &PAIR_BLOCK_NORMS,
        };
    pub const ROW_SCALE: [f64; N_CON] = [1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 0.5];
    pub const FALLBACK_A_HAT: [[f64; N_VAR]; N_FALLBACK] =
        [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];
    pub const FALLBACK_ROW_SCALE: [f64; N_FALLBACK] = [1.0; N_FALLBACK];
    pub const B_CONST: [f64; N_CON] = [1.0; N_CON];
    // The bound is `|2ξ_j| ≤ 1` on the free response `ξ_j = ξ_{j−1} + 0.1 w_{j−1}`, `ξ_0 = x`.
    pub const PRED_A: [[f64; NX]; NX] = [[1.0]];
    pub const PRED_F: [f64; NX] = [0.1];
    pub const N_BOUNDED: usize = 1;
    pub const BOUND_C: [[f64; NX]; N_BOUNDED] = [[2.0]];
    pub const BOUND_FIRST_ROWS: [usize; N_BOUNDED] = [4];
    // The free response from tables: `BOUND_C·PRED_Aʲ⁺¹ = 2` at both steps, and the
    // preview's Markov parameters `BOUND_C·PRED_Aᵐ·PRED_F = 0.2` (the recursion,
    // `free_response_by_recursion`, is tested against the same expectation).
    pub const FREE_RESPONSE_BY_TABLE: bool = true;
    pub const N_RESPONSE_ROWS: usize = 2;
    pub const RESPONSE_X: [[f64; NX]; N_RESPONSE_ROWS] = [[2.0], [2.0]];
    pub const N_RESPONSE_W: usize = 1;
    pub const RESPONSE_W: [[f64; NP]; N_RESPONSE_W] = [[0.2, 0.2]];
    // The same map as tables, by hand (the tests' expectation, not read by the template).
    pub const BX: [[f64; NX]; N_CON] = [[0.0], [0.0], [0.0], [0.0], [-2.0], [2.0], [-2.0], [2.0]];
    pub const BW: [[f64; NP]; N_CON] = [
        [0.0, 0.0],
        [0.0, 0.0],
        [0.0, 0.0],
        [0.0, 0.0],
        [-0.2, 0.0],
        [0.2, 0.0],
        [-0.2, -0.2],
        [0.2, 0.2],
    ];

    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Input {
        pub x: [f64; NX],
        pub u_prev: f64,
        pub preview: [f64; NP],
    }

    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Output {
        pub u: f64,
        pub moves: [f64; N_MOVES],
        pub slack: [f64; N_SLACK],
        pub status: Status,
        pub iterations: u32,
        pub weights: [f64; N_WEIGHTS],
    }

    pub(super) fn input_finite(input: &Input) -> bool {
        super::all_finite(&input.x) && input.u_prev.is_finite() && super::all_finite(&input.preview)
    }

    pub(super) fn input_within(input: &Input, limit: f64) -> bool {
        all_within(&input.x, limit)
            && input.u_prev.abs() <= limit
            && all_within(&input.preview, limit)
    }

    pub(super) const N_PREVIEW: usize = NP;

    pub(super) fn input_from(x: &[f64], u_prev: &[f64], preview: &[f64]) -> Option<Input> {
        let x: [f64; NX] = x.try_into().ok()?;
        let &[u_prev] = u_prev else {
            return None;
        };
        let preview: [f64; NP] = preview.get(..NP)?.try_into().ok()?;
        Some(Input { x, u_prev, preview })
    }

    fn add_preview_to_state(xi: &mut [f64; NX], j: usize, input: &Input) {
        if let Some(w) = input.preview.get(j) {
            for r in 0..NX {
                xi[r] += PRED_F[r] * w;
            }
        }
    }

    fn preview_at(input: &Input, i: usize) -> f64 {
        match input.preview.get(i) {
            Some(w) => *w,
            None => 0.0,
        }
    }

    include!("shared.rs");
}

pub mod mpc {
    pub use super::shared::{
        A, Input, N_MOVES, N_VAR, NOMINAL_WEIGHTS, NP, NX, Output, QpData, WEIGHT_NAMES,
    };
    use super::shared::{
        N_PREVIEW, Solver, bounds, input_finite, input_from, input_within, passive,
    };
    use super::{Status, qp};

    pub const H: [[f64; N_VAR]; N_VAR] = [[2.0, 0.5], [0.5, 1.0]];
    // `H = L D Lᵀ` by hand: `L₁₀ = 0.5 / 2`, `D = [2, 1 − 0.25² · 2]`.
    pub const H_L: [[f64; N_VAR]; N_VAR] = [[1.0, 0.0], [0.25, 1.0]];
    pub const H_D_INV: [f64; N_VAR] = [0.5, 1.0 / 0.875];
    pub const H_FACTOR: qp::Factor<f64, N_VAR> = qp::Factor {
        l: H_L,
        d_inv: H_D_INV,
    };
    pub const F_CONST: [f64; N_VAR] = [0.0, 0.0];
    pub const FX: [[f64; NX]; N_VAR] = [[4.0], [1.0]];
    pub const FU: [f64; N_VAR] = [0.3, 0.1];
    // `FW = [[0.1, 0.0], [0.0, 0.1]]` by column (both rows are move rows)
    pub const FW_COLUMNS: [[f64; N_MOVES]; NP] = [[0.1, 0.0], [0.0, 0.1]];
    // The tightest entry is `f[0]`: `|4x + 0.3u + 0.1w₀| ≤ 4.4 L` (`b`'s are at most
    // `1 + 2.4 L`), kept `HEADROOM` below the largest value
    // (`tests::input_limits_are_the_probed_bound_of_f_and_b`).
    pub const INPUT_LIMIT: f64 = f64::MAX / 1024.0 / 4.4;

    const GRADIENT_SPAN: usize = N_VAR;

    fn add_preview_to_gradient(f: &mut [f64; N_VAR], input: &Input) {
        qp::add_columns_times(&FW_COLUMNS, &input.preview, f);
    }

    include!("fixed.rs");
}

pub mod tsfo_mpc {
    pub use super::shared::{
        A, Input, N_MOVES, N_VAR, N_WEIGHTS, NOMINAL_WEIGHTS, NP, NX, Output, QpData, WEIGHT_NAMES,
    };
    use super::shared::{
        N_PREVIEW, Solver, bounds, input_finite, input_from, input_within, passive,
    };
    use super::{Status, qp};
    // what the template reaches through `super::` from `nominal` below
    use super::{all_finite, runtime};

    // At the nominal weights [1, 1] these sum to `mpc`'s H, FX, FU, FW.
    pub const H_CONST: [[f64; N_VAR]; N_VAR] = [[0.0, 0.0], [0.0, 0.0]];
    pub const H_BASIS: [[[f64; N_VAR]; N_VAR]; N_WEIGHTS] =
        [[[1.0, 0.0], [0.0, 0.5]], [[1.0, 0.5], [0.5, 0.5]]];
    // The lower-triangle spans of the rows of `H_BASIS[k]`; every gradient row is used.
    const H_SPANS: [[[usize; 2]; N_VAR]; N_WEIGHTS] = [[[0, 1], [1, 2]], [[0, 1], [0, 2]]];
    pub const F_CONST: [f64; N_VAR] = [0.0, 0.0];
    pub const FX_BASIS: [[[f64; NX]; N_VAR]; N_WEIGHTS] = [[[2.0], [0.5]], [[2.0], [0.5]]];
    pub const FU_BASIS: [[f64; N_VAR]; N_WEIGHTS] = [[0.15, 0.05], [0.15, 0.05]];
    pub const N_FW: usize = 2;
    pub const FW_BASIS_COLUMNS: [[[f64; N_MOVES]; NP]; N_FW] =
        [[[0.05, 0.0], [0.0, 0.05]], [[0.05, 0.0], [0.0, 0.05]]];
    pub const FW_OF_WEIGHT: [Option<usize>; N_WEIGHTS] = [Some(0), Some(1)];
    // `schedule` keeps `|q1| ≤ 2 · 1` (gain times the largest rule), `qu` nominal (1): the
    // tightest entry is `f[0]`, `(2 + 1)·(2 + 0.15 + 0.05) L = 6.6 L`.
    pub const INPUT_LIMIT: f64 = f64::MAX / 1024.0 / 6.6;

    const GRADIENT_SPANS: [usize; N_WEIGHTS] = [N_VAR; N_WEIGHTS];

    // The sums start from zero weights (`lower::nominal`: two weights, one of them scheduled);
    // `nominal` below runs the same template started from the nominal weights.
    const H_START: [[f64; N_VAR]; N_VAR] = H_CONST;
    fn add_start_gradient(_f: &mut [f64; N_VAR], _input: &Input) {}
    fn weight_step(weights: &[f64; N_WEIGHTS], k: usize) -> Option<f64> {
        weights.get(k).copied()
    }

    fn add_preview_to_gradient(g: &mut [f64; N_VAR], k: usize, input: &Input) {
        if let Some(basis) = FW_OF_WEIGHT
            .get(k)
            .copied()
            .flatten()
            .and_then(|j| FW_BASIS_COLUMNS.get(j))
        {
            qp::add_columns_times(basis, &input.preview, g);
        }
    }

    pub const ROW_C: [f64; NX] = [1.0];
    pub const ROW_D: f64 = 0.0;
    pub const ROW_SETS: usize = 3;
    pub const ROW_PEAKS: [f64; ROW_SETS] = [-1.0, 0.0, 1.0];
    pub const ROW_WIDTH: f64 = 1.0;
    pub const COL_C: [f64; NX] = [0.0];
    pub const COL_D: f64 = 1.0;
    pub const COL_SETS: usize = 2;
    pub const COL_PEAKS: [f64; COL_SETS] = [-1.0, 1.0];
    pub const COL_WIDTH: f64 = 2.0;
    pub const N_TABLES: usize = 1;
    pub const TABLE_WEIGHTS: [usize; N_TABLES] = [0];
    pub const TABLE_GAINS: [f64; N_TABLES] = [2.0];
    pub const TABLES: [[[f64; COL_SETS]; ROW_SETS]; N_TABLES] =
        [[[0.5, 1.0], [0.5, 0.5], [1.0, 0.25]]];

    include!("fuzzy.rs");
    include!("scheduled.rs");

    #[cfg(test)]
    mod solver_cost_tests {
        use super::*;

        #[test]
        fn the_solver_cost_is_the_lower_triangle_of_qp_data_bit_for_bit() {
            for k in 0..50 {
                let t = k as f64;
                let input = Input {
                    x: [0.3 * (t * 0.7).sin()],
                    u_prev: (t * 1.3).cos(),
                    preview: [0.1 * t, -0.05 * t],
                };
                let weights = [0.2 + 0.1 * t, 3.0 - 0.05 * t];
                let QpData { h, f, .. } = qp_data(&input, &weights);
                let (mut h_lower, mut f_solver) = (H_START, F_CONST);
                add_solver_cost(&input, &weights, &mut h_lower, &mut f_solver);
                for i in 0..N_VAR {
                    assert_eq!(f_solver[i].to_bits(), f[i].to_bits());
                    for j in 0..=i {
                        assert_eq!(h_lower[i][j].to_bits(), h[i][j].to_bits(), "{i},{j}");
                    }
                }
            }
        }
    }

    /// The same design started from the nominal weights `[1, 1]` (`lower::nominal`): its
    /// sums `H_NOMINAL = H_CONST + H_0 + H_1` and the nominal maps, by hand.
    pub mod nominal {
        use super::*;

        fn weight_step(weights: &[f64; N_WEIGHTS], k: usize) -> Option<f64> {
            let q = weights.get(k)? - NOMINAL_WEIGHTS.get(k)?;
            if q == 0.0 { None } else { Some(q) }
        }
        pub const H_NOMINAL: [[f64; N_VAR]; N_VAR] = [[2.0, 0.5], [0.5, 1.0]];
        const H_START: [[f64; N_VAR]; N_VAR] = H_NOMINAL;
        pub const FX_NOMINAL: [[f64; NX]; N_VAR] = [[4.0], [1.0]];
        pub const FU_NOMINAL: [f64; N_VAR] = [0.3, 0.1];
        pub const FW_NOMINAL_COLUMNS: [[f64; N_MOVES]; NP] = [[0.1, 0.0], [0.0, 0.1]];
        const NOMINAL_GRADIENT_SPAN: usize = N_VAR;

        fn add_start_gradient(f: &mut [f64; N_VAR], input: &Input) {
            let mut g = [0.0; N_VAR];
            for i in 0..NOMINAL_GRADIENT_SPAN.min(N_VAR) {
                g[i] = FU_NOMINAL[i] * input.u_prev;
            }
            qp::add_leading_rows_times(&FX_NOMINAL, &input.x, &mut g, NOMINAL_GRADIENT_SPAN);
            qp::add_columns_times(&FW_NOMINAL_COLUMNS, &input.preview, &mut g);
            for i in 0..NOMINAL_GRADIENT_SPAN.min(N_VAR) {
                f[i] += g[i];
            }
        }

        include!("fuzzy.rs");
        include!("scheduled.rs");

        #[cfg(test)]
        mod tests {
            use super::*;

            fn input(t: f64) -> Input {
                Input {
                    x: [0.3 * (t * 0.7).sin()],
                    u_prev: (t * 1.3).cos(),
                    preview: [0.1 * t, -0.05 * t],
                }
            }

            #[test]
            fn the_nominal_start_gives_the_qp_of_the_zero_start() {
                for k in 0..60 {
                    let t = k as f64;
                    let inp = input(t);
                    // every third step keeps a weight nominal, which the sums skip
                    let weights = match k % 3 {
                        0 => [0.2 + 0.1 * t, 1.0],
                        1 => [1.0, 3.0 - 0.05 * t],
                        _ => [0.2 + 0.1 * t, 3.0 - 0.05 * t],
                    };
                    let a = qp_data(&inp, &weights);
                    let b = super::super::qp_data(&inp, &weights);
                    for i in 0..N_VAR {
                        let scale = 1.0 + b.f[i].abs();
                        assert!((a.f[i] - b.f[i]).abs() <= 1e-14 * scale, "f[{i}] at {k}");
                        for j in 0..N_VAR {
                            let scale = 1.0 + b.h[i][j].abs();
                            let d = (a.h[i][j] - b.h[i][j]).abs();
                            assert!(d <= 1e-14 * scale, "h[{i}][{j}] at {k}");
                        }
                    }
                    let (mut h_lower, mut f_solver) = (H_START, F_CONST);
                    add_solver_cost(&inp, &weights, &mut h_lower, &mut f_solver);
                    for i in 0..N_VAR {
                        assert_eq!(f_solver[i].to_bits(), a.f[i].to_bits());
                        for j in 0..=i {
                            assert_eq!(h_lower[i][j].to_bits(), a.h[i][j].to_bits());
                        }
                    }
                    let u = Controller::new().step_with_weights(&inp, &weights).u;
                    let v = super::super::Controller::new()
                        .step_with_weights(&inp, &weights)
                        .u;
                    assert!((u - v).abs() <= 1e-12, "u at {k}: {u} vs {v}");
                }
            }

            #[test]
            fn at_the_nominal_weights_the_start_is_the_whole_sum() {
                // every weight skipped: H is H_NOMINAL, f the nominal maps' product alone
                let inp = input(2.0);
                let d = qp_data(&inp, &NOMINAL_WEIGHTS);
                assert_eq!(d.h, H_NOMINAL);
                let mut f = F_CONST;
                add_start_gradient(&mut f, &inp);
                assert_eq!(d.f, f);
                let step = Controller::new().step(&input(0.5));
                let reference = super::super::Controller::new().step(&input(0.5));
                assert_eq!(step.weights, reference.weights);
                assert!((step.u - reference.u).abs() <= 1e-12);
            }
        }
    }
}

#[cfg(test)]
#[path = "harness_tests.rs"]
mod tests;

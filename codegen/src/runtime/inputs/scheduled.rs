// Overlay of `runtime/scheduled.rs` for a plant with `NU > 1` inputs (see
// `inputs/shared.rs`): each `FU_BASIS[k]` is `N_VAR × NU`.

/// `g = FU_BASIS[k]·u(k−1) + FX_BASIS[k]·x (+ Fw_k·W)`, each entry summed in that order, over
/// the rows `0..GRADIENT_SPANS[k]` (zero beyond).
fn gradient_basis(k: usize, input: &Input) -> [f64; N_VAR] {
    let mut g = [0.0; N_VAR];
    if let (Some(fu), Some(fx), Some(&span)) = (FU_BASIS.get(k), FX_BASIS.get(k), GRADIENT_SPANS.get(k)) {
        qp::add_leading_rows_times(fu, &input.u_prev, &mut g, span);
        qp::add_leading_rows_times(fx, &input.x, &mut g, span);
        add_preview_to_gradient(&mut g, k, input);
    }
    g
}

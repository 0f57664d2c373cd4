// Overlay of `runtime/fixed.rs` for a plant with `NU > 1` inputs (see `inputs/shared.rs`):
// `FU` is `N_VAR × NU`.

/// `f = F_CONST + FU·u(k−1) + FX·x (+ FW·W)`, over the rows `0..GRADIENT_SPAN` (the others
/// are `F_CONST` exactly).
fn gradient(input: &Input) -> [f64; N_VAR] {
    let mut f = F_CONST;
    qp::add_leading_rows_times(&FU, &input.u_prev, &mut f, GRADIENT_SPAN);
    qp::add_leading_rows_times(&FX, &input.x, &mut f, GRADIENT_SPAN);
    add_preview_to_gradient(&mut f, input);
    f
}

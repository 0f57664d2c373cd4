//! The run-time templates of `src/runtime/`: ordinary Rust compiled and unit-tested inside
//! this crate (`runtime/harness.rs`), carried into the output item by item through syn. The
//! emitter adds only the constants and thin wrappers each template names in its header.
//! What does not depend on a design (the solver, `Status`, the helpers) is not a template:
//! it is the `synth-runtime` crate (`emit/runtime.rs`).

use proc_macro2::TokenStream;
use quote::quote;

use crate::error::CodegenError;

/// The `shared` module's logic: `bounds`, `finish`, `passive`, the solve-then-fall-back
/// `Solver`.
pub const SHARED: &str = include_str!("../runtime/shared.rs");
/// The fixed-weight controller (`mpc`): `qp_data`, `Controller::step`.
pub const FIXED: &str = include_str!("../runtime/fixed.rs");
/// The scheduled-weight controller (`tsfo_mpc`): `qp_data`, `step`, `step_with_weights`.
pub const SCHEDULED: &str = include_str!("../runtime/scheduled.rs");
/// The T–S fuzzy layer: `schedule`.
pub const FUZZY: &str = include_str!("../runtime/fuzzy.rs");

/// The items of a template (inner attributes and docs included), as tokens.
pub fn items(source: &str) -> Result<TokenStream, CodegenError> {
    let file = syn::parse_file(source).map_err(|e| CodegenError::Syntax(e.to_string()))?;
    let attrs = &file.attrs;
    let items = &file.items;
    Ok(quote! {
        #(#attrs)*
        #(#items)*
    })
}

//! Items every generated file shares: the step status and the private helpers, from the
//! templates `runtime/status.rs` and `runtime/support.rs`.

use proc_macro2::TokenStream;

use super::template;
use crate::error::CodegenError;

/// `pub enum Status` (synth/MATH.md, "Generated-controller behaviour").
pub fn status() -> Result<TokenStream, CodegenError> {
    template::items(template::STATUS)
}

/// Private helpers used by the controller modules: `clamp_input`, `all_finite`.
pub fn support() -> Result<TokenStream, CodegenError> {
    template::items(template::SUPPORT)
}

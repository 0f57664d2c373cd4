//! The emitted `qp` module: the dual active-set solver of `src/runtime/qp.rs`, which is
//! ordinary Rust compiled and unit-tested inside this crate, carried over item by item.

use proc_macro2::TokenStream;
use quote::quote;

use super::template;
use crate::error::CodegenError;

/// `pub mod qp { … }`.
pub fn module() -> Result<TokenStream, CodegenError> {
    let body = template::items(template::QP)?;
    Ok(quote! {
        pub mod qp {
            #body
        }
    })
}

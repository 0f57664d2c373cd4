//! The emitted `qp` module: the dual active-set solver of `src/runtime/qp.rs`, which is
//! ordinary Rust compiled and unit-tested inside this crate, carried over item by item.

use proc_macro2::TokenStream;
use quote::quote;

use crate::error::CodegenError;

/// Source of the solver; the same text is compiled into this crate's tests.
const SOURCE: &str = include_str!("../runtime/qp.rs");

/// `pub mod qp { … }`.
pub fn module() -> Result<TokenStream, CodegenError> {
    let file = syn::parse_file(SOURCE).map_err(|e| CodegenError::Syntax(e.to_string()))?;
    let attrs = &file.attrs;
    let items = &file.items;
    Ok(quote! {
        pub mod qp {
            #(#attrs)*
            #(#items)*
        }
    })
}

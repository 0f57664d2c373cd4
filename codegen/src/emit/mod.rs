//! The emitter: one IR in, one token stream (the whole generated file) out.

mod common;
mod fuzzy;
mod header;
mod lqr;
mod mpc;
mod qp;
mod shared;
mod template;

pub use header::generated_line;

use proc_macro2::{Ident, TokenStream};
use quote::quote;

use crate::error::CodegenError;
use crate::ir::{Ir, Signal};

/// The tokens of the whole generated file, in a fixed order: docs, `Status`, private helpers,
/// `qp`, `lqr`, `shared`, then the MPC modules in IR order.
pub fn file(ir: &Ir) -> Result<TokenStream, CodegenError> {
    ident(&ir.name)?;
    let docs = header::file_docs(ir);
    let status = common::status()?;
    let any_controller = ir.lqr.is_some() || !ir.mpc.is_empty();
    let support = if any_controller {
        common::support()?
    } else {
        TokenStream::new()
    };
    let qp = if ir.mpc.is_empty() {
        TokenStream::new()
    } else {
        qp::module()?
    };
    let lqr = match &ir.lqr {
        Some(lqr) => lqr::module(lqr, &ir.model)?,
        None => TokenStream::new(),
    };
    shared::check_same_layout(&ir.mpc)?;
    let shared = match ir.mpc.first() {
        Some(layout) => shared::module(layout, &ir.model)?,
        None => TokenStream::new(),
    };
    let mut names = Vec::new();
    let mut mpcs = Vec::new();
    for m in &ir.mpc {
        if names.contains(&m.kind) {
            return Err(CodegenError::Invalid(format!(
                "two generated modules are named `{}`",
                m.module_name()
            )));
        }
        names.push(m.kind);
        mpcs.push(mpc::module(m)?);
    }
    Ok(quote! {
        #docs
        // Index loops mirror the math (and the sizes are consts, so some slack loops are
        // empty for a spec without soft constraints).
        #![allow(clippy::needless_range_loop, clippy::reversed_empty_ranges)]
        #status
        #support
        #qp
        #lqr
        #shared
        #(#mpcs)*
    })
}

/// `name` as an identifier, refusing keywords and non-identifiers.
pub fn ident(name: &str) -> Result<Ident, CodegenError> {
    syn::parse_str::<Ident>(name).map_err(|_| CodegenError::Ident(name.to_string()))
}

/// `#[doc = "…"]` attributes, one per line of `text` (prettyplease prints them as `///`).
pub fn doc_lines(text: &str) -> TokenStream {
    let lines = text.lines().map(|l| format!(" {l}").trim_end().to_string());
    quote! { #(#[doc = #lines])* }
}

/// `#![doc = "…"]` inner attributes, one per line of `text` (printed as `//!`).
pub fn inner_doc_lines(text: &str) -> TokenStream {
    let lines = text.lines().map(|l| format!(" {l}").trim_end().to_string());
    quote! { #(#![doc = #lines])* }
}

/// `` `name` (unit), … `` of a list of signals, for docs.
pub fn signal_list(signals: &[Signal]) -> String {
    let items: Vec<String> = signals
        .iter()
        .map(|s| match &s.unit {
            Some(unit) => format!("`{}` ({unit})", s.name),
            None => format!("`{}`", s.name),
        })
        .collect();
    items.join(", ")
}

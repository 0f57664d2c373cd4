//! Code generation: the controller [`ir::Ir`] in, standalone `no_std` Rust out.
//!
//! Pipeline: IR → `proc_macro2::TokenStream` (built with `quote`) →
//! `syn::File` → `prettyplease`. Generation is a pure function; the `synth`
//! CLI and [`build`](crate) helpers do the I/O.

pub mod ir;

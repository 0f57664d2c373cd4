//! Code generation: the controller [`ir::Ir`] in, standalone `no_std` Rust out.
//!
//! Pipeline: IR → `proc_macro2::TokenStream` (built with `quote`) → `syn::File` →
//! `prettyplease` → matrix rows joined one per line ([`literal::rows_on_one_line`]). Every
//! number comes from the IR; what does not depend on a design (the solver, `Status`, the
//! controller interface) is the `synth-runtime` crate, which the module calls or, with
//! `[codegen] runtime = "inline"`, carries as its `runtime` module; the controller logic comes
//! from the templates in `src/runtime/` (real Rust, compiled and unit-tested here through
//! `runtime/harness.rs`, copied item by item through syn). [`generate`] is a pure function; [`write_if_changed`] and
//! [`register_module`] are the small I/O helpers the `synth build` CLI uses. The emitted
//! module's API is described in `codegen/API.md`.
//!
//! ```no_run
//! # fn demo(ir: &codegen::ir::Ir) -> Result<(), Box<dyn std::error::Error>> {
//! let code = codegen::generate(ir)?;
//! let path = format!("generated/src/{}.rs", ir.name);
//! codegen::write_if_changed(&path, &code)?;
//! let lib = std::fs::read_to_string("generated/src/lib.rs")?;
//! codegen::write_if_changed("generated/src/lib.rs", &codegen::register_module(&lib, &ir.name))?;
//! # Ok(()) }
//! ```

mod emit;
mod error;
pub mod free_response;
pub mod input_limit;
pub mod ir;
pub mod literal;
mod module;
pub mod precision;
pub mod slack_screen;

#[cfg(test)]
#[path = "runtime/harness.rs"]
#[allow(dead_code, clippy::needless_range_loop, clippy::reversed_empty_ranges)]
mod runtime_harness;

pub use error::CodegenError;
pub use module::{DirLock, LOCK_FILE, generated_from, lock_dir, register_module, write_if_changed};

/// The whole generated file for one spec: the `@generated` header line, then the
/// prettyplease-formatted module. The same IR always gives the same bytes.
pub fn generate(ir: &ir::Ir) -> Result<String, CodegenError> {
    let body = format_tables_deferred(ir, Ok)?;
    Ok(format!("{}\n{body}", emit::generated_line(ir)))
}

/// The same module wrapped as `pub mod <name> { … }`, for `include!` from a
/// build script's `OUT_DIR` (an included file cannot start with inner `//!`
/// docs, a module block can).
pub fn generate_for_include(ir: &ir::Ir) -> Result<String, CodegenError> {
    let name = emit::ident(&ir.name)?;
    let body = format_tables_deferred(ir, |inner| wrap_in_module(&name, inner))?;
    Ok(format!("{}\n{body}", emit::generated_line(ir)))
}

fn wrap_in_module(name: &proc_macro2::Ident, inner: syn::File) -> Result<syn::File, CodegenError> {
    let attrs = &inner.attrs;
    let items = &inner.items;
    syn::parse2(quote::quote! {
        pub mod #name {
            #(#attrs)*
            #(#items)*
        }
    })
    .map_err(|e| CodegenError::Syntax(e.to_string()))
}

/// The formatted module (`wrap` applied to the parsed file): large tables are held out of the
/// syntax tree and written into prettyplease's output afterwards, in the layout prettyplease
/// gives them ([`literal::insert_deferred`]); if that cannot be done, formatted whole.
fn format_tables_deferred(
    ir: &ir::Ir,
    wrap: impl Fn(syn::File) -> Result<syn::File, CodegenError>,
) -> Result<String, CodegenError> {
    match format_deferred_only(ir, &wrap)? {
        Some(done) => Ok(done),
        None => format_undeferred(ir, wrap),
    }
}

/// The deferred path alone: `None` where it gives up (a placeholder not found exactly once).
fn format_deferred_only(
    ir: &ir::Ir,
    wrap: impl Fn(syn::File) -> Result<syn::File, CodegenError>,
) -> Result<Option<String>, CodegenError> {
    let (file, tables) = literal::deferring(|| parse_file(ir));
    let text = literal::rows_on_one_line(&prettyplease::unparse(&wrap(file?)?));
    literal::insert_deferred(&text, &tables, ir.precision)
}

fn format_undeferred(
    ir: &ir::Ir,
    wrap: impl Fn(syn::File) -> Result<syn::File, CodegenError>,
) -> Result<String, CodegenError> {
    Ok(literal::rows_on_one_line(&prettyplease::unparse(&wrap(
        parse_file(ir)?,
    )?)))
}

/// The two ways [`generate`] (or, `for_include`, [`generate_for_include`]) can format a file,
/// for the tests that hold them equal: the deferred path alone (`None` where it would fall
/// back) and every table through the syntax tree (slower for large tables).
#[doc(hidden)]
pub fn generate_both_ways(
    ir: &ir::Ir,
    for_include: bool,
) -> Result<(Option<String>, String), CodegenError> {
    let name = emit::ident(&ir.name)?;
    let wrap = |inner: syn::File| {
        if for_include {
            wrap_in_module(&name, inner)
        } else {
            Ok(inner)
        }
    };
    let header = emit::generated_line(ir);
    let fast = format_deferred_only(ir, wrap)?.map(|body| format!("{header}\n{body}"));
    let slow = format!("{header}\n{}", format_undeferred(ir, wrap)?);
    Ok((fast, slow))
}

fn parse_file(ir: &ir::Ir) -> Result<syn::File, CodegenError> {
    let tokens = emit::file(ir)?;
    let mut file: syn::File =
        syn::parse2(tokens).map_err(|e| CodegenError::Syntax(e.to_string()))?;
    precision::apply(&mut file, ir.precision)?;
    if ir.runtime == ir::RuntimeForm::Inline {
        // after the `f32` pass: the run time is generic over the float type, and its `f64`
        // items stay `f64`
        file.items.push(emit::inline_runtime()?);
    }
    Ok(file)
}

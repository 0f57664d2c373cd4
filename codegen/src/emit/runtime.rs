//! How a generated file reaches its run time (`[codegen] runtime`): the `synth-runtime`
//! crate, or the same source copied into the file as its `runtime` module. Either way the
//! file's code names it `runtime` and takes from it `qp` (the solver), the helpers and
//! `Status`, so the two forms hold the same code and give the same bits.

use proc_macro2::TokenStream;
use quote::quote;

use crate::error::CodegenError;
use crate::ir::{Ir, RuntimeForm};

/// The `use` items at the top of the file: the run time itself (crate form: `use
/// synth_runtime as runtime;`, and a check that the crate is the revision this file was
/// generated for), then what the file's controllers use of it.
pub fn imports(ir: &Ir) -> TokenStream {
    let any_controller = ir.lqr.is_some() || !ir.mpc.is_empty();
    let crate_form = match ir.runtime {
        RuntimeForm::Crate => {
            let revision = synth_runtime::INTERFACE;
            let message = format!(
                "this module was generated for revision {revision} of synth-runtime's \
                 interface: regenerate it (synth build) or depend on the matching synth-runtime"
            );
            quote! {
                use synth_runtime as runtime;
                const _: () = assert!(runtime::INTERFACE == #revision, #message);
            }
        }
        RuntimeForm::Inline => TokenStream::new(),
    };
    let support = if any_controller {
        quote! { use runtime::support::{all_finite, clamp_input}; }
    } else {
        TokenStream::new()
    };
    let qp = if ir.mpc.is_empty() {
        TokenStream::new()
    } else {
        quote! { use runtime::qp; }
    };
    quote! {
        #crate_form
        #qp
        #support
        pub use runtime::Status;
    }
}

/// `pub mod runtime { … }`: the `synth-runtime` crate's source as one module — its root's
/// items, each `mod name;` replaced by that file's items (the crate's own attributes and
/// everything behind `#[cfg(…)]` left out).
pub fn inline_module() -> Result<syn::Item, CodegenError> {
    let parse = |name: &str, text: &str| {
        syn::parse_file(text)
            .map_err(|e| CodegenError::Syntax(format!("synth-runtime's {name}.rs: {e}")))
    };
    let file = |name: &str| {
        synth_runtime::SOURCE
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| *text)
            .ok_or_else(|| CodegenError::Invalid(format!("synth-runtime has no {name}.rs")))
    };
    let root = parse("lib", file("lib")?)?;
    let docs: Vec<&syn::Attribute> = root
        .attrs
        .iter()
        .filter(|a| a.path().is_ident("doc"))
        .collect();
    let mut items = Vec::new();
    for item in root.items {
        if item_attrs(&item).iter().any(|a| a.path().is_ident("cfg")) {
            continue;
        }
        match item {
            syn::Item::Mod(m) if m.content.is_none() => {
                let name = m.ident.to_string();
                let inner = parse(&name, file(&name)?)?;
                let (vis, ident, outer, inner_attrs, inner_items) =
                    (&m.vis, &m.ident, &m.attrs, &inner.attrs, &inner.items);
                items.push(quote! {
                    #(#outer)*
                    #vis mod #ident {
                        #(#inner_attrs)*
                        #(#inner_items)*
                    }
                });
            }
            other => items.push(quote! { #other }),
        }
    }
    syn::parse2(quote! {
        pub mod runtime {
            #(#docs)*
            #(#items)*
        }
    })
    .map_err(|e| CodegenError::Syntax(format!("the inline runtime: {e}")))
}

/// The outer attributes of the item kinds the runtime's root holds (none for others).
fn item_attrs(item: &syn::Item) -> &[syn::Attribute] {
    match item {
        syn::Item::Mod(i) => &i.attrs,
        syn::Item::Use(i) => &i.attrs,
        syn::Item::Const(i) => &i.attrs,
        syn::Item::Fn(i) => &i.attrs,
        syn::Item::Static(i) => &i.attrs,
        _ => &[],
    }
}

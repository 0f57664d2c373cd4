//! The spans of the lowering (`lower::sparsity`) as literals.

use proc_macro2::TokenStream;
use quote::quote;

use crate::literal::size;

/// `[[lo, hi], …]` as a literal.
pub fn spans_literal(spans: &[[usize; 2]]) -> TokenStream {
    let items = spans.iter().map(|[lo, hi]| {
        let (lo, hi) = (size(*lo), size(*hi));
        quote! { [#lo, #hi] }
    });
    quote! { [#(#items),*] }
}

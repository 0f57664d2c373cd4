//! The emitter: one IR in, one token stream (the whole generated file) out.

mod c_api;
mod estimator;
mod fuzzy;
mod header;
mod lqr;
mod mpc;
mod rows;
mod runtime;
mod shared;
mod sparsity;
mod template;
mod tracking;
mod wheelbase;

pub use header::{generated_line, header_spelling};
pub use runtime::inline_module as inline_runtime;

use proc_macro2::{Ident, TokenStream};
use quote::quote;

use crate::error::CodegenError;
use crate::ir::{Ir, Signal};
use lower::Lowered;

/// The tokens of the whole generated file, in a fixed order: docs, the run time's imports,
/// `lqr`, `shared`, the MPC modules in IR order, then the `estimator` (the inline run time, where asked for,
/// is appended after the `f32` pass: [`inline_runtime`]). Every number comes from `ir` or
/// from `lowered` (its tables, checked when they were lowered); nothing is computed here.
pub fn file(ir: &Ir, lowered: &Lowered) -> Result<TokenStream, CodegenError> {
    ident(&ir.name)?;
    let docs = header::file_docs(ir);
    let imports = runtime::imports(ir);
    let lqr = match &ir.lqr {
        Some(lqr) => lqr::module(lqr, &ir.model)?,
        None => TokenStream::new(),
    };
    let shared = match (ir.mpc.first(), &lowered.shared) {
        (Some(layout), Some(tables)) => shared::module(layout, &ir.model, tables)?,
        (None, None) => TokenStream::new(),
        _ => return Err(mismatch("shared")),
    };
    if ir.mpc.len() != lowered.controllers.len() {
        return Err(mismatch("the controller modules"));
    }
    let estimator = match &ir.estimator {
        Some(est) => estimator::module(est, &ir.model)?,
        None => TokenStream::new(),
    };
    let mut mpcs = Vec::new();
    for (m, tables) in ir.mpc.iter().zip(&lowered.controllers) {
        if m.kind != tables.kind {
            return Err(mismatch(m.module_name()));
        }
        mpcs.push(mpc::module(m, tables)?);
    }
    let c_api = if ir.c_api {
        c_api::module(&crate::c_api::CApi::of(ir)?)
    } else {
        TokenStream::new()
    };
    let wheelbase = match (&ir.wheelbase, ir.mpc.first()) {
        (Some(w), Some(m)) if m.preview => wheelbase::module(w, &ir.model)?,
        _ => TokenStream::new(),
    };
    Ok(quote! {
        #docs
        // Index loops mirror the math (and the sizes are consts, so some slack loops are
        // empty for a spec without soft constraints). The tables are `const` (usable in
        // `const` items, read by reference; one copy in the image, `verify/scripts/code_size.sh`),
        // however long the horizon makes them.
        #![allow(
            clippy::needless_range_loop,
            clippy::reversed_empty_ranges,
            clippy::large_const_arrays
        )]
        #imports
        #lqr
        #shared
        #(#mpcs)*
        #wheelbase
        #estimator
        #c_api
    })
}

/// Disturbances per preview step of controller `m` on `model` (1 without a preview).
pub fn preview_layout(m: &crate::ir::MpcIr, model: &crate::ir::DiscreteModel) -> usize {
    shared::PreviewLayout::of(m, model).nd
}

/// Lowered tables that are not those of the IR being printed.
fn mismatch(item: &str) -> CodegenError {
    CodegenError::Invalid(format!("{item}: the lowered tables are not this IR's"))
}

/// `name` as an identifier, refusing keywords and non-identifiers.
pub fn ident(name: &str) -> Result<Ident, CodegenError> {
    syn::parse_str::<Ident>(name).map_err(|_| CodegenError::Ident(name.to_string()))
}

/// `#[doc = "…"]` attributes, one per line of `text` (prettyplease prints them as `///`).
pub fn doc_lines(text: &str) -> TokenStream {
    let lines = guarded_lines(text);
    quote! { #(#[doc = #lines])* }
}

/// `#![doc = "…"]` inner attributes, one per line of `text` (printed as `//!`).
pub fn inner_doc_lines(text: &str) -> TokenStream {
    let lines = guarded_lines(text);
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

/// The lines of `text` as doc-attribute values that always print as line comments the
/// compiler accepts: every control character but the tab (a bare CR is a hard error in a
/// doc comment), and every bidirectional-override character (denied by rustc's
/// `text_direction_codepoint_in_comment`), becomes a space. Spec text is validated before it
/// gets here; this is the last line of defence for anything that reaches the docs.
fn guarded_lines(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| format!(" {}", neutralize(l)).trim_end().to_string())
        .collect()
}

/// Whether `c` must not reach a comment raw: a control character (the tab included), a line
/// or paragraph separator, or a bidirectional control — the set of `spec::text::is_unsafe`.
pub fn is_unsafe(c: char) -> bool {
    let bidi = matches!(
        c,
        '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}' | '\u{200E}' | '\u{200F}' | '\u{061C}'
    );
    c.is_control() || bidi || c == '\u{2028}' || c == '\u{2029}'
}

/// `text` with control (but the tab), line-separator and bidirectional-control characters
/// replaced by a space, so that it stays on one comment line and reads as it compiles.
pub fn neutralize(text: &str) -> String {
    text.chars()
        .map(|c| if c != '\t' && is_unsafe(c) { ' ' } else { c })
        .collect()
}

/// Untrusted free text (a spec's description) as Markdown that cannot run or break
/// anything. Plain prose (no two backticks or tildes in a row, no `<`, `>`, `[`, `]`, `\`,
/// `&`, no indented line; single backticks for inline code are fine) stays as it is;
/// anything else becomes a fenced `text` block (never compiled or run as a doctest, no
/// Markdown or HTML inside) whose fence is longer than any run of backticks in the text, so
/// no line of the text can close it.
pub fn verbatim_block(text: &str) -> String {
    let text = neutralize_lines(text);
    let plain = !text.contains(['<', '>', '[', ']', '\\', '&'])
        && !text.contains("``")
        && !text.contains("~~")
        && text.lines().all(|l| !l.starts_with([' ', '\t']));
    if plain {
        return format!("{text}\n");
    }
    let longest_run = text.split(|c| c != '`').map(str::len).max().unwrap_or(0);
    let fence = "`".repeat(longest_run.max(2) + 1);
    format!("{fence}text\n{text}\n{fence}\n")
}

/// [`neutralize`] on every line of `text`, lines joined by `\n`.
fn neutralize_lines(text: &str) -> String {
    text.lines().map(neutralize).collect::<Vec<_>>().join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The docs of an empty module holding `text`, as prettyplease prints them.
    fn printed(text: &str) -> String {
        let docs = inner_doc_lines(text);
        let file: syn::File = syn::parse2(quote! { #docs }).expect("docs parse");
        prettyplease::unparse(&file)
    }

    #[test]
    fn the_header_spells_any_path_on_one_line_and_reads_back() {
        let cases = [
            ("spec/a.toml", "spec/a.toml"),
            (
                "a\nb\u{202e}c\u{1b}[2J\td\u{2028}",
                "a\\u{a}b\\u{202e}c\\u{1b}[2J\\u{9}d\\u{2028}",
            ),
            ("back\\\\slash \\xff", "back\\\\slash \\xff"),
        ];
        for (path, spelled) in cases {
            assert_eq!(header_spelling(path), spelled);
            assert_eq!(header_spelling(spelled), spelled, "idempotent");
            let line = format!(
                "// @generated by synth from {}. Do not edit by hand.",
                header_spelling(path)
            );
            assert_eq!(line.lines().count(), 1, "{line:?}");
            assert_eq!(crate::generated_from(&line), Some(spelled));
            syn::parse_file(&line).expect("one comment line");
        }
    }

    #[test]
    fn control_and_bidi_characters_never_reach_a_comment() {
        let hostile = "a\rb\u{0}c\u{1b}[31m\u{202E}d\u{2066}e\u{2028}f\u{85}g\th";
        let out = printed(hostile);
        assert!(
            out.chars().all(|c| c == '\n'
                || c == '\t'
                || !(c.is_control() || c == '\u{202E}' || c == '\u{2066}' || c == '\u{2028}')),
            "{out:?}"
        );
        assert_eq!(out.lines().count(), 1, "one comment line: {out:?}");
        assert!(out.starts_with("//!"), "{out:?}");
        // What prettyplease printed is itself valid Rust.
        syn::parse_file(&out).expect("re-parses");
    }

    #[test]
    fn free_text_is_plain_or_fenced_so_that_nothing_closes_the_fence() {
        assert_eq!(
            verbatim_block("Quarter car (paper settings)."),
            "Quarter car (paper settings).\n"
        );
        let text = "x\n```rust\nfn main() {}\n```\n```` four ````";
        let block = verbatim_block(text);
        let lines: Vec<&str> = block.lines().collect();
        let fence = "`````"; // longer than the longest run (4)
        assert_eq!(lines[0], format!("{fence}text"));
        assert_eq!(*lines.last().unwrap(), fence);
        // No line in between is a closing fence (≥ 5 backticks alone).
        assert!(
            lines[1..lines.len() - 1]
                .iter()
                .all(|l| !l.trim().starts_with(fence))
        );
        assert_eq!(verbatim_block("the `vehicle` spec"), "the `vehicle` spec\n");
        // Indented lines, HTML and links are fenced too.
        for risky in [
            "``x``",
            "    indented",
            "<script>",
            "[link](x)",
            "~~~",
            "a & b",
            "back\\slash",
        ] {
            assert!(verbatim_block(risky).starts_with("```text\n"), "{risky}");
        }
    }
}

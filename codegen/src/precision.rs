//! The `f32` pass: the emitter always writes the `f64` controller (the design is computed in
//! `f64`); for [`Precision::F32`] this pass retypes the finished syntax tree: every `f64` type
//! becomes `f32`, every `f64`-suffixed constant is rounded to the nearest `f32` and printed
//! with the shortest `f32` literal that parses back to the same bits, and the solver
//! tolerances get the values of [`F32_TOLERANCES`] — in the constants and wherever the
//! templates' docs quote a tolerance's value — and the module docs list them. The run-time
//! templates are therefore the same source for both precisions, and the `f64` output is
//! untouched by this pass.

use proc_macro2::{Ident, Span};
use syn::visit_mut::{self, VisitMut};

use crate::error::CodegenError;
pub use crate::ir::Precision;

/// The tolerances that depend on the float type, by constant name: `(name, f64, f32)`.
///
/// The `f64` values are the templates' own (`runtime/qp.rs`, `runtime/shared.rs`,
/// `emit/shared.rs`; a unit test keeps them equal). They sit 10⁵–10⁷ ulps above `f64`
/// rounding (ε = 2.2e-16) and below `f32`'s (ε = 1.2e-7): in `f32` a primal slack or a
/// working-set pivot of a well-scaled QP carries rounding error of a few `n·ε ≈ 1e-6`, so
/// with the `f64` values the solver would call rounding noise infeasibility, add dependent
/// constraints, or never meet its stop test. The `f32` values keep one to two decades of
/// headroom above that noise (`n ≤ 30` variables, rows normalized to a largest entry of 1):
///
/// - `PRIMAL_TOL` 1e-5 (≈ 84 ε₃₂): a normalized row may be violated by this much;
/// - `PIVOT_TOL` 1e-5: a pivot below `1e-5 · Mᵣᵣ` marks a dependent constraint (the pivot's
///   relative rounding error is ≈ `n·ε₃₂` ≤ 4e-6);
/// - `SLACK_TOL` 1e-5: a slack above it flags a softened constraint (same scale as
///   `PRIMAL_TOL`, the accuracy the slack is solved to);
/// - `BOX_KKT_TOL` 1e-3: the relative KKT residual the fallback's answer must meet
///   (`n·ε₃₂·κ(H)` for κ up to ≈ 1e3, the bound `synth check` enforces below);
/// - `BOX_TOL` 1e-6 (≈ 8 ε₃₂): the coordinate-descent stop test, which must sit above the
///   rounding of one sweep or the descent only stops at its iteration bound.
pub const F32_TOLERANCES: [(&str, f64, f32); 5] = [
    ("PRIMAL_TOL", 1e-9, 1e-5),
    ("PIVOT_TOL", 1e-10, 1e-5),
    ("SLACK_TOL", 1e-9, 1e-5),
    ("BOX_KKT_TOL", 1e-6, 1e-3),
    ("BOX_TOL", 1e-12, 1e-6),
];

/// Retype `file` for `precision` (nothing to do for `F64`).
pub fn apply(file: &mut syn::File, precision: Precision) -> Result<(), CodegenError> {
    if precision == Precision::F64 {
        return Ok(());
    }
    let mut pass = ToF32 { error: None };
    // The items only: the file's own docs carry design figures (diagnostics), not templates.
    for item in &mut file.items {
        pass.visit_item_mut(item);
    }
    let last_doc = file
        .attrs
        .iter()
        .rposition(|a| a.path().is_ident("doc"))
        .map_or(0, |i| i + 1);
    let line = format!(" Run time in `f32`: {}.", tolerance_list());
    let doc: syn::Attribute = syn::parse_quote!(#![doc = #line]);
    let blank: syn::Attribute = syn::parse_quote!(#![doc = ""]);
    file.attrs.splice(last_doc..last_doc, [blank, doc]);
    match pass.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// `x` rounded to `f32` as a literal token (`1.5f32`), refusing values outside `f32` range.
pub fn f32_literal(x: f64) -> Result<syn::LitFloat, CodegenError> {
    let y = x as f32;
    if !y.is_finite() {
        return Err(CodegenError::NonFinite {
            what: "a constant rounded to f32".to_string(),
            value: format!("{x:e} (outside the f32 range ±3.4e38)"),
        });
    }
    Ok(syn::LitFloat::new(
        &format!("{:?}f32", y.abs()),
        Span::call_site(),
    ))
}

/// `PRIMAL_TOL = 1e-5, …`: the `f32` tolerances, for the module docs.
fn tolerance_list() -> String {
    let list: Vec<String> = F32_TOLERANCES
        .iter()
        .map(|(name, _, v)| format!("`{name}` = {v:e}"))
        .collect();
    list.join(", ")
}

/// `text` with every tolerance value quoted as a whole number token (`1e-9`) replaced by
/// its `f32` value, for the values that belong to tolerances with one `f32` value.
pub fn f32_doc(text: &str) -> String {
    let value_of = |token: &str| {
        let mut found = None;
        for (_, v64, v32) in F32_TOLERANCES {
            if format!("{v64:e}") == token {
                match found {
                    Some(v) if v != v32 => return None,
                    _ => found = Some(v32),
                }
            }
        }
        found
    };
    let is_number_char = |c: char| c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+');
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        let before = rest[..start].chars().next_back();
        let len = rest[start..]
            .find(|c: char| !is_number_char(c))
            .unwrap_or(rest.len() - start);
        let token = rest[start..start + len].trim_end_matches(['.', '-', '+']);
        let len = token.len();
        out.push_str(&rest[..start]);
        let standalone = !before.is_some_and(|c| c.is_alphanumeric() || c == '.' || c == '_');
        match value_of(token).filter(|_| standalone) {
            Some(v) => out.push_str(&format!("{v:e}")),
            None => out.push_str(token),
        }
        rest = &rest[start + len..];
    }
    out.push_str(rest);
    out
}

struct ToF32 {
    error: Option<CodegenError>,
}

impl VisitMut for ToF32 {
    fn visit_ident_mut(&mut self, i: &mut Ident) {
        if i == "f64" {
            *i = Ident::new("f32", i.span());
        }
    }

    fn visit_lit_float_mut(&mut self, lit: &mut syn::LitFloat) {
        if lit.suffix() != "f64" {
            return;
        }
        match lit
            .base10_parse::<f64>()
            .map_err(|e| CodegenError::Syntax(e.to_string()))
        {
            Ok(x) => match f32_literal(x) {
                Ok(new) => *lit = new,
                Err(e) => {
                    self.error.get_or_insert(e);
                }
            },
            Err(e) => {
                self.error.get_or_insert(e);
            }
        }
    }

    fn visit_attribute_mut(&mut self, attr: &mut syn::Attribute) {
        if !attr.path().is_ident("doc") {
            return;
        }
        if let syn::Meta::NameValue(nv) = &mut attr.meta
            && let syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &mut nv.value
        {
            let text = f32_doc(&s.value());
            *s = syn::LitStr::new(&text, s.span());
        }
    }

    fn visit_item_const_mut(&mut self, item: &mut syn::ItemConst) {
        visit_mut::visit_item_const_mut(self, item);
        if let Some((_, _, value)) = F32_TOLERANCES.iter().find(|(n, _, _)| item.ident == *n) {
            let lit = syn::LitFloat::new(&format!("{value:e}"), Span::call_site());
            *item.expr = syn::Expr::Lit(syn::ExprLit {
                attrs: Vec::new(),
                lit: syn::Lit::Float(lit),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The solver's tolerances in the table are the run time's (`synth_runtime::Real`), in
    /// both columns.
    #[test]
    fn the_solver_tolerances_are_the_runtimes() {
        use synth_runtime::Real;
        let runtime = [
            ("PRIMAL_TOL", f64::PRIMAL_TOL, f32::PRIMAL_TOL),
            ("PIVOT_TOL", f64::PIVOT_TOL, f32::PIVOT_TOL),
            ("BOX_TOL", f64::BOX_TOL, f32::BOX_TOL),
        ];
        for (name, v64, v32) in runtime {
            let row = F32_TOLERANCES.iter().find(|(n, _, _)| *n == name);
            assert_eq!(row, Some(&(name, v64, v32)), "{name}");
        }
    }

    /// The `f64` column of the table's other rows is what the templates and the emitter write.
    #[test]
    fn f64_tolerances_match_the_templates() {
        let sources = [
            include_str!("runtime/shared.rs"),
            include_str!("emit/shared.rs"),
        ]
        .join("\n");
        for (name, f64_value, _) in F32_TOLERANCES {
            if ["PRIMAL_TOL", "PIVOT_TOL", "BOX_TOL"].contains(&name) {
                continue;
            }
            let found = sources.lines().find_map(|l| {
                let rest = l
                    .trim()
                    .strip_prefix(&format!("pub const {name}: f64 = "))
                    .or_else(|| l.trim().strip_prefix(&format!("const {name}: f64 = ")))?;
                rest.trim_end_matches(';')
                    .trim_end_matches("f64")
                    .parse::<f64>()
                    .ok()
            });
            assert_eq!(found, Some(f64_value), "{name}");
        }
    }

    #[test]
    fn retypes_types_literals_and_tolerances() {
        let mut file: syn::File = syn::parse_str(
            "pub const PRIMAL_TOL: f64 = 1e-9; pub const K: [f64; 2] = [0.1f64, -3e40f64 * 0.0];",
        )
        .unwrap();
        assert!(matches!(
            apply(&mut file, Precision::F32),
            Err(CodegenError::NonFinite { .. })
        ));
        let mut file: syn::File = syn::parse_str(
            "pub const PRIMAL_TOL: f64 = 1e-9; pub const K: [f64; 2] = [0.1f64, -2.5f64];",
        )
        .unwrap();
        apply(&mut file, Precision::F32).unwrap();
        let text = prettyplease::unparse(&file);
        assert!(text.contains("pub const PRIMAL_TOL: f32 = 1e-5;"), "{text}");
        assert!(text.contains("[0.1f32, -2.5f32]"), "{text}");
        assert!(!text.contains("f64"), "{text}");
    }

    /// The docs' tolerance values become the `f32` ones; other numbers stay.
    #[test]
    fn doc_values_follow_the_precision() {
        assert_eq!(
            f32_doc("every slack is ≤ 1e-9 (x), a slack > 1e-9."),
            "every slack is ≤ 1e-5 (x), a slack > 1e-5."
        );
        assert_eq!(f32_doc("pivot 1e-10, box 1e-12"), "pivot 1e-5, box 1e-6");
        for same in [
            "1e-90", "21e-9", "x1e-9", "8.99e-16", "1.5e-9", "1e-8", "v1.0",
        ] {
            assert_eq!(f32_doc(same), same);
        }
        let mut file: syn::File = syn::parse_str(
            "//! Head 1e-9.
/// A slack ≤ 1e-9.
pub enum S { A }",
        )
        .unwrap();
        apply(&mut file, Precision::F32).unwrap();
        let text = prettyplease::unparse(&file);
        assert!(text.contains("/// A slack ≤ 1e-5."), "{text}");
        assert!(
            text.contains("//! Head 1e-9."),
            "the file's own docs are kept: {text}"
        );
        assert!(text.contains("`PRIMAL_TOL` = 1e-5"), "{text}");
    }

    /// The printed `f32` literal is the shortest that parses back to the rounded value.
    #[test]
    fn f32_literals_round_trip() {
        for x in [
            0.1,
            1.0 / 3.0,
            168e6,
            1e-30,
            3000.0,
            123456.789,
            f64::from(f32::MAX),
        ] {
            let lit = f32_literal(x).unwrap();
            assert_eq!(lit.base10_parse::<f32>().unwrap(), x as f32, "{x}");
        }
        assert!(f32_literal(1e39).is_err());
    }
}

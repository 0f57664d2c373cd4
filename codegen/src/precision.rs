//! The `f32` pass: the emitter always writes the `f64` controller (the design is computed in
//! `f64`); for [`Precision::F32`] this pass retypes the finished syntax tree: every `f64` type
//! becomes `f32`, every `f64`-suffixed constant is rounded to the nearest `f32` and printed
//! with the shortest `f32` literal that parses back to the same bits, and the solver
//! tolerances get the values of [`F32_TOLERANCES`]. The run-time templates are therefore the
//! same source for both precisions, and the `f64` output is untouched by this pass.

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
    pass.visit_file_mut(file);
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

    /// The `f64` column of the table is what the templates and the emitter write.
    #[test]
    fn f64_tolerances_match_the_templates() {
        let sources = [
            include_str!("runtime/qp.rs"),
            include_str!("runtime/shared.rs"),
            include_str!("emit/shared.rs"),
        ]
        .join("\n");
        for (name, f64_value, _) in F32_TOLERANCES {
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

//! Numbers and matrices as Rust literals: one helper for every float, explicit `f64`
//! suffix, round-trip exact, non-finite values refused.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use crate::error::CodegenError;
use crate::ir::Matrix;

/// `x` as a Rust expression of type `f64` (`1e-5f64`, `-0.25f64`, `3000.0f64`).
///
/// Uses the shortest representation that parses back to the same bits (`{:?}` of `f64`),
/// so the generated constant equals the IR value exactly; `what` names the value in the
/// error for NaN and infinities.
pub fn float(x: f64, what: &str) -> Result<TokenStream, CodegenError> {
    if !x.is_finite() {
        return Err(CodegenError::NonFinite {
            what: what.to_string(),
            value: format!("{x}"),
        });
    }
    let text = format!("{:?}f64", x.abs());
    let literal: Literal = text
        .parse()
        .map_err(|_| CodegenError::Syntax(format!("bad float literal `{text}`")))?;
    Ok(if x.is_sign_negative() {
        quote! { -#literal }
    } else {
        quote! { #literal }
    })
}

/// `[a, b, …]` from a slice.
pub fn vector(values: &[f64], what: &str) -> Result<TokenStream, CodegenError> {
    let items = values
        .iter()
        .enumerate()
        .map(|(i, &v)| float(v, &format!("{what}[{i}]")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(quote! { [#(#items),*] })
}

/// `[[…], …]` from a row-major matrix, after checking it is `rows × cols`.
pub fn matrix(
    m: &Matrix,
    rows: usize,
    cols: usize,
    what: &str,
) -> Result<TokenStream, CodegenError> {
    check_shape(m, rows, cols, what)?;
    let items = (0..rows)
        .map(|i| vector(m.row(i), &format!("{what}[{i}]")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(quote! { [#(#items),*] })
}

/// A column vector (`n × 1` matrix) as `[…]`.
pub fn column(m: &Matrix, rows: usize, what: &str) -> Result<TokenStream, CodegenError> {
    check_shape(m, rows, 1, what)?;
    vector(&m.data, what)
}

/// Refuse a matrix whose declared or stored size is not `rows × cols`.
pub fn check_shape(m: &Matrix, rows: usize, cols: usize, what: &str) -> Result<(), CodegenError> {
    if m.rows == rows && m.cols == cols && m.data.len() == rows * cols {
        Ok(())
    } else {
        Err(CodegenError::Shape {
            what: what.to_string(),
            rows: m.rows,
            cols: m.cols,
            len: m.data.len(),
            expected_rows: rows,
            expected_cols: cols,
        })
    }
}

/// `n` as an unsuffixed `usize` literal.
pub fn size(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// `text` (prettyplease output) with every matrix row on one line: a line holding only `[`,
/// followed by lines holding one float literal each (`-0.5f64,` or `-0.5f32,`) and a closing `]` / `],`, is
/// joined into `[a, b, …],` at the same indentation. Nothing else changes.
pub fn rows_on_one_line(text: &str) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let is_number = |l: &str| {
        let t = l.trim();
        let n = t.strip_suffix("f64,").or_else(|| t.strip_suffix("f32,"));
        n.is_some_and(|n| {
            !n.is_empty() && n.chars().all(|c| c.is_ascii_digit() || ".-+e".contains(c))
        })
    };
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if line.trim() == "[" {
            let mut j = i + 1;
            while j < lines.len() && is_number(lines[j]) {
                j += 1;
            }
            let close = lines.get(j).map(|l| l.trim());
            if j > i + 1 && matches!(close, Some("]") | Some("],")) {
                let indent = &line[..line.len() - line.trim_start().len()];
                let items: Vec<&str> = lines[i + 1..j]
                    .iter()
                    .map(|l| l.trim().trim_end_matches(','))
                    .collect();
                let tail = close.unwrap_or("]").trim_start_matches(']');
                out.push_str(&format!("{indent}[{}]{tail}\n", items.join(", ")));
                i = j + 1;
                continue;
            }
        }
        out.push_str(line);
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parse the emitted text back the way rustc would read it.
    fn parse_back(x: f64) -> f64 {
        let text = float(x, "x").unwrap().to_string().replace(' ', "");
        let (sign, body) = match text.strip_prefix('-') {
            Some(rest) => (-1.0, rest),
            None => (1.0, text.as_str()),
        };
        let digits = body.strip_suffix("f64").expect("explicit f64 suffix");
        sign * digits.parse::<f64>().expect("valid float")
    }

    #[test]
    fn round_trips_exactly() {
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-5,
            0.1,
            1.0 / 3.0,
            3000.0,
            185_000.0,
            1e16,
            1e300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            -2.5e-12,
        ];
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..10_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            if x.is_finite() {
                values.push(x);
            }
        }
        for x in values {
            assert_eq!(parse_back(x).to_bits(), x.to_bits(), "{x:?}");
        }
    }

    #[test]
    fn literals_are_valid_rust() {
        for x in [1e-5, -1e-5, 1e16, 0.5, -7.0] {
            let tokens = float(x, "x").unwrap();
            let expr: syn::Expr = syn::parse2(tokens.clone()).expect("parses");
            let text = quote! { #expr }.to_string();
            assert!(text.contains("f64"), "{text}");
        }
        assert_eq!(float(1e-5, "x").unwrap().to_string(), "1e-5f64");
        assert_eq!(float(-3000.0, "x").unwrap().to_string(), "- 3000.0f64");
    }

    #[test]
    fn non_finite_is_an_error() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let err = float(x, "mpc::A[2][1]").unwrap_err();
            assert!(matches!(err, CodegenError::NonFinite { .. }));
            assert!(err.to_string().contains("mpc::A[2][1]"));
        }
        let m = Matrix {
            name: "M".into(),
            doc: String::new(),
            rows: 1,
            cols: 2,
            data: vec![1.0, f64::NAN],
        };
        let err = matrix(&m, 1, 2, "M").unwrap_err();
        assert!(err.to_string().contains("M[0][1]"), "{err}");
    }

    #[test]
    fn matrix_rows_are_joined_and_nothing_else() {
        let text = "const M: [[f64; 3]; 2] = [\n    [\n        1.0f64,\n        -2.5e-7f64,\n        3.0f64,\n    ],\n    [\n        4.0f64,\n        5.0f64,\n        6.0f64,\n    ],\n];\nfn f() {\n    [\n        a,\n    ];\n}\n";
        let out = rows_on_one_line(text);
        assert_eq!(
            out,
            "const M: [[f64; 3]; 2] = [\n    [1.0f64, -2.5e-7f64, 3.0f64],\n    [4.0f64, 5.0f64, 6.0f64],\n];\nfn f() {\n    [\n        a,\n    ];\n}\n"
        );
        let parsed: syn::File = syn::parse_str(&out).expect("still Rust");
        assert_eq!(parsed.items.len(), 2);
    }

    #[test]
    fn shape_mismatch_is_an_error() {
        let m = Matrix {
            name: "M".into(),
            doc: String::new(),
            rows: 2,
            cols: 2,
            data: vec![1.0, 2.0, 3.0],
        };
        assert!(matches!(
            matrix(&m, 2, 2, "M"),
            Err(CodegenError::Shape { .. })
        ));
        assert!(matches!(
            matrix(&m, 3, 1, "M"),
            Err(CodegenError::Shape { .. })
        ));
    }
}

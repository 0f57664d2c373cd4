//! Numbers and matrices as Rust literals: one helper for every float, explicit `f64`
//! suffix, round-trip exact, non-finite values refused.

use std::cell::RefCell;

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;

use crate::error::CodegenError;
use crate::ir::{Matrix, Precision};

/// `x` as a Rust expression of type `f64` (`1e-5f64`, `-0.25f64`, `3000.0f64`).
///
/// Uses the shortest representation that parses back to the same bits (`{:?}` of `f64`),
/// so the generated constant equals the IR value exactly — but for the sign of a zero: `-0.0`
/// is written `0.0` (the same number; no table reads as noise); `what` names the value in
/// the error for NaN and infinities.
pub fn float(x: f64, what: &str) -> Result<TokenStream, CodegenError> {
    if !x.is_finite() {
        return Err(CodegenError::NonFinite {
            what: what.to_string(),
            value: format!("{x}"),
        });
    }
    let text = f64_digits(x);
    let literal: Literal = text
        .parse()
        .map_err(|_| CodegenError::Syntax(format!("bad float literal `{text}`")))?;
    Ok(if negative(x) {
        quote! { -#literal }
    } else {
        quote! { #literal }
    })
}

/// Whether `x` is written with a minus sign: below zero (a zero is written `0.0` whatever
/// its sign).
fn negative(x: f64) -> bool {
    x < 0.0
}

/// `|x|` as the literal [`float`] writes: the shortest digits that parse back to the same
/// bits, suffixed `f64`.
fn f64_digits(x: f64) -> String {
    format!("{:?}f64", x.abs())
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

/// `[[…], …]` from a row-major matrix, after checking it is `rows × cols`: tokens, or
/// — inside [`deferring`], for a matrix too long for one line — a placeholder that
/// [`insert_deferred`] replaces with the text prettyplease would have printed.
pub fn matrix(
    m: &Matrix,
    rows: usize,
    cols: usize,
    what: &str,
) -> Result<TokenStream, CodegenError> {
    let mut t = matrices(&[(m, what.to_string())], rows, cols)?;
    if let Some(mut d) = t.deferred.take() {
        return Ok(defer(vec![d.pop().unwrap_or_default()], 2));
    }
    Ok(t.tokens.pop().unwrap_or_default())
}

/// [`matrix`], never deferred: for a table that is not a constant of its own (a field of a
/// struct literal, as the estimator's `TABLES`), which [`insert_deferred`] cannot place
/// (deferred, the whole module fell back to the slow path).
pub fn matrix_in_place(
    m: &Matrix,
    rows: usize,
    cols: usize,
    what: &str,
) -> Result<TokenStream, CodegenError> {
    let held = DEFERRED.with(|d| d.borrow_mut().take());
    let out = matrix(m, rows, cols, what);
    DEFERRED.with(|d| *d.borrow_mut() = held);
    out
}

/// `[[[…], …], …]` from matrices of one shape (a basis per weight), each `rows × cols` and
/// named for errors: tokens, or inside [`deferring`] a placeholder when every one of them is
/// too long for one line.
pub fn stacked(
    ms: &[(&Matrix, String)],
    rows: usize,
    cols: usize,
) -> Result<TokenStream, CodegenError> {
    let t = matrices(ms, rows, cols)?;
    if let Some(d) = t.deferred {
        return Ok(defer(d, 3));
    }
    let items = t.tokens;
    Ok(quote! { [#(#items),*] })
}

/// Checked matrices: their tokens, or (deferring, every one too long for a line) their rows.
struct Checked {
    tokens: Vec<TokenStream>,
    deferred: Option<Vec<Vec<Vec<f64>>>>,
}

fn matrices(ms: &[(&Matrix, String)], rows: usize, cols: usize) -> Result<Checked, CodegenError> {
    for (m, what) in ms {
        check_shape(m, rows, cols, what)?;
        if let Some(i) = m.data.iter().position(|v| !v.is_finite()) {
            return Err(CodegenError::NonFinite {
                what: format!("{what}[{}][{}]", i / cols.max(1), i % cols.max(1)),
                value: format!("{}", m.data[i]),
            });
        }
    }
    let active = DEFERRED.with(|d| d.borrow().is_some());
    // Longer than any line: prettyplease breaks it, one row per line.
    let too_long = |m: &Matrix| rows >= 2 && cols >= 1 && m.data.len() * 4 > LINE_WIDTH;
    if active && !ms.is_empty() && ms.iter().all(|(m, _)| too_long(m)) {
        let rows_of = |m: &Matrix| (0..rows).map(|i| m.row(i).to_vec()).collect();
        return Ok(Checked {
            tokens: Vec::new(),
            deferred: Some(ms.iter().map(|(m, _)| rows_of(m)).collect()),
        });
    }
    let mut tokens = Vec::new();
    for (m, what) in ms {
        let items = (0..rows)
            .map(|i| vector(m.row(i), &format!("{what}[{i}]")))
            .collect::<Result<Vec<_>, _>>()?;
        tokens.push(quote! { [#(#items),*] });
    }
    Ok(Checked {
        tokens,
        deferred: None,
    })
}

/// prettyplease's line width: an array whose one-line form is longer is broken, one element
/// per line. A float literal with its separator takes at least 4 characters (`0.0f64, `
/// takes 8), so a matrix of more than `LINE_WIDTH / 4` entries never fits on a line.
const LINE_WIDTH: usize = 100;

/// A large table held back from the token stream (formatting a few hundred thousand
/// literals through syn and prettyplease dominates `synth` at long horizons): its matrices'
/// rows and its depth (2: a matrix, 3: a list of matrices).
#[derive(Debug, Clone)]
pub struct Deferred {
    matrices: Vec<Vec<Vec<f64>>>,
    depth: usize,
}

thread_local! {
    static DEFERRED: RefCell<Option<Vec<Deferred>>> = const { RefCell::new(None) };
}

/// The placeholder of deferred table `n`. Should it also appear anywhere else in the output
/// (a spec's text in a doc line, say), [`insert_deferred`] gives up and the file is
/// generated again without deferral: the bytes are the same either way.
fn placeholder(n: usize) -> String {
    format!("__SYNTH_DEFERRED_TABLE_{n}__")
}

fn defer(matrices: Vec<Vec<Vec<f64>>>, depth: usize) -> TokenStream {
    let n = DEFERRED.with(|d| {
        let mut d = d.borrow_mut();
        let list = d.get_or_insert_with(Vec::new);
        list.push(Deferred { matrices, depth });
        list.len() - 1
    });
    let ident = Ident::new(&placeholder(n), Span::call_site());
    quote! { #ident }
}

/// Run `f` with large tables deferred; returns its result and the tables held back.
pub fn deferring<T>(f: impl FnOnce() -> T) -> (T, Vec<Deferred>) {
    DEFERRED.with(|d| *d.borrow_mut() = Some(Vec::new()));
    let out = f();
    let tables = DEFERRED.with(|d| d.borrow_mut().take()).unwrap_or_default();
    (out, tables)
}

/// `text` (prettyplease output, rows joined by [`rows_on_one_line`]) with every deferred
/// table written in place of its placeholder — `pub const X: T = PLACEHOLDER;` becomes
/// `pub const X: T = [`, one `[a, b, …],` row per line (a list of matrices: one `[`…`],`
/// block per matrix) and `];`, indented as prettyplease indents — and every literal printed
/// as [`float`] prints it (rounded to `f32` first for an `f32` module). `None` when a
/// placeholder does not appear exactly once, alone as a constant's value.
pub fn insert_deferred(
    text: &str,
    tables: &[Deferred],
    precision: Precision,
) -> Result<Option<String>, CodegenError> {
    if tables.is_empty() {
        return Ok(Some(text.to_string()));
    }
    let mut found = vec![false; tables.len()];
    let mut out = String::with_capacity(text.len() + tables.len() * 1024);
    for line in text.split_inclusive('\n') {
        let code = line.trim_end_matches('\n');
        let trimmed = code.trim_start();
        let is_const = trimmed.starts_with("pub const ") || trimmed.starts_with("const ");
        let hit = is_const
            .then(|| code.strip_suffix("__;"))
            .flatten()
            .and_then(|head| head.rsplit_once(" = __SYNTH_DEFERRED_TABLE_"))
            .and_then(|(head, n)| Some((head, n.parse::<usize>().ok()?)));
        let Some((head, n)) = hit else {
            if line.contains("__SYNTH_DEFERRED_TABLE_") {
                return Ok(None);
            }
            out.push_str(line);
            continue;
        };
        let (Some(table), Some(seen)) = (tables.get(n), found.get_mut(n)) else {
            return Ok(None);
        };
        if *seen {
            return Ok(None);
        }
        *seen = true;
        let indent = &code[..code.len() - trimmed.len()];
        out.push_str(head);
        out.push_str(" = [\n");
        let write_rows =
            |out: &mut String, rows: &[Vec<f64>], indent: &str| -> Result<(), CodegenError> {
                for row in rows {
                    let items = row
                        .iter()
                        .map(|&x| float_text(x, precision))
                        .collect::<Result<Vec<_>, _>>()?;
                    push_row(out, indent, &items, ",");
                }
                Ok(())
            };
        if table.depth == 2 {
            let rows = table
                .matrices
                .first()
                .map(Vec::as_slice)
                .unwrap_or_default();
            write_rows(&mut out, rows, &format!("{indent}    "))?;
        } else {
            for m in &table.matrices {
                out.push_str(&format!("{indent}    [\n"));
                write_rows(&mut out, m, &format!("{indent}        "))?;
                out.push_str(&format!("{indent}    ],\n"));
            }
        }
        out.push_str(indent);
        out.push_str("];\n");
    }
    Ok(found.iter().all(|&f| f).then_some(out))
}

/// One literal as the emitted file prints it: [`float`]'s text, or for `f32` the value
/// rounded to `f32` as `crate::precision` prints it.
fn float_text(x: f64, precision: Precision) -> Result<String, CodegenError> {
    let sign = if negative(x) { "-" } else { "" };
    Ok(match precision {
        Precision::F64 => format!("{sign}{}", f64_digits(x)),
        Precision::F32 => {
            let lit = crate::precision::f32_literal(x.abs())?;
            format!("{sign}{}", lit)
        }
    })
}

/// A column vector (`n × 1` matrix) as `[…]`.
pub fn column(m: &Matrix, rows: usize, what: &str) -> Result<TokenStream, CodegenError> {
    check_shape(m, rows, 1, what)?;
    vector(&m.data, what)
}

/// Refuse a matrix whose declared or stored size is not `rows × cols`.
pub fn check_shape(m: &Matrix, rows: usize, cols: usize, what: &str) -> Result<(), CodegenError> {
    Ok(lower::check_shape(m, rows, cols, what)?)
}

/// `n` as an unsuffixed `usize` literal.
pub fn size(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// Entries per line of a row too long for one line.
pub const ENTRIES_PER_LINE: usize = 3;

/// One matrix row at `indent`, followed by `tail` (`,` or nothing): `[a, b, …]` on one line
/// when that fits in [`LINE_WIDTH`] columns, else `[`, then [`ENTRIES_PER_LINE`] entries per
/// line one level deeper, then `]`.
fn push_row(out: &mut String, indent: &str, items: &[String], tail: &str) {
    let one_line = format!("{indent}[{}]{tail}", items.join(", "));
    if one_line.chars().count() <= LINE_WIDTH {
        out.push_str(&one_line);
        out.push('\n');
        return;
    }
    out.push_str(indent);
    out.push_str("[\n");
    for chunk in items.chunks(ENTRIES_PER_LINE) {
        out.push_str(&format!("{indent}    {},\n", chunk.join(", ")));
    }
    out.push_str(&format!("{indent}]{tail}\n"));
}

/// `text` (prettyplease output) with every matrix row laid out by its length: a line holding
/// only `[`, followed by lines holding one float literal each (`-0.5f64,` or `-0.5f32,`) and a
/// closing `]` / `],`, is joined into `[a, b, …],` at the same indentation when that fits in
/// `LINE_WIDTH` (100) columns, else written [`ENTRIES_PER_LINE`] entries per line. Nothing else
/// changes.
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
                let items: Vec<String> = lines[i + 1..j]
                    .iter()
                    .map(|l| l.trim().trim_end_matches(',').to_string())
                    .collect();
                let tail = close.unwrap_or("]").trim_start_matches(']');
                push_row(&mut out, indent, &items, tail);
                i = j + 1;
                continue;
            }
        }
        out.push_str(line);
        i += 1;
    }
    out
}

/// `text` with a blank line between consecutive items of a module, an `impl` or a trait
/// (as hand-written Rust has them; prettyplease writes none): before a line that starts an
/// item (its docs, an attribute, `pub`, `const`, `fn`, `struct`, `impl`, `mod`, `use`, …) when
/// the line before it, at the same indentation, ends one (`;` or `}`) and is not a comment
/// (`use` lines stay together).
pub fn blank_lines_between_items(text: &str) -> String {
    const STARTS: [&str; 14] = [
        "///", "#[", "pub ", "pub(", "const ", "fn ", "struct ", "enum ", "impl", "mod ", "use ",
        "type ", "static ", "trait ",
    ];
    let mut out = String::with_capacity(text.len() + text.len() / 16);
    let mut previous: Option<&str> = None;
    for line in text.split_inclusive('\n') {
        let code = line.trim_end_matches('\n');
        let trimmed = code.trim_start();
        if let Some(p) = previous {
            let p_trimmed = p.trim_start();
            let same_indent = p.len() - p_trimmed.len() == code.len() - trimmed.len();
            let ends_item = (p_trimmed.ends_with(';') || p_trimmed.ends_with('}'))
                && !p_trimmed.starts_with("//");
            let starts_item = STARTS.iter().any(|s| trimmed.starts_with(s));
            let uses = p_trimmed.starts_with("use ") && trimmed.starts_with("use ")
                || p_trimmed.starts_with("pub use ") && trimmed.starts_with("pub use ");
            if same_indent && ends_item && starts_item && !uses {
                out.push('\n');
            }
        }
        out.push_str(line);
        previous = (!code.trim().is_empty()).then_some(code);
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
            // bit for bit, but for the sign of a zero: `-0.0` is written `0.0`
            let want = if x == 0.0 { 0.0 } else { x };
            assert_eq!(parse_back(x).to_bits(), want.to_bits(), "{x:?}");
        }
    }

    #[test]
    fn long_rows_wrap_at_a_fixed_number_of_entries_and_zero_has_no_sign() {
        assert_eq!(float(-0.0, "x").unwrap().to_string(), "0.0f64");
        assert_eq!(float_text(-0.0, Precision::F32).unwrap(), "0.0f32");
        let short: Vec<String> = ["1.0f64", "-2.0f64"].map(String::from).to_vec();
        let mut out = String::new();
        push_row(&mut out, "    ", &short, ",");
        assert_eq!(out, "    [1.0f64, -2.0f64],\n");
        let long: Vec<String> = (0..7)
            .map(|i| format!("-0.{i}0000000000000001f64"))
            .collect();
        let mut out = String::new();
        push_row(&mut out, "    ", &long, "");
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines.len(), 2 + 7usize.div_ceil(ENTRIES_PER_LINE), "{out}");
        assert_eq!((lines[0], *lines.last().unwrap()), ("    [", "    ]"));
        assert!(
            lines[1..lines.len() - 1]
                .iter()
                .all(|l| l.len() <= LINE_WIDTH),
            "{out}"
        );
        assert_eq!(lines[1].matches("f64").count(), ENTRIES_PER_LINE);
        // the same text parses as the same array
        let elems = |text: &str| match syn::parse_str::<syn::Expr>(text).unwrap() {
            syn::Expr::Array(a) => a.elems.iter().map(|e| quote!(#e).to_string()).collect(),
            other => panic!("not an array: {}", quote!(#other)),
        };
        let flat: Vec<String> = elems(&format!("[{}]", long.join(", ")));
        assert_eq!(elems(&out), flat);
    }

    #[test]
    fn items_are_separated_by_a_blank_line_and_nothing_else_is() {
        let text = "use a::b;\nuse a::c;\n/// X.\npub const X: u8 = 1;\n/// Y;\n/// more.\n\
                    pub struct Y {\n    /// f.\n    pub f: u8,\n    /// g.\n    pub g: u8,\n}\n\
                    fn f() {\n    let a = 1;\n    let b = 2;\n}\nimpl Y {\n    fn a() {}\n    \
                    fn b() {}\n}\n";
        let out = blank_lines_between_items(text);
        assert_eq!(
            out,
            "use a::b;\nuse a::c;\n\n/// X.\npub const X: u8 = 1;\n\n/// Y;\n/// more.\n\
             pub struct Y {\n    /// f.\n    pub f: u8,\n    /// g.\n    pub g: u8,\n}\n\n\
             fn f() {\n    let a = 1;\n    let b = 2;\n}\n\nimpl Y {\n    fn a() {}\n\n    \
             fn b() {}\n}\n"
        );
        assert_eq!(blank_lines_between_items(&out), out, "idempotent");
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

//! The lowering stage (`lower`) on designs this test writes — with and without road preview,
//! hard and soft output constraints, bounds moved by tables and by the recursion: the module
//! prints the lowered tables as they are, each lowered table means what it says (checked
//! against the IR's dense maps, independently of how the lowering computes it), a tampered
//! table is refused with its item named, and `synth ir` shows the tables.

mod common;

use common::*;
use lower::free_response::FreeResponse;
use lower::{CostTables, Lowered, RowForm};
use proc_macro2::{TokenStream, TokenTree};
use quote::ToTokens;
use spec::*;
use synth::ir::{Ir, Weighting};

/// Designs with and without preview and soft constraints, at horizons whose bounds move by
/// tables (10) and by the recursion (30, with preview), the fuzzy layer scheduling four of
/// the five weights or (its first two tables only) two, whose T–S controller then starts
/// from the nominal weights.
fn designs() -> Vec<(String, Ir)> {
    let mut out = Vec::new();
    for preview in [false, true] {
        for soft in [false, true] {
            for np in [10, 30] {
                let mut s = paper_spec();
                s.mpc.road_preview = preview;
                s.mpc.np = np;
                let two_tables = np == 30;
                if two_tables && let Some(f) = &mut s.fuzzy {
                    f.tables.truncate(2);
                }
                if soft {
                    for c in &mut s.mpc.constraints.outputs {
                        c.softness = Softness::Soft {
                            linear: 100.0,
                            quadratic: 1000.0,
                        };
                    }
                }
                let label =
                    format!("preview {preview} soft {soft} Np {np} two tables {two_tables}");
                out.push((label, synth::synthesize(&s, "test.toml").unwrap()));
            }
        }
    }
    out
}

/// Every number of a constant's value, in order (`-` folded into the literal that follows).
fn numbers(tokens: TokenStream) -> Vec<f64> {
    let mut out = Vec::new();
    let mut negative = false;
    for t in tokens {
        match t {
            TokenTree::Group(g) => out.extend(numbers(g.stream())),
            TokenTree::Punct(p) if p.as_char() == '-' => negative = true,
            TokenTree::Literal(l) => {
                let text = l.to_string();
                let digits = text.trim_end_matches("f64").trim_end_matches("f32");
                let v: f64 = digits.parse().unwrap_or_else(|_| panic!("{text}"));
                out.push(if negative { -v } else { v });
                negative = false;
            }
            _ => negative = false,
        }
    }
    out
}

/// The value of `const name` in module `module` of `file`, as numbers.
fn constant(file: &syn::File, module: &str, name: &str) -> Vec<f64> {
    let items = file
        .items
        .iter()
        .find_map(|item| match item {
            syn::Item::Mod(m) if m.ident == module => Some(&m.content.as_ref().unwrap().1),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no module {module}"));
    items
        .iter()
        .find_map(|item| match item {
            syn::Item::Const(c) if c.ident == name => Some(numbers(c.expr.to_token_stream())),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no {module}::{name}"))
}

fn spans_flat(spans: &[Vec<[usize; 2]>]) -> Vec<f64> {
    spans
        .iter()
        .flatten()
        .flat_map(|[lo, hi]| [*lo as f64, *hi as f64])
        .collect()
}

#[test]
fn the_module_prints_the_lowered_tables() {
    let mut forms = Vec::new();
    for (label, ir) in designs() {
        let lowered = lower::lower(&ir).unwrap();
        lower::check(&ir, &lowered).unwrap();
        let code = codegen::generate(&ir).unwrap();
        assert_eq!(
            codegen::generate_lowered(&ir, &lowered).unwrap(),
            code,
            "{label}"
        );
        let file = syn::parse_file(&code).unwrap();
        let shared = lowered.shared.as_ref().unwrap();
        let RowForm::Paired(rows) = &shared.rows else {
            panic!("{label}: synth writes its rows as pairs");
        };
        assert_eq!(
            constant(&file, "shared", "PAIR_MOVES"),
            rows.pair_moves.data,
            "{label}"
        );
        if ir.mpc[0].n_slack > 0 {
            assert_eq!(
                constant(&file, "shared", "SLACK_PART"),
                rows.slack_part.data
            );
        }
        assert_eq!(
            constant(&file, "shared", "PAIR_BLOCK_NORMS"),
            rows.block_norms.data,
            "{label}"
        );
        let fr = &shared.free_response;
        forms.push(fr.form);
        assert_eq!(
            constant(&file, "shared", "RESPONSE_X"),
            fr.response_x.data,
            "{label}"
        );
        assert_eq!(
            constant(&file, "shared", "RESPONSE_W"),
            fr.response_w.data,
            "{label}"
        );
        for (m, tables) in ir.mpc.iter().zip(&lowered.controllers) {
            let name = m.module_name();
            assert_eq!(
                constant(&file, name, "INPUT_LIMIT"),
                vec![tables.input_limit.value],
                "{label} {name}"
            );
            match &tables.cost {
                CostTables::Fixed {
                    gradient_span,
                    fw_columns,
                } => {
                    let span = constant(&file, name, "GRADIENT_SPAN");
                    assert_eq!(span, vec![*gradient_span as f64], "{label}");
                    if let Some(fw) = fw_columns {
                        assert_eq!(constant(&file, name, "FW_COLUMNS"), fw.data, "{label}");
                    }
                }
                CostTables::Scheduled {
                    h_spans,
                    gradient_spans,
                    fw_basis_columns,
                    nominal,
                    ..
                } => {
                    if let Some(n) = nominal {
                        assert_eq!(constant(&file, name, "H_NOMINAL"), n.h.data, "{label}");
                        assert_eq!(constant(&file, name, "FX_NOMINAL"), n.fx.data, "{label}");
                        assert_eq!(constant(&file, name, "FU_NOMINAL"), n.fu.data, "{label}");
                        if let Some(fw) = &n.fw_columns {
                            let emitted = constant(&file, name, "FW_NOMINAL_COLUMNS");
                            assert_eq!(emitted, fw.data, "{label}");
                        }
                    }
                    assert_eq!(constant(&file, name, "H_SPANS"), spans_flat(h_spans));
                    let spans: Vec<f64> = gradient_spans.iter().map(|&s| s as f64).collect();
                    assert_eq!(constant(&file, name, "GRADIENT_SPANS"), spans, "{label}");
                    if m.preview {
                        let all: Vec<f64> = fw_basis_columns
                            .iter()
                            .flat_map(|b| b.data.clone())
                            .collect();
                        assert_eq!(constant(&file, name, "FW_BASIS_COLUMNS"), all, "{label}");
                    }
                }
            }
        }
    }
    assert!(forms.contains(&FreeResponse::Table) && forms.contains(&FreeResponse::Recursion));
}

/// What each lowered table means, checked against the IR's dense maps.
#[test]
fn the_lowered_tables_mean_what_they_say() {
    for (label, ir) in designs() {
        let lowered = lower::lower(&ir).unwrap();
        let m = &ir.mpc[0];
        let c = &m.constraints;
        let shared = lowered.shared.as_ref().unwrap();
        let RowForm::Paired(rows) = &shared.rows else {
            panic!("{label}: synth writes its rows as pairs");
        };
        // the pairs rebuild A_HAT row by row, and the zero rows are its zero rows
        for i in 0..m.n_con {
            assert_eq!(rows.row(i), c.a_hat.row(i), "{label} row {i}");
            let zero = c.a_hat.row(i).iter().all(|&v| v == 0.0);
            assert_eq!(rows.zero_rows.contains(&i), zero, "{label} row {i}");
        }
        // the free response from tables is −BX (−BW) at each bound's upper rows
        let fr = &shared.free_response;
        if fr.form == FreeResponse::Table {
            for (k, &first) in c.bound_first_rows.iter().enumerate() {
                for j in 0..m.np {
                    let upper = first + 2 * j;
                    let row = fr.response_x.row(k * m.np + j);
                    let want: Vec<f64> = c.bx.row(upper).iter().map(|v| -v).collect();
                    assert_eq!(row, want.as_slice(), "{label} RESPONSE_X {k} {j}");
                    if m.preview {
                        assert_eq!(fr.response_w.get(k, j), -c.bw.get(upper, 0), "{label}");
                    }
                }
            }
        } else {
            assert_eq!(fr.response_x.rows, 0, "{label}");
        }
        for (m, tables) in ir.mpc.iter().zip(&lowered.controllers) {
            tables.input_limit.holds().unwrap();
            assert!(tables.input_limit.value > 0.0, "{label}");
            // a span holds every nonzero; everything past it is zero
            let covered = |rows: &dyn Fn(usize) -> bool, span: usize| {
                (span..m.n_var).all(|i| !rows(i)) && (span == 0 || rows(span - 1))
            };
            match (&m.weighting, &tables.cost) {
                (
                    Weighting::Fixed(cost),
                    CostTables::Fixed {
                        gradient_span,
                        fw_columns,
                    },
                ) => {
                    let nonzero = |i: usize| {
                        cost.fx.row(i).iter().any(|&v| v != 0.0)
                            || cost.fu.get(i, 0) != 0.0
                            || (m.preview && cost.fw.row(i).iter().any(|&v| v != 0.0))
                    };
                    assert!(covered(&nonzero, *gradient_span), "{label}");
                    if let Some(fw) = fw_columns {
                        for col in 0..m.np {
                            for i in 0..m.n_moves {
                                assert_eq!(fw.get(col, i), cost.fw.get(i, col), "{label}");
                            }
                        }
                    }
                }
                (
                    Weighting::Scheduled { .. },
                    CostTables::Scheduled {
                        h_spans,
                        gradient_spans,
                        fw_basis_columns,
                        fw_of_weight,
                        nominal,
                    },
                ) => {
                    check_nominal(m, nominal.as_deref(), &label);
                    for (k, spans) in h_spans.iter().enumerate() {
                        for (i, [lo, hi]) in spans.iter().enumerate() {
                            let row = &m.h_basis[k].row(i)[..=i];
                            assert!(row[..*lo].iter().chain(&row[*hi..]).all(|&v| v == 0.0));
                            assert!(lo == hi || (row[*lo] != 0.0 && row[hi - 1] != 0.0));
                        }
                        let nonzero = |i: usize| {
                            m.fx_basis[k].row(i).iter().any(|&v| v != 0.0)
                                || m.fu_basis[k].get(i, 0) != 0.0
                                || (m.preview && m.fw_basis[k].row(i).iter().any(|&v| v != 0.0))
                        };
                        assert!(covered(&nonzero, gradient_spans[k]), "{label} weight {k}");
                    }
                    if m.preview {
                        for (k, j) in fw_of_weight.iter().enumerate() {
                            let basis = &m.fw_basis[k];
                            match j {
                                None => assert!(basis.data.iter().all(|&v| v == 0.0)),
                                Some(j) => {
                                    let cols = &fw_basis_columns[*j];
                                    for col in 0..m.np {
                                        for i in 0..m.n_moves {
                                            assert_eq!(cols.get(col, i), basis.get(i, col));
                                        }
                                    }
                                }
                            }
                        }
                    } else {
                        assert!(fw_of_weight.is_empty() && fw_basis_columns.is_empty());
                    }
                }
                _ => panic!("{label}: the cost tables are not the controller's"),
            }
        }
    }
}

/// The nominal start: present exactly when two or more weights stay nominal under the fuzzy
/// layer, its tables the cost at the nominal weights (each entry against the bases summed
/// here, 1e-12), its span covering every nonzero row.
fn check_nominal(m: &synth::ir::MpcIr, nominal: Option<&lower::nominal::NominalCost>, label: &str) {
    let mut scheduled: Vec<usize> = m
        .fuzzy()
        .map(|f| f.tables.iter().map(|t| t.weight).collect())
        .unwrap_or_default();
    scheduled.sort_unstable();
    scheduled.dedup();
    let folds = m.weight_names.len() >= scheduled.len() + 2;
    assert_eq!(nominal.is_some(), folds, "{label}: nominal start");
    let Some(n) = nominal else { return };
    let sum = |start: Option<&synth::ir::Matrix>, bases: &[synth::ir::Matrix], i: usize| -> f64 {
        let mut v = start.map_or(0.0, |s| s.data[i]);
        for (b, q) in bases.iter().zip(&m.nominal_weights) {
            v += q * b.data[i];
        }
        v
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
    for i in 0..n.h.data.len() {
        assert!(
            close(n.h.data[i], sum(Some(&m.h_const), &m.h_basis, i)),
            "{label} H {i}"
        );
    }
    for i in 0..n.fx.data.len() {
        assert!(
            close(n.fx.data[i], sum(None, &m.fx_basis, i)),
            "{label} FX {i}"
        );
    }
    for i in 0..n.fu.data.len() {
        assert!(
            close(n.fu.data[i], sum(None, &m.fu_basis, i)),
            "{label} FU {i}"
        );
    }
    if m.preview {
        let fw = n.fw_columns.as_ref().expect("preview columns");
        for col in 0..fw.rows {
            for i in 0..m.n_moves {
                let full = sum(None, &m.fw_basis, i * m.fw_basis[0].cols + col);
                assert!(close(fw.get(col, i), full), "{label} FW {col} {i}");
            }
        }
    }
    for i in n.gradient_span..m.n_var {
        assert!(
            n.fx.row(i).iter().chain(n.fu.row(i)).all(|&v| v == 0.0),
            "{label} span"
        );
    }
}

/// `generate_lowered` of tables changed by `tamper`: the error message.
fn refused(ir: &Ir, tamper: impl Fn(&mut Lowered)) -> String {
    let mut lowered = lower::lower(ir).unwrap();
    tamper(&mut lowered);
    match codegen::generate_lowered(ir, &lowered) {
        Err(codegen::CodegenError::Invalid(why)) => why,
        other => panic!("not refused: {:?}", other.map(|s| s.len())),
    }
}

#[test]
fn tables_that_disagree_with_the_ir_are_refused_with_the_item_named() {
    let mut s = paper_spec();
    s.mpc.road_preview = true;
    for c in &mut s.mpc.constraints.outputs {
        c.softness = Softness::Soft {
            linear: 100.0,
            quadratic: 1000.0,
        };
    }
    let ir = synth::synthesize(&s, "test.toml").unwrap();
    let paired = |l: &mut Lowered| match &mut l.shared.as_mut().unwrap().rows {
        RowForm::Paired(p) => p.pair_moves.data[1] += 1e-3,
        RowForm::Dense => panic!("dense"),
    };
    assert!(refused(&ir, paired).starts_with("shared::PAIR_MOVES:"));
    let response =
        |l: &mut Lowered| l.shared.as_mut().unwrap().free_response.response_x.data[0] *= 2.0;
    assert!(refused(&ir, response).starts_with("shared::RESPONSE_X:"));
    let span = |l: &mut Lowered| {
        if let CostTables::Scheduled { h_spans, .. } = &mut l.controllers[1].cost {
            h_spans[0][0][1] = 0;
        }
    };
    assert!(refused(&ir, span).starts_with("tsfo_mpc::H_SPANS:"));
    let gradient = |l: &mut Lowered| {
        if let CostTables::Fixed { gradient_span, .. } = &mut l.controllers[0].cost {
            *gradient_span -= 1;
        }
    };
    assert!(refused(&ir, gradient).starts_with("mpc::GRADIENT_SPAN:"));
    // a limit its own proof does not give
    let limit = |l: &mut Lowered| l.controllers[1].input_limit.value *= 4.0;
    let why = refused(&ir, limit);
    assert!(
        why.starts_with("tsfo_mpc::INPUT_LIMIT:") && why.contains("does not hold"),
        "{why}"
    );
    // a smaller limit holds, but is not this IR's
    let smaller = |l: &mut Lowered| l.controllers[0].input_limit.value *= 0.5;
    assert!(refused(&ir, smaller).starts_with("mpc::INPUT_LIMIT:"));
    // the tables of another design
    let mut other = s.clone();
    other.mpc.np = 12;
    let theirs = lower::lower(&synth::synthesize(&other, "test.toml").unwrap()).unwrap();
    let why = refused(&ir, |l| *l = theirs.clone());
    assert!(why.contains("disagrees with the IR"), "{why}");
    let dropped = |l: &mut Lowered| {
        l.controllers.pop();
    };
    assert!(refused(&ir, dropped).starts_with("the controller modules:"));
}

#[test]
fn synth_ir_shows_the_lowered_tables() {
    let ir = synth::synthesize(&paper_spec(), "test.toml").unwrap();
    let lowered = lower::lower(&ir).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&synth::pipeline::ir_json(&ir).unwrap()).unwrap();
    assert_eq!(
        json["name"],
        ir.name.as_str(),
        "the IR's own fields stay at the top"
    );
    let shown = &json["lowered"];
    for (k, c) in lowered.controllers.iter().enumerate() {
        let proof = &shown["controllers"][k]["input_limit"];
        // (serde_json's default parser is within an ulp or two, not exact)
        let value = proof["value"].as_f64().unwrap();
        assert!(
            (value - c.input_limit.value).abs() <= 1e-15 * value.abs(),
            "{value:e}"
        );
        assert_eq!(
            proof["b"].as_array().map(Vec::len),
            Some(c.input_limit.b.len())
        );
    }
    let pairs = &shown["shared"]["rows"]["paired"]["pair_moves"]["data"];
    let RowForm::Paired(rows) = &lowered.shared.as_ref().unwrap().rows else {
        panic!("dense");
    };
    assert_eq!(
        pairs.as_array().map(Vec::len),
        Some(rows.pair_moves.data.len())
    );
}

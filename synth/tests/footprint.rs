//! The memory `synth check` reports, against the emitted code itself: the constant tables
//! counted from the lowered module are exactly the float literals and indices of the module's
//! constant arrays (its own module's and the shared module's), counted by parsing the
//! generated source (the raw constraint matrix `A` aside: only `qp_data` reads it), and the
//! estimate from the spec's dimensions is within the fuzzy layer's tables of them.

use proc_macro2::{TokenStream, TokenTree};
use quote::ToTokens;
use synth::footprint::{self, Dimensions};

/// Integer literals (the indices of `BOUND_FIRST_ROWS`, the spans, …).
fn integers(tokens: TokenStream) -> u64 {
    tokens
        .into_iter()
        .map(|t| match t {
            TokenTree::Group(g) => integers(g.stream()),
            TokenTree::Literal(l) => u64::from(l.to_string().chars().all(|c| c.is_ascii_digit())),
            _ => 0,
        })
        .sum()
}

fn numbers(tokens: TokenStream) -> u64 {
    tokens
        .into_iter()
        .map(|t| match t {
            TokenTree::Group(g) => numbers(g.stream()),
            TokenTree::Literal(l) => {
                let l = l.to_string();
                u64::from(l.contains("f64") || l.contains("f32"))
            }
            _ => 0,
        })
        .sum()
}

/// Bytes of the `const` arrays of module `name` of `file` that `step` reads: its float
/// literals (`float` bytes each) and the indices the footprint counts (8 bytes each).
fn table_bytes(file: &syn::File, name: &str, float: u64) -> u64 {
    let module = file
        .items
        .iter()
        .find_map(|item| match item {
            syn::Item::Mod(m) if m.ident == name => Some(m),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no module {name}"));
    let mut count = 0;
    let mut items: Vec<&syn::Item> = module.content.as_ref().unwrap().1.iter().collect();
    // the free response's recursion tables are not read when it is computed from tables
    let by_table = items.iter().any(|item| {
        matches!(item, syn::Item::Const(c) if c.ident == "FREE_RESPONSE_BY_TABLE"
            && c.expr.to_token_stream().to_string() == "true")
    });
    let recursion = ["PRED_A", "PRED_F", "BOUND_C"];
    // a step started from the nominal weights reads `H_NOMINAL`, not `H_CONST` (`qp_data`'s
    // docs name it)
    let from_nominal = items
        .iter()
        .any(|item| matches!(item, syn::Item::Const(c) if c.ident == "H_NOMINAL"));
    while let Some(item) = items.pop() {
        match item {
            syn::Item::Const(c) if from_nominal && c.ident == "H_CONST" => {}
            // `A` itself is read by `qp_data` only, and `A_HAT` by nothing (`step` reads it in
            // its paired form, `PAIR_MOVES` and `SLACK_PART`), so they are not in the
            // footprint of a controller that steps
            syn::Item::Const(c) if c.ident == "A" || c.ident == "A_HAT" => {}
            syn::Item::Const(c) if by_table && recursion.iter().any(|r| c.ident == r) => {}
            // one index per weight, `Some(j)` or `None`
            syn::Item::Const(c) if c.ident == "FW_OF_WEIGHT" => match &*c.expr {
                syn::Expr::Array(a) => count += 8 * a.elems.len() as u64,
                other => panic!("FW_OF_WEIGHT is not an array: {}", other.to_token_stream()),
            },
            // arrays and slices of indices: `BOUND_FIRST_ROWS`, `FALLBACK_ROWS`, `ZERO_ROWS`,
            // `H_SPANS`, `GRADIENT_SPANS`, `TABLE_WEIGHTS`
            syn::Item::Const(c)
                if {
                    let ty = c.ty.to_token_stream().to_string();
                    ty.contains("usize") && (ty.starts_with('[') || ty.starts_with('&'))
                } =>
            {
                count += 8 * integers(c.expr.to_token_stream());
            }
            syn::Item::Const(c) if c.ty.to_token_stream().to_string().starts_with('[') => {
                count += float * numbers(c.expr.to_token_stream());
            }
            syn::Item::Mod(m) => items.extend(m.content.iter().flat_map(|c| c.1.iter())),
            _ => {}
        }
    }
    count
}

#[test]
fn predicted_tables_match_the_emitted_constants() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for label in [
        "spec/vehicle.toml",
        "spec/vehicle_zoh.toml",
        "spec/examples/state_space.toml",
        "spec/vehicle_f32.toml",
        "spec/vehicle_zoh_f32.toml",
        "spec/half_car.toml",
        "spec/full_car.toml",
        "spec/full_car_f32.toml",
    ] {
        let spec = spec::load(&root.join(label)).unwrap_or_else(|d| panic!("{d}"));
        let ir = synth::synthesize(&spec, label).unwrap();
        let file = syn::parse_file(&codegen::generate(&ir).unwrap()).unwrap();
        let planned = footprint::planned(&spec);
        assert_eq!(planned.len(), ir.mpc.len());
        let lowered = lower::lower(&ir).unwrap();
        for (index, ((name, dims), m)) in planned.iter().zip(&ir.mpc).enumerate() {
            assert_eq!(
                *dims,
                Dimensions::of_ir(m),
                "{label} {name}: spec vs IR dimensions"
            );
            let predicted = dims.footprint(name, ir.precision).tables;
            // a controller's tables are its own module's and those of the file's `shared`
            // module (the constraint data its controllers have in common)
            let float = footprint::float_bytes(ir.precision);
            let emitted = table_bytes(&file, name, float) + table_bytes(&file, "shared", float);
            let counted = footprint::lowered_tables(&ir, &lowered, index).unwrap();
            assert_eq!(
                counted, emitted,
                "{label} {name}: lowered vs emitted tables"
            );
            // The fuzzy layer's own small tables (output rows, their feedthrough with several
            // inputs, peaks, rule tables, their weights) and `ZERO_ROWS` are not in the
            // estimate; everything else is.
            let fuzzy = m.fuzzy().map_or(0, |f| {
                let inputs = [&f.rows, &f.columns];
                let floats: usize = inputs
                    .iter()
                    .map(|i| i.c.len() + i.peaks.len() + if i.d.len() > 1 { i.d.len() } else { 0 })
                    .sum::<usize>()
                    + f.tables
                        .iter()
                        .map(|t| t.values.data.len() + 1)
                        .sum::<usize>();
                float * floats as u64 + 8 * f.tables.len() as u64
            });
            let zero_rows = match &lowered.shared.as_ref().unwrap().rows {
                lower::RowForm::Paired(p) => 8 * p.zero_rows.len() as u64,
                lower::RowForm::Dense => panic!("{label}: synth's rows are pairs"),
            };
            assert_eq!(
                emitted,
                predicted + fuzzy + zero_rows,
                "{label} {name}: estimated {predicted} B, emitted {emitted} B"
            );
        }
    }
}

/// The estimator's constant tables, as `synth check` counts them, are exactly the float
/// literals of the emitted `estimator::TABLES` (the filter `update` reads), for every shipped
/// spec that measures outputs.
#[test]
fn predicted_estimator_tables_match_the_emitted_filter() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut checked = 0;
    for label in [
        "spec/vehicle_zoh.toml",
        "spec/half_car.toml",
        "spec/full_car.toml",
        "spec/full_car_f32.toml",
    ] {
        let spec = spec::load(&root.join(label)).unwrap_or_else(|d| panic!("{d}"));
        let ir = synth::synthesize(&spec, label).unwrap();
        let dims = footprint::EstimatorDimensions::of_ir(&ir).expect("an estimator");
        let file = syn::parse_file(&codegen::generate(&ir).unwrap()).unwrap();
        let module = file
            .items
            .iter()
            .find_map(|item| match item {
                syn::Item::Mod(m) if m.ident == "estimator" => Some(m),
                _ => None,
            })
            .unwrap_or_else(|| panic!("{label}: no estimator module"));
        let tables = module
            .content
            .as_ref()
            .unwrap()
            .1
            .iter()
            .find_map(|item| match item {
                syn::Item::Static(s) if s.ident == "TABLES" => Some(s),
                _ => None,
            })
            .unwrap_or_else(|| panic!("{label}: no estimator::TABLES"));
        let float = footprint::float_bytes(ir.precision);
        let emitted = float * numbers(tables.expr.to_token_stream());
        let footprint = dims.footprint(ir.precision);
        assert_eq!(footprint.tables, emitted, "{label}: estimator tables");
        // and `synth check` lists it after the controllers
        let all = synth::pipeline::footprints(&ir);
        assert_eq!(all.last(), Some(&footprint), "{label}");
        assert_eq!(footprint.controller, "estimator");
        checked += 1;
    }
    assert_eq!(checked, 4);
}

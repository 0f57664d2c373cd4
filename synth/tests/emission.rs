//! The fast emission path — large tables written into prettyplease's output instead of going
//! through the syntax tree (`codegen::literal::insert_deferred`) — gives exactly the bytes of
//! formatting everything through the tree, for every shipped spec and for specs with long
//! horizons (where nearly every table is deferred), in `f64` and `f32`, for `synth build`'s
//! file and for the `include!` form of a build script.

use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The deferred path is taken (it does not fall back) and gives the tree's bytes, which are
/// also what `generate` / `generate_for_include` return.
fn assert_same_both_ways(ir: &synth::ir::Ir, label: &str) {
    for for_include in [false, true] {
        let (fast, slow) = codegen::generate_both_ways(ir, for_include).unwrap();
        let fast = fast.unwrap_or_else(|| panic!("{label}: the deferred path fell back"));
        assert!(
            generated(ir, for_include) == fast,
            "{label}: generate is not the deferred path's output"
        );
        if fast != slow {
            let line = fast
                .lines()
                .zip(slow.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(0);
            panic!(
                "{label} (include: {for_include}): the outputs differ at line {}:\n  fast: {:?}\n  slow: {:?}",
                line + 1,
                fast.lines().nth(line),
                slow.lines().nth(line)
            );
        }
    }
}

fn generated(ir: &synth::ir::Ir, for_include: bool) -> String {
    if for_include {
        codegen::generate_for_include(ir).unwrap()
    } else {
        codegen::generate(ir).unwrap()
    }
}

#[test]
fn deferred_tables_print_as_the_syntax_tree_does() {
    for label in [
        "spec/vehicle.toml",
        "spec/vehicle_zoh.toml",
        "spec/vehicle_f32.toml",
        "spec/vehicle_zoh_f32.toml",
        "spec/vehicle_tuned.toml",
        "spec/examples/state_space.toml",
        "spec/half_car.toml",
        "spec/full_car.toml",
        "spec/full_car_f32.toml",
    ] {
        let spec = spec::load(&root().join(label)).unwrap_or_else(|d| panic!("{d}"));
        let ir = synth::synthesize(&spec, label).unwrap();
        assert_same_both_ways(&ir, label);
    }
}

#[test]
fn long_horizons_are_deferred_and_still_identical() {
    let label = "spec/vehicle_zoh.toml";
    let base = spec::load(&root().join(label)).unwrap_or_else(|d| panic!("{d}"));
    for (np, nc, precision) in [
        (40, 8, spec::Precision::F64),
        (60, 12, spec::Precision::F32),
    ] {
        let mut spec = base.clone();
        spec.mpc.np = np;
        spec.mpc.nc = nc;
        spec.codegen.precision = precision;
        let ir = synth::synthesize(&spec, label).unwrap();
        let text = codegen::generate(&ir).unwrap();
        // the big tables really took the fast path: their rows are there, no placeholder is
        let float = if precision == spec::Precision::F32 {
            "f32"
        } else {
            "f64"
        };
        assert!(text.contains(&format!("pub const A_HAT: [[{float}; N_VAR]; N_CON] = [\n")));
        assert!(!text.contains("__SYNTH_DEFERRED_TABLE_"));
        assert_same_both_ways(&ir, &format!("{label} at Np = {np}, {precision:?}"));
    }
}

/// A spec whose own text carries the placeholder (here in its description, which becomes a
/// doc line) cannot confuse the substitution: it falls back to the slow path, same bytes.
#[test]
fn a_placeholder_in_the_spec_text_falls_back_to_the_tree() {
    let label = "spec/vehicle_zoh.toml";
    let mut spec = spec::load(&root().join(label)).unwrap_or_else(|d| panic!("{d}"));
    spec.description = "pub const X: u8 = __SYNTH_DEFERRED_TABLE_0__;".into();
    let ir = synth::synthesize(&spec, label).unwrap();
    for for_include in [false, true] {
        let (fast, slow) = codegen::generate_both_ways(&ir, for_include).unwrap();
        assert_eq!(fast, None, "the deferred path must give up");
        let text = generated(&ir, for_include);
        assert!(text == slow, "the fallback is the tree's output");
        assert!(text.contains("__SYNTH_DEFERRED_TABLE_0__"));
    }
}

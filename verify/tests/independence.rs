//! The reference (crate `verify-reference`) is independent of the code under
//! test by construction: no dependency of any kind on synth, codegen, the
//! generated modules or their run time (synth-runtime, the solver under test).
//! The crate boundary makes the compiler enforce it; this test keeps anyone
//! from adding the dependency.

use std::path::Path;

const CODE_UNDER_TEST: [&str; 5] = ["synth", "codegen", "generated", "synth_runtime", "verify"];

/// Every dependency name of every dependency table of a manifest
/// (`[dependencies]`, `[dev-dependencies]`, `[build-dependencies]`, and their
/// `[target.'cfg(…)'.…]` forms).
fn dependency_names(manifest: &toml_edit::DocumentMut) -> Vec<String> {
    let tables = ["dependencies", "dev-dependencies", "build-dependencies"];
    let mut names = Vec::new();
    let mut collect = |table: &toml_edit::Item| {
        for kind in tables {
            if let Some(deps) = table.get(kind).and_then(|d| d.as_table_like()) {
                for (name, value) in deps.iter() {
                    names.push(name.to_string());
                    // `alias = { package = "real-name", … }`
                    if let Some(real) = value.get("package").and_then(|p| p.as_str()) {
                        names.push(real.to_string());
                    }
                }
            }
        }
    };
    collect(manifest.as_item());
    if let Some(targets) = manifest.get("target").and_then(|t| t.as_table_like()) {
        for (_, target) in targets.iter() {
            collect(target);
        }
    }
    names
}

#[test]
fn the_reference_depends_on_nothing_under_test() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/Cargo.toml");
    let text = std::fs::read_to_string(&path).expect("verify/reference/Cargo.toml");
    let manifest: toml_edit::DocumentMut = text.parse().expect("a TOML manifest");
    let names = dependency_names(&manifest);
    assert!(
        names.iter().any(|n| n == "spec"),
        "the reference reads the spec: {names:?}"
    );
    for forbidden in CODE_UNDER_TEST {
        assert!(
            !names
                .iter()
                .any(|n| n == forbidden || n == &forbidden.replace('_', "-")),
            "verify-reference must not depend on `{forbidden}` (found in {names:?})"
        );
    }
}

#[test]
fn the_dependency_scan_sees_every_table() {
    let manifest: toml_edit::DocumentMut = r#"
[dependencies]
a = "1"
[dev-dependencies]
b = { path = "x" }
[build-dependencies]
c = "1"
[target.'cfg(unix)'.dependencies]
d = "1"
[dependencies.e2]
package = "e"
"#
    .parse()
    .unwrap();
    let mut names = dependency_names(&manifest);
    names.sort();
    assert_eq!(names, ["a", "b", "c", "d", "e", "e2"]);
}

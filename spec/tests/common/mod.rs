//! Helpers shared by the spec test suites.
#![allow(dead_code)]

use spec::{Diagnostic, Spec};

/// The paper spec, the base every bad spec is derived from.
pub const VEHICLE: &str = include_str!("../../vehicle.toml");
/// The state-space example.
pub const STATE_SPACE: &str = include_str!("../../examples/state_space.toml");

/// `base` with each `(old, new)` applied; `old` must occur exactly once.
pub fn edit(base: &str, edits: &[(&str, &str)]) -> String {
    let mut src = base.to_string();
    for (old, new) in edits {
        assert_eq!(
            src.matches(old).count(),
            1,
            "`{old}` is not unique in the base spec"
        );
        src = src.replacen(old, new, 1);
    }
    src
}

/// Parses `src`, which must fail, and returns the diagnostics.
pub fn errors(src: &str) -> Vec<Diagnostic> {
    match spec::parse_str(src, "test.toml", None) {
        Ok(spec) => panic!("expected errors, got a spec named {}", spec.name),
        Err(diags) => diags.0,
    }
}

/// Parses `src`, which must succeed.
pub fn parses(src: &str) -> Spec {
    spec::parse_str(src, "test.toml", None).unwrap_or_else(|d| panic!("{d}"))
}

/// 1-based (line, column) of `needle`, counted by hand. The needle must be
/// unique in `src`; a `⟪` inside it marks the exact spot (so `"cs = ⟪0"`
/// means the `0` of the unique `cs = 0`), else its start is meant.
pub fn position(src: &str, needle: &str) -> (usize, usize) {
    let anchor = needle.replace('⟪', "");
    assert_eq!(src.matches(&anchor).count(), 1, "`{anchor}` is not unique");
    let offset = src.find(&anchor).unwrap() + needle.find('⟪').unwrap_or(0);
    let before = &src[..offset];
    let line = before.chars().filter(|&c| c == '\n').count() + 1;
    let column = before.chars().rev().take_while(|&c| c != '\n').count() + 1;
    (line, column)
}

/// The single diagnostic for `key`, located at `needle`.
pub fn assert_error_at(diags: &[Diagnostic], key: &str, src: &str, needle: &str) -> Diagnostic {
    let matching: Vec<&Diagnostic> = diags.iter().filter(|d| d.key == key).collect();
    assert_eq!(matching.len(), 1, "diagnostics for `{key}`: {diags:#?}");
    let d = matching[0];
    assert_eq!((d.line, d.column), position(src, needle), "{d}");
    assert_eq!(d.file, "test.toml");
    d.clone()
}

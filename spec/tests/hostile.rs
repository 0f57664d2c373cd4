//! Hostile names and strings: every one is refused, located at its key, with a hint.

mod common;

use common::{VEHICLE, edit, errors, parses, position};

const NAME_LINE: &str = "name = \"vehicle\"\n";

#[test]
fn module_names_that_would_break_the_crate_are_refused() {
    let too_long = "a".repeat(spec::MAX_MODULE_NAME + 1);
    let cases: &[(&str, &str)] = &[
        ("lib", "reserved"),
        ("main", "reserved"),
        ("mod", "keyword"),
        ("build", "reserved"),
        ("std", "reserved"),
        ("core", "reserved"),
        ("alloc", "reserved"),
        ("proc_macro", "reserved"),
        ("generated", "reserved"),
        ("synth", "reserved"),
        ("con", "reserved"),
        ("fn", "keyword"),
        ("self", "keyword"),
        ("gen", "keyword"),
        ("Vehicle", "lowercase"),
        ("vehicle-zoh", "contains `-`"),
        ("véhicule", "contains `é`"),
        ("../escape", "must start"),
        ("a/b", "contains `/`"),
        ("", "empty"),
        (&too_long, "64-character limit"),
    ];
    for (name, why) in cases {
        let line = format!("name = \"{name}\"\n");
        let src = edit(VEHICLE, &[(NAME_LINE, &line)]);
        let diags = errors(&src);
        let d = diags
            .iter()
            .find(|d| d.key == "name")
            .unwrap_or_else(|| panic!("`{name}` accepted: {diags:#?}"));
        assert!(d.message.contains(why), "`{name}`: {d}");
        assert!(d.hint.is_some() && d.expected.is_some(), "`{name}`: {d}");
        let needle = format!("name = ⟪\"{name}\"\n");
        assert_eq!((d.line, d.column), position(&src, &needle), "{d}");
    }
    // The longest name allowed is fine.
    let longest = "a".repeat(spec::MAX_MODULE_NAME);
    let line = format!("name = \"{longest}\"\n");
    assert_eq!(parses(&edit(VEHICLE, &[(NAME_LINE, &line)])).name, longest);
}

#[test]
fn descriptions_with_control_or_bidi_characters_are_refused() {
    let old = "description = \"Quarter-car active suspension, T–SFO MPC of Liu et al. 2024 (paper settings)\"\n";
    let cases = [
        ("a bare \\r carriage return", "U+000D"),
        ("a NUL \\u0000", "U+0000"),
        ("an escape \\u001b[31m", "U+001B"),
        ("a bidi override \\u202e", "U+202E"),
        ("a line separator \\u2028", "U+2028"),
        ("a DEL \\u007f", "U+007F"),
    ];
    for (text, code) in cases {
        let line = format!("description = \"{text}\"\n");
        let src = edit(VEHICLE, &[(old, &line)]);
        let diags = errors(&src);
        let d = diags
            .iter()
            .find(|d| d.key == "description")
            .unwrap_or_else(|| panic!("{text:?} accepted"));
        assert!(d.message.contains(code), "{d}");
        assert_eq!(
            (d.line, d.column),
            position(&src, &format!("description = ⟪\"{text}\""))
        );
    }
    let long = format!(
        "description = \"{}\"\n",
        "x".repeat(spec::MAX_DESCRIPTION + 1)
    );
    let diags = errors(&edit(VEHICLE, &[(old, &long)]));
    assert!(diags.iter().any(|d| d.key == "description"), "{diags:#?}");
    // Markdown, fences, comment terminators, tabs and CRLF line ends are text like any
    // other: accepted here, neutralized by codegen.
    let fine = "description = \"\"\"\r\n```\r\nfn main() {}\r\n```\r\n*/ <b>\t[x]\"\"\"\n";
    let spec = parses(&edit(VEHICLE, &[(old, fine)]));
    assert!(spec.description.contains("```"));
}

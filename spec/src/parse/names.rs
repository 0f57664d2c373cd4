//! Names in a spec: identifiers for the emitted code, unique lists, references.

use std::ops::Range;

use super::cx::Cx;
use super::suggest::{did_you_mean, one_of};
use super::value::Item;
use crate::model::Weight;

/// Rust keywords (strict, reserved and edition-2024 ones): not usable as names.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "static", "struct", "super", "trait", "true", "type", "unsafe",
    "use", "where", "while", "abstract", "become", "box", "do", "final", "macro", "override",
    "priv", "try", "typeof", "unsized", "virtual", "yield",
];

/// Longest module name accepted, in characters: far below every file system's
/// file-name limit (255 bytes), short enough to read in a `use` line.
pub const MAX_MODULE_NAME: usize = 64;

/// Module names the `generated` crate cannot hold: files with a role of their
/// own in a crate (`lib.rs`, `main.rs`, `mod.rs`, `build.rs`), the standard
/// crates and this workspace's crates (a module of that name shadows the crate
/// in paths such as `core::…`), and names some file systems refuse.
const RESERVED_MODULE_NAMES: &[&str] = &[
    "lib",
    "main",
    "mod",
    "build",
    "tests",
    "benches",
    "examples",
    "std",
    "core",
    "alloc",
    "proc_macro",
    "test",
    "generated",
    "spec",
    "synth",
    "codegen",
    "verify",
    "con",
    "prn",
    "aux",
    "nul",
    "com1",
    "com2",
    "com3",
    "com4",
    "com5",
    "com6",
    "com7",
    "com8",
    "com9",
    "lpt1",
    "lpt2",
    "lpt3",
    "lpt4",
    "lpt5",
    "lpt6",
    "lpt7",
    "lpt8",
    "lpt9",
];

/// Longest description accepted, in characters.
pub const MAX_DESCRIPTION: usize = 4096;

/// Why `name` cannot be the module (and file) name of the emitted code.
pub(crate) fn module_name_problem(name: &str) -> Option<(String, &'static str)> {
    if let Some(problem) = identifier_problem(name) {
        return Some((problem, "a snake_case Rust identifier, e.g. `vehicle`"));
    }
    let length = name.chars().count();
    if length > MAX_MODULE_NAME {
        return Some((
            format!(
                "the name is {length} characters long, longer than the {MAX_MODULE_NAME}-character limit"
            ),
            "a snake_case Rust identifier of at most 64 characters",
        ));
    }
    if RESERVED_MODULE_NAMES.contains(&name) {
        return Some((
            format!(
                "`{name}` is reserved: a module of that name would replace a crate file or shadow a crate"
            ),
            "a snake_case Rust identifier other than lib, main, mod, build, std, core, alloc, proc_macro, test and the workspace's crate names",
        ));
    }
    None
}

/// Checks the spec `name` (see [`module_name_problem`]).
pub(crate) fn check_module_name(cx: &mut Cx, name: &str, span: Range<usize>, key: &str) -> bool {
    match module_name_problem(name) {
        None => true,
        Some((problem, expected)) => {
            let d = cx
                .at(span, key, format!("{problem}: not a usable module name"))
                .expected(expected)
                .hint("the name becomes `generated/src/<name>.rs` and `pub mod <name>;`; pick a name that says which controller it is, e.g. `vehicle_zoh`");
            cx.emit(d);
            false
        }
    }
}

/// Why free text (a description, a unit) cannot go into the docs of the
/// emitted code: a control character (a bare carriage return ends a doc
/// comment line and breaks the build) or a bidirectional-override character
/// (which makes code read differently from how it compiles).
pub(crate) fn text_problem(text: &str, max_chars: usize) -> Option<String> {
    let length = text.chars().count();
    if length > max_chars {
        return Some(format!(
            "the text is {length} characters long, longer than the {max_chars}-character limit"
        ));
    }
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\r' && chars.peek() == Some(&'\n') {
            continue;
        }
        if c == '\n' || c == '\t' {
            continue;
        }
        if crate::text::is_unsafe(c) {
            return Some(format!(
                "the text contains the control character U+{:04X}",
                c as u32
            ));
        }
    }
    None
}

/// Checks free text bound for the emitted docs (see [`text_problem`]).
pub(crate) fn check_text(
    cx: &mut Cx,
    text: &str,
    span: Range<usize>,
    key: &str,
    max_chars: usize,
) -> bool {
    match text_problem(text, max_chars) {
        None => true,
        Some(problem) => {
            let d = cx
                .at(span, key, format!("{problem}: it would reach the generated code's docs"))
                .expected(format!("plain text of at most {max_chars} characters: no control characters other than newline and tab, no bidirectional overrides"))
                .hint("write line breaks as newlines in a multi-line string (\"\"\"…\"\"\")");
            cx.emit(d);
            false
        }
    }
}

/// Why `name` is not a snake_case Rust identifier, if it is not one.
pub(crate) fn identifier_problem(name: &str) -> Option<String> {
    let mut chars = name.chars();
    let Some(first) = chars.next() else {
        return Some("the name is empty".into());
    };
    if !(first.is_ascii_lowercase() || first == '_') {
        return Some(format!(
            "`{name}` must start with a lowercase letter or `_`"
        ));
    }
    if let Some(bad) = name
        .chars()
        .find(|c| !(c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_'))
    {
        return Some(format!("`{name}` contains `{bad}`"));
    }
    if name == "_" {
        return Some("`_` alone is not a name".into());
    }
    if KEYWORDS.contains(&name) {
        return Some(format!("`{name}` is a Rust keyword"));
    }
    None
}

/// Checks that `name` (at `span`, key `key`) is a snake_case identifier.
pub(crate) fn check_identifier(cx: &mut Cx, name: &str, span: Range<usize>, key: &str) -> bool {
    match identifier_problem(name) {
        None => true,
        Some(problem) => {
            let d = cx
                .at(span, key, format!("{problem}: not a usable name"))
                .expected("a snake_case Rust identifier that is not a keyword (e.g. `body_acc`)");
            cx.emit(d);
            false
        }
    }
}

/// A list of unique snake_case identifiers (states, outputs).
pub(crate) fn identifier_list(cx: &mut Cx, item: &Item) -> Option<Vec<String>> {
    let names = item.str_array(cx)?;
    let mut ok = true;
    if names.is_empty() {
        let d = cx
            .at(
                item.span(),
                &item.key,
                format!("`{}` is empty", item.short_key()),
            )
            .expected("at least one name");
        cx.emit(d);
        ok = false;
    }
    for (i, (name, span)) in names.iter().enumerate() {
        let key = format!("{}[{i}]", item.key);
        ok &= check_identifier(cx, name, span.clone(), &key);
        if names[..i].iter().any(|(other, _)| other == name) {
            cx.error(span.clone(), &key, format!("`{name}` appears twice"));
            ok = false;
        }
    }
    ok.then(|| names.iter().map(|(n, _)| n.to_string()).collect())
}

/// Resolves a reference to one of `available` (e.g. a plant output), with a
/// did-you-mean hint and the list of names in the error.
pub(crate) fn reference(
    cx: &mut Cx,
    item: &Item,
    available: &[String],
    what: &str,
) -> Option<usize> {
    let name = item.str(cx)?;
    if let Some(i) = available.iter().position(|a| a == name) {
        return Some(i);
    }
    let names: Vec<&str> = available.iter().map(String::as_str).collect();
    let mut d = cx
        .at(item.span(), &item.key, format!("unknown {what} `{name}`"))
        .expected(one_of(&names));
    if let Some(hint) = did_you_mean(name, &names) {
        d = d.hint(format!("{hint} (available: {})", names.join(", ")));
    } else {
        d = d.hint(format!("available {what}s: {}", names.join(", ")));
    }
    cx.emit(d);
    None
}

/// The weights of a cost: its number of outputs and the plant's input names.
#[derive(Clone, Copy)]
pub(crate) struct WeightSet<'a> {
    /// Number of cost outputs N (weights `q1 … qN`).
    pub n: usize,
    /// The plant's input names (a `qu`, `qdu` each).
    pub inputs: &'a [String],
}

impl WeightSet<'_> {
    /// Every weight name, in basis order (`q1 … qN`, then `qu`, `qdu` of each input).
    pub fn names(self) -> Vec<String> {
        Weight::all(self.n, self.inputs.len())
            .into_iter()
            .map(|w| w.name(self.inputs))
            .collect()
    }

    /// The weight called `name`.
    pub fn named(self, name: &str) -> Option<Weight> {
        Weight::all(self.n, self.inputs.len())
            .into_iter()
            .find(|w| w.name(self.inputs) == name)
    }

    /// Resolves a weight name, listing them on error.
    pub fn resolve(self, cx: &mut Cx, item: &Item) -> Option<Weight> {
        let name = item.str(cx)?;
        if let Some(w) = self.named(name) {
            return Some(w);
        }
        let names = self.names();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut d = cx
            .at(item.span(), &item.key, format!("unknown weight `{name}`"))
            .expected(one_of(&names));
        let listing = format!(
            "the cost has {} outputs and {} inputs, so its weights are {}",
            self.n,
            self.inputs.len(),
            names.join(", ")
        );
        d = match did_you_mean(name, &names) {
            Some(hint) => d.hint(format!("{hint} ({listing})")),
            None => d.hint(listing),
        };
        cx.emit(d);
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_round_trip() {
        let one = ["u".to_string()];
        let two = ["front".to_string(), "rear".to_string()];
        let cases: [(WeightSet, &[&str]); 2] = [
            (
                WeightSet { n: 3, inputs: &one },
                &["q1", "q2", "q3", "qu", "qdu"],
            ),
            (
                WeightSet { n: 1, inputs: &two },
                &["q1", "qu_front", "qu_rear", "qdu_front", "qdu_rear"],
            ),
        ];
        for (set, expected) in cases {
            let names = set.names();
            assert_eq!(names, expected);
            for (i, name) in names.iter().enumerate() {
                let w = set.named(name).unwrap();
                assert_eq!(&w.name(set.inputs), name);
                assert_eq!(w.index(set.n, set.inputs.len()), i);
            }
            for bad in ["q4", "q0", "q01", "qu_u", "qu_middle"] {
                assert_eq!(set.named(bad), None, "{bad}");
            }
        }
    }

    #[test]
    fn identifiers() {
        for good in ["vehicle", "body_acc", "_x", "q1"] {
            assert_eq!(identifier_problem(good), None, "{good}");
        }
        for bad in ["", "_", "1x", "Vehicle", "body-acc", "fn", "gen", "ä"] {
            assert!(identifier_problem(bad).is_some(), "{bad}");
        }
    }

    #[test]
    fn module_names() {
        assert_eq!(module_name_problem("vehicle"), None);
        assert_eq!(module_name_problem(&"a".repeat(MAX_MODULE_NAME)), None);
        for bad in [
            "lib",
            "main",
            "mod",
            "std",
            "core",
            "alloc",
            "generated",
            "fn",
            "Vehicle",
            "con",
        ] {
            assert!(module_name_problem(bad).is_some(), "{bad}");
        }
        assert!(module_name_problem(&"a".repeat(MAX_MODULE_NAME + 1)).is_some());
    }

    #[test]
    fn texts() {
        assert_eq!(
            text_problem("two\nlines\twith a tab, ```fences``` and */", 100),
            None
        );
        assert_eq!(text_problem("windows\r\nline ends", 100), None);
        for bad in [
            "bare\rcr",
            "nul\0",
            "esc\u{1b}[31m",
            "bidi\u{202E}",
            "sep\u{2028}",
            "del\u{7f}",
        ] {
            assert!(text_problem(bad, 100).is_some(), "{bad:?}");
        }
        assert!(text_problem("abc", 2).is_some());
    }
}

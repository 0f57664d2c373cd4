//! Parsing never panics: random bytes, random text, token soup, mutations of
//! the paper spec, deep nesting, a ~1 MB file. When a mutated spec is
//! accepted, the model's invariants still hold.

mod common;

use common::VEHICLE;
use proptest::prelude::*;
use spec::{Road, Softness, Spec};

/// Parses without a base directory; the result is only inspected for invariants.
fn parse(src: &str) -> Result<Spec, spec::Diagnostics> {
    spec::parse_str(src, "fuzz.toml", None)
}

/// What validation promises about every accepted spec.
fn check_invariants(s: &Spec) {
    let n = s.plant.n();
    assert!(n > 0 && s.plant.a.len() == n && s.plant.a.iter().all(|r| r.len() == n));
    assert_eq!((s.plant.b.len(), s.plant.f.len()), (n, n));
    let p = s.plant.outputs.len();
    assert!(s.plant.c.len() == p && s.plant.c.iter().all(|r| r.len() == n) && s.plant.d.len() == p);
    assert!(s.sampling.t > 0.0 && s.sampling.t.is_finite());
    assert!(s.mpc.nc < s.mpc.np && s.mpc.max_iterations >= 1);
    let cost = &s.mpc.cost;
    let k = cost.outputs.len();
    assert!(k > 0 && cost.q.len() == k && cost.output_scale.len() == k);
    assert!(cost.outputs.iter().all(|&i| i < p));
    assert!(
        cost.weight_vector()
            .iter()
            .all(|w| w.is_finite() && *w >= 0.0)
    );
    let m = s.plant.m();
    assert!(m >= 1 && cost.qu.len() == m && cost.qdu.len() == m);
    assert!(cost.input_scale.len() == m && s.mpc.constraints.input_max.len() == m);
    assert!(
        cost.input_scale
            .iter()
            .chain(&s.mpc.constraints.input_max)
            .all(|&v| v > 0.0)
    );
    assert!(s.plant.b.iter().all(|r| r.len() == m) && s.plant.d.iter().all(|r| r.len() == m));
    for c in &s.mpc.constraints.outputs {
        assert!(c.output < p && c.max > 0.0 && c.gain != 0.0);
        if let Softness::Soft { linear, quadratic } = c.softness {
            assert!(linear >= 0.0 && quadratic > 0.0);
        }
    }
    for m in [s.controllers.mpc, s.controllers.tsfo_mpc]
        .into_iter()
        .flatten()
    {
        assert!(m.alpha1 > 0.0 && m.alpha1 <= 1.0 && m.alpha2 > 0.0 && m.alpha2 <= 1.0);
        assert!(!m.fuzzy || s.fuzzy.is_some());
    }
    if let Some(lqr) = &s.controllers.lqr {
        assert!(lqr.q.len() == k && lqr.r.len() == m && lqr.r.iter().all(|&r| r > 0.0));
    }
    if let Some(f) = &s.fuzzy {
        assert!(f.rows.min < f.rows.max && f.columns.min < f.columns.max);
        for t in &f.tables {
            assert_eq!(t.values.len(), f.rows.sets);
            assert!(t.values.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
            assert!(t.values.iter().all(|r| r.len() == f.columns.sets));
        }
    }
    let ratio = s.sampling.t / s.simulation.plant_step;
    assert!((ratio - ratio.round()).abs() <= 1e-9 && ratio.round() >= 1.0);
    for sc in &s.simulation.scenarios {
        assert!(sc.duration > 0.0);
        if let Road::Bump { speed, .. } | Road::Random { speed, .. } = sc.road {
            assert!(speed > 0.0);
        }
    }
    if let Some(sweep) = &s.simulation.sweep {
        assert!(sweep.scenario < s.simulation.scenarios.len());
        assert!(
            sweep
                .ranges
                .iter()
                .all(|r| r.step > 0.0 && r.end >= r.start)
        );
    }
}

/// Fragments that make the random text look like TOML often enough to reach validation.
const TOKENS: &[&str] = &[
    "\n",
    " ",
    "=",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    ",",
    ".",
    "\"",
    "'",
    "#",
    "plant",
    "kind",
    "\"quarter_car\"",
    "mb",
    "mpc",
    "cost",
    "q",
    "fuzzy",
    "table",
    "values",
    "simulation",
    "scenario",
    "sweep",
    "road",
    "\"bump\"",
    "1",
    "-1",
    "0.5",
    "1e999",
    "nan",
    "inf",
    "true",
    "\"\"",
    "name",
    "\"vehicle\"",
    "controllers",
    "tsfo_mpc",
    "alpha1",
    "\u{e9}",
    "\r\n",
];

/// One edit of the paper spec.
#[derive(Debug, Clone)]
enum Mutation {
    DeleteChar(usize),
    DuplicateChar(usize),
    ReplaceChar(usize, char),
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    ReplaceNumber(usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let number = prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:?}")),
        any::<i64>().prop_map(|x| x.to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e400".to_string()),
        Just("99999999999999999999999".to_string()),
        Just("\"1\"".to_string()),
    ];
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteChar),
        any::<usize>().prop_map(Mutation::DuplicateChar),
        (any::<usize>(), any::<char>()).prop_map(|(i, c)| Mutation::ReplaceChar(i, c)),
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::SwapLines(i, j)),
        (any::<usize>(), number).prop_map(|(i, s)| Mutation::ReplaceNumber(i, s)),
    ]
}

fn apply(src: &str, m: &Mutation) -> String {
    let mut chars: Vec<char> = src.chars().collect();
    let mut lines: Vec<&str> = src.lines().collect();
    match m {
        Mutation::DeleteChar(i) => {
            chars.remove(i % chars.len());
        }
        Mutation::DuplicateChar(i) => {
            let i = i % chars.len();
            chars.insert(i, chars[i]);
        }
        Mutation::ReplaceChar(i, c) => {
            let i = i % chars.len();
            chars[i] = *c;
        }
        Mutation::DeleteLine(i) => {
            lines.remove(i % lines.len());
            return lines.join("\n");
        }
        Mutation::DuplicateLine(i) => {
            let i = i % lines.len();
            lines.insert(i, lines[i]);
            return lines.join("\n");
        }
        Mutation::SwapLines(i, j) => {
            let n = lines.len();
            lines.swap(i % n, j % n);
            return lines.join("\n");
        }
        Mutation::ReplaceNumber(i, text) => {
            // Replace the i-th number after an `=` (mod the count).
            let starts: Vec<usize> = src
                .match_indices("= ")
                .map(|(k, _)| k + 2)
                .filter(|&k| src[k..].starts_with(|c: char| c.is_ascii_digit() || c == '-'))
                .collect();
            let k = starts[i % starts.len()];
            let end = src[k..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || "+-._".contains(c)))
                .map_or(src.len(), |e| k + e);
            return format!("{}{}{}", &src[..k], text, &src[end..]);
        }
    }
    chars.into_iter().collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = parse(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn random_printable_text(text in "[ -~\n\t]{0,600}") {
        let _ = parse(&text);
    }

    #[test]
    fn token_soup(picks in proptest::collection::vec(0..TOKENS.len(), 0..300)) {
        let text: String = picks.iter().map(|&i| TOKENS[i]).collect();
        let _ = parse(&text);
    }

}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn mutated_paper_spec(ms in proptest::collection::vec(mutation(), 1..6)) {
        let src = ms.iter().fold(VEHICLE.to_string(), |s, m| apply(&s, m));
        match parse(&src) {
            Ok(spec) => check_invariants(&spec),
            Err(diags) => {
                prop_assert!(!diags.is_empty());
                for d in diags.iter() {
                    prop_assert!(d.line >= 1 && d.column >= 1);
                    prop_assert!(d.span.end <= src.len());
                    let _ = d.to_string();
                }
            }
        }
    }
}

#[test]
fn the_unmutated_spec_satisfies_the_invariants() {
    check_invariants(&parse(VEHICLE).unwrap());
}

#[test]
fn deep_nesting() {
    let depth = 10_000;
    let cases = [
        "[".repeat(depth),
        format!("a = {}", "[".repeat(depth)),
        format!("a = {}1{}", "[".repeat(depth), "]".repeat(depth)),
        format!("a = {}", "{ b = ".repeat(depth)),
        format!("{} = 1", vec!["a"; depth].join(".")),
        format!("[{}]\nx = 1", vec!["a"; depth].join(".")),
        format!("plant = {}", "{ kind = ".repeat(depth)),
    ];
    for src in &cases {
        assert!(parse(src).is_err());
    }
}

#[test]
fn a_megabyte_of_input() {
    // Just under the limit: a huge array, a huge line of garbage, many keys.
    let big_array = format!("q = [{}]\n", vec!["1.0"; 240_000].join(","));
    let garbage = "x".repeat(1_000_000);
    let many_keys: String = (0..60_000).map(|i| format!("k{i} = {i}\n")).collect();
    for src in [big_array, garbage, many_keys] {
        assert!(src.len() < spec::MAX_SPEC_BYTES);
        let diags = parse(&src).unwrap_err();
        // Errors are capped and every rendered snippet stays short.
        assert!(diags.len() <= 101, "{}", diags.len());
        assert!(diags.iter().all(|d| d.snippet.chars().count() <= 120));
        let _ = diags.to_string();
    }
}

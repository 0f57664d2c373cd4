//! `synthesize` on the example specs of the repository, and the Rust-built
//! paper fixture against the parsed spec/vehicle.toml.

mod common;

use std::path::Path;
use synth::ir::{Ir, Severity};

fn load(rel: &str) -> spec::Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    spec::load(&path).unwrap_or_else(|e| panic!("{rel}: {e:?}"))
}

const SPECS: [&str; 3] = [
    "spec/vehicle.toml",
    "spec/vehicle_zoh.toml",
    "spec/examples/state_space.toml",
];

/// Sizes of every IR matrix agree with the declared dimensions.
fn check_shapes(ir: &Ir) {
    let n = ir.model.a.rows;
    for m in &ir.mpc {
        assert_eq!(m.n_var, m.n_moves + m.n_slack);
        assert_eq!(m.weight_names.len(), m.nominal_weights.len());
        for (h, fx, fu, fw) in itertools(m) {
            assert_eq!((h.rows, h.cols), (m.n_var, m.n_var));
            assert_eq!((fx.rows, fx.cols), (m.n_var, n));
            assert_eq!((fu.rows, fu.cols), (m.n_var, 1));
            assert_eq!((fw.rows, fw.cols), (m.n_var, m.np));
            assert_eq!(h.data.len(), h.rows * h.cols);
        }
        let c = &m.constraints;
        assert_eq!((c.a.rows, c.a.cols), (m.n_con, m.n_var));
        assert_eq!((c.bx.rows, c.bx.cols), (m.n_con, n));
        assert_eq!((c.bw.rows, c.bw.cols), (m.n_con, m.np));
        assert_eq!(c.rows.len(), m.n_con);
        let names: Vec<&str> = m.h_basis.iter().map(|h| h.name.as_str()).collect();
        assert_eq!(names[0], "H_BASIS_Q1");
        assert_eq!(*names.last().unwrap(), "H_BASIS_QDU");
    }
}

fn itertools(
    m: &synth::ir::MpcIr,
) -> Vec<(
    &synth::ir::Matrix,
    &synth::ir::Matrix,
    &synth::ir::Matrix,
    &synth::ir::Matrix,
)> {
    (0..m.h_basis.len())
        .map(|k| {
            (
                &m.h_basis[k],
                &m.fx_basis[k],
                &m.fu_basis[k],
                &m.fw_basis[k],
            )
        })
        .collect()
}

#[test]
fn every_example_spec_synthesizes() {
    for rel in SPECS {
        let s = load(rel);
        let ir = synth::synthesize(&s, rel).unwrap_or_else(|e| panic!("{rel}: {e}"));
        check_shapes(&ir);
        assert!(ir.diagnostics.iter().all(|d| d.severity != Severity::Error));
        assert_eq!(ir.spec_path, rel);
        let json = serde_json::to_string(&ir).unwrap();
        assert!(json.contains("\"H_CONST\""));
        let text = synth::summary(&s, &ir);
        for m in &ir.mpc {
            assert!(
                text.contains(&format!("n_var = {}, n_con = {}", m.n_var, m.n_con)),
                "{text}"
            );
        }
        assert!(text.contains(&format!("T = {} s", s.sampling.t)));
    }
}

#[test]
fn vehicle_toml_is_the_paper_fixture() {
    let parsed = synth::synthesize(&load("spec/vehicle.toml"), "spec/vehicle.toml").unwrap();
    let built = synth::synthesize(&common::paper_spec(), "spec/vehicle.toml").unwrap();
    assert_eq!(parsed.model, built.model);
    assert_eq!(parsed.lqr, built.lqr);
    assert_eq!(parsed.mpc.len(), 2);
    for (a, b) in parsed.mpc.iter().zip(&built.mpc) {
        assert_eq!(a.h_basis, b.h_basis);
        assert_eq!(a.fx_basis, b.fx_basis);
        assert_eq!(a.constraints.a, b.constraints.a);
        assert_eq!(a.constraints.bx, b.constraints.bx);
        assert_eq!(a.weighting, b.weighting);
    }
    assert!(parsed.mpc[0].fuzzy().is_none());
    assert_eq!(parsed.mpc[1].fuzzy().map(|f| f.tables.len()), Some(4));
}

#[test]
fn signals_carry_names_and_units() {
    use synth::ir::Signal;
    let car = synth::synthesize(&load("spec/vehicle.toml"), "spec/vehicle.toml").unwrap();
    assert_eq!(car.model.inputs, [Signal::new("force", Some("N"))]);
    assert_eq!(car.model.disturbances[0].unit.as_deref(), Some("m/s"));
    let units: Vec<Option<&str>> = car.model.states.iter().map(|s| s.unit.as_deref()).collect();
    assert_eq!(units, [Some("m/s"), Some("m/s"), Some("m"), Some("m")]);
    assert_eq!(car.model.outputs[3], Signal::new("tire_load", Some("N")));
    // A state-space plant has its spec's names and the units it declares (here the input's,
    // `input_unit = "N"`; its states and outputs declare none).
    let rel = "spec/examples/state_space.toml";
    let ss = synth::synthesize(&load(rel), rel).unwrap();
    assert_eq!(ss.model.inputs, [Signal::new("force", Some("N"))]);
    assert_eq!(ss.model.states[0], Signal::new("stroke", None));
    assert!(ss.model.outputs.iter().all(|s| s.unit.is_none()));
    let code = codegen::generate(&ss).unwrap();
    assert!(
        code.contains("Input to apply now (`force`, N); always"),
        "docs lost the signal or its unit"
    );
    // without `input_unit` the docs name the input alone
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel))
        .unwrap()
        .replace("input_unit = \"N\"", "");
    let bare = spec::parse_str(&text, rel, None).unwrap();
    let code = codegen::generate(&synth::synthesize(&bare, rel).unwrap()).unwrap();
    assert!(
        code.contains("Input to apply now (`force`); always") && !code.contains("`force`, N"),
        "a unit the spec does not state"
    );
}

/// `synth check` locates a design warning about a spec key at its value: the Euler warning at
/// `sampling.discretization`, the barely-acting one at `mpc.cost.qu` (positions counted here
/// from the file's text).
#[test]
fn design_warnings_are_located_at_their_keys() {
    let rel = "spec/vehicle.toml";
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    let text = std::fs::read_to_string(&path).unwrap();
    let design = synth::pipeline::synthesize_file(&path).unwrap();
    let summary = synth::summary_of(&design);
    let at = |prefix: &str, value: &str| {
        let (i, line) = text
            .lines()
            .enumerate()
            .find(|(_, l)| l.starts_with(prefix))
            .unwrap();
        (i + 1, line.find(value).unwrap() + 1)
    };
    for (code, key, prefix, value) in [
        (
            "euler-unstable",
            "sampling.discretization",
            "discretization =",
            "\"euler\"",
        ),
        ("barely-acting", "mpc.cost.qu", "qu =", "0.01"),
    ] {
        let (line, column) = at(prefix, value);
        let block = summary
            .split(&format!("[{code}]"))
            .nth(1)
            .unwrap_or_else(|| panic!("{code}: {summary}"));
        let located = format!("--> {}:{line}:{column} (`{key}`)", design.source.name);
        assert!(
            block.lines().nth(1).is_some_and(|l| l.trim() == located),
            "{code}: expected {located} in {summary}"
        );
    }
}

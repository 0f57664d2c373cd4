//! `[target]`: the values a spec states, the defaults it leaves, and every nonsense value
//! refused at its line:column (counted independently by `common::position`).

mod common;

use common::{VEHICLE, assert_error_at, errors, parses, position};

/// The paper spec with `[target]` holding `body` appended.
fn with_target(body: &str) -> String {
    format!("{VEHICLE}\n[target]\n{body}\n")
}

#[test]
fn stated_values_and_defaults() {
    let src = with_target(
        "name = \"Cortex-M4F\"\nclock_mhz = 168\nstep_share = 0.2\nstack_bytes = 8192\nram_bytes = 16384\nflash_bytes = 65536",
    );
    let s = parses(&src);
    let t = s.target.expect("a target");
    assert_eq!(t.name, "Cortex-M4F");
    assert_eq!(t.clock_hz.value, 168e6, "clock_mhz is in MHz");
    assert_eq!(
        t.period.value, s.sampling.t,
        "period defaults to the sampling period"
    );
    assert_eq!(
        t.cycles_per_instruction.value, 1.0,
        "one instruction per cycle by default"
    );
    assert_eq!(t.step_share.value, 0.2);
    assert_eq!(t.stack_bytes.map(|b| b.value), Some(8192));
    assert_eq!(t.ram_bytes.map(|b| b.value), Some(16384));
    assert_eq!(t.flash_bytes.map(|b| b.value), Some(65536));
    assert!(t.cost.is_none());
    let (line, column) = position(&src, "stack_bytes = ⟪8192");
    assert_eq!(
        (
            t.stack_bytes.unwrap().at.line,
            t.stack_bytes.unwrap().at.column
        ),
        (line, column)
    );
    assert_eq!((t.at.line, t.at.column), position(&src, "[target]"));
    assert_eq!(t.period.at, t.at, "a default points at the header");
    assert!(
        s.mpc.max_iterations_stated,
        "the paper spec writes max_iterations"
    );
}

#[test]
fn no_target_section() {
    let s = parses(VEHICLE);
    assert!(s.target.is_none());
}

#[test]
fn cost_override() {
    let src =
        with_target("clock_mhz = 80\n[target.cost]\nsetup_per_op = 2.5\niteration_per_op = 3");
    let c = parses(&src).target.unwrap().cost.unwrap();
    assert_eq!(
        (c.setup_per_op, c.iteration_per_op, c.fixed),
        (2.5, 3.0, 0.0)
    );
}

#[test]
fn nonsense_clocks_are_located() {
    for (value, what) in [
        ("0", "positive"),
        ("-168", "positive"),
        ("nan", "finite"),
        ("inf", "finite"),
        ("168000000", "not plausible"),
        ("\"168\"", "a number"),
    ] {
        let src = with_target(&format!("clock_mhz = {value}"));
        let d = assert_error_at(
            &errors(&src),
            "target.clock_mhz",
            &src,
            &format!("clock_mhz = ⟪{value}"),
        );
        assert!(d.message.contains(what), "{value}: {d}");
    }
    let src = with_target("clock_mhz = 168000000");
    let d = assert_error_at(
        &errors(&src),
        "target.clock_mhz",
        &src,
        "clock_mhz = ⟪168000000",
    );
    assert!(d.hint.unwrap().contains("MHz"));
}

#[test]
fn a_missing_clock_is_reported_at_the_header() {
    let src = with_target("step_share = 0.5");
    assert_error_at(&errors(&src), "target.clock_mhz", &src, "[target]");
}

#[test]
fn other_nonsense_is_located() {
    let cases = [
        (
            "period = 0.02",
            "target.period",
            "period = ⟪0.02",
            "longer than the sampling period",
        ),
        (
            "period = -0.01",
            "target.period",
            "period = ⟪-0.01",
            "positive",
        ),
        (
            "cycles_per_instruction = 0",
            "target.cycles_per_instruction",
            "cycles_per_instruction = ⟪0",
            "positive",
        ),
        (
            "step_share = 1.5",
            "target.step_share",
            "step_share = ⟪1.5",
            "(0, 1]",
        ),
        (
            "step_share = 0",
            "target.step_share",
            "step_share = ⟪0",
            "(0, 1]",
        ),
        (
            "stack_bytes = 0",
            "target.stack_bytes",
            "stack_bytes = ⟪0",
            "between 1 and",
        ),
        (
            "ram_bytes = -5",
            "target.ram_bytes",
            "ram_bytes = ⟪-5",
            "between 1 and",
        ),
        (
            "flash_bytes = 1.5",
            "target.flash_bytes",
            "flash_bytes = ⟪1.5",
            "integer",
        ),
        ("clock = 168", "target.clock", "clock = 168", "unknown key"),
    ];
    for (line, key, needle, what) in cases {
        let src = with_target(&format!("clock_mhz = 168\n{line}"));
        let d = assert_error_at(&errors(&src), key, &src, needle);
        assert!(d.message.contains(what), "{line}: {d}");
    }
    let src =
        with_target("clock_mhz = 168\n[target.cost]\nsetup_per_op = 0\niteration_per_op = nan");
    let diags = errors(&src);
    assert_error_at(
        &diags,
        "target.cost.setup_per_op",
        &src,
        "setup_per_op = ⟪0",
    );
    assert_error_at(
        &diags,
        "target.cost.iteration_per_op",
        &src,
        "iteration_per_op = ⟪nan",
    );
}

#[test]
fn an_unwritten_max_iterations_is_marked() {
    let src = VEHICLE.replace("max_iterations = 50 ", "# max_iterations = 50 ");
    let s = parses(&src);
    assert!(!s.mpc.max_iterations_stated);
    assert_eq!(s.mpc.max_iterations, 50);
}

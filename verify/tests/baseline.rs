//! The passive baseline follows the plant: an unstable open loop (an inverted pendulum this
//! test writes) leaves it out of the report, with a note that says why and how to have it,
//! unless the spec asks for it; a stable one keeps it. Output units reach the tables.

use verify::controllers::ControllerKind;
use verify::report::{Options, Source};

/// A pendulum `θ̈ = (g/l) θ + u` linearized about upright (`stable`: hanging, damped).
fn pendulum(stable: bool, passive: Option<bool>) -> String {
    let a = if stable {
        "[[0.0, 1.0], [-10.0, -1.0]]"
    } else {
        "[[0.0, 1.0], [10.0, 0.0]]"
    };
    let passive = passive.map_or(String::new(), |p| format!("passive = {p}\n"));
    format!(
        r#"
name = "pendulum"
[plant]
kind = "state_space"
states = ["angle", "rate"]
outputs = ["angle", "rate"]
output_units = ["rad", "rad/s"]
a = {a}
b = [0.0, 1.0]
c = [[1.0, 0.0], [0.0, 1.0]]
[sampling]
period = 0.01
discretization = "zoh"
[mpc]
prediction_horizon = 10
control_horizon = 2
[mpc.cost]
outputs = ["angle", "rate"]
q = [10.0, 1.0]
qu = 0.01
qdu = 0.0
[mpc.constraints]
input_max = 50.0
[controllers]
{passive}[controllers.lqr]
q = [10.0, 1.0]
r = 0.01
[simulation]
plant_step = 0.001
[[simulation.scenario]]
name = "tilted"
disturbance = "none"
x0 = [0.05, 0.0]
duration = 1.0
"#
    )
}

fn report(text: &str) -> (String, Vec<ControllerKind>) {
    let spec = spec::parse_str(text, "pendulum.toml", None).unwrap_or_else(|d| panic!("{d}"));
    let options = Options {
        source: Source::Reference,
        cap: None,
        sweep: false,
    };
    let (report, runs) = verify::report::build(&spec, options, |_, _, _, _| {}).unwrap();
    let kinds = runs.iter().map(|r| r.controller).collect();
    (report.tables(&spec), kinds)
}

#[test]
fn an_unstable_plant_has_no_passive_baseline_unless_asked() {
    let (tables, kinds) = report(&pendulum(false, None));
    assert_eq!(kinds, [ControllerKind::Lqr], "{tables}");
    assert!(
        tables.contains("The passive baseline (u = 0) is left out"),
        "{tables}"
    );
    assert!(tables.contains("real part 3.1623/s"), "√10: {tables}");
    assert!(!tables.contains("vs passive"), "{tables}");
    assert!(tables.contains("| angle (rad) |"), "output units: {tables}");
    let (tables, kinds) = report(&pendulum(false, Some(true)));
    assert_eq!(kinds, [ControllerKind::Passive, ControllerKind::Lqr]);
    assert!(!tables.contains("left out"), "{tables}");
    let (_, kinds) = report(&pendulum(true, None));
    assert_eq!(kinds, [ControllerKind::Passive, ControllerKind::Lqr]);
    let (_, kinds) = report(&pendulum(true, Some(false)));
    assert_eq!(kinds, [ControllerKind::Lqr]);
}

#[test]
fn the_summary_says_the_baseline_is_left_out() {
    let spec = spec::parse_str(&pendulum(false, None), "pendulum.toml", None).unwrap();
    let ir = synth::synthesize(&spec, "pendulum.toml").unwrap();
    let summary = synth::summary(&spec, &ir);
    assert!(
        summary.contains("passive  left out: the open loop is unstable"),
        "{summary}"
    );
}

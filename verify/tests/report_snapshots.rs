//! The result tables of every shipped spec (generated controllers, every
//! scenario, the Table 1 sweep), as insta snapshots. Numbers are printed with 4
//! significant digits, so the snapshots are stable across machines.

use std::path::Path;

use verify::report::{self, Options, Source};

fn tables(rel: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    let spec = spec::load(&path).unwrap_or_else(|d| panic!("{rel}: {d}"));
    let options = Options {
        source: Source::Generated,
        cap: None,
        sweep: true,
    };
    let (report, runs) =
        report::build(&spec, options, |_, _, _, _| {}).unwrap_or_else(|e| panic!("{rel}: {e}"));
    assert_eq!(
        runs.len(),
        report.scenarios.iter().map(|s| s.runs.len()).sum::<usize>()
    );
    report.tables(&spec)
}

#[test]
fn vehicle() {
    insta::assert_snapshot!("vehicle", tables("spec/vehicle.toml"));
}

#[test]
fn vehicle_zoh() {
    insta::assert_snapshot!("vehicle_zoh", tables("spec/vehicle_zoh.toml"));
}

#[test]
fn state_space_example() {
    insta::assert_snapshot!("mass_spring", tables("spec/examples/state_space.toml"));
}

/// The tuned design on plants that are not its model (`[[simulation.variation]]` of
/// `spec/vehicle_tuned.toml`: sprung mass ±20 %, the bump at 40 km/h, a 5 ms actuator lag):
/// the generated controllers, the variations' tables as `verify report` prints them.
#[test]
fn vehicle_tuned_variations() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec/vehicle_tuned.toml");
    let spec = spec::load(&path).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(spec.simulation.variations.len(), 3);
    let mut controllers = report::main_controllers(&spec, Source::Generated).unwrap();
    let results = verify::variation::run(&spec, &mut controllers, None).unwrap();
    let mut text = String::new();
    verify::variation::tables(&report::columns(&spec), &results, &mut text);
    insta::assert_snapshot!("vehicle_tuned_variations", text);
}

#[test]
fn dc_motor_servo() {
    insta::assert_snapshot!(
        "dc_motor_servo",
        tables("spec/examples/dc_motor_servo.toml")
    );
}

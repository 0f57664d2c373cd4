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

#[test]
fn dc_motor_servo() {
    insta::assert_snapshot!(
        "dc_motor_servo",
        tables("spec/examples/dc_motor_servo.toml")
    );
}

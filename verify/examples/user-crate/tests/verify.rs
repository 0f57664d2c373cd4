//! The spec's closed-loop scenarios and the per-step independent cross-check,
//! run against this crate's compiled `suv` module, result tables snapshotted.

use user_crate_example::{SUV_SOURCE, suv};
use verify::controllers::{Controller, generated};
use verify::embedded::{Suite, crosscheck_table};

/// The module's controllers, in the spec's order.
fn controllers() -> Vec<Box<dyn Controller>> {
    vec![
        generated(suv::lqr::Controller::new()),
        generated(suv::mpc::Controller::new()),
        generated(suv::tsfo_mpc::Controller::new()),
    ]
}

fn suite() -> Suite {
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/spec/suv.toml");
    Suite::new(spec, SUV_SOURCE, controllers()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_step_agrees_with_the_independent_qp() {
    // an error (with the whole step) at the first step that disagrees
    let rows = suite().crosscheck(None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(rows.len(), 4); // 2 scenarios × (mpc, tsfo_mpc)
    insta::assert_snapshot!("crosscheck", crosscheck_table(&rows));
}

#[test]
fn closed_loop_tables() {
    let tables = suite().tables(None).unwrap_or_else(|e| panic!("{e}"));
    insta::assert_snapshot!("tables", tables);
}

#[test]
fn the_module_is_checked_against_the_spec() {
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/spec/suv.toml");
    let edited = SUV_SOURCE.replacen("pub const", "pub  const", 1);
    let err = Suite::new(spec, &edited, controllers())
        .err()
        .expect("refused");
    assert!(err.to_string().contains("stale"), "{err}");
}

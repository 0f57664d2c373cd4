//! The compiled fuzzy layer (§6) against direct evaluations of the tables.

mod common;

use common::*;
use spec::{Discretization, Weight};
use synth::discretize::{Continuous, discretize};
use synth::fuzzy::{compile, memberships, schedule, weight_box};

/// A state with suspension deflection `e_r` and body acceleration `e_c` (u = 0).
fn state_for(e_r: f64, e_c: f64) -> Vec<f64> {
    let car = paper_car();
    // z̈b = (−cs ż_b + cs ż_w − ks (zb − zw)) / mb with żb = 0.
    let x2 = (e_c + car.ks / car.mb * e_r) * car.mb / car.cs;
    vec![0.0, x2, e_r, 0.0]
}

fn compiled() -> (synth::ir::FuzzyIr, spec::Fuzzy) {
    let s = paper_spec();
    let cont = Continuous::from_plant(&s.plant).unwrap();
    let d = discretize(&cont, 0.01, Discretization::Euler).unwrap();
    let f = s.fuzzy.unwrap();
    (
        compile(&f, &d, &s.plant.outputs, &s.plant.input_names(), 3).unwrap(),
        f,
    )
}

#[test]
fn compiled_inputs_are_the_output_rows() {
    let (ir, _) = compiled();
    let car = paper_car();
    assert_eq!(ir.rows.signal, "susp_defl");
    assert_eq!(ir.rows.c, vec![0.0, 0.0, 1.0, 0.0]);
    assert_eq!(ir.rows.d, [0.0]);
    assert_eq!(ir.columns.signal, "body_acc");
    assert!(close(ir.columns.d[0], 1.0 / car.mb, 1e-15));
    let expected = [-0.085, -0.0425, 0.0, 0.0425, 0.085];
    for (p, e) in ir.rows.peaks.iter().zip(expected) {
        assert!((p - e).abs() < 1e-15);
    }
    assert_eq!(
        ir.tables.iter().map(|t| t.weight).collect::<Vec<_>>(),
        [0, 1, 2, 4]
    );
}

#[test]
fn at_the_peaks_the_weight_is_gain_times_the_table_entry() {
    let (ir, f) = compiled();
    let nominal = [50.0, 50.0, 60.0, 0.01, 1.5];
    for (r, &er) in ir.rows.peaks.iter().enumerate() {
        for (c, &ec) in ir.columns.peaks.iter().enumerate() {
            let w = schedule(&ir, &nominal, &state_for(er, ec), &[0.0]);
            for t in &f.tables {
                let k = match t.weight {
                    Weight::Q(k) => k,
                    Weight::Qu(_) => 3,
                    Weight::Qdu(_) => 4,
                };
                assert!(
                    (w[k] - t.gain * t.values[r][c]).abs() < 1e-9,
                    "r={r} c={c} {k}"
                );
            }
            assert_eq!(w[3], 0.01, "qu has no table and stays nominal");
        }
    }
}

#[test]
fn between_peaks_it_interpolates_bilinearly_and_clamps_outside() {
    let (ir, f) = compiled();
    let nominal = [50.0, 50.0, 60.0, 0.01, 1.5];
    let q1 = &f.tables[0].values;
    // Midway between rows 1, 2 and columns 3, 4: each corner weighs 1/4.
    let er = 0.5 * (ir.rows.peaks[1] + ir.rows.peaks[2]);
    let ec = 0.5 * (ir.columns.peaks[3] + ir.columns.peaks[4]);
    let w = schedule(&ir, &nominal, &state_for(er, ec), &[0.0]);
    let expected = 50.0 * 0.25 * (q1[1][3] + q1[1][4] + q1[2][3] + q1[2][4]);
    assert!((w[0] - expected).abs() < 1e-9);
    // A quarter of the way: memberships 0.75 / 0.25 on the rows.
    let er = ir.rows.peaks[1] + 0.25 * (ir.rows.peaks[2] - ir.rows.peaks[1]);
    let w = schedule(&ir, &nominal, &state_for(er, ir.columns.peaks[0]), &[0.0]);
    assert!((w[0] - 50.0 * (0.75 * q1[1][0] + 0.25 * q1[2][0])).abs() < 1e-9);
    // Outside the domain: clamped to the end sets.
    let w_far = schedule(&ir, &nominal, &state_for(1.0, -50.0), &[0.0]);
    assert!((w_far[0] - 50.0 * q1[4][0]).abs() < 1e-9);
    // The previous input enters the body acceleration through D = 1/mb.
    let car = paper_car();
    let w_u = schedule(&ir, &nominal, &state_for(0.0, 0.0), &[0.6 * car.mb]);
    let w_e = schedule(&ir, &nominal, &state_for(0.0, 0.6), &[0.0]);
    assert!((w_u[0] - w_e[0]).abs() < 1e-9);
}

#[test]
fn memberships_are_a_partition_of_unity() {
    let peaks = [-1.0, -0.5, 0.0, 0.5, 1.0];
    for k in 0..=400 {
        let e = -1.5 + 3.0 * k as f64 / 400.0;
        let m = memberships(&peaks, e);
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-12, "e = {e}");
        assert!(m.iter().filter(|&&v| v > 0.0).count() <= 2);
    }
}

#[test]
fn weight_box_spans_gain_times_the_table_range() {
    let (ir, _) = compiled();
    let b = weight_box(&ir, &[50.0, 50.0, 60.0, 0.01, 1.5]);
    let expect = [
        (14.0, 49.0),
        (11.5, 47.0),
        (0.0, 53.4),
        (0.01, 0.01),
        (0.45, 0.87),
    ];
    for (got, e) in b.iter().zip(expect) {
        assert!(
            (got.0 - e.0).abs() < 1e-9 && (got.1 - e.1).abs() < 1e-9,
            "{got:?} vs {e:?}"
        );
    }
}

/// Every fuzzy domain the spec accepts lowers — the parser's representability test
/// (`spec/src/parse/fuzzy.rs`) is the lowering's spacing test (issue #28: `[10, 10.000000001]`
/// passed the parser and failed the emitter, whose test did not scale with the peaks'
/// magnitude) — in `f64` and `f32`, at magnitudes from 1e-300 to 1e300 (f32: 1e-30 to 1e30),
/// relative widths from 1e-17 to 1, both signs; and both answers occur.
#[test]
fn every_domain_the_spec_accepts_lowers() {
    use rand::Rng;
    const ROWS: &str = "min = -0.085, max = 0.085";
    let bases = [
        include_str!("../../spec/vehicle.toml"),
        include_str!("../../spec/vehicle_f32.toml"),
    ];
    let mut rng = rng(28);
    let (mut accepted, mut refused) = (0, 0);
    for k in 0..160 {
        let f32 = k % 2 == 1;
        let decades = if f32 { 30.0 } else { 300.0 };
        let magnitude = 10f64.powf(rng.random_range(-decades..decades));
        let relative = 10f64.powf(rng.random_range(-17.0..0.0));
        let lo = if rng.random_bool(0.5) {
            magnitude
        } else {
            -magnitude
        };
        let hi = lo + magnitude * relative;
        if hi <= lo || !hi.is_finite() {
            continue;
        }
        let text =
            bases[usize::from(f32)].replacen(ROWS, &format!("min = {lo:e}, max = {hi:e}"), 1);
        let Ok(spec) = spec::parse_str(&text, "domain.toml", None) else {
            refused += 1;
            continue;
        };
        accepted += 1;
        let ir = synth::synthesize(&spec, "domain.toml")
            .unwrap_or_else(|e| panic!("[{lo:e}, {hi:e}] (f32: {f32}): synthesis: {e}"));
        if let Err(e) = lower::lower(&ir) {
            panic!(
                "[{lo:e}, {hi:e}] (f32: {f32}): accepted by the spec, refused by the lowering: {e}"
            );
        }
    }
    assert!(
        accepted > 20 && refused > 20,
        "{accepted} accepted, {refused} refused"
    );
}

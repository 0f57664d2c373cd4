//! Model-stability and passive-feasibility diagnostics against independent
//! computations.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector};
use spec::{Discretization, Road, Scenario, Softness};
use synth::diagnostics::feasibility::passive_peaks;
use synth::discretize::Continuous;
use synth::ir::Severity;

#[test]
fn euler_instability_is_reported_and_zoh_is_not() {
    let ir = synth::synthesize(&paper_spec(), "p").unwrap();
    let d = ir
        .diagnostics
        .iter()
        .find(|d| d.code == "euler-unstable")
        .expect("warning");
    assert_eq!(d.severity, Severity::Warning);
    assert!(d.message.contains("1.0046"), "{}", d.message);
    assert!(d.hint.as_deref().unwrap_or("").contains("zoh"));
    let mut s = paper_spec();
    s.sampling.discretization = Discretization::Zoh;
    let ir = synth::synthesize(&s, "p").unwrap();
    assert!(ir.diagnostics.iter().all(|d| !d.code.contains("unstable")));
}

/// Passive bump response by exact ZOH steps of 0.1 ms with the road velocity
/// taken at mid-step (an independent integrator), peak tire load kt·x4.
fn reference_peak_tire_load() -> f64 {
    let car = paper_car();
    let (a, _, f, _, _) = continuous(&car.plant());
    let h = 1e-4;
    let mut m = DMatrix::zeros(5, 5);
    m.view_mut((0, 0), (4, 4)).copy_from(&a);
    m.view_mut((0, 4), (4, 1)).copy_from(&f);
    let e = (m * h).exp();
    let (ad, fd) = (
        e.view((0, 0), (4, 4)).into_owned(),
        e.view((0, 4), (4, 1)).into_owned(),
    );
    let (height, length, speed, start) = (0.07, 0.8, 20.0 / 3.6, 0.5);
    let mut x = DVector::zeros(4);
    let mut peak: f64 = 0.0;
    for k in 0..30_000 {
        let t = (k as f64 + 0.5) * h - start;
        let w = if (0.0..=length / speed).contains(&t) {
            height / 2.0
                * (2.0 * std::f64::consts::PI * speed / length)
                * (2.0 * std::f64::consts::PI * speed * t / length).sin()
        } else {
            0.0
        };
        x = &ad * x + &fd * w;
        peak = peak.max((car.kt * x[3]).abs());
    }
    peak
}

#[test]
fn passive_bump_exceeds_the_hard_tire_load_bound() {
    let s = paper_spec();
    let cont = Continuous::from_plant(&s.plant).unwrap();
    let peaks = passive_peaks(
        &cont,
        0.001,
        &s.simulation.scenarios[0],
        &s.mpc.constraints.outputs,
    )
    .unwrap();
    let reference = reference_peak_tire_load();
    assert!(
        close(peaks[1].value, reference, 5e-3),
        "{} vs {reference}",
        peaks[1].value
    );
    assert!(
        peaks[1].value > 4800.0 && peaks[1].value < 5300.0,
        "§5: about 5000 N"
    );
    let ir = synth::synthesize(&s, "p").unwrap();
    let w: Vec<_> = ir
        .diagnostics
        .iter()
        .filter(|d| d.code == "passive-exceeds-hard-bound")
        .collect();
    assert!(
        w.iter()
            .any(|d| d.message.contains("tire_load") && d.message.contains("4300"))
    );
    assert!(
        w.iter()
            .all(|d| d.severity == Severity::Warning && d.hint.is_some())
    );
    assert!(w.iter().all(|d| d.message.contains("the road alone")));
}

/// A plant that is not a car is not said to be on a road: its disturbance drives it.
#[test]
fn a_plant_that_is_not_a_car_hears_of_its_disturbance_not_a_road() {
    let text = include_str!("../../spec/examples/state_space.toml")
        .replace("max = 0.02                     # m", "max = 0.001")
        .replace(
            "soft = { quadratic = 1e4 }     # linear defaults to 0\n",
            "",
        );
    let s = spec::parse_str(&text, "ss.toml", None).unwrap();
    let ir = synth::synthesize(&s, "ss.toml").unwrap();
    let w: Vec<_> = ir
        .diagnostics
        .iter()
        .filter(|d| d.code == "passive-exceeds-hard-bound")
        .collect();
    assert!(!w.is_empty(), "{:#?}", ir.diagnostics);
    for d in w {
        assert!(
            d.message.contains("the disturbance (u = 0) alone"),
            "{}",
            d.message
        );
        assert!(!d.message.contains("road"), "{}", d.message);
    }
}

#[test]
fn soft_or_loose_bounds_do_not_warn() {
    let mut s = paper_spec();
    s.mpc.constraints.outputs[1].softness = Softness::Soft {
        linear: 10.0,
        quadratic: 100.0,
    };
    s.mpc.constraints.outputs[0].max = 1.0;
    let ir = synth::synthesize(&s, "p").unwrap();
    assert!(
        ir.diagnostics
            .iter()
            .all(|d| d.code != "passive-exceeds-hard-bound")
    );
    let info = ir
        .diagnostics
        .iter()
        .find(|d| d.code == "passive-exceeds-soft-bound")
        .expect("info");
    assert_eq!(info.severity, Severity::Info);
}

#[test]
fn random_and_csv_roads_run() {
    let s = paper_spec();
    let cont = Continuous::from_plant(&s.plant).unwrap();
    let random = Scenario {
        name: "random".into(),
        duration: 5.0,
        road: Road::Random {
            gq: 6.4e-5,
            n0: 0.1,
            n00: 0.011,
            speed: 20.0,
            noise_step: 0.005,
            noise_power: 1.0,
            seed: 1,
        },
        options: Default::default(),
    };
    let p = passive_peaks(&cont, 0.001, &random, &s.mpc.constraints.outputs).unwrap();
    assert!(p[1].value > 0.0 && p[1].value.is_finite());
    // Quadrupling Gq doubles the response (linear in √Gq, same noise).
    let mut rough = random.clone();
    if let Road::Random { gq, .. } = &mut rough.road {
        *gq *= 4.0;
    }
    let p4 = passive_peaks(&cont, 0.001, &rough, &s.mpc.constraints.outputs).unwrap();
    assert!(close(p4[1].value, 2.0 * p[1].value, 1e-9));
    // A CSV ramp of 1 cm over 0.1 s: the tire deflects during the ramp only.
    let csv = Scenario {
        name: "step".into(),
        duration: 2.0,
        road: Road::Csv {
            path: "x.csv".into(),
            samples: vec![(0.0, 0.0), (0.5, 0.0), (0.6, 0.01), (3.0, 0.01)],
        },
        options: Default::default(),
    };
    let pc = passive_peaks(&cont, 0.001, &csv, &s.mpc.constraints.outputs).unwrap();
    assert!(
        pc[1].value > 100.0 && pc[1].time > 0.5 && pc[1].time < 0.8,
        "{:?}",
        pc[1]
    );
}

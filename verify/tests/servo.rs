//! The shipped servo, `spec/examples/dc_motor_servo.toml` (a DC motor position loop of three
//! states, its angle following a set-point): its generated `lqr` and `mpc`, run by verify's
//! simulator on the exact continuous plant, must bring the angle to every set-point of its
//! scenarios with no steady-state error (the plant without load is the model: 1e-9 of the
//! set-point), settle within 2 % inside the run, and come to rest at the steady state
//! `x̄ = (r, 0, 0)` (the plant's integrator: no voltage holds any angle); the reachability
//! flag is set at every step (the steady state needs no voltage).

use std::path::Path;

use verify::metrics::RunMetrics;
use verify::{registry, sim};

#[test]
fn the_servo_reaches_its_set_points_without_offset() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec/examples/dc_motor_servo.toml");
    let spec = spec::load(&path).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(spec.mpc.cost.reference.len(), 1);
    let mut controllers = registry::generated_controllers(&spec).unwrap();
    assert_eq!(controllers.len(), 2, "lqr and mpc (passive is off)");
    for scenario in &spec.simulation.scenarios {
        let target = scenario.options.setpoints[0].last();
        assert!(
            target.abs() >= 1.0,
            "{}: a set-point to reach",
            scenario.name
        );
        for c in controllers.iter_mut() {
            let run = sim::simulate(&spec, scenario, c.as_mut(), None).unwrap();
            let what = format!("{} / {}", scenario.name, c.kind());
            let metrics = RunMetrics::of(&spec, &run);
            let t = &metrics.tracking[0];
            assert_eq!(t.output, "angle");
            assert!(
                t.steady_state_error.abs() <= 1e-9 * target.abs(),
                "{what}: e = {:e}",
                t.steady_state_error
            );
            let settled = t.settling_time.expect("settles within the run");
            assert!(settled < 1.5, "{what}: settles in {settled} s");
            assert!(t.overshoot.unwrap() < 10.0, "{what}: {t:?}");
            // at rest at the steady state: the angle at the set-point, no speed, no current
            let last = run.samples.last().unwrap();
            assert!((last.x[0] - target).abs() <= 1e-9 * target.abs(), "{what}");
            assert!(
                last.x[1].abs() < 1e-8 && last.x[2].abs() < 1e-8,
                "{what}: {:?}",
                last.x
            );
            assert!(run.decisions.iter().all(|d| d.reachable), "{what}");
            assert_eq!(metrics.unreachable_steps, 0);
        }
    }
}

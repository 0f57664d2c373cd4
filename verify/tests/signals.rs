//! Scenarios of a plant that is not a car (the DC motor of `verify::fixture`,
//! a spec the test writes): initial-state responses and disturbance signals,
//! against the closed-form solution of the motor, `θ̈ = −a θ̇ + b u − c τ`.

use verify::controllers::Passive;
use verify::fixture;
use verify::sim;

const A: f64 = 2.6; // (b + K²/R)/J, 1/s
const C: f64 = 1000.0; // 1/J

/// Passive from x0 = [0.5, 0] with no torque: nothing moves. The LQR brings the
/// angle back to 0.
#[test]
fn initial_state_response() {
    let spec = fixture::parse(fixture::DC_MOTOR, "dc_motor.toml");
    let release = &spec.simulation.scenarios[0];
    let run = sim::simulate(&spec, release, &mut Passive::default(), None).unwrap();
    assert_eq!(run.samples[0].x, [0.5, 0.0]);
    let last = run.samples.last().unwrap();
    assert!((last.x[0] - 0.5).abs() < 1e-12 && last.x[1].abs() < 1e-12);
    assert!(run.samples.iter().all(|s| s.w == 0.0));

    let mut lqr = verify::reference_controllers::reference_controllers(&spec)
        .unwrap()
        .into_iter()
        .find(|c| c.kind() == verify::controllers::ControllerKind::Lqr)
        .unwrap();
    let run = sim::simulate(&spec, release, lqr.as_mut(), None).unwrap();
    let last = run.samples.last().unwrap();
    assert!(last.x[0].abs() < 0.01, "angle {} after 1 s", last.x[0]);
}

/// A load-torque step τ from t0 on, passive: ω(t) = −(cτ/a)(1 − e^{−a(t−t0)}),
/// θ(t) = −(cτ/a)((t−t0) − (1 − e^{−a(t−t0)})/a).
#[test]
fn load_step_matches_the_closed_form() {
    let spec = fixture::parse(fixture::DC_MOTOR, "dc_motor.toml");
    let step = &spec.simulation.scenarios[1];
    let run = sim::simulate(&spec, step, &mut Passive::default(), None).unwrap();
    let (tau, t0) = (0.01, 0.2);
    for s in run.samples.iter().step_by(50) {
        let dt = (s.t - t0).max(0.0);
        let decay = 1.0 - (-A * dt).exp();
        let omega = -C * tau / A * decay;
        let theta = -C * tau / A * (dt - decay / A);
        assert!(
            (s.x[1] - omega).abs() < 1e-9 * (1.0 + omega.abs()),
            "t = {}",
            s.t
        );
        assert!(
            (s.x[0] - theta).abs() < 1e-9 * (1.0 + theta.abs()),
            "t = {}",
            s.t
        );
        let w = if s.t >= t0 - 1e-12 { tau } else { 0.0 };
        assert!((s.w - w).abs() < 1e-12, "t = {}: w = {}", s.t, s.w);
    }
}

/// A pulse of τ over [t0, t0 + width): the speed at the pulse's end is the
/// step response at `width`, then decays freely.
#[test]
fn load_pulse_matches_the_closed_form() {
    let spec = fixture::parse(fixture::DC_MOTOR, "dc_motor.toml");
    let pulse = &spec.simulation.scenarios[2];
    let run = sim::simulate(&spec, pulse, &mut Passive::default(), None).unwrap();
    let (tau, t0, width) = (0.02, 0.1, 0.05);
    let at_end = -C * tau / A * (1.0 - (-A * width).exp());
    for s in run.samples.iter().step_by(25) {
        let omega = if s.t <= t0 {
            0.0
        } else if s.t <= t0 + width {
            -C * tau / A * (1.0 - (-A * (s.t - t0)).exp())
        } else {
            at_end * (-A * (s.t - t0 - width)).exp()
        };
        assert!(
            (s.x[1] - omega).abs() < 1e-9 * (1.0 + omega.abs()),
            "t = {}",
            s.t
        );
    }
}

//! The README's usage example, compiled and run.

use generated::vehicle::{
    Status,
    tsfo_mpc::{Controller, Input},
};

#[test]
fn readme_example() {
    let mut controller = Controller::new(); // a const fn: it can also initialize a static
    // x = [body velocity, wheel velocity, suspension deflection, tire deflection], u_prev in N
    let out = controller.step(&Input {
        x: [0.1, -0.2, 0.01, -0.002],
        u_prev: 0.0,
    });
    assert!(out.u.abs() <= 3000.0 && out.status == Status::Optimal);
    assert!(out.u != 0.0, "a deflected suspension gets a force");
}

#[test]
fn controller_lives_in_a_static() {
    static CONTROLLER: Controller = Controller::new();
    assert_eq!(
        format!(
            "{:?}",
            CONTROLLER
                .clone()
                .step(&Input {
                    x: [0.0; 4],
                    u_prev: 0.0
                })
                .status
        ),
        "Optimal"
    );
}

/// `codegen/API.md`'s example of the controller interface: one function for any controller
/// of any module.
fn first_move<C: synth_runtime::Controller>(
    c: &mut C,
    x: &[C::Real],
    u_prev: C::Real,
) -> Option<C::Real> {
    use synth_runtime::Decision as _;
    let input = C::input(x, &[u_prev], &[])?; // None: wrong length (or a preview is needed)
    c.step(&input).u().first().copied()
}

#[test]
fn one_function_steps_the_controllers_of_two_modules() {
    use generated::{mass_spring, vehicle, vehicle_f32};
    let x = [0.1, -0.2, 0.01, -0.002];
    let by_trait = first_move(&mut vehicle::mpc::Controller::new(), &x, 0.0);
    let direct = vehicle::mpc::Controller::new().step(&vehicle::mpc::Input { x, u_prev: 0.0 });
    assert_eq!(by_trait, Some(direct.u));
    let lqr = first_move(&mut vehicle::lqr::Controller::new(), &x, 0.0);
    assert_eq!(
        lqr,
        Some(
            vehicle::lqr::Controller::new()
                .step(&vehicle::lqr::Input { x })
                .u
        )
    );
    let x32 = x.map(|v| v as f32);
    let by_trait = first_move(&mut vehicle_f32::tsfo_mpc::Controller::new(), &x32, 0.0);
    assert!(by_trait.is_some_and(|u| u != 0.0 && u.abs() <= 3000.0));
    // a state of the wrong length is refused, not a panic
    assert_eq!(
        first_move(&mut mass_spring::mpc::Controller::new(), &x, 0.0),
        None
    );
    let n = <mass_spring::mpc::Controller as synth_runtime::Controller>::NX;
    let u = first_move(
        &mut mass_spring::mpc::Controller::new(),
        &vec![0.01; n],
        0.0,
    );
    assert!(u.is_some());
}

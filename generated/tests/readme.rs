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

//! The generated controllers never touch the heap: a counting global allocator sees zero
//! allocations across 10 000+ `step` calls of every generated controller, on random states
//! that include NaN, infinities and values large enough to overflow the QP data (`1e300`,
//! and `1e30`, finite in `f32` too). The `f32` modules get the same draws rounded to `f32`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::any::type_name;
use std::cell::Cell;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth_runtime::{Controller, Decision, Kind, Real};

/// Forwards to the system allocator, counting allocations of the current thread (the test
/// harness allocates on other threads).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

const STEPS: usize = 10_000;

/// A random measurement entry: mostly plausible, sometimes NaN, infinite or huge.
fn entry(rng: &mut ChaCha8Rng, scale: f64) -> f64 {
    match rng.random_range(0..100) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => -f64::INFINITY,
        3 => 1e300,
        4 => 1e30,
        _ => scale * rng.random_range(-1.0..1.0),
    }
}

/// Run `step` of `controller` on random inputs (the state, then for an MPC the previous
/// input and the preview); returns the allocations counted around the calls and checks
/// every returned input against the bound `u_max`.
fn exercise<C: Controller>(mut controller: C, u_max: C::Real) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut counted = 0u64;
    let draw = |n: usize, scale: f64, rng: &mut ChaCha8Rng| -> Vec<C::Real> {
        (0..n)
            .map(|_| C::Real::from_f64(entry(rng, scale)))
            .collect()
    };
    for _ in 0..STEPS {
        let x = draw(C::NX, 0.05, &mut rng);
        let (u_prev, preview) = if C::KIND == Kind::Lqr {
            (Vec::new(), Vec::new())
        } else {
            (draw(1, 3000.0, &mut rng), draw(C::N_PREVIEW, 0.5, &mut rng))
        };
        // a reference, for a controller that follows one (none otherwise)
        let reference = draw(C::N_REFERENCE, 2.0, &mut rng);
        let input = C::tracking_input(&x, &u_prev, &reference, &preview)
            .expect("an input of the module's sizes");
        let before = allocations();
        let out = controller.step(&input);
        counted += allocations() - before;
        let u = out.u()[0];
        assert!(
            u.abs() <= u_max,
            "{}: |u| = {u:?} > U_MAX",
            type_name::<C>()
        );
    }
    counted
}

/// [`exercise`] for a controller of `NU` inputs, each returned input checked against its own
/// bound.
fn exercise_inputs<C: Controller, const NU: usize>(mut controller: C, u_max: [C::Real; NU]) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(43);
    let mut counted = 0u64;
    let draw = |n: usize, scale: f64, rng: &mut ChaCha8Rng| -> Vec<C::Real> {
        (0..n)
            .map(|_| C::Real::from_f64(entry(rng, scale)))
            .collect()
    };
    for _ in 0..STEPS {
        let x = draw(C::NX, 0.05, &mut rng);
        let (u_prev, preview) = if C::KIND == Kind::Lqr {
            (Vec::new(), Vec::new())
        } else {
            (
                draw(NU, 2000.0, &mut rng),
                draw(C::N_PREVIEW, 0.05, &mut rng),
            )
        };
        let input = C::input(&x, &u_prev, &preview).expect("an input of the module's sizes");
        let before = allocations();
        let out = controller.step(&input);
        counted += allocations() - before;
        assert_eq!(out.u().len(), NU);
        for (r, (u, max)) in out.u().iter().zip(&u_max).enumerate() {
            assert!(
                u.abs() <= *max,
                "{}: |u[{r}]| = {u:?} > U_MAX",
                type_name::<C>()
            );
        }
    }
    counted
}

/// The cars: two and four inputs, f64 and f32.
#[test]
fn the_cars_controllers_do_not_allocate() {
    use generated::{full_car, full_car_f32, half_car};
    let counts = [
        (
            "half_car::lqr",
            exercise_inputs(half_car::lqr::Controller::new(), half_car::lqr::U_MAX),
        ),
        (
            "half_car::mpc",
            exercise_inputs(half_car::mpc::Controller::new(), half_car::mpc::U_MAX),
        ),
        (
            "half_car::tsfo_mpc",
            exercise_inputs(
                half_car::tsfo_mpc::Controller::new(),
                half_car::tsfo_mpc::U_MAX,
            ),
        ),
        (
            "full_car::lqr",
            exercise_inputs(full_car::lqr::Controller::new(), full_car::lqr::U_MAX),
        ),
        (
            "full_car::mpc",
            exercise_inputs(full_car::mpc::Controller::new(), full_car::mpc::U_MAX),
        ),
        (
            "full_car::tsfo_mpc",
            exercise_inputs(
                full_car::tsfo_mpc::Controller::new(),
                full_car::tsfo_mpc::U_MAX,
            ),
        ),
        (
            "full_car_f32::lqr",
            exercise_inputs(
                full_car_f32::lqr::Controller::new(),
                full_car_f32::lqr::U_MAX,
            ),
        ),
        (
            "full_car_f32::mpc",
            exercise_inputs(
                full_car_f32::mpc::Controller::new(),
                full_car_f32::mpc::U_MAX,
            ),
        ),
        (
            "full_car_f32::tsfo_mpc",
            exercise_inputs(
                full_car_f32::tsfo_mpc::Controller::new(),
                full_car_f32::tsfo_mpc::U_MAX,
            ),
        ),
    ];
    for (name, count) in counts {
        assert_eq!(count, 0, "{name} allocated {count} times in {STEPS} steps");
    }
}

#[test]
fn counter_sees_heap_allocations() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(
        allocations() > before,
        "the counting allocator does not count"
    );
    drop(v);
}

#[test]
fn generated_controllers_do_not_allocate() {
    use codegen_fixtures::{fixture_lqr, fixture_plain};
    use generated::{
        dc_motor_servo, mass_spring, vehicle, vehicle_f32, vehicle_tuned, vehicle_zoh,
        vehicle_zoh_f32,
    };
    let counts = [
        (
            "vehicle::lqr",
            exercise(vehicle::lqr::Controller::new(), vehicle::lqr::U_MAX),
        ),
        (
            "vehicle::mpc",
            exercise(vehicle::mpc::Controller::new(), vehicle::mpc::U_MAX),
        ),
        (
            "vehicle::tsfo_mpc",
            exercise(
                vehicle::tsfo_mpc::Controller::new(),
                vehicle::tsfo_mpc::U_MAX,
            ),
        ),
        (
            "vehicle_zoh::lqr",
            exercise(vehicle_zoh::lqr::Controller::new(), vehicle_zoh::lqr::U_MAX),
        ),
        (
            "vehicle_zoh::mpc",
            exercise(vehicle_zoh::mpc::Controller::new(), vehicle_zoh::mpc::U_MAX),
        ),
        (
            "vehicle_zoh::tsfo_mpc",
            exercise(
                vehicle_zoh::tsfo_mpc::Controller::new(),
                vehicle_zoh::tsfo_mpc::U_MAX,
            ),
        ),
        (
            "vehicle_tuned::lqr",
            exercise(
                vehicle_tuned::lqr::Controller::new(),
                vehicle_tuned::lqr::U_MAX,
            ),
        ),
        (
            "vehicle_tuned::mpc",
            exercise(
                vehicle_tuned::mpc::Controller::new(),
                vehicle_tuned::mpc::U_MAX,
            ),
        ),
        (
            "vehicle_tuned::tsfo_mpc",
            exercise(
                vehicle_tuned::tsfo_mpc::Controller::new(),
                vehicle_tuned::tsfo_mpc::U_MAX,
            ),
        ),
        (
            "vehicle_f32::lqr",
            exercise(vehicle_f32::lqr::Controller::new(), vehicle_f32::lqr::U_MAX),
        ),
        (
            "vehicle_f32::mpc",
            exercise(vehicle_f32::mpc::Controller::new(), vehicle_f32::mpc::U_MAX),
        ),
        (
            "vehicle_f32::tsfo_mpc",
            exercise(
                vehicle_f32::tsfo_mpc::Controller::new(),
                vehicle_f32::tsfo_mpc::U_MAX,
            ),
        ),
        (
            "vehicle_zoh_f32::lqr",
            exercise(
                vehicle_zoh_f32::lqr::Controller::new(),
                vehicle_zoh_f32::lqr::U_MAX,
            ),
        ),
        (
            "vehicle_zoh_f32::mpc",
            exercise(
                vehicle_zoh_f32::mpc::Controller::new(),
                vehicle_zoh_f32::mpc::U_MAX,
            ),
        ),
        (
            "vehicle_zoh_f32::tsfo_mpc",
            exercise(
                vehicle_zoh_f32::tsfo_mpc::Controller::new(),
                vehicle_zoh_f32::tsfo_mpc::U_MAX,
            ),
        ),
        (
            "mass_spring::lqr",
            exercise(mass_spring::lqr::Controller::new(), mass_spring::lqr::U_MAX),
        ),
        (
            "dc_motor_servo::lqr",
            exercise(
                dc_motor_servo::lqr::Controller::new(),
                dc_motor_servo::lqr::U_MAX,
            ),
        ),
        (
            "dc_motor_servo::mpc",
            exercise(
                dc_motor_servo::mpc::Controller::new(),
                dc_motor_servo::mpc::U_MAX,
            ),
        ),
        (
            "mass_spring::mpc",
            exercise(mass_spring::mpc::Controller::new(), mass_spring::mpc::U_MAX),
        ),
        (
            "fixture_plain::tsfo_mpc",
            exercise(
                fixture_plain::tsfo_mpc::Controller::new(),
                fixture_plain::tsfo_mpc::U_MAX,
            ),
        ),
        (
            "fixture_lqr::lqr",
            exercise(fixture_lqr::lqr::Controller::new(), fixture_lqr::lqr::U_MAX),
        ),
    ];
    for (name, count) in counts {
        assert_eq!(count, 0, "{name} allocated {count} times in {STEPS} steps");
    }
}

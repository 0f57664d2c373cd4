//! The generated controllers never touch the heap: a counting global allocator sees zero
//! allocations across 10 000+ `step` calls of every generated controller, on random states
//! that include NaN, infinities and values large enough to overflow the QP data (`1e300`,
//! and `1e30`, finite in `f32` too). The `f32` modules get the same draws rounded to `f32`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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

/// Run `step` of one controller on random inputs; returns the allocations counted around
/// the calls and checks the bound on every returned force.
macro_rules! exercise {
    ($m:path, $build:expr) => {{
        use $m as m;
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let mut controller = m::Controller::new();
        let mut counted = 0u64;
        for _ in 0..STEPS {
            let input: m::Input = ($build)(&mut rng);
            let before = allocations();
            let out = controller.step(&input);
            counted += allocations() - before;
            assert!(
                out.u.abs() <= m::U_MAX,
                "{}: |u| = {} > U_MAX",
                stringify!($m),
                out.u
            );
        }
        counted
    }};
}

/// An MPC input without road preview.
macro_rules! mpc_input {
    ($m:path) => {
        |rng: &mut ChaCha8Rng| {
            use $m as m;
            m::Input {
                x: core::array::from_fn(|_| entry(rng, 0.05) as _),
                u_prev: entry(rng, 3000.0) as _,
            }
        }
    };
    ($m:path, preview) => {
        |rng: &mut ChaCha8Rng| {
            use $m as m;
            m::Input {
                x: core::array::from_fn(|_| entry(rng, 0.05) as _),
                u_prev: entry(rng, 3000.0) as _,
                preview: core::array::from_fn(|_| entry(rng, 0.5) as _),
            }
        }
    };
}

/// An LQR input.
macro_rules! lqr_input {
    ($m:path) => {
        |rng: &mut ChaCha8Rng| {
            use $m as m;
            m::Input {
                x: core::array::from_fn(|_| entry(rng, 0.05) as _),
            }
        }
    };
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
        mass_spring, vehicle, vehicle_f32, vehicle_tuned, vehicle_zoh, vehicle_zoh_f32,
    };
    let counts = [
        (
            "vehicle::lqr",
            exercise!(vehicle::lqr, lqr_input!(vehicle::lqr)),
        ),
        (
            "vehicle::mpc",
            exercise!(vehicle::mpc, mpc_input!(vehicle::mpc)),
        ),
        (
            "vehicle::tsfo_mpc",
            exercise!(vehicle::tsfo_mpc, mpc_input!(vehicle::tsfo_mpc)),
        ),
        (
            "vehicle_zoh::lqr",
            exercise!(vehicle_zoh::lqr, lqr_input!(vehicle_zoh::lqr)),
        ),
        (
            "vehicle_zoh::mpc",
            exercise!(vehicle_zoh::mpc, mpc_input!(vehicle_zoh::mpc, preview)),
        ),
        (
            "vehicle_zoh::tsfo_mpc",
            exercise!(
                vehicle_zoh::tsfo_mpc,
                mpc_input!(vehicle_zoh::tsfo_mpc, preview)
            ),
        ),
        (
            "vehicle_tuned::lqr",
            exercise!(vehicle_tuned::lqr, lqr_input!(vehicle_tuned::lqr)),
        ),
        (
            "vehicle_tuned::mpc",
            exercise!(vehicle_tuned::mpc, mpc_input!(vehicle_tuned::mpc, preview)),
        ),
        (
            "vehicle_tuned::tsfo_mpc",
            exercise!(
                vehicle_tuned::tsfo_mpc,
                mpc_input!(vehicle_tuned::tsfo_mpc, preview)
            ),
        ),
        (
            "vehicle_f32::lqr",
            exercise!(vehicle_f32::lqr, lqr_input!(vehicle_f32::lqr)),
        ),
        (
            "vehicle_f32::mpc",
            exercise!(vehicle_f32::mpc, mpc_input!(vehicle_f32::mpc)),
        ),
        (
            "vehicle_f32::tsfo_mpc",
            exercise!(vehicle_f32::tsfo_mpc, mpc_input!(vehicle_f32::tsfo_mpc)),
        ),
        (
            "vehicle_zoh_f32::lqr",
            exercise!(vehicle_zoh_f32::lqr, lqr_input!(vehicle_zoh_f32::lqr)),
        ),
        (
            "vehicle_zoh_f32::mpc",
            exercise!(
                vehicle_zoh_f32::mpc,
                mpc_input!(vehicle_zoh_f32::mpc, preview)
            ),
        ),
        (
            "vehicle_zoh_f32::tsfo_mpc",
            exercise!(
                vehicle_zoh_f32::tsfo_mpc,
                mpc_input!(vehicle_zoh_f32::tsfo_mpc, preview)
            ),
        ),
        (
            "mass_spring::lqr",
            exercise!(mass_spring::lqr, lqr_input!(mass_spring::lqr)),
        ),
        (
            "mass_spring::mpc",
            exercise!(mass_spring::mpc, mpc_input!(mass_spring::mpc)),
        ),
        (
            "fixture_plain::tsfo_mpc",
            exercise!(
                fixture_plain::tsfo_mpc,
                mpc_input!(fixture_plain::tsfo_mpc, preview)
            ),
        ),
        (
            "fixture_lqr::lqr",
            exercise!(fixture_lqr::lqr, lqr_input!(fixture_lqr::lqr)),
        ),
    ];
    for (name, count) in counts {
        assert_eq!(count, 0, "{name} allocated {count} times in {STEPS} steps");
    }
}

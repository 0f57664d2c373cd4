//! One `extern "C"` entry point per generated controller, each calling the
//! controller's `step` (enabled by the feature of the same name), so that a
//! release build holds exactly the code and constants that controller needs.
#![no_std]

/// The probes never panic (the generated code does not); a staticlib still
/// needs the handler.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// `probe_<name>(controller, input, output)`: `*output = controller.step(input)`.
macro_rules! probe {
    ($feature:literal, $name:ident, $($m:ident)::+) => {
        #[cfg(feature = $feature)]
        #[unsafe(no_mangle)]
        /// Run one step of the controller.
        pub extern "C" fn $name(
            controller: &mut $($m)::+::Controller,
            input: &$($m)::+::Input,
            output: &mut $($m)::+::Output,
        ) {
            *output = controller.step(input);
        }
    };
}

probe!("vehicle_lqr", probe_vehicle_lqr, generated::vehicle::lqr);
probe!("vehicle_mpc", probe_vehicle_mpc, generated::vehicle::mpc);
probe!("vehicle_tsfo_mpc", probe_vehicle_tsfo_mpc, generated::vehicle::tsfo_mpc);
probe!("vehicle_zoh_lqr", probe_vehicle_zoh_lqr, generated::vehicle_zoh::lqr);
probe!("vehicle_zoh_mpc", probe_vehicle_zoh_mpc, generated::vehicle_zoh::mpc);
probe!("vehicle_zoh_tsfo_mpc", probe_vehicle_zoh_tsfo_mpc, generated::vehicle_zoh::tsfo_mpc);
probe!("vehicle_f32_lqr", probe_vehicle_f32_lqr, generated::vehicle_f32::lqr);
probe!("vehicle_f32_mpc", probe_vehicle_f32_mpc, generated::vehicle_f32::mpc);
probe!("vehicle_f32_tsfo_mpc", probe_vehicle_f32_tsfo_mpc, generated::vehicle_f32::tsfo_mpc);
probe!("vehicle_zoh_f32_lqr", probe_vehicle_zoh_f32_lqr, generated::vehicle_zoh_f32::lqr);
probe!("vehicle_zoh_f32_mpc", probe_vehicle_zoh_f32_mpc, generated::vehicle_zoh_f32::mpc);
probe!("vehicle_zoh_f32_tsfo_mpc", probe_vehicle_zoh_f32_tsfo_mpc, generated::vehicle_zoh_f32::tsfo_mpc);
probe!("mass_spring_lqr", probe_mass_spring_lqr, generated::mass_spring::lqr);
probe!("mass_spring_mpc", probe_mass_spring_mpc, generated::mass_spring::mpc);
probe!("dc_motor_servo_lqr", probe_dc_motor_servo_lqr, generated::dc_motor_servo::lqr);
probe!("dc_motor_servo_mpc", probe_dc_motor_servo_mpc, generated::dc_motor_servo::mpc);
probe!("half_car_lqr", probe_half_car_lqr, generated::half_car::lqr);
probe!("half_car_mpc", probe_half_car_mpc, generated::half_car::mpc);
probe!("half_car_tsfo_mpc", probe_half_car_tsfo_mpc, generated::half_car::tsfo_mpc);
probe!("full_car_lqr", probe_full_car_lqr, generated::full_car::lqr);
probe!("full_car_mpc", probe_full_car_mpc, generated::full_car::mpc);
probe!("full_car_tsfo_mpc", probe_full_car_tsfo_mpc, generated::full_car::tsfo_mpc);
probe!("full_car_f32_lqr", probe_full_car_f32_lqr, generated::full_car_f32::lqr);
probe!("full_car_f32_mpc", probe_full_car_f32_mpc, generated::full_car_f32::mpc);
probe!("full_car_f32_tsfo_mpc", probe_full_car_f32_tsfo_mpc, generated::full_car_f32::tsfo_mpc);

//! The `L D Lᵀ` factor every fixed-weight `mpc` module carries (`H_FACTOR`, computed by
//! synth in `f64`) against the one the module's own solver computes from `H`
//! (`qp::Factor::of`): bit for bit the same in an `f64` module, so factoring offline changes
//! no answer; within `f32` rounding in an `f32` module (there the offline factor, computed in
//! `f64` and rounded once, is the more accurate of the two).

macro_rules! same_factor {
    ($($module:ident),*) => {$(
        assert_eq!(
            synth_runtime::qp::Factor::of(&generated::$module::mpc::H),
            Some(generated::$module::mpc::H_FACTOR),
            stringify!($module)
        );
    )*};
}

macro_rules! close_factor {
    ($($module:ident),*) => {$(
        let run_time = synth_runtime::qp::Factor::of(&generated::$module::mpc::H)
            .expect(stringify!($module));
        let offline = generated::$module::mpc::H_FACTOR;
        let pairs = run_time.l.iter().flatten().zip(offline.l.iter().flatten())
            .chain(run_time.d_inv.iter().zip(&offline.d_inv));
        for (a, b) in pairs {
            assert!((a - b).abs() <= 1e-5 * a.abs().max(b.abs()).max(1e-30) || a == b,
                "{}: {a} vs {b}", stringify!($module));
        }
    )*};
}

#[test]
fn the_offline_factor_is_the_run_time_factor() {
    same_factor!(vehicle, vehicle_zoh, vehicle_tuned, mass_spring);
    close_factor!(vehicle_f32, vehicle_zoh_f32);
}

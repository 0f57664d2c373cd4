//! The build-script route (`synth::pipeline::compile_to_out_dir` + `include!`)
//! gives the same controller as the checked-in module from `synth build`.

include!(concat!(env!("OUT_DIR"), "/mass_spring.rs"));

use generated::mass_spring as checked_in;

#[test]
fn included_module_matches_checked_in_module() {
    assert_eq!(mass_spring::mpc::A, checked_in::mpc::A);
    assert_eq!(mass_spring::mpc::H, checked_in::mpc::H);
    assert_eq!(mass_spring::lqr::K, checked_in::lqr::K);
    let mut built = mass_spring::mpc::Controller::new();
    let mut reference = checked_in::mpc::Controller::new();
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for _ in 0..200 {
        let mut x = [0.0; mass_spring::mpc::NX];
        x.iter_mut().for_each(|v| *v = 0.05 * next());
        let u_prev = 100.0 * next();
        let a = built.step(&mass_spring::mpc::Input { x, u_prev });
        let b = reference.step(&checked_in::mpc::Input { x, u_prev });
        assert_eq!(a.u.to_bits(), b.u.to_bits());
        assert_eq!(format!("{:?}", a.status), format!("{:?}", b.status));
    }
}

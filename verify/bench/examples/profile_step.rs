//! Replay one recorded closed-loop run through its generated controller many times, for a
//! profiler: `cargo build --release -p verify-bench --example profile_step`, then e.g.
//! `valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*StepTarget*run*'
//! target/release/examples/profile_step vehicle_zoh/random/tsfo_mpc 100000`.

use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let (Some(label), steps) = (args.next(), args.next()) else {
        eprintln!("usage: profile_step <spec/road/controller> [steps]");
        return ExitCode::FAILURE;
    };
    let steps: u64 = steps.and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let cases = match verify_bench::suite::all_cases() {
        Ok(cases) => cases,
        Err(e) => {
            eprintln!("profile_step: recording failed: {e}");
            return ExitCode::FAILURE;
        }
    };
    let labels: Vec<String> = cases.iter().map(|c| c.label()).collect();
    let Some(mut case) = cases.into_iter().find(|c| c.label() == label) else {
        eprintln!("profile_step: no case {label}; the cases are {labels:?}");
        return ExitCode::FAILURE;
    };
    let t = case.target.run(steps);
    println!(
        "{label}: {steps} steps, {:.1} ns/step",
        t.as_nanos() as f64 / steps as f64
    );
    ExitCode::SUCCESS
}

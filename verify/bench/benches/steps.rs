//! Criterion benchmarks of one `step` of every generated controller (LQR,
//! plain MPC, T–S fuzzy fractional MPC) and of the generated QP solve alone,
//! on the inputs recorded from the closed-loop runs of `spec/vehicle.toml` and
//! `spec/vehicle_zoh.toml` on their roads (recorded once, at start). Each
//! benchmark replays its run in order with one controller instance, so warm
//! starts and active sets are those of real use.
//!
//! `cargo bench -p verify-bench --bench steps -- --warm-up-time 1 --measurement-time 3`

use std::process::ExitCode;
use std::time::Duration;

use criterion::Criterion;
use verify_bench::suite::{self, Case};

fn bench_steps(c: &mut Criterion, cases: &mut [Case]) {
    let mut group = c.benchmark_group("step");
    for case in cases.iter_mut() {
        let label = case.label();
        let target = &mut case.target;
        group.bench_function(label, |b| b.iter_custom(|iters| target.run(iters)));
    }
    group.finish();
}

fn bench_qp(c: &mut Criterion, cases: &mut [Case]) {
    let mut group = c.benchmark_group("qp_solve");
    for case in cases.iter_mut() {
        let label = case.label();
        if let Some(qp) = case.target.qp() {
            group.bench_function(label, |b| b.iter_custom(|iters| qp.run_qp(iters)));
        }
    }
    group.finish();
}

fn main() -> ExitCode {
    let mut cases = match suite::all_cases() {
        Ok(cases) => cases,
        Err(e) => {
            eprintln!("steps benchmark: recording the closed-loop runs failed: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    bench_steps(&mut c, &mut cases);
    bench_qp(&mut c, &mut cases);
    c.final_summary();
    ExitCode::SUCCESS
}

//! Worst-case dual active-set iteration counts of the generated MPC
//! controllers: over every recorded closed-loop run, and over 100 000 random
//! inputs inside the constraint region (see `verify_bench::region`),
//! both warm-started (one controller, inputs in sequence) and cold (reset
//! before every input); and the latency of the warm-started `step` over those
//! random inputs (each step timed alone, 3 passes). Prints Markdown tables.
//!
//! `cargo bench -p verify-bench --bench iterations -- [--samples N]` (`--test`: 1000 samples).

use std::collections::BTreeMap;
use std::process::ExitCode;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use verify::controllers::{Controller, Decision, Measurement, Status};
use verify_bench::region::Region;
use verify_bench::stats::{Summary, Table, format_ns};
use verify_bench::suite::{self, Case, Suite};

/// Random inputs per controller and mode.
const SAMPLES: usize = 100_000;
/// Seed of the random inputs.
const SEED: u64 = 6;

fn samples_from_args() -> usize {
    let args: Vec<String> = std::env::args().collect();
    // `cargo test --benches` runs this binary with `--test`: a quick smoke run
    if args.iter().any(|a| a == "--test") {
        return 1000;
    }
    args.windows(2)
        .find(|w| w[0] == "--samples")
        .and_then(|w| w[1].parse().ok())
        .filter(|n| *n > 0)
        .unwrap_or(SAMPLES)
}

/// Iteration statistics and status counts of a set of decisions.
fn row(label: String, n: usize, decisions: &[Decision]) -> Vec<String> {
    let it: Vec<f64> = decisions.iter().map(|d| f64::from(d.iterations)).collect();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for d in decisions {
        *counts.entry(format!("{:?}", d.status)).or_default() += 1;
    }
    let statuses: Vec<String> = Status::ALL
        .iter()
        .filter_map(|s| counts.get(&format!("{s:?}")).map(|c| format!("{s:?} {c}")))
        .collect();
    let s = Summary::of(&it);
    let cell = |f: fn(&Summary) -> f64| s.map_or("–".into(), |s| format!("{:.0}", f(&s)));
    vec![
        label,
        n.to_string(),
        cell(|s| s.median),
        cell(|s| s.p99),
        cell(|s| s.max),
        statuses.join(", "),
    ]
}

const HEADER: [&str; 6] = ["case", "steps", "median", "p99", "max", "statuses"];

/// One decision per random input, warm (in sequence) or cold (reset each time).
fn random_decisions(
    controller: &mut dyn Controller,
    inputs: &[verify_bench::record::Recorded],
    cold: bool,
) -> Vec<Decision> {
    controller.reset();
    inputs
        .iter()
        .map(|r| {
            if cold {
                controller.reset();
            }
            controller.step(&Measurement {
                x: &r.x,
                u_prev: &r.u_prev,
                preview: &r.preview,
                outputs: &[],
                reference: &[],
            })
        })
        .collect()
}

fn random_rows(
    suite: &Suite,
    cases: &[Case],
    samples: usize,
    t: &mut Table,
    timing: &mut Table,
) -> Result<(), String> {
    let runs: Vec<_> = cases.iter().map(|c| &c.trajectory).collect();
    let region = Region::new(&suite.spec, &runs);
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let inputs = (0..samples)
        .map(|_| region.sample(&mut rng))
        .collect::<Option<Vec<_>>>()
        .ok_or("the constraint region is too thin to sample")?;
    for mut controller in suite.controllers().map_err(|e| e.to_string())? {
        if !controller.kind().is_mpc() {
            continue;
        }
        for cold in [false, true] {
            let decisions = random_decisions(controller.as_mut(), &inputs, cold);
            let mode = if cold { "cold" } else { "warm" };
            let label = format!(
                "{} / random states / {} ({mode})",
                suite.spec.name,
                controller.kind()
            );
            t.push(row(label, samples, &decisions));
        }
        let mut target = (suite.targets)(controller.kind(), &inputs)
            .ok_or("the random inputs do not fit the generated module")?;
        let mut ns = Vec::new();
        for _ in 0..3 {
            target.latencies(&mut ns);
        }
        if let Some(s) = Summary::of(&ns) {
            timing.push(vec![
                format!("{} / {}", suite.spec.name, controller.kind()),
                format_ns(s.median),
                format_ns(s.p99),
                format_ns(s.max),
            ]);
        }
    }
    eprintln!(
        "  {}: box half-widths {:?}, |u(k-1)| <= {}, |w| <= {:.3}",
        suite.spec.name, region.half_width, region.u_max, region.preview_max
    );
    Ok(())
}

fn main() -> ExitCode {
    let samples = samples_from_args();
    let suites = match suite::suites() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("iterations benchmark: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut recorded = Table::new(&HEADER);
    let mut random = Table::new(&HEADER);
    let mut timing = Table::new(&["controller", "step median", "p99", "max"]);
    for suite in &suites {
        let cases = match suite.cases() {
            Ok(c) => c,
            Err(e) => {
                eprintln!("iterations benchmark: recording failed: {e}");
                return ExitCode::FAILURE;
            }
        };
        let mut all = Vec::new();
        for case in cases.iter().filter(|c| c.trajectory.controller.is_mpc()) {
            let d = &case.trajectory.decisions;
            recorded.push(row(case.label(), d.len(), d));
            all.extend(d.iter().cloned());
        }
        recorded.push(row(
            format!("{} / all roads", suite.spec.name),
            all.len(),
            &all,
        ));
        if suite.spec.plant.m() > 1 {
            // the sampled region (`verify_bench::region`) is a box of one input's states,
            // force and preview
            eprintln!(
                "  {}: several inputs, no random-input rows",
                suite.spec.name
            );
            continue;
        }
        if let Err(e) = random_rows(suite, &cases, samples, &mut random, &mut timing) {
            eprintln!("iterations benchmark: {e}");
            return ExitCode::FAILURE;
        }
    }
    println!("## Dual active-set iterations per step (main solve + fallback)\n");
    println!("### Recorded closed-loop runs\n\n{recorded}");
    println!("### {samples} random inputs in the constraint region (seed {SEED})\n\n{random}");
    println!("### Warm-started step latency over those random inputs\n\n{timing}");
    ExitCode::SUCCESS
}

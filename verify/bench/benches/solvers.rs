//! The generated controllers against clarabel, OSQP and DAQP on identical QPs,
//! with Markdown tables on stdout.
//!
//! The closed-loop runs of `spec/vehicle.toml` and `spec/vehicle_zoh.toml` are
//! recorded first; the QPs of every recorded MPC step are taken from the
//! generated module's `qp_data` and handed, in order, to: clarabel with a new
//! solver per QP, clarabel with one solver and data updates, and (feature
//! `osqp`) OSQP warm-started at its default tolerance and at 1e-6 with
//! polishing, and (feature `daqp`) DAQP warm-started with simple bounds and
//! two-sided rows. Every answer is checked against the generated solver's
//! before anything is timed; the run stops at the first disagreement. Then
//! every step / solve is timed alone (`Instant`), several passes over each
//! run, the methods' passes interleaved, beside the floor of each step's
//! arithmetic (`verify_bench::floor`: the tight loops a solver told the step's
//! optimal active set would still run).
//!
//! `cargo bench -p verify-bench --bench solvers [--features osqp,daqp] -- [--passes N] [--solver-passes M]`
//! (`--test`, as `cargo test --benches` passes it: one pass of each).

use std::collections::BTreeMap;
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use verify::controllers::ControllerKind;
use verify_bench::clarabel;
use verify_bench::solvers::{self, Agreement, SequenceSolver};
use verify_bench::stats::{Summary, Table, format_ns, timer_overhead};
use verify_bench::suite::{self, Case};

/// Passes over each run: generated code, and the other solvers.
struct Options {
    passes: usize,
    solver_passes: usize,
}

impl Options {
    /// `--passes N`, `--solver-passes M`; anything else (cargo's `--bench`) is ignored.
    fn from_args() -> Self {
        let mut o = Options {
            passes: 50,
            solver_passes: 3,
        };
        let args: Vec<String> = std::env::args().collect();
        // `cargo test --benches` runs this binary with `--test`: one quick pass
        if args.iter().any(|a| a == "--test") {
            o.passes = 1;
            o.solver_passes = 1;
        }
        for w in args.windows(2) {
            let value = w[1].parse().ok().filter(|v: &usize| *v > 0);
            match (w[0].as_str(), value) {
                ("--passes", Some(v)) => o.passes = v,
                ("--solver-passes", Some(v)) => o.solver_passes = v,
                _ => {}
            }
        }
        o
    }
}

/// Latencies (ns) and iteration counts of one way of computing a step.
#[derive(Default)]
struct Measured {
    ns: Vec<f64>,
    iterations: Vec<f64>,
    agreement: Option<Agreement>,
}

impl Measured {
    fn add(&mut self, other: Measured) {
        self.ns.extend(other.ns);
        self.iterations.extend(other.iterations);
        self.agreement = match (self.agreement, other.agreement) {
            (Some(a), Some(b)) => Some(a.merge(b)),
            (a, b) => a.or(b),
        };
    }
}

const STEP: &str = "generated step (whole controller)";
const QP: &str = "generated QP solve alone";
const FLOOR: &str = "floor of the step's arithmetic (known active set)";

/// The other solvers, built for one run's QPs.
fn other_solvers(qps: &[solvers::DenseQp]) -> Result<Vec<Box<dyn SequenceSolver>>, String> {
    let mut list: Vec<Box<dyn SequenceSolver>> = vec![Box::new(clarabel::OneShot::new(qps))];
    let reused = clarabel::Reused::new(qps).ok_or("clarabel rejected the first QP")?;
    list.push(Box::new(reused));
    #[cfg(feature = "osqp")]
    {
        use verify_bench::osqp::{Accuracy, Osqp};
        for accuracy in [Accuracy::Default, Accuracy::Tight] {
            let s = Osqp::new(qps, accuracy).ok_or("OSQP rejected the setup")?;
            list.push(Box::new(s));
        }
    }
    #[cfg(feature = "daqp")]
    {
        let s = verify_bench::daqp::Daqp::new(qps)
            .ok_or("DAQP rejected the setup (or A varies along the run)")?;
        list.push(Box::new(s));
    }
    Ok(list)
}

/// Whether the other solvers get a pass in `round` of `rounds`: `solver_passes`
/// rounds spread evenly, so that every method is timed across the whole run
/// (the machine's load changes with time).
fn solver_round(round: usize, rounds: usize, solver_passes: usize) -> bool {
    (round + 1) * solver_passes / rounds > round * solver_passes / rounds
}

/// Check, then time, every way of solving one run's QPs, interleaved: each
/// round times one pass of the generated step and its stages and (in
/// `--solver-passes` of the rounds) one pass of every other solver. Keyed by
/// method name.
fn measure_case(case: &mut Case, o: &Options) -> Result<Vec<(String, Measured)>, String> {
    let label = case.label();
    let target = &mut case.target;
    let mut step = Measured {
        iterations: case
            .trajectory
            .decisions
            .iter()
            .map(|d| f64::from(d.iterations))
            .collect(),
        ..Measured::default()
    };
    let (problems, generated) = {
        let qp = target.qp().ok_or("not an MPC controller")?;
        (qp.problems(), qp.solve_all())
    };
    let mut others = Vec::new();
    for mut solver in other_solvers(&problems)? {
        let name = solver.name();
        let answers: Vec<_> = (0..problems.len()).map(|i| solver.solve(i)).collect();
        let agreement = solvers::compare(&problems, &generated, &answers, solver.tolerance())
            .map_err(|e| format!("{label}: {name} disagrees with the generated solver: {e}"))?;
        let m = Measured {
            agreement: Some(agreement),
            iterations: answers.iter().map(|a| f64::from(a.iterations)).collect(),
            ..Measured::default()
        };
        others.push((solver, m));
    }
    let mut stages: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let rounds = o.passes.max(o.solver_passes);
    for round in 0..rounds {
        if round < o.passes {
            target.latencies(&mut step.ns);
            let mut pass = Vec::new();
            target
                .qp()
                .ok_or("not an MPC controller")?
                .stage_latencies(&mut pass);
            for (name, ns) in pass {
                stages.entry(name).or_default().extend(ns);
            }
        }
        if solver_round(round, rounds, o.solver_passes) {
            for (solver, m) in others.iter_mut() {
                for i in 0..problems.len() {
                    let start = Instant::now();
                    black_box(solver.solve(black_box(i)));
                    m.ns.push(start.elapsed().as_nanos() as f64);
                }
            }
        }
    }
    let mut out = vec![(STEP.to_string(), step)];
    for (name, ns) in stages {
        let iterations = if name == "qp" {
            generated.iter().map(|a| f64::from(a.iterations)).collect()
        } else {
            Vec::new()
        };
        let key = if name == "qp" {
            QP.to_string()
        } else if name == "floor" {
            FLOOR.to_string()
        } else {
            format!("generated {name} alone")
        };
        out.push((
            key,
            Measured {
                ns,
                iterations,
                agreement: None,
            },
        ));
    }
    out.extend(others.into_iter().map(|(s, m)| (s.name(), m)));
    Ok(out)
}

/// One row per spec and controller: how many times faster the generated
/// step is than each other solver (its median ÷ the step's median).
fn headline_table(results: &BTreeMap<(String, ControllerKind), Vec<(String, Measured)>>) -> Table {
    let names: Vec<&str> = results
        .values()
        .flat_map(|methods| methods.iter().filter(|(_, m)| m.agreement.is_some()))
        .map(|(n, _)| n.as_str())
        .fold(Vec::new(), |mut v, n| {
            if !v.contains(&n) {
                v.push(n);
            }
            v
        });
    let mut header = vec![
        "spec / controller",
        "generated step (median)",
        "floor of its arithmetic (step ÷ floor)",
    ];
    header.extend(names.iter().copied());
    let mut t = Table::new(&header);
    for ((spec, kind), methods) in results {
        let median = |name: &str| {
            methods
                .iter()
                .find(|(n, _)| n == name)
                .and_then(|(_, m)| Summary::of(&m.ns))
                .map(|s| s.median)
        };
        let Some(step) = median(STEP) else { continue };
        let floor = median(FLOOR).map_or("–".into(), |f| {
            format!("{} ({:.2}×)", format_ns(f), step / f)
        });
        let mut row = vec![format!("{spec} / {kind}"), format_ns(step), floor];
        for name in &names {
            row.push(median(name).map_or("–".into(), |m| {
                format!("{} ({:.2}×)", format_ns(m), m / step)
            }));
        }
        t.push(row);
    }
    t
}

fn iterations_cell(it: &[f64]) -> String {
    match Summary::of(it) {
        Some(s) => format!("{:.0} / {:.0}", s.median, s.max),
        None => "–".into(),
    }
}

/// Pooled over the roads of each spec and controller: one row per method.
fn pooled_table(results: &BTreeMap<(String, ControllerKind), Vec<(String, Measured)>>) -> Table {
    let mut t = Table::new(&[
        "spec / controller",
        "method",
        "median",
        "p25–p75",
        "p99",
        "max",
        "iterations median / max",
        "vs generated: max ‖Δz‖∞, rel. objective, violation",
        "generated step ÷ method (median)",
    ]);
    for ((spec, kind), methods) in results {
        let step = methods
            .iter()
            .find(|(n, _)| n == STEP)
            .and_then(|(_, m)| Summary::of(&m.ns));
        for (name, m) in methods {
            let Some(s) = Summary::of(&m.ns) else {
                continue;
            };
            let ratio = step.map_or("–".into(), |g| {
                let r = g.median / s.median;
                if r < 1.0 {
                    format!("{r:.4} ({:.2}× faster)", 1.0 / r)
                } else {
                    format!("{r:.2}")
                }
            });
            let dz = m.agreement.map_or("–".into(), |a| {
                format!(
                    "{:.1e}, {:.1e}, {:.1e} ({} solved, {} infeasible)",
                    a.max_dz, a.max_objective_rel, a.max_violation, a.solved, a.infeasible
                )
            });
            t.push(vec![
                format!("{spec} / {kind}"),
                name.clone(),
                format_ns(s.median),
                format!("{}–{}", format_ns(s.p25), format_ns(s.p75)),
                format_ns(s.p99),
                format_ns(s.max),
                iterations_cell(&m.iterations),
                dz,
                ratio,
            ]);
        }
    }
    t
}

fn main() -> ExitCode {
    let o = Options::from_args();
    eprintln!("solvers benchmark: recording the closed-loop runs…");
    let mut cases = match suite::all_cases() {
        Ok(cases) => cases,
        Err(e) => {
            eprintln!("solvers benchmark: recording failed: {e}");
            return ExitCode::FAILURE;
        }
    };
    let overhead = timer_overhead();
    let mut pooled: BTreeMap<(String, ControllerKind), Vec<(String, Measured)>> = BTreeMap::new();
    let mut per_road = Table::new(&[
        "spec / road / controller",
        "steps",
        "method",
        "median",
        "p99",
    ]);
    let mut lqr = Table::new(&["spec / road", "LQR step median", "p99"]);
    for case in cases.iter_mut() {
        let t = &case.trajectory;
        let key = (t.spec.clone(), t.controller);
        if !t.controller.is_mpc() {
            let mut ns = Vec::new();
            for _ in 0..o.passes {
                case.target.latencies(&mut ns);
            }
            if let Some(s) = Summary::of(&ns) {
                lqr.push(vec![
                    format!("{} / {}", t.spec, t.scenario),
                    format_ns(s.median),
                    format_ns(s.p99),
                ]);
            }
            continue;
        }
        eprintln!("  {} ({} steps)", case.label(), case.target.len());
        let methods = match measure_case(case, &o) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("solvers benchmark aborted: {e}");
                return ExitCode::FAILURE;
            }
        };
        let entry = pooled.entry(key).or_default();
        for (name, m) in methods {
            if let Some(s) = Summary::of(&m.ns) {
                per_road.push(vec![
                    case.label(),
                    case.target.len().to_string(),
                    name.clone(),
                    format_ns(s.median),
                    format_ns(s.p99),
                ]);
            }
            match entry.iter_mut().find(|(n, _)| *n == name) {
                Some((_, acc)) => acc.add(m),
                None => entry.push((name, m)),
            }
        }
    }
    println!("## Generated step vs the other solvers\n");
    println!(
        "Median time per step of each method on the same QPs, and (in parentheses) that median ÷ the generated step's: how many times faster the generated whole step is.\n"
    );
    println!("{}", headline_table(&pooled));
    println!("## Per-step latency, pooled over the roads\n");
    println!(
        "Each step / solve timed alone; {} passes over each recorded run for the generated code, {} for the other solvers, interleaved; timer overhead {} per sample (included).\n",
        o.passes,
        o.solver_passes,
        format_ns(overhead)
    );
    println!("{}", pooled_table(&pooled));
    println!("## LQR\n\n{lqr}");
    println!("## Per road\n\n{per_road}");
    ExitCode::SUCCESS
}

//! How the generated controllers and their synthesis scale with the prediction horizon:
//! `spec/vehicle_zoh.toml` (ZOH, soft constraints, road preview) at Np = 10, 20, 40, 80
//! with Nc = Np / 5, compiled into this benchmark by `build.rs`.
//!
//! For every horizon: the QP's size, every MPC controller's step latency (each controller
//! in closed loop on the spec's roads and the paper spec's random road, the inputs
//! recorded, then replayed in order through one instance, `--passes` times, every step timed
//! alone), the constant tables of each controller as `synth` counts them
//! (`synth::footprint`, the bytes `synth check` reports), and the time `synth` takes from
//! the spec file to the module's source (parse, synthesize with every diagnostic, emit,
//! format) in this process, with the peak resident memory that adds. The synthesis is also
//! timed at `--synth-np` horizons (default 300; too large to compile here).
//!
//! `cargo bench -p verify-bench --bench scaling -- [--passes N] [--synth-np 300,1000] [--synth-only]`

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use verify::controllers::{Controller, ControllerKind, generated};
use verify::error::VerifyError;
use verify_bench::stats::{Summary, Table, format_ns, timer_overhead};
use verify_bench::suite::{self, Suite};
use verify_bench::targets::step_target;

// An unoptimized build (clippy, `cargo test --benches`) compiles Np = 10 only (`build.rs`).
include!(concat!(env!("OUT_DIR"), "/vehicle_zoh_np10.rs"));
#[cfg(scaling_all)]
include!(concat!(env!("OUT_DIR"), "/vehicle_zoh_np20.rs"));
#[cfg(scaling_all)]
include!(concat!(env!("OUT_DIR"), "/vehicle_zoh_np40.rs"));
#[cfg(scaling_all)]
include!(concat!(env!("OUT_DIR"), "/vehicle_zoh_np80.rs"));

/// One compiled horizon: its controllers and timing targets.
struct Compiled {
    np: usize,
    controllers: fn() -> Vec<Box<dyn Controller>>,
    targets: suite::Targets,
}

/// The horizon `np` of the module whose `mpc` is `M` and whose `tsfo_mpc` is `T`.
fn compiled<M, T>(np: usize) -> Compiled
where
    M: synth_runtime::Controller + Default + 'static,
    T: synth_runtime::Controller + Default + 'static,
{
    Compiled {
        np,
        controllers: || vec![generated(M::default()), generated(T::default())],
        targets: |kind, steps| match kind {
            ControllerKind::Mpc => step_target(M::default(), steps),
            ControllerKind::TsfoMpc => step_target(T::default(), steps),
            _ => None,
        },
    }
}

struct Args {
    passes: usize,
    synth_np: Vec<usize>,
    synth_only: bool,
}

fn args() -> Result<Args, String> {
    let mut a = Args {
        passes: 10,
        synth_np: vec![300],
        synth_only: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--passes" => {
                a.passes = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .ok_or("--passes takes a count")?
            }
            "--synth-np" => {
                a.synth_np = it
                    .next()
                    .ok_or("--synth-np takes a list")?
                    .split(',')
                    .filter(|v| !v.is_empty())
                    .map(|v| v.parse().map_err(|_| format!("--synth-np: {v}")))
                    .collect::<Result<_, _>>()?
            }
            "--synth-only" => a.synth_only = true,
            // `cargo test --benches`: one pass, no synthesis beyond the compiled horizons
            "--test" => {
                a.passes = 1;
                a.synth_np.clear();
            }
            // cargo bench passes --bench to every harness-less target
            "--bench" => {}
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(a)
}

/// `spec/vehicle_zoh.toml` at horizon `np`, written to `dir`.
fn write_spec(dir: &Path, np: usize) -> Result<PathBuf, String> {
    let spec_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../spec");
    let spec_dir = std::path::absolute(spec_dir).map_err(|e| e.to_string())?;
    let base = spec_dir.join("vehicle_zoh.toml");
    let source = std::fs::read_to_string(&base).map_err(|e| format!("{}: {e}", base.display()))?;
    let path = dir.join(format!("vehicle_zoh_np{np}.toml"));
    let text = verify_bench::scaled::scaled(&source, np, &spec_dir)?;
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

/// Peak resident memory of this process so far, KiB (Linux `VmHWM`), and a reset of it
/// (`/proc/self/clear_refs`), so that the next reading is the peak of what runs between.
fn peak_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Synthesis of one spec file: `(seconds, the module's source bytes, peak KiB if known,
/// the IR)`, median of `runs` runs.
fn synthesize(
    path: &Path,
    runs: usize,
) -> Result<(f64, usize, Option<u64>, synth::ir::Ir), String> {
    let mut times = Vec::new();
    let mut last = None;
    let mut peak = None;
    for _ in 0..runs {
        let resettable = reset_peak();
        let start = Instant::now();
        let design = synth::pipeline::synthesize_file(path).map_err(|e| e.to_string())?;
        let source = codegen::generate(&design.ir).map_err(|e| e.to_string())?;
        times.push(start.elapsed().as_secs_f64());
        if resettable {
            peak = peak_kib();
        }
        last = Some((source.len(), design.ir));
    }
    times.sort_by(f64::total_cmp);
    let (bytes, ir) = last.ok_or("no run")?;
    Ok((times[times.len() / 2], bytes, peak, ir))
}

fn run() -> Result<(), String> {
    let a = args()?;
    let scratch = std::env::temp_dir().join(format!("scaling-bench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).map_err(|e| e.to_string())?;
    #[cfg(scaling_all)]
    let compiled = [
        compiled::<vehicle_zoh_np10::mpc::Controller, vehicle_zoh_np10::tsfo_mpc::Controller>(10),
        compiled::<vehicle_zoh_np20::mpc::Controller, vehicle_zoh_np20::tsfo_mpc::Controller>(20),
        compiled::<vehicle_zoh_np40::mpc::Controller, vehicle_zoh_np40::tsfo_mpc::Controller>(40),
        compiled::<vehicle_zoh_np80::mpc::Controller, vehicle_zoh_np80::tsfo_mpc::Controller>(80),
    ];
    #[cfg(not(scaling_all))]
    let compiled = [compiled::<
        vehicle_zoh_np10::mpc::Controller,
        vehicle_zoh_np10::tsfo_mpc::Controller,
    >(10)];
    let overhead = timer_overhead();
    let random = suite::paper_random_road().map_err(|e: VerifyError| e.to_string())?;
    let mut steps = Table::new(&[
        "Np",
        "N_VAR",
        "N_CON",
        "controller",
        "step median",
        "p99",
        "max",
        "iterations median / max",
        "constant tables (bytes)",
    ]);
    let mut synth_rows = Vec::new();
    for c in compiled.iter().filter(|_| !a.synth_only) {
        let path = write_spec(&scratch, c.np)?;
        let spec = spec::load(&path).map_err(|d| d.to_string())?;
        let mut scenarios = spec.simulation.scenarios.clone();
        scenarios.extend(random.iter().cloned());
        let suite = Suite {
            spec,
            scenarios,
            targets: c.targets,
        };
        let mut cases = suite
            .cases_with((c.controllers)())
            .map_err(|e| e.to_string())?;
        let (secs, bytes, peak, ir) = synthesize(&path, 3)?;
        synth_rows.push((c.np, secs, bytes, peak));
        let footprints = synth::pipeline::footprints(&ir);
        for kind in [ControllerKind::Mpc, ControllerKind::TsfoMpc] {
            let mut ns = Vec::new();
            let mut iterations = Vec::new();
            for case in cases.iter_mut().filter(|k| k.trajectory.controller == kind) {
                iterations.extend(
                    case.trajectory
                        .decisions
                        .iter()
                        .map(|d| d.iterations as f64),
                );
                case.target.reset();
                for _ in 0..a.passes {
                    case.target.latencies(&mut ns);
                }
            }
            let Some(m) = ir.mpc.iter().find(|m| m.module_name() == kind.to_string()) else {
                continue;
            };
            let (Some(s), Some(it)) = (Summary::of(&ns), Summary::of(&iterations)) else {
                continue;
            };
            let tables = footprints
                .iter()
                .find(|f| f.controller == kind.to_string())
                .map(|f| f.tables.to_string())
                .unwrap_or_else(|| "–".into());
            steps.push(vec![
                c.np.to_string(),
                m.n_var.to_string(),
                m.n_con.to_string(),
                kind.to_string(),
                format_ns(s.median),
                format_ns(s.p99),
                format_ns(s.max),
                format!("{} / {}", it.median, it.max),
                tables,
            ]);
        }
    }
    for &np in &a.synth_np {
        let path = write_spec(&scratch, np)?;
        let (secs, bytes, peak, _) = synthesize(&path, 1)?;
        synth_rows.push((np, secs, bytes, peak));
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let mut synth_table =
        Table::new(&["Np", "Nc", "synth: spec → source", "peak memory", "source"]);
    for (np, secs, bytes, peak) in synth_rows {
        synth_table.push(vec![
            np.to_string(),
            (np / 5).max(1).to_string(),
            format!("{:.3} s", secs),
            peak.map(|k| format!("{:.1} MiB", k as f64 / 1024.0))
                .unwrap_or_else(|| "–".into()),
            format!("{:.1} KiB", bytes as f64 / 1024.0),
        ]);
    }
    println!("## Step time against the horizon (spec/vehicle_zoh.toml, Nc = Np / 5)");
    println!();
    println!(
        "Each step timed alone, {} passes over each recorded run (the spec's roads and the paper \
         spec's random road), pooled; timer overhead {:.0} ns per sample (included). Constant \
         tables: the bytes `synth check` reports for the controller (`synth::footprint`).",
        a.passes, overhead
    );
    println!();
    print!("{steps}");
    println!();
    println!("## Synthesis against the horizon");
    println!();
    println!(
        "`synth::pipeline::synthesize_file` and `codegen::generate` in one process (optimized \
         build): parse, synthesize with every diagnostic, emit and format; median of 3 runs for \
         the compiled horizons, 1 run beyond. Peak memory: the process's peak resident set \
         during the run (Linux `VmHWM`, reset before it)."
    );
    println!();
    print!("{synth_table}");
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("scaling benchmark: {e}");
            ExitCode::FAILURE
        }
    }
}

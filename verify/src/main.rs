//! `verify`: closed-loop runs of the generated controllers against the plant
//! simulator, cross-checked step by step against an independent QP rebuild.
//!
//! ```text
//! verify report SPEC [--out DIR] [--json FILE] [--reference] [--no-sweep] [--cap SECONDS]
//! verify crosscheck SPEC [--cap SECONDS]
//! verify record-inputs SPEC... --out FILE [--steps N]
//! ```

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use miette::{IntoDiagnostic, Result, miette};
use verify::report::{self, Options, Source};

#[derive(Parser)]
#[command(
    name = "verify",
    version,
    about = "Closed-loop verification of generated controllers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every scenario × controller, print the result tables (paper layout).
    Report {
        /// Spec file.
        spec: PathBuf,
        /// Directory for tables.md, report.json, CSV time series and SVG figures.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the machine-readable report here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Run the reference controllers (built from the spec) instead of the generated ones.
        #[arg(long)]
        reference: bool,
        /// Skip the Table 1 weight sweep.
        #[arg(long)]
        no_sweep: bool,
        /// Cap every run at this many seconds.
        #[arg(long)]
        cap: Option<f64>,
    },
    /// Cross-check every generated MPC controller step by step on every scenario.
    Crosscheck {
        /// Spec file.
        spec: PathBuf,
        /// Cap every run at this many seconds.
        #[arg(long)]
        cap: Option<f64>,
    },
    /// Record every generated controller's closed-loop inputs and outputs on every
    /// scenario, for the on-target replay (verify/scripts/on_target.sh).
    RecordInputs {
        /// Spec files.
        #[arg(required = true)]
        specs: Vec<PathBuf>,
        /// The recording (binary; format in verify/src/target_inputs.rs).
        #[arg(long)]
        out: PathBuf,
        /// Controller steps per scenario and controller.
        #[arg(long, default_value_t = 200)]
        steps: usize,
    },
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Report {
            spec,
            out,
            json,
            reference,
            no_sweep,
            cap,
        } => {
            let spec_file = spec;
            let spec = spec::load(&spec_file).map_err(|d| miette!("{d}"))?;
            let source = if reference {
                Source::Reference
            } else {
                Source::Generated
            };
            let options = Options {
                source,
                cap,
                sweep: !no_sweep,
            };
            let (report, runs) = report::build(&spec, options, |done, total, weight, value| {
                eprintln!("sweep {done}/{total}: {weight} = {value}");
            })
            .map_err(|e| e.with_spec_file(&spec_file))
            .into_diagnostic()?;
            println!("{}", report.tables(&spec));
            if let Some(path) = json {
                verify::output::write_file(&path, &verify::output::to_json(&report))
                    .into_diagnostic()?;
            }
            if let Some(dir) = out {
                verify::output::write_all(&dir, &spec, &report, &runs).into_diagnostic()?;
                eprintln!("wrote {}", dir.display());
            }
            Ok(())
        }
        Command::Crosscheck { spec, cap } => {
            let spec_file = spec;
            let spec = spec::load(&spec_file).map_err(|d| miette!("{d}"))?;
            let mut controllers = verify::registry::generated_controllers(&spec)
                .map_err(|e| e.with_spec_file(&spec_file))
                .into_diagnostic()?;
            for scenario in &spec.simulation.scenarios {
                for c in controllers.iter_mut().filter(|c| c.kind().is_mpc()) {
                    let (_, summary) = verify::crosscheck::run(&spec, scenario, c.as_mut(), cap)
                        .into_diagnostic()?;
                    println!(
                        "{} / {} / {}: {} steps agree (worst |Δu| {:.2e} rel., worst weight {:.2e} rel., {} borderline)",
                        spec.name,
                        scenario.name,
                        c.kind(),
                        summary.steps,
                        summary.worst_u_error,
                        summary.worst_weight_error,
                        summary.borderline
                    );
                }
            }
            Ok(())
        }
        Command::RecordInputs { specs, out, steps } => {
            let mut records = Vec::new();
            for path in &specs {
                let spec = spec::load(path).map_err(|d| miette!("{d}"))?;
                records.extend(verify::target_inputs::record(&spec, steps).into_diagnostic()?);
            }
            let bytes = verify::target_inputs::encode(&records);
            std::fs::write(&out, &bytes)
                .map_err(|e| miette!("cannot write {}: {e}", out.display()))?;
            let total: usize = records.iter().map(|r| r.steps.len()).sum();
            eprintln!(
                "wrote {}: {} records, {total} steps, {} bytes",
                out.display(),
                records.len(),
                bytes.len()
            );
            Ok(())
        }
    }
}

//! `verify`: closed-loop runs of the generated controllers against the plant
//! simulator, cross-checked step by step against an independent QP rebuild.
//!
//! ```text
//! verify report SPEC [--out DIR] [--json FILE] [--reference] [--no-sweep] [--no-variations]
//!               [--cap SECONDS]
//! verify crosscheck SPEC [--cap SECONDS]
//! verify record-inputs SPEC... --out FILE [--steps N]
//! verify tune SPEC --out TUNED.toml [--controller tsfo_mpc] [--minimize body_acc]
//!             [--hold susp_defl,tire_load] [--seeds 10] [--evaluations 150] [--vary …]
//!             [--robust worst|mean] [--variations NAME,…] [--zero-floor VALUE]
//! verify bound SPEC [--frontiers-only] [--reference]
//! ```

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use miette::{IntoDiagnostic, Result, miette};
use spec::text::{escape, escape_display, escape_path};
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
        /// Skip the runs on the plants of `[[simulation.variation]]`.
        #[arg(long)]
        no_variations: bool,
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
    /// Search the spec's weights by closed-loop simulation; write a tuned copy of the spec.
    Tune(Box<TuneArgs>),
    /// The best RMS any controller of a given information reaches on the spec's random road,
    /// each metric with the other two held to passive (H2 / LQ frontiers: continuous white
    /// noise; the road as simulated, sampled at T, without and with the spec's preview), then
    /// every controller beside the best its information allows at its own values of the other
    /// two metrics.
    Bound {
        /// Spec file (a quarter car with a random-road scenario).
        spec: PathBuf,
        /// Print the frontiers only: run no controller (no generated module needed).
        #[arg(long)]
        frontiers_only: bool,
        /// Run the reference controllers (built from the spec) instead of the generated ones.
        #[arg(long)]
        reference: bool,
    },
}

#[derive(clap::Args)]
struct TuneArgs {
    /// Spec file.
    spec: PathBuf,
    /// Where to write the tuned spec (must differ from SPEC).
    #[arg(long)]
    out: PathBuf,
    /// Module name of the tuned spec (default: `<name>_tuned`).
    #[arg(long)]
    name: Option<String>,
    /// The controller to tune: `mpc` or `tsfo_mpc`.
    #[arg(long, default_value = "tsfo_mpc")]
    controller: String,
    /// The plant output whose RMS (relative to passive) is minimized.
    #[arg(long, default_value = "body_acc")]
    minimize: String,
    /// Plant outputs whose RMS must not exceed passive on any scenario (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "susp_defl,tire_load")]
    hold: Vec<String>,
    /// The ratio to passive a held metric must not exceed (e.g. 0.98 for a 2 % margin).
    #[arg(long, default_value_t = 1.0)]
    hold_ratio: f64,
    /// Seeds per random-road scenario.
    #[arg(long, default_value_t = 10)]
    seeds: usize,
    /// First random-road seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Closed-loop design evaluations to spend.
    #[arg(long, default_value_t = 150)]
    evaluations: usize,
    /// What to search (comma-separated): `weights` (q, qu, qdu), `gains` (fuzzy tables),
    /// `alpha` (α1, α2), `np` (prediction horizon).
    #[arg(long, value_delimiter = ',', default_value = "weights,gains")]
    vary: Vec<String>,
    /// Range of α1 and α2 when `alpha` is searched.
    #[arg(long, value_delimiter = ',', default_values_t = [0.5, 1.0])]
    alpha_range: Vec<f64>,
    /// Range of Np when `np` is searched.
    #[arg(long, value_delimiter = ',', default_values_t = [5, 40])]
    np_range: Vec<usize>,
    /// Decades each weight may move from its value in the spec.
    #[arg(long, default_value_t = 3.0)]
    decades: f64,
    /// Also run the spec's plant variations (`[[simulation.variation]]`) and judge each
    /// scenario by the worst or the mean over the model and the varied plants.
    #[arg(long, value_parser = ["worst", "mean"])]
    robust: Option<String>,
    /// The variations to tune over with --robust, by name (comma-separated; default: all).
    #[arg(long, value_delimiter = ',')]
    variations: Vec<String>,
    /// A weight that is 0 in the spec is searched in decades around this value, the bottom
    /// of its range being 0 itself (default: the smallest positive weight of the spec's cost).
    #[arg(long)]
    zero_floor: Option<f64>,
    /// Also draw the explored trade-off (SVG).
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Write the nominal `[mpc.cost]` value of every fuzzy-scheduled weight as what the
    /// tuned fuzzy layer chooses at rest (x = 0), so plain `mpc` and the unscheduled
    /// ablation share `tsfo_mpc`'s weights at rest (the search itself is unchanged).
    #[arg(long)]
    nominal_at_rest: bool,
}

fn main() -> Result<()> {
    // Errors name the commands that fix them: never wrapped, so that a command copies whole
    // (a terminal wraps a long line where it must, without breaking the text).
    let _ = miette::set_hook(Box::new(|_| {
        Box::new(miette::MietteHandlerOpts::new().wrap_lines(false).build())
    }));
    match Cli::try_parse()
        .unwrap_or_else(|e| exit_on_arguments(e))
        .command
    {
        Command::Report {
            spec,
            out,
            json,
            reference,
            no_sweep,
            no_variations,
            cap,
        } => {
            let spec_file = spec;
            let (spec, text) = load(&spec_file)?;
            if !no_variations {
                // every varied plant checked before the long runs
                verify::variation::check(&spec).map_err(|e| located(e, &text))?;
            }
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
            let mut report = report;
            if !no_variations && !spec.simulation.variations.is_empty() {
                let mut controllers = report::main_controllers(&spec, source)
                    .map_err(|e| e.with_spec_file(&spec_file))
                    .into_diagnostic()?;
                eprintln!(
                    "variations: {} on plants that are not the model",
                    spec.simulation.variations.len()
                );
                report.variations = verify::variation::run(&spec, &mut controllers, cap)
                    .map_err(|e| located(e, &text))?;
            }
            println!("{}", report.tables(&spec));
            if let Some(path) = json {
                verify::output::write_file(&path, &verify::output::to_json(&report))
                    .into_diagnostic()?;
            }
            if let Some(dir) = out {
                verify::output::write_all(&dir, &spec, &report, &runs).into_diagnostic()?;
                eprintln!("wrote {}", escape_path(&dir));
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
            std::fs::write(&out, &bytes).map_err(|e| {
                miette!("cannot write {}: {}", escape_path(&out), escape_display(e))
            })?;
            let total: usize = records.iter().map(|r| r.len()).sum();
            eprintln!(
                "wrote {}: {} records, {total} steps, {} bytes",
                escape_path(&out),
                records.len(),
                bytes.len()
            );
            Ok(())
        }
        Command::Tune(args) => tune(*args),
        Command::Bound {
            spec,
            frontiers_only,
            reference,
        } => {
            let spec_file = spec;
            let spec = spec::load(&spec_file).map_err(|d| miette!("{d}"))?;
            let results = if frontiers_only {
                Vec::new()
            } else {
                let options = Options {
                    source: if reference {
                        Source::Reference
                    } else {
                        Source::Generated
                    },
                    cap: None,
                    sweep: false,
                };
                report::build(&spec, options, |_, _, _, _| {})
                    .map_err(|e| e.with_spec_file(&spec_file))
                    .into_diagnostic()?
                    .0
                    .scenarios
            };
            print!(
                "{}",
                verify::distance::bound_report(&spec, &results).into_diagnostic()?
            );
            Ok(())
        }
    }
}

/// The spec at `path`, parsed, and its text (to locate errors found later).
fn load(path: &std::path::Path) -> Result<(spec::Spec, spec::SourceFile)> {
    let text = spec::SourceFile::read(path).map_err(|d| miette!("{d}"))?;
    let spec = text.parse().map_err(|d| miette!("{d}"))?;
    Ok((spec, text))
}

/// An error of verify, located in the spec's text when it is about a key of it.
fn located(e: verify::VerifyError, text: &spec::SourceFile) -> miette::Report {
    match e.located(text) {
        Some(d) => miette!("{}", spec::Diagnostics::from(d)),
        None => miette!("{}", escape_display(e)),
    }
}

fn tune(args: TuneArgs) -> Result<()> {
    use verify::controllers::ControllerKind;
    use verify::tune::{self, Knob, Settings};
    let source = std::fs::read_to_string(&args.spec).map_err(|e| {
        miette!(
            "cannot read {}: {}",
            escape_path(&args.spec),
            escape_display(e)
        )
    })?;
    let (spec, text) = load(&args.spec)?;
    if std::fs::canonicalize(&args.out).ok() == std::fs::canonicalize(&args.spec).ok() {
        return Err(miette!(
            "--out must not be the spec itself: tune writes a copy"
        ));
    }
    let controller = match args.controller.as_str() {
        "mpc" => ControllerKind::Mpc,
        "tsfo_mpc" => ControllerKind::TsfoMpc,
        other => {
            return Err(miette!(
                "--controller must be `mpc` or `tsfo_mpc`, not `{}`",
                escape(other)
            ));
        }
    };
    let mut knobs = Vec::new();
    for v in &args.vary {
        match v.as_str() {
            "weights" => knobs.extend(
                Settings::default_knobs(&spec, controller)
                    .into_iter()
                    .filter(|k| !matches!(k, Knob::Gain(_))),
            ),
            "gains" => knobs.extend(
                Settings::default_knobs(&spec, controller)
                    .into_iter()
                    .filter(|k| matches!(k, Knob::Gain(_))),
            ),
            "alpha" => knobs.extend([Knob::Alpha1, Knob::Alpha2]),
            "np" => knobs.push(Knob::Np),
            other => {
                return Err(miette!(
                    "--vary takes weights, gains, alpha, np; not `{}`",
                    escape(other)
                ));
            }
        }
    }
    let pair = |v: &[f64], what: &str| match v {
        [lo, hi] if lo <= hi => Ok((*lo, *hi)),
        _ => Err(miette!("--{what} takes two increasing values")),
    };
    let alpha_range = pair(&args.alpha_range, "alpha-range")?;
    let np_range = match args.np_range.as_slice() {
        [lo, hi] if 1 <= *lo && lo <= hi => (*lo, *hi),
        _ => return Err(miette!("--np-range takes two increasing values ≥ 1")),
    };
    let settings = Settings {
        controller,
        minimize: args.minimize,
        hold: args.hold,
        hold_ratio: args.hold_ratio,
        seeds: args.seeds,
        seed: args.seed,
        evaluations: args.evaluations,
        knobs,
        alpha_range,
        np_range,
        decades: args.decades,
        robust: match args.robust.as_deref() {
            Some("worst") => Some(tune::Robust::Worst),
            Some("mean") => Some(tune::Robust::Mean),
            _ => None,
        },
        variations: args.variations,
        zero_floor: args.zero_floor,
    };
    if settings.robust.is_none() && !settings.variations.is_empty() {
        return Err(miette!(
            "--variations names the plants --robust tunes over: give --robust worst or mean"
        ));
    }
    let outcome =
        tune::tune_with(&spec, &settings, &Bar::default()).map_err(|e| located(e, &text))?;
    print!("{}", tune::summary(&outcome));
    let name = args.name.unwrap_or_else(|| format!("{}_tuned", spec.name));
    let (mut knobs, mut values) = (settings.knobs.clone(), outcome.best.values.clone());
    if args.nominal_at_rest {
        for (knob, value) in tune::nominal_at_rest(&spec, controller, &knobs, &values) {
            println!(
                "nominal {} = {value} (the fuzzy layer at rest)",
                knob.name(&spec)
            );
            knobs.push(knob);
            values.push(value);
        }
    }
    let text = tune::tuned_spec(
        &source,
        &spec.plant.input_names(),
        &spec.mpc.cost,
        controller,
        &knobs,
        &values,
        &name,
    )
    .into_diagnostic()?;
    // the tuned copy says how it was made: the command, from the spec it started at, every
    // path in it relative to the workspace
    let command: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    let text = format!("{}\n{text}", tune::provenance_line(&command, &args.spec));
    verify::output::write_file(&args.out, &text).into_diagnostic()?;
    eprintln!("wrote {}", escape_path(&args.out));
    if let Some(svg) = args.svg {
        tune::tradeoff_svg(&outcome, &svg).into_diagnostic()?;
        eprintln!("wrote {}", escape_path(&svg));
    }
    Ok(())
}

/// `verify tune`'s progress on stderr: a bar of the designs evaluated, drawn from the search's
/// start (indicatif hides it when stderr is not a terminal).
#[derive(Default)]
struct Bar(std::sync::OnceLock<ProgressBar>);

impl verify::tune::Progress for Bar {
    fn start(&self, evaluations: usize) {
        let bar = ProgressBar::new(evaluations as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} tune [{elapsed_precise}] {bar:30} {pos}/{len} designs, ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let _ = self.0.set(bar);
    }

    fn evaluated(&self) {
        if let Some(bar) = self.0.get() {
            bar.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.0.get() {
            bar.finish_and_clear();
        }
    }
}

/// Help and version as clap prints them; an error about the arguments with each of its lines
/// [`escape`]d (clap echoes an argument as typed, and a file name from a glob can hold a
/// terminal escape), then clap's exit status.
fn exit_on_arguments(e: clap::Error) -> ! {
    if !e.use_stderr() {
        let _ = e.print();
    } else {
        let text = e.to_string();
        let lines: Vec<_> = text.lines().map(escape).collect();
        eprintln!("{}", lines.join("\n"));
    }
    std::process::exit(e.exit_code())
}

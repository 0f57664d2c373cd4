//! `verify report`: every scenario × controller, tables in the layout of the
//! paper's Tables 8/9 (its numbers beside ours when the scenario asks with
//! `compare`), the mean and 95 % confidence interval over the seeds of a random
//! road, a machine-readable report, and (see [`crate::output`]) CSV time series
//! and SVG figures.

use std::fmt::Write;

use serde::Serialize;
use spec::{PlantKind, Road, Scenario, Signal, Spec};

use crate::controllers::{Controller, ControllerKind, Status};
use crate::distance::BoundDistance;
use crate::error::Result;
use crate::metrics::{RunMetrics, percent_change};
use crate::paper;
use crate::sim::{self, Run};
use crate::statistics::{Interval, mean_ci95};
use crate::sweep::SweepResult;

/// One table column: a plant output and its label.
#[derive(Debug, Clone, Serialize)]
pub struct Column {
    /// Output name in the spec.
    pub output: String,
    /// Label with units.
    pub label: String,
}

/// All runs of one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioResult {
    /// Scenario name.
    pub scenario: String,
    /// What drives it, e.g. `bump road`, `step of load torque (N·m)`.
    pub description: String,
    /// Simulated time, s.
    pub duration: f64,
    /// One per controller, in run order (the first seed of a random road).
    pub runs: Vec<RunMetrics>,
    /// The seeds of a random road (empty for a deterministic scenario).
    pub seeds: Vec<u64>,
    /// Over every seed, when there are several: one per controller, run order.
    pub statistics: Vec<ControllerStatistics>,
    /// A quarter car's random road: every controller beside the achievable bound.
    pub bound: Option<BoundDistance>,
}

/// Mean and 95 % confidence interval over the seeds of one controller's RMS values.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerStatistics {
    /// Controller.
    pub controller: ControllerKind,
    /// The row's name when it is not the controller's kind (a comparison row).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// One per plant output: RMS, and its percent change vs passive per seed.
    pub outputs: Vec<OutputStatistics>,
    /// RMS of each input.
    pub input_rms: Vec<Interval>,
}

/// One output's RMS over the seeds.
#[derive(Debug, Clone, Serialize)]
pub struct OutputStatistics {
    /// Output name.
    pub output: String,
    /// RMS.
    pub rms: Interval,
    /// `100 (rms − rms_passive)/rms_passive` of the same seed (when passive runs).
    pub vs_passive: Option<Interval>,
}

impl ScenarioResult {
    /// The statistics of `output` for `controller` (the spec's own row of that kind), when
    /// several seeds ran.
    pub fn output_statistics(
        &self,
        controller: ControllerKind,
        output: &str,
    ) -> Option<&OutputStatistics> {
        self.row_statistics(controller, None, output)
    }

    /// The statistics of `output` for the row of `controller` labelled `label` (`None`: the
    /// spec's own), when several seeds ran.
    pub fn row_statistics(
        &self,
        controller: ControllerKind,
        label: Option<&str>,
        output: &str,
    ) -> Option<&OutputStatistics> {
        self.statistics
            .iter()
            .find(|c| c.controller == controller && c.label.as_deref() == label)?
            .outputs
            .iter()
            .find(|o| o.output == output)
    }
}

/// What drives `scenario`, in words, with the spec's labels and units.
pub fn describe(spec: &Spec, scenario: &Scenario) -> String {
    let disturbance = crate::output::disturbance_label(spec);
    let drive = match &scenario.road {
        Road::Bump { .. } => "bump road".to_string(),
        Road::Random { seed, .. } => match scenario.options.seeds.len() {
            0 | 1 => format!("random road, seed {seed} (one realization)"),
            n => format!("random road, {n} seeds"),
        },
        Road::Csv { path, .. } => format!("road profile `{path}`"),
        Road::Signal(Signal::None) => "no disturbance".to_string(),
        Road::Signal(Signal::Step { amplitude, start }) => format!(
            "{disturbance} step to {} from t = {start} s",
            sig4(*amplitude)
        ),
        Road::Signal(Signal::Pulse {
            amplitude,
            start,
            width,
        }) => format!(
            "{disturbance} pulse of {} over {start}–{} s",
            sig4(*amplitude),
            start + width
        ),
        Road::Signal(Signal::Csv { path, .. }) => {
            format!("{disturbance} from `{path}`")
        }
        Road::Car(car) => describe_car(car, scenario.options.seeds.len()),
    };
    if scenario.options.x0.is_empty() {
        drive
    } else {
        let x0: Vec<String> = scenario.options.x0.iter().map(|v| sig4(*v)).collect();
        format!("initial state x0 = [{}], {drive}", x0.join(", "))
    }
}

/// A car's road in words: each track's road, the speed, the random tracks' seeds.
fn describe_car(car: &spec::CarRoad, seeds: usize) -> String {
    let track = |t: &spec::TrackRoad| match t {
        spec::TrackRoad::Flat => "flat".to_string(),
        spec::TrackRoad::Bump { height, .. } => format!("bump of {} m", sig4(*height)),
        spec::TrackRoad::Random { .. } => "random".to_string(),
        spec::TrackRoad::Csv { path, .. } => format!("profile `{path}`"),
    };
    let kmh = sig4(car.speed * 3.6);
    let tracks = match car.tracks.as_slice() {
        [one] => format!("{} road", track(one)),
        [left, right] if left == right => {
            let coupling = match left {
                spec::TrackRoad::Random { .. } if car.correlation > 0.0 => {
                    format!(", tracks correlated {}", sig4(car.correlation))
                }
                spec::TrackRoad::Random { .. } => ", independent tracks".to_string(),
                _ => String::new(),
            };
            format!("{} road on both tracks{coupling}", track(left))
        }
        [left, right] => format!("left {}, right {}", track(left), track(right)),
        _ => "road".to_string(),
    };
    let realizations = if car.is_random() {
        match seeds {
            0 | 1 => format!(", seed {} (one realization)", car.seed),
            n => format!(", {n} seeds"),
        }
    } else {
        String::new()
    };
    format!("{tracks} at {kmh} km/h{realizations}")
}

/// The whole report of one spec.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Spec name.
    pub spec: String,
    /// `generated` or `reference`: which implementation ran.
    pub source: String,
    /// The table columns.
    pub columns: Vec<Column>,
    /// One per scenario.
    pub scenarios: Vec<ScenarioResult>,
    /// The Table 1 sweep, when requested and run.
    pub sweep: Option<SweepResult>,
    /// What the tables leave out and why (the passive baseline of an unstable plant).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// The runs on plants that are not the model (`[[simulation.variation]]`): filled by
    /// [`crate::variation::run`] (`verify report` does; [`build`] leaves it empty).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub variations: Vec<crate::variation::VariationResult>,
}

/// The table columns: for the quarter car z̈b, zb − zw, kt(zw − zr) (Tables 8/9);
/// for a general plant every output, with its unit.
pub fn columns(spec: &Spec) -> Vec<Column> {
    let col = |output: &str, label: &str| Column {
        output: output.into(),
        label: label.into(),
    };
    match spec.plant.kind {
        PlantKind::QuarterCar(_) => vec![
            col("body_acc", "z̈b (m/s²)"),
            col("susp_defl", "zb−zw (m)"),
            col("tire_load", "kt(zw−zr) (N)"),
        ],
        PlantKind::HalfCar(_) | PlantKind::FullCar(_) | PlantKind::StateSpace => spec
            .plant
            .outputs
            .iter()
            .zip(&spec.plant.output_units)
            .map(|(o, unit)| col(o, &spec::with_unit(o, unit)))
            .collect(),
    }
}

/// Run every scenario with every controller (capped at `cap` seconds when
/// given); a random road with several seeds runs once per seed (the runs
/// returned, for CSV and figures, are those of the first seed).
pub fn run_scenarios(
    spec: &Spec,
    controllers: &mut [Box<dyn Controller>],
    cap: Option<f64>,
) -> Result<(Vec<ScenarioResult>, Vec<Run>)> {
    let mut results = Vec::new();
    let mut all_runs = Vec::new();
    for scenario in &spec.simulation.scenarios {
        let mut per_seed: Vec<Vec<RunMetrics>> = Vec::new();
        for (i, realization) in sim::realizations(scenario).iter().enumerate() {
            let mut metrics = Vec::new();
            for c in controllers.iter_mut() {
                let run = sim::simulate(spec, realization, c.as_mut(), cap)?;
                metrics.push(RunMetrics::of(spec, &run));
                if i == 0 {
                    all_runs.push(run);
                }
            }
            per_seed.push(metrics);
        }
        let duration = cap.map_or(scenario.duration, |c| c.min(scenario.duration));
        let statistics = if per_seed.len() > 1 {
            statistics(spec, &per_seed)
        } else {
            Vec::new()
        };
        let mut result = ScenarioResult {
            scenario: scenario.name.clone(),
            description: describe(spec, scenario),
            duration,
            runs: per_seed.swap_remove(0),
            seeds: scenario.options.seeds.clone(),
            statistics,
            bound: None,
        };
        result.bound = crate::distance::of(spec, &result)?;
        results.push(result);
    }
    Ok((results, all_runs))
}

/// Mean and 95 % CI over the seeds (`per_seed[seed][controller]`) of every RMS,
/// and of every percent change vs the passive run of the same seed.
pub fn statistics(spec: &Spec, per_seed: &[Vec<RunMetrics>]) -> Vec<ControllerStatistics> {
    let Some(first) = per_seed.first() else {
        return Vec::new();
    };
    let passive = first
        .iter()
        .position(|r| r.controller == ControllerKind::Passive);
    let rms = |seed: &[RunMetrics], c: usize, output: &str| {
        seed.get(c)
            .and_then(|r| r.output(output))
            .map_or(f64::NAN, |o| o.rms)
    };
    (0..first.len())
        .map(|c| {
            let outputs = spec
                .plant
                .outputs
                .iter()
                .map(|output| {
                    let values: Vec<f64> = per_seed.iter().map(|s| rms(s, c, output)).collect();
                    let vs_passive = passive.map(|p| {
                        let changes: Vec<f64> = per_seed
                            .iter()
                            .map(|s| percent_change(rms(s, c, output), rms(s, p, output)))
                            .collect();
                        mean_ci95(&changes)
                    });
                    OutputStatistics {
                        output: output.clone(),
                        rms: mean_ci95(&values),
                        vs_passive,
                    }
                })
                .collect();
            let input_rms = (0..first[c].inputs.len())
                .map(|r| {
                    let rms: Vec<f64> = per_seed
                        .iter()
                        .map(|s| {
                            s.get(c)
                                .and_then(|run| run.inputs.get(r))
                                .map_or(f64::NAN, |i| i.rms)
                        })
                        .collect();
                    mean_ci95(&rms)
                })
                .collect();
            ControllerStatistics {
                controller: first[c].controller,
                label: first[c].label.clone(),
                outputs,
                input_rms,
            }
        })
        .collect()
}

/// `x` with 4 significant digits (plain notation for 1e-3 ≤ |x| < 1e4).
pub fn sig4(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if (-3..4).contains(&e) {
        format!("{:.*}", (3 - e).max(0) as usize, x)
    } else {
        format!("{x:.3e}")
    }
}

/// `mean ± half-width`, each formatted by `f` (the mean alone without a width).
fn interval(iv: Interval, f: impl Fn(f64) -> String) -> String {
    if iv.half_width.is_finite() {
        format!(
            "{} ± {}",
            f(iv.mean),
            f(iv.half_width).trim_start_matches('+')
        )
    } else {
        f(iv.mean)
    }
}

/// A percentage with one decimal and a sign, `—` when undefined.
/// [`sig4`], or `< 1e-12` for a magnitude below it (rounding noise, whose digits differ from
/// machine to machine).
fn tiny_or_sig4(v: f64) -> String {
    if v.abs() < 1e-12 {
        "< 1e-12".to_string()
    } else {
        sig4(v)
    }
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{v:+.1}%")
    } else {
        "—".into()
    }
}

impl Report {
    /// All tables as Markdown (what `verify report` prints).
    pub fn tables(&self, spec: &Spec) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# {} — closed-loop results ({} controllers)\n",
            self.spec, self.source
        );
        for note in &self.notes {
            let _ = writeln!(s, "{note}\n");
        }
        for sc in &self.scenarios {
            self.rms_table(spec, sc, &mut s);
            if let Some(d) = &sc.bound {
                crate::distance::table(d, &mut s);
            }
            self.tracking_table(sc, &mut s);
            self.detail_table(spec, sc, &mut s);
            self.weight_table(sc, &mut s);
        }
        crate::variation::tables(&self.columns, &self.variations, &mut s);
        if let Some(sw) = &self.sweep {
            self.sweep_tables(sw, &mut s);
        }
        s
    }

    fn rms_table(&self, spec: &Spec, sc: &ScenarioResult, s: &mut String) {
        let scenario = spec
            .simulation
            .scenarios
            .iter()
            .find(|x| x.name == sc.scenario);
        let quarter_car = matches!(spec.plant.kind, PlantKind::QuarterCar(_));
        let table = scenario
            .and_then(|x| x.options.compare)
            .filter(|_| quarter_car);
        let title = table.map_or(String::new(), |t| {
            format!(
                " — layout of the paper's {}, its values beside ours",
                paper::name_of(t)
            )
        });
        let what = if matches!(scenario.map(|x| &x.road), Some(Road::Signal(_)) | None) {
            "Scenario"
        } else {
            "Road"
        };
        let _ = writeln!(
            s,
            "## {what} `{}` ({} s, {}): RMS{title}\n",
            sc.scenario, sc.duration, sc.description
        );
        let labelled = |tag: &str| {
            sc.runs
                .iter()
                .any(|r| r.label.as_deref().is_some_and(|l| l.contains(tag)))
        };
        if labelled(", measured")
            && let Some(est) = &spec.estimator
        {
            let sensors: Vec<String> = est
                .measured
                .iter()
                .zip(&est.noise_std)
                .map(|(&o, sd)| {
                    let unit = spec.plant.output_units.get(o).map_or("", String::as_str);
                    format!("`{}` (σ {sd} {unit})", spec.plant.outputs[o])
                })
                .collect();
            let _ = writeln!(
                s,
                "A row `…, measured` is the controller measuring {} through the spec's sensors (seeded noise, seed {}, the same record for every row{}) and acting on the {} estimator's estimate instead of the state (synth/MATH.md, \"The estimator\").\n",
                sensors.join(", "),
                SENSOR_SEED,
                if est.delay > 0 {
                    format!("; {} periods late", est.delay)
                } else {
                    String::new()
                },
                self.source
            );
        }
        if labelled(", preview ") {
            let _ = writeln!(
                s,
                "The MPC rows get the spec's preview (`mpc.preview = \"{}\"`); a row `…, preview <source>` is the same controller fed another: `none` (W = 0), `look_ahead` (the road under every wheel over the horizon), `wheelbase` (the rear wheels' road from the front wheels' past; synth/MATH.md §3, \"Road preview\").\n",
                spec.mpc.preview.key()
            );
        }
        if !sc.statistics.is_empty() {
            let seeds: Vec<String> = sc.seeds.iter().map(u64::to_string).collect();
            let _ = writeln!(
                s,
                "Mean ± half-width of the 95 % confidence interval (Student t) over {} seeds ({}):\n",
                sc.seeds.len(),
                seeds.join(", ")
            );
            self.rms_rows(sc, table, s, |run, output| {
                let st = sc.row_statistics(run.controller, run.label.as_deref(), output);
                let rms = st.map_or("—".into(), |o| interval(o.rms, sig4));
                let vs = st.and_then(|o| o.vs_passive).map(|iv| interval(iv, pct));
                (rms, vs)
            });
            let _ = writeln!(s, "Seed {} alone (one realization):\n", sc.seeds[0]);
        }
        let passive = sc
            .runs
            .iter()
            .find(|r| r.controller == ControllerKind::Passive);
        self.rms_rows(sc, table, s, |run, output| {
            let v = run.output(output).map_or(f64::NAN, |o| o.rms);
            let vs = passive.map(|p| {
                let pv = p.output(output).map_or(f64::NAN, |o| o.rms);
                pct(percent_change(v, pv))
            });
            (sig4(v), vs)
        });
        if table.is_some() {
            s.push_str(
                "The paper's absolute values cannot all follow from its Table 6 model \
                 (synth/MATH.md §7): compare the % columns.\n\n",
            );
        }
    }

    /// One RMS table: `cell(run, output)` gives the value and the "vs passive"
    /// cell (a column only when passive runs); the paper's columns when `table`.
    fn rms_rows(
        &self,
        sc: &ScenarioResult,
        table: Option<spec::PaperTable>,
        s: &mut String,
        cell: impl Fn(&RunMetrics, &str) -> (String, Option<String>),
    ) {
        let has_passive = sc
            .runs
            .iter()
            .any(|r| r.controller == ControllerKind::Passive);
        let mut head = String::from("| controller |");
        let mut rule = String::from("|---|");
        for c in &self.columns {
            let _ = write!(head, " {} |", c.label);
            rule.push_str("---:|");
            if has_passive {
                head.push_str(" vs passive |");
                rule.push_str("---:|");
            }
            if table.is_some() {
                head.push_str(" paper | paper vs passive |");
                rule.push_str("---:|---:|");
            }
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for run in &sc.runs {
            let mut line = format!("| {} |", run.name());
            // a comparison row (`…, measured`, `…, preview none`) has no paper value
            let theirs = table
                .filter(|_| run.label.is_none())
                .and_then(|t| paper::rms_of(t, run.controller));
            let theirs_passive = table.and_then(|t| paper::rms_of(t, ControllerKind::Passive));
            for (i, c) in self.columns.iter().enumerate() {
                let (value, vs) = cell(run, &c.output);
                let _ = write!(line, " {value} |");
                if has_passive {
                    let _ = write!(line, " {} |", vs.unwrap_or_else(|| "—".into()));
                }
                if table.is_some() {
                    match (theirs, theirs_passive) {
                        (Some(a), Some(b)) => {
                            let _ = write!(
                                line,
                                " {} | {} |",
                                sig4(a[i]),
                                pct(percent_change(a[i], b[i]))
                            );
                        }
                        _ => line.push_str(" — | — |"),
                    }
                }
            }
            let _ = writeln!(s, "{line}");
        }
        s.push('\n');
    }

    fn detail_table(&self, spec: &Spec, sc: &ScenarioResult, s: &mut String) {
        let _ = writeln!(
            s,
            "Peaks, input, constraint violations (plant steps over the bound, worst |value|), QP statistics:\n"
        );
        let mut head = String::from("| controller |");
        let mut rule = String::from("|---|");
        for c in &self.columns {
            let _ = write!(head, " peak {} |", c.label);
            rule.push_str("---:|");
        }
        for channel in &spec.plant.inputs {
            let input = channel.described();
            let rate = if channel.unit.is_empty() {
                format!("{} (/s)", channel.label)
            } else {
                format!("{} ({}/s)", channel.label, channel.unit)
            };
            let _ = write!(head, " RMS {input} | peak {input} | peak rate {rate} |");
            rule.push_str("---:|---:|---:|");
        }
        for c in &spec.mpc.constraints.outputs {
            let _ = write!(head, " {} > {} |", c.name, sig4(c.max));
            rule.push_str("---:|");
        }
        head.push_str(" QP optimal/soft/infeasible/limit/invalid | iterations mean/max |");
        rule.push_str("---:|---:|");
        let _ = writeln!(s, "{head}\n{rule}");
        for run in &sc.runs {
            let mut line = format!("| {} |", run.name());
            for c in &self.columns {
                let _ = write!(
                    line,
                    " {} |",
                    sig4(run.output(&c.output).map_or(f64::NAN, |o| o.peak))
                );
            }
            for (r, input) in run.inputs.iter().enumerate() {
                let rate = run.input_rates.get(r).copied().unwrap_or(f64::NAN);
                let _ = write!(
                    line,
                    " {} | {} | {} |",
                    sig4(input.rms),
                    sig4(input.peak),
                    sig4(rate)
                );
            }
            for c in &run.constraints {
                let _ = write!(line, " {} ({}) |", c.violations, sig4(c.worst));
            }
            match &run.qp {
                Some(qp) => {
                    let counts: Vec<String> = Status::ALL
                        .iter()
                        .map(|st| {
                            qp.status_counts
                                .iter()
                                .find(|(s, _)| s == st)
                                .map_or(0, |(_, n)| *n)
                                .to_string()
                        })
                        .collect();
                    let _ = write!(
                        line,
                        " {} | {:.2}/{} |",
                        counts.join("/"),
                        qp.iterations_mean,
                        qp.iterations_max
                    );
                }
                None => line.push_str(" — | — |"),
            }
            let _ = writeln!(s, "{line}");
        }
        s.push('\n');
    }

    /// How every referenced output followed its reference (spec with references only).
    fn tracking_table(&self, sc: &ScenarioResult, s: &mut String) {
        let Some(first) = sc.runs.iter().find(|r| !r.tracking.is_empty()) else {
            return;
        };
        let _ = writeln!(
            s,
            "Tracking (e = y − r at the plant steps; about the last change of the reference: overshoot in % of its size, settling time to within 2 % of it; e at the end of the run):\n"
        );
        let mut head = String::from("| controller |");
        let mut rule = String::from("|---|");
        for t in &first.tracking {
            let o = &t.output;
            let _ = write!(
                head,
                " RMS e {o} | overshoot {o} | settling {o} (s) | steady-state e {o} |"
            );
            rule.push_str("---:|---:|---:|---:|");
        }
        head.push_str(" steps unreachable |");
        rule.push_str("---:|");
        let _ = writeln!(s, "{head}\n{rule}");
        let or_dash = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("—".to_string(), f);
        for run in sc.runs.iter().filter(|r| !r.tracking.is_empty()) {
            let mut line = format!("| {} |", run.name());
            for t in &run.tracking {
                let _ = write!(
                    line,
                    " {} | {} | {} | {} |",
                    sig4(t.rms_error),
                    or_dash(t.overshoot, &|v| format!("{v:.1} %")),
                    or_dash(t.settling_time, &sig4),
                    tiny_or_sig4(t.steady_state_error)
                );
            }
            let _ = write!(line, " {} |", run.unreachable_steps);
            let _ = writeln!(s, "{line}");
        }
        s.push('\n');
    }

    fn weight_table(&self, sc: &ScenarioResult, s: &mut String) {
        let scheduled: Vec<&RunMetrics> = sc
            .runs
            .iter()
            .filter(|r| r.weights.iter().any(|w| w.max > w.min))
            .collect();
        let Some(first) = scheduled.first() else {
            return;
        };
        let _ = writeln!(s, "Scheduled weights (min / mean / max):\n");
        let names: Vec<&str> = first.weights.iter().map(|w| w.name.as_str()).collect();
        let _ = writeln!(s, "| controller | {} |", names.join(" | "));
        let _ = writeln!(s, "|---|{}", "---:|".repeat(names.len()));
        for run in scheduled {
            let cells: Vec<String> = run
                .weights
                .iter()
                .map(|w| format!("{} / {} / {}", sig4(w.min), sig4(w.mean), sig4(w.max)))
                .collect();
            let _ = writeln!(s, "| {} | {} |", run.name(), cells.join(" | "));
        }
        s.push('\n');
    }

    fn sweep_tables(&self, sw: &SweepResult, s: &mut String) {
        let _ = writeln!(
            s,
            "## Table 1 sweep on `{}` ({} reference, weights fixed): RMS against each weight\n",
            sw.scenario, sw.controller
        );
        for series in &sw.series {
            let labels: Vec<&str> = self.columns.iter().map(|c| c.label.as_str()).collect();
            let _ = writeln!(s, "| {} | {} |", series.weight, labels.join(" | "));
            let _ = writeln!(s, "|---:|{}", "---:|".repeat(labels.len()));
            for p in &series.points {
                let cells: Vec<String> = self
                    .columns
                    .iter()
                    .map(|c| sig4(p.metrics.output(&c.output).map_or(f64::NAN, |o| o.rms)))
                    .collect();
                let _ = writeln!(s, "| {} | {} |", sig4(p.value), cells.join(" | "));
            }
            s.push('\n');
        }
    }
}

/// Which implementation of the spec's controllers a report runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The generated modules (the registry in [`crate::registry`]).
    Generated,
    /// The reference controllers built from the spec alone.
    Reference,
}

/// How much of the report to compute.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Which controllers.
    pub source: Source,
    /// Cap every run at this many seconds.
    pub cap: Option<f64>,
    /// Run the Table 1 sweep when the spec has one.
    pub sweep: bool,
}

/// For a half or full car with a road scenario, the spec's MPC controllers with the other
/// preview sources (`mpc.preview`), so that the report shows what the wheelbase preview buys
/// against none and against a look-ahead sensor: the same QP with another `W` is the same
/// module (`source` generated) fed another preview; a QP with a preview where the spec has
/// none, or without one where it has one, is the independent reference built with that
/// source (labelled `(reference)` in a report of the generated modules).
pub fn preview_variants(spec: &Spec, source: Source) -> Result<Vec<Box<dyn Controller>>> {
    use crate::controllers::WithPreview;
    use spec::PreviewSource;
    let roads = spec
        .simulation
        .scenarios
        .iter()
        .any(|sc| matches!(sc.road, Road::Car(_)));
    if !spec.plant.is_car() || !roads {
        return Ok(Vec::new());
    }
    let kinds = [
        (ControllerKind::Mpc, spec.controllers.mpc.is_some()),
        (ControllerKind::TsfoMpc, spec.controllers.tsfo_mpc.is_some()),
    ];
    let mut out: Vec<Box<dyn Controller>> = Vec::new();
    for (kind, present) in kinds {
        if !present {
            continue;
        }
        for other in [
            PreviewSource::None,
            PreviewSource::LookAhead,
            PreviewSource::Wheelbase,
        ] {
            if other == spec.mpc.preview {
                continue;
            }
            let same_qp = (other != PreviewSource::None) == spec.mpc.road_preview;
            let generated = match source {
                Source::Generated if same_qp => crate::registry::generated_controllers(spec)?
                    .into_iter()
                    .find(|c| c.kind() == kind),
                _ => None,
            };
            let (controller, reference) = match generated {
                Some(c) => (c, false),
                None => {
                    let mut with = spec.clone();
                    with.mpc.preview = other;
                    with.mpc.road_preview = other != PreviewSource::None;
                    let c = crate::reference_controllers::ReferenceMpc::new(&with, kind)?;
                    (
                        Box::new(c) as Box<dyn Controller>,
                        source == Source::Generated,
                    )
                }
            };
            out.push(Box::new(WithPreview::new(controller, other, reference)));
        }
    }
    Ok(out)
}

/// For a spec with `[estimator]`, each of its controllers again measuring through the spec's
/// sensors (seeded noise, `SENSOR_SEED`: the same readings' noise on every run, so the rows
/// compare the controllers on one sensor record) and acting on the estimator's estimate —
/// the generated estimator with the generated controllers, the reference filter with the
/// reference controllers: the rows `mpc, measured`, … beside the full-state ones.
pub fn measured_variants(spec: &Spec, source: Source) -> Result<Vec<Box<dyn Controller>>> {
    if spec.estimator.is_none() {
        return Ok(Vec::new());
    }
    let controllers = match source {
        Source::Generated => crate::registry::generated_controllers(spec)?,
        Source::Reference => crate::reference_controllers::reference_controllers(spec)?,
    };
    let mut out: Vec<Box<dyn Controller>> = Vec::new();
    for controller in controllers {
        if controller.kind() == ControllerKind::Passive {
            continue;
        }
        let estimator = match source {
            Source::Generated => crate::registry::estimator_for(&spec.name).ok_or_else(|| {
                crate::error::VerifyError::Spec(format!(
                    "generated/src/{}.rs has no estimator: regenerate it (synth build)",
                    spec.name
                ))
            })?,
            Source::Reference => Box::new(crate::estimation::Reference::new(spec)?),
        };
        out.push(Box::new(crate::estimation::OutputFeedback::new(
            spec,
            SENSOR_SEED,
            estimator,
            controller,
        )?));
    }
    Ok(out)
}

/// The spec's controllers a report runs first (before its comparison rows): passive when it
/// is simulated, the generated ones (or the reference ones), and the ablation of the fuzzy
/// layer before `tsfo_mpc`.
pub fn main_controllers(spec: &Spec, source: Source) -> Result<Vec<Box<dyn Controller>>> {
    let mut controllers = match source {
        Source::Generated => crate::registry::generated_controllers(spec)?,
        Source::Reference => {
            let mut list: Vec<Box<dyn Controller>> = Vec::new();
            if synth::baseline::passive(spec).simulated() {
                list.push(Box::new(crate::controllers::Passive { m: spec.plant.m() }));
            }
            list.extend(crate::reference_controllers::reference_controllers(spec)?);
            list
        }
    };
    let ablation = match source {
        Source::Generated => crate::registry::generated_ablation(spec)?,
        Source::Reference => crate::reference_controllers::ReferenceMpc::unscheduled(spec)?
            .map(|c| Box::new(c) as Box<dyn Controller>),
    };
    if let Some(ablation) = ablation {
        let at = controllers
            .iter()
            .position(|c| c.kind() == ControllerKind::TsfoMpc)
            .unwrap_or(controllers.len());
        controllers.insert(at, ablation);
    }
    Ok(controllers)
}

/// The seed of the sensors' noise in the report's output-feedback rows.
pub const SENSOR_SEED: u64 = 1;

/// Run every scenario × controller (and the sweep), returning the report and the runs;
/// `progress(done, total, weight, value)` is told about each sweep point.
pub fn build(
    spec: &Spec,
    options: Options,
    progress: impl FnMut(usize, usize, &str, f64),
) -> Result<(Report, Vec<Run>)> {
    let mut controllers = main_controllers(spec, options.source)?;
    controllers.extend(preview_variants(spec, options.source)?);
    controllers.extend(measured_variants(spec, options.source)?);
    let (scenarios, runs) = run_scenarios(spec, &mut controllers, options.cap)?;
    let sweep = if options.sweep {
        crate::sweep::run(spec, options.cap, progress)?
    } else {
        None
    };
    let source = match options.source {
        Source::Generated => "generated",
        Source::Reference => "reference",
    };
    let report = Report {
        spec: spec.name.clone(),
        source: source.into(),
        columns: columns(spec),
        scenarios,
        sweep,
        notes: synth::baseline::passive(spec).note().into_iter().collect(),
        variations: Vec::new(),
    };
    Ok((report, runs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits() {
        assert_eq!(sig4(0.27391), "0.2739");
        assert_eq!(sig4(316.834), "316.8");
        assert_eq!(sig4(-0.0170004), "-0.01700");
        assert_eq!(sig4(12345.6), "1.235e4");
        assert_eq!(sig4(3.0), "3.000");
        assert_eq!(sig4(0.0), "0");
    }
}

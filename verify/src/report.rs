//! `verify report`: every scenario × controller, tables in the layout of the
//! paper's Tables 8/9 with its numbers beside ours, a machine-readable report,
//! and (see [`crate::output`]) CSV time series and SVG figures.

use std::fmt::Write;

use serde::Serialize;
use spec::{PlantKind, Spec};

use crate::controllers::{Controller, ControllerKind, Status};
use crate::error::Result;
use crate::metrics::{RunMetrics, percent_change};
use crate::paper;
use crate::sim::{self, Run};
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
    /// Simulated time, s.
    pub duration: f64,
    /// One per controller, in run order.
    pub runs: Vec<RunMetrics>,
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
}

/// The table columns: for the quarter car z̈b, zb − zw, kt(zw − zr) (Tables 8/9);
/// for a general plant every output.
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
        PlantKind::StateSpace => spec.plant.outputs.iter().map(|o| col(o, o)).collect(),
    }
}

/// Run every scenario with every controller (capped at `cap` seconds when given).
pub fn run_scenarios(
    spec: &Spec,
    controllers: &mut [Box<dyn Controller>],
    cap: Option<f64>,
) -> Result<(Vec<ScenarioResult>, Vec<Run>)> {
    let mut results = Vec::new();
    let mut all_runs = Vec::new();
    for scenario in &spec.simulation.scenarios {
        let mut runs = Vec::new();
        for c in controllers.iter_mut() {
            let run = sim::simulate(spec, scenario, c.as_mut(), cap)?;
            runs.push(RunMetrics::of(spec, &run));
            all_runs.push(run);
        }
        let duration = cap.map_or(scenario.duration, |c| c.min(scenario.duration));
        results.push(ScenarioResult {
            scenario: scenario.name.clone(),
            duration,
            runs,
        });
    }
    Ok((results, all_runs))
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

/// A percentage with one decimal and a sign, `—` when undefined.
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
        for sc in &self.scenarios {
            self.rms_table(spec, sc, &mut s);
            self.detail_table(spec, sc, &mut s);
            self.weight_table(sc, &mut s);
        }
        if let Some(sw) = &self.sweep {
            self.sweep_tables(sw, &mut s);
        }
        s
    }

    fn rms_table(&self, spec: &Spec, sc: &ScenarioResult, s: &mut String) {
        let quarter_car = matches!(spec.plant.kind, PlantKind::QuarterCar(_));
        let table = paper::table_name(&sc.scenario).filter(|_| quarter_car);
        let passive = sc
            .runs
            .iter()
            .find(|r| r.controller == ControllerKind::Passive);
        let title = table.map_or(String::new(), |t| {
            format!(" — layout of the paper's {t}, its values beside ours")
        });
        let _ = writeln!(
            s,
            "## Road `{}` ({} s): RMS{title}\n",
            sc.scenario, sc.duration
        );
        let mut head = String::from("| controller |");
        let mut rule = String::from("|---|");
        for c in &self.columns {
            let _ = write!(head, " {} |", c.label);
            rule.push_str("---:|");
            if passive.is_some() {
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
            let mut line = format!("| {} |", run.controller);
            let ours_paper = paper::rms(&sc.scenario, run.controller);
            let passive_paper = paper::rms(&sc.scenario, ControllerKind::Passive);
            for (i, c) in self.columns.iter().enumerate() {
                let v = run.output(&c.output).map_or(f64::NAN, |o| o.rms);
                let _ = write!(line, " {} |", sig4(v));
                if let Some(p) = passive {
                    let pv = p.output(&c.output).map_or(f64::NAN, |o| o.rms);
                    let _ = write!(line, " {} |", pct(percent_change(v, pv)));
                }
                if table.is_some() {
                    match (ours_paper, passive_paper) {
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
        if table.is_some() {
            s.push_str(
                "\nThe paper's absolute values cannot all follow from its Table 6 model \
                 (FORMULATION §7): compare the % columns.\n",
            );
        }
        s.push('\n');
    }

    fn detail_table(&self, spec: &Spec, sc: &ScenarioResult, s: &mut String) {
        let _ = writeln!(
            s,
            "Peaks, force, constraint violations (plant steps over the bound, worst |value|), QP statistics:\n"
        );
        let mut head = String::from("| controller |");
        let mut rule = String::from("|---|");
        for c in &self.columns {
            let _ = write!(head, " peak {} |", c.label);
            rule.push_str("---:|");
        }
        head.push_str(" RMS u (N) | peak u (N) |");
        rule.push_str("---:|---:|");
        for c in &spec.mpc.constraints.outputs {
            let _ = write!(head, " {} > {} |", c.name, sig4(c.max));
            rule.push_str("---:|");
        }
        head.push_str(" QP optimal/soft/infeasible/limit/invalid | iterations mean/max |");
        rule.push_str("---:|---:|");
        let _ = writeln!(s, "{head}\n{rule}");
        for run in &sc.runs {
            let mut line = format!("| {} |", run.controller);
            for c in &self.columns {
                let _ = write!(
                    line,
                    " {} |",
                    sig4(run.output(&c.output).map_or(f64::NAN, |o| o.peak))
                );
            }
            let _ = write!(
                line,
                " {} | {} |",
                sig4(run.force.rms),
                sig4(run.force.peak)
            );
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
            let _ = writeln!(s, "| {} | {} |", run.controller, cells.join(" | "));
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

/// Run every scenario × controller (and the sweep), returning the report and the runs;
/// `progress(done, total, weight, value)` is told about each sweep point.
pub fn build(
    spec: &Spec,
    options: Options,
    progress: impl FnMut(usize, usize, &str, f64),
) -> Result<(Report, Vec<Run>)> {
    let mut controllers = match options.source {
        Source::Generated => crate::registry::generated_controllers(spec)?,
        Source::Reference => {
            let mut list: Vec<Box<dyn Controller>> = Vec::new();
            if spec.controllers.passive {
                list.push(Box::new(crate::controllers::Passive));
            }
            list.extend(crate::reference_controllers::reference_controllers(spec)?);
            list
        }
    };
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

//! Report files: CSV time series per run, JSON, the tables as Markdown.

use std::fmt::Write as _;
use std::path::Path;

use spec::Spec;

use crate::error::{Result, VerifyError};
use crate::sim::Run;

/// Write `contents` to `path`, creating its directory.
pub fn write_file(path: &Path, contents: &str) -> Result<()> {
    let io = |source| VerifyError::Io {
        path: spec::text::escape_path(path),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    std::fs::write(path, contents).map_err(io)
}

/// The time series of a run as CSV: `t, zr, <states>, <outputs>, u, <weights>` (and
/// `r_<output>` of each referenced output)
/// (for a disturbance signal, `t, <disturbance>` with its mean over the step; for a car, the
/// road under every wheel, `t, road_<corner>…`),
/// one row per plant step (the weights of the controller step in force).
pub fn run_csv(spec: &Spec, run: &Run) -> String {
    let signal = is_signal(spec, run);
    let car = run.samples.first().is_some_and(|s| !s.roads.is_empty());
    let mut s = if car {
        let names: Vec<&str> = spec
            .plant
            .disturbances
            .iter()
            .map(|d| d.name.as_str())
            .collect();
        format!("t,{}", names.join(","))
    } else if signal {
        format!("t,{}", disturbance_name(spec))
    } else {
        String::from("t,zr")
    };
    for name in spec.plant.states.iter().chain(&spec.plant.outputs) {
        let _ = write!(s, ",{name}");
    }
    match spec.plant.inputs.as_slice() {
        [_] => s.push_str(",u"),
        all => {
            for c in all {
                let _ = write!(s, ",{}", c.name);
            }
        }
    }
    for name in &run.weight_names {
        let _ = write!(s, ",{name}");
    }
    let cost = &spec.mpc.cost;
    for &k in &cost.reference {
        let name = cost
            .outputs
            .get(k)
            .and_then(|&o| spec.plant.outputs.get(o))
            .map_or("?", String::as_str);
        let _ = write!(s, ",r_{name}");
    }
    s.push('\n');
    let per_period = (run.period / run.plant_step).round().max(1.0) as usize;
    for (i, sample) in run.samples.iter().enumerate() {
        if car {
            let _ = write!(s, "{}", sample.t);
            for z in &sample.roads {
                let _ = write!(s, ",{z}");
            }
        } else {
            let disturbance = if signal { sample.w } else { sample.zr };
            let _ = write!(s, "{},{disturbance}", sample.t);
        }
        for v in sample.x.iter().chain(&sample.y) {
            let _ = write!(s, ",{v}");
        }
        for u in &sample.u {
            let _ = write!(s, ",{u}");
        }
        if let Some(d) = run.decisions.get(i / per_period) {
            for k in 0..run.weight_names.len() {
                let _ = write!(s, ",{}", d.weights.get(k).copied().unwrap_or(f64::NAN));
            }
        }
        for k in 0..cost.reference.len() {
            let _ = write!(s, ",{}", sample.reference.get(k).copied().unwrap_or(0.0));
        }
        s.push('\n');
    }
    s
}

/// Whether the run's scenario is a disturbance signal (not a road).
pub fn is_signal(spec: &Spec, run: &Run) -> bool {
    spec.simulation
        .scenarios
        .iter()
        .any(|sc| sc.name == run.scenario && matches!(sc.road, spec::Road::Signal(_)))
}

/// File-name stem of a run: `<scenario>_<controller>` (a comparison row's label in
/// snake_case: `bump_mpc_preview_none`).
pub fn run_stem(run: &Run) -> String {
    let mut name = String::new();
    for c in run.name().chars() {
        if c.is_ascii_alphanumeric() {
            name.push(c.to_ascii_lowercase());
        } else if !name.ends_with('_') {
            name.push('_');
        }
    }
    format!("{}_{}", run.scenario, name.trim_end_matches('_'))
}

/// The figures of a car's responses: the body's outputs, then each corner's (the outputs
/// whose names end in `_<corner>`), so that no figure holds more than a few panels; one group
/// of every column for any other plant.
pub fn response_groups(
    spec: &Spec,
    columns: &[crate::report::Column],
) -> Vec<(String, Vec<crate::report::Column>)> {
    if !spec.plant.is_car() {
        return vec![(String::new(), columns.to_vec())];
    }
    let corners: Vec<String> = spec
        .plant
        .disturbances
        .iter()
        .map(|d| d.name.trim_start_matches("road_").to_string())
        .collect();
    let corner_of = |output: &str| {
        corners
            .iter()
            .position(|c| output.ends_with(&format!("_{c}")))
    };
    let mut groups = vec![(
        "_body".to_string(),
        columns
            .iter()
            .filter(|c| corner_of(&c.output).is_none())
            .cloned()
            .collect::<Vec<_>>(),
    )];
    for (i, corner) in corners.iter().enumerate() {
        groups.push((
            format!("_{corner}"),
            columns
                .iter()
                .filter(|c| corner_of(&c.output) == Some(i))
                .cloned()
                .collect(),
        ));
    }
    groups.retain(|(_, c)| !c.is_empty());
    groups
}

/// Write everything into `dir`: `tables.md`, `report.json`, one CSV per run and
/// the figures (`road_*.svg`, `response_*.svg`, `weights_*.svg`, `sweep_*.svg`,
/// `variation_*.svg`).
pub fn write_all(
    dir: &Path,
    spec: &Spec,
    report: &crate::report::Report,
    runs: &[Run],
) -> Result<()> {
    use crate::plots;
    write_file(&dir.join("tables.md"), &report.tables(spec))?;
    write_file(&dir.join("report.json"), &to_json(report))?;
    for run in runs {
        write_file(
            &dir.join(format!("{}.csv", run_stem(run))),
            &run_csv(spec, run),
        )?;
    }
    for sc in &spec.simulation.scenarios {
        let of_scenario: Vec<&Run> = runs.iter().filter(|r| r.scenario == sc.name).collect();
        let Some(first) = of_scenario.first() else {
            continue;
        };
        if matches!(sc.road, spec::Road::Signal(_)) {
            let label = disturbance_label(spec);
            plots::disturbance(
                &dir.join(format!("disturbance_{}.svg", sc.name)),
                first,
                &label,
            )?;
        } else {
            let wheels: Vec<String> = if spec.plant.is_car() {
                spec.plant
                    .disturbances
                    .iter()
                    .map(|d| d.name.clone())
                    .collect()
            } else {
                Vec::new()
            };
            plots::road(&dir.join(format!("road_{}.svg", sc.name)), first, &wheels)?;
        }
        for (suffix, columns) in response_groups(spec, &report.columns) {
            plots::responses(
                &dir.join(format!("response_{}{suffix}.svg", sc.name)),
                &of_scenario,
                &columns,
                &spec.plant.outputs,
            )?;
        }
        for run in &of_scenario {
            plots::weights(&dir.join(format!("weights_{}.svg", run_stem(run))), run)?;
        }
    }
    crate::variation::figures(dir, &report.columns, &report.variations)?;
    if let Some(sweep) = &report.sweep {
        for column in &report.columns {
            plots::sweep(
                &dir.join(format!("sweep_{}.svg", column.output)),
                sweep,
                column,
            )?;
        }
    }
    Ok(())
}

/// The report as pretty JSON (non-finite numbers become `null`).
pub fn to_json(report: &crate::report::Report) -> String {
    serde_json::to_string_pretty(report).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// The name of the disturbance a scenario drives (the plant's first).
fn disturbance_name(spec: &Spec) -> &str {
    spec.plant
        .disturbances
        .first()
        .map_or("w", |c| c.name.as_str())
}

/// What the disturbance a scenario drives is, with its unit.
pub fn disturbance_label(spec: &Spec) -> String {
    spec.plant
        .disturbances
        .first()
        .map_or_else(|| "w".to_string(), spec::Channel::described)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::Passive;
    use crate::fixture::paper_vehicle;

    #[test]
    fn csv_has_one_row_per_plant_step_and_the_right_columns() {
        let spec = paper_vehicle();
        let run = crate::sim::simulate(
            &spec,
            &spec.simulation.scenarios[0],
            &mut Passive::default(),
            Some(0.05),
        )
        .unwrap();
        let csv = run_csv(&spec, &run);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 1 + 50);
        assert_eq!(lines[0].split(',').count(), 2 + 4 + 4 + 1);
        assert!(lines[1..].iter().all(|l| l.split(',').count() == 11));
        assert_eq!(run_stem(&run), "bump_passive");
    }
}

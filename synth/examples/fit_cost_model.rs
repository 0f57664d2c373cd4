//! Fits the step cost model of `synth::budget` to instruction counts measured on the
//! emulated Cortex-M4F, and writes the measurements it used.
//!
//! ```text
//! OUT=out/target verify/scripts/on_target.sh
//! cargo run -p synth --example fit_cost_model -- out/target/target.txt synth/data/m4f_steps.csv \
//!     spec/*.toml spec/examples/*.toml
//! ```
//!
//! The firmware's output (`target.txt`) has one `step` line per replayed step: its
//! iterations and its SysTick count (40 instructions per tick). For every controller and
//! iteration count the largest step is kept (the CSV: `module,controller,precision,
//! iterations,steps,max_instructions`). Per precision, `instructions ≈ fixed + setup_per_op ·
//! setup_work + iteration_per_op · iteration_work · iterations` is fitted to those maxima by
//! least squares (coefficients kept ≥ 0), then scaled up until it covers every one of them;
//! the LQRs' `lqr_fixed + lqr_per_state · NX·NU` is fitted to their largest steps as the
//! estimators' below (`NX·NU` the gain's entries). The estimators' steps
//! (`MODULE::estimator` records) give `estimator_fixed + estimator_per_op · work` the same
//! way, over the largest step of each estimator (with a single estimator of a precision,
//! `estimator_fixed` is 0 and `estimator_per_op` its ratio). The constants are printed as the
//! Rust of `synth::budget::CALIBRATED_F64` / `CALIBRATED_F32`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use synth::budget::{CostModel, Work};
use synth::footprint::{Dimensions, EstimatorDimensions};
use synth::ir::Precision;

/// Instructions per SysTick tick under `-icount shift=0` (verify/TARGET.md).
const INSTRUCTIONS_PER_TICK: u64 = 40;

/// One controller's measurements: iterations → (steps, largest instruction count).
type Steps = BTreeMap<u32, (u32, u64)>;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [target_txt, csv_out, specs @ ..] = args.as_slice() else {
        return Err("usage: fit_cost_model TARGET_TXT CSV_OUT SPEC...".into());
    };
    let text = std::fs::read_to_string(target_txt).map_err(|e| format!("{target_txt}: {e}"))?;
    let measured = parse(&text)?;
    // module name → (precision, controller → work; nx; the estimator's dimensions)
    let mut designs = BTreeMap::new();
    for path in specs {
        let design =
            synth::pipeline::synthesize_file(&PathBuf::from(path)).map_err(|e| e.to_string())?;
        let ir = design.ir;
        let works: BTreeMap<String, Work> = ir
            .mpc
            .iter()
            .map(|m| (m.module_name().to_string(), Work::of(&Dimensions::of_ir(m))))
            .collect();
        let estimator = EstimatorDimensions::of_ir(&ir);
        designs.insert(
            ir.name.clone(),
            // the LQR's gain entries, NX·NU
            (
                ir.precision,
                works,
                (ir.model.a.rows * ir.model.b.cols) as f64,
                estimator,
            ),
        );
    }
    let mut csv = String::from("module,controller,precision,iterations,steps,max_instructions\n");
    for ((module, controller), steps) in &measured {
        let Some((precision, _, _, _)) = designs.get(module) else {
            return Err(format!("no spec given for module {module}"));
        };
        for (k, (n, max)) in steps {
            csv += &format!("{module},{controller},{},{k},{n},{max}\n", name(*precision));
        }
    }
    std::fs::write(csv_out, csv).map_err(|e| format!("{csv_out}: {e}"))?;
    for precision in [Precision::F64, Precision::F32] {
        let mut points = Vec::new();
        let mut lqr = Vec::new();
        let mut estimators = Vec::new();
        for ((module, controller), steps) in &measured {
            let Some((p, works, nx, estimator)) = designs.get(module) else {
                continue;
            };
            if *p != precision {
                continue;
            }
            for (k, (_, max)) in steps {
                match (works.get(controller), controller.as_str(), estimator) {
                    (Some(w), _, _) => points.push((*w, f64::from(*k), *max as f64)),
                    (None, "estimator", Some(e)) => estimators.push((e.work(), *max as f64)),
                    (None, "estimator", None) => {
                        return Err(format!(
                            "{module}::estimator measured, but its spec has none"
                        ));
                    }
                    _ => lqr.push((*nx, *max as f64)),
                }
            }
        }
        if points.is_empty() {
            continue;
        }
        let mut model = fit(&points, &lqr);
        (model.estimator_fixed, model.estimator_per_op) = fit_line(&estimators, "estimators");
        println!(
            "{}: {model:?} from {} (controller, iterations) maxima",
            name(precision),
            points.len()
        );
    }
    Ok(())
}

fn name(p: Precision) -> &'static str {
    match p {
        Precision::F64 => "f64",
        Precision::F32 => "f32",
    }
}

/// (module, controller) → its steps, from the firmware's `record` and `step` lines.
fn parse(text: &str) -> Result<BTreeMap<(String, String), Steps>, String> {
    let mut records: BTreeMap<String, (String, String)> = BTreeMap::new();
    let mut out: BTreeMap<(String, String), Steps> = BTreeMap::new();
    for line in text.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.as_slice() {
            ["record", index, name, ..] => {
                let (module, controller) =
                    name.split_once("::").ok_or(format!("bad record: {line}"))?;
                records.insert(index.to_string(), (module.into(), controller.into()));
            }
            ["step", index, _, _, _, iterations, .., ticks] => {
                let key = records
                    .get(*index)
                    .ok_or(format!("step before its record: {line}"))?;
                let k: u32 = iterations
                    .parse()
                    .map_err(|_| format!("bad step: {line}"))?;
                let t: u64 = ticks
                    .parse()
                    .map_err(|_| format!("no tick count: {line}"))?;
                let entry = out
                    .entry(key.clone())
                    .or_default()
                    .entry(k)
                    .or_insert((0, 0));
                entry.0 += 1;
                entry.1 = entry.1.max(t * INSTRUCTIONS_PER_TICK);
            }
            _ => {}
        }
    }
    Ok(out)
}

/// Least squares on `(work, iterations, instructions)` in relative terms (each point's
/// equation divided by its instructions, so that the 1.9 M-instruction steps of a full car in
/// `f64` do not outweigh the few-thousand ones of a quarter car), coefficients ≥ 0, scaled to
/// cover every point; `lqr` are `(NX·NU, instructions)`.
fn fit(points: &[(Work, f64, f64)], lqr: &[(f64, f64)]) -> CostModel {
    let row = |w: &Work, k: f64| [1.0, w.setup, w.iteration * k];
    let mut active = [true; 3];
    let mut c = [0.0; 3];
    for _ in 0..3 {
        let cols: Vec<usize> = (0..3).filter(|&j| active[j]).collect();
        let x = nalgebra::DMatrix::from_fn(points.len(), cols.len(), |i, j| {
            row(&points[i].0, points[i].1)[cols[j]] / points[i].2
        });
        let y = nalgebra::DVector::from_element(points.len(), 1.0);
        let sol = x
            .svd(true, true)
            .solve(&y, 1e-12)
            .unwrap_or_else(|_| nalgebra::DVector::zeros(cols.len()));
        c = [0.0; 3];
        for (j, &col) in cols.iter().enumerate() {
            c[col] = sol[j];
        }
        match (0..3).find(|&j| c[j] < 0.0) {
            Some(j) => active[j] = false,
            None => break,
        }
    }
    let c = c.map(|v| v.max(0.0));
    let model = |w: &Work, k: f64| {
        let r = row(w, k);
        r[0] * c[0] + r[1] * c[1] + r[2] * c[2]
    };
    let scale = points
        .iter()
        .map(|(w, k, y)| y / model(w, *k))
        .fold(1.0f64, f64::max);
    let (lqr_fixed, lqr_per_state) = fit_line(lqr, "LQRs");
    let fitted = CostModel {
        fixed: c[0] * scale,
        setup_per_op: c[1] * scale,
        iteration_per_op: c[2] * scale,
        lqr_fixed,
        lqr_per_state,
        estimator_fixed: 0.0,
        estimator_per_op: 0.0,
    };
    let ratios: Vec<f64> = points
        .iter()
        .map(|(w, k, y)| fitted.step(w, *k) / y)
        .collect();
    println!(
        "  least squares scaled by {scale:.4}; model / measured from {:.3} to {:.3}",
        ratios.iter().copied().fold(f64::INFINITY, f64::min),
        ratios.iter().copied().fold(0.0, f64::max)
    );
    fitted
}

/// `(fixed, per_op)` from `(work, largest instructions)` of every LQR (work: its gain's
/// entries) or estimator (its multiply–adds): least squares on `fixed + per_op · work` (both
/// ≥ 0) when the works differ, else `per_op` alone; scaled to cover every point.
fn fit_line(points: &[(f64, f64)], what: &str) -> (f64, f64) {
    if points.is_empty() {
        return (0.0, 0.0);
    }
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let (mut fixed, mut per_op) = if sxx > 0.0 {
        let slope = sxy / sxx;
        (my - slope * mx, slope)
    } else {
        (0.0, my / mx.max(f64::MIN_POSITIVE))
    };
    if fixed < 0.0 || per_op < 0.0 {
        // one of them at its bound: per_op alone through the origin
        let sxy0: f64 = points.iter().map(|(x, y)| x * y).sum();
        let sxx0: f64 = points.iter().map(|(x, _)| x * x).sum();
        (fixed, per_op) = (0.0, (sxy0 / sxx0.max(f64::MIN_POSITIVE)).max(0.0));
    }
    let scale = points
        .iter()
        .map(|(x, y)| y / (fixed + per_op * x))
        .fold(1.0f64, f64::max);
    let ratios: Vec<f64> = points
        .iter()
        .map(|(x, y)| scale * (fixed + per_op * x) / y)
        .collect();
    println!(
        "  {what}: {} measured, scaled by {scale:.4}; model / measured from {:.3} to {:.3}",
        points.len(),
        ratios.iter().copied().fold(f64::INFINITY, f64::min),
        ratios.iter().copied().fold(0.0, f64::max)
    );
    (fixed * scale, per_op * scale)
}

//! The T–S fuzzy weight scheduler (§3.2, §6, Tables 2–5) compiled to tables.

use crate::discretize::Discrete;
use crate::error::SynthError;
use crate::ir;
use crate::linalg::{from_rows, to_ir};
use spec::{Fuzzy, FuzzyInput, Weight};

/// Index of `w` in the basis order `q1 … qN, qu…, qdu…` of a cost with `n_outputs` outputs
/// and `m` inputs.
pub fn weight_index(w: Weight, n_outputs: usize, m: usize) -> Result<usize, SynthError> {
    let (index, count, what) = match w {
        Weight::Q(k) => (k, n_outputs, "output"),
        Weight::Qu(i) | Weight::Qdu(i) => (i, m, "input"),
    };
    if index < count {
        Ok(w.index(n_outputs, m))
    } else {
        Err(SynthError::Dimension {
            what: "fuzzy table weight".into(),
            expected: format!("an {what} index < {count}"),
            found: index.to_string(),
        })
    }
}

/// Compiles the spec's fuzzy layer against the model's output rows; the weights are named
/// after the plant's `inputs`.
pub fn compile(
    fuzzy: &Fuzzy,
    model: &Discrete,
    outputs: &[String],
    inputs: &[String],
    n_cost: usize,
) -> Result<ir::FuzzyIr, SynthError> {
    let rows = input(&fuzzy.rows, model, outputs)?;
    let columns = input(&fuzzy.columns, model, outputs)?;
    let tables = fuzzy
        .tables
        .iter()
        .map(|t| {
            let name = t.weight.name(inputs);
            let values = from_rows(
                &format!("fuzzy table {name}"),
                &t.values,
                columns.peaks.len(),
            )?;
            if values.nrows() != rows.peaks.len() {
                return Err(SynthError::Dimension {
                    what: format!("fuzzy table {name}"),
                    expected: format!("{} rows", rows.peaks.len()),
                    found: values.nrows().to_string(),
                });
            }
            if !t.gain.is_finite() {
                return Err(SynthError::NotFinite {
                    what: format!("fuzzy gain of {name}"),
                });
            }
            let doc = format!(
                "Rule consequents for `{name}` (rows: {}, columns: {}), §3.2 Tables 2–5.",
                rows.signal, columns.signal
            );
            Ok(ir::FuzzyTableIr {
                weight: weight_index(t.weight, n_cost, model.m())?,
                gain: t.gain,
                values: to_ir(&format!("FUZZY_{}", name.to_uppercase()), &doc, &values),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ir::FuzzyIr {
        rows,
        columns,
        tables,
    })
}

fn input(
    i: &FuzzyInput,
    model: &Discrete,
    outputs: &[String],
) -> Result<ir::FuzzyInputIr, SynthError> {
    if i.output >= model.p() || i.output >= outputs.len() {
        return Err(SynthError::Dimension {
            what: "fuzzy input output index".into(),
            expected: format!("< {}", model.p()),
            found: i.output.to_string(),
        });
    }
    if !(i.min.is_finite() && i.max.is_finite() && i.max > i.min && i.sets >= 2) {
        return Err(SynthError::NotFinite {
            what: format!("fuzzy domain [{}, {}] with {} sets", i.min, i.max, i.sets),
        });
    }
    let step = (i.max - i.min) / (i.sets - 1) as f64;
    let mut peaks: Vec<f64> = (0..i.sets).map(|a| i.min + a as f64 * step).collect();
    peaks[i.sets - 1] = i.max;
    Ok(ir::FuzzyInputIr {
        signal: outputs[i.output].clone(),
        c: model.c.row(i.output).iter().copied().collect(),
        d: model.d.row(i.output).iter().copied().collect(),
        peaks,
        width: step,
    })
}

/// Memberships of `e` (clamped to the domain) in the triangular sets:
/// `μ_a = max(0, 1 − |e − p_a|/Δ)`.
pub fn memberships(peaks: &[f64], e: f64) -> Vec<f64> {
    let (Some(&lo), Some(&hi)) = (peaks.first(), peaks.last()) else {
        return Vec::new();
    };
    if peaks.len() == 1 {
        return vec![1.0];
    }
    let e = if e.is_nan() { lo } else { e.clamp(lo, hi) };
    let delta = (hi - lo) / (peaks.len() - 1) as f64;
    peaks
        .iter()
        .map(|p| (1.0 - (e - p).abs() / delta).max(0.0))
        .collect()
}

/// The weights the scheduler picks for state `x` and previous inputs `u_prev`
/// (§6); weights without a table keep their `nominal` value.
pub fn schedule(f: &ir::FuzzyIr, nominal: &[f64], x: &[f64], u_prev: &[f64]) -> Vec<f64> {
    let signal = |i: &ir::FuzzyInputIr| {
        let mut e = i.c.iter().zip(x).map(|(c, x)| c * x).sum::<f64>();
        for (d, u) in i.d.iter().zip(u_prev) {
            e += d * u;
        }
        e
    };
    let mr = memberships(&f.rows.peaks, signal(&f.rows));
    let mc = memberships(&f.columns.peaks, signal(&f.columns));
    let mut w = nominal.to_vec();
    for t in &f.tables {
        let (mut num, mut den) = (0.0, 0.0);
        for (r, a) in mr.iter().enumerate() {
            for (c, b) in mc.iter().enumerate().take(t.values.cols) {
                let Some(&p) = t.values.data.get(r * t.values.cols + c) else {
                    continue;
                };
                num += a * b * p;
                den += a * b;
            }
        }
        if den > 0.0
            && let Some(slot) = w.get_mut(t.weight)
        {
            *slot = t.gain * num / den;
        }
    }
    w
}

/// The box each weight can take: `gain·[min table value, max table value]`
/// for scheduled weights, the nominal value otherwise.
pub fn weight_box(f: &ir::FuzzyIr, nominal: &[f64]) -> Vec<(f64, f64)> {
    let mut b: Vec<(f64, f64)> = nominal.iter().map(|&w| (w, w)).collect();
    for t in &f.tables {
        let lo = t.values.data.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = t
            .values
            .data
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let (a, c) = (t.gain * lo, t.gain * hi);
        if let Some(slot) = b.get_mut(t.weight) {
            *slot = (a.min(c), a.max(c));
        }
    }
    b
}

//! `INPUT_LIMIT`: how large an input a generated controller's step takes without checking its
//! QP data for NaN and infinities — proved when the module is generated, from the tables it
//! emits, and read by the tests that hold the emitted modules to it.
//!
//! A step computes `f` and `b` from its input `v = (x, u(k−1), W, r)` as sums of products of
//! constants, input entries and (T–S fuzzy MPC) weights. With every `|v_i| ≤ L`, each entry
//! is at most `constant + gain·L` in magnitude, exactly: `constant` its constant term and
//! `gain` the sum of the magnitudes of its coefficients along the computation the module
//! runs — the rows of the gradient maps; the rows of `RESPONSE_X`, `RESPONSE_W` for the free
//! response by tables; for the free response by its recursion, the recursion run on the
//! magnitudes (`e_0 = 1`, `e_{j+1} = |Ã| e_j + |F̃|`, gain `|C_c| e_{j+1}`), which bounds
//! every intermediate state as well. Each floating-point operation adds at most a factor
//! `1 + ε` (ε the unit roundoff) to such a bound, and no entry takes more than
//! [`operations`] of them, so the computed entry is at most `(1 + ε)ⁿ (constant + gain·L)`.
//!
//! [`limit`] picks the largest `L` (at most the type's largest finite value) with
//! `constant + gain·L ≤ MAX / HEADROOM` for every entry. When `n·ε ≤ 1`, `(1 + ε)ⁿ < 3`,
//! far below [`HEADROOM`], so every entry of `f` and `b` is finite and the step skips their
//! check (`qp::data_finite`). A larger input — or a non-finite one — takes the checked path;
//! both paths give the same answer, bit for bit, wherever `f` and `b` are finite.
//!
//! A T–S fuzzy controller's `step` uses the weights of its `schedule`: each scheduled weight
//! is a table's gain times a weighted mean of its entries, so at most `|gain|·max|P|` in
//! magnitude (up to rounding, covered by the headroom), and every other weight is nominal
//! ([`weight_bounds`]). `step_with_weights` takes any weights, and always checks.

use serde::Serialize;

use crate::free_response::{FreeResponse, Sizes};
use crate::ir::{DiscreteModel, FixedCost, Matrix, MpcIr, Precision, Weighting};

/// How far below the largest finite value the bound of every entry must stay: room for the
/// rounding of the sums that form it (a factor below 3), for the partial sums of a step
/// started from the nominal weights (a factor 3, [`scheduled_gradient`]) and for the
/// constants' rounding to `f32`, many times over.
pub const HEADROOM: f64 = 1024.0;

/// One computed entry: at most `constant + gain·L` in magnitude for every input within `L`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Affine {
    /// Magnitude of the constant term.
    pub constant: f64,
    /// Sum of the magnitudes of the coefficients of the input entries.
    pub gain: f64,
}

/// The largest `L ≤ max` with `constant + gain·L ≤ max / HEADROOM` for every entry: 0 when
/// an entry's constant alone exceeds that, or a bound is not a number (then every step
/// checks), `max` when no entry depends on the input.
pub fn limit(entries: impl IntoIterator<Item = Affine>, max: f64) -> f64 {
    let room = max / HEADROOM;
    let mut l = max;
    for e in entries {
        if !(e.constant.is_finite() && e.gain >= 0.0) || e.constant > room {
            return 0.0;
        }
        if e.gain > 0.0 {
            // `room − constant ≥ 0` is exact enough: rounding here is inside the headroom.
            l = l.min((room - e.constant) / e.gain);
        }
    }
    if l.is_nan() { 0.0 } else { l.max(0.0) }
}

/// `INPUT_LIMIT` with what proves it: the bound of every entry of `b` and `f` and the
/// constants of the argument. Plain data, so that `synth ir` shows it and [`Proof::holds`]
/// can check it again.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Proof {
    /// `INPUT_LIMIT`: the largest `L` for which every entry stays within `max / headroom`
    /// (0: every step checks).
    pub value: f64,
    /// The largest finite value of the emitted float type.
    pub max: f64,
    /// Its unit roundoff ε.
    pub unit_roundoff: f64,
    /// [`HEADROOM`].
    pub headroom: f64,
    /// [`operations`]: at most this many roundings behind one entry (the proof needs
    /// `operations·ε ≤ 1`, else the limit is 0).
    pub operations: u64,
    /// The largest magnitude of each weight `step` can use ([`weight_bounds`]; a fixed-weight
    /// controller's are its nominal weights, folded into its gradient maps).
    pub weight_bounds: Vec<f64>,
    /// The bound of each entry of `b` ([`bounds`]).
    pub b: Vec<Affine>,
    /// The bound of each entry of `f` ([`fixed_gradient`] or [`scheduled_gradient`]).
    pub f: Vec<Affine>,
}

impl Proof {
    /// The proof for controller `m` emitted in `precision`: [`limit`] over the entries of
    /// its `b` and `f`; 0 when an entry may take more than `1/ε` operations.
    pub fn of(m: &MpcIr, model: &DiscreteModel, precision: Precision) -> Proof {
        let (max, unit_roundoff) = match precision {
            Precision::F64 => (f64::MAX, f64::EPSILON / 2.0),
            Precision::F32 => (f64::from(f32::MAX), f64::from(f32::EPSILON) / 2.0),
        };
        let weight_bounds = weight_bounds(m);
        let f = match &m.weighting {
            Weighting::Fixed(cost) => fixed_gradient(m, cost),
            Weighting::Scheduled { .. } => scheduled_gradient(m, &weight_bounds),
        };
        let b = bounds(m, model);
        let ops = operations(m);
        let value = if ops as f64 * unit_roundoff > 1.0 {
            0.0
        } else {
            limit(b.iter().chain(&f).copied(), max)
        };
        Proof {
            value,
            max,
            unit_roundoff,
            headroom: HEADROOM,
            operations: ops,
            weight_bounds,
            b,
            f,
        }
    }

    /// Whether the proof holds as stated: `value` within `[0, max]`, and unless it is 0,
    /// `operations·ε ≤ 1` and every entry's `constant + gain·value` within `max / headroom`
    /// (to the rounding of that sum). The error names the first entry that fails.
    pub fn holds(&self) -> Result<(), String> {
        let l = self.value;
        if !(0.0..=self.max).contains(&l) {
            return Err(format!(
                "INPUT_LIMIT = {l:e} is outside [0, {:e}]",
                self.max
            ));
        }
        if l == 0.0 {
            return Ok(());
        }
        if self.operations as f64 * self.unit_roundoff > 1.0 {
            return Err(format!(
                "INPUT_LIMIT = {l:e} but {} operations per entry exceed 1/ε",
                self.operations
            ));
        }
        let room = self.max / self.headroom;
        let entries = self
            .b
            .iter()
            .map(|e| ("b", e))
            .chain(self.f.iter().map(|e| ("f", e)));
        for (i, (vector, e)) in entries.enumerate() {
            let bound = e.constant + e.gain * l;
            let within = bound <= room * (1.0 + 4.0 * f64::EPSILON);
            if !within {
                let i = if vector == "b" { i } else { i - self.b.len() };
                return Err(format!(
                    "INPUT_LIMIT = {l:e} does not hold: {vector}[{i}] reaches {bound:e} > {room:e}"
                ));
            }
        }
        Ok(())
    }
}

/// The `INPUT_LIMIT` of controller `m` emitted in `precision` ([`Proof::of`]).
pub fn input_limit(m: &MpcIr, model: &DiscreteModel, precision: Precision) -> f64 {
    Proof::of(m, model, precision).value
}

/// An upper bound on the floating-point operations behind one entry of `f` or `b`: the
/// recursion's `NP` steps of `NX + 1` multiply-adds per state entry and the output's `NX`
/// (tables and gradient rows take fewer), for each weight and the constant.
pub fn operations(m: &MpcIr) -> u64 {
    let (nx, np, nw) = (m.nx as u64, m.np as u64, m.weight_names.len() as u64);
    // the preview's disturbances per step (1 when it has one, or none): each adds a
    // multiply-add per state entry and step
    let nd = m
        .fw_basis
        .first()
        .map_or(1, |fw| (fw.cols as u64 / (np.max(1))).max(1));
    // the nominal start's sum counts as one weight more (its tables summed offline, rounded);
    // a reference adds a multiply-add per number of it to each weight's gradient entry
    let start = u64::from(crate::nominal::starts_from_nominal(m));
    let nr = m.reference.as_ref().map_or(0, |r| r.samples(m.np) as u64);
    2 * (np + 2) * (nx + 1 + nd) * (nw + 1 + start) + 2 * nr * (nw + 1)
}

/// Bounds of the entries of `b = B_CONST + BX·x (+ BW·W) (+ BU·u(k−1))` as the module
/// computes it: along the free response by tables or by its recursion, whichever it emits
/// ([`FreeResponse::of`]); the rate rows' `BU·u(k−1)` by the magnitudes of `BU`'s row.
pub fn bounds(m: &MpcIr, model: &DiscreteModel) -> Vec<Affine> {
    let c = &m.constraints;
    let (nx, np) = (m.nx, m.np);
    let mut entries: Vec<Affine> = (0..m.n_con)
        .map(|i| Affine {
            constant: c.b_const.data.get(i).map_or(f64::NAN, |v| v.abs()),
            gain: if m.rate_max.is_some() {
                abs_row_sum(&c.bu, i)
            } else {
                0.0
            },
        })
        .collect();
    let sizes = Sizes::of(m, model);
    let form = FreeResponse::of(sizes);
    let nd = sizes.nd as usize;
    for (k, &first) in c.bound_first_rows.iter().enumerate() {
        // the feedthrough `BOUND_E[c]·w_{j+1}` at the steps `j + 1 < NP`
        let direct = if sizes.feedthrough {
            abs_row_sum(&c.bounded_feedthrough, k)
        } else {
            0.0
        };
        // `e` in units of L: the magnitudes of the recursion's state.
        let mut e = vec![1.0; nx];
        for j in 0..np {
            let upper = first + 2 * j;
            let gain = match form {
                FreeResponse::Table => {
                    // RESPONSE_X[c·NP + j] = −BX[upper];
                    // RESPONSE_W[c][m·ND + q] = −BW[first + 2m][q]
                    let by_x = abs_row_sum(&c.bx, upper);
                    let by_w: f64 = if m.preview {
                        (0..=j)
                            .flat_map(|i| (0..nd).map(move |q| (i, q)))
                            .map(|(i, q)| entry(&c.bw, first + 2 * i, q).abs())
                            .sum()
                    } else {
                        0.0
                    };
                    by_x + by_w
                }
                FreeResponse::Recursion => {
                    e = (0..nx)
                        .map(|r| {
                            let by_a: f64 =
                                (0..nx).map(|q| entry(&model.a, r, q).abs() * e[q]).sum();
                            let by_f = if m.preview {
                                abs_row_sum(&model.f, r)
                            } else {
                                0.0
                            };
                            by_a + by_f
                        })
                        .collect();
                    (0..nx)
                        .map(|q| entry(&c.bounded_outputs, k, q).abs() * e[q])
                        .sum()
                }
            };
            let gain = if j + 1 < np { gain + direct } else { gain };
            for row in [upper, upper + 1] {
                if let Some(entry) = entries.get_mut(row) {
                    entry.gain += gain;
                }
            }
        }
    }
    entries
}

/// Bounds of the entries of a fixed-weight controller's `f = F_CONST + FX·x + FU·u(k−1)
/// (+ FW·W) (+ FR·r)`, the reference `r` an input like the others.
pub fn fixed_gradient(m: &MpcIr, cost: &FixedCost) -> Vec<Affine> {
    (0..m.n_var)
        .map(|i| Affine {
            constant: entry(&m.f_const, i, 0).abs(),
            gain: gradient_gain(m, &cost.fx, &cost.fu, &cost.fw, i)
                + reference_gain(m, cost.fr.as_ref(), i),
        })
        .collect()
}

/// `Σ|fr[i]|` of a reference's gradient map (0 without a reference; NaN for a referenced
/// controller whose map is missing).
fn reference_gain(m: &MpcIr, fr: Option<&Matrix>, i: usize) -> f64 {
    match (&m.reference, fr) {
        (None, _) => 0.0,
        (Some(_), Some(fr)) => abs_row_sum(fr, i),
        (Some(_), None) => f64::NAN,
    }
}

/// Bounds of the entries of a scheduled controller's `f = F_CONST + Σ q_k (FX_k·x +
/// FU_k·u(k−1) (+ FW_k·W) (+ FR_k·r))` for weights `|q_k| ≤ weights[k]`: `gain = Σ_k weights[k]·|G_k|`
/// (`|G_k|` the row's coefficient magnitudes).
///
/// A module started from the nominal weights `q̄` ([`crate::nominal`]) sums the same value as
/// `G̅·v + Σ (q_k − q̄_k) G_k·v` with `G̅ = Σ q̄_k G_k`: its partial sums are at most
/// `(|G̅| + Σ |q_k − q̄_k| |G_k|)·L ≤ (Σ |q̄_k||G_k| + Σ (|q_k| + |q̄_k|)|G_k|)·L ≤ 3·gain·L`
/// (`|q̄_k| ≤ weights[k]`), three times this bound, which the headroom covers (with the
/// rounding's factor below 3, at most 9 times `max / HEADROOM`): the limit is the same.
pub fn scheduled_gradient(m: &MpcIr, weights: &[f64]) -> Vec<Affine> {
    (0..m.n_var)
        .map(|i| Affine {
            constant: entry(&m.f_const, i, 0).abs(),
            gain: (0..m.weight_names.len())
                .map(|k| {
                    let q = weights.get(k).copied().unwrap_or(f64::NAN);
                    let fr = m.reference.as_ref().and_then(|r| r.fr_basis.get(k));
                    match (m.fx_basis.get(k), m.fu_basis.get(k), m.fw_basis.get(k)) {
                        (Some(fx), Some(fu), Some(fw)) => {
                            q * (gradient_gain(m, fx, fu, fw, i) + reference_gain(m, fr, i))
                        }
                        _ => f64::NAN,
                    }
                })
                .sum(),
        })
        .collect()
}

/// `Σ|fx[i]| + Σ|fu[i]| (+ Σ|fw[i]|)`.
fn gradient_gain(m: &MpcIr, fx: &Matrix, fu: &Matrix, fw: &Matrix, i: usize) -> f64 {
    let by_w = if m.preview { abs_row_sum(fw, i) } else { 0.0 };
    abs_row_sum(fx, i) + abs_row_sum(fu, i) + by_w
}

/// Entry `(i, j)`, NaN outside the matrix (a malformed IR gives the limit 0, never a panic).
fn entry(x: &Matrix, i: usize, j: usize) -> f64 {
    if i < x.rows && j < x.cols {
        x.data.get(i * x.cols + j).copied().unwrap_or(f64::NAN)
    } else {
        f64::NAN
    }
}

/// `Σ_j |x[i][j]|`, NaN outside the matrix.
fn abs_row_sum(x: &Matrix, i: usize) -> f64 {
    (0..x.cols).map(|j| entry(x, i, j).abs()).sum()
}

/// The largest magnitude of each weight `step` can use: the nominal weight, or for a weight
/// the fuzzy layer schedules, the larger of that and `|gain|·max|P|` of its table.
pub fn weight_bounds(m: &MpcIr) -> Vec<f64> {
    let mut q: Vec<f64> = m.nominal_weights.iter().map(|w| w.abs()).collect();
    if let Some(fz) = m.fuzzy() {
        for t in &fz.tables {
            let largest = t.values.data.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            if let Some(qk) = q.get_mut(t.weight) {
                *qk = qk.max(t.gain.abs() * largest);
            }
        }
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    fn affine(constant: f64, gain: f64) -> Affine {
        Affine { constant, gain }
    }

    #[test]
    fn the_limit_is_the_tightest_entry() {
        let max = 1024.0 * 100.0;
        // room 100: (100 − 10)/3 = 30, (100 − 0)/2 = 50
        assert_eq!(limit([affine(10.0, 3.0), affine(0.0, 2.0)], max), 30.0);
        // no input dependence: every finite input qualifies
        assert_eq!(limit([affine(10.0, 0.0)], max), max);
        assert_eq!(limit([], max), max);
        // a constant past the room, or a bound that is not a number: always checked
        assert_eq!(limit([affine(101.0, 1.0)], max), 0.0);
        assert_eq!(limit([affine(f64::NAN, 1.0)], max), 0.0);
        assert_eq!(limit([affine(1.0, f64::NAN)], max), 0.0);
        // an infinite gain (a recursion whose magnitudes overflow): only zero qualifies
        assert_eq!(limit([affine(1.0, f64::INFINITY)], max), 0.0);
        // never above the largest finite value
        assert_eq!(limit([affine(0.0, 1e-300)], f64::MAX), f64::MAX);
    }
}

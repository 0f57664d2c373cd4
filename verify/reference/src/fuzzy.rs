//! An independent evaluation of the T–S fuzzy weight scheduler (§6), straight
//! from the spec's tables, to cross-check the weights a generated controller reports.

use spec::{Fuzzy, FuzzyInput, Spec, Weight};

/// The scheduler of one spec: its two inputs, tables and the nominal weights.
#[derive(Debug, Clone)]
pub struct Scheduler {
    fuzzy: Fuzzy,
    /// Output rows of C and D for the row and column inputs.
    row_signal: (Vec<f64>, Vec<f64>),
    col_signal: (Vec<f64>, Vec<f64>),
    nominal: Vec<f64>,
    n_q: usize,
    /// Number of plant inputs.
    m: usize,
}

impl Scheduler {
    /// The scheduler of `spec`, `None` when it has no fuzzy layer or a signal index is out
    /// of range.
    pub fn new(spec: &Spec) -> Option<Self> {
        let fuzzy = spec.fuzzy.clone()?;
        let signal = |input: &FuzzyInput| {
            let c = spec.plant.c.get(input.output)?.clone();
            let d = spec.plant.d.get(input.output)?.clone();
            Some((c, d))
        };
        Some(Scheduler {
            row_signal: signal(&fuzzy.rows)?,
            col_signal: signal(&fuzzy.columns)?,
            fuzzy,
            nominal: spec.mpc.cost.weight_vector(),
            n_q: spec.mpc.cost.q.len(),
            m: spec.plant.inputs.len(),
        })
    }

    /// The weights `[q1 … qN, qu…, qdu…]` for measured state `x` and previous inputs
    /// `u_prev`: each table gives `gain · Σ μ_r μ_c P_rc / Σ μ_r μ_c`; untabled weights stay
    /// nominal.
    pub fn weights(&self, x: &[f64], u_prev: &[f64]) -> Vec<f64> {
        let measure = |(c, d): &(Vec<f64>, Vec<f64>)| {
            let by_x = c.iter().zip(x).map(|(ci, xi)| ci * xi).sum::<f64>();
            by_x + d.iter().zip(u_prev).map(|(di, ui)| di * ui).sum::<f64>()
        };
        let mu_r = memberships(&self.fuzzy.rows, measure(&self.row_signal));
        let mu_c = memberships(&self.fuzzy.columns, measure(&self.col_signal));
        let mut w = self.nominal.clone();
        for table in &self.fuzzy.tables {
            let (mut num, mut den) = (0.0, 0.0);
            for (r, mr) in mu_r.iter().enumerate() {
                for (c, mc) in mu_c.iter().enumerate() {
                    let p = table
                        .values
                        .get(r)
                        .and_then(|row| row.get(c))
                        .copied()
                        .unwrap_or(0.0);
                    num += mr * mc * p;
                    den += mr * mc;
                }
            }
            let index = match table.weight {
                Weight::Q(k) => k,
                Weight::Qu(r) => self.n_q + r,
                Weight::Qdu(r) => self.n_q + self.m + r,
            };
            if let Some(slot) = w.get_mut(index) {
                *slot = if den > 0.0 {
                    table.gain * num / den
                } else {
                    f64::NAN
                };
            }
        }
        w
    }
}

/// Triangular memberships of `e` (clamped to the domain) in `sets` sets whose peaks
/// are evenly spaced over `[min, max]`, ends included: `max(0, 1 − |e − p_a|/Δ)`.
pub fn memberships(input: &FuzzyInput, e: f64) -> Vec<f64> {
    let n = input.sets.max(2);
    let spacing = (input.max - input.min) / (n - 1) as f64;
    let e = if e.is_nan() {
        e
    } else {
        e.clamp(input.min, input.max)
    };
    (0..n)
        .map(|a| {
            let peak = input.min + a as f64 * spacing;
            (1.0 - (e - peak).abs() / spacing).max(0.0)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use spec::Membership;

    fn input(min: f64, max: f64) -> FuzzyInput {
        FuzzyInput {
            output: 0,
            min,
            max,
            sets: 5,
            membership: Membership::Triangular,
        }
    }

    /// At a pair of peaks exactly one rule fires: the weight is gain · P_rc of
    /// Tables 2–5. Halfway between two column peaks it is the mean of the two
    /// entries (bilinear interpolation of the table), and beyond the domain the
    /// edge value holds.
    #[test]
    fn weights_reproduce_the_paper_tables() {
        let spec = crate::fixture::paper_vehicle();
        let s = Scheduler::new(&spec).unwrap();
        let (mb, ks) = (crate::fixture::PAPER_CAR.mb, crate::fixture::PAPER_CAR.ks);
        let gains = [50.0, 50.0, 60.0, 1.5];
        let slots = [0, 1, 2, 4];
        // susp_defl = x₂ (no feedthrough); body_acc = C₀ x + u/mb = −(ks/mb)·x₂ + u/mb,
        // so u(k−1) = mb·acc + ks·x₂ puts the body acceleration at acc.
        let state = |defl: f64| vec![0.0, 0.0, defl, 0.0];
        let force = |acc: f64, defl: f64| mb * acc + ks * defl;
        for r in 0..5 {
            for c in 0..5 {
                let defl = -0.085 + r as f64 * 0.0425;
                let acc = -1.2 + c as f64 * 0.6;
                let w = s.weights(&state(defl), &[force(acc, defl)]);
                for t in 0..4 {
                    let exact = gains[t] * crate::fixture::PAPER_TABLES[t][r][c];
                    assert!(
                        (w[slots[t]] - exact).abs() < 1e-12,
                        "table {t} ({r},{c}): {} vs {exact}",
                        w[slots[t]]
                    );
                }
                assert_eq!(w[3], 0.01, "qu is not scheduled");
            }
        }
        let w = s.weights(&state(0.0), &[force(-0.9, 0.0)]); // between VL and L columns, row M
        let mean = 0.5 * 50.0 * (0.98 + 0.66);
        assert!((w[0] - mean).abs() < 1e-12);
        let far = s.weights(&state(0.5), &[force(10.0, 0.5)]); // clamped to (VH, VH)
        assert!((far[1] - 50.0 * 0.75).abs() < 1e-12);
    }

    #[test]
    fn memberships_partition_unity_and_clamp() {
        let i = input(-1.2, 1.2);
        for e in [-5.0, -1.2, -0.7, 0.0, 0.31, 1.2, 9.0] {
            let m = memberships(&i, e);
            assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-12, "e = {e}");
            assert!(m.iter().filter(|v| **v > 0.0).count() <= 2);
        }
        assert_eq!(memberships(&i, -5.0), vec![1.0, 0.0, 0.0, 0.0, 0.0]);
        // halfway between VL (−1.2) and L (−0.6): overlap at 0.5
        let m = memberships(&i, -0.9);
        assert!((m[0] - 0.5).abs() < 1e-12 && (m[1] - 0.5).abs() < 1e-12);
    }
}

//! DAQP (feature `daqp`), the dual active-set solver, on the recorded QPs, in
//! its best formulation and warm-started.
//!
//! `A z ≤ b` is rewritten the way DAQP works fastest: a row with a single
//! non-zero is a simple bound on its variable, and a row that is a negative
//! multiple of another becomes one two-sided row `lower ≤ aᵀz ≤ upper`
//! (rows without a partner get `lower = −∞`). One workspace lives for the
//! whole run, so DAQP starts each solve from the last working set. Before each
//! solve the new `f` and bounds are written into its arrays and the LDP is
//! formed again; when `H` differs from the last QP's (T–S fuzzy MPC), DAQP
//! refactors it and forms `M = A R⁻¹` anew (`DAQP_UPDATE_Rinv`).
//!
//! DAQP 0.11 is built by `verify/build.rs` from the `daqp` Python package's
//! source distribution; `verify/bench/daqp/shim.c` keeps its workspace struct on the
//! C side, so that the binding below is four functions.

use std::os::raw::{c_double, c_int, c_void};

use super::solvers::{Answer, DenseQp, Outcome, SequenceSolver, Tolerance};

/// DAQP's infinity (`DAQP_INF`).
const INFINITY: f64 = 1e30;
/// DAQP's default primal feasibility tolerance.
const PRIMAL_TOL: f64 = 1e-6;
/// `DAQP_EXIT_OPTIMAL`, `DAQP_EXIT_INFEASIBLE`.
const EXIT_OPTIMAL: c_int = 1;
const EXIT_INFEASIBLE: c_int = -1;

unsafe extern "C" {
    fn daqp_bench_new(
        n: c_int,
        m: c_int,
        ms: c_int,
        h: *mut c_double,
        f: *mut c_double,
        a: *mut c_double,
        bu: *mut c_double,
        bl: *mut c_double,
        sense: *mut c_int,
        primal_tol: c_double,
        flag: *mut c_int,
    ) -> *mut c_void;
    fn daqp_bench_update(b: *mut c_void, h_changed: c_int) -> c_int;
    fn daqp_bench_solve(b: *mut c_void, x: *mut c_double, iter: *mut c_int) -> c_int;
    fn daqp_bench_free(b: *mut c_void);
}

/// Where a DAQP bound comes from: row `row` of `A z ≤ b` divided by `scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Source {
    row: usize,
    scale: f64,
}

/// One DAQP constraint: `lower ≤ (z_j or aᵀz) ≤ upper`, each side from a row of `b`.
#[derive(Debug, Clone, Default, PartialEq)]
struct Bounds {
    upper: Vec<Source>,
    lower: Vec<Source>,
}

impl Bounds {
    fn values(&self, b: &[f64]) -> (f64, f64) {
        let up = self
            .upper
            .iter()
            .map(|s| b[s.row] / s.scale)
            .fold(INFINITY, f64::min);
        let lo = self
            .lower
            .iter()
            .map(|s| b[s.row] / s.scale)
            .fold(-INFINITY, f64::max);
        (up, lo)
    }
}

/// The constraints of `A z ≤ b` as simple bounds on the first `ms` variables
/// and two-sided general rows.
#[derive(Debug, Clone, PartialEq)]
struct Layout {
    /// Bounds of `z_0 … z_{ms−1}`.
    simple: Vec<Bounds>,
    /// General rows `aᵀz` (row-major) and their bounds.
    rows: Vec<(Vec<f64>, Bounds)>,
}

impl Layout {
    fn of(qp: &DenseQp) -> Layout {
        let n = qp.n;
        let row = |i: usize| &qp.a[i * n..(i + 1) * n];
        let mut simple = vec![Bounds::default(); n];
        let mut rows: Vec<(Vec<f64>, Bounds)> = Vec::new();
        for i in 0..qp.m {
            let r = row(i);
            let nonzero: Vec<usize> = (0..n).filter(|&j| r[j] != 0.0).collect();
            if let [j] = nonzero[..] {
                let s = Source {
                    row: i,
                    scale: r[j],
                };
                if r[j] > 0.0 {
                    simple[j].upper.push(s);
                } else {
                    simple[j].lower.push(s);
                }
                continue;
            }
            // a row parallel to one already kept: r = c · kept
            let size = r.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let parallel = rows.iter_mut().find_map(|(kept, bounds)| {
                let p = nonzero.first()?;
                let c = r[*p] / kept[*p];
                let same = r
                    .iter()
                    .zip(kept.iter())
                    .all(|(x, k)| (x - c * k).abs() <= 1e-14 * size);
                (same && c != 0.0).then_some((c, bounds))
            });
            match parallel {
                Some((c, bounds)) if c > 0.0 => bounds.upper.push(Source { row: i, scale: c }),
                Some((c, bounds)) => bounds.lower.push(Source { row: i, scale: c }),
                None => rows.push((
                    r.to_vec(),
                    Bounds {
                        upper: vec![Source { row: i, scale: 1.0 }],
                        lower: Vec::new(),
                    },
                )),
            }
        }
        let ms = simple
            .iter()
            .rposition(|b| !b.upper.is_empty() || !b.lower.is_empty())
            .map_or(0, |j| j + 1);
        simple.truncate(ms);
        Layout { simple, rows }
    }

    /// `(upper, lower)` of every DAQP constraint for right-hand side `b`.
    fn fill(&self, b: &[f64], upper: &mut [f64], lower: &mut [f64]) {
        let all = self.simple.iter().chain(self.rows.iter().map(|(_, b)| b));
        for (k, bounds) in all.enumerate() {
            (upper[k], lower[k]) = bounds.values(b);
        }
    }
}

/// One DAQP workspace for the whole run.
pub struct Daqp {
    qps: Vec<DenseQp>,
    /// `h_id[i] == h_id[j]`: QPs `i` and `j` have the same `H` (consecutive runs).
    h_id: Vec<usize>,
    loaded_h: usize,
    layout: Layout,
    h: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    upper: Vec<f64>,
    lower: Vec<f64>,
    sense: Vec<c_int>,
    x: Vec<f64>,
    work: *mut c_void,
}

impl Daqp {
    /// For the QPs of one recorded run; `None` when there are none, when `A`
    /// varies along the run, or when DAQP rejects the setup.
    pub fn new(qps: &[DenseQp]) -> Option<Self> {
        let first = qps.first()?;
        if qps.iter().any(|q| q.a != first.a) {
            return None;
        }
        let layout = Layout::of(first);
        let m = layout.simple.len() + layout.rows.len();
        let mut h_id = Vec::with_capacity(qps.len());
        for (i, q) in qps.iter().enumerate() {
            let same = i > 0 && q.h == qps[i - 1].h;
            h_id.push(if same { h_id[i - 1] } else { i });
        }
        let mut s = Daqp {
            h_id,
            loaded_h: 0,
            h: first.h.clone(),
            f: first.f.clone(),
            a: layout
                .rows
                .iter()
                .flat_map(|(r, _)| r.iter().copied())
                .collect(),
            // set up without bounds (always feasible); `solve` writes them
            upper: vec![INFINITY; m],
            lower: vec![-INFINITY; m],
            sense: vec![0; m],
            x: vec![0.0; first.n],
            layout,
            qps: qps.to_vec(),
            work: std::ptr::null_mut(),
        };
        let mut flag = 0;
        // SAFETY: every array has the length DAQP reads (n², n, (m−ms)·n, m, m)
        // and lives, unmoved, as long as the workspace (freed in `drop`).
        s.work = unsafe {
            daqp_bench_new(
                c_int::try_from(first.n).ok()?,
                c_int::try_from(m).ok()?,
                c_int::try_from(s.layout.simple.len()).ok()?,
                s.h.as_mut_ptr(),
                s.f.as_mut_ptr(),
                s.a.as_mut_ptr(),
                s.upper.as_mut_ptr(),
                s.lower.as_mut_ptr(),
                s.sense.as_mut_ptr(),
                PRIMAL_TOL,
                &mut flag,
            )
        };
        (!s.work.is_null()).then_some(s)
    }

    /// Number of simple bounds and of two-sided general rows.
    pub fn shape(&self) -> (usize, usize) {
        (self.layout.simple.len(), self.layout.rows.len())
    }
}

impl Drop for Daqp {
    fn drop(&mut self) {
        // SAFETY: `work` came from `daqp_bench_new` and is freed once.
        unsafe { daqp_bench_free(self.work) }
    }
}

impl SequenceSolver for Daqp {
    fn name(&self) -> String {
        "DAQP, bounds + two-sided rows, warm".into()
    }
    fn tolerance(&self) -> Tolerance {
        // An active-set solver ends on the vertex the generated one finds; its
        // primal tolerance 1e-6 bounds the violation (rows normalized by DAQP).
        Tolerance {
            z: 1e-6,
            violation: 1e-6,
        }
    }
    fn solve(&mut self, i: usize) -> Answer {
        let qp = &self.qps[i];
        let h_changed = self.h_id[i] != self.loaded_h;
        if h_changed {
            self.h.copy_from_slice(&qp.h);
            self.loaded_h = self.h_id[i];
        }
        self.f.copy_from_slice(&qp.f);
        self.layout.fill(&qp.b, &mut self.upper, &mut self.lower);
        let mut iterations: c_int = 0;
        // SAFETY: the workspace is live and its arrays were overwritten in
        // place (same lengths); `x` has n entries.
        let flag = unsafe {
            let update = daqp_bench_update(self.work, c_int::from(h_changed));
            if update < 0 {
                update
            } else {
                daqp_bench_solve(self.work, self.x.as_mut_ptr(), &mut iterations)
            }
        };
        let outcome = match flag {
            EXIT_OPTIMAL => Outcome::Solved(self.x.clone()),
            EXIT_INFEASIBLE => Outcome::Infeasible,
            other => Outcome::Failed(format!("DAQP exit flag {other}")),
        };
        Answer {
            outcome,
            iterations: u32::try_from(iterations).unwrap_or(0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn minimizer(a: Answer) -> Vec<f64> {
        match a.outcome {
            Outcome::Solved(z) => z,
            other => panic!("{other:?}"),
        }
    }

    /// Box QP `clamp(−f/h, ±1/s)` in closed form, with H changing between the
    /// solves (a refactorization) and then staying (an update of f and b only).
    #[test]
    fn box_qp_closed_form_with_and_without_new_h() {
        let qp = |h: [f64; 2], f: [f64; 2], s: f64| {
            DenseQp::from_arrays(
                &[[h[0], 0.0], [0.0, h[1]]],
                &f,
                &[[s, 0.0], [-s, 0.0], [0.0, s], [0.0, -s]],
                &[1.0; 4],
            )
        };
        let qps = [
            qp([2.0, 1.0], [-10.0, 0.3], 1.0),
            qp([4.0, 2.0], [1.0, -1.5], 1.0),
            qp([4.0, 2.0], [-1.0, 9.0], 1.0),
        ];
        let exact = [[1.0, -0.3], [-0.25, 0.75], [0.25, -1.0]];
        let mut d = Daqp::new(&qps).unwrap();
        assert_eq!(d.shape(), (2, 0));
        for (i, e) in exact.iter().enumerate() {
            let z = minimizer(d.solve(i));
            assert!(
                (z[0] - e[0]).abs() < 1e-12 && (z[1] - e[1]).abs() < 1e-12,
                "{i}: {z:?}"
            );
        }
    }

    /// A general row and its negative become one two-sided row:
    /// `min ½‖z‖² − 3(z₀+z₁)` with `−1 ≤ z₀ + z₁ ≤ 1` (scaled by 2 below) has
    /// the minimizer (½, ½); with `f = +3(1, 1)`, (−½, −½).
    #[test]
    fn paired_rows_are_two_sided() {
        let qp = |f: f64| {
            DenseQp::from_arrays(
                &[[1.0, 0.0], [0.0, 1.0]],
                &[f, f],
                &[[1.0, 1.0], [-2.0, -2.0]],
                &[1.0, 2.0],
            )
        };
        let qps = [qp(-3.0), qp(3.0)];
        let mut d = Daqp::new(&qps).unwrap();
        assert_eq!(d.shape(), (0, 1));
        for (i, e) in [0.5, -0.5].iter().enumerate() {
            let z = minimizer(d.solve(i));
            assert!(z.iter().all(|v| (v - e).abs() < 1e-12), "{i}: {z:?}");
        }
    }

    /// `z₀ + z₁ ≤ b₀` and `z₀ + z₁ ≥ −b₁`: infeasible for b = (−1, −1), then
    /// solvable again (the workspace recovers).
    #[test]
    fn reports_infeasibility_and_recovers() {
        let qp = |b: f64| {
            DenseQp::from_arrays(
                &[[1.0, 0.0], [0.0, 1.0]],
                &[0.0, 0.0],
                &[[1.0, 1.0], [-1.0, -1.0]],
                &[b, b],
            )
        };
        let qps = [qp(-1.0), qp(1.0)];
        let mut d = Daqp::new(&qps).unwrap();
        assert_eq!(d.solve(0).outcome, Outcome::Infeasible);
        assert_eq!(minimizer(d.solve(1)), vec![0.0, 0.0]);
    }
}

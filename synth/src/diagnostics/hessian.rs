//! Positive definiteness and conditioning of `H(q)` over every weight vector
//! the controller can use (§5).
//!
//! `H(q) = h_const + Σ q_k H_k` is affine in q, so its smallest eigenvalue
//! (a concave function of q) attains its minimum over the weight box at a
//! vertex, and its largest (convex) its maximum: checking the 2^k vertices of
//! the k scheduled weights is exact.

use super::{diagnostic, num};
use crate::error::SynthError;
use crate::ir::{Diagnostic, Severity};
use crate::linalg::symmetric_extremes;
use crate::qp::cost::CostBases;

/// `H` is refused when `λ_min ≤ REL_TOL · λ_max`.
pub const REL_TOL: f64 = 1e-9;
/// Condition numbers above this are worth a warning.
pub const COND_WARN: f64 = 1e8;
/// At most this many scheduled weights are enumerated (2^16 vertices).
const MAX_SCHEDULED: usize = 16;

/// The worst case over the box.
#[derive(Debug, Clone, PartialEq)]
pub struct HessianReport {
    /// Smallest eigenvalue over the box.
    pub min_eigenvalue: f64,
    /// Largest eigenvalue at the vertex of the smallest one.
    pub max_at_min: f64,
    /// The weight vector of the smallest eigenvalue.
    pub worst_weights: Vec<f64>,
    /// Largest eigenvalue over the box.
    pub max_eigenvalue: f64,
    /// `max λ_max / min λ_min`: a bound on the condition number over the box.
    pub condition: f64,
    /// Vertices checked.
    pub vertices: usize,
}

/// Evaluates H at every vertex of `bounds` (`(min, max)` per weight).
pub fn scan(cost: &CostBases, bounds: &[(f64, f64)]) -> Option<HessianReport> {
    let free: Vec<usize> = (0..bounds.len())
        .filter(|&k| bounds[k].0 != bounds[k].1)
        .collect();
    let free = &free[..free.len().min(MAX_SCHEDULED)];
    let mut report: Option<HessianReport> = None;
    let vertices = 1usize << free.len();
    for v in 0..vertices {
        let mut q: Vec<f64> = bounds.iter().map(|b| b.0).collect();
        for (bit, &k) in free.iter().enumerate() {
            if v >> bit & 1 == 1 {
                q[k] = bounds[k].1;
            }
        }
        let (lo, hi) = symmetric_extremes(&cost.hessian(&q))?;
        let r = report.get_or_insert_with(|| HessianReport {
            min_eigenvalue: lo,
            max_at_min: hi,
            worst_weights: q.clone(),
            max_eigenvalue: hi,
            condition: 0.0,
            vertices,
        });
        if lo < r.min_eigenvalue {
            r.min_eigenvalue = lo;
            r.max_at_min = hi;
            r.worst_weights = q;
        }
        r.max_eigenvalue = r.max_eigenvalue.max(hi);
    }
    let mut r = report?;
    r.condition = if r.min_eigenvalue > 0.0 {
        r.max_eigenvalue / r.min_eigenvalue
    } else {
        f64::INFINITY
    };
    Some(r)
}

/// Refuses a Hessian that can lose definiteness; otherwise reports its worst
/// smallest eigenvalue and condition number over the box.
pub fn check(
    controller: &str,
    names: &[String],
    cost: &CostBases,
    bounds: &[(f64, f64)],
) -> Result<Vec<Diagnostic>, SynthError> {
    let weights = |q: &[f64]| {
        names
            .iter()
            .zip(q)
            .map(|(n, v)| format!("{n} = {}", num(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Some(r) = scan(cost, bounds) else {
        return Err(SynthError::NotFinite {
            what: format!("controller `{controller}` QP Hessian"),
        });
    };
    // Written so that NaN counts as not definite.
    let definite = r.min_eigenvalue > REL_TOL * r.max_at_min;
    if !definite {
        return Err(SynthError::IndefiniteHessian {
            controller: controller.to_string(),
            min_eigenvalue: r.min_eigenvalue,
            max_eigenvalue: r.max_at_min,
            weights: weights(&r.worst_weights),
            hint: "raise qu or qdu, use scheme = \"window\", raise the fractional orders, or keep the \
                   scheduled weights (gain × table) non-negative"
                .into(),
        });
    }
    let mut out = vec![diagnostic(
        Severity::Info,
        "hessian-definite",
        format!(
            "{controller}: H(q) positive definite over {} weight vertices; min eigenvalue {:.4e} at [{}], \
             max eigenvalue {:.4e}, condition number ≤ {:.3e}",
            r.vertices,
            r.min_eigenvalue,
            weights(&r.worst_weights),
            r.max_eigenvalue,
            r.condition
        ),
        None,
    )];
    if r.condition > COND_WARN {
        out.push(crate::diagnostics::at("mpc.cost", diagnostic(
            Severity::Warning,
            "hessian-ill-conditioned",
            format!("{controller}: condition number of H(q) up to {:.3e} (> {COND_WARN:.0e})", r.condition),
            Some("rescale the outputs (`output_scale`), the input (`input_scale`) or the slack penalties".into()),
        )));
    }
    let scheduled = bounds.iter().filter(|b| b.0 != b.1).count();
    if scheduled > MAX_SCHEDULED {
        out.push(diagnostic(
            Severity::Warning,
            "hessian-check-partial",
            format!("{controller}: {scheduled} scheduled weights; only the first {MAX_SCHEDULED} were enumerated"),
            None,
        ));
    }
    Ok(out)
}

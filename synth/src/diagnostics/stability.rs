//! Eigenvalues of the continuous plant and the discrete prediction model (§2).

use super::diagnostic;
use crate::discretize::{Continuous, Discrete};
use crate::ir::{Diagnostic, Severity};
use crate::linalg::eigenvalues;
use nalgebra::Complex;
use spec::Discretization;

/// Continuous eigenvalues (real parts), ρ(Ã), and the Euler-instability
/// warning (paper model at T = 0.01 s: ρ ≈ 1.0046 although A is stable).
pub fn stability(cont: &Continuous, disc: &Discrete) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let (Some(ev_c), Some(ev_d)) = (eigenvalues(&cont.a), eigenvalues(&disc.a)) else {
        out.push(diagnostic(
            Severity::Warning,
            "eigenvalues-failed",
            "could not compute the eigenvalues of A or Ã".into(),
            None,
        ));
        return out;
    };
    let max_re = ev_c.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    let rho = ev_d.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let stable_c = max_re < 0.0;
    out.push(diagnostic(
        if stable_c {
            Severity::Info
        } else {
            Severity::Warning
        },
        "continuous-eigenvalues",
        format!(
            "eigenvalues of A: {} (max real part {max_re:.4})",
            list(&ev_c)
        ),
        (!stable_c).then(|| "the open-loop plant is not asymptotically stable".to_string()),
    ));
    let stable_d = rho < 1.0;
    out.push(diagnostic(
        Severity::Info,
        "discrete-spectral-radius",
        format!(
            "spectral radius of Ã ({:?}, T = {} s): {rho:.6}",
            disc.method, disc.t
        ),
        None,
    ));
    if stable_c && !stable_d {
        let hint = match disc.method {
            Discretization::Euler => {
                "use `discretization = \"zoh\"` (exact, keeps the stable plant stable) or a smaller T"
            }
            Discretization::Zoh => "the sample time is too large for the model",
        };
        let code = match disc.method {
            Discretization::Euler => "euler-unstable",
            Discretization::Zoh => "discrete-model-unstable",
        };
        out.push(super::at(
            "sampling.discretization",
            diagnostic(
                Severity::Warning,
                code,
                format!(
                    "the continuous plant is stable (max Re λ = {max_re:.3}) but the {:?} model at T = {} s is not: ρ(Ã) = {rho:.4} > 1",
                    disc.method, disc.t
                ),
                Some(hint.to_string()),
            ),
        ));
    }
    out
}

fn list(ev: &[Complex<f64>]) -> String {
    let mut ev = ev.to_vec();
    ev.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    ev.iter()
        .map(|l| {
            if l.im.abs() < 1e-12 {
                format!("{:.3}", l.re)
            } else {
                format!("{:.3}{:+.3}i", l.re, l.im)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

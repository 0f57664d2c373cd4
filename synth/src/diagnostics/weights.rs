//! Negative and zero fractional step weights (§4: the literal eq. 14 makes
//! the earliest step weights negative for α < 1 and zero at α = 1).

use super::diagnostic;
use crate::ir::{Diagnostic, Severity};

/// Reports negative (warning) and zero (info) entries of γ1 (per cost step
/// `steps[k]`) and γ2 (per move).
pub fn step_weights(
    controller: &str,
    steps: &[usize],
    gamma1: &[f64],
    gamma2: &[f64],
) -> Vec<Diagnostic> {
    let entries: Vec<(String, f64)> = steps
        .iter()
        .zip(gamma1)
        .map(|(j, &g)| (format!("y step {j}"), g))
        .chain(
            gamma2
                .iter()
                .enumerate()
                .map(|(i, &g)| (format!("move {i}"), g)),
        )
        .collect();
    let matching = |keep: fn(f64) -> bool| -> Vec<String> {
        entries
            .iter()
            .filter(|(_, g)| keep(*g))
            .map(|(l, g)| format!("{l}: {g:.4e}"))
            .collect()
    };
    let mut out = Vec::new();
    let negative = matching(|g| g < 0.0);
    if !negative.is_empty() {
        out.push(crate::diagnostics::at(format!("controllers.{controller}.scheme"), diagnostic(
            Severity::Warning,
            "negative-step-weights",
            format!("{controller}: negative fractional step weights ({})", negative.join(", ")),
            Some(
                "the paper's literal eq. 14 rewards error at these steps; scheme = \"window\" keeps every weight positive"
                    .into(),
            ),
        )));
    }
    let zero = matching(|g| g == 0.0);
    if !zero.is_empty() {
        out.push(diagnostic(
            Severity::Info,
            "zero-step-weights",
            format!(
                "{controller}: zero fractional step weights ({}): these terms leave the cost",
                zero.join(", ")
            ),
            None,
        ));
    }
    out
}

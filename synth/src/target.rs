//! The steady state that holds the referenced outputs at their reference (MATH.md
//! "References"): `x_ss = Ã x_ss + B̃ u_ss`, `r = C_t x_ss + D_t u_ss` (`C_t`, `D_t` the rows of
//! the referenced outputs), linear in `r`, so computed once as the maps `x_ss = X r`,
//! `u_ss = U r`.

use crate::discretize::Discrete;
use crate::error::SynthError;
use crate::ir::{Diagnostic, Severity};
use nalgebra::DMatrix;

/// Relative residual above which the steady-state equations count as unsolved.
const TOLERANCE: f64 = 1e-9;

/// The steady-state maps of a reference vector `r` (one entry per referenced output).
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// `X` (n × nr): `x_ss = X r`.
    pub x: DMatrix<f64>,
    /// `U` (m × nr): `u_ss = U r`.
    pub u: DMatrix<f64>,
    /// `Y` (p × nr): every plant output at the steady state, `C X + D U` (the referenced rows
    /// are the identity's).
    pub y: DMatrix<f64>,
}

/// The steady state of the referenced plant outputs `referenced` (plant output indices), the
/// inputs scaled by `input_scale`: the solution of
/// `[Ã − I, B̃; C_t, D_t] [x; u] = [0; r]` for each unit `r`, and when several steady states
/// hold a reference (more inputs than references, or a direction of the state the equations
/// leave free), the one of least `‖(x, u/σ)‖` (the pseudo-inverse in those variables).
/// Refused when no steady state holds some reference (an output that must settle at zero, such
/// as a velocity of a plant with a spring).
pub fn steady_state(
    disc: &Discrete,
    referenced: &[usize],
    input_scale: &[f64],
) -> Result<SteadyState, SynthError> {
    let (n, m, nr) = (disc.a.nrows(), disc.b.ncols(), referenced.len());
    if referenced.iter().any(|&o| o >= disc.c.nrows()) || input_scale.len() != m {
        return Err(SynthError::Dimension {
            what: "referenced outputs".into(),
            expected: format!("outputs < {} and {m} input scales", disc.c.nrows()),
            found: format!("{referenced:?} and {} scales", input_scale.len()),
        });
    }
    // M diag(1, σ): the equations in the variables (x, u/σ)
    let mut mat = DMatrix::zeros(n + nr, n + m);
    mat.view_mut((0, 0), (n, n))
        .copy_from(&(&disc.a - DMatrix::identity(n, n)));
    for j in 0..m {
        for i in 0..n {
            mat[(i, n + j)] = disc.b[(i, j)] * input_scale[j];
        }
    }
    for (k, &o) in referenced.iter().enumerate() {
        for j in 0..n {
            mat[(n + k, j)] = disc.c[(o, j)];
        }
        for j in 0..m {
            mat[(n + k, n + j)] = disc.d[(o, j)] * input_scale[j];
        }
    }
    let mut rhs = DMatrix::zeros(n + nr, nr);
    for k in 0..nr {
        rhs[(n + k, k)] = 1.0;
    }
    let pinv = mat
        .clone()
        .pseudo_inverse(1e-12 * mat.norm().max(f64::MIN_POSITIVE))
        .map_err(|e| SynthError::Singular {
            what: format!("the steady-state equations ({e})"),
        })?;
    let sol = &pinv * &rhs;
    let residual = (&mat * &sol - &rhs).norm() / rhs.norm().max(1.0);
    let solved = residual <= TOLERANCE; // NaN is not
    if !solved {
        return Err(SynthError::Target {
            reason: format!(
                "no steady state of the plant holds the referenced outputs at an arbitrary \
                 value (the steady-state equations leave a residual of {residual:.2e}): an \
                 output that must settle at zero, or two that cannot be set independently, \
                 cannot follow a reference"
            ),
        });
    }
    let x = sol.rows(0, n).into_owned();
    let mut u = sol.rows(n, m).into_owned();
    for j in 0..m {
        for k in 0..nr {
            u[(j, k)] *= input_scale[j];
        }
    }
    let y = &disc.c * &x + &disc.d * &u;
    Ok(SteadyState { x, u, y })
}

/// The largest and smallest steady-state input `ū_r = Σ_k U_rk r_k` over the box of
/// references `lo ≤ r ≤ hi` (linear in `r`: each term at the end of its range that makes it
/// largest or smallest), per input.
pub fn input_extremes(u: &DMatrix<f64>, lo: &[f64], hi: &[f64]) -> Vec<(f64, f64)> {
    (0..u.nrows())
        .map(|r| {
            let (mut min, mut max) = (0.0, 0.0);
            for k in 0..u.ncols().min(lo.len()).min(hi.len()) {
                let (a, b) = (u[(r, k)] * lo[k], u[(r, k)] * hi[k]);
                min += a.min(b);
                max += a.max(b);
            }
            (min, max)
        })
        .collect()
}

/// The references the spec states against the input bounds (MATH.md "References"): a
/// `reference_range` whose steady state needs an input beyond its bound is refused (a
/// [`SynthError::ReferenceRange`] at the range); a scenario's set-points that do are a warning
/// at its `setpoint` (the controllers then flag `reachable = false` and the outputs settle
/// short of the reference).
pub fn ranges(spec: &spec::Spec, disc: &Discrete) -> Result<Vec<Diagnostic>, SynthError> {
    let cost = &spec.mpc.cost;
    let referenced: Vec<usize> = cost.reference.iter().map(|&k| cost.outputs[k]).collect();
    let ss = steady_state(disc, &referenced, &cost.input_scale)?;
    let inputs = &spec.plant.inputs;
    let u_max = &spec.mpc.constraints.input_max;
    let beyond = |extremes: &[(f64, f64)]| {
        extremes.iter().enumerate().find_map(|(r, &(min, max))| {
            let bound = *u_max.get(r)?;
            let far = if max.abs() >= min.abs() { max } else { min };
            (far.abs() > bound).then(|| {
                let input = inputs.get(r).map_or("u", |i| i.name.as_str());
                let unit = inputs
                    .get(r)
                    .filter(|i| !i.unit.is_empty())
                    .map_or(String::new(), |i| format!(" {}", i.unit));
                format!(
                    "its steady state needs {input} = {}{unit}, beyond its bound \
                     `mpc.constraints.input_max` = {}{unit}",
                    crate::diagnostics::num(far),
                    crate::diagnostics::num(bound)
                )
            })
        })
    };
    if !cost.reference_range.is_empty() {
        let lo: Vec<f64> = cost.reference_range.iter().map(|r| r[0]).collect();
        let hi: Vec<f64> = cost.reference_range.iter().map(|r| r[1]).collect();
        if let Some(why) = beyond(&input_extremes(&ss.u, &lo, &hi)) {
            return Err(SynthError::ReferenceRange {
                index: (lo.len() == 1).then_some(0),
                reason: format!("a reference within `reference_range`: {why}"),
            });
        }
    }
    let mut out = Vec::new();
    for (i, sc) in spec.simulation.scenarios.iter().enumerate() {
        if sc.options.setpoints.is_empty() {
            continue;
        }
        let (lo, hi): (Vec<f64>, Vec<f64>) = sc
            .options
            .setpoints
            .iter()
            .map(spec::Setpoint::extremes)
            .unzip();
        if let Some(why) = beyond(&input_extremes(&ss.u, &lo, &hi)) {
            out.push(crate::diagnostics::at(
                format!("simulation.scenario[{i}].setpoint"),
                crate::diagnostics::diagnostic(
                    Severity::Warning,
                    "setpoint-unreachable",
                    format!(
                        "scenario `{}`: a set-point no bounded input holds: {why}",
                        sc.name
                    ),
                    Some(
                        "the controllers flag `reachable = false` and return bounded inputs; \
                         the outputs settle short of the set-point"
                            .into(),
                    ),
                ),
            ));
        }
    }
    Ok(out)
}

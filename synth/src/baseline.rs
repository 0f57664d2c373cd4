//! Whether the passive baseline (`u = 0`) is simulated: as the spec says when it writes
//! `[controllers] passive`; by default, only when the open loop is stable. An unstable plant
//! left alone diverges (a cart-pole's cart runs off to 10⁶ m), so its "vs passive" columns
//! would compare with a number that only measures the run's length, and its plots would be
//! scaled to the divergence.

use spec::Spec;

use crate::discretize::Continuous;
use crate::linalg::eigenvalues;

/// What becomes of the passive baseline of a spec.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Baseline {
    /// Simulated beside the controllers.
    Simulated,
    /// Left out: the spec does not write `passive` and the open loop has an eigenvalue of
    /// real part `growth` > 0 (1/s).
    Unstable {
        /// The largest real part of the eigenvalues of `A`.
        growth: f64,
    },
    /// Left out: the spec writes `passive = false`.
    Off,
}

/// The passive baseline of `spec`. An eigenvalue counts as unstable when its real part
/// exceeds `1e-9·max(1, ‖A‖)` (rounding leaves the eigenvalues of a stable plant's
/// undamped modes a hair either side of the axis).
pub fn passive(spec: &Spec) -> Baseline {
    if !spec.controllers.passive {
        return Baseline::Off;
    }
    if spec.controllers.passive_stated {
        return Baseline::Simulated;
    }
    let Ok(plant) = Continuous::from_plant(&spec.plant) else {
        return Baseline::Simulated;
    };
    let Some(lambda) = eigenvalues(&plant.a) else {
        return Baseline::Simulated;
    };
    let growth = lambda
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if growth > 1e-9 * plant.a.norm().max(1.0) {
        Baseline::Unstable { growth }
    } else {
        Baseline::Simulated
    }
}

impl Baseline {
    /// Whether the baseline runs.
    pub fn simulated(self) -> bool {
        self == Baseline::Simulated
    }

    /// Why it does not, for a report (`None` when it runs or the spec turned it off).
    pub fn note(self) -> Option<String> {
        match self {
            Baseline::Unstable { growth } => Some(format!(
                "The passive baseline (u = 0) is left out: the open loop is unstable (an eigenvalue \
                 of A has real part {growth:.4}/s), so alone the plant diverges and a comparison \
                 with it would measure only the run's length. `[controllers] passive = true` \
                 simulates it anyway."
            )),
            Baseline::Simulated | Baseline::Off => None,
        }
    }
}

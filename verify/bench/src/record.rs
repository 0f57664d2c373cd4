//! Recording what a controller sees along a closed-loop run.

use spec::{Scenario, Spec};

use verify::controllers::{Controller, ControllerKind, Decision};
use verify::error::Result;
use verify::sim;

/// The input of one controller step, as the closed loop gave it.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// Measured state x(k).
    pub x: Vec<f64>,
    /// Inputs applied over the last sample, u(k−1), one per plant input.
    pub u_prev: Vec<f64>,
    /// Road velocity preview w(k … k+Np−1), m/s.
    pub preview: Vec<f64>,
}

/// The inputs and answers of one controller along one closed-loop run.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Spec name.
    pub spec: String,
    /// Scenario name.
    pub scenario: String,
    /// Which controller closed the loop.
    pub controller: ControllerKind,
    /// Its input at every controller step, in order.
    pub steps: Vec<Recorded>,
    /// Its answer at every controller step (iterations, status, moves).
    pub decisions: Vec<Decision>,
}

/// Run `controller` in closed loop on `scenario` and keep every input it received.
pub fn record(
    spec: &Spec,
    scenario: &Scenario,
    controller: &mut dyn Controller,
) -> Result<Trajectory> {
    let mut steps = Vec::new();
    let run = sim::simulate_with(spec, scenario, controller, None, |_, m, _| {
        steps.push(Recorded {
            x: m.x.to_vec(),
            u_prev: m.u_prev.to_vec(),
            preview: m.preview.to_vec(),
        });
        Ok(())
    })?;
    Ok(Trajectory {
        spec: spec.name.clone(),
        scenario: scenario.name.clone(),
        controller: run.controller,
        steps,
        decisions: run.decisions,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use verify::controllers::Passive;
    use verify::fixture::paper_vehicle;

    /// The recorded inputs are the ones the simulator hands the controller:
    /// one per period, x(0) = 0, and u(k−1) equal to the previous decision.
    #[test]
    fn records_one_input_per_step() {
        let spec = paper_vehicle();
        let mut scenario = spec.simulation.scenarios[0].clone();
        scenario.duration = 1.0;
        let t = record(&spec, &scenario, &mut Passive::default()).unwrap();
        assert_eq!(t.steps.len(), 100);
        assert_eq!(t.decisions.len(), 100);
        assert!(t.steps[0].x.iter().all(|v| *v == 0.0));
        // the bump starts at 0.5 s: the recorded states move after it
        assert!(t.steps[70].x.iter().any(|v| v.abs() > 1e-4));
        assert!(t.steps.iter().all(|s| s.preview.len() == spec.mpc.np));
        for (k, s) in t.steps.iter().enumerate().skip(1) {
            assert_eq!(s.u_prev, t.decisions[k - 1].u);
        }
    }
}

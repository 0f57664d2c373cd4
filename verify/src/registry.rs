//! The generated modules of the shipped specs, adapted to [`Controller`]s.

use spec::Spec;

use crate::controllers::{Controller, ControllerKind, Passive};
use crate::error::{Result, VerifyError};

/// The generated controllers of the spec called `spec_name` (lqr, mpc, tsfo_mpc
/// as present), or `None` when the `generated` crate has no such module.
pub fn controllers_for(spec_name: &str) -> Option<Vec<Box<dyn Controller>>> {
    let list = match spec_name {
        "vehicle" => crate::adapt!(generated::vehicle { lqr, mpc, tsfo_mpc }),
        "vehicle_zoh" => {
            crate::adapt!(generated::vehicle_zoh { lqr, mpc(preview), tsfo_mpc(preview) })
        }
        "mass_spring" => crate::adapt!(generated::mass_spring { lqr, mpc }),
        _ => return None,
    };
    Some(list)
}

/// Passive (when the spec asks for it) followed by the generated controllers of
/// `spec`, checked against the spec: every controller it defines must be there.
pub fn generated_controllers(spec: &Spec) -> Result<Vec<Box<dyn Controller>>> {
    let generated = controllers_for(&spec.name).ok_or_else(|| VerifyError::Mismatch {
        controller: "*".into(),
        spec: spec.name.clone(),
        reason: "no generated module registered: run `synth build`, add the module to \
                 verify/src/registry.rs, or pass --reference"
            .into(),
    })?;
    let wanted = defined_kinds(spec);
    let have: Vec<ControllerKind> = generated.iter().map(|c| c.kind()).collect();
    if have != wanted {
        return Err(VerifyError::Mismatch {
            controller: format!("{have:?}"),
            spec: spec.name.clone(),
            reason: format!("the spec defines {wanted:?}"),
        });
    }
    let mut list: Vec<Box<dyn Controller>> = Vec::new();
    if spec.controllers.passive {
        list.push(Box::new(Passive));
    }
    list.extend(generated);
    Ok(list)
}

/// The controllers with a generated module the spec defines, in table order.
pub fn defined_kinds(spec: &Spec) -> Vec<ControllerKind> {
    let c = &spec.controllers;
    [
        (ControllerKind::Lqr, c.lqr.is_some()),
        (ControllerKind::Mpc, c.mpc.is_some()),
        (ControllerKind::TsfoMpc, c.tsfo_mpc.is_some()),
    ]
    .into_iter()
    .filter_map(|(kind, present)| present.then_some(kind))
    .collect()
}

//! The emitted `estimator` module: the steady-state Kalman filter of the measured outputs and
//! its wiring to a controller (synth/MATH.md, "The estimator"; the algorithm is the run
//! time's `estimator`).

use proc_macro2::TokenStream;
use quote::quote;

use super::signal_list;
use crate::error::CodegenError;
use crate::ir::{DiscreteModel, EstimatorIr};
use crate::literal::{float, matrix_in_place as matrix, size, vector};

/// `pub mod estimator { … }` for `model`.
pub fn module(est: &EstimatorIr, model: &DiscreteModel) -> Result<TokenStream, CodegenError> {
    let (nx, nu, ny) = (model.a.rows, model.m(), est.measured.len());
    let sizes_agree = est.c.rows == ny
        && est.c.cols == nx
        && est.d.rows == ny
        && est.d.cols == nu
        && est.m.rows == nx
        && est.m.cols == ny
        && est.g.rows == nx
        && est.g.cols == ny
        && est.range.len() == ny
        && est.noise_std.len() == ny;
    if !sizes_agree || ny == 0 {
        return Err(CodegenError::Invalid(format!(
            "estimator: tables not of {ny} measured outputs, {nx} states and {nu} inputs"
        )));
    }
    let a = matrix(&model.a, nx, nx, "estimator::A")?;
    let b = matrix(&model.b, nx, nu, "estimator::B")?;
    let c = matrix(&est.c, ny, nx, "estimator::C")?;
    let d = matrix(&est.d, ny, nu, "estimator::D")?;
    let m = matrix(&est.m, nx, ny, "estimator::M")?;
    let g = matrix(&est.g, nx, ny, "estimator::G")?;
    let noise = vector(&est.noise_std, "estimator::NOISE_STD")?;
    let ranges = est
        .range
        .iter()
        .enumerate()
        .map(|(i, &r)| {
            if r == f64::INFINITY {
                Ok(quote! { f64::INFINITY })
            } else {
                float(r, &format!("estimator::RANGE[{i}]"))
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let rho = float(est.spectral_radius, "estimator::DECAY")?;
    let (nx_lit, nu_lit, ny_lit, delay) = (size(nx), size(nu), size(ny), size(est.delay));
    let ny_doc = format!(
        " Number of measured outputs: {}.",
        signal_list(&est.measured)
    );
    let x_doc = format!(" Number of states: {}.", signal_list(&model.states));
    let y_doc = format!(
        " Sensor noise standard deviations the filter was designed for, one per measured \
         output ({}).",
        signal_list(&est.measured)
    );
    let rho_doc = " The spectral radius of `Ã − L C`: the estimation error decays at least by \
         this factor per period.";
    Ok(quote! {
        pub mod estimator {
            //! Steady-state Kalman filter of the measured outputs (synth/MATH.md, "The
            //! estimator"): each period the measurements `y` of `DELAY` periods ago and the
            //! inputs of the last period in, the estimate of the state now out. A NaN, an
            //! infinity or a value beyond its sensor's `RANGE` is rejected (the model's
            //! prediction alone, `Measurement::Rejected`); the next valid measurement corrects
            //! the estimate again. [`feedback`] wires it to one of this module's controllers:
            //! measurements in, inputs out.
            use super::runtime::estimator as filter;
            pub use super::runtime::estimator::{Estimate, FeedbackOutput, Measurement};

            #[doc = #x_doc]
            pub const NX: usize = #nx_lit;
            /// Number of inputs.
            pub const NU: usize = #nu_lit;
            #[doc = #ny_doc]
            pub const NY: usize = #ny_lit;
            /// The measurements arrive this many periods late.
            pub const DELAY: usize = #delay;
            #[doc = #y_doc]
            pub const NOISE_STD: [f64; NY] = #noise;
            #[doc = #rho_doc]
            pub const DECAY: f64 = #rho;
            /// The filter: the model `Ã`, `B̃`, the measured rows `C`, `D` of the outputs,
            /// the gains `M`, `G`, the sensor ranges.
            pub static TABLES: filter::Tables<f64, NX, NU, NY> = filter::Tables {
                a: #a,
                b: #b,
                c: #c,
                d: #d,
                m: #m,
                g: #g,
                range: [#(#ranges),*],
            };

            /// The estimator of this design.
            pub type Estimator = filter::Estimator<f64, NX, NU, NY, { DELAY + 1 }>;

            /// An estimator starting from `x̂ = 0`.
            pub const fn new() -> Estimator {
                filter::Estimator::new(&TABLES)
            }

            /// The estimator wired to one of this module's controllers.
            pub type Feedback<C> = filter::Feedback<C, f64, NX, NU, NY, { DELAY + 1 }>;

            /// `controller` fed by a new estimator: `feedback(mpc::Controller::new())`, then
            /// `step(&y, &preview)` once per period.
            pub const fn feedback<C: super::runtime::Controller<Real = f64>>(
                controller: C,
            ) -> Feedback<C> {
                filter::Feedback::new(new(), controller)
            }
        }
    })
}

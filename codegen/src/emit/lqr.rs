//! The emitted `lqr` module: `u = clamp(−K x, ±u_max)` (synth/MATH.md, "LQR").

use proc_macro2::TokenStream;
use quote::quote;

use crate::error::CodegenError;
use crate::ir::LqrIr;
use crate::literal::{check_shape, float, size, vector};

/// `pub mod lqr { … }` for an `nx`-state model.
pub fn module(lqr: &LqrIr, nx: usize) -> Result<TokenStream, CodegenError> {
    check_shape(&lqr.k, 1, nx, "lqr::K")?;
    let k = vector(&lqr.k.data, "lqr::K")?;
    let nx_lit = size(nx);
    let u_max = float(lqr.u_max, "lqr::U_MAX")?;
    if lqr.u_max.is_nan() || lqr.u_max <= 0.0 {
        return Err(CodegenError::Invalid(format!(
            "lqr input bound {:?} is not positive",
            lqr.u_max
        )));
    }
    Ok(quote! {
        pub mod lqr {
            //! LQR baseline on the discrete prediction model: `u = clamp(−K x, ±U_MAX)`, `K`
            //! from the discrete algebraic Riccati equation (synth/MATH.md, "LQR").
            use super::Status;

            /// Number of states.
            pub const NX: usize = #nx_lit;
            /// State feedback gain `K` (1 × NX): `u = −K x`.
            pub const K: [f64; NX] = #k;
            /// Actuator bound, N: the returned force satisfies `|u| ≤ U_MAX`.
            pub const U_MAX: f64 = #u_max;

            /// What the controller measures at a sampling instant.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Input {
                /// Measured state.
                pub x: [f64; NX],
            }

            /// What one step returns.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Output {
                /// Force to apply now, `|u| ≤ U_MAX`.
                pub u: f64,
                /// `Optimal`, or `InvalidInput` (then `u = 0`).
                pub status: Status,
            }

            /// The (stateless) LQR controller.
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Controller;

            impl Controller {
                /// A new controller.
                pub const fn new() -> Self {
                    Self
                }

                /// `u = clamp(−K x, ±U_MAX)`; NaN or an infinity in `x` (or an overflow)
                /// gives `u = 0` with `Status::InvalidInput`.
                pub fn step(&mut self, input: &Input) -> Output {
                    let mut u = 0.0;
                    for i in 0..NX {
                        u -= K[i] * input.x[i];
                    }
                    if !super::all_finite(&input.x) || !u.is_finite() {
                        return Output { u: 0.0, status: Status::InvalidInput };
                    }
                    Output {
                        u: super::clamp_force(u, U_MAX),
                        status: Status::Optimal,
                    }
                }
            }
        }
    })
}

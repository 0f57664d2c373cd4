//! The emitted `lqr` module: `u = clamp(−K x, ±u_max)` (synth/MATH.md, "LQR").

use proc_macro2::TokenStream;
use quote::quote;

use super::signal_list;
use crate::error::CodegenError;
use crate::ir::{DiscreteModel, LqrIr};
use crate::literal::{check_shape, float, size, vector};

/// `pub mod lqr { … }` for `model` (its size and signal names).
pub fn module(lqr: &LqrIr, model: &DiscreteModel) -> Result<TokenStream, CodegenError> {
    let nx = model.a.rows;
    let x_doc = format!(" Measured state: {}.", signal_list(&model.states));
    let u_doc = format!(
        " Input to apply now ({}), `|u| ≤ U_MAX`.",
        model.input.describe()
    );
    check_shape(&lqr.k, 1, nx, "lqr::K")?;
    let k = vector(&lqr.k.data, "lqr::K")?;
    let nx_lit = size(nx);
    let u_max = float(lqr.u_max, "lqr::U_MAX")?;
    Ok(quote! {
        pub mod lqr {
            //! LQR baseline on the discrete prediction model: `u = clamp(−K x, ±U_MAX)`, `K`
            //! from the discrete algebraic Riccati equation (synth/MATH.md, "LQR").
            use super::Status;

            /// Number of states.
            pub const NX: usize = #nx_lit;
            /// State feedback gain `K` (1 × NX): `u = −K x`.
            pub const K: [f64; NX] = #k;
            /// Actuator bound: the returned input satisfies `|u| ≤ U_MAX`.
            pub const U_MAX: f64 = #u_max;

            /// What the controller measures at a sampling instant.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Input {
                #[doc = #x_doc]
                pub x: [f64; NX],
            }

            /// What one step returns.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Output {
                #[doc = #u_doc]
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
                        u: super::clamp_input(u, U_MAX),
                        status: Status::Optimal,
                    }
                }
            }

            impl super::runtime::Controller for Controller {
                type Real = f64;
                type Input = Input;
                type Output = Output;
                const KIND: super::runtime::Kind = super::runtime::Kind::Lqr;
                const NX: usize = NX;
                const N_PREVIEW: usize = 0;
                const WEIGHT_NAMES: &'static [&'static str] = &[];

                fn input(x: &[f64], _u_prev: &[f64], _preview: &[f64]) -> Option<Input> {
                    Some(Input { x: x.try_into().ok()? })
                }

                fn step(&mut self, input: &Input) -> Output {
                    Controller::step(self, input)
                }

                fn reset(&mut self) {}
            }

            impl super::runtime::Decision<f64> for Output {
                fn u(&self) -> &[f64] {
                    core::slice::from_ref(&self.u)
                }

                fn status(&self) -> Status {
                    self.status
                }

                fn iterations(&self) -> u32 {
                    0
                }

                fn moves(&self) -> &[f64] {
                    &[]
                }

                fn slack(&self) -> &[f64] {
                    &[]
                }

                fn weights(&self) -> &[f64] {
                    &[]
                }
            }
        }
    })
}

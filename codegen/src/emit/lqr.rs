//! The emitted `lqr` module: `u = clamp(−K x, ±u_max)` (synth/MATH.md, "LQR").

use proc_macro2::TokenStream;
use quote::quote;

use super::signal_list;
use crate::error::CodegenError;
use crate::ir::{DiscreteModel, LqrIr, Signal};
use crate::literal::{check_shape, float, matrix, size, vector};

/// `pub mod lqr { … }` for `model` (its size and signal names): one input as a number,
/// several as an array ([`several_inputs`]).
pub fn module(lqr: &LqrIr, model: &DiscreteModel) -> Result<TokenStream, CodegenError> {
    if model.m() != 1 {
        return several_inputs(lqr, model);
    }
    let nx = model.a.rows;
    let x_doc = format!(" Measured state: {}.", signal_list(&model.states));
    let u_doc = format!(
        " Input to apply now ({}), `|u| ≤ U_MAX`.",
        Signal::describe_all(&model.inputs)
    );
    check_shape(&lqr.k, 1, nx, "lqr::K")?;
    let k = vector(&lqr.k.data, "lqr::K")?;
    let nx_lit = size(nx);
    let Some(&u_max) = lqr.u_max.first() else {
        return Err(CodegenError::Invalid("lqr: no input bound".into()));
    };
    let u_max = float(u_max, "lqr::U_MAX")?;
    let interface = interface(quote! { core::slice::from_ref(&self.u) });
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

            #interface
        }
    })
}

/// `pub mod lqr { … }` of a plant with `NU > 1` inputs: `K` is `NU × NX`, `U_MAX`, `u` have
/// one entry per input.
fn several_inputs(lqr: &LqrIr, model: &DiscreteModel) -> Result<TokenStream, CodegenError> {
    let (nx, nu) = (model.a.rows, model.m());
    let x_doc = format!(" Measured state: {}.", signal_list(&model.states));
    let u_doc = format!(
        " Inputs to apply now ({}), `|u[r]| ≤ U_MAX[r]`.",
        Signal::describe_all(&model.inputs)
    );
    let k = matrix(&lqr.k, nu, nx, "lqr::K")?;
    let u_max = vector(&lqr.u_max, "lqr::U_MAX")?;
    if lqr.u_max.len() != nu {
        return Err(CodegenError::Invalid(format!(
            "lqr::U_MAX: {} bounds for {nu} inputs",
            lqr.u_max.len()
        )));
    }
    let (nx_lit, nu_lit) = (size(nx), size(nu));
    let interface = interface(quote! { &self.u });
    Ok(quote! {
        pub mod lqr {
            //! LQR baseline on the discrete prediction model: `u = clamp(−K x, ±U_MAX)`, `K`
            //! from the discrete algebraic Riccati equation (synth/MATH.md, "LQR").
            use super::Status;

            /// Number of states.
            pub const NX: usize = #nx_lit;
            /// Number of inputs.
            pub const NU: usize = #nu_lit;
            /// State feedback gain `K` (NU × NX): `u = −K x`.
            pub const K: [[f64; NX]; NU] = #k;
            /// Actuator bounds: the returned inputs satisfy `|u[r]| ≤ U_MAX[r]`.
            pub const U_MAX: [f64; NU] = #u_max;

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
                pub u: [f64; NU],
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
                    let mut u = [0.0; NU];
                    for r in 0..NU {
                        for i in 0..NX {
                            u[r] -= K[r][i] * input.x[i];
                        }
                    }
                    if !super::all_finite(&input.x) || !super::all_finite(&u) {
                        return Output { u: [0.0; NU], status: Status::InvalidInput };
                    }
                    for r in 0..NU {
                        u[r] = super::clamp_input(u[r], U_MAX[r]);
                    }
                    Output { u, status: Status::Optimal }
                }
            }

            #interface
        }
    })
}

/// The `synth_runtime` interface of the `lqr` module, its answer's inputs read by `inputs`
/// (one input: a slice of the number; several: the array).
fn interface(inputs: TokenStream) -> TokenStream {
    quote! {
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
                #inputs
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
}

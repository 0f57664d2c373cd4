//! The emitted `lqr` module: `u = clamp(−K x, ±u_max)` (synth/MATH.md, "LQR").

use proc_macro2::TokenStream;
use quote::quote;

use super::signal_list;
use crate::error::CodegenError;
use crate::ir::{DiscreteModel, LqrIr, LqrReference, Signal};
use crate::literal::{check_shape, float, matrix, size, vector};

/// `pub mod lqr { … }` for `model` (its size and signal names): one input as a number,
/// several as an array ([`several_inputs`]).
pub fn module(lqr: &LqrIr, model: &DiscreteModel) -> Result<TokenStream, CodegenError> {
    if let Some(reference) = &lqr.reference {
        return tracking(lqr, reference, model);
    }
    if let Some(delta) = &lqr.rate_max {
        return rate_limited(lqr, delta, model);
    }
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
    let interface = interface(quote! { core::slice::from_ref(&self.u) }, state_only());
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
    let interface = interface(quote! { &self.u }, state_only());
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

/// `pub mod lqr { … }` of a design with rate bounds (`delta`, per controller step): the
/// actuator's slew rate holds for the LQR too, so `Input` carries `u_prev` and the clamp is
/// to `[u_prev − Δ, u_prev + Δ] ∩ [−U_MAX, U_MAX]` (synth/MATH.md, "Rate bounds"). One input
/// as numbers, several as arrays.
fn rate_limited(
    lqr: &LqrIr,
    delta: &[f64],
    model: &DiscreteModel,
) -> Result<TokenStream, CodegenError> {
    let (nx, nu) = (model.a.rows, model.m());
    if lqr.u_max.len() != nu || delta.len() != nu {
        return Err(CodegenError::Invalid(format!(
            "lqr: {} bounds and {} rate bounds for {nu} inputs",
            lqr.u_max.len(),
            delta.len()
        )));
    }
    let x_doc = format!(" Measured state: {}.", signal_list(&model.states));
    let inputs = Signal::describe_all(&model.inputs);
    let several = nu != 1;
    let nx_lit = size(nx);
    let (u_type, consts, u_doc, u_prev_doc, gain, prev_of, set_u, slice) = if several {
        let nu_lit = size(nu);
        let k = matrix(&lqr.k, nu, nx, "lqr::K")?;
        let u_max = vector(&lqr.u_max, "lqr::U_MAX")?;
        let rate = vector(delta, "lqr::RATE_MAX")?;
        (
            quote! { [f64; NU] },
            quote! {
                /// Number of inputs.
                pub const NU: usize = #nu_lit;
                /// State feedback gain `K` (NU × NX): `u = −K x`.
                pub const K: [[f64; NX]; NU] = #k;
                /// Actuator bounds: the returned inputs satisfy `|u[r]| ≤ U_MAX[r]`.
                pub const U_MAX: [f64; NU] = #u_max;
                /// Rate bounds per controller step, `Δ_r = input_rate_max_r · T`: the returned
                /// inputs satisfy `|u[r] − u_prev[r]| ≤ RATE_MAX[r]`.
                pub const RATE_MAX: [f64; NU] = #rate;
                const U_MAX_BY_INPUT: [f64; NU] = U_MAX;
            },
            format!(
                " Inputs to apply now ({inputs}), `|u[r]| ≤ U_MAX[r]`, `|u[r] − u_prev[r]| ≤ \
                 RATE_MAX[r]`."
            ),
            format!(
                " Inputs applied over the last sample, `u(k−1)` ({inputs}); each within its \
                 bound (else the step answers `InvalidInput`)."
            ),
            quote! {
                for r in 0..NU {
                    for i in 0..NX {
                        u[r] -= K[r][i] * input.x[i];
                    }
                }
            },
            quote! { input.u_prev },
            quote! { u },
            quote! { &self.u },
        )
    } else {
        check_shape(&lqr.k, 1, nx, "lqr::K")?;
        let k = vector(&lqr.k.data, "lqr::K")?;
        let u_max = float(lqr.u_max[0], "lqr::U_MAX")?;
        let rate = vector(delta, "lqr::RATE_MAX")?;
        (
            quote! { f64 },
            quote! {
                /// One input.
                const NU: usize = 1;
                /// State feedback gain `K` (1 × NX): `u = −K x`.
                pub const K: [f64; NX] = #k;
                /// Actuator bound: the returned input satisfies `|u| ≤ U_MAX`.
                pub const U_MAX: f64 = #u_max;
                /// Rate bound per controller step, `Δ = input_rate_max · T`: the returned input
                /// satisfies `|u − u_prev| ≤ RATE_MAX[0]`.
                pub const RATE_MAX: [f64; NU] = #rate;
                const U_MAX_BY_INPUT: [f64; NU] = [U_MAX];
            },
            format!(" Input to apply now ({inputs}), `|u| ≤ U_MAX`, `|u − u_prev| ≤ RATE_MAX`."),
            format!(
                " Input applied over the last sample, `u(k−1)` ({inputs}); within `±U_MAX` \
                 (else the step answers `InvalidInput`)."
            ),
            quote! {
                for i in 0..NX {
                    u[0] -= K[i] * input.x[i];
                }
            },
            quote! { [input.u_prev] },
            quote! { u[0] },
            quote! { core::slice::from_ref(&self.u) },
        )
    };
    let u_prev_from = if several {
        quote! { u_prev.try_into().ok()? }
    } else {
        quote! {
            match u_prev {
                &[u] => u,
                _ => return None,
            }
        }
    };
    let interface = interface(
        slice,
        quote! {
            fn input(x: &[f64], u_prev: &[f64], _preview: &[f64]) -> Option<Input> {
                Some(Input { x: x.try_into().ok()?, u_prev: #u_prev_from })
            }
        },
    );
    Ok(quote! {
        pub mod lqr {
            //! LQR baseline on the discrete prediction model: `u = clamp(−K x, ±U_MAX)` and to
            //! within `RATE_MAX` of `u_prev` (the actuator's rate bound), `K` from the discrete
            //! algebraic Riccati equation (synth/MATH.md, "LQR", "Rate bounds").
            use super::Status;

            /// Number of states.
            pub const NX: usize = #nx_lit;
            #consts

            /// What the controller measures at a sampling instant.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Input {
                #[doc = #x_doc]
                pub x: [f64; NX],
                #[doc = #u_prev_doc]
                pub u_prev: #u_type,
            }

            /// What one step returns.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Output {
                #[doc = #u_doc]
                pub u: #u_type,
                /// `Optimal`, or `InvalidInput` (then the reachable input nearest 0).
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

                /// `u = −K x` clamped to `±U_MAX` and to within `RATE_MAX` of `u_prev`; NaN or
                /// an infinity in `x` (or an overflow), or a `u_prev` outside its bound, gives
                /// `Status::InvalidInput` and the input nearest 0 within the rate bound of
                /// `u_prev` clamped to its bound (0 for a NaN `u_prev`).
                pub fn step(&mut self, input: &Input) -> Output {
                    let prev: [f64; NU] = #prev_of;
                    let mut u = [0.0; NU];
                    #gain
                    let mut ok = super::all_finite(&input.x) && super::all_finite(&u);
                    for r in 0..NU {
                        ok &= prev[r].abs() <= U_MAX_BY_INPUT[r];
                    }
                    if !ok {
                        u = [0.0; NU];
                    }
                    for r in 0..NU {
                        let u_max = U_MAX_BY_INPUT[r];
                        let mut v = super::clamp_input(u[r], u_max);
                        if !prev[r].is_nan() {
                            let p = super::clamp_input(prev[r], u_max);
                            let lo = (p - RATE_MAX[r]).max(-u_max);
                            let hi = (p + RATE_MAX[r]).min(u_max);
                            if v < lo {
                                v = lo;
                            } else if v > hi {
                                v = hi;
                            }
                        }
                        u[r] = v;
                    }
                    let status = if ok { Status::Optimal } else { Status::InvalidInput };
                    Output { u: #set_u, status }
                }
            }

            #interface
        }
    })
}

/// `pub mod lqr { … }` of a spec with references (`[mpc.cost] reference`): the LQR regulates
/// to the steady state of the reference, `u = ū − K (x − x̄)`, `x̄ = TARGET_X·r`,
/// `ū = TARGET_U·r` (synth/MATH.md, "References"), clamped to `±U_MAX` (and, with rate bounds,
/// to within `RATE_MAX` of `u_prev`) as the regulating LQR is. One input as numbers, several
/// as arrays.
fn tracking(
    lqr: &LqrIr,
    reference: &LqrReference,
    model: &DiscreteModel,
) -> Result<TokenStream, CodegenError> {
    let (nx, nu, nr) = (model.a.rows, model.m(), reference.signals.len());
    if lqr.u_max.len() != nu || lqr.rate_max.as_ref().is_some_and(|d| d.len() != nu) {
        return Err(CodegenError::Invalid(format!(
            "lqr: {} bounds for {nu} inputs",
            lqr.u_max.len()
        )));
    }
    let x_doc = format!(" Measured state: {}.", signal_list(&model.states));
    let inputs = Signal::describe_all(&model.inputs);
    let several = nu != 1;
    let rate = lqr.rate_max.as_deref();
    let (nx_lit, nu_lit, nr_lit) = (size(nx), size(nu), size(nr));
    let names: Vec<&str> = reference.signals.iter().map(|s| s.name.as_str()).collect();
    let target_x = matrix(&reference.x, nx, nr, "lqr::TARGET_X")?;
    let r_doc = format!(
        " The reference of each referenced output ({}; `REFERENCE_NAMES`); 0 is regulation.",
        Signal::describe_all(&reference.signals)
    );
    let (u_type, consts) = if several {
        let k = matrix(&lqr.k, nu, nx, "lqr::K")?;
        let u_max = vector(&lqr.u_max, "lqr::U_MAX")?;
        let target_u = matrix(&reference.u, nu, nr, "lqr::TARGET_U")?;
        (
            quote! { [f64; NU] },
            quote! {
                /// Number of inputs.
                pub const NU: usize = #nu_lit;
                /// State feedback gain `K` (NU × NX): `u = ū − K (x − x̄)`.
                pub const K: [[f64; NX]; NU] = #k;
                /// Actuator bounds: the returned inputs satisfy `|u[r]| ≤ U_MAX[r]`.
                pub const U_MAX: [f64; NU] = #u_max;
                /// `U` (NU × NR): the inputs that hold the reference, `ū = U r`.
                pub const TARGET_U: [[f64; NR]; NU] = #target_u;
                const K_ROWS: [[f64; NX]; NU] = K;
                const U_MAX_BY_INPUT: [f64; NU] = U_MAX;
                const TARGET_U_ROWS: [[f64; NR]; NU] = TARGET_U;
            },
        )
    } else {
        check_shape(&lqr.k, 1, nx, "lqr::K")?;
        let k = vector(&lqr.k.data, "lqr::K")?;
        let u_max = float(lqr.u_max[0], "lqr::U_MAX")?;
        check_shape(&reference.u, 1, nr, "lqr::TARGET_U")?;
        let target_u = vector(&reference.u.data, "lqr::TARGET_U")?;
        (
            quote! { f64 },
            quote! {
                /// One input.
                const NU: usize = 1;
                /// State feedback gain `K` (1 × NX): `u = ū − K (x − x̄)`.
                pub const K: [f64; NX] = #k;
                /// Actuator bound: the returned input satisfies `|u| ≤ U_MAX`.
                pub const U_MAX: f64 = #u_max;
                /// `U` (1 × NR): the input that holds the reference, `ū = U r`.
                pub const TARGET_U: [f64; NR] = #target_u;
                const K_ROWS: [[f64; NX]; NU] = [K];
                const U_MAX_BY_INPUT: [f64; NU] = [U_MAX];
                const TARGET_U_ROWS: [[f64; NR]; NU] = [TARGET_U];
            },
        )
    };
    let (rate_consts, u_prev_field, prev_of, rate_clamp, ok_prev, u_prev_from) = match rate {
        Some(delta) => {
            let rate = vector(delta, "lqr::RATE_MAX")?;
            let doc = if several {
                " Rate bounds per controller step, `Δ_r = input_rate_max_r · T`: the returned \
                 inputs satisfy `|u[r] − u_prev[r]| ≤ RATE_MAX[r]`."
            } else {
                " Rate bound per controller step, `Δ = input_rate_max · T`: the returned input \
                 satisfies `|u − u_prev| ≤ RATE_MAX[0]`."
            };
            let u_prev_doc = format!(
                " Input{s} applied over the last sample, `u(k−1)` ({inputs}); within {bound} \
                 (else the step answers `InvalidInput`).",
                s = if several { "s" } else { "" },
                bound = if several { "its bound" } else { "`±U_MAX`" },
            );
            (
                quote! {
                    #[doc = #doc]
                    pub const RATE_MAX: [f64; NU] = #rate;
                },
                quote! {
                    #[doc = #u_prev_doc]
                    pub u_prev: #u_type,
                },
                if several {
                    quote! { input.u_prev }
                } else {
                    quote! { [input.u_prev] }
                },
                quote! {
                    if !prev[r].is_nan() {
                        let p = super::clamp_input(prev[r], u_max);
                        let lo = (p - RATE_MAX[r]).max(-u_max);
                        let hi = (p + RATE_MAX[r]).min(u_max);
                        if v < lo {
                            v = lo;
                        } else if v > hi {
                            v = hi;
                        }
                    }
                },
                quote! {
                    for r in 0..NU {
                        ok &= prev[r].abs() <= U_MAX_BY_INPUT[r];
                    }
                },
                if several {
                    quote! { u_prev: u_prev.try_into().ok()?, }
                } else {
                    quote! {
                        u_prev: match u_prev {
                            &[u] => u,
                            _ => return None,
                        },
                    }
                },
            )
        }
        None => (
            TokenStream::new(),
            TokenStream::new(),
            quote! { [0.0; NU] },
            TokenStream::new(),
            TokenStream::new(),
            TokenStream::new(),
        ),
    };
    // the struct literal of `input`: `u_prev` read from the slice (rate bounds), else unused
    let (input_literal, unused_u_prev) = if rate.is_some() {
        (
            quote! { Input { x: x.try_into().ok()?, #u_prev_from reference } },
            TokenStream::new(),
        )
    } else {
        (
            quote! { Input { x: x.try_into().ok()?, reference } },
            quote! { let _ = u_prev; },
        )
    };
    let u_doc = if rate.is_some() {
        format!(
            " Input{} to apply now ({inputs}), within the input and rate bounds.",
            if several { "s" } else { "" }
        )
    } else {
        format!(
            " Input{} to apply now ({inputs}), within the input bounds.",
            if several { "s" } else { "" }
        )
    };
    let mut_ok = if rate.is_some() {
        quote! { mut }
    } else {
        TokenStream::new()
    };
    let (set_u, slice) = if several {
        (quote! { u }, quote! { &self.u })
    } else {
        (quote! { u[0] }, quote! { core::slice::from_ref(&self.u) })
    };
    let interface = interface_of(
        slice,
        quote! {
            const N_REFERENCE: usize = NR;

            fn input(x: &[f64], u_prev: &[f64], preview: &[f64]) -> Option<Input> {
                Self::tracking_input(x, u_prev, &[0.0; NR], preview)
            }

            fn tracking_input(x: &[f64], u_prev: &[f64], reference: &[f64], _preview: &[f64]) -> Option<Input> {
                let reference: [f64; NR] = reference.get(..NR)?.try_into().ok()?;
                #unused_u_prev
                Some(#input_literal)
            }
        },
        quote! {
            fn reachable(&self) -> bool {
                self.reachable
            }
        },
    );
    Ok(quote! {
        pub mod lqr {
            //! LQR baseline on the discrete prediction model, regulating to the steady state of
            //! the reference: `u = clamp(ū − K (x − x̄), ±U_MAX)` (and to within `RATE_MAX` of
            //! `u_prev` with rate bounds), `x̄ = TARGET_X·r`, `ū = TARGET_U·r`, `K` from the
            //! discrete algebraic Riccati equation (synth/MATH.md, "LQR", "References").
            use super::Status;

            /// Number of states.
            pub const NX: usize = #nx_lit;
            /// Referenced outputs, the entries of the reference.
            pub const NR: usize = #nr_lit;
            /// The referenced outputs, in the order of the reference.
            pub const REFERENCE_NAMES: [&str; NR] = [#(#names),*];
            /// `X` (NX × NR): the steady state that holds the referenced outputs at `r`,
            /// `x̄ = X r`.
            pub const TARGET_X: [[f64; NR]; NX] = #target_x;
            #consts
            #rate_consts

            /// What the controller measures at a sampling instant.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Input {
                #[doc = #x_doc]
                pub x: [f64; NX],
                #u_prev_field
                #[doc = #r_doc]
                pub reference: [f64; NR],
            }

            /// What one step returns.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Output {
                #[doc = #u_doc]
                pub u: #u_type,
                /// `Optimal`, or `InvalidInput` (then the input nearest 0 the bounds allow).
                pub status: Status,
                /// Whether `ū = TARGET_U·r` is within the input bounds: false when no bounded
                /// input holds the outputs at the reference (`u` is still bounded).
                pub reachable: bool,
            }

            /// The (stateless) LQR controller.
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Controller;

            impl Controller {
                /// A new controller.
                pub const fn new() -> Self {
                    Self
                }

                /// `u = ū − K (x − x̄)` clamped to the input bounds (and the rate bounds); NaN
                /// or an infinity in the input (or an overflow), or a `u_prev` outside its
                /// bound, gives `Status::InvalidInput` and the input nearest 0 within the
                /// bounds.
                pub fn step(&mut self, input: &Input) -> Output {
                    let prev: [f64; NU] = #prev_of;
                    let r = &input.reference;
                    let mut e = [0.0; NX];
                    for i in 0..NX {
                        let mut target = 0.0;
                        for k in 0..NR {
                            target += TARGET_X[i][k] * r[k];
                        }
                        e[i] = input.x[i] - target;
                    }
                    let mut u = [0.0; NU];
                    let mut reachable = true;
                    for j in 0..NU {
                        let mut steady = 0.0;
                        for k in 0..NR {
                            steady += TARGET_U_ROWS[j][k] * r[k];
                        }
                        reachable &= steady.abs() <= U_MAX_BY_INPUT[j];
                        let mut v = steady;
                        for i in 0..NX {
                            v -= K_ROWS[j][i] * e[i];
                        }
                        u[j] = v;
                    }
                    let #mut_ok ok = super::all_finite(&input.x)
                        && super::all_finite(r)
                        && super::all_finite(&u);
                    #ok_prev
                    if !ok {
                        u = [0.0; NU];
                    }
                    for r in 0..NU {
                        let u_max = U_MAX_BY_INPUT[r];
                        let #mut_ok v = super::clamp_input(u[r], u_max);
                        #rate_clamp
                        u[r] = v;
                    }
                    let _ = prev;
                    let status = if ok { Status::Optimal } else { Status::InvalidInput };
                    Output { u: #set_u, status, reachable }
                }
            }

            #interface
        }
    })
}

/// The `synth_runtime` interface of the `lqr` module, its answer's inputs read by `inputs`
/// (one input: a slice of the number; several: the array), its input built by `input_fn`
/// ([`state_only`] unless the input carries `u_prev`).
fn interface(inputs: TokenStream, input_fn: TokenStream) -> TokenStream {
    interface_of(inputs, input_fn, TokenStream::new())
}

/// [`interface`], `reachable` the `Decision` method of a tracking LQR (empty otherwise).
fn interface_of(inputs: TokenStream, input_fn: TokenStream, reachable: TokenStream) -> TokenStream {
    quote! {
        impl super::runtime::Controller for Controller {
            type Real = f64;
            type Input = Input;
            type Output = Output;
            const KIND: super::runtime::Kind = super::runtime::Kind::Lqr;
            const NX: usize = NX;
            const N_PREVIEW: usize = 0;
            const WEIGHT_NAMES: &'static [&'static str] = &[];

            #input_fn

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

            #reachable
        }
    }
}

/// `Controller::input` of an LQR whose input is the state alone.
fn state_only() -> TokenStream {
    quote! {
        fn input(x: &[f64], _u_prev: &[f64], _preview: &[f64]) -> Option<Input> {
            Some(Input { x: x.try_into().ok()? })
        }
    }
}

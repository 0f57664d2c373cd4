//! The emitted `c_api` module (`[codegen] c_api = true`): `extern "C"` functions over
//! `#[repr(C)]` structs for every controller of the module, the estimator and its wiring, as
//! the header `<name>.h` declares them (`crate::c_api`, which describes both halves). Written
//! in `f64`; the `f32` pass retypes it with the rest of the module.

use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;

use crate::c_api::{CApi, CController, camel};
use crate::literal::size;

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

/// `pub mod c_api { … }`.
pub fn module(api: &CApi) -> TokenStream {
    let p = &api.prefix;
    let layout_fn = ident(&format!("{p}_layout"));
    let header = format!(
        " The C API of this module, declared by `{p}.h` (which `synth build` writes beside it):"
    );
    let structs = api.structs();
    let layout_arms = structs.iter().enumerate().map(|(i, (_, rust))| {
        let ty = ident(rust);
        let (size_at, align_at) = (2 * i as u32, 2 * i as u32 + 1);
        quote! {
            #size_at => core::mem::size_of::<#ty>() as u32,
            #align_at => core::mem::align_of::<#ty>() as u32,
        }
    });
    let controllers = api.controllers.iter().map(|c| controller(api, c));
    let estimator = match &api.estimator {
        Some(e) => {
            let mut items = vec![estimator(api, e.words)];
            items.extend(api.controllers.iter().map(|c| feedback(api, c)));
            quote! { #(#items)* }
        }
        None => TokenStream::new(),
    };
    let nu = size(api.inputs.len());
    quote! {
        pub mod c_api {
            #![doc = #header]
            //! `extern "C"` functions over `#[repr(C)]` structs, every byte owned by the caller.
            //! A controller's state lives in caller memory as a [`Storage`] of 8-byte words: a
            //! tag that `init` writes, then the Rust value (a zeroed storage, or one of another
            //! controller, holds nothing and gives the flagged result). Each function calls the
            //! Rust `step` of the module, so NaN and invalid input behave exactly as there. The
            //! only `unsafe` code of the module is here: the storage read as the value it holds
            //! ([`Storage`]), and the `#[no_mangle]` of each function.
            use super::runtime::Decision as _;
            use super::Status;

            /// Number of inputs.
            pub const NU: usize = #nu;

            /// A status as the value of the C enum `<module>_status_t` (its order).
            pub const fn status_code(status: Status) -> i32 {
                match status {
                    Status::Optimal => 0,
                    Status::SoftConstraintsActive => 1,
                    Status::Infeasible => 2,
                    Status::IterationLimit => 3,
                    Status::InvalidInput => 4,
                }
            }

            /// One Rust value in caller-owned memory: `tag` (0 or another controller's until
            /// `init` writes this one's), then `W` words that hold the value. The size is
            /// checked at compile time to hold the value, the alignment to be enough.
            #[repr(C)]
            pub struct Storage<const W: usize> {
                tag: u64,
                words: [u64; W],
            }

            impl<const W: usize> Storage<W> {
                /// Whether a `T` fits: at most `8·W` bytes, aligned at most as `u64` (the words
                /// follow the 8-byte tag in a `repr(C)` struct aligned as `u64`).
                const fn fits<T>() -> bool {
                    core::mem::size_of::<T>() <= 8 * W
                        && core::mem::align_of::<T>() <= core::mem::align_of::<u64>()
                }

                /// Write `value` and `tag`. Sound: `fits` (checked at compile time) makes the
                /// words valid for a write of a `T`, aligned; the old contents are plain data
                /// (no `Drop`), overwritten.
                fn put<T>(&mut self, tag: u64, value: T) {
                    const {
                        if !Self::fits::<T>() {
                            panic!("a controller does not fit its C storage: regenerate the module and its header");
                        }
                    };
                    unsafe { (&raw mut self.words).cast::<T>().write(value) };
                    self.tag = tag;
                }

                /// The value `put` wrote with `tag`, or `None`. Sound: a tag is written only by
                /// `put` of the one type it stands for, so the words hold a valid `T` (`fits`),
                /// borrowed mutably through `self`.
                fn get<T>(&mut self, tag: u64) -> Option<&mut T> {
                    const {
                        if !Self::fits::<T>() {
                            panic!("a controller does not fit its C storage: regenerate the module and its header");
                        }
                    };
                    if self.tag != tag {
                        return None;
                    }
                    Some(unsafe { &mut *(&raw mut self.words).cast::<T>() })
                }
            }

            /// Copy as much of `from` as fits into `to`.
            fn copy(to: &mut [f64], from: &[f64]) {
                for (t, f) in to.iter_mut().zip(from) {
                    *t = *f;
                }
            }

            /// The size (`2i`) and alignment (`2i + 1`) of the C API's struct `i` as this build
            /// lays them out, 0 past the last: the header's `<module>_layout_ok()` compares them
            /// with the C compiler's.
            #[unsafe(no_mangle)]
            pub extern "C" fn #layout_fn(i: u32) -> u32 {
                match i {
                    #(#layout_arms)*
                    _ => 0,
                }
            }

            #(#controllers)*
            #estimator
        }
    }
}

/// The names of one controller's items.
struct Names {
    state: Ident,
    input: Ident,
    output: Ident,
    words: Ident,
    tag: Ident,
    module: Ident,
}

fn names(c: &CController) -> Names {
    let rust = camel(c.name);
    let upper = c.name.to_ascii_uppercase();
    Names {
        state: ident(&format!("{rust}State")),
        input: ident(&format!("{rust}Input")),
        output: ident(&format!("{rust}Output")),
        words: ident(&format!("{upper}_WORDS")),
        tag: ident(&format!("{upper}_TAG")),
        module: ident(c.name),
    }
}

/// The output struct's fields, the statements that fill them from a `Decision` `d` into
/// `out`, and the fields of the zero value.
fn output_fields(c: &CController) -> (TokenStream, TokenStream, TokenStream) {
    let m = ident(c.name);
    let (reachable, fill_reachable, zero_reachable) = if c.n_reference > 0 {
        (
            quote! {
                /// 1: the steady state of the reference is within the input bounds; 0: no
                /// bounded input holds it.
                pub reachable: i32,
            },
            quote! { out.reachable = i32::from(d.reachable()); },
            quote! { reachable: 0, },
        )
    } else {
        (TokenStream::new(), TokenStream::new(), TokenStream::new())
    };
    if c.lqr {
        return (
            quote! {
                /// The inputs to apply now, within their bounds.
                pub u: [f64; NU],
                /// A `<module>_status_t`.
                pub status: i32,
                #reachable
            },
            quote! {
                copy(&mut out.u, d.u());
                #fill_reachable
            },
            quote! { u: [0.0; NU], status: 0, #zero_reachable },
        );
    }
    let slack = if c.n_slack > 0 {
        quote! {
            /// Soft-bound violations, relative to their bounds.
            pub slack: [f64; super::#m::N_SLACK],
        }
    } else {
        TokenStream::new()
    };
    let (fill_slack, zero_slack) = if c.n_slack > 0 {
        (
            quote! { copy(&mut out.slack, d.slack()); },
            quote! { slack: [0.0; super::#m::N_SLACK], },
        )
    } else {
        (TokenStream::new(), TokenStream::new())
    };
    (
        quote! {
            /// The inputs to apply now, within their bounds.
            pub u: [f64; NU],
            /// The whole move sequence, move by move.
            pub moves: [f64; super::#m::N_MOVES],
            #slack
            /// The weights the step used.
            pub weights: [f64; super::#m::N_WEIGHTS],
            /// Solver iterations of the step, fallbacks included.
            pub iterations: u32,
            /// A `<module>_status_t`.
            pub status: i32,
            #reachable
        },
        quote! {
            copy(&mut out.u, d.u());
            copy(&mut out.moves, d.moves());
            #fill_slack
            copy(&mut out.weights, d.weights());
            out.iterations = d.iterations();
            #fill_reachable
        },
        quote! {
            u: [0.0; NU],
            moves: [0.0; super::#m::N_MOVES],
            #zero_slack
            weights: [0.0; super::#m::N_WEIGHTS],
            iterations: 0,
            status: 0,
            #zero_reachable
        },
    )
}

/// The input struct's fields, and the `input(x, u_prev, preview)` call of the trait from `i`.
fn input_fields(c: &CController) -> (TokenStream, TokenStream) {
    let m = ident(c.name);
    let u_prev = if c.u_prev {
        quote! {
            /// The inputs applied over the last period, `u(k−1)`.
            pub u_prev: [f64; NU],
        }
    } else {
        TokenStream::new()
    };
    let preview = if c.n_preview > 0 {
        quote! {
            /// The disturbance preview `w(k … k+Np−1)`, sample `i` of disturbance `q` at `i·ND + q`.
            pub preview: [f64; <super::#m::Controller as super::runtime::Controller>::N_PREVIEW],
        }
    } else {
        TokenStream::new()
    };
    let reference = if c.n_reference > 0 {
        quote! {
            /// The reference (`runtime::Controller::N_REFERENCE` numbers; with a reference
            /// preview, step by step).
            pub reference: [f64; <super::#m::Controller as super::runtime::Controller>::N_REFERENCE],
        }
    } else {
        TokenStream::new()
    };
    let u_arg = if c.u_prev {
        quote! { &i.u_prev }
    } else {
        quote! { &[] }
    };
    let w_arg = if c.n_preview > 0 {
        quote! { &i.preview }
    } else {
        quote! { &[] }
    };
    let make = if c.n_reference > 0 {
        quote! { <super::#m::Controller as super::runtime::Controller>::tracking_input(&i.x, #u_arg, &i.reference, #w_arg) }
    } else {
        quote! { <super::#m::Controller as super::runtime::Controller>::input(&i.x, #u_arg, #w_arg) }
    };
    (
        quote! {
            /// The state.
            pub x: [f64; super::#m::NX],
            #u_prev
            #reference
            #preview
        },
        make,
    )
}

/// One controller's structs and functions.
fn controller(api: &CApi, c: &CController) -> TokenStream {
    let p = &api.prefix;
    let Names {
        state,
        input,
        output,
        words,
        tag,
        module: m,
    } = names(c);
    let (words_lit, tag_lit) = (size(c.words), api.tag(c.name));
    let init = ident(&format!("{p}_{}_init", c.name));
    let reset = ident(&format!("{p}_{}_reset", c.name));
    let step = ident(&format!("{p}_{}_step", c.name));
    let (in_fields, make_input) = input_fields(c);
    let (out_fields, fill, zero) = output_fields(c);
    let n_preview_check = if c.n_preview > 0 {
        let n = size(c.n_preview);
        quote! {
            const _: () = if <super::#m::Controller as super::runtime::Controller>::N_PREVIEW != #n {
                panic!("the preview's length is not the header's");
            };
        }
    } else {
        quote! {
            const _: () = if <super::#m::Controller as super::runtime::Controller>::N_PREVIEW != 0 {
                panic!("the controller takes a preview the header does not have");
            };
        }
    };
    let n_reference_check = if c.n_reference > 0 {
        let n = size(c.n_reference);
        quote! {
            const _: () = if <super::#m::Controller as super::runtime::Controller>::N_REFERENCE != #n {
                panic!("the reference's length is not the header's");
            };
        }
    } else {
        TokenStream::new()
    };
    let n_preview_check = quote! { #n_preview_check #n_reference_check };
    let doc_state = format!(
        " `{p}_{}_t`: one `{}::Controller` in caller memory.",
        c.name, c.name
    );
    let doc_input = format!(" `{p}_{}_input_t`.", c.name);
    let doc_output = format!(" `{p}_{}_output_t`.", c.name);
    let scheduled = if c.scheduled {
        let schedule = ident(&format!("{p}_{}_schedule", c.name));
        let with = ident(&format!("{p}_{}_step_with_weights", c.name));
        quote! {
            /// The weights the fuzzy layer gives for `input` (`schedule`): 0, or −1 for a NULL.
            #[unsafe(no_mangle)]
            pub extern "C" fn #schedule(
                input: Option<&#input>,
                weights: Option<&mut [f64; super::#m::N_WEIGHTS]>,
            ) -> i32 {
                let (Some(i), Some(weights)) = (input, weights) else {
                    return -1;
                };
                let Some(rust_input) = #make_input else {
                    return -1;
                };
                *weights = super::#m::schedule(&rust_input);
                0
            }

            /// One step at the caller's weights (`step_with_weights`).
            #[unsafe(no_mangle)]
            pub extern "C" fn #with(
                controller: Option<&mut #state>,
                input: Option<&#input>,
                weights: Option<&[f64; super::#m::N_WEIGHTS]>,
                output: Option<&mut #output>,
            ) -> i32 {
                let controller = controller.and_then(|s| s.get::<super::#m::Controller>(#tag));
                let answer = match (controller, input, weights) {
                    (Some(c), Some(i), Some(w)) => {
                        #make_input.map(|rust_input| c.step_with_weights(&rust_input, w))
                    }
                    _ => None,
                };
                #output::write(answer.as_ref(), output)
            }
        }
    } else {
        TokenStream::new()
    };
    let doc_words = format!(
        " Words of the storage of `{}::Controller` (after the tag).",
        c.name
    );
    quote! {
        #[doc = #doc_words]
        pub const #words: usize = #words_lit;
        const #tag: u64 = #tag_lit;
        #n_preview_check

        #[doc = #doc_state]
        pub type #state = Storage<#words>;

        #[doc = #doc_input]
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #input {
            #in_fields
        }

        #[doc = #doc_output]
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #output {
            #out_fields
        }

        impl #output {
            /// `*out` = the answer (none: every number 0, `InvalidInput`); its status code.
            fn write(answer: Option<&super::#m::Output>, out: Option<&mut #output>) -> i32 {
                let status = answer.map_or(Status::InvalidInput, |d| d.status());
                if let Some(out) = out {
                    *out = #output::zeroed();
                    if let Some(d) = answer {
                        #fill
                    }
                    out.status = status_code(status);
                }
                status_code(status)
            }

            /// Every number 0, `InvalidInput`.
            const fn zeroed() -> Self {
                let mut out = #output { #zero };
                out.status = status_code(Status::InvalidInput);
                out
            }
        }

        /// Write a new controller into `*controller`.
        #[unsafe(no_mangle)]
        pub extern "C" fn #init(controller: Option<&mut #state>) {
            if let Some(s) = controller {
                s.put(#tag, super::#m::Controller::new());
            }
        }

        /// Forget the history (nothing when `init` did not write it).
        #[unsafe(no_mangle)]
        pub extern "C" fn #reset(controller: Option<&mut #state>) {
            if let Some(c) = controller.and_then(|s| s.get::<super::#m::Controller>(#tag)) {
                super::runtime::Controller::reset(c);
            }
        }

        /// One sampling instant (the Rust `step`); returns the status code.
        #[unsafe(no_mangle)]
        pub extern "C" fn #step(
            controller: Option<&mut #state>,
            input: Option<&#input>,
            output: Option<&mut #output>,
        ) -> i32 {
            let controller = controller.and_then(|s| s.get::<super::#m::Controller>(#tag));
            let answer = match (controller, input) {
                (Some(c), Some(i)) => {
                    #make_input.map(|rust_input| super::runtime::Controller::step(c, &rust_input))
                }
                _ => None,
            };
            #output::write(answer.as_ref(), output)
        }

        #scheduled
    }
}

/// The estimator's structs and functions.
fn estimator(api: &CApi, words: usize) -> TokenStream {
    let p = &api.prefix;
    let init = ident(&format!("{p}_estimator_init"));
    let reset = ident(&format!("{p}_estimator_reset"));
    let start_at = ident(&format!("{p}_estimator_start_at"));
    let update = ident(&format!("{p}_estimator_update"));
    let (words_lit, tag_lit) = (size(words), api.tag("estimator"));
    let doc_est_state = format!(" `{p}_estimator_t`: one `estimator::Estimator` in caller memory.");
    quote! {
        /// Words of the estimator's storage (after the tag).
        pub const ESTIMATOR_WORDS: usize = #words_lit;
        const ESTIMATOR_TAG: u64 = #tag_lit;

        #[doc = #doc_est_state]
        pub type EstimatorState = Storage<ESTIMATOR_WORDS>;

        /// `<module>_estimate_t`.
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Estimate {
            /// The estimate of the state now.
            pub x: [f64; super::estimator::NX],
            /// A `<module>_measurement_t`.
            pub measurement: i32,
        }

        /// A measurement outcome as the value of the C enum `<module>_measurement_t`.
        pub const fn measurement_code(m: super::estimator::Measurement) -> i32 {
            match m {
                super::estimator::Measurement::Used => 0,
                super::estimator::Measurement::Rejected => 1,
                super::estimator::Measurement::Restarted => 2,
            }
        }

        /// Write a new estimator (`x̂ = 0`) into `*estimator`.
        #[unsafe(no_mangle)]
        pub extern "C" fn #init(estimator: Option<&mut EstimatorState>) {
            if let Some(s) = estimator {
                s.put(ESTIMATOR_TAG, super::estimator::new());
            }
        }

        /// Start again from `x̂ = 0`.
        #[unsafe(no_mangle)]
        pub extern "C" fn #reset(estimator: Option<&mut EstimatorState>) {
            if let Some(e) = estimator.and_then(|s| s.get::<super::estimator::Estimator>(ESTIMATOR_TAG)) {
                e.reset();
            }
        }

        /// Start from the estimate `x` (`start_at`).
        #[unsafe(no_mangle)]
        pub extern "C" fn #start_at(
            estimator: Option<&mut EstimatorState>,
            x: Option<&[f64; super::estimator::NX]>,
        ) {
            let e = estimator.and_then(|s| s.get::<super::estimator::Estimator>(ESTIMATOR_TAG));
            if let (Some(e), Some(x)) = (e, x) {
                e.start_at(x);
            }
        }

        /// One period (`update`); returns the measurement code (−1: a NULL or no `init`,
        /// `*estimate` zeroed).
        #[unsafe(no_mangle)]
        pub extern "C" fn #update(
            estimator: Option<&mut EstimatorState>,
            y: Option<&[f64; super::estimator::NY]>,
            u_prev: Option<&[f64; super::estimator::NU]>,
            estimate: Option<&mut Estimate>,
        ) -> i32 {
            let e = estimator.and_then(|s| s.get::<super::estimator::Estimator>(ESTIMATOR_TAG));
            let (code, x) = match (e, y, u_prev) {
                (Some(e), Some(y), Some(u)) => {
                    let out = e.update(y, u);
                    (measurement_code(out.measurement), out.x)
                }
                _ => (-1, [0.0; super::estimator::NX]),
            };
            if let Some(estimate) = estimate {
                *estimate = Estimate { x, measurement: code };
            }
            code
        }
    }
}

/// The estimator wired to one controller: structs and functions.
fn feedback(api: &CApi, c: &CController) -> TokenStream {
    let p = &api.prefix;
    let Some(words) = c.feedback_words else {
        return TokenStream::new();
    };
    let Names {
        output, module: m, ..
    } = names(c);
    let rust = camel(c.name);
    let upper = c.name.to_ascii_uppercase();
    let state = ident(&format!("{rust}FeedbackState"));
    let input = ident(&format!("{rust}FeedbackInput"));
    let fb_output = ident(&format!("{rust}FeedbackOutput"));
    let words_name = ident(&format!("{upper}_FEEDBACK_WORDS"));
    let tag = ident(&format!("{upper}_FEEDBACK_TAG"));
    let (words_lit, tag_lit) = (size(words), api.tag(&format!("{}_feedback", c.name)));
    let init = ident(&format!("{p}_{}_feedback_init", c.name));
    let reset = ident(&format!("{p}_{}_feedback_reset", c.name));
    let step = ident(&format!("{p}_{}_feedback_step", c.name));
    let (preview, w_arg) = if c.n_preview > 0 {
        (
            quote! {
                /// The disturbance preview, as in the controller's input.
                pub preview: [f64; <super::#m::Controller as super::runtime::Controller>::N_PREVIEW],
            },
            quote! { &i.preview },
        )
    } else {
        (TokenStream::new(), quote! { &[] })
    };
    let (reference, step_call) = if c.n_reference > 0 {
        (
            quote! {
                /// The reference, as in the controller's input.
                pub reference: [f64; <super::#m::Controller as super::runtime::Controller>::N_REFERENCE],
            },
            quote! { f.step_tracking(&i.y, &i.reference, #w_arg) },
        )
    } else {
        (TokenStream::new(), quote! { f.step(&i.y, #w_arg) })
    };
    let doc_state = format!(
        " `{p}_{}_feedback_t`: `estimator::Feedback<{}::Controller>` in caller memory.",
        c.name, c.name
    );
    quote! {
        /// Words of the storage of the estimator wired to the controller (after the tag).
        pub const #words_name: usize = #words_lit;
        const #tag: u64 = #tag_lit;

        #[doc = #doc_state]
        pub type #state = Storage<#words_name>;

        /// The measurements (and the preview) of one period.
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #input {
            /// The measurements that arrive now.
            pub y: [f64; super::estimator::NY],
            #reference
            #preview
        }

        /// What one period returns.
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #fb_output {
            /// The inputs to apply now.
            pub u: [f64; NU],
            /// The state estimate the controller saw.
            pub x: [f64; super::estimator::NX],
            /// The controller's answer.
            pub controller: #output,
            /// A `<module>_status_t`.
            pub status: i32,
            /// A `<module>_measurement_t`.
            pub measurement: i32,
        }

        /// Write a new estimator and controller, wired, into `*feedback`.
        #[unsafe(no_mangle)]
        pub extern "C" fn #init(feedback: Option<&mut #state>) {
            if let Some(s) = feedback {
                s.put(#tag, super::estimator::feedback(super::#m::Controller::new()));
            }
        }

        /// Forget everything: the estimate, the warm start, the last inputs.
        #[unsafe(no_mangle)]
        pub extern "C" fn #reset(feedback: Option<&mut #state>) {
            let f = feedback.and_then(|s| s.get::<super::estimator::Feedback<super::#m::Controller>>(#tag));
            if let Some(f) = f {
                f.reset();
            }
        }

        /// One period (`Feedback::step`); returns the status code.
        #[unsafe(no_mangle)]
        pub extern "C" fn #step(
            feedback: Option<&mut #state>,
            input: Option<&#input>,
            output: Option<&mut #fb_output>,
        ) -> i32 {
            let f = feedback.and_then(|s| s.get::<super::estimator::Feedback<super::#m::Controller>>(#tag));
            let (Some(f), Some(i)) = (f, input) else {
                if let Some(out) = output {
                    *out = #fb_output {
                        u: [0.0; NU],
                        x: [0.0; super::estimator::NX],
                        controller: #output::zeroed(),
                        status: status_code(Status::InvalidInput),
                        measurement: -1,
                    };
                }
                return status_code(Status::InvalidInput);
            };
            let answer = #step_call;
            if let Some(out) = output {
                let mut controller = #output::zeroed();
                #output::write(answer.controller.as_ref(), Some(&mut controller));
                *out = #fb_output {
                    u: answer.u,
                    x: answer.x,
                    controller,
                    status: status_code(answer.status),
                    measurement: measurement_code(answer.measurement),
                };
            }
            status_code(answer.status)
        }
    }
}

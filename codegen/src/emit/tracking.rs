//! References in the emitted MPC modules (`[mpc.cost] reference`; synth/MATH.md,
//! "References"): the `Input::reference` field and its checks, the steady-state maps in
//! `shared` (`NR`, `REFERENCE_NAMES`, `TARGET_X`, `TARGET_U`), the reference's part of each
//! controller's gradient (`FR` or `FR_BASIS`), and `Output::reachable`.
//!
//! A module without references is emitted exactly as before: everything here is added only
//! when the IR has a reference. The run-time templates stay those of regulation; for a
//! design with references their syntax tree is extended, not rewritten — every `Output`
//! literal gains `reachable: true`, the gradient functions (`gradient`, `gradient_basis`)
//! gain the call `add_reference_to_gradient` before they return, each public `step` becomes
//! a wrapper that sets `reachable` from the input after the step of the template, and the
//! `synth_runtime::Controller` impl gains `N_REFERENCE` and `tracking_input`.

use proc_macro2::TokenStream;
use quote::quote;
use syn::visit_mut::VisitMut;

use crate::error::CodegenError;
use crate::ir::{DiscreteModel, FixedCost, Matrix, MpcIr, ReferenceIr};
use crate::literal::{matrix, size, stacked, vector};

/// The reference of `m`, or an error naming the item that needs one.
fn reference<'a>(m: &'a MpcIr, what: &str) -> Result<&'a ReferenceIr, CodegenError> {
    m.reference
        .as_ref()
        .ok_or_else(|| CodegenError::Invalid(format!("{what}: the controller has no reference")))
}

/// The `Input` field of the reference, its type, and the documentation of both.
pub fn input_field(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let r = reference(m, "shared::Input::reference")?;
    let names = crate::ir::Signal::describe_all(&r.signals);
    if r.preview {
        let doc = format!(
            " The reference of each referenced output ({names}; `REFERENCE_NAMES`) at every \
             prediction step, `r(k) … r(k+Np−1)`: `reference[j][i]` is output `i` at step \
             `k + j` (0 is regulation). The output of cost step `s` is weighed from the steady \
             state of sample `min(s, NP − 1)`, move `i` from that of sample `i`."
        );
        Ok(quote! {
            #[doc = #doc]
            pub reference: [[f64; NR]; NP],
        })
    } else {
        let doc = format!(
            " The reference of each referenced output ({names}; `REFERENCE_NAMES`), held \
             over the horizon (0 is regulation)."
        );
        Ok(quote! {
            #[doc = #doc]
            pub reference: [f64; NR],
        })
    }
}

/// The terms the input checks gain: `(finite, within the limit)`.
pub fn input_checks(m: &MpcIr) -> Result<(TokenStream, TokenStream), CodegenError> {
    let r = reference(m, "shared::input_finite")?;
    Ok(if r.preview {
        (
            quote! { && input.reference.iter().all(super::all_finite) },
            quote! { && input.reference.iter().all(|r| all_within(r, limit)) },
        )
    } else {
        (
            quote! { && super::all_finite(&input.reference) },
            quote! { && all_within(&input.reference, limit) },
        )
    })
}

/// The zero reference of `input_from` (`runtime::Controller::input`: regulation).
pub fn zero(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let r = reference(m, "shared::input_from")?;
    Ok(if r.preview {
        quote! { reference: [[0.0; NR]; NP], }
    } else {
        quote! { reference: [0.0; NR], }
    })
}

/// `shared`'s items of the reference: the sizes, names and steady-state maps, `reachable`,
/// `reference_numbers` (the reference as one array) and `tracking_input_from`.
pub fn shared_items(m: &MpcIr, model: &DiscreteModel) -> Result<TokenStream, CodegenError> {
    let r = reference(m, "shared")?;
    let (nr, nx, nu) = (r.nr(), m.nx, m.n_inputs);
    let nr_lit = size(nr);
    let n_reference = size(r.samples(m.np));
    let names: Vec<&str> = r.signals.iter().map(|s| s.name.as_str()).collect();
    let x = matrix(&r.x, nx, nr, "shared::TARGET_X")?;
    let states = crate::ir::Signal::names(&model.states);
    let (u_type, u, within) = if nu == 1 {
        (
            quote! { [f64; NR] },
            vector(&r.u.data, "shared::TARGET_U")?,
            quote! {
                let mut u = 0.0;
                for i in 0..NR {
                    u += TARGET_U[i] * r[i];
                }
                u.abs() <= U_MAX
            },
        )
    } else {
        (
            quote! { [[f64; NR]; NU] },
            matrix(&r.u, nu, nr, "shared::TARGET_U")?,
            quote! {
                let mut ok = true;
                for j in 0..NU {
                    let mut u = 0.0;
                    for i in 0..NR {
                        u += TARGET_U[j][i] * r[i];
                    }
                    ok &= u.abs() <= U_MAX[j];
                }
                ok
            },
        )
    };
    let x_doc = format!(
        " `X` (NX × NR): the steady state that holds the referenced outputs at `r` is \
         `x̄ = X r` (states {states})."
    );
    let u_doc = if nu == 1 {
        " `U` (1 × NR): the input that holds it, `ū = U r`."
    } else {
        " `U` (NU × NR): the inputs that hold it, `ū = U r`."
    };
    let (samples, numbers, fill) = if r.preview {
        (
            quote! { input.reference.iter() },
            quote! {
                /// The reference as one array, step by step (`reference[j][i]` at `j·NR + i`).
                pub(super) fn reference_numbers(input: &Input) -> Option<&[f64; N_REFERENCE]> {
                    input.reference.as_flattened().try_into().ok()
                }
            },
            quote! {
                for (slot, from) in input.reference.iter_mut().zip(numbers.chunks_exact(NR)) {
                    *slot = from.try_into().ok()?;
                }
            },
        )
    } else {
        (
            quote! { core::slice::from_ref(&input.reference).iter() },
            quote! {
                /// The reference as one array.
                pub(super) fn reference_numbers(input: &Input) -> Option<&[f64; N_REFERENCE]> {
                    Some(&input.reference)
                }
            },
            quote! {
                input.reference = numbers.try_into().ok()?;
            },
        )
    };
    let n_doc = if r.preview {
        " Numbers of the reference, `NP·NR` (every prediction step's)."
    } else {
        " Numbers of the reference, `NR` (held over the horizon)."
    };
    Ok(quote! {
        /// Referenced outputs (`[mpc.cost] reference`), the entries of the reference.
        pub const NR: usize = #nr_lit;
        #[doc = #n_doc]
        pub const N_REFERENCE: usize = #n_reference;
        /// The referenced outputs, in the order of the reference.
        pub const REFERENCE_NAMES: [&str; NR] = [#(#names),*];
        #[doc = #x_doc]
        pub const TARGET_X: [[f64; NR]; NX] = #x;
        #[doc = #u_doc]
        pub const TARGET_U: #u_type = #u;

        /// Whether the steady state of every reference of `input` is within the input bounds:
        /// `|Σ_i TARGET_U[r][i]·reference[i]| ≤ U_MAX[r]` for every input `r` (false for NaN).
        pub(super) fn reachable(input: &Input) -> bool {
            let mut ok = true;
            for r in #samples {
                ok &= steady_input_within(r);
            }
            ok
        }

        /// Whether `ū = U r` of one reference `r` is within the input bounds.
        fn steady_input_within(r: &[f64; NR]) -> bool {
            #within
        }

        #numbers

        /// The input from slices with a reference (`runtime::Controller::tracking_input`): as
        /// `input_from`, and the first `N_REFERENCE` numbers of `reference`.
        pub(super) fn tracking_input_from(
            x: &[f64],
            u_prev: &[f64],
            reference: &[f64],
            preview: &[f64],
        ) -> Option<Input> {
            let mut input = input_from(x, u_prev, preview)?;
            let numbers = reference.get(..N_REFERENCE)?;
            #fill
            Some(input)
        }
    })
}

/// Every `Output { … }` struct literal of `logic` (the `shared` templates' `finish` and
/// `passive`) gains `reachable: true` — the step sets it from its input afterwards — and the
/// `runtime::Decision` impl of `Output` gains `reachable`.
pub fn flag_outputs(logic: TokenStream) -> Result<TokenStream, CodegenError> {
    let mut file: syn::File =
        syn::parse2(logic).map_err(|e| CodegenError::Syntax(e.to_string()))?;
    let mut pass = Literals { added: 0 };
    pass.visit_file_mut(&mut file);
    if pass.added == 0 {
        return Err(CodegenError::Invalid(
            "shared: no `Output` literal to flag with `reachable`".into(),
        ));
    }
    let method: syn::ImplItem = syn::parse_quote! {
        fn reachable(&self) -> bool {
            self.reachable
        }
    };
    add_to_impl(&mut file, "Decision", "Output", vec![method])?;
    let (attrs, items) = (&file.attrs, &file.items);
    Ok(quote! {
        #(#attrs)*
        #(#items)*
    })
}

/// Adds `reachable: true` to every `Output { … }` literal without a base.
struct Literals {
    added: usize,
}

impl VisitMut for Literals {
    fn visit_expr_struct_mut(&mut self, e: &mut syn::ExprStruct) {
        syn::visit_mut::visit_expr_struct_mut(self, e);
        let is_output = e.path.is_ident("Output");
        let has = e.fields.iter().any(|f| match &f.member {
            syn::Member::Named(n) => n == "reachable",
            syn::Member::Unnamed(_) => false,
        });
        if is_output && !has && e.rest.is_none() {
            e.fields.push(syn::parse_quote! { reachable: true });
            self.added += 1;
        }
    }
}

/// Push `items` into the `impl <…Trait…> for <ty>` of `file` whose trait path ends in
/// `trait_name` (a trait impl; its generic arguments ignored).
fn add_to_impl(
    file: &mut syn::File,
    trait_name: &str,
    ty: &str,
    items: Vec<syn::ImplItem>,
) -> Result<(), CodegenError> {
    for item in &mut file.items {
        let syn::Item::Impl(imp) = item else { continue };
        let Some((path, _)) = &imp.trait_ else {
            continue;
        };
        let named = path.segments.last().is_some_and(|s| s.ident == trait_name);
        if named && type_is(&imp.self_ty, ty) {
            imp.items.extend(items);
            return Ok(());
        }
    }
    Err(CodegenError::Invalid(format!(
        "template: no `impl {trait_name} for {ty}` to extend"
    )))
}

fn type_is(t: &syn::Type, name: &str) -> bool {
    matches!(t, syn::Type::Path(p) if p.qself.is_none() && p.path.is_ident(name))
}

/// The reference's part of a fixed-weight controller's gradient: `FR = Σ q_k Fr_k` and
/// `add_reference_to_gradient` (rows `0..GRADIENT_SPAN`, which cover `FR`'s: the lowering
/// counts it).
pub fn fixed_items(m: &MpcIr, cost: &FixedCost) -> Result<TokenStream, CodegenError> {
    let r = reference(m, "FR")?;
    let fr = cost.fr.as_ref().ok_or_else(|| {
        CodegenError::Invalid(format!("{}: a reference without FR", m.module_name()))
    })?;
    let fr = matrix(
        fr,
        m.n_var,
        r.samples(m.np),
        &format!("{}::FR", m.module_name()),
    )?;
    Ok(quote! {
        /// Reference-to-gradient map `Σ q_k Fr_k` at the nominal weights (its slack rows are
        /// zero): `f` gains `FR·r`.
        pub const FR: [[f64; N_REFERENCE]; N_VAR] = #fr;

        /// `f += FR·r`, over the rows `0..GRADIENT_SPAN`.
        fn add_reference_to_gradient(f: &mut [f64; N_VAR], input: &Input) {
            if let Some(r) = reference_numbers(input) {
                qp::add_leading_rows_times(&FR, r, f, GRADIENT_SPAN);
            }
        }
    })
}

/// The reference's part of a scheduled controller's gradient: `FR_BASIS` (one `Fr_k` per
/// weight) and `add_reference_to_gradient` (rows `0..GRADIENT_SPANS[k]`).
pub fn scheduled_items(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let r = reference(m, "FR_BASIS")?;
    let labelled: Vec<(&Matrix, String)> = r
        .fr_basis
        .iter()
        .zip(&m.weight_names)
        .map(|(b, w)| (b, format!("{}::FR_BASIS[{w}]", m.module_name())))
        .collect();
    if labelled.len() != m.weight_names.len() {
        return Err(CodegenError::Invalid(format!(
            "{}: {} reference bases for {} weights",
            m.module_name(),
            r.fr_basis.len(),
            m.weight_names.len()
        )));
    }
    let fr = stacked(&labelled, m.n_var, r.samples(m.np))?;
    Ok(quote! {
        /// Reference-to-gradient bases `Fr_k`, in weight order (their slack rows are zero):
        /// `f` gains `Σ q_k Fr_k·r`.
        pub const FR_BASIS: [[[f64; N_REFERENCE]; N_VAR]; N_WEIGHTS] = #fr;

        /// `g += Fr_k·r` for weight `k`, over the rows `0..GRADIENT_SPANS[k]`.
        fn add_reference_to_gradient(g: &mut [f64; N_VAR], k: usize, input: &Input) {
            if let (Some(fr), Some(&span), Some(r)) =
                (FR_BASIS.get(k), GRADIENT_SPANS.get(k), reference_numbers(input))
            {
                qp::add_leading_rows_times(fr, r, g, span);
            }
        }
    })
}

/// A controller template `logic` (after its overlays) for a design with references: the
/// gradient function `gradient_fn` adds the reference's part before it returns (`hook`, a
/// statement), each public step sets `Output::reachable` from its input, and the
/// `runtime::Controller` impl takes the reference.
pub fn controller_logic(
    logic: TokenStream,
    gradient_fn: &str,
    hook: TokenStream,
) -> Result<TokenStream, CodegenError> {
    let mut file: syn::File =
        syn::parse2(logic).map_err(|e| CodegenError::Syntax(e.to_string()))?;
    let hook: syn::Stmt = syn::parse2(hook).map_err(|e| CodegenError::Syntax(e.to_string()))?;
    let mut hooked = false;
    for item in &mut file.items {
        if let syn::Item::Fn(f) = item
            && f.sig.ident == gradient_fn
        {
            let at = match f.block.stmts.last() {
                Some(syn::Stmt::Expr(_, None)) => f.block.stmts.len() - 1,
                _ => {
                    return Err(CodegenError::Invalid(format!(
                        "template: `{gradient_fn}` does not end in the gradient it returns"
                    )));
                }
            };
            f.block.stmts.insert(at, hook.clone());
            hooked = true;
        }
    }
    if !hooked {
        return Err(CodegenError::Invalid(format!(
            "template: no `{gradient_fn}` to add the reference to"
        )));
    }
    wrap_steps(&mut file)?;
    let items: Vec<syn::ImplItem> = vec![
        syn::parse_quote! { const N_REFERENCE: usize = N_REFERENCE; },
        syn::parse_quote! {
            fn tracking_input(x: &[f64], u_prev: &[f64], reference: &[f64], preview: &[f64]) -> Option<Input> {
                tracking_input_from(x, u_prev, reference, preview)
            }
        },
    ];
    add_to_impl(&mut file, "Controller", "Controller", items)?;
    let (attrs, items) = (&file.attrs, &file.items);
    Ok(quote! {
        #(#attrs)*
        #(#items)*
    })
}

/// In the inherent `impl Controller`, each public `step` and `step_with_weights` becomes
/// private as `template_step…`, and a public wrapper of the same name, docs and signature
/// calls it and sets `reachable`.
fn wrap_steps(file: &mut syn::File) -> Result<(), CodegenError> {
    let mut wrapped = 0;
    for item in &mut file.items {
        let syn::Item::Impl(imp) = item else { continue };
        if imp.trait_.is_some() || !type_is(&imp.self_ty, "Controller") {
            continue;
        }
        let mut wrappers = Vec::new();
        for it in &mut imp.items {
            let syn::ImplItem::Fn(f) = it else { continue };
            let name = f.sig.ident.to_string();
            if !matches!(f.vis, syn::Visibility::Public(_))
                || !(name == "step" || name == "step_with_weights")
            {
                continue;
            }
            let inner = syn::Ident::new(&format!("template_{name}"), f.sig.ident.span());
            let mut wrapper = f.clone();
            let args: Vec<syn::Ident> = f
                .sig
                .inputs
                .iter()
                .filter_map(|a| match a {
                    syn::FnArg::Typed(t) => match &*t.pat {
                        syn::Pat::Ident(i) => Some(i.ident.clone()),
                        _ => None,
                    },
                    syn::FnArg::Receiver(_) => None,
                })
                .collect();
            wrapper.attrs.push(syn::parse_quote! {
                #[doc = ""]
            });
            wrapper.attrs.push(syn::parse_quote! {
                #[doc = " `reachable`: whether the steady state of `input.reference` is within the input"]
            });
            wrapper.attrs.push(syn::parse_quote! {
                #[doc = " bounds (`shared::reachable`; false also for a reference that is not finite)."]
            });
            wrapper.block = syn::parse_quote! {{
                let mut out = self.#inner(#(#args),*);
                out.reachable = reachable(input);
                out
            }};
            f.sig.ident = inner;
            f.vis = syn::Visibility::Inherited;
            f.attrs = vec![syn::parse_quote! {
                #[doc = " The template's step, before `reachable` is set."]
            }];
            wrappers.push(syn::ImplItem::Fn(wrapper));
        }
        wrapped += wrappers.len();
        imp.items.extend(wrappers);
    }
    if wrapped == 0 {
        return Err(CodegenError::Invalid(
            "template: no public step to wrap".into(),
        ));
    }
    Ok(())
}

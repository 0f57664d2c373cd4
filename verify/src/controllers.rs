//! The controllers a closed-loop run can drive: passive, the reference MPC
//! (clarabel), and the generated modules, adapted by [`adapt!`](crate::adapt)
//! to one object-safe [`Controller`] trait and called exactly as an embedding
//! crate calls them (`codegen/API.md`).

use serde::Serialize;

pub use verify_reference::kind::{ControllerKind, Status};

/// What a controller sees at a sampling instant.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// Measured state x(k).
    pub x: &'a [f64],
    /// Force applied over the last sample, u(k−1), N.
    pub u_prev: f64,
    /// Road velocity preview `w(k … k+Np−1)` (always filled; used when the spec has preview).
    pub preview: &'a [f64],
}

/// What a controller answered.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decision {
    /// Force to apply now, N.
    pub u: f64,
    /// Why.
    pub status: Status,
    /// QP iterations (0 for passive and LQR).
    pub iterations: u32,
    /// Weights used, `[q1 … qN, qu, qdu]` (empty for passive and LQR).
    pub weights: Vec<f64>,
    /// Whole move sequence, N (empty for passive and LQR).
    pub moves: Vec<f64>,
    /// Slacks (empty for passive and LQR).
    pub slack: Vec<f64>,
}

impl Decision {
    /// A plain force with no QP behind it.
    pub fn force(u: f64, status: Status) -> Self {
        Decision {
            u,
            status,
            iterations: 0,
            weights: Vec::new(),
            moves: Vec::new(),
            slack: Vec::new(),
        }
    }
}

/// A controller driven by the closed-loop simulator.
pub trait Controller {
    /// Which controller this is.
    fn kind(&self) -> ControllerKind;
    /// Names of the weights it reports (`q1 …, qu, qdu`; empty without a QP).
    fn weight_names(&self) -> Vec<String>;
    /// Forget all history (warm start, previous working set).
    fn reset(&mut self);
    /// One sampling instant.
    fn step(&mut self, m: &Measurement<'_>) -> Decision;
}

/// The passive suspension: u = 0.
#[derive(Debug, Clone, Copy, Default)]
pub struct Passive;

impl Controller for Passive {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Passive
    }
    fn weight_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn reset(&mut self) {}
    fn step(&mut self, _: &Measurement<'_>) -> Decision {
        Decision::force(0.0, Status::Optimal)
    }
}

/// The float type of a generated module (`[codegen] precision`): the simulator works in
/// `f64` and rounds what it hands an `f32` controller to the nearest `f32`.
pub trait Real: Copy {
    /// `x` rounded to this type.
    fn from_f64(x: f64) -> Self;
    /// This value as `f64` (exact).
    fn to_f64(self) -> f64;
}

impl Real for f64 {
    fn from_f64(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

/// Copy a slice into a fixed array of the module's float type when the length fits (the
/// adapters never panic).
pub fn to_array<T: Real, const N: usize>(v: &[f64]) -> Option<[T; N]> {
    let v: &[f64; N] = v.try_into().ok()?;
    Some(v.map(T::from_f64))
}

/// [`to_array`] into the float type of `_like` (for an array the module may not use, such as
/// the preview of a module without road preview, whose type nothing else fixes).
pub fn to_array_like<T: Real, const N: usize, const M: usize>(
    _like: &Option<[T; N]>,
    v: &[f64],
) -> Option<[T; M]> {
    to_array(v)
}

/// A module's values as `f64`.
pub fn to_f64s<T: Real>(v: &[T]) -> Vec<f64> {
    v.iter().map(|x| x.to_f64()).collect()
}

/// Adapt one generated spec module to [`Controller`]s.
///
/// `adapt!(generated::vehicle { lqr, mpc(preview), tsfo_mpc(preview) })` lists the
/// controllers the module has; `(preview)` marks an MPC module whose `Input` has
/// the road preview (a wrong flag does not compile). Evaluates to
/// `Vec<Box<dyn Controller>>`.
#[macro_export]
macro_rules! adapt {
    ($($m:ident)::+ { $($rest:tt)* }) => {
        $crate::adapt!(@each [$($m)::+] $($rest)*)
    };
    (@each $path:tt $($sub:ident $(($flag:ident))?),* $(,)?) => {{
        let mut list: ::std::vec::Vec<::std::boxed::Box<dyn $crate::controllers::Controller>> =
            ::std::vec::Vec::new();
        $( list.push($crate::adapt!(@$sub $path $($flag)?)); )*
        list
    }};
    (@status [$($m:ident)::+] $s:expr) => {{
        use $($m)::+::Status as S;
        use $crate::controllers::Status as V;
        match $s {
            S::Optimal => V::Optimal,
            S::SoftConstraintsActive => V::SoftConstraintsActive,
            S::Infeasible => V::Infeasible,
            S::IterationLimit => V::IterationLimit,
            S::InvalidInput => V::InvalidInput,
        }
    }};
    (@lqr [$($m:ident)::+]) => {{
        struct Adapter($($m)::+::lqr::Controller);
        impl $crate::controllers::Controller for Adapter {
            fn kind(&self) -> $crate::controllers::ControllerKind {
                $crate::controllers::ControllerKind::Lqr
            }
            fn weight_names(&self) -> ::std::vec::Vec<::std::string::String> {
                ::std::vec::Vec::new()
            }
            fn reset(&mut self) {
                self.0 = $($m)::+::lqr::Controller::new();
            }
            fn step(&mut self, m: &$crate::controllers::Measurement<'_>) -> $crate::controllers::Decision {
                use $crate::controllers::{to_array, Decision, Status};
                let Some(x) = to_array::<_, { $($m)::+::lqr::NX }>(m.x) else {
                    return Decision::force(0.0, Status::InvalidInput);
                };
                let out = self.0.step(&$($m)::+::lqr::Input { x });
                Decision::force($crate::controllers::Real::to_f64(out.u), $crate::adapt!(@status [$($m)::+] out.status))
            }
        }
        ::std::boxed::Box::new(Adapter($($m)::+::lqr::Controller::new()))
            as ::std::boxed::Box<dyn $crate::controllers::Controller>
    }};
    (@mpc [$($m:ident)::+] $($flag:ident)?) => {
        $crate::adapt!(@qp mpc Mpc [$($m)::+] $($flag)?)
    };
    (@tsfo_mpc [$($m:ident)::+] $($flag:ident)?) => {
        $crate::adapt!(@qp tsfo_mpc TsfoMpc [$($m)::+] $($flag)?)
    };
    (@input $sub:ident [$($m:ident)::+] $x:ident $u:expr, $w:ident) => {
        $($m)::+::$sub::Input { x: $x, u_prev: $u }
    };
    (@input $sub:ident [$($m:ident)::+] $x:ident $u:expr, $w:ident preview) => {
        $($m)::+::$sub::Input { x: $x, u_prev: $u, preview: $w }
    };
    (@qp $sub:ident $kind:ident [$($m:ident)::+] $($flag:ident)?) => {{
        struct Adapter($($m)::+::$sub::Controller);
        impl $crate::controllers::Controller for Adapter {
            fn kind(&self) -> $crate::controllers::ControllerKind {
                $crate::controllers::ControllerKind::$kind
            }
            fn weight_names(&self) -> ::std::vec::Vec<::std::string::String> {
                $($m)::+::$sub::WEIGHT_NAMES.iter().map(|s| s.to_string()).collect()
            }
            fn reset(&mut self) {
                self.0.reset();
            }
            #[allow(unused_variables)]
            fn step(&mut self, m: &$crate::controllers::Measurement<'_>) -> $crate::controllers::Decision {
                use $crate::controllers::{to_array, to_array_like, to_f64s, Decision, Real, Status};
                use $($m)::+::$sub as module;
                let x = to_array::<_, { module::NX }>(m.x);
                let w = m.preview.get(..module::NP).and_then(|w| to_array_like::<_, _, { module::NP }>(&x, w));
                let (Some(x), Some(w)) = (x, w) else {
                    return Decision::force(0.0, Status::InvalidInput);
                };
                let input = $crate::adapt!(@input $sub [$($m)::+] x Real::from_f64(m.u_prev), w $($flag)?);
                let out = self.0.step(&input);
                Decision {
                    u: out.u.to_f64(),
                    status: $crate::adapt!(@status [$($m)::+] out.status),
                    iterations: out.iterations,
                    weights: to_f64s(&out.weights),
                    moves: to_f64s(&out.moves),
                    slack: to_f64s(&out.slack),
                }
            }
        }
        ::std::boxed::Box::new(Adapter($($m)::+::$sub::Controller::new()))
            as ::std::boxed::Box<dyn $crate::controllers::Controller>
    }};
    // The ablation of the fuzzy layer: the module's `tsfo_mpc` through `step_with_weights`,
    // the weights fixed at what `schedule` gives at rest (x = 0, u_prev = 0, no preview).
    (@tsfo_fixed [$($m:ident)::+] $($flag:ident)?) => {{
        use $($m)::+::tsfo_mpc as module;
        struct Adapter(module::Controller, ::std::vec::Vec<f64>);
        impl $crate::controllers::Controller for Adapter {
            fn kind(&self) -> $crate::controllers::ControllerKind {
                $crate::controllers::ControllerKind::TsfoFixed
            }
            fn weight_names(&self) -> ::std::vec::Vec<::std::string::String> {
                module::WEIGHT_NAMES.iter().map(|s| s.to_string()).collect()
            }
            fn reset(&mut self) {
                self.0.reset();
            }
            #[allow(unused_variables)]
            fn step(&mut self, m: &$crate::controllers::Measurement<'_>) -> $crate::controllers::Decision {
                use $crate::controllers::{to_array, to_array_like, to_f64s, Decision, Real, Status};
                let x = to_array::<_, { module::NX }>(m.x);
                let w = m.preview.get(..module::NP).and_then(|w| to_array_like::<_, _, { module::NP }>(&x, w));
                let (Some(x), Some(w)) = (x, w) else {
                    return Decision::force(0.0, Status::InvalidInput);
                };
                let Some(weights) = to_array::<_, { module::N_WEIGHTS }>(&self.1) else {
                    return Decision::force(0.0, Status::InvalidInput);
                };
                let input = $crate::adapt!(@input tsfo_mpc [$($m)::+] x Real::from_f64(m.u_prev), w $($flag)?);
                let out = self.0.step_with_weights(&input, &weights);
                Decision {
                    u: out.u.to_f64(),
                    status: $crate::adapt!(@status [$($m)::+] out.status),
                    iterations: out.iterations,
                    weights: to_f64s(&out.weights),
                    moves: to_f64s(&out.moves),
                    slack: to_f64s(&out.slack),
                }
            }
        }
        let rest = {
            use $crate::controllers::{to_array, to_array_like, to_f64s, Real};
            let zeros = [0.0; module::NX + module::NP];
            let x = to_array::<_, { module::NX }>(&zeros[..module::NX]);
            let w = to_array_like::<_, _, { module::NP }>(&x, &zeros[module::NX..]);
            match (x, w) {
                #[allow(unused_variables)]
                (Some(x), Some(w)) => {
                    let input = $crate::adapt!(@input tsfo_mpc [$($m)::+] x Real::from_f64(0.0), w $($flag)?);
                    Some(to_f64s(&module::schedule(&input)))
                }
                _ => None,
            }
        };
        rest.map(|weights| {
            ::std::boxed::Box::new(Adapter(module::Controller::new(), weights))
                as ::std::boxed::Box<dyn $crate::controllers::Controller>
        })
    }};
}

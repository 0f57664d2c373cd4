//! Every shipped spec's module emitted with `[codegen] runtime = "inline"`: each carries its
//! own copy of the run time and depends on nothing (this crate has no dependency). Its
//! tests hold every controller equal, bit for bit, to the crate form in `generated`.
#![no_std]
#![allow(missing_docs)]

include!(concat!(env!("OUT_DIR"), "/modules.rs"));

//! Controllers emitted by `synth build` from the specs in `spec/`: one module per spec,
//! standalone (`::core` only, no allocation, no panics, bounded loops). Their API is
//! described in `codegen/API.md`. Do not edit the modules by hand: regenerate them.
#![cfg_attr(not(test), no_std)]
#![deny(missing_docs, warnings)]

pub mod mass_spring;
pub mod vehicle;
pub mod vehicle_zoh;

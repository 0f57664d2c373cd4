//! The benchmarks of the generated controllers (`verify/bench/benches/`) and
//! their shared pieces, a crate of their own so that verify's library carries
//! none of it (results: `BENCHMARKS.md`, written by `verify/scripts/benchmarks.sh`).
//!
//! The generated controllers are timed on the inputs they really see: every
//! benchmark first runs the closed loop of each shipped spec on its roads
//! ([`record`]), then replays the recorded inputs in order through one
//! controller instance, so the QP solver's warm start and active sets are
//! those of real use ([`targets`], generic over `synth_runtime::Controller`).
//! The same QPs, taken from the generated module's `qp_data`, go to clarabel,
//! (feature `osqp`) OSQP and (feature `daqp`) DAQP ([`solvers`]); every answer
//! is checked against the generated one before anything is timed. [`stats`]
//! summarizes latencies and prints Markdown tables.

#![deny(missing_docs)]

pub mod clarabel;
#[cfg(feature = "daqp")]
pub mod daqp;
pub mod floor;
#[cfg(feature = "osqp")]
pub mod osqp;
pub mod record;
pub mod region;
pub mod scaled;
pub mod solvers;
pub mod stats;
pub mod suite;
pub mod targets;

//! On-target replay of the generated controllers (see ../scripts/on_target.sh).
//!
//! Built for `thumbv7em-none-eabihf` it runs on QEMU's mps2-an386 (Cortex-M4F) and
//! prints over semihosting; built for the host it prints the same lines on stdout.
//! For every record of the embedded recording (one controller, or a module's estimator, on
//! one scenario, recorded in closed loop on the host by `verify record-inputs`) a fresh
//! controller (estimator) steps through the recorded inputs; each step's output is printed
//! and compared with the host's. Lines:
//!
//! ```text
//! calibration …                                   target only: SysTick check
//! record I MODULE::CONTROLLER SCENARIO STEPS      CONTROLLER: lqr, mpc, tsfo_mpc, estimator
//! step I K BITS STATUS ITERATIONS ok|MISMATCH(host:…) TICKS|-
//!                                                 BITS: every input's u (the estimator: x̂),
//!                                                 hex, comma-separated
//! timing MODULE::CONTROLLER SCENARIO STEPS MEDIAN MAX   target only: instructions per step
//! result I MODULE::CONTROLLER SCENARIO mismatches N | error …
//! done records N mismatches M errors E
//! ```
//!
//! The exit status is 0 only when every record replayed with no mismatch (and, on
//! the target, the calibration held).
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(target_os = "none")]
use panic_semihosting as _;

mod platform;
mod recording;
mod replay;

include!(concat!(env!("OUT_DIR"), "/dispatch.rs"));

use platform::Platform;
use replay::{Context, Line, MAX_STEPS, Outcome};

/// The recording, embedded by build.rs.
static INPUTS: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/inputs.bin"));

/// Replay every record; `true` when all of them match the host.
fn run(platform: &mut Platform) -> bool {
    let calibrated = platform.calibrate();
    let mut records = match recording::Records::parse(INPUTS) {
        Ok(records) => records,
        Err(e) => {
            platform.print(&Line::new(format_args!("error: recording: {e:?}")));
            return false;
        }
    };
    let mut costs = [0u32; MAX_STEPS];
    let (mut count, mut mismatches, mut errors) = (0usize, 0usize, 0usize);
    while let Some(record) = records.next_record() {
        let record = match record {
            Ok(record) => record,
            Err(e) => {
                platform.print(&Line::new(format_args!("error: recording: {e:?}")));
                errors += 1;
                break;
            }
        };
        let name = (record.module, record.controller, record.scenario);
        platform.print(&Line::new(format_args!(
            "record {count} {}::{} {} {}",
            name.0, name.1, name.2, record.steps
        )));
        let mut context = Context {
            platform,
            index: count,
            costs: &mut costs,
        };
        let outcome = dispatch(&record, &mut context);
        let line = match outcome {
            Outcome::Replayed { mismatches: m } => {
                mismatches += m;
                Line::new(format_args!(
                    "result {count} {}::{} {} mismatches {m}",
                    name.0, name.1, name.2
                ))
            }
            other => {
                errors += 1;
                Line::new(format_args!(
                    "result {count} {}::{} {} error {other:?}",
                    name.0, name.1, name.2
                ))
            }
        };
        platform.print(&line);
        count += 1;
    }
    platform.print(&Line::new(format_args!(
        "done records {count} mismatches {mismatches} errors {errors}"
    )));
    calibrated && count > 0 && mismatches == 0 && errors == 0
}

#[cfg(target_os = "none")]
#[cortex_m_rt::entry]
fn main() -> ! {
    match Platform::new() {
        Some(mut platform) => {
            let ok = run(&mut platform);
            platform.exit(ok)
        }
        None => {
            cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
            loop {
                cortex_m::asm::nop();
            }
        }
    }
}

#[cfg(not(target_os = "none"))]
fn main() {
    if let Some(mut platform) = Platform::new() {
        let ok = run(&mut platform);
        platform.exit(ok)
    }
}

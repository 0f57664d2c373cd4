//! The emulated Cortex-M4F (QEMU mps2-an386): lines over semihosting, SysTick
//! instruction counts under `-icount shift=0`, semihosting exit.

use core::sync::atomic::{Ordering, compiler_fence};

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_semihosting::{debug, hio};

use super::{Cost, INSTRUCTIONS_PER_TICK, opaque};
use crate::replay::Line;

/// SysTick's reload value: the full 24 bits.
const RELOAD: u32 = 0x00FF_FFFF;

/// Semihosting stdout and SysTick.
pub struct Platform {
    out: Option<hio::HostStream>,
    syst: SYST,
}

/// `n` iterations of `subs; bne`: exactly 2n instructions (n ≥ 1).
#[inline(always)]
fn spin(n: u32) {
    // SAFETY: a register-only countdown loop; no memory, no stack.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, {n}, #1",
            "bne 2b",
            n = inout(reg) n => _,
            options(nomem, nostack),
        );
    }
}

impl Platform {
    /// SysTick counting down from 2²⁴ − 1 on the processor clock; `None` if the
    /// core peripherals were already taken.
    pub fn new() -> Option<Self> {
        let mut syst = cortex_m::Peripherals::take()?.SYST;
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.disable_interrupt();
        syst.enable_counter();
        Some(Platform {
            out: hio::hstdout().ok(),
            syst,
        })
    }

    /// Print one line (one semihosting write).
    pub fn print(&mut self, line: &Line) {
        if let Some(out) = self.out.as_mut() {
            let _ = out.write_all(line.as_bytes());
        }
    }

    /// Whether [`Platform::measure`] counts instructions.
    pub fn measures(&self) -> bool {
        true
    }

    /// Run `f` and count the SysTick ticks it takes. The counter is reloaded
    /// before every call (write to SYST_CVR, wait for the reload), so one call
    /// can take up to 2²⁴ − 1 ticks; COUNTFLAG after the call means it took more
    /// and gives [`Cost::Overflow`] instead of a wrong count.
    pub fn measure<R>(&mut self, f: impl FnOnce() -> R) -> (R, Cost) {
        self.syst.clear_current();
        let mut waited = 0u32;
        while SYST::get_current() == 0 && waited < 1000 {
            waited += 1;
        }
        let _ = self.syst.has_wrapped(); // reading SYST_CSR clears COUNTFLAG
        compiler_fence(Ordering::SeqCst);
        let start = SYST::get_current();
        compiler_fence(Ordering::SeqCst);
        let result = opaque(f);
        compiler_fence(Ordering::SeqCst);
        let end = SYST::get_current();
        compiler_fence(Ordering::SeqCst);
        let wrapped = self.syst.has_wrapped();
        let cost = if wrapped || waited >= 1000 {
            Cost::Overflow
        } else {
            Cost::Ticks(start.wrapping_sub(end) & RELOAD)
        };
        (result, cost)
    }

    /// Check [`INSTRUCTIONS_PER_TICK`]: two loops of known length must differ by
    /// exactly their instruction difference / 40 ticks (± 1 tick of phase).
    pub fn calibrate(&mut self) -> bool {
        const SHORT: u32 = 50_000;
        const LONG: u32 = 550_000;
        let ((), empty) = self.measure(|| ());
        let ((), short) = self.measure(|| spin(SHORT));
        let ((), long) = self.measure(|| spin(LONG));
        let expected = 2 * (LONG - SHORT) / INSTRUCTIONS_PER_TICK;
        let (ok, line) = match (empty, short, long) {
            (Cost::Ticks(e), Cost::Ticks(s), Cost::Ticks(l)) => {
                let d = l.wrapping_sub(s);
                (
                    d.abs_diff(expected) <= 1,
                    Line::new(format_args!(
                        "calibration empty call {e} ticks; spin {} instructions {s} ticks; \
                         spin {} instructions {l} ticks; difference {d} ticks, expected \
                         {expected} (= {} instructions / {INSTRUCTIONS_PER_TICK})",
                        2 * SHORT,
                        2 * LONG,
                        2 * (LONG - SHORT)
                    )),
                )
            }
            _ => (
                false,
                Line::new(format_args!("calibration: counter overflow")),
            ),
        };
        self.print(&line);
        if !ok {
            self.print(&Line::new(format_args!(
                "calibration FAILED: SysTick does not count {INSTRUCTIONS_PER_TICK} \
                 instructions per tick (run QEMU with -icount shift=0)"
            )));
        }
        ok
    }

    /// End the program through semihosting: QEMU exits 0 when `ok`, 1 otherwise.
    pub fn exit(self, ok: bool) -> ! {
        debug::exit(if ok {
            debug::EXIT_SUCCESS
        } else {
            debug::EXIT_FAILURE
        });
        loop {
            cortex_m::asm::nop();
        }
    }
}

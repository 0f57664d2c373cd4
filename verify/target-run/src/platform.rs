//! Where the replay runs: the emulated Cortex-M4F (semihosting output, SysTick
//! instruction counts) or the host (stdout, nothing measured). Both offer
//! `print`, `measure`, `measures`, `exit`.

#[cfg(target_os = "none")]
#[path = "platform/target.rs"]
mod imp;

#[cfg(not(target_os = "none"))]
#[path = "platform/host.rs"]
mod imp;

pub use imp::Platform;

/// Guest instructions per SysTick tick under `qemu-system-arm -icount shift=0`:
/// one instruction per ns of virtual time, SysTick on the 25 MHz processor clock
/// (40 ns). Checked at start-up on the target by a loop of known length.
pub const INSTRUCTIONS_PER_TICK: u32 = 40;

/// What one measured call cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cost {
    /// SysTick ticks (resolution: one tick, [`INSTRUCTIONS_PER_TICK`] instructions).
    Ticks(u32),
    /// The 24-bit counter wrapped (more than 2²⁴ ticks): no count.
    Overflow,
    /// The host does not measure.
    NotMeasured,
}

/// Call `f` through a function the optimizer keeps out of line, so that nothing
/// of the measured work moves across the counter reads around it.
#[inline(never)]
pub fn opaque<R>(f: impl FnOnce() -> R) -> R {
    f()
}

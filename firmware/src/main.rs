//! dao-core on a Cortex-M4F: the paper problem's `J` and gradient in `f32`, printed over
//! semihosting, run under `qemu-system-arm -M netduinoplus2` by `.ci/firmware`.
//!
//! Everything lives in `static`s (the workspace, the controls and the gradient) or on the stack;
//! there is no allocator. At the end the firmware scans the stack that cortex-m-rt painted with
//! `0xCCCC_CCCC` at reset (feature `paint-stack`) and prints the deepest use, then exits through
//! semihosting with status 0 (an error or a panic exits non-zero).
//!
//! Output, one fact per line (parsed by `.ci/firmware`; the host twin `dao-paper-host` prints the
//! same `J` and `grad` lines, so the two can be compared bit for bit):
//!
//! ```text
//! J <step> <J> bits <hex> trace <trace> effort <effort>
//! grad fnv1a <hex> max <max |dJ/du|>
//! result J <before> -> <after>
//! ticks <step> <SysTick ticks of the core clock for that step's evaluation>
//! ticks total <ticks from before the problem is built to after the last evaluation>
//! cycles <DWT cycles>|n/a
//! stack <deepest use> of <stack size>
//! ram static <bytes> (workspace <bytes>, controls <bytes> x 2)
//! ```
//!
//! QEMU implements SysTick (on the 168 MHz core clock of its STM32F405 model) but not the DWT
//! cycle counter; run with `-icount shift=0` (one instruction per virtual nanosecond) the ticks
//! count instructions exactly: `instructions = ticks / 0.168`.

#![no_std]
#![no_main]

use core::ptr::addr_of;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use dao_core::controls::Controls;
use dao_core::workspace::{Cost, Workspace};
use dao_paper::{Plan, Ws};
use panic_semihosting as _;

#[entry]
fn main() -> ! {
    // cortex-m-rt turns these into `&'static mut`s, safely and once: they live in .bss.
    static mut WS: Ws<f32> = Workspace::new();
    static mut U: Plan<f32> = Controls::empty();
    static mut G: Plan<f32> = Controls::empty();

    let Some(mut cp) = cortex_m::Peripherals::take() else {
        hprintln!("error core peripherals already taken");
        debug::exit(debug::EXIT_FAILURE);
        #[allow(clippy::empty_loop)]
        loop {}
    };
    ticks::start(&mut cp.SYST);
    let dwt = cycles::start(&mut cp);
    let start = ticks::now();
    let mut last = start;
    let line = |step: usize, c: &Cost<f32>| {
        let now = ticks::now();
        hprintln!("J {} {} bits {:08x} trace {} effort {}", step, c.total, c.total.to_bits(), c.trace, c.effort);
        hprintln!("ticks {} {}", step, now - last);
        last = now;
    };
    let result = dao_paper::problem::<f32>().and_then(|problem| {
        dao_paper::descend(&problem, WS, U, G, dao_paper::DESCENT_STEPS, dao_paper::MOVE_MAX, line)
    });
    let total = ticks::now() - start;
    let cycles = cycles::read(dwt);
    match result {
        Ok(r) => {
            hprintln!("grad fnv1a {:08x} max {}", r.checksum, r.grad_max);
            hprintln!("result J {} -> {}", r.before.total, r.after.total);
        }
        Err(e) => {
            hprintln!("error {}", e);
            debug::exit(debug::EXIT_FAILURE);
        }
    }
    hprintln!("ticks total {}", total);
    match cycles {
        Some(n) => hprintln!("cycles {}", n),
        None => hprintln!("cycles n/a"),
    }
    let (used, size) = stack_use();
    hprintln!("stack {} of {}", used, size);
    hprintln!(
        "ram static {} (workspace {}, controls {} x 2)",
        ram_static(),
        size_of::<Ws<f32>>(),
        size_of::<Plan<f32>>()
    );
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

unsafe extern "C" {
    // From cortex-m-rt's link.x: the stack runs down from `_stack_start` (the top of RAM) to
    // `_stack_end` (the end of the statics), all of it painted with `STACK_PAINT_VALUE` at reset.
    static _stack_start: u32;
    static _stack_end: u32;
    static __sdata: u32;
    static __euninit: u32;
}

/// Deepest stack use since reset, found as the lowest word that is no longer paint, and the
/// size of the stack region (bytes).
fn stack_use() -> (usize, usize) {
    let top = addr_of!(_stack_start) as usize;
    let bottom = addr_of!(_stack_end) as usize;
    let mut p = bottom;
    while p < top {
        // SAFETY: `p` is word-aligned and inside the stack region, RAM that only this program
        // uses; read volatile because the compiler cannot know that the stack was painted.
        let w = unsafe { core::ptr::read_volatile(p as *const u32) };
        if w != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        p += 4;
    }
    (top - p, top - bottom)
}

/// Bytes of RAM taken by statics (.data, .bss and .uninit, which link.x places in that order).
fn ram_static() -> usize {
    addr_of!(__euninit) as usize - addr_of!(__sdata) as usize
}

/// Time in SysTick ticks of the core clock: the 24-bit down-counter, plus its wraps counted by
/// the SysTick exception.
mod ticks {
    use core::sync::atomic::{AtomicU32, Ordering};

    use cortex_m::peripheral::syst::SystClkSource;
    use cortex_m::peripheral::{SCB, SYST};
    use cortex_m_rt::exception;

    const RELOAD: u32 = 0x00ff_ffff;
    static WRAPS: AtomicU32 = AtomicU32::new(0);

    #[exception]
    fn SysTick() {
        // Only this handler writes WRAPS: a load and a store suffice (ARMv6-M has no fetch_add).
        WRAPS.store(WRAPS.load(Ordering::Relaxed).wrapping_add(1), Ordering::Relaxed);
    }

    /// Starts SysTick on the core clock, interrupting on each wrap.
    pub fn start(syst: &mut SYST) {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
        // The counter reads 0 until its first reload.
        while SYST::get_current() == 0 {}
    }

    /// Ticks since [`start`].
    pub fn now() -> u64 {
        loop {
            let w = WRAPS.load(Ordering::Relaxed);
            let cur = SYST::get_current();
            // A wrap whose exception has not been taken yet: the counter has just reloaded.
            let pending = SCB::is_pendst_pending() && cur > RELOAD / 2;
            if WRAPS.load(Ordering::Relaxed) == w {
                let wraps = u64::from(w) + u64::from(pending);
                return wraps * u64::from(RELOAD + 1) + u64::from(RELOAD - cur);
            }
        }
    }
}

/// The DWT cycle counter, where the core has one (not ARMv6-M) and the emulator implements it
/// (QEMU 7.2 does not: its counter never moves, reported as `n/a`).
mod cycles {
    #[cfg(has_dwt)]
    pub fn start(cp: &mut cortex_m::Peripherals) -> Option<u32> {
        use cortex_m::peripheral::DWT;
        cp.DCB.enable_trace();
        if !DWT::has_cycle_counter() {
            return None;
        }
        cp.DWT.enable_cycle_counter();
        Some(DWT::cycle_count())
    }

    #[cfg(has_dwt)]
    pub fn read(start: Option<u32>) -> Option<u32> {
        let s = start?;
        let now = cortex_m::peripheral::DWT::cycle_count();
        if now == s { None } else { Some(now.wrapping_sub(s)) }
    }

    #[cfg(not(has_dwt))]
    pub fn start(_: &mut cortex_m::Peripherals) -> Option<u32> {
        None
    }

    #[cfg(not(has_dwt))]
    pub fn read(_: Option<u32>) -> Option<u32> {
        None
    }
}

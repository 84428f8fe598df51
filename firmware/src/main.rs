//! dao-core on a Cortex-M4F: the paper problem's `J` and gradient in `f32`, printed over
//! semihosting, run under `qemu-system-arm -M netduinoplus2` by `.ci/firmware`.
//!
//! Everything lives in `static`s (the workspace, the controls and the gradient) or on the stack;
//! there is no allocator. At the end the firmware scans the stack that cortex-m-rt painted with
//! `0xCCCC_CCCC` at reset (feature `paint-stack`) and prints the deepest use, then exits through
//! semihosting with status 0 (any error or panic exits non-zero).
//!
//! Output lines (parsed by `.ci/firmware`; the host twin `dao-paper-host` prints the same `J`,
//! `bits` and `grad` lines):
//!
//! ```text
//! J 0 <J> bits <hex> trace <trace> effort <effort>
//! ...
//! grad fnv1a <hex> max <max|g|>
//! result J <before> -> <after>
//! cycles <n>|n/a
//! stack <bytes> of <bytes>
//! ```

#![no_std]
#![no_main]

use core::ptr::addr_of;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use dao_core::controls::Controls;
use dao_core::workspace::{Cost, Workspace};
use dao_paper::{Plan, Ws};
use panic_semihosting as _;

fn line(step: usize, c: &Cost<f32>) {
    hprintln!("J {} {} bits {:08x} trace {} effort {}", step, c.total, c.total.to_bits(), c.trace, c.effort);
}

#[entry]
fn main() -> ! {
    // cortex-m-rt turns these into `&'static mut` (safely, once): .bss, not stack.
    static mut WS: Ws<f32> = Workspace::new();
    static mut U: Plan<f32> = Controls::empty();
    static mut G: Plan<f32> = Controls::empty();

    let timer = cycles::start();
    let result = dao_paper::problem::<f32>()
        .and_then(|problem| dao_paper::descend(&problem, WS, U, G, dao_paper::DESCENT_STEPS, dao_paper::MOVE_MAX, line));
    let elapsed = cycles::read(timer);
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
    match elapsed {
        Some(n) => hprintln!("cycles {}", n),
        None => hprintln!("cycles n/a"),
    }
    let (used, total) = stack_use();
    hprintln!("stack {} of {}", used, total);
    hprintln!("ram static {} (workspace {}, controls {} x 2)", ram_static(), size_of::<Ws<f32>>(), size_of::<Plan<f32>>());
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

unsafe extern "C" {
    // From cortex-m-rt's link.x: the stack runs down from `_stack_start` to `_stack_end`, which
    // cortex-m-rt painted with `STACK_PAINT_VALUE` before `main`.
    static _stack_start: u32;
    static _stack_end: u32;
    static __sdata: u32;
    static __euninit: u32;
}

/// Deepest stack use since reset, found as the lowest word that is no longer paint, and the
/// stack's size (bytes).
fn stack_use() -> (usize, usize) {
    let top = addr_of!(_stack_start) as usize;
    let bottom = addr_of!(_stack_end) as usize;
    let mut p = bottom;
    while p < top {
        // SAFETY: `p` is word-aligned and inside the stack region, which is RAM we own; it is
        // read volatile because the compiler cannot know the stack was painted.
        let w = unsafe { core::ptr::read_volatile(p as *const u32) };
        if w != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        p += 4;
    }
    (top - p, top - bottom)
}

/// Bytes of RAM taken by statics (.data, .bss and .uninit).
fn ram_static() -> usize {
    addr_of!(__euninit) as usize - addr_of!(__sdata) as usize
}

/// Cycle counting with the DWT, where the core has one and the emulator implements it.
mod cycles {
    #[cfg(has_dwt)]
    pub fn start() -> Option<u32> {
        use cortex_m::peripheral::DWT;
        let mut cp = cortex_m::Peripherals::take()?;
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
        // An emulator without a DWT reads a counter that never moves.
        if now == s { None } else { Some(now.wrapping_sub(s)) }
    }

    #[cfg(not(has_dwt))]
    pub fn start() -> Option<u32> {
        None
    }

    #[cfg(not(has_dwt))]
    pub fn read(_: Option<u32>) -> Option<u32> {
        None
    }
}

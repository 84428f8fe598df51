//! dao-core on a Cortex-M4F (the STM32F405's real map: statics in SRAM, stack in CCM), printed
//! over semihosting, run under `qemu-system-arm -M netduinoplus2` (QEMU 10) by `.ci/firmware`.
//! Without features the image plans the paper example; with the feature `mission` it flies the
//! receding-horizon mission of [`dao_paper::mission`]; with `profile-64k` it plans the paper
//! example (K = 150) in a 64 KiB RAM region.
//!
//! The paper image embeds the paper scenario as postcard bytes ([`dao_paper::SCENARIO`], in
//! flash), streams it into a `Loaded` kept in a `static` ([`dao_paper::load`], with
//! `dao_core::scenario::load_into`: the per-cell arrays and the initial controls are borrowed
//! from the bytes, nothing is copied, there is no heap), then runs `dao_core::plan::Planner`
//! (L-BFGS, [`dao_paper::M`] pairs, [`dao_paper::B`] lanes) for [`dao_paper::ITERATIONS`]
//! iterations under a deadline read from SysTick. The stack is measured while decoding and while
//! planning; `.ci/firmware` requires the deepest to stay within 8 KiB.
//!
//! The planner (workspace, optimiser, bounds), the initial controls and the loaded problem live in
//! `static`s. There is no allocator. At the end the firmware scans the stack that cortex-m-rt
//! painted with `0xCCCC_CCCC` at reset (feature `paint-stack`) and prints the deepest use, then
//! exits through semihosting with status 0 (an error or a panic exits non-zero).
//!
//! Output, one fact per line (parsed by `.ci/firmware`; the host twin `dao-paper-host` prints the
//! same `scenario`, `iter`, `result`, `bits`, `plan` and `u` lines, so the two can be compared
//! bit for bit):
//!
//! ```text
//! scenario bytes <n> cells <n> steps <K> vehicles <n>
//! iter <i> evals <n> J <J> bits <hex> pg <|pg|> ticks <SysTick ticks since the previous line>
//!   (one line per iteration, 0 being the start point; the ticks of iteration 0 include the
//!   planner's first `J` and gradient)
//! result J <before> -> <after>
//! bits J <before hex> -> <after hex>
//! plan fnv1a <hex> iterations <n> evaluations <n> status <status>
//! u <vehicle> <first step> <hex bits of u_x u_y, 10 steps>
//! ticks load <ticks> plan <ticks> total <ticks>
//! budget <ticks> (deadline)
//! cycles <DWT cycles>|n/a
//! stack <deepest use> of <stack size> (load <deepest while decoding>, plan <deepest after>)
//! ram static <bytes> (planner <bytes>, initial controls <bytes>) ccm <bytes of .ccm buffers>
//! sizes workspace <bytes> optimizer <bytes> controls <bytes> scenario <bytes> loaded <bytes>
//! ```
//!
//! The mission image prints a `cycle` line per cycle (the same as its host twin's), a
//! `cycle-ticks` line after each, then `mission cycles`, the stack and the RAM.
//!
//! QEMU implements SysTick (on the 168 MHz core clock of its STM32F405 model) but not the DWT
//! cycle counter; run with `-icount shift=0` (one instruction per virtual nanosecond) the ticks
//! count instructions exactly: `instructions = ticks / 0.168`.

#![no_std]
#![no_main]

#[cfg(all(feature = "panic-report", feature = "panic-never"))]
compile_error!("panic-never replaces panic-report: build with --no-default-features --features panic-never");

#[cfg(all(feature = "mission", feature = "profile-64k"))]
compile_error!("the mission image needs the real map's CCM: build it without profile-64k");

use core::fmt::Write;
use core::ptr::addr_of;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
#[cfg(not(feature = "mission"))]
use dao_core::controls::Controls;
#[cfg(not(feature = "mission"))]
use dao_core::optimize::{Optimizer, Progress, observe};
#[cfg(not(feature = "mission"))]
use dao_core::scenario::{Floats, Scenario};
#[cfg(not(feature = "mission"))]
use dao_core::workspace::Workspace;
#[cfg(feature = "mission")]
use dao_paper::mission::Storage;
#[cfg(not(feature = "mission"))]
use dao_paper::{PaperLoaded, PaperPlanner, Plan};
#[cfg(feature = "panic-report")]
use panic_semihosting as _;

/// Prints one line over semihosting: the text is formatted into a [`Line`] on the stack and
/// written to the host's stdout. Unlike `hprintln!` (a `RefCell` around a shared stream, whose
/// borrow can panic), nothing here can panic, and nothing formats a float: floats are printed as
/// their IEEE bits (`{:08x}` of `to_bits()`), and the host twin prints their decimal values.
macro_rules! say {
    ($($arg:tt)*) => { crate::out(format_args!($($arg)*)) };
}

/// The body of [`say!`]: a line longer than [`Line`] holds is cut (the output is for people and
/// for `.ci/firmware`, whose lines are all shorter). Out of line, so that callers' frames do not
/// each hold a [`Line`].
#[inline(never)]
fn out(args: core::fmt::Arguments<'_>) {
    let mut line = Line::new();
    let _ = line.write_fmt(args);
    let _ = line.write_str("\n");
    if let Ok(mut stdout) = hio::hstdout() {
        let _ = stdout.write_all(line.as_bytes());
    }
}

/// The planner's deadline: 300 s of the 168 MHz core clock, read from SysTick by the budget
/// closure. The paper plan is about 10 G instructions: 10 s of QEMU's virtual time (one
/// instruction per nanosecond), a minute or more on a real 168 MHz part. So the budget never
/// ends the run under QEMU, and the device and the host take the same iterations; on a vehicle
/// it is how planning fits the time between two control updates.
const DEADLINE_TICKS: u64 = 300 * 168_000_000;

#[cfg(not(feature = "mission"))]
/// Steps per `u` line.
const STEPS_PER_LINE: usize = 10;

#[entry]
fn main() -> ! {
    // cortex-m-rt turns these into `&'static mut`s, safely and once: they live in .bss. Only the
    // statics of the image's own run are linked in (the two do not fit the board together).
    #[cfg(not(feature = "mission"))]
    static mut PLANNER: PaperPlanner<f32> = PaperPlanner::new();
    #[cfg(not(feature = "mission"))]
    static mut INITIAL: Plan<f32> = Controls::empty();
    #[cfg(not(feature = "mission"))]
    static mut LOADED: PaperLoaded<f32> = PaperLoaded::empty();
    #[cfg(feature = "mission")]
    static mut MISSION: Storage<f32> = Storage::new();

    let Some(mut cp) = cortex_m::Peripherals::take() else {
        say!("error core peripherals already taken");
        exit_failure();
    };
    ticks::start(&mut cp.SYST);
    let dwt = cycles::start(&mut cp);
    #[cfg(not(feature = "mission"))]
    paper(PLANNER, INITIAL, LOADED, dwt);
    #[cfg(feature = "mission")]
    mission(MISSION, dwt);
}

/// The receding-horizon mission of [`dao_paper::mission`]: three plan-execute-assimilate
/// cycles, one `cycle` line each (the host twin prints the same lines), then the instructions per
/// cycle, the stack and the RAM.
#[cfg(feature = "mission")]
fn mission(storage: &'static mut Storage<f32>, dwt: Option<u32>) -> ! {
    let start = ticks::now();
    let deadline = start + DEADLINE_TICKS;
    let mut budget = || ticks::now() >= deadline;
    let mut last = start;
    let mut report = |c: &dao_paper::mission::Cycle<f32>| {
        let now = ticks::now();
        say!("{}", c);
        say!("cycle-ticks {} {}", c.index, now - last);
        last = now;
    };
    let values = ccm_values();
    let cycles = dao_paper::mission::fly(storage, values, &mut budget, &mut report).unwrap_or_else(|e| fail(e));
    let end = ticks::now();
    say!("mission cycles {} ticks {}", cycles, end - start);
    match cycles::read(dwt) {
        Some(n) => say!("cycles {}", n),
        None => say!("cycles n/a"),
    }
    let (used, size) = stack_use();
    say!("stack {} of {}", used, size);
    say!("ram static {} (mission storage {}) ccm {}", ram_static(), size_of::<Storage<f32>>(), ccm_static());
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// The mission's measurement buffer, one `f32` per cell, in the core-coupled memory (`.ccm`, see
/// `stm32f405.x`): the SRAM holds the planner and the filter.
#[cfg(feature = "mission")]
#[unsafe(link_section = ".ccm")]
static mut VALUES: core::mem::MaybeUninit<[f32; dao_paper::NC]> = core::mem::MaybeUninit::uninit();

/// [`VALUES`], zeroed: `.ccm` is NOLOAD, so it holds whatever the memory held at reset.
#[cfg(feature = "mission")]
fn ccm_values() -> &'static mut [f32] {
    // SAFETY: called once, from `mission`, with interrupts touching nothing of it: this is the
    // only reference to VALUES ever made. All-zero bytes are a valid `[f32; NC]` (zeros), so
    // after `write_bytes` the memory is initialised.
    unsafe {
        let p = (&raw mut VALUES).cast::<f32>();
        core::ptr::write_bytes(p, 0, dao_paper::NC);
        core::slice::from_raw_parts_mut(p, dao_paper::NC)
    }
}

/// The paper plan: decode the embedded scenario, plan it, print the lines the module docs list.
#[cfg(not(feature = "mission"))]
fn paper(
    planner: &'static mut PaperPlanner<f32>,
    initial: &'static mut Plan<f32>,
    loaded: &'static mut PaperLoaded<f32>,
    dwt: Option<u32>,
) -> ! {
    let start = ticks::now();
    dao_paper::load(initial, loaded).unwrap_or_else(|e| fail(e));
    let loaded: &PaperLoaded<f32> = loaded;
    let loaded_at = ticks::now();
    // The decoder's stack is gone: measure it, then paint the stack again to measure the
    // planner's alone.
    let (load_stack, _) = stack_use();
    repaint_stack();
    let p = &loaded.problem;
    say!(
        "scenario bytes {} cells {} steps {} vehicles {}",
        dao_paper::SCENARIO.len(),
        p.grid().cells(),
        p.steps(),
        p.fleet().len()
    );

    // A deadline from the board's own timer: any `FnMut() -> bool` is a `Budget`.
    let deadline = loaded_at + DEADLINE_TICKS;
    let mut budget = || ticks::now() >= deadline;
    let mut last = ticks::now();
    let mut observer = observe(|p: &Progress<Plan<f32>>| {
        let now = ticks::now();
        say!(
            "iter {} evals {} J {:08x} pg {:08x} ticks {}",
            p.iteration,
            p.evaluations,
            p.value.to_bits(),
            p.pg_norm.to_bits(),
            now - last
        );
        last = now;
    });
    let s = dao_paper::plan_loaded(planner, loaded, initial, &mut budget, &mut observer).unwrap_or_else(|e| fail(e));
    let end = ticks::now();
    let cycles = cycles::read(dwt);
    let (before, after) = (s.outcome.initial.total, s.outcome.cost.total);
    let r = &s.outcome.report;
    say!("result J {:08x} -> {:08x}", before.to_bits(), after.to_bits());
    say!(
        "plan fnv1a {:08x} iterations {} evaluations {} status {}",
        s.checksum,
        r.iterations,
        r.evaluations,
        r.status.name()
    );
    dump(planner.best());
    say!("ticks load {} plan {} total {}", loaded_at - start, end - loaded_at, end - start);
    say!("budget {} (deadline)", DEADLINE_TICKS);
    match cycles {
        Some(n) => say!("cycles {}", n),
        None => say!("cycles n/a"),
    }
    let (plan_stack, size) = stack_use();
    say!("stack {} of {} (load {}, plan {})", load_stack.max(plan_stack), size, load_stack, plan_stack);
    say!(
        "ram static {} (planner {}, initial controls {}) ccm {}",
        ram_static(),
        size_of::<PaperPlanner<f32>>(),
        size_of::<Plan<f32>>(),
        ccm_static()
    );
    say!(
        "sizes workspace {} optimizer {} controls {} scenario {} loaded {}",
        size_of::<Workspace<f32, { dao_paper::NV }, { dao_paper::NK }, { dao_paper::B }>>(),
        size_of::<Optimizer<Plan<f32>, { dao_paper::M }>>(),
        size_of::<Plan<f32>>(),
        size_of::<Scenario<Floats<'static>, { dao_paper::NV }>>(),
        size_of::<PaperLoaded<f32>>()
    );
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// Prints the error and exits with a failure status.
fn fail(e: dao_core::Error) -> ! {
    // The error's text holds its numbers, and formatting a float is code with panics in it
    // (core's float printing), which this image does not link: print what kind of error it was
    // (the host twin, run on the same bytes, names the field and the value).
    let _ = e;
    say!("error (run the host twin, dao-paper-host, for the field and the value)");
    exit_failure()
}

fn exit_failure() -> ! {
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[cfg(not(feature = "mission"))]
/// Prints the plan's bits, `STEPS_PER_LINE` steps per `u` line.
#[inline(never)]
fn dump(u: &Plan<f32>) {
    for v in 0..u.vehicles() {
        for (n, chunk) in u.vehicle(v).chunks(STEPS_PER_LINE).enumerate() {
            let mut line = Line::new();
            let _ = write!(line, "u {} {}", v, n * STEPS_PER_LINE);
            for e in chunk {
                for x in e {
                    let _ = write!(line, " {:08x}", x.to_bits());
                }
            }
            say!("{}", line.as_str());
        }
    }
}

/// A line of text on the stack.
struct Line {
    buf: [u8; 320],
    len: usize,
}

impl Line {
    fn new() -> Self {
        Self { buf: [0; 320], len: 0 }
    }

    fn as_bytes(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or(&[])
    }

    #[cfg(not(feature = "mission"))]
    fn as_str(&self) -> &str {
        core::str::from_utf8(self.as_bytes()).unwrap_or("?")
    }
}

impl Write for Line {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.len + s.len();
        let dst = self.buf.get_mut(self.len..end).ok_or(core::fmt::Error)?;
        dst.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

unsafe extern "C" {
    // From cortex-m-rt's link.x: the stack runs down from `_stack_start` (the top of RAM) to
    // `_stack_end` (the end of the statics), all of it painted with `STACK_PAINT_VALUE` at reset.
    static _stack_start: u32;
    static _stack_end: u32;
    static __sdata: u32;
    static __euninit: u32;
    #[cfg(not(feature = "profile-64k"))]
    static __sccm: u32;
    #[cfg(not(feature = "profile-64k"))]
    static __eccm: u32;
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

#[cfg(not(feature = "mission"))]
/// Paints the free part of the stack again, from its end up to a little below the current stack
/// pointer, so that [`stack_use`] then measures the deepest use from here on.
#[inline(never)]
fn repaint_stack() {
    let bottom = addr_of!(_stack_end) as usize;
    // This function's frame is above the stack pointer and its loop needs no stack; the margin
    // is for an exception taken meanwhile (its frame below the pointer may be painted over
    // after it returns, which only counts it as used).
    let limit = (cortex_m::register::msp::read() as usize).saturating_sub(64);
    let mut p = bottom;
    while p + 4 <= limit {
        // SAFETY: `p` is word-aligned, inside the stack region and below the stack pointer:
        // memory that nothing live uses.
        unsafe { core::ptr::write_volatile(p as *mut u32, cortex_m_rt::STACK_PAINT_VALUE) };
        p += 4;
    }
}

/// Bytes of CCM taken by the `.ccm` buffers (0 without any; the 64 KiB profile has no CCM).
#[cfg(not(feature = "profile-64k"))]
fn ccm_static() -> usize {
    addr_of!(__eccm) as usize - addr_of!(__sccm) as usize
}

/// The 64 KiB profile maps no CCM.
#[cfg(feature = "profile-64k")]
fn ccm_static() -> usize {
    0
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

/// The "panic never" handler: it calls a function that exists nowhere, so the image links only
/// when the optimiser has removed every path to a panic, i.e. when no panic is reachable.
#[cfg(feature = "panic-never")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    unsafe extern "C" {
        /// Deliberately undefined (see above).
        fn dao_firmware_a_panic_is_reachable() -> !;
    }
    // SAFETY: never executed; if it could be reached, the link would already have failed.
    unsafe { dao_firmware_a_panic_is_reachable() }
}

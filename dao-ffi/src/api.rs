//! The `extern "C"` functions of `dao.h`.
//!
//! Each checks its pointers and lengths through [`crate::raw`] and calls [`Context`]. All return
//! a [`DaoStatus`] (except the size queries and [`dao_last_error`]); on an error the context
//! keeps a message naming the field, for example
//! `dao_load: vehicles[1].sensor.beta: must be > 0, got -0.1`, which [`dao_last_error`] copies.
//! Errors about the context pointer itself (NULL, misaligned, not initialised) leave no message.
//!
//! Use from one thread at a time per context; distinct contexts are independent (the library has
//! no globals). Floats are `f32`; arrays are row-major `[vehicle][step][component]` (see
//! [`crate::context`]).

use core::ffi::{c_char, c_void};

use dao_core::optimize::Unlimited;

use crate::context::{Context, DaoCost, DaoPlanOptions, DaoResult};
use crate::message::copy_c_string;
use crate::raw::{self, Callback, DaoShouldStop};
use crate::status::{DaoPlanStatus, DaoStatus};

/// Bytes of the buffer a context needs (lend at least this many to [`dao_init`]); a multiple
/// of [`dao_context_align`].
#[unsafe(no_mangle)]
pub extern "C" fn dao_context_size() -> usize {
    raw::context_size()
}

/// Alignment in bytes the context buffer needs (for example for `aligned_alloc`).
#[unsafe(no_mangle)]
pub extern "C" fn dao_context_align() -> usize {
    raw::context_align()
}

/// Initialises a context in the caller's buffer `buf` of `len` bytes (at least
/// [`dao_context_size`], aligned to [`dao_context_align`]); the context is then `buf` itself,
/// `(dao_context *)buf`. Nothing is loaded. Calling it again on the same buffer resets the
/// context (and ends its borrow of the scenario bytes). The library never frees the buffer: the
/// caller does, when it no longer uses the context.
///
/// Returns `BAD_BUFFER` for a buffer that is too small or misaligned, `NULL_POINTER` for NULL.
///
/// # Safety
///
/// `buf` is NULL or points to `len` writable bytes that nothing else uses while the context
/// lives.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_init(buf: *mut c_void, len: usize) -> DaoStatus {
    // SAFETY: the caller's promise, as `raw::init` requires.
    unsafe { raw::init(buf, len) }
}

/// Loads a scenario from its postcard bytes (as `dao-host preset ... -o x.dao` writes them),
/// validating every field; a previous scenario and plan are discarded first, and on an error
/// nothing is loaded (the message names the field).
///
/// The context borrows the bytes (the field's per-cell arrays are read from them, not copied):
/// **they must stay valid and unchanged until the next `dao_load` or `dao_init` of this context,
/// or until the context is no longer used.**
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `bytes` is NULL or points to `len` bytes that
/// stay valid and unchanged as said above.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_load(ctx: *mut Context, bytes: *const u8, len: usize) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller promises that the bytes outlive their use by the context, which is what
    // the `'static` stands for here.
    let bytes: &'static [u8] = match unsafe { raw::slice(bytes, len) } {
        Ok(b) => b,
        Err(why) => {
            ctx.unload();
            return ctx.bad_argument("dao_load", "bytes", why);
        }
    };
    status(ctx.load(bytes))
}

/// The loaded scenario's number of vehicles and planned steps `K`, into `vehicles` and `steps`
/// (either may be NULL). Controls and gradients have `vehicles * steps * DAO_CONTROL_COMPONENTS`
/// entries, waypoints `vehicles * (steps + 1) * DAO_WAYPOINT_COMPONENTS`.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `vehicles` and `steps` are NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_shape(ctx: *mut Context, vehicles: *mut usize, steps: *mut usize) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    let (v, k) = match ctx.shape("dao_shape") {
        Ok(s) => s,
        Err(s) => return s,
    };
    for (p, n) in [(vehicles, v), (steps, k)] {
        if !p.is_null() {
            // SAFETY: non-NULL, and writable (the caller's promise).
            match unsafe { raw::out(p) } {
                Ok(r) => r.set(n),
                Err(why) => return ctx.bad_argument("dao_shape", "vehicles or steps", why),
            }
        }
    }
    DaoStatus::Ok
}

/// Copies the scenario's initial controls into `out`, `len` floats (at least
/// `vehicles * steps * DAO_CONTROL_COMPONENTS`; only those are written).
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `out` is NULL or points to `len` writable
/// floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_initial_controls(ctx: *mut Context, out: *mut f32, len: usize) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `out`.
    match unsafe { raw::slice_out(out, len) } {
        Ok(out) => status(ctx.initial_controls(out)),
        Err(why) => ctx.bad_argument("dao_initial_controls", "out", why),
    }
}

/// Evaluates `J` at `controls` (`controls_len` floats, at least
/// `vehicles * steps * DAO_CONTROL_COMPONENTS`; the components a vehicle's model does not use are
/// ignored) into `*cost`, and, unless `grad` is NULL, the gradient `dJ/du` into `grad`
/// (`grad_len` floats, at least as many; same layout, unused components zero). `cost` may be
/// NULL when only the gradient is wanted. The bits are those of dao-core's
/// `Workspace::gradient` with `DAO_LANES` lanes.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `controls` is NULL or points to
/// `controls_len` floats; `grad` is NULL or points to `grad_len` writable floats; `cost` is NULL
/// or writable; none overlaps another.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_evaluate(
    ctx: *mut Context,
    controls: *const f32,
    controls_len: usize,
    grad: *mut f32,
    grad_len: usize,
    cost: *mut DaoCost,
) -> DaoStatus {
    const F: &str = "dao_evaluate";
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    if controls.is_null() {
        return ctx.bad_argument(F, "controls", crate::context::BadArgument::Null);
    }
    // SAFETY: the caller's promise about `controls`.
    let controls = match unsafe { raw::slice(controls, controls_len) } {
        Ok(c) => c,
        Err(why) => return ctx.bad_argument(F, "controls", why),
    };
    let grad = if grad.is_null() {
        None
    } else {
        // SAFETY: the caller's promise about `grad`.
        match unsafe { raw::slice_out(grad, grad_len) } {
            Ok(g) => Some(g),
            Err(why) => return ctx.bad_argument(F, "grad", why),
        }
    };
    let cost_out = if cost.is_null() {
        None
    } else {
        // SAFETY: the caller's promise about `cost`.
        match unsafe { raw::out(cost) } {
            Ok(c) => Some(c),
            Err(why) => return ctx.bad_argument(F, "cost", why),
        }
    };
    match ctx.evaluate(controls, grad) {
        Ok(c) => {
            if let Some(out) = cost_out {
                out.set(c);
            }
            DaoStatus::Ok
        }
        Err(s) => s,
    }
}

/// Plans the loaded scenario (L-BFGS or the method its optimiser settings name, inside the
/// actuator limits) from its initial controls, or from `start` (`start_len` floats, a controls
/// array) when `start` is not NULL, with `options` (NULL: all defaults; see `DaoPlanOptions`:
/// the iteration limit, as `dao-host plan --max-iters`, and the L-BFGS pairs). The result goes
/// to `*result` (may be NULL; also read later with [`dao_plan_result`]).
///
/// The deadline: `should_stop(user)` is called between iterations, before every trial
/// evaluation and between two bands of 512 cells inside one; when it returns `true` the run
/// ends with the best plan so far and status `DAO_PLAN_STATUS_BUDGET` (not an error). NULL
/// plans to the scenario's limits. The callback must not call this library with the same
/// context.
///
/// Returns `DAO_STATUS_OK` for every run that produced a plan, converged or not.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `start` is NULL or points to `start_len`
/// floats; `options` is NULL or readable; `result` is NULL or writable; `should_stop` is NULL or a function that may be called
/// with `user` during this call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_plan(
    ctx: *mut Context,
    start: *const f32,
    start_len: usize,
    options: *const DaoPlanOptions,
    should_stop: DaoShouldStop,
    user: *mut c_void,
    result: *mut DaoResult,
) -> DaoStatus {
    const F: &str = "dao_plan";
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    let start = if start.is_null() {
        None
    } else {
        // SAFETY: the caller's promise about `start`.
        match unsafe { raw::slice(start, start_len) } {
            Ok(s) => Some(s),
            Err(why) => return ctx.bad_argument(F, "start", why),
        }
    };
    // SAFETY: the caller's promise about `options`.
    let options = match unsafe { raw::read_or_default(options) } {
        Ok(o) => o,
        Err(why) => return ctx.bad_argument(F, "options", why),
    };
    let result_out = if result.is_null() {
        None
    } else {
        // SAFETY: the caller's promise about `result`.
        match unsafe { raw::out(result) } {
            Ok(r) => Some(r),
            Err(why) => return ctx.bad_argument(F, "result", why),
        }
    };
    let run = match should_stop {
        Some(f) => {
            // SAFETY: the caller promises that `f(user)` may be called during this call, which
            // is the callback's whole life.
            let mut budget = unsafe { Callback::new(f, user) };
            ctx.plan(start, options, &mut budget)
        }
        None => ctx.plan(start, options, &mut Unlimited),
    };
    match run {
        Ok(r) => {
            if let Some(out) = result_out {
                out.set(r);
            }
            DaoStatus::Ok
        }
        Err(s) => s,
    }
}

/// The last plan's result (`J` before and after, iterations, evaluations, status) into
/// `*result`. `NO_PLAN` if nothing was planned since the scenario was loaded.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `result` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_plan_result(ctx: *mut Context, result: *mut DaoResult) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `result`.
    let out = match unsafe { raw::out(result) } {
        Ok(r) => r,
        Err(why) => return ctx.bad_argument("dao_plan_result", "result", why),
    };
    match ctx.plan_result("dao_plan_result") {
        Ok(r) => {
            out.set(r);
            DaoStatus::Ok
        }
        Err(s) => s,
    }
}

/// Copies the last plan's controls into `out`, `len` floats (at least
/// `vehicles * steps * DAO_CONTROL_COMPONENTS`).
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `out` is NULL or points to `len` writable
/// floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_plan_controls(ctx: *mut Context, out: *mut f32, len: usize) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `out`.
    match unsafe { raw::slice_out(out, len) } {
        Ok(out) => status(ctx.plan_controls(out)),
        Err(why) => ctx.bad_argument("dao_plan_controls", "out", why),
    }
}

/// Writes the last plan's waypoints into `out`, `len` floats (at least
/// `vehicles * (steps + 1) * DAO_WAYPOINT_COMPONENTS`): each vehicle's `(x, y)` at steps
/// `0..=K`, step 0 its start.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `out` is NULL or points to `len` writable
/// floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_plan_waypoints(ctx: *mut Context, out: *mut f32, len: usize) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `out`.
    match unsafe { raw::slice_out(out, len) } {
        Ok(out) => status(ctx.plan_waypoints(out)),
        Err(why) => ctx.bad_argument("dao_plan_waypoints", "out", why),
    }
}

/// Copies the context's last error message into `buf` (`len` bytes) as a NUL-terminated string,
/// cut to `len - 1` bytes; returns the message's full length (0: no error recorded), so a
/// return value `>= len` means it was cut. Messages are at most `DAO_ERROR_CAPACITY - 1` bytes.
/// For an unusable `ctx` (NULL, misaligned, not initialised) it writes a message saying so.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `buf` is NULL or points to `len` writable
/// bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_last_error(ctx: *const Context, buf: *mut c_char, len: usize) -> usize {
    // SAFETY: the caller's promise about `buf`.
    let Ok(out) = (unsafe { raw::slice_out(buf.cast::<u8>(), len) }) else { return 0 };
    // SAFETY: the caller's promise about `ctx`.
    match unsafe { raw::context_ref(ctx) } {
        Ok(c) => c.error.copy_to(out),
        Err(s) => {
            let text: &[u8] = match s {
                DaoStatus::NullPointer => b"dao_last_error: ctx is NULL",
                DaoStatus::BadBuffer => b"dao_last_error: ctx is not aligned to dao_context_align()",
                _ => b"dao_last_error: ctx was not initialised by dao_init",
            };
            copy_c_string(text, out)
        }
    }
}

/// The name of status code `code` as a static NUL-terminated string, for example
/// `"DAO_STATUS_INVALID"`; `"DAO_STATUS_UNKNOWN"` for a code that is none.
#[unsafe(no_mangle)]
pub extern "C" fn dao_status_name(code: i32) -> *const c_char {
    DaoStatus::from_code(code).map_or(c"DAO_STATUS_UNKNOWN", DaoStatus::name).as_ptr()
}

/// The name of plan status `code` as a static NUL-terminated string, the one `dao-host plan`
/// writes (for example `"iteration_limit"`); `"unknown"` for a code that is none.
#[unsafe(no_mangle)]
pub extern "C" fn dao_plan_status_name(code: i32) -> *const c_char {
    const ALL: [DaoPlanStatus; 6] = [
        DaoPlanStatus::ConvergedGradient,
        DaoPlanStatus::ConvergedRelativeDecrease,
        DaoPlanStatus::IterationLimit,
        DaoPlanStatus::EvaluationLimit,
        DaoPlanStatus::Budget,
        DaoPlanStatus::LineSearchFailed,
    ];
    ALL.iter().find(|s| **s as i32 == code).map_or(c"unknown", |s| s.name()).as_ptr()
}

/// `DAO_STATUS_OK` or the error's code.
fn status(r: Result<(), DaoStatus>) -> DaoStatus {
    match r {
        Ok(()) => DaoStatus::Ok,
        Err(s) => s,
    }
}

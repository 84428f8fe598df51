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
use core::mem::MaybeUninit;

use dao_core::optimize::{Budget, Unlimited};

use crate::context::{BadArgument, Context, DaoCost, DaoGrid, DaoPlanOptions, DaoResult};
use crate::message::copy_c_string;
use crate::mission::{DAO_MAX_READINGS, DaoFix, DaoMissionOptions, DaoMissionState, DaoReading, Map, Reading};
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

/// The loaded scenario's grid (cells along x and y, the first cell's position, the spacing;
/// see `DaoGrid` for the cell order of per-cell arrays) into `*grid`.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `grid` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_grid(ctx: *mut Context, grid: *mut DaoGrid) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `grid`.
    let out = match unsafe { raw::out(grid) } {
        Ok(r) => r,
        Err(why) => return ctx.bad_argument("dao_grid", "grid", why),
    };
    match ctx.grid() {
        Ok(g) => {
            out.set(g);
            DaoStatus::Ok
        }
        Err(s) => s,
    }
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
    // SAFETY: the caller's promises, passed on.
    unsafe { fill(ctx, out, len, "dao_initial_controls", Context::initial_controls) }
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
        return ctx.bad_argument(F, "controls", BadArgument::Null);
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
    // SAFETY: the caller's promise about `should_stop` and `user`.
    unsafe { planned(should_stop, user, result_out, |budget| ctx.plan(start, options, budget)) }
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
    // SAFETY: the caller's promises, passed on.
    unsafe { fill(ctx, out, len, "dao_plan_controls", Context::plan_controls) }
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
    // SAFETY: the caller's promises, passed on.
    unsafe { fill(ctx, out, len, "dao_plan_waypoints", Context::plan_waypoints) }
}

/// Starts a live mission of the loaded scenario (see `dao_mission_replan` for the loop): the
/// whole fleet at its initial states, the scenario's initial controls as the first plan, the
/// filter at the scenario's prior. `options` gives the length `T`, the replan interval and the
/// verification rule (NULL or a zero field is an error naming it). `estimate` and `variance`
/// are the filter's storage, `cells` floats each (exactly the grid's cells, checked before they
/// are touched), overwritten with the prior;
/// **the library keeps them until `dao_mission_end`, the next `dao_mission_start`, `dao_load` or
/// `dao_init`**, and the caller neither reads nor writes them meanwhile (`dao_mission_estimate`
/// and `dao_mission_variance` copy them out). A running mission is ended first; on an error none
/// runs.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `options` is NULL or readable; `estimate` and
/// `variance` are NULL or point to `cells` writable floats each, distinct, that stay valid and
/// untouched as said above.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_start(
    ctx: *mut Context,
    options: *const DaoMissionOptions,
    estimate: *mut f32,
    variance: *mut f32,
    cells: usize,
) -> DaoStatus {
    const F: &str = "dao_mission_start";
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `options`.
    let options = match unsafe { raw::read_or_default(options) } {
        Ok(o) => o,
        Err(why) => return ctx.bad_argument(F, "options", why),
    };
    if let Err(s) = ctx.mission_cells(cells) {
        return s;
    }
    let (e, v) = (estimate as usize, variance as usize);
    let bytes = cells.saturating_mul(size_of::<f32>());
    if cells > 0 && e < v.saturating_add(bytes) && v < e.saturating_add(bytes) {
        ctx.error.set(format_args!("{F}: variance: overlaps estimate"));
        return DaoStatus::BadBuffer;
    }
    let mut arrays: [&'static mut [f32]; 2] = [&mut [], &mut []];
    for ((name, p), slot) in [("estimate", estimate), ("variance", variance)].into_iter().zip(&mut arrays) {
        if p.is_null() {
            return ctx.bad_argument(F, name, BadArgument::Null);
        }
        // Zero-initialised first: the caller's memory may be fresh (`malloc`), and the filter
        // reads only what its prior writes, but a `&mut [f32]` must hold valid floats.
        // SAFETY: the caller's promise about the array, for the mission's life (the `'static`).
        match unsafe { raw::slice_out(p, cells) } {
            Ok(out) => {
                out.iter_mut().for_each(|x| {
                    x.write(0.0);
                });
                // SAFETY: as above; every element was just written.
                match unsafe { raw::slice_mut(p, cells) } {
                    Ok(s) => *slot = s,
                    Err(why) => return ctx.bad_argument(F, name, why),
                }
            }
            Err(why) => return ctx.bad_argument(F, name, why),
        }
    }
    let [e, v] = arrays;
    status(ctx.mission_start(options, e, v))
}

/// Ends the live mission: the estimate and variance arrays are the caller's again. Not an error
/// when no mission runs.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_end(ctx: *mut Context) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    match unsafe { raw::context_mut(ctx) } {
        Ok(c) => {
            c.mission_end();
            DaoStatus::Ok
        }
        Err(s) => s,
    }
}

/// Where the mission stands (step, length, the plan's start and steps, vehicles flying, whether
/// a replan is due, whether it is over) into `*state`.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `state` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_state(ctx: *mut Context, state: *mut DaoMissionState) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `state`.
    let out = match unsafe { raw::out(state) } {
        Ok(r) => r,
        Err(why) => return ctx.bad_argument("dao_mission_state", "state", why),
    };
    match ctx.mission_state() {
        Ok(s) => {
            out.set(s);
            DaoStatus::Ok
        }
        Err(s) => s,
    }
}

/// Replans the mission at its present step: the next problem starts from the filter's variance
/// (and estimate, for a growing field) and the vehicles' present states, with the horizon
/// `min(K, T - step)`, and the planner improves the previous plan, shifted to now, within
/// `options` (as for [`dao_plan`]) and the deadline `should_stop(user)` (as for [`dao_plan`]).
/// The result goes to `*result` (may be NULL). The plan of an earlier [`dao_plan`] is discarded
/// (the two share the planner). On a planner error the plan is the shifted previous one, which
/// can still be flown.
///
/// The loop: at the start and whenever `DaoMissionState.replan_due`, call this; before every
/// step read `dao_mission_controls` (and `dao_mission_waypoints` for an autopilot); after it,
/// call `dao_mission_assimilate`; stop when `DaoMissionState.over`.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `options` is NULL or readable; `result` is
/// NULL or writable; `should_stop` is NULL or a function that may be called with `user` during
/// this call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_replan(
    ctx: *mut Context,
    options: *const DaoPlanOptions,
    should_stop: DaoShouldStop,
    user: *mut c_void,
    result: *mut DaoResult,
) -> DaoStatus {
    const F: &str = "dao_mission_replan";
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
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
    // SAFETY: the caller's promise about `should_stop` and `user`.
    unsafe { planned(should_stop, user, result_out, |budget| ctx.mission_replan(options, budget)) }
}

/// The control every vehicle of the scenario flies at the present step into `out`, `len` floats
/// (at least `vehicles * DAO_CONTROL_COMPONENTS`): `[vehicle][component]`, NaN for a lost
/// vehicle. `NO_PLAN` if the plan ends before this step (replan), `INVALID` once it is over.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `out` is NULL or points to `len` writable
/// floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_controls(ctx: *mut Context, out: *mut f32, len: usize) -> DaoStatus {
    // SAFETY: the caller's promises, passed on.
    unsafe { fill(ctx, out, len, "dao_mission_controls", Context::mission_controls) }
}

/// The positions the rest of the plan passes, for an autopilot, into `out`, `len` floats: for
/// every vehicle of the scenario `points = plan_start + plan_steps - step + 1` positions `(x, y)`
/// (where it is, then where each remaining control takes it), `[vehicle][point][component]`,
/// NaN for a lost vehicle; `points` goes to `*points` (may be NULL). `len` must be at least
/// `vehicles * points * DAO_WAYPOINT_COMPONENTS` (`vehicles * (DAO_MAX_STEPS + 1) *
/// DAO_WAYPOINT_COMPONENTS` always is).
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `out` is NULL or points to `len` writable
/// floats; `points` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_waypoints(
    ctx: *mut Context,
    out: *mut f32,
    len: usize,
    points: *mut usize,
) -> DaoStatus {
    const F: &str = "dao_mission_waypoints";
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    let points_out = if points.is_null() {
        None
    } else {
        // SAFETY: the caller's promise about `points`.
        match unsafe { raw::out(points) } {
            Ok(p) => Some(p),
            Err(why) => return ctx.bad_argument(F, "points", why),
        }
    };
    // SAFETY: the caller's promise about `out`.
    let out = match unsafe { raw::slice_out(out, len) } {
        Ok(out) => out,
        Err(why) => return ctx.bad_argument(F, "out", why),
    };
    match ctx.mission_waypoints(out) {
        Ok(n) => {
            if let Some(p) = points_out {
                p.set(n);
            }
            DaoStatus::Ok
        }
        Err(s) => s,
    }
}

/// Executes the present step `s` with what happened in it; `at` is the step the fixes and
/// readings are of, `s + 1` (`DaoMissionState.step + 1`: a station that missed a step is told
/// so rather than the filter mislaid). Every flying vehicle flew its control
/// (`dao_mission_controls`); `fixes` (`n_fixes` of them, NULL when 0) say where vehicles
/// actually are after it (a vehicle without a fix is where its control took it); `readings`
/// (`n_readings`, NULL when 0; at most `DAO_MAX_READINGS`, in ascending order of sensor:
/// vehicles by index, then fixed sensors by index) are the sensors' measurements of every cell,
/// with the noise of the scenario's sensor models, a vehicle's taken where it is after the
/// step. The filter predicts and assimilates them and the mission advances one step.
/// Everything is checked first, and on an error nothing changes; the message names the
/// argument and field (`dao_mission_assimilate: readings[0].values[17]: must be finite, got
/// NaN`).
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `fixes` is NULL or points to `n_fixes`
/// readable fixes; `readings` is NULL or points to `n_readings` readable readings, each of whose
/// `values` is NULL or points to `len` readable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_assimilate(
    ctx: *mut Context,
    at: u32,
    fixes: *const DaoFix,
    n_fixes: usize,
    readings: *const DaoReading,
    n_readings: usize,
) -> DaoStatus {
    const F: &str = "dao_mission_assimilate";
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `fixes`.
    let fixes = match unsafe { raw::slice(fixes, n_fixes) } {
        Ok(f) => f,
        Err(why) => return ctx.bad_argument(F, "fixes", why),
    };
    // SAFETY: the caller's promise about `readings`.
    let given = match unsafe { raw::slice(readings, n_readings) } {
        Ok(r) => r,
        Err(why) => return ctx.bad_argument(F, "readings", why),
    };
    if given.len() > DAO_MAX_READINGS {
        ctx.error.set(format_args!("{F}: n_readings: {} exceeds DAO_MAX_READINGS = {DAO_MAX_READINGS}", given.len()));
        return DaoStatus::Capacity;
    }
    let mut list = [Reading { kind: 0, index: 0, values: &[] }; DAO_MAX_READINGS];
    for (i, (r, slot)) in given.iter().zip(&mut list).enumerate() {
        if r.values.is_null() {
            ctx.error.set(format_args!("{F}: readings[{i}].values is NULL"));
            return DaoStatus::NullPointer;
        }
        // SAFETY: the caller's promise about each reading's values.
        match unsafe { raw::slice(r.values, r.len) } {
            Ok(values) => *slot = Reading { kind: r.kind, index: r.index, values },
            Err(why) => return ctx.bad_argument(F, format_args!("readings[{i}].values"), why),
        }
    }
    status(ctx.mission_assimilate(at, fixes, list.get(..given.len()).unwrap_or_default()))
}

/// Records that the scenario's vehicle `vehicle` is lost: it leaves the plan, and the next
/// replan plans for the others. `INVALID` if it is not flying.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_lose(ctx: *mut Context, vehicle: u32) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    match unsafe { raw::context_mut(ctx) } {
        Ok(c) => status(c.mission_lose(vehicle)),
        Err(s) => s,
    }
}

/// Copies the filter's estimate (field units, one entry per cell, the grid's cell order) into
/// `out`, `len` floats (at least the grid's cells).
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `out` is NULL or points to `len` writable
/// floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_estimate(ctx: *mut Context, out: *mut f32, len: usize) -> DaoStatus {
    // SAFETY: the caller's promises, passed on.
    unsafe { fill(ctx, out, len, "dao_mission_estimate", |c, out| c.mission_map(Map::Estimate, out)) }
}

/// Copies the filter's variance (field units², one entry per cell) into `out`, `len` floats (at
/// least the grid's cells).
///
/// # Safety
///
/// As [`dao_mission_estimate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_variance(ctx: *mut Context, out: *mut f32, len: usize) -> DaoStatus {
    // SAFETY: the caller's promises, passed on.
    unsafe { fill(ctx, out, len, "dao_mission_variance", |c, out| c.mission_map(Map::Variance, out)) }
}

/// The filter's weighted variance `sum_j t_j p_j` (the scenario's target weights) into `*out`.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dao_mission_weighted_variance(ctx: *mut Context, out: *mut f32) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `out`.
    let place = match unsafe { raw::out(out) } {
        Ok(r) => r,
        Err(why) => return ctx.bad_argument("dao_mission_weighted_variance", "out", why),
    };
    match ctx.mission_weighted_variance() {
        Ok(w) => {
            place.set(w);
            DaoStatus::Ok
        }
        Err(s) => s,
    }
}

/// The body of a call that fills one caller array `out` of `len` floats: checks the context and
/// the array, then lets `fill` write it; errors about the array name `out` in `function`.
///
/// # Safety
///
/// `ctx` is a context from [`dao_init`] (or NULL); `out` is NULL or points to `len` writable
/// floats.
unsafe fn fill(
    ctx: *mut Context,
    out: *mut f32,
    len: usize,
    function: &str,
    fill: impl FnOnce(&mut Context, &mut [MaybeUninit<f32>]) -> Result<(), DaoStatus>,
) -> DaoStatus {
    // SAFETY: the caller's promise about `ctx`.
    let ctx = match unsafe { raw::context_mut(ctx) } {
        Ok(c) => c,
        Err(s) => return s,
    };
    // SAFETY: the caller's promise about `out`.
    match unsafe { raw::slice_out(out, len) } {
        Ok(out) => status(fill(ctx, out)),
        Err(why) => ctx.bad_argument(function, "out", why),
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

/// Runs `plan` under the caller's deadline (`should_stop(user)`; none when NULL) and writes its
/// result to `out`, when given: the end of [`dao_plan`] and [`dao_mission_replan`].
///
/// # Safety
///
/// `should_stop` is NULL or a function that may be called with `user` during this call.
unsafe fn planned(
    should_stop: DaoShouldStop,
    user: *mut c_void,
    out: Option<raw::Out<'_, DaoResult>>,
    plan: impl FnOnce(&mut dyn Budget) -> Result<DaoResult, DaoStatus>,
) -> DaoStatus {
    let run = match should_stop {
        Some(f) => {
            // SAFETY: the caller promises that `f(user)` may be called during this call, which
            // is the callback's whole life.
            let mut budget = unsafe { Callback::new(f, user) };
            plan(&mut budget)
        }
        None => plan(&mut Unlimited),
    };
    match run {
        Ok(r) => {
            if let Some(out) = out {
                out.set(r);
            }
            DaoStatus::Ok
        }
        Err(s) => s,
    }
}

/// `DAO_STATUS_OK` or the error's code.
fn status(r: Result<(), DaoStatus>) -> DaoStatus {
    match r {
        Ok(()) => DaoStatus::Ok,
        Err(s) => s,
    }
}

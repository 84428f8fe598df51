//! The opaque context behind `dao_context *` and everything it does, in safe Rust on slices:
//! load a scenario, evaluate `J` and its gradient, plan, read the plan. [`crate::api`] turns the
//! C arguments into these slices (through [`crate::raw`]) and calls the methods here.
//!
//! Array layout, for controls, the gradient and waypoints alike: row-major
//! `[vehicle][step][component]`, `f32`, with [`DAO_CONTROL_COMPONENTS`] components per control
//! (a vehicle model with fewer inputs has zeros in the rest) and [`DAO_WAYPOINT_COMPONENTS`] per
//! waypoint. Controls and gradients have `steps = K` entries per vehicle, waypoints `K + 1`
//! (step 0, the start, then the position after every control).
//!
//! Memory: `size_of::<Context>()` is dominated by the planner, as in `dao_core::plan`'s formula:
//! with `C = size_of::<FfiControls>()`, the workspace, `(6 + 2M) C` for the L-BFGS state, and
//! five more controls-sized arrays (bounds, initial controls, the evaluation's input and
//! gradient). `dao_context_size()` returns it.

use core::fmt;
use core::mem::MaybeUninit;

use dao_core::controls::Controls;
use dao_core::dynamics::{CONTROL_CAP, State};
use dao_core::filter::Filter;
use dao_core::optimize::{Budget, Silent, Vector};
use dao_core::plan::{Outcome, WorkspaceEvaluator};
use dao_core::sweep::Maps;
use dao_core::{Error, Real};

use crate::capacity::{
    DAO_CONTROL_COMPONENTS, DAO_MAX_VEHICLES, DAO_WAYPOINT_COMPONENTS, FfiControls, FfiLoaded, FfiMission, FfiSearch,
    FfiWorkspace, HISTORY,
};
use crate::message::Message;
use crate::status::{DaoPlanStatus, DaoStatus};

/// `J` and its two terms at some controls (`DaoCost` in C).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DaoCost {
    /// `J = trace + effort`.
    pub total: f32,
    /// `trace(T P_F)`, the forecast uncertainty.
    pub trace: f32,
    /// The vehicles' control effort and penalties.
    pub effort: f32,
}

/// What the last planning run produced (`DaoResult` in C); the plan itself is read with
/// `dao_plan_controls` and `dao_plan_waypoints`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DaoResult {
    /// `J` at the initial controls.
    pub j_initial: f32,
    /// `J` of the plan (never above `j_initial`).
    pub j_final: f32,
    /// `trace(T P_F)` of the plan.
    pub trace: f32,
    /// Control effort and penalties of the plan.
    pub effort: f32,
    /// Iterations (accepted steps).
    pub iterations: u32,
    /// Evaluations of `J` and its gradient, the start point included.
    pub evaluations: u32,
    /// How the run ended.
    pub status: DaoPlanStatus,
}

impl DaoResult {
    /// The result of a planning run's outcome.
    pub(crate) fn of(outcome: &Outcome<f32, HISTORY>) -> Self {
        let r = &outcome.report;
        DaoResult {
            j_initial: outcome.initial.total,
            j_final: outcome.cost.total,
            trace: outcome.cost.trace,
            effort: outcome.cost.effort,
            iterations: u32::try_from(r.iterations).unwrap_or(u32::MAX),
            evaluations: u32::try_from(r.evaluations).unwrap_or(u32::MAX),
            status: DaoPlanStatus::of(r.status),
        }
    }
}

/// The loaded scenario's grid (`DaoGrid` in C): cell `j` is at `(origin_x + (j % nx) *
/// spacing_x, origin_y + (j / nx) * spacing_y)` (length units), so per-cell arrays run along x
/// first.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DaoGrid {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Position `x` of cell 0.
    pub origin_x: f32,
    /// Position `y` of cell 0.
    pub origin_y: f32,
    /// Distance between neighbouring cells along x.
    pub spacing_x: f32,
    /// Distance between neighbouring cells along y.
    pub spacing_y: f32,
}

/// How to plan (`DaoPlanOptions` in C); zero in a field keeps the scenario's or the library's
/// choice. `NULL` options to `dao_plan` are all zeros.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DaoPlanOptions {
    /// Most iterations, replacing the scenario's `optimizer.max_iterations` (as `dao-host plan
    /// --max-iters`); 0 keeps the scenario's.
    pub max_iterations: u32,
    /// L-BFGS pairs the run keeps, at most `DAO_LBFGS_PAIRS`; 0 keeps all `DAO_LBFGS_PAIRS`
    /// (dao-host's value). Changes the bits of the plan: `m` pairs give the bits of a dao-core
    /// planner with `M = m` (the firmware's 4, say), lanes being equal.
    pub lbfgs_pairs: u32,
}

/// A C argument that [`crate::raw`] could not turn into a reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BadArgument {
    /// NULL where a pointer is needed.
    Null,
    /// A pointer not aligned for its type.
    Misaligned,
    /// A length whose bytes exceed `isize::MAX`.
    TooLong,
}

/// The opaque context (`dao_context` in C): all the library's state, in the caller's buffer,
/// placed there by `dao_init`. Its size is `dao_context_size()`; C never looks inside.
pub struct Context {
    /// [`Self::TAG`] once initialised: checked by every call, to catch a buffer that was never
    /// initialised or was overwritten.
    pub(crate) tag: u64,
    /// The loaded scenario (its arrays borrow the caller's bytes).
    pub(crate) loaded: FfiLoaded,
    /// Whether [`Self::loaded`] holds a scenario.
    pub(crate) has_scenario: bool,
    /// The scenario's initial controls.
    pub(crate) initial: FfiControls,
    /// The caller's controls of an evaluation, or the warm start of a plan.
    pub(crate) input: FfiControls,
    /// The gradient of an evaluation.
    pub(crate) grad: FfiControls,
    /// Where evaluations run.
    pub(crate) workspace: FfiWorkspace,
    /// The optimiser's state and bounds, and the best plan.
    pub(crate) search: FfiSearch,
    /// The result of the last planning run since the scenario was loaded.
    pub(crate) result: Option<DaoResult>,
    /// The last error's message.
    pub(crate) error: Message,
    /// The live mission's state: its step, the vehicles flying and its plan
    /// ([`crate::mission`]).
    pub(crate) mission: FfiMission,
    /// The live mission's filter over the caller's two per-cell arrays; `None` when no mission
    /// runs.
    pub(crate) filter: Option<Filter<'static, f32>>,
    /// The live mission's vehicle states, in the scenario's numbering (the first `vehicles`).
    pub(crate) states: [State<f32>; DAO_MAX_VEHICLES],
    /// Whether the live mission has replanned since it started (until then a replan is due:
    /// its plan is the scenario's initial controls).
    pub(crate) replanned: bool,
}

/// Entries per control in the caller's arrays, checked against the core's.
const _: () = assert!(DAO_CONTROL_COMPONENTS == CONTROL_CAP);

impl Context {
    /// The value of [`Self::tag`] of an initialised context (`"dao-ctx1"` in ASCII).
    pub(crate) const TAG: u64 = u64::from_le_bytes(*b"dao-ctx1");

    /// Records the error `e` of `function` and returns its code.
    pub(crate) fn fail(&mut self, function: &str, e: &Error) -> DaoStatus {
        self.error.set(format_args!("{function}: {e}"));
        DaoStatus::of(e)
    }

    /// Records that argument `name` of `function` is unusable and returns the code.
    pub(crate) fn bad_argument(&mut self, function: &str, name: impl fmt::Display, why: BadArgument) -> DaoStatus {
        let (text, status) = match why {
            BadArgument::Null => ("is NULL", DaoStatus::NullPointer),
            BadArgument::Misaligned => ("is not aligned for its type", DaoStatus::BadBuffer),
            BadArgument::TooLong => ("has a length beyond isize::MAX bytes", DaoStatus::ArrayTooShort),
        };
        self.error.set(format_args!("{function}: {name} {text}"));
        status
    }

    /// Records that array `name` of `function` holds `got` entries where `need` are needed.
    pub(crate) fn too_short(&mut self, function: &str, name: &str, need: usize, got: usize, layout: &str) -> DaoStatus {
        self.error.set(format_args!("{function}: {name}: length {got} is shorter than {need} ({layout})"));
        DaoStatus::ArrayTooShort
    }

    /// Forgets the scenario, the plan and the mission (the bytes and the mission's arrays are no
    /// longer borrowed).
    pub(crate) fn unload(&mut self) {
        self.mission_end();
        self.loaded.clear();
        self.has_scenario = false;
        self.result = None;
    }

    /// Loads the postcard scenario `bytes`, which stay borrowed until the next load, unload or
    /// re-initialisation. Validates everything, including the actuator limits; on an error
    /// nothing is loaded.
    pub(crate) fn load(&mut self, bytes: &'static [u8]) -> Result<(), DaoStatus> {
        const F: &str = "dao_load";
        self.unload();
        if let Err(e) = dao_core::scenario::load_into(bytes, &mut self.initial, &mut self.loaded) {
            return Err(self.fail(F, &e));
        }
        if let Err(e) = dao_core::plan::check_limits(&self.loaded.problem, &self.loaded.limits) {
            self.unload();
            return Err(self.fail(F, &e));
        }
        self.has_scenario = true;
        Ok(())
    }

    /// The loaded scenario's vehicles and steps.
    pub(crate) fn shape(&mut self, function: &str) -> Result<(usize, usize), DaoStatus> {
        if !self.has_scenario {
            self.error.set(format_args!("{function}: no scenario is loaded (dao_load)"));
            return Err(DaoStatus::NoScenario);
        }
        let p = &self.loaded.problem;
        Ok((p.fleet().len(), p.steps()))
    }

    /// The loaded scenario's grid.
    pub(crate) fn grid(&mut self) -> Result<DaoGrid, DaoStatus> {
        self.shape("dao_grid")?;
        let g = self.loaded.problem.grid();
        let ([origin_x, origin_y], [spacing_x, spacing_y]) = (g.origin(), g.spacing());
        Ok(DaoGrid { nx: g.nx(), ny: g.ny(), origin_x, origin_y, spacing_x, spacing_y })
    }

    /// Entries of a controls (or gradient) array: `vehicles * steps * DAO_CONTROL_COMPONENTS`.
    pub(crate) fn controls_len(&mut self, function: &str) -> Result<usize, DaoStatus> {
        let (v, k) = self.shape(function)?;
        Ok(v * k * DAO_CONTROL_COMPONENTS)
    }

    /// Entries of a waypoints array: `vehicles * (steps + 1) * DAO_WAYPOINT_COMPONENTS`.
    pub(crate) fn waypoints_len(&mut self, function: &str) -> Result<usize, DaoStatus> {
        let (v, k) = self.shape(function)?;
        Ok(v * (k + 1) * DAO_WAYPOINT_COMPONENTS)
    }

    /// Checks that `array` named `name` holds at least a controls array.
    fn check_controls(&mut self, function: &str, name: &str, got: usize) -> Result<usize, DaoStatus> {
        let need = self.controls_len(function)?;
        if got < need {
            return Err(self.too_short(function, name, need, got, "vehicles x steps x DAO_CONTROL_COMPONENTS"));
        }
        Ok(need)
    }

    /// Copies the scenario's initial controls into `out` (at least `controls_len` entries).
    pub(crate) fn initial_controls(&mut self, out: &mut [MaybeUninit<f32>]) -> Result<(), DaoStatus> {
        self.check_controls("dao_initial_controls", "out", out.len())?;
        write_controls(&self.initial, out);
        Ok(())
    }

    /// Reads the caller's `controls` into [`Self::input`], shaped like the scenario's; the
    /// components a vehicle's model does not use are ignored (set to zero).
    fn read_input(&mut self, function: &str, controls: &[f32]) -> Result<(), DaoStatus> {
        self.check_controls(function, "controls", controls.len())?;
        let (vehicles, steps) = self.shape(function)?;
        if let Err(e) = self.input.reset(vehicles, steps) {
            return Err(self.fail(function, &e));
        }
        let mut src = controls.chunks_exact(DAO_CONTROL_COMPONENTS);
        for (v, vehicle) in self.loaded.problem.fleet().iter().enumerate() {
            let used = vehicle.dynamics.control_dim();
            for (dst, src) in self.input.vehicle_mut(v).iter_mut().zip(&mut src) {
                for (c, (d, s)) in dst.iter_mut().zip(src).enumerate() {
                    *d = if c < used { *s } else { 0.0 };
                }
            }
        }
        Ok(())
    }

    /// `J` at `controls` (a controls array) and, when `grad` is given, `dJ/du` into it (same
    /// layout; at least `controls_len` entries).
    pub(crate) fn evaluate(
        &mut self,
        controls: &[f32],
        grad: Option<&mut [MaybeUninit<f32>]>,
    ) -> Result<DaoCost, DaoStatus> {
        const F: &str = "dao_evaluate";
        self.read_input(F, controls)?;
        if let Some(g) = grad.as_deref() {
            self.check_controls(F, "grad", g.len())?;
        }
        let problem = &self.loaded.problem;
        let cost = match grad {
            Some(g) => {
                let cost = self.workspace.gradient(problem, &self.input, &mut self.grad, Maps::default());
                if cost.is_ok() {
                    write_controls(&self.grad, g);
                }
                cost
            }
            None => self.workspace.evaluate(problem, &self.input, Maps::default()),
        };
        match cost {
            Ok(c) => Ok(DaoCost { total: c.total, trace: c.trace, effort: c.effort }),
            Err(e) => Err(self.fail(F, &e)),
        }
    }

    /// Plans the loaded scenario with its optimiser settings, from `start` (a controls array) or,
    /// when `None`, from the scenario's initial controls, with `options` (see [`DaoPlanOptions`]).
    /// `budget` is polled between
    /// iterations, before every trial evaluation and between two bands of cells inside one; when
    /// it answers `true` the run ends with the best plan so far and status `BUDGET`.
    ///
    /// This is `dao_core::plan::Planner::plan` (whose limits were checked at load), run on the
    /// context's own workspace and search.
    pub(crate) fn plan(
        &mut self,
        start: Option<&[f32]>,
        options: DaoPlanOptions,
        budget: &mut dyn Budget,
    ) -> Result<DaoResult, DaoStatus> {
        const F: &str = "dao_plan";
        self.result = None;
        self.shape(F)?;
        match start {
            Some(u) => self.read_input(F, u)?,
            None => self.input.copy_from(&self.initial),
        }
        let mut settings = self.loaded.optimizer.settings::<f32>();
        if options.max_iterations > 0 {
            settings.stopping.max_iterations = options.max_iterations as usize;
        }
        if options.lbfgs_pairs > 0 {
            settings.pairs = Some(options.lbfgs_pairs as usize);
        }
        let problem = &self.loaded.problem;
        let mut evaluator = WorkspaceEvaluator { problem, workspace: &mut self.workspace };
        let run: dao_core::Result<Outcome<f32, HISTORY>> =
            self.search.run(&mut evaluator, &self.input, &self.loaded.limits, &settings, budget, &mut Silent);
        let outcome = match run {
            Ok(o) => o,
            Err(e) => return Err(self.fail(F, &e)),
        };
        let result = DaoResult::of(&outcome);
        self.result = Some(result);
        Ok(result)
    }

    /// The last plan's result.
    pub(crate) fn plan_result(&mut self, function: &str) -> Result<DaoResult, DaoStatus> {
        self.shape(function)?;
        match self.result {
            Some(r) => Ok(r),
            None => {
                self.error.set(format_args!("{function}: no plan since the scenario was loaded (dao_plan)"));
                Err(DaoStatus::NoPlan)
            }
        }
    }

    /// Copies the last plan's controls into `out` (a controls array).
    pub(crate) fn plan_controls(&mut self, out: &mut [MaybeUninit<f32>]) -> Result<(), DaoStatus> {
        const F: &str = "dao_plan_controls";
        self.plan_result(F)?;
        self.check_controls(F, "out", out.len())?;
        write_controls(self.search.best(), out);
        Ok(())
    }

    /// Writes the last plan's waypoints into `out` (a waypoints array): every vehicle's position
    /// at steps `0..=K`, step 0 being its start, from a rollout of the plan (the same bits as
    /// `dao-host plan`'s `waypoints`).
    pub(crate) fn plan_waypoints(&mut self, out: &mut [MaybeUninit<f32>]) -> Result<(), DaoStatus> {
        const F: &str = "dao_plan_waypoints";
        self.plan_result(F)?;
        let need = self.waypoints_len(F)?;
        if out.len() < need {
            return Err(self.too_short(F, "out", need, out.len(), "vehicles x (steps + 1) x DAO_WAYPOINT_COMPONENTS"));
        }
        let problem = &self.loaded.problem;
        if let Err(e) = self.workspace.rollout(problem, self.search.best()) {
            return Err(self.fail(F, &e));
        }
        let steps = problem.steps();
        let mut dst = out.chunks_exact_mut(DAO_WAYPOINT_COMPONENTS);
        for (vehicle, later) in problem.fleet().iter().zip(self.workspace.positions().iter()) {
            let start = vehicle.dynamics.position(&vehicle.initial);
            // The finite side first: `zip` pulls from its left iterator before its right one.
            for (p, d) in core::iter::once(&start).chain(later.iter().take(steps)).zip(&mut dst) {
                d.iter_mut().zip(p).for_each(|(d, x)| {
                    d.write(*x);
                });
            }
        }
        Ok(())
    }
}

/// Copies `u` into the caller's array `out` (`[vehicle][step][component]`, long enough).
fn write_controls<T: Real, const NV: usize, const NK: usize>(u: &Controls<T, NV, NK>, out: &mut [MaybeUninit<T>]) {
    let mut dst = out.chunks_exact_mut(DAO_CONTROL_COMPONENTS);
    for v in 0..u.vehicles() {
        // The finite side first: `zip` pulls from its left iterator before its right one.
        for (e, d) in u.vehicle(v).iter().zip(&mut dst) {
            d.iter_mut().zip(e).for_each(|(d, x)| {
                d.write(*x);
            });
        }
    }
}

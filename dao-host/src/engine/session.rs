//! A scenario loaded on the host, evaluated: `J`, its parts and its gradient, in `f32` or `f64`.
//!
//! [`Session`] loads validated postcard bytes with [`dao_core::scenario::load`] at the host's
//! capacities and owns the (boxed) workspace of the core's evaluation, so the host computes
//! exactly what a vehicle computes in the same precision. [`Evaluation`] is the `f64` summary
//! that `dao-host eval --json` prints.

use dao_core::Real;
use dao_core::sweep::Maps;
use dao_core::workspace::{Cost, Workspace};
use serde::Serialize;

use crate::engine::capacity::{HostControls, HostEngine, HostLoaded, HostProblem, STEPS, VEHICLES};
use crate::engine::zeroed::boxed;
use crate::format::controls_file::{ControlShape, ControlTable};

/// The arithmetic an evaluation runs in (also the `--precision` argument).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Precision {
    /// Single precision, as on the vehicles' microcontrollers.
    F32,
    /// Double precision.
    F64,
}

impl Precision {
    /// `"f32"` or `"f64"`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// A loaded scenario and the storage to evaluate it in precision `T`.
pub struct Session<'a, T: Real> {
    loaded: HostLoaded<'a, T>,
    initial: Box<HostControls<T>>,
    engine: HostEngine<T>,
    shape: ControlShape,
}

impl<'a, T: Real> Session<'a, T> {
    /// Decodes, validates and loads the postcard `bytes` (see [`crate::engine::stack`] about the stack
    /// this needs in unoptimised builds).
    pub fn load(bytes: &'a [u8]) -> dao_core::Result<Self> {
        let mut initial = boxed::<HostControls<T>>();
        let loaded = dao_core::scenario::load::<T, VEHICLES, STEPS>(bytes, &mut initial)?;
        let shape = ControlShape::of(&loaded.problem);
        Ok(Self { loaded, initial, engine: HostEngine::new(1), shape })
    }

    /// Evaluates on `threads` threads from now on (bands of cells in parallel, summed in a fixed
    /// order: the results are the same bits for any count).
    pub fn set_threads(&mut self, threads: usize) {
        self.engine.set_threads(threads);
    }

    /// What [`dao_core::scenario::load`] returned: problem, limits, optimiser settings.
    pub fn loaded(&self) -> &HostLoaded<'a, T> {
        &self.loaded
    }

    /// The problem.
    pub fn problem(&self) -> &HostProblem<'a, T> {
        &self.loaded.problem
    }

    /// The shape of the problem's controls.
    pub fn shape(&self) -> &ControlShape {
        &self.shape
    }

    /// The scenario's initial controls (rounded to `T`).
    pub fn initial(&self) -> &HostControls<T> {
        &self.initial
    }

    /// A copy of the scenario's initial controls on the heap, in time proportional to the
    /// scenario (only its vehicles x steps are copied, not the capacity).
    pub fn initial_copy(&self) -> dao_core::Result<Box<HostControls<T>>> {
        let mut out = boxed::<HostControls<T>>();
        let (vehicles, steps) = (self.initial.vehicles(), self.initial.steps());
        out.reset(vehicles, steps)?;
        for v in 0..vehicles {
            out.vehicle_mut(v).copy_from_slice(self.initial.vehicle(v));
        }
        Ok(out)
    }

    /// Controls from a table of the right shape (check it with [`ControlShape::check`] first),
    /// rounded to `T`.
    pub fn controls_of(&self, table: &ControlTable) -> dao_core::Result<Box<HostControls<T>>> {
        let mut out = boxed::<HostControls<T>>();
        self.shape.fill(table, &mut out)?;
        Ok(out)
    }

    /// `J` and its parts at `controls` (forward pass only).
    pub fn cost(&mut self, controls: &HostControls<T>) -> dao_core::Result<Cost<T>> {
        self.engine.evaluate(&self.loaded.problem, controls, None, Maps::default())
    }

    /// `J`, its parts and the gradient (into `grad`) at `controls`.
    pub fn gradient(&mut self, controls: &HostControls<T>, grad: &mut HostControls<T>) -> dao_core::Result<Cost<T>> {
        self.engine.evaluate(&self.loaded.problem, controls, Some(grad), Maps::default())
    }

    /// Every vehicle's position `(x, y)` at steps `0..=K` under `controls`:
    /// `waypoints[i][k]`.
    pub fn waypoints(&mut self, controls: &HostControls<T>) -> dao_core::Result<Vec<Vec<[f64; 2]>>> {
        self.engine.evaluate(&self.loaded.problem, controls, None, Maps::default())?;
        Ok(waypoints(&self.loaded.problem, self.engine.workspace()))
    }

    /// The summary of `J` and its gradient at `controls`, in `f64`.
    pub fn evaluation(&mut self, controls: &HostControls<T>) -> dao_core::Result<Evaluation> {
        let mut grad = boxed::<HostControls<T>>();
        let cost = self.gradient(controls, &mut grad)?;
        Ok(Evaluation {
            precision: T::NAME,
            cost: cost.total.as_f64(),
            trace_term: cost.trace.as_f64(),
            effort_term: cost.effort.as_f64(),
            gradient: self.shape.table(&grad),
        })
    }
}

/// Every vehicle's position `(x, y)` at steps `0..=K` after the last rollout of `workspace`
/// (step 0 from the initial states): `waypoints[i][k]`.
pub fn waypoints<T: Real, const B: usize>(
    problem: &HostProblem<'_, T>,
    workspace: &Workspace<T, VEHICLES, STEPS, B>,
) -> Vec<Vec<[f64; 2]>> {
    let positions = workspace.positions();
    problem
        .fleet()
        .iter()
        .zip(positions.iter())
        .map(|(v, later)| {
            let start = v.dynamics.position(&v.initial).map(|x| x.as_f64());
            let later = later.iter().take(problem.steps()).map(|p| p.map(|x| x.as_f64()));
            std::iter::once(start).chain(later).collect()
        })
        .collect()
}

/// `J`, its two terms and its gradient, as `dao-host eval --json` prints them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// `"f32"` or `"f64"`: the arithmetic used (the numbers are converted to `f64` exactly).
    pub precision: &'static str,
    /// `J = trace_term + effort_term`.
    pub cost: f64,
    /// `trace(T P_F)`.
    pub trace_term: f64,
    /// The vehicles' control effort, `sum 1/2 u^T Qu u`.
    pub effort_term: f64,
    /// `dJ/du`, `gradient[i][k][c]`, in the controls-file shape.
    pub gradient: ControlTable,
}

impl Evaluation {
    /// Euclidean norm of the gradient.
    pub fn gradient_norm(&self) -> f64 {
        self.gradient.iter().flatten().flatten().map(|g| g * g).sum::<f64>().sqrt()
    }

    /// Largest absolute gradient component.
    pub fn gradient_max(&self) -> f64 {
        self.gradient.iter().flatten().flatten().fold(0.0, |m, g| m.max(g.abs()))
    }
}

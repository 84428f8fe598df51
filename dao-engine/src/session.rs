//! A scenario loaded on the host, evaluated: `J`, its parts and its gradient, in `f32` or `f64`.
//!
//! [`Session`] loads validated postcard bytes with [`dao_core::scenario::load`] at the host's
//! capacities and owns the (boxed) workspace of the core's evaluation, so the host computes
//! exactly what a vehicle computes in the same precision. [`Evaluation`] is the `f64` summary
//! that `dao-host eval --json` prints.

use dao_core::Real;
use dao_core::problem::ProblemIn;
use dao_core::storage::{List, Table};
use dao_core::sweep::Maps;
use dao_core::vehicle::Vehicle;
use dao_core::workspace::Cost;
use serde::Serialize;

use crate::capacity::{Grown, HostControls, HostLoaded, HostProblem, LANES};
use crate::format::controls_file::{ControlShape, ControlTable};
use crate::parallel::Parallel;

/// The arithmetic an evaluation runs in (also the `--precision` argument).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Precision {
    /// Single precision, as on the vehicles' microcontrollers.
    F32,
    /// Double precision.
    F64,
}

impl Precision {
    /// The precision of the scalar `T`.
    pub fn of<T: Real>() -> Self {
        if T::BITS == 32 { Precision::F32 } else { Precision::F64 }
    }

    /// `"f32"` or `"f64"`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// The threaded evaluation with each lane count the host is built for
/// ([`crate::capacity::LANE_CHOICES`]).
enum Lanes<T: Real> {
    /// `B = 1`.
    One(Parallel<T, Grown, 1>),
    /// `B = 2`.
    Two(Parallel<T, Grown, 2>),
    /// `B = 4`.
    Four(Parallel<T, Grown, 4>),
    /// `B = 8`.
    Eight(Parallel<T, Grown, 8>),
}

/// Runs `$body` with `$e` bound to the engine, whatever its lane count.
macro_rules! with_engine {
    ($engine:expr, $e:ident => $body:expr) => {
        match $engine {
            Lanes::One($e) => $body,
            Lanes::Two($e) => $body,
            Lanes::Four($e) => $body,
            Lanes::Eight($e) => $body,
        }
    };
}

impl<T: Real> Lanes<T> {
    /// An engine with `lanes` lanes (one of the choices; anything else is taken as 8) on
    /// `threads` threads.
    fn new(lanes: usize, threads: usize) -> Self {
        match lanes {
            1 => Lanes::One(Parallel::new(threads)),
            2 => Lanes::Two(Parallel::new(threads)),
            4 => Lanes::Four(Parallel::new(threads)),
            _ => Lanes::Eight(Parallel::new(threads)),
        }
    }

    /// The lane count `B`.
    fn lanes(&self) -> usize {
        match self {
            Lanes::One(_) => 1,
            Lanes::Two(_) => 2,
            Lanes::Four(_) => 4,
            Lanes::Eight(_) => 8,
        }
    }
}

/// A loaded scenario and the storage to evaluate it in precision `T`.
pub struct Session<'a, T: Real> {
    loaded: HostLoaded<'a, T>,
    initial: Box<HostControls<T>>,
    engine: Lanes<T>,
    shape: ControlShape,
}

impl<'a, T: Real> Session<'a, T> {
    /// Decodes, validates and loads the postcard `bytes` (see [`crate::stack`] about the stack
    /// this needs in unoptimised builds).
    pub fn load(bytes: &'a [u8]) -> dao_core::Result<Self> {
        let mut initial = Box::new(HostControls::<T>::empty());
        let loaded = dao_core::scenario::load::<T, crate::capacity::Grown>(bytes, &mut initial)?;
        let shape = ControlShape::of(&loaded.problem);
        Ok(Self { loaded, initial, engine: Lanes::new(LANES, 1), shape })
    }

    /// Evaluates on `threads` threads from now on (bands of cells in parallel, summed in a fixed
    /// order: the results are the same bits for any count).
    pub fn set_threads(&mut self, threads: usize) {
        with_engine!(&mut self.engine, e => e.set_threads(threads));
    }

    /// Sweeps `lanes` cells per block from now on, one of
    /// [`LANE_CHOICES`](crate::capacity::LANE_CHOICES) (the results' bits depend on it:
    /// a vehicle's lane count reproduces its numbers). The thread count is kept.
    ///
    /// # Errors
    ///
    /// An input error naming `name` (the flag or argument of the count) for any other count.
    pub fn set_lanes(&mut self, lanes: usize, name: &str) -> crate::error::Result<()> {
        crate::capacity::check_lanes(lanes, name)?;
        if lanes != self.engine.lanes() {
            let threads = with_engine!(&self.engine, e => e.threads());
            self.engine = Lanes::new(lanes, threads);
        }
        Ok(())
    }

    /// The lane count `B` evaluations use.
    pub fn lanes(&self) -> usize {
        self.engine.lanes()
    }

    /// Shares the bands with other processes through `split` from now on (see
    /// [`dao_ensemble::split`]; `None`: this process sweeps every band).
    pub fn set_split(&mut self, split: Option<Box<dyn dao_ensemble::split::Split<T>>>) {
        with_engine!(&mut self.engine, e => e.set_split(split));
    }

    /// Swaps the held cells' values of `held` in for the lean scenario's uniform stand-ins
    /// ([`crate::held`]): from now on this session evaluates only bands inside the
    /// held cells (with a split, [`Self::set_split`]). On error the session is unchanged.
    ///
    /// # Errors
    ///
    /// The field's errors, as [`dao_core::problem::Problem::with_field`] checks it.
    pub fn hold(&mut self, held: &'a crate::held::Held) -> dao_core::Result<()> {
        let field = held.field(self.loaded.problem.field());
        self.loaded.problem = self.loaded.problem.clone().with_field(field)?;
        Ok(())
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
        let mut out = Box::new(HostControls::<T>::empty());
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
        let mut out = Box::new(HostControls::<T>::empty());
        self.shape.fill(table, &mut out)?;
        dao_core::plan::check_within(&out, &self.loaded.limits)?;
        Ok(out)
    }

    /// `J` and its parts at `controls` (forward pass only).
    pub fn cost(&mut self, controls: &HostControls<T>) -> dao_core::Result<Cost<T>> {
        let problem = &self.loaded.problem;
        with_engine!(&mut self.engine, e => e.run(problem, controls, None, Maps::default()))
    }

    /// `J`, its parts and the gradient (into `grad`) at `controls`.
    pub fn gradient(&mut self, controls: &HostControls<T>, grad: &mut HostControls<T>) -> dao_core::Result<Cost<T>> {
        let problem = &self.loaded.problem;
        with_engine!(&mut self.engine, e => e.run(problem, controls, Some(grad), Maps::default()))
    }

    /// Every vehicle's position `(x, y)` at steps `0..=K` under `controls`:
    /// `waypoints[i][k]`.
    pub fn waypoints(&mut self, controls: &HostControls<T>) -> dao_core::Result<Vec<Vec<[f64; 2]>>> {
        let problem = &self.loaded.problem;
        with_engine!(&mut self.engine, e => {
            e.run(problem, controls, None, Maps::default())?;
            Ok(waypoints(problem, e.workspace().positions()))
        })
    }

    /// The forecast variance `pF_j` per cell under `controls` (field units², grid order).
    pub fn forecast(&mut self, controls: &HostControls<T>) -> dao_core::Result<Vec<f64>> {
        let problem = &self.loaded.problem;
        let mut forecast = vec![T::ZERO; problem.grid().cells()];
        let maps = Maps { forecast: Some(&mut forecast), sensitivity: None };
        with_engine!(&mut self.engine, e => e.run(problem, controls, None, maps))?;
        Ok(forecast.iter().map(|v| v.as_f64()).collect())
    }

    /// The summary of `J` and its gradient at `controls`, in `f64`.
    pub fn evaluation(&mut self, controls: &HostControls<T>) -> dao_core::Result<Evaluation> {
        let mut grad = Box::new(HostControls::<T>::empty());
        let cost = self.gradient(controls, &mut grad)?;
        Ok(Evaluation {
            precision: T::NAME,
            lanes: self.lanes(),
            cost: cost.total.as_f64(),
            trace_term: cost.trace.as_f64(),
            effort_term: cost.effort.as_f64(),
            gradient: self.shape.table(&grad),
        })
    }
}

/// Every vehicle's position `(x, y)` at steps `0..=K` from the `positions` of a rollout
/// ([`dao_core::workspace::Workspace::positions`]; step 0 from the initial states): `waypoints[i][k]`, in `f64`.
pub fn waypoints<T: Real, F: List<Vehicle<T>>>(
    problem: &ProblemIn<'_, T, F>,
    positions: &impl Table<[T; 2]>,
) -> Vec<Vec<[f64; 2]>> {
    problem
        .fleet()
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let start = v.dynamics.position(&v.initial).map(|x| x.as_f64());
            let later = positions.row(i).iter().take(problem.steps()).map(|p| p.map(|x| x.as_f64()));
            std::iter::once(start).chain(later).collect()
        })
        .collect()
}

/// `J`, its two terms and its gradient, as `dao-host eval --json` prints them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// `"f32"` or `"f64"`: the arithmetic used (the numbers are converted to `f64` exactly).
    pub precision: &'static str,
    /// Sweep lanes `B` used (with the precision, what the bits depend on besides the scenario).
    pub lanes: usize,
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

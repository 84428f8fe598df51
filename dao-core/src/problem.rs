//! A validated DAO problem: grid, field model, horizon and fleet.
//!
//! [`Problem::new`] checks everything once (finite numbers, signs, sizes against the compiled
//! capacities, `F >= K`), so the sweep and the adjoint can run without further checks. The
//! horizon is `steps = K` controls per vehicle (measurements at steps `1..=K`) and a forecast
//! time `forecast = F >= K` at which the cost `trace(T P_F)` is taken (docs/math.md section 1).

use core::ops::Range;

use heapless::Vec;

use crate::Real;
use crate::error::{Error, Location, Result};
use crate::field::{CellValue, Field, Growth};
use crate::grid::Grid;
use crate::sensor::FixedSensor;
use crate::storage::List;
use crate::vehicle::Vehicle;

/// A checked problem whose fleet is kept in the list `F` (see [`crate::storage`]), on a grid of
/// at most [`crate::grid::MAX_CELLS`] cells; per-cell arrays (if any) are borrowed for `'a`.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemIn<'a, T: Real, F: List<Vehicle<T>>> {
    grid: Grid<T>,
    field: Field<'a, T>,
    steps: usize,
    forecast: usize,
    fleet: F,
    fixed: Vec<FixedSensor<T>, MAX_FIXED>,
    growth: Option<Growth<'a, T>>,
}

/// A problem with room for at most `NV` vehicles (a fixed fleet list).
pub type Problem<'a, T, const NV: usize> = ProblemIn<'a, T, Vec<Vehicle<T>, NV>>;

/// Most fixed (routine) sensors a problem holds.
pub const MAX_FIXED: usize = 8;

/// Most steps a growing field's forecast may lie past the horizon, `F - K` (a growing field's
/// tail is stepped through, one multiply-add per cell and step; a linear field's costs the same
/// for any lead, see [`crate::sweep`]).
pub const MAX_GROWTH_LEAD: usize = 10_000;

impl<'a, T: Real, F: List<Vehicle<T>>> ProblemIn<'a, T, F> {
    /// Checks and assembles a problem with `steps = K >= 1` planned steps and forecast time
    /// `forecast = F >= K` (both in steps).
    pub fn new(grid: Grid<T>, field: Field<'a, T>, steps: usize, forecast: usize, fleet: F) -> Result<Self> {
        let mut problem = Self::empty();
        problem.reset(grid, field, steps, forecast)?;
        for vehicle in fleet.as_slice() {
            problem.push_vehicle(vehicle.clone())?;
        }
        Ok(problem)
    }

    /// A problem with no cells, no steps and no vehicles: the value that
    /// [`crate::scenario::load_into`] fills in place (so a device can keep its problem in a
    /// `static` and never build one on its stack). A `const fn`. Nothing can be planned on it.
    pub const fn empty() -> Self {
        Self {
            grid: Grid::empty(),
            field: Self::no_field(),
            steps: 0,
            forecast: 0,
            fleet: F::EMPTY,
            fixed: Vec::new(),
            growth: None,
        }
    }

    /// The field of an empty problem: every quantity zero.
    const fn no_field() -> Field<'a, T> {
        Field {
            a: CellValue::Uniform(T::ZERO),
            w: CellValue::Uniform(T::ZERO),
            p0: CellValue::Uniform(T::ZERO),
            t: CellValue::Uniform(T::ZERO),
        }
    }

    /// Makes `self` the problem of `grid`, `field` and the horizon, with no vehicles, fixed
    /// sensors or growth yet (the first step of building in place). On error `self` is left
    /// empty.
    pub(crate) fn reset(&mut self, grid: Grid<T>, field: Field<'a, T>, steps: usize, forecast: usize) -> Result<()> {
        self.clear();
        Self::check_horizon(steps, forecast)?;
        field.validate(grid.cells())?;
        self.grid = grid;
        self.field = field;
        self.steps = steps;
        self.forecast = forecast;
        Ok(())
    }

    /// Back to [`Self::empty`], in place.
    pub(crate) fn clear(&mut self) {
        self.grid = Grid::empty();
        self.field = Self::no_field();
        self.steps = 0;
        self.forecast = 0;
        self.fleet.clear();
        self.fixed.clear();
        self.growth = None;
    }

    /// Checks the next vehicle (it is vehicle `fleet().len()`) and adds it to the fleet.
    pub(crate) fn push_vehicle(&mut self, vehicle: Vehicle<T>) -> Result<()> {
        let i = self.fleet.as_slice().len();
        vehicle.validate(i)?;
        self.fleet.push(vehicle, "vehicles")
    }

    /// Checks the next routine sensor and adds it.
    pub(crate) fn push_fixed_sensor(&mut self, sensor: FixedSensor<T>) -> Result<()> {
        let i = self.fixed.len();
        sensor.validate(i)?;
        self.fixed.push(sensor).map_err(|_| Error::Capacity { what: "fixed sensors", got: i + 1, max: MAX_FIXED })
    }

    /// Checks the growth model and the lead it allows, and sets it.
    pub(crate) fn set_growth(&mut self, growth: Growth<'a, T>) -> Result<()> {
        growth.validate(self.grid.cells())?;
        if self.forecast.saturating_sub(self.steps) > MAX_GROWTH_LEAD {
            return Err(Error::Invalid {
                at: Location::field("horizon.forecast"),
                rule: "a growing field's forecast may lie at most MAX_GROWTH_LEAD = 10000 steps past horizon.steps",
            });
        }
        self.growth = Some(growth);
        Ok(())
    }

    /// The horizon's rules: `steps = K >= 1` and `forecast = F >= K` (both in steps).
    pub fn check_horizon(steps: usize, forecast: usize) -> Result<()> {
        if steps == 0 {
            return Err(Error::Invalid { at: Location::field("horizon.steps"), rule: "must be >= 1" });
        }
        if forecast < steps {
            return Err(Error::Invalid { at: Location::field("horizon.forecast"), rule: "must be >= horizon.steps" });
        }
        Ok(())
    }

    /// The same problem with routine sensors at fixed positions (paper section IV-D).
    pub fn with_fixed_sensors(mut self, fixed: Vec<FixedSensor<T>, MAX_FIXED>) -> Result<Self> {
        self.fixed.clear();
        for sensor in fixed {
            self.push_fixed_sensor(sensor)?;
        }
        Ok(self)
    }

    /// The same problem with a field that grows logistically (paper section IV-B); see
    /// [`Growth`].
    ///
    /// # Errors
    ///
    /// The growth model's own errors, and [`Error::Invalid`] at `horizon.forecast` when
    /// `F - K` exceeds [`MAX_GROWTH_LEAD`].
    pub fn with_growth(mut self, growth: Growth<'a, T>) -> Result<Self> {
        self.set_growth(growth)?;
        Ok(self)
    }

    /// The same problem with the per-cell quantities of `field`, checked as [`Self::new`]
    /// checks them. A process that sweeps only some bands of cells (one rank of an MPI job)
    /// swaps in a field whose explicit arrays are [`CellValue::Held`] slices of the original
    /// ones: the cells it sweeps read the same values, so its partials are the same bits.
    ///
    /// # Errors
    ///
    /// The field's own errors (as [`Self::new`]); `self` is dropped then.
    pub fn with_field(mut self, field: Field<'a, T>) -> Result<Self> {
        field.validate(self.grid.cells())?;
        self.field = field;
        Ok(self)
    }

    /// The cells whose per-cell data this problem holds: every cell of the grid unless a
    /// quantity (or a growth estimate) is a [`CellValue::Held`] slice. The sweep refuses a
    /// band outside them.
    pub fn held(&self) -> Range<usize> {
        let cells = self.grid.cells();
        let field = self.field.held(cells);
        match &self.growth {
            Some(g) => crate::field::meet(field, g.estimate.held(cells)),
            None => field,
        }
    }

    /// The routine sensors.
    pub fn fixed_sensors(&self) -> &[FixedSensor<T>] {
        &self.fixed
    }

    /// The field's logistic growth, if any.
    pub fn growth(&self) -> Option<&Growth<'a, T>> {
        self.growth.as_ref()
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<T> {
        &self.grid
    }

    /// The per-cell field model.
    pub fn field(&self) -> &Field<'a, T> {
        &self.field
    }

    /// Planned steps `K`.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Forecast time `F >= K`, in steps.
    pub fn forecast(&self) -> usize {
        self.forecast
    }

    /// The vehicles.
    pub fn fleet(&self) -> &[Vehicle<T>] {
        self.fleet.as_slice()
    }
}

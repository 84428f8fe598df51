//! The cell-major forward and adjoint passes over a band of cells: the only hot loop.
//!
//! Given the vehicles' positions at steps `1..=K`, every cell's variance recursion is independent
//! (docs/math.md sections 1 to 3). [`Sweep::band`] takes the cells of one band `B` at a time (one cell
//! per SIMD lane), runs their forward recursion over the K steps into a K-long scratch, carries
//! the variance on to the forecast time `F`, then runs the field adjoint backwards over the same
//! scratch, adding each cell's contribution to the position sensitivities
//! `d^i_k = dJ/d(position of vehicle i at step k)` (section 4). Memory therefore grows with
//! `K x B`, never with `K x cells`.
//!
//! Two forms (docs/math.md sections 2, 4 and 5). A block whose cells have no process noise and
//! whose field does not grow runs the information form: `y = 1 / p` follows
//! `y_k = y_{k-1} / a^2 + rho_k`, a multiply-add, and the adjoint is one multiplication per step,
//! with no tape of the variance. Any other block runs the variance form with its division on the
//! variance chain. In both, the cameras' information is summed as one fraction, so up to four
//! cameras cost one division per cell-step (`CHUNK`, guarded against overflow by
//! `group_length`); a fleet of up to four cameras that all measure every step, without routine
//! sensors, runs a copy of the step loops with the cameras unrolled.
//!
//! Work: one band costs `O(cells x (K x (vehicles + fixed sensors) + 1))` operations, whatever
//! the forecast time `F`: a linear field's tail past `K` is a geometric series summed in closed
//! form (`geometric`), and a growing field's tail adds at most
//! [`crate::problem::MAX_GROWTH_LEAD`] steps per cell. Every input a problem validates therefore
//! has a bounded cost.
//!
//! Determinism: the lanes of a block are summed by a fixed pairwise tree, blocks are added in
//! cell order into a band partial, and callers add band partials in band order. The bands are
//! fixed by [`BAND_CELLS`], not by the number of threads, so a threaded host and a sequential
//! device give the same bits for the same `B`.

// Lane loops index several `[T; B]` arrays with one counter on purpose: that is the shape the
// compiler vectorises.
#![allow(clippy::needless_range_loop)]

// Indexing in this module (`clippy::indexing_slicing` is denied in dao-core): the hot functions
// below carry `#[allow(clippy::indexing_slicing)]` because every index they use is bounded by a
// const generic of the array it indexes: lane counters `l < B` (loops over `0..B`, or over
// `0..lanes` with `lanes <= B`) into `[T; B]`, and constant indices into `[T; 2]`. The compiler
// proves those bounds and drops the checks, so no panic path remains. Steps and vehicles index
// the layout's tables (see `crate::storage`) only through `get`, `row` and iterators, which
// cannot panic; `SweepIn::band` reserves the tables for the problem's shape first.

use core::ops::Range;

use crate::Real;
use crate::error::{Error, Result};
use crate::problem::{MAX_FIXED, ProblemIn};
use crate::sensor::{Prepared, Schedule};
use crate::storage::{Fixed, Fleet, Layout, List, Table};

/// Cells per band. A multiple of every supported lane count `B` (1, 2, 4, 8, 16).
pub const BAND_CELLS: usize = 512;

/// Vehicle positions at steps `1..=K` in the storage of layout `L`: row `i`, entry `k - 1` is
/// `(x, y)` of vehicle `i` at step `k` (length units). Filled by the rollout in
/// [`crate::workspace`].
pub type Positions<T, L> = <L as Layout>::ByVehicle<[T; 2]>;

/// The position of vehicle `i` at step `k + 1` (zero outside the stored rows).
#[inline(always)]
pub fn position<T: Real>(positions: &impl Table<[T; 2]>, i: usize, k: usize) -> [T; 2] {
    positions.row(i).get(k).copied().unwrap_or([T::ZERO; 2])
}

/// The names of the sizes of a vehicles-by-steps table in capacity errors.
const BY_VEHICLE: (&str, &str) = ("vehicles", "steps");

/// The names of the sizes of a steps-by-vehicles table in capacity errors.
const BY_STEP: (&str, &str) = ("steps", "vehicles");

/// The result of one band: its part of the trace term and of the position sensitivities, in
/// the storage of layout `L`.
#[derive(Debug, Clone, PartialEq)]
pub struct PartialIn<T: Real, L: Layout> {
    /// `sum_j t_j pF_j` over the band's cells.
    pub trace: T,
    /// Row `i`, entry `k - 1`: `dJ/d(x, y)` of vehicle `i` at step `k` from the band's cells
    /// (zero when only `J` was asked for).
    pub d: Positions<T, L>,
}

/// A band's partial in fixed storage for at most `NV` vehicles and `NK` steps.
pub type Partial<T, const NV: usize, const NK: usize> = PartialIn<T, Fixed<NV, NK>>;

impl<T: Real, L: Layout> PartialIn<T, L> {
    /// All zero. A `const fn`, so it can initialise a `static`.
    pub const fn new() -> Self {
        Self { trace: T::ZERO, d: <Positions<T, L> as Table<_>>::EMPTY }
    }

    /// Makes room for `vehicles x steps` sensitivities and sets them and the trace to zero (the
    /// rest is never read), in time proportional to the problem rather than the capacity.
    ///
    /// # Errors
    ///
    /// [`Error::Capacity`] naming `vehicles` or `steps` when fixed storage is too small.
    pub fn clear(&mut self, vehicles: usize, steps: usize) -> Result<()> {
        self.d.reserve(vehicles, steps, BY_VEHICLE)?;
        self.trace = T::ZERO;
        for i in 0..vehicles {
            self.d.row_mut(i).iter_mut().take(steps).for_each(|e| *e = [T::ZERO; 2]);
        }
        Ok(())
    }

    /// Adds the trace and the first `vehicles x steps` sensitivities of `other` into `self`,
    /// component by component (the fixed-order band reduction); sizes past the storage add what
    /// is stored.
    pub fn add(&mut self, other: &Self, vehicles: usize, steps: usize) {
        self.trace += other.trace;
        for i in 0..vehicles {
            for (x, y) in self.d.row_mut(i).iter_mut().zip(other.d.row(i)).take(steps) {
                x[0] += y[0];
                x[1] += y[1];
            }
        }
    }
}

impl<T: Real, L: Layout> Default for PartialIn<T, L> {
    fn default() -> Self {
        Self::new()
    }
}

/// Optional per-cell outputs of a band, indexed from the band's first cell.
#[derive(Debug, Default)]
pub struct Maps<'m, T> {
    /// Receives the forecast variance `pF_j` (field unit²).
    pub forecast: Option<&'m mut [T]>,
    /// Receives the adjoint sensitivity `s_{0,j} = dJ/dp0_j` (per field unit², with the target
    /// weights' unit); written only when the gradient is computed.
    pub sensitivity: Option<&'m mut [T]>,
}

impl<T> Maps<'_, T> {
    /// Checks that every given map has one entry per cell of a grid of `cells` cells.
    pub fn check(&self, cells: usize) -> Result<()> {
        let maps = [("maps.forecast", self.forecast.as_deref()), ("maps.sensitivity", self.sensitivity.as_deref())];
        for (name, m) in maps {
            if let Some(m) = m
                && m.len() != cells
            {
                let at = crate::error::Location::field(name);
                return Err(Error::SizeMismatch { at, expected: cells, got: m.len() });
            }
        }
        Ok(())
    }
}

/// Scratch of the cell-major sweep for blocks of `B` cells, in the storage of layout `L`.
///
/// Memory in fixed storage ([`Sweep`]): `size_of = S * ((3 + 3 NV) * NK * B + 3 NV) + 8`
/// bytes with `S = size_of::<T>()` on a 64-bit target (rounded up to a multiple of 8):
/// posterior variance, inverse innovation factor, transition (for a growing field) and
/// per-vehicle information for every step and lane, plus per-lane accumulators of the position
/// sensitivities (summing them across lanes once per band instead of once per step costs a third
/// of the gradient's instructions); plus the fleet's prepared sensors (`NV` of them, a tag and
/// two `T` each) and their count.
/// Pinned by a test. One per thread.
#[derive(Debug, Clone)]
pub struct SweepIn<T: Real, L: Layout, const B: usize> {
    scratch: Scratch<T, L, B>,
    sensors: <L as Layout>::Vehicles<Prepared<T>>,
}

/// Sweep scratch in fixed storage for at most `NV` vehicles and `NK` steps.
pub type Sweep<T, const NV: usize, const NK: usize, const B: usize> = SweepIn<T, Fixed<NV, NK>, B>;

/// The per-step and per-step-and-vehicle scratch of a [`SweepIn`].
#[derive(Debug, Clone)]
struct Scratch<T: Real, L: Layout, const B: usize> {
    post: L::Steps<[T; B]>,
    gain: L::Steps<[T; B]>,
    trans: L::Steps<[T; B]>,
    info: L::ByStep<[T; B]>,
    lanes: L::ByStep<[[T; B]; 2]>,
}

/// The entry `(r, c)` of a table, mutably (`None` outside it).
#[inline(always)]
fn cell_mut<E>(t: &mut impl Table<E>, r: usize, c: usize) -> Option<&mut E> {
    t.row_mut(r).get_mut(c)
}

/// The checks of [`SweepIn::band`] on its arguments, before anything is swept.
fn check_band<T: Real, F: List<crate::vehicle::Vehicle<T>>>(
    problem: &ProblemIn<'_, T, F>,
    cells: &Range<usize>,
    maps: &Maps<'_, T>,
) -> Result<()> {
    if cells.start > cells.end {
        return Err(Error::Invalid {
            at: crate::error::Location::field("sweep.cells"),
            rule: "the band's first cell must not lie past its end",
        });
    }
    let grid = problem.grid().cells();
    if cells.end > grid {
        return Err(Error::OutOfRange { what: "sweep.cells", index: cells.end.saturating_sub(1), len: grid });
    }
    let held = problem.held();
    if !cells.is_empty() && (cells.start < held.start || cells.end > held.end) {
        return Err(Error::Invalid {
            at: crate::error::Location::field("sweep.cells"),
            rule: "the band must lie inside the cells the problem holds (Problem::held)",
        });
    }
    let maps = [("maps.forecast", maps.forecast.as_deref()), ("maps.sensitivity", maps.sensitivity.as_deref())];
    for (name, m) in maps {
        if let Some(m) = m
            && m.len() < cells.len()
        {
            let at = crate::error::Location::field(name);
            return Err(Error::SizeMismatch { at, expected: cells.len(), got: m.len() });
        }
    }
    Ok(())
}

/// Per-lane constants of a block of cells.
struct Block<T, const B: usize> {
    zx: [T; B],
    zy: [T; B],
    a: [T; B],
    a2: [T; B],
    w: [T; B],
    p0: [T; B],
    t: [T; B],
    /// The field estimate `f_hat_0` (used only by a growing field).
    estimate: [T; B],
    /// `1 / a^2`, for the information form (one for unused lanes).
    shrink: [T; B],
    /// `1 / p0`, for the information form (one for unused lanes).
    y0: [T; B],
    /// Whether the block runs in information form: a linear field without process noise in
    /// every used lane, with `1 / a^2` and `1 / p0` finite.
    information: bool,
}

/// What the forward pass of a block hands to the adjoint pass and to the trace term.
struct End<T, const B: usize> {
    /// Forecast variance `pF` per lane.
    forecast: [T; B],
    /// `prod_{k=K+1..F} a_k^2`, which carries the adjoint back from `F` to `K`.
    tail: [T; B],
    /// Posterior variance `p+_K` at the end of the window.
    last: [T; B],
}

/// The sensors of a problem in their lane-loop form, prepared once per band.
struct Sensors<'s, T> {
    vehicles: &'s [Prepared<T>],
    fixed: [Prepared<T>; MAX_FIXED],
    /// Most cameras whose noise variances one fraction multiplies together (see [`group_length`]).
    group: usize,
    /// The fleet size `n` when every vehicle carries a camera that measures at every step, there
    /// are no routine sensors and one division can serve all `n <= CHUNK` cameras; 0 otherwise.
    /// The sweep then runs a copy of its loops with the `n` cameras unrolled (the common case).
    uniform: usize,
}

impl<'s, T: Real> Sensors<'s, T> {
    /// The `(h, eps)` of the first `N` vehicles' cameras, for the loops that unroll a uniform
    /// fleet (`(1, 1)` for a vehicle without a camera, which a uniform fleet does not have).
    #[inline(always)]
    fn unrolled<const N: usize>(&self) -> [(T, T); N] {
        core::array::from_fn(|m| match self.vehicles.get(m) {
            Some(&Prepared::Camera { h, eps }) => (h, eps),
            _ => (T::ONE, T::ONE),
        })
    }

    /// The vehicle sensor `i` (a silent probe past the fleet).
    #[inline(always)]
    fn vehicle(&self, i: usize) -> Prepared<T> {
        self.vehicles.get(i).copied().unwrap_or(Prepared::Probe { q: T::ZERO, inv_r0: T::ZERO })
    }

    /// Prepares the sensors of `problem`, the vehicles' into `list`.
    fn new<F: List<crate::vehicle::Vehicle<T>>, P: List<Prepared<T>>>(
        problem: &ProblemIn<'_, T, F>,
        positions: &impl Table<[T; 2]>,
        list: &'s mut P,
    ) -> Result<Self> {
        let none = Prepared::Probe { q: T::ZERO, inv_r0: T::ZERO };
        list.clear();
        for v in problem.fleet() {
            list.push(v.sensor.prepared(), "vehicles")?;
        }
        let mut s = Self { vehicles: list.as_slice(), fixed: [none; MAX_FIXED], group: 1, uniform: 0 };
        for (p, f) in s.fixed.iter_mut().zip(problem.fixed_sensors()) {
            *p = f.sensor.prepared();
        }
        s.group = group_length(problem, positions, &s);
        let fleet = problem.fleet();
        let cameras = fleet.iter().all(|v| {
            matches!(v.sensor, crate::sensor::Sensor::Camera(_))
                && matches!(v.schedule, Schedule::Every { period: 1, .. })
        });
        if cameras && problem.fixed_sensors().is_empty() && fleet.len() <= CHUNK.min(s.group) {
            s.uniform = fleet.len();
        }
        Ok(s)
    }
}

/// How many cameras' noise variances the sweep may multiply into one denominator without leaving
/// the range of `T`: the guard of the one-division fraction.
///
/// Every camera's variance over the grid lies in `[h eps, h (d_max^2 + eps)]`, where `d_max` is
/// the largest distance between any of its positions (over the window) and the grid's corners.
/// With `e` the largest `|log2|` of those bounds over the cameras, a product of `n` of them,
/// the sum of `n` products of `n - 1` of them (the numerator) and the quotients the gradient forms
/// stay within `2^(+-(n e + log2 n))`; the group is the largest `n` with `n e + 8 <= MAX_EXPONENT`
/// (at least 1, which is one division per camera, as for non-finite bounds). The paper example has
/// `e` of about 14 in either precision, so its two cameras always share one division (a group of
/// 8 in `f32`, 71 in `f64`).
fn group_length<T: Real, F: List<crate::vehicle::Vehicle<T>>>(
    problem: &ProblemIn<'_, T, F>,
    positions: &impl Table<[T; 2]>,
    sensors: &Sensors<'_, T>,
) -> usize {
    let g = problem.grid();
    let (o, h) = (g.origin(), g.spacing());
    let far = [
        o[0].as_f64(),
        o[1].as_f64(),
        o[0].as_f64() + h[0].as_f64() * (g.nx().saturating_sub(1)) as f64,
        o[1].as_f64() + h[1].as_f64() * (g.ny().saturating_sub(1)) as f64,
    ];
    // Squared distance from `p` to the grid's farthest corner.
    let reach = |p: [T; 2]| {
        let (x, y) = (p[0].as_f64(), p[1].as_f64());
        let dx = libm::fmax(libm::fabs(x - far[0]), libm::fabs(x - far[2]));
        let dy = libm::fmax(libm::fabs(y - far[1]), libm::fabs(y - far[3]));
        dx * dx + dy * dy
    };
    let magnitude = |p: &Prepared<T>, d2: f64| match *p {
        Prepared::Camera { h, eps } => {
            let (h, eps) = (h.as_f64(), eps.as_f64());
            libm::fmax(libm::fabs(libm::log2(h * eps)), libm::fabs(libm::log2(h * (d2 + eps))))
        }
        Prepared::Probe { .. } => 0.0,
    };
    let steps = problem.steps();
    let mut e = 0.0f64;
    for (i, p) in sensors.vehicles.iter().enumerate().take(problem.fleet().len()) {
        let d2 = positions.row(i).iter().take(steps).fold(0.0f64, |m, &q| libm::fmax(m, reach(q)));
        e = libm::fmax(e, magnitude(p, d2));
    }
    for (f, p) in problem.fixed_sensors().iter().zip(sensors.fixed.iter()) {
        e = libm::fmax(e, magnitude(p, reach(f.position)));
    }
    let room = f64::from(T::MAX_EXPONENT - 8);
    if !e.is_finite() {
        return 1;
    }
    // `room / e` is finite and non-negative here; the cast saturates.
    let n = if e < 1.0 { room } else { libm::floor(room / e) };
    (n as usize).max(1)
}

/// A uniform fleet's `N` cameras for [`Scratch::information`]: each one's `(h, eps)` and the row
/// of its positions.
type Uniform<'r, T, const N: usize> = (&'r [(T, T); N], &'r [&'r [[T; 2]]; N]);

/// The vehicle index of a routine sensor's [`Measuring`]: past every fleet.
const ROUTINE: usize = usize::MAX;

/// Most cameras that share one division (see [`cameras`]).
const CHUNK: usize = 4;

/// A camera that measures at the current step, in scalar form: where it is, its constants, and
/// the vehicle that carries it ([`ROUTINE`] for a routine sensor, whose information the gradient
/// does not need).
#[derive(Clone, Copy)]
struct Measuring<T> {
    pos: [T; 2],
    h: T,
    eps: T,
    vehicle: usize,
}

impl<T: Real, L: Layout, const B: usize> SweepIn<T, L, B> {
    const LANES_OK: () = assert!(B > 0 && BAND_CELLS.is_multiple_of(B), "B must divide BAND_CELLS");

    /// Zeroed scratch (nothing reserved yet, for a growing layout). A `const fn`, so it can
    /// initialise a `static`.
    pub const fn new() -> Self {
        let () = Self::LANES_OK;
        Self {
            scratch: Scratch {
                post: <L::Steps<[T; B]> as Table<_>>::EMPTY,
                gain: <L::Steps<[T; B]> as Table<_>>::EMPTY,
                trans: <L::Steps<[T; B]> as Table<_>>::EMPTY,
                info: <L::ByStep<[T; B]> as Table<_>>::EMPTY,
                lanes: <L::ByStep<[[T; B]; 2]> as Table<_>>::EMPTY,
            },
            sensors: <L::Vehicles<Prepared<T>> as List<_>>::EMPTY,
        }
    }

    /// Runs the band `cells` of `problem` with the vehicles at `positions`, writing the band's
    /// trace term and (if `gradient`) position sensitivities into `out`, and the requested
    /// per-cell maps (slices of at least `cells.len()` entries, indexed from `cells.start`).
    ///
    /// # Errors
    ///
    /// [`Error::Capacity`] when the problem has more steps or vehicles than fixed storage holds
    /// (growing storage makes room instead); [`Error::Invalid`] at
    /// `sweep.cells` for a range whose start lies past its end or that leaves the cells the
    /// problem holds ([`ProblemIn::held`]); [`Error::OutOfRange`]
    /// (what: `"sweep.cells"`) for a range that reaches past the grid; [`Error::SizeMismatch`]
    /// at `maps.forecast` or `maps.sensitivity` for a map shorter than the range (nothing is
    /// swept then); [`Error::NonFiniteResult`] for a non-finite trace term.
    ///
    /// Always inlined, so that a caller compiled for a wider instruction set (the host's AVX2
    /// path) gets the whole sweep in that instruction set.
    #[inline(always)]
    #[allow(clippy::indexing_slicing)] // lane bounds: see the module comment
    pub fn band(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        positions: &Positions<T, L>,
        cells: Range<usize>,
        gradient: bool,
        maps: &mut Maps<'_, T>,
        out: &mut PartialIn<T, L>,
    ) -> Result<()> {
        let (vehicles, steps) = (problem.fleet().len(), problem.steps());
        self.scratch.reserve(steps, vehicles)?;
        check_band(problem, &cells, maps)?;
        out.clear(vehicles, steps)?;
        if gradient {
            for k in 0..steps {
                self.scratch.lanes.row_mut(k).iter_mut().take(vehicles).for_each(|acc| *acc = [[T::ZERO; B]; 2]);
            }
        }
        let sensors = Sensors::new(problem, positions, &mut self.sensors)?;
        let scratch = &mut self.scratch;
        let first = cells.start;
        let mut start = cells.start;
        while start < cells.end {
            let lanes = (cells.end - start).min(B);
            let block = Scratch::<T, L, B>::block(problem, start, lanes);
            let end = match (gradient, block.information) {
                (true, true) => scratch.forward_uniform::<true, true>(problem, positions, &block, &sensors),
                (true, false) => scratch.forward_uniform::<true, false>(problem, positions, &block, &sensors),
                (false, true) => scratch.forward_uniform::<false, true>(problem, positions, &block, &sensors),
                (false, false) => scratch.forward_uniform::<false, false>(problem, positions, &block, &sensors),
            };
            let mut weighted = [T::ZERO; B];
            for l in 0..B {
                weighted[l] = block.t[l] * end.forecast[l];
            }
            out.trace += lane_sum(weighted);
            let offset = start - first;
            if let Some(m) = maps.forecast.as_deref_mut() {
                write_lanes(m, offset, &end.forecast, lanes);
            }
            if gradient {
                let s0 = if block.information {
                    scratch.backward_uniform::<true>(problem, positions, &block, &sensors, &end)
                } else {
                    scratch.backward_uniform::<false>(problem, positions, &block, &sensors, &end)
                };
                if let Some(m) = maps.sensitivity.as_deref_mut() {
                    write_lanes(m, offset, &s0, lanes);
                }
            }
            start += lanes;
        }
        if gradient {
            for k in 0..steps {
                for (i, acc) in scratch.lanes.row(k).iter().enumerate().take(vehicles) {
                    if let Some(dk) = cell_mut(&mut out.d, i, k) {
                        *dk = [lane_sum(acc[0]), lane_sum(acc[1])];
                    }
                }
            }
        }
        if out.trace.is_finite() { Ok(()) } else { Err(Error::NonFiniteResult { stage: "trace term" }) }
    }
}

impl<T: Real, L: Layout, const B: usize> Scratch<T, L, B> {
    /// Makes room for `steps` steps of `vehicles` vehicles (the walks of `forward` and
    /// `backward` rely on a row per step in every table).
    fn reserve(&mut self, steps: usize, vehicles: usize) -> Result<()> {
        for t in [&mut self.post, &mut self.gain, &mut self.trans] {
            t.reserve(steps, 1, BY_STEP)?;
        }
        // At least one column, so that every step has a row to walk even without vehicles.
        self.info.reserve(steps, vehicles.max(1), BY_STEP)?;
        self.lanes.reserve(steps, vehicles.max(1), BY_STEP)
    }

    /// Per-lane constants of the cells `start..start + lanes`; unused lanes get all-zero
    /// constants (and ones for the information form's `1 / a^2` and `1 / p0`), which contribute
    /// exactly zero.
    #[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
    fn block(problem: &ProblemIn<'_, T, Fleet<T, L>>, start: usize, lanes: usize) -> Block<T, B> {
        let (z, one) = ([T::ZERO; B], [T::ONE; B]);
        let mut b = Block {
            zx: z,
            zy: z,
            a: z,
            a2: z,
            w: z,
            p0: z,
            t: z,
            estimate: z,
            shrink: one,
            y0: one,
            information: true,
        };
        let f = problem.field();
        let growing = problem.growth().is_some();
        for l in 0..lanes.min(B) {
            let j = start + l;
            let pos = problem.grid().position(j);
            let a = f.a.value(j, pos);
            b.zx[l] = pos[0];
            b.zy[l] = pos[1];
            b.a[l] = a;
            b.a2[l] = a * a;
            b.w[l] = f.w.value(j, pos);
            b.p0[l] = f.p0.value(j, pos);
            b.t[l] = f.t.value(j, pos);
            b.shrink[l] = T::ONE / b.a2[l];
            b.y0[l] = T::ONE / b.p0[l];
            b.information &= b.w[l] == T::ZERO && b.shrink[l].is_finite() && b.y0[l].is_finite();
            if let Some(g) = problem.growth() {
                b.estimate[l] = g.estimate.value(j, pos);
            }
        }
        b.information &= !growing;
        b
    }

    /// [`Self::forward`] with the fleet unrolled when it is uniform ([`Sensors::uniform`]).
    #[inline(always)]
    fn forward_uniform<const GRAD: bool, const INFO: bool>(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        positions: &Positions<T, L>,
        b: &Block<T, B>,
        sensors: &Sensors<'_, T>,
    ) -> End<T, B> {
        match sensors.uniform {
            1 => self.forward::<GRAD, INFO, 1>(problem, positions, b, sensors),
            2 => self.forward::<GRAD, INFO, 2>(problem, positions, b, sensors),
            3 => self.forward::<GRAD, INFO, 3>(problem, positions, b, sensors),
            4 => self.forward::<GRAD, INFO, 4>(problem, positions, b, sensors),
            _ => self.forward::<GRAD, INFO, 0>(problem, positions, b, sensors),
        }
    }

    /// [`Self::backward`] with the fleet unrolled when it is uniform ([`Sensors::uniform`]).
    #[inline(always)]
    fn backward_uniform<const INFO: bool>(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        positions: &Positions<T, L>,
        b: &Block<T, B>,
        sensors: &Sensors<'_, T>,
        end: &End<T, B>,
    ) -> [T; B] {
        match sensors.uniform {
            1 => self.backward::<INFO, 1>(problem, positions, b, sensors, end),
            2 => self.backward::<INFO, 2>(problem, positions, b, sensors, end),
            3 => self.backward::<INFO, 3>(problem, positions, b, sensors, end),
            4 => self.backward::<INFO, 4>(problem, positions, b, sensors, end),
            _ => self.backward::<INFO, 0>(problem, positions, b, sensors, end),
        }
    }

    /// Forward recursion of one block: the variance `p` (or, with `INFO`, the information
    /// `y = 1 / p`, docs/math.md section 4, the information form) over the window, then on to `F`.
    #[inline(always)]
    #[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
    fn forward<const GRAD: bool, const INFO: bool, const N: usize>(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        positions: &Positions<T, L>,
        b: &Block<T, B>,
        sensors: &Sensors<'_, T>,
    ) -> End<T, B> {
        let growth = problem.growth().map(|g| (g.gamma, g.kappa));
        let mut estimate = b.estimate;
        let mut a2 = b.a2;
        // The variance `p`, or with `INFO` the information `y`.
        let mut p = if INFO { b.y0 } else { b.p0 };
        let uniform = sensors.unrolled::<N>();
        let rows: [&[[T; 2]]; N] = core::array::from_fn(|m| positions.row(m));
        // Walk the scratch step by step (`reserve` made a row for every step; per-step tables
        // have one entry per row), so no step is looked up by index.
        let stride = self.info.stride().max(1);
        let mut info_rows = self.info.entries_mut().chunks_exact_mut(stride);
        let mut scratch = self.post.entries_mut().iter_mut().zip(self.gain.entries_mut().iter_mut());
        let mut trans = self.trans.entries_mut().iter_mut();
        for k in 0..problem.steps() {
            let (info, post_gain, trans) = (info_rows.next(), scratch.next(), trans.next());
            if let Some((gamma, kappa)) = growth {
                linearise(&mut estimate, &mut a2, &b.a, gamma, kappa);
                if GRAD && let Some(t) = trans {
                    *t = a2;
                }
            }
            let rho = Self::information::<GRAD, N>(problem, positions, b, sensors, (&uniform, &rows), k, info);
            if INFO {
                for l in 0..B {
                    p[l] = b.shrink[l] * p[l] + rho[l];
                }
            } else if let (true, Some((post, gain))) = (GRAD, post_gain) {
                for l in 0..B {
                    let prior = a2[l] * p[l] + b.w[l];
                    let c = T::ONE / (T::ONE + prior * rho[l]);
                    p[l] = prior * c;
                    post[l] = p[l];
                    gain[l] = c;
                }
            } else {
                for l in 0..B {
                    let prior = a2[l] * p[l] + b.w[l];
                    let c = T::ONE / (T::ONE + prior * rho[l]);
                    p[l] = prior * c;
                }
            }
        }
        if INFO {
            for l in 0..B {
                p[l] = T::ONE / p[l];
            }
        }
        let last = p;
        let mut tail = [T::ONE; B];
        let lead = problem.forecast().saturating_sub(problem.steps());
        if growth.is_some() {
            // A growing field's transition changes every step: step through the tail, whose
            // length validation caps at `MAX_GROWTH_LEAD`.
            for _ in 0..lead {
                if let Some((gamma, kappa)) = growth {
                    linearise(&mut estimate, &mut a2, &b.a, gamma, kappa);
                }
                for l in 0..B {
                    p[l] = a2[l] * p[l] + b.w[l];
                    tail[l] *= a2[l];
                }
            }
        } else if lead > 0 {
            for l in 0..B {
                let (factor, sum) = geometric(a2[l], lead);
                p[l] = factor * p[l] + b.w[l] * sum;
                tail[l] = factor;
            }
        }
        End { forecast: p, tail, last }
    }

    /// The information `rho_k` of every sensor that measures at step `k + 1` about each lane's
    /// cell. The cameras' information is summed as fractions of up to [`CHUNK`] cameras (fewer
    /// when [`group_length`] says their product could leave the range of `T`), one division
    /// each, so a fleet of up to four cameras costs one division per cell-step; probes need
    /// none. For the gradient, each measuring vehicle's own information `phi_i` is left in
    /// `info[k][i]`.
    #[inline(always)]
    #[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
    #[allow(clippy::too_many_arguments)]
    fn information<const GRAD: bool, const N: usize>(
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        positions: &Positions<T, L>,
        b: &Block<T, B>,
        sensors: &Sensors<'_, T>,
        (uniform, rows): Uniform<'_, T, N>,
        k: usize,
        info: Option<&mut [[T; B]]>,
    ) -> [T; B] {
        let step = k + 1;
        let mut rho = [T::ZERO; B];
        let info = info.unwrap_or(&mut []);
        if N > 0 {
            // The uniform fleet's cameras: `uniform[m]` is vehicle `m`'s `(h, eps)`, `rows[m]` its
            // positions.
            let group: [Measuring<T>; N] = core::array::from_fn(|m| {
                let pos = rows.get(m).and_then(|r| r.get(k)).copied().unwrap_or([T::ZERO; 2]);
                let (h, eps) = uniform.get(m).copied().unwrap_or((T::ONE, T::ONE));
                Measuring { pos, h, eps, vehicle: m }
            });
            cameras::<GRAD, true, T, B, N>(&group, b, &mut rho, info);
            return rho;
        }
        let mut pending = Pending::new(sensors.group.clamp(1, CHUNK));
        for (f, prepared) in problem.fixed_sensors().iter().zip(sensors.fixed.iter()) {
            if f.schedule.active(step) {
                match *prepared {
                    Prepared::Camera { h, eps } => {
                        pending.push::<GRAD, B>(
                            Measuring { pos: f.position, h, eps, vehicle: ROUTINE },
                            b,
                            &mut rho,
                            info,
                        );
                    }
                    Prepared::Probe { q, inv_r0 } => add_probe(q, inv_r0, f.position, b, &mut rho, &mut [T::ZERO; B]),
                }
            }
        }
        for (i, vehicle) in problem.fleet().iter().enumerate() {
            if vehicle.schedule.active(step) {
                let pos = position(positions, i, k);
                match sensors.vehicle(i) {
                    Prepared::Camera { h, eps } => {
                        pending.push::<GRAD, B>(Measuring { pos, h, eps, vehicle: i }, b, &mut rho, info);
                    }
                    Prepared::Probe { q, inv_r0 } => {
                        let mut spare = [T::ZERO; B];
                        let slot = info.get_mut(i).unwrap_or(&mut spare);
                        add_probe(q, inv_r0, pos, b, &mut rho, slot);
                    }
                }
            }
        }
        pending.flush::<GRAD, B>(b, &mut rho, info);
        rho
    }

    /// Adjoint recursion of one block after [`Self::forward`]; adds the position sensitivities
    /// into the lane accumulators and returns `s_0 = dJ/dp0` per lane.
    ///
    /// Variance form: `s_K = t tail`, `-dJ/drho_k = s_k (p+_k)^2`,
    /// `s_{k-1} = s_k a^2 c_k^2`. Information form (`INFO`, `w = 0`): `y_k = y_{k-1} / a^2 +
    /// rho_k` is linear in every `rho_k`, so `-dJ/drho_k = t tail (p+_K)^2 a^(-2 (K - k))`, one
    /// multiplication per step, and `s_0 = -dJ/drho_0 / p0^2`.
    #[inline(always)]
    #[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
    fn backward<const INFO: bool, const N: usize>(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        positions: &Positions<T, L>,
        b: &Block<T, B>,
        sensors: &Sensors<'_, T>,
        end: &End<T, B>,
    ) -> [T; B] {
        let fleet = problem.fleet();
        let growing = problem.growth().is_some();
        let uniform = sensors.unrolled::<N>();
        let mut s = [T::ZERO; B];
        for l in 0..B {
            s[l] = b.t[l] * end.tail[l];
            if INFO {
                s[l] = s[l] * end.last[l] * end.last[l];
            }
        }
        let zero = [T::ZERO; B];
        let rows: [&[[T; 2]]; N] = core::array::from_fn(|m| positions.row(m));
        // Walk the scratch back from the last step (`reserve` made a row for every step).
        let steps = problem.steps();
        let stride = self.info.stride().max(1);
        let per_step = self.post.entries().iter().zip(self.gain.entries()).zip(self.trans.entries());
        let per_vehicle =
            self.info.entries().chunks_exact(stride).zip(self.lanes.entries_mut().chunks_exact_mut(stride));
        for (k, (((post, gain), trans), (info, lanes))) in per_step.zip(per_vehicle).enumerate().take(steps).rev() {
            let step = k + 1;
            // g = -dJ/drho_k per lane.
            let mut g = s;
            if !INFO {
                for l in 0..B {
                    g[l] = s[l] * post[l] * post[l];
                }
            }
            for (i, &(h, eps)) in uniform.iter().enumerate() {
                let pos = rows.get(i).and_then(|r| r.get(k)).copied().unwrap_or([T::ZERO; 2]);
                if let (Some(info), Some(acc)) = (info.get(i), lanes.get_mut(i)) {
                    position_sensitivity(&Prepared::Camera { h, eps }, pos, b, &g, info, acc);
                }
            }
            for (i, (vehicle, acc)) in
                fleet.iter().zip(lanes.iter_mut()).enumerate().take(if N > 0 { 0 } else { usize::MAX })
            {
                if vehicle.schedule.active(step) {
                    let pos = position(positions, i, k);
                    let info = info.get(i).unwrap_or(&zero);
                    match sensors.vehicle(i) {
                        p @ Prepared::Camera { .. } => position_sensitivity(&p, pos, b, &g, info, acc),
                        p @ Prepared::Probe { .. } => position_sensitivity_outlined(&p, pos, b, &g, info, acc),
                    }
                }
            }
            if INFO {
                for l in 0..B {
                    s[l] *= b.shrink[l];
                }
            } else {
                let a2 = if growing { trans } else { &b.a2 };
                for l in 0..B {
                    let c = gain[l];
                    s[l] = s[l] * a2[l] * c * c;
                }
            }
        }
        if INFO {
            for l in 0..B {
                s[l] = s[l] * b.y0[l] * b.y0[l];
            }
        }
        s
    }
}

/// One step of the elementwise logistic field `f+ = a f + gamma f (1 - f / kappa)` along the
/// open-loop forecast of the estimate: sets `a2` to the square of its linearisation
/// `a + gamma - 2 gamma f / kappa` at the current estimate, then advances the estimate.
#[inline(always)]
#[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
fn linearise<T: Real, const B: usize>(estimate: &mut [T; B], a2: &mut [T; B], a: &[T; B], gamma: T, kappa: T) {
    let two = T::of_f64(2.0);
    for l in 0..B {
        let f = estimate[l];
        let lin = a[l] + gamma - two * gamma * f / kappa;
        a2[l] = lin * lin;
        estimate[l] = a[l] * f + gamma * f * (T::ONE - f / kappa);
    }
}

impl<T: Real, L: Layout, const B: usize> Default for SweepIn<T, L, B> {
    fn default() -> Self {
        Self::new()
    }
}

/// A camera's noise variance `r = h (d2 + eps)` about every lane's cell, from position `pos`.
#[inline(always)]
#[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
fn variances<T: Real, const B: usize>(h: T, eps: T, pos: [T; 2], b: &Block<T, B>) -> [T; B] {
    let mut r = [T::ZERO; B];
    for l in 0..B {
        let dx = pos[0] - b.zx[l];
        let dy = pos[1] - b.zy[l];
        r[l] = Prepared::camera_variance(h, eps, dx * dx + dy * dy);
    }
    r
}

/// Adds a probe's information about every lane's cell to `rho` and stores it in `info`. Kept
/// out of line: its `exp` is a library call, which would make the compiler spill the cameras'
/// hot loop.
#[inline(never)]
#[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
fn add_probe<T: Real, const B: usize>(
    q: T,
    inv_r0: T,
    pos: [T; 2],
    b: &Block<T, B>,
    rho: &mut [T; B],
    info: &mut [T; B],
) {
    for l in 0..B {
        let dx = pos[0] - b.zx[l];
        let dy = pos[1] - b.zy[l];
        let phi = Prepared::probe_information(q, inv_r0, dx * dx + dy * dy);
        rho[l] += phi;
        info[l] = phi;
    }
}

/// The cameras of one step waiting to share a division, at most `chunk` (<= [`CHUNK`]) of them.
struct Pending<T> {
    list: [Measuring<T>; CHUNK],
    len: usize,
    chunk: usize,
}

impl<T: Real> Pending<T> {
    #[inline(always)]
    fn new(chunk: usize) -> Self {
        let none = Measuring { pos: [T::ZERO; 2], h: T::ZERO, eps: T::ZERO, vehicle: usize::MAX };
        Self { list: [none; CHUNK], len: 0, chunk }
    }

    /// Adds a camera, handing the group to [`cameras`] when it is full.
    #[inline(always)]
    fn push<const GRAD: bool, const B: usize>(
        &mut self,
        m: Measuring<T>,
        b: &Block<T, B>,
        rho: &mut [T; B],
        info: &mut [[T; B]],
    ) {
        if let Some(slot) = self.list.get_mut(self.len) {
            *slot = m;
            self.len += 1;
        }
        if self.len >= self.chunk {
            self.flush::<GRAD, B>(b, rho, info);
        }
    }

    /// Hands the waiting cameras to [`cameras`] (one division), if there are any.
    #[inline(always)]
    fn flush<const GRAD: bool, const B: usize>(&mut self, b: &Block<T, B>, rho: &mut [T; B], info: &mut [[T; B]]) {
        let [m0, m1, m2, m3] = self.list;
        match self.len {
            0 => {}
            1 => cameras::<GRAD, false, T, B, 1>(&[m0], b, rho, info),
            2 => cameras::<GRAD, false, T, B, 2>(&[m0, m1], b, rho, info),
            3 => cameras::<GRAD, false, T, B, 3>(&[m0, m1, m2], b, rho, info),
            _ => cameras::<GRAD, false, T, B, 4>(&[m0, m1, m2, m3], b, rho, info),
        }
        self.len = 0;
    }
}

/// Adds the information of `N` cameras about every lane's cell to `rho` with one division:
/// with their noise variances `r_m`, `sum_m 1 / r_m = num / den`, `den = prod_m r_m` and
/// `num = sum_m prod_{m' != m} r_m'` built up as `num <- num r + den`, `den <- den r`. For the
/// gradient, the walk back from `q = 1 / den` recovers each camera's own information
/// `1 / r_m = q before_m` (`before_m` the product of the variances before it), multiplying `q`
/// by `r_m` as it goes, and stores it in `info[vehicle]`. With `RESET` the sum replaces `rho`
/// instead of adding to it.
#[inline(always)]
#[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
fn cameras<const GRAD: bool, const RESET: bool, T: Real, const B: usize, const N: usize>(
    group: &[Measuring<T>; N],
    b: &Block<T, B>,
    rho: &mut [T; B],
    info: &mut [[T; B]],
) {
    // The first camera starts the fraction at `1 / r_0`, the others fold in.
    let mut r = [[T::ONE; B]; N];
    let mut before = [[T::ONE; B]; N];
    let (mut num, mut den) = ([T::ONE; B], [T::ONE; B]);
    for m in 0..N {
        r[m] = variances(group[m].h, group[m].eps, group[m].pos, b);
        if m == 0 {
            den = r[m];
        } else {
            before[m] = den;
            for l in 0..B {
                num[l] = num[l] * r[m][l] + den[l];
                den[l] *= r[m][l];
            }
        }
    }
    let mut q = [T::ZERO; B];
    for l in 0..B {
        q[l] = T::ONE / den[l];
    }
    if RESET {
        for l in 0..B {
            rho[l] = num[l] * q[l];
        }
    } else {
        for l in 0..B {
            rho[l] += num[l] * q[l];
        }
    }
    if GRAD {
        for m in (0..N).rev() {
            if let Some(phi) = info.get_mut(group[m].vehicle) {
                for l in 0..B {
                    phi[l] = q[l] * before[m][l];
                }
            }
            for l in 0..B {
                q[l] *= r[m][l];
            }
        }
    }
}

/// Adds one sensor's `dJ/d(x, y)` from every lane, `g_l * weight(phi_l) * (pos - z_l)` with
/// `g = -dJ/drho` ([`Prepared::weight`]), into the lane accumulators `acc` (`[x or y][lane]`).
#[inline(always)]
#[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
fn position_sensitivity<T: Real, const B: usize>(
    sensor: &Prepared<T>,
    pos: [T; 2],
    b: &Block<T, B>,
    g: &[T; B],
    info: &[T; B],
    acc: &mut [[T; B]; 2],
) {
    for l in 0..B {
        let dx = pos[0] - b.zx[l];
        let dy = pos[1] - b.zy[l];
        let w = g[l] * sensor.weight(info[l]);
        acc[0][l] += w * dx;
        acc[1][l] += w * dy;
    }
}

/// [`position_sensitivity`] kept out of line, for sensors other than cameras (off the cameras'
/// hot path).
#[inline(never)]
fn position_sensitivity_outlined<T: Real, const B: usize>(
    sensor: &Prepared<T>,
    pos: [T; 2],
    b: &Block<T, B>,
    g: &[T; B],
    info: &[T; B],
    acc: &mut [[T; B]; 2],
) {
    position_sensitivity(sensor, pos, b, g, info, acc)
}

/// Sum of the lanes by a fixed pairwise tree (the same order for every call with the same `B`).
#[inline(always)]
#[allow(clippy::indexing_slicing)] // const-generic bounds: see the module comment
fn lane_sum<T: Real, const B: usize>(mut x: [T; B]) -> T {
    let mut width = B;
    while width > 1 {
        let half = width / 2;
        for l in 0..half {
            x[l] += x[l + half];
        }
        if width % 2 == 1 {
            x[0] += x[width - 1];
        }
        width = half;
    }
    x[0]
}

/// Writes the first `lanes` lanes of `values` into `map[offset..]`, as far as the map reaches.
fn write_lanes<T: Real, const B: usize>(map: &mut [T], offset: usize, values: &[T; B], lanes: usize) {
    if let Some(dst) = map.get_mut(offset..) {
        for (d, v) in dst.iter_mut().zip(values.iter().take(lanes)) {
            *d = *v;
        }
    }
}

/// `(q^n, 1 + q + ... + q^(n-1))` for `q = a^2 >= 0` and `n >= 1`: the factor that carries a
/// linear field's variance `n` steps on without measurements and the sum that its process noise
/// accumulates over them, `p_F = q^n p_K + w sum` (docs/math.md section 6), in constant time
/// whatever `n`. With `L = ln q = ln_1p(q - 1)` (`q - 1` is exact for `q` in `[0.5, 2]`, where
/// the fields of interest are), `q^n = exp(n L)` and the sum is `exp_m1(n L) / (q - 1)`,
/// both accurate when `q` is close to 1, where the textbook `(q^n - 1) / (q - 1)` cancels; `q = 1`
/// gives the sum `n`. Overflow gives infinities, which the sweep reports as a non-finite result.
#[inline(always)]
fn geometric<T: Real>(q: T, n: usize) -> (T, T) {
    let steps = T::of_usize(n);
    let d = q - T::ONE;
    if d == T::ZERO {
        return (T::ONE, steps);
    }
    let log = steps * d.ln_1p_libm();
    (log.exp_libm(), log.exp_m1_libm() / d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Problem;

    /// The closed-form tail against stepping through it, `p <- q p + w` and `f <- q f` from
    /// `p = 0, f = 1`, in f64 (relative 1e-12) and f32 (relative 1e-5, the rounding of `n` f32
    /// steps), including `q = 0`, `q = 1`, `q` a hair from 1, and `q > 1`.
    #[test]
    fn the_geometric_tail_matches_stepping() {
        for q in [0.0f64, 0.25, 0.5, 0.99, 1.0 - 1e-9, 1.0, 1.0 + 1e-9, 1.01, 1.5, 2.0] {
            for n in [1usize, 2, 7, 300, 5000] {
                let (mut f, mut p) = (1.0f64, 0.0f64);
                for _ in 0..n {
                    p = q * p + 1.0;
                    f *= q;
                }
                let (factor, sum) = geometric(q, n);
                if !p.is_finite() {
                    // Overflow both ways (the sweep reports it as a non-finite result).
                    assert!(!sum.is_finite() && !factor.is_finite(), "q {q} n {n}");
                    continue;
                }
                let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
                assert!(rel(factor, f) < 1e-12, "q {q} n {n}: {factor} vs {f}");
                assert!(rel(sum, p) < 1e-12, "q {q} n {n}: {sum} vs {p}");
                let (factor32, sum32) = geometric(q as f32, n);
                if f.is_finite() && f < 1e30 && p < 1e30 {
                    assert!(
                        rel(f64::from(sum32), p) < 1e-5 * (1.0 + n as f64 / 100.0),
                        "f32 q {q} n {n}: {sum32} vs {p}"
                    );
                    assert!(
                        rel(f64::from(factor32), f) < 1e-5 * (1.0 + n as f64 / 100.0) || f < 1e-30,
                        "f32 q {q} n {n}"
                    );
                }
            }
        }
    }

    /// The one-division fraction against the closed form `sum_m 1 / r_m` of five cameras, for
    /// every group size (one division per camera up to all four in one), and each camera's own
    /// information `1 / r_m` recovered by the walk back, in f64 (relative 1e-14).
    #[test]
    fn cameras_fraction_matches_the_sum_of_reciprocals() {
        let z = [0.0f64; 4];
        let b = Block::<f64, 4> {
            zx: [0.0, 1.0, 2.5, 40.0],
            zy: [0.0, -3.0, 7.0, 12.0],
            a: z,
            a2: z,
            w: z,
            p0: z,
            t: z,
            estimate: z,
            shrink: z,
            y0: z,
            information: false,
        };
        let cams: [Measuring<f64>; 5] = core::array::from_fn(|m| Measuring {
            pos: [m as f64 * 3.0 - 2.0, 10.0 - m as f64],
            h: 0.05 * (m as f64 + 1.0),
            eps: 0.001 + m as f64,
            vehicle: m,
        });
        let mut want = [0.0f64; 4];
        for c in &cams {
            let r = variances(c.h, c.eps, c.pos, &b);
            for l in 0..4 {
                want[l] += 1.0 / r[l];
            }
        }
        for chunk in 1..=CHUNK {
            let (mut rho, mut info) = ([0.0f64; 4], [[0.0f64; 4]; 5]);
            let mut pending = Pending::new(chunk);
            for c in cams {
                pending.push::<true, 4>(c, &b, &mut rho, &mut info);
            }
            pending.flush::<true, 4>(&b, &mut rho, &mut info);
            for l in 0..4 {
                assert!(
                    (rho[l] - want[l]).abs() <= 1e-14 * want[l],
                    "chunk {chunk} lane {l}: {} vs {}",
                    rho[l],
                    want[l]
                );
            }
            for (c, phi) in cams.iter().zip(info.iter()) {
                let r = variances(c.h, c.eps, c.pos, &b);
                for l in 0..4 {
                    assert!((phi[l] * r[l] - 1.0).abs() <= 1e-14, "chunk {chunk} camera {} lane {l}", c.vehicle);
                }
            }
        }
    }

    /// The guard of the fraction: the paper example lets 8 cameras share a division in f32 and
    /// 71 in f64 (as documented on `group_length`); a grid in metres over 1,000 km with a tiny
    /// `eps` lets fewer do so in f32, and non-finite positions fall back to one division per camera.
    #[test]
    fn group_length_follows_the_range_of_the_products() {
        use crate::preset::{Prior, paper};
        fn group<T: Real>(problem: &Problem<'_, T, 2>, at: T) -> usize {
            let positions = [[[at; 2]; 4]; 2];
            let mut list = heapless::Vec::<_, 2>::new();
            let sensors = Sensors::new(problem, &positions, &mut list).unwrap();
            sensors.group
        }
        let p32 = paper::<f32, 2>(Prior::Uniform, 0.1, 11, 4).unwrap();
        let p64 = paper::<f64, 2>(Prior::Uniform, 0.1, 11, 4).unwrap();
        assert_eq!(group(&p32, 50.0), 8);
        assert_eq!(group(&p64, 50.0), 71);
        assert_eq!(group(&p32, f32::INFINITY), 1);
        let field = p32.field().clone();
        let mut fleet = heapless::Vec::new();
        for v in p32.fleet() {
            let mut v = v.clone();
            v.sensor = crate::sensor::Sensor::camera(0.1, 1e-9);
            assert!(fleet.push(v).is_ok());
        }
        let grid = crate::grid::Grid::new(11, 11, [0.0, 0.0], [1e5, 1e5]).unwrap();
        let wide = Problem::new(grid, field, 4, 4, fleet).unwrap();
        let g = group(&wide, 5e5);
        assert!((1..8).contains(&g), "group {g}");
    }

    /// A camera so far away that its noise variance overflows `f32` adds no information (as
    /// `1 / inf = 0` would), instead of turning the fraction into `inf * 0`: the guard then puts
    /// every camera in a fraction of its own. The two-vehicle trace equals the one-vehicle
    /// trace, bit for bit.
    #[test]
    fn a_camera_beyond_the_range_adds_nothing() {
        use crate::preset::{Prior, paper};
        let two = paper::<f32, 2>(Prior::Bumps, 0.1, 11, 4).unwrap();
        let mut fleet = heapless::Vec::<_, 2>::new();
        assert!(fleet.push(two.fleet()[0].clone()).is_ok());
        let one = Problem::new(*two.grid(), two.field().clone(), 4, 4, fleet).unwrap();
        let mut positions = [[[30.0f32, 40.0]; 4]; 2];
        positions[1] = [[1e20, -1e20]; 4];
        let mut sweep = Sweep::<f32, 2, 4, 4>::new();
        let (mut a, mut b) = (Partial::<f32, 2, 4>::new(), Partial::<f32, 2, 4>::new());
        sweep.band(&two, &positions, 0..121, true, &mut Maps::default(), &mut a).unwrap();
        sweep.band(&one, &positions, 0..121, true, &mut Maps::default(), &mut b).unwrap();
        assert!(a.trace.is_finite());
        assert_eq!(a.trace.to_bits(), b.trace.to_bits());
        assert_eq!(a.d[0], b.d[0]);
    }

    /// `band` checks its arguments instead of clamping: a problem longer than `NK`, a range
    /// past the grid or backwards, maps shorter than the range; nothing is swept then.
    #[test]
    fn band_checks_its_arguments() {
        use crate::error::Location;
        use crate::preset::{Prior, paper};
        let mut sweep = Sweep::<f64, 2, 4, 2>::new();
        let positions = [[[50.0; 2]; 4]; 2];
        let mut out = Partial::<f64, 2, 4>::new();
        let mut none = Maps::default();
        let long = paper::<f64, 2>(Prior::Uniform, 0.1, 5, 6).unwrap();
        let e = sweep.band(&long, &positions, 0..25, true, &mut none, &mut out);
        assert_eq!(e, Err(Error::Capacity { what: "steps", got: 6, max: 4 }));
        let p = paper::<f64, 2>(Prior::Uniform, 0.1, 5, 4).unwrap();
        let e = sweep.band(&p, &positions, 20..26, true, &mut none, &mut out);
        assert_eq!(e, Err(Error::OutOfRange { what: "sweep.cells", index: 25, len: 25 }));
        #[allow(clippy::reversed_empty_ranges)]
        let backwards = 5..3;
        let e = sweep.band(&p, &positions, backwards, true, &mut none, &mut out);
        assert!(matches!(e, Err(Error::Invalid { .. })));
        let mut short = [0.0; 9];
        let mut maps = Maps { forecast: None, sensitivity: Some(&mut short[..]) };
        let e = sweep.band(&p, &positions, 0..10, true, &mut maps, &mut out);
        let at = Location::field("maps.sensitivity");
        assert_eq!(e, Err(Error::SizeMismatch { at, expected: 10, got: 9 }));
        assert!(short.iter().all(|&x| x == 0.0));
        let mut enough = [0.0; 10];
        let mut maps = Maps { forecast: Some(&mut enough[..]), sensitivity: None };
        assert_eq!(sweep.band(&p, &positions, 15..25, false, &mut maps, &mut out), Ok(()));
        assert!(enough.iter().all(|&x| x > 0.0));
    }

    #[test]
    fn lane_sum_adds_every_lane() {
        assert_eq!(lane_sum([1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]), 36.0);
        assert_eq!(lane_sum([1.0f64, 2.0, 4.0]), 7.0);
        assert_eq!(lane_sum([5.0f32]), 5.0);
    }

    #[test]
    fn scratch_size_follows_the_formula() {
        // The scratch, then the prepared sensors (a tag and two `T` each) and their count.
        let formula = |s: usize, nv: usize, nk: usize, b: usize| {
            (s * ((3 + 3 * nv) * nk * b + 3 * nv) + core::mem::size_of::<usize>()).next_multiple_of(8)
        };
        assert_eq!(core::mem::size_of::<Sweep<f32, 2, 300, 8>>(), formula(4, 2, 300, 8));
        assert_eq!(core::mem::size_of::<Sweep<f64, 3, 12, 1>>(), formula(8, 3, 12, 1));
        assert_eq!(core::mem::size_of::<Sweep<f32, 3, 12, 1>>(), formula(4, 3, 12, 1));
    }
}

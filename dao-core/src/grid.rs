//! Grid geometry: where each cell of the estimated field sits.
//!
//! The field lives on `nx x ny` cells. Cell `j = iy * nx + ix` (x fastest, the numbering used in
//! every per-cell array the project reads or writes) sits at
//! `z_j = origin + (ix * hx, iy * hy)`, in the same length unit as the vehicle positions (the
//! paper preset uses metres-like units on `[0, 100]^2`).
//!
//! The grid stores no per-cell data, so its cell count is a run-time size, not a capacity: any
//! grid of at most [`MAX_CELLS`] cells is accepted. A device that wants a smaller ceiling (to
//! bound its planning time) checks [`Grid::cells`] with [`Grid::within`].

use core::ops::Range;

use crate::Real;
use crate::error::{Error, Location, Result, fits, positive};

/// Most cells of any grid, `2^30`: cell indices and counts then stay exact in `f64` and far from
/// `usize` overflow on 32-bit targets.
pub const MAX_CELLS: usize = 1 << 30;

/// A rectangular grid of at most [`MAX_CELLS`] cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid<T> {
    nx: usize,
    ny: usize,
    origin: [T; 2],
    spacing: [T; 2],
}

impl<T: Real> Grid<T> {
    /// A grid of `nx x ny` cells whose first cell sits at `origin` and whose neighbours are
    /// `spacing = [hx, hy]` apart (length units).
    ///
    /// Fails if a size is zero, `nx * ny > MAX_CELLS`, a number is not finite or a spacing is
    /// not positive.
    pub fn new(nx: usize, ny: usize, origin: [T; 2], spacing: [T; 2]) -> Result<Self> {
        for (name, n) in [("grid.nx", nx), ("grid.ny", ny)] {
            if n == 0 {
                return Err(Error::Invalid { at: Location::field(name), rule: "must be >= 1" });
            }
        }
        let cells =
            nx.checked_mul(ny).ok_or(Error::Capacity { what: "grid cells", got: usize::MAX, max: MAX_CELLS })?;
        fits("grid cells", cells, MAX_CELLS)?;
        for (i, o) in origin.iter().enumerate() {
            crate::error::finite(Location::field("grid.origin").at(i), *o)?;
        }
        for (i, h) in spacing.iter().enumerate() {
            positive(Location::field("grid.spacing").at(i), *h)?;
        }
        Ok(Self { nx, ny, origin, spacing })
    }

    /// Checks that the grid has at most `max` cells: a run-time ceiling a device sets for itself.
    ///
    /// # Errors
    ///
    /// [`Error::Capacity`] for `grid cells` when it has more.
    pub fn within(&self, max: usize) -> Result<()> {
        fits("grid cells", self.cells(), max)
    }

    /// No cells: the placeholder of an empty problem ([`crate::problem::Problem::empty`]).
    pub(crate) const fn empty() -> Self {
        Self { nx: 0, ny: 0, origin: [T::ZERO; 2], spacing: [T::ONE; 2] }
    }

    /// The paper's square grid: `g x g` points covering `[0, side]^2`, spacing `side / (g - 1)`.
    pub fn square(g: usize, side: T) -> Result<Self> {
        let h = Self::square_spacing(g, side)?;
        Self::new(g, g, [T::ZERO; 2], [h; 2])
    }

    /// The spacing of a square grid of `g x g` points over `[0, side]^2`, `side / (g - 1)`; the
    /// one place of the rule that such a grid needs `g >= 2` (length units).
    pub fn square_spacing(g: usize, side: T) -> Result<T> {
        if g < 2 {
            return Err(Error::Invalid {
                at: Location::field("grid.nx"),
                rule: "a square grid needs >= 2 points per side",
            });
        }
        Ok(side / T::of_usize(g - 1))
    }

    /// Number of cells along x.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of cells along y.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Position of cell `(0, 0)` (length units).
    pub fn origin(&self) -> [T; 2] {
        self.origin
    }

    /// Distance between neighbouring cells along x and y (length units).
    pub fn spacing(&self) -> [T; 2] {
        self.spacing
    }

    /// Number of cells, `nx * ny` (never more than [`MAX_CELLS`]).
    pub fn cells(&self) -> usize {
        // Checked against `MAX_CELLS` (so without overflow) when the grid was made.
        self.nx.saturating_mul(self.ny)
    }

    /// Position `z_j` of cell `j` (length units). Cells past the end extrapolate the numbering
    /// (`ix = j mod nx`, `iy = j div nx`): a position exists for every `j`, and whether `j` is a
    /// cell of the grid is [`Self::cells`]'s to say.
    #[inline]
    pub fn position(&self, j: usize) -> [T; 2] {
        // `nx >= 1` for a grid from `new`; the empty placeholder has `nx = 0` (and no cells), so
        // the checked forms keep a division by zero out of the code.
        let ix = T::of_usize(j.checked_rem(self.nx).unwrap_or(0));
        let iy = T::of_usize(j.checked_div(self.nx).unwrap_or(0));
        [self.origin[0] + ix * self.spacing[0], self.origin[1] + iy * self.spacing[1]]
    }

    /// The cells of band `b` when the grid is cut into bands of `band_cells` cells
    /// (the last band may be shorter; bands past the end are empty).
    pub fn band(&self, b: usize, band_cells: usize) -> Range<usize> {
        let n = self.cells();
        let start = b.saturating_mul(band_cells).min(n);
        start..start.saturating_add(band_cells).min(n)
    }

    /// Number of bands of `band_cells` cells that cover the grid.
    pub fn band_count(&self, band_cells: usize) -> usize {
        self.cells().div_ceil(band_cells.max(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_is_x_fastest() {
        let g = Grid::<f64>::new(4, 3, [1.0, -2.0], [0.5, 2.0]).unwrap();
        assert_eq!(g.cells(), 12);
        assert_eq!(g.position(0), [1.0, -2.0]);
        assert_eq!(g.position(3), [2.5, -2.0]);
        assert_eq!(g.position(4), [1.0, 0.0]);
        assert_eq!(g.position(11), [2.5, 2.0]);
    }

    #[test]
    fn rejects_bad_geometry() {
        let g = Grid::<f32>::new(4, 3, [0.0; 2], [1.0; 2]).unwrap();
        assert_eq!(g.within(12), Ok(()));
        assert_eq!(g.within(10), Err(Error::Capacity { what: "grid cells", got: 12, max: 10 }));
        assert_eq!(
            Grid::<f32>::new(1 << 15, (1 << 15) + 1, [0.0; 2], [1.0; 2]),
            Err(Error::Capacity { what: "grid cells", got: (1 << 30) + (1 << 15), max: MAX_CELLS })
        );
        let e = Grid::<f32>::new(4, 3, [0.0; 2], [1.0, -1.0]).unwrap_err();
        assert_eq!(e, Error::NotPositive { at: Location::field("grid.spacing").at(1), value: -1.0 });
        assert!(Grid::<f32>::new(0, 3, [0.0; 2], [1.0; 2]).is_err());
        assert!(Grid::<f32>::new(2, 3, [f32::NAN, 0.0], [1.0; 2]).is_err());
        assert!(Grid::<f32>::new(usize::MAX, 3, [0.0; 2], [1.0; 2]).is_err());
    }

    #[test]
    fn bands_cover_the_grid_once() {
        let g = Grid::<f64>::square(11, 10.0).unwrap();
        assert_eq!(g.band_count(32), 4);
        let total: usize = (0..g.band_count(32)).map(|b| g.band(b, 32).len()).sum();
        assert_eq!(total, 121);
        assert_eq!(g.band(3, 32), 96..121);
        assert!(g.band(4, 32).is_empty());
        assert_eq!(g.spacing(), [1.0, 1.0]);
    }
}

//! The picture of an ensemble plan (`dao-host plan --picture` on a scenario with an ensemble):
//! three maps side by side, each with the initial (dashed) and planned (solid, one dot per
//! step) paths and the outline of the target region:
//!
//! 1. the ensemble spread (the variance of each cell in `Z0`, or in `E_1` for a file), grey;
//! 2. the sensitivity `s_{1,j} = -dJ/drho_{1,j}` at the initial controls: where a measurement
//!    now lowers `J` the most (for a field that moves, upstream of the target), warm colours;
//! 3. the forecast variance `pF` of the plan at step `F`, viridis.
//!
//! It reuses the heat maps, colour bars, fonts and colours of [`crate::plot`].

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{
    ColorMap, DrawResult, Drawn, FAMILY, Figure, GREYS, MapChart, MapStyle, VEHICLE, VEHICLE_INITIAL, VIRIDIS,
    color_bar, heat, map_chart, render,
};
use dao_engine::error::Result;

/// Anchors of the sensitivity map: white through yellow and orange to dark red.
const HEAT: [(u8, u8, u8); 5] = [(255, 255, 255), (254, 224, 139), (253, 141, 60), (215, 48, 31), (127, 0, 0)];

/// What [`ensemble_figure`] draws.
#[derive(Debug, Clone)]
pub struct EnsembleFigure<'a> {
    /// The title line.
    pub title: String,
    /// Points per side `G` of the square grid.
    pub grid: usize,
    /// Side of the square domain `[0, side]^2` (length units).
    pub side: f64,
    /// The ensemble spread per cell (field units², `j = iy * G + ix`).
    pub spread: &'a [f64],
    /// What the spread is of (`"prior"` or `"step 1"`), for the caption.
    pub spread_of: &'a str,
    /// The sensitivity per cell at the initial controls (field unit² per unit of information).
    pub sensitivity: &'a [f64],
    /// The forecast variance of the plan per cell (field units²).
    pub forecast: &'a [f64],
    /// Initial waypoints `[vehicle][step]`, `(x, y)` in length units.
    pub initial: &'a [Vec<[f64; 2]>],
    /// Planned waypoints `[vehicle][step]`, `(x, y)` in length units.
    pub planned: &'a [Vec<[f64; 2]>],
    /// The target region's bounding box `[[x0, y0], [x1, y1]]` (length units, cell centres), if
    /// any cell has a weight.
    pub target: Option<[[f64; 2]; 2]>,
    /// The caption note of the forecast map (precision, status, iterations).
    pub note: String,
    /// The current `[u, v]` (length units per step), drawn as an arrow on the spread map.
    pub current: Option<[f64; 2]>,
}

/// Pixel layout of the figure.
mod layout {
    /// Whole figure.
    pub const SIZE: (u32, u32) = (2190, 800);
    /// Height of the title and legend band.
    pub const HEADER: u32 = 92;
    /// Width of one third (map and colour bar).
    pub const THIRD: u32 = 730;
    /// Width of a map within its third.
    pub const MAP: u32 = 600;
}

/// Draws the figure into `STEM.png` and `STEM.svg`; returns the paths written.
pub fn ensemble_figure(stem: &Path, figure: &EnsembleFigure<'_>) -> Result<Vec<PathBuf>> {
    render(stem, figure)
}

/// The bounding box of the cells whose weight in `t` is positive, on a `grid x grid` grid of
/// spacing `side / (grid - 1)` (length units), or `None` when no cell has a weight.
pub fn target_box(t: &[f64], grid: usize, side: f64) -> Option<[[f64; 2]; 2]> {
    let h = side / (grid.max(2) - 1) as f64;
    let mut bounds: Option<[[f64; 2]; 2]> = None;
    for (j, _) in t.iter().enumerate().filter(|(_, w)| **w > 0.0) {
        let p = [(j % grid) as f64 * h, (j / grid) as f64 * h];
        bounds = Some(match bounds {
            None => [p, p],
            Some([lo, hi]) => [[lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])]],
        });
    }
    bounds
}

/// `(0, max)` of `values`, or `(0, 1)` when nothing is positive.
fn range_of(values: &[f64]) -> (f64, f64) {
    let max = values.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
    (0.0, if max > 0.0 { max } else { 1.0 })
}

impl Figure for EnsembleFigure<'_> {
    fn size(&self) -> (u32, u32) {
        layout::SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        root.fill(&WHITE)?;
        let (header, body) = root.split_vertically(layout::HEADER);
        header.draw(&Text::new(self.title.clone(), (24, 14), (FAMILY, 26).into_font().color(&BLACK)))?;
        self.legend(&header)?;
        let (first, rest) = body.split_horizontally(layout::THIRD);
        let (second, third) = rest.split_horizontally(layout::THIRD);
        let panels = [
            (
                &first,
                self.spread,
                ColorMap(&GREYS),
                format!("ensemble spread ({})", self.spread_of),
                "variance (field units²)",
            ),
            (
                &second,
                self.sensitivity,
                ColorMap(&HEAT),
                "sensitivity at the initial controls, step 1".to_string(),
                "-dJ/drho at step 1 (field units² per information)",
            ),
            (
                &third,
                self.forecast,
                ColorMap(&VIRIDIS),
                format!("forecast variance pF of the plan ({})", self.note),
                "pF (field units²)",
            ),
        ];
        for (i, (area, values, map, caption, label)) in panels.into_iter().enumerate() {
            let (map_area, bar) = area.split_horizontally(layout::MAP);
            let range = range_of(values);
            let mut chart = self.map_chart(&map_area, &caption)?;
            heat(&mut chart, values, self.grid, self.side, range, map)?;
            self.paths(&mut chart, i == 2)?;
            self.target_outline(&mut chart, if i == 2 { WHITE } else { BLACK })?;
            if i == 0 {
                self.current_arrow(&mut chart)?;
            }
            color_bar(&bar, range, map, label)?;
        }
        Ok(())
    }
}

impl EnsembleFigure<'_> {
    /// A map panel with its axes drawn: the domain with half a cell of margin.
    fn map_chart<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
        caption: &str,
    ) -> DrawResult<MapChart<'a, DB>, DB> {
        let style = MapStyle { caption: 18, labels: 15, desc: Some(17), ticks: 6, margin: 12, areas: (52, 62) };
        map_chart(area, self.side, self.grid, caption, style)
    }

    /// The initial (dashed) and planned (solid, a dot per step) paths, starts and ends.
    fn paths<DB: DrawingBackend>(&self, chart: &mut MapChart<'_, DB>, light: bool) -> Drawn<DB> {
        for (v, path) in self.initial.iter().enumerate() {
            let color = VEHICLE_INITIAL[v % VEHICLE_INITIAL.len()];
            let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
            chart.draw_series(DashedLineSeries::new(pts.iter().copied(), 6, 4, color.stroke_width(2)))?;
        }
        for (v, path) in self.planned.iter().enumerate() {
            let color = if light { WHITE } else { VEHICLE[v % VEHICLE.len()] };
            let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
            chart.draw_series(LineSeries::new(pts.iter().copied(), color.mix(0.6).stroke_width(1)))?;
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, color.filled())))?;
            if let Some(&end) = pts.last() {
                let c = VEHICLE[v % VEHICLE.len()];
                chart.draw_series(std::iter::once(
                    EmptyElement::at(end) + Rectangle::new([(-6, -6), (6, 6)], c.filled()),
                ))?;
                chart.draw_series(std::iter::once(
                    EmptyElement::at(end) + Rectangle::new([(-6, -6), (6, 6)], BLACK.stroke_width(2)),
                ))?;
            }
            if let Some(&start) = pts.first() {
                chart.draw_series(std::iter::once(Circle::new(start, 8, WHITE.filled())))?;
                chart.draw_series(std::iter::once(Circle::new(start, 8, BLACK.stroke_width(2))))?;
            }
        }
        Ok(())
    }

    /// The target box, half a cell outside the outermost weighted cells.
    fn target_outline<DB: DrawingBackend>(&self, chart: &mut MapChart<'_, DB>, color: RGBColor) -> Drawn<DB> {
        if let Some([lo, hi]) = self.target {
            let h = self.side / (self.grid.max(2) - 1) as f64 / 2.0;
            let corners = vec![
                (lo[0] - h, lo[1] - h),
                (hi[0] + h, lo[1] - h),
                (hi[0] + h, hi[1] + h),
                (lo[0] - h, hi[1] + h),
                (lo[0] - h, lo[1] - h),
            ];
            chart.draw_series(DashedLineSeries::new(corners, 10, 5, color.stroke_width(3)))?;
        }
        Ok(())
    }

    /// An arrow of fixed length along the current, near the lower left corner, labelled with
    /// the current's velocity.
    fn current_arrow<DB: DrawingBackend>(&self, chart: &mut MapChart<'_, DB>) -> Drawn<DB> {
        let Some([u, v]) = self.current else { return Ok(()) };
        let norm = (u * u + v * v).sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return Ok(());
        }
        let (dx, dy) = (u / norm * self.side * 0.15, v / norm * self.side * 0.15);
        let (x0, y0) = (self.side * 0.08, self.side * 0.08);
        let tip = (x0 + dx, y0 + dy);
        let color = RGBColor(20, 20, 120);
        chart.draw_series(std::iter::once(PathElement::new(vec![(x0, y0), tip], color.stroke_width(3))))?;
        let (bx, by) = (-dx * 0.3, -dy * 0.3);
        let (px, py) = (-by * 0.5, bx * 0.5);
        let head = vec![(tip.0 + bx + px, tip.1 + by + py), tip, (tip.0 + bx - px, tip.1 + by - py)];
        chart.draw_series(std::iter::once(PathElement::new(head, color.stroke_width(3))))?;
        chart.draw_series(std::iter::once(Text::new(
            format!("current ({u}, {v}) per step"),
            (x0, y0 + self.side * 0.04 + dy.max(0.0)),
            (FAMILY, 15).into_font().color(&color),
        )))?;
        Ok(())
    }

    /// The legend line under the title.
    fn legend<DB: DrawingBackend>(&self, header: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let y = 66;
        let font = (FAMILY, 18).into_font().color(&BLACK);
        let mut x = 30;
        for v in 0..self.planned.len() {
            let c = VEHICLE[v % VEHICLE.len()];
            header.draw(&PathElement::new(vec![(x, y), (x + 36, y)], c.stroke_width(1)))?;
            for dx in [4, 18, 32] {
                header.draw(&Circle::new((x + dx, y), 3, c.filled()))?;
            }
            header.draw(&Text::new(format!("vehicle {} planned", v + 1), (x + 44, y - 10), font.clone()))?;
            x += 230;
            let c = VEHICLE_INITIAL[v % VEHICLE_INITIAL.len()];
            header.draw(&PathElement::new(vec![(x, y), (x + 12, y)], c.stroke_width(2)))?;
            header.draw(&PathElement::new(vec![(x + 18, y), (x + 30, y)], c.stroke_width(2)))?;
            header.draw(&Text::new(format!("vehicle {} initial", v + 1), (x + 40, y - 10), font.clone()))?;
            x += 210;
        }
        header.draw(&Circle::new((x + 8, y), 8, WHITE.filled()))?;
        header.draw(&Circle::new((x + 8, y), 8, BLACK.stroke_width(2)))?;
        header.draw(&Text::new("start", (x + 24, y - 10), font.clone()))?;
        x += 90;
        header.draw(&Rectangle::new([(x, y - 7), (x + 14, y + 7)], RGBColor(150, 150, 150).filled()))?;
        header.draw(&Rectangle::new([(x, y - 7), (x + 14, y + 7)], BLACK.stroke_width(2)))?;
        header.draw(&Text::new("end", (x + 22, y - 10), font.clone()))?;
        x += 80;
        if self.target.is_some() {
            header.draw(&PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(3)))?;
            header.draw(&PathElement::new(vec![(x + 20, y), (x + 34, y)], BLACK.stroke_width(3)))?;
            header.draw(&Text::new("target region T", (x + 42, y - 10), font))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_box_bounds_the_weighted_cells() {
        let mut t = vec![0.0; 25];
        t[2 * 5 + 3] = 1.0;
        t[4 * 5 + 4] = 1.0;
        assert_eq!(target_box(&t, 5, 100.0), Some([[75.0, 50.0], [100.0, 100.0]]));
        assert_eq!(target_box(&[0.0; 4], 2, 1.0), None);
    }
}

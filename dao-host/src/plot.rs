//! Pictures: PNG and SVG figures drawn with plotters, for the `paper` and `plan` commands; the
//! `mission` command's figures ([`crate::plot::mission`]) share its fonts, colour maps, heat
//! maps and colour bars.
//!
//! Two figures, each written as `STEM.png` and `STEM.svg` from the same drawing code:
//!
//! - [`case_figure`]: on the left the prior `p0` as a grey heat map with the initial (dashed,
//!   small open dots) and optimised (solid, one dot per step, so the spacing shows the speed)
//!   waypoints of each vehicle, the start and the ends marked; on the right the forecast
//!   variance `pF` of the optimised plan (viridis) with the optimised paths traced thinly. Both
//!   maps have colour bars, both plots axes in length units. Fixed sensors, if any, are
//!   triangles on both maps; vehicles given names get a compact legend (one entry each).
//! - [`convergence_figure`]: `J` per iteration, its gap to the final value on a log scale, and
//!   optionally the mirror mismatch of the two paths per iteration.
//!
//! - [`ensemble::ensemble_figure`]: an ensemble plan in three panels (ensemble spread,
//!   sensitivity at the initial controls, forecast variance of the plan) with the target box.
//!
//! Text is drawn with DejaVu Sans, embedded in the binary from `assets/fonts` (licence beside
//! it), so the pictures look the same on every machine and need no system fonts. Heat maps are
//! drawn one rectangle per run of equal-coloured cells in a row, which keeps the SVGs small.

pub mod ensemble;
pub mod mission;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use dao_engine::error::{Error, Result};

/// DejaVu Sans (Bitstream Vera licence, see `assets/fonts/LICENSE-DejaVuSans.txt`).
static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The font family every text of the figures uses.
pub(crate) const FAMILY: &str = "sans-serif";

/// Colours of vehicles 1, 2, 3, ... (optimised paths), repeating.
pub(crate) const VEHICLE: [RGBColor; 4] =
    [RGBColor(214, 39, 40), RGBColor(31, 119, 180), RGBColor(44, 160, 44), RGBColor(148, 103, 189)];

/// Lighter tints of the vehicle colours, for the initial paths.
pub(crate) const VEHICLE_INITIAL: [RGBColor; 4] =
    [RGBColor(240, 140, 140), RGBColor(130, 180, 225), RGBColor(140, 210, 140), RGBColor(200, 175, 225)];

/// Colour of the fixed sensors' triangles.
const FIXED: RGBColor = RGBColor(255, 127, 14);

/// Anchors of the viridis colour map (matplotlib's), from 0 to 1.
pub(crate) const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Anchors of the grey map of the prior: white to mid grey.
pub(crate) const GREYS: [(u8, u8, u8); 2] = [(255, 255, 255), (150, 150, 150)];

/// Levels a heat map is quantised to (more than the eye tells apart).
const LEVELS: usize = 256;

/// Registers the embedded font with plotters once.
pub(crate) fn fonts() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(Error::internal("the embedded font cannot be read")) }
}

/// A colour map: linear interpolation between evenly spaced anchors.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ColorMap(pub(crate) &'static [(u8, u8, u8)]);

impl ColorMap {
    /// The colour at `t` in `[0, 1]` (clamped).
    pub(crate) fn at(&self, t: f64) -> RGBColor {
        let n = self.0.len() - 1;
        let x = if t.is_finite() { t.clamp(0.0, 1.0) * n as f64 } else { 0.0 };
        let i = (x.floor() as usize).min(n.saturating_sub(1));
        let f = x - i as f64;
        let (a, b) = (self.0[i], self.0[(i + 1).min(n)]);
        let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }
}

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Figure {
    /// Size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB>;
}

/// The result of drawing on backend `DB`.
pub(crate) type Drawn<DB> = DrawResult<(), DB>;

/// A value or the drawing error of backend `DB`.
pub(crate) type DrawResult<X, DB> = std::result::Result<X, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Draws `figure` into `STEM.png` and `STEM.svg`; returns both paths. Each file is written
/// under a temporary name and renamed when complete.
pub(crate) fn render(stem: &Path, figure: &impl Figure) -> Result<Vec<PathBuf>> {
    fonts()?;
    // Appended, not `with_extension`: a stem such as `bumps-beta0.1` has a dot of its own.
    let name = stem.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let png = stem.with_file_name(format!("{name}.png"));
    let svg = stem.with_file_name(format!("{name}.svg"));
    let tmp = stem.with_file_name(format!(".{name}.partial.png"));
    {
        let root = BitMapBackend::new(&tmp, figure.size()).into_drawing_area();
        figure.draw(&root).and_then(|()| root.present()).map_err(|e| Error::input(png.display(), e))?;
    }
    std::fs::rename(&tmp, &png).map_err(|e| Error::input(png.display(), format_args!("cannot write: {e}")))?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.size()).into_drawing_area();
        figure.draw(&root).and_then(|()| root.present()).map_err(|e| Error::input(svg.display(), e))?;
    }
    dao_engine::format::io::write_atomic(&svg, text.as_bytes())?;
    Ok(vec![png, svg])
}

/// What [`case_figure`] draws.
#[derive(Debug, Clone)]
pub struct CaseFigure<'a> {
    /// The title line (case, grid, `J` before and after).
    pub title: String,
    /// Points per side `G` of the square grid.
    pub grid: usize,
    /// Side of the square domain `[0, side]^2` (length units).
    pub side: f64,
    /// The prior per cell, `j = iy * G + ix`.
    pub p0: &'a [f64],
    /// The forecast variance of the optimised plan per cell.
    pub forecast: &'a [f64],
    /// Initial waypoints `[vehicle][step]`, `(x, y)`.
    pub initial: &'a [Vec<[f64; 2]>],
    /// Optimised waypoints `[vehicle][step]`, `(x, y)`.
    pub optimised: &'a [Vec<[f64; 2]>],
    /// A note in the forecast map's caption (for example the coverage figures).
    pub forecast_note: String,
    /// Every this many steps a waypoint is ringed, so that time along the paths can be read.
    pub ring_every: usize,
    /// Positions of the fixed sensors, drawn as triangles (none for the paper).
    pub fixed: &'a [[f64; 2]],
    /// A legend name per vehicle; empty for the paper's legend (`vehicle N optimised` and
    /// `vehicle N initial (arc)` for two vehicles).
    pub names: &'a [String],
}

/// Draws a case into `STEM.png` and `STEM.svg`; returns the paths written.
pub fn case_figure(stem: &Path, figure: &CaseFigure<'_>) -> Result<Vec<PathBuf>> {
    render(stem, figure)
}

/// Pixel layout of the case figure.
mod layout {
    /// Whole figure.
    pub const SIZE: (u32, u32) = (1640, 800);
    /// Height of the title and legend band.
    pub const HEADER: u32 = 92;
    /// Width of one half (map and colour bar).
    pub const HALF: u32 = 820;
    /// Width of a map panel within its half (the rest is the colour bar).
    pub const MAP: u32 = 680;
}

impl Figure for CaseFigure<'_> {
    fn size(&self) -> (u32, u32) {
        layout::SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        root.fill(&WHITE)?;
        let (header, body) = root.split_vertically(layout::HEADER);
        header.draw(&Text::new(self.title.clone(), (24, 14), (FAMILY, 26).into_font().color(&BLACK)))?;
        self.legend(&header)?;
        let (left, right) = body.split_horizontally(layout::HALF);
        let (map_l, bar_l) = left.split_horizontally(layout::MAP);
        let (map_r, bar_r) = right.split_horizontally(layout::MAP);

        let p0_max = self.p0.iter().copied().fold(0.0, f64::max);
        let p0_range = (0.0, if p0_max > 0.0 { p0_max } else { 1.0 });
        let greys = ColorMap(&GREYS);
        let mut chart = self.map_chart(&map_l, "prior p0 and waypoints")?;
        heat(&mut chart, self.p0, self.grid, self.side, p0_range, greys)?;
        let every = self.ring_every.max(1);
        for (v, path) in self.initial.iter().enumerate() {
            let color = VEHICLE_INITIAL[v % VEHICLE_INITIAL.len()];
            let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
            chart.draw_series(DashedLineSeries::new(pts.iter().copied(), 6, 4, color.stroke_width(2)))?;
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 1, color.filled())))?;
            chart.draw_series(pts.iter().step_by(every).map(|&p| Circle::new(p, 4, color.stroke_width(1))))?;
        }
        for (v, path) in self.optimised.iter().enumerate() {
            let color = VEHICLE[v % VEHICLE.len()];
            let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
            chart.draw_series(LineSeries::new(pts.iter().copied(), color.mix(0.35).stroke_width(1)))?;
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, color.filled())))?;
            chart.draw_series(pts.iter().step_by(every).map(|&p| Circle::new(p, 6, BLACK.stroke_width(1))))?;
        }
        self.markers(&mut chart)?;
        self.fixed_sensors(&mut chart, BLACK)?;
        color_bar(&bar_l, p0_range, greys, "p0 (field units²)")?;

        let pf_max = self.forecast.iter().copied().fold(0.0, f64::max);
        let pf_range = (0.0, if pf_max > 0.0 { pf_max } else { 1.0 });
        let viridis = ColorMap(&VIRIDIS);
        let caption = format!("forecast variance pF of the plan ({})", self.forecast_note);
        let mut chart = self.map_chart(&map_r, &caption)?;
        heat(&mut chart, self.forecast, self.grid, self.side, pf_range, viridis)?;
        for path in self.optimised {
            let pts = path.iter().map(|p| (p[0], p[1]));
            chart.draw_series(LineSeries::new(pts, WHITE.mix(0.8).stroke_width(1)))?;
        }
        self.fixed_sensors(&mut chart, WHITE)?;
        color_bar(&bar_r, pf_range, viridis, "pF (field units²)")?;
        Ok(())
    }
}

/// The chart of a map panel: the domain with half a cell of margin, axes in length units.
pub(crate) type MapChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// The sizes of a map panel's text and label areas (pixels), and its ticks per axis.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MapStyle {
    /// Caption font size.
    pub caption: u32,
    /// Tick label font size.
    pub labels: u32,
    /// Axis description font size; `None` draws no axis descriptions.
    pub desc: Option<u32>,
    /// Ticks per axis.
    pub ticks: usize,
    /// Margin around the panel.
    pub margin: u32,
    /// Heights of the x and widths of the y label areas.
    pub areas: (u32, u32),
}

/// The maps of a paper case's figure.
pub(crate) const CASE_MAP: MapStyle =
    MapStyle { caption: 20, labels: 16, desc: Some(18), ticks: 6, margin: 12, areas: (56, 66) };

/// A map panel over `[0, side]^2` of a `grid` x `grid` field, with half a cell of margin so that
/// the cells at the edge are drawn whole, and its axes drawn in `style`.
pub(crate) fn map_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    side: f64,
    grid: usize,
    caption: &str,
    style: MapStyle,
) -> std::result::Result<MapChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let h = side / (grid.max(2) - 1) as f64 / 2.0;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FAMILY, style.caption))
        .margin(style.margin)
        .x_label_area_size(style.areas.0)
        .y_label_area_size(style.areas.1)
        .build_cartesian_2d(-h..side + h, -h..side + h)?;
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .x_labels(style.ticks)
        .y_labels(style.ticks)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FAMILY, style.labels));
    if let Some(desc) = style.desc {
        mesh.x_desc("x (length units)").y_desc("y (length units)").axis_desc_style((FAMILY, desc));
    }
    mesh.draw()?;
    Ok(chart)
}

impl CaseFigure<'_> {
    /// A map panel with its axes drawn.
    fn map_chart<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
        caption: &str,
    ) -> std::result::Result<MapChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
        map_chart(area, self.side, self.grid, caption, CASE_MAP)
    }

    /// The fixed sensors as triangles outlined in `outline`.
    fn fixed_sensors<DB: DrawingBackend>(&self, chart: &mut MapChart<'_, DB>, outline: RGBColor) -> Drawn<DB> {
        for f in self.fixed {
            let p = (f[0], f[1]);
            chart.draw_series(std::iter::once(TriangleMarker::new(p, 12, outline.filled())))?;
            chart.draw_series(std::iter::once(TriangleMarker::new(p, 8, FIXED.filled())))?;
        }
        Ok(())
    }

    /// Each distinct start and each vehicle's end.
    fn markers<DB: DrawingBackend>(&self, chart: &mut MapChart<'_, DB>) -> Drawn<DB> {
        for (v, path) in self.optimised.iter().enumerate() {
            if let Some(end) = path.last() {
                let c = VEHICLE[v % VEHICLE.len()];
                let p = (end[0], end[1]);
                chart.draw_series(std::iter::once(
                    EmptyElement::at(p) + Rectangle::new([(-7, -7), (7, 7)], c.filled()),
                ))?;
                chart.draw_series(std::iter::once(
                    EmptyElement::at(p) + Rectangle::new([(-7, -7), (7, 7)], BLACK.stroke_width(2)),
                ))?;
            }
        }
        let mut starts: Vec<[f64; 2]> = Vec::new();
        for start in self.optimised.iter().filter_map(|p| p.first()) {
            if starts.contains(start) {
                continue;
            }
            starts.push(*start);
            let p = (start[0], start[1]);
            chart.draw_series(std::iter::once(Circle::new(p, 9, WHITE.filled())))?;
            chart.draw_series(std::iter::once(Circle::new(p, 9, BLACK.stroke_width(2))))?;
        }
        Ok(())
    }

    /// The compact legend of named vehicles: one entry per vehicle, one for the initial paths
    /// and one for the fixed sensors; returns where the next entry goes.
    fn named_legend<DB: DrawingBackend>(&self, header: &DrawingArea<DB, Shift>, y: i32) -> DrawResult<i32, DB> {
        let font = (FAMILY, 18).into_font().color(&BLACK);
        let width = |text: &str| header.estimate_text_size(text, &font).map(|(w, _)| w as i32);
        let mut x = 30;
        for (v, name) in self.names.iter().enumerate() {
            let c = VEHICLE[v % VEHICLE.len()];
            header.draw(&PathElement::new(vec![(x, y), (x + 36, y)], c.stroke_width(1)))?;
            for dx in [4, 18, 32] {
                header.draw(&Circle::new((x + dx, y), 3, c.filled()))?;
            }
            header.draw(&Text::new(name.clone(), (x + 44, y - 10), font.clone()))?;
            x += 44 + width(name)? + 24;
        }
        let grey = RGBColor(150, 150, 150);
        header.draw(&PathElement::new(vec![(x, y), (x + 12, y)], grey.stroke_width(2)))?;
        header.draw(&PathElement::new(vec![(x + 18, y), (x + 30, y)], grey.stroke_width(2)))?;
        let text = "initial (dashed)";
        header.draw(&Text::new(text, (x + 40, y - 10), font.clone()))?;
        x += 40 + width(text)? + 28;
        if !self.fixed.is_empty() {
            header.draw(&TriangleMarker::new((x + 8, y), 12, BLACK.filled()))?;
            header.draw(&TriangleMarker::new((x + 8, y), 8, FIXED.filled()))?;
            let text = "fixed sensor";
            header.draw(&Text::new(text, (x + 24, y - 10), font.clone()))?;
            x += 24 + width(text)? + 28;
        }
        Ok(x)
    }

    /// The legend line under the title.
    fn legend<DB: DrawingBackend>(&self, header: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let y = 66;
        let font = (FAMILY, 18).into_font().color(&BLACK);
        let mut x = if self.names.is_empty() { 30 } else { self.named_legend(header, y)? };
        for v in 0..if self.names.is_empty() { self.optimised.len().min(2) } else { 0 } {
            let c = VEHICLE[v];
            header.draw(&PathElement::new(vec![(x, y), (x + 36, y)], c.stroke_width(1)))?;
            for dx in [4, 18, 32] {
                header.draw(&Circle::new((x + dx, y), 3, c.filled()))?;
            }
            header.draw(&Text::new(format!("vehicle {} optimised", v + 1), (x + 44, y - 10), font.clone()))?;
            x += 240;
            let c = VEHICLE_INITIAL[v];
            header.draw(&PathElement::new(vec![(x, y), (x + 12, y)], c.stroke_width(2)))?;
            header.draw(&PathElement::new(vec![(x + 18, y), (x + 30, y)], c.stroke_width(2)))?;
            header.draw(&Circle::new((x + 6, y), 2, c.stroke_width(1)))?;
            header.draw(&Circle::new((x + 24, y), 2, c.stroke_width(1)))?;
            header.draw(&Text::new(format!("vehicle {} initial (arc)", v + 1), (x + 40, y - 10), font.clone()))?;
            x += 250;
        }
        header.draw(&Circle::new((x + 8, y), 8, WHITE.filled()))?;
        header.draw(&Circle::new((x + 8, y), 8, BLACK.stroke_width(2)))?;
        header.draw(&Text::new("start", (x + 24, y - 10), font.clone()))?;
        x += 90;
        header.draw(&Rectangle::new([(x, y - 7), (x + 14, y + 7)], RGBColor(150, 150, 150).filled()))?;
        header.draw(&Rectangle::new([(x, y - 7), (x + 14, y + 7)], BLACK.stroke_width(2)))?;
        header.draw(&Text::new("end", (x + 22, y - 10), font.clone()))?;
        x += 80;
        header.draw(&Circle::new((x + 8, y), 6, BLACK.stroke_width(1)))?;
        header.draw(&Text::new(format!("every {} steps", self.ring_every.max(1)), (x + 22, y - 10), font))?;
        Ok(())
    }
}

/// Draws the per-cell `values` of a `grid x grid` grid over `[0, side]^2` as a heat map
/// coloured by `map` over `range`, one rectangle per run of equal colour in a row.
pub(crate) fn heat<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    values: &[f64],
    grid: usize,
    side: f64,
    range: (f64, f64),
    map: ColorMap,
) -> Drawn<DB> {
    let h = side / (grid.max(2) - 1) as f64;
    let level = |v: f64| {
        let t = (v - range.0) / (range.1 - range.0);
        ((t.clamp(0.0, 1.0) * (LEVELS - 1) as f64).round()) as usize
    };
    let mut rects = Vec::new();
    for (iy, row) in values.chunks(grid).enumerate() {
        let y = iy as f64 * h;
        let mut ix = 0;
        while ix < row.len() {
            let l = level(row[ix]);
            let mut end = ix + 1;
            while end < row.len() && level(row[end]) == l {
                end += 1;
            }
            let x0 = ix as f64 * h - h / 2.0;
            let x1 = (end - 1) as f64 * h + h / 2.0;
            let color = map.at(l as f64 / (LEVELS - 1) as f64);
            rects.push(Rectangle::new([(x0, y - h / 2.0), (x1, y + h / 2.0)], color.filled()));
            ix = end;
        }
    }
    chart.draw_series(rects)?;
    Ok(())
}

/// A vertical colour bar for `range` under `map`, with ticks and `label`.
pub(crate) fn color_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    range: (f64, f64),
    map: ColorMap,
    label: &str,
) -> Drawn<DB> {
    let (lo, hi) = range;
    let mut chart = ChartBuilder::on(area)
        .margin_top(44)
        .margin_bottom(68)
        .margin_left(4)
        .margin_right(40)
        .set_label_area_size(LabelAreaPosition::Right, 76)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_formatter(&|v| tick(*v))
        .y_desc(label)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .draw()?;
    let n = 200;
    chart.draw_series((0..n).map(|i| {
        let (a, b) = (lo + (hi - lo) * i as f64 / n as f64, lo + (hi - lo) * (i + 1) as f64 / n as f64);
        Rectangle::new([(0.0, a), (1.0, b)], map.at((i as f64 + 0.5) / n as f64).filled())
    }))?;
    chart.draw_series(std::iter::once(Rectangle::new([(0.0, lo), (1.0, hi)], BLACK.stroke_width(1))))?;
    Ok(())
}

/// A tick label: few digits, no trailing noise.
pub(crate) fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        let digits = if a >= 10.0 { 1 } else { 2 };
        let t = format!("{v:.digits$}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// What [`convergence_figure`] draws.
#[derive(Debug, Clone)]
pub struct ConvergenceFigure<'a> {
    /// The title line.
    pub title: String,
    /// `J` at the start and after every iteration.
    pub history: &'a [f64],
    /// The mirror mismatch of every iterate (length units), drawn as a third panel if given.
    pub mirror: Option<&'a [f64]>,
    /// The mismatch up to which paths count as symmetric (a dashed line in the third panel).
    pub mirror_tolerance: f64,
}

/// Draws the convergence of a case into `STEM.png` and `STEM.svg`; returns the paths written.
pub fn convergence_figure(stem: &Path, figure: &ConvergenceFigure<'_>) -> Result<Vec<PathBuf>> {
    render(stem, figure)
}

/// Smallest value a log axis shows (zeros are drawn there).
const LOG_FLOOR: f64 = 1e-17;

impl Figure for ConvergenceFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (if self.mirror.is_some() { 1800 } else { 1240 }, 540)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        root.fill(&WHITE)?;
        let (header, body) = root.split_vertically(56);
        header.draw(&Text::new(self.title.clone(), (24, 14), (FAMILY, 24).into_font().color(&BLACK)))?;
        let panels = if self.mirror.is_some() { 3 } else { 2 };
        let areas = body.split_evenly((1, panels));
        let n = self.history.len().max(2) - 1;
        let iterations = 0.0..n as f64;

        let (lo, hi) = self.history.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let pad = if hi > lo { 0.04 * (hi - lo) } else { 1.0 };
        let mut chart = ChartBuilder::on(&areas[0])
            .caption("J per iteration", (FAMILY, 20))
            .margin(14)
            .x_label_area_size(52)
            .y_label_area_size(96)
            .build_cartesian_2d(iterations.clone(), lo - pad..hi + pad)?;
        chart
            .configure_mesh()
            .x_desc("iteration")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_desc("J (field units²)")
            .y_label_formatter(&|v| tick(*v))
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let pts = self.history.iter().enumerate().map(|(k, &v)| (k as f64, v));
        chart.draw_series(LineSeries::new(pts, VEHICLE[1].stroke_width(2)))?;

        let last = self.history.last().copied().unwrap_or(0.0);
        let gaps: Vec<(f64, f64)> =
            self.history.iter().enumerate().map(|(k, &v)| (k as f64, (v - last).max(LOG_FLOOR))).collect();
        let gap_hi = gaps.iter().map(|g| g.1).fold(LOG_FLOOR * 10.0, f64::max);
        let gap_lo = gaps.iter().map(|g| g.1).filter(|g| *g > LOG_FLOOR).fold(gap_hi, f64::min).max(gap_hi * 1e-16);
        let mut chart = ChartBuilder::on(&areas[1])
            .caption("J − J of the last iterate (log scale)", (FAMILY, 20))
            .margin(14)
            .x_label_area_size(52)
            .y_label_area_size(96)
            .build_cartesian_2d(iterations.clone(), (gap_lo / 2.0..gap_hi * 2.0).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("iteration")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_desc("J − J_last (field units²)")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        chart.draw_series(LineSeries::new(
            gaps.iter().copied().filter(|g| g.1 > LOG_FLOOR),
            VEHICLE[1].stroke_width(2),
        ))?;

        if let Some(mirror) = self.mirror {
            let pts: Vec<(f64, f64)> = mirror
                .iter()
                .enumerate()
                .filter(|(_, m)| m.is_finite())
                .map(|(k, &m)| (k as f64, m.max(LOG_FLOOR)))
                .collect();
            let m_hi = pts.iter().map(|p| p.1).fold(self.mirror_tolerance * 10.0, f64::max);
            let mut chart = ChartBuilder::on(&areas[2])
                .caption("mirror mismatch of the paths (log scale)", (FAMILY, 20))
                .margin(14)
                .x_label_area_size(52)
                .y_label_area_size(96)
                .build_cartesian_2d(iterations, (LOG_FLOOR..m_hi * 2.0).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("iteration")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_desc("largest |p1 − mirror(p2)| (length units)")
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style((FAMILY, 15))
                .axis_desc_style((FAMILY, 17))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            let tol = self.mirror_tolerance;
            chart.draw_series(DashedLineSeries::new(
                [(0.0, tol), (n as f64, tol)],
                8,
                6,
                RGBColor(120, 120, 120).stroke_width(2),
            ))?;
            chart.draw_series(LineSeries::new(pts, VEHICLE[0].stroke_width(2)))?;
            let note = format!("symmetric to rounding below {tol:.0e}; 0 drawn at {LOG_FLOOR:.0e}");
            chart.draw_series(std::iter::once(Text::new(
                note,
                (n as f64 * 0.3, tol / 8.0),
                (FAMILY, 15).into_font(),
            )))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_maps_hit_their_anchors() {
        let m = ColorMap(&VIRIDIS);
        assert_eq!(m.at(0.0), RGBColor(68, 1, 84));
        assert_eq!(m.at(1.0), RGBColor(253, 231, 37));
        assert_eq!(m.at(2.0), RGBColor(253, 231, 37));
        assert_eq!(m.at(f64::NAN), RGBColor(68, 1, 84));
        assert_eq!(ColorMap(&GREYS).at(0.5), RGBColor(203, 203, 203));
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(19.8), "19.8");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(4.0), "4");
        assert_eq!(tick(1234.0), "1234");
    }

    #[test]
    fn figures_are_written_as_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let g = 5;
        let p0: Vec<f64> = (0..g * g).map(|j| j as f64).collect();
        let path = vec![vec![[0.0, 0.0], [10.0, 20.0], [50.0, 50.0]], vec![[0.0, 0.0], [20.0, 10.0], [50.0, 40.0]]];
        let fig = CaseFigure {
            title: "test".into(),
            grid: g,
            side: 100.0,
            p0: &p0,
            forecast: &p0,
            initial: &path,
            optimised: &path,
            forecast_note: "note".into(),
            ring_every: 2,
            fixed: &[],
            names: &[],
        };
        let files = case_figure(&dir.path().join("case-beta0.1"), &fig).unwrap();
        assert_eq!(files, [dir.path().join("case-beta0.1.png"), dir.path().join("case-beta0.1.svg")]);
        for f in &files {
            assert!(std::fs::metadata(f).unwrap().len() > 1000, "{}", f.display());
        }
        let png = std::fs::read(&files[0]).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let names = ["drone".to_string(), "boat".to_string()];
        let named = CaseFigure { fixed: &[[95.0, 50.0]], names: &names, ..fig.clone() };
        assert_eq!(case_figure(&dir.path().join("named"), &named).unwrap().len(), 2);
        let conv = ConvergenceFigure {
            title: "c".into(),
            history: &[3.0, 2.0, 1.5, 1.5],
            mirror: Some(&[0.0, 1e-12, 1e-3, 0.1]),
            mirror_tolerance: 1e-6,
        };
        assert_eq!(convergence_figure(&dir.path().join("conv"), &conv).unwrap().len(), 2);
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 6, "no partial file is left: {names:?}");
    }
}

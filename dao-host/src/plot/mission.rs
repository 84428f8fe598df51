//! The mission's pictures, drawn with the shared pieces of [`crate::plot`]:
//!
//! - `metrics.png` / `.svg` ([`metrics_figure`]): weighted variance, weighted RMSE,
//!   consistency and effort against the step, one line per strategy (the mean over the seeds)
//!   with a shaded band from the smallest to the largest seed;
//! - `pareto.png` / `.svg` ([`pareto_figure`]): the Pareto fronts: final and mission-mean
//!   weighted variance against the physical effort `sum 1/2 |u|^2` (log scale), one curve per
//!   strategy through its knob settings (means over the seeds) with a band from the smallest to
//!   the largest seed;
//! - `paths.png` / `.svg` ([`paths_figure`]): for the first seed, one panel per strategy: the
//!   final error map `|fhat - f|` (one colour scale for all panels) with the executed paths;
//! - `run.gif` ([`gif`]): the first strategy's first seed unfolding: the truth, the filter's
//!   estimate (an ensemble's mean) and its standard deviation `sqrt(p)` (one colour scale each
//!   for the whole film) with the paths flown so far, about [`dao_engine::mission::GIF_FRAMES`]
//!   frames.
//!
//! The maps need a square grid with origin `(0, 0)` (as the paper's and the mission preset's);
//! for other grids only the metrics figure is drawn.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{
    ColorMap, Drawn, FAMILY, Figure, GREYS, MapChart, MapStyle, VEHICLE, VIRIDIS, color_bar, fonts, heat, render, tick,
};
use dao_engine::error::{Error, Result};
use dao_engine::mission::output::StrategySummary;
use dao_engine::mission::run::Record;
use dao_engine::mission::strategy::{Entry, Strategy};

/// Size of the GIF's frames (pixels).
const GIF_SIZE: (u32, u32) = (1200, 340);

/// Width of each colour bar of the GIF (pixels).
const GIF_BAR: u32 = 150;

/// Colours of the strategies (lines and bands), in the order of [`Strategy::ALL`].
const STRATEGY: [RGBColor; 8] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// The square map geometry of the scenario: points per side and side length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Square {
    /// Points per side.
    pub grid: usize,
    /// Side (length units); the domain is `[0, side]^2`.
    pub side: f64,
}

/// What [`metrics_figure`] draws.
struct Metrics<'a> {
    title: String,
    names: Vec<String>,
    records: &'a [Vec<Record>],
}

/// Draws the metrics of `records` (`records[strategy][seed]`, named `names`) into
/// `STEM.png` and `STEM.svg`.
pub fn metrics_figure(stem: &Path, title: &str, names: &[&str], records: &[Vec<Record>]) -> Result<Vec<PathBuf>> {
    let names = names.iter().map(|n| n.to_string()).collect();
    render(stem, &Metrics { title: title.to_string(), names, records })
}

/// The colour of `strategy` in every mission figure (the same in the metrics, the Pareto fronts
/// and the paths), lighter for its later knob settings: setting `rank` of `count` is mixed with
/// white by up to a half.
fn colour(strategy: Strategy, rank: usize, count: usize) -> RGBColor {
    let k = Strategy::ALL.iter().position(|s| *s == strategy).unwrap_or(0);
    let RGBColor(r, g, b) = STRATEGY[k % STRATEGY.len()];
    let white = if count > 1 { 0.5 * rank as f64 / (count - 1) as f64 } else { 0.0 };
    let mix = |c: u8| (f64::from(c) + (255.0 - f64::from(c)) * white).round() as u8;
    RGBColor(mix(r), mix(g), mix(b))
}

/// Each entry's colour ([`colour`]), from its strategy and its rank among that strategy's
/// entries.
fn entry_colours(entries: &[Entry]) -> Vec<RGBColor> {
    entries
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let same = |o: &&Entry| o.strategy == e.strategy;
            let rank = entries[..k].iter().filter(same).count();
            colour(e.strategy, rank, entries.iter().filter(same).count())
        })
        .collect()
}

/// Width of a legend item for `name` (pixels: swatch, gap, text, space after).
fn legend_width(name: &str) -> i32 {
    44 + 11 * name.chars().count() as i32 + 30
}

/// Legend rows that fit in `width` pixels: the items of each row, in order.
fn legend_rows(names: &[&str], width: i32) -> Vec<Vec<usize>> {
    let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
    let mut x = 30;
    for (k, name) in names.iter().enumerate() {
        let w = legend_width(name);
        if x + w > width - 20 && rows.last().is_some_and(|r| !r.is_empty()) {
            rows.push(Vec::new());
            x = 30;
        }
        if let Some(r) = rows.last_mut() {
            r.push(k);
        }
        x += w;
    }
    rows
}

/// Fills `root` white, writes `title`, a legend (a band and a line in each name's colour, in
/// as many rows as the names need) and `note` in a header, and returns the area below it.
fn headed<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend: (&[&str], &[RGBColor]),
    note: &str,
) -> std::result::Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (names, colours) = legend;
    root.fill(&WHITE)?;
    let width = root.dim_in_pixel().0 as i32;
    let rows = legend_rows(names, width);
    let height = 44 + 26 * rows.len() as i32 + 28;
    let (header, body) = root.split_vertically(height);
    header.draw(&Text::new(title.to_string(), (24, 12), (FAMILY, 24).into_font().color(&BLACK)))?;
    let font = (FAMILY, 18).into_font().color(&BLACK);
    for (r, row) in rows.iter().enumerate() {
        let y = 44 + 26 * r as i32;
        let mut x = 30;
        for &k in row {
            let c = colours.get(k).copied().unwrap_or(BLACK);
            header.draw(&Rectangle::new([(x, y + 3), (x + 36, y + 17)], c.mix(0.2).filled()))?;
            header.draw(&PathElement::new(vec![(x, y + 10), (x + 36, y + 10)], c.stroke_width(3)))?;
            header.draw(&Text::new(names[k].to_string(), (x + 44, y), font.clone()))?;
            x += legend_width(names[k]);
        }
    }
    header.draw(&Text::new(note.to_string(), (30, 44 + 26 * rows.len() as i32), font))?;
    Ok(body)
}

/// What [`pareto_figure`] draws: per strategy, its entries sorted by effort.
struct Pareto<'a> {
    title: String,
    fronts: Vec<(&'static str, Vec<&'a StrategySummary>)>,
}

/// Draws the Pareto fronts of the entries `entries` (one curve per strategy) into `STEM.png`
/// and `STEM.svg`.
pub fn pareto_figure(stem: &Path, title: &str, entries: &[StrategySummary]) -> Result<Vec<PathBuf>> {
    let mut fronts: Vec<(&'static str, Vec<&StrategySummary>)> = Vec::new();
    for e in entries {
        match fronts.iter_mut().find(|f| f.0 == e.strategy) {
            Some(f) => f.1.push(e),
            None => fronts.push((e.strategy, vec![e])),
        }
    }
    for f in &mut fronts {
        f.1.sort_by(|a, b| a.last.physical_effort.mean.total_cmp(&b.last.physical_effort.mean));
    }
    render(stem, &Pareto { title: title.to_string(), fronts })
}

impl Figure for Pareto<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 620)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let names: Vec<&str> = self.fronts.iter().map(|f| f.0).collect();
        let colours: Vec<RGBColor> =
            names.iter().map(|n| colour(Strategy::named(n).unwrap_or(Strategy::Dao), 0, 1)).collect();
        let note = "points: one knob setting, mean over the seeds; bands: min to max";
        let body = headed(root, &self.title, (&names, &colours), note)?;
        let efforts: Vec<f64> = self
            .fronts
            .iter()
            .flat_map(|f| f.1.iter().map(|e| e.last.physical_effort.mean))
            .filter(|e| *e > 0.0)
            .collect();
        let lo = efforts.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = efforts.iter().copied().fold(0.0, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo { (lo / 1.5, hi * 1.5) } else { (0.1, 10.0) };
        type Pick = fn(&StrategySummary) -> dao_engine::mission::metrics::Spread;
        let what: [(&str, Pick); 2] = [
            ("final weighted variance Σ t p", |e| e.last.weighted_variance),
            ("mission-mean weighted variance", |e| e.last.mean_weighted_variance),
        ];
        for (area, (caption, pick)) in body.split_evenly((1, 2)).iter().zip(what) {
            let top = self.fronts.iter().flat_map(|f| f.1.iter().map(|e| pick(e).max)).fold(0.0, f64::max);
            let top = if top > 0.0 { top * 1.05 } else { 1.0 };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FAMILY, 20))
                .margin(14)
                .x_label_area_size(44)
                .y_label_area_size(70)
                .build_cartesian_2d((lo..hi).log_scale(), 0.0..top)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE.mix(0.0))
                .x_desc("physical effort Σ ½ |u|² (log scale)")
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .label_style((FAMILY, 15))
                .axis_desc_style((FAMILY, 16))
                .draw()?;
            for ((_, front), &c) in self.fronts.iter().zip(&colours) {
                let points: Vec<(f64, dao_engine::mission::metrics::Spread)> =
                    front.iter().map(|e| (e.last.physical_effort.mean, pick(e))).filter(|p| p.0 > 0.0).collect();
                if points.len() > 1 {
                    let mut poly: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1.max)).collect();
                    poly.extend(points.iter().rev().map(|p| (p.0, p.1.min)));
                    chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18).filled())))?;
                }
                for p in &points {
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(p.0, p.1.min), (p.0, p.1.max)],
                        c.stroke_width(1),
                    )))?;
                }
                chart.draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1.mean)), c.stroke_width(2)))?;
                chart.draw_series(points.iter().map(|p| Circle::new((p.0, p.1.mean), 4, c.filled())))?;
            }
        }
        Ok(())
    }
}

/// Mean, minimum and maximum over seeds of `f` at every step.
fn band(runs: &[Record], f: &dyn Fn(&dao_engine::mission::metrics::Row) -> f64) -> Vec<(f64, f64, f64, f64)> {
    let steps = runs.iter().map(|r| r.rows.len()).min().unwrap_or(0);
    (0..steps)
        .map(|s| {
            let v: Vec<f64> = runs.iter().map(|r| f(&r.rows[s])).collect();
            let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (s as f64, mean, lo, hi)
        })
        .collect()
}

impl Figure for Metrics<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 960)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let names: Vec<&str> = self.names.iter().map(String::as_str).collect();
        let entries: Vec<Entry> = self.records.iter().filter_map(|runs| runs.first().map(|r| r.entry)).collect();
        let colours = entry_colours(&entries);
        let note = "lines: mean over the seeds; bands: min to max; lighter: a later knob setting";
        let body = headed(root, &self.title, (&names, &colours), note)?;
        let panels = body.split_evenly((2, 2));
        type Pick = fn(&dao_engine::mission::metrics::Row) -> f64;
        let what: [(&str, Pick, Option<f64>); 4] = [
            ("weighted variance Σ t p", |r| r.weighted_variance, None),
            ("weighted RMSE against the truth", |r| r.weighted_rmse, None),
            ("consistency: mean (f̂ - f)² / p", |r| r.consistency, Some(1.0)),
            ("control effort so far Σ ½ uᵀQu", |r| r.effort, None),
        ];
        for (area, (caption, pick, reference)) in panels.iter().zip(what) {
            let bands: Vec<Vec<(f64, f64, f64, f64)>> = self.records.iter().map(|runs| band(runs, &pick)).collect();
            let steps = bands.iter().map(|b| b.len()).max().unwrap_or(1).max(2) as f64 - 1.0;
            let mut hi = bands.iter().flatten().map(|b| b.3).fold(0.0, f64::max);
            let lo = bands.iter().flatten().map(|b| b.2).fold(f64::INFINITY, f64::min).min(0.0);
            if let Some(r) = reference {
                hi = hi.max(r * 1.2);
            }
            let hi = if hi > lo { hi * 1.05 } else { lo + 1.0 };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FAMILY, 20))
                .margin(14)
                .x_label_area_size(44)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..steps, lo..hi)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE.mix(0.0))
                .x_desc("mission step")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| tick(*v))
                .label_style((FAMILY, 15))
                .axis_desc_style((FAMILY, 16))
                .draw()?;
            if let Some(r) = reference {
                chart.draw_series(DashedLineSeries::new(
                    [(0.0, r), (steps, r)],
                    6,
                    4,
                    BLACK.mix(0.5).stroke_width(1),
                ))?;
            }
            for (b, &c) in bands.iter().zip(&colours) {
                let mut poly: Vec<(f64, f64)> = b.iter().map(|p| (p.0, p.3)).collect();
                poly.extend(b.iter().rev().map(|p| (p.0, p.2)));
                chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18).filled())))?;
                chart.draw_series(LineSeries::new(b.iter().map(|p| (p.0, p.1)), c.stroke_width(2)))?;
            }
        }
        Ok(())
    }
}

/// What [`paths_figure`] draws.
struct Paths<'a> {
    title: String,
    square: Square,
    names: Vec<String>,
    runs: Vec<&'a Record>,
    lanes: Option<&'a [[[f64; 2]; 2]]>,
}

/// Draws, for each strategy's run in `runs` (named `names`), the final error map with the
/// executed paths, into `STEM.png` and `STEM.svg`. `lanes`, if given, are the lawnmower's
/// lanes, drawn thinly on its panel.
pub fn paths_figure(
    stem: &Path,
    title: &str,
    square: Square,
    names: &[&str],
    runs: &[&Record],
    lanes: Option<&[[[f64; 2]; 2]]>,
) -> Result<Vec<PathBuf>> {
    let names = names.iter().map(|n| n.to_string()).collect();
    render(stem, &Paths { title: title.to_string(), square, names, runs: runs.to_vec(), lanes })
}

/// A map panel over `[0, side]^2` with half a cell of margin, large (`labels`) or small.
fn map_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    square: Square,
    caption: &str,
    labels: bool,
) -> std::result::Result<MapChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let style = if labels {
        MapStyle { caption: 20, labels: 15, desc: None, ticks: 5, margin: 10, areas: (40, 50) }
    } else {
        MapStyle { caption: 16, labels: 12, desc: None, ticks: 5, margin: 10, areas: (24, 34) }
    };
    crate::plot::map_chart(area, square.side, square.grid, caption, style)
}

/// The paths (up to point `upto` of each), starts and current positions.
fn draw_paths<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    paths: &[Vec<[f64; 2]>],
    upto: usize,
    halo: RGBColor,
) -> Drawn<DB> {
    for (v, path) in paths.iter().enumerate() {
        let c = VEHICLE[v % VEHICLE.len()];
        let pts: Vec<(f64, f64)> = path.iter().take(upto.saturating_add(1)).map(|p| (p[0], p[1])).collect();
        chart.draw_series(LineSeries::new(pts.iter().copied(), halo.mix(0.7).stroke_width(4)))?;
        chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
        if let Some(first) = pts.first() {
            chart.draw_series(std::iter::once(Circle::new(*first, 6, WHITE.filled())))?;
            chart.draw_series(std::iter::once(Circle::new(*first, 6, BLACK.stroke_width(2))))?;
        }
        if let Some(last) = pts.last() {
            chart.draw_series(std::iter::once(
                EmptyElement::at(*last) + Rectangle::new([(-6, -6), (6, 6)], c.filled()),
            ))?;
            chart.draw_series(std::iter::once(
                EmptyElement::at(*last) + Rectangle::new([(-6, -6), (6, 6)], BLACK.stroke_width(2)),
            ))?;
        }
    }
    Ok(())
}

impl Figure for Paths<'_> {
    fn size(&self) -> (u32, u32) {
        (560 * self.runs.len().max(1) as u32 + 130, 660)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        root.fill(&WHITE)?;
        let (header, body) = root.split_vertically(60);
        header.draw(&Text::new(self.title.clone(), (24, 14), (FAMILY, 22).into_font().color(&BLACK)))?;
        let (maps, bar) = body.split_horizontally(560 * self.runs.len().max(1) as u32);
        // One scale for every panel: up to the largest 99th percentile of the errors.
        let mut hi: f64 = 0.0;
        for r in &self.runs {
            let mut e = r.final_error.clone();
            e.sort_by(f64::total_cmp);
            if let Some(v) = e.get(e.len().saturating_sub(1) * 99 / 100) {
                hi = hi.max(*v);
            }
        }
        let range = (0.0, if hi > 0.0 { hi } else { 1.0 });
        let greys = ColorMap(&GREYS);
        let panels = maps.split_evenly((1, self.runs.len().max(1)));
        for (k, (area, run)) in panels.iter().zip(&self.runs).enumerate() {
            let name = self.names.get(k).map_or("", String::as_str);
            let end = run.rows.last();
            let caption = format!(
                "{name}: Σ t p = {}, RMSE {}, effort {}",
                tick(end.map_or(0.0, |r| r.weighted_variance)),
                tick(end.map_or(0.0, |r| r.weighted_rmse)),
                tick(end.map_or(0.0, |r| r.effort))
            );
            let mut chart = map_chart(area, self.square, &caption, true)?;
            heat(&mut chart, &run.final_error, self.square.grid, self.square.side, range, greys)?;
            if name.starts_with("lawnmower")
                && let Some(lanes) = self.lanes
            {
                for l in lanes {
                    let pts = [(l[0][0], l[0][1]), (l[1][0], l[1][1])];
                    chart.draw_series(DashedLineSeries::new(pts, 4, 4, BLACK.mix(0.4).stroke_width(1)))?;
                }
            }
            draw_paths(&mut chart, &run.paths, usize::MAX, WHITE)?;
        }
        color_bar(&bar, range, greys, "final |f̂ - f| (field units)")?;
        Ok(())
    }
}

/// Writes the animated GIF of `run` to `path` (through a temporary file): about
/// `frames.len()` frames, `delay_ms` apart, each of three maps with the paths so far: the truth,
/// the filter's estimate (the ensemble's mean) and its standard deviation.
pub fn gif(path: &Path, title: &str, square: Square, run: &Record, delay_ms: u32) -> Result<PathBuf> {
    fonts()?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial"));
    let fail = |e: &dyn std::fmt::Display| Error::input(path.display(), e);
    // The standard deviation sqrt(p), so that the late, small variances still show; the truth
    // and the estimate on one symmetric range over every frame.
    let hi = run.frames.iter().flat_map(|f| f.variance.iter().copied()).fold(0.0, f64::max).sqrt();
    let sigma_range = (0.0, if hi > 0.0 { hi } else { 1.0 });
    let big = run.frames.iter().flat_map(|f| f.truth.iter().chain(&f.estimate)).fold(0.0, |a: f64, v| a.max(v.abs()));
    let field_range = if big > 0.0 { (-big, big) } else { (-1.0, 1.0) };
    let viridis = ColorMap(&VIRIDIS);
    {
        let backend = BitMapBackend::gif(&tmp, GIF_SIZE, delay_ms).map_err(|e| fail(&e))?;
        let root = backend.into_drawing_area();
        for frame in &run.frames {
            let sigma: Vec<f64> = frame.variance.iter().map(|p| p.max(0.0).sqrt()).collect();
            let draw = || -> Drawn<BitMapBackend<'_>> {
                root.fill(&WHITE)?;
                let (top, rest) = root.split_vertically(28);
                top.draw(&Text::new(
                    format!("{title}, step {}", frame.step),
                    (10, 6),
                    ("sans-serif", 15).into_font().color(&BLACK),
                ))?;
                let panel = (GIF_SIZE.0 - 2 * GIF_BAR) / 3;
                let (a, rest) = rest.split_horizontally(panel);
                let (b, rest) = rest.split_horizontally(panel);
                let (c, rest) = rest.split_horizontally(panel);
                let (field_bar, sigma_bar) = rest.split_horizontally(GIF_BAR);
                let maps = [
                    (&a, "truth f", &frame.truth[..], field_range),
                    (&b, "estimate f̂", &frame.estimate[..], field_range),
                    (&c, "standard deviation √p", &sigma[..], sigma_range),
                ];
                for (area, caption, values, range) in maps {
                    let mut chart = map_chart(area, square, caption, false)?;
                    heat(&mut chart, values, square.grid, square.side, range, viridis)?;
                    draw_paths(&mut chart, &run.paths, frame.step, BLACK)?;
                }
                color_bar(&field_bar, field_range, viridis, "f, f̂")?;
                color_bar(&sigma_bar, sigma_range, viridis, "√p")?;
                root.present()
            };
            draw().map_err(|e| fail(&e))?;
        }
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::input(path.display(), format_args!("cannot write: {e}")))?;
    Ok(path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_strategy_keeps_its_colour_and_its_knobs_grow_lighter() {
        let entry = |strategy, knob| Entry { strategy, knob, labelled: true };
        let entries = [entry(Strategy::Dao, 1.0), entry(Strategy::Dao, 0.1), entry(Strategy::Lawnmower, 1.0)];
        let c = entry_colours(&entries);
        assert_eq!(c[0], STRATEGY[0]);
        assert_eq!(c[2], STRATEGY[3], "the lawnmower is fourth in Strategy::ALL in every figure");
        // The last of two settings: halfway to white, (214, 39, 40) -> (234.5, 147, 147.5) rounded.
        assert_eq!(c[1], RGBColor(235, 147, 148));
    }

    #[test]
    fn the_legend_wraps_before_the_right_edge() {
        let names = ["dao-x1"; 30];
        let rows = legend_rows(&names, 1400);
        assert!(rows.len() > 1);
        assert_eq!(rows.iter().map(Vec::len).sum::<usize>(), 30);
        for row in &rows {
            let width: i32 = 30 + row.iter().map(|&k| legend_width(names[k])).sum::<i32>();
            assert!(width <= 1400 - 20, "{width}");
        }
        assert_eq!(legend_rows(&["dao", "lawnmower"], 1400).len(), 1);
    }
}

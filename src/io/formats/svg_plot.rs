//! Dependency-free SVG line plots and heat maps: a figure of one or more panels, each with axes, ticks at
//! "nice" numbers (1, 2, 5 × 10ᵏ steps), a grid, named series drawn as lines and/or
//! markers, a legend, a title and axis labels (which carry the units, e.g. "τ (N·m)").
//!
//! Data are checked once, in [`Figure::layout`]: a panel needs a series, a series a point,
//! and every coordinate must be finite; explicit ranges and tick steps must make sense.
//! [`Figure::write`] goes through [`AtomicFile`], so a failed plot leaves no file.
//!
//! Geometry: each panel occupies a [`PANEL_WIDTH`] × [`PANEL_HEIGHT`] pixel cell (panels
//! fill `columns` cells per row, below the figure title); inside it the plot area is inset
//! by fixed margins, with the legend to its right. Pixel y grows downwards, so data y maps
//! to `top + height · (y_max − y) / (y_max − y_min)`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::atomic::{AtomicFile, Staged, TempDir};

mod heat_map;
use heat_map::draw_heat_map;
pub use heat_map::{HeatMap, Palette};

/// Width of one panel cell, px.
pub const PANEL_WIDTH: f64 = 840.0;
/// Height of one panel cell, px.
pub const PANEL_HEIGHT: f64 = 380.0;
/// Height of the figure title band, px.
pub const TITLE_HEIGHT: f64 = 40.0;
/// Plot area inset from the panel cell: left (tick labels, y label), top (panel title),
/// right (legend), bottom (tick labels, x label), px.
const MARGIN: (f64, f64, f64, f64) = (80.0, 36.0, 280.0, 54.0);
/// Ticks aimed at on an automatic axis.
const TARGET_TICKS: usize = 6;
/// More ticks than this on one axis means a step too small for its range.
const MAX_TICKS: usize = 200;
/// Series colours (colour-blind-friendly qualitative palette), reused cyclically.
const COLOURS: [&str; 8] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442",
];
/// Marker radius, px.
const MARKER_RADIUS: f64 = 3.0;

/// Why a figure cannot be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The figure has no panel.
    #[error("figure \"{figure}\" has no panel")]
    NoPanels {
        /// Figure title.
        figure: String,
    },
    /// A panel has no series.
    #[error("panel \"{panel}\" has no series")]
    NoSeries {
        /// Panel title.
        panel: String,
    },
    /// A series has no point.
    #[error("series \"{series}\" of panel \"{panel}\" is empty")]
    EmptySeries {
        /// Panel title.
        panel: String,
        /// Series name.
        series: String,
    },
    /// A coordinate is NaN or infinite.
    #[error("series \"{series}\" of panel \"{panel}\": point {index} ({x}, {y}) is not finite")]
    NonFinite {
        /// Panel title.
        panel: String,
        /// Series name.
        series: String,
        /// Index of the point in the series.
        index: usize,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
    },
    /// An explicit axis range is not finite or not increasing.
    #[error("panel \"{panel}\": {axis} range [{lo}, {hi}] must be finite and increasing")]
    BadRange {
        /// Panel title.
        panel: String,
        /// "x" or "y".
        axis: &'static str,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// An explicit tick step is not positive, or gives more than `MAX_TICKS` ticks.
    #[error("panel \"{panel}\": {axis} tick step {step} does not fit the range [{lo}, {hi}]")]
    BadStep {
        /// Panel title.
        panel: String,
        /// "x" or "y".
        axis: &'static str,
        /// The step.
        step: f64,
        /// Lower end of the range.
        lo: f64,
        /// Upper end of the range.
        hi: f64,
    },
    /// A heat map's cells, values, mask or palette are inconsistent.
    #[error("heat map \"{panel}\": {reason}")]
    BadHeatMap {
        /// Panel title.
        panel: String,
        /// What is wrong.
        reason: String,
    },
    /// The file could not be written.
    #[error("writing {}: {source}", path.display())]
    Io {
        /// The requested output.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// Disk estimate for one SVG figure (bytes): the plots thin their series, so a figure
/// stays well under this.
pub const SVG_ESTIMATE_BYTES: u64 = 8 << 20;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A polyline through the points in order.
    Line,
    /// A circle at each point.
    Markers,
    /// Both.
    LineMarkers,
}

/// One named data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) in data units, drawn in this order.
    pub points: Vec<(f64, f64)>,
    /// Line, markers or both.
    pub style: Style,
}

impl Series {
    /// A series drawn with `style`.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Series {
        Series {
            name: name.into(),
            points,
            style,
        }
    }
}

/// One axis: its label (with units) and, optionally, a fixed range and tick step.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Label, units included.
    pub label: String,
    /// Fixed [lo, hi] (otherwise the data's extent widened to nice ticks).
    pub range: Option<(f64, f64)>,
    /// Fixed tick step (otherwise a nice step giving about six ticks).
    pub tick_step: Option<f64>,
}

impl Axis {
    /// An automatic axis.
    pub fn new(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            range: None,
            tick_step: None,
        }
    }

    /// This axis with a fixed range and tick step.
    pub fn fixed(mut self, lo: f64, hi: f64, step: f64) -> Axis {
        self.range = Some((lo, hi));
        self.tick_step = Some(step);
        self
    }
}

/// One panel: title, axes and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the plot area.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The series, drawn in order (later ones on top).
    pub series: Vec<Series>,
}

/// A figure: a title and panels laid out `columns` per row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title at the top.
    pub title: String,
    /// The line panels, row by row.
    pub panels: Vec<Panel>,
    /// Heat-map panels, placed after the line panels.
    pub heat_maps: Vec<HeatMap>,
    /// Panels per row (at least 1).
    pub columns: usize,
}

/// Where a panel's plot area is and what it shows: the data-to-pixel map.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Left edge of the plot area, px.
    pub left: f64,
    /// Top edge, px.
    pub top: f64,
    /// Width, px.
    pub width: f64,
    /// Height, px.
    pub height: f64,
    /// Data x at the left and right edges.
    pub x_range: (f64, f64),
    /// Data y at the bottom and top edges.
    pub y_range: (f64, f64),
    /// Tick positions, data x.
    pub x_ticks: Vec<f64>,
    /// Tick positions, data y.
    pub y_ticks: Vec<f64>,
    /// Decimals of the tick labels (x, y).
    decimals: (usize, usize),
}

impl Frame {
    /// Pixel position of the data point (x, y).
    pub fn px(&self, x: f64, y: f64) -> (f64, f64) {
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        (
            self.left + self.width * (x - x0) / (x1 - x0),
            self.top + self.height * (y1 - y) / (y1 - y0),
        )
    }
}

/// Nice axis for data in [lo, hi]: (axis lo, axis hi, step), the step 1, 2 or 5 × 10ᵏ
/// giving about `target` intervals and the ends multiples of it (Heckbert, "Nice numbers
/// for graph labels", Graphics Gems, 1990). A degenerate range is widened first.
pub fn nice_axis(lo: f64, hi: f64, target: usize) -> (f64, f64, f64) {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad, hi + pad)
    };
    let step = nice_number((hi - lo) / target.max(1) as f64);
    // A relative slack keeps a data end that is a multiple of the step (up to rounding)
    // from gaining a whole extra interval.
    let slack = 1e-9;
    let a = (lo / step + slack).floor() * step;
    let b = (hi / step - slack).ceil() * step;
    (a, b, step)
}

/// The 1, 2, 5 × 10ᵏ number nearest above `x` (> 0) in the rounding sense of Heckbert.
fn nice_number(x: f64) -> f64 {
    let k = x.log10().floor();
    let base = 10f64.powf(k);
    let f = x / base;
    let nice = if f < 1.5 {
        1.0
    } else if f < 3.0 {
        2.0
    } else if f < 7.0 {
        5.0
    } else {
        10.0
    };
    nice * base
}

/// Ticks of the range [lo, hi] at multiples of `step` (with rounding slack at the ends).
fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let eps = 1e-9 * step;
    let first = ((lo - eps) / step).ceil();
    let last = ((hi + eps) / step).floor();
    let n = (last - first).max(-1.0) as i64;
    (0..=n).map(|i| (first + i as f64) * step).collect()
}

/// Decimals that show every multiple of `step` exactly (the fewest d with step·10^d an
/// integer to 1e-6, at most 12).
fn decimals(step: f64) -> usize {
    (0..12)
        .find(|&d| {
            let v = step * 10f64.powi(d as i32);
            (v - v.round()).abs() < 1e-6 * v.max(1.0)
        })
        .unwrap_or(12)
}

fn label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // "-0.0" reads as a different number from "0.0".
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "\u{2212}")
    }
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// The checked (range, step) of one axis.
fn axis_range(
    panel: &str,
    axis: &Axis,
    name: &'static str,
    data: (f64, f64),
) -> Result<(f64, f64, f64), PlotError> {
    let (lo, hi, auto_step) = match axis.range {
        Some((lo, hi)) => {
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(PlotError::BadRange {
                    panel: panel.to_string(),
                    axis: name,
                    lo,
                    hi,
                });
            }
            (lo, hi, nice_axis(lo, hi, TARGET_TICKS).2)
        }
        None => nice_axis(data.0, data.1, TARGET_TICKS),
    };
    let step = axis.tick_step.unwrap_or(auto_step);
    if !(step.is_finite() && step > 0.0) || (hi - lo) / step > MAX_TICKS as f64 {
        return Err(PlotError::BadStep {
            panel: panel.to_string(),
            axis: name,
            step,
            lo,
            hi,
        });
    }
    Ok((lo, hi, step))
}

impl Figure {
    /// A figure of `panels`, `columns` per row.
    pub fn new(title: impl Into<String>, panels: Vec<Panel>, columns: usize) -> Figure {
        Figure {
            title: title.into(),
            panels,
            heat_maps: Vec::new(),
            columns,
        }
    }

    /// This figure with heat-map panels added after its line panels.
    pub fn with_heat_maps(mut self, heat_maps: Vec<HeatMap>) -> Figure {
        self.heat_maps.extend(heat_maps);
        self
    }

    fn cells(&self) -> usize {
        self.panels.len() + self.heat_maps.len()
    }

    fn columns(&self) -> usize {
        self.columns.clamp(1, self.cells().max(1))
    }

    /// Overall size (width, height), px.
    pub fn size_px(&self) -> (f64, f64) {
        let cols = self.columns();
        let rows = self.cells().div_ceil(cols);
        (
            cols as f64 * PANEL_WIDTH,
            TITLE_HEIGHT + rows as f64 * PANEL_HEIGHT,
        )
    }

    /// Check the data and place every panel: one [`Frame`] per line panel, in order, then
    /// one per heat map.
    pub fn layout(&self) -> Result<Vec<Frame>, PlotError> {
        if self.cells() == 0 {
            return Err(PlotError::NoPanels {
                figure: self.title.clone(),
            });
        }
        let cols = self.columns();
        let mut frames = Vec::with_capacity(self.cells());
        for (i, p) in self.panels.iter().enumerate() {
            let (xs, ys) = panel_extent(p)?;
            let x = axis_range(&p.title, &p.x, "x", xs)?;
            let y = axis_range(&p.title, &p.y, "y", ys)?;
            frames.push(cell_frame(i, cols, x, y));
        }
        for (n, h) in self.heat_maps.iter().enumerate() {
            let (xs, ys) = h.extent()?;
            // Tight to the cells unless the caller fixed the range.
            let tight = |a: &Axis, e: Extent| Axis {
                range: a.range.or(Some(e)),
                ..a.clone()
            };
            let x = axis_range(&h.title, &tight(&h.x, xs), "x", xs)?;
            let y = axis_range(&h.title, &tight(&h.y, ys), "y", ys)?;
            frames.push(cell_frame(self.panels.len() + n, cols, x, y));
        }
        Ok(frames)
    }

    /// The SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let frames = self.layout()?;
        let (w, h) = self.size_px();
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = writeln!(
            s,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" \
             width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">"
        );
        let _ = writeln!(
            s,
            "<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n\
             <text class=\"figure-title\" x=\"{}\" y=\"26\" text-anchor=\"middle\" font-size=\"16\">{}</text>",
            w / 2.0,
            escape(&self.title)
        );
        for (i, (p, f)) in self.panels.iter().zip(&frames).enumerate() {
            draw_panel(&mut s, i, p, f);
        }
        let first = self.panels.len();
        for (n, (h, f)) in self.heat_maps.iter().zip(&frames[first..]).enumerate() {
            draw_heat_map(&mut s, first + n, h, f);
        }
        s.push_str("</svg>\n");
        Ok(s)
    }

    /// Write the SVG to `path` atomically (nothing appears under `path` on an error).
    pub fn write(&self, path: &Path) -> Result<(), PlotError> {
        self.svg_file(path)?.commit().map_err(plot_io(path))
    }

    /// The SVG written under a temporary of `path`, complete and ready for
    /// [`commit_all`](super::atomic::commit_all) with the other outputs of a run.
    pub fn stage(&self, path: &Path) -> Result<Staged, PlotError> {
        self.svg_file(path)?.stage().map_err(plot_io(path))
    }

    /// The SVG rendered and written to a temporary of `path`.
    fn svg_file(&self, path: &Path) -> Result<AtomicFile, PlotError> {
        let svg = self.to_svg()?;
        let mut f = AtomicFile::create(path).map_err(plot_io(path))?;
        f.write_all(svg.as_bytes()).map_err(plot_io(path))?;
        Ok(f)
    }
}

/// Stages `figures` as `dir/<name>.svg` files for [`commit_all`](super::atomic::commit_all)
/// and returns them with their paths. A missing `dir` is staged as a temporary directory
/// renamed into place at the commit, so a failed run leaves neither the figures nor the
/// directory. Every figure is rendered before anything is written.
pub fn stage_figure_dir(
    dir: &Path,
    figures: &[(&str, Figure)],
) -> Result<(Vec<Staged>, Vec<PathBuf>), PlotError> {
    let svgs = figures
        .iter()
        .map(|(name, fig)| Ok((*name, fig.to_svg()?)))
        .collect::<Result<Vec<_>, PlotError>>()?;
    let paths = svgs.iter().map(|(n, _)| dir.join(n)).collect();
    let mut staged = Vec::new();
    if dir.is_dir() {
        for (name, svg) in svgs {
            let path = dir.join(name);
            let mut f = AtomicFile::create(&path).map_err(plot_io(&path))?;
            f.write_all(svg.as_bytes()).map_err(plot_io(&path))?;
            staged.push(f.stage().map_err(plot_io(&path))?);
        }
    } else {
        let d = TempDir::create(dir).map_err(plot_io(dir))?;
        for (name, svg) in svgs {
            d.write_file(name, svg.as_bytes()).map_err(plot_io(dir))?;
        }
        staged.push(d.stage().map_err(plot_io(dir))?);
    }
    Ok((staged, paths))
}

/// [`PlotError::Io`] of the output `path`.
fn plot_io(path: &Path) -> impl Fn(std::io::Error) -> PlotError + '_ {
    |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A closed interval (lo, hi) of data values.
type Extent = (f64, f64);

/// The data extent of a panel's series (x, y), checking them.
fn panel_extent(p: &Panel) -> Result<(Extent, Extent), PlotError> {
    if p.series.is_empty() {
        return Err(PlotError::NoSeries {
            panel: p.title.clone(),
        });
    }
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = xs;
    for s in &p.series {
        if s.points.is_empty() {
            return Err(PlotError::EmptySeries {
                panel: p.title.clone(),
                series: s.name.clone(),
            });
        }
        for (index, &(x, y)) in s.points.iter().enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                return Err(PlotError::NonFinite {
                    panel: p.title.clone(),
                    series: s.name.clone(),
                    index,
                    x,
                    y,
                });
            }
            xs = (xs.0.min(x), xs.1.max(x));
            ys = (ys.0.min(y), ys.1.max(y));
        }
    }
    Ok((xs, ys))
}

fn cell_frame(i: usize, cols: usize, x: (f64, f64, f64), y: (f64, f64, f64)) -> Frame {
    let (ml, mt, mr, mb) = MARGIN;
    let (col, row) = (i % cols, i / cols);
    Frame {
        left: col as f64 * PANEL_WIDTH + ml,
        top: TITLE_HEIGHT + row as f64 * PANEL_HEIGHT + mt,
        width: PANEL_WIDTH - ml - mr,
        height: PANEL_HEIGHT - mt - mb,
        x_range: (x.0, x.1),
        y_range: (y.0, y.1),
        x_ticks: ticks(x.0, x.1, x.2),
        y_ticks: ticks(y.0, y.1, y.2),
        decimals: (decimals(x.2), decimals(y.2)),
    }
}

/// Opens the panel group: clip path of the plot area and the panel title.
fn open_panel(s: &mut String, index: usize, title: &str, f: &Frame) {
    let (l, t, w, h) = (f.left, f.top, f.width, f.height);
    let _ = writeln!(s, "<g class=\"panel\" id=\"panel-{index}\">");
    let _ = writeln!(
        s,
        "<clipPath id=\"clip-{index}\"><rect x=\"{l}\" y=\"{t}\" width=\"{w}\" height=\"{h}\"/></clipPath>\n\
         <text class=\"panel-title\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
        l + w / 2.0,
        t - 12.0,
        escape(title)
    );
}

/// The frame, ticks with labels and the axis labels.
fn draw_axes(s: &mut String, f: &Frame, x_label: &str, y_label: &str) {
    let (l, t, w, h) = (f.left, f.top, f.width, f.height);
    let b = t + h;
    let _ = writeln!(
        s,
        "<rect class=\"frame\" x=\"{l}\" y=\"{t}\" width=\"{w}\" height=\"{h}\" fill=\"none\" stroke=\"black\"/>"
    );
    let _ = writeln!(s, "<g class=\"ticks\">");
    for &x in &f.x_ticks {
        let (px, _) = f.px(x, 0.0);
        let _ = writeln!(
            s,
            "<line x1=\"{px:.2}\" y1=\"{b}\" x2=\"{px:.2}\" y2=\"{}\" stroke=\"black\"/>\
             <text x=\"{px:.2}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            b + 5.0,
            b + 18.0,
            label(x, f.decimals.0)
        );
    }
    for &y in &f.y_ticks {
        let (_, py) = f.px(0.0, y);
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{py:.2}\" x2=\"{l}\" y2=\"{py:.2}\" stroke=\"black\"/>\
             <text x=\"{}\" y=\"{:.2}\" text-anchor=\"end\">{}</text>",
            l - 5.0,
            l - 8.0,
            py + 4.0,
            label(y, f.decimals.1)
        );
    }
    s.push_str("</g>\n");
    let _ = writeln!(
        s,
        "<text class=\"x-label\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n\
         <text class=\"y-label\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 {} {})\">{}</text>",
        l + w / 2.0,
        b + 40.0,
        escape(x_label),
        l - 62.0,
        t + h / 2.0,
        l - 62.0,
        t + h / 2.0,
        escape(y_label)
    );
}

fn draw_panel(s: &mut String, index: usize, p: &Panel, f: &Frame) {
    let (l, t, w, h) = (f.left, f.top, f.width, f.height);
    let (r, b) = (l + w, t + h);
    open_panel(s, index, &p.title, f);
    let _ = writeln!(
        s,
        "<g class=\"grid\" stroke=\"#dddddd\" stroke-width=\"1\">"
    );
    for &x in &f.x_ticks {
        let (px, _) = f.px(x, 0.0);
        let _ = writeln!(
            s,
            "<line x1=\"{px:.2}\" y1=\"{t}\" x2=\"{px:.2}\" y2=\"{b}\"/>"
        );
    }
    for &y in &f.y_ticks {
        let (_, py) = f.px(0.0, y);
        let _ = writeln!(
            s,
            "<line x1=\"{l}\" y1=\"{py:.2}\" x2=\"{r}\" y2=\"{py:.2}\"/>"
        );
    }
    s.push_str("</g>\n");
    if f.y_range.0 < 0.0 && f.y_range.1 > 0.0 {
        // The zero line: torques change sign there, equilibria sit on it.
        let (_, py) = f.px(0.0, 0.0);
        let _ = writeln!(
            s,
            "<line class=\"zero\" x1=\"{l}\" y1=\"{py:.2}\" x2=\"{r}\" y2=\"{py:.2}\" stroke=\"#888888\" stroke-width=\"1\"/>"
        );
    }
    draw_axes(s, f, &p.x.label, &p.y.label);
    for (k, series) in p.series.iter().enumerate() {
        draw_series(s, index, k, series, f);
    }
    draw_legend(s, p, f);
    s.push_str("</g>\n");
}

fn draw_series(s: &mut String, panel: usize, k: usize, series: &Series, f: &Frame) {
    let colour = COLOURS[k % COLOURS.len()];
    let _ = writeln!(
        s,
        "<g class=\"series\" data-name=\"{}\" clip-path=\"url(#clip-{panel})\">",
        escape(&series.name)
    );
    if matches!(series.style, Style::Line | Style::LineMarkers) {
        s.push_str("<polyline fill=\"none\" stroke-width=\"1.5\" stroke=\"");
        s.push_str(colour);
        s.push_str("\" points=\"");
        for (i, &(x, y)) in series.points.iter().enumerate() {
            let (px, py) = f.px(x, y);
            let sep = if i == 0 { "" } else { " " };
            let _ = write!(s, "{sep}{px:.2},{py:.2}");
        }
        s.push_str("\"/>\n");
    }
    if matches!(series.style, Style::Markers | Style::LineMarkers) {
        for &(x, y) in &series.points {
            let (px, py) = f.px(x, y);
            let _ = writeln!(
                s,
                "<circle cx=\"{px:.2}\" cy=\"{py:.2}\" r=\"{MARKER_RADIUS}\" fill=\"{colour}\"/>"
            );
        }
    }
    s.push_str("</g>\n");
}

fn draw_legend(s: &mut String, p: &Panel, f: &Frame) {
    let x = f.left + f.width + 14.0;
    let _ = writeln!(s, "<g class=\"legend\">");
    for (k, series) in p.series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let y = f.top + 8.0 + 18.0 * k as f64;
        if matches!(series.style, Style::Line | Style::LineMarkers) {
            let _ = writeln!(
                s,
                "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{colour}\" stroke-width=\"1.5\"/>",
                x + 22.0
            );
        }
        if matches!(series.style, Style::Markers | Style::LineMarkers) {
            let _ = writeln!(
                s,
                "<circle cx=\"{}\" cy=\"{y}\" r=\"{MARKER_RADIUS}\" fill=\"{colour}\"/>",
                x + 11.0
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" font-size=\"11\">{}</text>",
            x + 28.0,
            y + 4.0,
            escape(&series.name)
        );
    }
    s.push_str("</g>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_axes_are_multiples_of_1_2_5_steps_covering_the_data() {
        assert_eq!(nice_axis(0.0, 10.0, 5), (0.0, 10.0, 2.0));
        assert_eq!(nice_axis(0.0, 1.0, 5), (0.0, 1.0, 0.2));
        let (lo, hi, step) = nice_axis(-0.387, 0.256, 6);
        assert_eq!(step, 0.1);
        assert!(
            (lo + 0.4).abs() < 1e-12 && (hi - 0.3).abs() < 1e-12,
            "{lo} {hi}"
        );
        let (lo, hi, step) = nice_axis(3.0, 3.0, 6);
        assert!(lo < 3.0 && hi > 3.0 && step > 0.0);
        assert_eq!(ticks(0.0, 360.0, 45.0).len(), 9);
    }

    #[test]
    fn tick_labels_have_the_step_s_decimals_and_no_negative_zero() {
        assert_eq!(label(-0.0, 1), "0.0");
        assert_eq!(label(-1e-17, 2), "0.00");
        assert_eq!(label(-0.25, 2), "\u{2212}0.25");
        assert_eq!(decimals(0.05), 2);
        assert_eq!(decimals(45.0), 0);
        assert_eq!(decimals(0.2), 1);
        assert_eq!(decimals(0.25), 2);
    }
}

//! Heat-map panels: a value per cell of a rectilinear grid drawn as coloured rectangles,
//! with a colour bar (or a category legend) and an optional outline along the cell edges
//! where a mask changes (e.g. the boundary of a feasible region).
//!
//! Cell edges lie halfway between the given centres; the outer edges half a spacing
//! outside the first and last centres. Runs of equal colour along a row are merged into one
//! rectangle, so a smooth map costs far fewer elements than cells. A non-finite value means
//! "no data" and is drawn grey.

use std::fmt::Write as _;

use super::{Axis, Extent, Frame, PlotError, escape, label, nice_axis, ticks};

/// Colour of a "no data" cell.
const NO_DATA: &str = "#bdbdbd";
/// Colour levels of a continuous scale (cells are quantized to them); odd, so that the
/// middle of a diverging scale is a level (white).
const LEVELS: usize = 65;
/// Width of the colour bar, px.
const BAR_WIDTH: f64 = 16.0;
/// Blue – white – red (ColorBrewer RdBu, reversed so that high is red).
const DIVERGING: [[u8; 3]; 5] = [
    [0x21, 0x66, 0xac],
    [0x92, 0xc5, 0xde],
    [0xf7, 0xf7, 0xf7],
    [0xf4, 0xa5, 0x82],
    [0xb2, 0x18, 0x2b],
];
/// Viridis at five stops.
const SEQUENTIAL: [[u8; 3]; 5] = [
    [0x44, 0x01, 0x54],
    [0x3b, 0x52, 0x8b],
    [0x21, 0x91, 0x8c],
    [0x5e, 0xc9, 0x62],
    [0xfd, 0xe7, 0x25],
];

/// How values map to colours.
#[derive(Debug, Clone, PartialEq)]
pub enum Palette {
    /// Blue below `mid`, white at `mid`, red above; `lo` and `hi` are the saturated ends
    /// (values beyond them are clamped). Needs `lo < mid < hi`.
    Diverging {
        /// Value drawn darkest blue.
        lo: f64,
        /// Value drawn white.
        mid: f64,
        /// Value drawn darkest red.
        hi: f64,
    },
    /// Viridis from `lo` to `hi` (clamped). Needs `lo < hi`.
    Sequential {
        /// Value drawn darkest.
        lo: f64,
        /// Value drawn brightest.
        hi: f64,
    },
    /// Value k (an integer 0 ≤ k < names.len()) drawn in the k-th series colour, with a
    /// legend of the names; other values are "no data".
    Categories(Vec<String>),
}

/// A heat-map panel.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Title above the plot area.
    pub title: String,
    /// Horizontal axis (label with units; the range defaults to the cells').
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Cell centres along x, strictly increasing, at least 2 (data units).
    pub x_centres: Vec<f64>,
    /// Cell centres along y, strictly increasing, at least 2.
    pub y_centres: Vec<f64>,
    /// `values[j * nx + i]` at `(x_centres[i], y_centres[j])`.
    pub values: Vec<f64>,
    /// Value → colour.
    pub palette: Palette,
    /// Label of the colour bar (with units).
    pub value_label: String,
    /// Optional mask in the layout of `values`; a line is drawn between cells where it
    /// differs.
    pub outline: Option<Vec<bool>>,
}

fn bad(h: &HeatMap, reason: impl Into<String>) -> PlotError {
    PlotError::BadHeatMap {
        panel: h.title.clone(),
        reason: reason.into(),
    }
}

/// Cell edges from centres (checked: ≥ 2, finite, strictly increasing).
fn edges(c: &[f64]) -> Option<Vec<f64>> {
    let n = c.len();
    if n < 2 || c.iter().any(|v| !v.is_finite()) || c.windows(2).any(|w| w[1] <= w[0]) {
        return None;
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    Some(e)
}

fn mix(stops: &[[u8; 3]; 5], u: f64) -> String {
    let u = u.clamp(0.0, 1.0) * 4.0;
    let k = (u.floor() as usize).min(3);
    let f = u - k as f64;
    let c = |i: usize| {
        let (a, b) = (f64::from(stops[k][i]), f64::from(stops[k + 1][i]));
        (a + f * (b - a)).round() as u8
    };
    format!("#{:02x}{:02x}{:02x}", c(0), c(1), c(2))
}

impl HeatMap {
    /// A heat map without outline; see the fields for the layout of `values`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        title: impl Into<String>,
        x: Axis,
        y: Axis,
        x_centres: Vec<f64>,
        y_centres: Vec<f64>,
        values: Vec<f64>,
        palette: Palette,
        value_label: impl Into<String>,
    ) -> HeatMap {
        HeatMap {
            title: title.into(),
            x,
            y,
            x_centres,
            y_centres,
            values,
            palette,
            value_label: value_label.into(),
            outline: None,
        }
    }

    /// This heat map with an outline where `mask` changes.
    pub fn with_outline(mut self, mask: Vec<bool>) -> HeatMap {
        self.outline = Some(mask);
        self
    }

    /// Check the data; the extent of the cells (x, y).
    pub(super) fn extent(&self) -> Result<(Extent, Extent), PlotError> {
        let ex = edges(&self.x_centres)
            .ok_or_else(|| bad(self, "x centres must be ≥ 2, finite, strictly increasing"))?;
        let ey = edges(&self.y_centres)
            .ok_or_else(|| bad(self, "y centres must be ≥ 2, finite, strictly increasing"))?;
        let n = self.x_centres.len() * self.y_centres.len();
        if self.values.len() != n {
            return Err(bad(
                self,
                format!("{} values for {n} cells", self.values.len()),
            ));
        }
        if let Some(m) = &self.outline
            && m.len() != n
        {
            return Err(bad(
                self,
                format!("outline mask of {} for {n} cells", m.len()),
            ));
        }
        let ok = match &self.palette {
            Palette::Diverging { lo, mid, hi } => {
                [lo, mid, hi].iter().all(|v| v.is_finite()) && lo < mid && mid < hi
            }
            Palette::Sequential { lo, hi } => lo.is_finite() && hi.is_finite() && lo < hi,
            Palette::Categories(names) => !names.is_empty(),
        };
        if !ok {
            return Err(bad(
                self,
                "palette needs finite lo < (mid <) hi, or at least one category",
            ));
        }
        Ok(((ex[0], ex[ex.len() - 1]), (ey[0], ey[ey.len() - 1])))
    }

    /// The colour of a value.
    fn colour(&self, v: f64) -> String {
        if !v.is_finite() {
            return NO_DATA.into();
        }
        let level =
            |u: f64| (u.clamp(0.0, 1.0) * (LEVELS - 1) as f64).round() / (LEVELS - 1) as f64;
        match &self.palette {
            Palette::Diverging { lo, mid, hi } => {
                let u = if v < *mid {
                    0.5 * (v - lo) / (mid - lo)
                } else {
                    0.5 + 0.5 * (v - mid) / (hi - mid)
                };
                mix(&DIVERGING, level(u))
            }
            Palette::Sequential { lo, hi } => mix(&SEQUENTIAL, level((v - lo) / (hi - lo))),
            Palette::Categories(names) => {
                if v >= 0.0 && v.fract() == 0.0 && (v as usize) < names.len() {
                    super::COLOURS[v as usize % super::COLOURS.len()].into()
                } else {
                    NO_DATA.into()
                }
            }
        }
    }
}

/// Draw a checked heat map into the panel cell of `f`.
pub(super) fn draw_heat_map(s: &mut String, index: usize, h: &HeatMap, f: &Frame) {
    let ex = edges(&h.x_centres).expect("checked in layout");
    let ey = edges(&h.y_centres).expect("checked in layout");
    let nx = h.x_centres.len();
    super::open_panel(s, index, &h.title, f);
    let _ = writeln!(
        s,
        "<g class=\"cells\" clip-path=\"url(#clip-{index})\" shape-rendering=\"crispEdges\">"
    );
    for (j, row) in h.values.chunks(nx).enumerate() {
        let (_, y_top) = f.px(0.0, ey[j + 1]);
        let (_, y_bottom) = f.px(0.0, ey[j]);
        let mut i = 0;
        while i < nx {
            let colour = h.colour(row[i]);
            let mut k = i + 1;
            while k < nx && h.colour(row[k]) == colour {
                k += 1;
            }
            let (x0, _) = f.px(ex[i], 0.0);
            let (x1, _) = f.px(ex[k], 0.0);
            let _ = writeln!(
                s,
                "<rect x=\"{x0:.2}\" y=\"{y_top:.2}\" width=\"{:.2}\" height=\"{:.2}\" fill=\"{colour}\"/>",
                x1 - x0,
                y_bottom - y_top
            );
            i = k;
        }
    }
    s.push_str("</g>\n");
    if let Some(mask) = &h.outline {
        draw_outline(s, index, mask, nx, &ex, &ey, f);
    }
    super::draw_axes(s, f, &h.x.label, &h.y.label);
    match &h.palette {
        Palette::Categories(names) => draw_categories(s, names, f),
        Palette::Diverging { lo, hi, .. } | Palette::Sequential { lo, hi } => {
            draw_colour_bar(s, h, *lo, *hi, f)
        }
    }
    s.push_str("</g>\n");
}

fn draw_outline(
    s: &mut String,
    index: usize,
    mask: &[bool],
    nx: usize,
    ex: &[f64],
    ey: &[f64],
    f: &Frame,
) {
    let ny = mask.len() / nx;
    let mut d = String::new();
    let mut seg = |a: (f64, f64), b: (f64, f64)| {
        let (p, q) = (f.px(a.0, a.1), f.px(b.0, b.1));
        let _ = write!(d, "M{:.2},{:.2}L{:.2},{:.2}", p.0, p.1, q.0, q.1);
    };
    for j in 0..ny {
        for i in 0..nx {
            let here = mask[j * nx + i];
            if i + 1 < nx && mask[j * nx + i + 1] != here {
                seg((ex[i + 1], ey[j]), (ex[i + 1], ey[j + 1]));
            }
            if j + 1 < ny && mask[(j + 1) * nx + i] != here {
                seg((ex[i], ey[j + 1]), (ex[i + 1], ey[j + 1]));
            }
        }
    }
    let _ = writeln!(
        s,
        "<path class=\"outline\" clip-path=\"url(#clip-{index})\" fill=\"none\" stroke=\"black\" \
         stroke-width=\"1.5\" d=\"{d}\"/>"
    );
}

fn draw_colour_bar(s: &mut String, h: &HeatMap, lo: f64, hi: f64, f: &Frame) {
    let x = f.left + f.width + 20.0;
    let (top, height) = (f.top, f.height);
    let _ = writeln!(s, "<g class=\"colour-bar\" shape-rendering=\"crispEdges\">");
    let step_px = height / LEVELS as f64;
    for k in 0..LEVELS {
        // Level k at the bottom-up centre of its band.
        let v = lo + (hi - lo) * (k as f64 + 0.5) / LEVELS as f64;
        let y = top + height - (k + 1) as f64 * step_px;
        let _ = writeln!(
            s,
            "<rect x=\"{x}\" y=\"{y:.2}\" width=\"{BAR_WIDTH}\" height=\"{:.2}\" fill=\"{}\"/>",
            step_px + 0.01,
            h.colour(v)
        );
    }
    let _ = writeln!(
        s,
        "<rect x=\"{x}\" y=\"{top}\" width=\"{BAR_WIDTH}\" height=\"{height}\" fill=\"none\" stroke=\"black\"/>"
    );
    let (_, _, step) = nice_axis(lo, hi, 5);
    let dec = super::decimals(step);
    for v in ticks(lo, hi, step) {
        let y = top + height * (hi - v) / (hi - lo);
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{y:.2}\" x2=\"{}\" y2=\"{y:.2}\" stroke=\"black\"/>\
             <text class=\"bar-tick\" x=\"{}\" y=\"{:.2}\">{}</text>",
            x + BAR_WIDTH,
            x + BAR_WIDTH + 4.0,
            x + BAR_WIDTH + 7.0,
            y + 4.0,
            label(v, dec)
        );
    }
    let lx = x + BAR_WIDTH + 58.0;
    let ly = top + height / 2.0;
    let _ = writeln!(
        s,
        "<text class=\"bar-label\" x=\"{lx}\" y=\"{ly}\" text-anchor=\"middle\" \
         transform=\"rotate(-90 {lx} {ly})\">{}</text>",
        escape(&h.value_label)
    );
    s.push_str("</g>\n");
}

fn draw_categories(s: &mut String, names: &[String], f: &Frame) {
    let x = f.left + f.width + 14.0;
    let _ = writeln!(s, "<g class=\"legend\">");
    for (k, name) in names.iter().enumerate() {
        let y = f.top + 8.0 + 18.0 * k as f64;
        let _ = writeln!(
            s,
            "<rect x=\"{x}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{}\"/>\
             <text x=\"{}\" y=\"{}\" font-size=\"11\">{}</text>",
            y - 6.0,
            super::COLOURS[k % super::COLOURS.len()],
            x + 18.0,
            y + 4.0,
            escape(name)
        );
    }
    s.push_str("</g>\n");
}

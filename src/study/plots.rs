//! The `--plot` figures of `torque-sweep`, `dipole-fit` and `feasibility` (drawn by
//! `io::formats::svg_plot`).
//!
//! Torques in N·m about +z against the motor angle θ in degrees (SPEC §4.2 frame); the
//! model curves are those of `magnet::model` with the fitted parameters. Feasibility: heat
//! maps of one grid plane of the map (m, FCC frame).

use crate::blimp::feasibility::FeasibilityModel;
use crate::io::files::feasibility_map::FeasibilityMap;
use crate::io::formats::svg_plot::{Axis, Figure, HeatMap, Palette, Panel, Series, Style};
use crate::magnet::{
    ComponentFit, FieldSweep, LsqFit, ThesisComponents, ThesisFit, TorqueModel, TorqueSweep,
};
use crate::study::feasibility_map::Slice;

/// Model curves are drawn through this many points over 0…360°.
const CURVE_POINTS: usize = 361;

/// One computed torque sample of `torque-sweep`: field (T), magnet radius and length
/// (mm), angle (degrees), magnet, cover and total torque (N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepSample {
    /// Field B, T.
    pub field_t: f64,
    /// Magnet radius r_m, mm.
    pub r_m_mm: f64,
    /// Magnet length l_m, mm.
    pub l_m_mm: f64,
    /// Motor angle θ, degrees.
    pub theta_deg: f64,
    /// Torque on the magnet, N·m.
    pub tau_magnet_n_m: f64,
    /// Torque on the cover, N·m.
    pub tau_cover_n_m: f64,
    /// Total torque (eggshell around the motor), N·m.
    pub tau_total_n_m: f64,
}

fn theta_axis() -> Axis {
    Axis::new("motor angle θ (deg)").fixed(0.0, 360.0, 45.0)
}

fn torque_panel(title: String, series: Vec<Series>) -> Panel {
    Panel {
        title,
        x: theta_axis(),
        y: Axis::new("torque τ_z (N·m)"),
        series,
    }
}

/// `f(θ)` on a dense grid over 0…360°.
fn curve(f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..CURVE_POINTS)
        .map(|i| {
            let t = 360.0 * i as f64 / (CURVE_POINTS - 1) as f64;
            (t, f(t))
        })
        .collect()
}

/// The `torque-sweep` figure: with one (geometry, field) case, one panel of τ_magnet,
/// τ_cover and τ_total; with several, one panel per torque with a curve per case (the
/// thesis's curve families, its Figs. 3.25–3.36), labelled by what varies.
pub fn torque_sweep_figure(title: &str, samples: &[SweepSample]) -> Figure {
    let mut cases: Vec<(f64, f64, f64)> = Vec::new();
    for s in samples {
        let key = (s.r_m_mm, s.l_m_mm, s.field_t);
        if !cases.contains(&key) {
            cases.push(key);
        }
    }
    let of_case = |c: (f64, f64, f64), get: fn(&SweepSample) -> f64| -> Vec<(f64, f64)> {
        samples
            .iter()
            .filter(|s| (s.r_m_mm, s.l_m_mm, s.field_t) == c)
            .map(|s| (s.theta_deg, get(s)))
            .collect()
    };
    type Get = fn(&SweepSample) -> f64;
    let torques: [(&str, Get); 3] = [
        ("τ_magnet", |s| s.tau_magnet_n_m),
        ("τ_cover", |s| s.tau_cover_n_m),
        ("τ_total", |s| s.tau_total_n_m),
    ];
    if cases.len() == 1 {
        let c = cases[0];
        let series = torques
            .iter()
            .map(|&(name, get)| Series::new(name, of_case(c, get), Style::LineMarkers))
            .collect();
        let panel = torque_panel(case_label(c, [true; 3]), series);
        return Figure::new(title, vec![panel], 1);
    }
    let varies = [0, 1, 2].map(|k| {
        let v = |c: &(f64, f64, f64)| [c.0, c.1, c.2][k];
        cases.iter().any(|c| v(c) != v(&cases[0]))
    });
    let fixed = case_label(cases[0], varies.map(|v| !v));
    let panels = torques
        .iter()
        .map(|&(name, get)| {
            let series = cases
                .iter()
                .map(|&c| Series::new(case_label(c, varies), of_case(c, get), Style::LineMarkers))
                .collect();
            torque_panel(format!("{name} ({fixed})"), series)
        })
        .collect();
    Figure::new(title, panels, 1)
}

/// "r_m = 5 mm, l_m = 20 mm, B = 0.3 T", keeping the parts selected by `show`.
fn case_label((r, l, b): (f64, f64, f64), show: [bool; 3]) -> String {
    let parts = [
        format!("r_m = {r} mm"),
        format!("l_m = {l} mm"),
        format!("B = {b} T"),
    ];
    let kept: Vec<String> = parts
        .into_iter()
        .zip(show)
        .filter_map(|(p, s)| s.then_some(p))
        .collect();
    kept.join(", ")
}

/// What `dipole-fit` fitted, for its figure.
pub struct FitCurves<'a> {
    /// The thesis procedure per field, when it ran.
    pub thesis: Option<&'a [ThesisFit]>,
    /// The thesis's component fits per field (empty without components).
    pub thesis_components: &'a [ThesisComponents],
    /// The least-squares fit, when it ran.
    pub lsq: Option<&'a LsqFit>,
    /// The least-squares component fits, when they ran.
    pub lsq_components: Option<&'a ComponentFit>,
}

/// The thesis's hard-flip model with rotor moment `m1_am2` (no offset).
fn hard_flip(m1_am2: f64) -> TorqueModel {
    TorqueModel {
        m1_am2,
        offset_deg: 0.0,
        flip_width: 0.0,
    }
}

/// The `dipole-fit` figure: per field a row with the total torque (samples, the thesis
/// procedure's curve, the least-squares curve) and, when the sweep has them, the magnet
/// and cover torques with their component fits.
pub fn dipole_fit_figure(sweep: &TorqueSweep, fits: &FitCurves) -> Figure {
    let components = sweep.has_components();
    let mut panels = Vec::new();
    for f in &sweep.fields {
        let b = f.field_t;
        panels.push(total_panel(f, fits));
        if let (Some(magnet), Some(cover)) = (&f.tau_magnet_n_m, &f.tau_cover_n_m) {
            let tc = fits.thesis_components.iter().find(|c| c.field_t == b);
            let lc = fits.lsq_components;
            let mut ms = vec![samples("τ_magnet samples", f, magnet)];
            let mut cs = vec![samples("τ_cover samples", f, cover)];
            if let Some(c) = tc {
                ms.push(Series::new(
                    format!("thesis: m1 = {:.4} A·m²", c.m1_am2),
                    curve(|t| hard_flip(c.m1_am2).magnet_torque(t, b)),
                    Style::Line,
                ));
                cs.push(Series::new(
                    format!("thesis: m2 = {:.4} A·m²", c.m2_am2),
                    curve(|t| hard_flip(0.0).cover_torque(t, b, c.m2_am2)),
                    Style::Line,
                ));
            }
            if let Some(c) = lc {
                let model = TorqueModel {
                    m1_am2: c.m1_am2.value,
                    offset_deg: c.offset_deg.value,
                    flip_width: c.flip_width.value,
                };
                ms.push(Series::new(
                    format!("least squares: m1 = {:.4} A·m²", model.m1_am2),
                    curve(|t| model.magnet_torque(t, b)),
                    Style::Line,
                ));
                if let Some((_, m2)) = c.m2_am2.iter().find(|(fb, _)| *fb == b) {
                    cs.push(Series::new(
                        format!("least squares: m2 = {:.4} A·m²", m2.value),
                        curve(|t| model.cover_torque(t, b, m2.value)),
                        Style::Line,
                    ));
                }
            }
            panels.push(torque_panel(format!("B = {b} T: τ_magnet"), ms));
            panels.push(torque_panel(format!("B = {b} T: τ_cover"), cs));
        }
    }
    let title = match sweep.geometry_mm {
        Some((r, l)) => format!("dipole-fit {} (r_m = {r} mm, l_m = {l} mm)", sweep.origin),
        None => format!("dipole-fit {}", sweep.origin),
    };
    Figure::new(title, panels, if components { 3 } else { 1 })
}

fn samples(name: &str, f: &FieldSweep, tau: &[f64]) -> Series {
    let points = f
        .theta_deg
        .iter()
        .copied()
        .zip(tau.iter().copied())
        .collect();
    Series::new(name, points, Style::Markers)
}

fn total_panel(f: &FieldSweep, fits: &FitCurves) -> Panel {
    let b = f.field_t;
    let mut series = vec![samples("τ_total samples", f, &f.tau_total_n_m)];
    if let Some(t) = fits.thesis.and_then(|v| v.iter().find(|t| t.field_t == b)) {
        series.push(Series::new(
            format!("thesis: m1 = {:.4}, m2 = {:.4} A·m²", t.m1_am2, t.m2_am2),
            curve(|th| hard_flip(t.m1_am2).torque(th, b, t.m2_am2)),
            Style::Line,
        ));
    }
    if let Some(l) = fits.lsq
        && let Some(ff) = l.fields.iter().find(|ff| ff.field_t == b)
    {
        let model = l.model();
        let m2 = ff.m2_am2.value;
        series.push(Series::new(
            format!("least squares: m1 = {:.4}, m2 = {m2:.4} A·m²", model.m1_am2),
            curve(|th| model.torque(th, b, m2)),
            Style::Line,
        ));
    }
    torque_panel(format!("B = {b} T: τ_total"), series)
}

/// The plane's two in-plane axes as (horizontal, vertical) of the plot: the beam axis z
/// runs horizontally whenever it is in the plane.
fn plot_axes(normal: usize) -> (usize, usize) {
    match normal {
        0 => (2, 1),
        1 => (2, 0),
        _ => (0, 1),
    }
}

/// The `feasibility --plot` figure of plane `s`: log10 of the largest demand/capacity (outline
/// where the ratio is 1), the limiting channel, and log10 of the tolerable moment.
pub fn feasibility_slice_figure(r: &FeasibilityMap, model: &FeasibilityModel, s: Slice) -> Figure {
    let g = &r.grid;
    let axes = [&g.x, &g.y, &g.z];
    let names = ["x", "y", "z"];
    let (h, v) = plot_axes(s.axis);
    let (nh, nv) = (axes[h].n(), axes[v].n());
    let k = model.channels().len();
    let mut log_ratio = Vec::with_capacity(nh * nv);
    let mut limiting = Vec::with_capacity(nh * nv);
    let mut feasible = Vec::with_capacity(nh * nv);
    let mut log_limit = Vec::with_capacity(nh * nv);
    for jv in 0..nv {
        for ih in 0..nh {
            let mut ijk = [0; 3];
            ijk[s.axis] = s.index;
            ijk[h] = ih;
            ijk[v] = jv;
            let p = g.index(ijk[0], ijk[1], ijk[2]);
            let l = r.batch.limiting[p];
            log_ratio.push(r.batch.ratio[p * k + l as usize].log10());
            limiting.push(f64::from(l));
            feasible.push(r.batch.feasible[p]);
            log_limit.push(r.batch.moment_limit_am2[p].log10());
        }
    }
    let label = |a: usize| format!("{} (m)", names[a]);
    let centres = |a: usize| axes[a].coordinates();
    // The three maps share the slice's axes and the feasibility outline.
    let map = |title: &str, values: Vec<f64>, palette: Palette, legend: &str| {
        HeatMap::new(
            title,
            Axis::new(label(h)),
            Axis::new(label(v)),
            centres(h),
            centres(v),
            values,
            palette,
            legend,
        )
        .with_outline(feasible.clone())
    };
    let ratio_map = map(
        "largest demand/capacity (log10; outline: ratio = 1)",
        log_ratio,
        Palette::Diverging {
            lo: -2.0,
            mid: 0.0,
            hi: 2.0,
        },
        "log10(demand / capacity)",
    );
    let channel_map = map(
        "limiting channel",
        limiting,
        Palette::Categories(model.channels().to_vec()),
        "channel",
    );
    let limit_map = map(
        "largest tolerable moment magnitude (log10 A·m²)",
        log_limit,
        Palette::Sequential { lo: -4.0, hi: 0.0 },
        "log10(m0 limit / A·m²)",
    );
    let p = model.params();
    Figure::new(
        format!(
            "Feasibility, {} = {} m: m0 = {} A·m², tilt ≤ {}°, drift ≤ {} m/s, heading {}°",
            names[s.axis],
            s.value_m,
            p.moment_max_am2,
            p.tilt_max_rad.to_degrees(),
            p.drift_max_m_s,
            p.yaw_rad.to_degrees()
        ),
        Vec::new(),
        1,
    )
    .with_heat_maps(vec![ratio_map, channel_map, limit_map])
}

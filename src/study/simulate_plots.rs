//! The `--plot DIR` figures of `fluxmap simulate` (drawn by `io::formats::svg_plot`): for one run
//! the thesis's figure set for its PID run (thesis §5.8.1, Figs. 5.4–5.8, and the thrusts of
//! Fig. 5.11), for a Monte-Carlo study [`MONTE_CARLO_FIGURE`] (the bands against time):
//!
//! | file | content (thesis figure) |
//! | --- | --- |
//! | `path.svg` | flown path and desired route in the FCC y–z plane (side) and x–z plane (top), with the detector envelope and the cavern walls (5.6) |
//! | `position_velocity.svg` | FCC x, y, z flown vs desired; body u, v, w (5.4) |
//! | `attitude.svg` | φ, θ, ψ flown vs desired; body p, q, r (5.5) |
//! | `tracking_error.svg` | position error in FCC axes and ‖e‖; attitude errors |
//! | `thrust.svg` | each thruster's command after saturation with its ±T_max (5.11) |
//! | `magnetic_wrench.svg` | magnetic force and torque in body axes about the CV (5.7) |
//! | `field.svg` | B at the CV in FCC components and \|B\| (5.8) |
//! | `clearance.svg` | the flown hull's signed clearance from the detector and the nearest cavern wall |
//!
//! Time series longer than [`MAX_POINTS`] are reduced to the minimum and maximum of each
//! bucket of samples (in time order), which keeps every peak a line plot shows.

use super::simulate::{Flight, Prepared};
use crate::blimp::Vec6;
use crate::blimp::collision::{Cavern, DetectorEnvelope};
use crate::blimp::sim::log::SimLog;
use crate::blimp::sim::monte_carlo::MonteCarloReport;
use crate::blimp::thrusters::Thruster;
use crate::io::formats::svg_plot::{Axis, Figure, Panel, Series, Style};
use crate::math::{Vec3, frames};

/// Most points drawn per series (about two per pixel column of a panel).
pub const MAX_POINTS: usize = 1500;

/// What the figures show.
pub struct PlotInput<'a> {
    /// Figure title prefix (the scenario).
    pub title: &'a str,
    /// The run.
    pub log: &'a SimLog,
    /// B at the CV per sample (FCC, T).
    pub b_cv_fcc: &'a [Vec3],
    /// The vehicle's thrusters (names and T_max), log column order.
    pub thrusters: &'a [Thruster],
    /// The detector envelope drawn in the path views.
    pub detector: DetectorEnvelope,
    /// The cavern drawn in the path views.
    pub cavern: Cavern,
    /// Per sample: the flown hull's signed clearance from the detector and from the nearest
    /// cavern wall (m).
    pub clearance_m: &'a [(f64, f64)],
}

/// The file names of [`run_figures`], in order.
pub const RUN_FIGURE_NAMES: [&str; 8] = [
    "path.svg",
    "position_velocity.svg",
    "attitude.svg",
    "tracking_error.svg",
    "thrust.svg",
    "magnetic_wrench.svg",
    "field.svg",
    "clearance.svg",
];

/// The figures, with their file names (see the module docs).
pub fn run_figures(p: &PlotInput) -> Vec<(&'static str, Figure)> {
    let figures = [
        path_figure(p),
        position_velocity_figure(p),
        attitude_figure(p),
        tracking_error_figure(p),
        thrust_figure(p),
        magnetic_figure(p),
        field_figure(p),
        clearance_figure(p),
    ];
    RUN_FIGURE_NAMES.into_iter().zip(figures).collect()
}

/// The figures of `flight` of `prepared`, titled by the scenario's file name.
pub fn flight_figures(prepared: &Prepared, flight: &Flight) -> Vec<(&'static str, Figure)> {
    let scene = &prepared.scene;
    let clearance: Vec<(f64, f64)> = flight
        .flown
        .iter()
        .map(|p| (scene.detector_clearance(p), scene.cavern_clearance(p).0))
        .collect();
    let title = prepared
        .scenario_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    run_figures(&PlotInput {
        title: &title,
        log: &flight.log,
        b_cv_fcc: &flight.b_cv_fcc,
        thrusters: prepared.scenario.vehicle.thrusters(),
        detector: scene.detector_envelope(),
        cavern: scene.cavern(),
        clearance_m: &clearance,
    })
}

/// The file name of the bands figure.
pub const MONTE_CARLO_FIGURE: &str = "monte_carlo_bands.svg";

/// The bands of a Monte-Carlo study against time, one panel per band (`title`: the
/// scenario).
pub fn bands_figure(title: &str, r: &MonteCarloReport) -> Figure {
    let panels = r
        .bands
        .iter()
        .map(|b| Panel {
            title: b.name.to_string(),
            x: Axis::new("time t (s)"),
            y: Axis::new(b.name),
            series: r
                .percentiles
                .iter()
                .zip(&b.values)
                .map(|(p, v)| {
                    let points = kept(v.len(), |k| v[k])
                        .into_iter()
                        .map(|k| (r.t[k], v[k]))
                        .collect();
                    Series::new(format!("p{p}"), points, Style::Line)
                })
                .collect(),
        })
        .collect();
    Figure::new(
        format!(
            "{title}: {} of {} Monte-Carlo runs, percentile bands",
            r.runs.len(),
            r.cases
        ),
        panels,
        1,
    )
}

/// Indices of the samples kept when `n` values `v(k)` are drawn: all of them up to
/// [`MAX_POINTS`], otherwise first, last and each bucket's minimum and maximum in order.
fn kept(n: usize, v: impl Fn(usize) -> f64) -> Vec<usize> {
    if n <= MAX_POINTS {
        return (0..n).collect();
    }
    let bucket = n.div_ceil(MAX_POINTS / 2 - 1);
    let mut out = vec![0];
    for start in (1..n - 1).step_by(bucket) {
        let end = (start + bucket).min(n - 1);
        let by = |a: &usize, b: &usize| v(*a).total_cmp(&v(*b));
        let lo = (start..end).min_by(by).expect("non-empty bucket");
        let hi = (start..end).max_by(by).expect("non-empty bucket");
        out.push(lo.min(hi));
        if hi != lo {
            out.push(lo.max(hi));
        }
    }
    out.push(n - 1);
    out
}

/// A time series `v(k)` against t_k (s).
fn series(name: &str, log: &SimLog, v: impl Fn(usize) -> f64) -> Series {
    let points = kept(log.len(), &v)
        .into_iter()
        .map(|k| (log.t[k], v(k)))
        .collect();
    Series::new(name, points, Style::Line)
}

/// A horizontal line at `y` over the run.
fn level(name: &str, log: &SimLog, y: f64) -> Series {
    let t1 = log.t.last().copied().unwrap_or(0.0);
    Series::new(name, vec![(log.t[0], y), (t1, y)], Style::Line)
}

fn time_panel(title: &str, y: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.to_string(),
        x: Axis::new("time t (s)"),
        y: Axis::new(y),
        series,
    }
}

fn fcc(v: &Vec6) -> Vec3 {
    frames::ned_to_fcc() * Vec3::new(v[0], v[1], v[2])
}

/// A parametric curve (a path), every `stride`-th sample and the last.
fn curve(name: &str, pts: &[(f64, f64)]) -> Series {
    let stride = pts.len().div_ceil(MAX_POINTS).max(1);
    let mut v: Vec<(f64, f64)> = pts.iter().step_by(stride).copied().collect();
    if !(pts.len() - 1).is_multiple_of(stride) {
        v.push(pts[pts.len() - 1]);
    }
    Series::new(name, v, Style::Line)
}

fn rectangle(name: &str, (a0, a1): (f64, f64), (b0, b1): (f64, f64)) -> Series {
    let pts = vec![(a0, b0), (a1, b0), (a1, b1), (a0, b1), (a0, b0)];
    Series::new(name, pts, Style::Line)
}

fn path_figure(p: &PlotInput) -> Figure {
    let (d, c) = (p.detector, p.cavern);
    let flown: Vec<Vec3> = p.log.eta.iter().map(fcc).collect();
    let desired: Vec<Vec3> = p.log.eta_des.iter().map(fcc).collect();
    let view = |title: &str, label: &str, get: fn(&Vec3) -> f64, det, cav| Panel {
        title: title.to_string(),
        x: Axis::new("FCC z (m)"),
        y: Axis::new(label),
        series: vec![
            rectangle("cavern walls", (-c.half_length_m, c.half_length_m), cav),
            rectangle(
                "detector envelope",
                (-d.half_length_m, d.half_length_m),
                det,
            ),
            curve(
                "desired route",
                &desired.iter().map(|q| (q.z, get(q))).collect::<Vec<_>>(),
            ),
            curve(
                "flown path",
                &flown.iter().map(|q| (q.z, get(q))).collect::<Vec<_>>(),
            ),
        ],
    };
    let side = view(
        "side view: FCC y–z plane",
        "FCC y (m)",
        |q| q.y,
        (-d.radius_m, d.radius_m),
        (c.floor_y_m, c.ceiling_y_m),
    );
    let top = view(
        "top view: FCC x–z plane",
        "FCC x (m)",
        |q| q.x,
        (-d.radius_m, d.radius_m),
        (-c.half_width_m, c.half_width_m),
    );
    Figure::new(
        format!("{}: path in the FCC frame", p.title),
        vec![side, top],
        1,
    )
}

fn position_velocity_figure(p: &PlotInput) -> Figure {
    let log = p.log;
    let mut panels = Vec::new();
    for (i, (axis, vel)) in [("x", "u"), ("y", "v"), ("z", "w")].iter().enumerate() {
        panels.push(time_panel(
            &format!("FCC {axis}"),
            &format!("FCC {axis} (m)"),
            vec![
                series(&format!("{axis} desired"), log, |k| fcc(&log.eta_des[k])[i]),
                series(&format!("{axis} flown"), log, |k| fcc(&log.eta[k])[i]),
            ],
        ));
        panels.push(time_panel(
            &format!("body {vel}"),
            &format!("{vel} (m/s)"),
            vec![series(vel, log, |k| log.nu[k][i])],
        ));
    }
    Figure::new(
        format!("{}: position (FCC) and body velocity", p.title),
        panels,
        2,
    )
}

fn attitude_figure(p: &PlotInput) -> Figure {
    let log = p.log;
    let mut panels = Vec::new();
    for (i, (angle, rate)) in [("φ", "p"), ("θ", "q"), ("ψ", "r")].iter().enumerate() {
        panels.push(time_panel(
            &format!("Euler angle {angle}"),
            &format!("{angle} (deg)"),
            vec![
                series(&format!("{angle} desired"), log, |k| {
                    log.eta_des[k][3 + i].to_degrees()
                }),
                series(&format!("{angle} flown"), log, |k| {
                    log.eta[k][3 + i].to_degrees()
                }),
            ],
        ));
        panels.push(time_panel(
            &format!("body rate {rate}"),
            &format!("{rate} (deg/s)"),
            vec![series(rate, log, |k| log.nu[k][3 + i].to_degrees())],
        ));
    }
    Figure::new(format!("{}: attitude and body rates", p.title), panels, 2)
}

fn tracking_error_figure(p: &PlotInput) -> Figure {
    let log = p.log;
    let mut position: Vec<Series> = ["e_x", "e_y", "e_z"]
        .iter()
        .enumerate()
        .map(|(i, name)| series(name, log, |k| fcc(&log.error[k])[i]))
        .collect();
    position.push(series("‖e‖", log, |k| fcc(&log.error[k]).norm()));
    let attitude = ["e_φ", "e_θ", "e_ψ"]
        .iter()
        .enumerate()
        .map(|(i, name)| series(name, log, |k| log.error[k][3 + i].to_degrees()))
        .collect();
    Figure::new(
        format!("{}: tracking error e = desired − flown", p.title),
        vec![
            time_panel("position error (FCC axes)", "error (m)", position),
            time_panel("attitude error", "error (deg)", attitude),
        ],
        1,
    )
}

fn thrust_figure(p: &PlotInput) -> Figure {
    let log = p.log;
    let panels = p
        .thrusters
        .iter()
        .enumerate()
        .map(|(j, th)| {
            time_panel(
                &format!("{} thruster", th.name),
                "thrust (N)",
                vec![
                    level("+T_max", log, th.max_thrust_n),
                    level("−T_max", log, -th.max_thrust_n),
                    series(&format!("T_{}", th.name), log, |k| log.commands(k)[j]),
                ],
            )
        })
        .collect();
    Figure::new(
        format!("{}: thruster commands after saturation", p.title),
        panels,
        1,
    )
}

fn magnetic_figure(p: &PlotInput) -> Figure {
    let log = p.log;
    let d = &log.disturbance;
    let mut force: Vec<Series> = ["F_x", "F_y", "F_z"]
        .iter()
        .enumerate()
        .map(|(i, n)| series(n, log, |k| d[k][i]))
        .collect();
    force.push(series("|F|", log, |k| d[k].fixed_rows::<3>(0).norm()));
    let torque = ["τ_x", "τ_y", "τ_z"]
        .iter()
        .enumerate()
        .map(|(i, n)| series(n, log, |k| d[k][3 + i]))
        .collect();
    Figure::new(
        format!("{}: magnetic disturbance in body axes", p.title),
        vec![
            time_panel("magnetic force (body)", "force (N)", force),
            time_panel(
                "magnetic torque about the CV (body)",
                "torque (N·m)",
                torque,
            ),
        ],
        1,
    )
}

fn field_figure(p: &PlotInput) -> Figure {
    let log = p.log;
    let b = p.b_cv_fcc;
    let mut s: Vec<Series> = ["B_x", "B_y", "B_z"]
        .iter()
        .enumerate()
        .map(|(i, n)| series(n, log, |k| b[k][i]))
        .collect();
    s.push(series("|B|", log, |k| b[k].norm()));
    Figure::new(
        format!("{}: field along the flown path", p.title),
        vec![time_panel("B at the CV (FCC)", "B (T)", s)],
        1,
    )
}

fn clearance_figure(p: &PlotInput) -> Figure {
    let log = p.log;
    let c = p.clearance_m;
    Figure::new(
        format!("{}: clearance of the flown hull", p.title),
        vec![time_panel(
            "signed clearance (negative = penetration)",
            "clearance (m)",
            vec![
                level("contact (0 m)", log, 0.0),
                series("detector envelope", log, |k| c[k].0),
                series("nearest cavern wall", log, |k| c[k].1),
            ],
        )],
        1,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decimation keeps both ends, every bucket's extremes (so the global ones), in order,
    /// within the point budget.
    #[test]
    fn decimation_keeps_the_extremes_in_order() {
        let n = 4001;
        let v = |k: usize| match k {
            1234 => 5.0,
            2999 => -4.0,
            _ => (k as f64 * 0.01).sin(),
        };
        let kept = kept(n, v);
        assert!(kept.len() <= MAX_POINTS, "{}", kept.len());
        assert_eq!((kept[0], kept[kept.len() - 1]), (0, n - 1));
        assert!(kept.windows(2).all(|w| w[0] < w[1]));
        assert!(kept.contains(&1234) && kept.contains(&2999));
        assert_eq!(super::kept(10, |k| k as f64), (0..10).collect::<Vec<_>>());
    }
}

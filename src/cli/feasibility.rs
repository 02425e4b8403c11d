//! `fluxmap feasibility`: where in the map the vehicle's actuators can still hold station
//! against the worst-case magnetic force and torque (model in `blimp::feasibility`, files in
//! `io::feasibility_map`; this file checks the inputs, reports and plots a slice).
//!
//! Every input is checked before any output: the vehicle, the model parameters, the map,
//! and the slice against the map's grid. The plot is rendered to memory before the HDF5
//! file is written.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::SVG_ESTIMATE_BYTES;
use super::progress::points_bar;
use crate::blimp::feasibility::{FeasibilityModel, FeasibilityParams};
use crate::field::grid::{Axis as GridAxis, Grid3};
use crate::io::files::field_map::FieldMapReader;
use crate::io::files::vehicle_toml::parse_vehicle;
use crate::io::formats::atomic::{AtomicFile, RunFiles, commit_all};
use crate::io::formats::svg_plot::{Axis, Figure, HeatMap, Palette};
use crate::math::Vec3;
use crate::study::feasibility_map::{
    FeasibilityMap, evaluate_map, write_feasibility_h5, write_feasibility_vti,
};

/// Arguments of `fluxmap feasibility`.
#[derive(clap::Args, Debug)]
pub(super) struct FeasibilityArgs {
    /// Field map (HDF5, SPEC §6 layout).
    #[arg(long)]
    map: PathBuf,
    /// Vehicle file (TOML, see vehicles/balloon1.toml).
    #[arg(long)]
    vehicle: PathBuf,
    /// Magnitude m0 of the moment of arbitrary orientation (A·m², in (0, 1e12]).
    #[arg(long, allow_hyphen_values = true, value_parser = super::args::parse_moment_am2)]
    moment_max: f64,
    /// Fixed moment mx,my,mz in body axes at level attitude, added to the free one (A·m²).
    #[arg(long, allow_hyphen_values = true, value_parser = super::args::parse_vec3)]
    moment_body: Option<Vec3>,
    /// Largest roll/pitch tilt the pendulum may take to resist a torque (degrees, in
    /// (0, 90)).
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true, value_parser = super::args::parse_tilt_deg)]
    tilt_max_deg: f64,
    /// Largest tolerated sideways drift (m/s, in (0, 1e3]); sway capacity = D_v times this.
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true, value_parser = super::args::parse_speed_m_s)]
    drift_max: f64,
    /// Heading of the level vehicle (degrees in [−3600, 3600]; 0 = nose along FCC +z, the
    /// beam axis).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = super::args::parse_heading_deg)]
    yaw_deg: f64,
    /// Output HDF5 feasibility map.
    #[arg(long)]
    out: PathBuf,
    /// Also write a VTK ImageData file.
    #[arg(long)]
    vtk: Option<PathBuf>,
    /// Plot a plane of the map (SVG): needs --slice.
    #[arg(long, requires = "slice")]
    plot: Option<PathBuf>,
    /// The plotted plane, `x=V`, `y=V` or `z=V` (m; the nearest grid plane is used).
    #[arg(long, requires = "plot", allow_hyphen_values = true)]
    slice: Option<String>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    json: bool,
}

/// A grid plane: the normal axis (0 = x, 1 = y, 2 = z) and its index.
#[derive(Debug, Clone, Copy)]
struct Slice {
    axis: usize,
    index: usize,
    value_m: f64,
}

/// Parse `x=V` and find the grid plane nearest to V, refusing values beyond half a
/// spacing outside the grid.
fn slice(text: &str, grid: &Grid3) -> Result<Slice> {
    let (name, value) = text
        .split_once('=')
        .with_context(|| format!("--slice `{text}`: expected x=V, y=V or z=V"))?;
    let axis = match name.trim() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        other => bail!("--slice `{text}`: unknown axis `{other}` (x, y or z)"),
    };
    let v: f64 = value
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .with_context(|| format!("--slice `{text}`: `{value}` is not a finite number"))?;
    let ax: &GridAxis = [&grid.x, &grid.y, &grid.z][axis];
    let half = 0.5 * ax.spacing();
    if v < ax.start() - half || v > ax.stop() + half {
        bail!(
            "--slice {name}={v} m lies outside the map ({name} from {} to {} m)",
            ax.start(),
            ax.stop()
        );
    }
    let index = if ax.n() == 1 {
        0
    } else {
        (((v - ax.start()) / ax.spacing()).round() as usize).min(ax.n() - 1)
    };
    Ok(Slice {
        axis,
        index,
        value_m: ax.coordinate(index),
    })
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

fn slice_figure(r: &FeasibilityMap, model: &FeasibilityModel, s: Slice) -> Figure {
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
    let ratio_map = HeatMap::new(
        "largest demand/capacity (log10; outline: ratio = 1)",
        Axis::new(label(h)),
        Axis::new(label(v)),
        centres(h),
        centres(v),
        log_ratio,
        Palette::Diverging {
            lo: -2.0,
            mid: 0.0,
            hi: 2.0,
        },
        "log10(demand / capacity)",
    )
    .with_outline(feasible.clone());
    let channel_map = HeatMap::new(
        "limiting channel",
        Axis::new(label(h)),
        Axis::new(label(v)),
        centres(h),
        centres(v),
        limiting,
        Palette::Categories(model.channels().to_vec()),
        "channel",
    )
    .with_outline(feasible.clone());
    let limit_map = HeatMap::new(
        "largest tolerable moment magnitude (log10 A·m²)",
        Axis::new(label(h)),
        Axis::new(label(v)),
        centres(h),
        centres(v),
        log_limit,
        Palette::Sequential { lo: -4.0, hi: 0.0 },
        "log10(m0 limit / A·m²)",
    )
    .with_outline(feasible);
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

/// Fraction of the points where every channel but `skip` is finite and ≤ 1.
fn fraction_without(r: &FeasibilityMap, k: usize, skip: usize) -> f64 {
    let ok = r
        .batch
        .ratio
        .chunks(k)
        .filter(|c| {
            c.iter()
                .enumerate()
                .all(|(i, v)| i == skip || (v.is_finite() && *v <= 1.0))
        })
        .count();
    ok as f64 / r.batch.feasible.len() as f64
}

fn summary(r: &FeasibilityMap, model: &FeasibilityModel, s: Option<Slice>) -> serde_json::Value {
    let k = model.channels().len();
    let n = r.batch.feasible.len();
    let point = |p: usize| {
        let (i, j, l) = r.grid.unravel(p);
        let x = r.grid.point(i, j, l);
        [x.x, x.y, x.z]
    };
    let mut per_channel = serde_json::Map::new();
    for (c, name) in model.channels().iter().enumerate() {
        let (p, v) = (0..n)
            .map(|p| (p, r.batch.ratio[p * k + c]))
            .filter(|(_, v)| v.is_finite())
            .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
        let limits = (0..n)
            .filter(|&p| !r.batch.feasible[p] && r.batch.limiting[p] as usize == c)
            .count();
        per_channel.insert(
            name.clone(),
            json!({ "max_ratio": v, "at_m": point(p), "limits_infeasible_points": limits }),
        );
    }
    let max_of = |p: usize| r.batch.ratio[p * k + r.batch.limiting[p] as usize];
    let worst = (0..n)
        .filter(|&p| max_of(p).is_finite())
        .max_by(|&a, &b| max_of(a).total_cmp(&max_of(b)));
    let feasible = r.batch.feasible.iter().filter(|&&f| f).count();
    let mut limits: Vec<f64> = r
        .batch
        .moment_limit_am2
        .iter()
        .copied()
        .filter(|v| !v.is_nan())
        .collect();
    limits.sort_by(f64::total_cmp);
    let quantile = |q: f64| {
        limits
            .get(((limits.len() as f64 - 1.0) * q).round() as usize)
            .copied()
    };
    let best = (0..n)
        .filter(|&p| !r.batch.moment_limit_am2[p].is_nan())
        .max_by(|&a, &b| r.batch.moment_limit_am2[a].total_cmp(&r.batch.moment_limit_am2[b]));
    let slice = s.map(|s| {
        let pts: Vec<usize> = (0..n)
            .filter(|&p| {
                let (i, j, l) = r.grid.unravel(p);
                [i, j, l][s.axis] == s.index
            })
            .collect();
        let ok = pts.iter().filter(|&&p| r.batch.feasible[p]).count();
        let axis = ["x", "y", "z"][s.axis];
        json!({ "axis": axis, "value_m": s.value_m,
                "feasible_fraction": ok as f64 / pts.len() as f64 })
    });
    json!({
        "points": n,
        "feasible_points": feasible,
        // Uniform grid: the point fraction is the volume fraction up to boundary weights.
        "feasible_fraction": feasible as f64 / n as f64,
        "feasible_fraction_ignoring_sway": fraction_without(r, k, k - 1),
        "worst_point": worst.map(|p| json!({
            "at_m": point(p), "ratio": max_of(p),
            "channel": model.channels()[r.batch.limiting[p] as usize],
        })),
        "channels": per_channel,
        "moment_limit_Am2": {
            "min": quantile(0.0), "p10": quantile(0.1), "median": quantile(0.5),
            "p90": quantile(0.9), "max": quantile(1.0),
            "max_at_m": best.map(point),
        },
        "capacities": model.capacities(),
        "trim": model.trim(),
        "slice": slice,
    })
}

pub(super) fn feasibility(a: FeasibilityArgs) -> Result<()> {
    let mut files = RunFiles::new();
    files.input("--map", &a.map)?;
    files.input("--vehicle", &a.vehicle)?;
    let vehicle_text = std::fs::read_to_string(&a.vehicle)
        .with_context(|| format!("cannot read vehicle file {}", a.vehicle.display()))?;
    let vehicle = parse_vehicle(&vehicle_text, &a.vehicle.display().to_string())?;
    let model = FeasibilityModel::new(
        &vehicle,
        FeasibilityParams {
            moment_max_am2: a.moment_max,
            fixed_moment_body_am2: a.moment_body.unwrap_or_else(Vec3::zeros),
            tilt_max_rad: a.tilt_max_deg.to_radians(),
            drift_max_m_s: a.drift_max,
            yaw_rad: a.yaw_deg.to_radians(),
        },
    )
    .with_context(|| format!("feasibility model of {}", a.vehicle.display()))?;
    let map =
        FieldMapReader::open(&a.map).with_context(|| format!("field map {}", a.map.display()))?;
    let plane = a
        .slice
        .as_deref()
        .map(|t| slice(t, map.grid()))
        .transpose()?;
    // Per point: one ratio per channel, the flag, the limiting channel and the limit.
    let per_point = 8 * (model.channels().len() as u64 + 4);
    let points = map.grid().len() as u64;
    files.output("--out", &a.out, points.saturating_mul(per_point))?;
    if let Some(v) = &a.vtk {
        files.output("--vtk", v, points.saturating_mul(per_point))?;
    }
    if let Some(p) = &a.plot {
        files.output("--plot", p, SVG_ESTIMATE_BYTES)?;
    }
    files.check()?;
    let bar = points_bar(map.grid().len() as u64, "feasibility");
    let result = evaluate_map(&map, &model, &|done, _| bar.set_position(done))
        .with_context(|| format!("field map {}", a.map.display()))?;
    bar.finish_and_clear();
    let svg = plane
        .map(|s| slice_figure(&result, &model, s).to_svg())
        .transpose()?;
    let mut staged = vec![
        write_feasibility_h5(
            &a.out,
            &result,
            &model,
            &vehicle_text,
            &a.map.display().to_string(),
        )
        .with_context(|| format!("writing {}", a.out.display()))?,
    ];
    if let Some(v) = &a.vtk {
        staged.push(
            write_feasibility_vti(v, &result, &model)
                .with_context(|| format!("writing {}", v.display()))?,
        );
    }
    if let (Some(p), Some(svg)) = (&a.plot, svg) {
        let mut f =
            AtomicFile::create(p).with_context(|| format!("cannot create {}", p.display()))?;
        std::io::Write::write_all(&mut f, svg.as_bytes())?;
        staged.push(
            f.stage()
                .with_context(|| format!("writing {}", p.display()))?,
        );
    }
    commit_all(staged)?;
    let s = summary(&result, &model, plane);
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "command": "feasibility", "map": a.map, "vehicle": a.vehicle, "out": a.out,
                "vtk": a.vtk, "plot": a.plot, "moment_max_Am2": a.moment_max,
                "tilt_max_deg": a.tilt_max_deg, "drift_max_m_s": a.drift_max,
                "yaw_deg": a.yaw_deg, "channel_names": model.channels(), "summary": s,
            }))?
        );
    } else {
        eprintln!(
            "wrote {} (feasible at {:.1} % of the points; {:.1} % ignoring sway drift)",
            a.out.display(),
            100.0 * s["feasible_fraction"].as_f64().unwrap_or(f64::NAN),
            100.0
                * s["feasible_fraction_ignoring_sway"]
                    .as_f64()
                    .unwrap_or(f64::NAN),
        );
    }
    Ok(())
}

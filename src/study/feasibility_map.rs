//! `fluxmap feasibility` as one call ([`run_feasibility`]): the feasibility model of
//! [`crate::blimp::feasibility`] over a field map ([`evaluate_map`]), its summary
//! ([`FeasibilitySummary`]), the plotted plane ([`Slice`]) and the files of
//! `io::files::feasibility_map`.
//!
//! Every input is checked before any output: the vehicle, the model parameters, the map,
//! and the slice against the map's grid. The plot is rendered to memory before the HDF5
//! file is written.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::blimp::feasibility::{
    FeasibilityBatch, FeasibilityError, FeasibilityModel, FeasibilityParams,
};
use crate::field::grid::{Axis, Grid3};
use crate::io::files::feasibility_map::{
    FeasibilityMap, FeasibilityWriteError, write_feasibility_h5, write_feasibility_vti,
};
use crate::io::files::field_map::{FieldMapReadError, FieldMapReader};
use crate::io::files::vehicle_toml::parse_vehicle;
use crate::io::formats::atomic::{CommitError, RunFiles, commit_all};
use crate::io::formats::svg_plot::{PlotError, SVG_ESTIMATE_BYTES};
use crate::io::formats::text_input::{MAX_TEXT_INPUT_BYTES, read_text_input};
use crate::io::formats::toml_diag::TomlError;
use crate::study::field_map::planes_per_slab;
use crate::study::plots::feasibility_slice_figure;

/// Evaluate `model` at every node of `map`, reading a few x-planes at a time;
/// `progress(done, total)` counts nodes.
pub fn evaluate_map(
    map: &FieldMapReader,
    model: &FeasibilityModel,
    progress: &dyn Fn(u64, u64),
) -> Result<FeasibilityMap, FieldMapReadError> {
    let grid = *map.grid();
    let nx = grid.x.n();
    let rows = planes_per_slab(&grid);
    let k = model.channels().len();
    let mut batch = FeasibilityBatch {
        ratio: Vec::with_capacity(grid.len() * k),
        feasible: Vec::with_capacity(grid.len()),
        limiting: Vec::with_capacity(grid.len()),
        moment_limit_am2: Vec::with_capacity(grid.len()),
    };
    for i0 in (0..nx).step_by(rows) {
        let slab = map.read_slab(i0..(i0 + rows).min(nx))?;
        let part = model.evaluate_batch(&slab.b, &slab.g);
        batch.ratio.extend(part.ratio);
        batch.feasible.extend(part.feasible);
        batch.limiting.extend(part.limiting);
        batch.moment_limit_am2.extend(part.moment_limit_am2);
        progress(
            ((i0 + rows).min(nx) * grid.plane_len()) as u64,
            grid.len() as u64,
        );
    }
    Ok(FeasibilityMap { grid, batch })
}

/// A `--slice` that names no plane of the map.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SliceError {
    /// Not of the form `x=V`.
    #[error("--slice `{text}`: expected x=V, y=V or z=V")]
    Syntax {
        /// The argument.
        text: String,
    },
    /// An axis other than x, y, z.
    #[error("--slice `{text}`: unknown axis `{axis}` (x, y or z)")]
    Axis {
        /// The argument.
        text: String,
        /// The axis given.
        axis: String,
    },
    /// V is not a finite number.
    #[error("--slice `{text}`: `{value}` is not a finite number")]
    Value {
        /// The argument.
        text: String,
        /// The value given.
        value: String,
    },
    /// V lies more than half a spacing outside the grid.
    #[error(
        "--slice {axis}={value_m} m lies outside the map ({axis} from {start_m} to {stop_m} m)"
    )]
    Outside {
        /// `x`, `y` or `z`.
        axis: &'static str,
        /// The value (m).
        value_m: f64,
        /// First grid coordinate (m).
        start_m: f64,
        /// Last grid coordinate (m).
        stop_m: f64,
    },
}

/// Axis names by index.
const AXES: [&str; 3] = ["x", "y", "z"];

/// A grid plane: the normal axis (0 = x, 1 = y, 2 = z), its index and its coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slice {
    /// The normal axis.
    pub axis: usize,
    /// The plane's index along it.
    pub index: usize,
    /// The plane's coordinate (m).
    pub value_m: f64,
}

impl Slice {
    /// The grid plane nearest to `text` = `x=V`, `y=V` or `z=V` (m), refusing values beyond
    /// half a spacing outside the grid.
    pub fn select(text: &str, grid: &Grid3) -> Result<Slice, SliceError> {
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| SliceError::Syntax { text: text.into() })?;
        let axis = AXES
            .iter()
            .position(|a| *a == name.trim())
            .ok_or_else(|| SliceError::Axis {
                text: text.into(),
                axis: name.trim().into(),
            })?;
        let v: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| SliceError::Value {
                text: text.into(),
                value: value.into(),
            })?;
        let ax: &Axis = [&grid.x, &grid.y, &grid.z][axis];
        let half = 0.5 * ax.spacing();
        if v < ax.start() - half || v > ax.stop() + half {
            return Err(SliceError::Outside {
                axis: AXES[axis],
                value_m: v,
                start_m: ax.start(),
                stop_m: ax.stop(),
            });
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

    /// `x`, `y` or `z`.
    pub fn axis_name(&self) -> &'static str {
        AXES[self.axis]
    }
}

/// One channel over the map.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChannelSummary {
    /// Largest finite ratio (−∞, written as `null`, when none is finite).
    pub max_ratio: f64,
    /// Where it is (m).
    pub at_m: [f64; 3],
    /// Infeasible points this channel limits.
    pub limits_infeasible_points: usize,
}

/// The point of the largest finite ratio over every channel.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WorstPoint {
    /// Where it is (m).
    pub at_m: [f64; 3],
    /// The ratio.
    pub ratio: f64,
    /// The limiting channel there.
    pub channel: String,
}

/// Quantiles of the tolerable moment magnitude over the points where it is defined (A·m²).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MomentLimits {
    /// Smallest.
    pub min: Option<f64>,
    /// 10th percentile.
    pub p10: Option<f64>,
    /// Median.
    pub median: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
    /// Where the largest is (m).
    pub max_at_m: Option<[f64; 3]>,
}

/// The plotted plane.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SliceSummary {
    /// `x`, `y` or `z`.
    pub axis: &'static str,
    /// The plane's coordinate (m).
    pub value_m: f64,
    /// Fraction of the plane's points that are feasible.
    pub feasible_fraction: f64,
}

/// What `fluxmap feasibility` reports (the `summary` of its JSON).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FeasibilitySummary {
    /// Grid points.
    pub points: usize,
    /// Feasible points.
    pub feasible_points: usize,
    /// Their fraction (on a uniform grid the volume fraction up to boundary weights).
    pub feasible_fraction: f64,
    /// The fraction feasible in every channel but the last (sway drift).
    pub feasible_fraction_ignoring_sway: f64,
    /// The largest finite ratio, if any.
    pub worst_point: Option<WorstPoint>,
    /// Per channel, by name.
    pub channels: BTreeMap<String, ChannelSummary>,
    /// The tolerable moment magnitude.
    #[serde(rename = "moment_limit_Am2")]
    pub moment_limit_am2: MomentLimits,
    /// The model's capacity per channel.
    pub capacities: Vec<f64>,
    /// The model's hover trim per channel.
    pub trim: Vec<f64>,
    /// The plotted plane, if any.
    pub slice: Option<SliceSummary>,
}

/// Fraction of the points where every channel but `skip` is finite and ≤ 1.
fn fraction_without(b: &FeasibilityBatch, k: usize, skip: usize) -> f64 {
    let ok = b
        .ratio
        .chunks(k)
        .filter(|c| {
            c.iter()
                .enumerate()
                .all(|(i, v)| i == skip || (v.is_finite() && *v <= 1.0))
        })
        .count();
    ok as f64 / b.feasible.len() as f64
}

impl FeasibilitySummary {
    /// The summary of `r`, evaluated with `model`, with the fraction of plane `s`.
    pub fn of(r: &FeasibilityMap, model: &FeasibilityModel, s: Option<Slice>) -> Self {
        let b = &r.batch;
        let k = model.channels().len();
        let n = b.feasible.len();
        let point = |p: usize| {
            let (i, j, l) = r.grid.unravel(p);
            let x = r.grid.point(i, j, l);
            [x.x, x.y, x.z]
        };
        let mut channels = BTreeMap::new();
        for (c, name) in model.channels().iter().enumerate() {
            let (p, v) = (0..n)
                .map(|p| (p, b.ratio[p * k + c]))
                .filter(|(_, v)| v.is_finite())
                .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
            let limits = (0..n)
                .filter(|&p| !b.feasible[p] && b.limiting[p] as usize == c)
                .count();
            channels.insert(
                name.clone(),
                ChannelSummary {
                    max_ratio: v,
                    at_m: point(p),
                    limits_infeasible_points: limits,
                },
            );
        }
        let max_of = |p: usize| b.ratio[p * k + b.limiting[p] as usize];
        let worst = (0..n)
            .filter(|&p| max_of(p).is_finite())
            .max_by(|&a, &b| max_of(a).total_cmp(&max_of(b)));
        let feasible = b.feasible.iter().filter(|&&f| f).count();
        let mut limits: Vec<f64> = b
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
            .filter(|&p| !b.moment_limit_am2[p].is_nan())
            .max_by(|&x, &y| b.moment_limit_am2[x].total_cmp(&b.moment_limit_am2[y]));
        let slice = s.map(|s| {
            let pts: Vec<usize> = (0..n)
                .filter(|&p| {
                    let (i, j, l) = r.grid.unravel(p);
                    [i, j, l][s.axis] == s.index
                })
                .collect();
            let ok = pts.iter().filter(|&&p| b.feasible[p]).count();
            SliceSummary {
                axis: s.axis_name(),
                value_m: s.value_m,
                feasible_fraction: ok as f64 / pts.len() as f64,
            }
        });
        FeasibilitySummary {
            points: n,
            feasible_points: feasible,
            feasible_fraction: feasible as f64 / n as f64,
            feasible_fraction_ignoring_sway: fraction_without(b, k, k - 1),
            worst_point: worst.map(|p| WorstPoint {
                at_m: point(p),
                ratio: max_of(p),
                channel: model.channels()[b.limiting[p] as usize].clone(),
            }),
            channels,
            moment_limit_am2: MomentLimits {
                min: quantile(0.0),
                p10: quantile(0.1),
                median: quantile(0.5),
                p90: quantile(0.9),
                max: quantile(1.0),
                max_at_m: best.map(point),
            },
            capacities: model.capacities().to_vec(),
            trim: model.trim().to_vec(),
            slice,
        }
    }
}

/// A plane of the map plotted to an SVG file.
#[derive(Debug, Clone)]
pub struct SlicePlot {
    /// The plane, `x=V`, `y=V` or `z=V` (m; the nearest grid plane is used).
    pub slice: String,
    /// The SVG file.
    pub path: PathBuf,
}

/// What to evaluate and where to write it.
#[derive(Debug, Clone)]
pub struct FeasibilityRequest {
    /// The field map (HDF5, SPEC §6).
    pub map: PathBuf,
    /// The vehicle file (TOML).
    pub vehicle: PathBuf,
    /// The model parameters besides the vehicle.
    pub params: FeasibilityParams,
    /// The HDF5 feasibility map.
    pub out: PathBuf,
    /// The VTK ImageData twin.
    pub vtk: Option<PathBuf>,
    /// A plotted plane.
    pub plot: Option<SlicePlot>,
}

/// Why a feasibility run failed; nothing is written then.
#[derive(Debug, thiserror::Error)]
pub enum FeasibilityMapError {
    /// An input is missing, or an output cannot be written or collides with another file.
    #[error(transparent)]
    Files(#[from] CommitError),
    /// The vehicle file cannot be read.
    #[error("cannot read vehicle file {}: {source}", path.display())]
    VehicleIo {
        /// The vehicle file.
        path: PathBuf,
        /// I/O error.
        source: std::io::Error,
    },
    /// The vehicle file is invalid.
    #[error(transparent)]
    Vehicle(#[from] TomlError),
    /// The vehicle or the parameters do not make a model.
    #[error("feasibility model of {}: {source}", vehicle.display())]
    Model {
        /// The vehicle file.
        vehicle: PathBuf,
        /// The model's reason.
        source: FeasibilityError,
    },
    /// The field map is unreadable or not in the SPEC layout.
    #[error("field map {}: {source}", map.display())]
    Map {
        /// The map file.
        map: PathBuf,
        /// The reader's reason.
        source: Box<FieldMapReadError>,
    },
    /// The slice names no plane of the map.
    #[error(transparent)]
    Slice(#[from] SliceError),
    /// An output file could not be written.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The output.
        path: PathBuf,
        /// The writer's reason.
        source: FeasibilityWriteError,
    },
    /// The figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct FeasibilityRun {
    /// The model.
    pub model: FeasibilityModel,
    /// Its results at every node.
    pub map: FeasibilityMap,
    /// The plotted plane, if any.
    pub slice: Option<Slice>,
    /// The summary.
    pub summary: FeasibilitySummary,
}

/// Check the inputs and outputs, build the model, evaluate it over the map
/// (`progress(done, total)` counts nodes) and write the files together.
pub fn run_feasibility(
    req: &FeasibilityRequest,
    progress: &dyn Fn(u64, u64),
) -> Result<FeasibilityRun, FeasibilityMapError> {
    let mut files = RunFiles::new();
    files.input("--map", &req.map)?;
    files.input("--vehicle", &req.vehicle)?;
    let vehicle_text = read_text_input(&req.vehicle, MAX_TEXT_INPUT_BYTES).map_err(|source| {
        FeasibilityMapError::VehicleIo {
            path: req.vehicle.clone(),
            source,
        }
    })?;
    let vehicle = parse_vehicle(&vehicle_text, &req.vehicle.display().to_string())?;
    let model = FeasibilityModel::new(&vehicle, req.params).map_err(|source| {
        FeasibilityMapError::Model {
            vehicle: req.vehicle.clone(),
            source,
        }
    })?;
    let map_err = |source| FeasibilityMapError::Map {
        map: req.map.clone(),
        source: Box::new(source),
    };
    let map = FieldMapReader::open(&req.map).map_err(map_err)?;
    let slice = req
        .plot
        .as_ref()
        .map(|p| Slice::select(&p.slice, map.grid()))
        .transpose()?;
    // Per point: one ratio per channel, the flag, the limiting channel and the limit.
    let per_point = 8 * (model.channels().len() as u64 + 4);
    let points = map.grid().len() as u64;
    files.output("--out", &req.out, points.saturating_mul(per_point))?;
    if let Some(v) = &req.vtk {
        files.output("--vtk", v, points.saturating_mul(per_point))?;
    }
    if let Some(p) = &req.plot {
        files.output("--plot", &p.path, SVG_ESTIMATE_BYTES)?;
    }
    files.check()?;
    let result = evaluate_map(&map, &model, progress).map_err(map_err)?;
    let mut staged = Vec::new();
    if let (Some(p), Some(s)) = (&req.plot, slice) {
        staged.push(feasibility_slice_figure(&result, &model, s).stage(&p.path)?);
    }
    let write_err = |path: &PathBuf| {
        let path = path.clone();
        move |source| FeasibilityMapError::Write { path, source }
    };
    staged.push(
        write_feasibility_h5(
            &req.out,
            &result,
            &model,
            &vehicle_text,
            &req.map.display().to_string(),
        )
        .map_err(write_err(&req.out))?,
    );
    if let Some(v) = &req.vtk {
        staged.push(write_feasibility_vti(v, &result, &model).map_err(write_err(v))?);
    }
    commit_all(staged)?;
    let summary = FeasibilitySummary::of(&result, &model, slice);
    Ok(FeasibilityRun {
        model,
        map: result,
        slice,
        summary,
    })
}

//! `fluxmap feasibility`: where in the map the vehicle's actuators can still hold station
//! against the worst-case magnetic force and torque (model in `blimp::feasibility`, the
//! workflow in `study::feasibility_map`, files in `io::files::feasibility_map`).

use std::path::PathBuf;

use anyhow::Result;
use serde_json::json;

use super::progress::with_progress;
use crate::blimp::feasibility::FeasibilityParams;
use crate::math::Vec3;
use crate::study::feasibility_map::{FeasibilityRequest, SlicePlot, run_feasibility};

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

pub(super) fn feasibility(a: FeasibilityArgs) -> Result<()> {
    let req = FeasibilityRequest {
        map: a.map.clone(),
        vehicle: a.vehicle.clone(),
        params: FeasibilityParams {
            moment_max_am2: a.moment_max,
            fixed_moment_body_am2: a.moment_body.unwrap_or_else(Vec3::zeros),
            tilt_max_rad: a.tilt_max_deg.to_radians(),
            drift_max_m_s: a.drift_max,
            yaw_rad: a.yaw_deg.to_radians(),
        },
        out: a.out.clone(),
        vtk: a.vtk.clone(),
        plot: a
            .plot
            .clone()
            .zip(a.slice.clone())
            .map(|(path, slice)| SlicePlot { slice, path }),
    };
    let run = with_progress("feasibility", |progress| run_feasibility(&req, progress))?;
    let s = &run.summary;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "command": "feasibility", "map": a.map, "vehicle": a.vehicle, "out": a.out,
                "vtk": a.vtk, "plot": a.plot, "moment_max_Am2": a.moment_max,
                "tilt_max_deg": a.tilt_max_deg, "drift_max_m_s": a.drift_max,
                "yaw_deg": a.yaw_deg, "channel_names": run.model.channels(), "summary": s,
            }))?
        );
    } else {
        eprintln!(
            "wrote {} (feasible at {:.1} % of the points; {:.1} % ignoring sway drift)",
            a.out.display(),
            100.0 * s.feasible_fraction,
            100.0 * s.feasible_fraction_ignoring_sway,
        );
    }
    Ok(())
}

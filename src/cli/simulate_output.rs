//! What `fluxmap simulate` writes and prints after a run: the outputs through
//! `study::simulate_output` (time series, extra CSV, SVG figure set, all committed together)
//! and the summary (`--json`, or one line; figures of merit from `study::simulate_summary`).
//! The output names are checked before the run ([`OutputArgs::plan`]) so that an unwritable
//! path or an output over an input fails in milliseconds.

use std::path::PathBuf;

use anyhow::Result;
use serde_json::json;

use super::SVG_ESTIMATE_BYTES;
use crate::io::formats::atomic::RunFiles;
use crate::study::simulate::{Flight, Prepared};
use crate::study::simulate_output::{SimulateOutputs, run_format, write_flight};
use crate::study::simulate_summary::{
    clearance_report_json, clearance_warnings, magnetic_json, thrust_json, tracking_json,
};

/// Output options of `fluxmap simulate`.
#[derive(clap::Args, Debug)]
pub(super) struct OutputArgs {
    /// Output time series: HDF5 when the name ends in .h5 or .hdf5, CSV when it ends in .csv.
    #[arg(long)]
    pub(super) out: PathBuf,
    /// An extra CSV of the same time series (e.g. next to an HDF5 --out).
    #[arg(long)]
    pub(super) csv: Option<PathBuf>,
    /// Directory for the SVG figure set (created if missing; files listed in --json).
    #[arg(long)]
    pub(super) plot: Option<PathBuf>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub(super) json: bool,
}

impl OutputArgs {
    /// Registers the outputs in `files` before the run: the `--out` format, files distinct
    /// from each other and from the inputs, the `--plot` directory holding `figures`, each
    /// output about `estimated_bytes`; then checks that every one can be created.
    pub(super) fn plan(
        &self,
        files: &mut RunFiles,
        figures: &[&str],
        estimated_bytes: u64,
    ) -> Result<()> {
        run_format(&self.out)?;
        files.output("--out", &self.out, estimated_bytes)?;
        if let Some(csv) = &self.csv {
            files.output("--csv", csv, estimated_bytes)?;
        }
        if let Some(dir) = &self.plot {
            files.output_dir("--plot", dir, figures, SVG_ESTIMATE_BYTES)?;
        }
        files.check()?;
        Ok(())
    }

    /// The library's view of the outputs.
    pub(super) fn outputs(&self) -> SimulateOutputs<'_> {
        SimulateOutputs {
            out: &self.out,
            csv: self.csv.as_deref(),
            plot_dir: self.plot.as_deref(),
        }
    }
}

/// Writes every requested output of the run and prints the summary (the flown path's
/// clearance warnings first).
pub(super) fn write_outputs(p: &Prepared, flight: &Flight, args: &OutputArgs) -> Result<()> {
    for w in clearance_warnings("the flown path", &flight.flown_clearance) {
        eprintln!("{w}");
    }
    let plots: Vec<String> = write_flight(p, flight, &args.outputs())?
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    print_summary(p, flight, args, &plots)
}

fn print_summary(p: &Prepared, flight: &Flight, args: &OutputArgs, plots: &[String]) -> Result<()> {
    let (sc, log, flown) = (&p.scenario, &flight.log, &flight.flown_clearance);
    let summary = log.summary();
    let magnetic = magnetic_json(log, &flight.b_cv_fcc);
    let peak: Vec<f64> = ["x", "y", "z"]
        .iter()
        .map(|a| {
            magnetic["peak_torque_body"][a]["torque_nm"]
                .as_f64()
                .unwrap_or(0.0)
        })
        .collect();
    if args.json {
        let j = json!({
            "scenario": p.scenario_path.display().to_string(),
            "vehicle": sc.vehicle_path.display().to_string(),
            "controller": sc.controller,
            "heading": "fixed: Euler angles 0 (level, nose along FCC +z = NED north)",
            "map": p.map_path.as_ref().map(|p| p.display().to_string()),
            "body_moment_am2": sc.body_moment_am2.map(|m| [m.x, m.y, m.z]),
            "motors": sc.motors,
            "thrusters_override": sc.thrusters_override,
            "hold_fcc_m": sc.hold_fcc_m.map(|p| [p.x, p.y, p.z]),
            "route_duration_s": sc.route.duration(),
            "control_period_s": log.control_period_s(),
            "summary": summary,
            "tracking": tracking_json(log),
            "thrust": thrust_json(log, sc.vehicle.thrusters()),
            "magnetic": magnetic,
            "peak_magnetic_torque_body_nm": peak,
            "detector_clearance_m": p.route_clearance.detector.distance_m,
            "detector_clearance_time_s": p.route_clearance.detector.time_s,
            "route_clearance": clearance_report_json(&p.route_clearance),
            "flown_clearance": clearance_report_json(flown),
            "out": args.out.display().to_string(),
            "outputs": {
                "out": args.out.display().to_string(),
                "csv": args.csv.as_ref().map(|p| p.display().to_string()),
                "plots": plots,
            },
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "{} samples over {} s: RMS position error {:.4} m, max {:.4} m, max thrust {:.4} N, \
             saturated {:.1} s, peak magnetic torque body [{:.4e}, {:.4e}, {:.4e}] N·m, flown \
             clearance detector {:.3} m, cavern {:.3} m ({} wall) -> {}",
            summary.samples,
            summary.duration_s,
            summary.rms_position_error_m,
            summary.max_position_error_m,
            summary.max_thrust_n,
            summary.saturation_time_s,
            peak[0],
            peak[1],
            peak[2],
            flown.detector.distance_m,
            flown.cavern.distance_m,
            flown.cavern_wall.name(),
            args.out.display()
        );
    }
    Ok(())
}

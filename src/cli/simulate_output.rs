//! What `fluxmap simulate` writes after a run: the time series (`--out RUN.h5` as HDF5,
//! `io::files::run_h5`; `--out RUN.csv` as CSV, `io::files::run_csv`; `--csv RUN.csv` an
//! extra CSV), the SVG figure set (`--plot DIR`, `study::simulate_plots`) and the summary
//! (`--json`, or one line; figures of merit from `study::simulate_summary`).
//!
//! Every file is first written under a temporary name; they are renamed onto their names
//! only once all of them are complete, so a failing run or a failing figure leaves no
//! output. The output names are checked before the run ([`OutputArgs::plan`]) so that an
//! unwritable path or an output over an input fails in milliseconds.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::SVG_ESTIMATE_BYTES;
use crate::io::files::run_csv::write_run_csv;
use crate::io::files::run_h5::{RunAttributes, RunSeries, write_run_h5};
use crate::io::formats::atomic::{AtomicFile, RunFiles, Staged, TempDir, commit_all};
use crate::io::formats::svg_plot::Figure;
use crate::study::simulate::{Flight, Prepared};
use crate::study::simulate_plots::flight_figures;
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

/// Format of `--out`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Format {
    Hdf5,
    Csv,
}

/// The format `--out` names by its extension (.h5/.hdf5 or .csv), or the error.
pub(super) fn format_of(path: &Path) -> Result<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("h5" | "hdf5") => Ok(Format::Hdf5),
        Some("csv") => Ok(Format::Csv),
        _ => bail!(
            "--out {}: unknown format; the name must end in .h5 or .hdf5 (HDF5) or .csv (CSV)",
            path.display()
        ),
    }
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
        format_of(&self.out)?;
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
}

fn csv_file(path: &Path, flight: &Flight, names: &[String]) -> Result<Staged> {
    let mut f = AtomicFile::create(path).with_context(|| format!("writing {}", path.display()))?;
    write_run_csv(&mut f, &flight.log, names, &flight.b_cv_fcc)
        .with_context(|| format!("writing {}", path.display()))?;
    f.stage()
        .with_context(|| format!("writing {}", path.display()))
}

/// Writes `figures` into `dir` as staged outputs and returns their paths. A missing `dir`
/// is written as a temporary directory renamed into place at the commit, so a failed run
/// leaves neither the figures nor the directory.
pub(super) fn plot_files(
    dir: &Path,
    figures: &[(&str, Figure)],
    staged: &mut Vec<Staged>,
) -> Result<Vec<String>> {
    let mut svgs = Vec::new();
    for (name, fig) in figures {
        let svg = fig.to_svg().with_context(|| format!("figure {name}"))?;
        svgs.push((*name, svg));
    }
    let paths = svgs
        .iter()
        .map(|(n, _)| dir.join(n).display().to_string())
        .collect();
    let ctx = || format!("--plot {}", dir.display());
    if dir.is_dir() {
        for (name, svg) in svgs {
            let path = dir.join(name);
            let mut f =
                AtomicFile::create(&path).with_context(|| format!("writing {}", path.display()))?;
            f.write_all(svg.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            staged.push(
                f.stage()
                    .with_context(|| format!("writing {}", path.display()))?,
            );
        }
    } else {
        let d = TempDir::create(dir).with_context(ctx)?;
        for (name, svg) in svgs {
            d.write_file(name, svg.as_bytes()).with_context(ctx)?;
        }
        staged.push(d.stage().with_context(ctx)?);
    }
    Ok(paths)
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

/// Writes every requested output of the run and prints the summary (the flown path's
/// clearance warnings first).
pub(super) fn write_outputs(p: &Prepared, flight: &Flight, args: &OutputArgs) -> Result<()> {
    for w in clearance_warnings("the flown path", &flight.flown_clearance) {
        eprintln!("{w}");
    }
    let sc = &p.scenario;
    let thrusters = sc.vehicle.thrusters();
    let names: Vec<String> = thrusters.iter().map(|t| t.name.clone()).collect();
    let mut staged = Vec::new();
    match format_of(&args.out)? {
        Format::Csv => staged.push(csv_file(&args.out, flight, &names)?),
        Format::Hdf5 => {
            let attrs = RunAttributes {
                scenario_toml: read_text(&p.scenario_path)?,
                vehicle_toml: read_text(&sc.vehicle_path)?,
                controller: sc.controller.kind().to_string(),
                map: p.map_path.as_ref().map(|p| p.display().to_string()),
                body_moment_am2: sc.body_moment_am2,
            };
            let max: Vec<f64> = thrusters.iter().map(|t| t.max_thrust_n).collect();
            let series = RunSeries {
                log: &flight.log,
                thruster_names: &names,
                max_thrust_n: &max,
                b_cv_fcc: &flight.b_cv_fcc,
            };
            let w = write_run_h5(&args.out, &series, &attrs)
                .with_context(|| format!("writing {}", args.out.display()))?;
            staged.push(
                w.stage()
                    .with_context(|| format!("writing {}", args.out.display()))?,
            );
        }
    }
    if let Some(csv) = &args.csv {
        staged.push(csv_file(csv, flight, &names)?);
    }
    let mut plots = Vec::new();
    if let Some(dir) = &args.plot {
        plots = plot_files(dir, &flight_figures(p, flight), &mut staged)?;
    }
    commit_all(staged)?;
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

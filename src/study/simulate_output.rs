//! The outputs of a scenario flight or Monte-Carlo study, written together: the time series
//! (HDF5 `io::files::run_h5` or CSV `io::files::run_csv`, plus an optional extra CSV) or the
//! percentile bands (`io::files::bands`), and the SVG figures in a directory
//! ([`crate::study::simulate_plots`]). Every file is staged under a temporary name and all
//! are renamed together, so a failure leaves no output.

use std::path::{Path, PathBuf};

use super::simulate::{Flight, MonteCarloRun, Prepared};
use super::simulate_plots::{MONTE_CARLO_FIGURE, bands_figure, flight_figures};
use crate::io::files::bands::{write_bands_csv, write_bands_h5};
use crate::io::files::run_csv::write_run_csv;
use crate::io::files::run_h5::{RunAttributes, RunH5Error, RunSeries, write_run_h5};
use crate::io::formats::atomic::{AtomicFile, CommitError, Staged, commit_all};
use crate::io::formats::h5write::H5WriteError;
use crate::io::formats::svg_plot::{PlotError, stage_figure_dir};
use crate::io::formats::text_input::{MAX_TEXT_INPUT_BYTES, read_text_input};

/// The file format of a time-series or bands output, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunFormat {
    /// `.h5` or `.hdf5`.
    Hdf5,
    /// `.csv`.
    Csv,
}

/// Where the outputs of a flight or study go.
#[derive(Debug, Clone, Copy)]
pub struct SimulateOutputs<'a> {
    /// The time series (one flight) or the bands (a study); format by [`run_format`].
    pub out: &'a Path,
    /// An extra CSV of a flight's time series.
    pub csv: Option<&'a Path>,
    /// Directory of the SVG figures (created at the commit if missing).
    pub plot_dir: Option<&'a Path>,
}

/// Why the outputs could not be written (nothing is).
#[derive(Debug, thiserror::Error)]
pub enum SimulateOutputError {
    /// The output's extension names no format.
    #[error(
        "--out {}: unknown format; the name must end in .h5 or .hdf5 (HDF5) or .csv (CSV)",
        path.display()
    )]
    UnknownFormat {
        /// The output.
        path: PathBuf,
    },
    /// An extra CSV was asked of a Monte-Carlo study.
    #[error("--csv is for single runs; with --monte-carlo, --out is the bands file")]
    CsvWithMonteCarlo,
    /// An input stored in the output (scenario, vehicle) could not be read again.
    #[error("reading {}: {source}", path.display())]
    Read {
        /// The input.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A text output could not be written.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The output.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The run HDF5 file could not be written.
    #[error("writing {}: {source}", path.display())]
    RunH5 {
        /// The output.
        path: PathBuf,
        /// Why.
        source: Box<RunH5Error>,
    },
    /// The bands HDF5 file could not be written.
    #[error("writing {}: {source}", path.display())]
    BandsH5 {
        /// The output.
        path: PathBuf,
        /// Why.
        source: H5WriteError,
    },
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The outputs could not be committed.
    #[error(transparent)]
    Commit(#[from] CommitError),
}

/// The format `path` names by its extension (`.h5`/`.hdf5` or `.csv`, any case).
pub fn run_format(path: &Path) -> Result<RunFormat, SimulateOutputError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("h5" | "hdf5") => Ok(RunFormat::Hdf5),
        Some("csv") => Ok(RunFormat::Csv),
        _ => Err(SimulateOutputError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

fn read(path: &Path) -> Result<String, SimulateOutputError> {
    read_text_input(path, MAX_TEXT_INPUT_BYTES).map_err(|source| SimulateOutputError::Read {
        path: path.to_path_buf(),
        source,
    })
}

fn write_err(path: &Path) -> impl FnOnce(std::io::Error) -> SimulateOutputError + '_ {
    move |source| SimulateOutputError::Write {
        path: path.to_path_buf(),
        source,
    }
}

fn csv_file(path: &Path, flight: &Flight, names: &[String]) -> Result<Staged, SimulateOutputError> {
    let mut f = AtomicFile::create(path).map_err(write_err(path))?;
    write_run_csv(&mut f, &flight.log, names, &flight.b_cv_fcc).map_err(write_err(path))?;
    f.stage().map_err(write_err(path))
}

/// Writes a flight's outputs (`o.out`, `o.csv`, the figure set in `o.plot_dir`) together;
/// returns the figures' paths.
pub fn write_flight(
    p: &Prepared,
    flight: &Flight,
    o: &SimulateOutputs,
) -> Result<Vec<PathBuf>, SimulateOutputError> {
    let sc = &p.scenario;
    let thrusters = sc.vehicle.thrusters();
    let names: Vec<String> = thrusters.iter().map(|t| t.name.clone()).collect();
    let mut staged = Vec::new();
    match run_format(o.out)? {
        RunFormat::Csv => staged.push(csv_file(o.out, flight, &names)?),
        RunFormat::Hdf5 => {
            let attrs = RunAttributes {
                scenario_toml: read(&p.scenario_path)?,
                vehicle_toml: read(&sc.vehicle_path)?,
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
            let h5_err = |source| SimulateOutputError::RunH5 {
                path: o.out.to_path_buf(),
                source: Box::new(source),
            };
            let w = write_run_h5(o.out, &series, &attrs).map_err(h5_err)?;
            staged.push(w.stage().map_err(|e| h5_err(RunH5Error::from(e)))?);
        }
    }
    if let Some(csv) = o.csv {
        staged.push(csv_file(csv, flight, &names)?);
    }
    let mut plots = Vec::new();
    if let Some(dir) = o.plot_dir {
        let (files, paths) = stage_figure_dir(dir, &flight_figures(p, flight))?;
        staged.extend(files);
        plots = paths;
    }
    commit_all(staged)?;
    Ok(plots)
}

/// Writes a Monte-Carlo study's bands (`o.out`) and its bands figure (in `o.plot_dir`)
/// together; returns the figure's path.
pub fn write_monte_carlo(
    p: &Prepared,
    run: &MonteCarloRun,
    o: &SimulateOutputs,
) -> Result<Option<PathBuf>, SimulateOutputError> {
    if o.csv.is_some() {
        return Err(SimulateOutputError::CsvWithMonteCarlo);
    }
    let report = &run.report;
    let mut staged = Vec::new();
    match run_format(o.out)? {
        RunFormat::Csv => {
            let mut f = AtomicFile::create(o.out).map_err(write_err(o.out))?;
            write_bands_csv(&mut f, report).map_err(write_err(o.out))?;
            staged.push(f.stage().map_err(write_err(o.out))?);
        }
        RunFormat::Hdf5 => {
            let h5_err = |source| SimulateOutputError::BandsH5 {
                path: o.out.to_path_buf(),
                source,
            };
            let w = write_bands_h5(o.out, report, read(&p.scenario_path)?).map_err(h5_err)?;
            staged.push(w.stage().map_err(h5_err)?);
        }
    }
    let mut plot = None;
    if let Some(dir) = o.plot_dir {
        let fig = bands_figure(&p.scenario_path.display().to_string(), report);
        let (files, mut paths) = stage_figure_dir(dir, &[(MONTE_CARLO_FIGURE, fig)])?;
        staged.extend(files);
        plot = paths.pop();
    }
    commit_all(staged)?;
    Ok(plot)
}

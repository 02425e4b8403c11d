//! The `fluxmap simulate` workflow: a blimp scenario flown in closed loop, once or as a
//! Monte-Carlo study, minus argument parsing, printing and writing.
//!
//! [`prepare`] reads and checks everything that can fail on the input before any run: the
//! scenario and vehicle files, the memory the run needs, the route's clearance from the
//! detector envelope (an error) and the cavern walls (warnings; at the control instants,
//! level attitude, nose along FCC z), the field map and its coverage of the route (with the
//! load's reach as margin), that a load has a map and a map a load, and that the autopilot
//! can be built for the vehicle. Then [`Prepared::fly`] runs once (the time series, B at the
//! CV and the flown path's clearance) or [`Prepared::monte_carlo`] runs a study (bands).
//! The run's files are in `io::files::{run_csv, run_h5, bands}`, its figures in
//! [`super::simulate_plots`], its JSON figures of merit in [`super::simulate_summary`].

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::simulate_summary::clearance_warnings;
use crate::blimp::collision::{
    BlimpHull, Cavern, ClearanceReport, CollisionError, DetectorEnvelope, PathPose, Scene,
};
use crate::blimp::magnetic::{MagneticError, MagneticLoad, check_map_covers, position_fcc};
use crate::blimp::route::{route_poses, route_poses_estimate_bytes};
use crate::blimp::scenario::{ControllerBuildError, Scenario, fly, monte_carlo};
use crate::blimp::sim::SimError;
use crate::blimp::sim::log::SimLog;
use crate::blimp::sim::monte_carlo::{MonteCarloError, MonteCarloReport};
use crate::blimp::sim::runner::control_steps;
use crate::blimp::trajectory::TrajectoryError;
use crate::field::disturbance::body_to_fcc;
use crate::field::interp::{FieldMap, FieldMapError};
use crate::io::files::field_map::{FieldMapReadError, read_field_map};
use crate::io::files::scenario_toml::load_scenario;
use crate::io::formats::atomic::{CommitError, RunFiles};
use crate::io::formats::toml_diag::TomlError;
use crate::math::budget::{BudgetError, MemoryBudget};
use crate::math::{FieldSource, Vec3};

/// What to simulate.
#[derive(Debug, Clone, Copy)]
pub struct SimulateRequest<'a> {
    /// The scenario file (TOML).
    pub scenario_path: &'a Path,
    /// A field map overriding the scenario's `disturbance.map` (the command's `--map`).
    pub map_override: Option<&'a Path>,
    /// The number of Monte-Carlo cases, for a study instead of one run (sizes the memory
    /// check).
    pub monte_carlo_cases: Option<usize>,
}

/// Why a scenario could not be simulated. The messages name the file and, through the
/// parsers' errors, the line and key.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// An input file is missing or unreadable (or is also an output).
    #[error(transparent)]
    Files(#[from] CommitError),
    /// The scenario or vehicle file is invalid.
    #[error(transparent)]
    Scenario(#[from] Box<TomlError>),
    /// The run would not fit the memory budget.
    #[error(transparent)]
    Memory(#[from] BudgetError),
    /// The route's control instants or poses cannot be sampled.
    #[error(transparent)]
    Sampling(#[from] SimError),
    /// The route cannot be sampled into poses.
    #[error(transparent)]
    Route(#[from] TrajectoryError),
    /// The detector, cavern or hull is invalid.
    #[error(transparent)]
    Scene(#[from] CollisionError),
    /// The route hits the detector envelope.
    #[error("scenario {}", path.display())]
    Clearance {
        /// Scenario file.
        path: PathBuf,
        /// Where and how deep.
        source: CollisionError,
    },
    /// The field map cannot be read.
    #[error("reading field map {}", path.display())]
    ReadMap {
        /// Map file.
        path: PathBuf,
        /// The reader's error.
        source: Box<FieldMapReadError>,
    },
    /// The field map's data make no map.
    #[error("field map {}", path.display())]
    InvalidMap {
        /// Map file.
        path: PathBuf,
        /// Why.
        source: FieldMapError,
    },
    /// The field map does not cover the route (with the load's reach).
    #[error("field map {}", path.display())]
    MapCoverage {
        /// Map file.
        path: PathBuf,
        /// The first point outside.
        source: MagneticError,
    },
    /// A magnetic load without a field map to act in.
    #[error(
        "scenario {}: the disturbance (body_moment_am2 or motors) needs a field map \
         (disturbance.map or --map)",
        path.display()
    )]
    LoadWithoutMap {
        /// Scenario file.
        path: PathBuf,
    },
    /// A field map without a load.
    #[error(
        "scenario {}: a field map is given but no disturbance.body_moment_am2 or motors",
        path.display()
    )]
    MapWithoutLoad {
        /// Scenario file.
        path: PathBuf,
    },
    /// The autopilot cannot fly the vehicle.
    #[error(
        "scenario {}: the {controller} controller for vehicle {}",
        path.display(),
        vehicle.display()
    )]
    Controller {
        /// Scenario file.
        path: PathBuf,
        /// The controller's kind.
        controller: &'static str,
        /// Vehicle file.
        vehicle: PathBuf,
        /// Why.
        source: Box<ControllerBuildError>,
    },
    /// The run failed (tumble, left the map, diverged, …).
    #[error("flying scenario {}", path.display())]
    Fly {
        /// Scenario file.
        path: PathBuf,
        /// The simulation's error, with its time.
        source: SimError,
    },
    /// The flown path's clearance cannot be evaluated.
    #[error("the flown path")]
    FlownClearance(#[source] CollisionError),
    /// The Monte-Carlo study cannot run.
    #[error(transparent)]
    MonteCarlo(#[from] MonteCarloError),
    /// Every Monte-Carlo run failed.
    #[error("all {cases} Monte-Carlo runs failed (first: {first}); nothing written")]
    AllRunsFailed {
        /// Cases run.
        cases: usize,
        /// The first failure's message.
        first: String,
    },
}

impl From<TomlError> for SimulateError {
    fn from(e: TomlError) -> Self {
        SimulateError::Scenario(Box::new(e))
    }
}

/// A scenario with its inputs read and checked, ready to fly.
#[derive(Debug)]
pub struct Prepared {
    /// The scenario file.
    pub scenario_path: PathBuf,
    /// The scenario (vehicle, controller, load, route).
    pub scenario: Scenario,
    /// The field map file (the override, else the scenario's), if any.
    pub map_path: Option<PathBuf>,
    /// The field map, covering the route.
    pub map: Option<FieldMap>,
    /// The magnetic load, if any (with a map).
    pub load: Option<MagneticLoad>,
    /// Detector, cavern and the vehicle's hull.
    pub scene: Scene,
    /// The planned route's clearance.
    pub route_clearance: ClearanceReport,
}

/// One flight and what is derived from it.
#[derive(Debug)]
pub struct Flight {
    /// The time series.
    pub log: SimLog,
    /// B at the CV per sample (FCC, T; zeros without a map).
    pub b_cv_fcc: Vec<Vec3>,
    /// The flown poses, at the logged attitude.
    pub flown: Vec<PathPose>,
    /// The flown path's clearance.
    pub flown_clearance: ClearanceReport,
}

/// A Monte-Carlo study and its wall time.
#[derive(Debug)]
pub struct MonteCarloRun {
    /// Bands, per-run summaries and failures (at least one run succeeded).
    pub report: MonteCarloReport,
    /// Wall time of the runs (s).
    pub wall_s: f64,
}

/// Refuses a run whose route poses and log (or Monte-Carlo results) exceed the memory
/// budget, before anything is sampled.
fn check_memory(sc: &Scenario, monte_carlo: Option<usize>) -> Result<(), SimulateError> {
    let samples = control_steps(sc.route.duration(), sc.dt_s)? + 1;
    let thrusters = sc.vehicle.thrusters().len();
    let budget = MemoryBudget::global();
    let route = route_poses_estimate_bytes(samples);
    match monte_carlo {
        Some(cases) => {
            let bytes = sc.monte_carlo.spec(cases).estimate_bytes(
                samples,
                thrusters,
                rayon::current_num_threads(),
            );
            budget.check(
                &format!("{cases} Monte-Carlo runs of {samples} samples"),
                bytes.saturating_add(route),
                "`--monte-carlo` (or the route's `duration_s` / `dt_s`)",
            )?
        }
        None => budget.check(
            &format!("the run's time series ({samples} samples)"),
            SimLog::estimate_bytes(samples, thrusters).saturating_add(route),
            "the route's `duration_s` and `dt_s`",
        )?,
    }
    Ok(())
}

/// Reads and checks the inputs of `request` (see the module docs), registering them in
/// `files` (so that no output may overwrite them). The route's clearance warnings are
/// handed to `warn` as they arise, before any later check can fail.
pub fn prepare(
    request: &SimulateRequest,
    files: &mut RunFiles,
    warn: &mut dyn FnMut(&str),
) -> Result<Prepared, SimulateError> {
    let path = request.scenario_path;
    files.input("scenario", path)?;
    let sc = load_scenario(path)?;
    files.input(
        &format!("`vehicle` in {}", path.display()),
        &sc.vehicle_path,
    )?;
    let map_path = request
        .map_override
        .map(Path::to_path_buf)
        .or(sc.map_path.clone());
    if let Some(m) = &map_path {
        let label = match request.map_override {
            Some(_) => "--map".to_string(),
            None => format!("`disturbance.map` in {}", path.display()),
        };
        files.input(&label, m)?;
    }
    let p = sc.vehicle.params();
    let scene = Scene::new(
        DetectorEnvelope::default(),
        Cavern::default(),
        BlimpHull {
            semi_major_m: p.hull_semi_major_m,
            semi_minor_m: p.hull_semi_minor_m,
        },
    )?;
    check_memory(&sc, request.monte_carlo_cases)?;
    let poses = route_poses(&sc.route, sc.dt_s, body_to_fcc(0.0, 0.0, 0.0))?;
    let route_clearance = scene
        .check_path(&poses)
        .map_err(|source| SimulateError::Clearance {
            path: path.to_path_buf(),
            source,
        })?;
    for w in clearance_warnings("the planned route", &route_clearance) {
        warn(&w);
    }
    let load = sc.magnetic_load();
    let map = match &map_path {
        Some(m) => {
            let map = read_field_map(m)
                .map_err(|e| SimulateError::ReadMap {
                    path: m.clone(),
                    source: Box::new(e),
                })?
                .into_field_map()
                .map_err(|source| SimulateError::InvalidMap {
                    path: m.clone(),
                    source,
                })?;
            let samples: Vec<(f64, Vec3)> =
                poses.iter().map(|p| (p.time_s, p.position_fcc)).collect();
            let margin = load.as_ref().map_or(0.0, MagneticLoad::reach_m);
            check_map_covers(&map, &samples, margin).map_err(|source| {
                SimulateError::MapCoverage {
                    path: m.clone(),
                    source,
                }
            })?;
            Some(map)
        }
        None => None,
    };
    match (&load, &map) {
        (Some(_), None) => {
            return Err(SimulateError::LoadWithoutMap {
                path: path.to_path_buf(),
            });
        }
        (None, Some(_)) => {
            return Err(SimulateError::MapWithoutLoad {
                path: path.to_path_buf(),
            });
        }
        _ => {}
    }
    // Built once here so that a vehicle the autopilot cannot fly (a thruster it needs is
    // missing) is refused naming both files, before any run.
    sc.controller
        .build(&sc.vehicle, sc.dt_s)
        .map_err(|e| SimulateError::Controller {
            path: path.to_path_buf(),
            controller: sc.controller.kind(),
            vehicle: sc.vehicle_path.clone(),
            source: Box::new(e),
        })?;
    Ok(Prepared {
        scenario_path: path.to_path_buf(),
        scenario: sc,
        map_path,
        map,
        load,
        scene,
        route_clearance,
    })
}

impl Prepared {
    /// Samples of one run's time series (control instants, both ends).
    pub fn samples(&self) -> u64 {
        let sc = &self.scenario;
        (sc.route.duration() / sc.dt_s).ceil().max(0.0) as u64 + 1
    }

    /// One run of the nominal vehicle, with B at the CV along the flown path and the flown
    /// path's clearance.
    pub fn fly(&self) -> Result<Flight, SimulateError> {
        let log = fly(&self.scenario, self.load.as_ref(), self.map.as_ref()).map_err(|source| {
            SimulateError::Fly {
                path: self.scenario_path.clone(),
                source,
            }
        })?;
        let b_cv_fcc: Vec<Vec3> = match &self.map {
            Some(m) => {
                let pts: Vec<Vec3> = log.eta.iter().map(position_fcc).collect();
                m.field_and_jacobian(&pts).iter().map(|s| s.b).collect()
            }
            None => vec![Vec3::zeros(); log.len()],
        };
        let flown: Vec<PathPose> = (0..log.len())
            .map(|k| PathPose::from_eta(log.t[k], &log.eta[k]))
            .collect();
        let flown_clearance = self
            .scene
            .clearance(&flown)
            .map_err(SimulateError::FlownClearance)?;
        Ok(Flight {
            log,
            b_cv_fcc,
            flown,
            flown_clearance,
        })
    }

    /// `cases` runs drawn per the scenario's Monte-Carlo settings, on the rayon pool; an
    /// error when every run fails.
    pub fn monte_carlo(&self, cases: usize) -> Result<MonteCarloRun, SimulateError> {
        let start = Instant::now();
        let report = monte_carlo(&self.scenario, self.load.as_ref(), self.map.as_ref(), cases)?;
        let wall_s = start.elapsed().as_secs_f64();
        if report.runs.is_empty() {
            let first = report.failures.first().map_or("", |f| f.message.as_str());
            return Err(SimulateError::AllRunsFailed {
                cases,
                first: first.to_string(),
            });
        }
        Ok(MonteCarloRun { report, wall_s })
    }
}

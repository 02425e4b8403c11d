//! `fluxmap simulate SCENARIO.toml`: one closed-loop run of the blimp along an LSPB route,
//! optionally in the field of a map (the work is in `blimp::sim`, `blimp::collision` and
//! `blimp::magnetic`; this file wires them together, `simulate_output` writes the results).
//!
//! Everything that can fail on the input is checked before the run and before any output:
//! the scenario and vehicle files, the route's clearance from the detector envelope (at the
//! control instants, level attitude, nose along FCC z) and the map's coverage of the route.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use super::simulate_mc::{MONTE_CARLO_FIGURE, monte_carlo};
use super::simulate_output::{
    OutputArgs, RunContext, controller_name, warn_clearance, write_outputs,
};
use super::simulate_plots::RUN_FIGURE_NAMES;
use crate::blimp::Vec6;
use crate::blimp::collision::{BlimpHull, Cavern, DetectorEnvelope, Scene};
use crate::blimp::control::computed_torque::ComputedTorqueGains;
use crate::blimp::dynamics::euler_state;
use crate::blimp::magnetic::{MagneticLoad, MapDisturbance, check_map_covers};
use crate::blimp::route::{level_reference, route_poses, route_poses_estimate_bytes};
use crate::blimp::sim::ct_autopilot::ComputedTorqueAutopilot;
use crate::blimp::sim::log::{SimLog, Summary};
use crate::blimp::sim::lqr_autopilot::LqrAutopilot;
use crate::blimp::sim::monte_carlo::MonteCarloSpec;
use crate::blimp::sim::pid_autopilot::{PidAutopilot, PidAutopilotConfig};
use crate::blimp::sim::runner::{Runner, SimConfig, control_steps};
use crate::blimp::sim::station_autopilot::StationAutopilot;
use crate::blimp::sim::{Controller, NoDisturbance, SimError};
use crate::blimp::vehicle::Vehicle;
use crate::field::disturbance::body_to_fcc;
use crate::field::interp::FieldMap;
use crate::io::files::field_map::read_field_map;
use crate::io::files::scenario_toml::{ControllerSpec, Scenario, load_scenario};
use crate::io::formats::atomic::RunFiles;
use crate::math::Vec3;
use crate::math::budget::MemoryBudget;

/// Arguments of `fluxmap simulate`.
#[derive(clap::Args, Debug)]
pub(super) struct SimulateArgs {
    /// Scenario file (TOML, see scenarios/pid-400s-lifted.toml).
    scenario: PathBuf,
    /// Field map (HDF5), overriding the scenario's `disturbance.map`.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Run N Monte-Carlo cases drawn per the scenario's `[monte_carlo]` table (in parallel)
    /// and write percentile bands instead of one time series.
    #[arg(long, value_name = "N")]
    monte_carlo: Option<usize>,
    /// Outputs: time series (or bands), figures, summary.
    #[command(flatten)]
    output: OutputArgs,
}

/// The scenario's autopilot for `vehicle` at the scenario's control period.
fn controller(sc: &Scenario, vehicle: &Vehicle) -> Result<Box<dyn Controller>> {
    Ok(match sc.controller {
        ControllerSpec::Pid => {
            let mut config = PidAutopilotConfig::thesis_for(vehicle)?;
            config.sample_time_s = sc.dt_s;
            Box::new(PidAutopilot::new(vehicle, config)?)
        }
        ControllerSpec::ComputedTorque {
            kp_per_s2,
            kd_per_s,
            feed_forward,
            allocation_weights,
        } => Box::new(ComputedTorqueAutopilot::with_task_weights(
            vehicle,
            ComputedTorqueGains::new(kp_per_s2, kd_per_s)?,
            feed_forward,
            Vec6::from(allocation_weights),
        )?),
        ControllerSpec::Lqr(settings) => Box::new(LqrAutopilot::new(vehicle, &settings, sc.dt_s)?),
        ControllerSpec::StationKeeping(settings) => {
            Box::new(StationAutopilot::new(vehicle, &settings, sc.dt_s)?)
        }
    })
}

/// How far the load's dipoles sit from the CV (m): the map must cover the route this much
/// beyond it on every axis.
fn load_reach_m(load: &MagneticLoad) -> f64 {
    match load {
        MagneticLoad::BodyMoment(_) => 0.0,
        MagneticLoad::Motors(motors) => motors
            .iter()
            .map(|m| m.position_body_m().norm())
            .fold(0.0, f64::max),
    }
}

/// One closed-loop run of the scenario's route into `log`: the scenario's controller, built
/// for the nominal `sc.vehicle`, flies the `plant` (which may differ, e.g. drawn by Monte
/// Carlo) from rest on the route's start, under the magnetic `load` in `map` (both or
/// neither; the map must cover the path, which this checks at every evaluation). The
/// scenario's rotor angle and rate drive the motors of a per-motor load. With feed-forward,
/// computed torque cancels the same wrench at the control instant.
pub(super) fn fly_into(
    sc: &Scenario,
    plant: &Vehicle,
    load: Option<&MagneticLoad>,
    map: Option<&FieldMap>,
    log: &mut SimLog,
) -> Result<Summary, SimError> {
    let mut autopilot = controller(sc, &sc.vehicle).map_err(|e| SimError::Config {
        what: "controller",
        reason: format!("{e:#}"),
    })?;
    let mut config = SimConfig::ten_hz(sc.route.duration());
    config.control_period_s = sc.dt_s;
    let mut runner = Runner::new(plant, config)?.with_attitude(sc.attitude);
    let reference = level_reference(&sc.route);
    let d0 = reference(0.0);
    let x0 = euler_state(&d0.eta, &Vec6::zeros());
    match (load, map) {
        (Some(load), Some(map)) => {
            let (angle, rate) = sc
                .motors
                .map_or((0.0, 0.0), |m| (m.rotor_angle_rad, m.rotor_rate_rad_s));
            let dist = MapDisturbance::new(load, map).with_rotors(angle, rate);
            runner.run_into(&x0, &reference, autopilot.as_mut(), &dist, log)
        }
        _ => runner.run_into(&x0, &reference, autopilot.as_mut(), &NoDisturbance, log),
    }
}

/// Refuses a run whose route poses and log (or Monte-Carlo results) exceed the memory
/// budget, before anything is sampled.
fn check_memory(sc: &Scenario, monte_carlo: Option<usize>) -> Result<()> {
    let samples = control_steps(sc.route.duration(), sc.dt_s)? + 1;
    let thrusters = sc.vehicle.thrusters().len();
    let budget = MemoryBudget::global();
    let route = route_poses_estimate_bytes(samples);
    match monte_carlo {
        Some(cases) => {
            let spec = MonteCarloSpec {
                cases,
                percentiles: sc.monte_carlo.percentiles.clone(),
                ..MonteCarloSpec::new(sc.monte_carlo.params, cases, sc.monte_carlo.seed)
            };
            let bytes = spec.estimate_bytes(samples, thrusters, rayon::current_num_threads());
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

pub(super) fn simulate(a: SimulateArgs) -> Result<()> {
    let mut files = RunFiles::new();
    files.input("scenario", &a.scenario)?;
    let sc = load_scenario(&a.scenario)?;
    files.input(
        &format!("`vehicle` in {}", a.scenario.display()),
        &sc.vehicle_path,
    )?;
    let map_path = a.map.clone().or(sc.map_path.clone());
    if let Some(m) = &map_path {
        let label = match &a.map {
            Some(_) => "--map".to_string(),
            None => format!("`disturbance.map` in {}", a.scenario.display()),
        };
        files.input(&label, m)?;
    }
    let v = &sc.vehicle;
    let p = v.params();
    let scene = Scene::new(
        DetectorEnvelope::default(),
        Cavern::default(),
        BlimpHull {
            semi_major_m: p.hull_semi_major_m,
            semi_minor_m: p.hull_semi_minor_m,
        },
    )?;
    check_memory(&sc, a.monte_carlo)?;
    let poses = route_poses(&sc.route, sc.dt_s, body_to_fcc(0.0, 0.0, 0.0))?;
    let clearance = scene
        .check_path(&poses)
        .with_context(|| format!("scenario {}", a.scenario.display()))?;
    warn_clearance("the planned route", &clearance);
    let load = sc.magnetic_load();
    let map: Option<FieldMap> = match &map_path {
        Some(path) => {
            let m = read_field_map(path)
                .with_context(|| format!("reading field map {}", path.display()))?
                .into_field_map()
                .with_context(|| format!("field map {}", path.display()))?;
            let samples: Vec<(f64, Vec3)> =
                poses.iter().map(|p| (p.time_s, p.position_fcc)).collect();
            let margin = load.as_ref().map_or(0.0, load_reach_m);
            check_map_covers(&m, &samples, margin)
                .with_context(|| format!("field map {}", path.display()))?;
            Some(m)
        }
        None => None,
    };
    match (&load, &map) {
        (Some(_), None) => bail!(
            "scenario {}: the disturbance (body_moment_am2 or motors) needs a field map \
             (disturbance.map or --map)",
            a.scenario.display()
        ),
        (None, Some(_)) => bail!(
            "scenario {}: a field map is given but no disturbance.body_moment_am2 or motors",
            a.scenario.display()
        ),
        _ => {}
    }
    // The autopilot for the nominal vehicle, built once here so that a vehicle it cannot
    // fly (a thruster the controller needs is missing) is refused naming both files,
    // before any run.
    controller(&sc, v).with_context(|| {
        format!(
            "scenario {}: the {} controller for vehicle {}",
            a.scenario.display(),
            controller_name(&sc.controller),
            sc.vehicle_path.display()
        )
    })?;
    // Checked before the run so that an unwritable path fails in milliseconds. A row of
    // the time series: about 60 numbers of up to 24 characters.
    let rows = (sc.route.duration() / sc.dt_s).ceil().max(0.0) as u64 + 1;
    let figures: &[&str] = if a.monte_carlo.is_some() {
        &[MONTE_CARLO_FIGURE]
    } else {
        &RUN_FIGURE_NAMES
    };
    a.output
        .plan(&mut files, figures, rows.saturating_mul(60 * 24))?;
    if let Some(n) = a.monte_carlo {
        if n == 0 {
            bail!("--monte-carlo: the number of runs must be >= 1");
        }
        return monte_carlo(&a.scenario, &sc, load.as_ref(), map.as_ref(), n, &a.output);
    }
    let mut log = SimLog::new();
    fly_into(&sc, v, load.as_ref(), map.as_ref(), &mut log)
        .with_context(|| format!("flying scenario {}", a.scenario.display()))?;
    let context = RunContext {
        scenario_path: &a.scenario,
        scenario: &sc,
        map: map_path.as_deref().zip(map.as_ref()),
        scene: &scene,
        route_clearance: &clearance,
        log: &log,
    };
    write_outputs(&context, &a.output)
}

//! `fluxmap simulate SCENARIO.toml`: one closed-loop run of the blimp along an LSPB route,
//! optionally in the field of a map (the work is in `blimp::sim`, `blimp::collision` and
//! `blimp::magnetic`; this file wires them together, `simulate_output` writes the results).
//!
//! Everything that can fail on the input is checked before the run and before any output:
//! the scenario and vehicle files, the route's clearance from the detector envelope (at the
//! control instants, level attitude, nose along FCC z) and the map's coverage of the route.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use super::simulate_output::{OutputArgs, RunContext, warn_clearance, write_outputs};
use crate::blimp::Vec6;
use crate::blimp::collision::{BlimpHull, Cavern, DetectorEnvelope, Scene};
use crate::blimp::control::computed_torque::DesiredMotion;
use crate::blimp::dynamics::euler_state;
use crate::blimp::magnetic::{MagneticLoad, check_map_covers, magnetic_wrench, position_fcc};
use crate::blimp::route::route_poses;
use crate::blimp::sim::pid_autopilot::{PidAutopilot, PidAutopilotConfig};
use crate::blimp::sim::runner::{Integrator, Runner, SimConfig};
use crate::blimp::sim::{DisturbanceError, NoDisturbance};
use crate::blimp::trajectory::Lspb3;
use crate::field::disturbance::body_to_fcc;
use crate::field::interp::FieldMap;
use crate::io::h5read::read_field_map;
use crate::io::scenario_toml::{ControllerKind, load_scenario};
use crate::math::Vec3;
use crate::math::frames::ned_to_fcc;

/// Arguments of `fluxmap simulate`.
#[derive(clap::Args, Debug)]
pub(super) struct SimulateArgs {
    /// Scenario file (TOML, see scenarios/pid-400s-lifted.toml).
    scenario: PathBuf,
    /// Field map (HDF5), overriding the scenario's `disturbance.map`.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Outputs: time series, figures, summary.
    #[command(flatten)]
    output: OutputArgs,
}

/// The reference: the FCC route rotated to NED, Euler angles held at zero (level, nose
/// along NED north = FCC +z, as in the thesis runs).
fn reference(route: &Lspb3) -> impl Fn(f64) -> DesiredMotion + '_ {
    let fcc_to_ned = ned_to_fcc().transpose();
    move |t| {
        let s = route.sample(t).rotated(&fcc_to_ned);
        let six = |v: Vec3| Vec6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0);
        DesiredMotion {
            eta: six(s.position),
            eta_dot: six(s.velocity),
            eta_ddot: six(s.acceleration),
        }
    }
}

pub(super) fn simulate(a: SimulateArgs) -> Result<()> {
    let sc = load_scenario(&a.scenario)?;
    let map_path = a.map.clone().or(sc.map_path.clone());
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
    let poses = route_poses(&sc.route, sc.dt_s, body_to_fcc(0.0, 0.0, 0.0))?;
    let clearance = scene
        .check_path(&poses)
        .with_context(|| format!("scenario {}", a.scenario.display()))?;
    warn_clearance("the planned route", &clearance);
    let map: Option<FieldMap> = match &map_path {
        Some(path) => {
            let m = read_field_map(path)
                .with_context(|| format!("reading field map {}", path.display()))?
                .into_field_map()
                .with_context(|| format!("field map {}", path.display()))?;
            let samples: Vec<(f64, Vec3)> =
                poses.iter().map(|p| (p.time_s, p.position_fcc)).collect();
            check_map_covers(&m, &samples, 0.0)
                .with_context(|| format!("field map {}", path.display()))?;
            Some(m)
        }
        None => None,
    };
    let load = match (sc.body_moment_am2, &map) {
        (Some(m), Some(_)) => Some(MagneticLoad::BodyMoment(m)),
        (None, None) => None,
        (Some(_), None) => bail!(
            "scenario {}: disturbance.body_moment_am2 needs a field map (disturbance.map or --map)",
            a.scenario.display()
        ),
        (None, Some(_)) => bail!(
            "scenario {}: a field map is given but no disturbance.body_moment_am2",
            a.scenario.display()
        ),
    };
    let ControllerKind::Pid = sc.controller;
    let mut config = PidAutopilotConfig::thesis_for(v)?;
    config.sample_time_s = sc.dt_s;
    let mut pid = PidAutopilot::new(v, config)?;
    let mut runner = Runner::new(
        v,
        SimConfig {
            control_period_s: sc.dt_s,
            duration_s: sc.route.duration(),
            integrator: Integrator::Rk4 { substeps: 4 },
        },
    )?;
    let reference = reference(&sc.route);
    let d0 = reference(0.0);
    let x0 = euler_state(&d0.eta, &Vec6::zeros());
    // Checked before the run so that an unwritable path fails in milliseconds.
    a.output.check()?;
    let log = match (&load, &map) {
        (Some(load), Some(map)) => {
            let dist = |_t: f64, eta: &Vec6, _nu: &Vec6| -> Result<Vec6, DisturbanceError> {
                let c = position_fcc(eta);
                if !map.contains(&c) {
                    return Err(format!(
                        "the vehicle left the field map at FCC ({}, {}, {}) m",
                        c.x, c.y, c.z
                    )
                    .into());
                }
                Ok(magnetic_wrench(load, eta, &[], map).to_vec6())
            };
            runner.run(&x0, &reference, &mut pid, &dist)?
        }
        _ => runner.run(&x0, &reference, &mut pid, &NoDisturbance)?,
    };
    let context = RunContext {
        scenario_path: &a.scenario,
        vehicle_path: &sc.vehicle_path,
        vehicle: v,
        controller: sc.controller,
        map: map_path.as_deref().zip(map.as_ref()),
        body_moment_am2: sc.body_moment_am2,
        route_duration_s: sc.route.duration(),
        scene: &scene,
        route_clearance: &clearance,
        log: &log,
    };
    write_outputs(&context, &a.output)
}

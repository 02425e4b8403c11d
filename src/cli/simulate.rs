//! `fluxmap simulate SCENARIO.toml`: one closed-loop run of the blimp along an LSPB route,
//! optionally in the field of a map (the work is in `blimp::sim`, `blimp::collision` and
//! `blimp::magnetic`; this file wires them together and writes the time series).
//!
//! Everything that can fail on the input is checked before the run and before any output:
//! the scenario and vehicle files, the route's clearance from the detector envelope (at the
//! control instants, level attitude, nose along FCC z) and the map's coverage of the route.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde_json::json;

use crate::blimp::Vec6;
use crate::blimp::collision::{BlimpHull, Cavern, DetectorEnvelope, Scene};
use crate::blimp::control::computed_torque::{ComputedTorqueGains, DesiredMotion};
use crate::blimp::dynamics::euler_state;
use crate::blimp::magnetic::{MagneticLoad, check_map_covers, magnetic_wrench, position_fcc};
use crate::blimp::route::route_poses;
use crate::blimp::sim::ct_autopilot::ComputedTorqueAutopilot;
use crate::blimp::sim::log::SimLog;
use crate::blimp::sim::lqr_autopilot::LqrAutopilot;
use crate::blimp::sim::pid_autopilot::{PidAutopilot, PidAutopilotConfig};
use crate::blimp::sim::runner::{Runner, SimConfig};
use crate::blimp::sim::station_autopilot::StationAutopilot;
use crate::blimp::sim::{Controller, DisturbanceError, NoDisturbance};
use crate::blimp::trajectory::Lspb3;
use crate::blimp::vehicle::Vehicle;
use crate::field::disturbance::body_to_fcc;
use crate::field::interp::FieldMap;
use crate::io::atomic::AtomicFile;
use crate::io::h5read::read_field_map;
use crate::io::scenario_toml::{ControllerSpec, Scenario, load_scenario};
use crate::math::frames::ned_to_fcc;
use crate::math::{FieldSource, Vec3};

/// Arguments of `fluxmap simulate`.
#[derive(clap::Args, Debug)]
pub(super) struct SimulateArgs {
    /// Scenario file (TOML, see scenarios/pid-400s-lifted.toml).
    scenario: PathBuf,
    /// Field map (HDF5), overriding the scenario's `disturbance.map`.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Output time series (CSV, one row per control instant).
    #[arg(long)]
    out: PathBuf,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    json: bool,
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

/// The CSV header: state, reference, error, thrusts, magnetic wrench, B at the CV.
fn header(thruster_names: &[String]) -> String {
    const POSE: [&str; 6] = ["x_m", "y_m", "z_m", "phi_rad", "theta_rad", "psi_rad"];
    let mut cols = vec!["t_s".to_string()];
    cols.extend(POSE.iter().map(|s| s.to_string()));
    cols.extend(
        ["u_m_s", "v_m_s", "w_m_s", "p_rad_s", "q_rad_s", "r_rad_s"]
            .iter()
            .map(|s| s.to_string()),
    );
    cols.extend(POSE.iter().map(|s| format!("des_{s}")));
    cols.extend(POSE.iter().map(|s| format!("err_{s}")));
    cols.extend(thruster_names.iter().map(|n| format!("thrust_{n}_N")));
    cols.extend(
        [
            "Fx_mag_body_N",
            "Fy_mag_body_N",
            "Fz_mag_body_N",
            "Mx_mag_body_Nm",
            "My_mag_body_Nm",
            "Mz_mag_body_Nm",
            "Bx_cv_fcc_T",
            "By_cv_fcc_T",
            "Bz_cv_fcc_T",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    cols.join(",")
}

fn write_csv(w: &mut impl Write, log: &SimLog, names: &[String], b_cv: &[Vec3]) -> Result<()> {
    writeln!(w, "{}", header(names))?;
    for (k, b) in b_cv.iter().enumerate().take(log.len()) {
        let mut row = vec![log.t[k]];
        for v in [&log.eta[k], &log.nu[k], &log.eta_des[k], &log.error[k]] {
            row.extend(v.iter());
        }
        row.extend(log.commands(k));
        row.extend(log.disturbance[k].iter());
        row.extend(b.iter());
        let text: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
        writeln!(w, "{}", text.join(","))?;
    }
    Ok(())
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

/// One closed-loop run of the scenario's route and controller with `vehicle` (which may
/// differ from `sc.vehicle`, e.g. perturbed), from rest on the route's start, under the
/// magnetic `load` in `map` (both or neither; the map must cover the path, which this checks
/// at every evaluation). The scenario's rotor angle and rate drive the motors of a per-motor
/// load. With feed-forward, computed torque cancels the same wrench at the control instant.
pub(super) fn fly(
    sc: &Scenario,
    vehicle: &Vehicle,
    load: Option<&MagneticLoad>,
    map: Option<&FieldMap>,
) -> Result<SimLog> {
    let mut autopilot = controller(sc, vehicle)?;
    let mut config = SimConfig::ten_hz(sc.route.duration());
    config.control_period_s = sc.dt_s;
    let mut runner = Runner::new(vehicle, config)?;
    let reference = reference(&sc.route);
    let d0 = reference(0.0);
    let x0 = euler_state(&d0.eta, &Vec6::zeros());
    let log = match (load, map) {
        (Some(load), Some(map)) => {
            let n = load.motor_count();
            let rotor_angle = |t: f64| sc.motors.map_or(0.0, |m| m.rotor_angle_at(t));
            let dist = |t: f64, eta: &Vec6, _nu: &Vec6| -> Result<Vec6, DisturbanceError> {
                let c = position_fcc(eta);
                if !map.contains(&c) {
                    return Err(format!(
                        "the vehicle left the field map at FCC ({}, {}, {}) m",
                        c.x, c.y, c.z
                    )
                    .into());
                }
                // At most a few motors: a small vector per evaluation.
                let angles = vec![rotor_angle(t); n];
                Ok(magnetic_wrench(load, eta, &angles, map).to_vec6())
            };
            runner.run(&x0, &reference, autopilot.as_mut(), &dist)?
        }
        (None, None) => runner.run(&x0, &reference, autopilot.as_mut(), &NoDisturbance)?,
        _ => bail!("a magnetic load needs a field map and a field map needs a load"),
    };
    Ok(log)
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
    // Created before the run so that an unwritable path fails in milliseconds.
    let mut out =
        AtomicFile::create(&a.out).with_context(|| format!("writing {}", a.out.display()))?;
    let log = fly(&sc, v, load.as_ref(), map.as_ref())?;
    let b_cv: Vec<Vec3> = match &map {
        Some(m) => {
            let pts: Vec<Vec3> = log.eta.iter().map(position_fcc).collect();
            m.field_and_jacobian(&pts).iter().map(|s| s.b).collect()
        }
        None => vec![Vec3::zeros(); log.len()],
    };
    let names: Vec<String> = v.thrusters().iter().map(|t| t.name.clone()).collect();
    write_csv(&mut out, &log, &names, &b_cv)?;
    out.commit()
        .with_context(|| format!("writing {}", a.out.display()))?;
    let summary = log.summary();
    let mut peak = [0.0f64; 3];
    for d in &log.disturbance {
        for k in 0..3 {
            if d[3 + k].abs() > peak[k].abs() {
                peak[k] = d[3 + k];
            }
        }
    }
    if a.json {
        let j = json!({
            "scenario": a.scenario.display().to_string(),
            "vehicle": sc.vehicle_path.display().to_string(),
            "controller": sc.controller,
            "heading": "fixed: Euler angles 0 (level, nose along FCC +z = NED north)",
            "map": map_path.as_ref().map(|p| p.display().to_string()),
            "body_moment_am2": sc.body_moment_am2.map(|m| [m.x, m.y, m.z]),
            "motors": sc.motors,
            "thrusters_override": sc.thrusters_override,
            "hold_fcc_m": sc.hold_fcc_m.map(|p| [p.x, p.y, p.z]),
            "route_duration_s": sc.route.duration(),
            "control_period_s": sc.dt_s,
            "summary": summary,
            "peak_magnetic_torque_body_nm": peak,
            "detector_clearance_m": clearance.detector.distance_m,
            "detector_clearance_time_s": clearance.detector.time_s,
            "out": a.out.display().to_string(),
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "{} samples over {} s: RMS position error {:.4} m, max {:.4} m, max thrust {:.4} N, \
             saturated {:.1} s, peak magnetic torque body [{:.4e}, {:.4e}, {:.4e}] N·m -> {}",
            summary.samples,
            summary.duration_s,
            summary.rms_position_error_m,
            summary.max_position_error_m,
            summary.max_thrust_n,
            summary.saturation_time_s,
            peak[0],
            peak[1],
            peak[2],
            a.out.display()
        );
    }
    Ok(())
}

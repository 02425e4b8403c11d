//! One closed-loop flight of a scenario, and a Monte-Carlo study of it.

use super::Scenario;
use crate::blimp::Vec6;
use crate::blimp::dynamics::euler_state;
use crate::blimp::magnetic::{MagneticLoad, MapDisturbance};
use crate::blimp::route::level_reference;
use crate::blimp::sim::log::{SimLog, Summary};
use crate::blimp::sim::monte_carlo::{MonteCarloError, MonteCarloReport, run_monte_carlo};
use crate::blimp::sim::runner::{Runner, SimConfig};
use crate::blimp::sim::{NoDisturbance, SimError};
use crate::blimp::vehicle::Vehicle;
use crate::field::interp::FieldMap;
use crate::math::error_text::error_chain;

/// One closed-loop run of the scenario's route into `log`: the scenario's controller, built
/// for the nominal `sc.vehicle`, flies the `plant` (which may differ, e.g. drawn by Monte
/// Carlo) from rest on the route's start, under the magnetic `load` in `map` (both or
/// neither; the vehicle leaving the map is an error of the run). The scenario's rotor angle
/// and rate drive the motors of a per-motor load. With feed-forward, computed torque cancels
/// the same wrench at the control instant.
pub fn fly_into(
    sc: &Scenario,
    plant: &Vehicle,
    load: Option<&MagneticLoad>,
    map: Option<&FieldMap>,
    log: &mut SimLog,
) -> Result<Summary, SimError> {
    let mut autopilot =
        sc.controller
            .build(&sc.vehicle, sc.dt_s)
            .map_err(|e| SimError::Config {
                what: "controller",
                reason: error_chain(&e),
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

/// [`fly_into`] the nominal vehicle, into a new log.
pub fn fly(
    sc: &Scenario,
    load: Option<&MagneticLoad>,
    map: Option<&FieldMap>,
) -> Result<SimLog, SimError> {
    let mut log = SimLog::new();
    fly_into(sc, &sc.vehicle, load, map, &mut log)?;
    Ok(log)
}

/// `cases` runs of the scenario with vehicles (and, for a body moment, moments) drawn per
/// `sc.monte_carlo`, on the rayon pool, reduced to percentile bands. Each run's controller
/// is built for the nominal vehicle (the autopilot does not know the drawn parameters); the
/// plant is the drawn vehicle. Failed runs are listed in the report.
pub fn monte_carlo(
    sc: &Scenario,
    load: Option<&MagneticLoad>,
    map: Option<&FieldMap>,
    cases: usize,
) -> Result<MonteCarloReport, MonteCarloError> {
    let spec = sc.monte_carlo.spec(cases);
    let nominal_moment = sc.body_moment_am2.unwrap_or_default();
    run_monte_carlo(&spec, &sc.vehicle, nominal_moment, true, |log, v, m| {
        let drawn = match load {
            Some(MagneticLoad::BodyMoment(_)) => Some(MagneticLoad::BodyMoment(m)),
            other => other.cloned(),
        };
        fly_into(sc, v, drawn.as_ref(), map, log)
    })
}

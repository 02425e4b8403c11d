//! A blimp scenario — vehicle, reference route (or held point), autopilot, magnetic load,
//! field map and Monte-Carlo draws — as data, and its closed-loop flight ([`fly`],
//! [`fly_into`], [`monte_carlo`]).
//!
//! The scenario file (TOML) is parsed by `io::files::scenario_toml`, which builds a
//! [`Scenario`]; nothing here knows the file format. The types derive `serde::Serialize`
//! only for the JSON summaries.

mod fly;

pub use fly::{fly, fly_into, monte_carlo};

use std::path::PathBuf;

use super::Vec6;
use super::control::ControlError;
use super::control::computed_torque::ComputedTorqueGains;
use super::magnetic::MagneticLoad;
use super::sim::ct_autopilot::ComputedTorqueAutopilot;
use super::sim::lqr_autopilot::{LqrAutopilot, LqrSettings};
use super::sim::monte_carlo::{MonteCarloSpec, UncertainParams};
use super::sim::pid_autopilot::{PidAutopilot, PidAutopilotConfig};
use super::sim::runner::Attitude;
use super::sim::station_autopilot::{StationAutopilot, StationSettings};
use super::sim::{Controller, SimError};
use super::trajectory::Lspb3;
use super::vehicle::Vehicle;
use crate::math::Vec3;

/// Which autopilot flies the scenario, with its settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ControllerSpec {
    /// [`PidAutopilot`] with the thesis gains (`PidAutopilotConfig::thesis_for` the vehicle).
    Pid,
    /// [`ComputedTorqueAutopilot`].
    ComputedTorque {
        /// K_p (s⁻², > 0).
        kp_per_s2: f64,
        /// K_d (s⁻¹, > 0).
        kd_per_s: f64,
        /// Cancel the disturbance wrench at the current state.
        feed_forward: bool,
        /// Thrust-allocation weights on [X, Y, Z, K, M, N] (each ≥ 0).
        allocation_weights: [f64; 6],
    },
    /// [`LqrAutopilot`].
    Lqr(LqrSettings),
    /// [`StationAutopilot`].
    StationKeeping(StationSettings),
}

/// Why an autopilot could not be built for a vehicle (e.g. a thruster it needs is missing).
#[derive(Debug, thiserror::Error)]
pub enum ControllerBuildError {
    /// The autopilot's own setup check.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The control law's gains or allocation.
    #[error(transparent)]
    Control(#[from] ControlError),
}

impl ControllerSpec {
    /// The controller's `kind` as written in the scenario file (`pid`, `computed_torque`,
    /// `lqr`, `station_keeping`).
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSpec::Pid => "pid",
            ControllerSpec::ComputedTorque { .. } => "computed_torque",
            ControllerSpec::Lqr(_) => "lqr",
            ControllerSpec::StationKeeping(_) => "station_keeping",
        }
    }

    /// The autopilot for `vehicle` at control period `dt_s` (s).
    pub fn build(
        &self,
        vehicle: &Vehicle,
        dt_s: f64,
    ) -> Result<Box<dyn Controller>, ControllerBuildError> {
        Ok(match *self {
            ControllerSpec::Pid => {
                let mut config = PidAutopilotConfig::thesis_for(vehicle)?;
                config.sample_time_s = dt_s;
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
            ControllerSpec::Lqr(settings) => Box::new(LqrAutopilot::new(vehicle, &settings, dt_s)?),
            ControllerSpec::StationKeeping(settings) => {
                Box::new(StationAutopilot::new(vehicle, &settings, dt_s)?)
            }
        })
    }
}

/// A per-motor magnetic load: the default motors with a common rotor angle α(t) = α₀ + ω t
/// (evaluated by [`crate::blimp::magnetic::MapDisturbance::with_rotors`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MotorsSpec {
    /// α₀ (rad).
    pub rotor_angle_rad: f64,
    /// ω (rad/s; 0 = fixed rotors).
    pub rotor_rate_rad_s: f64,
}

/// A replacement of the vehicle file's thrusters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "thrusters", rename_all = "snake_case")]
pub enum ThrusterOverride {
    /// [`crate::blimp::thrusters::ideal_six_axis`] with this T_max (N) on each of the six.
    IdealSixAxis {
        /// T_max of each thruster (N, > 0).
        max_thrust_n: f64,
    },
}

/// What a Monte-Carlo study of the scenario draws: the distributions, the seed of the case
/// streams and the percentiles of the bands.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MonteCarloSettings {
    /// Seed of the case streams.
    pub seed: u64,
    /// The distributions.
    pub params: UncertainParams,
    /// Percentiles in [0, 100].
    pub percentiles: Vec<f64>,
}

impl MonteCarloSettings {
    /// The study of `cases` cases these settings describe.
    pub fn spec(&self, cases: usize) -> MonteCarloSpec {
        MonteCarloSpec {
            percentiles: self.percentiles.clone(),
            ..MonteCarloSpec::new(self.params, cases, self.seed)
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The vehicle file, resolved against the scenario's directory.
    pub vehicle_path: PathBuf,
    /// The vehicle it describes, with the thruster override applied.
    pub vehicle: Vehicle,
    /// The reference route (FCC frame, m, s); for a held point an LSPB between two equal
    /// points, i.e. the point at rest for the hold's duration.
    pub route: Lspb3,
    /// The held point (FCC, m) when the scenario holds a point instead of flying a route.
    pub hold_fcc_m: Option<Vec3>,
    /// Control period Δt (s, > 0).
    pub dt_s: f64,
    /// The autopilot.
    pub controller: ControllerSpec,
    /// Total magnetic moment fixed in body axes (A·m²), if any.
    pub body_moment_am2: Option<Vec3>,
    /// Per-motor load, if any (exclusive with `body_moment_am2`).
    pub motors: Option<MotorsSpec>,
    /// Field map file, resolved against the scenario's directory, if any.
    pub map_path: Option<PathBuf>,
    /// The thruster replacement, if any.
    pub thrusters_override: Option<ThrusterOverride>,
    /// The plant's attitude representation (default Euler).
    pub attitude: Attitude,
    /// What a Monte-Carlo study draws.
    pub monte_carlo: MonteCarloSettings,
}

impl Scenario {
    /// The magnetic load the scenario describes, if any.
    pub fn magnetic_load(&self) -> Option<MagneticLoad> {
        match (self.body_moment_am2, self.motors) {
            (Some(m), _) => Some(MagneticLoad::BodyMoment(m)),
            (None, Some(_)) => Some(MagneticLoad::default_motors()),
            (None, None) => None,
        }
    }
}

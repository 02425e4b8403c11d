//! Closed-loop simulation of the blimp (SPEC §5, §5.2; issue 5): a sampled controller with
//! zero-order hold drives the 6-DOF model (Euler-angle or quaternion attitude) through a reference motion while a
//! disturbance wrench acts on the body.
//!
//! The three plug-in points are traits so that trajectories, controllers and the magnetic
//! disturbance written elsewhere connect without this module knowing them:
//! - [`Reference`]: desired η, η̇, η̈ at time t (NED m, rad; ZYX Euler angles);
//! - [`Controller`]: thruster commands (N) from the state and the reference at a control
//!   instant ([`pid_autopilot::PidAutopilot`], [`ct_autopilot::ComputedTorqueAutopilot`],
//!   [`ConstantCommands`]);
//! - [`Disturbance`]: the external wrench τ_dist(t, η, ν) in body axes (N, N·m), evaluated
//!   by the plant at every integrator stage and by the runner at the control instants.
//!
//! [`runner::Runner`] runs one simulation into a reusable [`log::SimLog`];
//! [`runner::run_batch`] maps many runs serially or on the rayon pool;
//! [`monte_carlo::run_monte_carlo`] draws uncertain cases and reduces them to percentile bands.

pub mod ct_autopilot;
pub mod log;
pub mod lqr_autopilot;
pub mod monte_carlo;
pub mod pid_autopilot;
pub mod rng;
pub mod runner;
pub mod station_autopilot;

use super::Vec6;
use super::control::ControlError;
use super::control::computed_torque::DesiredMotion;
use super::kinematics::KinematicsError;
use crate::math::Vec3;

/// The error a [`Disturbance`] may return.
#[derive(Debug, thiserror::Error)]
pub enum DisturbanceError {
    /// The vehicle's centre of volume is outside the field map the wrench is taken from
    /// ([`crate::blimp::magnetic::MapDisturbance`]).
    #[error(
        "the vehicle left the field map at FCC ({}, {}, {}) m",
        position_fcc_m.x, position_fcc_m.y, position_fcc_m.z
    )]
    LeftMap {
        /// The centre of volume (FCC, m).
        position_fcc_m: Vec3,
    },
    /// The error of a disturbance written elsewhere (e.g. a closure), as it reports it.
    #[error(transparent)]
    Other(Box<dyn std::error::Error + Send + Sync>),
}

impl From<&str> for DisturbanceError {
    fn from(message: &str) -> Self {
        DisturbanceError::Other(message.into())
    }
}

impl From<String> for DisturbanceError {
    fn from(message: String) -> Self {
        DisturbanceError::Other(message.into())
    }
}

/// Desired earth-frame motion as a function of time.
pub trait Reference {
    /// η_d, η̇_d, η̈_d at time `t` (s): NED m and rad (ZYX Euler angles), m/s, rad/s, …
    fn desired(&self, t: f64) -> DesiredMotion;
}

impl<F: Fn(f64) -> DesiredMotion> Reference for F {
    fn desired(&self, t: f64) -> DesiredMotion {
        self(t)
    }
}

/// A constant pose with zero rates (station keeping, hover).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldPose(pub Vec6);

impl Reference for HoldPose {
    fn desired(&self, _t: f64) -> DesiredMotion {
        DesiredMotion {
            eta: self.0,
            eta_dot: Vec6::zeros(),
            eta_ddot: Vec6::zeros(),
        }
    }
}

/// An external generalized force on the vehicle.
pub trait Disturbance {
    /// τ_dist in body axes (N, N·m, about the CV) at time `t` (s), pose η (NED) and body
    /// velocity ν.
    fn wrench(&self, t: f64, eta: &Vec6, nu: &Vec6) -> Result<Vec6, DisturbanceError>;
}

impl<F: Fn(f64, &Vec6, &Vec6) -> Result<Vec6, DisturbanceError>> Disturbance for F {
    fn wrench(&self, t: f64, eta: &Vec6, nu: &Vec6) -> Result<Vec6, DisturbanceError> {
        self(t, eta, nu)
    }
}

/// No disturbance.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoDisturbance;

impl Disturbance for NoDisturbance {
    fn wrench(&self, _t: f64, _eta: &Vec6, _nu: &Vec6) -> Result<Vec6, DisturbanceError> {
        Ok(Vec6::zeros())
    }
}

/// A wrench constant in body axes (N, N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantWrench(pub Vec6);

impl Disturbance for ConstantWrench {
    fn wrench(&self, _t: f64, _eta: &Vec6, _nu: &Vec6) -> Result<Vec6, DisturbanceError> {
        Ok(self.0)
    }
}

/// What a controller sees at a control instant.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Time (s).
    pub t: f64,
    /// Measured pose η (NED m, rad).
    pub eta: &'a Vec6,
    /// Measured body velocity ν (m/s, rad/s).
    pub nu: &'a Vec6,
    /// The reference at `t`.
    pub desired: &'a DesiredMotion,
    /// The disturbance wrench at this instant (body axes, N and N·m): what a controller with
    /// disturbance feed-forward may cancel.
    pub disturbance: &'a Vec6,
}

/// A sampled controller; the runner holds its output constant until the next instant.
pub trait Controller {
    /// Clears the internal state (integrators, filters) before a run.
    fn reset(&mut self);
    /// Writes one command per thruster (N, vehicle order, before saturation) into
    /// `commands_n`, which the runner zeroes first.
    fn commands(
        &mut self,
        input: &ControlInput<'_>,
        commands_n: &mut [f64],
    ) -> Result<(), ControlError>;
}

/// Open loop: the same commands at every instant (e.g. the hover trim).
#[derive(Debug, Clone, PartialEq)]
pub struct ConstantCommands(pub Vec<f64>);

impl Controller for ConstantCommands {
    fn reset(&mut self) {}

    fn commands(
        &mut self,
        _input: &ControlInput<'_>,
        commands_n: &mut [f64],
    ) -> Result<(), ControlError> {
        commands_n.copy_from_slice(&self.0);
        Ok(())
    }
}

/// A simulation failure; every variant that happens during a run carries its time.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A setting or input out of range.
    #[error("simulation setup: `{what}` {reason}")]
    Config {
        /// The offending setting.
        what: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The Euler-angle kinematics became singular (pitch at ±90°).
    #[error("at t = {t} s: {source}")]
    Singular {
        /// Time of the failing evaluation (s).
        t: f64,
        /// The kinematics error (pitch angle).
        source: KinematicsError,
    },
    /// The disturbance model failed.
    #[error("at t = {t} s: disturbance: {source}")]
    Disturbance {
        /// Time (s).
        t: f64,
        /// The model's error.
        source: DisturbanceError,
    },
    /// The controller failed.
    #[error("at t = {t} s: controller: {source}")]
    Controller {
        /// Time (s).
        t: f64,
        /// The controller's error.
        source: ControlError,
    },
    /// The integrator gave up (step size or step count) in the interval starting at `t`.
    #[error("in the control interval from t = {t} s: integrator: {reason}")]
    Integrator {
        /// Start of the control interval (s).
        t: f64,
        /// The integrator's message.
        reason: String,
    },
    /// The state became NaN or infinite (the run diverged).
    #[error("at t = {t} s: the state is no longer finite (the run diverged)")]
    Diverged {
        /// First control instant with a non-finite state (s).
        t: f64,
    },
}

impl SimError {
    /// The time the error carries (s), if any (`Config` errors have none).
    pub fn time_s(&self) -> Option<f64> {
        match self {
            SimError::Config { .. } => None,
            SimError::Singular { t, .. }
            | SimError::Disturbance { t, .. }
            | SimError::Controller { t, .. }
            | SimError::Integrator { t, .. }
            | SimError::Diverged { t } => Some(*t),
        }
    }
}

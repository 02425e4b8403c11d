//! The closed-loop runner: sample, control, hold, integrate.
//!
//! At each control instant t_k = k Δt (k = 0 … N, N Δt = duration) the runner evaluates the
//! reference and the disturbance, asks the controller for thruster commands, saturates them
//! to ±T_max and logs the sample; the saturated thrust wrench is then held constant (zero-order
//! hold) while the plant M ν̇ + C(ν)ν + D(ν)ν + g(η) = τ_thrust + τ_dist(t, η, ν) is integrated
//! to t_{k+1} by RK4 substeps or by adaptive Dormand–Prince ([`super::super::integrate`]).
//! The disturbance is evaluated at every integrator stage, so a state-dependent disturbance
//! (the magnetic wrench along the path) acts continuously, not sampled.
//!
//! The attitude is integrated as ZYX Euler angles ([`Attitude::Euler`], the default) or as a
//! unit quaternion ([`Attitude::Quaternion`], set with [`Runner::with_attitude`]).
//!
//! Euler states stay within |θ| < 90°: an integrator stage with cos θ below
//! [`COS_PITCH_MIN`] — inside the singular band or already past it, i.e. a step that jumped
//! across ±90° — stops the run with [`SimError::Singular`] at that stage's time.
//!
//! Quaternion states [p; q; ν] have no singular attitude: the quaternion is renormalised
//! after every RK4 substep or accepted DP45 step, and the controller, the disturbance and the
//! log see η with the ZYX Euler angles recovered from q (θ ∈ [−90°, 90°], φ, ψ ∈ (−π, π]).
//! At θ = ±90° the recovery stays finite (nalgebra's `euler_angles` puts the whole rotation
//! about the vertical into one angle), but φ and ψ are not separately defined there and jump
//! by π when the nose passes the vertical (θ_true = 100° is recovered as φ = π, θ = 80°,
//! ψ = ψ + π). The rotation R(φ, θ, ψ) built from the recovered angles is still the body's;
//! a controller that regulates the angles themselves (the PID heading loop) may react to
//! the jump — that is the controller's behaviour at a tumble, not a failure of the run.
//!
//! A thruster counts as saturated in a sample when its held command is at ±T_max, whether the
//! runner clipped it or the controller limited itself there.
//!
//! Nothing is allocated inside the loop apart from what a controller does itself (the
//! computed-torque allocator builds small nalgebra `DVector`s); the log's columns are
//! reserved once per run and keep their capacity across runs.

use rayon::prelude::*;

use super::super::Vec6;
use super::super::dynamics::{
    EulerState, QuatState, eta_of, euler_from_quat_state, euler_rhs, normalize_quaternion, nu_of,
    quat_from_euler_state, quaternion_rhs,
};
use super::super::integrate::{Dopri5Options, IntegrateError, dopri5, rk4_step};
use super::super::kinematics::{COS_PITCH_MIN, KinematicsError};
use super::super::vehicle::Vehicle;
use super::log::{SimLog, Summary};
use super::{ControlInput, Controller, Disturbance, DisturbanceError, Reference, SimError};

/// How the plant is integrated between two control instants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// `substeps` (≥ 1) classical RK4 steps per control period.
    Rk4 {
        /// Steps per control period.
        substeps: usize,
    },
    /// Adaptive Dormand–Prince 5(4), restarted at each control instant (the held thrust is
    /// discontinuous there).
    Dopri5(Dopri5Options),
}

/// How the plant's attitude is represented while integrating.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Attitude {
    /// ZYX Euler angles in the state (12 components); a run reaching θ = ±90° stops with
    /// [`SimError::Singular`].
    #[default]
    Euler,
    /// Unit quaternion body → NED in the state (13 components, renormalised after each step);
    /// no singular attitude. Euler angles are recovered from q for the controller and the log.
    Quaternion,
}

/// Run settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Control period Δt (s, > 0); the thesis runs at 10 Hz, Δt = 0.1 s.
    pub control_period_s: f64,
    /// Simulated time (s, > 0); rounded to a whole number of control periods.
    pub duration_s: f64,
    /// Plant integrator.
    pub integrator: Integrator,
}

impl SimConfig {
    /// 10 Hz control, 4 RK4 substeps (h = 25 ms), for `duration_s` seconds.
    pub fn ten_hz(duration_s: f64) -> Self {
        Self {
            control_period_s: 0.1,
            duration_s,
            integrator: Integrator::Rk4 { substeps: 4 },
        }
    }

    fn check(&self) -> Result<usize, SimError> {
        let dt = self.control_period_s;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::Config {
                what: "control_period_s",
                reason: format!("must be finite and > 0 s (got {dt})"),
            });
        }
        let d = self.duration_s;
        if !(d.is_finite() && d > 0.0) {
            return Err(SimError::Config {
                what: "duration_s",
                reason: format!("must be finite and > 0 s (got {d})"),
            });
        }
        let steps = control_steps(d, dt)?;
        if let Integrator::Rk4 { substeps: 0 } = self.integrator {
            return Err(SimError::Config {
                what: "integrator.substeps",
                reason: "must be >= 1".into(),
            });
        }
        Ok(steps as usize)
    }
}

/// Most control periods of one run: a bound on the work of the loop, independent of the
/// memory budget (10⁹ samples of a log are ≈ 250 GB anyway).
pub const MAX_CONTROL_STEPS: u64 = 1_000_000_000;

/// The number of control periods N = round(duration / Δt) of a run (the log has N + 1
/// samples), refused with [`SimError::Config`] naming `duration_s` and `dt_s` when the
/// ratio is not finite, below one or above [`MAX_CONTROL_STEPS`]. Both inputs must already
/// be finite and positive.
pub fn control_steps(duration_s: f64, control_period_s: f64) -> Result<u64, SimError> {
    let steps = (duration_s / control_period_s).round();
    // The negated range also catches NaN and ±inf (1e308 s / 1e-9 s).
    if !(1.0..=MAX_CONTROL_STEPS as f64).contains(&steps) {
        return Err(SimError::Config {
            what: "duration_s / dt_s",
            reason: format!(
                "must give between one and {MAX_CONTROL_STEPS} control periods (got \
                 {duration_s:e} s at {control_period_s:e} s = {steps:e} periods)"
            ),
        });
    }
    Ok(steps as u64)
}

/// Right-hand-side failures inside one control interval.
#[derive(Debug, thiserror::Error)]
enum RhsError {
    #[error(transparent)]
    Kinematics(KinematicsError),
    #[error("{0}")]
    Disturbance(DisturbanceError),
}

/// A checked configuration with the per-run scratch buffers; reuse it (and a [`SimLog`])
/// across runs of the same vehicle.
#[derive(Debug, Clone)]
pub struct Runner<'v> {
    vehicle: &'v Vehicle,
    config: SimConfig,
    attitude: Attitude,
    steps: usize,
    columns: Vec<Vec6>,
    raw_n: Vec<f64>,
    held_n: Vec<f64>,
    at_limit: Vec<bool>,
}

impl<'v> Runner<'v> {
    /// Checks `config` for `vehicle`.
    pub fn new(vehicle: &'v Vehicle, config: SimConfig) -> Result<Self, SimError> {
        let steps = config.check()?;
        let n = vehicle.thrusters().len();
        Ok(Self {
            vehicle,
            config,
            attitude: Attitude::Euler,
            steps,
            columns: vehicle
                .thrusters()
                .iter()
                .map(|t| t.wrench_per_newton())
                .collect(),
            raw_n: vec![0.0; n],
            held_n: vec![0.0; n],
            at_limit: vec![false; n],
        })
    }

    /// The same runner integrating the attitude as `attitude` (default [`Attitude::Euler`]).
    pub fn with_attitude(mut self, attitude: Attitude) -> Self {
        self.attitude = attitude;
        self
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The attitude representation of the plant.
    pub fn attitude(&self) -> Attitude {
        self.attitude
    }

    /// Number of control periods N (the log has N + 1 samples).
    pub fn control_steps(&self) -> usize {
        self.steps
    }

    /// Runs from the Euler state `x0` = [η; ν] at t = 0 into `log` (refilled) and returns its
    /// summary. The controller is reset first, so runs are independent and repeatable. With
    /// [`Attitude::Quaternion`] the initial attitude is converted to a quaternion once.
    pub fn run_into(
        &mut self,
        x0: &EulerState,
        reference: &dyn Reference,
        controller: &mut dyn Controller,
        disturbance: &dyn Disturbance,
        log: &mut SimLog,
    ) -> Result<Summary, SimError> {
        if x0.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Config {
                what: "initial state",
                reason: format!("has a non-finite component ({:?})", x0.as_slice()),
            });
        }
        let dt = self.config.control_period_s;
        let thrusters = self.vehicle.thrusters();
        log.reset(thrusters.len(), self.steps + 1, dt);
        controller.reset();
        let mut x = match self.attitude {
            Attitude::Euler => Plant::Euler(*x0),
            Attitude::Quaternion => Plant::Quaternion(quat_from_euler_state(x0)),
        };
        for k in 0..=self.steps {
            let t = k as f64 * dt;
            let (eta, nu) = x.eta_nu();
            let desired = reference.desired(t);
            let dist = disturbance
                .wrench(t, &eta, &nu)
                .map_err(|source| SimError::Disturbance { t, source })?;
            self.raw_n.fill(0.0);
            let input = ControlInput {
                t,
                eta: &eta,
                nu: &nu,
                desired: &desired,
                disturbance: &dist,
            };
            controller
                .commands(&input, &mut self.raw_n)
                .map_err(|source| SimError::Controller { t, source })?;
            let mut tau_thrust = Vec6::zeros();
            for (i, thruster) in thrusters.iter().enumerate() {
                let raw = self.raw_n[i];
                if !raw.is_finite() {
                    return Err(SimError::Config {
                        what: "controller output",
                        reason: format!("thruster {i} command is {raw} N at t = {t} s"),
                    });
                }
                let s = thruster.saturate(raw);
                self.held_n[i] = s;
                self.at_limit[i] = s.abs() >= thruster.max_thrust_n;
                tau_thrust += self.columns[i] * s;
            }
            log.push(
                t,
                &eta,
                &nu,
                &desired.eta,
                &self.held_n,
                &self.at_limit,
                &dist,
            );
            if k == self.steps {
                break;
            }
            x = match &x {
                Plant::Euler(xe) => {
                    Plant::Euler(self.advance(xe, t, dt, &tau_thrust, disturbance)?)
                }
                Plant::Quaternion(xq) => Plant::Quaternion(self.advance_quaternion(
                    xq,
                    t,
                    dt,
                    &tau_thrust,
                    disturbance,
                )?),
            };
            if !x.is_finite() {
                return Err(SimError::Diverged { t: t + dt });
            }
        }
        Ok(log.summary())
    }

    /// Runs into a new log.
    pub fn run(
        &mut self,
        x0: &EulerState,
        reference: &dyn Reference,
        controller: &mut dyn Controller,
        disturbance: &dyn Disturbance,
    ) -> Result<SimLog, SimError> {
        let mut log = SimLog::new();
        self.run_into(x0, reference, controller, disturbance, &mut log)?;
        Ok(log)
    }

    /// The plant from t to t + dt under the held thrust wrench.
    fn advance(
        &self,
        x: &EulerState,
        t: f64,
        dt: f64,
        tau_thrust: &Vec6,
        disturbance: &dyn Disturbance,
    ) -> Result<EulerState, SimError> {
        let vehicle = self.vehicle;
        let mut rhs = |tt: f64, xx: &EulerState| -> Result<EulerState, RhsError> {
            // cos θ, not |cos θ|: a stage past ±90° means the step jumped over the singular
            // band, which the kinematics' own check would miss.
            if xx[4].cos() < COS_PITCH_MIN {
                return Err(RhsError::Kinematics(KinematicsError::PitchSingular {
                    pitch_deg: xx[4].to_degrees(),
                    limit_deg: 90.0 - COS_PITCH_MIN.acos().to_degrees(),
                }));
            }
            let d = disturbance
                .wrench(tt, &eta_of(xx), &nu_of(xx))
                .map_err(RhsError::Disturbance)?;
            euler_rhs(vehicle, xx, &(tau_thrust + d)).map_err(RhsError::Kinematics)
        };
        let result = match self.config.integrator {
            Integrator::Rk4 { substeps } => {
                let h = dt / substeps as f64;
                let mut y = Ok(*x);
                for i in 0..substeps {
                    y = y.and_then(|y| rk4_step(&mut rhs, t + i as f64 * h, &y, h));
                }
                y
            }
            Integrator::Dopri5(opts) => {
                dopri5(&mut rhs, t, x, t + dt, &opts, |_| {}).map(|(y, _stats)| y)
            }
        };
        result.map_err(|e| integrate_error(t, e))
    }

    /// The quaternion plant from t to t + dt under the held thrust wrench; the disturbance
    /// sees η with the Euler angles of the stage's (unnormalised) quaternion.
    fn advance_quaternion(
        &self,
        x: &QuatState,
        t: f64,
        dt: f64,
        tau_thrust: &Vec6,
        disturbance: &dyn Disturbance,
    ) -> Result<QuatState, SimError> {
        let vehicle = self.vehicle;
        let mut rhs = |tt: f64, xx: &QuatState| -> Result<QuatState, RhsError> {
            let xe = euler_from_quat_state(xx);
            let d = disturbance
                .wrench(tt, &eta_of(&xe), &nu_of(&xe))
                .map_err(RhsError::Disturbance)?;
            Ok(quaternion_rhs(vehicle, xx, &(tau_thrust + d)))
        };
        let result = match self.config.integrator {
            Integrator::Rk4 { substeps } => {
                let h = dt / substeps as f64;
                let mut y = Ok(*x);
                for i in 0..substeps {
                    y = y
                        .and_then(|y| rk4_step(&mut rhs, t + i as f64 * h, &y, h))
                        .map(|mut y| {
                            normalize_quaternion(&mut y);
                            y
                        });
                }
                y
            }
            Integrator::Dopri5(opts) => {
                dopri5(&mut rhs, t, x, t + dt, &opts, normalize_quaternion).map(|(y, _stats)| y)
            }
        };
        result.map_err(|e| integrate_error(t, e))
    }
}

/// The plant state of a run in either attitude representation.
#[derive(Debug, Clone, Copy)]
enum Plant {
    Euler(EulerState),
    Quaternion(QuatState),
}

impl Plant {
    /// η (Euler angles recovered from q for a quaternion state) and ν.
    fn eta_nu(&self) -> (Vec6, Vec6) {
        match self {
            Plant::Euler(x) => (eta_of(x), nu_of(x)),
            Plant::Quaternion(x) => {
                let xe = euler_from_quat_state(x);
                (eta_of(&xe), nu_of(&xe))
            }
        }
    }

    fn is_finite(&self) -> bool {
        match self {
            Plant::Euler(x) => x.iter().all(|v| v.is_finite()),
            Plant::Quaternion(x) => x.iter().all(|v| v.is_finite()),
        }
    }
}

/// A [`SimError`] of an integrator failure in the control interval starting at `t`.
fn integrate_error(t: f64, e: IntegrateError<RhsError>) -> SimError {
    match e {
        IntegrateError::Rhs {
            t,
            source: RhsError::Kinematics(source),
        } => SimError::Singular { t, source },
        IntegrateError::Rhs {
            t,
            source: RhsError::Disturbance(source),
        } => SimError::Disturbance { t, source },
        other => SimError::Integrator {
            t,
            reason: other.to_string(),
        },
    }
}

/// Maps `run_one` over `cases`, serially (one log reused) or on the rayon pool (one log per
/// worker, reused across its cases). Each run depends only on its case, so both give
/// bit-identical results in case order.
pub fn run_batch<C, R, F>(cases: &[C], parallel: bool, run_one: F) -> Vec<Result<R, SimError>>
where
    C: Sync,
    R: Send,
    F: Fn(&mut SimLog, &C) -> Result<R, SimError> + Sync,
{
    if parallel {
        cases
            .par_iter()
            .map_init(SimLog::new, |log, case| run_one(log, case))
            .collect()
    } else {
        let mut log = SimLog::new();
        cases.iter().map(|case| run_one(&mut log, case)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_steps_are_bounded_and_finite() {
        assert_eq!(control_steps(400.0, 0.1).unwrap(), 4000);
        for (d, dt) in [(1e308, 1e-9), (1e308, 0.1), (120.0, 1e-9), (1e-3, 0.1)] {
            let e = control_steps(d, dt).unwrap_err().to_string();
            assert!(e.contains("duration_s / dt_s"), "{e}");
        }
    }

    #[test]
    fn log_estimate_counts_columns_and_saturates() {
        // 8 + 5·48 + 9·4 bytes per sample.
        assert_eq!(SimLog::estimate_bytes(10, 4), 10 * (8 + 240 + 36));
        assert_eq!(SimLog::estimate_bytes(u64::MAX, 4), u64::MAX);
    }
}

//! LQR on the linearized longitudinal model as a sampled [`Controller`] (SPEC §5.2; thesis
//! §5.6, fig. 5.2).
//!
//! Design model: the exact Jacobians of the Euler model at the hover trim
//! ([`crate::blimp::linearize::jacobians`]) restricted to the longitudinal states augmented
//! with the two earth-frame positions the route needs,
//!
//! ```text
//! x = [x_f, z, u, w, q, θ]    (forward position along the heading and down position, m;
//!                              surge, heave m/s; pitch rate rad/s; pitch rad)
//! u = [T_comm, T_v]           (T_comm = T_s + T_p, vertical thrust; deviations from trim, N)
//! ```
//!
//! At hover ẋ_f = u and ż = w, so the augmentation is exact to first order. The weights
//! follow Bryson's rule ([`bryson_weights`]) from the largest acceptable deviations in
//! [`LqrSettings`]; the gain is K = R⁻¹BᵀP of the CARE ([`Lqr`]).
//!
//! Tracking law u = −K(x − x_des) + u_des: x_des holds the route's position and its velocity
//! expressed along the heading, q_d = θ_d = 0; u_des is the input that makes the surge and
//! heave rows of the linear model follow the route's acceleration,
//! B_uw u_des = (ẋ_des − A x_des)_uw (B_uw the 2×2 block of those rows; exact for u and w, the
//! pitch row is left to the feedback: a surge thrust below the CV pitches the vehicle and the
//! 2 inputs cannot also cancel that).
//!
//! **Lateral/yaw channel:** the existing yaw-rate PID of [`super::pid_autopilot`] (thesis
//! gains rescaled by [`PidAutopilotConfig::thesis_for`]) behind the outer heading gain k_ψ,
//! mixed as T_s = T_s⁰ + (T_comm − T_diff)/2, T_p = T_p⁰ + (T_comm + T_diff)/2. A lateral LQR
//! was not chosen: its only input is T_diff and sway has no actuator, so it could not do more
//! than the yaw loop already does; the routes keep the nose along the path.

use nalgebra::{DMatrix, DVector};

use super::super::control::ControlError;
use super::super::control::lqr::{Lqr, bryson_weights};
use super::super::control::pid::{Pid, PidConfig, wrap_angle};
use super::super::linearize::{hover_trim, jacobians};
use super::super::vehicle::Vehicle;
use super::pid_autopilot::PidAutopilotConfig;
use super::{ControlInput, Controller, SimError};

/// Largest acceptable deviations for Bryson's rule (each finite and > 0). The defaults are
/// this project's choice, not the thesis's (its numbers are not in the OCR text): tight on
/// position, loose on velocity and pitch, because tighter velocity or pitch weights put
/// continuous poles beyond what 10 Hz sampling holds (with 0.1 m/s, 0.5 rad/s, 0.2 rad the
/// fastest pole is −73 rad/s and the sampled loop has spectral radius 7.1 on balloon 1). A
/// design whose sampled closed loop is unstable at the control period is refused.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LqrSettings {
    /// Forward and down position error (m); default 0.1 m.
    pub max_position_m: f64,
    /// Surge and heave velocity error (m/s); default 1 m/s.
    pub max_velocity_m_s: f64,
    /// Pitch rate (rad/s); default 2 rad/s.
    pub max_pitch_rate_rad_s: f64,
    /// Pitch angle (rad); default 1 rad.
    pub max_pitch_rad: f64,
    /// T_comm = T_s + T_p deviation (N); `None`: the two thrusters' T_max summed.
    pub max_surge_thrust_n: Option<f64>,
    /// Vertical thrust deviation (N); `None`: the vertical thruster's T_max.
    pub max_vertical_thrust_n: Option<f64>,
}

impl Default for LqrSettings {
    fn default() -> Self {
        Self {
            max_position_m: 0.1,
            max_velocity_m_s: 1.0,
            max_pitch_rate_rad_s: 2.0,
            max_pitch_rad: 1.0,
            max_surge_thrust_n: None,
            max_vertical_thrust_n: None,
        }
    }
}

/// Indices into the full Euler state [η; ν] of the design states [x_f, z, u, w, q, θ].
const STATES: [usize; 6] = [0, 2, 6, 8, 10, 4];

/// Spectral radius of the sampled closed loop A_d − B_d K, with A_d = e^{AΔt} and
/// B_d = ∫₀^Δt e^{As} ds B (zero-order hold) from the exponential of [[A, B], [0, 0]] Δt: the
/// continuous design ignores the sampling, and a pole much faster than 1/Δt makes the
/// sampled loop unstable.
fn sampled_spectral_radius(a: &DMatrix<f64>, b: &DMatrix<f64>, k: &DMatrix<f64>, dt: f64) -> f64 {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = aug.exp();
    let ad = e.view((0, 0), (n, n)).into_owned();
    let bd = e.view((0, n), (n, m)).into_owned();
    (ad - bd * k)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The LQR autopilot for a vehicle with thrusters named `starboard`, `port` and `vertical`.
#[derive(Debug, Clone)]
pub struct LqrAutopilot {
    lqr: Lqr,
    a: DMatrix<f64>,
    b_uw_inverse: nalgebra::Matrix2<f64>,
    yaw: Pid,
    heading_gain_per_s: f64,
    starboard: usize,
    port: usize,
    vertical: usize,
    trim_n: Vec<f64>,
}

fn config_error(what: &'static str, e: impl std::fmt::Display) -> SimError {
    SimError::Config {
        what,
        reason: e.to_string(),
    }
}

impl LqrAutopilot {
    /// Linearizes `vehicle` at the hover trim, designs K and builds the yaw loop
    /// (`sample_time_s` is the control period).
    pub fn new(
        vehicle: &Vehicle,
        settings: &LqrSettings,
        sample_time_s: f64,
    ) -> Result<Self, SimError> {
        let index = |name: &'static str| {
            vehicle
                .thrusters()
                .iter()
                .position(|t| t.name == name)
                .ok_or(SimError::Config {
                    what: "vehicle thrusters",
                    reason: format!("the LQR autopilot needs a thruster named {name:?}"),
                })
        };
        let (s, p, v) = (index("starboard")?, index("port")?, index("vertical")?);
        let th = vehicle.thrusters();
        let trim = hover_trim(vehicle).map_err(|e| config_error("vehicle hover trim", e))?;
        let jac = jacobians(vehicle, &trim.state)
            .map_err(|e| config_error("vehicle linearization", e))?;
        let a = DMatrix::from_fn(6, 6, |i, j| jac.a[(STATES[i], STATES[j])]);
        let b = DMatrix::from_fn(6, 2, |i, k| {
            let row = STATES[i];
            match k {
                0 => 0.5 * (jac.b[(row, s)] + jac.b[(row, p)]),
                _ => jac.b[(row, v)],
            }
        });
        let max_state = [
            settings.max_position_m,
            settings.max_position_m,
            settings.max_velocity_m_s,
            settings.max_velocity_m_s,
            settings.max_pitch_rate_rad_s,
            settings.max_pitch_rad,
        ];
        let max_input = [
            settings
                .max_surge_thrust_n
                .unwrap_or(th[s].max_thrust_n + th[p].max_thrust_n),
            settings.max_vertical_thrust_n.unwrap_or(th[v].max_thrust_n),
        ];
        let (q, r) = bryson_weights(&max_state, &max_input)
            .map_err(|e| config_error("LQR Bryson weights", e))?;
        let lqr = Lqr::new(&a, &b, &q, &r).map_err(|e| config_error("LQR design", e))?;
        let rho = sampled_spectral_radius(&a, &b, &lqr.k, sample_time_s);
        // NaN (a non-finite design) is refused too.
        if rho.is_nan() || rho >= 1.0 {
            return Err(SimError::Config {
                what: "LQR design",
                reason: format!(
                    "the continuous design is too fast for the control period {sample_time_s} s: \
                     the sampled closed loop (zero-order hold) has spectral radius {rho:.4} >= 1 \
                     (fastest continuous pole {:.3} rad/s); allow larger deviations",
                    lqr.closed_loop_eigenvalues
                        .iter()
                        .map(|z| z.norm())
                        .fold(0.0, f64::max)
                ),
            });
        }
        let b_uw = nalgebra::Matrix2::new(b[(2, 0)], b[(2, 1)], b[(3, 0)], b[(3, 1)]);
        let b_uw_inverse = b_uw.try_inverse().ok_or(SimError::Config {
            what: "vehicle thrusters",
            reason: "T_comm and T_v do not independently reach surge and heave".into(),
        })?;
        let pid = PidAutopilotConfig::thesis_for(vehicle)?;
        let pair = th[s].max_thrust_n + th[p].max_thrust_n;
        let yaw = Pid::new(PidConfig {
            gains: pid.yaw,
            sample_time: sample_time_s,
            derivative_filter_time: pid.derivative_filter_time_s,
            output_min: -pair,
            output_max: pair,
            angle: false,
        })
        .map_err(|e| config_error("LQR yaw PID", e))?;
        Ok(Self {
            lqr,
            a,
            b_uw_inverse,
            yaw,
            heading_gain_per_s: pid.heading_gain_per_s,
            starboard: s,
            port: p,
            vertical: v,
            trim_n: trim.commands_n,
        })
    }

    /// The LQR design (gain K over [x_f, z, u, w, q, θ] → [T_comm, T_v], closed-loop
    /// eigenvalues).
    pub fn design(&self) -> &Lqr {
        &self.lqr
    }
}

impl Controller for LqrAutopilot {
    fn reset(&mut self) {
        self.yaw.reset();
    }

    fn commands(
        &mut self,
        input: &ControlInput<'_>,
        commands_n: &mut [f64],
    ) -> Result<(), ControlError> {
        let (eta, nu, d) = (input.eta, input.nu, input.desired);
        let (sp, cp) = eta[5].sin_cos();
        // Earth-frame quantities along the current heading (the design frame has ψ = 0).
        let along = |n: f64, e: f64| cp * n + sp * e;
        let forward_error = along(d.eta[0] - eta[0], d.eta[1] - eta[1]);
        let u_d = along(d.eta_dot[0], d.eta_dot[1]);
        let w_d = d.eta_dot[2];
        let x_dev = DVector::from_column_slice(&[
            -forward_error,
            eta[2] - d.eta[2],
            nu[0] - u_d,
            nu[2] - w_d,
            nu[4],
            eta[4],
        ]);
        let x_des = DVector::from_column_slice(&[0.0, 0.0, u_d, w_d, 0.0, 0.0]);
        let x_des_dot = DVector::from_column_slice(&[
            u_d,
            w_d,
            along(d.eta_ddot[0], d.eta_ddot[1]),
            d.eta_ddot[2],
            0.0,
            0.0,
        ]);
        let residual = x_des_dot - &self.a * &x_des;
        let u_des = self.b_uw_inverse * nalgebra::Vector2::new(residual[2], residual[3]);
        let u = DVector::from_column_slice(u_des.as_slice()) - &self.lqr.k * x_dev;
        let r_des = d.eta_dot[5] + self.heading_gain_per_s * wrap_angle(d.eta[5] - eta[5]);
        let t_diff = self.yaw.step(r_des, nu[5]);
        commands_n.copy_from_slice(&self.trim_n);
        commands_n[self.starboard] += 0.5 * (u[0] - t_diff);
        commands_n[self.port] += 0.5 * (u[0] + t_diff);
        commands_n[self.vertical] += u[1];
        Ok(())
    }
}

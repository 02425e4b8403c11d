//! The thesis's decoupled PID autopilot (SPEC §5.2; thesis §5.5, §5.8.1, table 5.1) as a
//! sampled [`Controller`].
//!
//! The thesis tunes its three PIDs on the SISO transfer functions of the linearized model from
//! the inputs T_comm = T_s + T_p, T_v and T_diff to the **velocities** u (surge), w (heave) and
//! r (yaw rate) (thesis eqs. after 5.8.1: H₁ = u/T_comm, H₂ = w/T_v = 10.66/(s+0.1066),
//! H₃ = r/T_diff). Those gains close velocity loops; on a position error they would not be
//! stable (heave: s³ + 0.197 s² + 8.68 s + 7.75 fails Routh's test, 0.197·8.68 < 7.75). The
//! thesis does not say how its position errors reach the velocity loops, so this autopilot
//! states its own mapping, a cascade:
//!
//! ```text
//! outer (P, earth frame):  v_cmd = ṗ_d + k_p (p_d − p)          (NED, m/s)
//!                          [u_d, ·, w_d] = Rᵀ(φ, θ, ψ) v_cmd      (body, m/s)
//!                          r_d = ψ̇_d + k_ψ wrap(ψ_d − ψ)          (rad/s)
//! inner (thesis PIDs):     T_comm = PID_surge(u_d, u), T_v' = PID_heave(w_d, w),
//!                          T_diff = PID_yaw(r_d, r)
//! mixing:                  T_s = T_s⁰ + (T_comm − T_diff)/2, T_p = T_p⁰ + (T_comm + T_diff)/2,
//!                          T_v = T_v⁰ + T_v'
//! ```
//!
//! T⁰ is the hover trim ([`crate::blimp::linearize::hover_trim`]): the linear model's inputs
//! are deviations from it. T_diff is signed so that positive T_diff gives a positive yaw
//! moment N (checked from the thruster geometry), as the thesis's H₃ has positive gain.
//! Sway has no actuator: lateral position errors are not controlled (the thesis route lies in
//! the vertical x–z plane). Each PID's output is limited to what its thrusters can add to the
//! trim, which also bounds its integral (clamping anti-windup of [`Pid`]).

use super::super::control::ControlError;
use super::super::control::pid::{Pid, PidConfig, PidGains, wrap_angle};
use super::super::linearize::hover_trim;
use super::super::vehicle::Vehicle;
use super::{ControlInput, Controller, SimError};
use crate::math::Vec3;
use crate::math::frames::body_to_ned;

/// Gains and timing of the autopilot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidAutopilotConfig {
    /// Surge-velocity PID (T_comm per m/s).
    pub surge: PidGains,
    /// Heave-velocity PID (T_v per m/s).
    pub heave: PidGains,
    /// Yaw-rate PID (T_diff per rad/s).
    pub yaw: PidGains,
    /// Outer position gain k_p (1/s, ≥ 0).
    pub position_gain_per_s: f64,
    /// Outer heading gain k_ψ (1/s, ≥ 0).
    pub heading_gain_per_s: f64,
    /// Control period (s, > 0), the PIDs' sample time.
    pub sample_time_s: f64,
    /// Derivative filter time constant of the PIDs (s, ≥ 0).
    pub derivative_filter_time_s: f64,
}

impl PidAutopilotConfig {
    /// Thesis table 5.1 gains at 10 Hz, outer gains k_p = 0.3 s⁻¹, k_ψ = 0.5 s⁻¹ (this
    /// project's choice: a few times slower than the ≈1 rad/s closed heave-velocity loop),
    /// unfiltered derivative (the simulated measurement is noise-free).
    pub fn thesis() -> Self {
        Self {
            surge: PidGains::THESIS_SURGE,
            heave: PidGains::THESIS_HEAVE,
            yaw: PidGains::THESIS_YAW,
            position_gain_per_s: 0.3,
            heading_gain_per_s: 0.5,
            sample_time_s: 0.1,
            derivative_filter_time_s: 0.0,
        }
    }

    /// [`Self::thesis`] with the yaw gains scaled by b_thesis / b_vehicle, the ratio of the
    /// high-frequency gains of r/T_diff (thesis 0.9968 rad/s² per N; here N_per_T_diff / I_z′
    /// with I_z′ = M₆₆), so that the yaw-rate loop has the thesis's closed-loop poles.
    /// Needed because this project's yaw plant is ≈37× the thesis's (validation/blimp.md#linearization-about-hover-against-the-thesis: the
    /// thesis's gain implies d_y ≈ 2.7 mm), and the unscaled K_p = 2.963 closes a ≈110 rad/s
    /// loop that a 10 Hz controller cannot hold.
    pub fn thesis_for(vehicle: &Vehicle) -> Result<Self, SimError> {
        let mut c = Self::thesis();
        let th = vehicle.thrusters();
        let (s, p) = (index_of(vehicle, "starboard")?, index_of(vehicle, "port")?);
        let n_per_t_diff = 0.5 * (th[p].wrench_per_newton()[5] - th[s].wrench_per_newton()[5]);
        let b_vehicle = n_per_t_diff / vehicle.mass_matrix()[(5, 5)];
        if !(b_vehicle.is_finite() && b_vehicle > 0.0) {
            return Err(geometry_error(
                "port minus starboard thrust must yaw positively (nose to starboard)",
            ));
        }
        let scale = THESIS_YAW_RATE_GAIN / b_vehicle;
        c.yaw = PidGains {
            kp: c.yaw.kp * scale,
            ki: c.yaw.ki * scale,
            kd: c.yaw.kd * scale,
        };
        Ok(c)
    }
}

/// Numerator of the thesis's yaw-rate transfer function r/T_diff = 0.9968/(s + 0.1994)
/// (rad/s² per N), the plant its yaw gains were tuned for.
pub const THESIS_YAW_RATE_GAIN: f64 = 0.9968;

/// The cascade PID autopilot for a vehicle with thrusters named `starboard`, `port` and
/// `vertical` (other thrusters hold their trim command).
#[derive(Debug, Clone)]
pub struct PidAutopilot {
    config: PidAutopilotConfig,
    surge: Pid,
    heave: Pid,
    yaw: Pid,
    starboard: usize,
    port: usize,
    vertical: usize,
    trim_n: Vec<f64>,
}

fn index_of(vehicle: &Vehicle, name: &'static str) -> Result<usize, SimError> {
    vehicle
        .thrusters()
        .iter()
        .position(|t| t.name == name)
        .ok_or(SimError::Config {
            what: "vehicle thrusters",
            reason: format!("the PID autopilot needs a thruster named {name:?}"),
        })
}

fn geometry_error(reason: &str) -> SimError {
    SimError::Config {
        what: "vehicle thrusters",
        reason: reason.into(),
    }
}

impl PidAutopilot {
    /// Builds the channels for `vehicle`: finds the thrusters, checks that T_comm pushes
    /// forward, T_v down and T_diff yaws positively, and computes the hover trim.
    pub fn new(vehicle: &Vehicle, config: PidAutopilotConfig) -> Result<Self, SimError> {
        for (what, v) in [
            ("position_gain_per_s", config.position_gain_per_s),
            ("heading_gain_per_s", config.heading_gain_per_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::Config {
                    what,
                    reason: format!("must be finite and >= 0 (got {v})"),
                });
            }
        }
        let (s, p, v) = (
            index_of(vehicle, "starboard")?,
            index_of(vehicle, "port")?,
            index_of(vehicle, "vertical")?,
        );
        let th = vehicle.thrusters();
        let (ws, wp, wv) = (
            th[s].wrench_per_newton(),
            th[p].wrench_per_newton(),
            th[v].wrench_per_newton(),
        );
        if ws[0] + wp[0] <= 0.0 {
            return Err(geometry_error(
                "starboard + port thrust must push forward (+x body)",
            ));
        }
        if wp[5] - ws[5] <= 0.0 {
            return Err(geometry_error(
                "port minus starboard thrust must yaw positively (nose to starboard)",
            ));
        }
        if wv[2] <= 0.0 {
            return Err(geometry_error(
                "positive vertical thrust must push down (+z body)",
            ));
        }
        let trim = hover_trim(vehicle).map_err(|e| SimError::Config {
            what: "vehicle",
            reason: format!("hover trim: {e}"),
        })?;
        let trim_n = trim.commands_n;
        let channel = |gains: PidGains, lo: f64, hi: f64| {
            Pid::new(PidConfig {
                gains,
                sample_time: config.sample_time_s,
                derivative_filter_time: config.derivative_filter_time_s,
                output_min: lo,
                output_max: hi,
                angle: false,
            })
            .map_err(|e| SimError::Config {
                what: "PID autopilot",
                reason: e.to_string(),
            })
        };
        let pair = th[s].max_thrust_n + th[p].max_thrust_n;
        let tv = th[v].max_thrust_n;
        Ok(Self {
            config,
            surge: channel(config.surge, -pair, pair)?,
            heave: channel(config.heave, -tv - trim_n[v], tv - trim_n[v])?,
            yaw: channel(config.yaw, -pair, pair)?,
            starboard: s,
            port: p,
            vertical: v,
            trim_n,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PidAutopilotConfig {
        &self.config
    }

    /// The hover-trim commands added to the PID outputs (N, vehicle order).
    pub fn trim_n(&self) -> &[f64] {
        &self.trim_n
    }
}

impl Controller for PidAutopilot {
    fn reset(&mut self) {
        self.surge.reset();
        self.heave.reset();
        self.yaw.reset();
    }

    fn commands(
        &mut self,
        input: &ControlInput<'_>,
        commands_n: &mut [f64],
    ) -> Result<(), ControlError> {
        let (eta, nu, d) = (input.eta, input.nu, input.desired);
        let c = &self.config;
        let k = c.position_gain_per_s;
        let v_cmd = Vec3::new(
            d.eta_dot[0] + k * (d.eta[0] - eta[0]),
            d.eta_dot[1] + k * (d.eta[1] - eta[1]),
            d.eta_dot[2] + k * (d.eta[2] - eta[2]),
        );
        let v_body = body_to_ned(eta[3], eta[4], eta[5]).transpose() * v_cmd;
        let r_des = d.eta_dot[5] + c.heading_gain_per_s * wrap_angle(d.eta[5] - eta[5]);
        let t_comm = self.surge.step(v_body.x, nu[0]);
        let t_heave = self.heave.step(v_body.z, nu[2]);
        let t_diff = self.yaw.step(r_des, nu[5]);
        commands_n.copy_from_slice(&self.trim_n);
        commands_n[self.starboard] += 0.5 * (t_comm - t_diff);
        commands_n[self.port] += 0.5 * (t_comm + t_diff);
        commands_n[self.vertical] += t_heave;
        Ok(())
    }
}

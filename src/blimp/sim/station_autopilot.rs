//! The lab station-keeping loop as a sampled [`Controller`] (SPEC §5.2; thesis §6.2.2, §6.5;
//! the law is [`StationKeeper`]): it holds the reference's pose — in `fluxmap simulate` the
//! scenario's `[hold]` point, or the route's if it is given one — with
//!
//! - **altitude PD** on the exponentially smoothed range sensor: the simulated range is the
//!   distance to the cavern floor at NED down = [`StationSettings::floor_down_m`], i.e.
//!   `floor_down_m − z` (level attitude assumed, as the sensor looks straight down);
//! - **yaw PID** on the (unfiltered) IMU yaw ψ;
//! - **horizontal PD** on the motion-capture position after a running median
//!   ([`RunningMedian`] on NED north and east), producing the surge force X along the
//!   heading. The thesis's lab test only holds altitude and heading; in the cavern the
//!   magnetic force pushes the vehicle sideways, so this project adds the horizontal loop.
//!   Sway has no actuator: the east error is only reached by turning, which this loop does not
//!   do (it acts on the forward component only).
//!
//! Gains (the thesis's are not in the OCR text): each loop is a critically damped second
//! order of natural frequency ω = [`StationSettings::bandwidth_rad_s`] on the diagonal of the
//! vehicle's mass matrix: K_p = M_ii ω², K_d = 2 M_ii ω; the yaw loop adds K_i = K_p ω / 10.
//! The generalized force [X, 0, Z, 0, 0, N] plus the hover trim's pitch moment is allocated
//! to the thrusters by [`ThrustAllocator`] with weights on X, Z and N only (exact for the
//! three Blimpduino thrusters; a vehicle whose thrusters are redundant on those three
//! components is refused).

use super::super::Vec6;
use super::super::control::ControlError;
use super::super::control::allocation::ThrustAllocator;
use super::super::control::filters::RunningMedian;
use super::super::control::pid::{Pid, PidConfig, PidGains};
use super::super::control::station::{StationConfig, StationKeeper};
use super::super::linearize::thruster_matrix;
use super::super::vehicle::Vehicle;
use super::{ControlInput, Controller, SimError};

/// Filter and gain settings of the station keeper.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StationSettings {
    /// Exponential-smoothing factor α ∈ (0, 1] of the range sensor; default 0.5.
    pub range_alpha: f64,
    /// Running-median window (odd, samples) on the motion-capture position; default 5.
    pub median_window: usize,
    /// Closed-loop natural frequency ω of every loop (rad/s, > 0); default 0.5 rad/s.
    pub bandwidth_rad_s: f64,
    /// NED depth of the floor the range sensor sees (m); default 10 m (the cavern floor at
    /// FCC y = −10 m).
    pub floor_down_m: f64,
}

impl Default for StationSettings {
    fn default() -> Self {
        Self {
            range_alpha: 0.5,
            median_window: 5,
            bandwidth_rad_s: 0.5,
            floor_down_m: 10.0,
        }
    }
}

/// Station keeping for any vehicle whose thrusters reach X, Z and N without redundancy.
#[derive(Debug, Clone)]
pub struct StationAutopilot {
    keeper: StationKeeper,
    surge: Pid,
    north: RunningMedian,
    east: RunningMedian,
    // Fresh copies for `reset` (the filters have no reset of their own).
    initial_keeper: StationKeeper,
    initial_median: RunningMedian,
    floor_down_m: f64,
    pitch_trim_n_m: f64,
    allocator: ThrustAllocator,
}

fn config_error(what: &'static str, e: impl std::fmt::Display) -> SimError {
    SimError::Config {
        what,
        reason: e.to_string(),
    }
}

impl StationAutopilot {
    /// Builds the loops for `vehicle` at control period `sample_time_s`.
    pub fn new(
        vehicle: &Vehicle,
        settings: &StationSettings,
        sample_time_s: f64,
    ) -> Result<Self, SimError> {
        let w = settings.bandwidth_rad_s;
        if !(w.is_finite() && w > 0.0) {
            return Err(config_error(
                "station bandwidth_rad_s",
                format!("must be finite and > 0 (got {w})"),
            ));
        }
        if !settings.floor_down_m.is_finite() {
            return Err(config_error("station floor_down_m", "must be finite"));
        }
        let m = vehicle.mass_matrix();
        let pd = |mass: f64| PidGains {
            kp: mass * w * w,
            ki: 0.0,
            kd: 2.0 * mass * w,
        };
        let bt = thruster_matrix(vehicle);
        let th = vehicle.thrusters();
        // The largest |component| all thrusters together can produce (N or N·m).
        let reach = |row: usize| -> f64 {
            th.iter()
                .enumerate()
                .map(|(j, t)| bt[(row, j)].abs() * t.max_thrust_n)
                .sum()
        };
        let trim = vehicle.restoring(0.0, 0.0);
        let yaw_pd = pd(m[(5, 5)]);
        let config = StationConfig {
            altitude_gains: pd(m[(2, 2)]),
            yaw_gains: PidGains {
                ki: yaw_pd.kp * w / 10.0,
                ..yaw_pd
            },
            sample_time: sample_time_s,
            derivative_filter_time: 0.0,
            range_alpha: settings.range_alpha,
            max_vertical_force: reach(2),
            max_yaw_moment: reach(5),
            heave_trim: trim[2],
        };
        let keeper = StationKeeper::new(config).map_err(|e| config_error("station keeper", e))?;
        let surge_limit = reach(0);
        let surge = Pid::new(PidConfig {
            gains: pd(m[(0, 0)]),
            sample_time: sample_time_s,
            derivative_filter_time: 0.0,
            output_min: -surge_limit,
            output_max: surge_limit,
            angle: false,
        })
        .map_err(|e| config_error("station surge PD", e))?;
        let median = || {
            RunningMedian::new(settings.median_window)
                .map_err(|e| config_error("station median_window", e))
        };
        let lower: Vec<f64> = th.iter().map(|t| -t.max_thrust_n).collect();
        let upper: Vec<f64> = th.iter().map(|t| t.max_thrust_n).collect();
        let allocator = ThrustAllocator::new(
            bt,
            &lower,
            &upper,
            Vec6::new(1.0, 0.0, 1.0, 0.0, 0.0, 1.0),
            0.0,
        )
        .map_err(|e| config_error("station thrust allocation", e))?;
        let median = median()?;
        Ok(Self {
            initial_keeper: keeper.clone(),
            keeper,
            surge,
            north: median.clone(),
            east: median.clone(),
            initial_median: median,
            floor_down_m: settings.floor_down_m,
            pitch_trim_n_m: trim[4],
            allocator,
        })
    }
}

impl Controller for StationAutopilot {
    fn reset(&mut self) {
        self.keeper = self.initial_keeper.clone();
        self.north = self.initial_median.clone();
        self.east = self.initial_median.clone();
        self.surge.reset();
    }

    fn commands(
        &mut self,
        input: &ControlInput<'_>,
        commands_n: &mut [f64],
    ) -> Result<(), ControlError> {
        let (eta, d) = (input.eta, input.desired);
        let north = self.north.update(eta[0]);
        let east = self.east.update(eta[1]);
        let (sp, cp) = eta[5].sin_cos();
        let along = |n: f64, e: f64| cp * n + sp * e;
        let x_force = self
            .surge
            .step(along(d.eta[0], d.eta[1]), along(north, east));
        let cmd = self.keeper.step(
            self.floor_down_m - d.eta[2],
            d.eta[5],
            self.floor_down_m - eta[2],
            eta[5],
        );
        let tau = Vec6::new(
            x_force,
            0.0,
            cmd.z_force,
            0.0,
            self.pitch_trim_n_m,
            cmd.yaw_moment,
        );
        let alloc = self.allocator.allocate(&tau);
        commands_n.copy_from_slice(alloc.commands.as_slice());
        Ok(())
    }
}

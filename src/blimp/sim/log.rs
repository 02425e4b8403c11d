//! The time series of a run at the control rate, and its summary.
//!
//! Sample k is the control instant t_k = k Δt: the state there, the reference, the tracking
//! error e = η_d − η (attitude components wrapped to (−π, π]), the thruster commands after
//! saturation (held over [t_k, t_{k+1})), which of them are at their limit, and the disturbance
//! wrench at that instant.
//! A command counts as saturated when it is at ±T_max. Columns are flat vectors so that a log is refilled without
//! allocating once its capacity suffices (Monte-Carlo runs reuse one per thread).

use super::super::Vec6;
use super::super::control::pid::wrap_angle;

/// Time series of one run (SI units: s, m, rad, m/s, rad/s, N, N·m).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimLog {
    thrusters: usize,
    control_period_s: f64,
    /// Control instants t_k (s).
    pub t: Vec<f64>,
    /// η at t_k (NED m, rad).
    pub eta: Vec<Vec6>,
    /// ν at t_k (body m/s, rad/s).
    pub nu: Vec<Vec6>,
    /// η_d at t_k.
    pub eta_des: Vec<Vec6>,
    /// e = η_d − η at t_k (angles wrapped).
    pub error: Vec<Vec6>,
    /// Saturated thruster commands (N), `thrusters()` per sample, vehicle order.
    pub commands_n: Vec<f64>,
    /// Whether each command is at ±T_max (clipped or limited there), same layout as
    /// `commands_n`.
    pub saturated: Vec<bool>,
    /// Disturbance wrench at t_k (body N, N·m).
    pub disturbance: Vec<Vec6>,
}

/// Figures of merit of a run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Number of samples (control instants, both ends included).
    pub samples: usize,
    /// Simulated time (s).
    pub duration_s: f64,
    /// RMS over the samples of the position error ‖p_d − p‖ (m).
    pub rms_position_error_m: f64,
    /// Largest position error ‖p_d − p‖ (m).
    pub max_position_error_m: f64,
    /// Largest wrapped attitude error component (rad).
    pub max_attitude_error_rad: f64,
    /// Largest |command| after saturation over all thrusters and samples (N).
    pub max_thrust_n: f64,
    /// Time during which at least one thruster was saturated (s; samples × Δt).
    pub saturation_time_s: f64,
}

impl SimLog {
    /// An empty log.
    pub fn new() -> Self {
        Self::default()
    }

    /// Estimated bytes of a log of `samples` samples with `thrusters` thrusters: per
    /// sample the time (8 B), five 6-vectors (η, ν, η_d, e, disturbance: 5 × 48 B) and per
    /// thruster a command (8 B) and a flag (1 B). Saturates at `u64::MAX`.
    pub fn estimate_bytes(samples: u64, thrusters: usize) -> u64 {
        let per_sample = 8 + 5 * std::mem::size_of::<Vec6>() as u64 + 9 * thrusters as u64;
        samples.saturating_mul(per_sample)
    }

    /// Empties the columns for a run of `samples` samples with `thrusters` thrusters, keeping
    /// (and growing) their capacity.
    pub(crate) fn reset(&mut self, thrusters: usize, samples: usize, control_period_s: f64) {
        self.thrusters = thrusters;
        self.control_period_s = control_period_s;
        macro_rules! prepare {
            ($($col:ident * $n:expr),*) => {$(
                self.$col.clear();
                self.$col.reserve($n);
            )*};
        }
        prepare!(
            t * samples,
            eta * samples,
            nu * samples,
            eta_des * samples,
            error * samples,
            commands_n * samples * thrusters,
            saturated * samples * thrusters,
            disturbance * samples
        );
    }

    /// Appends one sample (`commands_n` and `saturated` hold one entry per thruster).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn push(
        &mut self,
        t: f64,
        eta: &Vec6,
        nu: &Vec6,
        eta_des: &Vec6,
        commands_n: &[f64],
        saturated: &[bool],
        disturbance: &Vec6,
    ) {
        let mut e = eta_des - eta;
        for k in 3..6 {
            e[k] = wrap_angle(e[k]);
        }
        self.t.push(t);
        self.eta.push(*eta);
        self.nu.push(*nu);
        self.eta_des.push(*eta_des);
        self.error.push(e);
        self.commands_n.extend_from_slice(commands_n);
        self.saturated.extend_from_slice(saturated);
        self.disturbance.push(*disturbance);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the log holds no sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Number of thrusters per sample.
    pub fn thrusters(&self) -> usize {
        self.thrusters
    }

    /// Control period Δt (s).
    pub fn control_period_s(&self) -> f64 {
        self.control_period_s
    }

    /// The saturated commands of sample `k` (N).
    pub fn commands(&self, k: usize) -> &[f64] {
        &self.commands_n[k * self.thrusters..(k + 1) * self.thrusters]
    }

    /// The saturation flags of sample `k`.
    pub fn saturated_at(&self, k: usize) -> &[bool] {
        &self.saturated[k * self.thrusters..(k + 1) * self.thrusters]
    }

    /// The figures of merit of the logged run.
    pub fn summary(&self) -> Summary {
        let n = self.len();
        let (mut sum_sq, mut max_pos, mut max_att) = (0.0f64, 0.0f64, 0.0f64);
        for e in &self.error {
            let p2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            sum_sq += p2;
            max_pos = max_pos.max(p2.sqrt());
            max_att = max_att.max(e[3].abs()).max(e[4].abs()).max(e[5].abs());
        }
        let max_thrust_n = self.commands_n.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        let saturated_samples = (0..n)
            .filter(|&k| self.saturated_at(k).iter().any(|&s| s))
            .count();
        Summary {
            samples: n,
            duration_s: self.t.last().copied().unwrap_or(0.0),
            rms_position_error_m: if n == 0 {
                0.0
            } else {
                (sum_sq / n as f64).sqrt()
            },
            max_position_error_m: max_pos,
            max_attitude_error_rad: max_att,
            max_thrust_n,
            saturation_time_s: saturated_samples as f64 * self.control_period_s,
        }
    }
}

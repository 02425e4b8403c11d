//! The thesis's dipole extraction from a total-torque curve (SPEC §4.3, thesis §3.5.2),
//! verbatim, and its component fits (thesis §3.5.1).
//!
//! At one field B:
//! 1. m1 = −τ_tot(0)/B (at θ = 0 the cover moment is along B and feels no torque);
//! 2. τ1(θ) = B m1 sin(θ − 90°), τ2 = τ_tot − τ1 (the cover's share);
//! 3. m2 = max τ2 / B (the thesis finds the peak at 65°);
//! 4. m_tot = √(m1² + m2²);
//! 5. the stable zero crossing θ_eq of τ_tot (linear interpolation between samples; the
//!    thesis's 40°) and the projections m1 = m_tot sin θ_eq, m2 = m_tot cos θ_eq.
//!
//! Both pairs are reported, as the thesis does. If θ = 0 is not a sample, τ_tot(0) is
//! interpolated linearly between the samples either side of 0° (periodically) and a note
//! says so. A crossing is stable where τ_z rises through zero with θ (see
//! [`model`](super::model)); with a sign-flipping cover there are two, near θ_eq and
//! 180° − θ_eq, and the first one from 0° is the thesis's.

use super::model::TorqueModel;
use super::sweep::FieldSweep;

/// The thesis procedure at one field.
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisFit {
    /// Field B, T.
    pub field_t: f64,
    /// τ_tot(0), N·m (sampled or interpolated).
    pub tau0_n_m: f64,
    /// m1 = −τ_tot(0)/B, A·m².
    pub m1_am2: f64,
    /// m2 = max τ2 / B, A·m².
    pub m2_am2: f64,
    /// Angle of the τ2 peak, degrees.
    pub m2_peak_deg: f64,
    /// m_tot = √(m1² + m2²), A·m².
    pub m_tot_am2: f64,
    /// First stable zero crossing of τ_tot in [0°, 360°), degrees.
    pub equilibrium_deg: Option<f64>,
    /// Every stable zero crossing, degrees ascending.
    pub stable_crossings_deg: Vec<f64>,
    /// (m_tot sin θ_eq, m_tot cos θ_eq), A·m².
    pub projected_am2: Option<(f64, f64)>,
    /// RMS of τ_tot − model(m1, m2) with the thesis's hard flip, N·m.
    pub residual_rms_n_m: f64,
    /// The same for the projected pair, N·m.
    pub projected_residual_rms_n_m: Option<f64>,
    /// How the procedure had to adapt to the samples (interpolated τ(0), no crossing).
    pub notes: Vec<String>,
}

/// The thesis's component fits at one field: peaks of the magnet and cover torques.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisComponents {
    /// Field B, T.
    pub field_t: f64,
    /// m1 = max τ_magnet / B, A·m² (the thesis: at 180°).
    pub m1_am2: f64,
    /// Angle of the τ_magnet peak, degrees.
    pub m1_peak_deg: f64,
    /// m2 = max τ_cover / B, A·m² (the thesis: at 65°).
    pub m2_am2: f64,
    /// Angle of the τ_cover peak, degrees.
    pub m2_peak_deg: f64,
}

fn hard_flip_model(m1_am2: f64) -> TorqueModel {
    TorqueModel {
        m1_am2,
        offset_deg: 0.0,
        flip_width: 0.0,
    }
}

/// Run the procedure on one field's samples.
pub fn thesis_fit(sweep: &FieldSweep) -> ThesisFit {
    let b = sweep.field_t;
    let (theta, tau) = (&sweep.theta_deg, &sweep.tau_total_n_m);
    let mut notes = Vec::new();
    let tau0_n_m = if theta[0] == 0.0 {
        tau[0]
    } else {
        let n = theta.len();
        let (t_lo, t_hi) = (theta[n - 1] - 360.0, theta[0]);
        notes.push(format!(
            "θ = 0° not sampled at B = {b} T: τ_tot(0) interpolated linearly between {}° and {}°",
            theta[n - 1],
            theta[0]
        ));
        tau[n - 1] + (tau[0] - tau[n - 1]) * (0.0 - t_lo) / (t_hi - t_lo)
    };
    let m1_am2 = -tau0_n_m / b;
    let model = hard_flip_model(m1_am2);
    let tau2: Vec<f64> = theta
        .iter()
        .zip(tau)
        .map(|(&t, &v)| v - model.magnet_torque(t, b))
        .collect();
    let (m2_peak_deg, tau2_max) = first_peak(theta, &tau2);
    let m2_am2 = tau2_max / b;
    let m_tot_am2 = (m1_am2 * m1_am2 + m2_am2 * m2_am2).sqrt();
    let stable_crossings_deg = rising_crossings_deg(theta, tau);
    let equilibrium_deg = stable_crossings_deg.first().copied();
    if equilibrium_deg.is_none() {
        notes.push(format!(
            "τ_tot never rises through zero at B = {b} T: no equilibrium angle, no projected pair"
        ));
    }
    let projected_am2 = equilibrium_deg.map(|t| {
        let (s, c) = t.to_radians().sin_cos();
        (m_tot_am2 * s, m_tot_am2 * c)
    });
    let rms = |m1: f64, m2: f64| {
        let m = hard_flip_model(m1);
        let ss: f64 = theta
            .iter()
            .zip(tau)
            .map(|(&t, &v)| (m.torque(t, b, m2) - v).powi(2))
            .sum();
        (ss / theta.len() as f64).sqrt()
    };
    ThesisFit {
        field_t: b,
        tau0_n_m,
        m1_am2,
        m2_am2,
        m2_peak_deg,
        m_tot_am2,
        equilibrium_deg,
        stable_crossings_deg,
        projected_am2,
        residual_rms_n_m: rms(m1_am2, m2_am2),
        projected_residual_rms_n_m: projected_am2.map(|(a, c)| rms(a, c)),
        notes,
    }
}

/// The thesis's component fits, when the sweep has magnet and cover torques.
pub fn thesis_components(sweep: &FieldSweep) -> Option<ThesisComponents> {
    let (m1_peak_deg, t1) = first_peak(&sweep.theta_deg, sweep.tau_magnet_n_m.as_deref()?);
    let (m2_peak_deg, t2) = first_peak(&sweep.theta_deg, sweep.tau_cover_n_m.as_deref()?);
    Some(ThesisComponents {
        field_t: sweep.field_t,
        m1_am2: t1 / sweep.field_t,
        m1_peak_deg,
        m2_am2: t2 / sweep.field_t,
        m2_peak_deg,
    })
}

/// The maximum of `values` and the first angle where it is reached (values within 1e-12
/// relative count as ties, so a symmetric curve reports its peak in (0°, 90°)).
fn first_peak(theta: &[f64], values: &[f64]) -> (f64, f64) {
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // The exact maximum is always found, so an infinite peak (where the tie tolerance is
    // NaN) still gives an angle; FieldSweep refuses such torques, this keeps the search total.
    let i = values
        .iter()
        .position(|&v| v >= max - 1e-12 * max.abs() || v == max)
        .unwrap_or(0);
    (theta[i], max)
}

/// Angles (ascending, [0°, 360°)) where the sampled periodic curve rises through zero,
/// by linear interpolation between neighbouring samples (the last pair wraps round).
fn rising_crossings_deg(theta: &[f64], tau: &[f64]) -> Vec<f64> {
    let n = theta.len();
    let mut out: Vec<f64> = (0..n)
        .filter_map(|i| {
            let j = (i + 1) % n;
            let t_next = if j == 0 { theta[0] + 360.0 } else { theta[j] };
            (tau[i] < 0.0 && tau[j] >= 0.0).then(|| {
                let t = theta[i] + (t_next - theta[i]) * (-tau[i]) / (tau[j] - tau[i]);
                t.rem_euclid(360.0)
            })
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out
}

//! The two-dipole torque model of a motor in a uniform field (SPEC §4.2, thesis §3.5).
//!
//! Frame (SPEC §4.2): field B along +y, motor axis a(θ) = (sin θ, cos θ, 0), θ measured
//! from +y towards +x; the rotor magnetization is along −x at θ = 0 and turns with the
//! motor; torques are z components about the motor centre, N·m.
//!
//! - Permanent rotor moment m1 ⊥ axis, direction (−cos(θ+δ), sin(θ+δ), 0):
//!   τ_magnet = B m1 sin(θ − 90° + δ) (thesis eq. 3.16 for δ = 0).
//! - Induced cover moment m2 along the axis, its sign following the field's projection on
//!   the axis with a smooth flip s(θ) = tanh(cos θ / w): τ_cover = B m2 s(θ) sin θ.
//!   w = 0 is the thesis's hard flip (eq. 3.17–3.18): s = +1 on (−90°, 90°), −1 on
//!   (90°, 270°), 0 exactly at 90° and 270° where the two magnetizations cancel.
//!
//! Because θ turns clockwise seen from +z, a positive τ_z drives θ *down*: an equilibrium
//! is stable where τ_z crosses zero from negative to positive as θ increases (the total
//! moment then points along +B, e.g. the thesis's 40°).

/// Angular step (degrees) of the scan for zero crossings of a torque curve.
const SCAN_STEP_DEG: f64 = 0.05;

/// Parameters shared by every field value: rotor moment, its offset and the flip width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueModel {
    /// Permanent (rotor) moment perpendicular to the motor axis, A·m².
    pub m1_am2: f64,
    /// Offset δ of the rotor moment from the perpendicular, degrees (same sense as θ).
    pub offset_deg: f64,
    /// Width w of the flip s(θ) = tanh(cos θ / w) (dimensionless; 0 = hard sign flip).
    pub flip_width: f64,
}

impl TorqueModel {
    /// Torque on the rotor magnet, N·m, at motor angle `theta_deg` in field `field_t` (T).
    pub fn magnet_torque(&self, theta_deg: f64, field_t: f64) -> f64 {
        -field_t * self.m1_am2 * (theta_deg + self.offset_deg).to_radians().cos()
    }

    /// Torque on the cover carrying the induced moment `m2_am2` (A·m²), N·m.
    pub fn cover_torque(&self, theta_deg: f64, field_t: f64, m2_am2: f64) -> f64 {
        field_t * m2_am2 * flip(theta_deg, self.flip_width) * theta_deg.to_radians().sin()
    }

    /// Total torque τ_z = τ_magnet + τ_cover, N·m.
    pub fn torque(&self, theta_deg: f64, field_t: f64, m2_am2: f64) -> f64 {
        self.magnet_torque(theta_deg, field_t) + self.cover_torque(theta_deg, field_t, m2_am2)
    }

    /// Stable equilibria (degrees in [0, 360), ascending) of the motor in field `field_t`
    /// with induced moment `m2_am2`: the zeros where τ_z rises through zero.
    pub fn stable_equilibria_deg(&self, field_t: f64, m2_am2: f64) -> Vec<f64> {
        stable_zeros_deg(|t| self.torque(t, field_t, m2_am2))
    }
}

/// The flip s(θ) of the induced moment: tanh(cos θ / w), or for w = 0 the hard sign of
/// cos θ (decided in degrees so that exactly 90° and 270° give 0).
pub fn flip(theta_deg: f64, flip_width: f64) -> f64 {
    if flip_width > 0.0 {
        return (theta_deg.to_radians().cos() / flip_width).tanh();
    }
    let t = theta_deg.rem_euclid(360.0);
    if t == 90.0 || t == 270.0 {
        0.0
    } else if !(90.0..=270.0).contains(&t) {
        1.0
    } else {
        -1.0
    }
}

/// Rising zeros of a 360°-periodic function (degrees in [0, 360), ascending): scanned on a
/// 0.05° grid, then bisected to machine precision. A jump from + to − (the hard flip) is
/// not a rising zero.
pub fn stable_zeros_deg(f: impl Fn(f64) -> f64) -> Vec<f64> {
    let n = (360.0 / SCAN_STEP_DEG).round() as usize;
    let at = |i: usize| i as f64 * 360.0 / n as f64;
    let mut zeros = Vec::new();
    let mut f0 = f(0.0);
    for i in 0..n {
        let (a, b) = (at(i), at(i + 1));
        let f1 = f(b);
        if f0 < 0.0 && f1 >= 0.0 {
            zeros.push(bisect(&f, a, b).rem_euclid(360.0));
        }
        f0 = f1;
    }
    zeros
}

/// Root of `f` in [a, b] with f(a) < 0 ≤ f(b), to the last representable bit.
fn bisect(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            break;
        }
        if f(mid) < 0.0 { a = mid } else { b = mid }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hard_flip_is_the_thesis_step_function() {
        assert_eq!(flip(0.0, 0.0), 1.0);
        assert_eq!(flip(89.9, 0.0), 1.0);
        assert_eq!(flip(90.0, 0.0), 0.0);
        assert_eq!(flip(180.0, 0.0), -1.0);
        assert_eq!(flip(270.0, 0.0), 0.0);
        assert_eq!(flip(300.0, 0.0), 1.0);
        assert_eq!(flip(-30.0, 0.0), 1.0);
        assert!((flip(60.0, 1e-3) - 1.0).abs() < 1e-15);
        // Large w: linear induced moment, s ≈ cos θ / w.
        assert!((flip(60.0, 1e3) - 0.5e-3).abs() < 1e-10);
    }

    #[test]
    fn thesis_equilibrium_is_atan_m1_over_m2_and_its_mirror() {
        let m = TorqueModel {
            m1_am2: 1.7642,
            offset_deg: 0.0,
            flip_width: 0.0,
        };
        let eq = m.stable_equilibria_deg(0.3, 2.1031);
        let theta = (1.7642f64 / 2.1031).atan().to_degrees();
        assert_eq!(eq.len(), 2, "{eq:?}");
        assert!((eq[0] - theta).abs() < 1e-10, "{eq:?}");
        assert!((eq[1] - (180.0 - theta)).abs() < 1e-10, "{eq:?}");
    }
}

//! Frames of SPEC §1: FCC (field maps), NED (navigation) and body (vehicle).

use super::Mat3;

/// Rotation taking NED components to FCC components, `v_FCC = R_FCC · v_NED`
/// (NED north = FCC z, NED east = FCC −x, NED down = FCC −y).
pub fn ned_to_fcc() -> Mat3 {
    Mat3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0)
}

/// Body → NED rotation for ZYX Euler angles (rad): `R = Rz(ψ) Ry(θ) Rx(φ)`.
pub fn body_to_ned(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let (sp, cp) = yaw.sin_cos();
    Mat3::new(
        cp * ct,
        cp * st * sf - sp * cf,
        cp * st * cf + sp * sf,
        sp * ct,
        sp * st * sf + cp * cf,
        sp * st * cf - cp * sf,
        -st,
        ct * sf,
        ct * cf,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn ned_axes_map_as_spec_says() {
        let r = ned_to_fcc();
        assert_eq!(r * Vec3::x(), Vec3::z()); // north = FCC z
        assert_eq!(r * Vec3::z(), -Vec3::y()); // down = FCC −y
        assert!((r.determinant() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn body_to_ned_is_a_rotation_and_yaw_turns_north_to_east() {
        let r = body_to_ned(0.3, -0.2, 1.1);
        assert!((r * r.transpose() - Mat3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
        let y = body_to_ned(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!((y * Vec3::x() - Vec3::y()).norm() < 1e-15);
    }
}

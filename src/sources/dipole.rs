//! Point magnetic dipole.
//!
//! Frame: global; units m, A·m², T, T/m. With `r = x − p`, `R = |r|`, `k = μ0/(4π)`:
//! `B = k [3 r (r·m)/R⁵ − m/R³]` (SPEC §2; Jackson, Classical Electrodynamics, eq. 5.56,
//! without the contact term) and
//! `G_ij = k [3 (δ_ij (r·m) + r_i m_j + m_i r_j)/R⁵ − 15 r_i r_j (r·m)/R⁷]` (symmetric,
//! traceless). Singular at `r = 0`: points with `R ≤ 1e-30 m` are on-source (`None`).

use crate::math::{MU0, Mat3, Vec3};

/// Distance (m) below which a point counts as at the dipole.
pub const DIPOLE_TOL: f64 = 1e-30;

/// B (T) and Jacobian (T/m) at `x` of a dipole `moment` (A·m²) at `position` (m).
#[inline]
pub fn dipole_field_and_jacobian(position: &Vec3, moment: &Vec3, x: &Vec3) -> Option<(Vec3, Mat3)> {
    let r = x - position;
    let r2 = r.norm_squared();
    if r2 <= DIPOLE_TOL * DIPOLE_TOL {
        return None;
    }
    if !r2.is_finite() {
        // A distance that overflows (or a NaN point): NaN, as every kernel (sources/mod.rs),
        // rather than a B of 0 beside a Jacobian of NaN (∞·0 terms).
        return Some((Vec3::repeat(f64::NAN), Mat3::repeat(f64::NAN)));
    }
    let k = MU0 / (4.0 * std::f64::consts::PI);
    let ir2 = 1.0 / r2;
    let ir3 = ir2 * ir2.sqrt();
    let rm = r.dot(moment);
    let b = (r * (3.0 * rm * ir2) - moment) * (k * ir3);
    let k5 = 3.0 * k * ir3 * ir2;
    let g = (Mat3::identity() * rm + r * moment.transpose() + moment * r.transpose()) * k5
        - r * r.transpose() * (5.0 * rm * ir2 * k5);
    Some((b, g))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dipole_axis_value_and_jacobian_fd() {
        let m = Vec3::new(0.2, -0.5, 1.0);
        let p = Vec3::new(0.1, 0.2, 0.3);
        let (b, _) = dipole_field_and_jacobian(
            &p,
            &Vec3::new(0.0, 0.0, 2.0),
            &(p + Vec3::new(0.0, 0.0, 0.5)),
        )
        .unwrap();
        // on axis: B = μ0 2m/(4π z³)
        assert!((b.z - 1e-7 * 4.0 / 0.125).abs() < 1e-20);
        let x = Vec3::new(0.7, -0.4, 1.1);
        let (_, g) = dipole_field_and_jacobian(&p, &m, &x).unwrap();
        let h = 1e-6;
        for j in 0..3 {
            let mut e = Vec3::zeros();
            e[j] = h;
            let d = (dipole_field_and_jacobian(&p, &m, &(x + e)).unwrap().0
                - dipole_field_and_jacobian(&p, &m, &(x - e)).unwrap().0)
                / (2.0 * h);
            assert!((g.column(j) - d).norm() < 1e-8 * g.norm());
        }
        assert!(g.trace().abs() < 1e-15 * g.norm());
        assert!(dipole_field_and_jacobian(&p, &m, &p).is_none());
    }

    #[test]
    fn overflowing_distances_give_nan() {
        let m = Vec3::new(0.0, 0.0, 1.0);
        for x in [Vec3::new(1e308, 0.0, 0.0), Vec3::new(1e200, 1e200, 0.0)] {
            let (b, g) = dipole_field_and_jacobian(&Vec3::zeros(), &m, &x).unwrap();
            assert!(
                b.iter().chain(g.iter()).all(|v| v.is_nan()),
                "{x:?}: {b:?} {g:?}"
            );
        }
    }
}

//! Force and torque on a magnetic dipole in a field (SPEC §3).
//!
//! Dipole `m` (A·m²) in a field with flux density `B` (T) and Jacobian
//! `G[i][j] = ∂B_i/∂x_j` (T/m): energy `U = −m·B`, force `F = ∇(m·B) = Gᵀ m` (N), torque
//! `τ = m × B` (N·m). Worst case over all orientations of a moment of magnitude `m0`:
//! `max|τ| = m0 |B|` and `max|F| = m0 σ_max(G)`, the largest singular value of `G` (for a
//! source-free region `G` is symmetric and that is its largest |eigenvalue|).

use crate::math::{Mat3, Vec3, frames};

/// A derived disturbance quantity that is not finite.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DisturbanceError {
    /// The moment's magnitude overflows (e.g. 1e308, 0, 1e308 A·m²).
    #[error(
        "moment ({:e}, {:e}, {:e}) A·m²: its magnitude |m| is not finite",
        moment_am2[0], moment_am2[1], moment_am2[2]
    )]
    MomentNotFinite {
        /// The moment (A·m²).
        moment_am2: [f64; 3],
    },
    /// A force or torque overflows for a finite moment and field.
    #[error("the {what} on a moment of {moment_am2:e} A·m² in this field is not finite")]
    WrenchNotFinite {
        /// "force" or "torque".
        what: &'static str,
        /// |m| (A·m²).
        moment_am2: f64,
    },
}

/// |m| (A·m²), refused when it overflows (finite components can have an infinite norm).
pub fn moment_magnitude(m: &Vec3) -> Result<f64, DisturbanceError> {
    let n = m.norm();
    if n.is_finite() {
        Ok(n)
    } else {
        Err(DisturbanceError::MomentNotFinite {
            moment_am2: [m.x, m.y, m.z],
        })
    }
}

/// [`worst_case_force`] and [`worst_case_torque`] (N, N·m) of a moment of magnitude `m0`,
/// refused when either is not finite for a finite field (`b`, `g` finite): the overflow
/// is then the moment's, and writing `inf` would hide it.
pub fn checked_worst_case(b: &Vec3, g: &Mat3, m0: f64) -> Result<(f64, f64), DisturbanceError> {
    let (force, torque) = (worst_case_force(g, m0), worst_case_torque(b, m0));
    let field_finite = b.iter().chain(g.iter()).all(|v| v.is_finite());
    if field_finite && !force.is_finite() {
        return Err(DisturbanceError::WrenchNotFinite {
            what: "force",
            moment_am2: m0,
        });
    }
    if field_finite && !torque.is_finite() {
        return Err(DisturbanceError::WrenchNotFinite {
            what: "torque",
            moment_am2: m0,
        });
    }
    Ok((force, torque))
}

/// Force `F = Gᵀ m` (N) on dipole `m` (A·m²) in a field of Jacobian `g` (T/m).
#[inline]
pub fn dipole_force(g: &Mat3, m: &Vec3) -> Vec3 {
    g.transpose() * m
}

/// Torque `τ = m × B` (N·m) on dipole `m` (A·m²) in flux density `b` (T).
#[inline]
pub fn dipole_torque(b: &Vec3, m: &Vec3) -> Vec3 {
    m.cross(b)
}

/// Largest force magnitude over all orientations of a moment of magnitude `m0`:
/// `m0 σ_max(G)` (N).
pub fn worst_case_force(g: &Mat3, m0: f64) -> f64 {
    m0 * largest_singular_value(g)
}

/// Largest torque magnitude over all orientations of a moment of magnitude `m0`:
/// `m0 |B|` (N·m).
#[inline]
pub fn worst_case_torque(b: &Vec3, m0: f64) -> f64 {
    m0 * b.norm()
}

/// Most QR sweeps of the 3×3 symmetric eigenvalue problem (it converges in a handful; the
/// bound turns a pathological matrix into NaN instead of a spin).
const MAX_EIGEN_ITERATIONS: usize = 1000;

/// σ_max of a 3×3 matrix: square root of the largest eigenvalue of the symmetric
/// positive semi-definite `GᵀG`, formed from `G` scaled by its largest entry (unscaled,
/// `GᵀG` overflowed for entries beyond about 1e154 and its eigenvalues came out 0, a zero
/// worst-case force). NaN when `G` is not finite (NaN.max(0) was 0 too).
fn largest_singular_value(g: &Mat3) -> f64 {
    if !g.iter().all(|v| v.is_finite()) {
        return f64::NAN;
    }
    let s = g.amax();
    if s == 0.0 {
        return 0.0;
    }
    let gs = g / s;
    nalgebra::SymmetricEigen::try_new(gs.transpose() * gs, f64::EPSILON, MAX_EIGEN_ITERATIONS)
        .map_or(f64::NAN, |e| s * e.eigenvalues.max().max(0.0).sqrt())
}

/// Rotation taking body-frame components to FCC components for a vehicle at attitude
/// (roll, pitch, yaw) in radians: `v_FCC = R_FCC · R(φ,θ,ψ) · v_body` (SPEC §1).
pub fn body_to_fcc(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    frames::ned_to_fcc() * frames::body_to_ned(roll, pitch, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflowing_moments_and_wrenches_are_errors() {
        assert!(moment_magnitude(&Vec3::new(1e308, 0.0, 1e308)).is_err());
        assert_eq!(moment_magnitude(&Vec3::new(3.0, 0.0, 4.0)), Ok(5.0));
        let b = Vec3::new(0.0, 4.0, 0.0);
        let g = Mat3::identity() * 0.1;
        assert!(checked_worst_case(&b, &g, 1e308).is_err());
        let (f, t) = checked_worst_case(&b, &g, 2.0).unwrap();
        assert!((f - 0.2).abs() < 1e-15 && (t - 8.0).abs() < 1e-15);
    }

    #[test]
    fn huge_and_non_finite_gradients_are_not_a_zero_force() {
        // GᵀG of a 1e200 T/m gradient overflowed to inf and the force came out 0.
        let g = Mat3::new(1e200, 0.0, 0.0, 0.0, -3e200, 0.0, 0.0, 0.0, 2e200);
        assert!((worst_case_force(&g, 1.0) / 3e200 - 1.0).abs() < 1e-12);
        let b = Vec3::new(0.0, 1.0, 0.0);
        assert!(matches!(
            checked_worst_case(&b, &g, 1e200),
            Err(DisturbanceError::WrenchNotFinite { what: "force", .. })
        ));
        // A field that is not finite gives no number, not 0.
        for bad in [f64::NAN, f64::INFINITY] {
            let mut g = Mat3::identity();
            g[(0, 2)] = bad;
            assert!(worst_case_force(&g, 1.0).is_nan(), "{bad}");
        }
        assert_eq!(worst_case_force(&Mat3::zeros(), 1.0), 0.0);
    }

    #[test]
    fn force_is_gradient_of_energy() {
        // B = G x (linear field): m·B = mᵀ G x, so ∇(m·B) = Gᵀ m exactly.
        let g = Mat3::new(0.1, 0.4, -0.2, 0.3, 0.7, 0.0, -0.5, 0.2, -0.8);
        let m = Vec3::new(1.0, -2.0, 0.5);
        let u = |x: Vec3| m.dot(&(g * x));
        let h = 1e-3;
        let fd = Vec3::from_fn(|i, _| {
            let e = Vec3::from_fn(|j, _| if i == j { h } else { 0.0 });
            (u(e) - u(-e)) / (2.0 * h)
        });
        assert!((fd - dipole_force(&g, &m)).norm() < 1e-12);
    }

    #[test]
    fn worst_case_matches_brute_force_over_orientations() {
        let g = Mat3::new(0.2, 0.5, -0.1, 0.5, -0.6, 0.3, -0.1, 0.3, 0.4);
        let b = Vec3::new(0.3, -0.1, 0.9);
        let m0 = 2.5;
        let (mut fmax, mut tmax) = (0.0f64, 0.0f64);
        for i in 0..200 {
            for j in 0..400 {
                let th = std::f64::consts::PI * (i as f64 + 0.5) / 200.0;
                let ph = 2.0 * std::f64::consts::PI * j as f64 / 400.0;
                let m = m0 * Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                fmax = fmax.max(dipole_force(&g, &m).norm());
                tmax = tmax.max(dipole_torque(&b, &m).norm());
            }
        }
        let f = worst_case_force(&g, m0);
        assert!(f >= fmax && (f - fmax) / f < 1e-3, "{f} vs {fmax}");
        let t = worst_case_torque(&b, m0);
        assert!(t >= tmax && (t - tmax) / t < 1e-3, "{t} vs {tmax}");
    }

    #[test]
    fn worst_case_force_for_non_symmetric_jacobian_uses_singular_value() {
        // Rank-one G = u vᵀ: σ_max = |u||v|, while its eigenvalues are 0, 0, u·v.
        let u = Vec3::new(1.0, 2.0, 0.0);
        let v = Vec3::new(0.0, -1.0, 3.0);
        let g = u * v.transpose();
        assert!((worst_case_force(&g, 1.0) - u.norm() * v.norm()).abs() < 1e-12);
    }

    #[test]
    fn level_blimp_body_axes_in_fcc() {
        // Level, nose north: body x (forward) = FCC z, body z (down) = FCC −y.
        let r = body_to_fcc(0.0, 0.0, 0.0);
        assert!((r * Vec3::x() - Vec3::z()).norm() < 1e-15);
        assert!((r * Vec3::z() + Vec3::y()).norm() < 1e-15);
    }
}

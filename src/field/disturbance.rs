//! Force and torque on a magnetic dipole in a field (SPEC §3).
//!
//! Dipole `m` (A·m²) in a field with flux density `B` (T) and Jacobian
//! `G[i][j] = ∂B_i/∂x_j` (T/m): energy `U = −m·B`, force `F = ∇(m·B) = Gᵀ m` (N), torque
//! `τ = m × B` (N·m). Worst case over all orientations of a moment of magnitude `m0`:
//! `max|τ| = m0 |B|` and `max|F| = m0 σ_max(G)`, the largest singular value of `G` (for a
//! source-free region `G` is symmetric and that is its largest |eigenvalue|).

use crate::math::{Mat3, Vec3, frames};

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

/// σ_max of a 3×3 matrix: square root of the largest eigenvalue of the symmetric
/// positive semi-definite `GᵀG`.
fn largest_singular_value(g: &Mat3) -> f64 {
    let ata = g.transpose() * g;
    let ev = ata.symmetric_eigenvalues();
    ev.max().max(0.0).sqrt()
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

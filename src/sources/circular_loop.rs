//! Circular filament loop: B and its full Jacobian in closed form.
//!
//! Frame: the loop lies in the plane z = 0 of its local frame, centred on the origin, current
//! counter-clockwise seen from +z for `current > 0`. Units: m, A, T, T/m.
//!
//! Formulas (derived from the Biot–Savart integral with the substitution φ = π − 2θ,
//! `D² = g² (1 − m sin²θ)`, `g² = (R+ρ)² + z²`, `m = k² = 4Rρ/g²`, `kc² = ((R−ρ)² + z²)/g²`;
//! cf. Derby & Olbert, Am. J. Phys. 78 (2010) 229, and Simpson et al., NASA TM 2001 for the
//! K/E forms), with `C = μ0 I R / (π g³)` and the integrals of
//! [`loop_integrals`](super::elliptic::loop_integrals()):
//!
//! * `B_z = C (R J₃ − 3 m ρ H₅) = C ((R−ρ) J₃ + 2ρD)` (second form used near the wire)
//! * `B_ρ = 3 C z m H₅`, `B_ρ/ρ = 12 C z R H₅ / g²`
//! * `∂B_z/∂z = −3 C z (R J₅ − 5 m ρ H₇) / g² = −3 C z ((R−ρ) J₅ + 2ρC₅) / g²`
//! * `∂B_ρ/∂z = ∂B_z/∂ρ = C m (3 H₅ − 15 z² H₇ / g²)`
//! * `∂B_ρ/∂ρ = −B_ρ/ρ − ∂B_z/∂z` (∇·B = 0)
//!
//! All `H_n` are positive integrals evaluated without cancellation, so
//! the axis (ρ → 0, where `B_ρ/ρ` stays exact) and the far field (m → 0) keep full relative
//! accuracy. Singular set: the wire itself. Points within `1e-12·R` of the wire are reported
//! as on-source and contribute zero.

use super::axisym::{AxisFrame, CylindricalField};
use super::elliptic::{cel_bdh, loop_integrals};
use super::model::CircularLoop;
use crate::math::{FieldSample, FieldSource, MU0, Vec3};
use std::f64::consts::PI;

/// Relative distance to the wire below which a point counts as on the wire.
pub const LOOP_WIRE_TOL: f64 = 1e-12;

/// Field and cylindrical derivatives of a loop of `radius` (m) carrying `current` (A) at
/// local cylindrical coordinates `(rho ≥ 0, z)` (m). `None` on the wire (distance to the
/// wire ≤ [`LOOP_WIRE_TOL`]·radius).
#[inline]
pub fn loop_field_cylindrical(
    radius: f64,
    current: f64,
    rho: f64,
    z: f64,
) -> Option<CylindricalField> {
    let a = radius;
    let dr = a - rho;
    let d2 = dr * dr + z * z;
    if d2 <= (LOOP_WIRE_TOL * a) * (LOOP_WIRE_TOL * a) {
        return None;
    }
    let s = a + rho;
    let g2 = s * s + z * z;
    let ig2 = 1.0 / g2;
    let kc2 = d2 * ig2;
    let m = 4.0 * a * rho * ig2;
    let (b, d, h3) = cel_bdh(kc2.sqrt());
    let li = loop_integrals(m, kc2, b, d, h3);
    let c = MU0 * current * a / (PI * g2 * g2.sqrt());
    // R J₃ − 3mρH₅ and R J₅ − 5mρH₇: far/axis form, or near the wire (m > ½) the form
    // (R−ρ)J_n + 2ρC_n whose O(1/d²) parts are exactly antisymmetric about the wire.
    let (bz_br, dz_br) = if m <= 0.5 {
        (
            a * li.j3 - 3.0 * m * rho * li.h5,
            a * li.j5 - 5.0 * m * rho * li.h7,
        )
    } else {
        (
            dr * li.j3 + 2.0 * rho * li.d,
            dr * li.j5 + 2.0 * rho * li.c5,
        )
    };
    Some(CylindricalField::from_maxwell(
        rho,
        12.0 * c * z * a * li.h5 * ig2,
        c * bz_br,
        c * m * (3.0 * li.h5 - 15.0 * z * z * li.h7 * ig2),
        -3.0 * c * z * dz_br * ig2,
        0.0,
    ))
}

/// B (T) and Jacobian `G[(i,j)] = ∂B_i/∂x_j` (T/m) of `lp` at the global point `point` (m),
/// as a [`FieldSample`]; on the wire: zero field and `on_source = true`.
pub fn loop_field_and_jacobian(lp: &CircularLoop, point: &Vec3) -> FieldSample {
    let mut out = FieldSample::ZERO;
    lp.accumulate_field(std::slice::from_ref(point), std::slice::from_mut(&mut out));
    out
}

impl FieldSource for CircularLoop {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        let frame = AxisFrame::new(self.center, self.axis);
        let field = |rho, z| loop_field_cylindrical(self.radius, self.current, rho, z);
        for (p, o) in points.iter().zip(out.iter_mut()) {
            frame.accumulate_source(p, field, o);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat3;

    /// Direct Biot–Savart of a polygon-free loop: trapezoidal rule in φ (spectrally accurate
    /// for the periodic integrand when the point is not close to the wire).
    fn brute(a: f64, i: f64, p: Vec3) -> Vec3 {
        let n = 4000;
        let mut b = Vec3::zeros();
        for k in 0..n {
            let ph = 2.0 * PI * k as f64 / n as f64;
            let (s, c) = ph.sin_cos();
            let x = Vec3::new(a * c, a * s, 0.0);
            let dl = Vec3::new(-a * s, a * c, 0.0) * (2.0 * PI / n as f64);
            let r = p - x;
            b += dl.cross(&r) / r.norm().powi(3);
        }
        b * MU0 * i / (4.0 * PI)
    }

    fn lp(a: f64, i: f64) -> CircularLoop {
        CircularLoop {
            name: "t".into(),
            center: Vec3::zeros(),
            axis: Vec3::z(),
            radius: a,
            current: i,
        }
    }

    #[test]
    fn loop_matches_direct_biot_savart() {
        let l = lp(1.3, 2.0);
        for p in [
            Vec3::new(0.3, 0.2, 0.1),
            Vec3::new(2.0, -1.0, 0.5),
            Vec3::new(0.0, 0.0, 0.7),
            Vec3::new(1e-9, 0.0, -0.4),
            Vec3::new(1.0, 0.5, -0.3),
            Vec3::new(5.0, 1.0, 3.0),
        ] {
            let f = loop_field_and_jacobian(&l, &p);
            let r = brute(1.3, 2.0, p);
            assert!(
                (f.b - r).norm() < 1e-12 * r.norm(),
                "{p:?}: {:?} vs {r:?}",
                f.b
            );
        }
    }

    #[test]
    fn loop_on_axis_closed_form_and_axis_limits() {
        let (a, i) = (0.8, 3.0);
        for z in [-2.0, -0.1, 0.0, 0.5, 10.0] {
            let f = loop_field_cylindrical(a, i, 0.0, z).unwrap();
            let bz = MU0 * i * a * a / (2.0 * (a * a + z * z).powf(1.5));
            assert!((f.b_z - bz).abs() < 1e-15 * bz);
            // dBz/dz on axis = −3 z μ0 I a² / (2 (a²+z²)^{5/2}); Bρ/ρ = −½ dBz/dz
            let d = -3.0 * z * MU0 * i * a * a / (2.0 * (a * a + z * z).powf(2.5));
            assert!((f.db_z_dz - d).abs() < 1e-14 * bz / a);
            assert!((f.b_rho_over_rho + 0.5 * d).abs() < 1e-14 * bz / a);
            assert_eq!(f.b_rho, 0.0);
        }
    }

    #[test]
    fn loop_jacobian_matches_finite_differences() {
        let l = CircularLoop {
            name: "t".into(),
            center: Vec3::new(0.1, -0.2, 0.3),
            axis: Vec3::new(0.3, -0.5, 0.8).normalize(),
            radius: 0.9,
            current: -4.0,
        };
        for p in [
            Vec3::new(0.4, 0.3, 0.2),
            Vec3::new(2.0, 1.0, -1.0),
            Vec3::new(0.1, -0.2, 1.3),
        ] {
            let f = loop_field_and_jacobian(&l, &p);
            let h = 1e-5;
            let mut g = Mat3::zeros();
            for j in 0..3 {
                let mut e = Vec3::zeros();
                e[j] = h;
                let d = (loop_field_and_jacobian(&l, &(p + e)).b
                    - loop_field_and_jacobian(&l, &(p - e)).b)
                    / (2.0 * h);
                g.set_column(j, &d);
            }
            assert!((f.g - g).norm() < 1e-8 * f.g.norm(), "{:?} vs {:?}", f.g, g);
            assert!(f.g.trace().abs() < 1e-13 * f.g.norm());
            assert!((f.g - f.g.transpose()).norm() < 1e-13 * f.g.norm());
        }
    }

    #[test]
    fn overflowing_points_give_nan_promptly() {
        for (rho, z) in [
            (1e308, 0.0),
            (0.0, 1e308),
            (f64::NAN, 1.0),
            (1.0, f64::INFINITY),
        ] {
            let f = loop_field_cylindrical(2.0, 1.0, rho, z).unwrap();
            assert!(
                f.b_z.is_nan() && f.db_rho_dz.is_nan(),
                "({rho}, {z}): {f:?}"
            );
        }
    }

    #[test]
    fn on_wire_is_flagged_and_finite() {
        let l = lp(2.0, 1.0);
        let f = loop_field_and_jacobian(&l, &Vec3::new(2.0, 0.0, 0.0));
        assert!(f.on_source && f.b == Vec3::zeros());
        let f = loop_field_and_jacobian(&l, &Vec3::new(0.0, 2.0 + 1e-13, 1e-13));
        assert!(f.on_source);
        let f = loop_field_and_jacobian(&l, &Vec3::new(0.0, 2.0 + 1e-9, 0.0));
        assert!(
            !f.on_source && f.b.iter().all(|v| v.is_finite()) && f.g.iter().all(|v| v.is_finite())
        );
        // near the wire: B → μ0 I/(2π d)
        let d = 1e-7;
        let f = loop_field_and_jacobian(&l, &Vec3::new(2.0 + d, 0.0, 0.0));
        let b0 = MU0 / (2.0 * PI * d);
        assert!((f.b.norm() - b0).abs() < 1e-5 * b0);
    }
}

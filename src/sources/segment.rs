//! Straight filament segment and polylines (Biot–Savart in closed form).
//!
//! Frame: global; units m, A, T, T/m. For a segment from `a` to `b` carrying `I` (from a to
//! b), with `r₁ = x − a`, `r₂ = x − b`, `L₁ = |r₁|`, `L₂ = |r₂|`, `ℓ = b − a`:
//! `B = μ0 I/(4π) · (ℓ × r₁) f`, `f = (L₁ + L₂) / (L₁ L₂ P)`, `P = L₁L₂ + r₁·r₂`
//! (the standard form, e.g. Hanson & Hirshman, Phys. Plasmas 9 (2002) 4410; `r₁ × r₂ = ℓ × r₁`).
//! `P` is evaluated as `|r₁×r₂|²/(L₁L₂ − r₁·r₂)` when `r₁·r₂ < 0` (near the segment) to avoid
//! cancellation. Jacobian: `G = μ0 I/(4π) · ([ℓ]_× f + (ℓ×r₁) ⊗ ∇f)`, with
//! `∇f = f [(r̂₁+r̂₂)/(L₁+L₂) − r̂₁/L₁ − r̂₂/L₂ − ∇P/P]`, `∇P = L₂ r̂₁ + L₁ r̂₂ + r₁ + r₂`.
//!
//! Singular set: the segment itself. Points within `1e-12·|ℓ|` of it are on-source
//! (`None`). On the extension of the line beyond the ends `B = 0` and `G = μ0 I f [ℓ]_×/(4π)`
//! (finite), which the formula gives directly (no special case needed: `P = 2 L₁ L₂ > 0`).

use super::model::Polyline;
use crate::math::{FieldSample, FieldSource, MU0, Mat3, Vec3};

/// Relative distance to a segment below which a point counts as on the wire.
pub const SEGMENT_WIRE_TOL: f64 = 1e-12;

/// B (T) and Jacobian (T/m) at `x` of the straight segment `a → b` (m) carrying `current`
/// (A); `None` on the segment (see module docs).
#[inline]
pub fn segment_field_and_jacobian(
    a: &Vec3,
    b: &Vec3,
    current: f64,
    x: &Vec3,
) -> Option<(Vec3, Mat3)> {
    let l = b - a;
    let r1 = x - a;
    let r2 = x - b;
    let ll2 = l.norm_squared();
    let t = (r1.dot(&l) / ll2).clamp(0.0, 1.0);
    let dist2 = (r1 - l * t).norm_squared();
    if dist2 <= SEGMENT_WIRE_TOL * SEGMENT_WIRE_TOL * ll2 {
        return None;
    }
    let l1 = r1.norm();
    let l2 = r2.norm();
    let c = l.cross(&r1);
    let d = r1.dot(&r2);
    let p = if d >= 0.0 {
        l1 * l2 + d
    } else {
        c.norm_squared() / (l1 * l2 - d)
    };
    let k = MU0 * current / (4.0 * std::f64::consts::PI);
    let f = (l1 + l2) / (l1 * l2 * p);
    let u1 = r1 / l1;
    let u2 = r2 / l2;
    let grad_p = u1 * l2 + u2 * l1 + r1 + r2;
    let grad_f = ((u1 + u2) / (l1 + l2) - u1 / l1 - u2 / l2 - grad_p / p) * f;
    let bvec = c * (k * f);
    let lx = Mat3::new(0.0, -l.z, l.y, l.z, 0.0, -l.x, -l.y, l.x, 0.0);
    let g = (lx * f + c * grad_f.transpose()) * k;
    Some((bvec, g))
}

/// Sum of the segments of a polyline (closed adds last → first) at `x`.
pub fn polyline_field_and_jacobian(pl: &Polyline, x: &Vec3) -> FieldSample {
    let mut out = FieldSample::ZERO;
    accumulate_polyline(pl, x, &mut out);
    out
}

#[inline]
pub(crate) fn accumulate_polyline(pl: &Polyline, x: &Vec3, out: &mut FieldSample) {
    let n = pl.points.len();
    let nseg = if pl.closed { n } else { n.saturating_sub(1) };
    for i in 0..nseg {
        let a = &pl.points[i];
        let b = &pl.points[(i + 1) % n];
        if a == b {
            continue;
        }
        match segment_field_and_jacobian(a, b, pl.current, x) {
            Some((bb, g)) => {
                out.b += bb;
                out.g += g;
            }
            None => out.on_source = true,
        }
    }
}

impl FieldSource for Polyline {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            accumulate_polyline(self, p, o);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn infinite_wire_limit_and_direction() {
        // long segment along z, point at distance d on +x: B = μ0 I/(2π d) ŷ
        let (a, b) = (Vec3::new(0.0, 0.0, -1e4), Vec3::new(0.0, 0.0, 1e4));
        let d = 0.3;
        let (bb, g) = segment_field_and_jacobian(&a, &b, 2.0, &Vec3::new(d, 0.0, 0.0)).unwrap();
        let b0 = MU0 * 2.0 / (2.0 * PI * d);
        assert!((bb - Vec3::new(0.0, b0, 0.0)).norm() < 1e-8 * b0);
        // ∂B_y/∂x = −B/d
        assert!((g[(1, 0)] + b0 / d).abs() < 1e-8 * b0 / d);
    }

    #[test]
    fn finite_segment_matches_angle_formula_and_quadrature() {
        let (a, b) = (Vec3::new(0.1, -0.3, 0.2), Vec3::new(1.0, 0.4, -0.5));
        let x = Vec3::new(0.7, 0.9, 0.6);
        let (bb, _) = segment_field_and_jacobian(&a, &b, 1.5, &x).unwrap();
        // Gauss–Legendre quadrature of dl × r / r³
        let gr = crate::sources::gauss::rule(32);
        let mut q = Vec3::zeros();
        for (t, w) in gr.x.iter().zip(&gr.w) {
            let s = 0.5 * (t + 1.0);
            let p = a + (b - a) * s;
            let r = x - p;
            q += (b - a).cross(&r) / r.norm().powi(3) * (0.5 * w);
        }
        q *= MU0 * 1.5 / (4.0 * PI);
        assert!((bb - q).norm() < 1e-14 * q.norm());
    }

    #[test]
    fn on_segment_flags_and_extension_is_finite() {
        let (a, b) = (Vec3::zeros(), Vec3::new(0.0, 0.0, 1.0));
        assert!(segment_field_and_jacobian(&a, &b, 1.0, &Vec3::new(0.0, 0.0, 0.5)).is_none());
        assert!(segment_field_and_jacobian(&a, &b, 1.0, &Vec3::new(1e-13, 0.0, 1.0)).is_none());
        let (bb, g) = segment_field_and_jacobian(&a, &b, 1.0, &Vec3::new(0.0, 0.0, 2.0)).unwrap();
        assert_eq!(bb, Vec3::zeros());
        assert!(g.iter().all(|v| v.is_finite()));
        // limit: G = k f [ℓ]×, f = (L1+L2)/(L1 L2 · 2 L1 L2) with L1=2, L2=1 → 3/8
        let k = MU0 / (4.0 * PI);
        assert!((g[(1, 0)] - k * 3.0 / 8.0).abs() < 1e-15 * k);
        // compare with a point slightly off the extension line
        let (_, g2) = segment_field_and_jacobian(&a, &b, 1.0, &Vec3::new(1e-7, 0.0, 2.0)).unwrap();
        assert!((g - g2).norm() < 1e-6 * g.norm());
    }
}

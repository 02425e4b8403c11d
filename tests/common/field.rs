//! Shared helpers of the field tests (a module of the `field` test binary and of the
//! kernels bench; it has no tests of its own).
#![allow(dead_code)]

use fluxmap::math::Vec3;
use fluxmap::sources::SourceModel;

/// `n` deterministic points (xorshift from `seed`) in the cavern box |x|, |y| ≤ 15 m,
/// |z| ≤ 33 m, outside the windings of `model`'s solenoids.
pub fn cavern_points(n: usize, model: &SourceModel, seed: u64) -> Vec<Vec3> {
    let mut state = seed;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut pts = Vec::with_capacity(n);
    while pts.len() < n {
        let p = Vec3::new(
            30.0 * next() - 15.0,
            30.0 * next() - 15.0,
            66.0 * next() - 33.0,
        );
        let inside = model.solenoids.iter().any(|s| {
            let q = p - s.center;
            let rho = q.x.hypot(q.y);
            rho >= s.inner_radius && rho <= s.outer_radius && q.z.abs() <= 0.5 * s.length
        });
        if !inside {
            pts.push(p);
        }
    }
    pts
}

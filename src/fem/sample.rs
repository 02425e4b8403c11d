//! Field samples on circles and lines (for CSV output, multipole fits, comparisons).
//!
//! Circle samples are at `θ_k = 2πk/N` (k = 0..N) measured from the +x axis (the +r axis in
//! axisymmetric problems) counter-clockwise, with the polar components about the circle's
//! centre `B_r = B_x cos θ + B_y sin θ`, `B_θ = −B_x sin θ + B_y cos θ` (in axisymmetric
//! problems "x, y" are `r, z`, so these are polar components in the (r, z) half-plane,
//! not the cylindrical `B_r`). Line samples are `N ≥ 2` equally spaced points from `a` to
//! `b` inclusive. A sample point outside the mesh is an error naming the point (use
//! [`FieldProbe::b_at_many`] to get `None` per point instead).

use super::locate::FieldProbe;
use crate::math::Vec2;
use std::f64::consts::PI;
use thiserror::Error;

/// Errors of the sampling helpers.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SampleError {
    /// A sample point is outside the mesh.
    #[error("{what} sample {index} at ({x:.6e}, {y:.6e}) m is outside the mesh")]
    OutsideMesh {
        /// "circle" or "line".
        what: &'static str,
        /// Sample index.
        index: usize,
        /// x (or r) of the point (m).
        x: f64,
        /// y (or z) of the point (m).
        y: f64,
    },
    /// Invalid sampling parameters.
    #[error("invalid {what} sampling: {reason}")]
    Invalid {
        /// "circle" or "line".
        what: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// One sample on a circle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CircleSample {
    /// Angle from +x (rad), in `[0, 2π)`.
    pub theta: f64,
    /// Point (m).
    pub point: Vec2,
    /// Potential (Wb/m).
    pub a: f64,
    /// Cartesian B (T): `(B_x, B_y)` or `(B_r, B_z)`.
    pub b: Vec2,
    /// Radial component about the circle centre (T).
    pub br: f64,
    /// Tangential (counter-clockwise) component (T).
    pub btheta: f64,
}

/// One sample on a line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSample {
    /// Distance from the start point (m).
    pub s: f64,
    /// Point (m).
    pub point: Vec2,
    /// Potential (Wb/m).
    pub a: f64,
    /// Cartesian B (T).
    pub b: Vec2,
}

fn finite2(p: Vec2) -> bool {
    p.x.is_finite() && p.y.is_finite()
}

/// Estimated bytes of sampling `points` points and keeping them as output rows: one
/// [`CircleSample`] (the larger of the sample types) and a CSV row of ≈ 9 numbers in
/// `{:e}` form (≈ 200 B) per point. Saturates at `u64::MAX`.
pub fn sample_bytes(points: u64) -> u64 {
    points.saturating_mul(std::mem::size_of::<CircleSample>() as u64 + 200)
}

/// B on the circle of `radius` about `center` at `n` equally spaced angles (see the
/// module docs).
pub fn sample_circle(
    probe: &FieldProbe<'_>,
    center: Vec2,
    radius: f64,
    n: usize,
) -> Result<Vec<CircleSample>, SampleError> {
    let what = "circle";
    if !(radius.is_finite() && radius > 0.0 && finite2(center)) || n == 0 {
        return Err(SampleError::Invalid {
            what,
            reason: format!(
                "need a finite centre, radius > 0 and N ≥ 1 (centre {:?}, radius \
                 {radius}, N = {n})",
                center.as_slice()
            ),
        });
    }
    let pts: Vec<(Vec2, f64, f64, f64)> = (0..n)
        .map(|k| {
            let th = 2.0 * PI * k as f64 / n as f64;
            let (s, c) = th.sin_cos();
            (center + Vec2::new(c, s) * radius, th, c, s)
        })
        .collect();
    let xy: Vec<Vec2> = pts.iter().map(|p| p.0).collect();
    let vals = probe.ab_at_many(&xy);
    pts.iter()
        .zip(vals)
        .enumerate()
        .map(|(k, (&(point, theta, c, s), v))| {
            let (a, b) = v.ok_or(SampleError::OutsideMesh {
                what,
                index: k,
                x: point.x,
                y: point.y,
            })?;
            Ok(CircleSample {
                theta,
                point,
                a,
                b,
                br: b.x * c + b.y * s,
                btheta: -b.x * s + b.y * c,
            })
        })
        .collect()
}

/// B at `n ≥ 2` equally spaced points from `a` to `b` inclusive.
pub fn sample_line(
    probe: &FieldProbe<'_>,
    a: Vec2,
    b: Vec2,
    n: usize,
) -> Result<Vec<LineSample>, SampleError> {
    let what = "line";
    if !finite2(a) || !finite2(b) || n < 2 {
        return Err(SampleError::Invalid {
            what,
            reason: format!(
                "need finite end points and N ≥ 2 (from {:?} to {:?}, N = {n})",
                a.as_slice(),
                b.as_slice()
            ),
        });
    }
    let len = (b - a).norm();
    let pts: Vec<(Vec2, f64)> = (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            (a + (b - a) * t, t * len)
        })
        .collect();
    let xy: Vec<Vec2> = pts.iter().map(|p| p.0).collect();
    let vals = probe.ab_at_many(&xy);
    pts.iter()
        .zip(vals)
        .enumerate()
        .map(|(k, (&(point, s), v))| {
            let (pa, pb) = v.ok_or(SampleError::OutsideMesh {
                what,
                index: k,
                x: point.x,
                y: point.y,
            })?;
            Ok(LineSample {
                s,
                point,
                a: pa,
                b: pb,
            })
        })
        .collect()
}

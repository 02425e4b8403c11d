//! Interpolation of gridded field maps: a [`FieldMap`] holds B and its Jacobian G at the
//! nodes of a regular [`Grid3`] and evaluates both anywhere inside the grid box.
//!
//! # Methods and accuracy
//!
//! Both methods interpolate **B and the stored nodal G independently** with the same
//! tensor-product scheme (G is *not* the derivative of the B interpolant, which would lose
//! one order; the interpolated G is therefore consistent with ∇B only to the scheme's
//! order). With node spacing h and a field smooth on the grid box:
//!
//! - [`Method::Trilinear`]: 2×2×2 nodes, error `≤ h²/8 · Σ_axes max|∂²f/∂x_a²|`
//!   (O(h²)); exact for fields that are (multi)linear in x, y, z. Values are continuous
//!   (C⁰) across cell faces, derivatives are not.
//! - [`Method::Tricubic`]: cubic Lagrange interpolation on the 4×4×4 stencil around the
//!   cell (nodes `i−1 … i+2` per axis), shifted to a one-sided stencil (`0…3` or
//!   `n−4 … n−1`) in the first and last cell, so the order holds up to the boundary.
//!   Error O(h⁴): `≤ 3/128 · h⁴ · max|∂⁴f/∂x_a⁴|` per axis in interior cells, at most
//!   `h⁴/24 · max|∂⁴f|` per axis in the boundary cells. Exact for polynomials of
//!   degree ≤ 3 in each coordinate. C⁰ across cell faces (not C¹ like a spline).
//!   Axes with 3 nodes use quadratic and with 2 nodes linear interpolation.
//!
//! A single-node axis (`n = 1`, a planar map) contributes no interpolation: the map is
//! only defined on that plane (within [`Axis::tolerance`](super::grid::Axis::tolerance)).
//!
//! # Outside the grid
//!
//! [`FieldMap::sample`] and [`FieldMap::sample_many`] return [`OutsideGrid`] (naming the
//! point and the grid bounds) for a point outside the box. The [`FieldSource`]
//! implementation, which has no error channel, **clamps** each coordinate to the box,
//! i.e. returns the value at the nearest boundary point: callers that may leave the map
//! (trajectories, probes) must check [`FieldMap::contains`] themselves. NaN coordinates
//! give NaN results.
//!
//! `on_source` of a sample is true when any node of the stencil with a nonzero weight is
//! flagged (mask from the map's `/on_source`, attached with [`FieldMap::with_on_source`] or
//! taken from the source by [`FieldMap::from_source`]): the value is then contaminated by a
//! node where the sampled field was singular.

use super::grid::{Axis, Grid3};
use crate::math::{FieldSample, FieldSource, Mat3, Vec3};
use rayon::prelude::*;

/// Batches at least this large are evaluated in parallel by the `FieldSource` impl.
const PAR_THRESHOLD: usize = 4096;

/// Interpolation scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Trilinear (O(h²)).
    Trilinear,
    /// Tricubic Lagrange on the 4×4×4 stencil (O(h⁴)).
    #[default]
    Tricubic,
}

/// A point outside the map grid (checked API).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "point ({}, {}, {}) m is outside the map grid [{}, {}] × [{}, {}] × [{}, {}] m",
    point.x, point.y, point.z, min.x, max.x, min.y, max.y, min.z, max.z
)]
pub struct OutsideGrid {
    /// The requested point (m).
    pub point: Vec3,
    /// Lower grid corner (m).
    pub min: Vec3,
    /// Upper grid corner (m).
    pub max: Vec3,
}

/// Inconsistent map data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FieldMapError {
    /// An array does not have one entry per grid node.
    #[error("map array {what} has {found} entries, the grid has {expected} nodes")]
    LengthMismatch {
        /// `"B"`, `"gradB"` or `"on_source"`.
        what: &'static str,
        /// Grid node count.
        expected: usize,
        /// Entries given.
        found: usize,
    },
}

/// B and G on the nodes of a regular grid, in memory; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct FieldMap {
    grid: Grid3,
    b: Vec<Vec3>,
    g: Vec<Mat3>,
    on_source: Option<Vec<bool>>,
    method: Method,
}

/// Interpolation stencil along one axis: first node and up to 4 weights.
#[derive(Debug, Clone, Copy)]
struct Stencil {
    start: usize,
    len: usize,
    w: [f64; 4],
}

fn stencil(axis: &Axis, x: f64, method: Method) -> Stencil {
    let n = axis.n();
    if n == 1 {
        return Stencil {
            start: 0,
            len: 1,
            w: [1.0, 0.0, 0.0, 0.0],
        };
    }
    let h = axis.spacing();
    let t = ((x - axis.start()) / h).clamp(0.0, (n - 1) as f64);
    // NaN survives `clamp`; `as usize` maps it to 0 and the weights stay NaN.
    let cell = (t.floor() as usize).min(n - 2);
    match (method, n) {
        (Method::Trilinear, _) | (_, 2) => {
            let u = t - cell as f64;
            Stencil {
                start: cell,
                len: 2,
                w: [1.0 - u, u, 0.0, 0.0],
            }
        }
        (Method::Tricubic, 3) => {
            let u = t;
            Stencil {
                start: 0,
                len: 3,
                w: [
                    0.5 * (u - 1.0) * (u - 2.0),
                    -u * (u - 2.0),
                    0.5 * u * (u - 1.0),
                    0.0,
                ],
            }
        }
        (Method::Tricubic, _) => {
            let start = cell.saturating_sub(1).min(n - 4);
            let u = t - start as f64;
            let (u1, u2, u3) = (u - 1.0, u - 2.0, u - 3.0);
            Stencil {
                start,
                len: 4,
                w: [
                    -u1 * u2 * u3 / 6.0,
                    0.5 * u * u2 * u3,
                    -0.5 * u * u1 * u3,
                    u * u1 * u2 / 6.0,
                ],
            }
        }
    }
}

impl FieldMap {
    /// Map from nodal B and G (`g[n][(i, j)] = ∂B_i/∂x_j`) in grid order (x slowest); the
    /// default method is [`Method::Tricubic`].
    pub fn new(grid: Grid3, b: Vec<Vec3>, g: Vec<Mat3>) -> Result<FieldMap, FieldMapError> {
        let expected = grid.len();
        for (what, found) in [("B", b.len()), ("gradB", g.len())] {
            if found != expected {
                return Err(FieldMapError::LengthMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        Ok(FieldMap {
            grid,
            b,
            g,
            on_source: None,
            method: Method::default(),
        })
    }

    /// Sample a field source at every node (in parallel over x-planes).
    pub fn from_source(grid: Grid3, source: &dyn FieldSource) -> FieldMap {
        let nx = grid.x.n();
        let planes: Vec<Vec<FieldSample>> = (0..nx)
            .into_par_iter()
            .map(|i| source.field_and_jacobian(&grid.slab_points_vec(i..i + 1)))
            .collect();
        let mut b = Vec::with_capacity(grid.len());
        let mut g = Vec::with_capacity(grid.len());
        let mut on = Vec::with_capacity(grid.len());
        for s in planes.iter().flatten() {
            b.push(s.b);
            g.push(s.g);
            on.push(s.on_source);
        }
        FieldMap {
            grid,
            b,
            g,
            on_source: on.iter().any(|&x| x).then_some(on),
            method: Method::default(),
        }
    }

    /// Attach the on-source mask (one flag per node, grid order).
    pub fn with_on_source(mut self, mask: Vec<bool>) -> Result<FieldMap, FieldMapError> {
        if mask.len() != self.grid.len() {
            return Err(FieldMapError::LengthMismatch {
                what: "on_source",
                expected: self.grid.len(),
                found: mask.len(),
            });
        }
        self.on_source = Some(mask);
        Ok(self)
    }

    /// Set the method used by the [`FieldSource`] implementation.
    pub fn with_method(mut self, method: Method) -> FieldMap {
        self.method = method;
        self
    }

    /// The method used by the [`FieldSource`] implementation.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The grid.
    pub fn grid(&self) -> &Grid3 {
        &self.grid
    }

    /// Nodal B (grid order).
    pub fn b(&self) -> &[Vec3] {
        &self.b
    }

    /// Nodal G (grid order).
    pub fn g(&self) -> &[Mat3] {
        &self.g
    }

    /// True when `p` is inside the grid box (see [`Grid3::contains`]).
    pub fn contains(&self, p: &Vec3) -> bool {
        self.grid.contains(p)
    }

    fn outside(&self, p: Vec3) -> OutsideGrid {
        OutsideGrid {
            point: p,
            min: self.grid.min_corner(),
            max: self.grid.max_corner(),
        }
    }

    /// Interpolated B and G at `p`, or [`OutsideGrid`].
    pub fn sample(&self, p: Vec3, method: Method) -> Result<FieldSample, OutsideGrid> {
        if !self.contains(&p) {
            return Err(self.outside(p));
        }
        Ok(self.sample_clamped(p, method))
    }

    /// Interpolated B and G at the point of the grid box nearest to `p` (each coordinate
    /// clamped); never fails.
    pub fn sample_clamped(&self, p: Vec3, method: Method) -> FieldSample {
        let sx = stencil(&self.grid.x, p.x, method);
        let sy = stencil(&self.grid.y, p.y, method);
        let sz = stencil(&self.grid.z, p.z, method);
        // Sum along z first (contiguous nodes), then weight each column by w_x w_y: B and the
        // nine ∂B_i/∂x_j as one 12-vector. This is the inner loop of every map lookup (the
        // blimp runner calls it at each integrator stage).
        let mut acc = [0.0f64; 12];
        for a in 0..sx.len {
            for c in 0..sy.len {
                let row = self.grid.index(sx.start + a, sy.start + c, sz.start);
                let mut col = [0.0f64; 12];
                for (d, &w) in sz.w[..sz.len].iter().enumerate() {
                    let (bn, gn) = (&self.b[row + d], &self.g[row + d]);
                    for k in 0..3 {
                        col[k] += w * bn[k];
                    }
                    for (k, gk) in gn.iter().enumerate() {
                        col[3 + k] += w * gk;
                    }
                }
                let wxy = sx.w[a] * sy.w[c];
                for k in 0..12 {
                    acc[k] += wxy * col[k];
                }
            }
        }
        let on = self.on_source.as_ref().is_some_and(|m| {
            (0..sx.len).any(|a| {
                (0..sy.len).any(|c| {
                    let row = self.grid.index(sx.start + a, sy.start + c, sz.start);
                    (0..sz.len).any(|d| m[row + d] && sx.w[a] * sy.w[c] * sz.w[d] != 0.0)
                })
            })
        });
        let b = Vec3::new(acc[0], acc[1], acc[2]);
        // nalgebra iterates column-major: acc[3 + k] is element k in column-major order.
        let g = Mat3::from_column_slice(&acc[3..12]);
        FieldSample {
            b,
            g,
            on_source: on,
        }
    }

    /// [`sample`](Self::sample) at every point (serial); the first point outside the grid
    /// is the error.
    pub fn sample_many(
        &self,
        points: &[Vec3],
        method: Method,
    ) -> Result<Vec<FieldSample>, OutsideGrid> {
        points.iter().map(|&p| self.sample(p, method)).collect()
    }

    /// Parallel (rayon) [`sample_many`](Self::sample_many); identical results.
    pub fn par_sample_many(
        &self,
        points: &[Vec3],
        method: Method,
    ) -> Result<Vec<FieldSample>, OutsideGrid> {
        if let Some(&p) = points.iter().find(|p| !self.contains(p)) {
            return Err(self.outside(p));
        }
        Ok(points
            .par_iter()
            .map(|&p| self.sample_clamped(p, method))
            .collect())
    }
}

impl FieldSource for FieldMap {
    /// Adds the interpolated field ([`FieldMap::method`]) at each point, **clamping points
    /// outside the grid to the boundary** (check [`FieldMap::contains`] first where that
    /// matters). Batches of 4096 points or more are evaluated in parallel.
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        let m = self.method;
        let add = |(p, o): (&Vec3, &mut FieldSample)| o.accumulate(&self.sample_clamped(*p, m));
        if points.len() >= PAR_THRESHOLD {
            points.par_iter().zip(out.par_iter_mut()).for_each(add);
        } else {
            points.iter().zip(out.iter_mut()).for_each(add);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stencil_weights_sum_to_one_and_stay_in_range() {
        let a = Axis::new(0.0, 1.0, 11).unwrap();
        for method in [Method::Trilinear, Method::Tricubic] {
            for k in 0..=200 {
                let x = k as f64 / 200.0;
                let s = stencil(&a, x, method);
                assert!(s.start + s.len <= 11);
                let sum: f64 = s.w[..s.len].iter().sum();
                assert!((sum - 1.0).abs() < 1e-14, "{method:?} {x} {sum}");
            }
        }
        // Out-of-range coordinates clamp to the end nodes.
        let s = stencil(&a, 5.0, Method::Tricubic);
        assert_eq!((s.start, s.len), (7, 4));
        assert!((s.w[3] - 1.0).abs() < 1e-15);
    }
}

//! Regular (uniformly spaced) 3-D grids: the node layout of every field map.
//!
//! An [`Axis`] is a `linspace(start, stop, n)`; a [`Grid3`] is the tensor product of three
//! axes. Nodes are stored in **C order with x slowest and z fastest**, the order of the HDF5
//! datasets of SPEC §6: the linear index of node `(i, j, k)` is `(i·ny + j)·nz + k`.
//!
//! Parsing `"A:B:N"` strings is the CLI's job; this module only validates numbers.

use crate::math::Vec3;
use std::ops::Range;

/// Why an axis or grid was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// `start` or `stop` is NaN or infinite.
    #[error("axis bound {which} = {value} is not finite")]
    NonFinite {
        /// `"start"` or `"stop"`.
        which: &'static str,
        /// The offending value.
        value: f64,
    },
    /// An axis needs at least one node.
    #[error("axis must have at least one point (n = 0 given)")]
    NoPoints,
    /// With `n > 1` the axis must be strictly increasing.
    #[error("axis with n = {n} points needs start < stop (got start = {start}, stop = {stop})")]
    NotIncreasing {
        /// Requested start.
        start: f64,
        /// Requested stop.
        stop: f64,
        /// Requested number of points.
        n: usize,
    },
    /// With `n = 1` the axis is the single plane `start` and `stop` must equal it.
    #[error("axis with a single point needs start == stop (got start = {start}, stop = {stop})")]
    SinglePointRange {
        /// Requested start.
        start: f64,
        /// Requested stop.
        stop: f64,
    },
    /// The spacing `(stop − start)/(n − 1)` underflowed to zero or is not finite.
    #[error("axis [{start}, {stop}] with n = {n} has a degenerate spacing")]
    DegenerateSpacing {
        /// Requested start.
        start: f64,
        /// Requested stop.
        stop: f64,
        /// Requested number of points.
        n: usize,
    },
    /// `nx·ny·nz` (times the largest per-node payload) does not fit in memory indices.
    #[error("grid {nx}×{ny}×{nz} has too many points")]
    TooLarge {
        /// Points along x.
        nx: usize,
        /// Points along y.
        ny: usize,
        /// Points along z.
        nz: usize,
    },
}

/// One grid axis: `n` equally spaced coordinates from `start` to `stop` inclusive (m).
///
/// Invariants (checked by [`Axis::new`]): both bounds finite, `n ≥ 1`, `start < stop` when
/// `n > 1`, and `start == stop` when `n = 1` (a single plane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    start: f64,
    stop: f64,
    n: usize,
}

impl Axis {
    /// Validated `linspace(start, stop, n)`.
    pub fn new(start: f64, stop: f64, n: usize) -> Result<Axis, GridError> {
        if !start.is_finite() {
            return Err(GridError::NonFinite {
                which: "start",
                value: start,
            });
        }
        if !stop.is_finite() {
            return Err(GridError::NonFinite {
                which: "stop",
                value: stop,
            });
        }
        match n {
            0 => Err(GridError::NoPoints),
            1 if start != stop => Err(GridError::SinglePointRange { start, stop }),
            1 => Ok(Axis { start, stop, n }),
            _ if start >= stop => Err(GridError::NotIncreasing { start, stop, n }),
            _ => {
                let h = (stop - start) / (n - 1) as f64;
                if !(h.is_finite() && h > 0.0) {
                    return Err(GridError::DegenerateSpacing { start, stop, n });
                }
                Ok(Axis { start, stop, n })
            }
        }
    }

    /// A single-plane axis at `x` (`n = 1`).
    pub fn single(x: f64) -> Result<Axis, GridError> {
        Axis::new(x, x, 1)
    }

    /// First coordinate (m).
    pub fn start(&self) -> f64 {
        self.start
    }

    /// Last coordinate (m); equals [`start`](Self::start) when `n = 1`.
    pub fn stop(&self) -> f64 {
        self.stop
    }

    /// Number of nodes (≥ 1).
    pub fn n(&self) -> usize {
        self.n
    }

    /// Node spacing `(stop − start)/(n − 1)` (m); `0` for a single-plane axis.
    pub fn spacing(&self) -> f64 {
        if self.n > 1 {
            (self.stop - self.start) / (self.n - 1) as f64
        } else {
            0.0
        }
    }

    /// Coordinate of node `i` (like numpy's `linspace`: `start + i·h`, and exactly `stop` for
    /// the last node). Indices past the end extrapolate linearly.
    pub fn coordinate(&self, i: usize) -> f64 {
        if i + 1 == self.n {
            self.stop
        } else {
            self.start + i as f64 * self.spacing()
        }
    }

    /// All node coordinates.
    pub fn coordinates(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.coordinate(i)).collect()
    }

    /// Tolerance used by [`contains`](Self::contains): `1e-9` of the spacing, or of
    /// `max(1 m, |start|)` for a single-plane axis, so that coordinates produced by
    /// round-off-prone arithmetic on the bounds still count as inside.
    pub fn tolerance(&self) -> f64 {
        if self.n > 1 {
            1e-9 * self.spacing()
        } else {
            1e-9 * self.start.abs().max(1.0)
        }
    }

    /// True when `x` lies in `[start − tol, stop + tol]` (see [`tolerance`](Self::tolerance)).
    /// NaN is never inside.
    pub fn contains(&self, x: f64) -> bool {
        let tol = self.tolerance();
        x >= self.start - tol && x <= self.stop + tol
    }
}

/// A regular 3-D grid, the tensor product of three axes (FCC frame, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid3 {
    /// Axis along x (slowest-varying index `i`).
    pub x: Axis,
    /// Axis along y (index `j`).
    pub y: Axis,
    /// Axis along z (fastest-varying index `k`).
    pub z: Axis,
}

impl Grid3 {
    /// Grid from three axes; rejects grids whose node count (times 9 components of 8 bytes,
    /// the `gradB` payload) overflows `usize`.
    pub fn new(x: Axis, y: Axis, z: Axis) -> Result<Grid3, GridError> {
        let too_large = GridError::TooLarge {
            nx: x.n,
            ny: y.n,
            nz: z.n,
        };
        x.n.checked_mul(y.n)
            .and_then(|v| v.checked_mul(z.n))
            .and_then(|v| v.checked_mul(72))
            .ok_or(too_large)?;
        Ok(Grid3 { x, y, z })
    }

    /// Number of nodes `nx·ny·nz`.
    pub fn len(&self) -> usize {
        self.x.n * self.y.n * self.z.n
    }

    /// Always false: every axis has at least one node.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// `[nx, ny, nz]`.
    pub fn shape(&self) -> [usize; 3] {
        [self.x.n, self.y.n, self.z.n]
    }

    /// Number of nodes in one x-plane, `ny·nz`.
    pub fn plane_len(&self) -> usize {
        self.y.n * self.z.n
    }

    /// Position of node `(i, j, k)` (m).
    pub fn point(&self, i: usize, j: usize, k: usize) -> Vec3 {
        Vec3::new(
            self.x.coordinate(i),
            self.y.coordinate(j),
            self.z.coordinate(k),
        )
    }

    /// Linear C-order index `(i·ny + j)·nz + k` of node `(i, j, k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.y.n + j) * self.z.n + k
    }

    /// Inverse of [`index`](Self::index): `(i, j, k)` of linear index `idx`.
    #[inline]
    pub fn unravel(&self, idx: usize) -> (usize, usize, usize) {
        let k = idx % self.z.n;
        let ij = idx / self.z.n;
        (ij / self.y.n, ij % self.y.n, k)
    }

    /// Linear index range of the x-slab `i0..i1` (contiguous in C order).
    pub fn slab_range(&self, slab: Range<usize>) -> Range<usize> {
        slab.start * self.plane_len()..slab.end * self.plane_len()
    }

    /// Iterator over the node positions of the x-slab `i0..i1`, in storage order
    /// (i, then j, then k fastest). `i1` is clamped to `nx`.
    pub fn slab_points(&self, slab: Range<usize>) -> impl ExactSizeIterator<Item = Vec3> + '_ {
        let end = slab.end.min(self.x.n);
        let start = slab.start.min(end);
        let r = self.slab_range(start..end);
        r.map(move |idx| {
            let (i, j, k) = self.unravel(idx);
            self.point(i, j, k)
        })
    }

    /// Node positions of the x-slab `i0..i1` collected into a vector.
    pub fn slab_points_vec(&self, slab: Range<usize>) -> Vec<Vec3> {
        self.slab_points(slab).collect()
    }

    /// Lower corner `(x.start, y.start, z.start)`.
    pub fn min_corner(&self) -> Vec3 {
        Vec3::new(self.x.start, self.y.start, self.z.start)
    }

    /// Upper corner `(x.stop, y.stop, z.stop)`.
    pub fn max_corner(&self) -> Vec3 {
        Vec3::new(self.x.stop, self.y.stop, self.z.stop)
    }

    /// True when `p` lies inside the grid box (each axis with its
    /// [`tolerance`](Axis::tolerance)).
    pub fn contains(&self, p: &Vec3) -> bool {
        self.x.contains(p.x) && self.y.contains(p.y) && self.z.contains(p.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_validation() {
        assert!(Axis::new(0.0, 1.0, 11).is_ok());
        assert_eq!(Axis::new(0.0, 1.0, 0), Err(GridError::NoPoints));
        assert!(matches!(
            Axis::new(1.0, 0.0, 3),
            Err(GridError::NotIncreasing { .. })
        ));
        assert!(matches!(
            Axis::new(0.0, 0.0, 3),
            Err(GridError::NotIncreasing { .. })
        ));
        assert!(matches!(
            Axis::new(0.0, 1.0, 1),
            Err(GridError::SinglePointRange { .. })
        ));
        assert!(Axis::new(2.5, 2.5, 1).is_ok());
        assert!(matches!(
            Axis::new(f64::NAN, 1.0, 3),
            Err(GridError::NonFinite { which: "start", .. })
        ));
        assert!(matches!(
            Axis::new(0.0, f64::INFINITY, 3),
            Err(GridError::NonFinite { which: "stop", .. })
        ));
    }

    #[test]
    fn coordinates_are_linspace() {
        let a = Axis::new(-1.0, 1.0, 5).unwrap();
        assert_eq!(a.coordinates(), vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(a.spacing(), 0.5);
        let s = Axis::single(3.0).unwrap();
        assert_eq!(s.coordinates(), vec![3.0]);
        assert_eq!(s.spacing(), 0.0);
        assert!(s.contains(3.0) && !s.contains(3.1));
    }

    #[test]
    fn index_order_is_c_order_x_slowest() {
        let g = Grid3::new(
            Axis::new(0.0, 1.0, 2).unwrap(),
            Axis::new(0.0, 2.0, 3).unwrap(),
            Axis::new(0.0, 3.0, 4).unwrap(),
        )
        .unwrap();
        assert_eq!(g.len(), 24);
        assert_eq!(g.shape(), [2, 3, 4]);
        let mut n = 0;
        for i in 0..2 {
            for j in 0..3 {
                for k in 0..4 {
                    assert_eq!(g.index(i, j, k), n);
                    assert_eq!(g.unravel(n), (i, j, k));
                    n += 1;
                }
            }
        }
        let pts = g.slab_points_vec(1..2);
        assert_eq!(pts.len(), 12);
        assert_eq!(pts[0], g.point(1, 0, 0));
        assert_eq!(pts[5], g.point(1, 1, 1));
        assert_eq!(g.slab_range(1..2), 12..24);
    }

    #[test]
    fn too_large_grid_is_rejected() {
        let a = Axis::new(0.0, 1.0, usize::MAX / 2).unwrap();
        assert!(matches!(
            Grid3::new(a, a, a),
            Err(GridError::TooLarge { .. })
        ));
    }
}

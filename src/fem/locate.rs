//! Fast point location on a triangle mesh and point evaluation of a [`Solution`].
//!
//! [`PointLocator`] is a bounding-volume hierarchy (binary AABB tree) over the triangles,
//! built once in `O(n log n)`: leaves of at most [`LEAF_SIZE`] triangles, split at the
//! median centroid along the longer axis. A query descends into every child whose box
//! contains the point and tests the triangles of the leaves it reaches, so it costs
//! `O(log n)` box tests plus a few barycentric tests, independently of how strongly the mesh
//! is graded (a uniform bucket grid degrades on meshes whose element size spans several
//! decades, e.g. an air gap next to a far-field exterior).
//!
//! # Robustness
//! A point is accepted in a triangle when all its barycentric coordinates are
//! `≥ −`[`BARY_TOL`] (boxes are inflated accordingly). Among the candidate triangles the one
//! with the largest minimum barycentric coordinate is returned, so a point on a shared
//! edge or vertex gets one of the adjacent elements (any is fine: the potential is
//! continuous; B may differ between the two sides), and a point a hair outside the mesh
//! boundary (≤ 1e-10 of the element size, round-off) is still found. Points farther
//! outside, and non-finite points, give `None`. The returned barycentric coordinates are
//! clamped to the triangle (non-negative, summing to 1).

use super::error::FemError;
use super::post::Solution;
use super::space::{FeSpace, TriangleGeometry};
use crate::math::Vec2;
use crate::mesh::Mesh2d;
use rayon::prelude::*;

/// Maximum number of triangles per leaf of the tree.
pub const LEAF_SIZE: usize = 8;
/// Barycentric tolerance for "inside" (relative to the element: a point within about
/// `1e-10 × element size` of a triangle counts as in it).
pub const BARY_TOL: f64 = 1e-10;
/// Batches at least this large are evaluated in parallel (rayon).
const PAR_MIN: usize = 4096;
/// Batches at least this large are processed in Morton order.
const SORT_MIN: usize = 256;

#[derive(Clone, Copy, Debug)]
struct TreeNode {
    /// `[xmin, ymin, xmax, ymax]` of everything below (inflated).
    bbox: [f64; 4],
    /// Leaf: `start` into `order`, `count > 0`. Inner: `start` = left child index,
    /// right child = `start + 1`... stored explicitly in `right`; `count == 0`.
    start: u32,
    right: u32,
    count: u32,
}

/// Affine map of one triangle: `λ1 = g1·(p − v0)`, `λ2 = g2·(p − v0)`, `λ0 = 1 − λ1 − λ2`.
#[derive(Clone, Copy, Debug)]
struct Affine {
    v0: Vec2,
    g1: Vec2,
    g2: Vec2,
}

impl Affine {
    #[inline]
    fn bary(&self, p: Vec2) -> [f64; 3] {
        let d = p - self.v0;
        let l1 = self.g1.dot(&d);
        let l2 = self.g2.dot(&d);
        [1.0 - l1 - l2, l1, l2]
    }
}

/// Point-location index over the triangles of a mesh (see the module docs).
#[derive(Clone, Debug)]
pub struct PointLocator {
    tree: Vec<TreeNode>,
    /// Triangle index (original numbering) of each slot, in tree order.
    order: Vec<u32>,
    /// Affine maps in tree order (cache-friendly leaf scans).
    maps: Vec<Affine>,
    n_elements: usize,
}

impl PointLocator {
    /// Index the triangles of `mesh`. Errors: a node index out of range, a non-finite
    /// node, a degenerate or clockwise triangle (element named), more than `u32::MAX`
    /// triangles.
    pub fn new(mesh: &Mesh2d) -> Result<PointLocator, FemError> {
        let nn = mesh.nodes.len();
        let mut geo = Vec::with_capacity(mesh.triangles.len());
        for (e, t) in mesh.triangles.iter().enumerate() {
            if t.iter().any(|&n| n >= nn) {
                return Err(FemError::BadElement {
                    element: e,
                    reason: format!("node index out of range ({t:?}, {nn} nodes)"),
                });
            }
            let v = [mesh.nodes[t[0]], mesh.nodes[t[1]], mesh.nodes[t[2]]];
            let g = TriangleGeometry::new(v).ok_or_else(|| {
                let v = v.map(|p| [p.x, p.y]);
                FemError::BadElement {
                    element: e,
                    reason: format!(
                        "degenerate, clockwise or non-finite triangle (vertices {v:?})"
                    ),
                }
            })?;
            geo.push(g);
        }
        Self::build(geo)
    }

    /// Index the triangles of an FE space (already validated by [`FeSpace::new`]).
    pub fn from_space(space: &FeSpace) -> Result<PointLocator, FemError> {
        Self::build((0..space.n_elements()).map(|e| space.geometry(e)).collect())
    }

    fn build(geo: Vec<TriangleGeometry>) -> Result<PointLocator, FemError> {
        let n = geo.len();
        if n > u32::MAX as usize / 2 {
            return Err(FemError::InvalidMesh(format!(
                "{n} triangles: too many for the point locator (max {})",
                u32::MAX / 2
            )));
        }
        // Inflated triangle boxes and centroids.
        let mut boxes = Vec::with_capacity(n);
        let mut cent = Vec::with_capacity(n);
        for g in &geo {
            let v = &g.vertices;
            let mut b = [v[0].x, v[0].y, v[0].x, v[0].y];
            for p in &v[1..] {
                b[0] = b[0].min(p.x);
                b[1] = b[1].min(p.y);
                b[2] = b[2].max(p.x);
                b[3] = b[3].max(p.y);
            }
            // BARY_TOL of the barycentric coordinate ≈ BARY_TOL × height ≤ × extent.
            let pad = 2.0 * BARY_TOL * ((b[2] - b[0]) + (b[3] - b[1]));
            boxes.push([b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad]);
            cent.push((v[0] + v[1] + v[2]) / 3.0);
        }
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut tree = Vec::with_capacity(2 * n / LEAF_SIZE + 2);
        if n > 0 {
            build_node(&mut tree, &mut order, 0, &boxes, &cent);
        }
        let maps = order
            .iter()
            .map(|&e| {
                let g = &geo[e as usize];
                Affine {
                    v0: g.vertices[0],
                    g1: g.grad_lambda[1],
                    g2: g.grad_lambda[2],
                }
            })
            .collect();
        Ok(PointLocator {
            tree,
            order,
            maps,
            n_elements: n,
        })
    }

    /// Number of indexed triangles.
    pub fn n_elements(&self) -> usize {
        self.n_elements
    }

    /// Bounding box `[xmin, ymin, xmax, ymax]` of the mesh (slightly inflated); `None` for
    /// an empty mesh.
    pub fn bounding_box(&self) -> Option<[f64; 4]> {
        self.tree.first().map(|t| t.bbox)
    }

    /// The element containing `p` and the barycentric coordinates of `p` in it (clamped to
    /// the element), or `None` if `p` is outside the mesh or not finite. On a shared edge or
    /// vertex any adjacent element may be returned.
    pub fn locate(&self, p: Vec2) -> Option<(usize, [f64; 3])> {
        if self.tree.is_empty() || !(p.x.is_finite() && p.y.is_finite()) {
            return None;
        }
        // Depth-first descent. Each node of the tree is pushed at most once (it has one
        // parent), so the tree size bounds the iterations; the median split keeps the
        // depth ≤ log2(n) + 1, far below the stack size, whose overflow would drop
        // subtrees and misreport a point as outside (hence an invariant, not skipped).
        let mut stack = [0u32; 64];
        let mut sp = 1usize;
        let mut best: Option<(usize, [f64; 3], f64)> = None;
        for _ in 0..self.tree.len() {
            if sp == 0 {
                break;
            }
            sp -= 1;
            let node = &self.tree[stack[sp] as usize];
            let b = &node.bbox;
            if p.x < b[0] || p.x > b[2] || p.y < b[1] || p.y > b[3] {
                continue;
            }
            if node.count > 0 {
                let s = node.start as usize;
                for slot in s..s + node.count as usize {
                    let l = self.maps[slot].bary(p);
                    let m = l[0].min(l[1]).min(l[2]);
                    if m >= 0.0 {
                        return Some((self.order[slot] as usize, l));
                    }
                    if m >= -BARY_TOL && best.is_none_or(|(_, _, bm)| m > bm) {
                        best = Some((slot, l, m));
                    }
                }
            } else {
                assert!(
                    sp + 2 <= stack.len(),
                    "point-locator tree deeper than its stack"
                );
                stack[sp] = node.right;
                stack[sp + 1] = node.start;
                sp += 2;
            }
        }
        debug_assert_eq!(sp, 0, "a tree node was visited twice");
        best.map(|(slot, l, _)| (self.order[slot] as usize, clamp_bary(l)))
    }

    /// [`locate`](Self::locate) for many points (in parallel for large batches).
    pub fn locate_many(&self, points: &[Vec2]) -> Vec<Option<(usize, [f64; 3])>> {
        self.map_points(points, None, |p| self.locate(p))
    }

    /// `f(p)` for every point, results in input order. Large batches are processed in
    /// Morton (z-curve) order of the points over the mesh's bounding box — neighbouring
    /// queries then share the tree path and leaves in cache (random queries on a 10⁶-element
    /// mesh are otherwise bound by cache misses) — and in parallel.
    pub fn map_points<T: Copy + Send + Sync>(
        &self,
        points: &[Vec2],
        init: T,
        f: impl Fn(Vec2) -> T + Sync,
    ) -> Vec<T> {
        let Some(bb) = self.bounding_box().filter(|_| points.len() >= SORT_MIN) else {
            return points.iter().map(|&p| f(p)).collect();
        };
        let sx = 65535.0 / (bb[2] - bb[0]).max(f64::MIN_POSITIVE);
        let sy = 65535.0 / (bb[3] - bb[1]).max(f64::MIN_POSITIVE);
        let mut keyed: Vec<(u32, u32)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                // Out-of-box and non-finite points clamp to the box edge (NaN → 0).
                let qx = ((p.x - bb[0]) * sx).clamp(0.0, 65535.0) as u32;
                let qy = ((p.y - bb[1]) * sy).clamp(0.0, 65535.0) as u32;
                (morton(qx, qy), i as u32)
            })
            .collect();
        keyed.sort_unstable();
        let vals: Vec<T> = if points.len() >= PAR_MIN {
            keyed
                .par_iter()
                .map(|&(_, i)| f(points[i as usize]))
                .collect()
        } else {
            keyed.iter().map(|&(_, i)| f(points[i as usize])).collect()
        };
        let mut out = vec![init; points.len()];
        for (&(_, i), v) in keyed.iter().zip(vals) {
            out[i as usize] = v;
        }
        out
    }
}

/// Interleave the bits of two 16-bit integers.
fn morton(x: u32, y: u32) -> u32 {
    fn spread(mut v: u32) -> u32 {
        v &= 0xffff;
        v = (v | (v << 8)) & 0x00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333;
        v = (v | (v << 1)) & 0x5555_5555;
        v
    }
    spread(x) | (spread(y) << 1)
}

fn clamp_bary(l: [f64; 3]) -> [f64; 3] {
    let c = [l[0].max(0.0), l[1].max(0.0), l[2].max(0.0)];
    let s = c[0] + c[1] + c[2];
    [c[0] / s, c[1] / s, c[2] / s]
}

/// Build the subtree over `order[base..base + items.len()]`; returns its node index.
fn build_node(
    tree: &mut Vec<TreeNode>,
    items: &mut [u32],
    base: usize,
    boxes: &[[f64; 4]],
    cent: &[Vec2],
) -> u32 {
    let mut bb = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut cb = bb;
    for &i in items.iter() {
        let b = &boxes[i as usize];
        bb = [
            bb[0].min(b[0]),
            bb[1].min(b[1]),
            bb[2].max(b[2]),
            bb[3].max(b[3]),
        ];
        let c = cent[i as usize];
        cb = [
            cb[0].min(c.x),
            cb[1].min(c.y),
            cb[2].max(c.x),
            cb[3].max(c.y),
        ];
    }
    let id = tree.len() as u32;
    tree.push(TreeNode {
        bbox: bb,
        start: base as u32,
        right: 0,
        count: items.len() as u32,
    });
    if items.len() <= LEAF_SIZE {
        return id;
    }
    let axis = if cb[2] - cb[0] >= cb[3] - cb[1] { 0 } else { 1 };
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |&a, &b| {
        cent[a as usize][axis].total_cmp(&cent[b as usize][axis])
    });
    let (lo, hi) = items.split_at_mut(mid);
    let left = build_node(tree, lo, base, boxes, cent);
    let right = build_node(tree, hi, base + mid, boxes, cent);
    let node = &mut tree[id as usize];
    node.start = left;
    node.right = right;
    node.count = 0;
    id
}

/// Point evaluation of a [`Solution`]: the solution with a [`PointLocator`] over its mesh.
/// Build it once ([`Solution::probe`]) and query many points.
#[derive(Clone, Debug)]
pub struct FieldProbe<'a> {
    sol: &'a Solution,
    locator: PointLocator,
}

impl Solution {
    /// A [`PointLocator`] over this solution's mesh.
    pub fn locator(&self) -> Result<PointLocator, FemError> {
        PointLocator::from_space(self.space())
    }

    /// A [`FieldProbe`] (this solution plus a point locator over its mesh).
    pub fn probe(&self) -> Result<FieldProbe<'_>, FemError> {
        Ok(FieldProbe {
            sol: self,
            locator: self.locator()?,
        })
    }

    /// `(A, B)` at the physical point `p` using `locator` (which must have been built on
    /// this solution's mesh); `None` outside the mesh.
    pub fn ab_at(&self, locator: &PointLocator, p: Vec2) -> Option<(f64, Vec2)> {
        let (e, lam) = locator.locate(p)?;
        self.eval_in_element(e, lam)
    }
}

impl<'a> FieldProbe<'a> {
    /// The solution.
    pub fn solution(&self) -> &'a Solution {
        self.sol
    }
    /// The locator.
    pub fn locator(&self) -> &PointLocator {
        &self.locator
    }
    /// `(A, B)` at `p`, `None` outside the mesh.
    pub fn ab_at(&self, p: Vec2) -> Option<(f64, Vec2)> {
        self.sol.ab_at(&self.locator, p)
    }
    /// `B` at `p` (T): `(B_x, B_y)` planar, `(B_r, B_z)` axisymmetric; `None` outside the
    /// mesh. On an element edge, the value of one of the adjacent elements.
    pub fn b_at(&self, p: Vec2) -> Option<Vec2> {
        self.ab_at(p).map(|v| v.1)
    }
    /// Potential `A_z` or `A_φ` (Wb/m) at `p`; `None` outside the mesh.
    pub fn a_at(&self, p: Vec2) -> Option<f64> {
        self.ab_at(p).map(|v| v.0)
    }
    /// Element and region at `p`.
    pub fn element_at(&self, p: Vec2) -> Option<(usize, usize)> {
        self.locator
            .locate(p)
            .map(|(e, _)| (e, self.sol.element_region(e)))
    }
    /// [`ab_at`](Self::ab_at) for many points (in parallel, in Morton order, for large
    /// batches; results in input order).
    pub fn ab_at_many(&self, points: &[Vec2]) -> Vec<Option<(f64, Vec2)>> {
        self.locator.map_points(points, None, |p| self.ab_at(p))
    }
    /// [`b_at`](Self::b_at) for many points.
    pub fn b_at_many(&self, points: &[Vec2]) -> Vec<Option<Vec2>> {
        self.locator.map_points(points, None, |p| self.b_at(p))
    }
    /// [`a_at`](Self::a_at) for many points.
    pub fn a_at_many(&self, points: &[Vec2]) -> Vec<Option<f64>> {
        self.locator.map_points(points, None, |p| self.a_at(p))
    }
}

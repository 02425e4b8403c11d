//! The geometry model (plain data) and its validation.
//!
//! A model is a planar straight-line-and-arc graph: [`Geometry::points`], curves between
//! them ([`CurveShape::Segment`], [`CurveShape::Arc`]) and free full circles
//! ([`CurveShape::Circle`]), each with a boundary tag; plus region labels
//! ([`RegionLabel`]): one seed point inside each closed region, as FEMM's block labels.
//!
//! Rules (checked by [`Geometry::validate`] and the mesher, each with its own
//! [`MeshError`]):
//! - curves meet only at shared points (same point index). Crossing curves, a point on the
//!   interior of a curve, and overlapping curves are **errors** (not split automatically):
//!   split both curves at a common point;
//! - every closed face of the curve graph holds exactly one label (also a face nested
//!   inside a hole); a face without a label is an error naming a point inside it (use a
//!   hole label, `hole = true`, for a face that must not be meshed); a label outside every
//!   closed curve ("unclosed region": its face reaches the outside), two labels in one face
//!   (even with the same name), or a label exactly on a curve is an error. Labels in
//!   different faces may share a name: their faces form one region;
//! - mesh sizes are positive and finite.
//!
//! Curves may also dangle inside a face (a free end): they are meshed as internal lines.

use super::error::MeshError;
use crate::math::Vec2;
use std::f64::consts::{PI, TAU};

/// Kind and end points of a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CurveShape {
    /// Straight segment from point `start` to point `end` (indices into
    /// [`Geometry::points`]).
    Segment {
        /// Start point index.
        start: usize,
        /// End point index.
        end: usize,
    },
    /// Circular arc from point `start` to point `end` sweeping `sweep_deg` degrees:
    /// positive = counter-clockwise from `start` to `end`, negative = clockwise
    /// (FEMM's convention). `0 < |sweep_deg| < 360`; the centre follows from the chord and
    /// the angle.
    Arc {
        /// Start point index.
        start: usize,
        /// End point index.
        end: usize,
        /// Signed sweep angle (degrees).
        sweep_deg: f64,
    },
    /// Full circle, counter-clockwise, not attached to any point (its discretization
    /// starts at angle 0). To connect other curves to a circle, draw it as arcs between
    /// shared points instead.
    Circle {
        /// Centre (m).
        center: Vec2,
        /// Radius (m), > 0.
        radius: f64,
    },
}

/// A curve of the model with its boundary tag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curve {
    /// Geometry of the curve.
    pub shape: CurveShape,
    /// Boundary tag (index into [`Geometry::boundary_names`]); mesh edges on this curve
    /// carry it as [`super::BoundaryEdge::tag`].
    pub tag: u32,
    /// Frozen discretization: `Some(n)` gives the curve exactly `n` mesh edges, uniform in
    /// the curve parameter (in angle for arcs and circles, the first node of a circle at
    /// polar angle 0 about its centre, node k at k·2π/n; in length for segments), and
    /// refinement never inserts a node on it (Triangle's `-Y` for this curve). `None`
    /// (the default of the `add_*` methods) lets the size field choose and refinement
    /// split. For nodes at given points, draw the curve as pieces between shared points,
    /// each frozen with `Some(1)`. See [`super::mesher`] for the quality near frozen
    /// curves. `1 ≤ n ≤ 2²⁴` (`n ≥ 3` for circles).
    pub frozen: Option<usize>,
}

/// Largest frozen discretization accepted ([`Curve::frozen`]).
pub const MAX_FROZEN_SEGMENTS: usize = 1 << 24;

/// A region label: a seed point inside a closed region, the region's name and its target
/// mesh size.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionLabel {
    /// Region name (several labels may share a name: their faces form one region).
    pub name: String,
    /// A point strictly inside the region (m).
    pub seed: Vec2,
    /// Target element size h (m): triangles are refined until their area is at most that
    /// of the equilateral triangle of side h (√3/4·h²), together with the graded size field
    /// of [`MeshOptions::grading`].
    pub mesh_size: f64,
    /// A hole: the face is left empty (no triangles); `mesh_size` still sizes the curves
    /// around it.
    pub hole: bool,
}

/// The geometry model to mesh (plain data; see the module documentation for the rules).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Geometry {
    /// Points (m).
    pub points: Vec<Vec2>,
    /// Curves.
    pub curves: Vec<Curve>,
    /// Region labels.
    pub labels: Vec<RegionLabel>,
    /// Names of the boundary tags (index = tag). Every tag used must have a name.
    pub boundary_names: Vec<String>,
}

impl Geometry {
    /// An empty model.
    pub fn new() -> Geometry {
        Geometry::default()
    }

    /// Add a point; returns its index.
    pub fn add_point(&mut self, x: f64, y: f64) -> usize {
        self.points.push(Vec2::new(x, y));
        self.points.len() - 1
    }

    /// Add a boundary name; returns its tag.
    pub fn add_boundary(&mut self, name: &str) -> u32 {
        self.boundary_names.push(name.to_string());
        (self.boundary_names.len() - 1) as u32
    }

    /// The tag of boundary `name`, added if the model has none yet.
    pub fn boundary_tag(&mut self, name: &str) -> u32 {
        match self.boundary_names.iter().position(|n| n == name) {
            Some(i) => i as u32,
            None => self.add_boundary(name),
        }
    }

    /// The index of the first point within `tol` (m, in each coordinate) of `p`, or of `p`
    /// added as a new point: curves that meet share their end points.
    pub fn point_within(&mut self, p: Vec2, tol: f64) -> usize {
        match self
            .points
            .iter()
            .position(|q| (q.x - p.x).abs() <= tol && (q.y - p.y).abs() <= tol)
        {
            Some(i) => i,
            None => self.add_point(p.x, p.y),
        }
    }

    /// Add a straight segment between two points; returns the curve index.
    pub fn add_segment(&mut self, start: usize, end: usize, tag: u32) -> usize {
        self.curves.push(Curve {
            shape: CurveShape::Segment { start, end },
            tag,
            frozen: None,
        });
        self.curves.len() - 1
    }

    /// Add an arc from `start` to `end` sweeping `sweep_deg` degrees (counter-clockwise
    /// when positive); returns the curve index.
    pub fn add_arc(&mut self, start: usize, end: usize, sweep_deg: f64, tag: u32) -> usize {
        self.curves.push(Curve {
            shape: CurveShape::Arc {
                start,
                end,
                sweep_deg,
            },
            tag,
            frozen: None,
        });
        self.curves.len() - 1
    }

    /// Add a full circle; returns the curve index.
    pub fn add_circle(&mut self, center: Vec2, radius: f64, tag: u32) -> usize {
        self.curves.push(Curve {
            shape: CurveShape::Circle { center, radius },
            tag,
            frozen: None,
        });
        self.curves.len() - 1
    }

    /// Add a full circle with a frozen discretization ([`Curve::frozen`]): exactly
    /// `segments` edges, nodes at polar angles k·2π/`segments` (k = 0 … `segments` − 1)
    /// about `center`, never refined. Two frozen circles with the same `segments` get
    /// the same node angles (to round-off), e.g. to tie the boundary of a Kelvin
    /// exterior disk to the device's outer circle; see [`super::boundary_nodes_by_angle`].
    /// Returns the curve index.
    pub fn add_circle_frozen(
        &mut self,
        center: Vec2,
        radius: f64,
        segments: usize,
        tag: u32,
    ) -> usize {
        self.curves.push(Curve {
            shape: CurveShape::Circle { center, radius },
            tag,
            frozen: Some(segments),
        });
        self.curves.len() - 1
    }

    /// Add a closed polygon through `pts` (segments between consecutive points and back to
    /// the first); returns the point indices.
    pub fn add_polygon(&mut self, pts: &[Vec2], tag: u32) -> Vec<usize> {
        let idx: Vec<usize> = pts.iter().map(|p| self.add_point(p.x, p.y)).collect();
        for k in 0..idx.len() {
            self.add_segment(idx[k], idx[(k + 1) % idx.len()], tag);
        }
        idx
    }

    /// Add a region label; returns its index.
    pub fn add_label(&mut self, name: &str, seed: Vec2, mesh_size: f64) -> usize {
        self.labels.push(RegionLabel {
            name: name.to_string(),
            seed,
            mesh_size,
            hole: false,
        });
        self.labels.len() - 1
    }

    /// Add a hole label (the face around `seed` is not meshed); returns its index.
    pub fn add_hole(&mut self, name: &str, seed: Vec2, mesh_size: f64) -> usize {
        self.labels.push(RegionLabel {
            name: name.to_string(),
            seed,
            mesh_size,
            hole: true,
        });
        self.labels.len() - 1
    }

    /// Check everything that can be checked without meshing: finite coordinates, point
    /// indices, degenerate curves, tags, coincident points, points on curves, crossing or
    /// overlapping curves, label seeds and sizes. (Closedness of regions and label
    /// placement are checked by the mesher, which knows the faces.)
    pub fn validate(&self) -> Result<(), MeshError> {
        resolve(self).map(|_| ())
    }
}

/// Options of the mesher.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshOptions {
    /// Minimum angle of the quality refinement (degrees), in (0, 34]. Default 25°.
    /// Angles smaller than this remain only next to small input angles.
    pub min_angle_deg: f64,
    /// Size growth rate per element layer away from small features, ≥ 1 (default 1.25):
    /// the size field is h(x) = min(h_region, min_p h_p + (grading − 1)·|x − p|) over the
    /// boundary discretization points p with local spacing h_p.
    pub grading: f64,
    /// Largest angle (degrees) subtended by one boundary edge on an arc or circle
    /// (default 5°): arcs get at least |sweep| / max_arc_angle_deg edges.
    pub max_arc_angle_deg: f64,
    /// Global maximum element size (m); `f64::INFINITY` for none.
    pub max_size: f64,
    /// Refuse to create more nodes than this (protects against a size field mistake).
    pub max_nodes: usize,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            min_angle_deg: 25.0,
            grading: 1.25,
            max_arc_angle_deg: 5.0,
            max_size: f64::INFINITY,
            max_nodes: 50_000_000,
        }
    }
}

impl MeshOptions {
    pub(crate) fn check(&self) -> Result<(), MeshError> {
        let bad = |name, value, reason| {
            Err(MeshError::BadOption {
                name,
                value,
                reason,
            })
        };
        if !(self.min_angle_deg > 0.0 && self.min_angle_deg <= 34.0) {
            return bad("min_angle_deg", self.min_angle_deg, "must be in (0, 34]");
        }
        if !(self.grading >= 1.0 && self.grading.is_finite()) {
            return bad("grading", self.grading, "must be finite and >= 1");
        }
        if !(self.max_arc_angle_deg > 0.0 && self.max_arc_angle_deg <= 90.0) {
            return bad(
                "max_arc_angle_deg",
                self.max_arc_angle_deg,
                "must be in (0, 90]",
            );
        }
        if self.max_size.is_nan() || self.max_size <= 0.0 {
            return bad("max_size", self.max_size, "must be > 0 (or infinite)");
        }
        Ok(())
    }
}

/// A curve resolved to coordinates.
#[derive(Clone, Copy, Debug)]
pub(crate) enum CurveGeom {
    Line {
        p0: Vec2,
        p1: Vec2,
    },
    Arc {
        c: Vec2,
        r: f64,
        /// Angle of the start point.
        theta0: f64,
        /// Signed sweep (rad).
        sweep: f64,
        p0: Vec2,
        p1: Vec2,
    },
}

impl CurveGeom {
    pub(crate) fn length(&self) -> f64 {
        match *self {
            CurveGeom::Line { p0, p1 } => (p0 - p1).norm(),
            CurveGeom::Arc { r, sweep, .. } => r * sweep.abs(),
        }
    }

    /// Point at parameter t ∈ [0, 1] (end points exact).
    pub(crate) fn at(&self, t: f64) -> Vec2 {
        match *self {
            CurveGeom::Line { p0, p1 } => {
                if t <= 0.0 {
                    p0
                } else if t >= 1.0 {
                    p1
                } else {
                    p0 + (p1 - p0) * t
                }
            }
            CurveGeom::Arc {
                c,
                r,
                theta0,
                sweep,
                p0,
                p1,
            } => {
                if t <= 0.0 {
                    p0
                } else if t >= 1.0 {
                    p1
                } else {
                    let a = theta0 + t * sweep;
                    c + Vec2::new(a.cos(), a.sin()) * r
                }
            }
        }
    }

    fn bbox(&self) -> [f64; 4] {
        match *self {
            CurveGeom::Line { p0, p1 } => [
                p0.x.min(p1.x),
                p0.y.min(p1.y),
                p0.x.max(p1.x),
                p0.y.max(p1.y),
            ],
            CurveGeom::Arc { c, r, .. } => [c.x - r, c.y - r, c.x + r, c.y + r],
        }
    }

    /// Distance from q to the curve, and the curve parameter of the closest point.
    pub(crate) fn distance(&self, q: Vec2) -> (f64, f64) {
        match *self {
            CurveGeom::Line { p0, p1 } => {
                let d = p1 - p0;
                let l2 = d.norm_squared();
                let t = ((q - p0).dot(&d) / l2).clamp(0.0, 1.0);
                ((q - self.at(t)).norm(), t)
            }
            CurveGeom::Arc {
                c,
                r,
                theta0,
                sweep,
                ..
            } => {
                let ang = (q.y - c.y).atan2(q.x - c.x);
                let t = arc_param(theta0, sweep, ang);
                if (0.0..=1.0).contains(&t) {
                    (((q - c).norm() - r).abs(), t)
                } else {
                    let d0 = (q - self.at(0.0)).norm();
                    let d1 = (q - self.at(1.0)).norm();
                    if d0 < d1 { (d0, 0.0) } else { (d1, 1.0) }
                }
            }
        }
    }
}

/// Parameter in units of the sweep of angle `ang` on an arc (may be outside [0, 1]; for
/// angles outside the arc, the nearer of the two out-of-range representations is
/// returned).
fn arc_param(theta0: f64, sweep: f64, ang: f64) -> f64 {
    let mut d = (ang - theta0) * sweep.signum();
    d = d.rem_euclid(TAU); // in [0, 2π)
    let s = sweep.abs();
    if d <= s {
        d / s
    } else {
        // Outside: closer to the start (negative) or to the end (> 1)?
        let before = TAU - d; // angle before the start
        let after = d - s;
        if before < after {
            -before / s
        } else {
            1.0 + after / s
        }
    }
}

/// The validated model with resolved curves.
pub(crate) struct Resolved {
    pub curves: Vec<CurveGeom>,
    /// Start/end point index of each curve (None for circles).
    pub ends: Vec<Option<[usize; 2]>>,
    /// Bounding box [xmin, ymin, xmax, ymax] of points and curves.
    pub bbox: [f64; 4],
    /// Absolute geometric tolerance (m).
    pub tol: f64,
}

pub(crate) fn resolve(g: &Geometry) -> Result<Resolved, MeshError> {
    if g.curves.is_empty() {
        return Err(MeshError::NoCurves);
    }
    if g.labels.is_empty() {
        return Err(MeshError::NoLabels);
    }
    for (i, p) in g.points.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(MeshError::NonFinitePoint {
                index: i,
                x: p.x,
                y: p.y,
            });
        }
    }
    for l in &g.labels {
        if !(l.mesh_size > 0.0 && l.mesh_size.is_finite()) {
            return Err(MeshError::BadMeshSize {
                region: l.name.clone(),
                size: l.mesh_size,
            });
        }
        if !(l.seed.x.is_finite() && l.seed.y.is_finite()) {
            return Err(MeshError::BadSeed {
                region: l.name.clone(),
                x: l.seed.x,
                y: l.seed.y,
            });
        }
    }
    let np = g.points.len();
    let mut curves = Vec::with_capacity(g.curves.len());
    let mut ends = Vec::with_capacity(g.curves.len());
    for (ci, c) in g.curves.iter().enumerate() {
        if c.tag as usize >= g.boundary_names.len() {
            return Err(MeshError::UnknownTag {
                curve: ci,
                tag: c.tag,
                count: g.boundary_names.len(),
            });
        }
        if let Some(n) = c.frozen {
            let min = if matches!(c.shape, CurveShape::Circle { .. }) {
                3
            } else {
                1
            };
            if !(min..=MAX_FROZEN_SEGMENTS).contains(&n) {
                return Err(MeshError::DegenerateCurve {
                    curve: ci,
                    reason: format!(
                        "frozen discretization with {n} edges (must be {min} to \
                         {MAX_FROZEN_SEGMENTS})"
                    ),
                });
            }
        }
        let check_pt = |p: usize| {
            if p >= np {
                Err(MeshError::BadPointIndex {
                    curve: ci,
                    point: p,
                    count: np,
                })
            } else {
                Ok(g.points[p])
            }
        };
        let degenerate = |reason: String| MeshError::DegenerateCurve { curve: ci, reason };
        match c.shape {
            CurveShape::Segment { start, end } => {
                let p0 = check_pt(start)?;
                let p1 = check_pt(end)?;
                if start == end || p0 == p1 {
                    return Err(degenerate(format!(
                        "segment from point {start} to point {end} has zero length"
                    )));
                }
                curves.push(CurveGeom::Line { p0, p1 });
                ends.push(Some([start, end]));
            }
            CurveShape::Arc {
                start,
                end,
                sweep_deg,
            } => {
                let p0 = check_pt(start)?;
                let p1 = check_pt(end)?;
                if start == end || p0 == p1 {
                    return Err(degenerate(format!(
                        "arc from point {start} to point {end} has coincident ends \
                         (use a circle, or two arcs)"
                    )));
                }
                if !(sweep_deg.is_finite() && sweep_deg != 0.0 && sweep_deg.abs() < 360.0) {
                    return Err(degenerate(format!(
                        "arc sweep {sweep_deg}° must be finite, nonzero and within ±360°"
                    )));
                }
                let sweep = sweep_deg.to_radians();
                let chord = p1 - p0;
                let d = (p0 - p1).norm();
                let m = (p0 + p1) * 0.5;
                let n = Vec2::new(-chord.y, chord.x) / d;
                let off = 0.5 * d / (0.5 * sweep).tan();
                let cc = m + n * off;
                let r = 0.5 * d / (0.5 * sweep.abs()).sin();
                let theta0 = (p0.y - cc.y).atan2(p0.x - cc.x);
                curves.push(CurveGeom::Arc {
                    c: cc,
                    r,
                    theta0,
                    sweep,
                    p0,
                    p1,
                });
                ends.push(Some([start, end]));
            }
            CurveShape::Circle { center, radius } => {
                if !(center.x.is_finite() && center.y.is_finite()) {
                    return Err(degenerate(format!(
                        "circle centre ({}, {}) is not finite",
                        center.x, center.y
                    )));
                }
                if !(radius > 0.0 && radius.is_finite()) {
                    return Err(degenerate(format!(
                        "circle radius {radius} must be positive and finite"
                    )));
                }
                let p = Vec2::new(center.x + radius, center.y);
                curves.push(CurveGeom::Arc {
                    c: center,
                    r: radius,
                    theta0: 0.0,
                    sweep: TAU,
                    p0: p,
                    p1: p,
                });
                ends.push(None);
            }
        }
    }
    let mut bbox = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut grow = |b: [f64; 4]| {
        bbox[0] = bbox[0].min(b[0]);
        bbox[1] = bbox[1].min(b[1]);
        bbox[2] = bbox[2].max(b[2]);
        bbox[3] = bbox[3].max(b[3]);
    };
    for c in &curves {
        grow(c.bbox());
    }
    for p in &g.points {
        grow([p.x, p.y, p.x, p.y]);
    }
    for l in &g.labels {
        grow([l.seed.x, l.seed.y, l.seed.x, l.seed.y]);
    }
    let scale = (bbox[2] - bbox[0])
        .max(bbox[3] - bbox[1])
        .max(f64::MIN_POSITIVE);
    let tol = 1e-10 * scale;
    let res = Resolved {
        curves,
        ends,
        bbox,
        tol,
    };
    check_points(g, &res)?;
    check_intersections(&res)?;
    Ok(res)
}

/// Coincident points and points on curve interiors.
fn check_points(g: &Geometry, res: &Resolved) -> Result<(), MeshError> {
    let tol = res.tol;
    let mut order: Vec<usize> = (0..g.points.len()).collect();
    order.sort_by(|&a, &b| g.points[a].x.total_cmp(&g.points[b].x));
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if g.points[j].x - g.points[i].x > tol {
                break;
            }
            if (g.points[i] - g.points[j]).norm() <= tol {
                let (a, b) = (i.min(j), i.max(j));
                return Err(MeshError::CoincidentPoints {
                    first: a,
                    second: b,
                    x: g.points[a].x,
                    y: g.points[a].y,
                });
            }
        }
    }
    // Points on curves: sweep over curve bounding boxes sorted by xmin.
    let boxes: Vec<[f64; 4]> = res.curves.iter().map(|c| c.bbox()).collect();
    let mut corder: Vec<usize> = (0..res.curves.len()).collect();
    corder.sort_by(|&a, &b| boxes[a][0].total_cmp(&boxes[b][0]));
    let max_width = boxes.iter().map(|b| b[2] - b[0]).fold(0.0f64, f64::max);
    let xmins: Vec<f64> = corder.iter().map(|&c| boxes[c][0]).collect();
    for (pi, &p) in g.points.iter().enumerate() {
        // Curves with xmin in [p.x - max_width - tol, p.x + tol].
        let lo = xmins.partition_point(|&x| x < p.x - max_width - tol);
        let hi = xmins.partition_point(|&x| x <= p.x + tol);
        for &ci in &corder[lo..hi] {
            let b = boxes[ci];
            if p.x < b[0] - tol || p.x > b[2] + tol || p.y < b[1] - tol || p.y > b[3] + tol {
                continue;
            }
            if let Some([s, e]) = res.ends[ci]
                && (s == pi || e == pi)
            {
                continue;
            }
            let (d, _) = res.curves[ci].distance(p);
            if d <= tol {
                return Err(MeshError::PointOnCurve {
                    point: pi,
                    curve: ci,
                    x: p.x,
                    y: p.y,
                });
            }
        }
    }
    Ok(())
}

/// Pairwise curve intersection test (bounding-box sweep), ignoring contacts at shared
/// end points.
fn check_intersections(res: &Resolved) -> Result<(), MeshError> {
    let n = res.curves.len();
    let boxes: Vec<[f64; 4]> = res.curves.iter().map(|c| c.bbox()).collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| boxes[a][0].total_cmp(&boxes[b][0]));
    let tol = res.tol;
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if boxes[j][0] > boxes[i][2] + tol {
                break;
            }
            if boxes[j][1] > boxes[i][3] + tol || boxes[j][3] < boxes[i][1] - tol {
                continue;
            }
            let (a, b) = (i.min(j), i.max(j));
            pair_check(res, a, b)?;
        }
    }
    Ok(())
}

fn shared_points(res: &Resolved, a: usize, b: usize) -> Vec<Vec2> {
    let mut out = Vec::new();
    if let (Some(ea), Some(eb)) = (res.ends[a], res.ends[b]) {
        for (k, &pa) in ea.iter().enumerate() {
            if eb.contains(&pa) {
                out.push(res.curves[a].at(k as f64));
            }
        }
    }
    out
}

fn pair_check(res: &Resolved, a: usize, b: usize) -> Result<(), MeshError> {
    let tol = res.tol;
    let shared = shared_points(res, a, b);
    let near_shared = |p: Vec2| shared.iter().any(|&s| (s - p).norm() <= 1e3 * tol);
    let ca = res.curves[a];
    let cb = res.curves[b];
    // Overlap: sample the shorter curve at interior points; if several interior samples lie
    // on the other curve, the curves overlap.
    let (short, long) = if ca.length() <= cb.length() {
        (ca, cb)
    } else {
        (cb, ca)
    };
    let mut on = 0;
    let mut first_on = None;
    for k in 1..8 {
        let p = short.at(k as f64 / 8.0);
        if long.distance(p).0 <= 1e3 * tol {
            on += 1;
            first_on.get_or_insert(p);
        }
    }
    if on >= 2 {
        let p = first_on.unwrap_or(short.at(0.5));
        return Err(MeshError::CurvesOverlap {
            first: a,
            second: b,
            x: p.x,
            y: p.y,
        });
    }
    for p in intersections(&ca, &cb, tol) {
        if !near_shared(p) {
            return Err(MeshError::CurvesIntersect {
                first: a,
                second: b,
                x: p.x,
                y: p.y,
            });
        }
    }
    Ok(())
}

/// Intersection points of two curves (tangential contacts included).
fn intersections(ca: &CurveGeom, cb: &CurveGeom, tol: f64) -> Vec<Vec2> {
    let mut out = Vec::new();
    match (*ca, *cb) {
        (CurveGeom::Line { p0, p1 }, CurveGeom::Line { p0: q0, p1: q1 }) => {
            let r = p1 - p0;
            let s = q1 - q0;
            let den = r.perp(&s);
            let lr = r.norm();
            let ls = s.norm();
            if den.abs() <= 1e-14 * lr * ls {
                // Parallel: contacts only at end points (overlap handled by the caller).
                for &(p, c) in &[(q0, ca), (q1, ca), (p0, cb), (p1, cb)] {
                    if c.distance(p).0 <= tol {
                        out.push(p);
                    }
                }
                return out;
            }
            let qp = q0 - p0;
            let t = qp.perp(&s) / den;
            let u = qp.perp(&r) / den;
            let et = tol / lr;
            let eu = tol / ls;
            if t >= -et && t <= 1.0 + et && u >= -eu && u <= 1.0 + eu {
                out.push(ca.at(t.clamp(0.0, 1.0)));
            }
        }
        (CurveGeom::Line { .. }, CurveGeom::Arc { .. }) => return intersections(cb, ca, tol),
        (
            CurveGeom::Arc {
                c,
                r,
                theta0,
                sweep,
                ..
            },
            CurveGeom::Line { p0, p1 },
        ) => {
            let d = p1 - p0;
            let f = p0 - c;
            let a2 = d.norm_squared();
            let b2 = 2.0 * f.dot(&d);
            let c2 = f.norm_squared() - r * r;
            let disc = b2 * b2 - 4.0 * a2 * c2;
            // Tangency tolerance: distance from the centre to the line within tol of r.
            let ld = a2.sqrt();
            let dline = d.perp(&f).abs() / ld;
            if dline > r + tol {
                return out;
            }
            let sq = if disc > 0.0 { disc.sqrt() } else { 0.0 };
            let mut ts = vec![(-b2 - sq) / (2.0 * a2), (-b2 + sq) / (2.0 * a2)];
            if sq == 0.0 {
                ts.truncate(1);
            }
            let et = tol / ld;
            for t in ts {
                if t >= -et && t <= 1.0 + et {
                    let p = cb.at(t.clamp(0.0, 1.0));
                    let ang = (p.y - c.y).atan2(p.x - c.x);
                    let at = arc_param(theta0, sweep, ang);
                    let ea = tol / (r * sweep.abs());
                    if at >= -ea && at <= 1.0 + ea {
                        out.push(p);
                    }
                }
            }
        }
        (
            CurveGeom::Arc {
                c: c1,
                r: r1,
                theta0: t1,
                sweep: s1,
                ..
            },
            CurveGeom::Arc {
                c: c2,
                r: r2,
                theta0: t2,
                sweep: s2,
                ..
            },
        ) => {
            let d = (c1 - c2).norm();
            if d <= tol && (r1 - r2).abs() <= tol {
                // Same circle: contacts at end points only (overlap handled by caller).
                for &(p, cv) in &[
                    (cb.at(0.0), ca),
                    (cb.at(1.0), ca),
                    (ca.at(0.0), cb),
                    (ca.at(1.0), cb),
                ] {
                    if cv.distance(p).0 <= tol {
                        out.push(p);
                    }
                }
                return out;
            }
            if d > r1 + r2 + tol || d < (r1 - r2).abs() - tol || d <= tol {
                return out;
            }
            let a = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d);
            let h2 = r1 * r1 - a * a;
            let h = if h2 > 0.0 { h2.sqrt() } else { 0.0 };
            let u = (c2 - c1) / d;
            let m = c1 + u * a;
            let mut pts = vec![Vec2::new(m.x - h * u.y, m.y + h * u.x)];
            if h > 0.0 {
                pts.push(Vec2::new(m.x + h * u.y, m.y - h * u.x));
            }
            for p in pts {
                let in1 = {
                    let ang = (p.y - c1.y).atan2(p.x - c1.x);
                    let at = arc_param(t1, s1, ang);
                    let e = tol / (r1 * s1.abs());
                    at >= -e && at <= 1.0 + e
                };
                let in2 = {
                    let ang = (p.y - c2.y).atan2(p.x - c2.x);
                    let at = arc_param(t2, s2, ang);
                    let e = tol / (r2 * s2.abs());
                    at >= -e && at <= 1.0 + e
                };
                if in1 && in2 {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// Place points along a curve with spacing following `h` (a size function of position):
/// the number of edges is ⌈∫ ds / h⌉ (at least `min_edges`), with points equidistributed
/// in ∫ ds / h. Returns interior parameters t ∈ (0, 1) in increasing order.
pub(crate) fn discretize_curve(
    c: &CurveGeom,
    min_edges: usize,
    h: &mut dyn FnMut(Vec2) -> f64,
) -> Vec<f64> {
    let len = c.length();
    // Coarse estimate of the number of edges to choose the sampling density.
    let probe = 64usize;
    let mut est = 0.0;
    for k in 0..probe {
        let t = (k as f64 + 0.5) / probe as f64;
        est += len / probe as f64 / h(c.at(t));
    }
    let samples = ((4.0 * est) as usize)
        .clamp(256, 1 << 20)
        .max(4 * min_edges);
    let mut cum = Vec::with_capacity(samples + 1);
    cum.push(0.0);
    let mut prev = 1.0 / h(c.at(0.0));
    let ds = len / samples as f64;
    for k in 1..=samples {
        let cur = 1.0 / h(c.at(k as f64 / samples as f64));
        let last = *cum.last().unwrap();
        cum.push(last + 0.5 * (prev + cur) * ds);
        prev = cur;
    }
    let total = *cum.last().unwrap();
    let n = ((total - 1e-9).ceil() as usize).max(min_edges).max(1);
    let mut out = Vec::with_capacity(n.saturating_sub(1));
    let mut j = 0;
    for k in 1..n {
        let target = total * k as f64 / n as f64;
        while j < samples && cum[j + 1] < target {
            j += 1;
        }
        let (c0, c1) = (cum[j], cum[j + 1]);
        let f = if c1 > c0 {
            (target - c0) / (c1 - c0)
        } else {
            0.5
        };
        out.push((j as f64 + f) / samples as f64);
    }
    out
}

/// Minimum number of edges of an arc for the angular resolution.
pub(crate) fn arc_min_edges(c: &CurveGeom, max_arc_angle_deg: f64) -> usize {
    match *c {
        CurveGeom::Line { .. } => 1,
        CurveGeom::Arc { sweep, .. } => {
            let full = sweep.abs() >= TAU - 1e-12;
            let n = (sweep.abs() / max_arc_angle_deg.to_radians() - 1e-9).ceil() as usize;
            n.max(if full { 3 } else { 1 })
                .max((sweep.abs() / (PI / 2.0)).ceil() as usize)
        }
    }
}

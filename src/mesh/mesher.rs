//! Geometry → mesh: discretization, constrained Delaunay triangulation, region flood fill
//! and Ruppert/Shewchuk-style quality refinement.
//!
//! Pipeline of [`mesh_geometry`]:
//! 1. validate the model ([`Geometry::validate`] checks);
//! 2. a *coarse pass*: triangulate the curves with their minimal discretization (arcs at
//!    the angular resolution) and flood-fill the faces from the label seeds. This finds
//!    unclosed, unlabelled and doubly labelled faces, and which regions touch each curve;
//! 3. discretize every curve with the local size: the smallest size of the regions on its
//!    two sides, the arc resolution r·Δθ, and a graded field from the input points (so
//!    short curves and small neighbouring features refine it). Arcs are also refined
//!    next to label seeds (so no chord passes on the wrong side of a seed) and wherever
//!    the polygons of two curves would cross (the triangulation is retried with the
//!    discretization refined there, up to 30 rounds, before
//!    [`MeshError::CurvesTooClose`]);
//! 4. constrained Delaunay triangulation of that discretization, flood fill again;
//! 5. refinement: encroached subsegments are split (lines at the midpoint, or at a power
//!    of two from an input vertex — concentric shells — to survive small input angles;
//!    arcs at the mid-angle, on the circle); bad triangles (minimum angle below
//!    `min_angle_deg`, or area above √3/4·h² with h the graded size field) get an
//!    off-centre (Üngör) or circumcentre vertex, unless it would encroach a subsegment,
//!    which is then split instead. Triangles whose shortest edge joins two different
//!    curves meeting at a common input vertex, at equal distances from it (the same
//!    concentric shell), are exempt from the angle test (small input angles cannot be
//!    fixed; Shewchuk's rule in Triangle), so refinement terminates.
//!
//! **Frozen curves** ([`Curve::frozen`](super::Curve::frozen)) keep their uniform
//! discretization: no pass refines them (no seed-, closeness- or size-driven splits; two
//! frozen curves whose polygons cross give [`MeshError::CurvesTooClose`], and a label
//! seed must lie on the correct side of a frozen arc's chords), and refinement never
//! splits their subsegments (Triangle's `-Y`). Instead:
//! - a Steiner point may not enter the *protecting circle* of a frozen subsegment a–b on
//!   its side (the points p with ∠apb > 120°); such a point is rejected and the apex q of
//!   a–b (on the bisector, base angles 30°) is inserted instead, once per side. Nothing
//!   can then enter the circumcircle of a–b–q, so that triangle (30°, 30°, 120°) stays.
//!   When q cannot be placed either, the bad triangle is left as it is (counted in
//!   [`MeshReport::frozen_rejected`]); every rejection is final, so refinement terminates;
//! - the target size is floored next to frozen curves: h(x) ≥ s_p − 0.5·|x − p| over the
//!   frozen nodes p with local spacing s_p, so a region size much smaller than the frozen
//!   spacing is reached about 2·s from the curve and the mesh grades down to it instead
//!   of forcing points into the protecting circles.
//!
//! Quality next to frozen curves: guaranteed, every triangle on a frozen subsegment is
//! either a good Ruppert triangle (min angle ≥ `min_angle_deg`) or one its Steiner point
//! could not fix (`frozen_rejected`; if 0, none), the apex triangles having 30°. Measured
//! (tests/mesh/frozen.rs, circles with N = 16 … 2048 edges, region sizes 1/20 … 20× the
//! spacing, min_angle_deg = 25°): `frozen_rejected` = 0 and min angle ≥ 25° everywhere,
//! also in the triangles touching the frozen circle. Frozen spacing is not adapted to the
//! size field: a frozen curve much finer than its neighbours only grades out as usual.

use super::cdt::{Cdt, NONE, SegError, Walk, circumcenter, dec, hilbert_index, nx, pv};
use super::error::MeshError;
use super::geometry::{
    CurveGeom, Geometry, MeshOptions, Resolved, arc_min_edges, discretize_curve, resolve,
};
use super::predicates::orient2d;
use super::sizefield::SizeField;
use super::{BoundaryEdge, Mesh2d};
use crate::math::Vec2;
use std::collections::{HashSet, VecDeque};
use std::time::Instant;

/// Region id of triangles not (yet) in any region.
const UNSET: u32 = NONE - 1;
/// Region id of the exterior (and, after the flood, of holes).
const DEAD: u32 = NONE;

/// Timings (s) and counters of one meshing run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshReport {
    /// Validation, coarse pass and curve discretization (s).
    pub prepare_s: f64,
    /// Constrained Delaunay triangulation of the discretized curves (s).
    pub triangulate_s: f64,
    /// Quality refinement (s).
    pub refine_s: f64,
    /// Building the [`Mesh2d`] (renumbering along a Hilbert curve) (s).
    pub output_s: f64,
    /// Nodes of the discretized curves (before refinement).
    pub boundary_nodes: usize,
    /// Subsegment splits during refinement.
    pub segment_splits: usize,
    /// Steiner points inserted in the interior of regions.
    pub interior_points: usize,
    /// Bad triangles left alone because their new vertex could not be placed (a walk or
    /// cavity degenerated at floating-point resolution); 0 in normal runs.
    pub skipped_triangles: usize,
    /// Subsegment splits refused (split point outside both adjacent triangles, or
    /// subsegment shorter than 10⁻⁹ of the model size); 0 in normal runs.
    pub refused_splits: usize,
    /// Apex vertices inserted next to frozen subsegments (see the module documentation).
    pub frozen_apexes: usize,
    /// Bad triangles left alone because their new vertex would have encroached a frozen
    /// subsegment (and its apex vertex was already there or could not be placed).
    pub frozen_rejected: usize,
}

impl MeshReport {
    /// Total time (s).
    pub fn total_s(&self) -> f64 {
        self.prepare_s + self.triangulate_s + self.refine_s + self.output_s
    }
}

/// Mesh a geometry model. See the module documentation for the algorithm and
/// [`Geometry`] for the rules the model must follow.
///
/// The result: counter-clockwise triangles; `region_names` = the distinct names of the
/// non-hole labels in label order (labels sharing a name form one region);
/// `boundary_names` = [`Geometry::boundary_names`]; one [`BoundaryEdge`] per mesh edge on
/// a curve that borders at least one meshed triangle (interfaces once), oriented along
/// its curve (start → end; counter-clockwise for circles), tagged with the curve's tag.
/// Nodes are numbered along a Hilbert curve and triangles by their first node (memory
/// locality for assembly). Every input point used by a curve is a node, at its exact coordinates.
pub fn mesh_geometry(geom: &Geometry, opts: &MeshOptions) -> Result<Mesh2d, MeshError> {
    mesh_geometry_report(geom, opts).map(|(m, _)| m)
}

/// [`mesh_geometry`], also returning timings and counters.
pub fn mesh_geometry_report(
    geom: &Geometry,
    opts: &MeshOptions,
) -> Result<(Mesh2d, MeshReport), MeshError> {
    let t0 = Instant::now();
    opts.check()?;
    let res = resolve(geom)?;
    let label_size: Vec<f64> = geom
        .labels
        .iter()
        .map(|l| l.mesh_size.min(opts.max_size))
        .collect();
    let ncurves = res.curves.len();
    let hints = dangling_hint(geom, &res);

    // Local refinement sources added where discretized curves come too close (their
    // polygons would cross): the discretization is retried, finer there.
    let mut close: CloseSpots = Vec::new();
    let mut rounds = 0usize;
    let arc_h = |c: &CurveGeom| match *c {
        CurveGeom::Arc { r, .. } => r * opts.max_arc_angle_deg.to_radians(),
        CurveGeom::Line { .. } => c.length(),
    };

    // Seeds close to an arc: the arc's chords must not pass on the wrong side of the
    // seed, so refine the arc there until the chord sagitta L²/(8r) is at most half the
    // seed's distance d (L = √(4 r d)).
    for l in &geom.labels {
        for (c, gc) in res.curves.iter().zip(&geom.curves) {
            if gc.frozen.is_some() {
                continue;
            }
            if let CurveGeom::Arc { r, .. } = *c {
                let (d, t) = c.distance(l.seed);
                let l_max = (4.0 * r * d).sqrt();
                if l_max < arc_h(c) && d > 0.0 {
                    close.push((c.at(t), l_max));
                }
            }
        }
    }
    // ---- Coarse pass: faces and curve ↔ region adjacency, face areas.
    let mut curve_size = vec![f64::INFINITY; ncurves];
    let mut label_area = vec![0.0f64; geom.labels.len()];
    {
        let mut b = discretize_and_build(geom, &res, opts, (&mut close, &mut rounds), |c, _| {
            arc_h(&res.curves[c])
        })?;
        b.flood(geom, &hints, false)?;
        for t in &b.cdt.tris {
            if t.region < UNSET {
                let [p, q, r] = t.v.map(|v| b.cdt.pts[v as usize]);
                label_area[t.region as usize] += 0.5 * (q - p).perp(&(r - p)).abs();
                for e in 0..3 {
                    if t.c[e] != 0 {
                        let c = (t.c[e] - 1) as usize;
                        curve_size[c] = curve_size[c].min(label_size[t.region as usize]);
                    }
                }
            }
        }
    }
    let max_label = label_size.iter().cloned().fold(0.0f64, f64::max);
    for (c, s) in curve_size.iter_mut().enumerate() {
        if !s.is_finite() {
            *s = max_label; // curve with no labelled side (outside everything)
        }
        if let CurveGeom::Arc { r, .. } = res.curves[c] {
            *s = s.min(r * opts.max_arc_angle_deg.to_radians());
        }
        *s = s.min(opts.max_size);
        if let Some(n) = geom.curves[c].frozen {
            *s = res.curves[c].length() / n as f64;
        }
    }

    check_node_estimate(
        geom,
        &res,
        &label_size,
        &label_area,
        &curve_size,
        opts.max_nodes,
    )?;

    // ---- Point sources for curve discretization: input points sized by their curves.
    let alpha = opts.grading - 1.0;
    let mut psize = vec![f64::INFINITY; geom.points.len()];
    for (c, e) in res.ends.iter().enumerate() {
        if let Some([s, t]) = *e {
            let h = curve_size[c].min(res.curves[c].length());
            psize[s] = psize[s].min(h);
            psize[t] = psize[t].min(h);
        }
    }
    let sources: Vec<(Vec2, f64)> = geom
        .points
        .iter()
        .zip(&psize)
        .filter(|(_, h)| h.is_finite())
        .map(|(p, &h)| (*p, h))
        .collect();
    let pfield = SizeField::new(&sources, alpha);
    let prepare_s = t0.elapsed().as_secs_f64();

    // ---- Fine CDT, regions.
    let t1 = Instant::now();
    let mut b = discretize_and_build(geom, &res, opts, (&mut close, &mut rounds), |c, x| {
        curve_size[c].min(pfield.eval(x))
    })?;
    b.flood(geom, &hints, true)?;
    let boundary_nodes = b.cdt.pts.len() - 3;
    let triangulate_s = t1.elapsed().as_secs_f64();

    // ---- Refinement.
    let t2 = Instant::now();
    let mut r = Refiner::new(b, &res, geom, &label_size, opts);
    r.refine()?;
    let refine_s = t2.elapsed().as_secs_f64();

    let t3 = Instant::now();
    let mesh = r.output(geom, &res);
    let output_s = t3.elapsed().as_secs_f64();
    Ok((
        mesh,
        MeshReport {
            prepare_s,
            triangulate_s,
            refine_s,
            output_s,
            boundary_nodes,
            segment_splits: r.segment_splits,
            interior_points: r.cdt.pts.len() - 3 - boundary_nodes - r.segment_splits,
            skipped_triangles: r.skipped,
            refused_splits: r.refused_splits,
            frozen_apexes: r.frozen_apexes,
            frozen_rejected: r.frozen_rejected,
        },
    ))
}

/// Refuses, before the fine discretization and the refinement allocate anything, a model
/// whose sizes call for more than `max_nodes` nodes. The estimate is a lower bound (the
/// graded size field is at most the region size): each meshed face of area A and size h
/// gets A / (√3/4 · h²) triangles, half as many nodes (Euler: T ≈ 2N for a triangulation),
/// and each curve of length L and size h_c gets L / h_c nodes.
fn check_node_estimate(
    geom: &Geometry,
    res: &Resolved,
    label_size: &[f64],
    label_area: &[f64],
    curve_size: &[f64],
    max_nodes: usize,
) -> Result<(), MeshError> {
    let per_label: Vec<f64> = label_area
        .iter()
        .zip(label_size)
        .zip(&geom.labels)
        .map(|((&a, &h), l)| {
            if l.hole {
                0.0
            } else {
                0.5 * a / (0.25 * 3f64.sqrt() * h * h)
            }
        })
        .collect();
    let curves: f64 = res
        .curves
        .iter()
        .zip(curve_size)
        .map(|(c, &h)| c.length() / h)
        .sum();
    let total = per_label.iter().sum::<f64>() + curves;
    // A NaN estimate (a zero size over a zero area) is refused too.
    if total.is_nan() || total > max_nodes as f64 {
        let worst = (0..per_label.len()).max_by(|&i, &j| per_label[i].total_cmp(&per_label[j]));
        let (region, mesh_size, area_m2) = match worst {
            Some(i) if per_label[i] >= curves => {
                (geom.labels[i].name.clone(), label_size[i], label_area[i])
            }
            // The curves dominate: name the finest one's region size.
            _ => {
                let i = (0..label_size.len())
                    .min_by(|&i, &j| label_size[i].total_cmp(&label_size[j]))
                    .unwrap_or(0);
                (
                    geom.labels.get(i).map_or(String::new(), |l| l.name.clone()),
                    label_size.get(i).copied().unwrap_or(f64::NAN),
                    label_area.get(i).copied().unwrap_or(0.0),
                )
            }
        };
        return Err(MeshError::TooFine {
            region,
            mesh_size,
            area_m2,
            estimated_nodes: total,
            limit: max_nodes,
        });
    }
    Ok(())
}

/// Interior parameters of a frozen discretization with `n` edges: k/n, k = 1 … n − 1
/// (uniform in angle on arcs and circles, see [`CurveGeom::at`]).
fn frozen_params(n: usize) -> Vec<f64> {
    (1..n).map(|k| k as f64 / n as f64).collect()
}

/// Discretize the curves and triangulate them: frozen curves by their fixed count, the
/// others with the size `size(curve, x)` capped by the refinement sources `close` (graded
/// with `opts.grading`). Where the polygons of two curves come too close, sources are
/// added there and the whole is retried ([`retry_or_fail`]; `rounds` counts the retries
/// of the whole meshing).
fn discretize_and_build(
    geom: &Geometry,
    res: &Resolved,
    opts: &MeshOptions,
    (close, rounds): (&mut CloseSpots, &mut usize),
    size: impl Fn(usize, Vec2) -> f64,
) -> Result<Builder, MeshError> {
    let alpha = opts.grading - 1.0;
    loop {
        let cfield = SizeField::new(close, alpha);
        let params: Vec<Vec<f64>> = res
            .curves
            .iter()
            .zip(&geom.curves)
            .enumerate()
            .map(|(c, (cg, gc))| {
                if let Some(n) = gc.frozen {
                    return frozen_params(n);
                }
                let mut h = |x: Vec2| size(c, x).min(cfield.eval(x));
                discretize_curve(cg, arc_min_edges(cg, opts.max_arc_angle_deg), &mut h)
            })
            .collect();
        match Builder::new(geom, res, &params) {
            Ok(b) => return Ok(b),
            Err((e, found)) => retry_or_fail(close, rounds, e, found)?,
        }
    }
}

/// After a failed triangulation of the discretized curves: where two curves' polygons
/// came too close, add refinement sources (half the local edge length) and retry, up to
/// 30 rounds; otherwise fail.
fn retry_or_fail(
    close: &mut Vec<(Vec2, f64)>,
    rounds: &mut usize,
    e: MeshError,
    found: Vec<(Vec2, f64)>,
) -> Result<(), MeshError> {
    *rounds += 1;
    if found.is_empty() || *rounds > 30 {
        return Err(e);
    }
    close.extend(found.into_iter().map(|(p, l)| (p, 0.5 * l)));
    Ok(())
}

/// "; curve ends connected to nothing: point i (x, y) m, …" for error messages.
fn dangling_hint(geom: &Geometry, res: &Resolved) -> String {
    let mut deg = vec![0u32; geom.points.len()];
    for e in res.ends.iter().flatten() {
        deg[e[0]] += 1;
        deg[e[1]] += 1;
    }
    let free: Vec<String> = deg
        .iter()
        .enumerate()
        .filter(|(_, d)| **d == 1)
        .take(6)
        .map(|(i, _)| format!("point {i} ({}, {}) m", geom.points[i].x, geom.points[i].y))
        .collect();
    if free.is_empty() {
        String::new()
    } else {
        format!("; curve ends connected to nothing: {}", free.join(", "))
    }
}

/// Places (point, local edge length) where two discretized curves came too close.
type CloseSpots = Vec<(Vec2, f64)>;

/// A triangulated discretization of the curves.
struct Builder {
    cdt: Cdt,
    /// Curve index of vertices on curves (NONE for input points, super vertices, free).
    vcurve: Vec<u32>,
    /// Vertex is an input point.
    vinput: Vec<bool>,
    /// Vertex ids of the input points.
    point_vertex: Vec<u32>,
    /// Discretization vertices of each curve, start to end.
    curve_vertices: Vec<Vec<u32>>,
}

impl Builder {
    /// Triangulate the discretized curves. On failure also returns the places (point,
    /// local edge length) where two curves came too close for their discretization (all
    /// of them; empty for other errors).
    fn new(
        geom: &Geometry,
        res: &Resolved,
        params: &[Vec<f64>],
    ) -> Result<Builder, (MeshError, CloseSpots)> {
        let total: usize = params.iter().map(|p| p.len() + 1).sum::<usize>() + geom.points.len();
        let mut cdt = Cdt::new(res.bbox, 4 * total + 16);
        let mut vcurve = vec![NONE; 3];
        let mut vinput = vec![false; 3];
        let point_vertex: Vec<u32> = geom
            .points
            .iter()
            .map(|&p| {
                vcurve.push(NONE);
                vinput.push(true);
                cdt.push_vertex(p)
            })
            .collect();
        let mut curve_vertices = Vec::with_capacity(params.len());
        for (c, ts) in params.iter().enumerate() {
            let cg = &res.curves[c];
            let mut vs = Vec::with_capacity(ts.len() + 2);
            match res.ends[c] {
                Some([s, _]) => vs.push(point_vertex[s]),
                None => {
                    vcurve.push(c as u32);
                    vinput.push(false);
                    vs.push(cdt.push_vertex(cg.at(0.0)));
                }
            }
            for &t in ts {
                vcurve.push(c as u32);
                vinput.push(false);
                vs.push(cdt.push_vertex(cg.at(t)));
            }
            match res.ends[c] {
                Some([_, e]) => vs.push(point_vertex[e]),
                None => vs.push(vs[0]),
            }
            curve_vertices.push(vs);
        }
        // Insert in Hilbert order.
        let (bx, by) = (res.bbox[0], res.bbox[1]);
        let w = (res.bbox[2] - res.bbox[0])
            .max(res.bbox[3] - res.bbox[1])
            .max(1e-300);
        let mut order: Vec<(u64, u32)> = (3..cdt.pts.len() as u32)
            .map(|v| {
                let p = cdt.p(v);
                (hilbert_index((p.x - bx) / w, (p.y - by) / w), v)
            })
            .collect();
        order.sort_unstable();
        let mut last = 0u32;
        for &(_, v) in &order {
            let p = cdt.p(v);
            let t = cdt.locate(p, last);
            if t == NONE {
                return Err((internal("point outside the bounding triangle", p), vec![]));
            }
            match cdt.insert_existing(v, t) {
                Ok(()) => last = cdt.vtri[v as usize],
                Err(w) => {
                    return Err((
                        coincident_vertices(geom, &vcurve, &vinput, &point_vertex, v, w, p),
                        vec![],
                    ));
                }
            }
        }
        // Constraints. Curves too close for their discretization are collected (all of
        // them) so the caller can refine there; other failures stop at once.
        let mut first_err = None;
        let mut close = Vec::new();
        for (c, vs) in curve_vertices.iter().enumerate() {
            for k in 0..vs.len() - 1 {
                let (a, b) = (vs[k], vs[k + 1]);
                if let Err(e) = cdt.insert_segment(a, b, c as u32 + 1) {
                    let spacing = match e {
                        SegError::Crossing(_, _, l) => l,
                        SegError::VertexOnSegment(_) => (cdt.p(a) - cdt.p(b)).norm(),
                        SegError::Internal(..) => 0.0,
                    };
                    let err = seg_error(&cdt, &vcurve, &vinput, &point_vertex, c, e);
                    match err {
                        MeshError::CurvesTooClose { x, y, .. } if spacing > 0.0 => {
                            close.push((Vec2::new(x, y), spacing));
                            first_err.get_or_insert(err);
                        }
                        _ => return Err((err, vec![])),
                    }
                }
            }
        }
        if let Some(err) = first_err {
            return Err((err, close));
        }
        Ok(Builder {
            cdt,
            vcurve,
            vinput,
            point_vertex,
            curve_vertices,
        })
    }

    /// Assign each triangle the label whose seed's face contains it; check that every
    /// face is labelled once and no label reaches the outside. With `final_pass`, hole
    /// faces and the exterior become DEAD.
    fn flood(&mut self, geom: &Geometry, hints: &str, final_pass: bool) -> Result<(), MeshError> {
        let cdt = &mut self.cdt;
        for t in cdt.tris.iter_mut() {
            t.region = UNSET;
        }
        let mut stack = Vec::new();
        for (li, l) in geom.labels.iter().enumerate() {
            let p = l.seed;
            let t = cdt.locate(p, cdt.vtri[cdt.pts.len() - 1]);
            if t == NONE {
                return Err(internal("seed outside the bounding triangle", p));
            }
            // On a constrained edge or vertex?
            let tri = cdt.tris[t as usize];
            for e in 0..3 {
                let a = cdt.p(tri.v[nx(e)]);
                let b = cdt.p(tri.v[pv(e)]);
                if tri.c[e] != 0 && orient2d(a, b, p) == 0.0 {
                    return Err(MeshError::LabelOnCurve {
                        region: l.name.clone(),
                        curve: (tri.c[e] - 1) as usize,
                        x: p.x,
                        y: p.y,
                    });
                }
            }
            for &v in &tri.v {
                if cdt.p(v) == p && (self.vinput[v as usize] || self.vcurve[v as usize] != NONE) {
                    let c = if self.vcurve[v as usize] != NONE {
                        self.vcurve[v as usize] as usize
                    } else {
                        self.curve_vertices
                            .iter()
                            .position(|vs| vs.contains(&v))
                            .unwrap_or(0)
                    };
                    return Err(MeshError::LabelOnCurve {
                        region: l.name.clone(),
                        curve: c,
                        x: p.x,
                        y: p.y,
                    });
                }
            }
            let r0 = cdt.tris[t as usize].region;
            if r0 != UNSET {
                return Err(MeshError::OverlappingLabels {
                    first: geom.labels[r0 as usize].name.clone(),
                    second: l.name.clone(),
                    hint: hints.to_string(),
                });
            }
            stack.clear();
            stack.push(t);
            cdt.tris[t as usize].region = li as u32;
            while let Some(t) = stack.pop() {
                let tri = cdt.tris[t as usize];
                if tri.v.iter().any(|&v| Cdt::is_super(v)) {
                    return Err(MeshError::UnclosedRegion {
                        region: l.name.clone(),
                        x: p.x,
                        y: p.y,
                        hint: hints.to_string(),
                    });
                }
                for tn in tri.open_neighbours() {
                    let r = cdt.tris[tn as usize].region;
                    if r == UNSET {
                        cdt.tris[tn as usize].region = li as u32;
                        stack.push(tn);
                    } else if r != li as u32 {
                        return Err(MeshError::OverlappingLabels {
                            first: geom.labels[r as usize].name.clone(),
                            second: l.name.clone(),
                            hint: hints.to_string(),
                        });
                    }
                }
            }
        }
        // Exterior.
        stack.clear();
        for (t, tri) in cdt.tris.iter_mut().enumerate() {
            if tri.v.iter().any(|&v| Cdt::is_super(v)) && tri.region == UNSET {
                tri.region = DEAD;
                stack.push(t as u32);
            }
        }
        while let Some(t) = stack.pop() {
            let tri = cdt.tris[t as usize];
            for tn in tri.open_neighbours() {
                if cdt.tris[tn as usize].region == UNSET {
                    cdt.tris[tn as usize].region = DEAD;
                    stack.push(tn);
                }
            }
        }
        // Unlabelled faces: report the centroid of the largest triangle of the face.
        if let Some(t) = cdt.tris.iter().position(|t| t.region == UNSET) {
            let mut best = (0.0, t as u32);
            stack.clear();
            stack.push(t as u32);
            cdt.tris[t].region = DEAD;
            while let Some(t) = stack.pop() {
                let tri = cdt.tris[t as usize];
                let a = cdt.orient_tri(t);
                if a > best.0 {
                    best = (a, t);
                }
                for tn in tri.open_neighbours() {
                    if cdt.tris[tn as usize].region == UNSET {
                        cdt.tris[tn as usize].region = DEAD;
                        stack.push(tn);
                    }
                }
            }
            let v = cdt.tris[best.1 as usize].v.map(|v| cdt.p(v));
            let centroid = (v[0] + v[1] + v[2]) / 3.0;
            return Err(MeshError::UnlabelledRegion {
                x: centroid.x,
                y: centroid.y,
            });
        }
        if final_pass {
            for t in cdt.tris.iter_mut() {
                if t.region != DEAD && geom.labels[t.region as usize].hole {
                    t.region = DEAD;
                }
            }
        }
        Ok(())
    }
}

fn internal(what: &str, p: Vec2) -> MeshError {
    MeshError::Internal {
        what: what.to_string(),
        x: p.x,
        y: p.y,
    }
}

/// Input point `point` lies on curve `curve`, near `p`.
fn point_on_curve(point: usize, curve: usize, p: Vec2) -> MeshError {
    MeshError::PointOnCurve {
        point,
        curve,
        x: p.x,
        y: p.y,
    }
}

/// Curves `a` and `b` (in either order) come too close near `p`.
fn curves_too_close(a: usize, b: usize, p: Vec2) -> MeshError {
    MeshError::CurvesTooClose {
        first: a.min(b),
        second: a.max(b),
        x: p.x,
        y: p.y,
    }
}

/// Curve or point naming a vertex, for error messages.
fn vertex_owner(vcurve: &[u32], vinput: &[bool], point_vertex: &[u32], v: u32) -> (bool, usize) {
    if vinput[v as usize] {
        (true, point_vertex.iter().position(|&x| x == v).unwrap_or(0))
    } else {
        (false, vcurve[v as usize] as usize)
    }
}

fn coincident_vertices(
    _geom: &Geometry,
    vcurve: &[u32],
    vinput: &[bool],
    point_vertex: &[u32],
    v: u32,
    w: u32,
    p: Vec2,
) -> MeshError {
    if w == NONE {
        return internal("vertex on a constrained edge during triangulation", p);
    }
    let (vi, a) = vertex_owner(vcurve, vinput, point_vertex, v);
    let (wi, b) = vertex_owner(vcurve, vinput, point_vertex, w);
    match (vi, wi) {
        (true, true) => MeshError::CoincidentPoints {
            first: a.min(b),
            second: a.max(b),
            x: p.x,
            y: p.y,
        },
        (true, false) => point_on_curve(a, b, p),
        (false, true) => point_on_curve(b, a, p),
        (false, false) => curves_too_close(a, b, p),
    }
}

fn seg_error(
    cdt: &Cdt,
    vcurve: &[u32],
    vinput: &[bool],
    point_vertex: &[u32],
    c: usize,
    e: SegError,
) -> MeshError {
    match e {
        SegError::VertexOnSegment(v) => {
            let p = cdt.p(v);
            match vertex_owner(vcurve, vinput, point_vertex, v) {
                (true, i) => point_on_curve(i, c, p),
                (false, other) => curves_too_close(c, other, p),
            }
        }
        SegError::Internal(what, p) => internal(&format!("curve {c}: {what}"), p),
        SegError::Crossing(m, p, _) => curves_too_close(c, (m - 1) as usize, p),
    }
}

/// Quality refinement state.
struct Refiner {
    cdt: Cdt,
    vcurve: Vec<u32>,
    vinput: Vec<bool>,
    /// For vertices made by a concentric-shell split: the input vertex they are measured
    /// from (NONE otherwise).
    vshell: Vec<u32>,
    vh: Vec<f64>,
    /// Size floor of each vertex from the frozen curves (0 far from them).
    vfloor: Vec<f64>,
    /// Frozen-curve size floor: −(max over frozen nodes p of s_p − α|x − p|) as a cone
    /// envelope of the negated spacings (None without frozen curves).
    floor: Option<SizeField>,
    curves: Vec<CurveGeom>,
    /// Input-point vertex ids at the ends of each curve (NONE for circles).
    curve_ends: Vec<[u32; 2]>,
    region_size: Vec<f64>,
    field: SizeField,
    /// Growth slope of the size field (grading − 1).
    alpha: f64,
    /// (radius-edge bound B)²·4.
    b2x4: f64,
    /// Off-centre distance factor (× shortest edge).
    offc: f64,
    min_len2: f64,
    max_nodes: usize,
    segq: Vec<(u32, u32)>,
    triq: VecDeque<(u32, [u32; 3])>,
    scratch: Vec<(u32, u32, u32)>,
    skipped: usize,
    refused_splits: usize,
    segment_splits: usize,
    /// Per curve: frozen (never split, see [`Curve::frozen`](super::Curve::frozen)).
    frozen: Vec<bool>,
    /// Directed frozen subsegments (apex side on the left) whose apex vertex was tried.
    apex_tried: HashSet<(u32, u32)>,
    frozen_apexes: usize,
    frozen_rejected: usize,
}

const AREA_K: f64 = 0.433_012_701_892_219_3; // √3/4

/// Decay rate of the size floor next to frozen curves: target sizes are at least
/// s_p − 0.5·|x − p| over the frozen nodes p with local spacing s_p (measured: with 0.25
/// = grading − 1 the floor is wider than needed, with 1.0 some Steiner points hit the
/// protecting circles and their triangles stay below 25°).
const FROZEN_FLOOR_SLOPE: f64 = 0.5;

/// Base angle β of the apex triangle a–b–q of a frozen subsegment a–b (30°): q sits on
/// the bisector at height tan β · |ab| / 2.
const FROZEN_TAN: f64 = 0.577_350_269_189_625_8; // tan 30°
/// cos(180° − 2β) magnitude: a point p is forbidden next to frozen a–b when ∠apb >
/// 180° − 2β = 120°, i.e. when it lies strictly inside the circumcircle of a–b–q.
const FROZEN_COS: f64 = 0.5; // −cos 120°

/// Does p lie strictly inside the protecting circle of frozen subsegment a–b on p's side
/// (the circumcircle of a, b and the apex q on that side: ∠apb > 120°)?
#[inline]
fn frozen_encroaches(a: Vec2, b: Vec2, p: Vec2) -> bool {
    let u = a - p;
    let w = b - p;
    let d = u.dot(&w);
    d < 0.0 && d < -FROZEN_COS * (u.norm_squared() * w.norm_squared()).sqrt()
}

impl Refiner {
    fn new(
        b: Builder,
        res: &Resolved,
        geom: &Geometry,
        label_size: &[f64],
        opts: &MeshOptions,
    ) -> Refiner {
        let Builder {
            cdt,
            vcurve,
            vinput,
            point_vertex,
            curve_vertices,
        } = b;
        // Size field sources: boundary vertices with their local spacing.
        let mut spacing = vec![f64::INFINITY; cdt.pts.len()];
        let mut sum = vec![0.0f64; cdt.pts.len()];
        let mut cnt = vec![0u32; cdt.pts.len()];
        for vs in &curve_vertices {
            for k in 0..vs.len() - 1 {
                let l = (cdt.p(vs[k]) - cdt.p(vs[k + 1])).norm();
                for v in [vs[k], vs[k + 1]] {
                    sum[v as usize] += l;
                    cnt[v as usize] += 1;
                    spacing[v as usize] = spacing[v as usize].min(l);
                }
            }
        }
        let sources: Vec<(Vec2, f64)> = (0..cdt.pts.len())
            .filter(|&v| cnt[v] > 0)
            .map(|v| (cdt.pts[v], sum[v] / cnt[v] as f64))
            .collect();
        let field = SizeField::new(&sources, opts.grading - 1.0);
        let fsources: Vec<(Vec2, f64)> = curve_vertices
            .iter()
            .zip(&geom.curves)
            .filter(|(_, gc)| gc.frozen.is_some())
            .flat_map(|(vs, _)| vs.iter())
            .map(|&v| {
                (
                    cdt.pts[v as usize],
                    -sum[v as usize] / cnt[v as usize] as f64,
                )
            })
            .collect();
        let floor = (!fsources.is_empty()).then(|| SizeField::new(&fsources, FROZEN_FLOOR_SLOPE));
        let vfloor: Vec<f64> = match &floor {
            Some(f) => cdt.pts.iter().map(|&p| -f.eval_below(p, 0.0)).collect(),
            None => vec![0.0; cdt.pts.len()],
        };
        let vh: Vec<f64> = (0..cdt.pts.len())
            .map(|v| {
                if v < 3 {
                    f64::INFINITY
                } else {
                    field.eval(cdt.pts[v])
                }
            })
            .collect();
        let curve_ends = res
            .ends
            .iter()
            .map(|e| match e {
                Some([s, t]) => [point_vertex[*s], point_vertex[*t]],
                None => [NONE, NONE],
            })
            .collect();
        let th = opts.min_angle_deg.to_radians();
        let bnd = 1.0 / (2.0 * th.sin());
        let scale = (res.bbox[2] - res.bbox[0]).max(res.bbox[3] - res.bbox[1]);
        Refiner {
            vshell: vec![NONE; cdt.pts.len()],
            cdt,
            vcurve,
            vinput,
            vh,
            vfloor,
            floor,
            curves: res.curves.clone(),
            curve_ends,
            region_size: label_size.to_vec(),
            field,
            alpha: opts.grading - 1.0,
            b2x4: 4.0 * bnd * bnd,
            offc: 0.475 / (0.5 * th).tan(),
            min_len2: (1e-9 * scale).powi(2),
            max_nodes: opts.max_nodes,
            segq: Vec::new(),
            triq: VecDeque::new(),
            scratch: Vec::new(),
            skipped: 0,
            refused_splits: 0,
            segment_splits: 0,
            frozen: geom.curves.iter().map(|c| c.frozen.is_some()).collect(),
            apex_tried: HashSet::new(),
            frozen_apexes: 0,
            frozen_rejected: 0,
        }
    }

    #[inline]
    fn live(&self, t: u32) -> bool {
        self.cdt.tris[t as usize].region < UNSET
    }

    /// Is the triangle too big or too skinny (and fixable)?
    fn is_bad(&self, t: u32) -> bool {
        let tri = &self.cdt.tris[t as usize];
        if tri.region >= UNSET {
            return false;
        }
        let [ia, ib, ic] = tri.v;
        let (a, b, c) = (self.cdt.p(ia), self.cdt.p(ib), self.cdt.p(ic));
        let area2 = (b - a).perp(&(c - a));
        // Target size: mean over the vertices of min(region size, size field).
        let hr = self.region_size[tri.region as usize];
        let hv = |v: u32| self.vh[v as usize].min(hr).max(self.vfloor[v as usize]);
        let h = (hv(ia) + hv(ib) + hv(ic)) / 3.0;
        if 0.5 * area2 > AREA_K * h * h {
            return true;
        }
        let l2 = |p: Vec2, q: Vec2| (p - q).norm_squared();
        let (la, lb, lc) = (l2(b, c), l2(c, a), l2(a, b));
        // Shortest edge and the product of the other two.
        let (lmin, prod, e) = if la <= lb && la <= lc {
            (la, lb * lc, 0)
        } else if lb <= lc {
            (lb, la * lc, 1)
        } else {
            (lc, la * lb, 2)
        };
        if prod <= self.b2x4 * area2 * area2 {
            // R / l_min ≤ B  ⇔  l_mid² l_max² ≤ 4 B² (2A)²
            return false;
        }
        if lmin < self.min_len2 {
            return false;
        }
        // Small input angle exemption (after Shewchuk's rule in Triangle): the shortest
        // edge joins two different curves meeting at a common input vertex s, its end
        // points are equidistant from s, the angle u–s–w is below 60°, and they are
        // concentric-shell vertices around s (or the triangle's third vertex is s). Splitting such a triangle would
        // only recreate it one shell further in; everything else near s is refined.
        let (u, w) = (tri.v[nx(e)], tri.v[pv(e)]);
        let (cu, cw) = (self.vcurve[u as usize], self.vcurve[w as usize]);
        if cu != NONE && cw != NONE && cu != cw {
            let eu = self.curve_ends[cu as usize];
            let ew = self.curve_ends[cw as usize];
            for &s in &eu {
                if s != NONE && ew.contains(&s) {
                    let shells = self.vshell[u as usize] == s && self.vshell[w as usize] == s;
                    if !(shells || tri.v[e] == s) {
                        continue;
                    }
                    let ps = self.cdt.p(s);
                    let (pu, pw) = (self.cdt.p(u), self.cdt.p(w));
                    let du = l2(pu, ps);
                    let dw = l2(pw, ps);
                    // ... and only at a small input angle (u–s–w below 60°).
                    let (xu, xw) = (pu - ps, pw - ps);
                    let cr = xu.perp(&xw).abs();
                    let dt = xu.dot(&xw);
                    let small = dt > 0.0 && cr < 3f64.sqrt() * dt;
                    if small && du < 1.001 * dw && du > 0.999 * dw {
                        return false;
                    }
                }
            }
        }
        true
    }

    fn push_if_bad(&mut self, t: u32) {
        if self.is_bad(t) {
            self.triq.push_back((t, self.cdt.tris[t as usize].v));
        }
    }

    /// Steiner point for a bad triangle: the off-centre when it is closer to the shortest
    /// edge than the circumcentre, else the circumcentre.
    fn steiner_point(&self, t: u32) -> Vec2 {
        let v = self.cdt.tris[t as usize].v.map(|v| self.cdt.p(v));
        let cc = circumcenter(v[0], v[1], v[2]);
        let l2 = |p: Vec2, q: Vec2| (p - q).norm_squared();
        let ls = [l2(v[1], v[2]), l2(v[2], v[0]), l2(v[0], v[1])];
        let e = if ls[0] <= ls[1] && ls[0] <= ls[2] {
            0
        } else if ls[1] <= ls[2] {
            1
        } else {
            2
        };
        let (p, q) = (v[nx(e)], v[pv(e)]);
        let m = (p + q) * 0.5;
        let dm = (m - cc).norm();
        let doff = self.offc * ls[e].sqrt();
        if dm > doff && dm > 0.0 {
            let f = doff / dm;
            m + (cc - m) * f
        } else {
            cc
        }
    }

    fn refine(&mut self) -> Result<(), MeshError> {
        for t in 0..self.cdt.tris.len() as u32 {
            if !self.live(t) {
                continue;
            }
            let tri = self.cdt.tris[t as usize];
            for e in 0..3 {
                if tri.c[e] != 0 {
                    self.segq.push((tri.v[nx(e)], tri.v[pv(e)]));
                }
            }
            self.push_if_bad(t);
        }
        loop {
            while let Some((a, b)) = self.segq.pop() {
                self.split_segment(a, b, false)?;
            }
            let Some((t, verts)) = self.triq.pop_front() else {
                break;
            };
            if self.cdt.tris[t as usize].v != verts || !self.is_bad(t) {
                continue;
            }
            let c = self.steiner_point(t);
            if !(c.x.is_finite() && c.y.is_finite()) {
                continue;
            }
            match self.cdt.walk_to(c, t) {
                Walk::Failed => {
                    self.skipped += 1;
                    continue;
                }
                Walk::Blocked(tb, e) => {
                    let tri = self.cdt.tris[tb as usize];
                    let (a, b) = (tri.v[nx(e)], tri.v[pv(e)]);
                    if self.is_frozen(tri.c[e]) {
                        // tb lies left of a→b: that is the apex side.
                        if self.insert_apex(a, b)? {
                            self.triq.push_back((t, verts));
                        } else {
                            self.frozen_rejected += 1;
                        }
                    } else if self.split_segment(a, b, true)? {
                        self.triq.push_back((t, verts));
                    } else {
                        self.skipped += 1;
                    }
                }
                Walk::Found(tc) => {
                    if self.cdt.tris[tc as usize]
                        .v
                        .iter()
                        .any(|&v| self.cdt.p(v) == c)
                    {
                        continue;
                    }
                    let star = self.cdt.find_cavity(c, tc);
                    self.scratch.clear();
                    let mut sc = std::mem::take(&mut self.scratch);
                    sc.extend(self.cdt.cavity_constraints().filter(|&(a, b, m)| {
                        let (pa, pb) = (self.cdt.p(a), self.cdt.p(b));
                        if self.is_frozen(m) {
                            frozen_encroaches(pa, pb, c)
                        } else {
                            encroaches(pa, pb, c)
                        }
                    }));
                    if !sc.is_empty() {
                        // Split the encroached free subsegments first; only when the point
                        // encroaches nothing but frozen ones, place their apex vertices
                        // (the cavity lies left of each boundary edge a→b).
                        let free = sc.iter().any(|&(_, _, m)| !self.is_frozen(m));
                        let mut any = false;
                        for &(a, b, m) in &sc {
                            if !self.is_frozen(m) {
                                any |= self.split_segment(a, b, true)?;
                            } else if !free {
                                any |= self.insert_apex(a, b)?;
                            }
                        }
                        self.scratch = sc;
                        if any {
                            self.triq.push_back((t, verts));
                        } else if !free {
                            self.frozen_rejected += 1;
                        }
                        continue;
                    }
                    self.scratch = sc;
                    if !star {
                        self.skipped += 1;
                        continue;
                    }
                    let cap = self.region_size[self.cdt.tris[t as usize].region as usize];
                    let v = self.new_vertex(c, NONE, NONE, &verts, cap)?;
                    self.cdt.commit_cavity(v);
                    for i in 0..self.cdt.new_tris.len() {
                        let nt = self.cdt.new_tris[i];
                        self.push_if_bad(nt);
                    }
                }
            }
        }
        Ok(())
    }

    /// Is constraint mark `m` (curve index + 1) a frozen curve?
    #[inline]
    fn is_frozen(&self, m: u32) -> bool {
        m != 0 && self.frozen[(m - 1) as usize]
    }

    /// Insert the apex vertex q of frozen subsegment a–b on its left side (once per
    /// directed subsegment): q on the bisector at height tan 30° · |ab| / 2, so that a–b–q
    /// (angles 30°, 30°, 120°) is the triangle on a–b for good, as no later vertex may
    /// enter its circumcircle ([`frozen_encroaches`]). Refused (false) when q falls outside
    /// the live triangles next to a–b, would encroach another subsegment, or comes within
    /// |aq|/4 of an existing vertex (which then plays the apex's part).
    fn insert_apex(&mut self, a: u32, b: u32) -> Result<bool, MeshError> {
        if !self.apex_tried.insert((a, b)) {
            return Ok(false);
        }
        let Some((t, _)) = self.cdt.find_edge(a, b) else {
            return Ok(false);
        };
        if !self.live(t) {
            return Ok(false);
        }
        let (pa, pb) = (self.cdt.p(a), self.cdt.p(b));
        let d = pb - pa;
        let h = 0.5 * FROZEN_TAN;
        let q = Vec2::new(0.5 * (pa.x + pb.x) - d.y * h, 0.5 * (pa.y + pb.y) + d.x * h);
        let Walk::Found(tc) = self.cdt.walk_to(q, t) else {
            return Ok(false);
        };
        if self.cdt.tris[tc as usize]
            .v
            .iter()
            .any(|&v| self.cdt.p(v) == q)
        {
            return Ok(false);
        }
        if !self.cdt.find_cavity(q, tc) {
            return Ok(false);
        }
        let near2 = 0.0625 * (pa - q).norm_squared();
        let crowded = self.cdt.cavity_vertices().any(|v| {
            let p = self.cdt.p(v);
            v != a && v != b && (p - q).norm_squared() < near2
        });
        let blocked = self.cdt.cavity_constraints().any(|(x, y, m)| {
            let (px, py) = (self.cdt.p(x), self.cdt.p(y));
            (x, y) != (a, b)
                && if self.is_frozen(m) {
                    frozen_encroaches(px, py, q)
                } else {
                    encroaches(px, py, q)
                }
        });
        if crowded || blocked {
            return Ok(false);
        }
        let cap = self.region_size[self.cdt.tris[t as usize].region as usize];
        let v = self.new_vertex(q, NONE, NONE, &[a, b], cap)?;
        self.cdt.commit_cavity(v);
        self.frozen_apexes += 1;
        for i in 0..self.cdt.new_tris.len() {
            let nt = self.cdt.new_tris[i];
            self.push_if_bad(nt);
        }
        Ok(true)
    }

    /// min(size field at p, `cap`), using the stored sizes of nearby vertices as an upper
    /// bound. Vertices inside a region store the size capped at the region's size (a
    /// larger value would not matter, and the capped search is much cheaper far from small
    /// features); vertices on curves store the exact size. Either is a valid bound for a
    /// new vertex in the same region.
    fn size_at(&self, p: Vec2, near: &[u32], cap: f64) -> f64 {
        let mut ub = cap;
        for &v in near {
            let q = self.cdt.p(v);
            let d = (p - q).norm();
            ub = ub.min(self.vh[v as usize] + self.alpha * d);
        }
        self.field.eval_below(p, ub)
    }

    fn new_vertex(
        &mut self,
        p: Vec2,
        curve: u32,
        shell: u32,
        near: &[u32],
        cap: f64,
    ) -> Result<u32, MeshError> {
        if self.cdt.pts.len() >= self.max_nodes + 3 {
            return Err(MeshError::TooManyNodes {
                limit: self.max_nodes,
            });
        }
        let v = self.cdt.push_vertex(p);
        self.vcurve.push(curve);
        self.vinput.push(false);
        self.vshell.push(shell);
        let h = self.size_at(p, near, cap);
        self.vh.push(h);
        let fl = self.floor.as_ref().map_or(0.0, |f| -f.eval_below(p, 0.0));
        self.vfloor.push(fl);
        Ok(v)
    }

    /// Split subsegment a–b if it is encroached (or unconditionally when `forced`).
    /// Returns whether it was split.
    fn split_segment(&mut self, a: u32, b: u32, forced: bool) -> Result<bool, MeshError> {
        self.split_segment_depth(a, b, forced, 0)
    }

    fn split_segment_depth(
        &mut self,
        a: u32,
        b: u32,
        forced: bool,
        depth: usize,
    ) -> Result<bool, MeshError> {
        let mut attempts = 0;
        let (t, e, tri, t2, cons, curve, m, shell, side) = loop {
            let Some((t, e)) = self.cdt.find_edge(a, b) else {
                return Ok(false);
            };
            let tri = self.cdt.tris[t as usize];
            let cons = tri.c[e];
            if cons == 0 || self.is_frozen(cons) {
                return Ok(false);
            }
            let (t2, e2) = dec(tri.n[e]);
            let (pa, pb) = (self.cdt.p(a), self.cdt.p(b));
            if !forced && attempts == 0 {
                let apex1 = self.cdt.p(tri.v[e]);
                let apex2 = self.cdt.p(self.cdt.tris[t2 as usize].v[e2]);
                let enc1 = self.live(t) && encroaches(pa, pb, apex1);
                let enc2 = self.live(t2) && encroaches(pa, pb, apex2);
                if !enc1 && !enc2 {
                    return Ok(false);
                }
            }
            let l2 = (pa - pb).norm_squared();
            if l2 < 4.0 * self.min_len2 {
                self.refused_splits += 1;
                return Ok(false);
            }
            let curve = cons - 1;
            let (m, shell) = self.split_point(a, b, curve);
            if m == pa || m == pb {
                return Ok(false);
            }
            // The adjacent triangle on m's side, and the triangle holding m: usually the
            // same; for a curved subsegment next to a thin triangle m may lie further
            // out, reached by a walk — unless another curve's subsegment is in the way,
            // which is then split first.
            let side = if orient2d(pa, pb, m) >= 0.0 { t } else { t2 };
            match self.cdt.walk_to(m, side) {
                Walk::Found(tc) => break (t, e, tri, t2, cons, curve, m, shell, tc),
                Walk::Blocked(tb, eb) if depth < 16 && attempts < 8 => {
                    let bt = self.cdt.tris[tb as usize];
                    let (x, y) = (bt.v[nx(eb)], bt.v[pv(eb)]);
                    if !self.split_segment_depth(x, y, true, depth + 1)? {
                        self.refused_splits += 1;
                        return Ok(false);
                    }
                    attempts += 1;
                }
                _ => {
                    self.refused_splits += 1;
                    return Ok(false);
                }
            }
        };
        let (pa, pb) = (self.cdt.p(a), self.cdt.p(b));
        let t0 = side;
        let side_tri = if orient2d(pa, pb, m) >= 0.0 { t } else { t2 };
        let r_left = tri.region;
        let r_right = self.cdt.tris[t2 as usize].region;
        self.cdt.set_constraint(t, e, 0);
        // The cavity must hold the triangle next to a–b on m's side (then a and b are on
        // its boundary and get joined to m).
        if !self.cdt.find_cavity(m, t0) || !self.cdt.in_cavity(side_tri) {
            self.cdt.set_constraint(t, e, cons);
            self.refused_splits += 1;
            return Ok(false);
        }
        // Subsegments on the cavity boundary that m encroaches: check them afterwards.
        let enc: Vec<(u32, u32)> = self
            .cdt
            .cavity_constraints()
            .filter(|&(x, y, _)| encroaches(self.cdt.p(x), self.cdt.p(y), m))
            .map(|(x, y, _)| (x, y))
            .collect();
        let v = self.new_vertex(m, curve, shell, &[a, b], f64::INFINITY)?;
        self.cdt.commit_cavity(v);
        // Regions by fans around v: from b counter-clockwise to a is left of a→v→b.
        let nt = self.cdt.new_tris.len();
        let start_b = self.find_fan(b, v);
        let mut tt = start_b;
        let mut side = r_left;
        for _ in 0..nt {
            self.cdt.tris[tt as usize].region = side;
            let w = self.cdt.tris[tt as usize].v[1];
            if w == a {
                side = r_right;
            }
            tt = dec(self.cdt.tris[tt as usize].n[0]).0;
        }
        // Constraint marks on v–a and v–b: edge 1 of the fan triangle starting at each.
        let ta = self.find_fan(a, v);
        self.cdt.set_constraint(ta, 1, cons);
        self.cdt.set_constraint(start_b, 1, cons);
        self.segment_splits += 1;
        self.segq.push((a, v));
        self.segq.push((v, b));
        self.segq.extend(enc);
        for i in 0..nt {
            let t = self.cdt.new_tris[i];
            self.push_if_bad(t);
        }
        Ok(true)
    }

    /// The new triangle [u, x, v] of the last commit whose boundary edge starts at u.
    fn find_fan(&self, u: u32, v: u32) -> u32 {
        for &t in &self.cdt.new_tris {
            let tri = &self.cdt.tris[t as usize];
            if tri.v[0] == u && tri.v[2] == v {
                return t;
            }
        }
        unreachable!("fan triangle exists")
    }

    /// Split point of subsegment a–b of curve `c`, and the input vertex it is a shell point
    /// of: when exactly one end is an input vertex, the point at (chord) distance 2^k from
    /// it nearest to half the subsegment (concentric shells, on the circle for arcs);
    /// otherwise the midpoint (lines) or the mid-angle point (arcs).
    fn split_point(&self, a: u32, b: u32, c: u32) -> (Vec2, u32) {
        let (pa, pb) = (self.cdt.p(a), self.cdt.p(b));
        match self.curves[c as usize] {
            CurveGeom::Arc { c: cc, r, .. } => {
                let ia = self.vinput[a as usize];
                let ib = self.vinput[b as usize];
                if ia != ib {
                    // Concentric shell on the arc: the point at chord distance 2^k from the
                    // input vertex, nearest to half the subsegment.
                    let (apex, other, av) = if ia { (pa, pb, a) } else { (pb, pa, b) };
                    let l = (pa - pb).norm();
                    let d = 2f64
                        .powi((l * 0.5).log2().round() as i32)
                        .clamp(0.25 * l, 0.75 * l);
                    let phi = 2.0 * (d / (2.0 * r)).min(1.0).asin();
                    let u = apex - cc;
                    let w = other - cc;
                    let sgn = if u.perp(&w) >= 0.0 { 1.0 } else { -1.0 };
                    let (sn, cs) = (sgn * phi).sin_cos();
                    let nu = u.norm();
                    let v = Vec2::new(u.x * cs - u.y * sn, u.x * sn + u.y * cs) / nu;
                    return (cc + v * r, av);
                }
                let ua = pa - cc;
                let ub = pb - cc;
                let s = ua / ua.norm() + ub / ub.norm();
                (cc + s * r / s.norm(), NONE)
            }
            CurveGeom::Line { .. } => {
                let ia = self.vinput[a as usize];
                let ib = self.vinput[b as usize];
                let l = (pa - pb).norm();
                if ia != ib {
                    let (from, to, apex) = if ia { (pa, pb, a) } else { (pb, pa, b) };
                    let d = 2f64.powi((l * 0.5).log2().round() as i32);
                    let f = (d / l).clamp(0.25, 0.75);
                    (from + (to - from) * f, apex)
                } else {
                    ((pa + pb) * 0.5, NONE)
                }
            }
        }
    }

    fn output(&self, geom: &Geometry, _res: &Resolved) -> Mesh2d {
        let cdt = &self.cdt;
        // Region names: unique names of non-hole labels.
        let mut region_names: Vec<String> = Vec::new();
        let label_region: Vec<u32> = geom
            .labels
            .iter()
            .map(|l| {
                if l.hole {
                    return NONE;
                }
                match region_names.iter().position(|n| *n == l.name) {
                    Some(i) => i as u32,
                    None => {
                        region_names.push(l.name.clone());
                        (region_names.len() - 1) as u32
                    }
                }
            })
            .collect();
        let live: Vec<u32> = (0..cdt.tris.len() as u32)
            .filter(|&t| cdt.tris[t as usize].region < UNSET)
            .collect();
        let mut used = vec![false; cdt.pts.len()];
        for &t in &live {
            for &v in &cdt.tris[t as usize].v {
                used[v as usize] = true;
            }
        }
        let mut bb = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for (v, p) in cdt.pts.iter().enumerate() {
            if used[v] {
                bb[0] = bb[0].min(p.x);
                bb[1] = bb[1].min(p.y);
                bb[2] = bb[2].max(p.x);
                bb[3] = bb[3].max(p.y);
            }
        }
        let w = (bb[2] - bb[0]).max(bb[3] - bb[1]).max(1e-300);
        let key = |p: Vec2| hilbert_index((p.x - bb[0]) / w, (p.y - bb[1]) / w);
        let mut order: Vec<(u64, u32)> = (0..cdt.pts.len() as u32)
            .filter(|&v| used[v as usize])
            .map(|v| (key(cdt.p(v)), v))
            .collect();
        order.sort_unstable();
        let mut newid = vec![usize::MAX; cdt.pts.len()];
        let mut nodes = Vec::with_capacity(order.len());
        for (i, &(_, v)) in order.iter().enumerate() {
            newid[v as usize] = i;
            nodes.push(cdt.p(v));
        }
        // Triangles by their smallest (Hilbert-ordered) node: a counting sort.
        let nn = nodes.len();
        let mut start = vec![0u32; nn + 1];
        let min_node = |t: u32| {
            let v = cdt.tris[t as usize].v;
            newid[v[0] as usize]
                .min(newid[v[1] as usize])
                .min(newid[v[2] as usize])
        };
        for &t in &live {
            start[min_node(t) + 1] += 1;
        }
        for i in 0..nn {
            start[i + 1] += start[i];
        }
        let mut torder = vec![0u32; live.len()];
        for &t in &live {
            let k = &mut start[min_node(t)];
            torder[*k as usize] = t;
            *k += 1;
        }
        let mut triangles = Vec::with_capacity(live.len());
        let mut triangle_region = Vec::with_capacity(live.len());
        let mut boundary_edges = Vec::new();
        for &t in &torder {
            let tri = &cdt.tris[t as usize];
            triangles.push(tri.v.map(|v| newid[v as usize]));
            triangle_region.push(label_region[tri.region as usize]);
            for e in 0..3 {
                if tri.c[e] == 0 {
                    continue;
                }
                let (tn, _) = dec(tri.n[e]);
                let other_live = cdt.tris[tn as usize].region < UNSET;
                if other_live && tn < t {
                    continue;
                }
                let (a, b) = (tri.v[nx(e)], tri.v[pv(e)]);
                let c = (tri.c[e] - 1) as usize;
                let (pa, pb) = (cdt.p(a), cdt.p(b));
                let forward = match self.curves[c] {
                    CurveGeom::Line { p0, p1 } => (pb - pa).dot(&(p1 - p0)) > 0.0,
                    CurveGeom::Arc { c: cc, sweep, .. } => {
                        let cr = (pa - cc).perp(&(pb - cc));
                        cr * sweep > 0.0
                    }
                };
                let (na, nb) = (newid[a as usize], newid[b as usize]);
                boundary_edges.push(BoundaryEdge {
                    nodes: if forward { [na, nb] } else { [nb, na] },
                    tag: geom.curves[c].tag,
                });
            }
        }
        Mesh2d {
            nodes,
            triangles,
            triangle_region,
            region_names,
            boundary_edges,
            boundary_names: geom.boundary_names.clone(),
        }
    }
}

/// Does p lie strictly inside the diametral circle of a–b?
#[inline]
fn encroaches(a: Vec2, b: Vec2, p: Vec2) -> bool {
    (a - p).dot(&(b - p)) < 0.0
}

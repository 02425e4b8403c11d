//! Shared checks for the mesh tests (a module of the `mesh` test
//! binary and of the mesh bench; it has no tests of its own).
#![allow(dead_code)]

use fluxmap::math::Vec2;
use fluxmap::mesh::Mesh2d;
use fluxmap::mesh::geometry::Geometry;
use fluxmap::mesh::predicates::{incircle, orient2d};
use std::collections::{HashMap, HashSet};
use std::f64::consts::PI;

pub fn area(m: &Mesh2d, t: usize) -> f64 {
    let [a, b, c] = m.triangles[t].map(|i| m.nodes[i]);
    0.5 * (b - a).perp(&(c - a))
}

pub fn centroid(m: &Mesh2d, t: usize) -> Vec2 {
    let [a, b, c] = m.triangles[t].map(|i| m.nodes[i]);
    (a + b + c) / 3.0
}

pub fn min_angle_deg(m: &Mesh2d, t: usize) -> f64 {
    let p = m.triangles[t].map(|i| m.nodes[i]);
    (0..3)
        .map(|i| {
            let (a, b, c) = (p[i], p[(i + 1) % 3], p[(i + 2) % 3]);
            let (u, v) = (b - a, c - a);
            u.perp(&v).atan2(u.dot(&v)).to_degrees()
        })
        .fold(f64::INFINITY, f64::min)
}

fn key(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

/// Conformity and orientation: every triangle strictly counter-clockwise (exact
/// predicate), every edge in at most two triangles with opposite directions, every edge in
/// only one triangle (the mesh boundary) is a tagged boundary edge, boundary edges are mesh
/// edges, no node unused.
pub fn check_topology(m: &Mesh2d) {
    assert_eq!(m.triangles.len(), m.triangle_region.len());
    let mut dir: HashMap<(usize, usize), usize> = HashMap::new();
    for (t, tri) in m.triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|i| m.nodes[i]);
        assert!(
            orient2d(a, b, c) > 0.0,
            "triangle {t} not counter-clockwise"
        );
        assert!((m.triangle_region[t] as usize) < m.region_names.len());
        for k in 0..3 {
            let e = (tri[k], tri[(k + 1) % 3]);
            assert!(dir.insert(e, t).is_none(), "directed edge {e:?} used twice");
        }
    }
    let bset: HashSet<(usize, usize)> = m
        .boundary_edges
        .iter()
        .map(|e| key(e.nodes[0], e.nodes[1]))
        .collect();
    assert_eq!(
        bset.len(),
        m.boundary_edges.len(),
        "duplicate boundary edges"
    );
    for e in &m.boundary_edges {
        let (a, b) = (e.nodes[0], e.nodes[1]);
        assert!(
            dir.contains_key(&(a, b)) || dir.contains_key(&(b, a)),
            "boundary edge {a}-{b} is not a mesh edge"
        );
        assert!((e.tag as usize) < m.boundary_names.len());
    }
    for &(a, b) in dir.keys() {
        if !dir.contains_key(&(b, a)) {
            assert!(
                bset.contains(&key(a, b)),
                "mesh boundary edge {a}-{b} untagged"
            );
        }
    }
    let mut used = vec![false; m.nodes.len()];
    for t in &m.triangles {
        for &i in t {
            used[i] = true;
        }
    }
    assert!(used.iter().all(|&u| u), "unused nodes");
}

/// Constrained Delaunay property: every interior edge that is not a tagged (constrained)
/// edge has an empty circumcircle with respect to the opposite vertex (exact incircle).
/// Returns the number of edges checked.
pub fn check_delaunay(m: &Mesh2d) -> usize {
    let bset: HashSet<(usize, usize)> = m
        .boundary_edges
        .iter()
        .map(|e| key(e.nodes[0], e.nodes[1]))
        .collect();
    let mut dir: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
    for (t, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            dir.insert((tri[k], tri[(k + 1) % 3]), (t, tri[(k + 2) % 3]));
        }
    }
    let mut checked = 0;
    for (&(a, b), &(t, _)) in &dir {
        if a > b || bset.contains(&key(a, b)) {
            continue;
        }
        let Some(&(_, opp)) = dir.get(&(b, a)) else {
            continue;
        };
        let [p, q, r] = m.triangles[t].map(|i| m.nodes[i]);
        let s = incircle(p, q, r, m.nodes[opp]);
        assert!(s <= 0.0, "edge {a}-{b} is not locally Delaunay");
        checked += 1;
    }
    checked
}

/// Minimum angle over all triangles.
pub fn mesh_min_angle(m: &Mesh2d) -> f64 {
    (0..m.triangles.len())
        .map(|t| min_angle_deg(m, t))
        .fold(f64::INFINITY, f64::min)
}

/// Area of each region.
pub fn region_areas(m: &Mesh2d) -> Vec<f64> {
    let mut a = vec![0.0; m.region_names.len()];
    for t in 0..m.triangles.len() {
        a[m.triangle_region[t] as usize] += area(m, t);
    }
    a
}

/// Shoelace area enclosed by the boundary edges with tag `tag` (they must form closed
/// loops; the sign is removed).
pub fn loop_area(m: &Mesh2d, tag: u32) -> f64 {
    let s: f64 = m
        .boundary_edges
        .iter()
        .filter(|e| e.tag == tag)
        .map(|e| {
            let (a, b) = (m.nodes[e.nodes[0]], m.nodes[e.nodes[1]]);
            0.5 * a.perp(&b)
        })
        .sum();
    s.abs()
}

/// Boundary edges of a tag lying on a circle (centre, r): all nodes on the circle to
/// round-off; returns the largest angle subtended by one edge (radians).
pub fn check_on_circle(m: &Mesh2d, tag: u32, c: Vec2, r: f64) -> f64 {
    let mut max_ang: f64 = 0.0;
    let mut n = 0;
    for e in m.boundary_edges.iter().filter(|e| e.tag == tag) {
        let (a, b) = (m.nodes[e.nodes[0]], m.nodes[e.nodes[1]]);
        for p in [a, b] {
            let d = (p - c).norm();
            assert!(
                (d - r).abs() <= 1e-14 * r.max(1.0) * 8.0,
                "node off circle: {d} vs {r}"
            );
        }
        let (da, db) = (a - c, b - c);
        let ua = da.y.atan2(da.x);
        let ub = db.y.atan2(db.x);
        let mut d = (ub - ua).abs();
        if d > PI {
            d = 2.0 * PI - d;
        }
        max_ang = max_ang.max(d);
        n += 1;
    }
    assert!(n > 0, "no edges with tag {tag}");
    max_ang
}

/// Region names by triangle.
pub fn region_of(m: &Mesh2d, t: usize) -> &str {
    &m.region_names[m.triangle_region[t] as usize]
}

/// Every input point used by a curve is a mesh node (exactly), unless it is outside the
/// meshed domain.
pub fn input_points_are_nodes(g: &Geometry, m: &Mesh2d) -> usize {
    let nodes: HashSet<(u64, u64)> = m
        .nodes
        .iter()
        .map(|p| (p.x.to_bits(), p.y.to_bits()))
        .collect();
    let mut n = 0;
    for p in &g.points {
        if nodes.contains(&(p.x.to_bits(), p.y.to_bits())) {
            n += 1;
        }
    }
    n
}

/// A small input-angle-free motor-like model (SPEC §4.1): rotor magnet r = 8 mm, air gap
/// to the bore r = 9 mm, stator outer r = 20 mm with 6 semi-closed slots (coil sectors
/// r ∈ [11, 16] mm, ±12°, openings 1.5 mm wide), air to a circle of radius `r_out`.
/// `s` scales all mesh sizes.
pub fn motor(s: f64, r_out: f64) -> Geometry {
    let mut g = Geometry::new();
    let t_outer = g.add_boundary("outer");
    let t_stator = g.add_boundary("stator_outer");
    let t_bore = g.add_boundary("bore");
    let t_rotor = g.add_boundary("rotor");
    let t_slot = g.add_boundary("slot");
    let t_open = g.add_boundary("opening");
    let mm = 1e-3;
    g.add_circle(Vec2::zeros(), r_out, t_outer);
    g.add_circle(Vec2::zeros(), 20.0 * mm, t_stator);
    g.add_circle(Vec2::zeros(), 8.0 * mm, t_rotor);
    let pol = |r: f64, deg: f64| Vec2::new(r * deg.to_radians().cos(), r * deg.to_radians().sin());
    let (rb, r1, r2, half_w) = (9.0 * mm, 11.0 * mm, 16.0 * mm, 0.75 * mm);
    let ab = (half_w / rb).asin().to_degrees();
    let a1 = (half_w / r1).asin().to_degrees();
    let mut bore_pts = Vec::new();
    for k in 0..6 {
        let phi = 30.0 + 60.0 * k as f64;
        // Opening: two segments parallel to the slot axis, from the bore to r1.
        let b_lo = g.add_point(pol(rb, phi - ab).x, pol(rb, phi - ab).y);
        let b_hi = g.add_point(pol(rb, phi + ab).x, pol(rb, phi + ab).y);
        let q_lo = g.add_point(pol(r1, phi - a1).x, pol(r1, phi - a1).y);
        let q_hi = g.add_point(pol(r1, phi + a1).x, pol(r1, phi + a1).y);
        g.add_segment(b_lo, q_lo, t_open);
        g.add_segment(b_hi, q_hi, t_open);
        // Coil sector.
        let c1 = g.add_point(pol(r1, phi - 12.0).x, pol(r1, phi - 12.0).y);
        let c2 = g.add_point(pol(r1, phi + 12.0).x, pol(r1, phi + 12.0).y);
        let c3 = g.add_point(pol(r2, phi + 12.0).x, pol(r2, phi + 12.0).y);
        let c4 = g.add_point(pol(r2, phi - 12.0).x, pol(r2, phi - 12.0).y);
        g.add_arc(c1, q_lo, 12.0 - a1, t_slot);
        g.add_arc(q_lo, q_hi, 2.0 * a1, t_slot);
        g.add_arc(q_hi, c2, 12.0 - a1, t_slot);
        g.add_segment(c2, c3, t_slot);
        g.add_arc(c3, c4, -24.0, t_slot);
        g.add_segment(c4, c1, t_slot);
        bore_pts.push((b_lo, b_hi));
        let name = ["A+", "C-", "B+", "A-", "C+", "B-"][k];
        let seed = pol(13.5 * mm, phi);
        g.add_label(&format!("coil_{name}"), seed, 0.5 * mm * s);
    }
    // Bore arcs between the openings (iron / air-gap interface).
    for k in 0..6 {
        let from = bore_pts[k].1;
        let to = bore_pts[(k + 1) % 6].0;
        let ab2 = (half_w / rb).asin().to_degrees();
        g.add_arc(from, to, 60.0 - 2.0 * ab2, t_bore);
    }
    g.add_label("magnet", Vec2::zeros(), 0.5 * mm * s);
    g.add_label("airgap", Vec2::new(8.5 * mm, 0.0), 0.25 * mm * s);
    g.add_label("stator", Vec2::new(18.0 * mm, 0.0), 0.5 * mm * s);
    g.add_label("air", Vec2::new(0.5 * r_out, 0.1 * r_out), 20.0 * mm * s);
    g
}

/// Region of a point in the [`motor`] model, from the exact geometry.
pub fn motor_region(p: Vec2, r_out: f64) -> Option<String> {
    let mm = 1e-3;
    let r = p.norm();
    let deg = p.y.atan2(p.x).to_degrees();
    if r > r_out {
        return None;
    }
    if r < 8.0 * mm {
        return Some("magnet".into());
    }
    if r > 20.0 * mm {
        return Some("air".into());
    }
    for k in 0..6 {
        let phi = 30.0 + 60.0 * k as f64;
        let mut d = deg - phi;
        while d > 180.0 {
            d -= 360.0;
        }
        while d < -180.0 {
            d += 360.0;
        }
        if (11.0 * mm..16.0 * mm).contains(&r) && d.abs() < 12.0 {
            let name = ["A+", "C-", "B+", "A-", "C+", "B-"][k];
            return Some(format!("coil_{name}"));
        }
        // Opening: offset from the slot axis.
        let (c, s) = (phi.to_radians().cos(), phi.to_radians().sin());
        let along = p.x * c + p.y * s;
        let across = -p.x * s + p.y * c;
        if across.abs() < 0.75 * mm && along > 0.0 && r < 11.0 * mm && r > 8.9 * mm {
            return Some("airgap".into());
        }
    }
    if r < 9.0 * mm {
        return Some("airgap".into());
    }
    Some("stator".into())
}

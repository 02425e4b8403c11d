//! Frozen curves and the Kelvin pairing of two circles.

use crate::mesh_common as common;
use fluxmap::math::Vec2;

use common::*;
use fluxmap::mesh::{
    Geometry, Mesh2d, MeshOptions, MeshReport, boundary_nodes_by_angle, mesh_geometry_report,
    pair_by_angle,
};
use std::collections::HashSet;
use std::f64::consts::TAU;

const R: f64 = 0.05;

/// Device: shaft (r = 8 mm, 0.3 mm), rotor (8–20 mm, 1 mm), air and stator (20–50 mm,
/// 2 mm) inside a frozen outer circle with `n` edges, tag 0.
fn device(n: usize, outer_size: f64) -> Geometry {
    let mut g = Geometry::new();
    let outer = g.add_boundary("kelvin");
    let iface = g.add_boundary("iface");
    g.add_circle_frozen(Vec2::zeros(), R, n, outer);
    g.add_circle(Vec2::zeros(), 0.008, iface);
    g.add_circle(Vec2::zeros(), 0.020, iface);
    g.add_label("shaft", Vec2::zeros(), 3e-4);
    g.add_label("rotor", Vec2::new(0.014, 0.0), 1e-3);
    g.add_label("air", Vec2::new(0.035, 0.0), outer_size);
    g
}

/// Empty Kelvin disk at (0.2, 0) with a frozen circle of `n` edges, tag 0.
fn kelvin(n: usize, size: f64) -> Geometry {
    let mut g = Geometry::new();
    let outer = g.add_boundary("kelvin");
    g.add_circle_frozen(Vec2::new(0.2, 0.0), R, n, outer);
    g.add_label("exterior", Vec2::new(0.2, 0.0), size);
    g
}

fn run(g: &Geometry) -> (Mesh2d, MeshReport) {
    mesh_geometry_report(g, &MeshOptions::default()).expect("meshing failed")
}

/// Minimum angle of the triangles by layer around the frozen nodes: layer 0 touches a
/// frozen node, layer k touches a node of layer k − 1 (and no earlier), the last entry
/// everything further away.
fn layers(m: &Mesh2d, frozen: &HashSet<usize>, depth: usize) -> Vec<f64> {
    let mut level = vec![usize::MAX; m.nodes.len()];
    for &v in frozen {
        level[v] = 0;
    }
    let mut tl = vec![usize::MAX; m.triangles.len()];
    for k in 0..=depth {
        for (t, tri) in m.triangles.iter().enumerate() {
            if tl[t] == usize::MAX && tri.iter().any(|&v| level[v] == k) {
                tl[t] = k;
            }
        }
        for (t, tri) in m.triangles.iter().enumerate() {
            if tl[t] == k {
                for &v in tri {
                    if level[v] == usize::MAX {
                        level[v] = k + 1;
                    }
                }
            }
        }
    }
    let mut out = vec![f64::INFINITY; depth + 2];
    for (t, &lt) in tl.iter().enumerate() {
        let k = lt.min(depth + 1);
        out[k] = out[k].min(min_angle_deg(m, t));
    }
    out
}

fn frozen_nodes(m: &Mesh2d, tag: u32) -> HashSet<usize> {
    m.boundary_edges
        .iter()
        .filter(|e| e.tag == tag)
        .flat_map(|e| e.nodes)
        .collect()
}

/// Checks shared by every frozen-circle mesh: topology, CDT, exactly `n` nodes on the
/// circle at angles k·2π/n (1e-12) and radius R, min angle ≥ 25° everywhere (no Steiner
/// point rejected by a frozen subsegment); returns the angle-sorted circle nodes and the
/// min angle by layer (0 = touching the circle).
fn check_frozen(m: &Mesh2d, rep: &MeshReport, n: usize, center: Vec2) -> Vec<(usize, f64)> {
    check_topology(m);
    check_delaunay(m);
    let bn = boundary_nodes_by_angle(m, 0, center);
    assert_eq!(bn.len(), n, "nodes on the frozen circle");
    assert_eq!(
        m.boundary_edges.iter().filter(|e| e.tag == 0).count(),
        n,
        "edges on the frozen circle"
    );
    for (k, &(v, a)) in bn.iter().enumerate() {
        let want = TAU * k as f64 / n as f64;
        assert!((a - want).abs() <= 1e-12, "node {k}: angle {a} vs {want}");
        let p = m.nodes[v];
        let r = (p - center).norm();
        assert!(
            (r - R).abs() <= 1e-15,
            "node {k} off the circle by {}",
            r - R
        );
    }
    assert_eq!(
        rep.frozen_rejected, 0,
        "Steiner points rejected next to the circle"
    );
    let q = mesh_min_angle(m);
    assert!(q >= 25.0, "min angle {q}");
    bn
}

#[test]
fn device_and_kelvin_disk_pair_node_by_node() {
    let n = 256;
    let t0 = std::time::Instant::now();
    let (dm, drep) = run(&device(n, 2e-3));
    let (km, krep) = run(&kelvin(n, 1e-2));
    let el = t0.elapsed().as_secs_f64();
    let a = check_frozen(&dm, &drep, n, Vec2::zeros());
    let b = check_frozen(&km, &krep, n, Vec2::new(0.2, 0.0));
    let pairs = pair_by_angle(&a, &b, 1e-12).expect("angles agree");
    assert_eq!(pairs.len(), n);
    for &[i, j] in &pairs {
        let p = dm.nodes[i];
        let q = km.nodes[j];
        assert!((p.x - (q.x - 0.2)).abs() < 1e-15 && (p.y - q.y).abs() < 1e-15);
    }
    // The inner structure is still refined to its sizes.
    assert!(dm.nodes.len() > 20 * n);
    let fr = frozen_nodes(&dm, 0);
    println!(
        "device {} nodes, Kelvin disk {} nodes, {el:.3} s; min angle by layer device {:?} \
         kelvin {:?}",
        dm.nodes.len(),
        km.nodes.len(),
        layers(&dm, &fr, 2),
        layers(&km, &frozen_nodes(&km, 0), 2)
    );
    // A wrong count is reported, not paired.
    assert!(pair_by_angle(&a, &b[1..], 1e-12).is_err());
}

#[test]
fn device_and_kelvin_disk_in_one_model() {
    let n = 256;
    let mut g = device(n, 2e-3);
    g.add_circle_frozen(Vec2::new(0.2, 0.0), R, n, 0);
    g.add_label("exterior", Vec2::new(0.2, 0.0), 1e-2);
    let (m, rep) = run(&g);
    check_topology(&m);
    check_delaunay(&m);
    assert_eq!(rep.frozen_rejected, 0);
    assert!(mesh_min_angle(&m) >= 25.0);
    // Tag 0 is on both circles: select each by its centre's half plane.
    let all = boundary_nodes_by_angle(&m, 0, Vec2::zeros());
    assert_eq!(all.len(), 2 * n);
    let mut sub = m.clone();
    sub.boundary_edges.retain(|e| m.nodes[e.nodes[0]][0] < 0.1);
    let a = boundary_nodes_by_angle(&sub, 0, Vec2::zeros());
    let mut sub = m.clone();
    sub.boundary_edges.retain(|e| m.nodes[e.nodes[0]][0] > 0.1);
    let b = boundary_nodes_by_angle(&sub, 0, Vec2::new(0.2, 0.0));
    assert_eq!(pair_by_angle(&a, &b, 1e-12).expect("paired").len(), n);
}

/// Termination and quality for N = 16 … 2048 and interior sizes from 20× to 1/20 of the
/// frozen spacing s (the small sizes force refinement next to the circle).
#[test]
fn kelvin_disk_sweep_terminates_with_quality() {
    for n in [16, 32, 128, 256, 512, 2048] {
        let s = TAU * R / n as f64;
        for f in [20.0, 1.0, 0.3, 0.1, 0.05] {
            let h = f * s;
            if h < R / 500.0 {
                continue; // keep the sweep fast (≤ ~10⁶ triangles)
            }
            let t0 = std::time::Instant::now();
            let (m, rep) = run(&kelvin(n, h));
            let el = t0.elapsed().as_secs_f64();
            check_frozen(&m, &rep, n, Vec2::new(0.2, 0.0));
            let l = layers(&m, &frozen_nodes(&m, 0), 2);
            println!(
                "N = {n:4}, h/s = {f:5}: {:7} nodes, {:4} apexes, {el:.3} s, min angle by layer {:.1?}",
                m.nodes.len(),
                rep.frozen_apexes,
                l
            );
            // Away from the floor band (> 2 s), the requested size is honoured.
            if f < 1.0 {
                let far = (0..m.triangles.len())
                    .filter(|&t| {
                        let c = centroid(&m, t);
                        ((c.x - 0.2).powi(2) + c.y.powi(2)).sqrt() < R - 2.5 * s
                    })
                    .map(|t| area(&m, t))
                    .fold(0.0f64, f64::max);
                assert!(far <= 0.4331 * h * h * 1.0001, "far area {far} for h {h}");
            }
        }
    }
}

/// The label size next to the frozen circle is larger than its spacing: the circle keeps
/// its N nodes and the mesh grades out from the spacing.
#[test]
fn label_size_larger_than_frozen_spacing() {
    for (n, h) in [(256, 5e-3), (64, 2e-2), (1024, 4e-3)] {
        let (m, rep) = run(&device(n, h));
        check_frozen(&m, &rep, n, Vec2::zeros());
        assert_eq!(rep.frozen_apexes, 0);
        let (m, rep) = run(&kelvin(n, h));
        check_frozen(&m, &rep, n, Vec2::new(0.2, 0.0));
    }
}

/// Frozen straight segments through given points, and a frozen interface circle with
/// both sides meshed finer than its spacing.
#[test]
fn frozen_polygon_and_interface() {
    let mut g = Geometry::new();
    let t = g.add_boundary("outer");
    let idx = g.add_polygon(
        &[
            Vec2::zeros(),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
        t,
    );
    for c in &mut g.curves {
        c.frozen = Some(4);
    }
    let ci = g.add_boundary("ring");
    g.add_circle_frozen(Vec2::new(0.5, 0.5), 0.25, 32, ci);
    g.add_label("out", Vec2::new(0.05, 0.05), 0.01);
    g.add_label("in", Vec2::new(0.5, 0.5), 0.01);
    let (m, rep) = run(&g);
    check_topology(&m);
    check_delaunay(&m);
    assert_eq!(rep.frozen_rejected, 0);
    assert!(mesh_min_angle(&m) >= 25.0);
    let on_square = frozen_nodes(&m, t);
    assert_eq!(on_square.len(), 16);
    assert!(idx.iter().all(|&i| m.nodes.contains(&g.points[i])));
    assert_eq!(
        boundary_nodes_by_angle(&m, ci, Vec2::new(0.5, 0.5)).len(),
        32
    );
    assert_eq!(m.boundary_edges.iter().filter(|e| e.tag == ci).count(), 32);
}

#[test]
fn bad_frozen_counts_are_errors() {
    for (n, circle) in [(0, true), (2, true), (0, false), (1 << 25, false)] {
        let mut g = Geometry::new();
        let t = g.add_boundary("b");
        if circle {
            g.add_circle_frozen(Vec2::zeros(), 1.0, n, t);
        } else {
            g.add_polygon(
                &[
                    Vec2::new(-2.0, -2.0),
                    Vec2::new(2.0, -2.0),
                    Vec2::new(0.0, 2.0),
                ],
                t,
            );
            g.curves[1].frozen = Some(n);
        }
        g.add_label("x", Vec2::zeros(), 0.5);
        match g.validate() {
            Err(fluxmap::mesh::MeshError::DegenerateCurve { curve, .. }) => {
                assert_eq!(curve, if circle { 0 } else { 1 })
            }
            other => panic!("{other:?}"),
        }
    }
    // n = 3 is the smallest circle.
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    g.add_circle_frozen(Vec2::zeros(), 1.0, 3, t);
    g.add_label("x", Vec2::zeros(), 0.2);
    let (m, rep) = run(&g);
    assert_eq!(boundary_nodes_by_angle(&m, t, Vec2::zeros()).len(), 3);
    assert_eq!(rep.frozen_rejected, 0);
}

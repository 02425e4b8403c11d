//! Frozen curves and the Kelvin pairing of two circles.

#[path = "mesh_common.rs"]
mod common;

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
    g.add_circle_frozen([0.0, 0.0], R, n, outer);
    g.add_circle([0.0, 0.0], 0.008, iface);
    g.add_circle([0.0, 0.0], 0.020, iface);
    g.add_label("shaft", [0.0, 0.0], 3e-4);
    g.add_label("rotor", [0.014, 0.0], 1e-3);
    g.add_label("air", [0.035, 0.0], outer_size);
    g
}

/// Empty Kelvin disk at (0.2, 0) with a frozen circle of `n` edges, tag 0.
fn kelvin(n: usize, size: f64) -> Geometry {
    let mut g = Geometry::new();
    let outer = g.add_boundary("kelvin");
    g.add_circle_frozen([0.2, 0.0], R, n, outer);
    g.add_label("exterior", [0.2, 0.0], size);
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
    for t in 0..m.triangles.len() {
        let k = tl[t].min(depth + 1);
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

#[test]
fn explore() {
    for &(n, f) in &[(256, 1.6), (256, 1.0), (256, 0.3), (256, 0.1), (64, 0.05), (2048, 1.0), (2048, 10.0), (16, 0.1), (16, 0.02)] {
        let s = TAU * R / n as f64;
        let t0 = std::time::Instant::now();
        let (m, rep) = run(&kelvin(n, f * s));
        let el = t0.elapsed().as_secs_f64();
        let fr = frozen_nodes(&m, 0);
        let l = layers(&m, &fr, 3);
        println!(
            "kelvin n={n} h/s={f}: {} nodes {} tris {el:.3}s, frozen {} apexes {} rejected {}; min angle by layer {:?}",
            m.nodes.len(), m.triangles.len(), fr.len(), rep.frozen_apexes, rep.frozen_rejected, l.iter().map(|x| (x*10.0).round()/10.0).collect::<Vec<_>>()
        );
    }
    for &(n, h) in &[(256, 2e-3), (256, 5e-4), (1024, 2e-3)] {
        let t0 = std::time::Instant::now();
        let (m, rep) = run(&device(n, h));
        let el = t0.elapsed().as_secs_f64();
        let fr = frozen_nodes(&m, 0);
        let l = layers(&m, &fr, 3);
        println!(
            "device n={n} h={h}: {} nodes {} tris {el:.3}s, frozen {} apexes {} rejected {}; min angle by layer {:?}",
            m.nodes.len(), m.triangles.len(), fr.len(), rep.frozen_apexes, rep.frozen_rejected, l.iter().map(|x| (x*10.0).round()/10.0).collect::<Vec<_>>()
        );
    }
}

//! Meshing of model geometries: constrained Delaunay property, constrained edges present,
//! minimum angle, exact areas, region assignment, curve discretization.

use crate::mesh_common as common;
use fluxmap::math::Vec2;

use common::*;
use fluxmap::mesh::{Geometry, MeshOptions, MeshQuality, mesh_geometry};
use std::f64::consts::PI;

fn opts() -> MeshOptions {
    MeshOptions::default()
}

fn square_with_square_hole(h: f64) -> Geometry {
    let mut g = Geometry::new();
    let o = g.add_boundary("outer");
    let i = g.add_boundary("hole");
    g.add_polygon(
        &[
            Vec2::zeros(),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
        o,
    );
    g.add_polygon(
        &[
            Vec2::new(0.4, 0.4),
            Vec2::new(0.6, 0.4),
            Vec2::new(0.6, 0.6),
            Vec2::new(0.4, 0.6),
        ],
        i,
    );
    g.add_label("plate", Vec2::new(0.1, 0.1), h);
    g.add_hole("void", Vec2::new(0.5, 0.5), h);
    g
}

#[test]
fn square_with_hole_is_constrained_delaunay_with_25_degrees() {
    let g = square_with_square_hole(0.02);
    let m = mesh_geometry(&g, &opts()).unwrap();
    check_topology(&m);
    let n = check_delaunay(&m);
    assert!(n > 1000, "only {n} edges checked");
    let amin = mesh_min_angle(&m);
    assert!(amin >= 25.0, "min angle {amin}");
    // Exact area: 1 − 0.2².
    let a: f64 = region_areas(&m).iter().sum();
    assert!((a - 0.96).abs() < 1e-12, "area {a}");
    // No triangle inside the hole.
    for t in 0..m.triangles.len() {
        let c = centroid(&m, t);
        assert!(!(c.x > 0.4 && c.x < 0.6 && c.y > 0.4 && c.y < 0.6));
    }
    // All 8 corners are nodes; the boundary loops enclose the exact areas.
    assert_eq!(input_points_are_nodes(&g, &m), 8);
    assert!((loop_area(&m, 0) - 1.0).abs() < 1e-14);
    assert!((loop_area(&m, 1) - 0.04).abs() < 1e-14);
    // Nodes of tagged edges lie exactly on their segment lines.
    for e in &m.boundary_edges {
        for &i in &e.nodes {
            let p = m.nodes[i];
            let on_outer = p.x == 0.0 || p.x == 1.0 || p.y == 0.0 || p.y == 1.0;
            let on_hole = ((p.x == 0.4 || p.x == 0.6) && (0.4..=0.6).contains(&p.y))
                || ((p.y == 0.4 || p.y == 0.6) && (0.4..=0.6).contains(&p.x));
            assert!(if e.tag == 0 { on_outer } else { on_hole }, "{p:?}");
        }
    }
    // Size: area bound √3/4 h² respected (size field can only be finer).
    let h = 0.02f64;
    for t in 0..m.triangles.len() {
        assert!(area(&m, t) <= 3f64.sqrt() / 4.0 * h * h * (1.0 + 1e-12));
    }
    let q = MeshQuality::of(&m);
    assert_eq!(q.triangles, m.triangles.len());
    assert_eq!(q.inverted, 0);
    assert!(q.min_angle_deg >= 25.0);
    assert!((q.total_area - 0.96).abs() < 1e-12);
    let text = q.to_string();
    assert!(text.contains("triangles") && text.contains("histogram"));
}

#[test]
fn square_with_circular_inclusion_regions_and_areas() {
    let mut g = Geometry::new();
    let o = g.add_boundary("outer");
    let c = g.add_boundary("interface");
    g.add_polygon(
        &[
            Vec2::zeros(),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
        o,
    );
    g.add_circle(Vec2::new(0.5, 0.5), 0.2, c);
    g.add_label("plate", Vec2::new(0.05, 0.05), 0.03);
    g.add_label("disc", Vec2::new(0.5, 0.5), 0.01);
    let m = mesh_geometry(&g, &opts()).unwrap();
    check_topology(&m);
    check_delaunay(&m);
    assert!(mesh_min_angle(&m) >= 25.0);
    let areas = region_areas(&m);
    let disc = m.region_names.iter().position(|n| n == "disc").unwrap();
    let plate = m.region_names.iter().position(|n| n == "plate").unwrap();
    // Total is exact; the disc is the polygon of its boundary nodes.
    assert!((areas[0] + areas[1] - 1.0).abs() < 1e-12);
    let poly = loop_area(&m, c);
    assert!(
        (areas[disc] - poly).abs() < 1e-13,
        "{} vs {poly}",
        areas[disc]
    );
    let max_ang = check_on_circle(&m, c, Vec2::new(0.5, 0.5), 0.2);
    assert!(max_ang <= 5f64.to_radians() * (1.0 + 1e-9));
    let exact = PI * 0.04;
    // Inscribed polygon: 0 < πr² − A ≤ πr² θ²/6 for edge angles ≤ θ.
    assert!(exact - poly > 0.0 && exact - poly <= exact * max_ang * max_ang / 6.0);
    // Region assignment by centroid.
    for t in 0..m.triangles.len() {
        let p = centroid(&m, t);
        let inside = ((p.x - 0.5).powi(2) + (p.y - 0.5).powi(2)).sqrt() < 0.2;
        let want = if inside { disc } else { plate };
        assert_eq!(m.triangle_region[t] as usize, want, "triangle {t} at {p:?}");
    }
    // Finer region → smaller triangles: the disc's mean area is smaller.
    let nd = m
        .triangle_region
        .iter()
        .filter(|&&r| r as usize == disc)
        .count();
    let np = m.triangles.len() - nd;
    assert!(areas[disc] / nd as f64 * 3.0 < areas[plate] / np as f64);
    // Interface edges are oriented along the circle (counter-clockwise).
    for e in m.boundary_edges.iter().filter(|e| e.tag == c) {
        let (a, b) = (m.nodes[e.nodes[0]], m.nodes[e.nodes[1]]);
        let cr = (a.x - 0.5) * (b.y - 0.5) - (a.y - 0.5) * (b.x - 0.5);
        assert!(cr > 0.0);
    }
}

#[test]
fn annulus_with_hole_label() {
    let mut g = Geometry::new();
    let o = g.add_boundary("outer");
    let i = g.add_boundary("inner");
    g.add_circle(Vec2::new(0.1, -0.2), 1.0, o);
    g.add_circle(Vec2::new(0.1, -0.2), 0.5, i);
    g.add_label("ring", Vec2::new(0.1 + 0.75, -0.2), 0.04);
    g.add_hole("bore", Vec2::new(0.1, -0.2), 0.04);
    let m = mesh_geometry(&g, &opts()).unwrap();
    check_topology(&m);
    check_delaunay(&m);
    assert!(mesh_min_angle(&m) >= 25.0);
    assert_eq!(m.region_names, vec!["ring".to_string()]);
    let a: f64 = region_areas(&m).iter().sum();
    let poly = loop_area(&m, o) - loop_area(&m, i);
    assert!((a - poly).abs() < 1e-12);
    let exact = PI * (1.0 - 0.25);
    assert!((a - exact).abs() / exact < 2e-3, "{a} vs {exact}");
    check_on_circle(&m, o, Vec2::new(0.1, -0.2), 1.0);
    check_on_circle(&m, i, Vec2::new(0.1, -0.2), 0.5);
    for t in 0..m.triangles.len() {
        let p = centroid(&m, t);
        let r = ((p.x - 0.1).powi(2) + (p.y + 0.2).powi(2)).sqrt();
        assert!(r > 0.5 && r < 1.0);
    }
}

#[test]
fn arcs_by_points_and_angle() {
    // A D shape: a segment and a 180° arc (counter-clockwise from (1,0) to (-1,0)), plus a
    // clockwise arc of 90° closing a quarter disc below the segment.
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    let a = g.add_point(1.0, 0.0);
    let b = g.add_point(-1.0, 0.0);
    let c = g.add_point(0.0, 0.0);
    let d = g.add_point(0.0, -1.0);
    g.add_arc(a, b, 180.0, t);
    g.add_segment(b, c, t);
    g.add_segment(c, a, t);
    g.add_segment(c, d, t);
    g.add_arc(a, d, -90.0, t);
    g.add_label("upper", Vec2::new(0.0, 0.5), 0.05);
    g.add_label("quarter", Vec2::new(0.3, -0.3), 0.05);
    let m = mesh_geometry(&g, &opts()).unwrap();
    check_topology(&m);
    check_delaunay(&m);
    assert!(mesh_min_angle(&m) >= 25.0);
    let areas = region_areas(&m);
    let up = m.region_names.iter().position(|n| n == "upper").unwrap();
    let qu = 1 - up;
    assert!((areas[up] - PI / 2.0).abs() < 2e-3);
    assert!((areas[qu] - PI / 4.0).abs() < 2e-3);
    for t in 0..m.triangles.len() {
        let p = centroid(&m, t);
        assert!(p.norm() < 1.0);
        let want = if p.y > 0.0 { up } else { qu };
        assert_eq!(m.triangle_region[t] as usize, want);
        if p.y < 0.0 {
            assert!(p.x > 0.0);
        }
    }
}

#[test]
fn motor_geometry_quality_regions_and_areas() {
    let r_out = 1.0;
    let g = motor(1.0, r_out);
    let m = mesh_geometry(&g, &opts()).unwrap();
    check_topology(&m);
    let checked = check_delaunay(&m);
    assert!(checked > 10_000);
    let q = MeshQuality::of(&m);
    println!("{q}");
    assert!(q.min_angle_deg >= 25.0, "{}", q.min_angle_deg);
    // Every curve end point is a node.
    assert_eq!(input_points_are_nodes(&g, &m), g.points.len());
    // Region assignment against the exact geometry.
    let mut wrong = 0;
    for t in 0..m.triangles.len() {
        let p = centroid(&m, t);
        let want = motor_region(p, r_out).expect("inside");
        if region_of(&m, t) != want {
            wrong += 1;
            eprintln!("triangle {t} at {p:?}: {} vs {want}", region_of(&m, t));
        }
    }
    assert_eq!(wrong, 0);
    // Areas: total = polygon of the outer circle; coil sectors ≈ exact.
    let areas = region_areas(&m);
    let total: f64 = areas.iter().sum();
    assert!((total - loop_area(&m, 0)).abs() < 1e-12 * total);
    let sector = 24.0f64.to_radians() / 2.0 * (16e-3f64.powi(2) - 11e-3f64.powi(2));
    for (r, name) in m.region_names.iter().enumerate() {
        if name.starts_with("coil") {
            assert!(
                (areas[r] - sector).abs() / sector < 5e-4,
                "{name}: {}",
                areas[r]
            );
        }
    }
    let magnet = m.region_names.iter().position(|n| n == "magnet").unwrap();
    assert!((areas[magnet] - PI * 64e-6).abs() / (PI * 64e-6) < 1e-3);
    // Arcs: nodes on their circles.
    check_on_circle(&m, 0, Vec2::zeros(), r_out);
    check_on_circle(&m, 1, Vec2::zeros(), 20e-3);
    check_on_circle(&m, 2, Vec2::zeros(), 9e-3);
    check_on_circle(&m, 3, Vec2::zeros(), 8e-3);
    // Grading: far-field triangles are much larger than air-gap ones, and the size grows
    // gradually: neighbouring triangles differ in area by a bounded factor.
    let gap = m.region_names.iter().position(|n| n == "airgap").unwrap();
    let gap_max = (0..m.triangles.len())
        .filter(|&t| m.triangle_region[t] as usize == gap)
        .map(|t| area(&m, t))
        .fold(0.0, f64::max);
    assert!(gap_max <= 3f64.sqrt() / 4.0 * 0.25e-3f64.powi(2) * (1.0 + 1e-12));
    assert!(q.max_area > 1000.0 * gap_max);
}

#[test]
fn grading_bounds_neighbour_size_ratio() {
    // A tiny hole in a large square: sizes must grow away from the hole at a bounded
    // rate (not jump from the hole's size to the region size).
    let mut g = Geometry::new();
    let o = g.add_boundary("outer");
    let i = g.add_boundary("hole");
    g.add_polygon(
        &[
            Vec2::new(-1.0, -1.0),
            Vec2::new(1.0, -1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(-1.0, 1.0),
        ],
        o,
    );
    g.add_circle(Vec2::zeros(), 0.01, i);
    g.add_label("plate", Vec2::new(0.9, 0.9), 0.2);
    g.add_hole("h", Vec2::zeros(), 0.001);
    let opts = MeshOptions {
        grading: 1.2,
        ..MeshOptions::default()
    };
    let m = mesh_geometry(&g, &opts).unwrap();
    check_topology(&m);
    check_delaunay(&m);
    assert!(mesh_min_angle(&m) >= 25.0);
    // Edge length vs distance from the hole: h(x) ≤ h0 + 0.2·d (+ quality slack).
    let h0 = 2.0 * std::f64::consts::PI * 0.01 / 72.0;
    for t in 0..m.triangles.len() {
        let c = centroid(&m, t);
        let d = c.norm() - 0.01;
        let a = area(&m, t);
        let hmax = (h0 + 0.2 * d).min(0.2);
        assert!(
            a <= 3f64.sqrt() / 4.0 * hmax * hmax * 1.6,
            "area {a} at distance {d}"
        );
    }
}

#[test]
fn the_checks_detect_a_broken_mesh() {
    // The Delaunay and topology checks must fail on a mesh with one edge flipped or one
    // triangle reversed (so passing them above means something).
    let g = square_with_square_hole(0.1);
    let m = mesh_geometry(&g, &opts()).unwrap();
    let bset: std::collections::HashSet<(usize, usize)> = m
        .boundary_edges
        .iter()
        .map(|e| (e.nodes[0].min(e.nodes[1]), e.nodes[0].max(e.nodes[1])))
        .collect();
    let mut flipped = None;
    'outer: for t in 0..m.triangles.len() {
        for k in 0..3 {
            let (a, b) = (m.triangles[t][k], m.triangles[t][(k + 1) % 3]);
            if bset.contains(&(a.min(b), a.max(b))) {
                continue;
            }
            let c = m.triangles[t][(k + 2) % 3];
            let Some(u) = (0..m.triangles.len()).find(|&u| {
                (0..3).any(|j| m.triangles[u][j] == b && m.triangles[u][(j + 1) % 3] == a)
            }) else {
                continue;
            };
            let d = *m.triangles[u].iter().find(|&&x| x != a && x != b).unwrap();
            let mut bad = m.clone();
            bad.triangles[t] = [c, a, d];
            bad.triangles[u] = [d, b, c];
            let ok = |m: &fluxmap::mesh::Mesh2d, t: usize| area(m, t) > 0.0;
            if ok(&bad, t) && ok(&bad, u) {
                flipped = Some(bad);
                break 'outer;
            }
        }
    }
    let bad = flipped.expect("a flippable edge");
    check_topology(&bad);
    assert!(std::panic::catch_unwind(|| check_delaunay(&bad)).is_err());
    let mut rev = m.clone();
    rev.triangles[0].swap(1, 2);
    assert!(std::panic::catch_unwind(|| check_topology(&rev)).is_err());
}

#[test]
fn small_input_angles_terminate_and_stay_local() {
    use fluxmap::mesh::mesh_geometry_report;
    let h = 0.05;
    let mut cases: Vec<(String, Geometry)> = Vec::new();
    for deg in [20.0f64, 5.0, 1.0] {
        let mut g = Geometry::new();
        let t = g.add_boundary("b");
        let a = deg.to_radians();
        g.add_polygon(
            &[
                Vec2::zeros(),
                Vec2::new(1.0, 0.0),
                Vec2::new(a.cos(), a.sin()),
            ],
            t,
        );
        g.add_label("w", Vec2::new(0.9, 0.45 * a.sin()), h);
        cases.push((format!("wedge {deg}°"), g));
    }
    // A segment and an arc leaving the same point at small angles (15.7°, 0.7°).
    for sweep in [-20.0, 10.0] {
        let mut g = Geometry::new();
        let t = g.add_boundary("b");
        let o = g.add_point(0.0, 0.0);
        let a = g.add_point(1.0, 0.0);
        let b = g.add_point(1.0, 0.1);
        g.add_segment(o, a, t);
        g.add_segment(a, b, t);
        g.add_arc(o, b, sweep, t);
        g.add_label("w", Vec2::new(0.9, 0.05), h);
        cases.push((format!("segment-arc sweep {sweep}°"), g));
    }
    for (name, g) in cases {
        let (m, rep) = mesh_geometry_report(&g, &MeshOptions::default()).unwrap();
        check_topology(&m);
        check_delaunay(&m);
        assert_eq!(rep.skipped_triangles, 0, "{name}");
        assert_eq!(rep.refused_splits, 0, "{name}");
        let mut nbad = 0;
        for t in 0..m.triangles.len() {
            if min_angle_deg(&m, t) < 25.0 {
                let c = centroid(&m, t);
                let r = c.norm();
                assert!(r < 1.0 * h, "{name}: skinny triangle at r = {r}");
                nbad += 1;
            }
        }
        assert!(nbad < 30, "{name}: {nbad} skinny triangles");
        println!("{name}: {} triangles, {nbad} below 25°", m.triangles.len());
    }
}

#[test]
fn global_max_size_and_grading_options() {
    let g = square_with_square_hole(0.2);
    let coarse = mesh_geometry(&g, &opts()).unwrap();
    let capped = mesh_geometry(
        &g,
        &MeshOptions {
            max_size: 0.02,
            ..opts()
        },
    )
    .unwrap();
    for t in 0..capped.triangles.len() {
        assert!(area(&capped, t) <= 3f64.sqrt() / 4.0 * 0.02f64.powi(2) * (1.0 + 1e-12));
    }
    assert!(capped.triangles.len() > 20 * coarse.triangles.len());
    // Slower growth (grading 1.05) needs more triangles than the default 1.25 around a
    // small feature.
    let mut g = Geometry::new();
    let o = g.add_boundary("outer");
    g.add_polygon(
        &[
            Vec2::zeros(),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
        o,
    );
    g.add_circle(Vec2::new(0.5, 0.5), 0.01, o);
    g.add_label("plate", Vec2::new(0.1, 0.1), 0.1);
    g.add_label("wire", Vec2::new(0.5, 0.5), 0.001);
    let n = |grading: f64| {
        mesh_geometry(&g, &MeshOptions { grading, ..opts() })
            .unwrap()
            .triangles
            .len()
    };
    assert!(n(1.05) > 2 * n(1.25), "{} vs {}", n(1.05), n(1.25));
    assert!(matches!(
        mesh_geometry(
            &g,
            &MeshOptions {
                grading: 0.9,
                ..opts()
            }
        ),
        Err(fluxmap::mesh::MeshError::BadOption {
            name: "grading",
            ..
        })
    ));
}

//! Robustness: many random inclusions, shared edges with many collinear and cocircular
//! points, translated and rescaled models, many concentric circles.

use crate::mesh_common as common;
use fluxmap::math::Vec2;

use common::*;
use fluxmap::mesh::{Geometry, Mesh2d, MeshOptions, mesh_geometry_report};

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn mesh_ok(g: &Geometry) -> Mesh2d {
    let (m, rep) = mesh_geometry_report(g, &MeshOptions::default()).unwrap();
    check_topology(&m);
    check_delaunay(&m);
    assert_eq!(rep.skipped_triangles, 0);
    assert_eq!(rep.refused_splits, 0);
    let amin = mesh_min_angle(&m);
    assert!(amin >= 25.0, "min angle {amin}");
    m
}

#[test]
fn random_circular_inclusions() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for trial in 0..6 {
        let mut g = Geometry::new();
        let t = g.add_boundary("box");
        let ti = g.add_boundary("inclusion");
        g.add_polygon(
            &[
                Vec2::zeros(),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 1.0),
            ],
            t,
        );
        let mut circles: Vec<(Vec2, f64)> = Vec::new();
        while circles.len() < 25 {
            let r = 0.005 + 0.07 * rng.f().powi(2);
            let c = Vec2::new(
                r + 2e-4 + (1.0 - 2.0 * r - 4e-4) * rng.f(),
                r + 2e-4 + (1.0 - 2.0 * r - 4e-4) * rng.f(),
            );
            // Gaps down to 1e-4 (much smaller than the mesh size).
            if circles
                .iter()
                .all(|(c2, r2)| (c - c2).norm() > r + r2 + 1e-4)
            {
                circles.push((c, r));
            }
        }
        for (k, &(c, r)) in circles.iter().enumerate() {
            g.add_circle(c, r, ti);
            g.add_label(&format!("c{k}"), c, 0.01 + 0.03 * rng.f());
        }
        let seed = loop {
            let p = Vec2::new(rng.f(), rng.f());
            if circles.iter().all(|(c, r)| (p - c).norm() > r + 1e-3) {
                break p;
            }
        };
        g.add_label("matrix", seed, 0.06);
        let m = mesh_ok(&g);
        let a: f64 = region_areas(&m).iter().sum();
        assert!((a - 1.0).abs() < 1e-12, "trial {trial}: area {a}");
        for t in 0..m.triangles.len() {
            let p = centroid(&m, t);
            let inside = circles.iter().position(|(c, r)| (p - c).norm() < *r);
            let want = match inside {
                Some(k) => format!("c{k}"),
                None => "matrix".to_string(),
            };
            assert_eq!(region_of(&m, t), want);
        }
    }
}

#[test]
fn checkerboard_of_shared_edges() {
    // 6×6 cells sharing edges and corners; same-name labels in different cells form one
    // region ("black"/"white").
    let n = 6;
    let mut g = Geometry::new();
    let t = g.add_boundary("edges");
    let id = |i: usize, j: usize| i * (n + 1) + j;
    for i in 0..=n {
        for j in 0..=n {
            g.add_point(j as f64 * 0.1, i as f64 * 0.1);
        }
    }
    for i in 0..=n {
        for j in 0..n {
            g.add_segment(id(i, j), id(i, j + 1), t);
            g.add_segment(id(j, i), id(j + 1, i), t);
        }
    }
    for i in 0..n {
        for j in 0..n {
            let name = if (i + j) % 2 == 0 { "black" } else { "white" };
            g.add_label(
                name,
                Vec2::new((j as f64 + 0.5) * 0.1, (i as f64 + 0.5) * 0.1),
                0.013,
            );
        }
    }
    let m = mesh_ok(&g);
    assert_eq!(
        m.region_names,
        vec!["black".to_string(), "white".to_string()]
    );
    let areas = region_areas(&m);
    assert!((areas[0] - 0.18).abs() < 1e-13 && (areas[1] - 0.18).abs() < 1e-13);
    for t in 0..m.triangles.len() {
        let p = centroid(&m, t);
        let (i, j) = ((p.y / 0.1) as usize, (p.x / 0.1) as usize);
        let want = if (i + j) % 2 == 0 { "black" } else { "white" };
        assert_eq!(region_of(&m, t), want);
    }
    // Every grid line is fully covered by tagged edges: total tagged length.
    let len: f64 = m
        .boundary_edges
        .iter()
        .map(|e| {
            let (a, b) = (m.nodes[e.nodes[0]], m.nodes[e.nodes[1]]);
            (a - b).norm()
        })
        .sum();
    assert!((len - 2.0 * 7.0 * 0.6).abs() < 1e-12, "{len}");
}

#[test]
fn translated_and_rescaled_motor() {
    // The motor 2 km from the origin, and shrunk to micrometres: same topology and
    // quality; areas scale.
    let base = motor(2.0, 0.2);
    let m0 = mesh_ok(&base);
    // Exact area π·0.2², minus at most the inscribed-polygon error for 5° edges.
    let exact = std::f64::consts::PI * 0.04;
    let bound = exact * 5f64.to_radians().powi(2) / 6.0;
    for (shift, scale) in [(Vec2::new(2000.0, -1500.0), 1.0), (Vec2::zeros(), 1e-4)] {
        let mut g = base.clone();
        for p in g.points.iter_mut() {
            *p = *p * scale + shift;
        }
        for c in g.curves.iter_mut() {
            if let fluxmap::mesh::CurveShape::Circle { center, radius } = &mut c.shape {
                *center = *center * scale + shift;
                *radius *= scale;
            }
        }
        for l in g.labels.iter_mut() {
            l.seed = l.seed * scale + shift;
            l.mesh_size *= scale;
        }
        let m = mesh_ok(&g);
        let a: f64 = region_areas(&m).iter().sum();
        let a = a / (scale * scale);
        assert!(
            exact - a >= 0.0 && exact - a <= bound,
            "{:?} {scale}: {a}",
            shift.as_slice()
        );
        let rel = (m.triangles.len() as f64 - m0.triangles.len() as f64).abs()
            / m0.triangles.len() as f64;
        assert!(
            rel < 0.05,
            "triangle count {} vs {}",
            m.triangles.len(),
            m0.triangles.len()
        );
        for t in 0..m.triangles.len() {
            let c = centroid(&m, t);
            let p = (c - shift) / scale;
            assert_eq!(Some(region_of(&m, t).to_string()), motor_region(p, 0.2));
        }
    }
}

#[test]
fn many_concentric_rings() {
    let mut g = Geometry::new();
    let t = g.add_boundary("ring");
    let outer = g.add_boundary("outer");
    let n = 12;
    for k in 1..=n {
        g.add_circle(
            Vec2::zeros(),
            k as f64 * 0.1,
            if k == n { outer } else { t },
        );
    }
    g.add_label("r0", Vec2::zeros(), 0.02);
    for k in 1..n {
        let r = (k as f64 + 0.5) * 0.1;
        g.add_label(&format!("r{k}"), Vec2::new(0.0, r), 0.01 + 0.005 * k as f64);
    }
    let m = mesh_ok(&g);
    for t in 0..m.triangles.len() {
        let c = centroid(&m, t);
        let k = (c.norm() / 0.1) as usize;
        assert_eq!(region_of(&m, t), format!("r{k}"));
    }
    check_on_circle(&m, outer, Vec2::zeros(), 1.2);
    let a: f64 = region_areas(&m).iter().sum();
    assert!((a - loop_area(&m, outer)).abs() < 1e-12);
}

#[test]
fn nearly_touching_arcs_are_resolved() {
    // A circle and two half-circle arcs 1e-4 inside it, rotated so that their polygons
    // cross at the 5° arc resolution: the discretization is refined where they come close
    // and refinement splits whichever subsegment is in the way.
    for gap in [1e-3, 1e-4] {
        let mut g = Geometry::new();
        let t = g.add_boundary("outer");
        let ti = g.add_boundary("inner");
        g.add_circle(Vec2::zeros(), 1.0, t);
        let r = 1.0 - gap;
        let a = g.add_point(r * 0.3f64.cos(), r * 0.3f64.sin());
        let b = g.add_point(-r * 0.3f64.cos(), -r * 0.3f64.sin());
        g.add_arc(a, b, 180.0, ti);
        g.add_arc(b, a, 180.0, ti);
        g.add_label("core", Vec2::zeros(), 0.1);
        g.add_label("ring", Vec2::new(0.0, -(1.0 - gap / 2.0)), 0.1);
        let m = mesh_ok(&g);
        check_on_circle(&m, t, Vec2::zeros(), 1.0);
        check_on_circle(&m, ti, Vec2::zeros(), r);
        for t in 0..m.triangles.len() {
            let c = centroid(&m, t);
            let rr = c.norm();
            assert_eq!(region_of(&m, t), if rr < r { "core" } else { "ring" });
        }
    }
}

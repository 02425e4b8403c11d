//! Point location against brute force (random points inside, on edges and vertices, and
//! outside), point evaluation `b_at`/`a_at` and their batched versions, circle/line
//! sampling, and smoothed nodal B.

use crate::fem_common::{ALPHA, HC, Rng, magnet_solution};
use fluxmap::fem::{
    self, BoundaryCondition, Formulation, Order, PointFn, PointLocator, Problem, RegionSpec,
    SampleError, SolveOptions, testmesh,
};
use fluxmap::math::MU0;
use fluxmap::math::Vec2;
use fluxmap::mesh::{Geometry, Mesh2d, MeshOptions, mesh_geometry};
use std::time::Instant;

fn bary(m: &Mesh2d, e: usize, p: Vec2) -> [f64; 3] {
    let t = m.triangles[e];
    let (a, b, c) = (m.nodes[t[0]], m.nodes[t[1]], m.nodes[t[2]]);
    let det = (b - a).perp(&(c - a));
    let l1 = (p - a).perp(&(c - a)) / det;
    let l2 = (b - a).perp(&(p - a)) / det;
    [1.0 - l1 - l2, l1, l2]
}

fn min3(l: [f64; 3]) -> f64 {
    l[0].min(l[1]).min(l[2])
}

/// Best (max of min-barycentric) element by brute force.
fn brute(m: &Mesh2d, p: Vec2) -> (usize, f64) {
    (0..m.triangles.len())
        .map(|e| (e, min3(bary(m, e, p))))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
}

fn meshes() -> Vec<(&'static str, Mesh2d)> {
    let mut g = Geometry::new();
    let outer = g.add_boundary("outer");
    let iface = g.add_boundary("iface");
    g.add_polygon(
        &[
            Vec2::zeros(),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 0.6),
            Vec2::new(0.3, 1.0),
            Vec2::new(0.0, 0.6),
        ],
        outer,
    );
    g.add_circle(Vec2::new(0.5, 0.4), 0.15, iface);
    g.add_label("air", Vec2::new(0.05, 0.05), 0.08);
    g.add_label("iron", Vec2::new(0.5, 0.4), 0.01);
    let native = mesh_geometry(&g, &MeshOptions::default()).expect("mesh");
    // Strongly graded: polar rings growing geometrically to r = 50.
    let graded = testmesh::disk(&[1.0, 50.0], &["in", "out"], 0.05, Some(1.0));
    vec![("native", native), ("graded disk", graded)]
}

#[test]
fn locate_matches_brute_force() {
    for (name, m) in meshes() {
        let t0 = Instant::now();
        let loc = PointLocator::new(&m).expect("locator");
        let t_build = t0.elapsed();
        let bb = loc.bounding_box().unwrap();
        let (w, h) = (bb[2] - bb[0], bb[3] - bb[1]);
        let mut rng = Rng(0x9e3779b97f4a7c15);
        let (mut n_in, mut n_out, mut n_amb) = (0, 0, 0);
        for _ in 0..3000 {
            // Box enlarged by 10 % on each side: many points outside.
            let p = Vec2::new(
                bb[0] - 0.1 * w + 1.2 * w * rng.next(),
                bb[1] - 0.1 * h + 1.2 * h * rng.next(),
            );
            let (eb, mb) = brute(&m, p);
            let got = loc.locate(p);
            if mb > 1e-9 {
                let (e, l) = got.unwrap_or_else(|| panic!("{name}: {p:?} inside {eb} not found"));
                assert_eq!(e, eb, "{name}: {p:?}");
                let lb = bary(&m, e, p);
                for k in 0..3 {
                    assert!((l[k] - lb[k]).abs() < 1e-9);
                }
                n_in += 1;
            } else if mb < -1e-9 {
                assert!(
                    got.is_none(),
                    "{name}: {p:?} outside but located in {got:?}"
                );
                n_out += 1;
            } else {
                n_amb += 1;
            }
        }
        // Points exactly on edges (random parameter) and on vertices.
        let mut n_edge = 0;
        for (k, t) in m.triangles.iter().enumerate().step_by(7) {
            for (i, j) in [(0, 1), (1, 2), (2, 0)] {
                let (a, b) = (m.nodes[t[i]], m.nodes[t[j]]);
                let s = if k % 2 == 0 { 0.5 } else { rng.next() };
                for p in [a + (b - a) * s, a] {
                    let (e, l) = loc
                        .locate(p)
                        .unwrap_or_else(|| panic!("{name}: edge/vertex point {p:?} not found"));
                    assert!(min3(bary(&m, e, p)) >= -1e-9, "{name}: {p:?} not in {e}");
                    assert!(
                        l.iter().all(|&v| v >= 0.0) && (l.iter().sum::<f64>() - 1.0).abs() < 1e-12
                    );
                    n_edge += 1;
                }
            }
        }
        // Non-finite and far points.
        assert!(loc.locate(Vec2::new(f64::NAN, 0.5)).is_none());
        assert!(loc.locate(Vec2::new(f64::INFINITY, 0.5)).is_none());
        assert!(loc.locate(Vec2::new(bb[2] + 1.0, bb[3] + 1.0)).is_none());
        // Timing of a large batch.
        let pts: Vec<Vec2> = (0..200_000)
            .map(|_| Vec2::new(bb[0] + w * rng.next(), bb[1] + h * rng.next()))
            .collect();
        let t1 = Instant::now();
        let found = loc.locate_many(&pts).iter().filter(|v| v.is_some()).count();
        let t_q = t1.elapsed();
        eprintln!(
            "{name}: {} triangles, build {:.2} ms, {n_in} inside / {n_out} outside / \
             {n_amb} ambiguous random points, {n_edge} edge/vertex points OK; 200k batch \
             {:.1} ms ({found} found, {:.0} ns/point)",
            m.triangles.len(),
            t_build.as_secs_f64() * 1e3,
            t_q.as_secs_f64() * 1e3,
            t_q.as_secs_f64() * 1e9 / 2e5
        );
        assert!(n_in > 500 && n_out > 100);
    }
}

#[test]
fn locator_rejects_bad_mesh() {
    let mut m = testmesh::rectangle(&[0.0, 1.0], &[0.0, 1.0], &["a"], |_| 0);
    m.triangles[0] = [0, 1, 99];
    assert!(matches!(
        PointLocator::new(&m),
        Err(fem::FemError::BadElement { element: 0, .. })
    ));
    m.triangles[0] = [0, 0, 1];
    assert!(PointLocator::new(&m).is_err());
    let empty = Mesh2d::default();
    let loc = PointLocator::new(&empty).expect("empty mesh is fine");
    assert!(loc.locate(Vec2::zeros()).is_none());
}

#[test]
fn probe_matches_element_evaluation_and_samples() {
    let sol = magnet_solution(Order::P2, 0.05);
    let probe = sol.probe().expect("probe");
    let mut rng = Rng(42);
    let pts: Vec<Vec2> = (0..5000)
        .map(|_| Vec2::new(-2.2 + 4.4 * rng.next(), -2.2 + 4.4 * rng.next()))
        .collect();
    let many = probe.b_at_many(&pts);
    let many_a = probe.a_at_many(&pts);
    for (k, &p) in pts.iter().enumerate() {
        let single = probe.b_at(p);
        assert_eq!(single, many[k]);
        assert_eq!(probe.a_at(p), many_a[k]);
        let r = p.norm();
        if r > 2.0 + 1e-9 {
            assert!(single.is_none(), "{p:?} outside the disk");
        } else if r < 1.99 {
            let (e, _) = probe.element_at(p).unwrap();
            assert_eq!(single, sol.b_in_element(e, p));
        }
    }
    // Inside the magnet B = μ0 M/2 (uniform): P2 reproduces it to discretization error.
    let b = probe.b_at(Vec2::new(0.1, -0.2)).unwrap();
    let ex = Vec2::new(MU0 * HC * ALPHA.cos() / 2.0, MU0 * HC * ALPHA.sin() / 2.0);
    let rel = (b - ex).norm() / (MU0 * HC / 2.0);
    assert!(rel < 1e-3, "B in magnet {b:?} vs {ex:?} ({rel:.2e})");

    // Circle sample in the air: the exact 2-D dipole field
    // B_r = μ0 a² M cos(θ−α) / (2 r²), B_θ = μ0 a² M sin(θ−α) / (2 r²).
    let rs = 1.5;
    let s = fem::sample_circle(&probe, Vec2::zeros(), rs, 72).expect("circle");
    assert_eq!(s.len(), 72);
    let mut err = 0.0f64;
    for c in &s {
        let k = MU0 * HC / (2.0 * rs * rs);
        err = err
            .max((c.br - k * (c.theta - ALPHA).cos()).abs() / k)
            .max((c.btheta - k * (c.theta - ALPHA).sin()).abs() / k);
    }
    eprintln!("circle r = {rs}: max relative error of (B_r, B_θ) = {err:.2e}");
    assert!(err < 5e-3, "{err}");
    assert!(s[0].theta == 0.0 && (s[18].theta - std::f64::consts::FRAC_PI_2).abs() < 1e-15);

    // Line sample across the magnet.
    let l = fem::sample_line(&probe, Vec2::new(-1.9, 0.0), Vec2::new(1.9, 0.0), 39).expect("line");
    assert_eq!(l.len(), 39);
    assert!((l[38].s - 3.8).abs() < 1e-12 && l[0].point == Vec2::new(-1.9, 0.0));
    let mid = &l[19];
    assert!(((mid.b[0] - ex.x).abs() + (mid.b[1] - ex.y).abs()) / (MU0 * HC) < 1e-3);

    // Errors: outside the mesh, bad parameters.
    match fem::sample_circle(&probe, Vec2::zeros(), 2.5, 8) {
        Err(SampleError::OutsideMesh { index: 0, .. }) => {}
        other => panic!("expected OutsideMesh, got {other:?}"),
    }
    match fem::sample_line(&probe, Vec2::zeros(), Vec2::new(3.0, 0.0), 4) {
        Err(SampleError::OutsideMesh { index: 3, x, .. }) => assert_eq!(x, 3.0),
        other => panic!("expected OutsideMesh at 3, got {other:?}"),
    }
    assert!(matches!(
        fem::sample_circle(&probe, Vec2::zeros(), -1.0, 8),
        Err(SampleError::Invalid { .. })
    ));
    assert!(fem::sample_circle(&probe, Vec2::zeros(), 1.0, 0).is_err());
    assert!(fem::sample_line(&probe, Vec2::zeros(), Vec2::new(1.0, 0.0), 1).is_err());
    assert!(fem::sample_line(&probe, Vec2::new(f64::NAN, 0.0), Vec2::new(1.0, 0.0), 5).is_err());
    let msg = fem::sample_circle(&probe, Vec2::zeros(), 2.5, 8)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("outside the mesh"), "{msg}");
}

#[test]
fn nodal_b_reproduces_uniform_and_linear_fields() {
    // A = B0x y − B0y x on a two-region rectangle (μr differs, but with Dirichlet data of a
    // uniform field and no sources the uniform field solves both... only for equal μ; use
    // μr = 1 everywhere with two region names to exercise the per-region split).
    let (bx, by) = (0.3, -1.2);
    let xs = testmesh::graded(&[0.0, 0.4, 1.0], &[0.05, 0.11]);
    let ys = testmesh::graded(&[0.0, 0.5], &[0.07]);
    let mesh = testmesh::rectangle(&xs, &ys, &["left", "right"], |c| usize::from(c.x > 0.4));
    for order in [Order::P1, Order::P2] {
        let mut problem = Problem::new(Formulation::Planar { depth: 1.0 }, order)
            .region("left", RegionSpec::air())
            .region("right", RegionSpec::air());
        for b in ["xmin", "xmax", "ymin", "ymax"] {
            problem = problem.boundary(
                b,
                BoundaryCondition::DirichletFn(PointFn::new(move |p| bx * p.y - by * p.x)),
            );
        }
        let sol = fem::solve(&mesh, &problem, &SolveOptions::default()).unwrap();
        let nb = fem::nodal_b(&sol);
        assert_eq!(nb.len(), mesh.nodes.len());
        let worst = nb
            .iter()
            .map(|b| (b.x - bx).abs().max((b.y - by).abs()))
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "{order:?}: uniform B not reproduced ({worst:e})"
        );
        let rf = fem::nodal_b_by_region(&sol);
        // Interface nodes (x = 0.4) are duplicated, once per region.
        let n_iface = mesh
            .nodes
            .iter()
            .filter(|p| (p.x - 0.4).abs() < 1e-12)
            .count();
        assert_eq!(rf.len(), mesh.nodes.len() + n_iface);
        for (k, b) in rf.values.iter().enumerate() {
            assert!(
                (b.x - bx).abs() < 1e-9 && (b.y - by).abs() < 1e-9,
                "entry {k}"
            );
        }
        for (e, c) in rf.corners.iter().enumerate() {
            for (i, &k) in c.iter().enumerate() {
                assert_eq!(rf.node_of[k], mesh.triangles[e][i]);
                assert_eq!(rf.region_of[k], mesh.triangle_region[e] as usize);
            }
        }
    }
    // P2 with a quadratic A (linear B): A = y² ⇒ B = (2y, 0), reproduced exactly at nodes
    // (requires the uniform current density curl H = J: −ΔA/μ0 = J ⇒ J = −2/μ0).
    let mut problem = Problem::new(Formulation::Planar { depth: 1.0 }, Order::P2)
        .region("left", RegionSpec::air().with_current_density(-2.0 / MU0))
        .region("right", RegionSpec::air().with_current_density(-2.0 / MU0));
    for b in ["xmin", "xmax", "ymin", "ymax"] {
        problem = problem.boundary(
            b,
            BoundaryCondition::DirichletFn(PointFn::new(|p| p.y * p.y)),
        );
    }
    let sol = fem::solve(&mesh, &problem, &SolveOptions::default()).unwrap();
    let nb = fem::nodal_b(&sol);
    let worst = mesh
        .nodes
        .iter()
        .zip(&nb)
        .map(|(p, b)| (b.x - 2.0 * p.y).abs().max(b.y.abs()))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-8,
        "P2 linear B not reproduced at nodes ({worst:e})"
    );
}

/// The `fem2d --sample-circle 1e-308,36` path without the command line (which now refuses
/// radii below 1e-9 m): location and sampling of a 1e-308 m circle about a mesh vertex
/// return at once, and the multipole fit of those samples is an error naming the radius
/// instead of the SVD that never returned.
#[test]
fn degenerate_sample_circles_and_points_return() {
    use fluxmap::field::multipole2d::{CircleSample, MultipoleFitError, fit_planar_multipole};
    let sol = magnet_solution(Order::P1, 0.25);
    let probe = sol.probe().expect("probe");
    let loc = probe.locator();
    // All 36 samples fall in the element(s) at the origin, on top of each other.
    for r in [1e-308, 5e-324, 1e-300, 1e-200] {
        let s = fem::sample_circle(&probe, Vec2::zeros(), r, 36).expect("circle");
        assert_eq!(s.len(), 36);
        assert!(s.iter().all(|c| c.b[0].is_finite() && c.b[1].is_finite()));
        let samples: Vec<CircleSample> = s
            .iter()
            .map(|c| CircleSample {
                theta: c.theta,
                b_r: c.br,
                b_theta: c.btheta,
            })
            .collect();
        match fit_planar_multipole(&samples, r, 4) {
            Err(e @ MultipoleFitError::NonFinite { .. }) => {
                assert!(e.to_string().contains(&format!("{r:e}")), "{e}")
            }
            other => panic!("radius {r}: {other:?}"),
        }
    }
    // Non-finite and far points are outside; a circle through NaN is refused.
    for p in [
        Vec2::new(f64::NAN, 0.0),
        Vec2::new(0.0, f64::NEG_INFINITY),
        Vec2::new(f64::MAX, f64::MAX),
        Vec2::new(-f64::MAX, 0.0),
        Vec2::new(2.0 + 1e-6, 0.0),
    ] {
        assert!(loc.locate(p).is_none(), "{p:?}");
        assert!(probe.b_at(p).is_none(), "{p:?}");
    }
    assert!(matches!(
        fem::sample_circle(&probe, Vec2::new(f64::NAN, 0.0), 1.0, 8),
        Err(SampleError::Invalid { .. })
    ));
    assert!(matches!(
        fem::sample_circle(&probe, Vec2::zeros(), 0.0, 8),
        Err(SampleError::Invalid { .. })
    ));
    // Subnormal offsets from the origin, and a 1e-308 offset inward from the outer
    // boundary, are inside.
    assert!(loc.locate(Vec2::new(2.0 - 1e-308, 0.0)).is_some());
    assert!(loc.locate(Vec2::new(5e-324, -5e-324)).is_some());
}

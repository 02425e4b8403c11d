//! Post-processing timings on ≈10⁶ triangles (ignored by default; run with
//! `cargo test --release --test fem post_perf:: -- --ignored --nocapture --test-threads 1`):
//! locator build, 10⁶ random point queries (batched, parallel) checked against the
//! structured grid's known cell, probe evaluation, nodal smoothing, and the stress-tensor
//! force with each shell weight on a P1 solution.

use crate::fem_common::Rng;
use fluxmap::fem::{
    self, BoundaryCondition, Formulation, Order, PointLocator, Problem, RegionSpec, ShellWeight,
    SolveOptions, StressOptions, testmesh,
};
use fluxmap::math::MU0;
use fluxmap::math::Vec2;
use std::time::Instant;

#[test]
#[ignore]
fn post_timings_1e6_triangles() {
    let n = 708; // 707² cells × 2 ≈ 10⁶ triangles
    let xs: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let inside = |c: Vec2| (c.x - 0.4).abs() < 0.05 && (c.y - 0.55).abs() < 0.05;
    let mesh = testmesh::rectangle(&xs, &xs, &["air", "body"], |c| usize::from(inside(c)));
    let ne = mesh.triangles.len();

    let t = Instant::now();
    let loc = PointLocator::new(&mesh).unwrap();
    let t_build = t.elapsed().as_secs_f64();
    let mut rng = Rng(7);
    let pts: Vec<Vec2> = (0..1_000_000)
        .map(|_| Vec2::new(-0.01 + 1.02 * rng.next(), -0.01 + 1.02 * rng.next()))
        .collect();
    let t = Instant::now();
    let hits = loc.locate_many(&pts);
    let t_q = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let mut serial_found = 0usize;
    for p in &pts[..200_000] {
        serial_found += usize::from(loc.locate(*p).is_some());
    }
    let t_serial = t.elapsed().as_secs_f64() / 2e5;
    // Check: the hit element's cell is the point's cell.
    let h = 1.0 / (n - 1) as f64;
    for (p, hit) in pts.iter().zip(&hits) {
        let outside = p.x < 0.0 || p.x > 1.0 || p.y < 0.0 || p.y > 1.0;
        match hit {
            None => assert!(outside, "{p:?} not found"),
            Some((e, _)) => {
                assert!(!outside);
                let cell = e / 2;
                let (i, j) = (cell % (n - 1), cell / (n - 1));
                let (ci, cj) = ((p.x / h).floor() as usize, (p.y / h).floor() as usize);
                assert!(i.abs_diff(ci.min(n - 2)) <= 1 && j.abs_diff(cj.min(n - 2)) <= 1);
            }
        }
    }
    eprintln!(
        "locator: {ne} triangles, build {:.0} ms; 10⁶ random queries batched {:.0} ms \
         ({:.0} ns/point on the pool), serial {:.0} ns/point ({serial_found} of 2·10⁵ found)",
        t_build * 1e3,
        t_q * 1e3,
        t_q * 1e3,
        t_serial * 1e9
    );

    let mut problem = Problem::new(Formulation::Planar { depth: 1.0 }, Order::P1)
        .region("air", RegionSpec::air())
        .region("body", RegionSpec::air().with_current_density(1e6));
    for b in ["xmin", "xmax", "ymin", "ymax"] {
        problem = problem.boundary(b, BoundaryCondition::Dirichlet(0.0));
    }
    let t = Instant::now();
    let sol = fem::solve(&mesh, &problem, &SolveOptions::default()).unwrap();
    let t_solve = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let probe = sol.probe().unwrap();
    let t_probe = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let b = probe.b_at_many(&pts);
    let t_b = t.elapsed().as_secs_f64();
    assert_eq!(
        b.iter().filter(|v| v.is_some()).count(),
        hits.iter().filter(|v| v.is_some()).count()
    );
    let t = Instant::now();
    let nb = fem::nodal_b(&sol);
    let t_nodal = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let nr = fem::nodal_b_by_region(&sol);
    let t_nodal_r = t.elapsed().as_secs_f64();
    assert_eq!(nb.len(), mesh.nodes.len());
    assert!(nr.len() > mesh.nodes.len());
    eprintln!(
        "P1 solve {t_solve:.2} s; probe build {:.0} ms, B at 10⁶ points {:.0} ms; nodal B {:.0} ms, \
         per region {:.0} ms",
        t_probe * 1e3,
        t_b * 1e3,
        t_nodal * 1e3,
        t_nodal_r * 1e3
    );
    // Off-centre current block in a grounded (A = 0: flux-excluding) square box: the image
    // currents are opposite, so it is pushed away from the nearest walls (+x, −y). Report
    // the force and check the shells agree.
    let i = 1e6 * 0.01;
    let scale = MU0 * i * i / (2.0 * std::f64::consts::PI * 0.1);
    let mut fs = Vec::new();
    for w in [
        ShellWeight::Layers(2),
        ShellWeight::Layers(8),
        ShellWeight::Laplace,
    ] {
        let t = Instant::now();
        let ft = fem::region_force_torque_with(
            &sol,
            &problem,
            &["body"],
            Vec2::new(0.4, 0.55),
            &StressOptions { weight: w },
        )
        .unwrap();
        eprintln!(
            "force {w:?}: F = ({:.6}, {:.6}) N/m, τ = {:.2e} N, {} shell elements, {:.0} ms",
            ft.force.x,
            ft.force.y,
            ft.torque,
            ft.shell_elements,
            t.elapsed().as_secs_f64() * 1e3
        );
        fs.push(ft.force);
    }
    assert!(fs[0][0] > 0.0 && fs[0][1] < 0.0);
    let fm = (fs[0][0] * fs[0][0] + fs[0][1] * fs[0][1]).sqrt();
    assert!(fm > 1e-3 * scale);
    for f in &fs[1..] {
        assert!((f.x - fs[0][0]).abs() + (f.y - fs[0][1]).abs() < 1e-4 * fm);
    }
}

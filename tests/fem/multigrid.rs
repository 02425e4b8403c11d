//! Multigrid-preconditioned CG in the FEM solvers: agreement with the direct Cholesky solve
//! (2-D and 3-D, P1 and P2, linear and nonlinear), iteration counts bounded under
//! refinement for the p-multigrid P2 → P1 → SA hierarchy, automatic choice by size, and
//! non-convergence as an error.

use fluxmap::fem::three;
use fluxmap::fem::three::testmesh::box_mesh;
use fluxmap::fem::{BhCurve, FemError, LinearSolver, Order, SolveOptions, testmesh};
use fluxmap::math::Vec3;
use std::sync::Arc;

fn steel() -> Arc<BhCurve> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/data/steel_bh.csv");
    Arc::new(fluxmap::io::files::bh_table::read_bh_table(&p).expect("steel table"))
}

fn opts(linear_solver: LinearSolver) -> SolveOptions {
    SolveOptions {
        linear_solver,
        ..SolveOptions::default()
    }
}

fn box_problem(order: Order, iron: three::Material) -> three::Problem {
    three::Problem::new(order, "outer")
        .region("inner", iron)
        .region("air", three::Material::Air)
        .applied_field(Vec3::new(0.3, -0.1, 0.2))
}

/// Moment of the inner cube and the solve's report, by `solver`.
fn moment_3d(
    n: usize,
    p: &three::Problem,
    solver: LinearSolver,
) -> (Vec3, fluxmap::fem::NewtonReport) {
    let mesh = box_mesh(n, 1.0, 0.3);
    let mut s = three::MagnetostaticSolver::new(&mesh, p).unwrap();
    let sol = s.solve(&opts(solver)).unwrap();
    (sol.moment(&["inner"]).unwrap(), sol.newton)
}

fn rel_diff(a: Vec3, b: Vec3) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn multigrid_equals_direct_in_3d_for_linear_and_nonlinear_p1_and_p2() {
    for order in [Order::P1, Order::P2] {
        for iron in [
            three::Material::Linear { mu_r: 1000.0 },
            three::Material::Nonlinear(steel()),
        ] {
            let p = box_problem(order, iron);
            // More unknowns than the coarsest level holds, so the cycle has levels.
            let n = if order == Order::P1 { 14 } else { 8 };
            let (m_direct, r_direct) = moment_3d(n, &p, LinearSolver::Direct);
            let (m_mg, r_mg) = moment_3d(n, &p, LinearSolver::MULTIGRID_DEFAULT);
            let d = rel_diff(m_mg, m_direct);
            assert!(d < 1e-8, "{order:?}: multigrid vs direct moment {d:e}");
            assert_eq!(r_direct.linear_solver, Some(LinearSolver::Direct));
            assert_eq!(r_mg.linear_solver, Some(LinearSolver::MULTIGRID_DEFAULT));
            assert!(
                r_mg.factorizations == 0 && r_mg.pcg_iterations > 0,
                "{r_mg:?}"
            );
            assert_eq!(r_mg.linear_residuals.len(), r_mg.iterations);
            assert!(r_mg.linear_residuals.iter().all(|&x| x < 0.5), "{r_mg:?}");
        }
    }
}

#[test]
fn p2_multigrid_iterations_stay_bounded_under_refinement_with_a_high_mu_body() {
    let p = box_problem(Order::P2, three::Material::Linear { mu_r: 1000.0 });
    let its: Vec<usize> = [6, 10, 14]
        .iter()
        .map(|&n| {
            moment_3d(n, &p, LinearSolver::MULTIGRID_DEFAULT)
                .1
                .pcg_iterations
        })
        .collect();
    // 2.3× finer mesh, 12× the unknowns: CG alone would need ≈ 2.3× the iterations.
    assert!(
        its[2] <= 60 && its[2] as f64 <= 1.35 * its[0] as f64,
        "PCG iterations {its:?}"
    );
}

#[test]
fn a_multigrid_solve_that_misses_its_tolerance_is_an_error_naming_iterations_and_residual() {
    let p = box_problem(Order::P2, three::Material::Linear { mu_r: 1000.0 });
    let mesh = box_mesh(8, 1.0, 0.3);
    let mut s = three::MagnetostaticSolver::new(&mesh, &p).unwrap();
    let Err(e) = s.solve(&opts(LinearSolver::Multigrid { max_iterations: 2 })) else {
        panic!("two CG iterations reached 1e-10");
    };
    match &e {
        FemError::IterativeNotConverged {
            iterations,
            residual,
            target,
            ..
        } => assert!(*iterations == 2 && residual > target, "{e}"),
        other => panic!("expected IterativeNotConverged, got {other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("2 iterations") && msg.contains("multigrid"),
        "{msg}"
    );
    let Err(e) = s.solve(&opts(LinearSolver::Multigrid { max_iterations: 0 })) else {
        panic!("max_iterations 0 accepted");
    };
    assert!(matches!(e, FemError::InvalidOption(_)), "{e}");
}

#[test]
fn auto_picks_direct_for_small_linear_and_the_stale_factor_for_small_nonlinear_3d() {
    let p = box_problem(Order::P1, three::Material::Linear { mu_r: 10.0 });
    let (_, r) = moment_3d(6, &p, LinearSolver::Auto);
    assert_eq!(r.linear_solver, Some(LinearSolver::Direct));
    let p = box_problem(Order::P1, three::Material::Nonlinear(steel()));
    let (_, r) = moment_3d(6, &p, LinearSolver::Auto);
    assert_eq!(r.linear_solver, Some(LinearSolver::STALE_PCG_DEFAULT));
}

#[test]
fn multigrid_equals_direct_on_the_nonlinear_2d_e_core_p1_and_p2() {
    let s = [0.02, 0.01, 0.01, 0.01, 0.01, 0.01, 0.02];
    let mesh = testmesh::ecore(&s, &s);
    for order in [Order::P1, Order::P2] {
        let p = testmesh::ecore_problem(order, 2.0, steel());
        let direct = fluxmap::fem::solve(&mesh, &p, &opts(LinearSolver::Direct)).unwrap();
        let mg = fluxmap::fem::solve(&mesh, &p, &opts(LinearSolver::MULTIGRID_DEFAULT)).unwrap();
        let (wd, wm) = (direct.energy(), mg.energy());
        assert!((wd - wm).abs() < 1e-8 * wd, "{order:?}: W {wd} vs {wm}");
        let (ld, lm) = (
            direct.flux_linkage("coil").unwrap(),
            mg.flux_linkage("coil").unwrap(),
        );
        assert!(
            (ld - lm).abs() < 1e-7 * ld.abs(),
            "{order:?}: Λ {ld} vs {lm}"
        );
        assert_eq!(
            mg.newton.linear_solver,
            Some(LinearSolver::MULTIGRID_DEFAULT)
        );
        assert!(mg.newton.pcg_iterations > 0);
    }
}

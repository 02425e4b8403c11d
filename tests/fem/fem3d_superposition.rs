//! Superposition of source cases for linear 3-D scalar-potential problems: combined
//! solutions equal direct solves (library level on a box mesh, torques of the motor), and
//! nonlinear problems refuse superposition with a typed error.

use fluxmap::fem::FemError;
use fluxmap::fem::bh::BhCurve;
use fluxmap::fem::three::testmesh::box_mesh;
use fluxmap::fem::three::{self, FarField};
use fluxmap::fem::{Order, SolveOptions};
use fluxmap::magnet::{
    CoverMaterial, MotorError, MotorGeometry, MotorMagnetics, MotorSweepSolver, PointSolver,
    SweepPath,
};
use fluxmap::math::Vec3;
use std::sync::Arc;

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().map(f64::abs).fold(0.0, f64::max)
}

/// A permeable magnet (μr = 4, remanence off every axis) in air: the applied field and the
/// remanence both matter, for both far-field treatments and both orders.
fn magnet_problem(order: Order, ff: FarField) -> three::Problem {
    three::Problem::new(order, "outer")
        .region(
            "inner",
            three::Material::Magnet {
                mu_r: 4.0,
                br: Vec3::new(0.4, -0.7, 1.1),
            },
        )
        .region("air", three::Material::Air)
        .far_field(ff)
}

#[test]
fn superposed_solution_equals_a_direct_solve_in_any_field_direction() {
    let mesh = box_mesh(6, 1.0, 0.3);
    let opts = SolveOptions::default();
    for order in [Order::P1, Order::P2] {
        for ff in [FarField::Dipole, FarField::Dirichlet] {
            let p = magnet_problem(order, ff);
            let mut s = three::MagnetostaticSolver::new(&mesh, &p).unwrap();
            let basis = s.superposition_basis([true; 3], &opts).unwrap();
            assert_eq!(basis.solves().len(), 4);
            assert_eq!(s.timings().n_factorizations, 1);
            for b in [
                Vec3::new(0.3, -0.2, 0.5),
                Vec3::zeros(),
                Vec3::new(-2.0, 1.5, 0.25),
            ] {
                let sup = s.superpose(&basis, b).unwrap();
                let direct = three::solve(&mesh, &p.clone().applied_field(b), &opts).unwrap();
                assert_eq!(sup.applied_b, direct.applied_b);
                assert_eq!(sup.newton.iterations, 0);
                assert!(sup.newton.residual_history[0] <= opts.tolerance);
                let scale = max_abs(direct.psi.iter().copied());
                let dpsi = max_abs(sup.psi.iter().zip(&direct.psi).map(|(a, b)| a - b));
                eprintln!("{order:?} {ff:?} {b:?}: Δψ/max|ψ| = {:e}", dpsi / scale);
                // Measured ≤ 2.3e-15: the basis and the direct solve both end with iterative
                // refinement on the same factor, far below the 1e-10 residual tolerance.
                assert!(
                    dpsi <= 1e-12 * scale,
                    "{order:?} {ff:?} {b:?}: Δψ {dpsi:e} / {scale:e}"
                );
                let (ts, td) = (
                    sup.applied_field_torque(&["inner"]).unwrap(),
                    direct.applied_field_torque(&["inner"]).unwrap(),
                );
                let dt = max_abs((ts - td).iter().copied());
                assert!(
                    dt <= 1e-12 * max_abs(td.iter().copied()).max(1e-30),
                    "{ts:?} vs {td:?}"
                );
            }
            // No further factorization, and the solver still solves (warm start intact).
            assert_eq!(s.timings().n_factorizations, 1);
            s.set_applied_field(Vec3::new(0.1, 0.0, 0.0)).unwrap();
            assert!(s.solve(&opts).is_ok());
        }
    }
}

#[test]
fn superposition_refuses_fields_outside_the_basis_and_foreign_bases() {
    let mesh = box_mesh(4, 1.0, 0.3);
    let p = magnet_problem(Order::P1, FarField::Dipole);
    let opts = SolveOptions::default();
    let mut s = three::MagnetostaticSolver::new(&mesh, &p).unwrap();
    let basis = s.superposition_basis([true, false, true], &opts).unwrap();
    assert_eq!(basis.axes(), [true, false, true]);
    assert!(s.superpose(&basis, Vec3::new(0.1, 0.0, -0.2)).is_ok());
    let e = s.superpose(&basis, Vec3::new(0.1, 1e-3, 0.0)).unwrap_err();
    assert!(
        matches!(&e, FemError::SuperpositionBasis(m) if m.contains("axis y")),
        "{e}"
    );
    let mut other = three::MagnetostaticSolver::new(&mesh, &p).unwrap();
    let e = other
        .superpose(&basis, Vec3::new(0.1, 0.0, 0.0))
        .unwrap_err();
    assert!(matches!(e, FemError::SuperpositionBasis(_)), "{e}");
    let e = s
        .superpose(&basis, Vec3::new(f64::NAN, 0.0, 0.0))
        .unwrap_err();
    assert!(matches!(e, FemError::InvalidOption(_)), "{e}");
}

fn steel() -> Arc<BhCurve> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/data/steel_bh.csv");
    Arc::new(fluxmap::io::files::bh_table::read_bh_table(&path).unwrap())
}

#[test]
fn nonlinear_problem_refuses_superposition_with_a_typed_error() {
    let mesh = box_mesh(4, 1.0, 0.3);
    let p = three::Problem::new(Order::P1, "outer")
        .region("inner", three::Material::Nonlinear(steel()))
        .region("air", three::Material::Air);
    let mut s = three::MagnetostaticSolver::new(&mesh, &p).unwrap();
    assert!(!s.is_linear());
    let e = s
        .superposition_basis([true; 3], &SolveOptions::default())
        .unwrap_err();
    assert!(
        matches!(&e, FemError::NotLinear { region, .. } if region == "inner"),
        "{e}"
    );
}

fn motor(cover: CoverMaterial, mesh_size: f64) -> MotorSweepSolver {
    let g = MotorGeometry {
        mesh_size,
        ..MotorGeometry::spec_default()
    };
    let mag = MotorMagnetics {
        magnet_mu_r: 1.05,
        magnet_hc: 994_529.0,
        cover,
        order: Order::P1,
    };
    MotorSweepSolver::new(&g, &mag).unwrap()
}

#[test]
fn superposed_motor_torques_equal_per_angle_newton_for_a_linear_cover() {
    let mut s = motor(CoverMaterial::Linear(1000.0), 2e-3);
    let opts = SolveOptions::default();
    let fields = [0.15, 0.3];
    let angles = [0.0, 35.0, 90.0, 160.0, 250.0];
    let newton = s
        .sweep(&fields, &angles, &opts, SweepPath::PerAngle, || {})
        .unwrap();
    let mut count = 0;
    let sup = s
        .sweep(&fields, &angles, &opts, SweepPath::Auto, || count += 1)
        .unwrap();
    assert_eq!(count, fields.len() * angles.len());
    assert!(newton.basis.is_empty());
    assert_eq!(sup.basis.len(), 3, "magnet alone, field along mesh x and z");
    // One operator set-up (factorization or multigrid hierarchy, by size) serves the
    // Newton sweep, the basis and every superposed point.
    let t = s.solver().timings();
    assert_eq!(t.n_factorizations + t.n_preconditioner_setups, 1, "{t:?}");
    let scale = max_abs(
        newton
            .points
            .iter()
            .flat_map(|p| [p.tau_magnet, p.tau_cover, p.tau_total, p.tau_total_mxb]),
    );
    assert!(scale > 1e-4, "torques too small: {scale}");
    let mut worst = 0.0f64;
    for (n, p) in newton.points.iter().zip(&sup.points) {
        assert_eq!(n.solver, PointSolver::Newton);
        assert!(n.newton_iterations >= 1);
        assert_eq!(p.solver, PointSolver::Superposition);
        assert_eq!(p.newton_iterations, 0);
        assert!(p.residual <= opts.tolerance && n.residual <= opts.tolerance);
        assert_eq!((p.field_t, p.theta_deg), (n.field_t, n.theta_deg));
        for (a, b) in [
            (p.tau_magnet, n.tau_magnet),
            (p.tau_cover, n.tau_cover),
            (p.tau_total, n.tau_total),
            (p.tau_total_mxb, n.tau_total_mxb),
        ] {
            worst = worst.max((a - b).abs() / scale);
        }
        // The eggshell total and ∫ M × B_a dV still agree (as in fem3d_motor).
        let parts = p.tau_magnet.abs().max(p.tau_cover.abs());
        assert!((p.tau_total - p.tau_total_mxb).abs() < 0.03 * parts.max(0.1 * scale));
    }
    eprintln!("max |Δτ| / max |τ| = {worst:e}");
    // Measured 1.2e-13; per-angle Newton stops anywhere below the 1e-10 residual, so the
    // bound leaves room for that, not for a wrong combination (which is O(1)).
    assert!(worst < 1e-9, "superposed vs per-angle Newton: {worst:e}");
}

#[test]
fn nonlinear_cover_refuses_superposition_and_auto_runs_newton() {
    let mut s = motor(CoverMaterial::Nonlinear(steel()), 3e-3);
    let opts = SolveOptions::default();
    let e = s
        .sweep(&[0.3], &[30.0], &opts, SweepPath::Superposition, || {})
        .unwrap_err();
    assert!(
        matches!(&e, MotorError::Fem(FemError::NotLinear { region, .. }) if region == "cover"),
        "{e}"
    );
    let r = s
        .sweep(&[0.3], &[30.0], &opts, SweepPath::Auto, || {})
        .unwrap();
    assert!(r.basis.is_empty());
    let p = r.points[0];
    assert_eq!(p.solver, PointSolver::Newton);
    assert!(p.newton_iterations >= 2, "nonlinear: {p:?}");
    assert!(p.residual <= opts.tolerance);
    let parts = p.tau_magnet.abs().max(p.tau_cover.abs());
    assert!(
        (p.tau_total - p.tau_total_mxb).abs() < 0.05 * parts,
        "{p:?}"
    );
}

#[test]
fn predicted_newton_starts_give_the_same_sweep_in_fewer_steps() {
    let opts = SolveOptions::default();
    let angles: Vec<f64> = (0..=12).map(|k| 5.0 * k as f64).collect();
    let mut predicted = motor(CoverMaterial::Nonlinear(steel()), 3e-3);
    let swept = predicted
        .sweep(&[0.3], &angles, &opts, SweepPath::Auto, || {})
        .unwrap();
    // The same angles by plain warm starts from the previous solution.
    let mut plain = motor(CoverMaterial::Nonlinear(steel()), 3e-3);
    let warm: Vec<_> = angles
        .iter()
        .map(|&a| plain.torque_at(0.3, a, &opts).unwrap())
        .collect();
    let steps = |p: &[fluxmap::magnet::TorquePoint]| -> usize {
        p.iter().map(|q| q.newton_iterations).sum()
    };
    let (n_pred, n_warm) = (steps(&swept.points), steps(&warm));
    let scale = max_abs(warm.iter().map(|p| p.tau_total));
    let worst = max_abs(
        swept
            .points
            .iter()
            .zip(&warm)
            .flat_map(|(p, w)| [p.tau_magnet - w.tau_magnet, p.tau_cover - w.tau_cover]),
    ) / scale;
    eprintln!("Newton steps: predicted {n_pred}, warm {n_warm}; max |Δτ| / max |τ| = {worst:e}");
    // Both converge to the 1e-10 residual: the start does not move the result.
    assert!(worst < 1e-8, "{worst:e}");
    assert!(
        swept.points.iter().all(|p| p.residual <= opts.tolerance),
        "{:?}",
        swept.points
    );
    // The quadratic predictor needs at least a sixth fewer steps than warm starts here.
    assert!(6 * n_pred <= 5 * n_warm, "{n_pred} vs {n_warm}");
}

//! 3-D scalar-potential FEM on structured box meshes: exactness for a uniform field,
//! Newton reuse, and far-field condition sanity.

use fluxmap::fem::three::testmesh::box_mesh;
use fluxmap::fem::three::{self, FarField};
use fluxmap::fem::{Order, SolveOptions};
use fluxmap::math::Vec3;

#[test]
fn uniform_field_without_bodies_is_exact_for_both_orders_and_far_fields() {
    let mesh = box_mesh(6, 1.0, 0.3);
    for order in [Order::P1, Order::P2] {
        for ff in [FarField::Dipole, FarField::Dirichlet] {
            let p = three::Problem::new(order, "outer")
                .region("inner", three::Material::Air)
                .region("air", three::Material::Air)
                .applied_field(Vec3::new(0.1, -0.2, 0.3))
                .far_field(ff);
            let sol = fluxmap::fem::three::solve(&mesh, &p, &SolveOptions::default()).unwrap();
            for b in sol.element_b() {
                let d = b - Vec3::new(0.1, -0.2, 0.3);
                assert!(d.amax() < 1e-9, "{order:?} {ff:?}: {b:?}");
            }
        }
    }
}

#[test]
fn linear_solver_reuses_its_factor_across_field_directions() {
    let mesh = box_mesh(8, 1.0, 0.3);
    let p = three::Problem::new(Order::P1, "outer")
        .region("inner", three::Material::Linear { mu_r: 50.0 })
        .region("air", three::Material::Air);
    let mut s = three::MagnetostaticSolver::new(&mesh, &p).unwrap();
    let mut moments = Vec::new();
    for deg in [0.0f64, 90.0, 45.0, 180.0] {
        let a = deg.to_radians();
        s.set_applied_field(Vec3::new(0.2 * a.cos(), 0.2 * a.sin(), 0.0))
            .unwrap();
        let sol = s.solve(&SolveOptions::default()).unwrap();
        moments.push(sol.moment(&["inner"]).unwrap());
    }
    assert_eq!(s.timings().n_factorizations, 1);
    // Linearity: m(45°) = (m(0°) + m(90°)) cos 45°, m(180°) = −m(0°) (to solver precision).
    let m0 = moments[0][0];
    assert!(m0 > 0.0);
    let c = std::f64::consts::FRAC_1_SQRT_2;
    let [m_0, m_90, m_45, m_180] = [0, 1, 2, 3].map(|k| moments[k]);
    for i in 0..3 {
        assert!((m_45[i] - c * (m_0[i] + m_90[i])).abs() < 1e-8 * m0);
        assert!((m_180[i] + m_0[i]).abs() < 1e-8 * m0);
    }
    // m ∥ B_a up to the mesh's anisotropy (Kuhn diagonals).
    assert!(moments[0][1].abs() < 0.05 * m0 && moments[1][0].abs() < 0.05 * m0);
    assert!((moments[1][1] - m0).abs() < 0.05 * m0);
}

/// A μr = 1 magnet in a uniform field: the torque is exactly m × B_a (its own field exerts
/// none on it), with m = B_r V/μ0; the eggshell torque converges to it and the net force to 0.
#[test]
fn eggshell_torque_on_a_unit_permeability_magnet_is_m_cross_b() {
    let br = Vec3::new(0.0, 0.0, 1.2);
    let ba = Vec3::new(0.3, 0.0, 0.0);
    let mut errs = Vec::new();
    for (n, order) in [(10, Order::P1), (10, Order::P2), (20, Order::P2)] {
        let mesh = box_mesh(n, 1.0, 0.3);
        let p = three::Problem::new(order, "outer")
            .region("inner", three::Material::Magnet { mu_r: 1.0, br })
            .region("air", three::Material::Air)
            .applied_field(ba);
        let sol = fluxmap::fem::three::solve(&mesh, &p, &SolveOptions::default()).unwrap();
        let v = sol.volume(&["inner"]).unwrap();
        let exact = (br * v / fluxmap::math::MU0).cross(&ba);
        let direct = sol.applied_field_torque(&["inner"]).unwrap();
        assert!((direct[1] - exact[1]).abs() < 1e-9 * exact[1].abs());
        let w = fluxmap::fem::three::ShellWeightField::layers(&sol, &["inner"], 2).unwrap();
        let ft = w.force_torque(&sol, Vec3::zeros()).unwrap();
        let err = (ft.torque[1] - exact[1]).abs() / exact[1].abs();
        eprintln!(
            "n = {n} {order:?}: tau_y = {:.6e} exact {:.6e} rel err {err:.2e}, |F| = {:.2e}",
            ft.torque[1],
            exact[1],
            ft.force.abs().sum()
        );
        eprintln!("{:?} dofs {}", sol.timings, sol.space().n_dofs());
        errs.push(err);
    }
    assert!(errs[2] < 0.01, "{errs:?}");
    assert!(errs[2] < errs[1], "{errs:?}");
}

//! Exact solutions of the 3-D scalar-potential FEM on revolved sphere-in-sphere meshes:
//! a permeable sphere and a uniformly magnetized sphere in a uniform field, with the observed
//! convergence orders of B asserted, a thin μr 1000 spherical shell (the shielding factor,
//! observed orders asserted with the wall resolved by layers that refine with the mesh), and
//! the eggshell torque on a magnetized sphere.

use fluxmap::fem::three;
use fluxmap::fem::{Order, SolveOptions};
use fluxmap::math::MU0;
use fluxmap::math::{Vec2, Vec3};
use fluxmap::mesh::{Geometry, MeshOptions, mesh_geometry, revolve_meridian};

const A: f64 = 0.01;

/// Sphere of radius A in an air ball of 3A, element size h = A/n in the sphere and on its
/// surface (arc edges of length ≈ h), n_phi ≈ 2πn sectors: uniform refinement with n.
fn mesh(n: f64) -> fluxmap::mesh::Mesh3d {
    let h = A / n;
    let mut g = Geometry::new();
    let outer = g.add_boundary("outer");
    let surface = g.add_boundary("surface");
    let axis = g.add_boundary("axis");
    let z = [-3.0 * A, -A, A, 3.0 * A].map(|z| g.add_point(0.0, z));
    for k in 0..3 {
        g.add_segment(z[k], z[k + 1], axis);
    }
    g.add_arc(z[1], z[2], 180.0, surface);
    g.add_arc(z[0], z[3], 180.0, outer);
    g.add_label("sphere", Vec2::new(0.5 * A, 0.0), h);
    g.add_label("air", Vec2::new(2.0 * A, 0.0), A);
    revolved(&g, n)
}

/// A thin spherical shell, radii `SHELL_INNER` to A, in an air ball of 3A; air inside and out.
/// Element size h = A/n outside the wall and h / `wall_ratio` in it (n_phi ≈ 2πn sectors):
/// refining n refines the wall's layers with it.
fn shell_mesh(n: f64, wall_ratio: f64) -> fluxmap::mesh::Mesh3d {
    let h = A / n;
    let mut g = Geometry::new();
    let outer = g.add_boundary("outer");
    let inner_surface = g.add_boundary("inner_surface");
    let outer_surface = g.add_boundary("outer_surface");
    let axis = g.add_boundary("axis");
    let z = [-3.0 * A, -A, -SHELL_INNER, SHELL_INNER, A, 3.0 * A].map(|z| g.add_point(0.0, z));
    for k in 0..5 {
        g.add_segment(z[k], z[k + 1], axis);
    }
    g.add_arc(z[2], z[3], 180.0, inner_surface);
    g.add_arc(z[1], z[4], 180.0, outer_surface);
    g.add_arc(z[0], z[5], 180.0, outer);
    g.add_label("inside", Vec2::new(0.5 * SHELL_INNER, 0.0), h);
    g.add_label(
        "shell",
        Vec2::new(0.5 * (A + SHELL_INNER), 0.0),
        h / wall_ratio,
    );
    g.add_label("air", Vec2::new(2.0 * A, 0.0), A);
    revolved(&g, n)
}

/// The meridian `g` meshed with arc edges of about A/n on radius A and revolved into
/// n_phi ≈ 2πn sectors.
fn revolved(g: &Geometry, n: f64) -> fluxmap::mesh::Mesh3d {
    let opts = MeshOptions {
        max_arc_angle_deg: (A / n / A).to_degrees(),
        ..MeshOptions::default()
    };
    let meridian = mesh_geometry(g, &opts).unwrap();
    let n_phi = (2.0 * std::f64::consts::PI * n).round() as usize;
    revolve_meridian(&meridian, n_phi).unwrap()
}

/// Inner radius of the thin shell: a wall of A/10 (1 mm at A = 1 cm, the motor cover's).
const SHELL_INNER: f64 = 0.9 * A;

/// Exact field inside `r < 0.6 A` (away from the faceted surface), else not compared.
fn core(b: Vec3) -> impl Fn(Vec3) -> Option<Vec3> {
    move |x: Vec3| (x.norm_squared() < 0.36 * A * A).then_some(b)
}

/// Observed orders between successive (h, error) pairs.
fn order_of(e: &[(f64, f64)]) -> Vec<f64> {
    e.windows(2)
        .map(|w| (w[0].1 / w[1].1).ln() / (w[0].0 / w[1].0).ln())
        .collect()
}

/// Effective element size in the sphere: (volume per tetrahedron)^(1/3).
fn h_eff(m: &fluxmap::mesh::Mesh3d) -> f64 {
    let r = m.region_index("sphere").unwrap() as u32;
    let (mut v, mut n) = (0.0, 0usize);
    for t in 0..m.tets.len() {
        if m.tet_region[t] == r {
            v += m.tet_volume(t);
            n += 1;
        }
    }
    (v / n as f64).cbrt()
}

#[test]
fn permeable_sphere_interior_field_converges_at_the_expected_orders() {
    let mu_r = 50.0;
    let b0 = Vec3::new(0.0, 0.2, 0.0);
    let exact = 3.0 * mu_r / (mu_r + 2.0) * b0[1];
    for (order, levels, min_rate) in [
        (Order::P1, vec![2.0, 4.0, 8.0], 1.3),
        (Order::P2, vec![1.5, 3.0], 1.8),
    ] {
        let mut errs = Vec::new();
        for level in levels {
            let m = mesh(level);
            let p = three::Problem::new(order, "outer")
                .region("sphere", three::Material::Linear { mu_r })
                .region("air", three::Material::Air)
                .applied_field(b0);
            let sol = three::solve(&m, &p, &SolveOptions::default()).unwrap();
            let e = sol
                .b_error_l2(&["sphere"], core(Vec3::new(0.0, exact, 0.0)))
                .unwrap();
            let e_all = sol
                .b_error_l2(&["sphere"], |_| Some(Vec3::new(0.0, exact, 0.0)))
                .unwrap();
            eprintln!("  whole sphere L2 err {e_all:.3e}");
            let mean = sol.mean_b(&["sphere"]).unwrap();
            eprintln!(
                "{order:?} n {level} h_eff {:.3e}: {} tets, {} DOFs, mean B_y {:.6} (exact {exact:.6}), L2 err {e:.3e}",
                h_eff(&m),
                m.tets.len(),
                sol.space().n_dofs(),
                mean[1]
            );
            errs.push((h_eff(&m), e));
        }
        let rates = order_of(&errs);
        eprintln!("{order:?} observed orders {rates:?}");
        assert!(rates.iter().all(|&r| r > min_rate), "{order:?}: {rates:?}");
    }
}

/// The interior field of a spherical shell (radii a < b, permeability μr) in a uniform field
/// B0: uniform, B0 · 9μr / ((2μr + 1)(μr + 2) − 2(μr − 1)²(a/b)³) (Jackson, §5.12).
fn shell_interior_b(mu_r: f64, a: f64, b: f64, b0: f64) -> f64 {
    let k = (a / b).powi(3);
    b0 * 9.0 * mu_r / ((2.0 * mu_r + 1.0) * (mu_r + 2.0) - 2.0 * (mu_r - 1.0).powi(2) * k)
}

#[test]
fn thin_high_permeability_shell_shields_at_the_exact_factor_and_converges() {
    let mu_r = 1000.0;
    let b0 = 0.2;
    let exact = shell_interior_b(mu_r, SHELL_INNER, A, b0);
    // A shielding factor of about 61: the interior field is the thin wall's flux leakage.
    assert!((b0 / exact - 61.1).abs() < 0.1, "{}", b0 / exact);
    // The wall at a fifth of the outside size: 1, 2, 4 layers (P1) and 1, 1.5, 2 (P2)
    // across the 1 mm wall as n grows. Error of the core field (r < 0.6 a).
    let core_exact = |x: Vec3| {
        (x.norm_squared() < (0.6 * SHELL_INNER).powi(2)).then_some(Vec3::new(0.0, exact, 0.0))
    };
    for (order, levels, min_rate, max_last) in [
        (Order::P1, vec![2.0, 4.0, 8.0], 1.0, 8e-3),
        (Order::P2, vec![2.0, 3.0, 4.0], 1.15, 1e-3),
    ] {
        let mut errs = Vec::new();
        for n in levels {
            let m = shell_mesh(n, 5.0);
            let p = three::Problem::new(order, "outer")
                .region("inside", three::Material::Air)
                .region("shell", three::Material::Linear { mu_r })
                .region("air", three::Material::Air)
                .applied_field(Vec3::new(0.0, b0, 0.0));
            let sol = three::solve(&m, &p, &SolveOptions::default()).unwrap();
            let e = sol.b_error_l2(&["inside"], core_exact).unwrap();
            eprintln!(
                "{order:?} n {n}: {} tets, {} DOFs, core L2 error of B {e:.3e}",
                m.tets.len(),
                sol.space().n_dofs()
            );
            errs.push((A / n, e));
        }
        let rates = order_of(&errs);
        eprintln!("{order:?} thin shell observed orders {rates:?}");
        assert!(rates.iter().all(|&r| r > min_rate), "{order:?}: {rates:?}");
        assert!(errs[2].1 < max_last, "{order:?}: {errs:?}");
    }
}

#[test]
fn magnetized_sphere_interior_field_is_two_thirds_of_the_remanence_and_torque_is_m_cross_b() {
    let br = Vec3::new(0.0, 0.0, 1.2);
    let ba = Vec3::new(0.3, 0.0, 0.0);
    let m_exact = 4.0 / 3.0 * std::f64::consts::PI * A.powi(3) * br[2] / MU0;
    let tau_exact = m_exact * ba[0]; // (m ẑ × B x̂)_y = m B
    let mut errs = Vec::new();
    let mut terrs = Vec::new();
    for level in [2.0, 4.0] {
        let m = mesh(level);
        let p = three::Problem::new(Order::P2, "outer")
            .region("sphere", three::Material::Magnet { mu_r: 1.0, br })
            .region("air", three::Material::Air);
        let sol = three::solve(&m, &p, &SolveOptions::default()).unwrap();
        let e = sol
            .b_error_l2(&["sphere"], core(Vec3::new(0.0, 0.0, 2.0 / 3.0 * br[2])))
            .unwrap();
        errs.push(e);
        let p = p.applied_field(ba);
        let sol = three::solve(&m, &p, &SolveOptions::default()).unwrap();
        let w = three::ShellWeightField::layers(&sol, &["sphere"], 2).unwrap();
        let ft = w.force_torque(&sol, Vec3::zeros()).unwrap();
        let te = (ft.torque[1] - tau_exact).abs() / tau_exact;
        // The shell of fixed thickness (two sphere element sizes) agrees with m × B as well.
        let w = three::ShellWeightField::thickness(&sol, &["sphere"], 2.0 * A / level).unwrap();
        let tt = w.force_torque(&sol, Vec3::zeros()).unwrap().torque[1];
        let tte = (tt - tau_exact).abs() / tau_exact;
        eprintln!("level {level}: thickness-shell torque rel err {tte:.2e}");
        assert!(tte < 2.0 * te.max(0.02), "{tte} vs layers {te}");
        for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            assert!(three::ShellWeightField::thickness(&sol, &["sphere"], bad).is_err());
        }
        assert!(three::ShellWeightField::thickness(&sol, &["no such"], 1e-3).is_err());
        eprintln!(
            "level {level}: interior L2 err {e:.3e}; torque {:.6e} vs m×B {tau_exact:.6e} (rel {te:.2e}), |F| {:.1e} N",
            ft.torque[1],
            ft.force.iter().map(|f| f.abs()).sum::<f64>()
        );
        terrs.push(te);
    }
    // Interior field: 1.28e-2 → 2.2e-3 measured.
    assert!(
        errs[1] < 5e-3 && (errs[0] / errs[1]).log2() > 1.8,
        "{errs:?}"
    );
    // Torque: 7.1e-2 → 1.9e-2 measured (order ≈ 1.9 in h).
    assert!(terrs[1] < 0.025, "{terrs:?}");
    assert!((terrs[0] / terrs[1]).log2() > 1.5, "{terrs:?}");
}

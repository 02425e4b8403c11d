//! The shipped 2-D models (`meshes/*.toml`) mesh, solve and give physically right answers.

use fluxmap::math::Vec2;
use std::path::Path;

use fluxmap::io::files::fem2d_toml::load_fem2d_model;
use fluxmap::mesh::MeshOptions;
use fluxmap::study::fem2d::{build_fem2d, solve_fem2d};

/// B at `p` by scanning the elements (test-only, independent of the library's locator).
fn b_at(sol: &fluxmap::fem::Solution, n_el: usize, p: Vec2) -> Option<Vec2> {
    (0..n_el).find_map(|e| sol.b_in_element(e, p))
}

fn model(name: &str) -> (fluxmap::io::files::fem2d_toml::Fem2dModelSpec, String) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("meshes")
        .join(name);
    let (m, _) = load_fem2d_model(&p).unwrap();
    (m, p.display().to_string())
}

#[test]
fn fcc_hh_axisymmetric_matches_biot_savart_on_the_axis() {
    let (spec, origin) = model("fcc-hh-axisym.toml");
    let t = std::time::Instant::now();
    let setup = build_fem2d(&spec, &origin, &MeshOptions::default()).unwrap();
    let sol = solve_fem2d(&spec, &setup).unwrap();
    eprintln!(
        "FCC axisym: {} nodes, {} triangles, {:.2} s",
        setup.mesh.nodes.len(),
        setup.mesh.triangles.len(),
        t.elapsed().as_secs_f64()
    );
    // Exact: the Biot–Savart engine on the same coils.
    let src = fluxmap::io::files::source_toml::parse_source_model(
        fluxmap::io::files::source_toml::FCC_HH_TOML,
        "fcc",
    )
    .unwrap();
    use fluxmap::field::FieldSource;
    let n_el = setup.mesh.triangles.len();
    let mut worst: f64 = 0.0;
    for &(r, z) in &[
        (0.0, 0.0),
        (0.0, 14.0),
        (2.0, 5.0),
        (8.0, 0.0),
        (10.0, 12.0),
        (4.0, -20.0),
        (15.0, 30.0),
    ] {
        let b = b_at(&sol, n_el, Vec2::new(r, z)).unwrap();
        let e = src.field_and_jacobian(&[fluxmap::math::Vec3::new(r, 0.0, z)])[0].b;
        let err = ((b.x - e.x).powi(2) + (b.y - e.z).powi(2)).sqrt() / 4.0;
        eprintln!(
            "(r, z) = ({r}, {z}): FEM ({:.6}, {:.6}) T, Biot–Savart ({:.6}, {:.6}) T, |Δ|/4T = {err:.2e}",
            b.x, b.y, e.x, e.z
        );
        worst = worst.max(err);
    }
    assert!(worst < 2e-3, "worst {worst}");
}

/// Line dipole (|m′| A·m, offset from +y in degrees) of a BLDC variant on the 1 m circle.
fn bldc_dipole(name: &str) -> (f64, f64, f64, usize) {
    use fluxmap::field::multipole2d::fit_planar_multipole;
    use fluxmap::study::fem2d::sample_circle;
    let (spec, origin) = model(name);
    let setup = build_fem2d(&spec, &origin, &MeshOptions::default()).unwrap();
    let sol = solve_fem2d(&spec, &setup).unwrap();
    let probe = sol.probe().unwrap();
    let s = sample_circle(&setup, &probe, sol.formulation(), Vec2::zeros(), 1.0, 180).unwrap();
    let f = fit_planar_multipole(&s, 1.0, 4).unwrap();
    (
        f.dipole_magnitude_am,
        f.dipole_offset_from_y_deg,
        f.relative_residual,
        sol.newton.iterations,
    )
}

#[test]
fn bldc_variants_far_field_dipoles_follow_the_symmetry() {
    // Coils off: the magnet (north up) in a stator symmetric under x → −x: m′ along +y.
    // Rotor removed: phases B, C at ±3 A with phase A's axis along y: m′ along ±x.
    // Full motor: the sum, dominated by the magnet.
    let full = bldc_dipole("bldc-ec32.toml");
    let off = bldc_dipole("bldc-ec32-coils-off.toml");
    let stator = bldc_dipole("bldc-ec32-no-rotor.toml");
    eprintln!("full {full:?}\ncoils off {off:?}\nno rotor {stator:?}");
    assert!(off.1.abs() < 0.05, "coils-off offset {}", off.1);
    assert!(
        (stator.1.abs() - 90.0).abs() < 0.05,
        "stator-only offset {}",
        stator.1
    );
    // The full motor's dipole is the magnet's plus the stator's, modified by the iron's
    // nonlinearity: same size within a few per cent, turned towards the stator's.
    assert!((full.0 - off.0).abs() / off.0 < 0.05);
    assert!(
        full.1.abs() > 0.1 && full.1.abs() < 10.0,
        "full offset {}",
        full.1
    );
    for r in [full, off, stator] {
        assert!(
            r.2 < 1e-3,
            "the 1 m far field must be a clean dipole, residual {}",
            r.2
        );
    }
}

#[test]
fn open_boundary_radius_does_not_change_the_field_near_the_device() {
    // Axisymmetric Kelvin: cut the domain at 30 m or at 90 m; the field at points inside
    // both must agree to the discretisation error. For contrast, a plain A = 0 wall at
    // 30 m (no Kelvin) is far off.
    let (spec, origin) = model("fcc-hh-axisym.toml");
    let pts = [
        Vec2::new(8.0, 0.0),
        Vec2::new(10.0, 12.0),
        Vec2::new(3.0, 22.0),
        Vec2::new(20.0, 5.0),
    ];
    let field = |radius: f64, open: bool| {
        let mut s = spec.clone();
        if open {
            s.open_boundary.as_mut().unwrap().radius = radius;
        } else {
            s.open_boundary = None;
            s.curves.push(fluxmap::io::files::fem2d_toml::TaggedCurve {
                curve: fluxmap::io::files::fem2d_toml::CurveSpec::Arc {
                    center: Vec2::zeros(),
                    radius,
                    start: -std::f64::consts::FRAC_PI_2,
                    end: std::f64::consts::FRAC_PI_2,
                },
                boundary: None,
                line: 0,
            });
            s.curves.push(fluxmap::io::files::fem2d_toml::TaggedCurve {
                curve: fluxmap::io::files::fem2d_toml::CurveSpec::Segment {
                    from: Vec2::new(0.0, radius),
                    to: Vec2::new(0.0, -radius),
                },
                boundary: None,
                line: 0,
            });
        }
        let setup = build_fem2d(&s, &origin, &MeshOptions::default()).unwrap();
        let sol = solve_fem2d(&s, &setup).unwrap();
        let n = setup.mesh.triangles.len();
        pts.map(|p| b_at(&sol, n, p).unwrap())
    };
    // Compare each with the exact field of the same coils (Biot–Savart engine).
    use fluxmap::field::FieldSource;
    let src = fluxmap::io::files::source_toml::parse_source_model(
        fluxmap::io::files::source_toml::FCC_HH_TOML,
        "fcc",
    )
    .unwrap();
    let exact = pts.map(|p| {
        let b = src.field_and_jacobian(&[fluxmap::math::Vec3::new(p.x, 0.0, p.y)])[0].b;
        Vec2::new(b.x, b.z)
    });
    let err = |x: &[Vec2; 4]| {
        x.iter()
            .zip(&exact)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max)
    };
    let (e30, e90, wall) = (
        err(&field(30.0, true)),
        err(&field(90.0, true)),
        err(&field(30.0, false)),
    );
    eprintln!(
        "max |B − B_exact| near the coils: Kelvin at R = 30 m {e30:.2e} T, at R = 90 m {e90:.2e} T; A = 0 wall at 30 m {wall:.2e} T"
    );
    assert!(e30 < 3e-3 && e90 < 3e-3, "Kelvin errors {e30}, {e90}");
    assert!(
        wall > 10.0 * e30.max(e90),
        "the wall should be visibly wrong: {wall}"
    );
}

#[test]
fn bldc_torque_on_magnet_balances_torque_on_stator_and_coils() {
    let (spec, origin) = model("bldc-ec32.toml");
    let setup = build_fem2d(&spec, &origin, &MeshOptions::default()).unwrap();
    let sol = solve_fem2d(&spec, &setup).unwrap();
    let magnet =
        fluxmap::fem::region_force_torque(&sol, &setup.problem, &["magnet"], Vec2::zeros())
            .unwrap();
    let stator: Vec<&str> = setup
        .mesh
        .region_names
        .iter()
        .map(String::as_str)
        .filter(|n| *n == "stator" || n.starts_with("slot_"))
        .collect();
    let rest =
        fluxmap::fem::region_force_torque(&sol, &setup.problem, &stator, Vec2::zeros()).unwrap();
    eprintln!(
        "torque on magnet {:.6} N·m/m, on stator + coils {:.6} N·m/m",
        magnet.torque, rest.torque
    );
    // The stator MMF is in quadrature with the magnet: a large torque, equal and opposite.
    assert!(magnet.torque.abs() > 1.0);
    assert!((magnet.torque + rest.torque).abs() < 2e-3 * magnet.torque.abs());
}

#[test]
fn nested_start_reaches_the_same_bldc_solution_in_fewer_fine_newton_steps() {
    use fluxmap::study::fem2d::{NestedStartOptions, solve_fem2d_nested};
    let (spec, origin) = model("bldc-ec32.toml");
    let setup = build_fem2d(&spec, &origin, &MeshOptions::default()).unwrap();
    let plain = solve_fem2d(&spec, &setup).unwrap();
    // Forced on at the shipped size (the default threshold is 100 000 nodes).
    let opts = NestedStartOptions {
        above_nodes: 0,
        coarsening: 2.0,
        ..NestedStartOptions::default()
    };
    let (nested, start) = solve_fem2d_nested(&spec, &setup, &origin, &opts).unwrap();
    let start = start.expect("the coarse model meshes and solves");
    eprintln!(
        "BLDC {} nodes: Newton {} from zero, {} from a {}-node start ({} coarse steps)",
        setup.mesh.nodes.len(),
        plain.newton.iterations,
        nested.newton.iterations,
        start.nodes,
        start.newton_iterations
    );
    assert!(start.nodes < setup.mesh.nodes.len() / 2);
    assert!(nested.newton.converged && nested.newton.iterations < plain.newton.iterations);
    let (e0, e1) = (plain.energy(), nested.energy());
    assert!((e0 - e1).abs() <= 1e-9 * e0.abs(), "{e0} {e1}");
    // Off below the threshold and for linear models: no coarse solve.
    let (_, none) =
        solve_fem2d_nested(&spec, &setup, &origin, &NestedStartOptions::default()).unwrap();
    assert!(none.is_none());
}

//! Axisymmetric weighted-stress-tensor force: axial force between two coaxial thick coils
//! against the exact Biot–Savart field (`F_z = −2π ∫∫_coil2 J2 B_r1 r dr dz`, the
//! self-force of coil 2 has no axial part), with exact Dirichlet data A_φ = A_1 + A_2 on
//! the outer boundary (no image error); P1/P2 convergence, and a virtual-work cross-check
//! (the FEM energy functional Π = W' − Σ I ψ under a rigid virtual displacement of coil 2:
//! F_z = −dΠ/dz).

use crate::fem_common::thick_coil_a_phi;
use fluxmap::fem::{
    self, BoundaryCondition, Circuit, Formulation, Order, PointFn, Problem, RegionSpec,
    ShellWeight, SolveOptions, StressOptions, testmesh,
};
use fluxmap::math::Vec2;
use fluxmap::mesh::Mesh2d;
use fluxmap::sources::gauss::gauss_legendre;
use fluxmap::sources::thick_solenoid_field_cylindrical;
use std::f64::consts::PI;

const R_IN: f64 = 0.5;
const R_OUT: f64 = 0.7;
const LEN: f64 = 0.4;
const Z1: f64 = -0.3; // coil 1 centre
const Z2: f64 = 0.3; // coil 2 centre
const J1: f64 = 1.0e6;
const J2: f64 = 0.6e6;
const RMAX: f64 = 2.0;
const ZMAX: f64 = 2.0;

/// Exact A_φ of one thick coil (centre z = 0, current density j) at (ρ, z).
fn a_coil(j: f64, rho: f64, z: f64) -> f64 {
    thick_coil_a_phi(R_IN, R_OUT, LEN, j, rho, z)
}

fn exact_force() -> f64 {
    let g = gauss_legendre(12);
    let mut f = 0.0;
    for (xr, wr) in g.x.iter().zip(&g.w) {
        let r = 0.5 * (R_IN + R_OUT) + 0.5 * (R_OUT - R_IN) * xr;
        for (xz, wz) in g.x.iter().zip(&g.w) {
            let z = Z2 + 0.5 * LEN * xz;
            let b = thick_solenoid_field_cylindrical(R_IN, R_OUT, LEN, J1, r, z - Z1);
            f += wr * wz * r * b.b_rho;
        }
    }
    -2.0 * PI * J2 * f * 0.25 * (R_OUT - R_IN) * LEN
}

fn in_coil(p: Vec2, zc: f64) -> bool {
    p.x > R_IN && p.x < R_OUT && (p.y - zc).abs() < 0.5 * LEN
}

fn mesh(h: f64) -> Mesh2d {
    let rs = testmesh::graded(&[0.0, R_IN, R_OUT, RMAX], &[2.0 * h, h, 2.0 * h]);
    let zb = [
        -ZMAX,
        Z1 - 0.5 * LEN,
        Z1 + 0.5 * LEN,
        Z2 - 0.5 * LEN,
        Z2 + 0.5 * LEN,
        ZMAX,
    ];
    let zs = testmesh::graded(&zb, &[2.0 * h, h, h, h, 2.0 * h]);
    testmesh::rectangle(&rs, &zs, &["air", "coil1", "coil2", "core2"], |c| {
        if in_coil(c, Z1) {
            1
        } else if in_coil(c, Z2) {
            2
        } else if c.x < R_IN && (c.y - Z2).abs() < 0.5 * LEN {
            3 // the air column inside coil 2, from the axis
        } else {
            0
        }
    })
}

fn problem(order: Order) -> Problem {
    let area = (R_OUT - R_IN) * LEN;
    let bc = BoundaryCondition::DirichletFn(PointFn::new(|p| {
        a_coil(J1, p.x, p.y - Z1) + a_coil(J2, p.x, p.y - Z2)
    }));
    let mut p = Problem::new(Formulation::Axisymmetric, order)
        .region("air", RegionSpec::air())
        .region("coil1", RegionSpec::air())
        .region("coil2", RegionSpec::air())
        .region("core2", RegionSpec::air())
        .circuit(Circuit::new("c1", 1.0, &[("coil1", J1 * area)]))
        .circuit(Circuit::new("c2", 1.0, &[("coil2", J2 * area)]));
    for b in ["xmax", "ymin", "ymax"] {
        p = p.boundary(b, bc.clone());
    }
    p
}

#[test]
fn axial_force_between_coaxial_coils() {
    let exact = exact_force();
    eprintln!("exact F_z on coil 2 = {exact:.6} N");
    assert!(exact < 0.0, "like currents attract");
    let mut table = Vec::new();
    for order in [Order::P1, Order::P2] {
        let mut errs = Vec::new();
        let mut spreads = Vec::new();
        for h in [0.05, 0.025, 0.0125] {
            let m = mesh(h);
            let pb = problem(order);
            let sol = fem::solve(&m, &pb, &SolveOptions::default()).unwrap();
            let mut fz = Vec::new();
            for w in [
                ShellWeight::Layers(1),
                ShellWeight::Layers(2),
                ShellWeight::Laplace,
            ] {
                let ft = fem::region_force_torque_with(
                    &sol,
                    &pb,
                    &["coil2"],
                    Vec2::zeros(),
                    &StressOptions { weight: w },
                )
                .unwrap();
                assert_eq!(ft.force.x, 0.0);
                assert_eq!(ft.torque, 0.0);
                fz.push(ft.force.y);
            }
            let err = (fz[1] - exact).abs() / exact.abs();
            let spread = (fz.iter().cloned().fold(f64::MIN, f64::max)
                - fz.iter().cloned().fold(f64::MAX, f64::min))
                / exact.abs();
            eprintln!(
                "{order:?} h = {h}: {} elements, F_z = {:.6} N (Layers(2)), rel err {err:.2e}; \
                 Layers(1)/(2)/Laplace: {:.6?}, spread {spread:.2e}",
                m.triangles.len(),
                fz[1],
                fz
            );
            errs.push(err);
            spreads.push(spread);
        }
        let rates: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{order:?}: errors {errs:?}, orders {rates:.2?}; shell spreads {spreads:?}");
        // (d) the shell choice matters less and less under refinement.
        assert!(
            spreads[2] < 0.3 * spreads[0],
            "{order:?}: spreads {spreads:?}"
        );
        let tol = if order == Order::P1 { 2e-3 } else { 2e-5 };
        assert!(
            spreads[2] < tol,
            "{order:?}: finest shell spread {}",
            spreads[2]
        );
        table.push(errs);
    }
    assert!(
        table[0][2] < 0.5 * table[0][0] && table[0][2] < 5e-3,
        "P1 {:?}",
        table[0]
    );
    assert!(
        table[1][2] < 0.3 * table[1][0] && table[1][2] < 1e-3,
        "P2 {:?}",
        table[1]
    );
}

#[test]
fn axial_force_virtual_work_cross_check() {
    let h = 0.025;
    let m = mesh(h);
    let pb = problem(Order::P2);
    let sol = fem::solve(&m, &pb, &SolveOptions::default()).unwrap();
    let w = fem::shell_weight(&sol, &pb, &["coil2"], ShellWeight::Layers(2)).unwrap();
    let f_mst = fem::stress::stress_integral(&sol, &w, Vec2::zeros())
        .unwrap()
        .force
        .y;
    let delta = 1e-3 * h;
    let mut pi = Vec2::zeros();
    for (k, s) in [1.0, -1.0].iter().enumerate() {
        let mut md = m.clone();
        for (n, p) in md.nodes.iter_mut().enumerate() {
            p.y += s * delta * w.g[n];
        }
        let sd = fem::solve(&md, &pb, &SolveOptions::default()).unwrap();
        let work: f64 = ["c1", "c2"]
            .iter()
            .map(|c| sd.circuit_current(c).unwrap() * sd.flux_linkage(c).unwrap())
            .sum();
        pi[k] = sd.coenergy() - work;
    }
    let f_vw = -(pi[0] - pi[1]) / (2.0 * delta);
    let exact = exact_force();
    eprintln!(
        "axisym: virtual work F_z = {f_vw:.6} N, stress tensor {f_mst:.6} N, exact {exact:.6} \
         (VW−MST {:.2e} relative)",
        (f_vw - f_mst).abs() / exact.abs()
    );
    assert!((f_vw - f_mst).abs() < 1e-4 * exact.abs());
}

#[test]
fn axial_force_on_a_body_touching_the_axis() {
    // Coil 2 together with the air column inside it (r = 0 .. R_IN): the body touches the
    // axis, where the shell needs no air (boundary weight r = 0). Air carries no force, so
    // the result must equal the force on coil 2.
    let exact = exact_force();
    let m = mesh(0.025);
    let pb = problem(Order::P2);
    let sol = fem::solve(&m, &pb, &SolveOptions::default()).unwrap();
    let w = fem::shell_weight(&sol, &pb, &["coil2", "core2"], ShellWeight::Layers(2)).unwrap();
    let on_axis = m
        .nodes
        .iter()
        .zip(&w.g)
        .filter(|(p, g)| p.x == 0.0 && **g == 1.0)
        .count();
    assert!(on_axis > 0, "body should reach the axis");
    let f = fem::stress::stress_integral(&sol, &w, Vec2::zeros())
        .unwrap()
        .force
        .y;
    let f_coil = fem::region_force_torque(&sol, &pb, &["coil2"], Vec2::zeros())
        .unwrap()
        .force
        .y;
    eprintln!(
        "body touching the axis: F_z = {f:.6} N, coil alone {f_coil:.6} N, exact {exact:.6} N \
         (rel err {:.2e})",
        (f - exact).abs() / exact.abs()
    );
    assert!((f - exact).abs() < 1e-4 * exact.abs());
    assert!((f - f_coil).abs() < 1e-4 * exact.abs());
    // In a planar problem the same mesh edge x = 0 is an ordinary boundary: an error.
    let mut planar = pb.clone();
    planar.formulation = Formulation::Planar { depth: 1.0 };
    let sp = fem::solve(&m, &planar, &SolveOptions::default()).unwrap();
    let e = fem::region_force_torque(&sp, &planar, &["coil2", "core2"], Vec2::zeros()).unwrap_err();
    assert!(e.to_string().contains("mesh boundary"), "{e}");
}

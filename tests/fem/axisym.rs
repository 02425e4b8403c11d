//! Axisymmetric A_φ validation: a thick solenoid in air against the exact Biot–Savart kernel
//! `fluxmap::sources::thick_solenoid_field_cylindrical`, with Dirichlet data on the outer
//! boundary (r = R, z = ±Z) from the exact A_φ (loop potential integrated over the winding
//! cross-section: Gauss–Legendre in r and z, trapezoidal rule in the azimuth — spectrally
//! accurate for points away from the winding). A_φ = 0 on the axis is imposed by the
//! formulation itself.

use crate::fem_common::{find_element, thick_coil_a_phi};
use fluxmap::fem::{
    self, BoundaryCondition, Circuit, Formulation, Order, PointFn, Problem, RegionSpec,
    SolveOptions, testmesh,
};
use fluxmap::math::Vec2;
use fluxmap::sources::{thick_solenoid_axial_field, thick_solenoid_field_cylindrical};

const R_IN: f64 = 0.5;
const R_OUT: f64 = 0.7;
const LEN: f64 = 1.0;
const J: f64 = 1.0e6;
const RMAX: f64 = 3.0;
const ZMAX: f64 = 3.0;

/// Exact A_φ (Wb/m) of the thick solenoid at (ρ, z).
fn a_phi(rho: f64, z: f64) -> f64 {
    thick_coil_a_phi(R_IN, R_OUT, LEN, J, rho, z)
}

fn sci(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.6e}")).collect();
    format!("[{}]", s.join(", "))
}

fn in_coil(p: Vec2) -> bool {
    p.x > R_IN && p.x < R_OUT && p.y.abs() < 0.5 * LEN
}

fn mesh(h: f64) -> fluxmap::mesh::Mesh2d {
    let rs = testmesh::graded(&[0.0, R_IN, R_OUT, RMAX], &[h, h, h]);
    let zs = testmesh::graded(&[-ZMAX, -0.5 * LEN, 0.5 * LEN, ZMAX], &[h, h, h]);
    testmesh::rectangle(&rs, &zs, &["air", "coil"], |c| usize::from(in_coil(c)))
}

fn problem(order: Order, exact_bc: bool) -> Problem {
    let bc = if exact_bc {
        BoundaryCondition::DirichletFn(PointFn::new(|p| a_phi(p.x, p.y)))
    } else {
        BoundaryCondition::Dirichlet(0.0)
    };
    let mut p = Problem::new(Formulation::Axisymmetric, order)
        .region("air", RegionSpec::air())
        .region("coil", RegionSpec::air())
        .circuit(Circuit::new(
            "coil",
            1.0,
            &[("coil", J * (R_OUT - R_IN) * LEN)],
        ));
    for b in ["xmax", "ymin", "ymax"] {
        p = p.boundary(b, bc.clone());
    }
    p
}

fn exact_b(p: Vec2) -> Vec2 {
    let f = thick_solenoid_field_cylindrical(R_IN, R_OUT, LEN, J, p.x, p.y);
    Vec2::new(f.b_rho, f.b_z)
}

fn l2_error(sol: &fem::Solution) -> f64 {
    let err = sol.integrate(5, |q| {
        let b = exact_b(q.x);
        (q.b[0] - b.x).powi(2) + (q.b[1] - b.y).powi(2)
    });
    let nrm = sol.integrate(5, |q| {
        let b = exact_b(q.x);
        b.x * b.x + b.y * b.y
    });
    (err / nrm).sqrt()
}

#[test]
fn exact_dirichlet_data_is_consistent_with_the_kernel() {
    // B_z = (1/r) ∂(r A)/∂r and B_r = −∂A/∂z by central differences of the quadrature A_φ.
    for &(r, z) in &[(1.5, 0.4), (2.9, -2.5), (0.3, 2.9)] {
        let d = 1e-4;
        let bz = ((r + d) * a_phi(r + d, z) - (r - d) * a_phi(r - d, z)) / (2.0 * d * r);
        let br = -(a_phi(r, z + d) - a_phi(r, z - d)) / (2.0 * d);
        let b = exact_b(Vec2::new(r, z));
        let scale = b.x.abs().max(b.y.abs());
        assert!(
            (bz - b.y).abs() < 1e-6 * scale && (br - b.x).abs() < 1e-6 * scale,
            "{r},{z}: {br},{bz} vs {b:?}"
        );
    }
}

#[test]
fn thick_solenoid_matches_biot_savart_with_orders() {
    let mut e1 = vec![];
    let mut e2 = vec![];
    let hs = [0.1, 0.05, 0.025];
    for &h in &hs {
        let m = mesh(h);
        let s1 = fem::solve(&m, &problem(Order::P1, true), &SolveOptions::default()).unwrap();
        e1.push(l2_error(&s1));
        let s2 = fem::solve(&m, &problem(Order::P2, true), &SolveOptions::default()).unwrap();
        e2.push(l2_error(&s2));
    }
    let r1: Vec<f64> = e1.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    let r2: Vec<f64> = e2.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!(
        "axisym solenoid L2(B) rel errors P1 {} orders {r1:.3?}",
        sci(&e1)
    );
    eprintln!(
        "axisym solenoid L2(B) rel errors P2 {} orders {r2:.3?}",
        sci(&e2)
    );
    let (l1, l2) = (*r1.last().unwrap(), *r2.last().unwrap());
    assert!((0.85..=1.2).contains(&l1), "P1 order {l1}");
    assert!((1.7..=2.3).contains(&l2), "P2 order {l2}");

    // Pointwise agreement on the finest P2 mesh, including the axis (r = 0 exactly).
    let m = mesh(0.025);
    let sol = fem::solve(&m, &problem(Order::P2, true), &SolveOptions::default()).unwrap();
    let b_c = thick_solenoid_axial_field(R_IN, R_OUT, LEN, J, 0.0);
    for &(r, z) in &[(0.3, 0.2), (0.6, 0.0), (0.6, 0.45), (1.2, 0.8), (2.0, -1.5)] {
        let e = find_element(&sol, Vec2::new(r, z)).expect("point in mesh");
        let b = sol.b_in_element(e, Vec2::new(r, z)).unwrap();
        let be = exact_b(Vec2::new(r, z));
        let err = (b - be).norm();
        eprintln!(
            "solenoid P2 at (r, z) = ({r}, {z}): B = {}, exact {}, |ΔB|/B_centre {:.2e}",
            sci(b.as_slice()),
            sci(be.as_slice()),
            err / b_c
        );
        // Pointwise errors decrease like h² (checked down to h = 0.0125); at h = 0.025 they
        // are ≤ 4e-4 B_centre inside the bore and winding, ~3e-3 next to a winding corner.
        assert!(err < if z.abs() > 0.4 { 5e-3 } else { 1e-3 } * b_c);
    }
    // On the axis: elements with an edge on r = 0, evaluated on that edge.
    let space = sol.space();
    let mut checked = 0;
    for e in 0..space.n_elements() {
        let g = space.geometry(e);
        let on_axis: Vec<usize> = (0..3).filter(|&k| g.vertices[k][0] == 0.0).collect();
        if on_axis.len() != 2 {
            continue;
        }
        let mut lam = [0.0; 3];
        lam[on_axis[0]] = 0.5;
        lam[on_axis[1]] = 0.5;
        let z = g.point(&lam)[1];
        if ![0.0, 0.3, 0.5, 1.0, 2.0]
            .iter()
            .any(|&zz: &f64| (z - zz).abs() < 0.0126)
        {
            continue;
        }
        let (a, b) = sol.eval_in_element(e, lam).unwrap();
        let bz = thick_solenoid_axial_field(R_IN, R_OUT, LEN, J, z);
        eprintln!(
            "axis z = {z:.4}: B_z = {:.7} T, exact {bz:.7} T (ΔB/B_centre {:.2e})",
            b.y,
            (b.y - bz) / b_c
        );
        assert_eq!(a, 0.0);
        assert_eq!(b.x, 0.0, "B_r must vanish exactly on the axis");
        assert!(
            (b.y - bz).abs() < 1e-3 * b_c,
            "axis z = {z}: {} vs {bz}",
            b.y
        );
        checked += 1;
    }
    assert!(checked >= 5);
    eprintln!(
        "axis: {checked} points within 1e-3·B_centre (B_centre = {b_c:.6} T); B_r = 0 exactly"
    );
}

#[test]
fn axisymmetric_energy_equals_half_flux_linkage_times_current() {
    // Homogeneous Dirichlet box: W = ½ ∫ J·A dV = ½ λ I exactly for the discrete solution.
    let m = mesh(0.05);
    for order in [Order::P1, Order::P2] {
        let sol = fem::solve(&m, &problem(order, false), &SolveOptions::default()).unwrap();
        let w = sol.energy();
        let lam = sol.flux_linkage("coil").unwrap();
        let i = sol.circuit_current("coil").unwrap();
        eprintln!("{order:?}: W = {w:.8e} J, ½λI = {:.8e} J", 0.5 * lam * i);
        assert!((w - 0.5 * lam * i).abs() < 1e-9 * w);
    }
}

//! Nonlinear iron: the steel B–H curve (monotone cubic, μ0 extrapolation, table validation),
//! consistency of the Newton Jacobian with the residual, quadratic convergence of
//! Newton–Raphson on saturated iron (planar E-core with an air gap, axisymmetric iron plunger
//! in a solenoid), co-energy/flux-linkage identity, and the not-converged error.

use fluxmap::fem::{
    self, BhCurve, BhError, BoundaryCondition, Discretization, FemError, Formulation, Order,
    Problem, RegionSpec, SolveOptions, testmesh,
};
use fluxmap::math::MU0;
use fluxmap::math::Vec2;
use std::sync::Arc;

/// Copy of `shared/data/steel_bh.csv`, used only if the shared file is not beside the repo.
const STEEL_FALLBACK: &str = "# fallback copy of shared/data/steel_bh.csv
H_A_per_m,B_T
0.0000e+00,0.00
5.5023e+00,0.05
1.1018e+01,0.10
1.6562e+01,0.15
2.2149e+01,0.20
2.7798e+01,0.25
3.3528e+01,0.30
3.9363e+01,0.35
4.5335e+01,0.40
5.1479e+01,0.45
5.7842e+01,0.50
6.4481e+01,0.55
7.1470e+01,0.60
7.8906e+01,0.65
8.6910e+01,0.70
9.5644e+01,0.75
1.0532e+02,0.80
1.1620e+02,0.85
1.2868e+02,0.90
1.4322e+02,0.95
1.6050e+02,1.00
1.8139e+02,1.05
2.0711e+02,1.10
2.3932e+02,1.15
2.8028e+02,1.20
3.3314e+02,1.25
4.0231e+02,1.30
4.9395e+02,1.35
6.1678e+02,1.40
7.8320e+02,1.45
1.0110e+03,1.50
1.3257e+03,1.55
1.7645e+03,1.60
2.3819e+03,1.65
3.2578e+03,1.70
4.5110e+03,1.75
6.3187e+03,1.80
8.9478e+03,1.85
1.2802e+04,1.90
1.8500e+04,1.95
2.6989e+04,2.00
3.9739e+04,2.05
5.9047e+04,2.10
";

fn steel_text() -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/steel_bh.csv");
    std::fs::read_to_string(p).unwrap_or_else(|_| STEEL_FALLBACK.to_string())
}

fn steel() -> Arc<BhCurve> {
    Arc::new(BhCurve::from_csv_str(&steel_text()).expect("steel table"))
}

#[test]
fn steel_curve_interpolates_monotonically_and_extrapolates_with_mu0() {
    let c = steel();
    let pts: Vec<(f64, f64)> = c.points().collect();
    assert_eq!(pts.len(), 43);
    for &(h, b) in &pts {
        assert!((c.h(b) - h).abs() <= 1e-9 * h.max(1.0), "knot B = {b}");
    }
    // Monotone and C¹ inside the table, sampled densely.
    let mut prev = -1.0;
    for k in 0..=21000 {
        let b = 2.1 * k as f64 / 21000.0;
        let (h, dh) = c.h_and_dh(b);
        assert!(h > prev && dh > 0.0, "not monotone at B = {b}");
        prev = h;
    }
    // μ0-slope extrapolation above 2.1 T, C¹ across the last point.
    assert!(c.is_c1_at_end());
    let (_, dl) = c.h_and_dh(2.1 - 1e-9);
    assert!((dl * MU0 - 1.0).abs() < 1e-6);
    let (h, dh) = c.h_and_dh(2.3);
    assert!((h - (5.9047e4 + 0.2 / MU0)).abs() < 1e-6 * h);
    assert!((dh * MU0 - 1.0).abs() < 1e-14);
    // Energy density = ∫ H dB (Simpson on a fine grid, piecewise per knot interval).
    let simpson = |b1: f64| {
        let n = 20000;
        let hstep = b1 / n as f64;
        let mut s = c.h(0.0) + c.h(b1);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * c.h(i as f64 * hstep);
        }
        s * hstep / 3.0
    };
    for &b in &[0.3, 1.0, 1.62, 2.1, 2.4] {
        let w = c.energy_density(b);
        let ws = simpson(b);
        assert!((w - ws).abs() < 1e-6 * ws, "B = {b}: {w} vs {ws}");
        assert!((w + c.coenergy_density(b) - b * c.h(b)).abs() < 1e-9 * b * c.h(b));
        assert!((c.b_of_h(c.h(b)) - b).abs() < 1e-13);
    }
    // ν(B²) and dν/dB² agree with finite differences; tangent eigenvalues are bounded.
    for &b in &[0.2, 0.9, 1.5, 1.9, 2.2] {
        let b2 = b * b;
        let d = 1e-6 * b2;
        let fd = (c.nu(b2 + d) - c.nu(b2 - d)) / (2.0 * d);
        assert!(
            (c.dnu_db2(b2) - fd).abs() < 1e-5 * fd.abs().max(1.0),
            "B = {b}: {} vs {fd}",
            c.dnu_db2(b2)
        );
    }
    let (nu0, dh0) = c.nu_and_dh(0.0);
    assert!(nu0 > 0.0 && nu0 == dh0);
    eprintln!(
        "steel: μr(0) = {:.0}, μr(1.5 T) = {:.0}, μr(2.1 T) = {:.1}",
        c.mu_r_initial(),
        1.5 / (MU0 * c.h(1.5)),
        2.1 / (MU0 * c.h(2.1))
    );
}

#[test]
fn non_monotone_table_is_an_error_naming_the_line() {
    let text = steel_text();
    // Break the row 1.40 T: give it a B below the previous one.
    let bad = text.replace("6.1678e+02,1.40", "6.1678e+02,1.34");
    let line = bad
        .lines()
        .position(|l| l.starts_with("6.1678e+02"))
        .unwrap()
        + 1;
    match BhCurve::from_csv_str(&bad) {
        Err(e @ BhError::NotMonotone { .. }) => {
            let BhError::NotMonotone { line: l, b, .. } = e.clone() else {
                unreachable!()
            };
            assert_eq!(l, line);
            assert_eq!(b, 1.34);
            let msg = e.to_string();
            eprintln!("{msg}");
            assert!(msg.contains(&format!("line {line}")));
        }
        other => panic!("expected NotMonotone, got {other:?}"),
    }
    // Decreasing H, a repeated point, garbage, negative values, too short.
    let dec = text.replace("1.0532e+02,0.80", "9.0e+01,0.80");
    assert!(matches!(
        BhCurve::from_csv_str(&dec),
        Err(BhError::NotMonotone { .. })
    ));
    assert!(matches!(
        BhCurve::from_csv_str("0,0\n10,0.1\n10,0.1\n"),
        Err(BhError::NotMonotone { line: 3, .. })
    ));
    assert!(matches!(
        BhCurve::from_csv_str("H,B\n0,0\n1,x\n"),
        Err(BhError::Parse { line: 3, .. })
    ));
    assert!(matches!(
        BhCurve::from_csv_str("0,0\n-1,0.1\n"),
        Err(BhError::InvalidValue { .. })
    ));
    assert!(matches!(
        BhCurve::from_csv_str("0,0\n"),
        Err(BhError::TooShort { .. })
    ));
    // Bounds: H ≤ 1e10 A/m, B ≤ 100 T, at most 100 000 rows.
    for row in ["2e10,1.0", "1e3,150", "inf,1.0"] {
        assert!(
            matches!(
                BhCurve::from_csv_str(&format!("0,0\n{row}\n")),
                Err(BhError::InvalidValue { line: 2, .. })
            ),
            "{row}"
        );
    }
    let long: String = (0..=100_000)
        .map(|i| format!("{i},{}\n", i as f64 * 1e-4))
        .collect();
    let e = BhCurve::from_csv_str(&long).unwrap_err();
    assert!(matches!(e, BhError::TooLong { .. }), "{e}");
    assert!(e.to_string().contains("100000 rows"), "{e}");
    let ok: String = (0..100_000)
        .map(|i| format!("{i},{}\n", i as f64 * 1e-4))
        .collect();
    assert!(BhCurve::from_csv_str(&ok).is_ok());
    assert!(matches!(
        BhCurve::from_csv_str("0,0.5\n1,0.6\n"),
        Err(BhError::NotThroughOrigin { .. })
    ));
}

// ---------------------------------------------------------------- E-core inductor

/// Planar E-core with an air gap in the centre leg, two coil windows, in a Dirichlet box.
fn ecore_mesh(h: f64) -> fluxmap::mesh::Mesh2d {
    testmesh::ecore(
        &[4.0 * h, h, h, h, h, h, 4.0 * h],
        &[4.0 * h, h, h, 0.02, h, h, 4.0 * h],
    )
}

fn ecore_problem(order: Order, current: f64) -> Problem {
    testmesh::ecore_problem(order, current, steel())
}

/// Observed local convergence orders `log(r_{k+1}/r_k) / log(r_k/r_{k-1})` of the tail,
/// over residuals above the round-off floor (≈1e-13 for these problems).
fn tail_orders(h: &[f64]) -> Vec<f64> {
    h.windows(3)
        .filter(|w| w[0] < 0.05 && w[2] > 1e-11)
        .map(|w| (w[2] / w[1]).ln() / (w[1] / w[0]).ln())
        .collect()
}

#[test]
fn jacobian_is_the_derivative_of_the_residual() {
    let cases = [
        (
            "E-core P1",
            ecore_mesh(0.05),
            ecore_problem(Order::P1, 1000.0),
            0.15,
        ),
        (
            "E-core P2",
            ecore_mesh(0.05),
            ecore_problem(Order::P2, 1000.0),
            0.15,
        ),
        (
            "plunger P1",
            plunger(0.05, Order::P1).0,
            plunger(0.05, Order::P1).1,
            0.3,
        ),
        (
            "plunger P2",
            plunger(0.05, Order::P2).0,
            plunger(0.05, Order::P2).1,
            0.3,
        ),
    ];
    for (order, mesh, problem, amp) in cases {
        let disc = Discretization::new(&mesh, &problem).unwrap();
        let nf = disc.n_free();
        // A state with |B| ranging over the whole curve: a multiple of the linear solution.
        let coords = disc.space().dof_coords();
        let free_coords: Vec<Vec2> = disc.free_dofs().iter().map(|&d| coords[d]).collect();
        let u_free: Vec<f64> = free_coords
            .iter()
            .map(|p| amp * (1.0 - p.x * p.x) * (1.0 - p.y * p.y) * (3.0 * p.x + 1.0).sin())
            .collect();
        let v_free: Vec<f64> = free_coords
            .iter()
            .map(|p| (2.0 * p.y).cos() * (1.0 - p.x * p.x))
            .collect();
        let u = disc.expand(&u_free);
        let mut r0 = vec![0.0; nf];
        let mut vals = vec![0.0; disc.pattern().unwrap().nnz()];
        disc.evaluate(&u, &mut r0, Some(&mut vals)).unwrap();
        let mut jv = vec![0.0; nf];
        disc.pattern().unwrap().sym_matvec(&vals, &v_free, &mut jv);
        let eps = 1e-6;
        let up: Vec<f64> = u_free
            .iter()
            .zip(&v_free)
            .map(|(a, b)| a + eps * b)
            .collect();
        let um: Vec<f64> = u_free
            .iter()
            .zip(&v_free)
            .map(|(a, b)| a - eps * b)
            .collect();
        let (mut rp, mut rm) = (vec![0.0; nf], vec![0.0; nf]);
        disc.evaluate(&disc.expand(&up), &mut rp, None).unwrap();
        disc.evaluate(&disc.expand(&um), &mut rm, None).unwrap();
        let mut num = 0.0;
        let mut den = 0.0;
        for i in 0..nf {
            let fd = (rp[i] - rm[i]) / (2.0 * eps);
            num += (fd - jv[i]).powi(2);
            den += jv[i] * jv[i];
        }
        let rel = (num / den).sqrt();
        eprintln!("{order:?}: |J v − FD| / |J v| = {rel:.2e}");
        assert!(rel < 1e-6, "{order:?} Jacobian inconsistent: {rel}");
    }
}

#[test]
fn newton_converges_quadratically_on_saturated_ecore() {
    let mesh = ecore_mesh(0.025);
    for order in [Order::P1, Order::P2] {
        let mut solver =
            fem::MagnetostaticSolver::new(&mesh, &ecore_problem(order, 1000.0)).unwrap();
        let sol = solver.solve(&SolveOptions::default()).unwrap();
        let hist = &sol.newton.residual_history;
        let orders = tail_orders(hist);
        let h: Vec<String> = hist.iter().map(|v| format!("{v:.2e}")).collect();
        eprintln!(
            "E-core {order:?} ({} free DOFs): {} Newton steps, steps {:?}\n  residuals [{}]\n  tail orders {orders:.2?}",
            solver.discretization().n_free(),
            sol.newton.iterations,
            sol.newton.step_lengths,
            h.join(", ")
        );
        assert!(*hist.last().unwrap() <= 1e-10);
        assert!(sol.newton.iterations <= 30);
        assert!(
            orders.last().is_some_and(|&p| p > 1.6),
            "tail orders {orders:?}"
        );
        // The gap field is saturated-iron limited: below μ0 N I / g.
        let e_gap = (0..sol.space().n_elements())
            .find(|&e| sol.region_names()[sol.element_region(e)] == "gap")
            .unwrap();
        let b = sol.b_elements()[e_gap];
        let b_ideal = MU0 * 100.0 * 1000.0 / 0.04;
        eprintln!(
            "  gap B = {:.4} T (ideal-iron bound μ0NI/g = {b_ideal:.3} T)",
            b.norm()
        );
        let iron_b_max = sol
            .b_elements()
            .iter()
            .enumerate()
            .filter(|(e, _)| sol.region_names()[sol.element_region(*e)] == "iron")
            .map(|(_, b)| b.norm())
            .fold(0.0, f64::max);
        eprintln!("  max |B| in iron {iron_b_max:.3} T");
        assert!(
            iron_b_max > 1.8,
            "the test must exercise the saturated part of the curve"
        );
        let t = &sol.timings;
        eprintln!(
            "  timings: assembly {:.3} s ({} evals), symbolic {:.3} s, numeric {:.3} s ({}), solve {:.3} s",
            t.assembly, t.n_assemblies, t.symbolic, t.numeric, t.n_factorizations, t.solve
        );
        assert_eq!(t.n_factorizations, sol.newton.iterations);
    }
}

#[test]
fn coenergy_derivative_is_flux_linkage() {
    // dW'/dI = λ for the discrete nonlinear solution (same quadrature everywhere).
    let mesh = ecore_mesh(0.05);
    let i0 = 600.0;
    let d = 1.0;
    let mut solver = fem::MagnetostaticSolver::new(&mesh, &ecore_problem(Order::P2, i0)).unwrap();
    let opts = SolveOptions {
        tolerance: 1e-12,
        ..Default::default()
    };
    let s0 = solver.solve(&opts).unwrap();
    let lam = s0.flux_linkage("coil").unwrap();
    solver.set_circuit_current("coil", i0 + d).unwrap();
    let wp = solver.solve(&opts).unwrap().coenergy();
    solver.set_circuit_current("coil", i0 - d).unwrap();
    let wm = solver.solve(&opts).unwrap().coenergy();
    let dw = (wp - wm) / (2.0 * d);
    eprintln!(
        "E-core P2 at I = {i0} A: λ = {lam:.9e} Wb, dW'/dI = {dw:.9e} (rel {:.2e}); W = {:.6e} J, W' = {:.6e} J",
        (dw - lam) / lam,
        s0.energy(),
        s0.coenergy()
    );
    assert!(((dw - lam) / lam).abs() < 1e-6);
    // Saturation: co-energy exceeds energy.
    assert!(s0.coenergy() > s0.energy());
}

#[test]
fn newton_reports_non_convergence_as_an_error() {
    let mesh = ecore_mesh(0.05);
    let opts = SolveOptions {
        max_iterations: 2,
        ..Default::default()
    };
    match fem::solve(&mesh, &ecore_problem(Order::P1, 1000.0), &opts) {
        Err(FemError::NotConverged {
            iterations,
            history,
            residual,
            ..
        }) => {
            assert_eq!(iterations, 2);
            assert_eq!(history.len(), 3);
            assert!(residual > 1e-10);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

/// Iron cylinder (r < 0.3, |z| < 0.6) inside a thick solenoid, in a zero-A box.
fn plunger(h: f64, order: Order) -> (fluxmap::mesh::Mesh2d, Problem) {
    let rs = testmesh::graded(&[0.0, 0.3, 0.4, 0.5, 1.5], &[h, h, h, 3.0 * h]);
    let zs = testmesh::graded(
        &[-1.5, -0.6, -0.5, 0.5, 0.6, 1.5],
        &[3.0 * h, h, h, h, 3.0 * h],
    );
    let mesh = testmesh::rectangle(&rs, &zs, &["air", "iron", "coil"], |p| {
        if p.x < 0.3 && p.y.abs() < 0.6 {
            1
        } else if p.x > 0.4 && p.x < 0.5 && p.y.abs() < 0.5 {
            2
        } else {
            0
        }
    });
    let mut problem = Problem::new(Formulation::Axisymmetric, order)
        .region("air", RegionSpec::air())
        .region("iron", RegionSpec::nonlinear(steel()))
        .region("coil", RegionSpec::air().with_current_density(2.0e7));
    for b in ["xmax", "ymin", "ymax"] {
        problem = problem.boundary(b, BoundaryCondition::Dirichlet(0.0));
    }
    (mesh, problem)
}

#[test]
fn axisymmetric_iron_plunger_newton() {
    let (mesh, problem) = plunger(0.025, Order::P2);
    let sol = fem::solve(&mesh, &problem, &SolveOptions::default()).unwrap();
    let hist = &sol.newton.residual_history;
    let orders = tail_orders(hist);
    let hs: Vec<String> = hist.iter().map(|v| format!("{v:.2e}")).collect();
    eprintln!(
        "axisym plunger P2: {} steps, residuals [{}], tail orders {orders:.2?}",
        sol.newton.iterations,
        hs.join(", ")
    );
    assert!(*hist.last().unwrap() <= 1e-10);
    assert!(
        orders.last().is_some_and(|&p| p > 1.6),
        "tail orders {orders:?}"
    );
    // Field at the centre of the plunger, on the axis: iron saturated well above 2 T.
    let e = (0..sol.space().n_elements())
        .find(|&e| {
            let g = sol.space().geometry(e);
            g.barycentric(Vec2::zeros()).iter().all(|&l| l >= -1e-12)
        })
        .unwrap();
    let lam = sol.space().geometry(e).barycentric(Vec2::zeros());
    let (_, b) = sol.eval_in_element(e, lam).unwrap();
    eprintln!("plunger centre (axis): B = ({:.2e}, {:.4}) T", b.x, b.y);
    assert!(b.y > 2.1 && b.x.abs() < 1e-9 * b.y);
}

#[test]
fn all_line_searches_converge_energy_is_fastest() {
    let mesh = ecore_mesh(0.05);
    let mut its = Vec::new();
    for ls in [fem::LineSearch::Energy, fem::LineSearch::Backtracking] {
        let opts = SolveOptions {
            line_search: ls,
            ..Default::default()
        };
        let sol = fem::solve(&mesh, &ecore_problem(Order::P1, 1000.0), &opts).unwrap();
        eprintln!("{ls:?}: {} iterations", sol.newton.iterations);
        its.push(sol.newton.iterations);
    }
    assert!(its[0] <= its[1]);
    // Full Newton steps from A = 0 overshoot into deep saturation; it must either converge
    // or report non-convergence, never return silently.
    let opts = SolveOptions {
        line_search: fem::LineSearch::None,
        max_iterations: 60,
        ..Default::default()
    };
    match fem::solve(&mesh, &ecore_problem(Order::P1, 1000.0), &opts) {
        Ok(s) => assert!(*s.newton.residual_history.last().unwrap() <= 1e-10),
        Err(FemError::NotConverged { .. }) => {}
        Err(e) => panic!("unexpected error {e}"),
    }
}

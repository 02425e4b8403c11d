//! Weighted Maxwell stress tensor (eggshell) force and torque against exact 2-D results:
//! (a) two parallel round conductors (with the exact image correction of the A = 0 outer
//! circle), (b) torque on a uniformly magnetized cylinder in a uniform applied field for
//! several angles, (c) zero force/torque on a lone centred magnet, (d) independence of the
//! shell choice, (e) convergence under refinement, (f) virtual-work cross-check (co-energy
//! difference under a rigid virtual displacement of the body), plus error cases.

use fluxmap::fem::{
    self, BoundaryCondition, Circuit, FemError, Formulation, MagnetDirection, Order, PointFn,
    Problem, RegionSpec, ShellWeight, SolveOptions, StressOptions, testmesh,
};
use fluxmap::math::MU0;
use fluxmap::math::Vec2;
use fluxmap::mesh::{Geometry, Mesh2d, MeshOptions, mesh_geometry};
use std::f64::consts::PI;
use std::time::Instant;

// ------------------------------------------------------------------ two conductors

const A_W: f64 = 0.01; // conductor radius (m)
const D: f64 = 0.05; // centre distance (m)
const R_OUT: f64 = 0.25; // outer A = 0 circle (m)
const I1: f64 = 1000.0;
const I2: f64 = 600.0;

fn two_wire_mesh(h: f64) -> Mesh2d {
    let mut g = Geometry::new();
    let outer = g.add_boundary("outer");
    let iface = g.add_boundary("iface");
    g.add_circle(Vec2::zeros(), R_OUT, outer);
    g.add_circle(Vec2::new(-D / 2.0, 0.0), A_W, iface);
    g.add_circle(Vec2::new(D / 2.0, 0.0), A_W, iface);
    g.add_label("air", Vec2::new(0.0, 0.1), 8.0 * h);
    g.add_label("w1", Vec2::new(-D / 2.0, 0.0), h);
    g.add_label("w2", Vec2::new(D / 2.0, 0.0), h);
    let opts = MeshOptions {
        max_arc_angle_deg: 20.0,
        ..Default::default()
    };
    mesh_geometry(&g, &opts).expect("two-wire mesh")
}

fn two_wire_problem(order: Order) -> Problem {
    Problem::new(Formulation::Planar { depth: 1.0 }, order)
        .region("air", RegionSpec::air())
        .region("w1", RegionSpec::air())
        .region("w2", RegionSpec::air())
        .circuit(Circuit::new("c1", I1, &[("w1", 1.0)]))
        .circuit(Circuit::new("c2", I2, &[("w2", 1.0)]))
        .boundary("outer", BoundaryCondition::Dirichlet(0.0))
}

/// Force per length on a line current `i` at `p` from line currents `(q, iq)`:
/// `F = −μ0 i iq (p − q) / (2π |p − q|²)` (like currents attract).
fn line_force(p: Vec2, i: f64, sources: &[(Vec2, f64)]) -> Vec2 {
    let mut f = Vec2::zeros();
    for &(q, iq) in sources {
        let d = p - q;
        f -= d * (MU0 * i * iq / (2.0 * PI * d.norm_squared()));
    }
    f
}

/// Exact force per length on wire 2 inside the A = 0 circle: wire 1, its image −I1 at the
/// inverse point, and wire 2's own image −I2 (the round conductors act as line currents:
/// mean-value property of the harmonic external field).
fn exact_force_w2() -> Vec2 {
    let p1 = Vec2::new(-D / 2.0, 0.0);
    let p2 = Vec2::new(D / 2.0, 0.0);
    let inv = |p: Vec2| p * (R_OUT * R_OUT / p.norm_squared());
    line_force(p2, I2, &[(p1, I1), (inv(p1), -I1), (inv(p2), -I2)])
}

fn solve_two_wires(order: Order, h: f64) -> (Mesh2d, Problem, fem::Solution) {
    let mesh = two_wire_mesh(h);
    let problem = two_wire_problem(order);
    let sol = fem::solve(&mesh, &problem, &SolveOptions::default()).expect("two-wire solve");
    (mesh, problem, sol)
}

#[test]
fn force_between_parallel_conductors() {
    let exact = exact_force_w2();
    let bare = MU0 * I1 * I2 / (2.0 * PI * D);
    eprintln!(
        "exact F_x on w2 = {:.6} N/m (bare μ0 I1 I2/(2π d) = {bare:.6}, image correction {:.3} %)",
        exact.x,
        100.0 * (exact.x + bare) / bare
    );
    assert!(exact.x < 0.0 && exact.y == 0.0);
    let mut table = Vec::new();
    for order in [Order::P1, Order::P2] {
        let mut errs = Vec::new();
        for h in [A_W / 2.0, A_W / 4.0, A_W / 8.0] {
            let (_, problem, sol) = solve_two_wires(order, h);
            let t0 = Instant::now();
            let f2 =
                fem::region_force_torque(&sol, &problem, &["w2"], Vec2::new(D / 2.0, 0.0)).unwrap();
            let dt = t0.elapsed();
            let f1 = fem::region_force_torque(&sol, &problem, &["w1"], Vec2::new(-D / 2.0, 0.0))
                .unwrap();
            let err = ((f2.force.x - exact.x).powi(2) + f2.force.y.powi(2)).sqrt() / bare;
            eprintln!(
                "{order:?} h = a/{:.0}: {} elements, F(w2) = ({:.6}, {:.2e}) N/m, rel err \
                 {err:.2e}; F(w1) = ({:.6}, {:.2e}); torque about own centre {:.2e} N; \
                 {} shell elements, {:.2} ms",
                A_W / h,
                sol.space().n_elements(),
                f2.force.x,
                f2.force.y,
                f1.force.x,
                f1.force.y,
                f2.torque,
                f2.shell_elements,
                dt.as_secs_f64() * 1e3
            );
            // Mirror symmetry: F(w1) = −F(w2) up to mesh asymmetry and the images.
            let p1 = Vec2::new(-D / 2.0, 0.0);
            let p2 = Vec2::new(D / 2.0, 0.0);
            let inv = |p: Vec2| Vec2::new(R_OUT * R_OUT / p.x, 0.0);
            let exact_w1 = line_force(p1, I1, &[(p2, I2), (inv(p2), -I2), (inv(p1), -I1)]).x;
            assert!(
                (f1.force.x - exact_w1).abs() < 0.05 * bare,
                "F(w1) = {} vs {exact_w1}",
                f1.force.x
            );
            // A round conductor has no torque about its own axis.
            assert!(f2.torque.abs() < 1e-2 * bare * A_W, "torque {}", f2.torque);
            errs.push(err);
        }
        table.push((order, errs));
    }
    for (order, errs) in &table {
        let rates: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{order:?}: force errors {errs:?}, observed orders {rates:.2?}");
        // Error decreases under refinement and is small on the finest mesh.
        assert!(errs[2] < errs[0], "{order:?}: no convergence {errs:?}");
    }
    let p1 = &table[0].1;
    let p2 = &table[1].1;
    assert!(p1[2] < 1e-2, "P1 finest error {}", p1[2]);
    assert!(p2[2] < 1e-3, "P2 finest error {}", p2[2]);
    assert!(p2[2] < p1[2], "P2 should beat P1");
}

#[test]
fn force_independent_of_shell_choice() {
    let (_, problem, sol) = solve_two_wires(Order::P2, A_W / 4.0);
    let exact = exact_force_w2();
    let bare = MU0 * I1 * I2 / (2.0 * PI * D);
    let mut vals = Vec::new();
    for w in [
        ShellWeight::Layers(1),
        ShellWeight::Layers(2),
        ShellWeight::Layers(3),
        ShellWeight::Layers(5),
        ShellWeight::Laplace,
    ] {
        let t0 = Instant::now();
        let f = fem::region_force_torque_with(
            &sol,
            &problem,
            &["w2"],
            Vec2::zeros(),
            &StressOptions { weight: w },
        )
        .unwrap();
        let dt = t0.elapsed();
        let err = (f.force.x - exact.x).abs() / bare;
        eprintln!(
            "{w:?}: F_x = {:.6} N/m, rel err {err:.2e}, {} shell elements, area {:.3e} m², \
             {:.2} ms",
            f.force.x,
            f.shell_elements,
            f.shell_area,
            dt.as_secs_f64() * 1e3
        );
        assert!(err < 2e-3, "{w:?}: rel err {err}");
        vals.push(f.force.x);
    }
    let spread = vals.iter().cloned().fold(f64::MIN, f64::max)
        - vals.iter().cloned().fold(f64::MAX, f64::min);
    eprintln!(
        "spread over shell choices: {:.2e} of the force",
        spread / bare
    );
    assert!(spread < 2e-3 * bare, "shell dependence {spread}");
}

#[test]
fn virtual_work_cross_check() {
    // Rigid virtual displacement δ·g·x̂ of w2 (g = the shell weight): F_x = dW'/dx at
    // constant currents, by a central difference of the co-energy on the deformed meshes
    // (same topology, so the discretization error cancels to first order).
    let h = A_W / 4.0;
    let (mesh, problem, sol) = solve_two_wires(Order::P2, h);
    let w = fem::shell_weight(&sol, &problem, &["w2"], ShellWeight::Layers(2)).unwrap();
    let delta = 1e-3 * h;
    let mut wc = Vec2::zeros();
    for (k, s) in [1.0, -1.0].iter().enumerate() {
        let mut m = mesh.clone();
        for (n, p) in m.nodes.iter_mut().enumerate() {
            p.x += s * delta * w.g[n];
        }
        wc[k] = fem::solve(&m, &problem, &SolveOptions::default())
            .unwrap()
            .coenergy();
    }
    let f_vw = (wc[0] - wc[1]) / (2.0 * delta);
    let f_mst = fem::region_force_torque(&sol, &problem, &["w2"], Vec2::zeros())
        .unwrap()
        .force
        .x;
    let exact = exact_force_w2()[0];
    eprintln!(
        "virtual work F_x = {f_vw:.6} N/m, stress tensor {f_mst:.6}, exact {exact:.6} \
         (VW−MST {:.2e} relative)",
        (f_vw - f_mst).abs() / exact.abs()
    );
    assert!((f_vw - exact).abs() < 2e-3 * exact.abs());
    assert!((f_vw - f_mst).abs() < 2e-3 * exact.abs());
}

// ------------------------------------------------------------------ magnets

const A_M: f64 = 0.5; // magnet radius (m)
const HC: f64 = 8.0e5; // A/m (μr = 1: M = H_c, B_r ≈ 1.005 T)

fn magnet_case(
    order: Order,
    h: f64,
    mu_r: f64,
    alpha: f64,
    b0: f64,
    phi_b: f64,
) -> (Problem, fem::Solution, f64) {
    let mesh = testmesh::disk(&[A_M, 2.0], &["magnet", "air"], h, None);
    let area: f64 = (0..mesh.triangles.len())
        .filter(|&e| mesh.triangle_region[e] == 0)
        .map(|e| {
            let t = mesh.triangles[e];
            let (a, b, c) = (mesh.nodes[t[0]], mesh.nodes[t[1]], mesh.nodes[t[2]]);
            0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y))
        })
        .sum();
    let (bx, by) = (b0 * phi_b.cos(), b0 * phi_b.sin());
    let problem = Problem::new(Formulation::Planar { depth: 1.0 }, order)
        .region(
            "magnet",
            RegionSpec::linear(mu_r).with_magnet(HC, MagnetDirection::Angle(alpha)),
        )
        .region("air", RegionSpec::air())
        .boundary(
            "outer",
            // Uniform applied field: A = B0x y − B0y x.
            BoundaryCondition::DirichletFn(PointFn::new(move |p| bx * p.y - by * p.x)),
        );
    let sol = fem::solve(&mesh, &problem, &SolveOptions::default()).expect("magnet solve");
    (problem, sol, area)
}

/// Exact torque per length on a magnet cylinder (radius a, permeability μr, coercivity
/// H_c along α) inside the Dirichlet circle R with A(R) = B0 R sin(θ − φ) (uniform field
/// B0 along φ). In the air annulus A = Σ_k (c_k ρ + d_k/ρ) sin(θ − β_k) with k = 1 the
/// magnet part (A(R) = 0, β = α) and k = 2 the applied part (no magnet, β = φ); the stress
/// integral on any circle in the annulus gives τ = (2π/μ0)(d1 c2 − c1 d2) sin(φ − α).
/// (R → ∞: τ = π a² H_c B0 · 2μr/(μr + 1) · sin(φ − α).)
fn exact_magnet_torque(mu_r: f64, alpha: f64, b0: f64, phi: f64) -> f64 {
    let (a, r) = (A_M, 2.0);
    let nu0 = 1.0 / MU0;
    // Part 1: C = d1 (1/a² − 1/R²), −ν0 C/μr + H_c = ν0 d1 (1/R² + 1/a²), c1 = −d1/R².
    let d1 = HC / (nu0 * ((1.0 / (a * a) - 1.0 / (r * r)) / mu_r + 1.0 / (a * a) + 1.0 / (r * r)));
    let c1 = -d1 / (r * r);
    // Part 2: d2 = k c2, k = a² (μr − 1)/(μr + 1), c2 = B0 − d2/R².
    let k = a * a * (mu_r - 1.0) / (mu_r + 1.0);
    let d2 = k * b0 / (1.0 + k / (r * r));
    let c2 = b0 - d2 / (r * r);
    2.0 * PI / MU0 * (d1 * c2 - c1 * d2) * (phi - alpha).sin()
}

#[test]
fn torque_on_magnet_in_uniform_field() {
    // μr = 1: τ = S (M × B0)_z = S H_c B0 sin(φ_B − α) with S the polygonal magnet area —
    // exact for the discrete solution too (superposition; the self-field exerts no torque;
    // the Dirichlet circle's image of the dipole is parallel to M), so it is checked to
    // round-off. μr = 2: the permeable magnet changes both the applied field inside and its
    // own dipole; compared with the exact circle solution (error O(h²) from the polygonal
    // interface and the discretization), with convergence under refinement.
    let b0 = 0.4;
    let cases = [
        (0.0, PI / 2.0),
        (PI / 6.0, 0.0),
        (0.55, 2.0),
        (1.0, 1.0 + PI),
    ];
    for (alpha, phi) in cases {
        let (problem, sol, s) = magnet_case(Order::P2, 0.1, 1.0, alpha, b0, phi);
        let ft = fem::region_force_torque(&sol, &problem, &["magnet"], Vec2::zeros()).unwrap();
        let exact = s * HC * b0 * (phi - alpha).sin();
        let scale = s * HC * b0;
        let err = (ft.torque - exact).abs() / scale;
        let ferr = (ft.force.x.abs() + ft.force.y.abs()) * A_M / scale;
        eprintln!(
            "μr = 1, α = {alpha:.3}, φ_B = {phi:.3}: τ = {:.6} N, exact S·M·B0·sin = {exact:.6} \
             (rel err {err:.1e}), |F|·a/(S M B0) = {ferr:.1e}",
            ft.torque
        );
        assert!(err < 1e-10, "torque error {err}");
        assert!(ferr < 1e-10, "spurious force {ferr}");
        // Torque about another point: same (zero net force).
        let ft2 =
            fem::region_force_torque(&sol, &problem, &["magnet"], Vec2::new(0.7, -0.4)).unwrap();
        assert!((ft2.torque - ft.torque).abs() < 1e-10 * scale);
    }
    let mu_r = 2.0;
    for (alpha, phi) in [(0.0, PI / 2.0), (0.55, 2.0), (PI / 6.0, -2.5)] {
        let exact = exact_magnet_torque(mu_r, alpha, b0, phi);
        let scale = PI * A_M * A_M * HC * b0;
        let mut errs = Vec::new();
        for order in [Order::P1, Order::P2] {
            for h in [0.1, 0.05, 0.025] {
                let (problem, sol, _) = magnet_case(order, h, mu_r, alpha, b0, phi);
                let ft =
                    fem::region_force_torque(&sol, &problem, &["magnet"], Vec2::zeros()).unwrap();
                let err = (ft.torque - exact).abs() / scale;
                let ferr = (ft.force.x.abs() + ft.force.y.abs()) * A_M / scale;
                eprintln!(
                    "μr = {mu_r}, {order:?}, α = {alpha:.3}, φ_B = {phi:.3}, h = {h}: τ = {:.3} N, \
                     exact {exact:.3} (rel err {err:.2e}), |F|·a/(πa² M B0) = {ferr:.1e}",
                    ft.torque
                );
                assert!(err < 2e-2, "torque error {err}");
                assert!(ferr < 1e-2, "spurious force {ferr}");
                errs.push(err);
            }
        }
        let rates =
            |e: &[f64]| -> Vec<f64> { e.windows(2).map(|w| (w[0] / w[1]).log2()).collect() };
        eprintln!(
            "  torque errors P1 {:?} (orders {:.2?}), P2 {:?} (orders {:.2?})",
            &errs[..3],
            rates(&errs[..3]),
            &errs[3..],
            rates(&errs[3..])
        );
        // (e) convergence: the finest P2 error is well below the coarsest, and small.
        assert!(errs[5] < 0.3 * errs[3], "P2 torque not converging {errs:?}");
        assert!(errs[5] < 2e-3, "P2 finest torque error {}", errs[5]);
        assert!(errs[2] < 0.5 * errs[0], "P1 torque not converging {errs:?}");
    }
}

#[test]
fn lone_magnet_has_no_force_or_torque() {
    let (problem, sol, s) = magnet_case(Order::P2, 0.05, 1.0, 0.7, 0.0, 0.0);
    let scale = s * HC * MU0 * HC; // S · M · B_r: the natural force·length scale
    for w in [
        ShellWeight::Layers(1),
        ShellWeight::Layers(3),
        ShellWeight::Laplace,
    ] {
        let ft = fem::region_force_torque_with(
            &sol,
            &problem,
            &["magnet"],
            Vec2::new(0.3, -0.2), // off-centre torque point: zero net force ⇒ same zero torque
            &StressOptions { weight: w },
        )
        .unwrap();
        eprintln!(
            "lone magnet {w:?}: F = ({:.2e}, {:.2e}) N/m, τ = {:.2e} N (scale S·M·Br = {scale:.3e})",
            ft.force.x, ft.force.y, ft.torque
        );
        assert!(ft.force.x.abs() + ft.force.y.abs() < 1e-4 * scale / A_M);
        assert!(ft.torque.abs() < 1e-4 * scale);
    }
}

// ------------------------------------------------------------------ errors

#[test]
fn stress_errors_name_the_problem() {
    let (problem, sol, _) = magnet_case(Order::P1, 0.2, 1.0, 0.0, 0.1, 1.0);
    let e = fem::region_force_torque(&sol, &problem, &["rotor"], Vec2::zeros()).unwrap_err();
    assert!(matches!(e, FemError::UnknownRegion { .. }), "{e}");
    assert!(e.to_string().contains("rotor"));
    let e = fem::region_force_torque(&sol, &problem, &[], Vec2::zeros()).unwrap_err();
    assert!(matches!(e, FemError::InvalidOption(_)), "{e}");
    // A body reaching the mesh boundary: no shell possible.
    let e =
        fem::region_force_torque(&sol, &problem, &["magnet", "air"], Vec2::zeros()).unwrap_err();
    assert!(
        matches!(e, FemError::InvalidRegion { .. }) && e.to_string().contains("mesh boundary"),
        "{e}"
    );
    // The air around a magnet, as a body, touches the (non-air) magnet.
    let e = fem::region_force_torque(&sol, &problem, &["air"], Vec2::zeros()).unwrap_err();
    assert!(e.to_string().contains("non-air region 'magnet'"), "{e}");
    let e = fem::region_force_torque_with(
        &sol,
        &problem,
        &["magnet"],
        Vec2::zeros(),
        &StressOptions {
            weight: ShellWeight::Layers(0),
        },
    )
    .unwrap_err();
    assert!(matches!(e, FemError::InvalidOption(_)));
    let e = fem::region_force_torque(&sol, &problem, &["magnet"], Vec2::new(f64::NAN, 0.0))
        .unwrap_err();
    assert!(matches!(e, FemError::InvalidOption(_)));
    // Wrong problem (formulation) / missing region spec.
    let mut other = problem.clone();
    other.formulation = Formulation::Axisymmetric;
    assert!(fem::region_force_torque(&sol, &other, &["magnet"], Vec2::zeros()).is_err());
    let mut other = problem.clone();
    other.regions.remove("air");
    let e = fem::region_force_torque(&sol, &other, &["magnet"], Vec2::zeros()).unwrap_err();
    assert!(matches!(e, FemError::MissingRegion { .. }), "{e}");

    // Hand-made weight fields are checked.
    let mut w = fem::shell_weight(&sol, &problem, &["magnet"], ShellWeight::Layers(1)).unwrap();
    w.g.pop();
    assert!(fem::stress::stress_integral(&sol, &w, Vec2::zeros()).is_err());
    let mut w = fem::shell_weight(&sol, &problem, &["magnet"], ShellWeight::Layers(1)).unwrap();
    w.shell_elements.push(usize::MAX);
    assert!(fem::stress::stress_integral(&sol, &w, Vec2::zeros()).is_err());

    // A body touching a non-air region: an iron ring directly around the magnet.
    let mesh = testmesh::disk(&[0.5, 0.8, 2.0], &["magnet", "iron", "air"], 0.1, None);
    let problem = Problem::new(Formulation::Planar { depth: 1.0 }, Order::P1)
        .region(
            "magnet",
            RegionSpec::linear(1.0).with_magnet(HC, MagnetDirection::Angle(0.0)),
        )
        .region("iron", RegionSpec::linear(1000.0))
        .region("air", RegionSpec::air())
        .boundary("outer", BoundaryCondition::Dirichlet(0.0));
    let sol = fem::solve(&mesh, &problem, &SolveOptions::default()).unwrap();
    let e = fem::region_force_torque(&sol, &problem, &["magnet"], Vec2::zeros()).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, FemError::InvalidRegion { .. }) && msg.contains("'iron'"),
        "{msg}"
    );
    // Including the iron in the body is fine (and, centred, gives ≈ 0).
    let ft = fem::region_force_torque(&sol, &problem, &["magnet", "iron"], Vec2::zeros()).unwrap();
    assert!(ft.force.x.abs() + ft.force.y.abs() < 1e-6 * HC * HC * MU0);
}

//! Planar A_z validation against exact 2-D solutions, with observed convergence orders of B
//! in L2 (P1 ≈ O(h), P2 ≈ O(h²)).
//!
//! Meshes: concentric-ring disks (`fem::testmesh::disk`) whose node rings lie on the
//! material interfaces, so interfaces are inscribed polygons. Where B jumps across a curved
//! interface (magnet edge, permeable shell), the exact solution is evaluated with the branch
//! of the element's *mesh region* (the formula of the material the element has, continued
//! analytically across the thin circle–polygon sliver); comparing pointwise with the branch of
//! the true circle would add an O(h) sliver term (O(1) error on an O(h²) area) that has
//! nothing to do with the discretization. Even so, straight-sided P2 elements on a curved
//! interface where the solution's gradient jumps converge only like O(h^1.5) in the whole
//! domain (the classical variational-crime result of Strang & Berger, 1971; isoparametric
//! elements would restore O(h²)); on subdomains a fixed distance away from the interfaces P2
//! converges at O(h²). Both are asserted.

use crate::fem_common::{ALPHA, HC, find_element, magnet_exact, magnet_solution};
use fluxmap::fem::{
    self, BoundaryCondition, Formulation, MagnetDirection, Order, PointFn, Problem, RegionSpec,
    SolveOptions, testmesh,
};
use fluxmap::math::MU0;
use fluxmap::math::Vec2;

/// Relative L2 error of B over the elements whose centroid radius satisfies `keep`.
fn b_error(
    sol: &fem::Solution,
    exact: &dyn Fn(Vec2, usize) -> Vec2,
    keep: &dyn Fn(f64) -> bool,
) -> f64 {
    let space = sol.space();
    let sel: Vec<bool> = (0..space.n_elements())
        .map(|e| {
            let g = space.geometry(e);
            let c = g.point(&[1.0 / 3.0; 3]);
            keep(c.norm())
        })
        .collect();
    let err = sol.integrate(8, |q| {
        if !sel[q.element] {
            return 0.0;
        }
        let b = exact(q.x, q.region);
        (q.b[0] - b.x).powi(2) + (q.b[1] - b.y).powi(2)
    });
    let nrm = sol.integrate(8, |q| {
        if !sel[q.element] {
            return 0.0;
        }
        let b = exact(q.x, q.region);
        b.x * b.x + b.y * b.y
    });
    (err / nrm).sqrt()
}

fn rates(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

fn assert_rate(label: &str, errs: &[f64], lo: f64, hi: f64) {
    let r = rates(errs);
    let e: Vec<String> = errs.iter().map(|v| format!("{v:.3e}")).collect();
    eprintln!(
        "{label}: errors [{}], observed orders {r:.3?}",
        e.join(", ")
    );
    let last = *r.last().unwrap();
    assert!(
        last >= lo && last <= hi,
        "{label}: observed order {last:.3} not in [{lo}, {hi}] (errors {errs:?})"
    );
}

// ---------------------------------------------------------------- round conductor

const A_W: f64 = 1.0; // wire radius (m)
const R_OUT: f64 = 2.0;
const J0: f64 = 1.0e6;

fn conductor_a(p: Vec2) -> f64 {
    let r2 = p.x * p.x + p.y * p.y;
    if r2 <= A_W * A_W {
        -MU0 * J0 * r2 / 4.0
    } else {
        -MU0 * J0 * A_W * A_W / 2.0 * (r2.sqrt() / A_W).ln() - MU0 * J0 * A_W * A_W / 4.0
    }
}

fn conductor_b(p: Vec2, region: usize) -> Vec2 {
    let r2 = p.x * p.x + p.y * p.y;
    // B_θ = μ0 J r/2 inside, μ0 J a²/(2r) outside; B = B_θ (−sinθ, cosθ) = (B_θ/r)(−y, x).
    let f = if region == 0 {
        MU0 * J0 / 2.0
    } else {
        MU0 * J0 * A_W * A_W / (2.0 * r2)
    };
    Vec2::new(-f * p.y, f * p.x)
}

fn conductor(order: Order, h: f64) -> fem::Solution {
    let mesh = testmesh::disk(&[A_W, R_OUT], &["wire", "air"], h, None);
    let problem = Problem::new(Formulation::Planar { depth: 1.0 }, order)
        .region("wire", RegionSpec::air().with_current_density(J0))
        .region("air", RegionSpec::air())
        .boundary(
            "outer",
            BoundaryCondition::DirichletFn(PointFn::new(conductor_a)),
        );
    fem::solve(&mesh, &problem, &SolveOptions::default()).expect("conductor solve")
}

#[test]
fn round_conductor_converges_p1_order_1_p2_order_2() {
    let all = |_: f64| true;
    let e1: Vec<f64> = [0.2, 0.1, 0.05, 0.025]
        .iter()
        .map(|&h| b_error(&conductor(Order::P1, h), &conductor_b, &all))
        .collect();
    assert_rate("conductor P1", &e1, 0.85, 1.2);
    let e2: Vec<f64> = [0.2, 0.1, 0.05, 0.025]
        .iter()
        .map(|&h| b_error(&conductor(Order::P2, h), &conductor_b, &all))
        .collect();
    assert_rate("conductor P2", &e2, 1.7, 2.3);
    assert!(e2[3] < 1e-3, "P2 error at h = a/40: {}", e2[3]);

    // Field inside ∝ r, outside ∝ 1/r, pointwise on the finest P2 mesh.
    let sol = conductor(Order::P2, 0.025);
    for &(x, y) in &[(0.3, 0.1), (0.0, 0.7), (1.5, 0.2), (-0.9, -1.3)] {
        let p = Vec2::new(x, y);
        let e = find_element(&sol, p).unwrap();
        let b = sol.b_in_element(e, p).unwrap();
        let be = conductor_b(p, sol.element_region(e));
        let rel = (b - be).norm() / be.norm();
        eprintln!("conductor P2 h=0.025 at {p:?}: B = {b:.6?}, exact {be:.6?}, rel {rel:.2e}");
        assert!(rel < 2e-3, "pointwise B error {rel} at {p:?}");
    }
    // Energy per unit length inside R: μ0 I²/(4π) (1/4 + ln(R/a)).
    let i = J0 * std::f64::consts::PI * A_W * A_W;
    let w_exact = MU0 * i * i / (4.0 * std::f64::consts::PI) * (0.25 + (R_OUT / A_W).ln());
    let w = sol.energy();
    eprintln!(
        "conductor energy {w:.8e} J/m vs exact {w_exact:.8e} (rel {:.2e})",
        (w - w_exact) / w_exact
    );
    assert!(((w - w_exact) / w_exact).abs() < 1e-3);
    assert!(
        ((sol.coenergy() - w) / w).abs() < 1e-12,
        "linear: energy = co-energy"
    );
}

// ---------------------------------------------------------------- magnetized cylinder
// (`fem_common::magnet_solution`: HC along ALPHA, exact Dirichlet data at r = 2)

#[test]
fn magnetized_cylinder_uniform_inside_dipole_outside() {
    let ex = |p: Vec2, reg: usize| magnet_exact(p, reg == 0).1;
    let away = |r: f64| !(0.75..=1.3).contains(&r);
    let all = |_: f64| true;
    let hs = [0.2, 0.1, 0.05, 0.025];
    let (mut e1, mut e1a, mut e2, mut e2a) = (vec![], vec![], vec![], vec![]);
    for &h in &hs {
        let s1 = magnet_solution(Order::P1, h);
        e1.push(b_error(&s1, &ex, &away));
        e1a.push(b_error(&s1, &ex, &all));
        let s2 = magnet_solution(Order::P2, h);
        e2.push(b_error(&s2, &ex, &away));
        e2a.push(b_error(&s2, &ex, &all));
    }
    assert_rate("magnet P1 (whole domain)", &e1a, 0.85, 1.2);
    // Straight-sided P2 on a curved interface: O(h^1.5) globally (Strang & Berger 1971).
    assert_rate(
        "magnet P2 (whole domain, polygonal interface)",
        &e2a,
        1.35,
        1.65,
    );
    assert_rate("magnet P1 (|r-1| away)", &e1, 0.85, 1.2);
    assert_rate("magnet P2 (|r-1| away)", &e2, 1.7, 2.3);
    // B at the centre = μ0 M/2 (0.503 T), to the polygon-area accuracy.
    let s = magnet_solution(Order::P2, 0.025);
    let e0 = (0..s.space().n_elements())
        .find(|&e| {
            s.space()
                .geometry(e)
                .barycentric(Vec2::new(1e-9, 1e-9))
                .iter()
                .all(|&l| l >= 0.0)
        })
        .unwrap();
    let b = s.b_in_element(e0, Vec2::new(1e-9, 1e-9)).unwrap();
    let b_exact = MU0 * HC / 2.0;
    let rel = ((b.x - b_exact * ALPHA.cos()).powi(2) + (b.y - b_exact * ALPHA.sin()).powi(2))
        .sqrt()
        / b_exact;
    eprintln!(
        "magnet centre B = {b:.6?} T, exact μ0M/2 = {b_exact:.6} T along 31.5°: rel {rel:.2e}"
    );
    assert!(rel < 1e-3);
    // Co-energy of a linear μr = 1 magnet: ∫ μ0 (H + M)²/2 = ∫ B²/(2μ0) over all space; inside
    // R = 2 the exact value is π a² B_in²/(2μ0) · (1 + (1 − a²/R²)) (dipole part).
    let b_in = b_exact;
    let wc_exact = std::f64::consts::PI * b_in * b_in / (2.0 * MU0) * (1.0 + (1.0 - 0.25));
    let wc = s.coenergy();
    eprintln!(
        "magnet co-energy {wc:.6e} J/m vs exact {wc_exact:.6e} (rel {:.2e})",
        (wc - wc_exact) / wc_exact
    );
    assert!(((wc - wc_exact) / wc_exact).abs() < 5e-3);
}

// ---------------------------------------------------------------- permeable shell

const SHELL_A: f64 = 1.0;
const SHELL_B: f64 = 1.5;
const SHELL_MU: f64 = 10.0;
const B0: f64 = 1.0;

/// Coefficients (C1, C2, D2, D3) of A = C1 r sinθ | (C2 r + D2/r) sinθ | (B0 r + D3/r) sinθ.
fn shell_coeffs() -> [f64; 4] {
    let (a, b, nu0, nus) = (SHELL_A, SHELL_B, 1.0 / MU0, 1.0 / (MU0 * SHELL_MU));
    // Unknowns x = [C1, C2, D2, D3]; A and ν ∂A/∂r continuous at r = a and r = b.
    let mut m = [
        [a, -a, -1.0 / a, 0.0, 0.0],
        [nu0, -nus, nus / (a * a), 0.0, 0.0],
        [0.0, b, 1.0 / b, -1.0 / b, B0 * b],
        [0.0, nus, -nus / (b * b), nu0 / (b * b), nu0 * B0],
    ];
    // Gaussian elimination with partial pivoting.
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
            .unwrap();
        m.swap(c, p);
        let pivot = m[c];
        for (r, row) in m.iter_mut().enumerate() {
            if r != c {
                let f = row[c] / pivot[c];
                for k in c..5 {
                    row[k] -= f * pivot[k];
                }
            }
        }
    }
    [
        m[0][4] / m[0][0],
        m[1][4] / m[1][1],
        m[2][4] / m[2][2],
        m[3][4] / m[3][3],
    ]
}

fn shell_exact(p: Vec2, region: usize) -> (f64, Vec2) {
    let [c1, c2, d2, d3] = shell_coeffs();
    let (x, y) = (p.x, p.y);
    let r2 = x * x + y * y;
    // A = (c r + d/r) sinθ = c y + d y / r².
    let (c, d) = match region {
        0 => (c1, 0.0),
        1 => (c2, d2),
        _ => (B0, d3),
    };
    let a = c * y + d * y / r2;
    let ax = -2.0 * d * x * y / (r2 * r2);
    let ay = c + d / r2 - 2.0 * d * y * y / (r2 * r2);
    (a, Vec2::new(ay, -ax))
}

fn shell(order: Order, h: f64) -> fem::Solution {
    let mesh = testmesh::disk(
        &[SHELL_A, SHELL_B, 3.0],
        &["cavity", "shell", "air"],
        h,
        None,
    );
    let problem = Problem::new(Formulation::Planar { depth: 1.0 }, order)
        .region("cavity", RegionSpec::air())
        .region("shell", RegionSpec::linear(SHELL_MU))
        .region("air", RegionSpec::air())
        .boundary(
            "outer",
            BoundaryCondition::DirichletFn(PointFn::new(|p| shell_exact(p, 2).0)),
        );
    fem::solve(&mesh, &problem, &SolveOptions::default()).expect("shell solve")
}

#[test]
fn permeable_shell_shielding_factor_and_orders() {
    let [c1, ..] = shell_coeffs();
    let (a, b, mu) = (SHELL_A, SHELL_B, SHELL_MU);
    let factor = 4.0 * mu * b * b / ((mu + 1.0).powi(2) * b * b - (mu - 1.0).powi(2) * a * a);
    assert!(
        (c1 / B0 - factor).abs() < 1e-13,
        "exact solution vs textbook shielding factor"
    );
    let ex = |p: Vec2, reg: usize| shell_exact(p, reg).1;
    let cavity = |r: f64| r < 0.8 * SHELL_A;
    let outside = |r: f64| r > 1.25 * SHELL_B;
    let hs = [0.25, 0.125, 0.0625, 0.03125];
    let all = |_: f64| true;
    let (mut c1e, mut c2e, mut o2e, mut o1e) = (vec![], vec![], vec![], vec![]);
    let (mut a1e, mut a2e) = (vec![], vec![]);
    let mut centre = 0.0;
    for &h in &hs {
        let s1 = shell(Order::P1, h);
        c1e.push(b_error(&s1, &ex, &cavity));
        o1e.push(b_error(&s1, &ex, &outside));
        a1e.push(b_error(&s1, &ex, &all));
        let s2 = shell(Order::P2, h);
        c2e.push(b_error(&s2, &ex, &cavity));
        o2e.push(b_error(&s2, &ex, &outside));
        a2e.push(b_error(&s2, &ex, &all));
        let e0 = (0..s2.space().n_elements())
            .find(|&e| {
                s2.space()
                    .geometry(e)
                    .barycentric(Vec2::new(1e-9, 1e-9))
                    .iter()
                    .all(|&l| l >= 0.0)
            })
            .unwrap();
        centre = s2.b_in_element(e0, Vec2::new(1e-9, 1e-9)).unwrap()[0];
    }
    eprintln!(
        "shell μr = {mu}: exact B_in/B0 = {factor:.8}, P2 (h = {}) centre {centre:.8} (rel {:.2e})",
        hs[3],
        (centre - factor * B0) / (factor * B0)
    );
    // In the cavity the exact field is uniform (in the P1 space): the P1 error there is the
    // O(h²) pollution from the rest of the domain, so its order is 2, not 1.
    assert_rate("shell cavity P1 (pollution only)", &c1e, 1.7, 2.3);
    assert_rate("shell outside P1", &o1e, 0.85, 1.2);
    assert_rate("shell whole domain P1", &a1e, 0.85, 1.2);
    // Straight-sided P2 on curved interfaces: O(h^1.5) globally (Strang & Berger 1971).
    assert_rate(
        "shell whole domain P2 (polygonal interfaces)",
        &a2e,
        1.35,
        1.65,
    );
    assert_rate("shell cavity P2", &c2e, 1.7, 2.3);
    assert_rate("shell outside P2", &o2e, 1.7, 2.3);
    assert!(((centre - factor * B0) / (factor * B0)).abs() < 1e-3);
}

// ---------------------------------------------------------------- magnetization patterns

#[test]
fn radial_and_tangential_magnet_rings() {
    // Ring magnet 0.5 < r < 1 (μr = 1). Radial M: curl M = 0 and M × n = 0, so no equivalent
    // currents: B ≡ 0 everywhere. Tangential (CCW) M: div M = 0, so H ≡ 0 and B = μ0 M θ̂ in
    // the ring, 0 elsewhere (a "coaxial" magnetization current system).
    let mesh = testmesh::disk(&[0.5, 1.0, 1.5], &["hole", "ring", "air"], 0.025, None);
    let bref = MU0 * HC;
    for (label, dir, tangential) in [
        (
            "radial",
            MagnetDirection::Radial {
                center: Vec2::zeros(),
            },
            false,
        ),
        (
            "tangential",
            MagnetDirection::Tangential {
                center: Vec2::zeros(),
            },
            true,
        ),
    ] {
        let problem = Problem::new(Formulation::Planar { depth: 1.0 }, Order::P2)
            .region("hole", RegionSpec::air())
            .region("ring", RegionSpec::linear(1.0).with_magnet(HC, dir))
            .region("air", RegionSpec::air())
            .boundary("outer", BoundaryCondition::Dirichlet(0.0));
        let sol = fem::solve(&mesh, &problem, &SolveOptions::default()).unwrap();
        let err = sol.integrate(8, |q| {
            let (x, y) = (q.x[0], q.x[1]);
            let r = (x * x + y * y).sqrt();
            let b = if tangential && q.region == 1 {
                [-bref * y / r, bref * x / r]
            } else {
                [0.0, 0.0]
            };
            (q.b[0] - b[0]).powi(2) + (q.b[1] - b[1]).powi(2)
        });
        let area = std::f64::consts::PI * 1.5 * 1.5;
        let rel = (err / area).sqrt() / bref;
        eprintln!("{label} ring magnet: RMS |B − B_exact| / (μ0 H_c) = {rel:.2e}");
        assert!(rel < 2e-2, "{label}: {rel}");
        if tangential {
            // Co-energy = ∫ B²/(2μ0) over the ring.
            let wc = std::f64::consts::PI * (1.0 - 0.25) * bref * bref / (2.0 * MU0);
            let rel_w = (sol.coenergy() - wc) / wc;
            eprintln!(
                "  co-energy {:.6e} vs {wc:.6e} J/m (rel {rel_w:.2e})",
                sol.coenergy()
            );
            assert!(rel_w.abs() < 5e-3);
        }
    }
}

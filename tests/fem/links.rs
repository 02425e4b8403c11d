//! Node links and point constraints — the hooks for open boundaries. Demonstration: the
//! planar Kelvin transformation. The exterior `r > R` is mapped by inversion `x' = R² x/|x|²`
//! onto a disk of radius R (placed elsewhere in the plane); the 2-D Dirichlet energy is
//! invariant under this map, so the exterior is plain air in the Kelvin disk, its rim is
//! identified node by node with the interior domain's rim, and its centre (the image of
//! infinity) carries `A = 0`. A uniformly magnetized cylinder in unbounded space must then
//! reproduce the exact infinite-domain solution (no truncation), independent of R.

use fluxmap::fem::{
    self, FemError, Formulation, MagnetDirection, Order, Problem, RegionSpec, SolveOptions,
    testmesh,
};
use fluxmap::math::MU0;
use fluxmap::math::Vec2;
use fluxmap::mesh::{BoundaryEdge, Mesh2d};

const HC: f64 = 8.0e5;

/// Exact field of the cylinder (radius 1) magnetized along +x, by mesh region.
fn exact_b(p: Vec2, inside: bool) -> Vec2 {
    let m = HC;
    if inside {
        return Vec2::new(MU0 * m / 2.0, 0.0);
    }
    let (x, y) = (p.x, p.y);
    let r2 = x * x + y * y;
    let s = m * y;
    let ax = MU0 / 2.0 * (-2.0 * x * s / (r2 * r2));
    let ay = MU0 / 2.0 * (m / r2 - 2.0 * y * s / (r2 * r2));
    Vec2::new(ay, -ax)
}

/// Interior disk of radius `r_dom` (magnet radius 1) plus its Kelvin disk centred at
/// (10 r_dom, 0); returns the mesh, the node links and the Kelvin centre node.
fn kelvin_mesh(r_dom: f64, h: f64) -> (Mesh2d, Vec<(usize, usize)>, usize) {
    let inner = testmesh::disk(&[1.0, r_dom], &["magnet", "air"], h, None);
    let kel = testmesh::disk(&[r_dom], &["kelvin"], h, None);
    let mut m = inner.clone();
    m.region_names.push("kelvin".into());
    m.boundary_names = vec!["outer".into(), "kelvin_outer".into()];
    let off = m.nodes.len();
    let cx = 10.0 * r_dom;
    m.nodes
        .extend(kel.nodes.iter().map(|p| Vec2::new(p.x + cx, p.y)));
    m.triangles.extend(
        kel.triangles
            .iter()
            .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
    );
    m.triangle_region
        .extend(kel.triangle_region.iter().map(|_| 2u32));
    m.boundary_edges
        .extend(kel.boundary_edges.iter().map(|e| BoundaryEdge {
            nodes: [e.nodes[0] + off, e.nodes[1] + off],
            tag: 1,
        }));
    // Rims: same angular positions in both disks (same ring generator).
    assert_eq!(inner.boundary_edges.len(), kel.boundary_edges.len());
    let links = inner
        .boundary_edges
        .iter()
        .zip(&kel.boundary_edges)
        .map(|(a, b)| {
            let (pa, pb) = (inner.nodes[a.nodes[0]], kel.nodes[b.nodes[0]]);
            assert!((pa.x - pb.x).abs() < 1e-12 && (pa.y - pb.y).abs() < 1e-12);
            (a.nodes[0], b.nodes[0] + off)
        })
        .collect();
    (m, links, off) // node 0 of the Kelvin disk is its centre
}

fn solve(r_dom: f64, h: f64, order: Order) -> fem::Solution {
    let (mesh, links, centre) = kelvin_mesh(r_dom, h);
    let mut p = Problem::new(Formulation::Planar { depth: 1.0 }, order)
        .region(
            "magnet",
            RegionSpec::linear(1.0).with_magnet(HC, MagnetDirection::Angle(0.0)),
        )
        .region("air", RegionSpec::air())
        .region("kelvin", RegionSpec::air())
        .fix_node(centre, 0.0);
    p.node_links = links;
    fem::solve(&mesh, &p, &SolveOptions::default()).expect("Kelvin solve")
}

fn error_near_magnet(sol: &fem::Solution) -> f64 {
    let err = sol.integrate(8, |q| {
        let r = (q.x[0] * q.x[0] + q.x[1] * q.x[1]).sqrt();
        if q.region == 2 || r > 1.8 {
            return 0.0;
        }
        let b = exact_b(q.x, q.region == 0);
        (q.b[0] - b.x).powi(2) + (q.b[1] - b.y).powi(2)
    });
    let nrm = sol.integrate(8, |q| {
        let r = (q.x[0] * q.x[0] + q.x[1] * q.x[1]).sqrt();
        if q.region == 2 || r > 1.8 {
            return 0.0;
        }
        let b = exact_b(q.x, q.region == 0);
        b.x * b.x + b.y * b.y
    });
    (err / nrm).sqrt()
}

#[test]
fn kelvin_open_boundary_reproduces_the_unbounded_solution() {
    let mut errs = Vec::new();
    for &h in &[0.1, 0.05, 0.025] {
        let s = solve(2.0, h, Order::P2);
        errs.push(error_near_magnet(&s));
    }
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("Kelvin P2, R = 2: errors (r < 1.8) {errs:?}, orders {orders:.2?}");
    assert!(errs[2] < 2e-3 && orders[1] > 1.3, "errors {errs:?}");
    // Independent of where the domain is cut: R = 2 vs R = 3 agree to the discretization
    // error (a Dirichlet A = 0 at R = 2 would be off by ~25 % in the dipole field).
    let s3 = solve(3.0, 0.025, Order::P2);
    let e3 = error_near_magnet(&s3);
    eprintln!("Kelvin P2, R = 3: error (r < 1.8) {e3:.3e}");
    assert!(e3 < 2e-3);
}

#[test]
fn bad_links_and_fixed_nodes_are_errors() {
    let (mesh, _, _) = kelvin_mesh(2.0, 0.2);
    let p = Problem::new(Formulation::Planar { depth: 1.0 }, Order::P1)
        .region("magnet", RegionSpec::air())
        .region("air", RegionSpec::air())
        .region("kelvin", RegionSpec::air());
    let e = fem::solve(
        &mesh,
        &p.clone().link_nodes(0, 1 << 40),
        &SolveOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, FemError::InvalidMesh(_)), "{e}");
    let e = fem::solve(
        &mesh,
        &p.clone().fix_node(1 << 40, 0.0),
        &SolveOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, FemError::InvalidMesh(_)), "{e}");
    // The Kelvin disk alone fixed, the interior floating: a clear error.
    let (_, _, centre) = kelvin_mesh(2.0, 0.2);
    let e = fem::solve(&mesh, &p.fix_node(centre, 0.0), &SolveOptions::default()).unwrap_err();
    assert!(matches!(&e, FemError::FloatingPotential { .. }), "{e}");
}

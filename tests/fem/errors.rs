//! Bad input gives typed errors naming the problem (never a panic).

use fluxmap::fem::{
    self, BoundaryCondition, Circuit, FemError, Formulation, Order, Problem, RegionSpec,
    SolveOptions, testmesh,
};
use fluxmap::mesh::{BoundaryEdge, Mesh2d};

fn square() -> Mesh2d {
    let xs = testmesh::graded(&[0.0, 1.0], &[0.25]);
    testmesh::rectangle(&xs, &xs, &["air", "coil"], |p| usize::from(p.x < 0.5))
}

fn ok_problem() -> Problem {
    Problem::new(Formulation::Planar { depth: 1.0 }, Order::P2)
        .region("air", RegionSpec::air())
        .region("coil", RegionSpec::air().with_current_density(1.0))
        .boundary("xmin", BoundaryCondition::Dirichlet(0.0))
}

fn solve(mesh: &Mesh2d, p: &Problem) -> Result<fem::Solution, FemError> {
    fem::solve(mesh, p, &SolveOptions::default())
}

#[test]
fn valid_problem_solves() {
    assert!(solve(&square(), &ok_problem()).is_ok());
}

#[test]
fn model_errors_name_the_culprit() {
    let m = square();
    // Region without specification.
    let mut p = ok_problem();
    p.regions.remove("coil");
    let e = solve(&m, &p).unwrap_err();
    assert!(
        matches!(&e, FemError::MissingRegion { region } if region == "coil"),
        "{e}"
    );
    // Specification of a region the mesh does not have.
    let e = solve(&m, &ok_problem().region("iron", RegionSpec::air())).unwrap_err();
    assert!(e.to_string().contains("'iron'"), "{e}");
    // Unknown boundary.
    let e = solve(
        &m,
        &ok_problem().boundary("outer", BoundaryCondition::Dirichlet(0.0)),
    )
    .unwrap_err();
    assert!(
        matches!(&e, FemError::UnknownBoundary { boundary, .. } if boundary == "outer"),
        "{e}"
    );
    // Circuit through an unknown region, and a non-finite current.
    let e = solve(
        &m,
        &ok_problem().circuit(Circuit::new("A", 1.0, &[("slot9", 10.0)])),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("circuit 'A'") && e.to_string().contains("slot9"),
        "{e}"
    );
    let e = solve(
        &m,
        &ok_problem().circuit(Circuit::new("A", f64::NAN, &[("coil", 10.0)])),
    )
    .unwrap_err();
    assert!(matches!(e, FemError::InvalidCircuit { .. }));
    // Invalid permeability.
    let e = solve(&m, &ok_problem().region("air", RegionSpec::linear(-2.0))).unwrap_err();
    assert!(
        matches!(&e, FemError::InvalidRegion { region, .. } if region == "air"),
        "{e}"
    );
    // Non-positive depth.
    let mut p = ok_problem();
    p.formulation = Formulation::Planar { depth: 0.0 };
    assert!(matches!(solve(&m, &p), Err(FemError::InvalidOption(_))));
    // Floating potential (no Dirichlet boundary): singular system.
    let mut p = ok_problem();
    p.boundaries.clear();
    let e = solve(&m, &p).unwrap_err();
    assert!(matches!(e, FemError::FloatingPotential { .. }), "{e}");
    eprintln!("{e}");
    // Bad options.
    let e = fem::solve(
        &m,
        &ok_problem(),
        &SolveOptions {
            tolerance: 0.0,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, FemError::InvalidOption(_)));
}

#[test]
fn mesh_errors_name_the_element() {
    let mut m = square();
    m.triangles[5].swap(1, 2); // clockwise
    let e = solve(&m, &ok_problem()).unwrap_err();
    assert!(matches!(e, FemError::BadElement { element: 5, .. }), "{e}");

    let mut m = square();
    m.triangles[3][0] = 10_000;
    assert!(matches!(
        solve(&m, &ok_problem()),
        Err(FemError::BadElement { element: 3, .. })
    ));

    let mut m = square();
    m.triangle_region[7] = 9;
    assert!(matches!(
        solve(&m, &ok_problem()),
        Err(FemError::BadElement { element: 7, .. })
    ));

    let mut m = square();
    m.triangle_region.pop();
    assert!(matches!(
        solve(&m, &ok_problem()),
        Err(FemError::InvalidMesh(_))
    ));

    let mut m = square();
    m.boundary_edges.push(BoundaryEdge {
        nodes: [0, 24],
        tag: 0,
    });
    let e = solve(&m, &ok_problem()).unwrap_err();
    assert!(matches!(e, FemError::BadBoundaryEdge { .. }), "{e}");

    let mut m = square();
    m.nodes[2][0] = f64::NAN;
    assert!(matches!(
        solve(&m, &ok_problem()),
        Err(FemError::InvalidMesh(_))
    ));

    // Axisymmetric mesh with r < 0.
    let xs = testmesh::graded(&[-0.5, 1.0], &[0.25]);
    let m = testmesh::rectangle(&xs, &xs, &["air", "coil"], |p| usize::from(p.x < 0.5));
    let mut p = ok_problem();
    p.formulation = Formulation::Axisymmetric;
    assert!(matches!(
        solve(&m, &p),
        Err(FemError::NegativeRadius { .. })
    ));

    // Empty mesh.
    assert!(matches!(
        solve(&Mesh2d::default(), &ok_problem()),
        Err(FemError::InvalidMesh(_))
    ));
}

#[test]
fn all_dirichlet_problem_returns_the_boundary_data() {
    let xs = testmesh::graded(&[0.0, 1.0], &[1.0]);
    let m = testmesh::rectangle(&xs, &xs, &["air"], |_| 0);
    let mut p = Problem::new(Formulation::Planar { depth: 1.0 }, Order::P1)
        .region("air", RegionSpec::air());
    for b in ["xmin", "xmax", "ymin", "ymax"] {
        p = p.boundary(b, BoundaryCondition::Dirichlet(2.0));
    }
    let s = solve(&m, &p).unwrap();
    assert!(s.potential().iter().all(|&a| a == 2.0));
    assert!(s.newton.converged);
}

//! Bad geometry models give clear errors naming the problem.

use fluxmap::math::Vec2;
use fluxmap::mesh::{Geometry, MeshError, MeshOptions, mesh_geometry};

fn square(g: &mut Geometry, x0: f64, y0: f64, s: f64, tag: u32) -> Vec<usize> {
    g.add_polygon(
        &[
            Vec2::new(x0, y0),
            Vec2::new(x0 + s, y0),
            Vec2::new(x0 + s, y0 + s),
            Vec2::new(x0, y0 + s),
        ],
        tag,
    )
}

fn run(g: &Geometry) -> MeshError {
    let e = mesh_geometry(g, &MeshOptions::default()).expect_err("must fail");
    println!("{e}");
    e
}

#[test]
fn unclosed_region() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    let p: Vec<usize> = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        .iter()
        .map(|p| g.add_point(p[0], p[1]))
        .collect();
    g.add_segment(p[0], p[1], t);
    g.add_segment(p[1], p[2], t);
    g.add_segment(p[2], p[3], t); // the fourth side is missing
    g.add_label("iron", Vec2::new(0.5, 0.5), 0.1);
    match run(&g) {
        MeshError::UnclosedRegion { region, hint, .. } => {
            assert_eq!(region, "iron");
            assert!(
                hint.contains("point 0") && hint.contains("point 3"),
                "{hint}"
            );
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn label_outside_everything() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    g.add_label("iron", Vec2::new(0.5, 0.5), 0.1);
    g.add_label("stray", Vec2::new(2.0, 0.5), 0.1);
    match run(&g) {
        MeshError::UnclosedRegion { region, x, .. } => {
            assert_eq!(region, "stray");
            assert_eq!(x, 2.0);
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn overlapping_labels() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    g.add_label("iron", Vec2::new(0.2, 0.5), 0.1);
    g.add_label("copper", Vec2::new(0.8, 0.5), 0.1);
    match run(&g) {
        MeshError::OverlappingLabels { first, second, .. } => {
            assert_eq!((first.as_str(), second.as_str()), ("iron", "copper"));
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn unlabelled_region_named_by_an_inside_point() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    g.add_circle(Vec2::new(0.6, 0.4), 0.15, t);
    g.add_label("iron", Vec2::new(0.1, 0.1), 0.1);
    match run(&g) {
        MeshError::UnlabelledRegion { x, y } => {
            let r = ((x - 0.6).powi(2) + (y - 0.4).powi(2)).sqrt();
            assert!(r < 0.15, "({x}, {y}) is not inside the unlabelled disc");
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn crossing_curves() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    square(&mut g, 0.5, 0.25, 1.0, t); // crosses x = 1 at y = 0.25 + … and y = 1 at x = 0.5
    g.add_label("a", Vec2::new(0.2, 0.2), 0.1);
    match run(&g) {
        MeshError::CurvesIntersect {
            first,
            second,
            x,
            y,
            ..
        } => {
            assert!(first < second);
            let on_known = ((x - 1.0).abs() < 1e-9 && (y - 0.25).abs() < 1e-9)
                || ((x - 0.5).abs() < 1e-9 && (y - 1.0).abs() < 1e-9);
            assert!(on_known, "({x}, {y})");
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn arc_crossing_segment() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    g.add_circle(Vec2::new(1.0, 0.5), 0.2, t);
    g.add_label("a", Vec2::new(0.2, 0.2), 0.1);
    match run(&g) {
        MeshError::CurvesIntersect { x, y, .. } => {
            assert!((x - 1.0).abs() < 1e-9 && ((y - 0.3).abs() < 1e-9 || (y - 0.7).abs() < 1e-9));
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn point_on_curve_t_junction() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    let a = g.add_point(0.5, 0.0); // on the bottom side, which is not split there
    let b = g.add_point(0.5, 1.0);
    g.add_segment(a, b, t);
    g.add_label("l", Vec2::new(0.25, 0.5), 0.1);
    g.add_label("r", Vec2::new(0.75, 0.5), 0.1);
    match run(&g) {
        MeshError::PointOnCurve { point, curve, .. } => {
            assert!(point == a || point == b);
            assert!(curve == 0 || curve == 2);
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn overlapping_segments() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    let p = square(&mut g, 0.0, 0.0, 1.0, t);
    g.add_segment(p[0], p[1], t); // the same side twice
    g.add_label("a", Vec2::new(0.5, 0.5), 0.1);
    match run(&g) {
        MeshError::CurvesOverlap { first, second, .. } => assert_eq!((first, second), (0, 4)),
        e => panic!("{e:?}"),
    }
}

#[test]
fn bad_mesh_sizes_name_the_region() {
    for size in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut g = Geometry::new();
        let t = g.add_boundary("b");
        square(&mut g, 0.0, 0.0, 1.0, t);
        g.add_label("stator iron", Vec2::new(0.5, 0.5), size);
        match run(&g) {
            MeshError::BadMeshSize { region, .. } => assert_eq!(region, "stator iron"),
            e => panic!("{e:?}"),
        }
        assert!(run(&g).to_string().contains("stator iron"));
    }
}

#[test]
fn label_on_a_curve() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    let a = g.add_point(0.5, 0.0);
    let _ = a;
    g.add_label("edge", Vec2::new(1.0, 0.5), 0.1);
    match run(&g) {
        // Point 4 at (0.5, 0) also lies on the bottom side: reported first.
        MeshError::PointOnCurve {
            point: 4, curve: 0, ..
        } => {}
        e => panic!("{e:?}"),
    }
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    g.add_label("edge", Vec2::new(1.0, 0.5), 0.1);
    match run(&g) {
        MeshError::LabelOnCurve { region, curve, .. } => {
            assert_eq!(region, "edge");
            assert_eq!(curve, 1);
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn malformed_items() {
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    square(&mut g, 0.0, 0.0, 1.0, t);
    g.add_label("a", Vec2::new(0.5, 0.5), 0.1);
    let base = g.clone();

    let mut g = base.clone();
    g.add_segment(0, 17, t);
    assert!(matches!(
        run(&g),
        MeshError::BadPointIndex {
            curve: 4,
            point: 17,
            ..
        }
    ));

    let mut g = base.clone();
    g.add_segment(0, 0, t);
    assert!(matches!(
        run(&g),
        MeshError::DegenerateCurve { curve: 4, .. }
    ));

    let mut g = base.clone();
    let p = g.add_point(0.5, 0.5);
    let q = g.add_point(0.6, 0.5);
    g.add_arc(p, q, 400.0, t);
    assert!(matches!(
        run(&g),
        MeshError::DegenerateCurve { curve: 4, .. }
    ));

    let mut g = base.clone();
    g.add_circle(Vec2::new(0.5, 0.5), -0.1, t);
    assert!(matches!(
        run(&g),
        MeshError::DegenerateCurve { curve: 4, .. }
    ));

    let mut g = base.clone();
    g.curves[2].tag = 9;
    assert!(matches!(
        run(&g),
        MeshError::UnknownTag {
            curve: 2,
            tag: 9,
            ..
        }
    ));

    let mut g = base.clone();
    g.points[1][0] = f64::NAN;
    assert!(matches!(
        run(&g),
        MeshError::NonFinitePoint { index: 1, .. }
    ));

    let mut g = base.clone();
    g.add_point(1.0, 1.0);
    assert!(matches!(
        run(&g),
        MeshError::CoincidentPoints {
            first: 2,
            second: 4,
            ..
        }
    ));

    let mut g = base.clone();
    g.labels[0].seed = Vec2::new(f64::NAN, 0.0);
    assert!(matches!(run(&g), MeshError::BadSeed { .. }));

    let mut g = base.clone();
    g.labels.clear();
    assert!(matches!(run(&g), MeshError::NoLabels));
    assert!(matches!(run(&Geometry::new()), MeshError::NoCurves));

    let bad = MeshOptions {
        min_angle_deg: 40.0,
        ..MeshOptions::default()
    };
    assert!(matches!(
        mesh_geometry(&base, &bad),
        Err(MeshError::BadOption {
            name: "min_angle_deg",
            ..
        })
    ));
    let small = MeshOptions {
        max_nodes: 50,
        ..MeshOptions::default()
    };
    let mut fine = base.clone();
    fine.labels[0].mesh_size = 0.01;
    // Refused from the size estimate before refinement, naming the region and its size.
    match mesh_geometry(&fine, &small) {
        Err(MeshError::TooFine {
            limit: 50,
            mesh_size,
            estimated_nodes,
            ..
        }) => assert!(mesh_size == 0.01 && estimated_nodes > 50.0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn dangling_curve_inside_a_face_is_allowed() {
    // A free-ended internal line (a crack) inside a closed face is meshed as constrained
    // edges; the face still has one label.
    let mut g = Geometry::new();
    let t = g.add_boundary("b");
    let c = g.add_boundary("crack");
    square(&mut g, 0.0, 0.0, 1.0, t);
    let a = g.add_point(0.3, 0.5);
    let b = g.add_point(0.7, 0.5);
    g.add_segment(a, b, c);
    g.add_label("a", Vec2::new(0.1, 0.1), 0.1);
    let m = mesh_geometry(&g, &MeshOptions::default()).unwrap();
    let crack: f64 = m
        .boundary_edges
        .iter()
        .filter(|e| e.tag == c)
        .map(|e| {
            let (p, q) = (m.nodes[e.nodes[0]], m.nodes[e.nodes[1]]);
            (p - q).norm()
        })
        .sum();
    assert!((crack - 0.4).abs() < 1e-12, "{crack}");
}

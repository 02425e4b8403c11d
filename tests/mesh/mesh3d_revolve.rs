//! Revolution of meridian meshes: exact polygonal-revolution volumes and areas,
//! orientation, conformity (also across the seam), element counts, tags, errors.

use crate::mesh3d_common as common;
use fluxmap::math::Vec2;

use common::*;
use fluxmap::mesh::{
    BoundaryEdge, Geometry, Mesh2d, MeshError, MeshOptions, mesh_geometry, revolve_meridian,
    tag_interfaces,
};
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// A meridian: iron tube r ∈ [0.3, 0.5], z ∈ [−0.4, 0.4] and a solid core r < 0.2,
/// z ∈ [−0.25, 0.25] in an air rectangle r < 1, |z| < 1, tagged by region pair.
fn meridian(h: f64) -> Mesh2d {
    let mut g = Geometry::new();
    let outer = g.add_boundary("outer");
    let iface = g.add_boundary("interface");
    let axis = g.add_boundary("axis");
    let z: Vec<usize> = [-1.0, -0.25, 0.25, 1.0]
        .iter()
        .map(|&z| g.add_point(0.0, z))
        .collect();
    for k in 0..3 {
        g.add_segment(z[k], z[k + 1], axis);
    }
    let c = [g.add_point(0.2, -0.25), g.add_point(0.2, 0.25)];
    g.add_segment(z[1], c[0], iface);
    g.add_segment(c[0], c[1], iface);
    g.add_segment(c[1], z[2], iface);
    g.add_polygon(
        &[
            Vec2::new(0.3, -0.4),
            Vec2::new(0.5, -0.4),
            Vec2::new(0.5, 0.4),
            Vec2::new(0.3, 0.4),
        ],
        iface,
    );
    let o = [g.add_point(1.0, -1.0), g.add_point(1.0, 1.0)];
    g.add_segment(z[0], o[0], outer);
    g.add_segment(o[0], o[1], outer);
    g.add_segment(o[1], z[3], outer);
    g.add_label("core", Vec2::new(0.1, 0.0), h);
    g.add_label("tube", Vec2::new(0.4, 0.0), h);
    g.add_label("air", Vec2::new(0.7, 0.0), 2.0 * h);
    let mut m = mesh_geometry(&g, &MeshOptions::default()).unwrap();
    tag_interfaces(&mut m, "outer");
    m
}

#[test]
fn volumes_are_the_exact_polygonal_revolution() {
    let mer = meridian(0.1);
    for n in [3, 7, 16, 64] {
        let m = revolve_meridian(&mer, n).unwrap();
        let got = region_volumes(&m);
        let want = revolved_volumes(&mer, n);
        for r in 0..got.len() {
            assert!(
                rel(got[r], want[r]) < 1e-12,
                "n {n} region {r}: {} vs {}",
                got[r],
                want[r]
            );
        }
        // The meridian rectangles give the regular-n-gon cylinders exactly:
        // n sin(2π/n) (r1² − r0²)/2 · length.
        let f = n as f64 * (TAU / n as f64).sin();
        let core = f * 0.2f64.powi(2) / 2.0 * 0.5;
        let tube = f * (0.5f64.powi(2) - 0.3f64.powi(2)) / 2.0 * 0.8;
        let all = f * 0.5 * 2.0;
        let idx = |s: &str| m.region_index(s).unwrap();
        assert!(rel(got[idx("core")], core) < 1e-12);
        assert!(rel(got[idx("tube")], tube) < 1e-12);
        assert!(rel(got.iter().sum::<f64>(), all) < 1e-12);
        // → the solid of revolution as n grows (chord error 1 − sin(2π/n)/(2π/n)).
        let exact = PI * 0.2f64.powi(2) * 0.5;
        let chord = 1.0 - (TAU / n as f64).sin() / (TAU / n as f64);
        assert!(rel(got[idx("core")], exact * (1.0 - chord)) < 1e-12);
        println!(
            "n = {n}: core volume {:.6e} vs solid {exact:.6e}",
            got[idx("core")]
        );
    }
}

#[test]
fn conforming_positive_and_tagged() {
    let mer = meridian(0.08);
    let n = 12;
    let m = revolve_meridian(&mer, n).unwrap();
    let topo = check_topology(&m, "outer");
    // Node and element counts: axis nodes once, the others n times; 3 / 2 / 1 tets per
    // sector for triangles with 0 / 1 / 2 nodes on the axis.
    let on_axis = |i: usize| mer.nodes[i][0] == 0.0;
    let n_axis = (0..mer.nodes.len()).filter(|&i| on_axis(i)).count();
    assert_eq!(m.nodes.len(), n_axis + n * (mer.nodes.len() - n_axis));
    let per_sector: usize = mer
        .triangles
        .iter()
        .map(|t| 3 - t.iter().filter(|&&i| on_axis(i)).count())
        .sum();
    assert_eq!(m.tets.len(), n * per_sector);
    // Euler characteristic of a ball: V − E + F − T = 1.
    let mut edges = std::collections::HashSet::new();
    for t in &m.tets {
        for i in 0..4 {
            for j in i + 1..4 {
                edges.insert((t[i].min(t[j]), t[i].max(t[j])));
            }
        }
    }
    let f = topo.interior_faces + topo.surface_faces;
    let chi = m.nodes.len() as i64 - edges.len() as i64 + f as i64 - m.tets.len() as i64;
    assert_eq!(chi, 1);
    assert_eq!(m.region_names, mer.region_names);
    assert_eq!(m.boundary_names, vec!["outer", "core|air", "tube|air"]);
}

#[test]
fn seam_faces_are_shared_by_the_first_and_last_sector() {
    let mer = meridian(0.1);
    let n = 8;
    let m = revolve_meridian(&mer, n).unwrap();
    let per_sector = m.tets.len() / n;
    // Faces in the half plane y = 0, x > 0 (φ = 0): each in one tet of sector 0 and one of
    // sector n − 1.
    let mut owners: HashMap<[usize; 3], Vec<usize>> = HashMap::new();
    for (t, tet) in m.tets.iter().enumerate() {
        for f in tet_faces(*tet) {
            if f.iter()
                .all(|&i| m.nodes[i][1] == 0.0 && m.nodes[i][0] >= 0.0)
            {
                let mut k = f;
                k.sort();
                owners.entry(k).or_default().push(t / per_sector);
            }
        }
    }
    assert_eq!(owners.len(), mer.triangles.len());
    for (f, s) in &owners {
        let mut s = s.clone();
        s.sort();
        assert_eq!(s, vec![0, n - 1], "seam face {f:?}");
    }
}

#[test]
fn surfaces_are_regular_polygon_prisms() {
    let mer = meridian(0.1);
    let n = 20;
    let m = revolve_meridian(&mer, n).unwrap();
    let (d, s) = (TAU / n as f64, (PI / n as f64).sin());
    // Core: lateral n-gon prism side + two n-gon ends; encloses the core volume.
    let (area, flux) = surface_stats(&m, "core|air");
    let want = n as f64 * (2.0 * 0.2 * s * 0.5 + 2.0 * 0.5 * 0.2f64.powi(2) * d.sin());
    assert!(rel(area, want) < 1e-12, "{area} vs {want}");
    let vols = region_volumes(&m);
    assert!(rel(flux, vols[m.region_index("core").unwrap()]) < 1e-12);
    // Outer box: closes the whole domain, outward.
    let (_, flux) = surface_stats(&m, "outer");
    assert!(rel(flux, vols.iter().sum()) < 1e-12);
}

/// One triangle with 0, 1 or 2 nodes on the axis: 3, 2, 1 tets per sector, each
/// sector of volume sin(2π/n) · area · mean r.
#[test]
fn prism_pyramid_and_tet_wedges() {
    for nodes in [
        [[0.5, 0.0], [1.0, 0.1], [0.7, 0.6]],
        [[0.0, 0.0], [1.0, 0.1], [0.7, 0.6]],
        [[0.0, 0.0], [1.0, 0.3], [0.0, 0.6]],
    ] {
        let nodes: Vec<Vec2> = nodes.iter().map(|&[r, z]| Vec2::new(r, z)).collect();
        let on = nodes.iter().filter(|p| p.x == 0.0).count();
        let mer = Mesh2d {
            nodes: nodes.clone(),
            triangles: vec![[0, 1, 2]],
            triangle_region: vec![0],
            region_names: vec!["a".into()],
            boundary_edges: vec![BoundaryEdge {
                nodes: [0, 1],
                tag: 0,
            }],
            boundary_names: vec!["bottom".into()],
        };
        for n in [3, 5, 16] {
            let m = revolve_meridian(&mer, n).unwrap();
            assert_eq!(m.tets.len(), n * (3 - on));
            let want = revolved_volumes(&mer, n)[0];
            assert!(rel(region_volumes(&m)[0], want) < 1e-13);
            assert!((0..m.tets.len()).all(|t| m.tet_volume(t) > 0.0));
            // The bottom edge: a quad (two faces) per sector, or one triangle from the axis.
            let faces = if nodes[0][0] == 0.0 { n } else { 2 * n };
            assert_eq!(m.boundary_faces.len(), faces);
        }
    }
}

#[test]
fn bad_meridians_are_rejected() {
    let mer = meridian(0.2);
    assert!(matches!(
        revolve_meridian(&mer, 2),
        Err(MeshError::BadOption { name: "n_phi", .. })
    ));
    let mut neg = mer.clone();
    neg.nodes[0][0] = -1e-3;
    let e = revolve_meridian(&neg, 8).unwrap_err();
    assert!(matches!(e, MeshError::BadMeridian { .. }));
    assert!(e.to_string().contains("node 0"), "{e}");
    let flat = Mesh2d {
        nodes: vec![Vec2::zeros(), Vec2::new(0.0, 1.0), Vec2::new(0.0, 2.0)],
        triangles: vec![[0, 1, 2]],
        triangle_region: vec![0],
        region_names: vec!["a".into()],
        ..Mesh2d::default()
    };
    let e = revolve_meridian(&flat, 8).unwrap_err();
    assert!(e.to_string().contains("triangle 0"), "{e}");
    let mut bad_region = mer.clone();
    bad_region.triangle_region[3] = 99;
    assert!(
        revolve_meridian(&bad_region, 8)
            .unwrap_err()
            .to_string()
            .contains("triangle 3")
    );
}

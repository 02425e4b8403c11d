//! Shared checks for the 3-D mesh tests (a module of the `mesh` test
//! binary and of the mesh bench; it has no tests of its own).
#![allow(dead_code)]

use fluxmap::math::Vec3;
use fluxmap::mesh::{CoaxialModel, CoaxialPart, Mesh2d, Mesh3d};
use std::collections::HashMap;
use std::f64::consts::TAU;

/// The SPEC §4.2 default motor: magnet r 5 mm, length 20 mm; cover r 9–10 mm, length
/// 30 mm; air sphere of radius 0.3 m. Part sizes 1 mm × `scale`, air near the motor
/// 2 mm × `scale`, far 30 mm.
pub fn spec_motor(scale: f64) -> CoaxialModel {
    let mut m = CoaxialModel::new(
        vec![
            CoaxialPart::new("magnet", 0.0, 5e-3, -10e-3, 10e-3, 1e-3 * scale),
            CoaxialPart::new("cover", 9e-3, 10e-3, -15e-3, 15e-3, 1e-3 * scale),
        ],
        0.3,
    );
    m.air_size_near = 2e-3 * scale;
    m.air_size_far = 30e-3;
    m
}

/// Area vector (½ (b − a) × (c − a)) of a triangle.
pub fn area_vector(m: &Mesh3d, f: [usize; 3]) -> Vec3 {
    let [a, b, c] = f.map(|i| m.nodes[i]);
    (b - a).cross(&(c - a)) * 0.5
}

/// The outward-oriented faces of a positive tetrahedron [a, b, c, d].
pub fn tet_faces(t: [usize; 4]) -> [[usize; 3]; 4] {
    let [a, b, c, d] = t;
    [[b, c, d], [a, d, c], [a, b, d], [a, c, b]]
}

/// A triangle rotated so that its smallest node comes first (orientation kept).
pub fn canonical(f: [usize; 3]) -> [usize; 3] {
    let k = (0..3).min_by_key(|&i| f[i]).unwrap();
    [f[k], f[(k + 1) % 3], f[(k + 2) % 3]]
}

fn sorted(f: [usize; 3]) -> [usize; 3] {
    let mut s = f;
    s.sort_unstable();
    s
}

/// What [`check_topology`] found.
#[derive(Debug)]
pub struct Topology {
    /// Faces shared by two tetrahedra.
    pub interior_faces: usize,
    /// Faces of one tetrahedron only.
    pub surface_faces: usize,
}

/// Validity of a revolved model mesh, each check able to fail:
/// - every tetrahedron strictly positive, region index valid, no node unused;
/// - every face in one or two tetrahedra; two tetrahedra see a shared face with opposite
///   orientations (conformity, also across the seam);
/// - the faces of one tetrahedron are exactly the faces tagged `outer`, each oriented
///   outward;
/// - every tagged face is a mesh face, tagged once; faces between two regions are exactly
///   the faces with an interface tag `"A|B"`, oriented from region A into region B;
///   no face inside one region is tagged.
pub fn check_topology(m: &Mesh3d, outer: &str) -> Topology {
    assert_eq!(m.tets.len(), m.tet_region.len());
    let mut used = vec![false; m.nodes.len()];
    // sorted face → (outward orientation, tet) for each tet having it
    let mut faces: HashMap<[usize; 3], Vec<([usize; 3], usize)>> = HashMap::new();
    for (t, tet) in m.tets.iter().enumerate() {
        assert!(m.tet_volume(t) > 0.0, "tet {t} {tet:?} not positive");
        assert!((m.tet_region[t] as usize) < m.region_names.len());
        for &i in tet {
            used[i] = true;
        }
        for f in tet_faces(*tet) {
            faces.entry(sorted(f)).or_default().push((canonical(f), t));
        }
    }
    assert!(used.iter().all(|&u| u), "unused nodes");
    let outer_tag = m.boundary_index(outer).expect("outer tag") as u32;
    let mut tagged: HashMap<[usize; 3], (u32, [usize; 3])> = HashMap::new();
    for f in &m.boundary_faces {
        assert!((f.tag as usize) < m.boundary_names.len());
        let prev = tagged.insert(sorted(f.nodes), (f.tag, canonical(f.nodes)));
        assert!(prev.is_none(), "face {:?} tagged twice", f.nodes);
        assert!(
            faces.contains_key(&sorted(f.nodes)),
            "tagged face {:?} is not a mesh face",
            f.nodes
        );
    }
    let (mut interior, mut surface) = (0, 0);
    for (key, owners) in &faces {
        match owners.as_slice() {
            [(o, _)] => {
                surface += 1;
                let (tag, orient) = tagged
                    .get(key)
                    .unwrap_or_else(|| panic!("surface face {key:?} untagged"));
                assert_eq!(*tag, outer_tag, "surface face {key:?} not tagged {outer}");
                assert_eq!(orient, o, "outer face {key:?} not oriented outward");
            }
            [(o1, t1), (o2, t2)] => {
                interior += 1;
                assert_ne!(
                    o1, o2,
                    "face {key:?} has the same orientation in tets {t1}, {t2}"
                );
                let (r1, r2) = (m.tet_region[*t1], m.tet_region[*t2]);
                if r1 == r2 {
                    assert!(
                        !tagged.contains_key(key),
                        "face {key:?} inside a region is tagged"
                    );
                    continue;
                }
                let (tag, orient) = tagged
                    .get(key)
                    .unwrap_or_else(|| panic!("interface face {key:?} untagged"));
                let (a, b) = (r1.min(r2) as usize, r1.max(r2) as usize);
                let want = format!("{}|{}", m.region_names[a], m.region_names[b]);
                assert_eq!(m.boundary_names[*tag as usize], want);
                // Oriented outward of the tet in region A.
                let from_a = if r1 as usize == a { o1 } else { o2 };
                assert_eq!(
                    orient, from_a,
                    "interface face {key:?} not oriented from {want}"
                );
            }
            _ => panic!("face {key:?} in {} tets", owners.len()),
        }
    }
    Topology {
        interior_faces: interior,
        surface_faces: surface,
    }
}

/// Volume of each region (m³).
pub fn region_volumes(m: &Mesh3d) -> Vec<f64> {
    let mut v = vec![0.0; m.region_names.len()];
    for t in 0..m.tets.len() {
        v[m.tet_region[t] as usize] += m.tet_volume(t);
    }
    v
}

/// The exact volume of each region of the n-sector revolution of `meridian`:
/// n sin(2π/n) ∫ r dA, ∫ r dA = Σ area · mean r over the triangles.
pub fn revolved_volumes(meridian: &Mesh2d, n: usize) -> Vec<f64> {
    let mut v = vec![0.0; meridian.region_names.len()];
    let f = n as f64 * (TAU / n as f64).sin();
    for (t, tri) in meridian.triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|i| meridian.nodes[i]);
        let area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
        v[meridian.triangle_region[t] as usize] += f * area * (a[0] + b[0] + c[0]) / 3.0;
    }
    v
}

/// Σ area and ⅓ Σ x·n dA (the enclosed volume by the divergence theorem when the faces
/// close a surface with outward normals) of the faces tagged `name`.
pub fn surface_stats(m: &Mesh3d, name: &str) -> (f64, f64) {
    let tag = m
        .boundary_index(name)
        .unwrap_or_else(|| panic!("no tag {name}")) as u32;
    let (mut area, mut flux) = (0.0, 0.0);
    for f in m.boundary_faces.iter().filter(|f| f.tag == tag) {
        let av = area_vector(m, f.nodes);
        let [a, b, c] = f.nodes.map(|i| m.nodes[i]);
        let x = (a + b + c) / 3.0;
        area += av.norm();
        flux += x.dot(&av) / 3.0;
    }
    (area, flux)
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

//! Gmsh `.msh` 4.1 for tetrahedra: round trip of our meshes, a mesh made by Gmsh, errors.

use crate::mesh3d_common as common;

use common::*;
use fluxmap::mesh::{MshError, read_msh_str, read_msh3d, read_msh3d_str, sphere_mesh, write_msh3d};

/// Made by Gmsh 4.15.2 (Python API, OpenCASCADE): the unit cube, MeshSizeMin = MeshSizeMax
/// = 1; physical volume 4 "block", physical surfaces 9 "floor" (z = 0) and 2 (unnamed, the
/// other five faces).
const GMSH_CUBE: &str = r#"$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
2
2 9 "floor"
3 4 "block"
$EndPhysicalNames
$Entities
8 12 6 1
1 0 0 1 0 
2 0 0 0 0 
3 0 1 1 0 
4 0 1 0 0 
5 1 0 1 0 
6 1 0 0 0 
7 1 1 1 0 
8 1 1 0 0 
1 -1e-07 -1e-07 -9.999999994736442e-08 1e-07 1e-07 1.0000001 0 2 2 -1 
2 -1e-07 -9.999999994736442e-08 0.9999999000000001 1e-07 1.0000001 1.0000001 0 2 1 -3 
3 -1e-07 0.9999999000000001 -9.999999994736442e-08 1e-07 1.0000001 1.0000001 0 2 4 -3 
4 -1e-07 -9.999999994736442e-08 -1e-07 1e-07 1.0000001 1e-07 0 2 2 -4 
5 0.9999999000000001 -1e-07 -9.999999994736442e-08 1.0000001 1e-07 1.0000001 0 2 6 -5 
6 0.9999999000000001 -9.999999994736442e-08 0.9999999000000001 1.0000001 1.0000001 1.0000001 0 2 5 -7 
7 0.9999999000000001 0.9999999000000001 -9.999999994736442e-08 1.0000001 1.0000001 1.0000001 0 2 8 -7 
8 0.9999999000000001 -9.999999994736442e-08 -1e-07 1.0000001 1.0000001 1e-07 0 2 6 -8 
9 -9.999999994736442e-08 -1e-07 -1e-07 1.0000001 1e-07 1e-07 0 2 2 -6 
10 -9.999999994736442e-08 -1e-07 0.9999999000000001 1.0000001 1e-07 1.0000001 0 2 1 -5 
11 -9.999999994736442e-08 0.9999999000000001 -1e-07 1.0000001 1.0000001 1e-07 0 2 4 -8 
12 -9.999999994736442e-08 0.9999999000000001 0.9999999000000001 1.0000001 1.0000001 1.0000001 0 2 3 -7 
1 -1e-07 -9.999999994736442e-08 -9.999999994736442e-08 1e-07 1.0000001 1.0000001 1 2 4 -1 4 3 -2 
2 0.9999999000000001 -9.999999994736442e-08 -9.999999994736442e-08 1.0000001 1.0000001 1.0000001 1 2 4 -5 8 7 -6 
3 -9.999999994736442e-08 -1e-07 -9.999999994736442e-08 1.0000001 1e-07 1.0000001 1 2 4 -9 1 10 -5 
4 -9.999999994736442e-08 0.9999999000000001 -9.999999994736442e-08 1.0000001 1.0000001 1.0000001 1 2 4 -11 3 12 -7 
5 -9.999999994736442e-08 -9.999999994736442e-08 -1e-07 1.0000001 1.0000001 1e-07 1 9 4 -4 9 8 -11 
6 -9.999999994736442e-08 -9.999999994736442e-08 0.9999999000000001 1.0000001 1.0000001 1.0000001 1 2 4 -2 10 6 -12 
1 -9.999999994736442e-08 -9.999999994736442e-08 -9.999999994736442e-08 1.0000001 1.0000001 1.0000001 1 4 6 -1 2 -3 4 -5 6 
$EndEntities
$Nodes
15 14 1 14
0 1 0 1
1
0 0 1
0 2 0 1
2
0 0 0
0 3 0 1
3
0 1 1
0 4 0 1
4
0 1 0
0 5 0 1
5
1 0 1
0 6 0 1
6
1 0 0
0 7 0 1
7
1 1 1
0 8 0 1
8
1 1 0
2 1 0 1
9
0 0.5 0.5
2 2 0 1
10
1 0.5 0.5
2 3 0 1
11
0.5 0 0.5
2 4 0 1
12
0.5 1 0.5
2 5 0 1
13
0.5 0.5 0
2 6 0 1
14
0.5 0.5 1
3 1 0 0
$EndNodes
$Elements
7 48 1 48
2 1 2 4
1 2 1 9 
2 1 3 9 
3 4 2 9 
4 3 4 9 
2 2 2 4
5 6 10 5 
6 5 10 7 
7 8 10 6 
8 7 10 8 
2 3 2 4
9 1 2 11 
10 5 1 11 
11 2 6 11 
12 6 5 11 
2 4 2 4
13 3 12 4 
14 7 12 3 
15 4 12 8 
16 8 12 7 
2 5 2 4
17 2 4 13 
18 6 2 13 
19 4 8 13 
20 8 6 13 
2 6 2 4
21 1 14 3 
22 5 14 1 
23 3 14 7 
24 7 14 5 
3 1 4 24
25 12 9 11 14 
26 9 13 12 11 
27 13 12 11 10 
28 14 11 12 10 
29 13 4 12 8 
30 13 2 9 4 
31 12 4 9 3 
32 1 9 3 14 
33 9 2 11 1 
34 2 13 11 6 
35 14 1 11 5 
36 12 3 14 7 
37 7 5 14 10 
38 8 7 12 10 
39 10 5 11 6 
40 10 13 8 6 
41 1 11 9 14 
42 9 12 3 14 
43 9 13 4 12 
44 9 2 13 11 
45 11 14 5 10 
46 7 14 12 10 
47 12 13 8 10 
48 10 11 13 6 
$EndElements
"#;

#[test]
fn round_trip_is_identical() {
    let m = sphere_mesh(0.1, 0.4, 0.04, 0.15, 8).unwrap();
    let mut buf = Vec::new();
    write_msh3d(&m, &mut buf).unwrap();
    let back = read_msh3d(&buf[..]).unwrap();
    assert_eq!(back, m);
    // Written twice: the same bytes.
    let mut again = Vec::new();
    write_msh3d(&back, &mut again).unwrap();
    assert_eq!(again, buf);
}

#[test]
fn reads_a_gmsh_tetrahedral_mesh() {
    let m = read_msh3d_str(GMSH_CUBE).unwrap();
    assert_eq!(m.nodes.len(), 14);
    assert_eq!(m.tets.len(), 24);
    assert_eq!(m.region_names, vec!["block"]);
    // Physical tags 2 (unnamed) and 9, by increasing tag.
    assert_eq!(m.boundary_names, vec!["boundary2", "floor"]);
    let floor = m.boundary_index("floor").unwrap() as u32;
    assert_eq!(
        m.boundary_faces.iter().filter(|f| f.tag == floor).count(),
        4
    );
    assert_eq!(m.boundary_faces.len(), 24);
    for f in m.boundary_faces.iter().filter(|f| f.tag == floor) {
        assert!(f.nodes.iter().all(|&i| m.nodes[i][2] == 0.0));
    }
    // Positive tets filling the cube; every face of one tet is a tagged face.
    let vol: f64 = (0..m.tets.len()).map(|t| m.tet_volume(t)).sum();
    assert!((vol - 1.0).abs() < 1e-14, "{vol}");
    assert!((0..m.tets.len()).all(|t| m.tet_volume(t) > 0.0));
    let mut count = std::collections::HashMap::new();
    for t in &m.tets {
        for f in tet_faces(*t) {
            let mut k = f;
            k.sort();
            *count.entry(k).or_insert(0) += 1;
        }
    }
    let mut surface: Vec<[usize; 3]> = count.iter().filter(|e| *e.1 == 1).map(|e| *e.0).collect();
    let mut tagged: Vec<[usize; 3]> = m
        .boundary_faces
        .iter()
        .map(|f| {
            let mut k = f.nodes;
            k.sort();
            k
        })
        .collect();
    surface.sort();
    tagged.sort();
    assert_eq!(surface, tagged);
}

#[test]
fn inverted_tets_are_reoriented() {
    // Swap two nodes of the first tetrahedron (element 25).
    let text = GMSH_CUBE.replacen("\n25 12 9 11 14 \n", "\n25 9 12 11 14 \n", 1);
    assert_ne!(text, GMSH_CUBE);
    let m = read_msh3d_str(&text).unwrap();
    let orig = read_msh3d_str(GMSH_CUBE).unwrap();
    assert!((0..m.tets.len()).all(|t| m.tet_volume(t) > 0.0));
    assert_ne!(m.tets[0], orig.tets[0]);
    let sorted = |mut t: [usize; 4]| {
        t.sort();
        t
    };
    assert_eq!(sorted(m.tets[0]), sorted(orig.tets[0]));
    assert_eq!(m.tet_volume(0), orig.tet_volume(0));
    assert_eq!(m.tets[1..], orig.tets[1..]);
}

#[test]
fn errors() {
    // A volume without a physical group.
    let text = GMSH_CUBE.replacen(" 1 4 6 -1 2 -3 4 -5 6 ", " 0 6 -1 2 -3 4 -5 6 ", 1);
    assert_ne!(text, GMSH_CUBE);
    match read_msh3d_str(&text) {
        Err(MshError::NoPhysicalVolume { entity: 1 }) => {}
        other => panic!("{other:?}"),
    }
    // Prisms are not read; the message lists what is.
    let text = GMSH_CUBE.replacen("3 1 4 24\n25 12 9 11 14 ", "3 1 6 24\n25 12 9 11 14 1 2", 1);
    let e = read_msh3d_str(&text).unwrap_err();
    assert!(
        matches!(
            e,
            MshError::UnsupportedElement {
                element_type: 6,
                dim: 3,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("prism") && e.to_string().contains("tetrahedra (type 4)"));
    // Only surfaces: no tetrahedra.
    let cut = GMSH_CUBE.replacen("7 48 1 48", "6 24 1 24", 1);
    let cut = &cut[..cut.find("3 1 4 24").unwrap()];
    let cut = format!("{cut}$EndElements\n");
    assert!(matches!(read_msh3d_str(&cut), Err(MshError::NoTetrahedra)));
    // A missing node.
    let text = GMSH_CUBE.replacen("\n25 12 9 11 14 \n", "\n25 12 9 11 99 \n", 1);
    assert!(matches!(
        read_msh3d_str(&text),
        Err(MshError::MissingNode { node: 99, .. })
    ));
    // The 2-D reader refuses the tetrahedra, naming them.
    let e = read_msh_str(GMSH_CUBE).unwrap_err();
    assert!(
        matches!(
            e,
            MshError::UnsupportedElement {
                element_type: 4,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("tetrahedron"));
}

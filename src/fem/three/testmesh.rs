//! Structured tetrahedral meshes for tests and benchmarks: a cube split into cells, each cell
//! into the six Kuhn tetrahedra along its main diagonal (conforming across cells).

use crate::math::Vec3;
use crate::mesh::{BoundaryFace, Mesh3d};

/// The cube `[−half, half]³` with `n` cells per side; cells whose centre lies in the inner
/// cube `|x|∞ < inner_half` form region `"inner"`, the rest `"air"`; the cube's surface is
/// tagged `"outer"`.
pub fn box_mesh(n: usize, half: f64, inner_half: f64) -> Mesh3d {
    let id = |i: usize, j: usize, k: usize| (i * (n + 1) + j) * (n + 1) + k;
    let h = 2.0 * half / n as f64;
    let mut nodes = Vec::with_capacity((n + 1).pow(3));
    for i in 0..=n {
        for j in 0..=n {
            for k in 0..=n {
                nodes.push(Vec3::new(
                    -half + i as f64 * h,
                    -half + j as f64 * h,
                    -half + k as f64 * h,
                ));
            }
        }
    }
    let mut tets = Vec::with_capacity(6 * n * n * n);
    let mut tet_region = Vec::with_capacity(6 * n * n * n);
    const PERMS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let c = [i, j, k].map(|v| -half + (v as f64 + 0.5) * h);
                let inner = c.iter().all(|x| x.abs() < inner_half);
                for p in PERMS {
                    let mut cur = [i, j, k];
                    let mut t = [id(i, j, k), 0, 0, 0];
                    for (s, &ax) in p.iter().enumerate() {
                        cur[ax] += 1;
                        t[s + 1] = id(cur[0], cur[1], cur[2]);
                    }
                    tets.push(t);
                    tet_region.push(u32::from(!inner));
                }
            }
        }
    }
    let mut mesh = Mesh3d {
        nodes,
        tets,
        tet_region,
        region_names: vec!["inner".into(), "air".into()],
        boundary_faces: Vec::new(),
        boundary_names: vec!["outer".into()],
    };
    for t in 0..mesh.tets.len() {
        if mesh.tet_volume(t) < 0.0 {
            mesh.tets[t].swap(2, 3);
        }
    }
    // Surface faces: faces of the tetrahedra whose three nodes lie on one cube face.
    let on = |p: Vec3, ax: usize, s: f64| (p[ax] - s * half).abs() < 1e-9 * half;
    let mut faces = Vec::new();
    for t in &mesh.tets {
        for skip in 0..4 {
            let f: Vec<usize> = (0..4).filter(|&q| q != skip).map(|q| t[q]).collect();
            let f = [f[0], f[1], f[2]];
            let pts = f.map(|q| mesh.nodes[q]);
            if (0..3).any(|ax| {
                [-1.0, 1.0]
                    .iter()
                    .any(|&s| pts.iter().all(|&p| on(p, ax, s)))
            }) {
                faces.push(BoundaryFace { nodes: f, tag: 0 });
            }
        }
    }
    mesh.boundary_faces = faces;
    mesh
}

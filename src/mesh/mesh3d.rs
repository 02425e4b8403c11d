//! The linear tetrahedral mesh type shared by the 3-D meshers and the 3-D FEM.

/// A tagged boundary triangle of a [`Mesh3d`] (a piece of a tagged surface: an outer
/// boundary or a material interface).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoundaryFace {
    /// The three node indices.
    pub nodes: [usize; 3],
    /// Tag of the surface it belongs to (index into [`Mesh3d::boundary_names`]).
    pub tag: u32,
}

/// A linear (4-node) tetrahedral mesh in 3-D space.
///
/// Coordinates are `(x, y, z)` in m. Tetrahedra are positively oriented
/// (`(p1 − p0) · ((p2 − p0) × (p3 − p0)) > 0`). Second-order elements are built from this
/// mesh by the FEM (edge midpoints), so the mesh itself is always P1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh3d {
    /// Node coordinates (m).
    pub nodes: Vec<[f64; 3]>,
    /// Node indices of each tetrahedron, positively oriented.
    pub tets: Vec<[usize; 4]>,
    /// Region index of each tetrahedron (index into `region_names`).
    pub tet_region: Vec<u32>,
    /// Names of the regions.
    pub region_names: Vec<String>,
    /// Triangles lying on tagged surfaces (outer boundary, interfaces).
    pub boundary_faces: Vec<BoundaryFace>,
    /// Names of the boundary tags (index = tag).
    pub boundary_names: Vec<String>,
}

impl Mesh3d {
    /// Signed volume of tetrahedron `t` (m³; positive for a valid mesh).
    pub fn tet_volume(&self, t: usize) -> f64 {
        let [a, b, c, d] = self.tets[t].map(|i| self.nodes[i]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
        (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
            + u[2] * (v[0] * w[1] - v[1] * w[0]))
            / 6.0
    }

    /// Index of the region called `name`, if any.
    pub fn region_index(&self, name: &str) -> Option<usize> {
        self.region_names.iter().position(|n| n == name)
    }

    /// Index of the boundary tag called `name`, if any.
    pub fn boundary_index(&self, name: &str) -> Option<usize> {
        self.boundary_names.iter().position(|n| n == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_tet_volume_and_lookups() {
        let m = Mesh3d {
            nodes: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            tets: vec![[0, 1, 2, 3]],
            tet_region: vec![0],
            region_names: vec!["air".into()],
            boundary_faces: vec![],
            boundary_names: vec!["outer".into()],
        };
        assert!((m.tet_volume(0) - 1.0 / 6.0).abs() < 1e-15);
        assert_eq!(m.region_index("air"), Some(0));
        assert_eq!(m.region_index("iron"), None);
        assert_eq!(m.boundary_index("outer"), Some(0));
    }
}

//! The linear tetrahedral mesh type shared by the 3-D meshers and the 3-D FEM.

use crate::math::Vec3;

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
    pub nodes: Vec<Vec3>,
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
        six_volume(self.tets[t].map(|i| self.nodes[i])) / 6.0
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

/// Six times the signed volume of the tetrahedron `p`, `(p1 − p0) · ((p2 − p0) × (p3 − p0))`
/// (m³).
pub(crate) fn six_volume(p: [Vec3; 4]) -> f64 {
    (p[1] - p[0]).dot(&(p[2] - p[0]).cross(&(p[3] - p[0])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_tet_volume_and_lookups() {
        let m = Mesh3d {
            nodes: vec![Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::z()],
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

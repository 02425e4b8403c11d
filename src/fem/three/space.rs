//! Lagrange spaces on a [`Mesh3d`]: P1 (vertex DOFs) and P2 (vertex + edge-midpoint DOFs).
//! Local DOF order: see [`super::tet`]. Geometry is straight-sided (the mesh is P1).

use super::tet::{TET_EDGES, TetGeometry};
use crate::fem::error::FemError;
use crate::fem::space::Order;
use crate::math::Vec3;
use crate::mesh::Mesh3d;
use std::collections::HashMap;

/// A P1 or P2 space on a tetrahedral mesh.
#[derive(Clone, Debug)]
pub struct FeSpace {
    order: Order,
    n_local: usize,
    /// Element DOFs, `n_local` per element.
    dofs: Vec<usize>,
    /// Mesh node → vertex DOF (`usize::MAX` for nodes no tetrahedron uses).
    node_dof: Vec<usize>,
    /// Edge (sorted node pair) → edge DOF (P2 only).
    edge_dof: HashMap<(usize, usize), usize>,
    dof_coords: Vec<Vec3>,
    geometry: Vec<TetGeometry>,
}

/// Number of local DOFs of a tetrahedron of `order` (4 or 10).
pub fn tet_n_local(order: Order) -> usize {
    match order {
        Order::P1 => 4,
        Order::P2 => 10,
    }
}

impl FeSpace {
    /// Build the space; errors on degenerate or negatively oriented tetrahedra and on node
    /// indices out of range (naming the element).
    pub fn new(mesh: &Mesh3d, order: Order) -> Result<FeSpace, FemError> {
        let nn = mesh.nodes.len();
        let mut geometry = Vec::with_capacity(mesh.tets.len());
        for (e, t) in mesh.tets.iter().enumerate() {
            if t.iter().any(|&i| i >= nn) {
                return Err(FemError::InvalidMesh(format!(
                    "tetrahedron {e} refers to a node index ≥ {nn}"
                )));
            }
            let g =
                TetGeometry::new(t.map(|i| mesh.nodes[i])).ok_or_else(|| FemError::BadElement {
                    element: e,
                    reason: format!(
                        "tetrahedron is degenerate or negatively oriented (volume {:e} m³)",
                        mesh.tet_volume(e)
                    ),
                })?;
            geometry.push(g);
        }
        let mut node_dof = vec![usize::MAX; nn];
        let mut dof_coords = Vec::new();
        for t in &mesh.tets {
            for &i in t {
                if node_dof[i] == usize::MAX {
                    node_dof[i] = dof_coords.len();
                    dof_coords.push(mesh.nodes[i]);
                }
            }
        }
        let n_local = tet_n_local(order);
        let mut dofs = Vec::with_capacity(n_local * mesh.tets.len());
        let mut edge_dof = HashMap::new();
        for t in &mesh.tets {
            for &i in t {
                dofs.push(node_dof[i]);
            }
            if order == Order::P2 {
                for [a, b] in TET_EDGES {
                    let (p, q) = (t[a].min(t[b]), t[a].max(t[b]));
                    let d = *edge_dof.entry((p, q)).or_insert_with(|| {
                        let (x, y) = (mesh.nodes[p], mesh.nodes[q]);
                        dof_coords.push((x + y) * 0.5);
                        dof_coords.len() - 1
                    });
                    dofs.push(d);
                }
            }
        }
        Ok(FeSpace {
            order,
            n_local,
            dofs,
            node_dof,
            edge_dof,
            dof_coords,
            geometry,
        })
    }

    /// Polynomial order.
    pub fn order(&self) -> Order {
        self.order
    }

    /// DOFs per element (4 or 10).
    pub fn n_local(&self) -> usize {
        self.n_local
    }

    /// Number of DOFs.
    pub fn n_dofs(&self) -> usize {
        self.dof_coords.len()
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.geometry.len()
    }

    /// Global DOFs of element `e` in local order.
    #[inline]
    pub fn element_dofs(&self, e: usize) -> &[usize] {
        &self.dofs[e * self.n_local..(e + 1) * self.n_local]
    }

    /// Geometry of element `e`.
    #[inline]
    pub fn geometry(&self, e: usize) -> &TetGeometry {
        &self.geometry[e]
    }

    /// Coordinates of every DOF (vertices, then edge midpoints).
    pub fn dof_coords(&self) -> &[Vec3] {
        &self.dof_coords
    }

    /// Vertex DOF of mesh node `n` (`None` if no tetrahedron uses it).
    pub fn node_dof(&self, n: usize) -> Option<usize> {
        self.node_dof.get(n).copied().filter(|&d| d != usize::MAX)
    }

    /// DOFs of the boundary triangle with mesh nodes `f` in the local order of a P1/P2
    /// triangle (vertices, then midpoints of (0,1), (1,2), (2,0)); `None` if a node or an
    /// edge is not in the space.
    pub fn face_dofs(&self, f: [usize; 3]) -> Option<Vec<usize>> {
        let mut out = Vec::with_capacity(6);
        for &n in &f {
            out.push(self.node_dof(n)?);
        }
        if self.order == Order::P2 {
            for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                out.push(*self.edge_dof.get(&(a.min(b), a.max(b)))?);
            }
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_tets() -> Mesh3d {
        Mesh3d {
            nodes: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(1.0, 1.0, 1.0),
            ],
            tets: vec![[0, 1, 2, 3], [1, 2, 3, 4]],
            tet_region: vec![0, 0],
            region_names: vec!["air".into()],
            ..Mesh3d::default()
        }
    }

    #[test]
    fn p2_space_shares_face_edges() {
        let mut m = two_tets();
        if m.tet_volume(1) < 0.0 {
            m.tets[1].swap(0, 1);
        }
        let s = FeSpace::new(&m, Order::P2).unwrap();
        // 5 vertices + 6 + 6 − 3 shared edges.
        assert_eq!(s.n_dofs(), 5 + 9);
        let f = s.face_dofs([1, 2, 3]).unwrap();
        assert_eq!(f.len(), 6);
        assert!(s.face_dofs([0, 1, 4]).is_none());
        let p1 = FeSpace::new(&m, Order::P1).unwrap();
        assert_eq!(p1.n_dofs(), 5);
    }

    #[test]
    fn inverted_tet_is_an_error_naming_it() {
        let mut m = two_tets();
        m.tets[0].swap(0, 1);
        let e = FeSpace::new(&m, Order::P1).unwrap_err().to_string();
        assert!(e.contains("element 0") && e.contains("negatively"), "{e}");
    }
}

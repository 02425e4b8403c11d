//! Lagrange finite-element spaces on a [`Mesh2d`]: P1 (vertex DOFs) and P2 (vertex + edge
//! midpoint DOFs), with optional node identification (tied nodes share their DOFs — the hook
//! for periodic boundaries and for the Kelvin-transformation exterior disk, whose outer
//! circle is identified with the interior domain's outer circle).
//!
//! Local DOF order of a P2 triangle with vertices (0, 1, 2): vertices 0, 1, 2, then the
//! midpoints of edges (0,1), (1,2), (2,0). Geometry is always straight-sided (the mesh is P1).

use super::error::FemError;
use crate::math::Vec2;
use crate::mesh::Mesh2d;

/// Polynomial order of the Lagrange space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Order {
    /// Linear triangles (3 DOFs per element).
    P1,
    /// Quadratic triangles (6 DOFs per element).
    P2,
}

impl Order {
    /// Number of DOFs per triangle.
    pub fn n_local(self) -> usize {
        match self {
            Order::P1 => 3,
            Order::P2 => 6,
        }
    }
    /// Polynomial degree (1 or 2).
    pub fn degree(self) -> u32 {
        match self {
            Order::P1 => 1,
            Order::P2 => 2,
        }
    }
}

/// Straight-sided triangle geometry: vertices, area and the (constant) gradients of the
/// barycentric coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleGeometry {
    /// Vertex coordinates (m).
    pub vertices: [Vec2; 3],
    /// Area (m², > 0 for counter-clockwise triangles).
    pub area: f64,
    /// `∇λ_k` (1/m).
    pub grad_lambda: [Vec2; 3],
}

impl TriangleGeometry {
    /// Geometry of the triangle `v`; `None` if it is degenerate or clockwise (area ≤ 0 or
    /// not finite).
    pub fn new(v: [Vec2; 3]) -> Option<TriangleGeometry> {
        let [p0, p1, p2] = v;
        let (e1, e2) = (p1 - p0, p2 - p0);
        let det = e1.perp(&e2);
        // Relative test against the edge lengths so that tiny (but valid) triangles pass.
        let scale = e1.x.abs() + e1.y.abs() + e2.x.abs() + e2.y.abs();
        if !(det.is_finite() && det > 1e-14 * scale * scale) {
            return None;
        }
        let inv = 1.0 / det;
        let grad_lambda = [
            Vec2::new(p1.y - p2.y, p2.x - p1.x) * inv,
            Vec2::new(p2.y - p0.y, p0.x - p2.x) * inv,
            Vec2::new(p0.y - p1.y, p1.x - p0.x) * inv,
        ];
        Some(TriangleGeometry {
            vertices: v,
            area: 0.5 * det,
            grad_lambda,
        })
    }

    /// Point at barycentric coordinates `l`.
    #[inline]
    pub fn point(&self, l: &[f64; 3]) -> Vec2 {
        let v = &self.vertices;
        v[0] * l[0] + v[1] * l[1] + v[2] * l[2]
    }

    /// Barycentric coordinates of the point `p` (may be outside [0, 1] if `p` is outside).
    pub fn barycentric(&self, p: Vec2) -> [f64; 3] {
        let d = p - self.vertices[0];
        let g = &self.grad_lambda;
        let l1 = g[1].dot(&d);
        let l2 = g[2].dot(&d);
        [1.0 - l1 - l2, l1, l2]
    }
}

/// Values and gradients of the local basis functions of `order` at barycentric point `l`
/// (gradients w.r.t. x, y using the triangle's `grad_lambda`). Only the first
/// `order.n_local()` entries are written.
#[inline]
pub fn eval_basis(
    order: Order,
    l: &[f64; 3],
    gl: &[Vec2; 3],
    phi: &mut [f64; 6],
    grad: &mut [Vec2; 6],
) {
    match order {
        Order::P1 => {
            phi[..3].copy_from_slice(l);
            grad[..3].copy_from_slice(gl);
        }
        Order::P2 => {
            for k in 0..3 {
                phi[k] = l[k] * (2.0 * l[k] - 1.0);
                let d = 4.0 * l[k] - 1.0;
                grad[k] = gl[k] * d;
            }
            const E: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];
            for (m, &(a, b)) in E.iter().enumerate() {
                phi[3 + m] = 4.0 * l[a] * l[b];
                grad[3 + m] = (gl[a] * l[b] + gl[b] * l[a]) * 4.0;
            }
        }
    }
}

/// A Lagrange FE space (DOF map) on a triangle mesh.
#[derive(Clone, Debug)]
pub struct FeSpace {
    order: Order,
    nodes: Vec<Vec2>,
    triangles: Vec<[usize; 3]>,
    /// Flat element → DOF table (`n_local` per triangle).
    elem_dofs: Vec<usize>,
    dof_coords: Vec<Vec2>,
    /// DOF of each mesh node (`usize::MAX` for nodes in no triangle).
    node_dof: Vec<usize>,
    /// Sorted unique edge keys (representative node pairs) and their midpoint DOFs (P2).
    edge_keys: Vec<(usize, usize)>,
    edge_dof: Vec<usize>,
    /// Union-find representative of each node (identity without links).
    rep: Vec<usize>,
    n_dofs: usize,
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

impl FeSpace {
    /// Build the space of `order` on `mesh`. `links` are pairs of node indices that are
    /// identified (share a DOF; for P2 an edge whose two end nodes are identified with the
    /// end nodes of another edge shares its midpoint DOF too). Errors: node index out of
    /// range, degenerate or clockwise triangle (element index named).
    pub fn new(mesh: &Mesh2d, order: Order, links: &[(usize, usize)]) -> Result<FeSpace, FemError> {
        let nn = mesh.nodes.len();
        for (i, p) in mesh.nodes.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(FemError::InvalidMesh(format!(
                    "node {i} has non-finite coordinates"
                )));
            }
        }
        for (e, t) in mesh.triangles.iter().enumerate() {
            if t.iter().any(|&n| n >= nn) {
                return Err(FemError::BadElement {
                    element: e,
                    reason: format!("node index out of range ({t:?}, {nn} nodes)"),
                });
            }
            let v = [mesh.nodes[t[0]], mesh.nodes[t[1]], mesh.nodes[t[2]]];
            if TriangleGeometry::new(v).is_none() {
                let v = v.map(|p| [p.x, p.y]);
                return Err(FemError::BadElement {
                    element: e,
                    reason: format!("degenerate or clockwise triangle (vertices {v:?})"),
                });
            }
        }
        let mut parent: Vec<usize> = (0..nn).collect();
        for &(a, b) in links {
            if a >= nn || b >= nn {
                return Err(FemError::InvalidMesh(format!(
                    "node link ({a}, {b}) out of range ({nn} nodes)"
                )));
            }
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
        let rep: Vec<usize> = (0..nn).map(|i| find(&mut parent, i)).collect();
        // Vertex DOFs: numbered in node order of the representatives used by triangles.
        let mut used = vec![false; nn];
        for t in &mesh.triangles {
            for &n in t {
                used[rep[n]] = true;
            }
        }
        let mut rep_dof = vec![usize::MAX; nn];
        let mut dof_coords = Vec::with_capacity(nn);
        let mut n_dofs = 0;
        for i in 0..nn {
            if used[i] && rep[i] == i {
                rep_dof[i] = n_dofs;
                dof_coords.push(mesh.nodes[i]);
                n_dofs += 1;
            }
        }
        let node_dof: Vec<usize> = (0..nn).map(|i| rep_dof[rep[i]]).collect();
        let nl = order.n_local();
        let mut elem_dofs = vec![0usize; mesh.triangles.len() * nl];
        for (e, t) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                elem_dofs[e * nl + k] = node_dof[t[k]];
            }
        }
        let mut edge_keys = Vec::new();
        let mut edge_dof = Vec::new();
        {
            let p2 = order == Order::P2;
            const E: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];
            let mut all: Vec<((usize, usize), u32)> = Vec::with_capacity(3 * mesh.triangles.len());
            for (e, t) in mesh.triangles.iter().enumerate() {
                for (m, &(a, b)) in E.iter().enumerate() {
                    let (ra, rb) = (rep[t[a]], rep[t[b]]);
                    all.push(((ra.min(rb), ra.max(rb)), (3 * e + m) as u32));
                }
            }
            all.sort_unstable();
            let mut i = 0;
            while i < all.len() {
                let key = all[i].0;
                let mut dof = usize::MAX;
                if p2 {
                    dof = n_dofs;
                    n_dofs += 1;
                    let first = all[i].1 as usize;
                    let (e, m) = (first / 3, first % 3);
                    let t = mesh.triangles[e];
                    let (a, b) = E[m];
                    let (pa, pb) = (mesh.nodes[t[a]], mesh.nodes[t[b]]);
                    dof_coords.push((pa + pb) * 0.5);
                }
                edge_keys.push(key);
                edge_dof.push(dof);
                while i < all.len() && all[i].0 == key {
                    if p2 {
                        let id = all[i].1 as usize;
                        elem_dofs[(id / 3) * nl + 3 + id % 3] = dof;
                    }
                    i += 1;
                }
            }
        }
        Ok(FeSpace {
            order,
            nodes: mesh.nodes.clone(),
            triangles: mesh.triangles.clone(),
            elem_dofs,
            dof_coords,
            node_dof,
            edge_keys,
            edge_dof,
            rep,
            n_dofs,
        })
    }

    /// Polynomial order.
    pub fn order(&self) -> Order {
        self.order
    }
    /// Number of DOFs.
    pub fn n_dofs(&self) -> usize {
        self.n_dofs
    }
    /// Number of triangles.
    pub fn n_elements(&self) -> usize {
        self.triangles.len()
    }
    /// Mesh node coordinates.
    pub fn nodes(&self) -> &[Vec2] {
        &self.nodes
    }
    /// Mesh triangles.
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }
    /// DOFs of element `e` (`n_local` entries, local order as in the module docs).
    #[inline]
    pub fn element_dofs(&self, e: usize) -> &[usize] {
        let nl = self.order.n_local();
        &self.elem_dofs[e * nl..(e + 1) * nl]
    }
    /// Coordinates of each DOF (node or edge midpoint).
    pub fn dof_coords(&self) -> &[Vec2] {
        &self.dof_coords
    }
    /// DOF of mesh node `n` (`None` if the node is in no triangle or out of range).
    pub fn node_dof(&self, n: usize) -> Option<usize> {
        self.node_dof.get(n).copied().filter(|&d| d != usize::MAX)
    }
    /// Geometry of element `e`. The constructor has checked every triangle, so this never
    /// fails for `e < n_elements()`.
    #[inline]
    pub fn geometry(&self, e: usize) -> TriangleGeometry {
        let t = self.triangles[e];
        let v = [self.nodes[t[0]], self.nodes[t[1]], self.nodes[t[2]]];
        TriangleGeometry::new(v).unwrap_or(TriangleGeometry {
            vertices: v,
            area: 0.0,
            grad_lambda: [Vec2::zeros(); 3],
        })
    }
    fn edge_index(&self, a: usize, b: usize) -> Option<usize> {
        if a >= self.rep.len() || b >= self.rep.len() {
            return None;
        }
        let (ra, rb) = (self.rep[a], self.rep[b]);
        self.edge_keys.binary_search(&(ra.min(rb), ra.max(rb))).ok()
    }
    /// Whether `(a, b)` is an edge of some triangle (up to node identification).
    pub fn has_edge(&self, a: usize, b: usize) -> bool {
        self.edge_index(a, b).is_some()
    }
    /// Midpoint DOF of the mesh edge `(a, b)` (P2 only; `None` for P1 or if the edge is
    /// not an edge of any triangle).
    pub fn edge_dof(&self, a: usize, b: usize) -> Option<usize> {
        self.edge_index(a, b)
            .map(|i| self.edge_dof[i])
            .filter(|&d| d != usize::MAX)
    }
    /// DOFs lying on the mesh edge `(a, b)`: the two vertex DOFs and, for P2, the midpoint.
    /// `None` if the edge is not an edge of any triangle.
    pub fn edge_dofs(&self, a: usize, b: usize) -> Option<Vec<usize>> {
        self.edge_index(a, b)?;
        let (da, db) = (self.node_dof(a)?, self.node_dof(b)?);
        match self.order {
            Order::P1 => Some(vec![da, db]),
            Order::P2 => Some(vec![da, db, self.edge_dof(a, b)?]),
        }
    }
}

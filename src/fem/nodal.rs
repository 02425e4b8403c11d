//! Smoothed nodal flux density for visualisation (VTK point data).
//!
//! The FE flux density is discontinuous between elements (piecewise constant for P1,
//! piecewise linear for P2). The nodal value at a mesh vertex is the **area-weighted
//! average of the element values at that vertex** over the elements sharing it:
//! `B_n = Σ_e |e| B_e(x_n) / Σ_e |e|` (plain triangle area as weight, also for axisymmetric
//! problems). For P1, `B_e(x_n)` is the element constant; for P2, the element's linear B
//! evaluated at the vertex. Consequently a uniform B (P1 or P2) and a linear B (P2) are
//! reproduced exactly at every node.
//!
//! At a material interface the normal B is continuous but the tangential B jumps (by the
//! permeability ratio, or by the magnet's `μ0 H_c`). Two flavours:
//! - [`nodal_b`]: one value per mesh node, averaged over **all** adjacent elements — smears
//!   the jump across one element layer (fine for plots of |B| in air, misleading on iron
//!   or magnet boundaries);
//! - [`nodal_b_by_region`]: one value per (node, region) pair — the average is taken over
//!   the elements of each region separately, so each side of an interface keeps its own
//!   value. For VTK, write the points `node_of[k]` (duplicated at interfaces) and the cells
//!   [`RegionNodalField::corners`]: the field is then continuous inside every region and
//!   jumps exactly at interfaces.
//!
//! Nodes that belong to no triangle get the zero vector in [`nodal_b`].

use super::post::Solution;
use crate::math::Vec2;

/// Per-(node, region) smoothed B, see the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionNodalField {
    /// Smoothed B (T) of each (node, region) entry.
    pub values: Vec<Vec2>,
    /// Mesh node of each entry.
    pub node_of: Vec<usize>,
    /// Region index of each entry.
    pub region_of: Vec<usize>,
    /// For each element, the entries of its three vertices (local vertex order).
    pub corners: Vec<[usize; 3]>,
}

impl RegionNodalField {
    /// Number of (node, region) entries.
    pub fn len(&self) -> usize {
        self.values.len()
    }
    /// Whether there are no entries.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    /// The smoothed B of element `e` at its three vertices (`None` if out of range).
    pub fn element_corner_values(&self, e: usize) -> Option<[Vec2; 3]> {
        let c = self.corners.get(e)?;
        Some([self.values[c[0]], self.values[c[1]], self.values[c[2]]])
    }
}

const VERTEX: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Element B at its vertices with the element area.
fn element_vertex_b(sol: &Solution, e: usize) -> ([Vec2; 3], f64) {
    let area = sol.space().geometry(e).area;
    let mut out = [Vec2::zeros(); 3];
    for (k, lam) in VERTEX.iter().enumerate() {
        if let Some((_, b)) = sol.eval_in_element(e, *lam) {
            out[k] = b;
        }
    }
    (out, area)
}

/// Area-weighted nodal average of B over all elements at each mesh node (smears material
/// jumps; see the module docs). Indexed like the mesh nodes.
pub fn nodal_b(sol: &Solution) -> Vec<Vec2> {
    let space = sol.space();
    let nn = space.nodes().len();
    let mut acc = vec![(Vec2::zeros(), 0.0); nn];
    for (e, t) in space.triangles().iter().enumerate() {
        let (bv, w) = element_vertex_b(sol, e);
        for k in 0..3 {
            let a = &mut acc[t[k]];
            a.0 += bv[k] * w;
            a.1 += w;
        }
    }
    acc.iter()
        .map(|&(b, w)| if w > 0.0 { b / w } else { Vec2::zeros() })
        .collect()
}

/// Area-weighted nodal average of B per region (each side of an interface keeps its own
/// value; see the module docs).
pub fn nodal_b_by_region(sol: &Solution) -> RegionNodalField {
    let space = sol.space();
    let tris = space.triangles();
    // Entry id of each (node, region) corner: sort the keys.
    let mut keys: Vec<(usize, usize, usize)> = Vec::with_capacity(3 * tris.len());
    for (e, t) in tris.iter().enumerate() {
        let r = sol.element_region(e);
        for (k, &n) in t.iter().enumerate() {
            keys.push((n, r, 3 * e + k));
        }
    }
    keys.sort_unstable();
    let mut corners = vec![[0usize; 3]; tris.len()];
    let mut node_of = Vec::new();
    let mut region_of = Vec::new();
    for (i, &(n, r, c)) in keys.iter().enumerate() {
        if i == 0 || (keys[i - 1].0, keys[i - 1].1) != (n, r) {
            node_of.push(n);
            region_of.push(r);
        }
        corners[c / 3][c % 3] = node_of.len() - 1;
    }
    let mut acc = vec![(Vec2::zeros(), 0.0); node_of.len()];
    for (e, c) in corners.iter().enumerate() {
        let (bv, w) = element_vertex_b(sol, e);
        for k in 0..3 {
            let a = &mut acc[c[k]];
            a.0 += bv[k] * w;
            a.1 += w;
        }
    }
    let values = acc
        .iter()
        .map(|&(b, w)| if w > 0.0 { b / w } else { Vec2::zeros() })
        .collect();
    RegionNodalField {
        values,
        node_of,
        region_of,
        corners,
    }
}

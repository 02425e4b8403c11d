//! Revolution of a meridian (r, z) half-plane mesh about the z axis into a tetrahedral
//! [`Mesh3d`].
//!
//! Sector k spans φ ∈ [2πk/n, 2π(k+1)/n]; plane k holds the nodes (r cos φ_k, r sin φ_k, z)
//! (exact 0 / ±1 for the cosines and sines of quarter turns). Meridian nodes with r == 0
//! exactly lie on the axis and are one 3-D node shared by all sectors; every other
//! meridian node gives n nodes. A meridian triangle × sector is a prism, a pyramid (one
//! node on the axis) or a tetrahedron (two), split into 3, 2 or 1 tetrahedra by the
//! minimum-global-index diagonal rule on every quadrilateral face (Dompierre, Labbé, Vallet
//! & Camarero 1999, "How to subdivide pyramids, prisms and hexahedra into tetrahedra"):
//! a quad face is cut by the diagonal through its lowest-numbered node. Both elements
//! sharing a quad face (including across the seam φ = 2π ≡ 0) see the same four node
//! numbers and cut it the same way, so the mesh is conforming. A prism is the cone from
//! its lowest-numbered node v over the faces not containing v (the opposite triangle and
//! the opposite quad); both quads through v are cut through v, as the rule demands, and
//! the three diagonals never form a cycle.
//!
//! The revolved elements are exact polyhedra: with Δ = 2π/n, sector k of a meridian
//! triangle T is the image of the convex set {(r, u, z) : (r, z) ∈ T, |u| ≤ r} under the
//! linear map (r, u, z) ↦ r cos(Δ/2) ê_r + u sin(Δ/2) ê_φ + z ê_z (unit vectors at the
//! sector's mid-angle), so it is convex, its quad faces are planar, and its volume is
//! sin Δ ∫_T r dA. The whole mesh thus has volume n sin(2π/n) ∫ r dA, which tends to the
//! solid of revolution's 2π ∫ r dA as n grows (the chord error of the regular n-gon).

use super::error::MeshError;
use super::mesh3d::six_volume;
use super::{BoundaryFace, Mesh2d, Mesh3d};
use crate::math::Vec3;

/// Revolve the meridian mesh `meridian` (coordinates (r, z), r ≥ 0, in m; see
/// [`Mesh2d`]) about the z axis into `n_phi` sectors.
///
/// - nodes: x = r cos φ, y = r sin φ, z = z; the axis nodes (r == 0) first, then plane 0,
///   plane 1, … (each plane in meridian node order);
/// - tetrahedra: sector by sector, in meridian triangle order, positively oriented;
///   `tet_region` and `region_names` carry over from the triangles;
/// - boundary faces: each tagged meridian edge p→q becomes the triangles of its revolved
///   quads (cut like the adjacent tetrahedra), with the same tag and
///   `boundary_names`; an edge with one node on the axis gives one triangle per sector, an
///   edge on the axis none. Node order: the right-hand normal points to the left of p→q in
///   the (r, z) plane (towards the triangle for which p→q is a counter-clockwise edge).
///
/// Errors: `n_phi < 3` ([`MeshError::BadOption`]); a node with r < 0 or a non-finite
/// coordinate, a triangle with all nodes on the axis, a region or tag index out of range
/// ([`MeshError::BadMeridian`]).
pub fn revolve_meridian(meridian: &Mesh2d, n_phi: usize) -> Result<Mesh3d, MeshError> {
    check(meridian, n_phi)?;
    let layout = Layout::new(meridian, n_phi);
    let nodes = layout.nodes(meridian);
    let mut tets = Vec::with_capacity(3 * n_phi * meridian.triangles.len());
    let mut tet_region = Vec::with_capacity(tets.capacity());
    for k in 0..n_phi {
        for (t, tri) in meridian.triangles.iter().enumerate() {
            let before = tets.len();
            split_wedge(&layout, *tri, k, &mut tets);
            for tet in &mut tets[before..] {
                orient(&nodes, tet);
            }
            tet_region.resize(tets.len(), meridian.triangle_region[t]);
        }
    }
    let mut boundary_faces = Vec::with_capacity(2 * n_phi * meridian.boundary_edges.len());
    for k in 0..n_phi {
        for e in &meridian.boundary_edges {
            let [p, q] = e.nodes;
            let quad = [
                layout.id(p, k),
                layout.id(q, k),
                layout.id(q, k + 1),
                layout.id(p, k + 1),
            ];
            let mut push = |nodes| boundary_faces.push(BoundaryFace { nodes, tag: e.tag });
            match (layout.on_axis(p), layout.on_axis(q)) {
                (true, true) => {}
                (true, false) => push([quad[0], quad[1], quad[2]]),
                (false, true) => push([quad[0], quad[1], quad[3]]),
                (false, false) => quad_triangles(quad).into_iter().for_each(push),
            }
        }
    }
    Ok(Mesh3d {
        nodes,
        tets,
        tet_region,
        region_names: meridian.region_names.clone(),
        boundary_faces,
        boundary_names: meridian.boundary_names.clone(),
    })
}

fn check(m: &Mesh2d, n_phi: usize) -> Result<(), MeshError> {
    if n_phi < 3 {
        return Err(MeshError::BadOption {
            name: "n_phi",
            value: n_phi as f64,
            reason: "must be at least 3 sectors",
        });
    }
    let bad = |what: String| Err(MeshError::BadMeridian { what });
    for (i, p) in m.nodes.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite()) || p.x < 0.0 {
            return bad(format!(
                "node {i} at (r, z) = ({}, {}) must have finite coordinates and r >= 0",
                p.x, p.y
            ));
        }
    }
    if m.triangle_region.len() != m.triangles.len() {
        return bad(format!(
            "{} triangles but {} triangle regions",
            m.triangles.len(),
            m.triangle_region.len()
        ));
    }
    let nn = m.nodes.len();
    for (t, tri) in m.triangles.iter().enumerate() {
        if tri.iter().any(|&i| i >= nn) {
            return bad(format!("triangle {t} refers to a missing node"));
        }
        if tri.iter().all(|&i| m.nodes[i].x == 0.0) {
            return bad(format!(
                "triangle {t} has all three nodes on the axis r = 0"
            ));
        }
        if m.triangle_region[t] as usize >= m.region_names.len() {
            return bad(format!(
                "triangle {t} has region {} but there are {} region names",
                m.triangle_region[t],
                m.region_names.len()
            ));
        }
    }
    for (k, e) in m.boundary_edges.iter().enumerate() {
        if e.nodes.iter().any(|&i| i >= nn) || e.tag as usize >= m.boundary_names.len() {
            return bad(format!(
                "boundary edge {k} refers to a missing node or an unnamed tag {}",
                e.tag
            ));
        }
    }
    Ok(())
}

/// Global numbering of the revolved nodes: axis nodes first, then the off-axis nodes
/// plane by plane.
struct Layout {
    n_phi: usize,
    n_axis: usize,
    n_off: usize,
    /// Per meridian node: its axis index, or its index among the off-axis nodes.
    local: Vec<usize>,
    axis: Vec<bool>,
}

impl Layout {
    fn new(m: &Mesh2d, n_phi: usize) -> Layout {
        let axis: Vec<bool> = m.nodes.iter().map(|p| p.x == 0.0).collect();
        let (mut n_axis, mut n_off) = (0, 0);
        let local = axis
            .iter()
            .map(|&a| {
                let c = if a { &mut n_axis } else { &mut n_off };
                *c += 1;
                *c - 1
            })
            .collect();
        Layout {
            n_phi,
            n_axis,
            n_off,
            local,
            axis,
        }
    }

    fn on_axis(&self, i: usize) -> bool {
        self.axis[i]
    }

    /// Global id of meridian node `i` in plane `k` (k = n_phi wraps to plane 0).
    fn id(&self, i: usize, k: usize) -> usize {
        if self.axis[i] {
            self.local[i]
        } else {
            self.n_axis + (k % self.n_phi) * self.n_off + self.local[i]
        }
    }

    fn nodes(&self, m: &Mesh2d) -> Vec<Vec3> {
        let mut out = vec![Vec3::zeros(); self.n_axis + self.n_phi * self.n_off];
        for k in 0..self.n_phi {
            let (c, s) = cos_sin(k, self.n_phi);
            for (i, p) in m.nodes.iter().enumerate() {
                out[self.id(i, k)] = Vec3::new(p.x * c, p.x * s, p.y);
            }
        }
        out
    }
}

/// cos and sin of 2πk/n, exact at quarter turns (so the planes x = 0 and y = 0 are exact
/// when n is a multiple of 4).
fn cos_sin(k: usize, n: usize) -> (f64, f64) {
    if (4 * k).is_multiple_of(n) {
        return [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][4 * k / n];
    }
    let phi = std::f64::consts::TAU * k as f64 / n as f64;
    (phi.cos(), phi.sin())
}

/// The two triangles of quad `q` (cyclic order) cut by the diagonal through its
/// lowest-numbered node; both keep the quad's orientation.
fn quad_triangles(q: [usize; 4]) -> [[usize; 3]; 2] {
    let m = (0..4).min_by_key(|&i| q[i]).unwrap_or(0);
    if m % 2 == 0 {
        [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    } else {
        [[q[1], q[2], q[3]], [q[1], q[3], q[0]]]
    }
}

/// Tetrahedra of sector `k` of meridian triangle `tri` (unoriented), appended to `out`.
fn split_wedge(l: &Layout, tri: [usize; 3], k: usize, out: &mut Vec<[usize; 4]>) {
    let on = tri.map(|i| l.on_axis(i));
    match on.iter().filter(|&&a| a).count() {
        0 => {
            let [a, b, c] = tri;
            // Prism: bottom (0 1 2) in plane k, top (3 4 5) in plane k + 1.
            let v = [
                l.id(a, k),
                l.id(b, k),
                l.id(c, k),
                l.id(a, k + 1),
                l.id(b, k + 1),
                l.id(c, k + 1),
            ];
            const QUADS: [[usize; 4]; 3] = [[0, 1, 4, 3], [1, 2, 5, 4], [2, 0, 3, 5]];
            let apex = (0..6).min_by_key(|&i| v[i]).unwrap_or(0);
            let far_tri = if apex < 3 { [3, 4, 5] } else { [0, 1, 2] };
            out.push([v[apex], v[far_tri[0]], v[far_tri[1]], v[far_tri[2]]]);
            let far_quad = QUADS
                .iter()
                .find(|q| !q.contains(&apex))
                .copied()
                .unwrap_or(QUADS[0]);
            for t in quad_triangles(far_quad.map(|i| v[i])) {
                out.push([v[apex], t[0], t[1], t[2]]);
            }
        }
        1 => {
            // Pyramid: apex on the axis, base = the revolved opposite edge.
            let i = (0..3).find(|&i| on[i]).unwrap_or(0);
            let (a, b, c) = (tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]);
            let base = [l.id(b, k), l.id(c, k), l.id(c, k + 1), l.id(b, k + 1)];
            for t in quad_triangles(base) {
                out.push([l.id(a, k), t[0], t[1], t[2]]);
            }
        }
        _ => {
            let i = (0..3).find(|&i| !on[i]).unwrap_or(0);
            let (c, a, b) = (tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]);
            out.push([l.id(a, k), l.id(b, k), l.id(c, k), l.id(c, k + 1)]);
        }
    }
}

/// Make `t` positively oriented (swap its last two nodes if its signed volume is negative).
fn orient(nodes: &[Vec3], t: &mut [usize; 4]) {
    if six_volume(t.map(|i| nodes[i])) < 0.0 {
        t.swap(2, 3);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_cut_goes_through_the_lowest_node() {
        assert_eq!(quad_triangles([5, 1, 7, 9]), [[1, 7, 9], [1, 9, 5]]);
        assert_eq!(quad_triangles([2, 8, 3, 4]), [[2, 8, 3], [2, 3, 4]]);
        // The same quad seen from its other side (reversed order) is cut the same way.
        let d = |t: [[usize; 3]; 2]| {
            let mut e: Vec<usize> = t[0].iter().filter(|i| t[1].contains(i)).copied().collect();
            e.sort();
            e
        };
        assert_eq!(
            d(quad_triangles([5, 1, 7, 9])),
            d(quad_triangles([9, 7, 1, 5]))
        );
    }

    #[test]
    fn quarter_turns_are_exact() {
        assert_eq!(cos_sin(4, 16), (0.0, 1.0));
        assert_eq!(cos_sin(8, 16), (-1.0, 0.0));
        assert_eq!(cos_sin(0, 7), (1.0, 0.0));
        let (c, s) = cos_sin(1, 8);
        assert!((c - s).abs() < 1e-15 && (c - 0.5f64.sqrt()).abs() < 1e-15);
    }
}

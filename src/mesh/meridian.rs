//! Boundary tags of a meridian (r, z) mesh named by the regions they separate, before
//! revolution ([`super::revolve_meridian`]).
//!
//! Tag naming (used by [`super::coaxial`] and [`super::sphere`]):
//! - tag 0 is the outer boundary (its name is given; e.g. `"outer"`): edges with a triangle
//!   on one side only, not on the axis. Oriented with the outside on their left, so the
//!   revolved faces' normals point out of the domain;
//! - an edge between regions A and B (A listed before B in `region_names`) is tagged
//!   `"A|B"` (e.g. `"magnet|air"`, `"cover|cap"`), oriented with B on its left, so the
//!   revolved faces' normals point from A into B. Tags "A|B" follow tag 0 in increasing
//!   (A, B) order; only pairs that occur get a tag;
//! - edges on the axis (both nodes at r = 0) and edges inside one region (internal
//!   construction curves) are dropped.

use super::{BoundaryEdge, Mesh2d};
use std::collections::{BTreeMap, HashMap};

type OrientedEdge = ([usize; 2], Option<(u32, u32)>);

/// Re-tag and orient the boundary edges of the meridian mesh `m` by the regions they
/// separate (see the module documentation); `outer` names the outer boundary (tag 0).
/// Only edges already in `m.boundary_edges` are considered (the mesher tags every edge on
/// a geometry curve), so every region interface must lie on a curve.
pub fn tag_interfaces(m: &mut Mesh2d, outer: &str) {
    let mut left: HashMap<(usize, usize), u32> = HashMap::with_capacity(3 * m.triangles.len());
    for (t, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            left.insert((tri[k], tri[(k + 1) % 3]), m.triangle_region[t]);
        }
    }
    // (A, B) region pair → tag; 0 is the outer boundary.
    let mut pairs: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    // Oriented edge and its region pair (None: the outer boundary).
    let mut kept: Vec<OrientedEdge> = Vec::new();
    for e in &m.boundary_edges {
        let [p, q] = e.nodes;
        if m.nodes[p].x == 0.0 && m.nodes[q].x == 0.0 {
            continue;
        }
        match (left.get(&(p, q)).copied(), left.get(&(q, p)).copied()) {
            (Some(a), Some(b)) if a != b => {
                let pair = (a.min(b), a.max(b));
                pairs.insert(pair, 0);
                // B (the larger index) on the left.
                let nodes = if a == pair.1 { [p, q] } else { [q, p] };
                kept.push((nodes, Some(pair)));
            }
            (Some(_), None) => kept.push(([q, p], None)),
            (None, Some(_)) => kept.push(([p, q], None)),
            _ => {}
        }
    }
    let mut names = vec![outer.to_string()];
    for (k, (pair, tag)) in pairs.iter_mut().enumerate() {
        *tag = k as u32 + 1;
        names.push(format!(
            "{}|{}",
            m.region_names[pair.0 as usize], m.region_names[pair.1 as usize]
        ));
    }
    m.boundary_edges = kept
        .into_iter()
        .map(|(nodes, pair)| BoundaryEdge {
            nodes,
            tag: pair.map_or(0, |p| pairs[&p]),
        })
        .collect();
    m.boundary_names = names;
}

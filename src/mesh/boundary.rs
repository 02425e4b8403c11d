//! Boundary node queries: nodes of a tagged boundary ordered by polar angle, and the
//! pairing of two such boundaries node by node (e.g. the outer circle of a device disk and
//! the boundary of its Kelvin-transformed exterior disk, both frozen with the same number
//! of edges, see [`Geometry::add_circle_frozen`](super::Geometry::add_circle_frozen)).

use super::Mesh2d;
use crate::math::Vec2;
use std::f64::consts::TAU;

/// The distinct nodes of the boundary edges tagged `tag`, with their polar angle about
/// `center` in [0, 2π), sorted by angle (ties by node index). Empty if no edge carries
/// the tag. Nodes exactly at `center` get angle 0.
pub fn boundary_nodes_by_angle(mesh: &Mesh2d, tag: u32, center: Vec2) -> Vec<(usize, f64)> {
    let mut nodes: Vec<usize> = mesh
        .boundary_edges
        .iter()
        .filter(|e| e.tag == tag)
        .flat_map(|e| e.nodes)
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    let mut out: Vec<(usize, f64)> = nodes
        .into_iter()
        .map(|i| {
            let p = mesh.nodes[i];
            let d = p - center;
            let mut a = d.y.atan2(d.x);
            if a < 0.0 {
                a += TAU;
            }
            if a >= TAU {
                a = 0.0; // −tiny + 2π rounded up to 2π
            }
            (i, a)
        })
        .collect();
    out.sort_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
    out
}

/// Two boundaries could not be paired by angle ([`pair_by_angle`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AngleMismatch {
    /// Different numbers of nodes.
    #[error("cannot pair boundaries by angle: {first} nodes against {second}")]
    Count {
        /// Nodes on the first boundary.
        first: usize,
        /// Nodes on the second boundary.
        second: usize,
    },
    /// A pair of nodes whose angles differ by more than the tolerance.
    #[error(
        "cannot pair boundaries by angle: node {first} at {first_angle} rad against node \
         {second} at {second_angle} rad"
    )]
    Angle {
        /// Node of the first boundary.
        first: usize,
        /// Its angle (rad).
        first_angle: f64,
        /// Node of the second boundary.
        second: usize,
        /// Its angle (rad).
        second_angle: f64,
    },
}

/// Pair the nodes of two boundaries given by [`boundary_nodes_by_angle`]: the k-th node
/// of `first` with the node of `second` at the same angle (within `tol` rad, measured
/// around the circle, so a node at 2π − ε pairs with one at +ε). Returns
/// `[first node, second node]` in the order of `first`.
pub fn pair_by_angle(
    first: &[(usize, f64)],
    second: &[(usize, f64)],
    tol: f64,
) -> Result<Vec<[usize; 2]>, AngleMismatch> {
    let n = first.len();
    if n != second.len() {
        return Err(AngleMismatch::Count {
            first: n,
            second: second.len(),
        });
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    let gap = |a: f64, b: f64| {
        let d = (a - b).rem_euclid(TAU);
        d.min(TAU - d)
    };
    // Rotation of `second` against `first` (0, or ±1 when a node sits at the 0/2π cut).
    let shift = [0, 1, n - 1]
        .into_iter()
        .min_by(|&r, &s| {
            gap(first[0].1, second[r % n].1).total_cmp(&gap(first[0].1, second[s % n].1))
        })
        .unwrap_or(0);
    let mut out = Vec::with_capacity(n);
    for (i, &(a, ta)) in first.iter().enumerate() {
        let (b, tb) = second[(i + shift) % n];
        if gap(ta, tb) > tol || gap(ta, tb).is_nan() {
            return Err(AngleMismatch::Angle {
                first: a,
                first_angle: ta,
                second: b,
                second_angle: tb,
            });
        }
        out.push([a, b]);
    }
    Ok(out)
}

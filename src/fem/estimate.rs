//! Memory estimates of the FEM solves, checked against a [`crate::math::budget`] limit
//! before meshing or assembling.
//!
//! Model (per unknown n, bytes): the sparse matrix in CSC with `usize` row indices
//! (16 B per non-zero; ≈ 7 non-zeros per row for P1 triangles, 15 for P2, 15 for P1
//! tetrahedra, 30 for P2), its Cholesky factor (16 B per non-zero; nested dissection gives
//! ≈ 5 n log₂ n non-zeros in 2-D and ≈ 5 n^{4/3} in 3-D), the Newton vectors and the
//! per-element quadrature data (≈ 200 B per unknown together), and the mesh with the
//! mesher's working arrays (≈ 200 B per node). These are order-of-magnitude figures, good
//! for refusing what cannot fit, not for sizing a machine; they err high for the factor.

use super::space::Order;

/// Bytes per non-zero of a sparse matrix or factor (value + index).
const BYTES_PER_NONZERO: f64 = 16.0;
/// Newton vectors and per-element quadrature data per unknown (B).
const BYTES_PER_UNKNOWN_DATA: f64 = 200.0;
/// Mesh and mesher working arrays per node (B).
const BYTES_PER_NODE_MESH: f64 = 200.0;

/// Unknowns per mesh node and matrix non-zeros per row of a 2-D mesh of `order`
/// (a triangulation has ≈ 3 edges per node; P2 adds one unknown per edge).
fn per_node_2d(order: Order) -> (f64, f64) {
    match order {
        Order::P1 => (1.0, 7.0),
        Order::P2 => (4.0, 15.0),
    }
}

/// Estimated bytes of a 2-D solve on a mesh of `nodes` nodes (see the module docs);
/// saturates at `u64::MAX`.
pub fn fem2d_bytes(nodes: f64, order: Order) -> u64 {
    let (unknowns_per_node, row) = per_node_2d(order);
    let n = nodes * unknowns_per_node;
    let factor = 5.0 * n * n.max(2.0).log2();
    let bytes = BYTES_PER_NONZERO * (n * row + factor)
        + BYTES_PER_UNKNOWN_DATA * n
        + BYTES_PER_NODE_MESH * nodes;
    crate::math::budget::saturating_bytes(bytes, 1)
}

/// The largest node count whose [`fem2d_bytes`] fits in `budget_bytes` (at least 1), for
/// [`crate::mesh::MeshOptions::max_nodes`].
pub fn max_fem2d_nodes(budget_bytes: u64, order: Order) -> usize {
    // Bisection on a monotone estimate: at most 64 halvings.
    let (mut lo, mut hi) = (1u64, u64::MAX / 2);
    while lo < hi {
        let mid = lo + (hi - lo).div_ceil(2);
        if fem2d_bytes(mid as f64, order) <= budget_bytes {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    usize::try_from(lo).unwrap_or(usize::MAX)
}

/// Estimated bytes of a 3-D scalar-potential solve on a mesh of `tets` tetrahedra (≈ 5.5
/// tetrahedra per node; P2 adds one unknown per edge, ≈ 7 edges per node); saturates at
/// `u64::MAX`.
pub fn fem3d_bytes(tets: f64, order: Order) -> u64 {
    let nodes = tets / 5.5;
    let (unknowns_per_node, row) = match order {
        Order::P1 => (1.0, 15.0),
        Order::P2 => (8.0, 30.0),
    };
    let n = nodes * unknowns_per_node;
    let factor = 5.0 * n.powf(4.0 / 3.0);
    let bytes = BYTES_PER_NONZERO * (n * row + factor)
        + BYTES_PER_UNKNOWN_DATA * n
        + BYTES_PER_NODE_MESH * nodes;
    crate::math::budget::saturating_bytes(bytes, 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_grow_with_order_and_size_and_saturate() {
        let small = fem2d_bytes(1e4, Order::P2);
        assert!(fem2d_bytes(1e4, Order::P1) < small);
        assert!(fem2d_bytes(1e6, Order::P2) > 100 * small);
        assert_eq!(fem2d_bytes(f64::INFINITY, Order::P1), u64::MAX);
        assert_eq!(fem2d_bytes(f64::NAN, Order::P1), u64::MAX);
        assert!(fem3d_bytes(1e6, Order::P2) > fem3d_bytes(1e6, Order::P1));
        assert_eq!(fem3d_bytes(1e30, Order::P1), u64::MAX);
        // 17 410 nodes of P2 (the 69 130-unknown planar test model) are tens of MB.
        let b = fem2d_bytes(17_410.0, Order::P2);
        assert!((10 << 20..1 << 30).contains(&b), "{b}");
    }

    #[test]
    fn max_nodes_is_the_inverse_of_the_estimate() {
        let budget = 4u64 << 30;
        let n = max_fem2d_nodes(budget, Order::P2);
        assert!(fem2d_bytes(n as f64, Order::P2) <= budget);
        assert!(fem2d_bytes(n as f64 + 1.0, Order::P2) > budget);
        assert_eq!(max_fem2d_nodes(0, Order::P1), 1);
    }
}

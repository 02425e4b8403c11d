//! Memory estimates of the FEM solves, checked against a [`crate::math::budget`] limit
//! before meshing or assembling.
//!
//! Model (per unknown n, bytes): the sparse matrix in CSC with `usize` row indices
//! (16 B per non-zero; ≈ 7 non-zeros per row for P1 triangles, 15 for P2, 15 for P1
//! tetrahedra, 30 for P2), its Cholesky factor (16 B per non-zero; nested dissection gives
//! ≈ 5 n log₂ n non-zeros in 2-D and ≈ 5 n^{4/3} in 3-D), the Newton vectors and the
//! per-element quadrature data (≈ 200 B per unknown together), and the mesh with the
//! mesher's working arrays (≈ 200 B per node). Above the size where
//! [`LinearSolver::Auto`](super::LinearSolver::Auto) switches to multigrid-preconditioned CG
//! the factor is replaced by the multigrid's full-storage copy of the matrix (12 B per
//! non-zero) and its coarser levels and transfers (together ×1.5), and a dozen Krylov
//! vectors. These are order-of-magnitude figures, good for refusing what cannot fit, not for
//! sizing a machine; they err high for the factor. Past the switch the estimate is kept at
//! least the direct estimate at the switch, so that it stays monotone in the size.

use super::solver::ITERATIVE_ABOVE_2D;
use super::space::Order;
use super::three::assembly::ITERATIVE_ABOVE_3D;

/// Bytes per non-zero of a sparse matrix or factor (value + index).
const BYTES_PER_NONZERO: f64 = 16.0;
/// Newton vectors and per-element quadrature data per unknown (B).
const BYTES_PER_UNKNOWN_DATA: f64 = 200.0;
/// Mesh and mesher working arrays per node (B).
const BYTES_PER_NODE_MESH: f64 = 200.0;
/// Full-storage (CSR, `u32` columns) copy of a non-zero in the multigrid (B).
const BYTES_PER_NONZERO_CSR: f64 = 12.0;
/// Multigrid hierarchy (all levels and transfers) over its finest matrix.
const MULTIGRID_HIERARCHY: f64 = 1.5;
/// Krylov and cycle work vectors per unknown (B).
const BYTES_PER_UNKNOWN_KRYLOV: f64 = 12.0 * 8.0;

/// Solver memory (B) for `n` unknowns with `row` non-zeros per matrix row and a Cholesky
/// factor of `factor(n)` non-zeros, with the solver [`LinearSolver::Auto`] picks above
/// `iterative_above` unknowns (see the module docs).
fn solver_bytes(n: f64, row: f64, factor: impl Fn(f64) -> f64, iterative_above: usize) -> f64 {
    let direct = |n: f64| BYTES_PER_NONZERO * (n * row + factor(n));
    let threshold = iterative_above as f64;
    if n <= threshold {
        direct(n)
    } else {
        let multigrid = BYTES_PER_NONZERO * n * row
            + MULTIGRID_HIERARCHY * BYTES_PER_NONZERO_CSR * n * row
            + BYTES_PER_UNKNOWN_KRYLOV * n;
        multigrid.max(direct(threshold))
    }
}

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
    let factor = |n: f64| 5.0 * n * n.max(2.0).log2();
    let bytes = solver_bytes(n, row, factor, ITERATIVE_ABOVE_2D)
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
    let factor = |n: f64| 5.0 * n.powf(4.0 / 3.0);
    let bytes = solver_bytes(n, row, factor, ITERATIVE_ABOVE_3D)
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
        // 100× the nodes: 4·10⁶ unknowns solved by multigrid (no n log n factor).
        assert!(fem2d_bytes(1e6, Order::P2) > 40 * small);
        assert_eq!(fem2d_bytes(f64::INFINITY, Order::P1), u64::MAX);
        assert_eq!(fem2d_bytes(f64::NAN, Order::P1), u64::MAX);
        assert!(fem3d_bytes(1e6, Order::P2) > fem3d_bytes(1e6, Order::P1));
        assert_eq!(fem3d_bytes(1e30, Order::P1), u64::MAX);
        // 17 410 nodes of P2 (the 69 130-unknown planar test model) are tens of MB.
        let b = fem2d_bytes(17_410.0, Order::P2);
        assert!((10 << 20..1 << 30).contains(&b), "{b}");
    }

    #[test]
    fn multigrid_sizes_grow_linearly_and_the_estimate_stays_monotone() {
        // Past the switch to multigrid, ×4 unknowns is ≈ ×4 memory (a factor grows faster).
        let (a, b) = (fem3d_bytes(2e6, Order::P2), fem3d_bytes(8e6, Order::P2));
        let ratio = b as f64 / a as f64;
        assert!((3.5..4.5).contains(&ratio), "{ratio}");
        // P2, 2·10⁶ unknowns (≈ 1.4·10⁶ tetrahedra): a few GB, not the factor's tens.
        let two_million = fem3d_bytes(2e6 / 8.0 * 5.5, Order::P2);
        assert!((1 << 30..6 << 30).contains(&two_million), "{two_million}");
        let mut last = 0;
        for k in 1..200 {
            let b = fem3d_bytes(k as f64 * 2e3, Order::P2);
            assert!(b >= last, "not monotone at {k}");
            last = b;
            let b2 = fem2d_bytes(k as f64 * 1e4, Order::P1);
            assert!(b2 >= fem2d_bytes((k - 1) as f64 * 1e4, Order::P1));
        }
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

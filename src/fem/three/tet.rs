//! Straight-sided tetrahedron geometry and the P1/P2 Lagrange basis on it.
//!
//! Local DOF order of a P2 tetrahedron with vertices (0, 1, 2, 3): the vertices, then the
//! midpoints of the edges in [`TET_EDGES`] order: (0,1), (1,2), (0,2), (0,3), (1,3), (2,3).

use crate::math::Vec3;

/// Local vertex pairs of the six edges of a tetrahedron (P2 DOF order).
pub const TET_EDGES: [[usize; 2]; 6] = [[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]];

/// Tetrahedron geometry: vertices, volume and the (constant) gradients of the barycentric
/// coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TetGeometry {
    /// Vertex coordinates (m).
    pub vertices: [Vec3; 4],
    /// Volume (m³, > 0 for positively oriented tetrahedra).
    pub volume: f64,
    /// `∇λ_k` (1/m).
    pub grad_lambda: [Vec3; 4],
}

impl TetGeometry {
    /// Geometry of the tetrahedron `v`; `None` if it is degenerate or negatively oriented.
    pub fn new(v: [Vec3; 4]) -> Option<TetGeometry> {
        let e1 = v[1] - v[0];
        let e2 = v[2] - v[0];
        let e3 = v[3] - v[0];
        let det = e1.dot(&e2.cross(&e3));
        let scale: f64 = [e1, e2, e3].iter().map(|e| e.abs().sum()).sum();
        if !(det.is_finite() && det > 1e-14 * scale * scale * scale) {
            return None;
        }
        let inv = 1.0 / det;
        // Rows of the inverse Jacobian: ∇λ1..3 = (e2×e3, e3×e1, e1×e2)/det.
        let g1 = e2.cross(&e3) * inv;
        let g2 = e3.cross(&e1) * inv;
        let g3 = e1.cross(&e2) * inv;
        let g0 = -g1 - g2 - g3;
        Some(TetGeometry {
            vertices: v,
            volume: det / 6.0,
            grad_lambda: [g0, g1, g2, g3],
        })
    }

    /// Point at barycentric coordinates `l`.
    #[inline]
    pub fn point(&self, l: &[f64; 4]) -> Vec3 {
        let mut p = Vec3::zeros();
        for (v, &lk) in self.vertices.iter().zip(l) {
            p += v * lk;
        }
        p
    }

    /// Barycentric coordinates of `p` (all in [0, 1] when `p` is inside).
    pub fn barycentric(&self, p: Vec3) -> [f64; 4] {
        let d = p - self.vertices[0];
        let l1 = self.grad_lambda[1].dot(&d);
        let l2 = self.grad_lambda[2].dot(&d);
        let l3 = self.grad_lambda[3].dot(&d);
        [1.0 - l1 - l2 - l3, l1, l2, l3]
    }

    /// Centroid.
    pub fn centroid(&self) -> Vec3 {
        self.point(&[0.25; 4])
    }
}

/// Values `phi` and gradients `grad` of the `n_local` (4 or 10) Lagrange basis functions at
/// barycentric point `l`, given the barycentric gradients `gl`.
#[inline]
pub fn eval_tet_basis(
    n_local: usize,
    l: &[f64; 4],
    gl: &[Vec3; 4],
    phi: &mut [f64; 10],
    grad: &mut [Vec3; 10],
) {
    if n_local == 4 {
        phi[..4].copy_from_slice(l);
        grad[..4].copy_from_slice(gl);
        return;
    }
    for k in 0..4 {
        phi[k] = l[k] * (2.0 * l[k] - 1.0);
        grad[k] = gl[k] * (4.0 * l[k] - 1.0);
    }
    for (m, &[a, b]) in TET_EDGES.iter().enumerate() {
        phi[4 + m] = 4.0 * l[a] * l[b];
        grad[4 + m] = (gl[b] * l[a] + gl[a] * l[b]) * 4.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tet() -> TetGeometry {
        TetGeometry::new([
            Vec3::new(0.1, 0.0, 0.2),
            Vec3::new(1.0, 0.1, 0.0),
            Vec3::new(0.2, 0.9, 0.1),
            Vec3::new(0.0, 0.3, 1.1),
        ])
        .unwrap()
    }

    #[test]
    fn barycentric_gradients_reproduce_linear_functions() {
        let g = tet();
        let p = Vec3::new(0.3, 0.25, 0.35);
        let l = g.barycentric(p);
        let q = g.point(&l);
        for c in 0..3 {
            assert!((p[c] - q[c]).abs() < 1e-14);
        }
        // Σ ∇λ = 0 and Σ x_k ∇λ_k = I.
        for c in 0..3 {
            for d in 0..3 {
                let s: f64 = (0..4).map(|k| g.vertices[k][c] * g.grad_lambda[k][d]).sum();
                assert!((s - if c == d { 1.0 } else { 0.0 }).abs() < 1e-13);
            }
        }
        assert!(g.volume > 0.0);
        let mut v = g.vertices;
        v.swap(0, 1);
        assert!(TetGeometry::new(v).is_none());
    }

    #[test]
    fn p2_basis_is_nodal_and_gradients_match_finite_differences() {
        let g = tet();
        let mut nodes = vec![];
        for k in 0..4 {
            let mut l = [0.0; 4];
            l[k] = 1.0;
            nodes.push(l);
        }
        for [a, b] in TET_EDGES {
            let mut l = [0.0; 4];
            l[a] = 0.5;
            l[b] = 0.5;
            nodes.push(l);
        }
        let (mut phi, mut grad) = ([0.0; 10], [Vec3::zeros(); 10]);
        for (i, l) in nodes.iter().enumerate() {
            eval_tet_basis(10, l, &g.grad_lambda, &mut phi, &mut grad);
            for (j, p) in phi.iter().enumerate() {
                assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        let p = Vec3::new(0.3, 0.25, 0.35);
        eval_tet_basis(10, &g.barycentric(p), &g.grad_lambda, &mut phi, &mut grad);
        let h = 1e-6;
        for c in 0..3 {
            let (mut pp, mut pm) = (p, p);
            pp[c] += h;
            pm[c] -= h;
            let (mut fp, mut fm) = ([0.0; 10], [0.0; 10]);
            let mut gtmp = [Vec3::zeros(); 10];
            eval_tet_basis(10, &g.barycentric(pp), &g.grad_lambda, &mut fp, &mut gtmp);
            eval_tet_basis(10, &g.barycentric(pm), &g.grad_lambda, &mut fm, &mut gtmp);
            for j in 0..10 {
                assert!(((fp[j] - fm[j]) / (2.0 * h) - grad[j][c]).abs() < 1e-7);
            }
        }
    }
}

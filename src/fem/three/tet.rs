//! Straight-sided tetrahedron geometry and the P1/P2 Lagrange basis on it.
//!
//! Local DOF order of a P2 tetrahedron with vertices (0, 1, 2, 3): the vertices, then the
//! midpoints of the edges in [`TET_EDGES`] order: (0,1), (1,2), (0,2), (0,3), (1,3), (2,3).

/// Local vertex pairs of the six edges of a tetrahedron (P2 DOF order).
pub const TET_EDGES: [[usize; 2]; 6] = [[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]];

/// Tetrahedron geometry: vertices, volume and the (constant) gradients of the barycentric
/// coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TetGeometry {
    /// Vertex coordinates (m).
    pub vertices: [[f64; 3]; 4],
    /// Volume (m³, > 0 for positively oriented tetrahedra).
    pub volume: f64,
    /// `∇λ_k` (1/m).
    pub grad_lambda: [[f64; 3]; 4],
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl TetGeometry {
    /// Geometry of the tetrahedron `v`; `None` if it is degenerate or negatively oriented.
    pub fn new(v: [[f64; 3]; 4]) -> Option<TetGeometry> {
        let e1 = sub(v[1], v[0]);
        let e2 = sub(v[2], v[0]);
        let e3 = sub(v[3], v[0]);
        let det = dot(e1, cross(e2, e3));
        let scale: f64 = [e1, e2, e3]
            .iter()
            .map(|e| e[0].abs() + e[1].abs() + e[2].abs())
            .sum();
        if !(det.is_finite() && det > 1e-14 * scale * scale * scale) {
            return None;
        }
        let inv = 1.0 / det;
        // Rows of the inverse Jacobian: ∇λ1..3 = (e2×e3, e3×e1, e1×e2)/det.
        let g1 = cross(e2, e3).map(|c| c * inv);
        let g2 = cross(e3, e1).map(|c| c * inv);
        let g3 = cross(e1, e2).map(|c| c * inv);
        let g0 = [
            -g1[0] - g2[0] - g3[0],
            -g1[1] - g2[1] - g3[1],
            -g1[2] - g2[2] - g3[2],
        ];
        Some(TetGeometry {
            vertices: v,
            volume: det / 6.0,
            grad_lambda: [g0, g1, g2, g3],
        })
    }

    /// Point at barycentric coordinates `l`.
    #[inline]
    pub fn point(&self, l: &[f64; 4]) -> [f64; 3] {
        let v = &self.vertices;
        let mut p = [0.0; 3];
        for k in 0..4 {
            for (c, pc) in p.iter_mut().enumerate() {
                *pc += l[k] * v[k][c];
            }
        }
        p
    }

    /// Barycentric coordinates of `p` (all in [0, 1] when `p` is inside).
    pub fn barycentric(&self, p: [f64; 3]) -> [f64; 4] {
        let d = sub(p, self.vertices[0]);
        let l1 = dot(self.grad_lambda[1], d);
        let l2 = dot(self.grad_lambda[2], d);
        let l3 = dot(self.grad_lambda[3], d);
        [1.0 - l1 - l2 - l3, l1, l2, l3]
    }

    /// Centroid.
    pub fn centroid(&self) -> [f64; 3] {
        self.point(&[0.25; 4])
    }
}

/// Values `phi` and gradients `grad` of the `n_local` (4 or 10) Lagrange basis functions at
/// barycentric point `l`, given the barycentric gradients `gl`.
#[inline]
pub fn eval_tet_basis(
    n_local: usize,
    l: &[f64; 4],
    gl: &[[f64; 3]; 4],
    phi: &mut [f64; 10],
    grad: &mut [[f64; 3]; 10],
) {
    if n_local == 4 {
        phi[..4].copy_from_slice(l);
        grad[..4].copy_from_slice(gl);
        return;
    }
    for k in 0..4 {
        phi[k] = l[k] * (2.0 * l[k] - 1.0);
        let s = 4.0 * l[k] - 1.0;
        grad[k] = [s * gl[k][0], s * gl[k][1], s * gl[k][2]];
    }
    for (m, &[a, b]) in TET_EDGES.iter().enumerate() {
        phi[4 + m] = 4.0 * l[a] * l[b];
        for c in 0..3 {
            grad[4 + m][c] = 4.0 * (l[a] * gl[b][c] + l[b] * gl[a][c]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tet() -> TetGeometry {
        TetGeometry::new([
            [0.1, 0.0, 0.2],
            [1.0, 0.1, 0.0],
            [0.2, 0.9, 0.1],
            [0.0, 0.3, 1.1],
        ])
        .unwrap()
    }

    #[test]
    fn barycentric_gradients_reproduce_linear_functions() {
        let g = tet();
        let p = [0.3, 0.25, 0.35];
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
        let (mut phi, mut grad) = ([0.0; 10], [[0.0; 3]; 10]);
        for (i, l) in nodes.iter().enumerate() {
            eval_tet_basis(10, l, &g.grad_lambda, &mut phi, &mut grad);
            for (j, p) in phi.iter().enumerate() {
                assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        let p = [0.3, 0.25, 0.35];
        eval_tet_basis(10, &g.barycentric(p), &g.grad_lambda, &mut phi, &mut grad);
        let h = 1e-6;
        for c in 0..3 {
            let (mut pp, mut pm) = (p, p);
            pp[c] += h;
            pm[c] -= h;
            let (mut fp, mut fm) = ([0.0; 10], [0.0; 10]);
            let mut gtmp = [[0.0; 3]; 10];
            eval_tet_basis(10, &g.barycentric(pp), &g.grad_lambda, &mut fp, &mut gtmp);
            eval_tet_basis(10, &g.barycentric(pm), &g.grad_lambda, &mut fm, &mut gtmp);
            for j in 0..10 {
                assert!(((fp[j] - fm[j]) / (2.0 * h) - grad[j][c]).abs() < 1e-7);
            }
        }
    }
}

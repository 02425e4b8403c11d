//! Field Jacobian from values on a regular grid (for imported tables), by finite
//! differences.
//!
//! Along an axis with `n ≥ 3` nodes: second-order central differences inside,
//! second-order one-sided three-point differences at the two ends, so the error is
//! `O(h²)` everywhere (exact for fields quadratic along that axis). With `n = 2` the single
//! two-point difference is first order. With `n = 1` (a planar table) the derivatives
//! along the normal follow from Maxwell's equations in a source-free region: for the
//! normal `k`, `∂B_k/∂x_k = −Σ_{j≠k} ∂B_j/∂x_j` (∇·B = 0) and `∂B_i/∂x_k = ∂B_k/∂x_i`
//! (∇×B = 0). At most one axis may be singleton.

use crate::math::{Mat3, Vec3};

/// Why a grid Jacobian cannot be formed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GradientError {
    /// Two or three axes have a single node: the normal derivatives are undetermined.
    #[error("the grid has a single node along {0} axes; gradients need at least a plane of points")]
    TooFlat(usize),
}

/// Jacobian `G[(i, j)] = ∂B_i/∂x_j` at every node of a C-ordered grid of shape
/// `[nx, ny, nz]` (x slowest) with spacings `h` (m).
pub fn grid_jacobian(
    shape: [usize; 3],
    h: [f64; 3],
    b: &[Vec3],
) -> Result<Vec<Mat3>, GradientError> {
    assert_eq!(
        b.len(),
        shape.iter().product::<usize>(),
        "values do not match the grid shape"
    );
    let flat = shape.iter().filter(|&&n| n == 1).count();
    if flat > 1 {
        return Err(GradientError::TooFlat(flat));
    }
    let stride = [shape[1] * shape[2], shape[2], 1];
    let mut g = vec![Mat3::zeros(); b.len()];
    for (idx, gi) in g.iter_mut().enumerate() {
        let pos = [
            idx / stride[0],
            (idx / stride[1]) % shape[1],
            idx % shape[2],
        ];
        for axis in 0..3 {
            let n = shape[axis];
            if n == 1 {
                continue;
            }
            let s = stride[axis];
            let at = |d: isize| b[(idx as isize + d * s as isize) as usize];
            let i = pos[axis];
            let d = if n == 2 {
                if i == 0 {
                    (at(1) - at(0)) / h[axis]
                } else {
                    (at(0) - at(-1)) / h[axis]
                }
            } else if i == 0 {
                (-3.0 * at(0) + 4.0 * at(1) - at(2)) / (2.0 * h[axis])
            } else if i == n - 1 {
                (3.0 * at(0) - 4.0 * at(-1) + at(-2)) / (2.0 * h[axis])
            } else {
                (at(1) - at(-1)) / (2.0 * h[axis])
            };
            gi.set_column(axis, &d);
        }
        if let Some(k) = (0..3).find(|&a| shape[a] == 1) {
            for i in (0..3).filter(|&i| i != k) {
                gi[(i, k)] = gi[(k, i)];
            }
            gi[(k, k)] = -(0..3).filter(|&j| j != k).map(|j| gi[(j, j)]).sum::<f64>();
        }
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(shape: [usize; 3], h: [f64; 3], x0: Vec3, f: impl Fn(Vec3) -> Vec3) -> Vec<Vec3> {
        let mut out = Vec::new();
        for i in 0..shape[0] {
            for j in 0..shape[1] {
                for k in 0..shape[2] {
                    out.push(f(
                        x0 + Vec3::new(i as f64 * h[0], j as f64 * h[1], k as f64 * h[2])
                    ));
                }
            }
        }
        out
    }

    /// Dipole field (μ0/4π = 1) of moment m at the origin, and its exact Jacobian.
    fn dipole(p: Vec3) -> (Vec3, Mat3) {
        let m = Vec3::new(0.3, -0.2, 1.0);
        let r = p.norm();
        let rh = p / r;
        let b = (3.0 * rh * rh.dot(&m) - m) / r.powi(3);
        let mr = m.dot(&p);
        let g = (3.0 * (p * m.transpose() + Mat3::identity() * mr + m * p.transpose())
            - 15.0 * mr * p * p.transpose() / (r * r))
            / r.powi(5);
        (b, g)
    }

    #[test]
    fn exact_for_quadratic_fields() {
        let f = |p: Vec3| {
            Vec3::new(
                p.x * p.x + p.y * p.z,
                2.0 * p.x * p.y - p.z,
                p.z * p.z + 3.0,
            )
        };
        let shape = [4, 3, 5];
        let h = [0.5, 0.25, 0.1];
        let x0 = Vec3::new(-1.0, 0.0, 2.0);
        let g = grid_jacobian(shape, h, &sample(shape, h, x0, f)).unwrap();
        let pts = sample(shape, h, x0, |p| p);
        for (p, gi) in pts.iter().zip(&g) {
            let exact = Mat3::new(
                2.0 * p.x,
                p.z,
                p.y,
                2.0 * p.y,
                2.0 * p.x,
                -1.0,
                0.0,
                0.0,
                2.0 * p.z,
            );
            assert!((gi - exact).norm() < 1e-10, "{gi} vs {exact}");
        }
    }

    #[test]
    fn second_order_convergence_on_a_dipole_field() {
        let err = |n: usize| {
            let h = 1.0 / (n - 1) as f64;
            let shape = [n, n, n];
            let x0 = Vec3::new(1.0, 0.5, 0.8);
            let b = sample(shape, [h; 3], x0, |p| dipole(p).0);
            let g = grid_jacobian(shape, [h; 3], &b).unwrap();
            let pts = sample(shape, [h; 3], x0, |p| p);
            pts.iter()
                .zip(&g)
                .map(|(p, gi)| (gi - dipole(*p).1).norm())
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (err(9), err(17));
        let order = (e1 / e2).log2();
        assert!(
            order > 1.8 && order < 2.4,
            "observed order {order} ({e1:e} → {e2:e})"
        );
    }

    #[test]
    fn planar_table_completes_normal_derivatives_from_maxwell() {
        let shape = [21, 21, 1];
        let h = [0.01, 0.01, 1.0];
        let x0 = Vec3::new(0.9, 0.4, 0.7);
        let g = grid_jacobian(shape, h, &sample(shape, h, x0, |p| dipole(p).0)).unwrap();
        let pts = sample(shape, h, x0, |p| p);
        let worst = pts
            .iter()
            .zip(&g)
            .map(|(p, gi)| (gi - dipole(*p).1).norm() / dipole(*p).1.norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-2, "relative error {worst}");
        assert_eq!(
            grid_jacobian([1, 1, 4], h, &[Vec3::zeros(); 4]),
            Err(GradientError::TooFlat(2))
        );
    }
}

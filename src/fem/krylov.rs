//! Preconditioned conjugate gradients for symmetric positive-definite systems, shared by the
//! multigrid-preconditioned solves and the stale-factor inexact Newton steps.
//!
//! The operator and the preconditioner are closures, so the same loop serves a stored
//! [`CsrMatrix`](super::csr::CsrMatrix), the upper-triangle pattern of assembly, a Cholesky
//! factor or a multigrid cycle. Hestenes–Stiefel recurrences (Y. Saad, *Iterative Methods
//! for Sparse Linear Systems*, 2nd ed., alg. 9.1); the stopping test is on the true
//! recurrence residual `‖b − A x‖₂`.

use super::error::FemError;

/// Result of one [`pcg`] run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PcgOutcome {
    /// Iterations done (matrix products).
    pub iterations: usize,
    /// Final `‖b − A x‖₂` (recurrence residual).
    pub residual_norm: f64,
    /// Whether `residual_norm ≤ target` was reached.
    pub converged: bool,
    /// Whether the run stopped on a non-positive curvature `pᵀAp ≤ 0` or `rᵀz ≤ 0` (the
    /// operator or the preconditioner is not positive definite, or round-off took over).
    pub breakdown: bool,
}

/// Solve `A x = b` by PCG from the initial guess in `x`, until `‖b − A x‖₂ ≤ target` or
/// `max_iterations` products. `apply_a(v, out)` sets `out = A v`; `precondition(r, z)` sets
/// `z ≈ A⁻¹ r` (symmetric positive definite). Errors only come from the preconditioner or
/// from non-finite values; not converging is reported in the outcome, so that the caller
/// decides between an error and a fallback.
pub fn pcg<A, M>(
    mut apply_a: A,
    mut precondition: M,
    b: &[f64],
    x: &mut [f64],
    target: f64,
    max_iterations: usize,
) -> Result<PcgOutcome, FemError>
where
    A: FnMut(&[f64], &mut [f64]),
    M: FnMut(&[f64], &mut [f64]) -> Result<(), FemError>,
{
    let n = b.len();
    let mut r = vec![0.0; n];
    apply_a(x, &mut r);
    for (ri, bi) in r.iter_mut().zip(b) {
        *ri = bi - *ri;
    }
    let mut res = norm(&r);
    if !res.is_finite() {
        return Err(FemError::NonFinite(
            "residual of the iterative solve".into(),
        ));
    }
    let mut out = PcgOutcome {
        iterations: 0,
        residual_norm: res,
        converged: res <= target,
        breakdown: false,
    };
    if out.converged {
        return Ok(out);
    }
    let mut z = vec![0.0; n];
    precondition(&r, &mut z)?;
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut q = vec![0.0; n];
    for k in 1..=max_iterations {
        apply_a(&p, &mut q);
        let pq = dot(&p, &q);
        if !(pq > 0.0 && rz > 0.0) {
            out.breakdown = true;
            return Ok(out);
        }
        let a = rz / pq;
        for i in 0..n {
            x[i] += a * p[i];
            r[i] -= a * q[i];
        }
        res = norm(&r);
        if !res.is_finite() {
            return Err(FemError::NonFinite(
                "residual of the iterative solve".into(),
            ));
        }
        out.iterations = k;
        out.residual_norm = res;
        if res <= target {
            out.converged = true;
            return Ok(out);
        }
        if k == max_iterations {
            break;
        }
        precondition(&r, &mut z)?;
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    Ok(out)
}

/// Euclidean inner product.
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(p, q)| p * q).sum()
}

/// Euclidean norm.
pub(crate) fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn laplace_1d(v: &[f64], out: &mut [f64]) {
        let n = v.len();
        for i in 0..n {
            let l = if i > 0 { v[i - 1] } else { 0.0 };
            let r = if i + 1 < n { v[i + 1] } else { 0.0 };
            out[i] = 2.0 * v[i] - l - r;
        }
    }

    #[test]
    fn unpreconditioned_cg_is_exact_in_n_steps_and_reports_non_convergence() {
        let n = 40;
        let x_true: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
        let mut b = vec![0.0; n];
        laplace_1d(&x_true, &mut b);
        let ident = |r: &[f64], z: &mut [f64]| {
            z.copy_from_slice(r);
            Ok(())
        };
        let mut x = vec![0.0; n];
        let o = pcg(laplace_1d, ident, &b, &mut x, 1e-10 * norm(&b), 200).unwrap();
        assert!(o.converged && o.iterations <= n, "{o:?}");
        assert!(x.iter().zip(&x_true).all(|(a, b)| (a - b).abs() < 1e-8));
        let mut x = vec![0.0; n];
        let o = pcg(laplace_1d, ident, &b, &mut x, 1e-10 * norm(&b), 5).unwrap();
        assert!(!o.converged && o.iterations == 5 && o.residual_norm > 1e-10 * norm(&b));
        // An indefinite operator breaks down instead of returning garbage as converged.
        let neg = |v: &[f64], out: &mut [f64]| {
            laplace_1d(v, out);
            out.iter_mut().for_each(|x| *x = -*x);
        };
        let mut x = vec![0.0; n];
        let o = pcg(neg, ident, &b, &mut x, 1e-10, 50).unwrap();
        assert!(o.breakdown && !o.converged);
    }
}

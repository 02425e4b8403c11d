//! Levenberg–Marquardt for small dense least-squares problems, and the parameter
//! covariance σ²(JᵀJ)⁻¹ at the solution (σ² = SSR / (n − p), Gauss–Markov estimate).
//!
//! Damping follows Marquardt (1963): (JᵀJ + λ diag(JᵀJ)) Δ = −Jᵀr, λ shrunk by 3 on an
//! accepted step and grown by 4 on a rejected one; a step outside the feasible set is
//! rejected like one that raises the cost.

use nalgebra::{DMatrix, DVector};

/// Most outer iterations.
const MAX_ITER: usize = 500;
/// Converged when ‖Δ‖ ≤ STEP_RTOL (‖p‖ + STEP_RTOL).
const STEP_RTOL: f64 = 1e-13;
/// λ beyond which no step can lower the cost any more (machine precision reached).
const LAMBDA_MAX: f64 = 1e16;
/// A parameter whose Jacobian column norm is below this fraction of the largest one is
/// not determined by the data (e.g. the flip width of a hard-flip curve).
const UNDETERMINED_RTOL: f64 = 1e-9;

/// Residuals r(p) = model − data and their Jacobian J_ij = ∂r_i/∂p_j, written in place.
pub(crate) type Eval<'a> = &'a dyn Fn(&[f64], &mut DVector<f64>, &mut DMatrix<f64>);

/// The result of [`levenberg_marquardt`].
#[derive(Debug, Clone)]
pub(crate) struct LmSolution {
    /// Parameters at the minimum.
    pub params: Vec<f64>,
    /// Residuals there.
    pub residuals: DVector<f64>,
    /// Sum of squared residuals.
    pub ssr: f64,
    /// Outer iterations taken.
    pub iterations: usize,
    /// Whether a stopping criterion (not the iteration limit) ended the search.
    pub converged: bool,
    /// σ²(JᵀJ)⁻¹ over the determined parameters; rows and columns of undetermined ones
    /// are zero.
    pub covariance: DMatrix<f64>,
    /// Per parameter: whether the data determine it (and its standard error exists).
    pub determined: Vec<bool>,
}

impl LmSolution {
    /// Standard error of parameter `j`, if determined and the fit has residual degrees
    /// of freedom.
    pub fn std_err(&self, j: usize) -> Option<f64> {
        self.determined[j].then(|| self.covariance[(j, j)].sqrt())
    }
}

/// Minimise ‖r(p)‖² from `p0` (which must be feasible) over `n` residuals.
pub(crate) fn levenberg_marquardt(
    n: usize,
    eval: Eval<'_>,
    feasible: &dyn Fn(&[f64]) -> bool,
    p0: &[f64],
) -> LmSolution {
    let m = p0.len();
    let mut p = p0.to_vec();
    let mut r = DVector::zeros(n);
    let mut jac = DMatrix::zeros(n, m);
    eval(&p, &mut r, &mut jac);
    let mut cost = r.norm_squared();
    let (mut r_try, mut jac_try) = (DVector::zeros(n), DMatrix::zeros(n, m));
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < MAX_ITER && !converged {
        iterations += 1;
        let a = jac.tr_mul(&jac);
        let g = jac.tr_mul(&r);
        let max_diag = (0..m).map(|j| a[(j, j)]).fold(0.0, f64::max);
        if cost == 0.0 || max_diag == 0.0 {
            converged = true;
            break;
        }
        loop {
            let mut damped = a.clone();
            for j in 0..m {
                damped[(j, j)] += lambda * a[(j, j)].max(1e-15 * max_diag);
            }
            let step = damped.cholesky().map(|c| c.solve(&(-&g)));
            let Some(step) = step else {
                lambda *= 4.0;
                if lambda > LAMBDA_MAX {
                    converged = true;
                    break;
                }
                continue;
            };
            let trial: Vec<f64> = p.iter().zip(step.iter()).map(|(x, d)| x + d).collect();
            let accepted = feasible(&trial) && {
                eval(&trial, &mut r_try, &mut jac_try);
                let c = r_try.norm_squared();
                c.is_finite() && c < cost
            };
            if accepted {
                let p_norm = p.iter().map(|x| x * x).sum::<f64>().sqrt();
                converged = step.norm() <= STEP_RTOL * (p_norm + STEP_RTOL);
                p = trial;
                std::mem::swap(&mut r, &mut r_try);
                std::mem::swap(&mut jac, &mut jac_try);
                cost = r.norm_squared();
                lambda = (lambda / 3.0).max(1e-12);
                break;
            }
            lambda *= 4.0;
            if lambda > LAMBDA_MAX {
                converged = true;
                break;
            }
        }
    }
    let (covariance, determined) = covariance(&jac, cost, n);
    LmSolution {
        params: p,
        residuals: r,
        ssr: cost,
        iterations,
        converged,
        covariance,
        determined,
    }
}

/// σ²(JᵀJ)⁻¹ over the parameters the data determine (column-equilibrated Cholesky);
/// nothing is determined when n ≤ p or the normal matrix is singular.
fn covariance(jac: &DMatrix<f64>, ssr: f64, n: usize) -> (DMatrix<f64>, Vec<bool>) {
    let m = jac.ncols();
    let norms: Vec<f64> = (0..m).map(|j| jac.column(j).norm()).collect();
    let max_norm = norms.iter().copied().fold(0.0, f64::max);
    let idx: Vec<usize> = (0..m)
        .filter(|&j| norms[j] > UNDETERMINED_RTOL * max_norm)
        .collect();
    let mut cov = DMatrix::zeros(m, m);
    let none = (cov.clone(), vec![false; m]);
    if idx.is_empty() || n <= idx.len() {
        return none;
    }
    let k = idx.len();
    let scaled = DMatrix::from_fn(n, k, |i, c| jac[(i, idx[c])] / norms[idx[c]]);
    let Some(chol) = scaled.tr_mul(&scaled).cholesky() else {
        return none;
    };
    let inv = chol.inverse();
    let sigma2 = ssr / (n - k) as f64;
    for (a, &ja) in idx.iter().enumerate() {
        for (b, &jb) in idx.iter().enumerate() {
            cov[(ja, jb)] = sigma2 * inv[(a, b)] / (norms[ja] * norms[jb]);
        }
    }
    let mut determined = vec![false; m];
    for &j in &idx {
        determined[j] = true;
    }
    (cov, determined)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Straight line y = a + b x: LM must reproduce the closed-form least squares,
    /// including the textbook standard errors.
    #[test]
    fn line_fit_matches_closed_form() {
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, &x)| 1.5 - 0.25 * x + if i % 2 == 0 { 0.01 } else { -0.02 })
            .collect();
        let eval = |p: &[f64], r: &mut DVector<f64>, j: &mut DMatrix<f64>| {
            for i in 0..x.len() {
                r[i] = p[0] + p[1] * x[i] - y[i];
                j[(i, 0)] = 1.0;
                j[(i, 1)] = x[i];
            }
        };
        let s = levenberg_marquardt(10, &eval, &|_| true, &[0.0, 0.0]);
        let n = 10.0;
        let (sx, sy) = (x.iter().sum::<f64>(), y.iter().sum::<f64>());
        let sxx: f64 = x.iter().map(|v| v * v).sum();
        let sxy: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
        let det = n * sxx - sx * sx;
        let b = (n * sxy - sx * sy) / det;
        let a = (sy - b * sx) / n;
        assert!(s.converged);
        assert!((s.params[0] - a).abs() < 1e-12 && (s.params[1] - b).abs() < 1e-12);
        let ssr: f64 = x
            .iter()
            .zip(&y)
            .map(|(xi, yi)| (a + b * xi - yi).powi(2))
            .sum();
        let sigma2 = ssr / (n - 2.0);
        let se_b = (sigma2 * n / det).sqrt();
        let se_a = (sigma2 * sxx / det).sqrt();
        assert!((s.std_err(0).unwrap() / se_a - 1.0).abs() < 1e-9);
        assert!((s.std_err(1).unwrap() / se_b - 1.0).abs() < 1e-9);
    }

    #[test]
    fn a_parameter_without_influence_is_undetermined() {
        let eval = |p: &[f64], r: &mut DVector<f64>, j: &mut DMatrix<f64>| {
            for i in 0..5 {
                r[i] = p[0] - i as f64;
                j[(i, 0)] = 1.0;
                j[(i, 1)] = 0.0;
            }
        };
        let s = levenberg_marquardt(5, &eval, &|_| true, &[0.0, 3.0]);
        assert!((s.params[0] - 2.0).abs() < 1e-12);
        assert_eq!(s.params[1], 3.0);
        assert!(s.std_err(0).is_some());
        assert_eq!(s.std_err(1), None);
    }
}

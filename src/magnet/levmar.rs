//! Levenberg–Marquardt for small dense least-squares problems, and the parameter
//! covariance σ²(JᵀJ)⁻¹ at the solution (σ² = SSR / (n − p), Gauss–Markov estimate).
//!
//! Damping follows Marquardt (1963): (JᵀJ + λ diag(JᵀJ)) Δ = −Jᵀr, λ shrunk by 3 on an
//! accepted step and grown by 4 on a rejected one; a step outside the feasible set is
//! rejected like one that raises the cost.
//!
//! [`levenberg_marquardt`] always returns its last iterate with the reason it stopped
//! ([`LmStop`]); the user-facing fits turn a search that did not converge into a
//! [`FitError`] ([`LmSolution::require_converged`]) unless their caller asks for the best
//! iterate, so an unconverged parameter set is never reported as a result by default.

use nalgebra::{DMatrix, DVector};

/// Most outer iterations.
const MAX_ITER: usize = 500;
/// Converged when ‖Δ‖ ≤ STEP_RTOL (‖p‖ + STEP_RTOL).
const STEP_RTOL: f64 = 1e-13;
/// At the iteration limit, the search still counts as converged when every Jacobian
/// column is orthogonal to the residuals within this cosine (first-order optimality,
/// independent of the parameters' and residuals' scales): it was creeping along a valley
/// where the cost is flat to that precision, e.g. a flip width running off to infinity
/// on a linear cover, whose other parameters' standard errors then show the valley.
/// Tested only there, so well-posed fits still stop on the step size at full precision.
const GRAD_COS_TOL: f64 = 1e-10;
/// λ beyond which no step can lower the cost any more (machine precision reached).
const LAMBDA_MAX: f64 = 1e16;
/// A parameter whose Jacobian column norm is below this fraction of the largest one is
/// not determined by the data (e.g. the flip width of a hard-flip curve).
const UNDETERMINED_RTOL: f64 = 1e-9;

/// Residuals r(p) = model − data and their Jacobian J_ij = ∂r_i/∂p_j, written in place.
pub(crate) type Eval<'a> = &'a dyn Fn(&[f64], &mut DVector<f64>, &mut DMatrix<f64>);

/// Why a Levenberg–Marquardt search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LmStop {
    /// Converged: the accepted step was negligible relative to the parameters.
    SmallStep,
    /// Converged: the residuals are exactly zero.
    ExactFit,
    /// Converged: at the iteration limit the residuals were orthogonal to every Jacobian
    /// column (the gradient of the cost vanishes relative to the scales of the residuals
    /// and the columns): the cost is flat along the direction still being searched.
    Stationary,
    /// Converged: no step, however strongly damped, lowers the cost any more (the cost is
    /// stationary to machine precision).
    NoDescent,
    /// Not converged: the Jacobian is zero, the residuals do not depend on the parameters.
    ZeroJacobian,
    /// Not converged: the iteration limit was reached first.
    IterationLimit,
    /// Not converged: the residuals at the start are not finite.
    NonFiniteStart,
}

impl LmStop {
    /// Whether this stop is a convergence criterion.
    pub fn converged(self) -> bool {
        matches!(
            self,
            LmStop::SmallStep | LmStop::ExactFit | LmStop::Stationary | LmStop::NoDescent
        )
    }
}

impl std::fmt::Display for LmStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LmStop::SmallStep => "the step became negligible",
            LmStop::ExactFit => "the residuals are zero",
            LmStop::Stationary => {
                "the iteration limit was reached with the residuals orthogonal to the Jacobian"
            }
            LmStop::NoDescent => "no damped step lowers the cost",
            LmStop::ZeroJacobian => {
                "the Jacobian is zero: the residuals do not depend on the parameters"
            }
            LmStop::IterationLimit => "the iteration limit was reached",
            LmStop::NonFiniteStart => "the residuals at the start are not finite",
        })
    }
}

/// A least-squares fit that did not converge.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The Levenberg–Marquardt search stopped without meeting a convergence criterion.
    #[error(
        "{what}: the least-squares search did not converge ({reason}) after {iterations} \
         iterations: final cost (sum of squared residuals) {cost:e}, gradient norm |J^T r| \
         {gradient:e}, last accepted step norm {step:e}"
    )]
    NotConverged {
        /// Which fit (names the data).
        what: String,
        /// Outer iterations taken.
        iterations: usize,
        /// Sum of squared residuals at the last iterate.
        cost: f64,
        /// ‖Jᵀr‖ at the last iterate.
        gradient: f64,
        /// Norm of the last accepted step (0 when none was accepted).
        step: f64,
        /// Why the search stopped.
        reason: LmStop,
    },
}

impl FitError {
    /// The same error with `context` (e.g. the sweep file) prefixed to what was fitted.
    pub fn of(self, context: &str) -> FitError {
        match self {
            FitError::NotConverged {
                what,
                iterations,
                cost,
                gradient,
                step,
                reason,
            } => FitError::NotConverged {
                what: format!("{context}: {what}"),
                iterations,
                cost,
                gradient,
                step,
                reason,
            },
        }
    }
}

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
    /// Why the search stopped.
    pub stop: LmStop,
    /// Whether a convergence criterion ended the search (`stop.converged()`).
    pub converged: bool,
    /// ‖Jᵀr‖ at the last iterate.
    pub gradient_norm: f64,
    /// Norm of the last accepted step (0 when none was accepted).
    pub last_step_norm: f64,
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

    /// This solution if the search converged, else a [`FitError`] naming `what`.
    pub fn require_converged(self, what: impl FnOnce() -> String) -> Result<Self, FitError> {
        if self.converged {
            return Ok(self);
        }
        Err(FitError::NotConverged {
            what: what(),
            iterations: self.iterations,
            cost: self.ssr,
            gradient: self.gradient_norm,
            step: self.last_step_norm,
            reason: self.stop,
        })
    }
}

/// Minimise ‖r(p)‖² from `p0` (which must be feasible) over `n` residuals. Returns the
/// last iterate whether or not the search converged (see [`LmSolution::stop`]); at most
/// `MAX_ITER` outer iterations, each trying at most ≈ 50 damping values (λ grows by 4
/// from ≥ 1e-12 up to `LAMBDA_MAX`).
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
    let mut stop = None;
    let mut iterations = 0;
    let mut last_step_norm = 0.0;
    if !(cost.is_finite() && jac.iter().all(|v| v.is_finite())) {
        stop = Some(LmStop::NonFiniteStart);
    }
    while stop.is_none() {
        if iterations == MAX_ITER {
            stop = Some(if max_gradient_cosine(&jac, &r) <= GRAD_COS_TOL {
                LmStop::Stationary
            } else {
                LmStop::IterationLimit
            });
            break;
        }
        iterations += 1;
        let a = jac.tr_mul(&jac);
        let g = jac.tr_mul(&r);
        let max_diag = (0..m).map(|j| a[(j, j)]).fold(0.0, f64::max);
        if cost == 0.0 {
            stop = Some(LmStop::ExactFit);
            break;
        }
        if max_diag == 0.0 {
            stop = Some(LmStop::ZeroJacobian);
            break;
        }
        // Bounded: λ grows by 4 on every pass that does not break.
        loop {
            let mut damped = a.clone();
            for j in 0..m {
                damped[(j, j)] += lambda * a[(j, j)].max(1e-15 * max_diag);
            }
            let step = damped.cholesky().map(|c| c.solve(&(-&g)));
            let Some(step) = step else {
                lambda *= 4.0;
                if lambda > LAMBDA_MAX {
                    stop = Some(LmStop::NoDescent);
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
                last_step_norm = step.norm();
                if last_step_norm <= STEP_RTOL * (p_norm + STEP_RTOL) {
                    stop = Some(LmStop::SmallStep);
                }
                p = trial;
                std::mem::swap(&mut r, &mut r_try);
                std::mem::swap(&mut jac, &mut jac_try);
                cost = r.norm_squared();
                lambda = (lambda / 3.0).max(1e-12);
                break;
            }
            lambda *= 4.0;
            if lambda > LAMBDA_MAX {
                stop = Some(LmStop::NoDescent);
                break;
            }
        }
    }
    let stop = stop.expect("the loop ends only with a stop reason");
    let gradient_norm = jac.tr_mul(&r).norm();
    let (covariance, determined) = covariance(&jac, cost, n);
    LmSolution {
        params: p,
        residuals: r,
        ssr: cost,
        iterations,
        stop,
        converged: stop.converged(),
        gradient_norm,
        last_step_norm,
        covariance,
        determined,
    }
}

/// The largest |cos| of the angle between the residuals and a non-zero Jacobian column.
fn max_gradient_cosine(jac: &DMatrix<f64>, r: &DVector<f64>) -> f64 {
    let r_norm = r.norm();
    (0..jac.ncols())
        .map(|j| jac.column(j))
        .filter(|c| c.norm() > 0.0)
        .map(|c| c.dot(r).abs() / (c.norm() * r_norm))
        .fold(0.0, f64::max)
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
        assert!(s.converged && s.stop.converged(), "{:?}", s.stop);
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
    fn a_minimum_at_infinity_is_not_converged_and_require_converged_says_why() {
        // r = 1/p: the cost falls towards 0 as p → ∞ without a minimum (p about doubles
        // every iteration until JᵀJ = p⁻⁴ underflows); the search used to report where it
        // stopped as converged.
        let eval = |p: &[f64], r: &mut DVector<f64>, j: &mut DMatrix<f64>| {
            r[0] = 1.0 / p[0];
            j[(0, 0)] = -1.0 / (p[0] * p[0]);
        };
        let s = levenberg_marquardt(1, &eval, &|p| p[0] > 0.0, &[1.0]);
        assert!(!s.converged && !s.stop.converged(), "{:?}", s.stop);
        assert!(s.params[0] > 1e6, "{:?}", s.params);
        let stop = s.stop;
        let e = s.require_converged(|| "the 1/p test".into()).unwrap_err();
        let FitError::NotConverged {
            what,
            iterations,
            cost,
            reason,
            ..
        } = &e;
        assert_eq!((what.as_str(), *reason), ("the 1/p test", stop));
        assert!(*iterations > 0 && *cost > 0.0, "{e}");
        let msg = e.to_string();
        for w in [
            "the 1/p test",
            "did not converge",
            "iterations",
            "cost",
            "gradient",
            "step",
        ] {
            assert!(msg.contains(w), "{msg} lacks {w}");
        }
        assert!(msg.contains(&stop.to_string()), "{msg}");
    }

    #[test]
    fn non_finite_residuals_at_the_start_are_not_a_converged_fit() {
        // A NaN cost made every trial "not lower", the damping ran out and the search
        // reported convergence at the NaN start.
        let eval = |p: &[f64], r: &mut DVector<f64>, j: &mut DMatrix<f64>| {
            for i in 0..3 {
                r[i] = (p[0] - 1.0).sqrt() - i as f64;
                j[(i, 0)] = 1.0;
            }
        };
        let s = levenberg_marquardt(3, &eval, &|_| true, &[0.0]);
        assert_eq!(s.stop, LmStop::NonFiniteStart);
        assert!(!s.converged && s.iterations == 0);
        assert!(s.require_converged(|| "x".into()).is_err());
        // A model that ignores its parameter: zero Jacobian, not a converged fit.
        let flat = |_: &[f64], r: &mut DVector<f64>, j: &mut DMatrix<f64>| {
            r.fill(1.0);
            j.fill(0.0);
        };
        let s = levenberg_marquardt(3, &flat, &|_| true, &[0.0]);
        assert_eq!(s.stop, LmStop::ZeroJacobian);
        assert!(!s.converged);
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

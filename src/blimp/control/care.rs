//! Continuous algebraic Riccati equation (CARE)
//!
//! ```text
//! AᵀP + PA − P G P + Q = 0,   G = B R⁻¹ Bᵀ,
//! ```
//!
//! for the stabilizing solution P = Pᵀ ⪰ 0 (A − GP Hurwitz), the one LQR needs.
//!
//! # Method
//!
//! 1. Inputs are checked: shapes, finiteness, Q and R symmetric, R positive definite
//!    (Cholesky), Q positive semi-definite, (A, B) stabilizable and (Q, A) detectable by the
//!    Popov–Belevitch–Hautus test at every eigenvalue of A with Re λ ≥ 0 (blocks scaled to
//!    equal norm so that the rank decision does not depend on the units of Q or B).
//!    Under these conditions the Hamiltonian H = [[A, −G], [−Q, −Aᵀ]] has no eigenvalue on
//!    the imaginary axis and the stabilizing solution exists and is unique.
//! 2. W = sign(H) by the Newton iteration Z ← (Z/c + c Z⁻¹)/2 with determinant scaling
//!    c = |det Z|^{1/2n} (Roberts 1980; Byers 1987, "Solving the algebraic Riccati equation
//!    with the matrix sign function", Lin. Alg. Appl. 85). The stable invariant subspace
//!    [I; P] of H is the null space of W + I, so P is the least-squares solution of
//!    [W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁] (overdetermined, solved by SVD).
//! 3. Newton–Kleinman refinement (Kleinman 1968): with A_c = A − GP, the correction X of
//!    A_cᵀX + XA_c + Res(P) = 0 is one Newton step of the Riccati operator; the Lyapunov
//!    equation is solved by the same scaled sign iteration on [[A_c, 0], [Res, −A_cᵀ]].
//!    Steps are taken while they lower the residual.
//! 4. The relative residual ‖AᵀP + PA − PGP + Q‖_F / (‖AᵀP‖_F + ‖PA‖_F + ‖PGP‖_F + ‖Q‖_F)
//!    is returned and must be below [`CareOptions::residual_tolerance`]; A − GP must be
//!    Hurwitz. Either failure is an error, never a silent bad P.
//!
//! Cost: O(n³) per iteration, typically 10–20 sign iterations and 1–2 Newton steps; meant for
//! the small dense systems of vehicle control (n up to a few dozen).

use super::{ControlError, check_param, check_shape};
use nalgebra::{Complex, DMatrix, Schur};

/// Tuning of [`solve_care_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CareOptions {
    /// Largest accepted relative residual (see the module docs).
    pub residual_tolerance: f64,
    /// Iteration cap of each matrix-sign iteration.
    pub max_sign_iterations: usize,
    /// Cap on Newton–Kleinman refinement steps.
    pub max_newton_steps: usize,
}

impl Default for CareOptions {
    fn default() -> Self {
        Self {
            residual_tolerance: 1e-10,
            max_sign_iterations: 100,
            max_newton_steps: 8,
        }
    }
}

/// The stabilizing CARE solution and how it was reached.
#[derive(Debug, Clone)]
pub struct CareSolution {
    /// P = Pᵀ ⪰ 0 (units: those of Q times time, e.g. J·s for an energy-rate Q).
    pub p: DMatrix<f64>,
    /// Relative residual of the returned P (module docs).
    pub relative_residual: f64,
    /// Iterations of the Hamiltonian sign iteration.
    pub sign_iterations: usize,
    /// Accepted Newton–Kleinman steps.
    pub newton_steps: usize,
    /// Eigenvalues of A − GP (all with negative real part), 1/s.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
}

/// Solves the CARE with [`CareOptions::default`] (residual tolerance 1e-10).
///
/// `a`: n×n, `b`: n×m, `q`: n×n symmetric PSD, `r`: m×m SPD.
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, ControlError> {
    solve_care_with(a, b, q, r, &CareOptions::default())
}

/// Solves the CARE with explicit options (see the module docs for the method and checks).
pub fn solve_care_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &CareOptions,
) -> Result<CareSolution, ControlError> {
    let tol = opts.residual_tolerance;
    check_param(
        "residual_tolerance",
        tol,
        tol > 0.0,
        "must be finite and > 0",
    )?;
    let n = a.nrows();
    let m = b.ncols();
    if n == 0 || m == 0 {
        return Err(ControlError::InvalidParameter {
            name: if n == 0 {
                "state count (rows of A)"
            } else {
                "input count (columns of B)"
            },
            value: 0.0,
            requirement: "the system needs at least one state and one input",
        });
    }
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, m)?;
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    check_symmetric("Q", q)?;
    check_symmetric("R", r)?;
    let r_chol = r
        .clone()
        .cholesky()
        .ok_or(ControlError::RNotPositiveDefinite)?;
    let q_min =
        nalgebra::linalg::SymmetricEigen::try_new(q.clone(), f64::EPSILON, MAX_SCHUR_ITERATIONS)
            .ok_or(ControlError::NoConvergence {
                what: "eigenvalues of Q",
                iterations: MAX_SCHUR_ITERATIONS,
            })?
            .eigenvalues
            .min();
    if q_min < -1e-12 * q.norm() {
        return Err(ControlError::QNotPositiveSemidefinite {
            min_eigenvalue: q_min,
        });
    }
    check_pbh(a, b, q)?;

    let g = symmetrized(&(b * r_chol.solve(&b.transpose())));
    let h = hamiltonian(a, &g, q);
    let (w, sign_iterations) = matrix_sign(h, opts.max_sign_iterations)?;
    let mut p = stable_subspace_solution(&w, n)?;
    let mut residual = relative_residual(a, &g, q, &p);

    let mut newton_steps = 0;
    while newton_steps < opts.max_newton_steps && residual > 0.0 {
        let ac = a - &g * &p;
        let res = riccati_residual(a, &g, q, &p);
        let Ok(x) = solve_lyapunov(&ac, &res, opts.max_sign_iterations) else {
            break;
        };
        let p_new = symmetrized(&(&p + x));
        let residual_new = relative_residual(a, &g, q, &p_new);
        if residual_new >= residual {
            break;
        }
        p = p_new;
        residual = residual_new;
        newton_steps += 1;
    }

    if residual > opts.residual_tolerance || !residual.is_finite() {
        return Err(ControlError::ResidualTooLarge {
            residual,
            tolerance: opts.residual_tolerance,
        });
    }
    let closed_loop_eigenvalues = eigenvalues(&(a - &g * &p))?;
    let max_real_part = closed_loop_eigenvalues
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if max_real_part >= 0.0 {
        return Err(ControlError::ClosedLoopUnstable { max_real_part });
    }
    Ok(CareSolution {
        p,
        relative_residual: residual,
        sign_iterations,
        newton_steps,
        closed_loop_eigenvalues,
    })
}

/// Most QR sweeps of every Schur and SVD iteration here (nalgebra's plain `svd`,
/// `singular_values` and `symmetric_eigenvalues` are unbounded and spin on inf/NaN).
const MAX_SCHUR_ITERATIONS: usize = 100_000;

/// Singular values of `m` within [`MAX_SCHUR_ITERATIONS`].
fn singular_values_bounded<T: nalgebra::ComplexField<RealField = f64>>(
    m: DMatrix<T>,
    what: &'static str,
) -> Result<nalgebra::DVector<f64>, ControlError> {
    nalgebra::linalg::SVD::try_new(m, false, false, f64::EPSILON, MAX_SCHUR_ITERATIONS)
        .map(|s| s.singular_values)
        .ok_or(ControlError::NoConvergence {
            what,
            iterations: MAX_SCHUR_ITERATIONS,
        })
}

/// Eigenvalues of a real square matrix (nalgebra real Schur form), 1/s for a system matrix.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, ControlError> {
    let schur = Schur::try_new(m.clone(), f64::EPSILON, MAX_SCHUR_ITERATIONS).ok_or(
        ControlError::NoConvergence {
            what: "real Schur decomposition",
            iterations: MAX_SCHUR_ITERATIONS,
        },
    )?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

fn check_symmetric(what: &'static str, m: &DMatrix<f64>) -> Result<(), ControlError> {
    let asymmetry = (m - m.transpose()).amax();
    if asymmetry > 1e-12 * m.amax() {
        return Err(ControlError::NotSymmetric { what, asymmetry });
    }
    Ok(())
}

fn symmetrized(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// PBH tests at the eigenvalues of A on or right of the imaginary axis.
fn check_pbh(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<(), ControlError> {
    // Defective eigenvalues are perturbed by about √ε‖A‖, so "on the axis" has slack.
    let axis_tolerance = 1e-7 * a.norm();
    // Rank decided on blocks scaled to equal Frobenius norm: scaling B or Q does not move
    // their null spaces, but it would move an absolute singular-value threshold.
    const RANK_TOLERANCE: f64 = 1e-9;
    let n = a.nrows();
    let b_norm = b.norm();
    let q_norm = q.norm();
    for lambda in eigenvalues(a)? {
        if lambda.re < -axis_tolerance {
            continue;
        }
        let shifted = a.map(|x| Complex::new(x, 0.0)) - DMatrix::identity(n, n) * lambda;
        let shifted_norm = shifted.norm().max(f64::MIN_POSITIVE);

        let b_scale = if b_norm > 0.0 {
            shifted_norm / b_norm
        } else {
            1.0
        };
        let mut ctrl = DMatrix::zeros(n, n + b.ncols());
        ctrl.view_mut((0, 0), (n, n)).copy_from(&shifted);
        ctrl.view_mut((0, n), (n, b.ncols()))
            .copy_from(&b.map(|x| Complex::new(x * b_scale, 0.0)));
        let sigma_min =
            singular_values_bounded(ctrl.clone(), "SVD of the PBH controllability test")?.min();
        if sigma_min <= RANK_TOLERANCE * ctrl.norm() {
            return Err(ControlError::NotStabilizable {
                re: lambda.re,
                im: lambda.im,
                sigma_min,
            });
        }

        let q_scale = if q_norm > 0.0 {
            shifted_norm / q_norm
        } else {
            1.0
        };
        let mut obs = DMatrix::zeros(2 * n, n);
        obs.view_mut((0, 0), (n, n)).copy_from(&shifted);
        obs.view_mut((n, 0), (n, n))
            .copy_from(&q.map(|x| Complex::new(x * q_scale, 0.0)));
        let sigma_min =
            singular_values_bounded(obs.clone(), "SVD of the PBH detectability test")?.min();
        if sigma_min <= RANK_TOLERANCE * obs.norm() {
            return Err(ControlError::NotDetectable {
                re: lambda.re,
                im: lambda.im,
                sigma_min,
            });
        }
    }
    Ok(())
}

fn hamiltonian(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

/// ln|det| of an LU-factorized matrix (sum of the logs of |u_ii|; no overflow).
fn log_abs_det(lu: &nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>) -> f64 {
    lu.u().diagonal().iter().map(|u| u.abs().ln()).sum()
}

/// Converged when successive iterates differ by this much relative to their norm; the
/// iteration is quadratic there, so one more step leaves an error near round-off.
const SIGN_STEP_TOLERANCE: f64 = 1e-10;

/// sign(Z) by the determinant-scaled Newton iteration; returns it and the iteration count.
fn matrix_sign(
    mut z: DMatrix<f64>,
    max_iterations: usize,
) -> Result<(DMatrix<f64>, usize), ControlError> {
    let dim = z.nrows() as f64;
    let mut finishing = false;
    for k in 1..=max_iterations {
        let lu = z.clone().lu();
        let z_inv = lu.try_inverse().ok_or(ControlError::Singular {
            what: "Hamiltonian sign iterate (eigenvalue on the imaginary axis)",
        })?;
        let c = if finishing {
            1.0
        } else {
            (log_abs_det(&lu) / dim).exp()
        };
        let z_new = (&z / c + z_inv * c) * 0.5;
        let step = (&z_new - &z).norm();
        z = z_new;
        if finishing {
            return Ok((z, k));
        }
        finishing = step <= SIGN_STEP_TOLERANCE * z.norm();
    }
    Err(ControlError::NoConvergence {
        what: "Hamiltonian sign iteration",
        iterations: max_iterations,
    })
}

/// P from sign(H): least squares [W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁].
fn stable_subspace_solution(w: &DMatrix<f64>, n: usize) -> Result<DMatrix<f64>, ControlError> {
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    let svd = nalgebra::linalg::SVD::try_new(lhs, true, true, f64::EPSILON, MAX_SCHUR_ITERATIONS)
        .ok_or(ControlError::NoConvergence {
        what: "SVD of the stable invariant subspace",
        iterations: MAX_SCHUR_ITERATIONS,
    })?;
    let s_max = svd.singular_values.max();
    if svd.singular_values.min() <= 1e-13 * s_max {
        return Err(ControlError::Singular {
            what: "stable invariant subspace of the Hamiltonian (no stabilizing solution)",
        });
    }
    let p = svd.solve(&rhs, 0.0).map_err(|_| ControlError::Singular {
        what: "stable invariant subspace of the Hamiltonian",
    })?;
    Ok(symmetrized(&p))
}

fn riccati_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> DMatrix<f64> {
    let pa = p * a;
    symmetrized(&(pa.transpose() + &pa - p * g * p + q))
}

/// The relative residual of the module docs.
fn relative_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let pa = p * a;
    let pgp = p * g * p;
    let scale = 2.0 * pa.norm() + pgp.norm() + q.norm();
    let res = riccati_residual(a, g, q, p).norm();
    if scale > 0.0 { res / scale } else { res }
}

/// X with FᵀX + XF + C = 0 for Hurwitz F, by the scaled sign iteration on
/// [[F, 0], [C, −Fᵀ]] whose sign is [[−I, 0], [2X, I]].
fn solve_lyapunov(
    f: &DMatrix<f64>,
    c: &DMatrix<f64>,
    max_iterations: usize,
) -> Result<DMatrix<f64>, ControlError> {
    let n = f.nrows() as f64;
    let mut a = f.clone();
    let mut q = c.clone();
    let mut finishing = false;
    for _ in 0..max_iterations {
        let lu = a.clone().lu();
        let a_inv = lu.try_inverse().ok_or(ControlError::Singular {
            what: "Lyapunov sign iterate (A − GP not Hurwitz)",
        })?;
        let s = if finishing {
            1.0
        } else {
            (log_abs_det(&lu) / n).exp()
        };
        let a_new = (&a / s + &a_inv * s) * 0.5;
        q = (&q / s + a_inv.transpose() * &q * &a_inv * s) * 0.5;
        let step = (&a_new - &a).norm();
        a = a_new;
        if finishing {
            let off = (&a + DMatrix::<f64>::identity(a.nrows(), a.ncols())).norm();
            if off > 1e-8 * n.sqrt() {
                return Err(ControlError::NoConvergence {
                    what: "Lyapunov sign iteration (A − GP not Hurwitz)",
                    iterations: max_iterations,
                });
            }
            return Ok(symmetrized(&(q * 0.5)));
        }
        finishing = step <= SIGN_STEP_TOLERANCE * a.norm();
    }
    Err(ControlError::NoConvergence {
        what: "Lyapunov sign iteration",
        iterations: max_iterations,
    })
}

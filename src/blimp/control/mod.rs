//! Controllers of SPEC §5.2 and the linear algebra they need.
//!
//! - [`care`]: the continuous algebraic Riccati equation AᵀP + PA − PBR⁻¹BᵀP + Q = 0
//!   (matrix sign function of the Hamiltonian, Newton–Kleinman refinement, residual checked);
//! - [`lqr`]: LQR gain K = R⁻¹BᵀP, Bryson's rule for Q and R, tracking law
//!   u = −K(x − x_des) + u_des;
//! - [`pid`]: per-channel PID (thesis gains as presets), derivative on the filtered
//!   measurement, clamping anti-windup, output saturation, wrapped angle errors;
//! - [`computed_torque`]: feedback linearization in the earth frame with disturbance
//!   feed-forward;
//! - [`allocation`]: generalized force τ → thruster commands (box-constrained weighted least
//!   squares);
//! - [`station`] and [`filters`]: the lab station-keeping loop (altitude PD, yaw PID),
//!   exponential smoothing and running median filters.
//!
//! Nothing here depends on the vehicle model: matrices and vectors come in as arguments
//! (nalgebra `DMatrix` for general-size systems, [`Vec6`](super::Vec6) /
//! [`Mat6`](super::Mat6) for the 6-DOF laws). Inputs are checked once, in the constructors or
//! at the entry of the solvers; the per-step functions then do no validation.

pub mod allocation;
pub mod care;
pub mod computed_torque;
pub mod filters;
pub mod lqr;
pub mod pid;
pub mod station;

/// Errors of the controller constructors and solvers; each names the offending input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A matrix or vector has the wrong shape.
    #[error("{what} is {rows}×{cols}, expected {expected_rows}×{expected_cols}")]
    Dimension {
        /// Which argument (e.g. `"B"`).
        what: &'static str,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
        /// Rows expected.
        expected_rows: usize,
        /// Columns expected.
        expected_cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("{what} has a non-finite entry")]
    NotFinite {
        /// Which argument.
        what: &'static str,
    },
    /// A matrix that must be symmetric is not.
    #[error("{what} is not symmetric (max |X − Xᵀ| = {asymmetry:e})")]
    NotSymmetric {
        /// Which argument.
        what: &'static str,
        /// Largest asymmetry found.
        asymmetry: f64,
    },
    /// R (input weight) is not symmetric positive definite.
    #[error("R is not symmetric positive definite (Cholesky factorization failed)")]
    RNotPositiveDefinite,
    /// Q (state weight) has a negative eigenvalue.
    #[error("Q is not positive semi-definite (smallest eigenvalue {min_eigenvalue:e})")]
    QNotPositiveSemidefinite {
        /// Smallest eigenvalue of Q.
        min_eigenvalue: f64,
    },
    /// (A, B) has an uncontrollable mode with Re λ ≥ 0 (PBH test).
    #[error(
        "(A, B) is not stabilizable: the mode λ = {re} {im:+}i is uncontrollable \
         (σ_min[A − λI, B] = {sigma_min:e})"
    )]
    NotStabilizable {
        /// Real part of the offending eigenvalue of A.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// Smallest singular value of [A − λI, B].
        sigma_min: f64,
    },
    /// (Q, A) has a mode with Re λ ≥ 0 that Q does not see (PBH test on [A − λI; Q]).
    #[error(
        "(Q, A) is not detectable: the mode λ = {re} {im:+}i is not seen by Q \
         (σ_min[A − λI; Q] = {sigma_min:e})"
    )]
    NotDetectable {
        /// Real part of the offending eigenvalue of A.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// Smallest singular value of [A − λI; Q].
        sigma_min: f64,
    },
    /// An iterative method did not converge.
    #[error("{what} did not converge in {iterations} iterations")]
    NoConvergence {
        /// Which iteration.
        what: &'static str,
        /// Iterations done.
        iterations: usize,
    },
    /// A matrix that must be inverted is singular.
    #[error("{what} is singular")]
    Singular {
        /// Which matrix, and why it matters.
        what: &'static str,
    },
    /// The Riccati solution does not meet the residual tolerance.
    #[error("CARE relative residual {residual:e} exceeds the tolerance {tolerance:e}")]
    ResidualTooLarge {
        /// ‖AᵀP + PA − PGP + Q‖_F over the sum of the terms' norms.
        residual: f64,
        /// Requested tolerance.
        tolerance: f64,
    },
    /// A − BK is not Hurwitz.
    #[error("the closed loop A − BK is not Hurwitz (largest real part {max_real_part:e})")]
    ClosedLoopUnstable {
        /// Largest real part of the closed-loop eigenvalues.
        max_real_part: f64,
    },
    /// The vehicle has no thrusters to allocate to.
    #[error("the vehicle has no thrusters: add at least one [[thruster]] to control it")]
    NoThrusters,
    /// A scalar parameter is out of its range.
    #[error("{name} = {value} is invalid: {requirement}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

/// Checks the shape of a matrix argument.
pub(crate) fn check_shape(
    what: &'static str,
    m: &nalgebra::DMatrix<f64>,
    expected_rows: usize,
    expected_cols: usize,
) -> Result<(), ControlError> {
    if m.nrows() != expected_rows || m.ncols() != expected_cols {
        return Err(ControlError::Dimension {
            what,
            rows: m.nrows(),
            cols: m.ncols(),
            expected_rows,
            expected_cols,
        });
    }
    if m.iter().any(|x| !x.is_finite()) {
        return Err(ControlError::NotFinite { what });
    }
    Ok(())
}

/// Checks that a scalar parameter is finite and satisfies `ok`.
pub(crate) fn check_param(
    name: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), ControlError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ControlError::InvalidParameter {
            name,
            value,
            requirement,
        })
    }
}

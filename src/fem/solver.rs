//! Solvers: a convenient [`solve`] and the reusable [`MagnetostaticSolver`] (symbolic
//! Cholesky analysis once, numeric refactorization per Newton step, warm starts across
//! solves with changed circuit currents).
//!
//! All problems go through one damped Newton–Raphson loop on the free DOFs:
//! `J(u_k) δ = −R(u_k)`, `u_{k+1} = u_k + α δ` with backtracking line search (α = 1, ½, ¼, …
//! until `‖R‖` decreases by the Armijo factor `1 − 10⁻⁴ α`). The convergence measure is the
//! **relative residual** `‖R(u_k)‖₂ / ‖R(u_D)‖₂`, where `u_D` is the Dirichlet lift (free DOFs
//! zero): the norm of all sources (currents, magnets, boundary data) as seen by the free
//! equations. For linear problems the Jacobian is factorized once and further steps are
//! iterative refinement with the same factor. Not reaching the tolerance within
//! `max_iterations` (or stagnating) is an error ([`FemError::NotConverged`]) carrying the
//! residual history.

use super::assembly::Discretization;
use super::error::FemError;
use super::post::Solution;
use super::problem::Problem;
use super::sparse::SparseCholesky;
use crate::mesh::Mesh2d;
use std::time::Instant;

/// Options of the nonlinear/linear solve.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveOptions {
    /// Relative residual to reach (see the module docs). Default 1e-10.
    pub tolerance: f64,
    /// Maximum Newton iterations. Default 50.
    pub max_iterations: usize,
    /// Backtracking line search (default on).
    pub line_search: bool,
    /// Threads for the factorization (0 = rayon pool, 1 = sequential). Default 0.
    pub threads: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            tolerance: 1e-10,
            max_iterations: 50,
            line_search: true,
            threads: 0,
        }
    }
}

/// Convergence record of one solve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NewtonReport {
    /// Newton iterations (linear systems solved).
    pub iterations: usize,
    /// Relative residual before the first and after each iteration.
    pub residual_history: Vec<f64>,
    /// Accepted line-search step length of each iteration.
    pub step_lengths: Vec<f64>,
    /// `‖R(u_D)‖₂`, the normalization of the relative residual.
    pub reference_norm: f64,
    /// Whether the tolerance was reached (always true for a returned solution).
    pub converged: bool,
}

/// Wall-clock timings (s), accumulated over the solver's life.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timings {
    /// DOF map, Dirichlet data, sparsity pattern and scatter map.
    pub setup: f64,
    /// Residual/Jacobian assembly (all evaluations).
    pub assembly: f64,
    /// Symbolic Cholesky analysis (once).
    pub symbolic: f64,
    /// Numeric factorizations (all).
    pub numeric: f64,
    /// Triangular solves (all).
    pub solve: f64,
    /// Number of residual (+Jacobian) evaluations.
    pub n_assemblies: usize,
    /// Number of numeric factorizations.
    pub n_factorizations: usize,
}

/// Reusable magnetostatic solver on one mesh (see the module docs).
#[derive(Debug)]
pub struct MagnetostaticSolver {
    disc: Discretization,
    chol: Option<SparseCholesky>,
    values: Vec<f64>,
    /// Whether `chol` holds the factor of the (constant) matrix of a linear problem.
    linear_factor_valid: bool,
    /// Free DOF values of the last solution (warm start).
    last_free: Vec<f64>,
    timings: Timings,
}

impl MagnetostaticSolver {
    /// Validate and discretize `problem` on `mesh`.
    pub fn new(mesh: &Mesh2d, problem: &Problem) -> Result<MagnetostaticSolver, FemError> {
        let t = Instant::now();
        let disc = Discretization::new(mesh, problem)?;
        let nnz = disc.pattern().map_or(0, |p| p.nnz());
        let nf = disc.n_free();
        Ok(MagnetostaticSolver {
            disc,
            chol: None,
            values: vec![0.0; nnz],
            linear_factor_valid: false,
            last_free: vec![0.0; nf],
            timings: Timings {
                setup: t.elapsed().as_secs_f64(),
                ..Timings::default()
            },
        })
    }

    /// The discretization (space, DOF map, pattern).
    pub fn discretization(&self) -> &Discretization {
        &self.disc
    }

    /// Accumulated timings.
    pub fn timings(&self) -> &Timings {
        &self.timings
    }

    /// Change the current of circuit `name` (A); the next [`solve`](Self::solve) starts
    /// from the previous solution and, for linear problems, reuses the factorization.
    pub fn set_circuit_current(&mut self, name: &str, current: f64) -> Result<(), FemError> {
        self.disc.set_circuit_current(name, current)
    }

    fn eval(&mut self, u: &[f64], r: &mut [f64], matrix: bool) -> Result<(), FemError> {
        let t = Instant::now();
        let res = self
            .disc
            .evaluate(u, r, if matrix { Some(&mut self.values) } else { None });
        self.timings.assembly += t.elapsed().as_secs_f64();
        self.timings.n_assemblies += 1;
        res
    }

    fn factorize(&mut self, threads: usize) -> Result<(), FemError> {
        if self.chol.is_none() {
            let t = Instant::now();
            let pattern = self.disc.pattern().ok_or(FemError::NoFreeDofs)?;
            self.chol = Some(SparseCholesky::analyze(pattern, threads)?);
            self.timings.symbolic += t.elapsed().as_secs_f64();
        }
        let t = Instant::now();
        let chol = self.chol.as_mut().ok_or(FemError::NoFreeDofs)?;
        chol.factorize(&self.values)?;
        self.timings.numeric += t.elapsed().as_secs_f64();
        self.timings.n_factorizations += 1;
        Ok(())
    }

    /// Solve the problem (Newton–Raphson with line search; one step plus refinement for
    /// linear problems).
    pub fn solve(&mut self, opts: &SolveOptions) -> Result<Solution, FemError> {
        if !(opts.tolerance > 0.0 && opts.tolerance.is_finite()) || opts.max_iterations == 0 {
            return Err(FemError::InvalidOption(format!(
                "tolerance must be > 0 and max_iterations ≥ 1 (got {}, {})",
                opts.tolerance, opts.max_iterations
            )));
        }
        let nf = self.disc.n_free();
        let mut report = NewtonReport::default();
        if nf == 0 {
            report.converged = true;
            let u = self.disc.expand(&[]);
            return Ok(Solution::new(&self.disc, u, report, self.timings.clone()));
        }
        let linear = !self.disc.is_nonlinear();
        let mut r = vec![0.0; nf];
        // Reference norm: residual at the Dirichlet lift.
        let zero = vec![0.0; nf];
        let lift = self.disc.expand(&zero);
        let warm = self.last_free.iter().any(|&v| v != 0.0);
        let need_matrix = !(linear && self.linear_factor_valid);
        self.eval(&lift, &mut r, need_matrix && !warm)?;
        let ref_norm = norm(&r);
        report.reference_norm = ref_norm;
        if !ref_norm.is_finite() {
            return Err(FemError::NonFinite("initial residual".into()));
        }
        if ref_norm == 0.0 {
            report.converged = true;
            report.residual_history.push(0.0);
            self.last_free = zero;
            return Ok(Solution::new(
                &self.disc,
                lift,
                report,
                self.timings.clone(),
            ));
        }
        let mut free = if warm { self.last_free.clone() } else { zero };
        let mut u = self.disc.expand(&free);
        if warm {
            self.eval(&u, &mut r, need_matrix)?;
        }
        let mut rel = norm(&r) / ref_norm;
        report.residual_history.push(rel);
        let mut delta = vec![0.0; nf];
        let mut r_trial = vec![0.0; nf];
        let mut stalls = 0;
        while rel > opts.tolerance {
            if report.iterations >= opts.max_iterations {
                return Err(self.not_converged(report, opts));
            }
            if !(linear && self.linear_factor_valid) {
                self.factorize(opts.threads)?;
                self.linear_factor_valid = linear;
            }
            for i in 0..nf {
                delta[i] = -r[i];
            }
            let t = Instant::now();
            self.chol
                .as_mut()
                .ok_or(FemError::NoFreeDofs)?
                .solve_in_place(&mut delta)?;
            self.timings.solve += t.elapsed().as_secs_f64();
            report.iterations += 1;
            // Line search.
            let r_norm = rel * ref_norm;
            let mut alpha = 1.0;
            let mut best: Option<(f64, f64)> = None;
            let max_trials = if opts.line_search { 12 } else { 1 };
            let mut accepted = false;
            let matrix_next = !linear;
            for _ in 0..max_trials {
                let trial: Vec<f64> = free
                    .iter()
                    .zip(&delta)
                    .map(|(f, d)| f + alpha * d)
                    .collect();
                let ut = self.disc.expand(&trial);
                self.eval(&ut, &mut r_trial, matrix_next)?;
                let nt = norm(&r_trial);
                if !nt.is_finite() {
                    return Err(FemError::NonFinite("residual during line search".into()));
                }
                if best.is_none_or(|(_, bn)| nt < bn) {
                    best = Some((alpha, nt));
                }
                if nt <= (1.0 - 1e-4 * alpha) * r_norm || nt / ref_norm <= opts.tolerance {
                    free = trial;
                    u = ut;
                    std::mem::swap(&mut r, &mut r_trial);
                    rel = nt / ref_norm;
                    accepted = true;
                    stalls = 0;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                // No sufficient decrease: take the best trial if it decreased at all.
                let (a, bn) = best.unwrap_or((1.0, f64::INFINITY));
                stalls += 1;
                if bn >= r_norm || stalls >= 3 {
                    report.residual_history.push(bn / ref_norm);
                    report.step_lengths.push(a);
                    return Err(self.not_converged(report, opts));
                }
                alpha = a;
                free = free.iter().zip(&delta).map(|(f, d)| f + a * d).collect();
                u = self.disc.expand(&free);
                self.eval(&u, &mut r, matrix_next)?;
                rel = norm(&r) / ref_norm;
            }
            report.residual_history.push(rel);
            report.step_lengths.push(alpha);
        }
        report.converged = true;
        self.last_free = free;
        Ok(Solution::new(&self.disc, u, report, self.timings.clone()))
    }

    fn not_converged(&self, report: NewtonReport, opts: &SolveOptions) -> FemError {
        FemError::NotConverged {
            iterations: report.iterations,
            residual: report.residual_history.last().copied().unwrap_or(f64::NAN),
            tolerance: opts.tolerance,
            history: report.residual_history,
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Discretize and solve `problem` on `mesh` in one call.
pub fn solve(mesh: &Mesh2d, problem: &Problem, opts: &SolveOptions) -> Result<Solution, FemError> {
    MagnetostaticSolver::new(mesh, problem)?.solve(opts)
}

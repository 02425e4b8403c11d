//! Solvers: a convenient [`solve`] and the reusable [`MagnetostaticSolver`] (symbolic
//! Cholesky analysis once, numeric refactorization per Newton step, warm starts across
//! solves with changed circuit currents).
//!
//! All problems go through one damped Newton–Raphson loop on the free DOFs:
//! `J(u_k) δ = −R(u_k)`, `u_{k+1} = u_k + α δ`, with α from a line search (default: the
//! minimiser of the convex magnetic energy functional along δ, see [`LineSearch`]). The
//! residual `R` is the gradient of `Π(u) = ∫ [w(B) − H_c m̂·B − J A] dV`, which is convex
//! for monotone B–H curves. The convergence measure is the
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

/// Line-search strategy of the Newton iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineSearch {
    /// Full Newton steps.
    None,
    /// Armijo backtracking on the residual norm (α = 1, ½, ¼, …).
    Backtracking,
    /// Minimise the convex energy functional along the Newton direction (root of
    /// `R(u + αδ)·δ` by regula falsi; α = 1 accepted when `|R(u+δ)·δ| ≤ ½|R(u)·δ|`). The
    /// functional is convex because the B–H curves are monotone, so this is globally
    /// convergent.
    Energy,
}

/// Options of the nonlinear/linear solve.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveOptions {
    /// Relative residual to reach (see the module docs). Default 1e-10.
    pub tolerance: f64,
    /// Maximum Newton iterations. Default 50.
    pub max_iterations: usize,
    /// Line-search strategy (default [`LineSearch::Energy`]).
    pub line_search: LineSearch,
    /// Threads for the factorization (0 = rayon pool, 1 = sequential). Default 0.
    pub threads: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            tolerance: 1e-10,
            max_iterations: 50,
            line_search: LineSearch::Energy,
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
            let matrix_next = !linear;
            let step = match opts.line_search {
                LineSearch::Energy if !linear => {
                    self.energy_line_search(&free, &delta, &r, &mut r_trial, opts)?
                }
                LineSearch::None | LineSearch::Energy => {
                    let trial = axpy(&free, 1.0, &delta);
                    let ut = self.disc.expand(&trial);
                    self.eval(&ut, &mut r_trial, matrix_next)?;
                    Step {
                        alpha: 1.0,
                        free: trial,
                        u: ut,
                        matrix_done: true,
                    }
                }
                LineSearch::Backtracking => {
                    match self.backtracking(&free, &delta, r_norm, ref_norm, &mut r_trial, opts)? {
                        Some(st) => {
                            stalls = 0;
                            st
                        }
                        None => {
                            stalls += 1;
                            if stalls >= 3 {
                                return Err(self.not_converged(report, opts));
                            }
                            // No sufficient decrease: take a small step and go on.
                            let trial = axpy(&free, 1.0 / 4096.0, &delta);
                            let ut = self.disc.expand(&trial);
                            self.eval(&ut, &mut r_trial, matrix_next)?;
                            Step {
                                alpha: 1.0 / 4096.0,
                                free: trial,
                                u: ut,
                                matrix_done: true,
                            }
                        }
                    }
                }
            };
            if step.alpha < 1e-8 {
                report.residual_history.push(norm(&r_trial) / ref_norm);
                report.step_lengths.push(step.alpha);
                return Err(self.not_converged(report, opts));
            }
            let alpha = step.alpha;
            free = step.free;
            u = step.u;
            std::mem::swap(&mut r, &mut r_trial);
            if matrix_next && !step.matrix_done {
                self.eval(&u, &mut r, true)?;
            }
            rel = norm(&r) / ref_norm;
            if !rel.is_finite() {
                return Err(FemError::NonFinite("residual after a Newton step".into()));
            }
            report.residual_history.push(rel);
            report.step_lengths.push(alpha);
        }
        report.converged = true;
        self.last_free = free;
        Ok(Solution::new(&self.disc, u, report, self.timings.clone()))
    }

    /// Step length minimising the (convex) magnetic energy functional `Π(u + αδ)` along
    /// the Newton direction: root of `g(α) = R(u + αδ)·δ` (g(0) < 0, g increasing) by the
    /// Illinois variant of regula falsi, accepted as soon as `|g(α)| ≤ ½|g(0)|`
    /// (α = 1 is tried first and accepted in the quadratic phase). On return `r_trial` holds
    /// the residual at the accepted point.
    fn energy_line_search(
        &mut self,
        free: &[f64],
        delta: &[f64],
        r: &[f64],
        r_trial: &mut [f64],
        _opts: &SolveOptions,
    ) -> Result<Step, FemError> {
        let g0 = dot(r, delta);
        let trial = axpy(free, 1.0, delta);
        let ut = self.disc.expand(&trial);
        self.eval(&ut, r_trial, true)?;
        let g1 = dot(r_trial, delta);
        if g0.is_nan() || g0 >= 0.0 || g1 <= 0.5 * g0.abs() {
            // Not a descent direction numerically (round-off level) or α = 1 acceptable.
            return Ok(Step {
                alpha: 1.0,
                free: trial,
                u: ut,
                matrix_done: true,
            });
        }
        let (mut a, mut ga, mut b, mut gb) = (0.0, g0, 1.0, g1);
        let mut side = 0i32;
        let mut best = (1.0, g1.abs());
        for _ in 0..30 {
            let alpha = (a * gb - b * ga) / (gb - ga);
            let trial = axpy(free, alpha, delta);
            let ut = self.disc.expand(&trial);
            self.eval(&ut, r_trial, false)?;
            let g = dot(r_trial, delta);
            if !g.is_finite() {
                return Err(FemError::NonFinite("residual during line search".into()));
            }
            if g.abs() < best.1 {
                best = (alpha, g.abs());
            }
            if g.abs() <= 0.5 * g0.abs() {
                return Ok(Step {
                    alpha,
                    free: trial,
                    u: ut,
                    matrix_done: false,
                });
            }
            if g < 0.0 {
                a = alpha;
                ga = g;
                if side == -1 {
                    gb *= 0.5;
                }
                side = -1;
            } else {
                b = alpha;
                gb = g;
                if side == 1 {
                    ga *= 0.5;
                }
                side = 1;
            }
        }
        let alpha = best.0;
        let trial = axpy(free, alpha, delta);
        let ut = self.disc.expand(&trial);
        self.eval(&ut, r_trial, false)?;
        Ok(Step {
            alpha,
            free: trial,
            u: ut,
            matrix_done: false,
        })
    }

    /// Armijo backtracking on the residual norm (α = 1, ½, ¼, … ≥ 2⁻¹¹); `None` if no
    /// trial decreased `‖R‖` sufficiently.
    fn backtracking(
        &mut self,
        free: &[f64],
        delta: &[f64],
        r_norm: f64,
        ref_norm: f64,
        r_trial: &mut [f64],
        opts: &SolveOptions,
    ) -> Result<Option<Step>, FemError> {
        let mut alpha = 1.0;
        let matrix = self.disc.is_nonlinear();
        for _ in 0..12 {
            let trial = axpy(free, alpha, delta);
            let ut = self.disc.expand(&trial);
            self.eval(&ut, r_trial, matrix)?;
            let nt = norm(r_trial);
            if !nt.is_finite() {
                return Err(FemError::NonFinite("residual during line search".into()));
            }
            if nt <= (1.0 - 1e-4 * alpha) * r_norm || nt / ref_norm <= opts.tolerance {
                return Ok(Some(Step {
                    alpha,
                    free: trial,
                    u: ut,
                    matrix_done: true,
                }));
            }
            alpha *= 0.5;
        }
        Ok(None)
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

/// An accepted Newton step.
struct Step {
    alpha: f64,
    free: Vec<f64>,
    u: Vec<f64>,
    /// Whether the Jacobian was assembled at `u` by the last evaluation.
    matrix_done: bool,
}

fn axpy(x: &[f64], a: f64, y: &[f64]) -> Vec<f64> {
    x.iter().zip(y).map(|(p, q)| p + a * q).collect()
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(p, q)| p * q).sum()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Discretize and solve `problem` on `mesh` in one call.
pub fn solve(mesh: &Mesh2d, problem: &Problem, opts: &SolveOptions) -> Result<Solution, FemError> {
    MagnetostaticSolver::new(mesh, problem)?.solve(opts)
}

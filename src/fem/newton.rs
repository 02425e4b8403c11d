//! The damped Newton–Raphson driver shared by the 2-D and 3-D magnetostatic solvers.
//!
//! All problems go through one loop on the free DOFs:
//! `J(u_k) δ = −R(u_k)`, `u_{k+1} = u_k + α δ`, with α from a line search (default: the
//! minimiser of the convex energy functional along δ, see [`LineSearch`]). `R` is the
//! gradient of a convex functional (magnetic energy for vector potentials, co-energy for the
//! scalar potential), convex for monotone B–H curves. The convergence measure is the
//! **relative residual** `‖R(u_k)‖₂ / ‖R(u_D)‖₂`, where `u_D` is the Dirichlet lift (free DOFs
//! zero): the norm of all sources (currents, magnets, applied fields, boundary data) as seen
//! by the free equations. For linear problems the Jacobian is factorized once and further
//! steps (and further solves with changed sources) are iterative refinement with the same
//! factor. Not reaching the tolerance within `max_iterations` (or stagnating) is an error
//! ([`FemError::NotConverged`]) carrying the residual history.

use super::amg::{Amg, AmgOptions};
use super::csr::CsrMatrix;
use super::error::FemError;
use super::krylov::{dot, norm, pcg};
use super::sparse::{CscPattern, Ordering, SparseCholesky};
use std::time::Instant;

/// A discretized problem the Newton driver can solve: residual and Jacobian on the free DOFs.
pub trait NewtonSystem {
    /// Number of free (unknown) DOFs.
    fn n_free(&self) -> usize;
    /// Whether the Jacobian depends on the solution (nonlinear materials).
    fn is_nonlinear(&self) -> bool;
    /// Sparsity pattern of the Jacobian on the free DOFs (upper triangle, CSC).
    fn pattern(&self) -> Option<&CscPattern>;
    /// Whether [`LinearSolver::Auto`] should solve the Newton systems of this (nonlinear)
    /// problem by PCG preconditioned with a stale Cholesky factor instead of refactorizing
    /// every step: true where a factorization costs much more than a triangular solve (3-D
    /// fill-in). Default false.
    fn prefers_stale_factor(&self) -> bool {
        false
    }
    /// Free DOFs above which [`LinearSolver::Auto`] solves by multigrid-preconditioned CG
    /// ([`LinearSolver::Multigrid`]) instead of a sparse Cholesky factorization. Default:
    /// never.
    fn iterative_above(&self) -> usize {
        usize::MAX
    }
    /// The first multigrid prolongator of this space on the free DOFs — for P2, the
    /// interpolation of P1 on the same mesh ([`super::amg::p1_in_p2_prolongation`]); `None`
    /// lets algebraic aggregation start on the system itself (P1). Default `None`.
    fn coarse_prolongation(&self) -> Result<Option<CsrMatrix>, FemError> {
        Ok(None)
    }
    /// Multigrid settings for this kind of system (default [`AmgOptions::default`]).
    fn multigrid_options(&self) -> AmgOptions {
        AmgOptions::default()
    }
    /// Full DOF vector from the free values (Dirichlet values filled in).
    fn expand(&self, free: &[f64]) -> Vec<f64>;
    /// Residual on the free DOFs at the full DOF vector `u` and, when `values` is given, the
    /// Jacobian values on [`pattern`](Self::pattern).
    fn evaluate(
        &self,
        u: &[f64],
        residual: &mut [f64],
        values: Option<&mut [f64]>,
    ) -> Result<(), FemError>;
}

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

/// How the Newton systems `J δ = −R` of a nonlinear problem are solved (linear problems are
/// always factorized once and solved directly).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearSolver {
    /// [`StalePcg`](Self::StalePcg) with its default settings for systems that
    /// [prefer it](NewtonSystem::prefers_stale_factor), [`Direct`](Self::Direct) otherwise.
    Auto,
    /// A numeric Cholesky factorization of every Jacobian, then a direct solve.
    Direct,
    /// Inexact Newton: preconditioned conjugate gradients on `J δ = −R` with the Cholesky
    /// factor of an earlier Jacobian (earlier Newton step or earlier solve, e.g. the
    /// neighbouring angle of a sweep) as the preconditioner, stopped at the Eisenstat–Walker
    /// type forcing term `‖J δ + R‖ ≤ η ‖R‖`, `η = min(0.1, max(‖R‖_rel^½, ½ tol/‖R‖_rel))`
    /// (superlinear convergence; S. C. Eisenstat, H. F. Walker, SIAM J. Sci. Comput. 17
    /// (1996) 16). The current Jacobian is factorized instead when there is no factor yet,
    /// when PCG has not converged within `max_iterations`, and before the next system after
    /// a PCG solve that needed more than `refactor_above` iterations.
    StalePcg {
        /// PCG iterations before giving up and refactorizing (≥ 1).
        max_iterations: usize,
        /// PCG iterations above which the factor is renewed at the next Newton step.
        refactor_above: usize,
    },
    /// Conjugate gradients preconditioned by one multigrid V-cycle per iteration
    /// ([`super::amg`]: smoothed aggregation, with a P1 level first for P2), for linear
    /// problems and every Newton system; memory grows linearly with the unknowns. The
    /// hierarchy is built once and its coarse operators recomputed for each new Jacobian.
    /// Linear systems are solved to half the Newton tolerance, Newton systems to the forcing
    /// term of [`StalePcg`](Self::StalePcg). Not converging within `max_iterations` is an
    /// error ([`FemError::IterativeNotConverged`]).
    Multigrid {
        /// CG iterations per system (≥ 1).
        max_iterations: usize,
    },
}

impl LinearSolver {
    /// [`StalePcg`](Self::StalePcg) with 40 / 12 iterations (a triangular-solve pair of the
    /// motor's 3-D factor costs about 1/30 of a factorization, see validation/performance.md#newton-start-and-tolerance-the-stale-factor-pcg-study).
    pub const STALE_PCG_DEFAULT: LinearSolver = LinearSolver::StalePcg {
        max_iterations: 40,
        refactor_above: 12,
    };

    /// [`Multigrid`](Self::Multigrid) with 500 iterations per system.
    pub const MULTIGRID_DEFAULT: LinearSolver = LinearSolver::Multigrid {
        max_iterations: 500,
    };

    /// Short name for reports: `auto`, `direct`, `stale-factor-pcg`, `multigrid-pcg`.
    pub fn name(&self) -> &'static str {
        match self {
            LinearSolver::Auto => "auto",
            LinearSolver::Direct => "direct",
            LinearSolver::StalePcg { .. } => "stale-factor-pcg",
            LinearSolver::Multigrid { .. } => "multigrid-pcg",
        }
    }

    /// Parse a user's choice: `auto`, `direct` or `multigrid` (defaults of each). Errors
    /// name the valid values.
    pub fn from_name(name: &str) -> Result<LinearSolver, FemError> {
        match name {
            "auto" => Ok(LinearSolver::Auto),
            "direct" => Ok(LinearSolver::Direct),
            "multigrid" => Ok(LinearSolver::MULTIGRID_DEFAULT),
            other => Err(FemError::InvalidOption(format!(
                "linear solver '{other}': expected auto, direct or multigrid"
            ))),
        }
    }

    /// The solver [`Auto`](Self::Auto) (or a forced choice) resolves to for `sys`:
    /// multigrid above [`NewtonSystem::iterative_above`] free DOFs, the stale factor for
    /// nonlinear systems that prefer it, a direct factorization otherwise. A stale factor
    /// asked for a linear problem is the direct solve (there is only one matrix).
    pub fn resolve<S: NewtonSystem>(self, sys: &S) -> LinearSolver {
        let linear = !sys.is_nonlinear();
        match self {
            LinearSolver::Auto if sys.n_free() > sys.iterative_above() => {
                LinearSolver::MULTIGRID_DEFAULT
            }
            LinearSolver::Auto if !linear && sys.prefers_stale_factor() => {
                LinearSolver::STALE_PCG_DEFAULT
            }
            LinearSolver::Auto => LinearSolver::Direct,
            LinearSolver::StalePcg { .. } if linear => LinearSolver::Direct,
            other => other,
        }
    }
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
    /// Linear solver of the Newton systems (default [`LinearSolver::Auto`]).
    pub linear_solver: LinearSolver,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            tolerance: 1e-10,
            max_iterations: 50,
            line_search: LineSearch::Energy,
            threads: 0,
            linear_solver: LinearSolver::Auto,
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
    /// Numeric factorizations done in this solve.
    pub factorizations: usize,
    /// PCG iterations of this solve (0 with direct solves).
    pub pcg_iterations: usize,
    /// The linear solver that ran ([`LinearSolver::resolve`] of the requested one).
    pub linear_solver: Option<LinearSolver>,
    /// `‖J δ + R‖ / ‖R‖` reached by each iterative (PCG) system solve, in order.
    pub linear_residuals: Vec<f64>,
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
    /// Number of PCG iterations (one preconditioner solve and one matrix product each).
    pub n_pcg_iterations: usize,
    /// Multigrid hierarchy set-up and refreshes (all).
    pub preconditioner: f64,
    /// Number of multigrid set-ups and refreshes.
    pub n_preconditioner_setups: usize,
}

/// Newton state kept between solves on one discretization: the symbolic (and for linear
/// problems the numeric) Cholesky factor, the Jacobian values, the last solution (warm
/// start) and the accumulated timings.
#[derive(Debug)]
pub struct NewtonState {
    chol: Option<SparseCholesky>,
    amg: Option<Amg>,
    values: Vec<f64>,
    /// Whether `chol` holds the factor of the (constant) matrix of a linear problem.
    linear_factor_valid: bool,
    /// Whether the next nonlinear system must be factorized (last PCG solve was slow).
    refactor_next: bool,
    /// Free DOF values of the last solution (warm start).
    last_free: Vec<f64>,
    timings: Timings,
}

impl NewtonState {
    /// Fresh state for `sys`; `setup_seconds` is recorded as [`Timings::setup`].
    pub fn new<S: NewtonSystem>(sys: &S, setup_seconds: f64) -> NewtonState {
        NewtonState {
            chol: None,
            amg: None,
            values: vec![0.0; sys.pattern().map_or(0, |p| p.nnz())],
            linear_factor_valid: false,
            refactor_next: false,
            last_free: vec![0.0; sys.n_free()],
            timings: Timings {
                setup: setup_seconds,
                ..Timings::default()
            },
        }
    }

    /// Accumulated timings.
    pub fn timings(&self) -> &Timings {
        &self.timings
    }

    /// Start the next run from `free` (free DOF values, e.g. a coarser mesh's solution
    /// interpolated); errors if its length is not the number of free DOFs or a value is not
    /// finite.
    pub fn set_start(&mut self, free: Vec<f64>) -> Result<(), FemError> {
        if free.len() != self.last_free.len() {
            return Err(FemError::InvalidOption(format!(
                "initial guess of {} free DOFs for a system of {}",
                free.len(),
                self.last_free.len()
            )));
        }
        if free.iter().any(|v| !v.is_finite()) {
            return Err(FemError::NonFinite("initial guess".into()));
        }
        self.last_free = free;
        Ok(())
    }

    /// Free DOF values the next run starts from: the last solution, or what
    /// [`set_start`](Self::set_start) put there.
    pub fn start(&self) -> &[f64] {
        &self.last_free
    }

    /// Forget the numeric factor of a linear problem (its matrix changed).
    pub fn invalidate_factor(&mut self) {
        self.linear_factor_valid = false;
    }

    fn eval<S: NewtonSystem>(
        &mut self,
        sys: &S,
        u: &[f64],
        r: &mut [f64],
        matrix: bool,
    ) -> Result<(), FemError> {
        let t = Instant::now();
        let res = sys.evaluate(u, r, if matrix { Some(&mut self.values) } else { None });
        self.timings.assembly += t.elapsed().as_secs_f64();
        self.timings.n_assemblies += 1;
        res
    }

    fn factorize<S: NewtonSystem>(&mut self, sys: &S, threads: usize) -> Result<(), FemError> {
        if self.chol.is_none() {
            let t = Instant::now();
            let pattern = sys.pattern().ok_or(FemError::NoFreeDofs)?;
            self.chol = Some(SparseCholesky::analyze_with(
                pattern,
                threads,
                Ordering::Auto,
            )?);
            self.timings.symbolic += t.elapsed().as_secs_f64();
        }
        let t = Instant::now();
        let chol = self.chol.as_mut().ok_or(FemError::NoFreeDofs)?;
        chol.factorize(&self.values)?;
        self.timings.numeric += t.elapsed().as_secs_f64();
        self.timings.n_factorizations += 1;
        Ok(())
    }

    /// Build the multigrid hierarchy of the current Jacobian values, or refresh it.
    fn setup_multigrid<S: NewtonSystem>(
        &mut self,
        sys: &S,
        threads: usize,
    ) -> Result<(), FemError> {
        let t = Instant::now();
        match &mut self.amg {
            Some(amg) => amg.refresh(&self.values)?,
            None => {
                let pattern = sys.pattern().ok_or(FemError::NoFreeDofs)?;
                let opts = AmgOptions {
                    threads,
                    ..sys.multigrid_options()
                };
                self.amg = Some(Amg::new(
                    pattern,
                    &self.values,
                    sys.coarse_prolongation()?,
                    opts,
                )?);
            }
        }
        self.timings.preconditioner += t.elapsed().as_secs_f64();
        self.timings.n_preconditioner_setups += 1;
        Ok(())
    }

    /// The multigrid hierarchy, once a multigrid solve has set it up.
    pub fn multigrid(&self) -> Option<&Amg> {
        self.amg.as_ref()
    }

    /// Multigrid-PCG solve of `J δ = −r` to `‖J δ + r‖ ≤ η ‖r‖`. Linear problems set the
    /// hierarchy up once; every Newton system refreshes it for the current Jacobian (a stale
    /// hierarchy as preconditioner of later Jacobians needed more CG iterations than the
    /// refresh saves on the saturating motors, validation/performance.md#fem-solvers-multigrid-superposition-ordering).
    fn multigrid_solve<S: NewtonSystem>(
        &mut self,
        sys: &S,
        (r, delta): (&[f64], &mut [f64]),
        (eta, max_iterations, threads): (f64, usize, usize),
        report: &mut NewtonReport,
    ) -> Result<(), FemError> {
        let linear = !sys.is_nonlinear();
        if !(linear && self.linear_factor_valid) {
            self.setup_multigrid(sys, threads)?;
            self.linear_factor_valid = linear;
        }
        let amg = self.amg.as_mut().ok_or(FemError::NoFreeDofs)?;
        let b: Vec<f64> = r.iter().map(|v| -v).collect();
        let r_norm = norm(r);
        delta.iter_mut().for_each(|v| *v = 0.0);
        let t = Instant::now();
        let o = amg.pcg(&b, delta, eta * r_norm, max_iterations)?;
        self.timings.solve += t.elapsed().as_secs_f64();
        self.timings.n_pcg_iterations += o.iterations;
        report.pcg_iterations += o.iterations;
        let reached = o.residual_norm / r_norm;
        report.linear_residuals.push(reached);
        if !o.converged {
            return Err(FemError::IterativeNotConverged {
                preconditioner: "multigrid",
                newton_step: report.iterations + 1,
                iterations: o.iterations,
                residual: reached,
                target: eta,
                breakdown: o.breakdown,
            });
        }
        Ok(())
    }

    /// Run the Newton iteration on `sys` from the last solution (warm start) or from the
    /// Dirichlet lift; returns the full DOF vector and the convergence record.
    pub fn run<S: NewtonSystem>(
        &mut self,
        sys: &S,
        opts: &SolveOptions,
    ) -> Result<(Vec<f64>, NewtonReport), FemError> {
        if !(opts.tolerance > 0.0 && opts.tolerance.is_finite()) || opts.max_iterations == 0 {
            return Err(FemError::InvalidOption(format!(
                "tolerance must be > 0 and max_iterations ≥ 1 (got {}, {})",
                opts.tolerance, opts.max_iterations
            )));
        }
        let nf = sys.n_free();
        let method = opts.linear_solver.resolve(sys);
        if let LinearSolver::Multigrid { max_iterations: 0 }
        | LinearSolver::StalePcg {
            max_iterations: 0, ..
        } = method
        {
            return Err(FemError::InvalidOption(format!(
                "{}: max_iterations must be ≥ 1",
                method.name()
            )));
        }
        let mut report = NewtonReport {
            linear_solver: Some(method),
            ..NewtonReport::default()
        };
        if nf == 0 {
            report.converged = true;
            return Ok((sys.expand(&[]), report));
        }
        let linear = !sys.is_nonlinear();
        let mut r = vec![0.0; nf];
        // Reference norm: residual at the Dirichlet lift.
        let zero = vec![0.0; nf];
        let lift = sys.expand(&zero);
        let warm = self.last_free.iter().any(|&v| v != 0.0);
        let need_matrix = !(linear && self.linear_factor_valid);
        self.eval(sys, &lift, &mut r, need_matrix && !warm)?;
        let ref_norm = norm(&r);
        report.reference_norm = ref_norm;
        if !ref_norm.is_finite() {
            return Err(FemError::NonFinite("initial residual".into()));
        }
        if ref_norm == 0.0 {
            report.converged = true;
            report.residual_history.push(0.0);
            self.last_free = zero;
            return Ok((lift, report));
        }
        let mut free = if warm { self.last_free.clone() } else { zero };
        let mut u = sys.expand(&free);
        if warm {
            self.eval(sys, &u, &mut r, need_matrix)?;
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
            // Eisenstat–Walker forcing term for Newton systems; linear systems to ½ tol.
            let eta = if linear {
                (0.5 * opts.tolerance / rel).min(0.5)
            } else {
                rel.sqrt().max(0.5 * opts.tolerance / rel).min(0.1)
            };
            let solved = match method {
                LinearSolver::Multigrid { max_iterations } => {
                    self.multigrid_solve(
                        sys,
                        (&r, &mut delta),
                        (eta, max_iterations, opts.threads),
                        &mut report,
                    )?;
                    true
                }
                LinearSolver::StalePcg {
                    max_iterations,
                    refactor_above,
                } if self.chol.is_some() && !self.refactor_next => {
                    let t = Instant::now();
                    let its = self.pcg(sys, &r, &mut delta, eta, max_iterations)?;
                    self.timings.solve += t.elapsed().as_secs_f64();
                    if let Some(k) = its {
                        report.pcg_iterations += k;
                        self.refactor_next = k > refactor_above;
                    }
                    its.is_some()
                }
                _ => false,
            };
            if !solved {
                if !(linear && self.linear_factor_valid) {
                    self.factorize(sys, opts.threads)?;
                    report.factorizations += 1;
                    self.linear_factor_valid = linear;
                    self.refactor_next = false;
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
            }
            report.iterations += 1;
            // Line search.
            let r_norm = rel * ref_norm;
            let matrix_next = !linear;
            let step = match opts.line_search {
                LineSearch::Energy if !linear => {
                    self.energy_line_search(sys, &free, &delta, &r, &mut r_trial, opts)?
                }
                LineSearch::None | LineSearch::Energy => {
                    let trial = axpy(&free, 1.0, &delta);
                    let ut = sys.expand(&trial);
                    self.eval(sys, &ut, &mut r_trial, matrix_next)?;
                    Step {
                        alpha: 1.0,
                        free: trial,
                        u: ut,
                        matrix_done: true,
                    }
                }
                LineSearch::Backtracking => {
                    match self.backtracking(
                        sys,
                        &free,
                        &delta,
                        (r_norm, ref_norm),
                        &mut r_trial,
                        opts,
                    )? {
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
                            let ut = sys.expand(&trial);
                            self.eval(sys, &ut, &mut r_trial, matrix_next)?;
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
                self.eval(sys, &u, &mut r, true)?;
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
        Ok((u, report))
    }

    /// Preconditioned CG on `J δ = −r` (J = the current Jacobian values on the pattern, the
    /// preconditioner the current, possibly stale, Cholesky factor) from δ = 0, stopped at
    /// `‖J δ + r‖ ≤ η ‖r‖`. Every iterate from 0 is a descent direction of the energy for SPD
    /// J, so the line search applies unchanged. `None` when not converged within `max_it`
    /// (or on a non-positive curvature, i.e. round-off trouble): the caller refactorizes.
    fn pcg<S: NewtonSystem>(
        &mut self,
        sys: &S,
        r: &[f64],
        delta: &mut [f64],
        eta: f64,
        max_it: usize,
    ) -> Result<Option<usize>, FemError> {
        let pattern = sys.pattern().ok_or(FemError::NoFreeDofs)?;
        let chol = self.chol.as_mut().ok_or(FemError::NoFreeDofs)?;
        let values = &self.values;
        let b: Vec<f64> = r.iter().map(|v| -v).collect();
        delta.iter_mut().for_each(|v| *v = 0.0);
        let o = pcg(
            |u: &[f64], out: &mut [f64]| pattern.sym_matvec(values, u, out),
            |res: &[f64], z: &mut [f64]| {
                z.copy_from_slice(res);
                chol.solve_in_place(z)
            },
            &b,
            delta,
            eta * norm(&b),
            max_it,
        )?;
        self.timings.n_pcg_iterations += o.iterations;
        Ok(o.converged.then_some(o.iterations))
    }

    /// Step length minimising the (convex) magnetic energy functional `Π(u + αδ)` along
    /// the Newton direction: root of `g(α) = R(u + αδ)·δ` (g(0) < 0, g increasing) by the
    /// Illinois variant of regula falsi, accepted as soon as `|g(α)| ≤ ½|g(0)|`
    /// (α = 1 is tried first and accepted in the quadratic phase). On return `r_trial` holds
    /// the residual at the accepted point.
    fn energy_line_search<S: NewtonSystem>(
        &mut self,
        sys: &S,
        free: &[f64],
        delta: &[f64],
        r: &[f64],
        r_trial: &mut [f64],
        _opts: &SolveOptions,
    ) -> Result<Step, FemError> {
        let g0 = dot(r, delta);
        let trial = axpy(free, 1.0, delta);
        let ut = sys.expand(&trial);
        self.eval(sys, &ut, r_trial, true)?;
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
            let ut = sys.expand(&trial);
            self.eval(sys, &ut, r_trial, false)?;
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
        let ut = sys.expand(&trial);
        self.eval(sys, &ut, r_trial, false)?;
        Ok(Step {
            alpha,
            free: trial,
            u: ut,
            matrix_done: false,
        })
    }

    /// Armijo backtracking on the residual norm (α = 1, ½, ¼, … ≥ 2⁻¹¹); `None` if no
    /// trial decreased `‖R‖` sufficiently.
    fn backtracking<S: NewtonSystem>(
        &mut self,
        sys: &S,
        free: &[f64],
        delta: &[f64],
        (r_norm, ref_norm): (f64, f64),
        r_trial: &mut [f64],
        opts: &SolveOptions,
    ) -> Result<Option<Step>, FemError> {
        let mut alpha = 1.0;
        let matrix = sys.is_nonlinear();
        for _ in 0..12 {
            let trial = axpy(free, alpha, delta);
            let ut = sys.expand(&trial);
            self.eval(sys, &ut, r_trial, matrix)?;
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

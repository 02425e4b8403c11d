//! Solvers of the 2-D problems: a convenient [`solve`] and the reusable
//! [`MagnetostaticSolver`] (symbolic Cholesky analysis once, numeric refactorization per
//! Newton step, warm starts across solves with changed circuit currents). The Newton loop is
//! [`super::newton`].

use super::assembly::Discretization;
use super::error::FemError;
use super::newton::{NewtonState, NewtonSystem, SolveOptions};
use super::post::Solution;
use super::problem::Problem;
use super::sparse::CscPattern;
use crate::mesh::Mesh2d;
use std::time::Instant;

pub use super::newton::{LineSearch, NewtonReport, Timings};

/// Reusable magnetostatic solver on one mesh (see the module docs).
#[derive(Debug)]
pub struct MagnetostaticSolver {
    disc: Discretization,
    state: NewtonState,
}

impl MagnetostaticSolver {
    /// Validate and discretize `problem` on `mesh`.
    pub fn new(mesh: &Mesh2d, problem: &Problem) -> Result<MagnetostaticSolver, FemError> {
        let t = Instant::now();
        let disc = Discretization::new(mesh, problem)?;
        let state = NewtonState::new(&disc, t.elapsed().as_secs_f64());
        Ok(MagnetostaticSolver { disc, state })
    }

    /// The discretization (space, DOF map, pattern).
    pub fn discretization(&self) -> &Discretization {
        &self.disc
    }

    /// Accumulated timings.
    pub fn timings(&self) -> &Timings {
        self.state.timings()
    }

    /// Change the current of circuit `name` (A); the next [`solve`](Self::solve) starts
    /// from the previous solution and, for linear problems, reuses the factorization.
    pub fn set_circuit_current(&mut self, name: &str, current: f64) -> Result<(), FemError> {
        self.disc.set_circuit_current(name, current)
    }

    /// Solve the problem (Newton–Raphson with line search; one step plus refinement for
    /// linear problems).
    pub fn solve(&mut self, opts: &SolveOptions) -> Result<Solution, FemError> {
        let (u, report) = self.state.run(&self.disc, opts)?;
        Ok(Solution::new(
            &self.disc,
            u,
            report,
            self.state.timings().clone(),
        ))
    }
}

impl NewtonSystem for Discretization {
    fn n_free(&self) -> usize {
        Discretization::n_free(self)
    }
    fn is_nonlinear(&self) -> bool {
        Discretization::is_nonlinear(self)
    }
    fn pattern(&self) -> Option<&CscPattern> {
        Discretization::pattern(self)
    }
    fn expand(&self, free: &[f64]) -> Vec<f64> {
        Discretization::expand(self, free)
    }
    fn evaluate(
        &self,
        u: &[f64],
        residual: &mut [f64],
        values: Option<&mut [f64]>,
    ) -> Result<(), FemError> {
        Discretization::evaluate(self, u, residual, values)
    }
}

/// Discretize and solve `problem` on `mesh` in one call.
pub fn solve(mesh: &Mesh2d, problem: &Problem, opts: &SolveOptions) -> Result<Solution, FemError> {
    MagnetostaticSolver::new(mesh, problem)?.solve(opts)
}

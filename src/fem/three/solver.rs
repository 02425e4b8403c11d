//! The reusable 3-D scalar-potential solver: discretization and symbolic Cholesky once,
//! numeric factorization per Newton step (nonlinear) or once (linear), warm starts, and a
//! changeable applied field for sweeps (rotate the field, keep the mesh).

use super::assembly::ScalarDiscretization;
use super::problem::ScalarProblem;
use super::solution::ScalarSolution;
use crate::fem::amg::Amg;
use crate::fem::error::FemError;
use crate::fem::newton::{NewtonState, SolveOptions, Timings};
use crate::mesh::Mesh3d;
use std::time::Instant;

/// Reusable solver of one [`ScalarProblem`] on one mesh.
#[derive(Debug)]
pub struct ScalarPotentialSolver {
    disc: ScalarDiscretization,
    state: NewtonState,
}

impl ScalarPotentialSolver {
    /// Validate and discretize `problem` on `mesh`.
    pub fn new(mesh: &Mesh3d, problem: &ScalarProblem) -> Result<ScalarPotentialSolver, FemError> {
        let t = Instant::now();
        let disc = ScalarDiscretization::new(mesh, problem)?;
        let state = NewtonState::new(&disc, t.elapsed().as_secs_f64());
        Ok(ScalarPotentialSolver { disc, state })
    }

    /// The discretization.
    pub fn discretization(&self) -> &ScalarDiscretization {
        &self.disc
    }

    /// Accumulated timings.
    pub fn timings(&self) -> &Timings {
        self.state.timings()
    }

    /// The multigrid hierarchy, once a multigrid-preconditioned solve has built it.
    pub fn multigrid(&self) -> Option<&Amg> {
        self.state.multigrid()
    }

    /// Change the uniform applied field (T); the next solve warm-starts from the last
    /// solution as it is (for linear problems it reuses the numeric factorization). Keeping
    /// ψ unchanged leaves the iron's state right and puts the whole change of the field into
    /// the far-field boundary load, which the first Newton step absorbs almost linearly; the
    /// alternative `ψ − ΔH_a·x` (applied part replaced) imposes ΔH_a inside the saturated
    /// cover and needed damped steps: 11–15 instead of 6–11 Newton iterations per 5° on the
    /// motor (validation §12).
    pub fn set_applied_field(&mut self, b: [f64; 3]) -> Result<(), FemError> {
        self.disc.set_applied_field(b)
    }

    /// Solve (Newton with line search; one factorization for linear problems).
    pub fn solve(&mut self, opts: &SolveOptions) -> Result<ScalarSolution, FemError> {
        let (u, report) = self.state.run(&self.disc, opts)?;
        Ok(ScalarSolution::new(
            &self.disc,
            u,
            report,
            self.state.timings().clone(),
        ))
    }
}

/// Discretize and solve in one call.
pub fn solve_scalar(
    mesh: &Mesh3d,
    problem: &ScalarProblem,
    opts: &SolveOptions,
) -> Result<ScalarSolution, FemError> {
    ScalarPotentialSolver::new(mesh, problem)?.solve(opts)
}

//! The reusable 3-D scalar-potential solver: discretization and symbolic Cholesky once,
//! numeric factorization per Newton step (nonlinear) or once (linear), warm starts, and a
//! changeable applied field for sweeps (rotate the field, keep the mesh).

use super::assembly::ScalarDiscretization;
use super::problem::ScalarProblem;
use super::solution::ScalarSolution;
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

    /// Change the uniform applied field (T); the next solve warm-starts from the last
    /// solution with its applied part replaced, `ψ₀ = ψ_last − (H_new − H_old)·x` (the bodies'
    /// reaction field is kept, the applied field is exact), and for linear problems reuses the
    /// numeric factorization.
    pub fn set_applied_field(&mut self, b: [f64; 3]) -> Result<(), FemError> {
        let old = self.disc.applied_h();
        self.disc.set_applied_field(b)?;
        let new = self.disc.applied_h();
        let dh = [new[0] - old[0], new[1] - old[1], new[2] - old[2]];
        let start = self.state.start_mut();
        if start.iter().any(|&v| v != 0.0) {
            let x = self.disc.space().dof_coords();
            for (d, f) in self.disc.free_dofs() {
                start[f] -= dh[0] * x[d][0] + dh[1] * x[d][1] + dh[2] * x[d][2];
            }
        }
        Ok(())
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

//! Solvers of the 2-D problems: a convenient [`solve`] and the reusable
//! [`MagnetostaticSolver`] (symbolic Cholesky analysis once, numeric refactorization per
//! Newton step, warm starts across solves with changed circuit currents). The Newton loop is
//! [`super::newton`].

use super::amg::Amg;
use super::amg::p1_in_p2_prolongation;
use super::assembly::Discretization;
use super::csr::CsrMatrix;
use super::error::FemError;
use super::newton::{NewtonState, NewtonSystem, SolveOptions};
use super::post::Solution;
use super::problem::Problem;
use super::space::Order;
use super::sparse::CscPattern;
use crate::math::Vec2;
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

    /// The multigrid hierarchy, once a multigrid-preconditioned solve has built it.
    pub fn multigrid(&self) -> Option<&Amg> {
        self.state.multigrid()
    }

    /// Change the current of circuit `name` (A); the next [`solve`](Self::solve) starts
    /// from the previous solution and, for linear problems, reuses the factorization.
    pub fn set_circuit_current(&mut self, name: &str, current: f64) -> Result<(), FemError> {
        self.disc.set_circuit_current(name, current)
    }

    /// Start the next [`solve`](Self::solve) from `coarse`, a solution of the same model on
    /// another (usually coarser) mesh, interpolated at this space's DOF points (nested
    /// iteration: Newton then starts with the saturation pattern in place). DOF points
    /// outside `coarse`'s mesh start at 0; Dirichlet DOFs keep their values.
    pub fn start_from(&mut self, coarse: &Solution) -> Result<(), FemError> {
        let probe = coarse.probe()?;
        let free = self.disc.free_dofs();
        let points: Vec<Vec2> = free
            .iter()
            .map(|&d| self.disc.space().dof_coords()[d])
            .collect();
        let values = probe
            .a_at_many(&points)
            .into_iter()
            .map(|a| a.unwrap_or(0.0))
            .collect();
        self.state.set_start(values)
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

/// Free DOFs above which [`LinearSolver::Auto`](super::LinearSolver::Auto) picks multigrid
/// in 2-D.
pub const ITERATIVE_ABOVE_2D: usize = 200_000;

/// Local vertex pairs of the P2 triangle's midpoint DOFs (see [`super::space`]).
const TRIANGLE_EDGES: [[usize; 2]; 3] = [[0, 1], [1, 2], [2, 0]];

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
    /// 2-D factors fill in mildly (nested-dissection-like growth n log n), so the direct
    /// solve stays the default up to larger meshes than in 3-D (validation/performance.md#fem-solvers-multigrid-superposition-ordering).
    fn iterative_above(&self) -> usize {
        ITERATIVE_ABOVE_2D
    }
    fn coarse_prolongation(&self) -> Result<Option<CsrMatrix>, FemError> {
        let s = &**self.space();
        if s.order() != Order::P2 {
            return Ok(None);
        }
        let elements = (0..s.n_elements()).map(|e| s.element_dofs(e));
        p1_in_p2_prolongation(&self.free_index, elements, &TRIANGLE_EDGES).map(Some)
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

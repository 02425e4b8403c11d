//! The reusable 3-D scalar-potential solver: discretization and symbolic Cholesky once,
//! numeric factorization per Newton step (nonlinear) or once (linear), warm starts, and a
//! changeable applied field for sweeps (rotate the field, keep the mesh).
//!
//! # Superposition (linear problems)
//! With linear materials the discrete problem is affine in the sources: the free equations
//! read `K ψ = f_m + G H_a` (magnets' remanence `f_m`, far-field load `G H_a`; with
//! [`FarField::Dirichlet`](super::FarField::Dirichlet) the boundary values `−H_a·x` too), and
//! `K` does not depend on `H_a`. So `ψ(B_a) = ψ_0 + Σ_i B_a,i ∂ψ/∂B_i` exactly:
//! [`MagnetostaticSolver::superposition_basis`] solves the magnet-only case `ψ_0` and one
//! case per requested axis once (one factorization, a triangular solve each), and
//! [`MagnetostaticSolver::superpose`] builds the solution of any applied field in their
//! span by combining DOF vectors, then measures its residual with one residual assembly, so
//! a combined solution is held to the same tolerance as a solved one.

use super::assembly::Discretization;
use super::problem::Problem;
use super::solution::Solution;
use crate::fem::amg::Amg;
use crate::fem::error::FemError;
use crate::fem::krylov::norm;
use crate::fem::newton::{NewtonReport, NewtonState, NewtonSystem, SolveOptions, Timings};
use crate::math::Vec3;
use crate::mesh::Mesh3d;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Identity of every solver, so that a basis is only combined by the solver that made it.
static NEXT_SOLVER_ID: AtomicU64 = AtomicU64::new(0);

/// Applied field of the per-axis basis solves (T): of the order of the remanence of
/// permanent magnets, so that the applied-field part of a basis solution is not drowned by
/// the magnets' part when the magnet-only solution is subtracted from it.
const BASIS_FIELD_T: f64 = 1.0;

/// Reusable solver of one [`Problem`] on one mesh.
#[derive(Debug)]
pub struct MagnetostaticSolver {
    disc: Discretization,
    state: NewtonState,
    id: u64,
    /// Residual assemblies of superposed solutions (outside the Newton driver's record).
    superposed: Timings,
}

/// One solve of a [`SuperpositionBasis`].
#[derive(Clone, Debug, PartialEq)]
pub struct BasisSolve {
    /// Applied field `B_a` of this case (T, mesh frame); zero for the magnet-only case.
    pub applied_b: Vec3,
    /// Newton record of the solve (linear: one factorization at most, refinement steps).
    pub newton: NewtonReport,
}

/// Basis solutions of a linear problem for [`MagnetostaticSolver::superpose`] (see the
/// module docs): the magnet-only solution and the derivative of ψ with respect to each
/// requested component of the applied field.
#[derive(Clone, Debug)]
pub struct SuperpositionBasis {
    solver_id: u64,
    axes: [bool; 3],
    tolerance: f64,
    /// Full DOF vector of ψ with no applied field (A).
    base: Vec<f64>,
    /// `∂ψ/∂B_a,i` on all DOFs (A/T), for the axes in the basis.
    per_tesla: [Option<Vec<f64>>; 3],
    /// Free-DOF residual at the Dirichlet lift with no applied field, and its derivative
    /// per tesla: the reference norm of the relative residual at any field.
    lift_base: Vec<f64>,
    lift_per_tesla: [Option<Vec<f64>>; 3],
    solves: Vec<BasisSolve>,
}

impl SuperpositionBasis {
    /// Mesh axes (x, y, z) the basis spans; an applied field must have zero components
    /// along the others.
    pub fn axes(&self) -> [bool; 3] {
        self.axes
    }

    /// The basis solves: the magnet-only case first, then one per axis in the basis.
    pub fn solves(&self) -> &[BasisSolve] {
        &self.solves
    }

    /// Relative residual the basis was solved to, also required of combined solutions.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// `base + Σ b_i per_tesla_i` (lengths agree by construction).
    fn combine(base: &[f64], per_tesla: &[Option<Vec<f64>>; 3], b: Vec3) -> Vec<f64> {
        let mut v = base.to_vec();
        for (d, &bi) in per_tesla.iter().zip(&b) {
            if let Some(d) = d {
                for (x, di) in v.iter_mut().zip(d) {
                    *x += bi * di;
                }
            }
        }
        v
    }

    /// Refuse a field with a component along an axis outside the basis.
    fn check_span(&self, b: Vec3) -> Result<(), FemError> {
        for (k, (&on, &bk)) in self.axes.iter().zip(&b).enumerate() {
            if !on && bk != 0.0 {
                return Err(FemError::SuperpositionBasis(format!(
                    "applied field {:?} T has a component along mesh axis {} that the basis \
                     does not span (axes {:?})",
                    b.as_slice(),
                    ["x", "y", "z"][k],
                    self.axes
                )));
            }
        }
        Ok(())
    }
}

impl MagnetostaticSolver {
    /// Validate and discretize `problem` on `mesh`.
    pub fn new(mesh: &Mesh3d, problem: &Problem) -> Result<MagnetostaticSolver, FemError> {
        let t = Instant::now();
        let disc = Discretization::new(mesh, problem)?;
        let state = NewtonState::new(&disc, t.elapsed().as_secs_f64());
        let id = NEXT_SOLVER_ID.fetch_add(1, Ordering::Relaxed);
        Ok(MagnetostaticSolver {
            disc,
            state,
            id,
            superposed: Timings::default(),
        })
    }

    /// The discretization.
    pub fn discretization(&self) -> &Discretization {
        &self.disc
    }

    /// Accumulated timings: the Newton driver's, plus the residual assemblies of
    /// [`superpose`](Self::superpose).
    pub fn timings(&self) -> Timings {
        let mut t = self.state.timings().clone();
        t.assembly += self.superposed.assembly;
        t.n_assemblies += self.superposed.n_assemblies;
        t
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
    /// motor (validation/performance.md#newton-start-and-tolerance-the-stale-factor-pcg-study).
    pub fn set_applied_field(&mut self, b: Vec3) -> Result<(), FemError> {
        self.disc.set_applied_field(b)
    }

    /// Free DOF values the next solve starts from (the last solution unless
    /// [`set_start_free`](Self::set_start_free) replaced them), in the order of
    /// [`Discretization::free_dofs`].
    pub fn start_free(&self) -> &[f64] {
        self.state.start()
    }

    /// Start the next solve from `free` (e.g. extrapolated from earlier solutions of a
    /// sweep); errors if its length is not the number of free DOFs or a value is not finite.
    pub fn set_start_free(&mut self, free: Vec<f64>) -> Result<(), FemError> {
        self.state.set_start(free)
    }

    /// Solve (Newton with line search; one factorization for linear problems).
    pub fn solve(&mut self, opts: &SolveOptions) -> Result<Solution, FemError> {
        let (u, report) = self.state.run(&self.disc, opts)?;
        Ok(Solution::new(&self.disc, u, report, self.timings()))
    }

    /// Whether the problem is linear (no nonlinear material): then its solutions superpose.
    pub fn is_linear(&self) -> bool {
        !self.disc.is_nonlinear()
    }

    /// Solve the basis of a linear problem for [`superpose`](Self::superpose): the case with
    /// no applied field and, for each mesh axis `i` with `axes[i]`, the case `B_a = 1 T·e_i`
    /// (then `∂ψ/∂B_i` by difference), all with the one factorization of the constant
    /// matrix and to `opts.tolerance`. The applied field set before is restored afterwards.
    /// Errors: [`FemError::NotLinear`] for a problem with a nonlinear material (its
    /// solutions do not superpose), and the errors of [`solve`](Self::solve).
    pub fn superposition_basis(
        &mut self,
        axes: [bool; 3],
        opts: &SolveOptions,
    ) -> Result<SuperpositionBasis, FemError> {
        self.check_linear()?;
        let previous = self.disc.applied_h() * crate::math::MU0;
        let result = self.solve_basis(axes, opts);
        self.disc.set_applied_field(previous)?;
        result
    }

    fn check_linear(&self) -> Result<(), FemError> {
        match self.disc.laws().iter().position(|l| l.is_nonlinear()) {
            Some(r) => Err(FemError::NotLinear {
                operation: "superposition of source cases".into(),
                region: self.disc.region_names()[r].clone(),
            }),
            None => Ok(()),
        }
    }

    /// One basis case: `(ψ, lift residual, record)` at applied field `b`.
    fn basis_case(
        &mut self,
        b: Vec3,
        opts: &SolveOptions,
    ) -> Result<(Vec<f64>, Vec<f64>, BasisSolve), FemError> {
        self.disc.set_applied_field(b)?;
        let sol = self.solve(opts)?;
        let lift = self.lift_residual()?;
        let solve = BasisSolve {
            applied_b: b,
            newton: sol.newton,
        };
        Ok((sol.psi, lift, solve))
    }

    fn solve_basis(
        &mut self,
        axes: [bool; 3],
        opts: &SolveOptions,
    ) -> Result<SuperpositionBasis, FemError> {
        let (base, lift_base, solve0) = self.basis_case(Vec3::zeros(), opts)?;
        let mut basis = SuperpositionBasis {
            solver_id: self.id,
            axes,
            tolerance: opts.tolerance,
            base,
            per_tesla: [None, None, None],
            lift_base,
            lift_per_tesla: [None, None, None],
            solves: vec![solve0],
        };
        for k in (0..3).filter(|&k| axes[k]) {
            let mut b = Vec3::zeros();
            b[k] = BASIS_FIELD_T;
            let (psi, lift, solve) = self.basis_case(b, opts)?;
            basis.per_tesla[k] = Some(per_tesla(&psi, &basis.base));
            basis.lift_per_tesla[k] = Some(per_tesla(&lift, &basis.lift_base));
            basis.solves.push(solve);
        }
        Ok(basis)
    }

    /// Free-DOF residual at the Dirichlet lift for the current applied field.
    fn lift_residual(&self) -> Result<Vec<f64>, FemError> {
        let lift = self.disc.expand(&vec![0.0; self.disc.n_free()]);
        let mut r = vec![0.0; self.disc.n_free()];
        self.disc.evaluate(&lift, &mut r, None)?;
        Ok(r)
    }

    /// The solution at applied field `b` (T, mesh frame) combined from `basis` without a
    /// solve; it becomes the solver's applied field, as after [`solve`](Self::solve) (the
    /// warm start of a later solve is unchanged). The returned record has no iterations and
    /// the relative residual of the combined solution, measured by one residual assembly
    /// (normalised as the Newton driver does). Errors: [`FemError::SuperpositionBasis`] for
    /// a basis of another solver or a field outside its span,
    /// [`FemError::SuperpositionResidual`] when the combined solution misses the basis
    /// tolerance, [`FemError::InvalidOption`] for a non-finite field.
    pub fn superpose(&mut self, basis: &SuperpositionBasis, b: Vec3) -> Result<Solution, FemError> {
        if basis.solver_id != self.id {
            return Err(FemError::SuperpositionBasis(
                "the basis was solved by another solver".into(),
            ));
        }
        basis.check_span(b)?;
        self.disc.set_applied_field(b)?;
        let psi = SuperpositionBasis::combine(&basis.base, &basis.per_tesla, b);
        let lift = SuperpositionBasis::combine(&basis.lift_base, &basis.lift_per_tesla, b);
        let t = Instant::now();
        let mut r = vec![0.0; self.disc.n_free()];
        self.disc.evaluate(&psi, &mut r, None)?;
        let reference_norm = norm(&lift);
        let residual = if reference_norm > 0.0 {
            norm(&r) / reference_norm
        } else {
            norm(&r)
        };
        self.superposed.assembly += t.elapsed().as_secs_f64();
        self.superposed.n_assemblies += 1;
        if residual.is_nan() || residual > basis.tolerance {
            return Err(FemError::SuperpositionResidual {
                residual,
                tolerance: basis.tolerance,
            });
        }
        let report = NewtonReport {
            residual_history: vec![residual],
            reference_norm,
            converged: true,
            ..NewtonReport::default()
        };
        Ok(Solution::new(&self.disc, psi, report, self.timings()))
    }
}

/// `(v − v0) / BASIS_FIELD_T`.
fn per_tesla(v: &[f64], v0: &[f64]) -> Vec<f64> {
    v.iter()
        .zip(v0)
        .map(|(a, b)| (a - b) / BASIS_FIELD_T)
        .collect()
}

/// Discretize and solve in one call.
pub fn solve(mesh: &Mesh3d, problem: &Problem, opts: &SolveOptions) -> Result<Solution, FemError> {
    MagnetostaticSolver::new(mesh, problem)?.solve(opts)
}

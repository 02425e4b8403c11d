//! Finite elements for 2-D magnetostatics: P1/P2 Lagrange triangles, triangle quadrature,
//! planar `A_z` and axisymmetric `A_φ` formulations, linear, nonlinear (tabulated B–H) and
//! permanent-magnet materials, circuits, Dirichlet/Neumann boundaries, sparse assembly, faer
//! sparse Cholesky with symbolic factorization reused across Newton steps or conjugate
//! gradients with an algebraic-multigrid preconditioner for large systems, Newton–Raphson
//! with line search, and basic post-processing (B, energy, co-energy, flux linkage).
//!
//! # Using it
//! ```no_run
//! use fluxmap::fem::{self, BoundaryCondition, Formulation, Order, Problem, RegionSpec};
//! # fn mesh() -> fluxmap::mesh::Mesh2d { unimplemented!() }
//! let mesh = mesh(); // regions "wire", "air"; boundary "outer"
//! let problem = Problem::new(Formulation::Planar { depth: 1.0 }, Order::P2)
//!     .region("wire", RegionSpec::air().with_current_density(1e6))
//!     .region("air", RegionSpec::air())
//!     .boundary("outer", BoundaryCondition::Dirichlet(0.0));
//! let sol = fem::solve(&mesh, &problem, &fem::SolveOptions::default())?;
//! println!("W = {} J/m, {} Newton steps", sol.energy(), sol.newton.iterations);
//! # Ok::<(), fluxmap::fem::FemError>(())
//! ```
//! For repeated solves on one mesh (current sweeps, Newton on many operating points) use
//! [`MagnetostaticSolver`]: it keeps the DOF map, the sparsity pattern, the symbolic
//! Cholesky analysis and (for linear problems) the numeric factor.
//!
//! Layers: [`quadrature`], [`space`] (DOF map, basis), [`bh`] (material curves),
//! [`problem`] (model data), [`assembly`] (residual/Jacobian kernels, pattern),
//! [`sparse`] (CSC pattern, Cholesky), [`ordering`] (nested dissection), [`csr`], [`krylov`]
//! (PCG) and [`amg`] (multigrid preconditioner), [`solver`] (Newton), [`continuation`]
//! (sweep predictors), [`post`] (post-processing),
//! [`testmesh`] (structured meshes for tests and benchmarks).

pub mod amg;
pub mod assembly;
pub mod bh;
pub mod continuation;
pub mod csr;
pub mod error;
pub mod estimate;
pub mod krylov;
pub mod locate;
pub mod newton;
pub mod nodal;
pub mod open_boundary;
pub mod ordering;
pub mod pattern;
pub mod post;
pub mod problem;
pub mod quadrature;
pub mod sample;
pub mod solver;
pub mod space;
pub mod sparse;
pub mod stress;
pub mod testmesh;
pub mod three;

pub use assembly::Discretization;
pub use bh::BhCurve;
pub use error::{BhError, FemError};
pub use locate::{FieldProbe, PointLocator};
pub use newton::{
    LineSearch, LinearSolver, NewtonReport, NewtonState, NewtonSystem, SolveOptions, Timings,
};
pub use nodal::{RegionNodalField, nodal_b, nodal_b_by_region};
pub use post::{QuadPoint, Solution};
pub use problem::{
    BoundaryCondition, Circuit, CircuitRegion, Formulation, Magnet, MagnetDirection, Material,
    PointFn, Problem, RegionSpec,
};
pub use quadrature::TriangleRule;
pub use sample::{CircleSample, LineSample, SampleError, sample_circle, sample_line};
pub use solver::{MagnetostaticSolver, solve};
pub use space::{FeSpace, Order, TriangleGeometry};
pub use sparse::{CscPattern, SparseCholesky};
pub use stress::{
    ForceTorque, ShellWeight, ShellWeightField, StressOptions, region_force_torque,
    region_force_torque_with, shell_weight,
};

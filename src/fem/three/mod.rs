//! 3-D magnetostatics in the total magnetic scalar potential ψ (`H = −∇ψ`) on tetrahedra:
//! P1/P2 Lagrange elements, air, linear, nonlinear (tabulated B–H) and permanent-magnet
//! regions, a uniform applied field in any direction, and a dipole (Robin) far-field
//! condition on the outer boundary. Shares the Newton driver, sparse Cholesky, pattern
//! builder and B–H curves with the 2-D solvers.
//!
//! ```no_run
//! use fluxmap::fem::three::{Material3d, ScalarProblem, solve_scalar};
//! use fluxmap::fem::{Order, SolveOptions};
//! # fn mesh() -> fluxmap::mesh::Mesh3d { unimplemented!() }
//! let mesh = mesh(); // regions "sphere", "air"; boundary "outer"
//! let p = ScalarProblem::new(Order::P2, "outer")
//!     .region("sphere", Material3d::Linear { mu_r: 100.0 })
//!     .region("air", Material3d::Air)
//!     .applied_field([0.0, 0.3, 0.0]);
//! let sol = solve_scalar(&mesh, &p, &SolveOptions::default())?;
//! println!("m = {:?} A·m²", sol.moment(&["sphere"])?);
//! # Ok::<(), fluxmap::fem::FemError>(())
//! ```
//!
//! Layers: [`tet`] (geometry, basis), [`quadrature`], [`space`] (DOF map), [`problem`]
//! (model data), [`assembly`] (weak form, far-field terms), [`solver`], [`solution`]
//! (fields, moments), [`stress`] (eggshell force and torque).

pub mod assembly;
pub(crate) mod law;
pub mod problem;
pub mod quadrature;
pub mod solution;
pub mod solver;
pub mod space;
pub mod stress;
pub mod testmesh;
pub mod tet;

pub use assembly::ScalarDiscretization;
pub use problem::{FarField, Material3d, ScalarProblem};
pub use quadrature::TetRule;
pub use solution::ScalarSolution;
pub use solver::{BasisSolve, ScalarPotentialSolver, SuperpositionBasis, solve_scalar};
pub use space::TetSpace;
pub use stress::{ForceTorque3d, ShellWeight3d};
pub use tet::TetGeometry;

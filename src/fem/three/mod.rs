//! 3-D magnetostatics in the total magnetic scalar potential ψ (`H = −∇ψ`) on tetrahedra:
//! P1/P2 Lagrange elements, air, linear, nonlinear (tabulated B–H) and permanent-magnet
//! regions, a uniform applied field in any direction, and a dipole (Robin) far-field
//! condition on the outer boundary. Shares the Newton driver, sparse Cholesky, pattern
//! builder and B–H curves with the 2-D solvers.
//!
//! ```no_run
//! use fluxmap::fem::three::{Material, Problem, solve};
//! use fluxmap::fem::{Order, SolveOptions};
//! use fluxmap::math::Vec3;
//! # fn mesh() -> fluxmap::mesh::Mesh3d { unimplemented!() }
//! let mesh = mesh(); // regions "sphere", "air"; boundary "outer"
//! let p = Problem::new(Order::P2, "outer")
//!     .region("sphere", Material::Linear { mu_r: 100.0 })
//!     .region("air", Material::Air)
//!     .applied_field(Vec3::new(0.0, 0.3, 0.0));
//! let sol = solve(&mesh, &p, &SolveOptions::default())?;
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

pub use assembly::Discretization;
pub use problem::{FarField, Material, Problem};
pub use quadrature::TetRule;
pub use solution::Solution;
pub use solver::{BasisSolve, MagnetostaticSolver, SuperpositionBasis, solve};
pub use space::FeSpace;
pub use stress::{ForceTorque, ShellWeightField};
pub use tet::TetGeometry;

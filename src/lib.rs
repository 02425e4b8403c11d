//! # fluxmap
//!
//! Magnetostatics and field-processing toolkit: exact fields of air-core coil systems
//! (thick solenoids, loops, polylines, dipoles) and uniformly polarized permanent magnets
//! (cuboids, cylinders, spheres), their Jacobians, gridded field maps in HDF5/VTK/CSV,
//! disturbance maps for magnetic dipoles (force and torque), 2-D and 3-D FEM, motor dipole
//! fits and a blimp simulator.
//!
//! The Python package (`python/`, a PyO3 extension crate of its own) binds this library's
//! public API and [`study`] workflows; it holds no logic of its own.
//!
//! Units are SI everywhere; μ0 = 4π·10⁻⁷ H/m exactly (the pre-2019 defined value, see
//! [`math::MU0`]). Frames are those of `SPEC.md` §1: field maps live in the FCC frame
//! (z along the beam, y up).
//!
//! Layers (dependencies point one way; enforced by a test over every `crate::` path,
//! `src/layering.rs`):
//!
//! | layer | may use |
//! | --- | --- |
//! | [`math`]: Vec2/Vec3/Mat3, μ0, frames, the `FieldSource` trait, budgets | — |
//! | [`sources`]: analytic kernels and the source model | `math` |
//! | [`field`]: grids, interpolation, gradients, disturbance maths | `math` |
//! | [`mesh`]: geometry, native meshers, quality, revolve, `.msh` | `math` |
//! | [`fem`]: elements, assembly, materials, solvers, open boundary, post | `math`, `mesh` |
//! | [`magnet`]: dipole fits, torque sweeps, motor models | `math`, `mesh`, `fem` |
//! | [`blimp`]: dynamics, control, trajectories, simulation | `math`, `field`, `magnet` |
//! | [`io::formats`]: HDF5, VTK, SVG, bounded text reads, TOML diagnostics, atomic commits | `math` |
//! | [`io::files`]: one module per on-disk kind | all of the above |
//! | [`study`]: workflows, one call per user task | all of the above |
//! | [`cli`]: parse, call the library, print | all of the above |
#![warn(missing_docs)]

pub mod blimp;
pub mod cli;
pub mod fem;
pub mod field;
pub mod io;
pub mod magnet;
pub mod math;
pub mod mesh;
pub mod sources;
pub mod study;

#[cfg(test)]
mod layering;

//! # fluxmap
//!
//! Magnetostatics and field-processing toolkit: exact fields of air-core coil systems
//! (thick solenoids, loops, polylines, dipoles), their Jacobians, gridded field maps in
//! HDF5/VTK/CSV, and disturbance maps for magnetic dipoles (force and torque).
//!
//! Units are SI everywhere; μ0 = 4π·10⁻⁷ H/m exactly (the pre-2019 defined value, see
//! [`math::MU0`]). Frames are those of `SPEC.md` §1: field maps live in the FCC frame
//! (z along the beam, y up).
//!
//! Layering (dependencies point one way):
//! `math` ← `sources`, `field`, `magnet` ← `io` ← `study` (workflows) ← `cli`; `blimp` uses
//! `math`, `field` and `magnet::model` only.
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

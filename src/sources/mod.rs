//! Analytic and Biot–Savart field kernels, and the superposable source model.
//!
//! Kernels are pure and batched; every one documents SI units, its frame, its literature
//! source and its singular behaviour. The [`SourceModel`] sums them and implements
//! [`FieldSource`](crate::math::FieldSource).
//!
//! Extreme arguments. Every iterative loop here is bounded (elliptic iterations:
//! `elliptic::MAX_AGM_STEPS` (40); the solenoid's adaptive quadrature: a fixed budget
//! of sub-intervals; Gauss–Legendre node computation: 100 Newton steps). A field point the
//! kernels cannot evaluate — non-finite coordinates, or coordinates so large (beyond about
//! 1e154 m) that the squared distances overflow — gets NaN components of B and its Jacobian,
//! returned promptly; callers that accept arbitrary points check the result for finiteness.
//! Source files bound every size, position and current (src/io/files/source_toml.rs), so a model
//! read from a file never overflows on its own.

pub mod axisym;
pub mod circular_loop;
pub mod dipole;
pub mod elliptic;
pub mod gauss;
pub mod magnet;
mod model;
pub mod segment;
pub mod thick_solenoid;

pub use axisym::{AxisFrame, CylindricalField};
pub use circular_loop::{loop_field_and_jacobian, loop_field_cylindrical};
pub use dipole::dipole_field_and_jacobian;
pub use magnet::{
    cuboid_field_and_jacobian, cylinder_field_and_jacobian, sphere_field_and_jacobian,
};
pub use model::{
    CircularLoop, CuboidMagnet, CylinderMagnet, PointDipole, Polyline, SourceModel, SphereMagnet,
    ThickSolenoid,
};
pub use segment::{polyline_field_and_jacobian, segment_field_and_jacobian};
pub use thick_solenoid::{
    sheet_field_cylindrical, thick_solenoid_axial_field, thick_solenoid_field_and_jacobian,
    thick_solenoid_field_cylindrical,
};

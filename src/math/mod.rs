//! Aliases, physical constants, frames and rotations shared by every layer.

pub mod budget;
pub mod error_text;
mod field_source;
pub mod frames;
pub mod range;

pub use field_source::{FieldSample, FieldSource};

/// A 3-vector of `f64` (SI units, frame stated by the caller).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 2-vector of `f64`: a point or vector of the plane (SI units; (x, y) for planar
/// models, (r, z) for axisymmetric ones, as stated by the caller).
pub type Vec2 = nalgebra::Vector2<f64>;
/// A 3×3 matrix of `f64`; for field Jacobians `G[(i, j)] = ∂B_i/∂x_j`.
pub type Mat3 = nalgebra::Matrix3<f64>;

/// Vacuum permeability μ0 = 4π·10⁻⁷ H/m, the exact value by the pre-2019 SI definition.
///
/// CODATA 2018 gives the measured μ0 = 1.256 637 062 12(19)·10⁻⁶ H/m, which differs by
/// 5.5·10⁻¹⁰ relative; SPEC §1 fixes the defined value so results are reproducible.
pub const MU0: f64 = 4.0e-7 * std::f64::consts::PI;

/// Largest coordinate magnitude (m) of a point given as input (command line, point lists):
/// far beyond any magnet or cavern, and small enough that every distance and squared
/// distance stays finite.
pub const MAX_COORD_M: f64 = 1e6;

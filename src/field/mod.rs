//! Field-level machinery: the [`FieldSource`] interface (re-exported from `math`), regular
//! grids, map interpolation and disturbance (force/torque) mathematics.

pub mod batch;
pub mod disturbance;
pub mod gradient;
pub mod grid;
pub mod interp;
pub mod multipole2d;

pub use crate::math::{FieldSample, FieldSource};

//! Field-level machinery: the [`FieldSource`] interface (re-exported from `math`), regular
//! grids, map interpolation and disturbance (force/torque) mathematics.

pub use crate::math::{FieldSample, FieldSource};

//! Analytic and Biot–Savart field kernels, and the superposable source model.
//!
//! Kernels are pure and batched; every one documents SI units, its frame, its literature
//! source and its singular behaviour. The [`SourceModel`] sums them and implements
//! [`FieldSource`](crate::math::FieldSource).

mod model;

pub use model::{CircularLoop, PointDipole, Polyline, SourceModel, ThickSolenoid};

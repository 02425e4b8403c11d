//! The one interface every field provider implements: B and its Jacobian at points.
//!
//! It lives in `math` so that `sources` (analytic kernels) and `field` (maps, interpolation)
//! both implement it while depending on nothing but `math`; `field` re-exports it.

use super::{Mat3, Vec3};

/// Magnetic flux density and its Jacobian at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldSample {
    /// Flux density B (T).
    pub b: Vec3,
    /// Jacobian `G[(i, j)] = ∂B_i/∂x_j` (T/m).
    pub g: Mat3,
    /// True when the point lies on a singular set of some source (on a filament wire,
    /// at a point dipole); `b` and `g` then hold only the finite contributions of the
    /// other sources, never NaN or infinity.
    pub on_source: bool,
}

impl FieldSample {
    /// Zero field, zero gradient, not on a source.
    pub const ZERO: FieldSample = FieldSample {
        b: Vec3::new(0.0, 0.0, 0.0),
        g: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        on_source: false,
    };

    /// Superpose another sample onto this one.
    #[inline]
    pub fn accumulate(&mut self, other: &FieldSample) {
        self.b += other.b;
        self.g += other.g;
        self.on_source |= other.on_source;
    }
}

/// Anything that gives B and ∂B/∂x at points (analytic sources, interpolated maps).
///
/// Implementations are pure: no I/O, no input validation (inputs are checked once where
/// they enter the program).
pub trait FieldSource: Send + Sync {
    /// Add this source's field and Jacobian at each of `points` into `out`
    /// (`out.len() == points.len()`); superposition is the caller's loop.
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]);

    /// Field and Jacobian at each point (convenience wrapper over
    /// [`accumulate_field`](Self::accumulate_field)).
    fn field_and_jacobian(&self, points: &[Vec3]) -> Vec<FieldSample> {
        let mut out = vec![FieldSample::ZERO; points.len()];
        self.accumulate_field(points, &mut out);
        out
    }
}

//! Reference trajectories (SPEC §5.1, thesis §4.4): linear segments with parabolic blends
//! (LSPB) through via points, per coordinate, and cubic / quintic point-to-point
//! polynomials. Every trajectory gives position, velocity and acceleration at a time t (s).
//!
//! Inputs are validated once, when a trajectory is built ([`TrajectoryError`]); sampling
//! never fails. Outside its time span a trajectory holds its end state (see each type).

pub mod lspb;
pub mod poly;

pub use lspb::{Lspb, Lspb3, thesis_route_120s, thesis_route_400s};
pub use poly::{Cubic, Quintic};

use crate::math::{Mat3, Vec3};

/// Position, velocity and acceleration of one coordinate at one time (SI units of the
/// coordinate: m, m/s, m/s² for positions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Position.
    pub position: f64,
    /// First time derivative.
    pub velocity: f64,
    /// Second time derivative.
    pub acceleration: f64,
}

/// Position, velocity and acceleration of a 3-D point at one time (m, m/s, m/s²; the
/// frame is that of the via points).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample3 {
    /// Position (m).
    pub position: Vec3,
    /// Velocity (m/s).
    pub velocity: Vec3,
    /// Acceleration (m/s²).
    pub acceleration: Vec3,
}

impl Sample3 {
    /// The same sample in another frame, `v' = r · v` for all three vectors (e.g.
    /// `ned_to_fcc().transpose()` takes an FCC-frame route to NED).
    pub fn rotated(&self, r: &Mat3) -> Sample3 {
        Sample3 {
            position: r * self.position,
            velocity: r * self.velocity,
            acceleration: r * self.acceleration,
        }
    }
}

/// Invalid trajectory data; each variant names the offending entry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// Fewer than two via points.
    #[error("an LSPB trajectory needs at least 2 via points, got {found}")]
    TooFewViaPoints {
        /// Via points given.
        found: usize,
    },
    /// A list does not have the length the via points require.
    #[error("{what}: expected {expected} entries (from the via points), got {found}")]
    CountMismatch {
        /// `"segment durations"`, `"blend durations"` or `"via-point times"`.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// A via point coordinate or boundary value is NaN or infinite.
    #[error("{what} {index} is not finite ({value})")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Its index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A segment duration (or polynomial duration) is not positive.
    #[error("segment duration {index} is {value} s; durations must be positive and finite")]
    NonPositiveDuration {
        /// Segment index (0 = from via point 0 to via point 1).
        index: usize,
        /// The duration (s).
        value: f64,
    },
    /// A sampling time step that is not positive and finite.
    #[error("sampling step {value} s must be positive and finite")]
    NonPositiveStep {
        /// The step (s).
        value: f64,
    },
    /// A sampling that would give more samples than a run may have (or a count that is
    /// not finite, e.g. 1e308 s at 0.1 s).
    #[error(
        "sampling {duration_s} s every {dt_s} s gives {samples:e} samples, more than {max} \
         (reduce `duration_s` or increase `dt_s`)"
    )]
    TooManySamples {
        /// The duration (s).
        duration_s: f64,
        /// The step (s).
        dt_s: f64,
        /// duration / step (may be infinite).
        samples: f64,
        /// The bound.
        max: u64,
    },
    /// Absolute via-point times that do not strictly increase.
    #[error("via-point time {index} ({value} s) is not after the previous one ({previous} s)")]
    NonMonotoneTimes {
        /// Index of the offending time.
        index: usize,
        /// Its value (s).
        value: f64,
        /// The time before it (s).
        previous: f64,
    },
    /// A blend duration is not positive.
    #[error("blend duration {index} is {value} s; blends must be positive and finite")]
    NonPositiveBlend {
        /// Via-point index of the blend.
        index: usize,
        /// The duration (s).
        value: f64,
    },
    /// The blends at the two ends of a segment leave it a negative linear part.
    #[error(
        "segment {segment} ({duration_s} s) is shorter than its blends: linear part {linear_s} s"
    )]
    BlendsTooLong {
        /// Segment index.
        segment: usize,
        /// Segment duration (s).
        duration_s: f64,
        /// Duration left for the linear part (s, negative).
        linear_s: f64,
    },
}

pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), TrajectoryError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(TrajectoryError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

pub(crate) fn check_duration(index: usize, value: f64) -> Result<(), TrajectoryError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(TrajectoryError::NonPositiveDuration { index, value })
    }
}

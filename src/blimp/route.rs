//! Sampling a route in time for the collision and map-coverage checks: uniform steps
//! (e.g. the thesis's 10 Hz), the last sample exactly at the route's end.

use super::Vec6;
use super::collision::PathPose;
use super::control::computed_torque::DesiredMotion;
use super::sim::runner::MAX_CONTROL_STEPS;
use super::trajectory::{Lspb3, TrajectoryError};
use crate::math::frames::ned_to_fcc;
use crate::math::{Mat3, Vec3};

/// Times 0, dt, 2dt, … up to `duration_s`, with `duration_s` itself as the last sample
/// (s). `dt_s` must be positive and finite, `duration_s` finite and ≥ 0.
pub fn sample_times(duration_s: f64, dt_s: f64) -> Result<Vec<f64>, TrajectoryError> {
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        return Err(TrajectoryError::NonPositiveStep { value: dt_s });
    }
    if !(duration_s >= 0.0 && duration_s.is_finite()) {
        return Err(TrajectoryError::NonPositiveDuration {
            index: 0,
            value: duration_s,
        });
    }
    // Steps as k·dt (not accumulated) so 10 Hz over 400 s lands on 0.1 s multiples.
    let n = (duration_s / dt_s - 1e-9).ceil().max(0.0);
    // Checked before the allocation: `as usize` would saturate and `collect` panic with
    // "capacity overflow" (or abort) for 1e308 s or 1e-9 s steps.
    if n.is_nan() || n > MAX_CONTROL_STEPS as f64 {
        return Err(TrajectoryError::TooManySamples {
            duration_s,
            dt_s,
            samples: n,
            max: MAX_CONTROL_STEPS,
        });
    }
    let n = n as usize;
    let mut times: Vec<f64> = (0..n).map(|k| k as f64 * dt_s).collect();
    times.push(duration_s);
    Ok(times)
}

/// Estimated peak bytes of [`route_poses`] for `samples` samples: one [`PathPose`] and
/// one time (8 B) each, both vectors being alive while the poses are built. Saturates at
/// `u64::MAX`.
pub fn route_poses_estimate_bytes(samples: u64) -> u64 {
    samples.saturating_mul(std::mem::size_of::<PathPose>() as u64 + 8)
}

/// The route (FCC frame) sampled every `dt_s` with a fixed attitude `body_to_fcc` (the
/// thesis routes keep the Euler angles at zero: nose along FCC z).
pub fn route_poses(
    route: &Lspb3,
    dt_s: f64,
    body_to_fcc: Mat3,
) -> Result<Vec<PathPose>, TrajectoryError> {
    Ok(sample_times(route.duration(), dt_s)?
        .into_iter()
        .map(|t| PathPose {
            time_s: t,
            position_fcc: route.sample(t).position,
            body_to_fcc,
        })
        .collect())
}

/// The reference of the thesis runs along `route` (FCC frame): position, velocity and
/// acceleration rotated to NED (m, m/s, m/s²), Euler angles and their rates held at zero —
/// level, nose along NED north = FCC +z.
pub fn level_reference(route: &Lspb3) -> impl Fn(f64) -> DesiredMotion + '_ {
    let fcc_to_ned = ned_to_fcc().transpose();
    move |t| {
        let s = route.sample(t).rotated(&fcc_to_ned);
        let six = |v: Vec3| Vec6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0);
        DesiredMotion {
            eta: six(s.position),
            eta_dot: six(s.velocity),
            eta_ddot: six(s.acceleration),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_times_refuses_counts_that_cannot_be_allocated() {
        for (d, dt) in [(1e308, 0.1), (120.0, 1e-9), (1e9, 0.1)] {
            match sample_times(d, dt) {
                Err(TrajectoryError::TooManySamples { .. }) => {}
                other => panic!("{d} s at {dt} s: {other:?}"),
            }
        }
        assert_eq!(sample_times(0.25, 0.1).unwrap(), vec![0.0, 0.1, 0.2, 0.25]);
    }

    #[test]
    fn pose_estimate_scales_and_saturates() {
        assert_eq!(
            route_poses_estimate_bytes(1000),
            1000 * (std::mem::size_of::<PathPose>() as u64 + 8)
        );
        assert_eq!(route_poses_estimate_bytes(u64::MAX), u64::MAX);
    }
}

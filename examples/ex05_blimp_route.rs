//! # Example 5: the blimp flies a short route under PID control
//!
//! Loads the shipped vehicle `vehicles/balloon1.toml` with
//! [`fluxmap::io::files::vehicle_toml::load_vehicle`], builds the thesis PID autopilot
//! rescaled to this vehicle as a scenario does ([`ControllerSpec::build`]) and a rest-to-rest
//! route of
//! library [`Quintic`] polynomials (a route no scenario file describes) — 20 m forward (north) and 5 m up in 200 s, then held —
//! and flies it for 300 s at a 10 Hz control rate (RK4 plant integration) with the
//! closed-loop [`Runner`], with no magnetic disturbance ([`NoDisturbance`]).
//!
//! Frames and units: the pose η = [x, y, z, φ, θ, ψ] is NED (m, rad; z down, so "up" is
//! negative z) and the route is in the same frame. The key number is the RMS over the
//! control instants of the position error ‖p_d − p‖ (m); the example also prints the
//! largest position and attitude errors, the largest thrust (N) and the error at the end.
//!
//! Physics: the route's velocity and acceleration are small (peak ≈ 0.19 m/s,
//! ≈ 0.003 m/s²), so the PID loop, which has no feed-forward, follows it with a lag of a
//! few centimetres and settles once the route holds its end point.
//!
//! Run: `cargo run --release --example ex05_blimp_route`
use fluxmap::blimp::Vec6;
use fluxmap::blimp::control::computed_torque::DesiredMotion;
use fluxmap::blimp::dynamics::EulerState;
use fluxmap::blimp::scenario::ControllerSpec;
use fluxmap::blimp::sim::NoDisturbance;
use fluxmap::blimp::sim::log::Summary;
use fluxmap::blimp::sim::runner::{Runner, SimConfig};
use fluxmap::blimp::trajectory::Quintic;
use fluxmap::io::files::vehicle_toml::load_vehicle;
use std::path::Path;

/// The run's summary and the largest error component at the end (m or rad).
pub struct Outcome {
    /// Tracking, thrust and saturation summary of the log.
    pub summary: Summary,
    /// max |e_i| at t = 300 s.
    pub final_error: f64,
}

/// Fly the route.
pub fn run() -> Result<Outcome, Box<dyn std::error::Error>> {
    let vehicle =
        load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/balloon1.toml"))?;
    let target = Vec6::new(20.0, 0.0, -5.0, 0.0, 0.0, 0.0);
    let axes = (0..6)
        .map(|i| Quintic::new(0.0, target[i], 0.0, 0.0, 0.0, 0.0, 200.0))
        .collect::<Result<Vec<_>, _>>()?;
    let route = move |t: f64| {
        let s: Vec<_> = axes.iter().map(|q| q.sample(t)).collect();
        DesiredMotion {
            eta: Vec6::from_fn(|i, _| s[i].position),
            eta_dot: Vec6::from_fn(|i, _| s[i].velocity),
            eta_ddot: Vec6::from_fn(|i, _| s[i].acceleration),
        }
    };
    let config = SimConfig::ten_hz(300.0);
    let mut pid = ControllerSpec::Pid.build(&vehicle, config.control_period_s)?;
    let log = Runner::new(&vehicle, config)?.run(
        &EulerState::zeros(),
        &route,
        pid.as_mut(),
        &NoDisturbance,
    )?;
    Ok(Outcome {
        summary: log.summary(),
        final_error: log.error.last().map_or(f64::NAN, |e| e.amax()),
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let o = run()?;
    let s = &o.summary;
    println!("{} samples over {} s", s.samples, s.duration_s);
    println!("RMS position error:     {:.4e} m", s.rms_position_error_m);
    println!("max position error:     {:.4e} m", s.max_position_error_m);
    println!(
        "max attitude error:     {:.4e} rad",
        s.max_attitude_error_rad
    );
    println!("max thrust:             {:.4e} N", s.max_thrust_n);
    println!("saturated for:          {:.1} s", s.saturation_time_s);
    println!("max |error| at the end: {:.3e}", o.final_error);
    Ok(())
}

//! Closed-loop runner of issue 5 (`blimp::sim`) against equilibria, closed forms and an
//! independent integrator. Measured numbers are printed (`--nocapture`) for
//! validation/blimp.md#closed-loop-simulation-runner.

use fluxmap::blimp::Vec6;
use fluxmap::blimp::control::ControlError;
use fluxmap::blimp::control::computed_torque::{ComputedTorqueGains, DesiredMotion};
use fluxmap::blimp::dynamics::{EulerState, euler_state};
use fluxmap::blimp::integrate::Dopri5Options;
use fluxmap::blimp::kinematics::jacobian;
use fluxmap::blimp::linearize::hover_trim;
use fluxmap::blimp::route::level_reference;
use fluxmap::blimp::sim::ct_autopilot::ComputedTorqueAutopilot;
use fluxmap::blimp::sim::log::SimLog;
use fluxmap::blimp::sim::pid_autopilot::{PidAutopilot, PidAutopilotConfig};
use fluxmap::blimp::sim::runner::{Attitude, Integrator, Runner, SimConfig, run_batch};
use fluxmap::blimp::sim::{
    ConstantCommands, ConstantWrench, ControlInput, Controller, DisturbanceError, HoldPose,
    NoDisturbance, SimError,
};
use fluxmap::blimp::thrusters::ideal_six_axis;
use fluxmap::blimp::vehicle::{Vehicle, VehicleParams};

fn balloon1() -> Vehicle {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/balloon1.toml");
    fluxmap::io::files::vehicle_toml::load_vehicle(path.as_ref()).unwrap()
}

/// Balloon 1 with six ideal thrusters whose map B_T is the identity up to signs: every τ is
/// reachable, so computed torque is exact when nothing saturates.
fn fully_actuated() -> Vehicle {
    let mut p: VehicleParams = balloon1().params().clone();
    p.thrusters = ideal_six_axis(10.0);
    Vehicle::new(p).unwrap()
}

fn rest() -> EulerState {
    EulerState::zeros()
}

/// A benign manoeuvre: the rescaled thesis PID holding the pose (3, 0, −1) m, yaw 0.3 rad
/// from rest, 60 s at 10 Hz, integrated with `integrator` in `attitude` coordinates.
fn pid_hold_run(v: &Vehicle, integrator: Integrator, attitude: Attitude) -> SimLog {
    let mut pid = PidAutopilot::new(v, PidAutopilotConfig::thesis_for(v).unwrap()).unwrap();
    let config = SimConfig {
        integrator,
        ..SimConfig::ten_hz(60.0)
    };
    let target = Vec6::new(3.0, 0.0, -1.0, 0.0, 0.0, 0.3);
    Runner::new(v, config)
        .unwrap()
        .with_attitude(attitude)
        .run(&rest(), &HoldPose(target), &mut pid, &NoDisturbance)
        .unwrap()
}

fn max_abs(v: &[Vec6]) -> f64 {
    v.iter().map(|x| x.amax()).fold(0.0, f64::max)
}

#[test]
fn hover_trim_holds_for_100_s_and_a_1_percent_error_drifts() {
    let v = balloon1();
    let trim = hover_trim(&v).unwrap();
    let mut runner = Runner::new(&v, SimConfig::ten_hz(100.0)).unwrap();
    let mut ctl = ConstantCommands(trim.commands_n.clone());
    let log = runner
        .run(&rest(), &HoldPose(Vec6::zeros()), &mut ctl, &NoDisturbance)
        .unwrap();
    assert_eq!(log.len(), 1001);
    let (de, dn) = (max_abs(&log.eta), max_abs(&log.nu));
    println!("hover trim, 100 s: max |η| = {de:e}, max |ν| = {dn:e}");
    assert!(de < 1e-12 && dn < 1e-12, "drift {de:e} / {dn:e}");
    // The same run with the vertical command 1 % too strong climbs: the test can see drift.
    let mut off = trim.commands_n.clone();
    off[2] *= 1.01;
    let log = runner
        .run(
            &rest(),
            &HoldPose(Vec6::zeros()),
            &mut ConstantCommands(off),
            &NoDisturbance,
        )
        .unwrap();
    let z_end = log.eta.last().unwrap()[2];
    println!("vertical trim +1 %: z(100 s) = {z_end:.3} m");
    assert!(z_end < -1.0, "z = {z_end}");
}

fn altitude_step(disturbance_z_n: f64) -> (SimLog, PidAutopilot) {
    let v = balloon1();
    let mut pid = PidAutopilot::new(&v, PidAutopilotConfig::thesis_for(&v).unwrap()).unwrap();
    let mut runner = Runner::new(&v, SimConfig::ten_hz(150.0)).unwrap();
    let target = Vec6::new(0.0, 0.0, -1.0, 0.0, 0.0, 0.0);
    let dist = ConstantWrench(Vec6::new(0.0, 0.0, disturbance_z_n, 0.0, 0.0, 0.0));
    let log = runner
        .run(&rest(), &HoldPose(target), &mut pid, &dist)
        .unwrap();
    (log, pid)
}

#[test]
fn pid_altitude_step_settles_with_zero_steady_state_error() {
    for dist in [0.0, 0.02] {
        let (log, pid) = altitude_step(dist);
        let s = log.summary();
        let last = log.len() - 1;
        let e_end = log.error[last];
        // Time after which |e_z| stays below 1 cm.
        let settle = (0..log.len())
            .rev()
            .find(|&k| log.error[k][2].abs() > 0.01)
            .map_or(0.0, |k| log.t[k + 1]);
        let overshoot = log.eta.iter().map(|e| -e[2]).fold(0.0, f64::max) - 1.0;
        let tv_end = log.commands(last)[2];
        println!(
            "PID altitude step 1 m, Z_dist = {dist} N: e_z(150 s) = {:e} m, 1 cm settling \
             {settle:.1} s, overshoot {overshoot:.4} m, saturated {:.1} s, T_v(end) = {tv_end:.6} N",
            e_end[2], s.saturation_time_s
        );
        assert!(e_end[2].abs() < 1e-6, "steady-state error {:e}", e_end[2]);
        assert!(log.nu[last].amax() < 1e-6);
        assert!(settle > 1.0 && settle < 60.0, "settling {settle}");
        // At rest the heave thrust balances excess weight and the disturbance: the integral
        // term carries the bias.
        let expected = pid.trim_n()[2] - dist;
        assert!(
            (tv_end - expected).abs() < 1e-6,
            "T_v = {tv_end}, expected {expected}"
        );
        // Surge and yaw are not excited by a symmetric heave manoeuvre.
        assert!(e_end[0].abs() < 1e-9 && e_end[5].abs() < 1e-12);
    }
}

#[test]
fn summary_agrees_with_the_log() {
    let (log, _) = altitude_step(0.0);
    let s = log.summary();
    let n = log.len();
    let rms = (log
        .error
        .iter()
        .map(|e| e.fixed_rows::<3>(0).norm_squared())
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let max_t = log.commands_n.iter().map(|c| c.abs()).fold(0.0, f64::max);
    let sat = (0..n)
        .filter(|&k| log.saturated_at(k).iter().any(|&b| b))
        .count() as f64
        * 0.1;
    assert!((s.rms_position_error_m - rms).abs() < 1e-15 * rms.max(1.0));
    assert_eq!(s.max_thrust_n, max_t);
    assert!((s.saturation_time_s - sat).abs() < 1e-12);
    // The climb needs more than the 0.084 N of upward reserve above the trim, so the
    // vertical thruster sits at −T_max for a while, and the log shows the clipped value.
    assert!(s.saturation_time_s >= 0.2, "{s:?}");
    assert!((s.max_thrust_n - 0.3).abs() < 1e-15, "{s:?}");
    assert_eq!(s.max_position_error_m, 1.0);
}

/// Quintic rest-to-rest motion from 0 to `delta` over `duration` s, then held.
fn quintic(delta: Vec6, duration: f64) -> impl Fn(f64) -> DesiredMotion {
    move |t: f64| {
        let tau = (t / duration).clamp(0.0, 1.0);
        let s = tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let ds = 30.0 * tau * tau * (1.0 - tau).powi(2) / duration;
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration);
        DesiredMotion {
            eta: delta * s,
            eta_dot: delta * ds,
            eta_ddot: delta * dds,
        }
    }
}

const DELTA: [f64; 6] = [2.0, 1.0, -1.0, 0.1, -0.1, 0.5];

fn ct_run(control_period_s: f64, dist: Vec6, feed_forward: bool) -> SimLog {
    let v = fully_actuated();
    let mut ctl =
        ComputedTorqueAutopilot::new(&v, ComputedTorqueGains::thesis(), feed_forward).unwrap();
    let config = SimConfig {
        control_period_s,
        duration_s: 30.0,
        integrator: Integrator::Rk4 { substeps: 4 },
    };
    Runner::new(&v, config)
        .unwrap()
        .run(
            &rest(),
            &quintic(Vec6::from_column_slice(&DELTA), 20.0),
            &mut ctl,
            &ConstantWrench(dist),
        )
        .unwrap()
}

#[test]
fn computed_torque_tracks_a_quintic_exactly_in_the_limit() {
    let mut max_err = Vec::new();
    for dt in [0.1, 0.01] {
        let log = ct_run(dt, Vec6::zeros(), false);
        let s = log.summary();
        let e_end = log.error.last().unwrap().amax();
        println!(
            "CT quintic, Δt = {dt} s: max position error {:e} m, max attitude error {:e} rad, \
             |e|(30 s) = {e_end:e}",
            s.max_position_error_m, s.max_attitude_error_rad
        );
        assert_eq!(s.saturation_time_s, 0.0);
        assert!(e_end < 1e-9, "final error {e_end:e}");
        max_err.push(s.max_position_error_m);
    }
    // The only error source is the zero-order hold: it shrinks with the control period.
    assert!(
        max_err[0] > 0.0 && max_err[1] < max_err[0] / 5.0,
        "{max_err:?}"
    );
}

#[test]
fn computed_torque_feed_forward_cancels_a_constant_disturbance() {
    let dist = Vec6::new(0.05, -0.03, 0.04, 0.01, -0.02, 0.015);
    let with = ct_run(0.1, dist, true);
    let without = ct_run(0.1, dist, false);
    let clean = ct_run(0.1, Vec6::zeros(), false);
    let e_with = with.error.last().unwrap().amax();
    let diff = with
        .eta
        .iter()
        .zip(&clean.eta)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    // Without feed-forward: ë + k_d ė + k_p e = −J M⁻¹ τ_d, so at rest e = −J M⁻¹ τ_d / k_p.
    let v = fully_actuated();
    let eta_end = *without.eta.last().unwrap();
    let expected = -(jacobian(&eta_end).unwrap() * v.mass_inverse() * dist) / 60.0;
    let e_without = *without.error.last().unwrap();
    let rel = (e_without - expected).amax() / expected.amax();
    println!(
        "CT with τ_d fed forward: |e|(30 s) = {e_with:e}, max |η − η_clean| = {diff:e}; \
         without: |e|(30 s) = {:e} (closed form {:e}, rel. diff {rel:e})",
        e_without.amax(),
        expected.amax()
    );
    assert!(e_with < 1e-9 && diff < 1e-9);
    assert!(e_without.amax() > 1e-3);
    assert!(rel < 1e-3, "{e_without:?} vs {expected:?}");
}

#[test]
fn rk4_substeps_agree_with_adaptive_dopri5() {
    let v = balloon1();
    // The runner's default attitude (Euler angles).
    let run = |integrator| pid_hold_run(&v, integrator, Attitude::Euler);
    let reference = run(Integrator::Dopri5(Dopri5Options {
        rtol: 1e-11,
        atol: 1e-13,
        ..Default::default()
    }));
    let mut errs = Vec::new();
    for substeps in [1, 2, 4, 8] {
        let log = run(Integrator::Rk4 { substeps });
        let d = log
            .eta
            .iter()
            .zip(&reference.eta)
            .map(|(a, b)| (a - b).amax())
            .fold(0.0, f64::max);
        println!("RK4 × {substeps} per 0.1 s vs DP45 (rtol 1e-11): max |Δη| = {d:e}");
        errs.push(d);
    }
    assert!(errs[2] < 1e-4, "{errs:?}");
    // Fourth order: halving h divides the error by ≈16 (bounded below by 8).
    for k in 1..4 {
        assert!(errs[k - 1] / errs[k] > 8.0, "{errs:?}");
    }
}

#[test]
fn serial_and_parallel_batches_agree_bit_for_bit() {
    let v = balloon1();
    let cases: Vec<f64> = (0..8).map(|i| -0.5 - 0.25 * i as f64).collect();
    let one = |log: &mut SimLog, &z: &f64| -> Result<Vec<u64>, SimError> {
        let mut pid = PidAutopilot::new(&v, PidAutopilotConfig::thesis_for(&v).unwrap())?;
        let mut runner = Runner::new(&v, SimConfig::ten_hz(40.0))?;
        let target = Vec6::new(1.0, 0.0, z, 0.0, 0.0, 0.2);
        runner.run_into(&rest(), &HoldPose(target), &mut pid, &NoDisturbance, log)?;
        Ok(log
            .eta
            .iter()
            .chain(&log.nu)
            .flat_map(|x| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
            .chain(log.commands_n.iter().map(|c| c.to_bits()))
            .collect())
    };
    let serial: Vec<_> = run_batch(&cases, false, one)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    let parallel: Vec<_> = run_batch(&cases, true, one)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(serial.len(), 8);
    assert!(serial == parallel, "serial and parallel runs differ");
    assert!(
        serial[0] != serial[1],
        "different cases give different runs"
    );
}

#[test]
fn euler_singularity_is_an_error_with_its_time() {
    let v = balloon1();
    // Pitched 80° nose up and rotating at 4 rad/s: enough energy to pass 90° (the pendulum
    // needs z_G W (cos 80° − 0) ≈ 0.018 J, ½ I_y′ q² ≈ 0.07 J).
    let eta = Vec6::new(0.0, 0.0, 0.0, 0.0, 80f64.to_radians(), 0.0);
    let nu = Vec6::new(0.0, 0.0, 0.0, 0.0, 4.0, 0.0);
    let mut ctl = ConstantCommands(vec![0.0; 3]);
    let err = Runner::new(&v, SimConfig::ten_hz(5.0))
        .unwrap()
        .run(
            &euler_state(&eta, &nu),
            &HoldPose(Vec6::zeros()),
            &mut ctl,
            &NoDisturbance,
        )
        .unwrap_err();
    println!("singularity: {err}");
    match err {
        SimError::Singular { t, source } => {
            assert!(t > 0.0 && t < 0.1, "t = {t}");
            assert!(source.to_string().contains("pitch"));
        }
        other => panic!("expected Singular, got {other:?}"),
    }
}

struct NanController;
impl Controller for NanController {
    fn reset(&mut self) {}
    fn commands(&mut self, _: &ControlInput<'_>, c: &mut [f64]) -> Result<(), ControlError> {
        c[1] = f64::NAN;
        Ok(())
    }
}

#[test]
fn bad_settings_are_named() {
    let v = balloon1();
    let bad = |config: SimConfig| Runner::new(&v, config).unwrap_err().to_string();
    let ok = SimConfig::ten_hz(10.0);
    assert!(
        bad(SimConfig {
            control_period_s: 0.0,
            ..ok
        })
        .contains("control_period_s")
    );
    assert!(
        bad(SimConfig {
            duration_s: f64::NAN,
            ..ok
        })
        .contains("duration_s")
    );
    assert!(
        bad(SimConfig {
            duration_s: 0.01,
            ..ok
        })
        .contains("duration_s")
    );
    let e = bad(SimConfig {
        integrator: Integrator::Rk4 { substeps: 0 },
        ..ok
    });
    assert!(e.contains("substeps"), "{e}");
    let mut runner = Runner::new(&v, ok).unwrap();
    let hold = HoldPose(Vec6::zeros());
    let mut x0 = rest();
    x0[4] = f64::INFINITY;
    let e = runner
        .run(
            &x0,
            &hold,
            &mut ConstantCommands(vec![0.0; 3]),
            &NoDisturbance,
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("initial state"), "{e}");
    let e = runner
        .run(&rest(), &hold, &mut NanController, &NoDisturbance)
        .unwrap_err()
        .to_string();
    assert!(e.contains("thruster 1") && e.contains("t = 0"), "{e}");
    let failing = |t: f64, _: &Vec6, _: &Vec6| -> Result<Vec6, DisturbanceError> {
        if t > 0.55 {
            Err("outside the field map".into())
        } else {
            Ok(Vec6::zeros())
        }
    };
    let e = runner
        .run(
            &rest(),
            &hold,
            &mut ConstantCommands(vec![0.0; 3]),
            &failing,
        )
        .unwrap_err();
    match &e {
        SimError::Disturbance { t, .. } => assert!(*t > 0.55 && *t <= 0.6, "{e}"),
        other => panic!("{other:?}"),
    }
    // The PID autopilot names the thruster it cannot find.
    let mut p = v.params().clone();
    p.thrusters[2].name = "lift".into();
    let e = PidAutopilot::new(&Vehicle::new(p).unwrap(), PidAutopilotConfig::thesis())
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"vertical\""), "{e}");
    // Computed torque with thrusters that cannot span τ uniquely: dependent columns.
    let mut p = v.params().clone();
    p.thrusters[1] = p.thrusters[0].clone();
    p.thrusters[1].name = "twin".into();
    let e = ComputedTorqueAutopilot::new(
        &Vehicle::new(p).unwrap(),
        ComputedTorqueGains::thesis(),
        false,
    )
    .unwrap_err();
    assert!(matches!(e, ControlError::Singular { .. }), "{e:?}");
}

#[test]
fn pid_tracks_slow_routes_and_settles() {
    // Surge + heave along the heading, then a heading change in place: the autopilot has
    // no sway actuator, so a route must keep the nose along the path.
    let v = balloon1();
    for (what, delta, bound) in [
        (
            "20 m forward, 5 m up",
            Vec6::new(20.0, 0.0, -5.0, 0.0, 0.0, 0.0),
            0.05,
        ),
        ("0.5 rad yaw", Vec6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.5), 0.01),
    ] {
        let mut pid = PidAutopilot::new(&v, PidAutopilotConfig::thesis_for(&v).unwrap()).unwrap();
        let log = Runner::new(&v, SimConfig::ten_hz(300.0))
            .unwrap()
            .run(&rest(), &quintic(delta, 200.0), &mut pid, &NoDisturbance)
            .unwrap();
        let s = log.summary();
        let e_end = *log.error.last().unwrap();
        let max_pitch = log.eta.iter().map(|e| e[4].abs()).fold(0.0, f64::max);
        println!(
            "PID quintic in 200 s, {what}: rms {:.3e} m, max {:.3e} m, max attitude error \
             {:.3e} rad, max |θ| {:.4} rad, saturated {:.1} s, |e|(300 s) = {:e}",
            s.rms_position_error_m,
            s.max_position_error_m,
            s.max_attitude_error_rad,
            max_pitch,
            s.saturation_time_s,
            e_end.amax()
        );
        assert!(
            s.max_position_error_m.max(s.max_attitude_error_rad) < bound,
            "{s:?}"
        );
        assert!(e_end.amax() < 1e-4, "{e_end:?}");
    }
}

#[test]
fn unscaled_thesis_yaw_gains_do_not_hold_this_yaw_plant_at_10_hz() {
    // Why `thesis_for` rescales the yaw PID: with this model's r/T_diff (≈37× the thesis's)
    // the table-5.1 gains close a loop far beyond what 10 Hz sampling can hold.
    let v = balloon1();
    let delta = Vec6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.5);
    let run = |config| {
        let mut pid = PidAutopilot::new(&v, config).unwrap();
        Runner::new(&v, SimConfig::ten_hz(60.0))
            .unwrap()
            .run(&rest(), &quintic(delta, 30.0), &mut pid, &NoDisturbance)
            .unwrap()
            .summary()
    };
    let raw = run(PidAutopilotConfig::thesis());
    let scaled = run(PidAutopilotConfig::thesis_for(&v).unwrap());
    println!(
        "yaw 0.5 rad in 30 s: table-5.1 gains max yaw error {:.3e} rad, saturated {:.1} s; \
         rescaled {:.3e} rad, saturated {:.1} s",
        raw.max_attitude_error_rad,
        raw.saturation_time_s,
        scaled.max_attitude_error_rad,
        scaled.saturation_time_s
    );
    assert!(raw.saturation_time_s > 10.0 && scaled.saturation_time_s == 0.0);
    assert!(raw.max_attitude_error_rad > 10.0 * scaled.max_attitude_error_rad);
}

/// Same PID manoeuvre, Euler-angle and quaternion attitude: the two plants are the same ODE
/// in different coordinates, so they agree to the integrator's accuracy (tight DP45: to
/// ≈1e-9; RK4 × 4: within its own ≈1e-5 error against DP45).
#[test]
fn euler_and_quaternion_attitude_agree_on_a_benign_run() {
    let v = balloon1();
    let run = |integrator, attitude| pid_hold_run(&v, integrator, attitude);
    let diff = |a: &SimLog, b: &SimLog| {
        a.eta
            .iter()
            .zip(&b.eta)
            .chain(a.nu.iter().zip(&b.nu))
            .map(|(x, y)| (x - y).amax())
            .fold(0.0, f64::max)
    };
    let tight = Integrator::Dopri5(Dopri5Options {
        rtol: 1e-11,
        atol: 1e-13,
        ..Default::default()
    });
    let (de, dq) = (
        run(tight, Attitude::Euler),
        run(tight, Attitude::Quaternion),
    );
    let (re, rq) = (
        run(Integrator::Rk4 { substeps: 4 }, Attitude::Euler),
        run(Integrator::Rk4 { substeps: 4 }, Attitude::Quaternion),
    );
    let (d_tight, d_rk4, d_rk4_ref) = (diff(&de, &dq), diff(&re, &rq), diff(&re, &de));
    let moved = de.eta.iter().map(|e| e.amax()).fold(0.0, f64::max);
    println!(
        "Euler vs quaternion, PID to (3, 0, −1 m, ψ 0.3), 60 s: DP45 rtol 1e-11 max |Δ(η, ν)| = \
         {d_tight:e}; RK4 × 4: {d_rk4:e} (RK4 Euler vs DP45: {d_rk4_ref:e}); max |η| {moved}"
    );
    assert!(moved > 2.9, "the run must move");
    assert!(d_tight < 1e-8, "{d_tight:e}");
    assert!(
        d_rk4 < 2.0 * d_rk4_ref.max(1e-9),
        "{d_rk4:e} vs {d_rk4_ref:e}"
    );
}

/// Mechanical energy E = ½νᵀMν + (B − W) z − W (down_b · r_G) of the undamped, unpowered
/// vehicle (J): conserved because C(ν) is skew-symmetric and g(η) = Jᵀ∇U.
fn energy(v: &Vehicle, eta: &Vec6, nu: &Vec6) -> f64 {
    let down = fluxmap::blimp::vehicle::down_in_body(eta[3], eta[4]);
    v.kinetic_energy(nu) + (v.buoyancy_n() - v.weight_n()) * eta[2]
        - v.weight_n() * down.dot(&v.params().cg_m)
}

/// Pitched 80° and rotating at 4 rad/s, no damping, no thrust, B = W (no sinking): the
/// pendulum swings through
/// θ = 90° and back. The Euler plant stops with `Singular`; the quaternion plant runs, its
/// recovered angles stay finite (the swing past vertical shows as φ ≈ ±180°), and the
/// energy — computed from the logged, recovered η — is conserved to RK4 accuracy.
#[test]
fn quaternion_attitude_passes_through_the_vertical_where_euler_is_singular() {
    let mut p: VehicleParams = balloon1().params().clone();
    p.linear_damping = Vec6::zeros();
    p.buoyancy_n = p.mass_kg * p.gravity_m_s2;
    let v = Vehicle::new(p).unwrap();
    let eta = Vec6::new(0.0, 0.0, 0.0, 0.0, 80f64.to_radians(), 0.0);
    let nu = Vec6::new(0.0, 0.0, 0.0, 0.0, 4.0, 0.0);
    let x0 = euler_state(&eta, &nu);
    let config = SimConfig {
        integrator: Integrator::Rk4 { substeps: 20 },
        ..SimConfig::ten_hz(10.0)
    };
    let mut ctl = ConstantCommands(vec![0.0; 3]);
    let euler = Runner::new(&v, config).unwrap().run(
        &x0,
        &HoldPose(Vec6::zeros()),
        &mut ctl,
        &NoDisturbance,
    );
    assert!(matches!(euler, Err(SimError::Singular { .. })), "{euler:?}");
    let log = Runner::new(&v, config)
        .unwrap()
        .with_attitude(Attitude::Quaternion)
        .run(&x0, &HoldPose(Vec6::zeros()), &mut ctl, &NoDisturbance)
        .unwrap();
    assert_eq!(log.len(), 101);
    assert!(log.eta.iter().all(|e| e.iter().all(|c| c.is_finite())));
    let over = log.eta.iter().filter(|e| e[3].cos() < -0.99).count();
    let back = log
        .eta
        .iter()
        .skip_while(|e| e[3].cos() > 0.0)
        .any(|e| e[3].cos() > 0.99);
    let e0 = energy(&v, &eta, &nu);
    let drift = log
        .eta
        .iter()
        .zip(&log.nu)
        .map(|(e, n)| (energy(&v, e, n) - e0).abs())
        .fold(0.0, f64::max);
    println!(
        "quaternion through θ = 90°: {over} of 101 samples past the vertical (φ ≈ ±180°), \
         swings back: {back}; E0 = {e0:.6} J, max |ΔE| = {drift:e} J; Euler: {}",
        euler.unwrap_err()
    );
    assert!(over >= 3, "never passed the vertical");
    assert!(back, "never swung back");
    assert!(drift < 1e-6 * e0.abs().max(1e-3), "energy drift {drift:e}");
}

/// The lifted thesis route under the thesis moment m_b = [1, 0, 1] A·m² in a coarse FCC-hh
/// map (validation/blimp.md#the-thesis-moment-tumble): along the reference at level attitude the magnetic pitch torque
/// exceeds twice the pendulum's whole restoring capacity z_G W, so no level pitch equilibrium
/// exists; the Euler run stops at θ = −90° on the flight leg, and the quaternion run goes
/// through the vertical (tilt > 90°) and loses the route by metres — it does not survive
/// either. Pins the behaviour found, not a wish.
#[test]
fn thesis_moment_tumbles_the_lifted_route_in_both_attitude_representations() {
    use fluxmap::blimp::magnetic::{MagneticLoad, magnetic_wrench};
    use fluxmap::blimp::scenario::{Scenario, fly_into};
    use fluxmap::field::grid::{Axis, Grid3};
    use fluxmap::field::interp::FieldMap;
    use fluxmap::math::Vec3;
    let root = env!("CARGO_MANIFEST_DIR");
    let sc = fluxmap::io::files::scenario_toml::load_scenario(
        format!("{root}/scenarios/pid-400s-lifted.toml").as_ref(),
    )
    .unwrap();
    let (source, _) = fluxmap::io::files::source_toml::load_source_model(
        format!("{root}/fields/fcc-hh.toml").as_ref(),
    )
    .unwrap();
    let grid = Grid3::new(
        Axis::new(-30.0, 30.0, 13).unwrap(),
        Axis::new(-20.0, 30.0, 11).unwrap(),
        Axis::new(-45.0, 45.0, 31).unwrap(),
    )
    .unwrap();
    let map = FieldMap::from_source(grid, &source);
    let v = &sc.vehicle;
    let restoring = v.params().cg_m.z * v.weight_n();
    let route = &sc.route;
    let reference = level_reference(route);
    let load = MagneticLoad::BodyMoment(Vec3::new(1.0, 0.0, 1.0));
    let level_peak = (0..=4000)
        .map(|k| {
            let eta = reference(k as f64 * 0.1).eta;
            magnetic_wrench(&load, &eta, &[], &map)
                .torque_body_n_m
                .y
                .abs()
        })
        .fold(0.0, f64::max);
    let run = |attitude| {
        let sc = Scenario {
            attitude,
            ..sc.clone()
        };
        let mut log = SimLog::new();
        let r = fly_into(&sc, v, Some(&load), Some(&map), &mut log);
        (r, log)
    };
    let (euler, _) = run(Attitude::Euler);
    let (quat, qlog) = run(Attitude::Quaternion);
    let tilt = |e: &Vec6| (e[3].cos() * e[4].cos()).clamp(-1.0, 1.0).acos();
    let max_tilt = qlog.eta.iter().map(tilt).fold(0.0, f64::max);
    let max_err = qlog
        .error
        .iter()
        .map(|e| e.fixed_rows::<3>(0).norm())
        .fold(0.0, f64::max);
    println!(
        "thesis moment, coarse map: level-attitude peak |τ_y| = {level_peak:.4} N·m vs z_G W = \
         {restoring:.4} N·m; Euler: {euler:?}; quaternion: {} after {:.1} s, max tilt {:.1}°, \
         max |e_p| {max_err:.2} m",
        quat.as_ref()
            .map_or_else(|e| e.to_string(), |_| "completed".into()),
        qlog.t.last().unwrap(),
        max_tilt.to_degrees()
    );
    assert!(level_peak > 2.0 * restoring, "{level_peak} vs {restoring}");
    match euler {
        Err(SimError::Singular { t, .. }) => assert!((100.0..300.0).contains(&t), "t = {t}"),
        other => panic!("expected the Euler run to stop at θ = ±90°, got {other:?}"),
    }
    assert!(max_tilt > 90f64.to_radians(), "max tilt {max_tilt}");
    assert!(max_err > 5.0, "max position error {max_err}");
}

/// The LQR autopilot (longitudinal LQR + the PID yaw loop) tracks the PID test's slow route
/// and settles on its end (no integral, but the trim is exact without disturbance); a design
/// too fast for 10 Hz sampling is refused with its sampled spectral radius.
#[test]
fn lqr_tracks_a_slow_route_and_refuses_a_design_too_fast_for_the_sampling() {
    use fluxmap::blimp::sim::lqr_autopilot::{LqrAutopilot, LqrSettings};
    let v = balloon1();
    let mut lqr = LqrAutopilot::new(&v, &LqrSettings::default(), 0.1).unwrap();
    let eig = lqr.design().closed_loop_eigenvalues.clone();
    assert!(eig.iter().all(|z| z.re < 0.0), "{eig:?}");
    let delta = Vec6::new(20.0, 0.0, -5.0, 0.0, 0.0, 0.0);
    let log = Runner::new(&v, SimConfig::ten_hz(300.0))
        .unwrap()
        .run(&rest(), &quintic(delta, 200.0), &mut lqr, &NoDisturbance)
        .unwrap();
    let s = log.summary();
    let e_end = *log.error.last().unwrap();
    println!(
        "LQR quintic in 200 s, 20 m forward, 5 m up: rms {:.3e} m, max {:.3e} m, \
         saturated {:.1} s, |e|(300 s) = {:e}; closed-loop eigenvalues {eig:?}",
        s.rms_position_error_m,
        s.max_position_error_m,
        s.saturation_time_s,
        e_end.amax()
    );
    assert!(s.max_position_error_m < 0.05, "{s:?}");
    assert_eq!(s.saturation_time_s, 0.0);
    assert!(e_end.amax() < 1e-4, "{e_end:?}");
    let tight = LqrSettings {
        max_velocity_m_s: 0.1,
        max_pitch_rate_rad_s: 0.5,
        max_pitch_rad: 0.2,
        ..LqrSettings::default()
    };
    let err = LqrAutopilot::new(&v, &tight, 0.1).unwrap_err().to_string();
    println!("{err}");
    assert!(err.contains("spectral radius"), "{err}");
}

/// Station keeping pulls the vehicle back to the held pose from 0.5 m forward and 0.3 m low
/// with a 0.2 rad heading error, and settles in north, down and yaw (no disturbance: a PD
/// without offset). Moving along the still-turned heading leaves an east offset that sway,
/// having no actuator, never removes (the module's stated limitation).
#[test]
fn station_keeping_returns_to_the_held_pose() {
    use fluxmap::blimp::sim::station_autopilot::{StationAutopilot, StationSettings};
    let v = balloon1();
    let mut keeper = StationAutopilot::new(&v, &StationSettings::default(), 0.1).unwrap();
    let x0 = euler_state(&Vec6::new(0.5, 0.0, 0.3, 0.0, 0.0, 0.2), &Vec6::zeros());
    let log = Runner::new(&v, SimConfig::ten_hz(120.0))
        .unwrap()
        .run(&x0, &HoldPose(Vec6::zeros()), &mut keeper, &NoDisturbance)
        .unwrap();
    let e_end = *log.error.last().unwrap();
    let s = log.summary();
    println!(
        "station keeping from (0.5, 0, 0.3 m, ψ 0.2): |e|(120 s) = {:e}, max thrust {:.4} N, \
         saturated {:.1} s",
        e_end.amax(),
        s.max_thrust_n,
        s.saturation_time_s
    );
    for k in [0, 2, 5] {
        assert!(e_end[k].abs() < 1e-3, "{e_end:?}");
    }
    assert!(e_end[1].abs() > 1e-3, "{e_end:?}");
}

//! Why perturbed vehicles flip on the descent of the lifted 400 s PID route (validation/blimp.md#why-perturbed-vehicles-flip-on-the-descent).
//!
//! Mechanism: in steady vertical motion at w (body +down) the added-mass Coriolis terms couple
//! u, w and q (Munk-type), and on the descent (w > 0) they make the pitch pendulum open-loop
//! unstable; on the ascent they damp it. The cascade's surge loop (thrusters d_z below the CV)
//! stabilizes that mode for the nominal vehicle, but the nominal-tuned loop has little margin
//! and the failed draws (lower net weight, higher z_G) leave it unstable: a tuning limit, not
//! a sign or frame bug in the autopilot.

use fluxmap::blimp::Vec6;
use fluxmap::blimp::dynamics::euler_state;
use fluxmap::blimp::route::level_reference;
use fluxmap::blimp::sim::NoDisturbance;
use fluxmap::blimp::sim::log::SimLog;
use fluxmap::blimp::sim::monte_carlo::{MomentSpread, MonteCarloSpec, UncertainParams, draw_case};
use fluxmap::blimp::sim::pid_autopilot::{PidAutopilot, PidAutopilotConfig};
use fluxmap::blimp::sim::runner::{Runner, SimConfig};
use fluxmap::blimp::vehicle::Vehicle;
use fluxmap::math::Vec3;

fn scenario() -> fluxmap::blimp::scenario::Scenario {
    let root = env!("CARGO_MANIFEST_DIR");
    fluxmap::io::files::scenario_toml::load_scenario(
        format!("{root}/scenarios/pid-400s-lifted.toml").as_ref(),
    )
    .unwrap()
}

/// The src/io/files/monte_carlo_toml.rs defaults, seed 2026, no moment.
fn spec() -> MonteCarloSpec {
    let params = UncertainParams::typical(MomentSpread::Nominal);
    MonteCarloSpec::new(params, 100, 2026)
}

fn fly(nominal: &Vehicle, plant: &Vehicle, config: PidAutopilotConfig) -> (SimLog, Option<String>) {
    let sc = scenario();
    let route = &sc.route;
    let reference = level_reference(route);
    let x0 = euler_state(&reference(0.0).eta, &Vec6::zeros());
    let mut pid = PidAutopilot::new(nominal, config).unwrap();
    let mut log = SimLog::new();
    let r = Runner::new(plant, SimConfig::ten_hz(route.duration()))
        .unwrap()
        .run_into(&x0, &reference, &mut pid, &NoDisturbance, &mut log);
    (log, r.err().map(|e| e.to_string()))
}

/// Largest real part (1/s) over `eigs` (re, im), ignoring the zero eigenvalues of the
/// uncontrolled sway position (and yaw, open loop).
fn growth_rate(eigs: &[(f64, f64)]) -> (f64, f64) {
    eigs.iter()
        .copied()
        .filter(|z| z.0.hypot(z.1) > 1e-9)
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |a, z| if z.0 > a.0 { z } else { a },
        )
}

/// The pitch pendulum mode (re, im in 1/s, rad/s) of the open-loop Jacobian: the complex
/// pair with frequency in 3–3.8 rad/s (roll is at ≈ 4.1 rad/s for balloon 1).
fn pitch_mode(eigs: &[(f64, f64)]) -> (f64, f64) {
    let m: Vec<_> = eigs
        .iter()
        .copied()
        .filter(|z| (3.0..3.8).contains(&z.1))
        .collect();
    assert_eq!(m.len(), 1, "one pitch mode in {eigs:?}");
    m[0]
}

/// Eigenvalues (rad/s) of the open-loop Jacobian at a steady vertical motion w (body m/s, +down).
fn open_loop_eigs(vehicle: &Vehicle, w_m_s: f64) -> Vec<(f64, f64)> {
    use fluxmap::blimp::linearize::jacobians;
    let x = euler_state(&Vec6::zeros(), &Vec6::new(0.0, 0.0, w_m_s, 0.0, 0.0, 0.0));
    let a = jacobians(vehicle, &x).unwrap().a;
    let mut e: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    e.sort_by(|p, q| q.1.abs().partial_cmp(&p.1.abs()).unwrap());
    e
}

/// Eigenvalues (1/s) of the continuous-time closed loop of `vehicle` under the cascade PID
/// tuned for `nominal` (P outer, PI inner; the small K_d and the 10 Hz sampling neglected),
/// linearized about steady vertical motion at `v_down_m_s` (NED, + = descending), θ = ψ = 0.
/// With `pitch_in_transform` false, the outer loop's NED → body rotation is taken without
/// the pitch (the ablation of the −V δθ term of u_d).
fn closed_loop_eigs(
    nominal: &Vehicle,
    vehicle: &Vehicle,
    v_down_m_s: f64,
    pitch_in_transform: bool,
) -> Vec<(f64, f64)> {
    use fluxmap::blimp::linearize::jacobians;
    use nalgebra::DMatrix;
    let cfg = PidAutopilotConfig::thesis_for(nominal).unwrap();
    let x = euler_state(
        &Vec6::zeros(),
        &Vec6::new(0.0, 0.0, v_down_m_s, 0.0, 0.0, 0.0),
    );
    let jac = jacobians(vehicle, &x).unwrap();
    let (k, kpsi) = (cfg.position_gain_per_s, cfg.heading_gain_per_s);
    // Errors e = C x: e_u = −k δx − V δθ − δu, e_w = −k δz − δw, e_r = −k_ψ δψ − δr.
    let mut c = DMatrix::<f64>::zeros(3, 12);
    c[(0, 0)] = -k;
    if pitch_in_transform {
        c[(0, 4)] = -v_down_m_s;
    }
    c[(0, 6)] = -1.0;
    c[(1, 2)] = -k;
    c[(1, 8)] = -1.0;
    c[(2, 5)] = -kpsi;
    c[(2, 11)] = -1.0;
    // Channels (T_comm, T_v', T_diff) → thrusters (starboard, port, vertical).
    let m = DMatrix::from_row_slice(3, 3, &[0.5, 0.0, -0.5, 0.5, 0.0, 0.5, 0.0, 1.0, 0.0]);
    let kp = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
        cfg.surge.kp,
        cfg.heave.kp,
        cfg.yaw.kp,
    ]));
    let ki = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
        cfg.surge.ki,
        cfg.heave.ki,
        cfg.yaw.ki,
    ]));
    let bm = &jac.b * &m;
    let mut a = DMatrix::<f64>::zeros(15, 15);
    let a_plant = DMatrix::from_fn(12, 12, |i, j| jac.a[(i, j)]);
    a.view_mut((0, 0), (12, 12))
        .copy_from(&(a_plant + &bm * &kp * &c));
    a.view_mut((0, 12), (12, 3)).copy_from(&(&bm * &ki));
    a.view_mut((12, 0), (3, 12)).copy_from(&c);
    let mut e: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    e.sort_by(|p, q| q.0.partial_cmp(&p.0).unwrap());
    e
}

fn case(i: usize) -> Vehicle {
    draw_case(&spec(), &scenario().vehicle, &Vec3::zeros(), i)
        .unwrap()
        .vehicle
}

#[test]
fn added_mass_destabilizes_the_open_loop_pitch_mode_on_the_descent() {
    let nominal = scenario().vehicle;
    let up = pitch_mode(&open_loop_eigs(&nominal, -0.22));
    let down = pitch_mode(&open_loop_eigs(&nominal, 0.22));
    println!("open loop pitch mode: ascent {up:?}, descent {down:?}");
    assert!(up.0 < -0.15 && down.0 > 0.1, "{up:?} {down:?}");
    // Without added mass (air density ×1e-6 in M_A only) the mode is the same both ways.
    let mut p = nominal.params().clone();
    p.air_density_kg_m3 *= 1e-6;
    let bare = Vehicle::new(p).unwrap();
    let (bu, bd) = (
        pitch_mode(&open_loop_eigs(&bare, -0.22)),
        pitch_mode(&open_loop_eigs(&bare, 0.22)),
    );
    println!("without added mass: ascent {bu:?}, descent {bd:?}");
    assert!(
        bu.0 < -0.02 && bd.0 < -0.02 && (bu.0 - bd.0).abs() < 0.005,
        "{bu:?} {bd:?}"
    );
}

#[test]
fn nominal_tuned_loop_is_unstable_on_the_descent_exactly_for_the_failed_draws() {
    let nominal = scenario().vehicle;
    for (label, v, fails) in [
        ("nominal", nominal.clone(), false),
        ("case 0", case(0), false),
        ("case 1", case(1), false),
        ("case 12", case(12), true),
        ("case 29", case(29), true),
        ("case 36", case(36), true),
    ] {
        let up = growth_rate(&closed_loop_eigs(&nominal, &v, -0.22, true));
        let down = growth_rate(&closed_loop_eigs(&nominal, &v, 0.22, true));
        println!("{label}: closed loop slowest mode ascent {up:?}, descent {down:?}");
        assert!(up.0 < 0.0, "{label} ascent {up:?}");
        if fails {
            assert!(
                down.0 > 0.03 && (3.0..3.8).contains(&down.1),
                "{label} {down:?}"
            );
        } else {
            assert!(down.0 < 0.0, "{label} {down:?}");
        }
    }
}

#[test]
fn case_12_flips_on_the_descent_without_any_disturbance() {
    let nominal = scenario().vehicle;
    let cfg = PidAutopilotConfig::thesis_for(&nominal).unwrap();
    let (log, err) = fly(&nominal, &case(12), cfg);
    let err = err.expect("case 12 fails");
    let t_end = *log.t.last().unwrap();
    println!("case 12: {err}");
    assert!(
        err.contains("singular") && (348.0..393.0).contains(&t_end),
        "{err}"
    );
    let peak = |a: f64, b: f64| {
        log.t
            .iter()
            .zip(&log.eta)
            .filter(|(t, _)| (a..b).contains(*t))
            .map(|(_, e)| e[4].abs().to_degrees())
            .fold(0.0, f64::max)
    };
    let (ascent, cruise) = (peak(0.0, 100.0), peak(100.0, 300.0));
    let (d1, d2) = (peak(320.0, 335.0), peak(335.0, 350.0));
    println!(
        "peak |θ|: ascent {ascent:.2}°, cruise {cruise:.2}°, descent 320–335 s {d1:.2}°, 335–350 s {d2:.2}°; growth {:.3} 1/s",
        (d2 / d1).ln() / 15.0
    );
    assert!(ascent < 2.0 && d2 > 2.0 * d1, "{ascent} {d1} {d2}");
    // The oscillation grows unsaturated: no thruster reaches its limit before the last
    // swings, so neither saturation nor anti-windup starts it.
    let first_saturated = (0..log.len())
        .find(|&k| log.saturated_at(k).iter().any(|&s| s))
        .map(|k| log.t[k]);
    println!("first saturated command at t = {first_saturated:?} s");
    assert!(
        first_saturated.is_none_or(|t| t > 350.0),
        "{first_saturated:?}"
    );
}

#[test]
fn descent_speed_margin_and_the_pitch_term_of_the_body_transform() {
    let nominal = scenario().vehicle;
    let rate = |v: &Vehicle, speed: f64, pitch: bool| {
        growth_rate(&closed_loop_eigs(&nominal, v, speed, pitch)).0
    };
    let c12 = case(12);
    for speed in [0.1, 0.15, 0.2, 0.3, 0.4] {
        println!(
            "v_down {speed}: nominal {:+.4} (no pitch term {:+.4}), case 12 {:+.4} (no pitch term {:+.4})",
            rate(&nominal, speed, true),
            rate(&nominal, speed, false),
            rate(&c12, speed, true),
            rate(&c12, speed, false)
        );
    }
    // The nominal loop holds the descent up to 0.3 m/s, case 12 only up to 0.15 m/s.
    assert!(rate(&nominal, 0.3, true) < 0.0 && rate(&nominal, 0.4, true) > 0.0);
    assert!(rate(&c12, 0.15, true) < 0.0 && rate(&c12, 0.2, true) > 0.0);
    // The pitch term of Rᵀ (u_d = −V sin θ on a pitched descent) is what stabilizes:
    // without it the nominal vehicle is unstable already at the route's 0.22 m/s.
    assert!(rate(&nominal, 0.22, false) > 0.1);
    assert!(rate(&c12, 0.22, false) > rate(&c12, 0.22, true));
}

#[test]
fn linear_growth_rate_picks_the_runs_that_flip_among_the_first_100() {
    let nominal = scenario().vehicle;
    let flagged: Vec<usize> = (0..100)
        .filter(|&i| growth_rate(&closed_loop_eigs(&nominal, &case(i), 0.22, true)).0 > 0.04)
        .collect();
    // The 100-run study (validation/blimp.md#why-perturbed-vehicles-flip-on-the-descent) fails exactly cases 12, 29 and 36.
    assert_eq!(flagged, vec![12, 29, 36]);
}

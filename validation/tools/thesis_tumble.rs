//! The thesis-moment tumble on the lifted 400 s route (validation/blimp.md#the-thesis-moment-tumble): the shipped scenario
//! scenarios/pid-400s-lifted.toml (balloon 1, PID autopilot, m_b = [1, 0, 1] A·m²) in the
//! FCC-hh map, with Euler-angle and quaternion attitude, plus the numbers that explain it.
//!
//! Run: `cargo run --release --example thesis_tumble -- [MAP.h5] [mx my mz]`
//! (default map cavern-field.h5, made by `fluxmap fieldmap`; default moment [1, 0, 1]).
//!
//! Printed: the pendulum's restoring capacity z_G W, the thrusters' pitch authority, the
//! magnetic pitch torque along the *reference* at level attitude (what a vehicle that stayed
//! level would feel, the thesis's fig. 5.7 situation), and for each attitude representation
//! the outcome, tilt history and tracking error. A last pair of runs uses an
//! **investigation-only** vehicle with the pitch/roll inertia and damping implied by the
//! thesis's pendulum mode (validation/blimp.md#linearization-about-hover-against-the-thesis: ≈0.21 kg·m², −0.108 s⁻¹) to see whether that
//! model difference alone explains the thesis's survival; it is not a shipped vehicle.

use fluxmap::blimp::Vec6;
use fluxmap::blimp::magnetic::{MagneticLoad, magnetic_wrench, position_fcc};
use fluxmap::blimp::route::level_reference;
use fluxmap::blimp::scenario::{Scenario, fly_into};
use fluxmap::blimp::sim::log::SimLog;
use fluxmap::blimp::sim::runner::Attitude;
use fluxmap::blimp::vehicle::Vehicle;
use fluxmap::field::interp::FieldMap;
use fluxmap::math::{FieldSource, Vec3};

/// Tilt of body z from the vertical (rad): acos(cos φ cos θ).
fn tilt(eta: &Vec6) -> f64 {
    (eta[3].cos() * eta[4].cos()).clamp(-1.0, 1.0).acos()
}

/// The scenario flown by `v` (its PID tuned for `v`) under `moment` in `map`.
fn run(sc: &Scenario, v: &Vehicle, map: &FieldMap, moment: Vec3, attitude: Attitude) {
    let load = MagneticLoad::BodyMoment(moment);
    let sc = Scenario {
        vehicle: v.clone(),
        attitude,
        ..sc.clone()
    };
    let mut log = SimLog::new();
    let outcome = fly_into(&sc, v, Some(&load), Some(map), &mut log);
    let n = log.len();
    let tilts: Vec<f64> = log.eta.iter().map(tilt).collect();
    let (k_max, max_tilt) =
        tilts.iter().enumerate().fold(
            (0, 0.0f64),
            |(km, m), (k, &t)| if t > m { (k, t) } else { (km, m) },
        );
    let first_30 = tilts.iter().position(|&t| t > 30f64.to_radians());
    let pos_err: Vec<f64> = log
        .error
        .iter()
        .map(|e| e.fixed_rows::<3>(0).norm())
        .collect();
    let max_err = pos_err.iter().copied().fold(0.0, f64::max);
    let peak_ty = log
        .disturbance
        .iter()
        .map(|d| d[4].abs())
        .fold(0.0, f64::max);
    let peak_t = log
        .disturbance
        .iter()
        .map(|d| d.fixed_rows::<3>(3).norm())
        .fold(0.0, f64::max);
    println!(
        "  attitude {attitude:?}: {}",
        match &outcome {
            Ok(_) => "completed".to_string(),
            Err(e) => format!("FAILED: {e}"),
        }
    );
    println!(
        "    samples {n}, last t = {:.1} s; max tilt {:.1}° at t = {:.1} s; first tilt > 30° at {}",
        log.t.last().copied().unwrap_or(0.0),
        max_tilt.to_degrees(),
        log.t.get(k_max).copied().unwrap_or(0.0),
        first_30.map_or("never".into(), |k| format!("t = {:.1} s", log.t[k]))
    );
    println!(
        "    max |p_d − p| {max_err:.3} m; peak |τ_y| {peak_ty:.4} N·m, peak |τ| {peak_t:.4} N·m; \
         max |command| {:.3} N",
        log.commands_n.iter().map(|c| c.abs()).fold(0.0, f64::max)
    );
    if n > 0 {
        // Tilt and error at a few instants, to see whether it recovers.
        for t_probe in [
            100.0, 150.0, 152.0, 153.0, 160.0, 200.0, 250.0, 300.0, 350.0, 400.0,
        ] {
            let k = (t_probe / 0.1f64).round() as usize;
            if k < n {
                let e = &log.eta[k];
                println!(
                    "    t = {:5.1} s: tilt {:6.1}°, φ {:7.1}°, θ {:6.1}°, ψ {:7.1}°, |e_p| {:8.3} m, τ_y {:+.4} N·m",
                    log.t[k],
                    tilts[k].to_degrees(),
                    e[3].to_degrees(),
                    e[4].to_degrees(),
                    e[5].to_degrees(),
                    pos_err[k],
                    log.disturbance[k][4]
                );
            }
        }
        let tail = (300.0 / 0.1) as usize;
        if n > tail {
            let late_tilt = tilts[tail..].iter().copied().fold(0.0, f64::max);
            let late_err = pos_err[tail..].iter().copied().fold(0.0, f64::max);
            println!(
                "    t ≥ 300 s: max tilt {:.2}°, max |e_p| {late_err:.3} m",
                late_tilt.to_degrees()
            );
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let map_path = args.first().cloned().unwrap_or("cavern-field.h5".into());
    let moment = if args.len() >= 4 {
        let f = |i: usize| args[i].parse::<f64>().expect("moment component");
        Vec3::new(f(1), f(2), f(3))
    } else {
        Vec3::new(1.0, 0.0, 1.0)
    };
    let root = env!("CARGO_MANIFEST_DIR");
    let sc = fluxmap::io::files::scenario_toml::load_scenario(
        format!("{root}/scenarios/pid-400s-lifted.toml").as_ref(),
    )
    .expect("shipped scenario");
    let map = fluxmap::io::files::field_map::read_field_map(&map_path)
        .expect("field map")
        .into_field_map()
        .expect("valid map");
    let v = &sc.vehicle;
    let p = v.params();
    let w = v.weight_n();
    let z_g = p.cg_m.z;
    let th = v.thrusters();
    let pitch_authority: f64 = th
        .iter()
        .map(|t| t.wrench_per_newton()[4].abs() * t.max_thrust_n)
        .sum();
    println!(
        "vehicle {}: W = {w:.4} N, B = {:.4} N, z_G = {z_g} m",
        p.name, p.buoyancy_n
    );
    println!(
        "  pendulum restoring capacity z_G W = {:.4} N·m (at θ = 90°); thrusters' pitch authority \
         Σ|M per N|·T_max = {pitch_authority:.4} N·m (the PID does not use it for pitch)",
        z_g * w
    );
    println!(
        "  I_y = {} kg·m², M_55 (with added mass) = {:.5} kg·m², pendulum ω = {:.3} rad/s",
        p.inertia_kgm2[(1, 1)],
        v.mass_matrix()[(4, 4)],
        (z_g * w / v.mass_matrix()[(4, 4)]).sqrt()
    );
    // Magnetic torque along the reference at level attitude.
    let reference = level_reference(&sc.route);
    let load = MagneticLoad::BodyMoment(moment);
    let (mut peak, mut t_peak, mut b_at) = (0.0f64, 0.0, Vec3::zeros());
    let mut above = 0usize;
    for k in 0..=4000 {
        let t = k as f64 * 0.1;
        let eta = reference(t).eta;
        let wr = magnetic_wrench(&load, &eta, &[], &map);
        let ty = wr.torque_body_n_m.y;
        if ty.abs() > z_g * w {
            above += 1;
        }
        if ty.abs() > peak.abs() {
            peak = ty;
            t_peak = t;
            b_at = map.field_and_jacobian(&[position_fcc(&eta)])[0].b;
        }
    }
    println!(
        "  moment {moment:?} A·m²: along the reference at level attitude peak τ_y = {peak:+.4} N·m \
         at t = {t_peak:.1} s (B_FCC = [{:.4}, {:.4}, {:.4}] T, |B| = {:.4} T); |τ_y| > z_G W for \
         {:.1} s of 400 s",
        b_at.x,
        b_at.y,
        b_at.z,
        b_at.norm(),
        above as f64 * 0.1
    );
    for attitude in [Attitude::Euler, Attitude::Quaternion] {
        run(&sc, v, &map, moment, attitude);
    }
    // Investigation only: the thesis's implied pitch/roll inertia and pendulum damping.
    let mut q = p.clone();
    q.inertia_kgm2[(0, 0)] = 0.21;
    q.inertia_kgm2[(1, 1)] = 0.21;
    let big = Vehicle::new(q.clone()).unwrap();
    let m55 = big.mass_matrix()[(4, 4)];
    q.linear_damping[3] = 2.0 * 0.108 * m55;
    q.linear_damping[4] = 2.0 * 0.108 * m55;
    let big = Vehicle::new(q).unwrap();
    println!(
        "investigation vehicle: I_x = I_y = 0.21 kg·m² (M_55 = {m55:.4}), D_p = D_q = {:.4} \
         kg·m²/s: pendulum ω = {:.3} rad/s",
        big.params().linear_damping[4],
        (z_g * w / m55).sqrt()
    );
    for attitude in [Attitude::Euler, Attitude::Quaternion] {
        run(&sc, &big, &map, moment, attitude);
    }
}

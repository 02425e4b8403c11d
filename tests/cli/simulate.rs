//! End-to-end tests of `fluxmap simulate`: a short route near the cavern end (z ≈ −35 m,
//! clear of the detector) in a coarse map of the FCC-hh coils made by `fluxmap fieldmap`,
//! and clean failures (message naming the problem, non-zero exit, no output file).

use crate::cli_common;
use cli_common::{fcc_map, fluxmap, fluxmap_json, only_files, read_csv, repo, stderr};

use std::path::Path;

/// A short route: rise 4 m at z = −40 m, fly 10 m along +z, descend (FCC), 80 s in all.
/// A small moment (A·m²): the thesis's [1, 0, 1] tumbles the vehicle (see the report).
const MOMENT: &str = "[1e-3, 0, 1e-3]";

const ROUTE: &str = "via_fcc_m = [[0, -10, -40], [0, -6, -40], [0, -6, -30], [0, -10, -30]]";

fn scenario(dir: &Path, vehicle: &str, route: &str, durations: &str, extra: &str) {
    let text = format!(
        "vehicle = {vehicle:?}\n\n[route]\n{route}\ndurations_s = {durations}\n\
         blends_s = [5, 10, 10, 5]\ndt_s = 0.1\n{extra}\n[controller]\nkind = \"pid\"\n\n\
         [disturbance]\nbody_moment_am2 = {MOMENT}\nmap = \"map.h5\"\n"
    );
    std::fs::write(dir.join("s.toml"), text).unwrap();
}

/// A coarse map of the built-in FCC-hh magnet around the short route.
fn map(dir: &Path, z: &str) {
    fcc_map(dir, "-2:2:5", "-12:0:13", z);
}

fn setup(route: &str, durations: &str, extra: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    map(dir.path(), "-42:-28:15");
    let vehicle = repo("vehicles/balloon1.toml");
    scenario(dir.path(), &vehicle, route, durations, extra);
    dir
}

/// Runs the scenario of `dir`; asserts failure with every `needles` in stderr and no new file.
fn fails(dir: &Path, needles: &[&str]) {
    let before = only_files(dir);
    let o = fluxmap(&["simulate", "s.toml", "--out", "run.csv", "--json"], dir);
    assert!(!o.status.success());
    assert!(o.stdout.is_empty());
    let err = stderr(&o);
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err}");
    }
    assert_eq!(only_files(dir), before, "{err}");
}

#[test]
fn short_route_in_a_coarse_map_writes_the_time_series_and_summary() {
    let dir = setup(ROUTE, "[20, 40, 20]", "");
    let j = fluxmap_json(
        &["simulate", "s.toml", "--out", "run.csv", "--json"],
        dir.path(),
    );
    let text = std::fs::read_to_string(dir.path().join("run.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let thrusters = ["starboard", "port", "vertical"].map(String::from);
    let expect = fluxmap::io::files::run_csv::run_csv_header(&thrusters);
    assert_eq!(header, expect.split(',').collect::<Vec<_>>());
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 801, "80 s at 10 Hz, both ends");
    assert!(rows.iter().all(|r| r.len() == header.len()));
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let last = rows.last().unwrap();
    assert!((last[col("t_s")] - 80.0).abs() < 1e-9);
    // Reference end = last via point in NED: north = FCC z, down = −FCC y.
    assert!((last[col("des_x_m")] + 30.0).abs() < 1e-9);
    assert!((last[col("des_z_m")] - 10.0).abs() < 1e-9);
    // The field is on: B at the CV is nonzero and the magnetic torque follows m × B.
    let bmax = rows
        .iter()
        .map(|r| r[col("Bz_cv_fcc_T")].abs())
        .fold(0.0, f64::max);
    assert!(bmax > 1e-2, "|Bz| max {bmax}");
    // Independent check of the logged wrench: τ = m_b × B_body, B_body = R_bfᵀ B_fcc, F = 0
    // would be wrong (G ≠ 0), so only the torque is recomputed from the logged B and pose.
    let m_b = fluxmap::math::Vec3::new(1e-3, 0.0, 1e-3);
    for r in &rows {
        let rot = fluxmap::field::disturbance::body_to_fcc(
            r[col("phi_rad")],
            r[col("theta_rad")],
            r[col("psi_rad")],
        );
        let b_fcc = fluxmap::math::Vec3::new(
            r[col("Bx_cv_fcc_T")],
            r[col("By_cv_fcc_T")],
            r[col("Bz_cv_fcc_T")],
        );
        let tau = m_b.cross(&(rot.transpose() * b_fcc));
        for (k, name) in ["Mx_mag_body_Nm", "My_mag_body_Nm", "Mz_mag_body_Nm"]
            .iter()
            .enumerate()
        {
            assert!(
                (r[col(name)] - tau[k]).abs() <= 1e-12,
                "{name} at t = {}",
                r[0]
            );
        }
    }
    let s = &j["summary"];
    let rms = s["rms_position_error_m"].as_f64().unwrap();
    let max = s["max_position_error_m"].as_f64().unwrap();
    println!("short route: rms {rms} m, max {max} m, json {j}");
    // Measured 0.00297 m RMS, 0.00756 m max (the report); bounds at 2×.
    assert!(rms > 0.0 && rms < 0.006, "rms {rms}");
    assert!(max < 0.015, "max {max}");
    let peak = j["peak_magnetic_torque_body_nm"].as_array().unwrap();
    assert!(peak.iter().any(|t| t.as_f64().unwrap().abs() > 1e-6));
}

#[test]
fn route_through_the_detector_is_refused() {
    let dir = setup(
        "via_fcc_m = [[0, -10, -40], [0, -6, -40], [0, -6, -20], [0, -10, -20]]",
        "[20, 40, 20]",
        "",
    );
    fails(
        dir.path(),
        &["hits the detector envelope at t = ", "(0, -6,"],
    );
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let dir = setup(ROUTE, "[20, 40, 20]", "colour = \"red\"");
    fails(dir.path(), &["s.toml:8:", "colour"]);
}

#[test]
fn negative_vehicle_mass_is_refused() {
    let dir = setup(ROUTE, "[20, 40, 20]", "");
    let text = std::fs::read_to_string(repo("vehicles/balloon1.toml")).unwrap();
    let bad = regex_free_replace_mass(&text);
    std::fs::write(dir.path().join("v.toml"), bad).unwrap();
    scenario(dir.path(), "v.toml", ROUTE, "[20, 40, 20]", "");
    fails(dir.path(), &["v.toml:", "mass_kg"]);
}

/// balloon1.toml with `mass_kg = -0.058`.
fn regex_free_replace_mass(text: &str) -> String {
    text.lines()
        .map(|l| {
            if l.trim_start().starts_with("mass_kg") {
                "mass_kg = -0.058".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn zero_and_negative_durations_are_refused() {
    for d in ["[20, 0, 20]", "[20, -5, 20]"] {
        let dir = setup(ROUTE, d, "");
        fails(dir.path(), &["s.toml:", "route", "duration"]);
    }
}

#[test]
fn map_not_covering_the_route_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    map(dir.path(), "-42:-35:8");
    scenario(
        dir.path(),
        &repo("vehicles/balloon1.toml"),
        ROUTE,
        "[20, 40, 20]",
        "",
    );
    fails(dir.path(), &["map.h5", "t ="]);
}

/// The shipped scenarios, in a coarse map of the whole route (3×14×29 points): the thesis
/// route as written grazes the detector envelope and is refused before anything runs; the
/// lifted route clears it, and under the thesis moment m_b = [1, 0, 1] A·m² the magnetic
/// pitch torque (≈0.3 N·m against ≈0.1 N·m of pendulum restoring and 0.3 N thrusters)
/// tumbles the vehicle through θ = −90° half-way along the flight leg (validation/blimp.md#pid-runs-on-the-lifted-route).
#[test]
fn shipped_scenarios_report_the_detector_contact_and_the_thesis_moment_tumble() {
    let dir = tempfile::tempdir().unwrap();
    fcc_map(dir.path(), "-2:2:3", "-12:14:14", "-42:42:29");
    let run = |name: &str| {
        fluxmap(
            &[
                "simulate",
                &repo(&format!("scenarios/{name}")),
                "--map",
                "map.h5",
                "--out",
                "run.csv",
            ],
            dir.path(),
        )
    };
    let o = run("pid-400s.toml");
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("hits the detector envelope at t = 136.5 s"),
        "{err}"
    );
    let o = run("pid-400s-lifted.toml");
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("Euler-angle kinematics singular"), "{err}");
    let t = error_time(&err);
    // The tumble starts on the flight leg (t = 100–300 s), where the field is strong.
    assert!((100.0..300.0).contains(&t), "{err}");
    assert_eq!(only_files(dir.path()), vec!["map.h5"]);
}

// ---------------------------------------------------------------------------------------
// Controllers, per-motor load, thruster override and hold (scenario kinds of validation/blimp.md#scenario-controllers-and-per-motor-load).

/// The coarse whole-route map of the shipped-scenario test (3×14×29 points).
fn whole_route_map(dir: &Path) {
    fcc_map(dir, "-2:2:3", "-12:14:14", "-42:42:29");
}

/// Runs a shipped scenario with `--map map.h5 --json`; the JSON on success, else stderr.
fn run_shipped(dir: &Path, name: &str) -> Result<serde_json::Value, String> {
    let o = fluxmap(
        &[
            "simulate",
            &repo(&format!("scenarios/{name}")),
            "--map",
            "map.h5",
            "--out",
            "run.csv",
            "--json",
        ],
        dir,
    );
    if o.status.success() {
        Ok(serde_json::from_slice(&o.stdout).unwrap())
    } else {
        Err(stderr(&o))
    }
}

fn summary_f64(j: &serde_json::Value, key: &str) -> f64 {
    j["summary"][key].as_f64().unwrap()
}

/// The time "at t = … s" of a runner error on the `error:` line (stderr also carries clearance
/// warnings with "at t = ").
fn error_time(err: &str) -> f64 {
    err.split("error: ")
        .nth(1)
        .and_then(|s| s.split("at t = ").nth(1))
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no time in {err}"))
}

/// The 120 s computed-torque scenarios with m_b = [2, 2, 2] A·m²: the thesis route is refused
/// at the detector; the real three-thruster blimp tumbles during the rise (computed torque's
/// 7.75 rad/s loop against an unactuated pitch pendulum: it tumbles without a field too,
/// validation/blimp.md#scenario-controllers-and-per-motor-load); the fully actuated vehicle with feed-forward tracks to millimetres and
/// its moment thrusters carry minus the logged magnetic torque (feed-forward).
#[test]
fn shipped_computed_torque_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    whole_route_map(dir.path());
    let err = run_shipped(dir.path(), "ct-120s.toml").unwrap_err();
    assert!(
        err.contains("hits the detector envelope at t = 41 s"),
        "{err}"
    );
    let err = run_shipped(dir.path(), "ct-120s-lifted.toml").unwrap_err();
    assert!(err.contains("Euler-angle kinematics singular"), "{err}");
    let t = error_time(&err);
    assert!(t < 30.0, "tumbles in the rise: {err}");
    println!("ct-120s-lifted (3 thrusters): {err}");

    let j = run_shipped(dir.path(), "ct-120s-lifted-ideal.toml").unwrap();
    println!("ct-120s-lifted-ideal: {j}");
    let (rms, max) = (
        summary_f64(&j, "rms_position_error_m"),
        summary_f64(&j, "max_position_error_m"),
    );
    assert_eq!(j["summary"]["samples"].as_u64(), Some(1201));
    assert_eq!(summary_f64(&j, "saturation_time_s"), 0.0);
    assert!(rms > 0.0 && rms < 2e-3, "rms {rms}");
    assert!(max < 6e-3, "max {max}");
    assert_eq!(j["thrusters_override"]["thrusters"], "ideal_six_axis");
    let (header, rows) = read_csv(&dir.path().join("run.csv"));
    assert!(header.contains(&"thrust_yaw_N".to_string()), "{header:?}");
    // Ideal six-axis thrusters: τ_K = −T_roll, τ_M = T_pitch, τ_N = T_yaw (unit arms, their
    // forces cancelled by the x, y, z thrusters). With the magnetic torque fed forward and the
    // attitude held at 0, the moment thrusters carry minus the magnetic torque plus the small
    // feedback and model terms: their sum stays within 5 % of the peak torque.
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for r in &rows {
        let tau = [
            -r[col("thrust_roll_N")],
            r[col("thrust_pitch_N")],
            r[col("thrust_yaw_N")],
        ];
        let mag = [
            r[col("Mx_mag_body_Nm")],
            r[col("My_mag_body_Nm")],
            r[col("Mz_mag_body_Nm")],
        ];
        for k in 0..3 {
            worst = worst.max((tau[k] + mag[k]).abs());
            peak = peak.max(mag[k].abs());
        }
    }
    println!("feed-forward: max |τ_thrust + τ_mag| = {worst:e} N·m, peak |τ_mag| = {peak:e}");
    assert!(peak > 0.05, "the field acts: {peak}");
    assert!(worst < 0.05 * peak, "{worst} vs {peak}");

    // Per-motor load: the hard flip of the cover moments makes the wrench jump within a
    // control period, which feed-forward at the instant cannot cancel. In the real map the run
    // completes at the margin (max attitude error 0.62 rad, validation/blimp.md#scenario-controllers-and-per-motor-load); in this coarse
    // map it tumbles on the flight leg.
    let err = run_shipped(dir.path(), "ct-120s-lifted-ideal-motors.toml").unwrap_err();
    println!("ct-120s-lifted-ideal-motors (coarse map): {err}");
    assert!(err.contains("Euler-angle kinematics singular"), "{err}");
    assert!((30.0..90.0).contains(&error_time(&err)), "{err}");
}

/// LQR on the lifted 400 s route: under the thesis moment it tumbles on the flight leg like
/// the PID autopilot (the shipped file), and it tracks the short route in a small moment.
#[test]
fn shipped_lqr_scenario_and_lqr_tracks_the_short_route() {
    let dir = tempfile::tempdir().unwrap();
    whole_route_map(dir.path());
    let err = run_shipped(dir.path(), "lqr-400s-lifted.toml").unwrap_err();
    assert!(err.contains("Euler-angle kinematics singular"), "{err}");
    let t = error_time(&err);
    assert!((100.0..300.0).contains(&t), "{err}");

    let dir = setup(ROUTE, "[20, 40, 20]", "");
    let text = std::fs::read_to_string(dir.path().join("s.toml"))
        .unwrap()
        .replace("kind = \"pid\"", "kind = \"lqr\"");
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let j = fluxmap_json(
        &["simulate", "s.toml", "--out", "run.csv", "--json"],
        dir.path(),
    );
    println!("lqr short route: {j}");
    assert_eq!(j["controller"]["kind"], "lqr");
    let (rms, max) = (
        summary_f64(&j, "rms_position_error_m"),
        summary_f64(&j, "max_position_error_m"),
    );
    assert!(rms > 0.0 && rms < 0.02, "rms {rms}");
    assert!(max < 0.04, "max {max}");
    // It ends on the last via point (NED: north −30 m, down 10 m).
    let (header, rows) = read_csv(&dir.path().join("run.csv"));
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let last = rows.last().unwrap();
    assert!(
        (last[col("x_m")] + 30.0).abs() < 0.02,
        "{}",
        last[col("x_m")]
    );
    assert!(
        (last[col("z_m")] - 10.0).abs() < 0.02,
        "{}",
        last[col("z_m")]
    );
}

/// Station keeping holds the `[hold]` point; its PD has no integral, so the steady forward
/// offset is what the surge PD must push against: K_p,x e_x = (W − B) sin θ − X_mag, the
/// body-x part of the excess weight at the pitch the magnetic torque sets, minus the magnetic
/// force (K_p,x = M₁₁ ω², ω = 0.5 rad/s).
#[test]
fn shipped_station_keeping_scenario_holds_with_the_pd_offset() {
    let dir = tempfile::tempdir().unwrap();
    whole_route_map(dir.path());
    let j = run_shipped(dir.path(), "station-hold.toml").unwrap();
    println!("station-hold: {j}");
    assert_eq!(j["controller"]["kind"], "station_keeping");
    assert_eq!(j["summary"]["samples"].as_u64(), Some(1201));
    let (header, rows) = read_csv(&dir.path().join("run.csv"));
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let last = rows.last().unwrap();
    // The hold point in NED: north −30 m, down 5 m; the reference never moves.
    assert!(
        rows.iter()
            .all(|r| r[col("des_x_m")] == -30.0 && r[col("des_z_m")] == 5.0)
    );
    let v = fluxmap::io::files::vehicle_toml::load_vehicle(repo("vehicles/balloon1.toml").as_ref())
        .unwrap();
    let kp = v.mass_matrix()[(0, 0)] * 0.25;
    let excess = v.weight_n() - v.buoyancy_n();
    let push = excess * last[col("theta_rad")].sin() - last[col("Fx_mag_body_N")];
    let offset = last[col("err_x_m")];
    println!(
        "station offset {offset} m, (W − B) sin θ − X_mag over K_p {} m",
        push / kp
    );
    assert!(offset.abs() > 1e-3, "{offset}");
    assert!(
        (kp * offset - push).abs() < 0.02 * push.abs(),
        "{offset} vs {}",
        push / kp
    );
    assert!(last[col("err_z_m")].abs() < 0.1 * offset.abs());
}

/// Scenario-file errors of the new tables: each names the key and its line, no output.
#[test]
fn controller_and_disturbance_errors_name_the_key_and_line() {
    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "kind = \"pid\"",
            "kind = \"mpc\"",
            &["s.toml:10:", "controller.kind", "mpc"],
        ),
        (
            "kind = \"pid\"",
            "kind = \"pid\"\nkp_per_s2 = 3",
            &["s.toml:11:", "controller.kp_per_s2", "\"pid\""],
        ),
        (
            "kind = \"pid\"",
            "kind = \"lqr\"\nfeed_forward = false",
            &["s.toml:11:", "controller.feed_forward", "\"lqr\""],
        ),
        (
            "map = \"map.h5\"",
            "map = \"map.h5\"\nmotors = \"default\"",
            &["s.toml:15:", "disturbance.motors", "not both"],
        ),
        (
            "map = \"map.h5\"",
            "map = \"map.h5\"\nrotor_rate_deg_s = 5",
            &["s.toml:15:", "disturbance.rotor_rate_deg_s", "motors"],
        ),
        (
            "kind = \"pid\"",
            "kind = \"station_keeping\"\nmedian_window = 4",
            &["s.toml:11:", "controller.median_window", "odd"],
        ),
    ];
    for (from, to, needles) in cases {
        let dir = setup(ROUTE, "[20, 40, 20]", "");
        let path = dir.path().join("s.toml");
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replacen(from, to, 1);
        std::fs::write(&path, text).unwrap();
        fails(dir.path(), needles);
    }
    // A [hold] next to the [route].
    let dir = setup(
        ROUTE,
        "[20, 40, 20]",
        "[hold]\nposition_fcc_m = [0, -6, -35]\nduration_s = 10\n",
    );
    fails(dir.path(), &["s.toml:10:", "hold", "not both"]);
}

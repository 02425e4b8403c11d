//! `blimp::feasibility`: the exact worst cases over orientation against brute-force sampling
//! of the moment direction with the balance solved by hand (SPEC §5 rows), a uniform-field
//! case in closed form, linearity in m0, and parameter errors.

use fluxmap::blimp::feasibility::{
    FeasibilityError, FeasibilityModel, FeasibilityParams, worst_force_component,
    worst_torque_component,
};
use fluxmap::blimp::linearize::hover_trim;
use fluxmap::blimp::thrusters::ideal_six_axis;
use fluxmap::blimp::vehicle::Vehicle;
use fluxmap::field::disturbance::{body_to_fcc, dipole_force, dipole_torque};
use fluxmap::io::files::vehicle_toml::load_vehicle;
use fluxmap::math::{Mat3, Vec3};

fn balloon1() -> Vehicle {
    load_vehicle(std::path::Path::new("vehicles/balloon1.toml")).unwrap()
}

fn params(m0: f64) -> FeasibilityParams {
    FeasibilityParams {
        moment_max_am2: m0,
        fixed_moment_body_am2: Vec3::zeros(),
        tilt_max_rad: 10f64.to_radians(),
        drift_max_m_s: 0.1,
        yaw_rad: 0.0,
    }
}

/// Unit vectors on a θ–φ grid of the sphere (midpoint rule in θ).
fn directions(n_theta: usize, n_phi: usize) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(n_theta * n_phi);
    for i in 0..n_theta {
        let th = std::f64::consts::PI * (i as f64 + 0.5) / n_theta as f64;
        for j in 0..n_phi {
            let ph = std::f64::consts::TAU * j as f64 / n_phi as f64;
            out.push(Vec3::new(
                th.sin() * ph.cos(),
                th.sin() * ph.sin(),
                th.cos(),
            ));
        }
    }
    out
}

/// A source-free-looking but arbitrary field sample (G need not be symmetric here).
fn sample() -> (Vec3, Mat3) {
    (
        Vec3::new(0.21, -0.63, 0.35),
        Mat3::new(0.02, -0.05, 0.01, 0.04, 0.03, -0.06, 0.015, 0.07, -0.05),
    )
}

/// The Blimpduino balance of SPEC §5 solved by hand for one body wrench (small tilt):
/// [T_s, T_p, T_v, sin φ, sin θ, Y_r].
fn by_hand(v: &Vehicle, f: Vec3, t: Vec3) -> [f64; 6] {
    let ts = v.thrusters();
    let (d_y, d_z) = (ts[0].position_m.y, ts[0].position_m.z);
    let f_g = v.weight_n();
    let excess = f_g - v.buoyancy_n();
    let z_g = v.params().cg_m.z;
    let t_v = -excess - f.z;
    let s_phi = t.x / (z_g * f_g);
    let s_theta = (t.y - d_z * f.x) / (z_g * f_g - d_z * excess);
    let sum = excess * s_theta - f.x;
    let diff = t.z / d_y;
    let y_r = f.y + excess * s_phi;
    [
        (sum + diff) / 2.0,
        (sum - diff) / 2.0,
        t_v,
        s_phi,
        s_theta,
        y_r,
    ]
}

#[test]
fn per_axis_worst_cases_match_brute_force_orientations() {
    let (b, g) = sample();
    let m0 = 1.7;
    let dirs = directions(300, 600);
    for axis in 0..3 {
        let (mut f, mut t) = (0.0f64, 0.0f64);
        for d in &dirs {
            let m = m0 * d;
            f = f.max(dipole_force(&g, &m)[axis].abs());
            t = t.max(dipole_torque(&b, &m)[axis].abs());
        }
        let fe = worst_force_component(&g, axis, m0);
        let te = worst_torque_component(&b, axis, m0);
        assert!(fe >= f && (fe - f) / fe < 2e-4, "F_{axis}: {fe} vs {f}");
        assert!(te >= t && (te - t) / te < 2e-4, "τ_{axis}: {te} vs {t}");
    }
}

#[test]
fn trim_is_the_hover_trim_and_the_pendulum_hangs_level() {
    let v = balloon1();
    let model = FeasibilityModel::new(&v, params(1.0)).unwrap();
    let hover = hover_trim(&v).unwrap();
    for (a, b) in model.trim()[..3].iter().zip(&hover.commands_n) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // The vertical thruster carries the excess weight 0.058·9.81 − 0.3532 N, upwards (−z).
    assert!((model.trim()[2] + (0.058 * 9.81 - 0.3532)).abs() < 1e-12);
    assert!(model.trim()[3..].iter().all(|x| x.abs() < 1e-15));
    assert_eq!(
        model.channels(),
        [
            "starboard",
            "port",
            "vertical",
            "roll_tilt",
            "pitch_tilt",
            "sway_drift"
        ]
    );
}

#[test]
fn worst_demands_match_brute_force_with_the_balance_solved_by_hand() {
    let v = balloon1();
    let (b, g) = sample();
    let m0 = 0.8;
    let yaw = 30f64.to_radians();
    let fixed = Vec3::new(0.2, -0.1, 0.3);
    let model = FeasibilityModel::new(
        &v,
        FeasibilityParams {
            fixed_moment_body_am2: fixed,
            yaw_rad: yaw,
            ..params(m0)
        },
    )
    .unwrap();
    let worst = model.worst_demands(&b, &g);
    let r = body_to_fcc(0.0, 0.0, yaw);
    let (b_body, g_body) = (r.transpose() * b, r.transpose() * g * r);
    let mut brute = [0.0f64; 6];
    for d in directions(240, 480) {
        let m = fixed + m0 * d;
        let q = by_hand(&v, dipole_force(&g_body, &m), dipole_torque(&b_body, &m));
        for (w, q) in brute.iter_mut().zip(q) {
            *w = w.max(q.abs());
        }
    }
    for i in 0..6 {
        let (e, s) = (worst[i], brute[i]);
        assert!(
            e >= s * (1.0 - 1e-12) && (e - s) / e < 3e-4,
            "quantity {i}: exact {e} vs sampled {s}"
        );
    }
}

#[test]
fn uniform_field_along_the_hull_gives_the_closed_form_demands() {
    // B = B0 along FCC z = body x (heading 0), no gradient: no force, no roll torque;
    // pitch M = m_z B0 and yaw N = −m_y B0.
    let v = balloon1();
    let (b0, m0) = (0.63, 1.0);
    let model = FeasibilityModel::new(&v, params(m0)).unwrap();
    let mut ratio = [0.0; 6];
    model.ratios(&Vec3::new(0.0, 0.0, b0), &Mat3::zeros(), &mut ratio);
    let ts = v.thrusters();
    let (d_y, d_z) = (ts[0].position_m.y, ts[0].position_m.z);
    let (f_g, excess, z_g) = (v.weight_n(), v.weight_n() - v.buoyancy_n(), 0.1858);
    let k_pitch = z_g * f_g - d_z * excess;
    let surge = m0 * b0 * ((excess / (2.0 * k_pitch)).powi(2) + (0.5 / d_y).powi(2)).sqrt();
    let expect = [
        surge / 0.3,
        surge / 0.3,
        excess / 0.3,
        0.0,
        m0 * b0 / k_pitch / 10f64.to_radians().sin(),
        0.0,
    ];
    for i in 0..6 {
        assert!(
            (ratio[i] - expect[i]).abs() < 1e-12 * expect[i].max(1.0),
            "channel {i}: {} vs {}",
            ratio[i],
            expect[i]
        );
    }
    // The pitch stiffness is cut to a third by the surge pair cancelling the hull's lean.
    assert!((k_pitch - 0.0330).abs() < 5e-4, "{k_pitch}");
    let batch = model.evaluate_batch(&[Vec3::new(0.0, 0.0, b0)], &[Mat3::zeros()]);
    assert_eq!(batch.feasible, [false]);
    assert_eq!(batch.limiting, [4]);
}

#[test]
fn demands_beyond_the_trim_scale_linearly_with_m0() {
    let v = balloon1();
    let (b, g) = sample();
    let one = FeasibilityModel::new(&v, params(1.0)).unwrap();
    let trim: Vec<f64> = one.trim().iter().map(|x| x.abs()).collect();
    let d1 = one.worst_demands(&b, &g);
    for s in [0.01, 3.5, 100.0] {
        let ds = FeasibilityModel::new(&v, params(s))
            .unwrap()
            .worst_demands(&b, &g);
        for i in 0..6 {
            let (lhs, rhs) = (ds[i] - trim[i], s * (d1[i] - trim[i]));
            assert!(
                (lhs - rhs).abs() < 1e-12 * rhs.abs().max(1e-3),
                "m0 {s}, {i}"
            );
        }
    }
}

#[test]
fn batch_flags_and_limiting_channels_follow_the_ratios() {
    let v = balloon1();
    let model = FeasibilityModel::new(&v, params(1.0)).unwrap();
    let b = [
        Vec3::zeros(),
        Vec3::new(0.0, 0.0, 0.63),
        Vec3::new(f64::NAN, 0.0, 0.0),
    ];
    let g = [Mat3::zeros(); 3];
    let batch = model.evaluate_batch(&b, &g);
    assert_eq!(batch.feasible, [true, false, false]);
    // Empty field: only the vertical thruster works (trim).
    assert_eq!(batch.limiting[0], 2);
    assert!((batch.ratio[2] - (0.058 * 9.81 - 0.3532) / 0.3).abs() < 1e-12);
    assert_eq!(batch.ratio.len(), 18);
}

#[test]
fn bad_parameters_and_layouts_are_refused() {
    let v = balloon1();
    for m0 in [0.0, -1.0, f64::NAN] {
        let e = FeasibilityModel::new(&v, params(m0)).unwrap_err();
        assert!(e.to_string().contains("m0"), "{e}");
    }
    let e = FeasibilityModel::new(
        &v,
        FeasibilityParams {
            tilt_max_rad: 0.0,
            ..params(1.0)
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("tilt"), "{e}");
    let mut p = v.params().clone();
    p.thrusters = ideal_six_axis(1.0);
    let six = Vehicle::new(p).unwrap();
    assert_eq!(
        FeasibilityModel::new(&six, params(1.0)).unwrap_err(),
        FeasibilityError::UnsupportedLayout { thrusters: 6 }
    );
}

#[test]
fn moment_limit_is_where_the_largest_ratio_reaches_one() {
    let v = balloon1();
    let (b, g) = sample();
    let b = b * 0.01;
    let g = g * 0.01;
    let fixed = Vec3::new(0.0, 0.01, -0.02);
    let with = |m0: f64| FeasibilityParams {
        fixed_moment_body_am2: fixed,
        ..params(m0)
    };
    let limit = FeasibilityModel::new(&v, with(1.0))
        .unwrap()
        .moment_limit(&b, &g);
    assert!(limit > 0.0 && limit.is_finite(), "{limit}");
    for (s, feasible) in [(1.0 - 1e-9, true), (1.0 + 1e-9, false)] {
        let batch = FeasibilityModel::new(&v, with(s * limit))
            .unwrap()
            .evaluate_batch(&[b], &[g]);
        assert_eq!(batch.feasible, [feasible], "m0 = {s} × {limit}");
        assert!((batch.moment_limit_am2[0] - limit).abs() < 1e-12 * limit);
    }
    // No field: nothing but the trim, which fits.
    let m = FeasibilityModel::new(&v, params(1.0)).unwrap();
    assert_eq!(
        m.moment_limit(&Vec3::zeros(), &Mat3::zeros()),
        f64::INFINITY
    );
    assert!(
        m.moment_limit(&Vec3::new(f64::NAN, 0.0, 0.0), &Mat3::zeros())
            .is_nan()
    );
}

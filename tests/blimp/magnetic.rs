//! Magnetic disturbance on the blimp (SPEC §5.3): body moment vs field::disturbance, force
//! and torque as −∇U for per-motor dipoles (finite differences), reduction of motors at the
//! CV to the body moment, rotor and cover moments against magnet::model, map coverage.

use fluxmap::blimp::Vec6;
use fluxmap::blimp::magnetic::{
    M2Curve, MagneticError, MagneticLoad, MapDisturbance, Motor, MotorMagnet, check_map_covers,
    magnetic_wrench, position_fcc,
};
use fluxmap::blimp::sim::Disturbance;
use fluxmap::field::disturbance::{body_to_fcc, dipole_force, dipole_torque};
use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::field::interp::FieldMap;
use fluxmap::magnet::{M2Law, TorqueModel};
use fluxmap::math::{FieldSample, FieldSource, Mat3, Vec3};
use fluxmap::sources::PointDipole;
use nalgebra::Rotation3;

/// B = b0 + G (x − x0): an exactly linear field (FCC), curl- and divergence-free if G is
/// symmetric and traceless.
struct Linear {
    b0: Vec3,
    g: Mat3,
    x0: Vec3,
}

impl FieldSource for Linear {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            o.b += self.b0 + self.g * (p - self.x0);
            o.g += self.g;
        }
    }
}

fn uniform(b: Vec3) -> Linear {
    Linear {
        b0: b,
        g: Mat3::zeros(),
        x0: Vec3::zeros(),
    }
}

/// Two point dipoles a few metres from the blimp: a strongly non-uniform, source-free field.
struct TwoDipoles([PointDipole; 2]);

impl FieldSource for TwoDipoles {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        for d in &self.0 {
            d.accumulate_field(points, out);
        }
    }
}

fn two_dipoles() -> TwoDipoles {
    let d = |p: Vec3, m: Vec3| PointDipole {
        name: "test".into(),
        position: p,
        moment: m,
    };
    TwoDipoles([
        d(Vec3::new(2.0, -1.0, 13.0), Vec3::new(4.0e5, -1.0e5, 2.0e5)),
        d(Vec3::new(-3.0, 2.5, 8.0), Vec3::new(-1.0e5, 3.0e5, 5.0e5)),
    ])
}

fn eta() -> Vec6 {
    Vec6::new(10.5, 0.8, -1.2, 0.3, -0.2, 1.1)
}

fn no_m2() -> M2Curve {
    M2Curve::table(vec![(1.0, 0.0)]).unwrap()
}

#[test]
fn body_moment_matches_field_disturbance_in_fcc() {
    let field = two_dipoles();
    let m_b = Vec3::new(1.0, 0.0, 1.0);
    let e = eta();
    let w = magnetic_wrench(&MagneticLoad::BodyMoment(m_b), &e, &[], &field);
    let r = body_to_fcc(e[3], e[4], e[5]);
    let s = field.field_and_jacobian(&[position_fcc(&e)])[0];
    let m = r * m_b;
    assert!((r * w.force_body_n - dipole_force(&s.g, &m)).norm() < 1e-15 * s.g.norm() * 2.0);
    assert!((r * w.torque_body_n_m - dipole_torque(&s.b, &m)).norm() < 1e-14 * s.b.norm());
    assert!(
        w.force_body_n.norm() > 1e-4,
        "non-trivial field: {:?}",
        w.force_body_n
    );
}

#[test]
fn level_blimp_in_an_axial_field_feels_m_z_b_about_body_y() {
    // Thesis §5.8: with m_b = [1, 0, 1] A·m² and the field along FCC z (the blimp's nose,
    // level, yaw 0), the torque is m_bz · B_z about body y; 0.63 T gives 0.63 N·m.
    let w = magnetic_wrench(
        &MagneticLoad::BodyMoment(Vec3::new(1.0, 0.0, 1.0)),
        &Vec6::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.0),
        &[],
        &uniform(Vec3::new(0.0, 0.0, 0.63)),
    );
    assert!((w.torque_body_n_m - Vec3::new(0.0, 0.63, 0.0)).norm() < 1e-15);
    assert_eq!(w.force_body_n, Vec3::zeros());
    assert_eq!(w.to_vec6()[4], w.torque_body_n_m.y);
}

/// Motors with field-independent moments (m2 = 0), off the CV, tilted rotors.
fn rigid_motors() -> (Vec<Motor>, Vec<f64>) {
    let magnet = |m1: f64, delta: f64| MotorMagnet::new(m1, delta, 0.0, no_m2()).unwrap();
    let motors = vec![
        Motor::new(
            Vec3::new(0.05, 0.10, 0.19),
            Vec3::x(),
            Vec3::z(),
            magnet(1.7, 0.0),
        )
        .unwrap(),
        Motor::new(
            Vec3::new(0.0, -0.10, 0.19),
            Vec3::new(1.0, 0.1, 0.0),
            Vec3::z(),
            magnet(1.2, 25.0),
        )
        .unwrap(),
        Motor::new(
            Vec3::new(-0.2, 0.0, 0.15),
            Vec3::z(),
            Vec3::x(),
            magnet(0.8, -40.0),
        )
        .unwrap(),
    ];
    (motors, vec![0.4, 2.0, -1.3])
}

/// Permanent moment of a motor (body), written out independently of the library:
/// m1 (cos δ r̂(α) + sin δ â), r̂(α) = cos α r̂0 + sin α (â × r̂0).
fn permanent_body(m1: f64, delta_deg: f64, axis: Vec3, r0: Vec3, alpha: f64) -> Vec3 {
    let a = axis.normalize();
    let r0 = (r0 - a * a.dot(&r0)).normalize();
    let r = r0 * alpha.cos() + a.cross(&r0) * alpha.sin();
    (r * delta_deg.to_radians().cos() + a * delta_deg.to_radians().sin()) * m1
}

#[test]
fn per_motor_force_and_torque_are_minus_the_energy_gradient() {
    let field = two_dipoles();
    let (motors, angles) = rigid_motors();
    let params = [
        (1.7, 0.0, Vec3::x(), Vec3::z()),
        (1.2, 25.0, Vec3::new(1.0, 0.1, 0.0), Vec3::z()),
        (0.8, -40.0, Vec3::z(), Vec3::x()),
    ];
    let m_body: Vec<Vec3> = params
        .iter()
        .zip(&angles)
        .map(|(&(m1, d, a, r0), &al)| permanent_body(m1, d, a, r0, al))
        .collect();
    let arms: Vec<Vec3> = motors.iter().map(|m| m.position_body_m()).collect();
    // U(c, R) = −Σ (R m_i)·B(c + R r_i).
    let energy = |c: Vec3, r: &Mat3| -> f64 {
        m_body
            .iter()
            .zip(&arms)
            .map(|(m, arm)| -(r * m).dot(&field.field_and_jacobian(&[c + r * arm])[0].b))
            .sum()
    };
    let e = eta();
    let r = body_to_fcc(e[3], e[4], e[5]);
    let c = position_fcc(&e);
    let w = magnetic_wrench(&MagneticLoad::Motors(motors), &e, &angles, &field);
    let h = 1e-5;
    let force_fd = Vec3::from_fn(|i, _| {
        let d = Vec3::from_fn(|j, _| if i == j { h } else { 0.0 });
        -(energy(c + d, &r) - energy(c - d, &r)) / (2.0 * h)
    });
    // Body-axis rotation: R(ε) = R · exp(ε [e_k]×); τ_k = −∂U/∂ε.
    let torque_fd = Vec3::from_fn(|k, _| {
        let axis = Vec3::from_fn(|j, _| if j == k { h } else { 0.0 });
        let rp = r * Rotation3::from_scaled_axis(axis).matrix();
        let rm = r * Rotation3::from_scaled_axis(-axis).matrix();
        -(energy(c, &rp) - energy(c, &rm)) / (2.0 * h)
    });
    let f = r * w.force_body_n;
    let ef = (f - force_fd).norm() / f.norm();
    let et = (w.torque_body_n_m - torque_fd).norm() / w.torque_body_n_m.norm();
    println!(
        "per-motor vs −∇U: |F| = {:.4e} N, rel. err {ef:.2e}; |τ| = {:.4e} N·m, rel. err {et:.2e}",
        f.norm(),
        w.torque_body_n_m.norm()
    );
    assert!(ef < 1e-7, "force {f:?} vs {force_fd:?}");
    assert!(et < 1e-7, "torque {:?} vs {torque_fd:?}", w.torque_body_n_m);
    // The lever arms matter: the torque differs from Σ m_i × B_i alone.
    let s = field.field_and_jacobian(&[c])[0];
    let no_arm: Vec3 = m_body.iter().map(|m| (r * m).cross(&s.b)).sum();
    assert!(
        (r.transpose() * no_arm - w.torque_body_n_m).norm() > 1e3 * et * w.torque_body_n_m.norm()
    );
}

#[test]
fn motors_at_the_cv_reduce_to_the_body_moment() {
    let field = two_dipoles();
    let e = eta();
    let r = body_to_fcc(e[3], e[4], e[5]);
    let b_body = r.transpose() * field.field_and_jacobian(&[position_fcc(&e)])[0].b;
    // With the thesis default magnets (m2 linear to 0.3 T, hard flip) on three axes.
    let axes = [Vec3::x(), Vec3::new(0.0, 1.0, 1.0), Vec3::z()];
    let refs = [Vec3::z(), Vec3::x(), Vec3::x()];
    let angles = [0.3, -1.0, 2.2];
    let motors: Vec<Motor> = axes
        .iter()
        .zip(&refs)
        .map(|(&a, &r0)| Motor::new(Vec3::zeros(), a, r0, MotorMagnet::thesis_default()).unwrap())
        .collect();
    let bmag = b_body.norm();
    let m2 = 2.1031 * (bmag / 0.3).min(1.0);
    let total: Vec3 = axes
        .iter()
        .zip(&refs)
        .zip(&angles)
        .map(|((&a, &r0), &al)| {
            let ah = a.normalize();
            permanent_body(1.7642, 0.0, a, r0, al) + ah * (ah.dot(&b_body).signum() * m2)
        })
        .sum();
    let per_motor = magnetic_wrench(&MagneticLoad::Motors(motors), &e, &angles, &field);
    let single = magnetic_wrench(&MagneticLoad::BodyMoment(total), &e, &[], &field);
    let df = (per_motor.force_body_n - single.force_body_n).norm() / single.force_body_n.norm();
    let dt =
        (per_motor.torque_body_n_m - single.torque_body_n_m).norm() / single.torque_body_n_m.norm();
    println!("motors at CV vs body moment: |B| = {bmag:.4} T, rel. diff F {df:.1e}, τ {dt:.1e}");
    assert!(df < 1e-13 && dt < 1e-13, "{df} {dt}");
}

#[test]
fn one_motor_in_the_sweep_plane_reproduces_the_magnet_model_torque() {
    // SPEC §4.2 frame in body axes: B along body +y, motor axis (sin θ, cos θ, 0), rotor
    // moment direction (−cos θ, sin θ, 0); torque z = TorqueModel::torque.
    let e = Vec6::new(3.0, -2.0, -4.0, 0.4, 0.5, -2.0);
    let r = body_to_fcc(e[3], e[4], e[5]);
    let b = 0.25;
    let field = uniform(r * Vec3::new(0.0, b, 0.0));
    let law = M2Law {
        m2_sat_am2: 2.6,
        b_sat_t: 0.2,
    };
    for (w, delta) in [(0.0, 0.0), (0.15, 12.0), (0.6, -30.0)] {
        let tm = TorqueModel {
            m1_am2: 1.7642,
            offset_deg: delta,
            flip_width: w,
        };
        let magnet = MotorMagnet::new(1.7642, delta, w, M2Curve::law(law).unwrap()).unwrap();
        for theta_deg in [0.0, 17.0, 40.0, 65.0, 89.0, 120.0, 200.0, 300.0] {
            let th = f64::to_radians(theta_deg);
            let axis = Vec3::new(th.sin(), th.cos(), 0.0);
            let rotor = Vec3::new(-th.cos(), th.sin(), 0.0);
            let motor = Motor::new(Vec3::zeros(), axis, rotor, magnet.clone()).unwrap();
            let wr = magnetic_wrench(&MagneticLoad::Motors(vec![motor]), &e, &[0.0], &field);
            let expect = tm.torque(theta_deg, b, law.m2_at(b));
            assert!(
                (wr.torque_body_n_m.z - expect).abs() < 1e-13,
                "w {w} δ {delta} θ {theta_deg}: {} vs {expect}",
                wr.torque_body_n_m.z
            );
            assert!(wr.torque_body_n_m.x.abs() < 1e-13 && wr.torque_body_n_m.y.abs() < 1e-13);
            assert_eq!(wr.force_body_n, Vec3::zeros());
        }
    }
}

#[test]
fn the_rotor_moment_turns_with_the_rotor_angle() {
    let e = eta();
    let r = body_to_fcc(e[3], e[4], e[5]);
    let field = uniform(r * Vec3::new(0.1, -0.2, 0.3));
    let magnet = MotorMagnet::new(1.0, 0.0, 0.0, no_m2()).unwrap();
    let motor = Motor::new(Vec3::zeros(), Vec3::x(), Vec3::z(), magnet).unwrap();
    let load = MagneticLoad::Motors(vec![motor.clone()]);
    let tau = |a: f64| magnetic_wrench(&load, &e, &[a], &field).torque_body_n_m;
    assert!((tau(0.7) + tau(0.7 + std::f64::consts::PI)).norm() < 1e-15);
    // α = π/2 turns the body-z rotor moment to â × ẑ = x × z = −y.
    assert!((motor.rotor_direction_body(std::f64::consts::FRAC_PI_2) + Vec3::y()).norm() < 1e-15);
    let b_body = Vec3::new(0.1, -0.2, 0.3);
    assert!((tau(std::f64::consts::FRAC_PI_2) - (-Vec3::y()).cross(&b_body)).norm() < 1e-15);
}

#[test]
fn default_motor_model_is_the_thesis_fit() {
    let m = MotorMagnet::thesis_default();
    assert_eq!(m.m1_am2, 1.7642);
    assert!((m.m2.m2_at(0.3) - 2.1031).abs() < 1e-15);
    assert!((m.m2.m2_at(0.15) - 2.1031 / 2.0).abs() < 1e-15);
    assert_eq!(m.m2.m2_at(0.6), 2.1031);
    assert_eq!(MagneticLoad::default_motors().motor_count(), 3);
    let t = M2Curve::table(vec![(0.1, 0.9), (0.3, 2.1)]).unwrap();
    assert!((t.m2_at(0.2) - 1.5).abs() < 1e-15);
    assert!((t.m2_at(0.05) - 0.45).abs() < 1e-15);
}

#[test]
fn bad_motor_models_are_errors_naming_the_number() {
    let e = M2Curve::table(vec![(0.3, 1.0), (0.3, 2.0)]).unwrap_err();
    assert!(e.to_string().contains("entry 1"), "{e}");
    assert!(M2Curve::table(vec![]).is_err());
    assert!(
        M2Curve::law(M2Law {
            m2_sat_am2: 1.0,
            b_sat_t: 0.0
        })
        .is_err()
    );
    let e = MotorMagnet::new(1.0, 0.0, -0.1, no_m2()).unwrap_err();
    assert!(e.to_string().contains("flip width"), "{e}");
    assert!(MotorMagnet::new(1.0, 181.0, 0.0, no_m2()).is_err());
    assert!(MotorMagnet::new(f64::NAN, 0.0, 0.0, no_m2()).is_err());
    let m = MotorMagnet::thesis_default();
    let e = Motor::new(Vec3::zeros(), Vec3::z(), Vec3::z() * 2.0, m.clone()).unwrap_err();
    assert!(e.to_string().contains("parallel"), "{e}");
    assert!(Motor::new(Vec3::zeros(), Vec3::zeros(), Vec3::x(), m).is_err());
}

#[test]
fn map_coverage_names_the_first_point_outside() {
    let grid = Grid3::new(
        Axis::new(-2.0, 2.0, 5).unwrap(),
        Axis::new(-12.0, 12.0, 7).unwrap(),
        Axis::new(-40.0, 40.0, 9).unwrap(),
    )
    .unwrap();
    let map = FieldMap::from_source(grid, &uniform(Vec3::new(0.0, 0.0, 0.5)));
    let inside: Vec<(f64, Vec3)> = (0..50)
        .map(|i| (i as f64, Vec3::new(0.0, 10.0, -40.0 + 1.6 * i as f64)))
        .collect();
    check_map_covers(&map, &inside, 0.0).unwrap();
    check_map_covers(&map, &inside[1..49], 0.2).unwrap();
    // With a 0.2 m margin the first sample (z = −40 m, the grid's edge) is outside.
    let e = check_map_covers(&map, &inside, 0.2).unwrap_err();
    assert!(
        matches!(e, MagneticError::MapDoesNotCover { time_s, .. } if time_s == 0.0),
        "{e}"
    );
    let mut route = inside.clone();
    route[17].1.x = 2.5;
    route[30].1.y = -13.0;
    let e = check_map_covers(&map, &route, 0.0).unwrap_err();
    println!("{e}");
    assert!(e.to_string().contains("t = 17 s"), "{e}");
    assert!(check_map_covers(&map, &inside, -1.0).is_err());
}

#[test]
fn map_disturbance_is_the_wrench_on_the_map_and_an_error_off_it() {
    let grid = Grid3::new(
        Axis::new(-10.0, 10.0, 21).unwrap(),
        Axis::new(-10.0, 10.0, 21).unwrap(),
        Axis::new(-10.0, 10.0, 21).unwrap(),
    )
    .unwrap();
    let map = FieldMap::from_source(grid, &two_dipoles());
    let nu = Vec6::zeros();
    let eta = Vec6::new(1.0, -2.0, 0.5, 0.1, -0.2, 0.3);
    assert!(map.contains(&position_fcc(&eta)));
    let moment = MagneticLoad::BodyMoment(Vec3::new(1.0, 0.0, 1.0));
    let got = MapDisturbance::new(&moment, &map)
        .wrench(3.0, &eta, &nu)
        .unwrap();
    assert_eq!(got, magnetic_wrench(&moment, &eta, &[], &map).to_vec6());
    assert!(got.norm() > 0.0);
    // Motors at the common rotor angle α₀ + ω t.
    let motors = MagneticLoad::default_motors();
    let (a0, w, t) = (0.4, 2.0, 1.5);
    let got = MapDisturbance::new(&motors, &map)
        .with_rotors(a0, w)
        .wrench(t, &eta, &nu)
        .unwrap();
    let angles = vec![a0 + w * t; motors.motor_count()];
    assert_eq!(got, magnetic_wrench(&motors, &eta, &angles, &map).to_vec6());
    let fixed = MapDisturbance::new(&motors, &map)
        .wrench(t, &eta, &nu)
        .unwrap();
    assert_ne!(got, fixed, "the rotor angle enters");
    // Off the map: an error naming the point, where the map itself would clamp.
    let off = Vec6::new(0.0, 0.0, 12.0, 0.0, 0.0, 0.0);
    assert!(!map.contains(&position_fcc(&off)));
    let e = MapDisturbance::new(&moment, &map)
        .wrench(0.0, &off, &nu)
        .unwrap_err()
        .to_string();
    assert!(e.contains("left the field map at FCC"), "{e}");
}

#[test]
fn thesis_moment_along_the_400s_route_through_the_fcc_hh_coils() {
    // The desired 400 s route (level, yaw 0: Euler angles held at zero as in the thesis) in
    // the Biot–Savart field of fields/fcc-hh.toml, m_b = [1, 0, 1] A·m². Level with nose
    // along FCC z, body = (FCC z, −x, −y), so τ_body = m_b × B_body = (B_x, B_z + B_y, −B_x).
    use fluxmap::blimp::route::sample_times;
    use fluxmap::blimp::trajectory::thesis_route_400s;
    use fluxmap::math::frames::ned_to_fcc;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fields/fcc-hh.toml");
    let (coils, _) = fluxmap::io::files::source_toml::load_source_model(&path).unwrap();
    let route = thesis_route_400s();
    let load = MagneticLoad::BodyMoment(Vec3::new(1.0, 0.0, 1.0));
    let (mut peak_ty, mut at_t, mut peak_bz) = (0.0f64, 0.0, 0.0f64);
    let (mut peak_f, mut f_at, mut f_where) = (0.0f64, 0.0, Vec3::zeros());
    for t in sample_times(route.duration(), 0.1).unwrap() {
        let p_fcc = route.sample(t).position;
        let p_ned = ned_to_fcc().transpose() * p_fcc;
        let e = Vec6::new(p_ned.x, p_ned.y, p_ned.z, 0.0, 0.0, 0.0);
        let w = magnetic_wrench(&load, &e, &[], &coils);
        let b = coils.field_and_jacobian(&[p_fcc])[0].b;
        let expect = Vec3::new(b.x, b.z + b.y, -b.x);
        assert!(
            (w.torque_body_n_m - expect).norm() <= 1e-14 * (1.0 + b.norm()),
            "t = {t}"
        );
        if w.torque_body_n_m.y.abs() > peak_ty.abs() {
            (peak_ty, at_t) = (w.torque_body_n_m.y, t);
        }
        if w.force_body_n.norm() > peak_f {
            (peak_f, f_at, f_where) = (w.force_body_n.norm(), t, p_fcc);
        }
        peak_bz = peak_bz.max(b.z.abs());
    }
    println!(
        "400 s route, m_b = [1,0,1]: peak τ_y = {peak_ty:.4} N·m at t = {at_t} s, \
         max |B_z| = {peak_bz:.4} T, max |F| = {peak_f:.3e} N at t = {f_at} s, FCC {:?}",
        f_where.as_slice()
    );
    let g_peak = coils.field_and_jacobian(&[f_where])[0].g;
    println!(
        "  there σ_max(G) = {:.4} T/m (|m_b| σ_max = {:.4} N)",
        fluxmap::field::disturbance::worst_case_force(&g_peak, 1.0),
        fluxmap::field::disturbance::worst_case_force(&g_peak, 2f64.sqrt())
    );
    // At mid-route (0, 10, 0) the field is axial by symmetry: τ_y = B_z there.
    let mid = coils.field_and_jacobian(&[Vec3::new(0.0, 10.0, 0.0)])[0].b;
    assert!(mid.y.abs() < 1e-12 && mid.x.abs() < 1e-12);
    assert!(peak_ty.abs() >= mid.z.abs());
}

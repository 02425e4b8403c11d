//! The blimp 6-DOF model (SPEC §5) against exact solutions and independent checks: Lamb
//! factors vs quadrature of their defining integrals, Coriolis skew symmetry, restoring and
//! thruster signs, Euler vs quaternion kinematics, RK4 order and DP45 error control on the
//! exact heave solution, energy conservation, trim, analytic vs finite-difference Jacobians and
//! the linear analysis of balloon 1.
//!
//! Drift and order tables: `cargo test --release --test blimp model:: -- --nocapture`.

use std::convert::Infallible;
use std::path::Path;

use fluxmap::blimp::added_mass::{SERIES_BELOW_E, lamb_factors};
use fluxmap::blimp::analysis::analyze;
use fluxmap::blimp::dynamics::{
    EulerState, QuatState, euler_from_quat_state, euler_rhs, euler_state, normalize_quaternion,
    quat_from_euler_state, quaternion_rhs,
};
use fluxmap::blimp::integrate::{Dopri5Options, IntegrateError, dopri5, rk4};
use fluxmap::blimp::kinematics::{
    KinematicsError, eta_dot, quaternion_from_euler, rotation_from_quaternion,
};
use fluxmap::blimp::linearize::{hover_trim, jacobians};
use fluxmap::blimp::vehicle::{Vehicle, VehicleError, VehicleParams};
use fluxmap::blimp::{Mat6, Vec6};
use fluxmap::io::files::vehicle_toml::{load_vehicle, parse_vehicle};
use fluxmap::math::Vec3;
use fluxmap::math::frames::body_to_ned;

fn balloon1() -> Vehicle {
    load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/balloon1.toml"))
        .expect("balloon1.toml")
}

fn with(f: impl FnOnce(&mut VehicleParams)) -> Result<Vehicle, VehicleError> {
    let mut p = balloon1().params().clone();
    f(&mut p);
    Vehicle::new(p)
}

/// Deterministic pseudo-random numbers in [−1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn vec6(&mut self) -> Vec6 {
        Vec6::from_fn(|_, _| self.next())
    }
}

// ---------------------------------------------------------------- added mass

/// α0 = a b² ∫₀^∞ dλ / ((a²+λ)^{3/2} (b²+λ)), β0 = a b² ∫₀^∞ dλ / ((a²+λ)^{1/2} (b²+λ)²)
/// (Lamb, Hydrodynamics §114), by Simpson's rule after λ = b² s/(1−s)².
fn alpha_beta_by_quadrature(a: f64, b: f64) -> (f64, f64) {
    let n = 200_000;
    let h = 1.0 / n as f64;
    let (mut sa, mut sb) = (0.0, 0.0);
    for i in 0..=n {
        let s = i as f64 * h;
        let (fa, fb) = if i == n {
            (0.0, 0.0)
        } else {
            let lam = b * b * s / ((1.0 - s) * (1.0 - s));
            let dl = b * b * (1.0 + s) / (1.0 - s).powi(3);
            let (qa, qb) = (a * a + lam, b * b + lam);
            (dl / (qa.powf(1.5) * qb), dl / (qa.sqrt() * qb * qb))
        };
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sa += w * fa;
        sb += w * fb;
    }
    (a * b * b * sa * h / 3.0, a * b * b * sb * h / 3.0)
}

#[test]
fn lamb_factors_match_the_defining_integrals() {
    for &(a, b) in &[
        (0.4064, 0.150),
        (1.0, 0.5),
        (1.0, 0.9),
        (1.0, 0.98),
        (5.0, 0.5),
    ] {
        let k = lamb_factors(a, b);
        let (al, be) = alpha_beta_by_quadrature(a, b);
        let (k1, k2) = (al / (2.0 - al), be / (2.0 - be));
        let e2 = k.eccentricity.powi(2);
        let kp = e2 * e2 * (be - al) / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * (be - al)));
        assert!(
            (k.k1 - k1).abs() < 1e-7,
            "a/b = {}: k1 {} vs {k1}",
            a / b,
            k.k1
        );
        assert!(
            (k.k2 - k2).abs() < 1e-7,
            "a/b = {}: k2 {} vs {k2}",
            a / b,
            k.k2
        );
        // k′ from quadrature loses digits as e → 0 (β0 − α0 = O(e²)); compare loosely there.
        let tol = if e2 < 0.1 { 1e-4 } else { 1e-6 };
        assert!(
            (k.k_prime - kp).abs() < tol,
            "a/b = {}: k' {} vs {kp}",
            a / b,
            k.k_prime
        );
    }
}

#[test]
fn lamb_factors_sphere_limit_and_series_continuity() {
    let s = lamb_factors(1.0, 1.0);
    assert_eq!(s.eccentricity, 0.0);
    assert!(
        (s.k1 - 0.5).abs() < 1e-15 && (s.k2 - 0.5).abs() < 1e-15,
        "{s:?}"
    );
    assert_eq!(s.k_prime, 0.0);
    // Slightly prolate: k1, k2 → 1/2 and k′ ≈ e⁴/6 (leading term of the series).
    let near = lamb_factors(1.0, 1.0 - 1e-6);
    let e = near.eccentricity;
    assert!((near.k1 - 0.5).abs() < 1e-5 && (near.k2 - 0.5).abs() < 1e-5);
    assert!(
        (near.k_prime / (e.powi(4) / 6.0) - 1.0).abs() < 1e-4,
        "{near:?}"
    );
    // The series and the closed forms agree at the switch-over eccentricity.
    let b_of = |e: f64| (1.0 - e * e).sqrt();
    let below = lamb_factors(1.0, b_of(SERIES_BELOW_E * (1.0 - 1e-12)));
    let above = lamb_factors(1.0, b_of(SERIES_BELOW_E * (1.0 + 1e-12)));
    for (x, y) in [
        (below.k1, above.k1),
        (below.k2, above.k2),
        (below.k_prime, above.k_prime),
    ] {
        assert!((x - y).abs() < 5e-11 * x.abs(), "{below:?} vs {above:?}");
    }
    // Monotone trends of thesis Fig. A.3: k1 falls, k2 and k′ rise with a/b.
    let (k2, k4) = (lamb_factors(2.0, 1.0), lamb_factors(4.0, 1.0));
    assert!(k4.k1 < k2.k1 && k4.k2 > k2.k2 && k4.k_prime > k2.k_prime);
}

// ---------------------------------------------------------------- vehicle terms

#[test]
fn coriolis_is_skew_symmetric_and_does_no_work() {
    let v = with(|p| {
        p.cg_m = Vec3::new(0.01, -0.02, 0.19);
        p.inertia_kgm2[(0, 2)] = 5e-5;
        p.inertia_kgm2[(2, 0)] = 5e-5;
    })
    .unwrap();
    let mut rng = Lcg(7);
    for _ in 0..100 {
        let nu = rng.vec6() * 2.0;
        let c = v.coriolis(&nu);
        assert_eq!(c + c.transpose(), Mat6::zeros());
        let work = nu.dot(&(c * nu));
        assert!(work.abs() < 1e-16 * nu.norm_squared() * v.mass_matrix().norm());
        assert!((v.coriolis_force(&nu) - c * nu).norm() < 1e-15 * (c * nu).norm().max(1e-30));
    }
}

#[test]
fn restoring_matches_spec_and_pulls_back() {
    let v = balloon1();
    let (w, b, zg) = (v.weight_n(), v.buoyancy_n(), v.params().cg_m.z);
    let mut rng = Lcg(3);
    for _ in 0..20 {
        let (phi, th) = (rng.next() * 1.5, rng.next() * 1.5);
        let (sf, cf, st, ct) = (phi.sin(), phi.cos(), th.sin(), th.cos());
        let spec = Vec6::new(
            (w - b) * st,
            -(w - b) * ct * sf,
            -(w - b) * ct * cf,
            zg * w * ct * sf,
            zg * w * st,
            0.0,
        );
        assert!((v.restoring(phi, th) - spec).norm() < 1e-15);
    }
    let accel = |phi: f64, theta: f64| {
        v.acceleration(&Vec6::zeros(), &v.restoring(phi, theta), &Vec6::zeros())
    };
    for s in [0.2, -0.2] {
        assert!(
            accel(s, 0.0)[3] * s < 0.0,
            "roll {s}: p-dot {}",
            accel(s, 0.0)[3]
        );
        assert!(
            accel(0.0, s)[4] * s < 0.0,
            "pitch {s}: q-dot {}",
            accel(0.0, s)[4]
        );
    }
}

#[test]
fn starboard_thrust_yaws_nose_to_port_and_saturates() {
    let v = balloon1();
    let names: Vec<&str> = v.thrusters().iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["starboard", "port", "vertical"]);
    let (dy, dz) = (v.thrusters()[0].position_m.y, v.thrusters()[0].position_m.z);
    assert!(dy > 0.0 && dz > 0.0);
    let (tau, clipped) = v.thrust_wrench(&[0.2, 0.1, 0.0]);
    assert!(!clipped);
    // r × F by hand: N = −d_y (T_s − T_p) < 0 (nose to port), M = d_z (T_s + T_p) > 0.
    let want = Vec6::new(0.3, 0.0, 0.0, 0.0, dz * 0.3, -dy * 0.1);
    assert!((tau - want).norm() < 1e-15, "{tau}");
    assert!(tau[5] < 0.0);
    let (tau, clipped) = v.thrust_wrench(&[5.0, -5.0, 0.1]);
    assert!(clipped);
    let t_max = v.thrusters()[0].max_thrust_n;
    assert!((tau[0]).abs() < 1e-15 && (tau[5] + dy * 2.0 * t_max).abs() < 1e-15);
    assert!((tau[2] - 0.1).abs() < 1e-15);
}

#[test]
fn bad_parameters_are_typed_errors_naming_the_parameter() {
    let e = with(|p| p.mass_kg = -0.058).unwrap_err();
    assert_eq!(e.key(), "vehicle.mass_kg");
    let e = with(|p| p.hull_semi_minor_m = 0.5).unwrap_err();
    assert!(matches!(e, VehicleError::NotProlate { .. }), "{e}");
    let e = with(|p| p.thrusters[2].max_thrust_n = 0.0).unwrap_err();
    assert_eq!(e.key(), "thruster[2].max_thrust_N");
    let e = with(|p| p.inertia_kgm2[(1, 1)] = -0.007).unwrap_err();
    assert!(matches!(e, VehicleError::Inertia { .. }), "{e}");
    let e = with(|p| p.linear_damping[4] = -1.0).unwrap_err();
    assert_eq!(e.key(), "damping.linear[4]");
    let e = with(|p| p.thrusters[1].direction = Vec3::zeros()).unwrap_err();
    assert_eq!(e.key(), "thruster[1].direction");
    let e = with(|p| p.thrusters[1].name = "starboard".into()).unwrap_err();
    assert_eq!(e.key(), "thruster[1].name");
    // Names become CSV columns and HDF5 attributes: a comma, an empty or a long name is refused.
    for bad in ["star,board", "", "a b", &"x".repeat(65)] {
        let e = with(|p| p.thrusters[0].name = bad.to_string()).unwrap_err();
        assert!(
            matches!(e, VehicleError::BadThrusterName { index: 0, .. }),
            "{e}"
        );
    }
    assert!(with(|p| p.thrusters[0].name = "aft-1.b_2".into()).is_ok());
}

// ---------------------------------------------------------------- kinematics

#[test]
fn euler_kinematics_refuse_the_singularity() {
    let nu = Vec6::new(0.1, 0.0, 0.0, 0.1, 0.1, 0.1);
    let near = Vec6::new(0.0, 0.0, 0.0, 0.1, 89.99f64.to_radians(), 0.0);
    let err = eta_dot(&near, &nu).unwrap_err();
    assert!(matches!(err, KinematicsError::PitchSingular { .. }));
    assert!(err.to_string().contains("quaternion"), "{err}");
    let ok = Vec6::new(0.0, 0.0, 0.0, 0.1, 80f64.to_radians(), 0.0);
    assert!(eta_dot(&ok, &nu).is_ok());
}

#[test]
fn quaternion_rotation_is_the_zyx_rotation() {
    let mut rng = Lcg(11);
    for _ in 0..20 {
        let (r, p, y) = (rng.next() * 3.0, rng.next() * 1.5, rng.next() * 3.0);
        let q = quaternion_from_euler(r, p, y);
        assert!((rotation_from_quaternion(&q) - body_to_ned(r, p, y)).norm() < 1e-14);
    }
}

/// Balloon 1 with a steady thrust, flown from a perturbed state.
fn flight_start() -> (Vehicle, Vec6, EulerState) {
    let v = balloon1();
    let trim = hover_trim(&v).unwrap();
    let (tau, _) = v.thrust_wrench(&[0.05, 0.02, trim.commands_n[2] + 0.01]);
    let x0 = euler_state(
        &Vec6::new(1.0, -2.0, 3.0, 0.2, -0.3, 0.5),
        &Vec6::new(0.2, -0.1, 0.05, 0.3, -0.2, 0.4),
    );
    (v, tau, x0)
}

#[test]
fn quaternion_attitude_agrees_with_euler_away_from_the_singularity() {
    // 3 s of a strongly perturbed pendulum motion (roll/pitch up to ~50°): long enough to
    // move every state, short enough that the motion's sensitivity (differences grow ~e^t)
    // does not swamp the integration error.
    let (v, tau, x0) = flight_start();
    let xe = rk4(
        &mut |_, x: &EulerState| euler_rhs(&v, x, &tau),
        0.0,
        &x0,
        3.0,
        3000,
        |_| {},
    )
    .unwrap();
    let xq = rk4(
        &mut |_, x: &QuatState| Ok::<_, Infallible>(quaternion_rhs(&v, x, &tau)),
        0.0,
        &quat_from_euler_state(&x0),
        3.0,
        3000,
        normalize_quaternion,
    )
    .unwrap();
    let back = euler_from_quat_state(&xq);
    let mut d = back - xe;
    d[5] =
        (d[5] + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    eprintln!(
        "Euler vs quaternion state after 3 s (RK4, dt = 1 ms): |difference| = {:.2e}",
        d.norm()
    );
    assert!(d.norm() < 1e-9, "Euler vs quaternion after 3 s: {d}");
    assert!(xe.fixed_rows::<6>(6).norm() > 1e-3, "the test must move");
}

#[test]
fn quaternion_attitude_passes_through_ninety_degrees_pitch() {
    // No gravity, no buoyancy, CG at the CV: a pure pitch rotation at constant rate.
    let v = with(|p| {
        p.gravity_m_s2 = 0.0;
        p.buoyancy_n = 0.0;
        p.cg_m = Vec3::zeros();
        p.linear_damping = Vec6::zeros();
    })
    .unwrap();
    let q_rate = 0.5;
    let x0 = euler_state(&Vec6::zeros(), &Vec6::new(0.0, 0.0, 0.0, 0.0, q_rate, 0.0));
    let t1 = 5.0; // θ = 2.5 rad, past 90°
    let xq = rk4(
        &mut |_, x: &QuatState| Ok::<_, Infallible>(quaternion_rhs(&v, x, &Vec6::zeros())),
        0.0,
        &quat_from_euler_state(&x0),
        t1,
        1000,
        normalize_quaternion,
    )
    .unwrap();
    let want = quaternion_from_euler(0.0, q_rate * t1, 0.0);
    let got = xq.fixed_rows::<4>(3);
    assert!(
        (got - want).norm() < 1e-10 || (got + want).norm() < 1e-10,
        "{got} vs {want}"
    );
    let euler = rk4(
        &mut |_, x: &EulerState| euler_rhs(&v, x, &Vec6::zeros()),
        0.0,
        &x0,
        t1,
        1000,
        |_| {},
    );
    assert!(matches!(
        euler,
        Err(IntegrateError::Rhs {
            source: KinematicsError::PitchSingular { .. },
            ..
        })
    ));
}

// ---------------------------------------------------------------- integrators

/// Heave from rest at level attitude with constant vertical thrust: only w and z move, and
/// m_z' ẇ = T + (W − B) − D_w w exactly (C(ν)ν = 0 for ν = w e_z).
struct Heave {
    v: Vehicle,
    tau: Vec6,
    force: f64,
    mz: f64,
    d: f64,
}

impl Heave {
    fn new() -> Self {
        let v = balloon1();
        let (tau, _) = v.thrust_wrench(&[0.0, 0.0, -0.1]);
        let force = -0.1 + v.weight_n() - v.buoyancy_n();
        let mz = v.mass_matrix()[(2, 2)];
        let d = v.params().linear_damping[2];
        Heave {
            v,
            tau,
            force,
            mz,
            d,
        }
    }
    /// Exact (z, w) at t from z = w = 0.
    fn exact(&self, t: f64) -> (f64, f64) {
        let tc = self.mz / self.d;
        let w_inf = self.force / self.d;
        (
            w_inf * (t - tc * (1.0 - (-t / tc).exp())),
            w_inf * (1.0 - (-t / tc).exp()),
        )
    }
    fn error(&self, x: &EulerState, t: f64) -> f64 {
        let (z, w) = self.exact(t);
        let mut want = EulerState::zeros();
        want[2] = z;
        want[8] = w;
        (x - want).norm()
    }
}

#[test]
fn rk4_has_order_four_on_the_exact_heave_solution() {
    let h = Heave::new();
    let t1 = 20.0;
    let mut errs = Vec::new();
    for steps in [5usize, 10, 20, 40] {
        let x = rk4(
            &mut |_, x: &EulerState| euler_rhs(&h.v, x, &h.tau),
            0.0,
            &EulerState::zeros(),
            t1,
            steps,
            |_| {},
        )
        .unwrap();
        errs.push((t1 / steps as f64, h.error(&x, t1)));
    }
    eprintln!("RK4 heave, t = 20 s: dt, error, observed order");
    for w in errs.windows(2) {
        let order = (w[0].1 / w[1].1).log2();
        eprintln!("  {:6.3}  {:.3e}  {:.3}", w[1].0, w[1].1, order);
        assert!(
            (3.8..4.3).contains(&order),
            "observed order {order} ({errs:?})"
        );
    }
}

#[test]
fn dopri5_meets_its_tolerance_and_tightening_reduces_the_error() {
    let h = Heave::new();
    let t1 = 60.0;
    let mut prev = f64::INFINITY;
    eprintln!("DP45 heave, t = 60 s: rtol, error, accepted, rejected, evaluations");
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let opts = Dopri5Options {
            rtol,
            atol: rtol * 1e-3,
            ..Default::default()
        };
        let (x, stats) = dopri5(
            &mut |_, x: &EulerState| euler_rhs(&h.v, x, &h.tau),
            0.0,
            &EulerState::zeros(),
            t1,
            &opts,
            |_| {},
        )
        .unwrap();
        let err = h.error(&x, t1);
        let (z, _) = h.exact(t1);
        eprintln!(
            "  {rtol:.0e}  {err:.3e}  {}  {}  {}",
            stats.accepted, stats.rejected, stats.evaluations
        );
        assert!(
            err < 20.0 * rtol * z.abs().max(1.0),
            "rtol {rtol}: error {err}"
        );
        assert!(err < prev, "rtol {rtol}: error {err} not below {prev}");
        prev = err;
    }
}

#[test]
fn dopri5_rejects_steps_across_a_discontinuity() {
    // ẋ = −x + H(t − 1): exact x(3) = 1 − e^{−2} from x(0) = 0.
    let mut f = |t: f64, x: &nalgebra::SVector<f64, 1>| {
        Ok::<_, Infallible>(nalgebra::SVector::<f64, 1>::new(
            -x[0] + if t >= 1.0 { 1.0 } else { 0.0 },
        ))
    };
    let opts = Dopri5Options {
        rtol: 1e-8,
        atol: 1e-10,
        ..Default::default()
    };
    let (x, stats) = dopri5(
        &mut f,
        0.0,
        &nalgebra::SVector::<f64, 1>::zeros(),
        3.0,
        &opts,
        |_| {},
    )
    .unwrap();
    eprintln!(
        "DP45 across a step in the forcing: {stats:?}, error {:.2e}",
        (x[0] - (1.0 - (-2.0f64).exp())).abs()
    );
    assert!(stats.rejected > 0, "{stats:?}");
    assert!((x[0] - (1.0 - (-2.0f64).exp())).abs() < 1e-6, "{}", x[0]);
}

// ---------------------------------------------------------------- energy and trim

#[test]
fn kinetic_energy_is_conserved_without_forces() {
    let v = with(|p| {
        p.gravity_m_s2 = 0.0;
        p.buoyancy_n = 0.0;
        p.linear_damping = Vec6::zeros();
    })
    .unwrap();
    let nu0 = Vec6::new(0.3, 0.1, -0.05, 0.2, -0.1, 0.3);
    let x0 = quat_from_euler_state(&euler_state(&Vec6::zeros(), &nu0));
    let e0 = v.kinetic_energy(&nu0);
    let t1 = 60.0;
    let mut drifts = Vec::new();
    eprintln!("unforced, undamped, no restoring: RK4 dt, relative kinetic-energy drift at 60 s");
    for dt in [0.2, 0.1, 0.05, 0.025] {
        let steps = (t1 / dt) as usize;
        let x = rk4(
            &mut |_, x: &QuatState| Ok::<_, Infallible>(quaternion_rhs(&v, x, &Vec6::zeros())),
            0.0,
            &x0,
            t1,
            steps,
            normalize_quaternion,
        )
        .unwrap();
        let nu: Vec6 = x.fixed_rows::<6>(7).into_owned();
        let drift = (v.kinetic_energy(&nu) - e0).abs() / e0;
        eprintln!("  {dt:6.3}  {drift:.3e}");
        drifts.push(drift);
    }
    for w in drifts.windows(2) {
        assert!(
            w[1] < w[0] / 8.0,
            "drift must fall ~16x per halving: {drifts:?}"
        );
    }
    assert!(drifts[3] < 1e-9, "{drifts:?}");
}

#[test]
fn hover_trim_holds_the_vehicle_still() {
    let v = balloon1();
    let trim = hover_trim(&v).unwrap();
    assert!(trim.saturated.is_empty());
    let excess = v.weight_n() - v.buoyancy_n();
    assert!(excess > 0.2, "balloon 1 is heavy: {excess}");
    // Thrust up (negative T_v, body z down) equal to the excess weight; no horizontal thrust.
    assert!(
        (trim.commands_n[2] + excess).abs() < 1e-12,
        "{:?}",
        trim.commands_n
    );
    assert!(trim.commands_n[0].abs() < 1e-12 && trim.commands_n[1].abs() < 1e-12);
    let (tau, _) = v.thrust_wrench(&trim.commands_n);
    let xdot = euler_rhs(&v, &trim.state, &tau).unwrap();
    assert!(xdot.norm() < 1e-14, "{xdot}");
}

// ---------------------------------------------------------------- linearization

#[test]
fn analytic_jacobians_match_central_differences() {
    let v = with(|p| {
        p.quadratic_damping = Vec6::new(0.02, 0.03, 0.04, 1e-3, 2e-3, 3e-3);
        p.cg_m = Vec3::new(0.01, -0.005, 0.19);
    })
    .unwrap();
    let x = euler_state(
        &Vec6::new(1.0, 2.0, -3.0, 0.3, -0.4, 0.7),
        &Vec6::new(0.3, -0.2, 0.1, 0.25, -0.15, 0.35),
    );
    let u = [0.05, -0.03, 0.02];
    let f = |x: &EulerState, u: &[f64]| {
        let (tau, clipped) = v.thrust_wrench(u);
        assert!(!clipped);
        euler_rhs(&v, x, &tau).unwrap()
    };
    let jac = jacobians(&v, &x).unwrap();
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for j in 0..12 {
        let (mut xp, mut xm) = (x, x);
        xp[j] += h;
        xm[j] -= h;
        let col = (f(&xp, &u) - f(&xm, &u)) / (2.0 * h);
        for i in 0..12 {
            let d = (jac.a[(i, j)] - col[i]).abs();
            worst = worst.max(d / col[i].abs().max(1.0));
            assert!(
                d < 1e-7 * col[i].abs().max(1.0),
                "A[{i}][{j}]: {} vs {}",
                jac.a[(i, j)],
                col[i]
            );
        }
    }
    eprintln!(
        "analytic vs central-difference A: largest difference {worst:.2e} (relative to max(1, |entry|))"
    );
    for k in 0..3 {
        let (mut up, mut um) = (u, u);
        up[k] += h;
        um[k] -= h;
        let col = (f(&x, &up) - f(&x, &um)) / (2.0 * h);
        for i in 0..12 {
            assert!((jac.b[(i, k)] - col[i]).abs() < 1e-7, "B[{i}][{k}]");
        }
    }
}

#[test]
fn balloon1_modes_controllability_and_transfer_functions() {
    let v = balloon1();
    let a = analyze(&v).unwrap();
    let names = |m: &fluxmap::blimp::analysis::ModelAnalysis| {
        let mut n: Vec<String> = m.modes.iter().map(|x| x.name.clone()).collect();
        n.sort();
        n
    };
    assert_eq!(
        names(&a.longitudinal),
        ["heave", "pitch pendulum", "pitch pendulum", "surge"]
    );
    assert_eq!(
        names(&a.lateral),
        ["roll pendulum", "roll pendulum", "sway", "yaw"]
    );
    for m in a.longitudinal.modes.iter().chain(&a.lateral.modes) {
        assert!(m.re < 0.0, "open-loop stable: {m:?}");
    }
    assert_eq!(a.longitudinal.model.neglected_coupling, 0.0);
    assert_eq!(a.lateral.model.neglected_coupling, 0.0);
    assert_eq!(a.longitudinal.controllability_rank, 4);
    // T_s − T_p only makes a yaw moment (both thrusters at the same height and x): sway and
    // roll are not reachable from it, so the lateral rank is 1.
    assert_eq!(a.lateral.controllability_rank, 1);

    let m = v.mass_matrix();
    let p = v.params();
    let tf = |n: &str| a.transfer_functions.iter().find(|t| t.name == n).unwrap();
    // Heave decouples: w/T_v = (1/m_z') / (s + D_w/m_z') exactly.
    let heave = tf("heave");
    let (mz, dw) = (m[(2, 2)], p.linear_damping[2]);
    assert_eq!(heave.denominator.len(), 2, "{heave:?}");
    assert!((heave.numerator[0] - 1.0 / mz).abs() < 1e-9 / mz);
    assert!((heave.denominator[1] - dw / mz).abs() < 1e-9);
    // Thesis: 10.66/(s + 0.1066) — the same channel with added mass included (0.2 % here).
    assert!((heave.numerator[0] / 10.66 - 1.0).abs() < 5e-3, "{heave:?}");
    assert!(
        (heave.denominator[1] / 0.1066 - 1.0).abs() < 5e-3,
        "{heave:?}"
    );
    // Yaw decouples too: r/(T_s − T_p) = (−d_y/I_z') / (s + D_r/I_z').
    let yaw = tf("yaw");
    let (iz, dr, dy) = (
        m[(5, 5)],
        p.linear_damping[5],
        v.thrusters()[0].position_m.y,
    );
    assert_eq!(yaw.denominator.len(), 2, "{yaw:?}");
    assert!((yaw.numerator[0] + dy / iz).abs() < 1e-9 * dy / iz);
    assert!((yaw.denominator[1] - dr / iz).abs() < 1e-9);
    // Surge DC gain: pitch settles at θ = d_z T/(z_G W), so u = T (1 − (W−B) d_z/(z_G W))/D_u.
    let surge = tf("surge");
    let (w, b, zg, dz) = (
        v.weight_n(),
        v.buoyancy_n(),
        p.cg_m.z,
        v.thrusters()[0].position_m.z,
    );
    let want = (1.0 - (w - b) * dz / (zg * w)) / p.linear_damping[0];
    assert!(
        (surge.dc_gain / want - 1.0).abs() < 1e-8,
        "{} vs {want}",
        surge.dc_gain
    );
    assert_eq!(
        surge.denominator.len(),
        4,
        "w cancels out of u/T: {surge:?}"
    );
}

// ---------------------------------------------------------------- vehicle files

#[test]
fn shipped_vehicle_files_load() {
    let v1 = balloon1();
    assert_eq!(v1.params().mass_kg, 0.058);
    assert!(v1.params().added_mass);
    let v2 = load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/balloon2.toml"))
        .unwrap();
    let a2 = analyze(&v2).unwrap();
    assert_eq!(a2.trim_saturated, ["vertical"]);
}

#[test]
fn vehicle_file_errors_name_key_and_line() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/balloon1.toml"),
    )
    .unwrap();
    let line_of = |needle: &str| 1 + text.lines().position(|l| l.starts_with(needle)).unwrap();
    let cases = [
        (
            "mass_kg = 0.058",
            "mass_kg = -0.058",
            "vehicle.mass_kg",
            "must be > 0",
        ),
        (
            "semi_minor_m = 0.150",
            "semi_minor_m = 0.5",
            "hull.semi_minor_m",
            "prolate",
        ),
        (
            "buoyancy_N = 0.3532",
            "buoyancy_N = 0.3532\nlift = 1.0",
            "lift",
            "unknown field",
        ),
    ];
    for (from, to, key, what) in cases {
        let bad = text.replacen(from, to, 1);
        let e = parse_vehicle(&bad, "bad.toml").unwrap_err().to_string();
        let line = line_of(from) + usize::from(key == "lift");
        assert!(
            e.contains(&format!("bad.toml:{line}")),
            "{e} (want line {line})"
        );
        assert!(e.contains(key) && e.contains(what), "{e}");
    }
    let bad = text.replace(
        "max_thrust_N = 0.3\n\n[[thruster]]\nname = \"vertical\"",
        "max_thrust_N = 0.0\n\n[[thruster]]\nname = \"vertical\"",
    );
    let e = parse_vehicle(&bad, "bad.toml").unwrap_err().to_string();
    assert!(
        e.contains("thruster[1].max_thrust_N") && e.contains("must be > 0"),
        "{e}"
    );
}

#[test]
fn thesis_comparison_table() {
    // Balloon 1 as shipped, then two variants that isolate the thesis's apparent assumptions:
    // neutral buoyancy (B = W, as its LQR run states) and no added mass. Printed for
    // validation/blimp.md#linearization-about-hover-against-the-thesis; the assertions are exact consequences of each variant.
    let variants: [(&str, Vehicle); 3] = [
        ("balloon1", balloon1()),
        (
            "neutral B = W",
            with(|p| p.buoyancy_n = p.mass_kg * p.gravity_m_s2).unwrap(),
        ),
        ("no added mass", with(|p| p.added_mass = false).unwrap()),
    ];
    let thesis_long = "-0.1718, -0.1066, -0.1081±0.7201i";
    let thesis_lat = "-0.1067, -0.1994, -0.1043±0.7162i";
    eprintln!("thesis: longitudinal {thesis_long}; lateral {thesis_lat}");
    eprintln!(
        "thesis: surge (17.94 s^2 + 3.576 s + 9.113)/(s^3 + 0.3885 s^2 + 0.5674 s + 0.09113), heave 10.66/(s+0.1066), yaw 0.9968/(s+0.1994)"
    );
    for (name, v) in &variants {
        let a = analyze(v).unwrap();
        let fmt = |m: &fluxmap::blimp::analysis::ModelAnalysis| {
            m.modes
                .iter()
                .filter(|x| x.im >= 0.0)
                .map(|x| {
                    if x.im > 0.0 {
                        format!("{} {:.4}±{:.4}i", x.name, x.re, x.im)
                    } else {
                        format!("{} {:.4}", x.name, x.re)
                    }
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        eprintln!(
            "{name}: longitudinal {}; lateral {}",
            fmt(&a.longitudinal),
            fmt(&a.lateral)
        );
        for t in &a.transfer_functions {
            eprintln!(
                "  {} num {:?} den {:?} dc {:.4}",
                t.name, t.numerator, t.denominator, t.dc_gain
            );
        }
        let surge = a
            .transfer_functions
            .iter()
            .find(|t| t.name == "surge")
            .unwrap();
        if *name == "neutral B = W" {
            // With B = W the θ-term drops from the X equation: u_ss = T/D_u (thesis: 100).
            assert!((surge.dc_gain - 1.0 / v.params().linear_damping[0]).abs() < 1e-8);
        }
        if *name == "no added mass" {
            let heave = a
                .transfer_functions
                .iter()
                .find(|t| t.name == "heave")
                .unwrap();
            assert!((heave.numerator[0] - 1.0 / v.params().mass_kg).abs() < 1e-9);
        }
    }
}

#[test]
fn transfer_functions_equal_the_resolvent_and_poles_the_eigenvalues() {
    use nalgebra::{Complex, DMatrix, DVector};
    let a = analyze(&balloon1()).unwrap();
    let models = [
        ("surge", &a.longitudinal, 0, 0),
        ("heave", &a.longitudinal, 1, 1),
        ("yaw", &a.lateral, 2, 0),
    ];
    let horner = |p: &[f64], s: Complex<f64>| {
        p.iter().fold(Complex::new(0.0, 0.0), |acc, &c| {
            acc * s + Complex::new(c, 0.0)
        })
    };
    for (name, m, out, inp) in models {
        let tf = a
            .transfer_functions
            .iter()
            .find(|t| t.name == name)
            .unwrap();
        let n = m.model.a.nrows();
        for s in [
            Complex::new(0.3, 0.7),
            Complex::new(-0.05, 2.0),
            Complex::new(1.5, 0.0),
        ] {
            // Independent path: solve (sI − A) x = b in complex arithmetic.
            let lhs = DMatrix::from_fn(n, n, |i, j| {
                let d = if i == j { s } else { Complex::new(0.0, 0.0) };
                d - Complex::new(m.model.a[(i, j)], 0.0)
            });
            let b = DVector::from_fn(n, |i, _| Complex::new(m.model.b[(i, inp)], 0.0));
            let x = lhs.lu().solve(&b).unwrap();
            let h = horner(&tf.numerator, s) / horner(&tf.denominator, s);
            assert!(
                (h - x[out]).norm() < 1e-9 * x[out].norm(),
                "{name} at {s}: {h} vs {}",
                x[out]
            );
        }
        // Every remaining pole is an eigenvalue of the model.
        for p in &tf.poles {
            assert!(
                m.modes
                    .iter()
                    .any(|e| (e.re - p[0]).abs() + (e.im - p[1]).abs() < 1e-9),
                "{name}: pole {p:?} not an eigenvalue"
            );
        }
    }
}

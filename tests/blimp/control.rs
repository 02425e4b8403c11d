//! Controllers of SPEC §5.2 against closed forms, independent computations and simulated
//! plants (issue 5). Measured numbers are printed (`--nocapture`) for validation/blimp.md#controllers.

use fluxmap::blimp::control::ControlError;
use fluxmap::blimp::control::allocation::ThrustAllocator;
use fluxmap::blimp::control::care::{eigenvalues, solve_care};
use fluxmap::blimp::control::computed_torque::{
    ComputedTorqueGains, DesiredMotion, ModelTerms, computed_torque,
};
use fluxmap::blimp::control::filters::{
    ExponentialSmoothing, RunningMedian, median_filter_centered,
};
use fluxmap::blimp::control::lqr::{Lqr, bryson_weights};
use fluxmap::blimp::control::pid::{Pid, PidConfig, PidGains, wrap_angle};
use fluxmap::blimp::control::station::{StationConfig, StationKeeper};
use fluxmap::blimp::{Mat6, Vec6};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// splitmix64: a reproducible generator for the random systems (no external crate).
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [−1, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.uniform())
    }
}

/// Independent residual: ‖AᵀP + PA − PBR⁻¹BᵀP + Q‖_F / ‖Q‖_F-scaled sum of term norms.
fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let r_inv = r.clone().try_inverse().unwrap();
    let pgp = p * b * r_inv * b.transpose() * p;
    let res = a.transpose() * p + p * a - &pgp + q;
    res.norm() / (2.0 * (p * a).norm() + pgp.norm() + q.norm())
}

fn max_re(eigs: &[nalgebra::Complex<f64>]) -> f64 {
    eigs.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)
}

fn m1(x: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, x)
}

// ---------------------------------------------------------------- CARE / LQR

#[test]
fn care_scalar_matches_closed_form() {
    // 2ap − p²b²/r + q = 0  ⇒  p = r (a + √(a² + b² q / r)) / b².
    for &(a, b, q, r) in &[
        (1.0, 1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0, 0.1),
        (5.0, 2.0, 1e-3, 10.0),
        (0.0, 1.0, 4.0, 1.0),
    ] {
        let sol = solve_care(&m1(a), &m1(b), &m1(q), &m1(r)).unwrap();
        let exact = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        let rel = (sol.p[(0, 0)] - exact).abs() / exact;
        println!(
            "scalar a={a} b={b} q={q} r={r}: p={:.15e} exact={exact:.15e} rel={rel:.2e} residual={:.2e}",
            sol.p[(0, 0)],
            sol.relative_residual
        );
        assert!(rel < 1e-13, "rel {rel}");
        assert!(sol.relative_residual < 1e-10);
    }
}

#[test]
fn care_double_integrator_matches_closed_form() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    for &(q1, q2, r) in &[(1.0, 1.0, 1.0), (100.0, 0.0, 0.5), (0.01, 3.0, 20.0)] {
        let q = DMatrix::from_diagonal(&DVector::from_vec(vec![q1, q2]));
        let lqr = Lqr::new(&a, &b, &q, &m1(r)).unwrap();
        let p12 = (q1 * r).sqrt();
        let p22 = (r * (q2 + 2.0 * p12)).sqrt();
        let p11 = p12 * p22 / r;
        let exact = DMatrix::from_row_slice(2, 2, &[p11, p12, p12, p22]);
        let rel = (&lqr.p - &exact).norm() / exact.norm();
        let k_exact = DMatrix::from_row_slice(1, 2, &[p12 / r, p22 / r]);
        let k_rel = (&lqr.k - &k_exact).norm() / k_exact.norm();
        println!(
            "double integrator q=({q1},{q2}) r={r}: |P−P*|/|P*|={rel:.2e} |K−K*|/|K*|={k_rel:.2e} residual={:.2e}",
            lqr.relative_residual
        );
        assert!(rel < 1e-12 && k_rel < 1e-12);
        assert!(care_residual(&a, &b, &q, &m1(r), &lqr.p) < 1e-10);
        assert!(max_re(&lqr.closed_loop_eigenvalues) < 0.0);
    }
}

#[test]
fn care_random_stabilizable_systems() {
    let mut rng = Rng(20261215);
    let mut worst_residual: f64 = 0.0;
    let mut worst_spectrum: f64 = 0.0;
    let mut count = 0;
    let mut unstable = 0;
    for n in 2..=9 {
        for m in 1..=3 {
            // A with entries in [−1.5, 1.5); how many are open-loop unstable is printed.
            let a = rng.matrix(n, n) * 1.5;
            let b = rng.matrix(n, m);
            let c = rng.matrix((n / 2).max(1), n);
            let q = c.transpose() * &c;
            let l = rng.matrix(m, m);
            let r = &l * l.transpose() + DMatrix::identity(m, m) * 0.1;
            if max_re(&eigenvalues(&a).unwrap()) > 0.0 {
                unstable += 1;
            }
            let lqr = Lqr::new(&a, &b, &q, &r).unwrap();
            let residual = care_residual(&a, &b, &q, &r, &lqr.p);
            assert!(residual < 1e-10, "n={n} m={m}: residual {residual}");
            worst_residual = worst_residual.max(residual);
            // Closed loop A − BK recomputed from K, Hurwitz.
            let acl = &a - &b * &lqr.k;
            let eig = eigenvalues(&acl).unwrap();
            assert!(max_re(&eig) < 0.0, "n={n} m={m}: not Hurwitz");
            // P symmetric PSD.
            assert!((&lqr.p - lqr.p.transpose()).amax() <= 1e-12 * lqr.p.amax());
            assert!(lqr.p.clone().symmetric_eigenvalues().min() > -1e-10 * lqr.p.norm());
            // Independent: the closed-loop spectrum is the stable half of the Hamiltonian's.
            let g = &b * r.clone().try_inverse().unwrap() * b.transpose();
            let mut h = DMatrix::zeros(2 * n, 2 * n);
            h.view_mut((0, 0), (n, n)).copy_from(&a);
            h.view_mut((0, n), (n, n)).copy_from(&(-&g));
            h.view_mut((n, 0), (n, n)).copy_from(&(-&q));
            h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
            let mut stable: Vec<_> = eigenvalues(&h)
                .unwrap()
                .into_iter()
                .filter(|z| z.re < 0.0)
                .collect();
            assert_eq!(stable.len(), n);
            for z in &eig {
                let (i, d) = stable
                    .iter()
                    .enumerate()
                    .map(|(i, s)| (i, (s - z).norm()))
                    .min_by(|x, y| x.1.total_cmp(&y.1))
                    .unwrap();
                let rel = d / z.norm().max(1.0);
                worst_spectrum = worst_spectrum.max(rel);
                assert!(
                    rel < 1e-6,
                    "closed-loop eigenvalue {z} not in the Hamiltonian's stable spectrum ({rel:e})"
                );
                stable.remove(i);
            }
            count += 1;
        }
    }
    println!(
        "random systems: {count} ({unstable} open-loop unstable), worst relative residual {worst_residual:.2e}, worst |λ(A−BK) − λ_stable(H)| {worst_spectrum:.2e}"
    );
}

#[test]
fn care_rejects_bad_problems() {
    let eye2 = DMatrix::<f64>::identity(2, 2);
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    // Unstable mode 1 not reached by B.
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let err = solve_care(&a, &b, &eye2, &m1(1.0)).unwrap_err();
    assert!(
        matches!(err, ControlError::NotStabilizable { re, .. } if (re - 1.0).abs() < 1e-12),
        "{err}"
    );
    println!("{err}");
    // Unstable mode 1 not seen by Q.
    let q = DMatrix::from_diagonal(&DVector::from_vec(vec![0.0, 1.0]));
    let err = solve_care(&a, &eye2, &q, &eye2).unwrap_err();
    assert!(matches!(err, ControlError::NotDetectable { .. }), "{err}");
    // An uncontrollable mode on the imaginary axis (double integrator, no input on it).
    let di = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
    let err = solve_care(&di, &b, &eye2, &m1(1.0)).unwrap_err();
    assert!(matches!(err, ControlError::NotStabilizable { .. }), "{err}");
    // R not SPD, Q indefinite, Q asymmetric, shapes, NaN.
    let b2 = DMatrix::from_row_slice(2, 1, &[1.0, 1.0]);
    assert_eq!(
        solve_care(&a, &b2, &eye2, &m1(-1.0)).unwrap_err(),
        ControlError::RNotPositiveDefinite
    );
    assert!(matches!(
        solve_care(
            &a,
            &b2,
            &DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, -1.0])),
            &m1(1.0)
        )
        .unwrap_err(),
        ControlError::QNotPositiveSemidefinite { .. }
    ));
    let qa = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
    assert!(matches!(
        solve_care(&a, &b2, &qa, &m1(1.0)).unwrap_err(),
        ControlError::NotSymmetric { what: "Q", .. }
    ));
    assert!(matches!(
        solve_care(&a, &b2, &DMatrix::identity(3, 3), &m1(1.0)).unwrap_err(),
        ControlError::Dimension { what: "Q", .. }
    ));
    let mut an = a.clone();
    an[(0, 1)] = f64::NAN;
    assert_eq!(
        solve_care(&an, &b2, &eye2, &m1(1.0)).unwrap_err(),
        ControlError::NotFinite { what: "A" }
    );
}

#[test]
fn bryson_rule_and_tracking_law() {
    let (q, r) = bryson_weights(&[0.5, 2.0], &[0.1]).unwrap();
    assert_eq!(
        q,
        DMatrix::from_diagonal(&DVector::from_vec(vec![4.0, 0.25]))
    );
    assert!((r[(0, 0)] - 100.0).abs() < 1e-12);
    assert!(matches!(
        bryson_weights(&[0.0], &[1.0]),
        Err(ControlError::InvalidParameter { .. })
    ));
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let lqr = Lqr::new(&a, &b, &q, &r).unwrap();
    let x_des = DVector::from_vec(vec![1.0, 0.2]);
    let u_des = DVector::from_vec(vec![0.05]);
    assert_eq!(lqr.control(&x_des, &x_des, &u_des), u_des);
    let x = DVector::from_vec(vec![1.5, 0.2]);
    let u = lqr.control(&x, &x_des, &u_des);
    assert!((u[0] - (0.05 - lqr.k[(0, 0)] * 0.5)).abs() < 1e-15);
}

// ---------------------------------------------------------------- PID

/// Heave plant of the thesis, v_z/T_v = 10.66/(s + 0.1066), stepped exactly (ZOH).
struct FirstOrder {
    a: f64,
    b: f64,
    y: f64,
}
impl FirstOrder {
    fn new(gain: f64, pole: f64, dt: f64) -> Self {
        let a = (-pole * dt).exp();
        Self {
            a,
            b: gain / pole * (1.0 - a),
            y: 0.0,
        }
    }
    fn step(&mut self, u: f64) -> f64 {
        self.y = self.a * self.y + self.b * u;
        self.y
    }
}

#[test]
fn pid_step_response_has_zero_steady_state_error() {
    let dt = 0.1;
    let cfg = PidConfig {
        derivative_filter_time: 0.05,
        ..PidConfig::new(PidGains::THESIS_HEAVE, dt)
    };
    let mut pid = Pid::new(cfg).unwrap();
    let mut plant = FirstOrder::new(10.66, 0.1066, dt);
    let setpoint = 0.5; // m/s
    let (mut peak, mut t_settle) = (0.0f64, f64::NAN);
    for k in 0..600 {
        let u = pid.step(setpoint, plant.y);
        let y = plant.step(u);
        peak = peak.max(y);
        if t_settle.is_nan() && (y - setpoint).abs() < 0.02 * setpoint {
            t_settle = (k + 1) as f64 * dt;
        }
        if (y - setpoint).abs() >= 0.02 * setpoint {
            t_settle = f64::NAN;
        }
    }
    let err = (plant.y - setpoint).abs();
    println!(
        "heave PID step 0.5 m/s: error after 60 s {err:.2e} m/s, overshoot {:.2} %, 2 % settling {t_settle:.1} s",
        100.0 * (peak / setpoint - 1.0)
    );
    assert!(err < 1e-9, "steady-state error {err}");
    // P alone leaves the classical error 1/(1 + K_p·G(0)) > 0: the integral is what removes it.
    let mut p_only = Pid::new(PidConfig::new(
        PidGains {
            ki: 0.0,
            ..PidGains::THESIS_HEAVE
        },
        dt,
    ))
    .unwrap();
    let mut plant = FirstOrder::new(10.66, 0.1066, dt);
    for _ in 0..600 {
        let u = p_only.step(setpoint, plant.y);
        plant.step(u);
    }
    let expected = setpoint / (1.0 + 0.8141 * 10.66 / 0.1066);
    assert!(((setpoint - plant.y) - expected).abs() < 1e-6 * setpoint);
}

#[test]
fn pid_windup_bounded_under_saturation() {
    let dt = 0.1;
    let limit = 0.05; // N, T_max
    let cfg = PidConfig {
        output_min: -limit,
        output_max: limit,
        ..PidConfig::new(PidGains::THESIS_HEAVE, dt)
    };
    let trim = 3.0 * 0.1066 / 10.66;
    let run = |anti_windup: bool| {
        let mut pid = Pid::new(cfg).unwrap();
        let mut naive_integral = 0.0;
        let mut plant = FirstOrder::new(10.66, 0.1066, dt);
        let mut max_integral: f64 = 0.0;
        // 60 s at a reachable 3 m/s (the integral builds the 0.03 N trim), 200 s at an
        // unreachable 10 m/s (full thrust holds 5 m/s), then back to 0.
        for k in 0..2600 {
            let setpoint = if k < 600 { 3.0 } else { 10.0 };
            let u = if anti_windup {
                pid.step(setpoint, plant.y)
            } else {
                let e = setpoint - plant.y;
                naive_integral += cfg.gains.ki * e * dt;
                (cfg.gains.kp * e + naive_integral).clamp(-limit, limit)
            };
            plant.step(u);
            max_integral = max_integral.max(if anti_windup {
                pid.integral_term().abs()
            } else {
                naive_integral.abs()
            });
        }
        let mut undershoot: f64 = 0.0;
        let mut recovery = f64::INFINITY;
        for k in 0..1200 {
            let u = if anti_windup {
                pid.step(0.0, plant.y)
            } else {
                let e = -plant.y;
                naive_integral += cfg.gains.ki * e * dt;
                (cfg.gains.kp * e + naive_integral).clamp(-limit, limit)
            };
            plant.step(u);
            undershoot = undershoot.min(plant.y);
            if recovery.is_infinite() && plant.y.abs() < 0.05 {
                recovery = (k + 1) as f64 * dt;
            }
        }
        (max_integral, undershoot, recovery, plant.y)
    };
    let (i_aw, under_aw, rec_aw, end_aw) = run(true);
    let (i_naive, _, rec_naive, _) = run(false);
    println!(
        "windup: max |I| {i_aw:.3e} N (naive {i_naive:.1} N); after the set point drops 10 → 0: \
         |v_z| < 0.05 m/s after {rec_aw:.1} s (naive {rec_naive} s), undershoot {:.3e} m/s",
        -under_aw
    );
    assert!(i_aw <= limit && i_aw >= 0.99 * trim, "integral {i_aw}");
    assert!(rec_aw < 15.0, "recovery {rec_aw} s");
    assert!(under_aw > -0.05, "anti-windup undershoot {under_aw}");
    assert!(end_aw.abs() < 1e-6);
    // The reference shows what the test would catch: a naive integrator winds up by orders.
    assert!(i_naive > 100.0 * limit && rec_naive > 100.0);
}

#[test]
fn angle_wrap_at_plus_minus_pi() {
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert!((wrap_angle(1.5 * PI) + 0.5 * PI).abs() < 1e-15);
    assert!((wrap_angle(-1.5 * PI) - 0.5 * PI).abs() < 1e-15);
    assert!((wrap_angle(7.0 * PI + 0.25) - (-PI + 0.25)).abs() < 1e-12);
    for k in -20..=20 {
        let w = wrap_angle(k as f64 * 0.7);
        assert!(w > -PI && w <= PI);
    }
    // P only: set point 179°, measured −179° ⇒ error −2°, not +358°.
    let gains = PidGains {
        kp: 1.0,
        ki: 0.0,
        kd: 0.0,
    };
    let mut yaw = Pid::new(PidConfig {
        angle: true,
        ..PidConfig::new(gains, 0.1)
    })
    .unwrap();
    let d = 179f64.to_radians();
    assert!((yaw.step(d, -d) - (-2f64.to_radians())).abs() < 1e-12);
    // D only: measurement crossing +π → −π by 0.02 rad gives −K_d·0.02/Δt, not a 2π spike.
    let mut yaw_d = Pid::new(PidConfig {
        angle: true,
        ..PidConfig::new(
            PidGains {
                kp: 0.0,
                ki: 0.0,
                kd: 1.0,
            },
            0.1,
        )
    })
    .unwrap();
    yaw_d.step(0.0, PI - 0.01);
    assert!((yaw_d.step(0.0, -PI + 0.01) - (-0.2)).abs() < 1e-9);
}

#[test]
fn pid_derivative_on_measurement_and_config_errors() {
    let mut d_only = Pid::new(PidConfig::new(
        PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 2.0,
        },
        0.1,
    ))
    .unwrap();
    d_only.step(0.0, 1.0);
    // A set-point step with the measurement still: no derivative kick.
    assert_eq!(d_only.step(5.0, 1.0), 0.0);
    // A measurement ramp of slope 0.3 /s: −K_d·0.3.
    assert!((d_only.step(5.0, 1.03) + 0.6).abs() < 1e-12);
    let base = PidConfig::new(PidGains::THESIS_YAW, 0.1);
    assert!(
        Pid::new(PidConfig {
            sample_time: 0.0,
            ..base
        })
        .is_err()
    );
    assert!(
        Pid::new(PidConfig {
            output_min: 1.0,
            output_max: -1.0,
            ..base
        })
        .is_err()
    );
    assert!(
        Pid::new(PidConfig {
            gains: PidGains {
                kp: f64::NAN,
                ..PidGains::THESIS_YAW
            },
            ..base
        })
        .is_err()
    );
    assert!(
        Pid::new(PidConfig {
            derivative_filter_time: -1.0,
            ..base
        })
        .is_err()
    );
}

// ---------------------------------------------------------------- computed torque

/// A made-up exact plant: SPD M, a nonlinear n(η, ν), J = diag(R_z(ψ), T(φ, θ)).
struct Plant {
    m: Mat6,
}
impl Plant {
    fn new() -> Self {
        let mut rng = Rng(7);
        let l = Mat6::from_fn(|_, _| rng.uniform());
        Self {
            m: l * l.transpose() + Mat6::identity() * 0.5,
        }
    }
    fn n_term(&self, eta: &Vec6, nu: &Vec6) -> Vec6 {
        Vec6::from_fn(|i, _| {
            0.3 * nu[i] + 0.1 * nu[(i + 1) % 6] * nu[(i + 2) % 6] + 0.2 * eta[(i + 3) % 6].sin()
        })
    }
    fn jacobian(eta: &Vec6) -> Mat6 {
        let (phi, theta, psi) = (eta[3], eta[4], eta[5]);
        let (sf, cf, tt, ct) = (phi.sin(), phi.cos(), theta.tan(), theta.cos());
        let mut j = Mat6::zeros();
        let (sp, cp) = psi.sin_cos();
        j[(0, 0)] = cp;
        j[(0, 1)] = -sp;
        j[(1, 0)] = sp;
        j[(1, 1)] = cp;
        j[(2, 2)] = 1.0;
        let t = [
            [1.0, sf * tt, cf * tt],
            [0.0, cf, -sf],
            [0.0, sf / ct, cf / ct],
        ];
        for r in 0..3 {
            for c in 0..3 {
                j[(3 + r, 3 + c)] = t[r][c];
            }
        }
        j
    }
    /// J̇ = Σ ∂J/∂η_k η̇_k, analytic partials.
    fn jacobian_dot(eta: &Vec6, nu: &Vec6) -> Mat6 {
        let eta_dot = Self::jacobian(eta) * nu;
        let (phi, theta, psi) = (eta[3], eta[4], eta[5]);
        let (sf, cf, tt, ct) = (phi.sin(), phi.cos(), theta.tan(), theta.cos());
        let sec2 = 1.0 / (ct * ct);
        let (sp, cp) = psi.sin_cos();
        let mut jd = Mat6::zeros();
        let r = eta_dot[5];
        jd[(0, 0)] = -sp * r;
        jd[(0, 1)] = -cp * r;
        jd[(1, 0)] = cp * r;
        jd[(1, 1)] = -sp * r;
        let dphi = [
            [0.0, cf * tt, -sf * tt],
            [0.0, -sf, -cf],
            [0.0, cf / ct, -sf / ct],
        ];
        let dtheta = [
            [0.0, sf * sec2, cf * sec2],
            [0.0, 0.0, 0.0],
            [0.0, sf * tt / ct, cf * tt / ct],
        ];
        for a in 0..3 {
            for b in 0..3 {
                jd[(3 + a, 3 + b)] = dphi[a][b] * eta_dot[3] + dtheta[a][b] * eta_dot[4];
            }
        }
        jd
    }
    fn disturbance(t: f64) -> Vec6 {
        Vec6::from_fn(|i, _| 0.05 * ((i + 1) as f64 * 0.3 * t).cos())
    }
}

fn desired(t: f64) -> DesiredMotion {
    let w = Vec6::from_fn(|i, _| 0.2 + 0.05 * i as f64);
    let amp = Vec6::new(2.0, -1.0, 0.5, 0.1, 0.15, 1.0);
    DesiredMotion {
        eta: Vec6::from_fn(|i, _| amp[i] * (w[i] * t).sin()),
        eta_dot: Vec6::from_fn(|i, _| amp[i] * w[i] * (w[i] * t).cos()),
        eta_ddot: Vec6::from_fn(|i, _| -amp[i] * w[i] * w[i] * (w[i] * t).sin()),
    }
}

fn control(plant: &Plant, gains: &ComputedTorqueGains, t: f64, eta: &Vec6, nu: &Vec6) -> Vec6 {
    let n = plant.n_term(eta, nu);
    let j = Plant::jacobian(eta);
    let jd = Plant::jacobian_dot(eta, nu);
    let model = ModelTerms {
        mass: &plant.m,
        n_term: &n,
        jacobian: &j,
        jacobian_dot: &jd,
    };
    computed_torque(gains, &model, eta, nu, &desired(t), &Plant::disturbance(t)).unwrap()
}

/// Closed-loop state derivative (η̇, ν̇) with the plant M ν̇ + n = τ + τ_dist.
fn closed_loop(
    plant: &Plant,
    gains: &ComputedTorqueGains,
    t: f64,
    eta: &Vec6,
    nu: &Vec6,
) -> (Vec6, Vec6) {
    let tau = control(plant, gains, t, eta, nu);
    let nu_dot = plant
        .m
        .lu()
        .solve(&(tau + Plant::disturbance(t) - plant.n_term(eta, nu)))
        .unwrap();
    (Plant::jacobian(eta) * nu, nu_dot)
}

#[test]
fn computed_torque_error_dynamics_at_an_instant() {
    // η̈ = J̇ν + Jν̇ from the exact plant must equal a_η, i.e. ë + K_d ė + K_p e = 0.
    let plant = Plant::new();
    let gains = ComputedTorqueGains::thesis();
    assert_eq!(gains.kp(), 60.0);
    assert!((gains.kd() - 2.0 * 60f64.sqrt()).abs() < 1e-15);
    let mut rng = Rng(99);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let t = 10.0 * rng.uniform().abs();
        let eta = Vec6::from_fn(|i, _| {
            if i >= 3 {
                0.6 * rng.uniform()
            } else {
                3.0 * rng.uniform()
            }
        });
        let nu = Vec6::from_fn(|_, _| rng.uniform());
        let (_, nu_dot) = closed_loop(&plant, &gains, t, &eta, &nu);
        let eta_ddot = Plant::jacobian_dot(&eta, &nu) * nu + Plant::jacobian(&eta) * nu_dot;
        let d = desired(t);
        let e = d.eta - eta;
        let e_dot = d.eta_dot - Plant::jacobian(&eta) * nu;
        let e_ddot = d.eta_ddot - eta_ddot;
        let lhs = e_ddot + e_dot * gains.kd() + e * gains.kp();
        let scale = e.norm() * gains.kp() + 1.0;
        worst = worst.max(lhs.norm() / scale);
    }
    println!(
        "computed torque: worst |ë + K_d ė + K_p e| / (K_p|e| + 1) over 100 states {worst:.2e}"
    );
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn computed_torque_closed_loop_follows_the_error_ode() {
    // Integrate the exact closed loop (RK4, controller inside each stage) and compare the
    // earth-frame error with the closed form of ë + 2ω ė + ω² e = 0, ω = √60:
    // e(t) = (e₀ + (ė₀ + ω e₀) t) e^{−ωt}.
    let plant = Plant::new();
    let gains = ComputedTorqueGains::thesis();
    let omega = 60f64.sqrt();
    let d0 = desired(0.0);
    let eta0 = d0.eta + Vec6::new(1.0, -0.5, 0.3, 0.05, -0.04, 2f64.to_radians());
    let mut eta = eta0;
    let mut nu = Plant::jacobian(&eta)
        .lu()
        .solve(&(d0.eta_dot + Vec6::new(0.2, 0.0, -0.1, 0.0, 0.02, 0.0)))
        .unwrap();
    let e0 = d0.eta - eta;
    let edot0 = d0.eta_dot - Plant::jacobian(&eta) * nu;
    let h = 1e-3;
    let mut worst: f64 = 0.0;
    for k in 0..3000 {
        let t = k as f64 * h;
        let (k1e, k1n) = closed_loop(&plant, &gains, t, &eta, &nu);
        let (k2e, k2n) = closed_loop(
            &plant,
            &gains,
            t + h / 2.0,
            &(eta + k1e * (h / 2.0)),
            &(nu + k1n * (h / 2.0)),
        );
        let (k3e, k3n) = closed_loop(
            &plant,
            &gains,
            t + h / 2.0,
            &(eta + k2e * (h / 2.0)),
            &(nu + k2n * (h / 2.0)),
        );
        let (k4e, k4n) = closed_loop(&plant, &gains, t + h, &(eta + k3e * h), &(nu + k3n * h));
        eta += (k1e + k2e * 2.0 + k3e * 2.0 + k4e) * (h / 6.0);
        nu += (k1n + k2n * 2.0 + k3n * 2.0 + k4n) * (h / 6.0);
        let t1 = t + h;
        let e = desired(t1).eta - eta;
        let exact = (e0 + (edot0 + e0 * omega) * t1) * (-omega * t1).exp();
        worst = worst.max((e - exact).amax());
    }
    let e_end = (desired(3.0).eta - eta).amax();
    println!(
        "computed torque closed loop (RK4 h=1e-3, 3 s): max |e − e_exact| {worst:.2e}, |e(3 s)| {e_end:.2e} (|e(0)| {:.2})",
        e0.amax()
    );
    assert!(worst < 1e-8, "{worst}");
    // Without the disturbance feed-forward the error no longer follows the ODE.
    let n = plant.n_term(&eta, &nu);
    let j = Plant::jacobian(&eta);
    let jd = Plant::jacobian_dot(&eta, &nu);
    let model = ModelTerms {
        mass: &plant.m,
        n_term: &n,
        jacobian: &j,
        jacobian_dot: &jd,
    };
    let with = computed_torque(
        &gains,
        &model,
        &eta,
        &nu,
        &desired(3.0),
        &Plant::disturbance(3.0),
    )
    .unwrap();
    let without =
        computed_torque(&gains, &model, &eta, &nu, &desired(3.0), &Vec6::zeros()).unwrap();
    assert!((without - with - Plant::disturbance(3.0)).amax() < 1e-15);
}

#[test]
fn computed_torque_rejects_singular_kinematics() {
    let plant = Plant::new();
    let eta = Vec6::new(0.0, 0.0, 0.0, 0.0, PI / 2.0, 0.0);
    let nu = Vec6::zeros();
    let j = Plant::jacobian(&eta);
    let mut j_sing = j;
    j_sing.fill_row(4, 0.0);
    let n = Vec6::zeros();
    let jd = Mat6::zeros();
    let model = ModelTerms {
        mass: &plant.m,
        n_term: &n,
        jacobian: &j_sing,
        jacobian_dot: &jd,
    };
    let err = computed_torque(
        &ComputedTorqueGains::thesis(),
        &model,
        &eta,
        &nu,
        &desired(0.0),
        &Vec6::zeros(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            ControlError::Singular { .. } | ControlError::NotFinite { .. }
        ),
        "{err}"
    );
    let mut j_inf = j;
    j_inf[(3, 4)] = f64::INFINITY;
    let model = ModelTerms {
        mass: &plant.m,
        n_term: &n,
        jacobian: &j_inf,
        jacobian_dot: &jd,
    };
    assert!(
        computed_torque(
            &ComputedTorqueGains::thesis(),
            &model,
            &eta,
            &nu,
            &desired(0.0),
            &Vec6::zeros()
        )
        .is_err()
    );
    assert!(ComputedTorqueGains::new(-1.0, 1.0).is_err());
}

// ---------------------------------------------------------------- thrust allocation

/// SPEC §5 thrusters: starboard at y = +d_y, port at y = −d_y (both d_z below the CV, along
/// body x), vertical along body z: τ = [T_s+T_p, 0, T_v, 0, d_z(T_s+T_p), −d_y(T_s−T_p)].
fn blimp_allocation(d_y: f64, d_z: f64) -> DMatrix<f64> {
    DMatrix::from_row_slice(
        6,
        3,
        &[
            1.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, //
            0.0, 0.0, 1.0, //
            0.0, 0.0, 0.0, //
            d_z, d_z, 0.0, //
            -d_y, d_y, 0.0,
        ],
    )
}

#[test]
fn allocation_exact_underactuated_and_saturated() {
    let (d_y, d_z, t_max) = (0.05, 0.1858, 0.06);
    let b = blimp_allocation(d_y, d_z);
    let alloc =
        ThrustAllocator::new(b.clone(), &[-t_max; 3], &[t_max; 3], Vec6::repeat(1.0), 0.0).unwrap();
    // Achievable: pick commands, ask for their wrench.
    let u = DVector::from_vec(vec![0.02, -0.01, 0.03]);
    let tau = Vec6::from_column_slice((&b * &u).as_slice());
    let a = alloc.allocate(&tau);
    assert!((&a.commands - &u).amax() < 1e-14, "{}", a.commands);
    assert!(a.unachievable.iter().all(|f| !f) && a.saturated.iter().all(|s| !s));
    // Sway Y and roll K cannot be produced by these thrusters: reported.
    let a = alloc.allocate(&(tau + Vec6::new(0.0, 0.01, 0.0, 0.002, 0.0, 0.0)));
    assert_eq!(a.unachievable, [false, true, false, true, false, false]);
    assert!((&a.commands - &u).amax() < 1e-14);
    // Surge beyond 2 T_max: both horizontal thrusters saturate, X (and M) fall short.
    let a = alloc.allocate(&Vec6::new(0.2, 0.0, 0.0, 0.0, 0.2 * d_z, 0.0));
    assert_eq!(a.saturated, vec![true, true, false]);
    assert!((a.commands[0] - t_max).abs() < 1e-15 && (a.commands[1] - t_max).abs() < 1e-15);
    assert!(a.unachievable[0] && a.unachievable[4]);
    println!(
        "allocation: surge 0.2 N asked, {:.3} N achieved, shortfall X {:.3} N",
        a.achieved[0], a.shortfall[0]
    );
}

#[test]
fn allocation_matches_projected_gradient_optimum() {
    let mut rng = Rng(31);
    let mut worst: f64 = 0.0;
    for trial in 0..40 {
        let n = 2 + trial % 6;
        let b = rng.matrix(6, n);
        let lower: Vec<f64> = (0..n).map(|_| -0.2 - 0.3 * rng.uniform().abs()).collect();
        let upper: Vec<f64> = (0..n).map(|_| 0.2 + 0.3 * rng.uniform().abs()).collect();
        let w = Vec6::from_fn(|_, _| 0.1 + rng.uniform().abs());
        let lambda = 1e-3;
        let alloc = ThrustAllocator::new(b.clone(), &lower, &upper, w, lambda).unwrap();
        let tau = Vec6::from_fn(|_, _| 2.0 * rng.uniform());
        let got = alloc.allocate(&tau);
        for i in 0..n {
            assert!(got.commands[i] >= lower[i] && got.commands[i] <= upper[i]);
        }
        // Reference: projected gradient with step 1/L on the same strictly convex QP.
        let wd = DMatrix::from_diagonal(&DVector::from_column_slice(w.as_slice()));
        let h = b.transpose() * &wd * &b + DMatrix::identity(n, n) * lambda;
        let g = b.transpose() * &wd * DVector::from_column_slice(tau.as_slice());
        let step = 1.0 / h.clone().symmetric_eigenvalues().max();
        let mut u = DVector::zeros(n);
        for _ in 0..200_000 {
            u = &u - (&h * &u - &g) * step;
            for i in 0..n {
                u[i] = u[i].clamp(lower[i], upper[i]);
            }
        }
        let f_ref = alloc.cost(&tau, &u);
        let f_got = alloc.cost(&tau, &got.commands);
        worst = worst.max((f_got - f_ref) / f_ref.abs().max(1e-12));
        assert!(
            f_got <= f_ref * (1.0 + 1e-9) + 1e-14,
            "trial {trial}: {f_got} > {f_ref}"
        );
        assert!((&got.commands - &u).amax() < 1e-6, "trial {trial}");
    }
    println!(
        "allocation vs projected gradient, 40 random QPs: worst relative cost excess {worst:.2e}"
    );
}

#[test]
fn allocation_rejects_bad_setups() {
    let b = blimp_allocation(0.05, 0.18);
    assert!(ThrustAllocator::new(b.clone(), &[0.0; 2], &[1.0; 3], Vec6::repeat(1.0), 0.0).is_err());
    assert!(ThrustAllocator::new(b.clone(), &[1.0; 3], &[0.0; 3], Vec6::repeat(1.0), 0.0).is_err());
    assert!(
        ThrustAllocator::new(b.clone(), &[0.0; 3], &[1.0; 3], Vec6::repeat(-1.0), 0.0).is_err()
    );
    // Two identical thrusters: redundant, needs an effort weight; then splits evenly.
    let twin = DMatrix::from_fn(6, 2, |r, _| if r == 0 { 1.0 } else { 0.0 });
    assert!(matches!(
        ThrustAllocator::new(twin.clone(), &[-1.0; 2], &[1.0; 2], Vec6::repeat(1.0), 0.0),
        Err(ControlError::Singular { .. })
    ));
    let alloc = ThrustAllocator::new(twin, &[-1.0; 2], &[1.0; 2], Vec6::repeat(1.0), 1e-9).unwrap();
    let a = alloc.allocate(&Vec6::new(0.4, 0.0, 0.0, 0.0, 0.0, 0.0));
    assert!((a.commands[0] - 0.2).abs() < 1e-8 && (a.commands[1] - 0.2).abs() < 1e-8);
}

// ---------------------------------------------------------------- filters and station keeping

#[test]
fn exponential_smoothing_step_and_noise() {
    let alpha = 0.3;
    let mut s = ExponentialSmoothing::new(alpha).unwrap();
    assert_eq!(s.value(), None);
    assert_eq!(s.update(0.0), 0.0);
    for t in 1..30 {
        let v = s.update(1.0);
        let exact = 1.0 - (1.0 - alpha).powi(t);
        assert!((v - exact).abs() < 1e-14);
    }
    // White noise: variance ratio α/(2 − α).
    let mut rng = Rng(5);
    let mut s = ExponentialSmoothing::new(alpha).unwrap();
    let (mut var_in, mut var_out) = (0.0, 0.0);
    let n = 200_000;
    for _ in 0..n {
        let x = rng.uniform();
        let y = s.update(x);
        var_in += x * x;
        var_out += y * y;
    }
    let ratio = var_out / var_in;
    let expected = alpha / (2.0 - alpha);
    println!("exponential smoothing α=0.3: variance ratio {ratio:.4} (theory {expected:.4})");
    assert!((ratio - expected).abs() < 0.02 * expected);
    assert!(ExponentialSmoothing::new(0.0).is_err() && ExponentialSmoothing::new(1.5).is_err());
}

#[test]
fn median_filters_reject_outliers() {
    let window = 5;
    // Ramp with isolated jumps (motion-capture "jumps" of up to 10 cm) and a 2-sample burst.
    let clean: Vec<f64> = (0..200).map(|k| 1.0 + 0.001 * k as f64).collect();
    let mut raw = clean.clone();
    for &k in &[17, 40, 41, 90, 133, 170] {
        raw[k] += if k % 2 == 0 { 0.1 } else { -0.08 };
    }
    let mut running = RunningMedian::new(window).unwrap();
    let out: Vec<f64> = raw.iter().map(|&x| running.update(x)).collect();
    // The causal median of a ramp lags by (n − 1)/2 samples; an outlier in the window shifts
    // it by at most one rank (one ramp step per outlier), it never passes the jump through.
    let step = 0.001;
    let mut worst_running: f64 = 0.0;
    for k in window..raw.len() {
        worst_running = worst_running.max((out[k] - clean[k - 2]).abs());
    }
    assert!(
        worst_running <= 2.0 * step + 1e-12,
        "running median deviation {worst_running}"
    );
    let centered = median_filter_centered(&raw, window).unwrap();
    let mut worst_centered: f64 = 0.0;
    for k in 2..raw.len() - 2 {
        worst_centered = worst_centered.max((centered[k] - clean[k]).abs());
    }
    assert!(
        worst_centered <= 2.0 * step + 1e-12,
        "centred median deviation {worst_centered}"
    );
    // On a constant signal the outliers vanish exactly.
    let mut flat = vec![1.6; 100];
    for &k in &[10, 30, 31, 77] {
        flat[k] += 0.1;
    }
    let mut running = RunningMedian::new(window).unwrap();
    let flat_out: Vec<f64> = flat.iter().map(|&x| running.update(x)).collect();
    assert!(flat_out.iter().all(|&y| y == 1.6), "{flat_out:?}");
    assert!(
        median_filter_centered(&flat, window)
            .unwrap()
            .iter()
            .all(|&y| y == 1.6)
    );
    let worst_raw = raw
        .iter()
        .zip(&clean)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "median filter n=5: raw worst deviation {worst_raw:.3} m; filtered ramp within {worst_running:.1e} (running, lag 2) / {worst_centered:.1e} m (centred); constant signal exact"
    );
    assert!(RunningMedian::new(4).is_err() && median_filter_centered(&raw, 0).is_err());
}

struct StationRun {
    /// RMS of h − h_d over the last 30 s, m.
    altitude_rms: f64,
    /// |ψ_d − ψ| wrapped, at the end, rad.
    yaw_error: f64,
    /// ψ(end) − ψ(0), unwrapped, rad.
    turned: f64,
    /// Smallest unwrapped ψ seen, rad.
    psi_min: f64,
    /// RMS(ĥ − h) / RMS(range noise) over the last 30 s.
    smoothing_ratio: f64,
}

/// 90 s of station keeping on a balloon-1-like plant at zero roll/pitch: heave
/// (m + m_a) ẇ = Z + (f_G − f_B) − D w with w = −ḣ (NED), yaw I ṙ = N − D_r r. SPEC §5 heave
/// numbers (10.66/(s + 0.1066)), a made-up yaw inertia 3e-3 kg·m² and damping 1e-3 N·m·s.
/// Controller at 10 Hz (zero-order hold), plant by RK4 at 10 ms.
fn station_run(cfg: StationConfig, noise: f64, net_weight: f64) -> StationRun {
    let (m_eff, d_w) = (1.0 / 10.66, 0.1066 / 10.66);
    let (i_z, d_r) = (3e-3, 1e-3);
    let mut sk = StationKeeper::new(cfg).unwrap();
    let (mut h, mut hdot, mut psi, mut r) = (0.2, 0.0, 3.0, 0.0);
    let (h_des, psi_des) = (1.8, -3.0);
    let mut rng = Rng(11);
    let mut psi_min = psi;
    let (mut est_err2, mut raw_err2, mut alt_err2, mut samples) = (0.0, 0.0, 0.0, 0);
    for k in 0..900 {
        let n = noise * rng.uniform();
        let cmd = sk.step(h_des, psi_des, h + n, wrap_angle(psi));
        if k >= 600 {
            est_err2 += (cmd.altitude_estimate - h).powi(2);
            raw_err2 += n * n;
            alt_err2 += (h - h_des).powi(2);
            samples += 1;
        }
        let sub = 10;
        let hs = cfg.sample_time / sub as f64;
        // State (h, ḣ, ψ, r); the thrust is held over the sample.
        let f = |x: [f64; 4]| {
            let w = -x[1];
            let w_dot = (cmd.z_force + net_weight - d_w * w) / m_eff;
            [x[1], -w_dot, x[3], (cmd.yaw_moment - d_r * x[3]) / i_z]
        };
        for _ in 0..sub {
            let x = [h, hdot, psi, r];
            let add = |x: [f64; 4], k: [f64; 4], c: f64| {
                [
                    x[0] + c * k[0],
                    x[1] + c * k[1],
                    x[2] + c * k[2],
                    x[3] + c * k[3],
                ]
            };
            let k1 = f(x);
            let k2 = f(add(x, k1, hs / 2.0));
            let k3 = f(add(x, k2, hs / 2.0));
            let k4 = f(add(x, k3, hs));
            let y: Vec<f64> = (0..4)
                .map(|i| x[i] + hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
                .collect();
            (h, hdot, psi, r) = (y[0], y[1], y[2], y[3]);
        }
        psi_min = psi_min.min(psi);
    }
    let smoothing_ratio = if raw_err2 > 0.0 {
        (est_err2 / raw_err2).sqrt()
    } else {
        0.0
    };
    StationRun {
        altitude_rms: (alt_err2 / samples as f64).sqrt(),
        yaw_error: wrap_angle(psi_des - psi).abs(),
        turned: psi - 3.0,
        psi_min,
        smoothing_ratio,
    }
}

#[test]
fn station_keeping_reaches_altitude_and_heading_across_the_wrap() {
    let net_weight = 0.058 * 9.81 - 0.3532;
    let cfg = StationConfig {
        altitude_gains: PidGains {
            kp: 0.05,
            ki: 0.0,
            kd: 0.1,
        },
        yaw_gains: PidGains {
            kp: 0.002,
            ki: 0.0005,
            kd: 0.004,
        },
        sample_time: 0.1,
        derivative_filter_time: 0.2,
        range_alpha: 0.3,
        max_vertical_force: 0.3,
        max_yaw_moment: 0.01,
        heave_trim: -net_weight,
    };
    // Noise-free with the exact trim: the PD settles on the set point.
    let clean = station_run(cfg, 0.0, net_weight);
    // ±2 cm uniform LIDAR noise.
    let noisy = station_run(cfg, 0.02, net_weight);
    // A 10 % trim error: a PD has no integral, so a steady offset ΔZ/K_p remains.
    let biased = station_run(cfg, 0.0, 1.1 * net_weight);
    println!(
        "station keeping 90 s: noise-free altitude RMS (60–90 s) {:.2e} m, yaw error {:.2e} rad, turned {:.3} rad (short way 0.283); \
         ±2 cm noise: altitude RMS {:.2e} m, smoothed/raw range error RMS {:.2}; 10 % trim error: offset {:.4} m (ΔZ/K_p = {:.4} m)",
        clean.altitude_rms,
        clean.yaw_error,
        clean.turned,
        noisy.altitude_rms,
        noisy.smoothing_ratio,
        biased.altitude_rms,
        0.1 * net_weight / 0.05
    );
    assert!(clean.altitude_rms < 1e-6, "{}", clean.altitude_rms);
    assert!(clean.yaw_error < 1e-6 && noisy.yaw_error < 1e-6);
    // Short way through ±π (+0.283 rad), never the long way (−6.0 rad).
    assert!((clean.turned - (2.0 * PI - 6.0)).abs() < 1e-6 && clean.psi_min > 2.99);
    assert!(noisy.altitude_rms < 5e-3 && noisy.smoothing_ratio < 0.6);
    assert!((biased.altitude_rms - 0.1 * net_weight / 0.05).abs() < 1e-3 * biased.altitude_rms);
    assert!(
        StationKeeper::new(StationConfig {
            altitude_gains: PidGains {
                ki: 0.1,
                ..cfg.altitude_gains
            },
            ..cfg
        })
        .is_err()
    );
}

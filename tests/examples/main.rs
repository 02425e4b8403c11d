//! The `examples/ex0*.rs` programs, each run once and its key number checked against an
//! independent value (closed form, second method, symmetry or a bound justified by the
//! library's own tests). `cargo test --release --test examples -- --nocapture` prints them.

#[path = "../../examples/ex01_solenoid_field.rs"]
#[allow(dead_code)]
mod ex01;
#[path = "../../examples/ex02_map_disturbance.rs"]
#[allow(dead_code)]
mod ex02;
#[path = "../../examples/ex03_axisym_fem.rs"]
#[allow(dead_code)]
mod ex03;
#[path = "../../examples/ex04_torque_sweep_dipole_fit.rs"]
#[allow(dead_code)]
mod ex04;
#[path = "../../examples/ex05_blimp_route.rs"]
#[allow(dead_code)]
mod ex05;

#[test]
fn ex01_on_axis_field_matches_the_closed_form() {
    // The closed form written out here with plain `ln` (the library's version uses `ln_1p`).
    let s = ex01::coil();
    let (r1, r2, l, j) = (s.inner_radius, s.outer_radius, s.length, s.current_density);
    let mu0 = 4e-7 * std::f64::consts::PI;
    let term = |zeta: f64| {
        zeta * ((r2 + (r2 * r2 + zeta * zeta).sqrt()) / (r1 + (r1 * r1 + zeta * zeta).sqrt())).ln()
    };
    let exact = |z: f64| 0.5 * mu0 * j * (term(z + 0.5 * l) - term(z - 0.5 * l));
    // Centre, inside the bore, end face, just outside, far outside (both sides).
    let zs = [0.0, 4.0, 9.5, -9.5, 12.0, -30.0];
    for a in ex01::run(&zs) {
        let e = exact(a.z);
        let rel = (a.b_axial - e).abs() / e.abs();
        println!(
            "ex01 z = {:6.1} m: B = {:.15e} T, closed form {e:.15e} T, rel {rel:.1e}, |B_perp| {:.1e} T",
            a.z, a.b_axial, a.b_transverse
        );
        assert!(rel < 1e-10, "z = {}: rel {rel:e}", a.z);
        assert!(
            a.b_transverse < 1e-12 * e.abs(),
            "z = {}: {:e}",
            a.z,
            a.b_transverse
        );
    }
    // The centre: about 4 T (the file's design value for this current density).
    assert!((exact(0.0) - 4.0).abs() < 1e-5);
}

#[test]
fn ex02_map_force_equals_the_direct_gradient_force() {
    let dir = tempfile::tempdir().unwrap();
    let o = ex02::run(dir.path()).unwrap();
    let rel = (o.force_map - o.force_direct).norm() / o.force_direct.norm();
    println!(
        "ex02 node {:?}: F(map) {:?} N, (m·∇)B {:?} N, rel {rel:.1e}, max |F| {:.4e} N",
        o.node.as_slice(),
        o.force_map.as_slice(),
        o.force_direct.as_slice(),
        o.max_force_n
    );
    assert!(o.force_direct.norm() > 0.0);
    assert!(rel < 1e-12, "rel {rel:e}");
    assert!(o.max_force_n >= o.force_map.norm());
}

#[test]
fn ex03_axisymmetric_fem_matches_biot_savart() {
    // The shipped mesh sizes: tests/fem/fem2d_models.rs bounds |Δ| / 4 T by 2e-3 for this
    // model and mesh at the first seven of these points; the eighth, beyond the 60 m open
    // boundary, is sampled through its Kelvin image.
    let o = ex03::run(1.0).unwrap();
    let mut worst: f64 = 0.0;
    for ((p, f), e) in ex03::POINTS.iter().zip(&o.fem).zip(&o.exact) {
        let d = (f - e).norm() / 4.0;
        println!(
            "ex03 (r, z) = {:?} m: FEM {:?} T, Biot–Savart {:?} T, |Δ|/4 T = {d:.2e}",
            p.as_slice(),
            f.as_slice(),
            e.as_slice()
        );
        worst = worst.max(d);
    }
    println!("ex03 {} nodes, worst |Δ|/4 T = {worst:.3e}", o.nodes);
    assert!(worst < 2e-3, "worst {worst:e}");
}

#[test]
fn ex04_dipole_fit_reproduces_the_sweep_and_the_mirror_symmetry_holds() {
    let o = ex04::run().unwrap();
    let tau_max = o
        .points
        .iter()
        .map(|p| p.tau_total.abs())
        .fold(0.0, f64::max);
    let (model, m2) = (o.fit.model(), o.fit.reference().m2_am2.value);
    // The fit's residual, recomputed from its model at the FEM angles.
    let rms = (o
        .points
        .iter()
        .map(|p| (model.torque(p.theta_deg, p.field_t, m2) - p.tau_total).powi(2))
        .sum::<f64>()
        / o.points.len() as f64)
        .sqrt();
    println!(
        "ex04 m1 {:.5e} A m^2, m2 {m2:.5e} A m^2, residual RMS {rms:.3e} N m (fit reports {:.3e}; {:.2} % of max |tau| {tau_max:.4e} N m)",
        o.fit.m1_am2.value,
        o.fit.residual_rms_n_m,
        100.0 * rms / tau_max
    );
    assert!((rms - o.fit.residual_rms_n_m).abs() <= 1e-9 * rms);
    // The two-dipole model is not exact for the coarse FEM motor; it stays within 5 % RMS
    // of the largest torque here (about 1 %).
    assert!(rms < 0.05 * tau_max, "rms {rms:e} vs {tau_max:e}");
    let m1 = o.fit.m1_am2.value;
    assert!(m1.is_finite() && m1 > 0.0, "m1 {m1}");
    assert!(m2.is_finite() && m2 > 0.0, "m2 {m2}");
    // Mirror symmetry in the plane normal to B: tau(180° − θ) = −tau(θ), so tau(90°) = 0,
    // broken only by the mesh, which is not mirror-symmetric (measured ≤ 1e-3 of max |tau|).
    let tau = |deg: f64| {
        let d = deg.rem_euclid(360.0);
        o.points
            .iter()
            .find(|p| (p.theta_deg - d).abs() < 1e-9)
            .map(|p| p.tau_total)
            .unwrap()
    };
    for p in &o.points {
        let pair = tau(180.0 - p.theta_deg);
        let asym = (p.tau_total + pair).abs() / tau_max;
        println!(
            "ex04 theta {:5.1}: tau {:+.5e}, tau(180-theta) {pair:+.5e}, asym {asym:.1e}",
            p.theta_deg, p.tau_total
        );
        assert!(asym < 5e-3, "theta {}: {asym:e}", p.theta_deg);
    }
    // tau(0) is the rotor term plus the cover's reaction: negative (the moment turns to B).
    assert!(tau(0.0) < -0.5 * tau_max);
}

#[test]
fn ex05_pid_route_tracking_error_is_small() {
    let o = ex05::run().unwrap();
    let s = &o.summary;
    println!(
        "ex05 RMS {:.4e} m, max {:.4e} m, max attitude {:.4e} rad, |e|(300 s) {:.2e}",
        s.rms_position_error_m, s.max_position_error_m, s.max_attitude_error_rad, o.final_error
    );
    // The bounds of tests/blimp/sim.rs for the same route (20 m forward, 5 m up, quintic in
    // 200 s, thesis PID at 10 Hz): max position and attitude errors below 0.05, settled
    // below 1e-4 at 300 s; RMS ≤ max.
    assert_eq!(s.samples, 3001);
    assert!(s.rms_position_error_m > 0.0 && s.rms_position_error_m <= s.max_position_error_m);
    assert!(
        s.max_position_error_m.max(s.max_attitude_error_rad) < 0.05,
        "{s:?}"
    );
    assert!(o.final_error < 1e-4, "{}", o.final_error);
    assert_eq!(s.saturation_time_s, 0.0);
}
